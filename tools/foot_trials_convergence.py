"""How long the ankle + foot tables must learn: one balance training per robot and LIP, looked at as it goes.

    python tools/foot_trials_convergence.py [--lip both] [--robots cycloid_like,nao_like] [--max-trials 8000000]
                                            [--n 400] [--seed 0]

One training per robot and LIP (paper / identified: lipctl/policies/identified_lip), the balance goal, the shipped
tables' seed, looked at after 1, 2, 4, ... million trials up to --max-trials (the snapshots of lipctl.qlearning.train:
each is what a training of that many trials gives). Per snapshot:
  reward/step  the average training reward per step over its last 1,000,000 trials (epsilon-greedy: the paper's
               "average reward per time-step" of section III, whose settling is the stopping rule)
  rise         its rise over the previous snapshot's, %
  kept in range  the fraction of --n impulse trials per push (lipctl.evaluate: upright, x-dot +-dv, a random phase;
               200 / 250 / 300 mm/s) the greedy table keeps in Table I's range for 3 s in its own LIP, beside the
               shipped ankle-only table's on the same start states. The ankle + foot mode can do what the ankle-only
               one does but follow the mirror at eq 4's 5 mm a tick, so a converged foot table should not lose to it

lipctl.train.FOOT_TRIALS, the shipped ankle + foot tables' trials, is the first doubling whose rise is under 5 % for
every robot and LIP (docs/notebook.md, 2026-12-25, eighth session). Takes ~2 min per robot and LIP at 8,000,000
trials (one core).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from tqdm import tqdm

from lipctl.evaluate import impulse_table
from lipctl.identified import PAPER_SOURCE
from lipctl.mdp import RewardSpec
from lipctl.params import ROBOT_PRESETS
from lipctl.policy import LIP_VARIANTS, Policy, shipped_policy
from lipctl.qlearning import train
from lipctl.train import FOOT_TRIALS

PUSHES_MM_S = (200.0, 250.0, 300.0)
BLOCK_TRIALS = 1_000_000  # the reward per step is averaged over this many trials before each snapshot
RISE_SETTLED = 0.05  # the stopping rule: a doubling that raises the reward per step by less than 5 %


def snapshot_counts(max_trials: int) -> list[int]:
    """1, 2, 4, ... million trials up to max_trials (1,000,000 times a power of two)."""
    out, n = [], BLOCK_TRIALS
    while n <= max_trials:
        out.append(n)
        n *= 2
    return out


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, name_list, nonnegative_int, positive_int, training_trials

    ap = OneLineErrorParser(prog="foot_trials_convergence", description=__doc__.split("\n")[0])
    ap.add_argument("--lip", choices=(*LIP_VARIANTS, "both"), default="both", help="which LIPs (default both)")
    ap.add_argument("--robots", type=name_list(tuple(sorted(ROBOT_PRESETS)), "robot"),
                    default=sorted(ROBOT_PRESETS), help="comma list (default both robots)")
    ap.add_argument("--max-trials", type=training_trials, default=FOOT_TRIALS,
                    help=f"the last snapshot: 1,000,000 times a power of two (default {FOOT_TRIALS:,})")
    ap.add_argument("--n", type=positive_int, default=400, help="impulse trials per push (default 400)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="training seed (default 0, the shipped tables')")
    args = ap.parse_args(argv)
    if args.max_trials not in snapshot_counts(args.max_trials):
        ap.error(f"--max-trials must be {BLOCK_TRIALS:,} times a power of two (1, 2, 4, 8, ... million), got "
                 f"{args.max_trials:,}")
    lips = LIP_VARIANTS if args.lip == "both" else (args.lip,)
    counts = snapshot_counts(args.max_trials)
    t0 = time.perf_counter()
    print(f"# ankle + foot balance tables, seed {args.seed}: reward per step over the last {BLOCK_TRIALS:,} trials; "
          f"kept in range for 3 s after a push in their own LIP ({args.n} trials, pushes "
          + " / ".join(f"{p:g}" for p in PUSHES_MM_S) + " mm/s)")
    for lip in lips:
        for robot in args.robots:
            ankle = shipped_policy(robot, "balance", True, lip=lip)  # the foot tables' rival, on its own LIP
            params, source = ankle.meta.lip_params, ankle.meta.lip_source or PAPER_SOURCE  # older files: paper
            spec = RewardSpec.for_lip("balance", params)
            with tqdm(total=counts[-1], unit="trial", file=sys.stderr, desc=f"{robot} {lip}") as bar:
                res = train(params, spec, False, counts[-1], args.seed, curve_block=BLOCK_TRIALS,
                            snapshot_trials=tuple(counts[:-1]), progress=bar.update)
            print(f"\n## {robot}, {lip} LIP\n| trials | reward/step | rise % | kept in range, foot | ankle-only |")
            print("|---|---|---|---|---|")
            prev = None
            for n in counts:
                snap = res if n == counts[-1] else res.snapshots[n]
                rps = float(snap.curve_reward_per_step[-1])  # its last block's
                pol = Policy.from_training(snap, robot, spec, params, source)
                table = impulse_table({"foot": pol, "ankle": ankle}, params, PUSHES_MM_S, args.n,
                                      lambda j, r=robot: np.random.default_rng([args.seed, j, len(r)]))
                kept = {k: " / ".join(f"{table[k][p]['survival']:.2f}" for p in PUSHES_MM_S) for k in table}
                rise = "" if prev is None or prev <= 0 else f"{100 * (rps / prev - 1):+.1f}"
                mark = " (settled)" if prev is not None and prev > 0 and 0 <= rps / prev - 1 < RISE_SETTLED else ""
                print(f"| {n:,} | {rps:.1f} | {rise}{mark} | {kept['foot']} | {kept['ankle']} |")
                prev = rps
            sys.stdout.flush()
    print(f"\n# total {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
