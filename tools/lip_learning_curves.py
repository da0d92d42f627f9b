"""Figs 3 and 6 in the LIP: learning curves at a 40 mm foot, and final average reward per step vs foot length.

    python tools/lip_learning_curves.py [--trials 100000] [--robot nao_like] [--seed 0] [--plot FILE.png]

Balance goal, Table I bins, both modes (ankle-only; ankle + swing-foot placement), one seeded run per cell.
"Average reward per step" is the training reward (epsilon-greedy, as in the paper's Fig 3) per block of 1 % of
the trials; "final" is the mean over the last 10 % of the trials.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from tqdm import tqdm

from lipctl.mdp import RewardSpec
from lipctl.params import DEFAULT_ROBOT, ROBOT_PRESETS, robot_preset
from lipctl.qlearning import train
from lipctl.train import PAPER_TRIALS

FEET_MM = (20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0)


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, check_writable_file, nonnegative_int, training_trials

    prog = "lip_learning_curves"
    ap = OneLineErrorParser(prog=prog, description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=training_trials, default=PAPER_TRIALS,
                    help=f"training trials per cell (default {PAPER_TRIALS:,})")
    ap.add_argument("--robot", default=DEFAULT_ROBOT, choices=sorted(ROBOT_PRESETS))
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--plot", type=Path, default=None, help="also save both figures to this image file")
    args = ap.parse_args(argv)
    if args.plot is not None:  # before the training, not after it
        check_writable_file(prog, args.plot, "--plot", image=True)
    base = robot_preset(args.robot)
    spec = RewardSpec.for_goal("balance")
    t0 = time.perf_counter()
    results = {}
    for foot in tqdm(FEET_MM, file=sys.stderr, unit="foot"):
        for ankle_only in (True, False):
            results[foot, ankle_only] = train(base.with_foot(foot), spec, ankle_only, args.trials, args.seed)
    print(f"# {args.robot} (h {base.h_mm:g} mm), balance, {args.trials:,} trials, seed {args.seed}")
    print("\n## Fig 3: average reward per step during learning, foot 40 mm")
    a, f = results[40.0, True], results[40.0, False]
    print("| trials | ankle-only | ankle+foot |\n|---|---|---|")
    for i in range(9, len(a.curve_trials), 10):
        print(f"| {a.curve_trials[i]:,} | {a.curve_reward_per_step[i]:.1f} | {f.curve_reward_per_step[i]:.1f} |")
    print("\n## Fig 6: final average reward per step vs foot length")
    print("| foot mm | ankle-only | ankle+foot | foot - ankle |\n|---|---|---|---|")
    for foot in FEET_MM:
        ra = results[foot, True].final_reward_per_step
        rf = results[foot, False].final_reward_per_step
        print(f"| {foot:g} | {ra:.1f} | {rf:.1f} | {rf - ra:+.1f} |")
    print(f"\n# total {time.perf_counter() - t0:.0f} s")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
        ax1.plot(a.curve_trials, a.curve_reward_per_step, label="ankle only")
        ax1.plot(f.curve_trials, f.curve_reward_per_step, label="ankle + foot placement")
        ax1.set(xlabel="trials", ylabel="average reward per step", title="Fig 3: foot 40 mm")
        ax1.legend()
        ax2.plot(FEET_MM, [results[ft, True].final_reward_per_step for ft in FEET_MM], "o-", label="ankle only")
        ax2.plot(FEET_MM, [results[ft, False].final_reward_per_step for ft in FEET_MM], "s-",
                 label="ankle + foot placement")
        ax2.set(xlabel="foot length (mm)", ylabel="final average reward per step",
                title=f"Fig 6: after {args.trials:,} trials")
        ax2.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
