"""Train a LIP policy table with Q(lambda) and write it as a .npz policy file.

Example: python -m lipctl.train --robot nao_like --goal forward --velocity 100 --trials 100000 --out fwd.npz
         python -m lipctl.train --lip-params nao_like.json --goal forward --out fwd_identified.npz
(--lip-params: a LIP identified from the robot by `python -m sim3d.identify`, instead of the robot's paper preset.)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lipctl.files import check_writable
from lipctl.identified import PAPER_SOURCE, read_lip_file
from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS, TABLE_I_GRID, RewardSpec, check_goal
from lipctl.params import DEFAULT_ROBOT, ROBOT_PRESETS, check_foot_mm, robot_preset
from lipctl.policy import Policy
from lipctl.qlearning import MAX_TRAINING_TRIALS, train

PAPER_TRIALS = 100_000  # the paper's trials (section III); the shipped ankle-only tables' meta "trials"
# the shipped ankle + foot tables' meta "trials": 80x the paper's, until their learning curve settles: the first
# doubling that raises the average reward per step (over the last 1,000,000 trials) by less than 5 %, for both
# robots and both LIPs (balance goal; tools/foot_trials_convergence.py, tools/train_all.py explains why)
FOOT_TRIALS = 8_000_000


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m lipctl.train",
        description="Learn the paper's LIP ankle (and optionally swing-foot) policy with Watkins's Q(lambda) "
        "(gamma 0.9, alpha 0.05, lambda 0.9, epsilon 0.2: the greedy action 80 % of the time plus its share of "
        "the random 20 %, 100-transition trials from random states) and write "
        "the greedy table as a .npz policy file.",
    )
    p.add_argument("--robot", default=None, help=f"robot preset: {', '.join(sorted(ROBOT_PRESETS))} "
                   f"(default {DEFAULT_ROBOT}, or the --lip-params file's robot); sets h and the foot length")
    p.add_argument("--lip-params", default=None, metavar="FILE.json",
                   help="train on the LIP identified from the robot (python -m sim3d.identify's output) instead of "
                   "the robot's paper preset; the table's metadata records the file's name and SHA-256")
    p.add_argument("--goal", required=True, help=f"one of {', '.join(GOALS)}")
    p.add_argument("--velocity", type=float, default=None, metavar="MM_PER_S",
                   help=f"walking speed for forward/backward, mm/s > 0 (the goal sets the sign; default "
                   f"{DEFAULT_WALK_SPEED_MM_S:g})")
    p.add_argument("--ankle-only", action="store_true",
                   help="ankle (pivot) control only; the swing foot mirrors the support foot (w = x)")
    p.add_argument("--foot-mm", type=float, default=None, help="foot length, mm (default: the robot's)")
    p.add_argument("--trials", type=int, default=PAPER_TRIALS, help=f"trials (default {PAPER_TRIALS:,})")
    p.add_argument("--seed", type=int, default=0, help="seed of the numpy Generator (default 0)")
    p.add_argument("--save-q", action="store_true", help="also store Q (float16) in the file")
    p.add_argument("--out", required=True, help="output .npz file")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    lip_source = PAPER_SOURCE
    try:
        if args.lip_params is not None:
            ident = read_lip_file(args.lip_params, args.robot)
            params, lip_source, args.robot = ident.params, ident.source, ident.robot
            robot_preset(args.robot)
            if args.foot_mm is not None:
                parser.error("--foot-mm does not apply with --lip-params (the identified pivots are the foot)")
        else:
            args.robot = args.robot or DEFAULT_ROBOT
            params = robot_preset(args.robot)
        check_goal(args.goal)
    except (KeyError, ValueError) as err:  # LipFileError is a ValueError
        parser.error(err.args[0])
    if not 1 <= args.trials <= MAX_TRAINING_TRIALS:
        parser.error(f"--trials must be in [1, {MAX_TRAINING_TRIALS:,}], got {args.trials}")
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if args.goal == "balance" and args.velocity is not None:
        parser.error("--velocity applies to the forward/backward goals only")
    speed = DEFAULT_WALK_SPEED_MM_S if args.velocity is None else args.velocity
    vmax = TABLE_I_GRID.xdot_mm_s.last
    if not 0 < speed <= vmax:
        parser.error(f"--velocity must be in (0, {vmax:g}] mm/s (the x-dot grid), got {speed:g}")
    if args.foot_mm is not None:
        try:
            params = params.with_foot(check_foot_mm(args.foot_mm))
        except ValueError as err:
            parser.error(f"--foot-mm: {err}")
    out = Path(args.out)
    try:  # before the training
        check_writable(out)
    except OSError as e:
        parser.error(f"cannot write output file {out}: {e.strerror or e}")
    spec = RewardSpec.for_lip(args.goal, params, speed)

    from tqdm import tqdm

    with tqdm(total=args.trials, unit="trial", file=sys.stderr, disable=args.quiet,
              desc=f"{args.robot} {args.goal}{' ankle-only' if args.ankle_only else ''}") as bar:
        result = train(params, spec, args.ankle_only, args.trials, args.seed, chunk_trials=2000, progress=bar.update)
    policy = Policy.from_training(result, args.robot, spec, params, lip_source)
    try:
        policy.save(out, include_q=args.save_q)
    except OSError as e:
        parser.error(f"cannot write output file {out}: {e.strerror or e}")
    print(f"final average reward per step: {result.final_reward_per_step:.1f} (last 10% of {args.trials} trials, "
          f"{result.total_steps} learner steps); wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
