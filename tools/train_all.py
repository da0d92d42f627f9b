"""Make the shipped policy tables: both robots x balance/forward/backward x ankle-only/ankle+foot (12 files).

    python tools/train_all.py [--trials 100000] [--foot-trials 1000000] [--seed 0] [--out-dir lipctl/policies]

Each table: the robot's h and foot, Table I bins, seed --seed (default 0), walking speed
lipctl.mdp.DEFAULT_WALK_SPEED_MM_S (forward +, backward -). Greedy tables only (int8, compressed), no Q.

Trials: the ankle-only tables use the paper's 100,000. The ankle + foot tables have a 3x larger action space
(9 actions, not 3) and a 21x larger state space (w); at 100,000 trials their learning curve is still climbing
steeply and they lose to the 2011 table in the LIP impulse test (tools/lip_impulse_eval.py), so they are trained
for 1,000,000 trials, i.e. "until the average reward per time-step settles" (paper, section III).
"""

from __future__ import annotations

import argparse
import sys
import time

from tqdm import tqdm

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS, RewardSpec
from lipctl.params import ROBOT_PRESETS, robot_preset
from lipctl.policy import POLICY_DIR, Policy, shipped_name
from lipctl.qlearning import train
from lipctl.train import FOOT_TRIALS, PAPER_TRIALS


def main(argv=None) -> int:
    from sim3d.cli import OneLineErrorParser, folder, make_writable_dir, nonnegative_int, training_trials

    prog = "train_all"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=training_trials, default=PAPER_TRIALS,
                    help=f"trials for the ankle-only tables (default {PAPER_TRIALS:,})")
    ap.add_argument("--foot-trials", type=training_trials, default=FOOT_TRIALS,
                    help=f"trials for the ankle + foot tables (default {FOOT_TRIALS:,}: see Trials above)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--out-dir", type=folder, default=POLICY_DIR, help="folder for the 12 tables (created)")
    args = ap.parse_args(argv)
    make_writable_dir(prog, args.out_dir, "--out-dir")
    jobs = [(r, g, a) for r in sorted(ROBOT_PRESETS) for g in GOALS for a in (True, False)]
    t0 = time.perf_counter()
    total = sum(args.trials if a else args.foot_trials for _, _, a in jobs)
    with tqdm(total=total, unit="trial", file=sys.stderr) as bar:
        for robot, goal, ankle_only in jobs:
            params = robot_preset(robot)
            spec = RewardSpec.for_goal(goal, DEFAULT_WALK_SPEED_MM_S, params.period_ms)
            n = args.trials if ankle_only else args.foot_trials
            res = train(params, spec, ankle_only, n, args.seed, progress=bar.update)
            path = args.out_dir / shipped_name(robot, goal, ankle_only)
            Policy.from_training(res, robot, spec, params).save(path)
            tqdm.write(f"{path.name}: final avg reward/step {res.final_reward_per_step:8.1f}, "
                       f"{res.total_steps} steps, {path.stat().st_size // 1024} KiB", file=sys.stderr)
    print(f"wrote {len(jobs)} policies to {args.out_dir} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
