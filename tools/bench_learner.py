"""Benchmark the Q(lambda) learner: trials/s and learner steps/s for 100,000 and 1,000,000 trials.

    python tools/bench_learner.py [--robot nao_like] [--goal balance] [--lip-params FILE.json]

--lip-params: the LIP identified by sim3d.identify instead of the robot's paper preset (its early exchange and swing
window take the same kernel's other branches). The last column is the speed over the target, LEARNER_TARGET_M_STEPS_S.

The best of --repeat runs per (mode, trial count) (the same seed, so the same work each time: the spread between runs
is the machine's, which on a shared 2-core VM is 10-30 %), after a small warm-up run that triggers the numba compile
(the kernels are not cached).
A learner step = one action: 10 physics steps of eqs 1-7, the reward, the greedy look-ups and the trace update.
Trials that fail end early, so steps/trial < 100 (printed).
"""

from __future__ import annotations

import math
import os
import time

from lipctl.identified import LipFileError, read_lip_file
from lipctl.mdp import GOALS, RewardSpec
from lipctl.params import DEFAULT_ROBOT, ROBOT_PRESETS, robot_preset
from lipctl.qlearning import train

LEARNER_TARGET_M_STEPS_S = 4.0  # issue 21: the learner stays at or above 4 M learner steps/s


def main(argv: list[str] | None = None) -> None:
    from sim3d.cli import OneLineErrorParser, nonnegative_int, positive_int

    ap = OneLineErrorParser(prog="bench_learner", description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default=DEFAULT_ROBOT, choices=sorted(ROBOT_PRESETS))
    ap.add_argument("--goal", default="balance", choices=GOALS)
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--repeat", type=positive_int, default=3, help="runs per row; the fastest is printed (default 3)")
    ap.add_argument("--lip-params", default=None, metavar="FILE.json", help="an identified LIP (sim3d.identify)")
    args = ap.parse_args(argv)
    params = robot_preset(args.robot)
    if args.lip_params is not None:
        try:
            params = read_lip_file(args.lip_params, args.robot).params
        except LipFileError as e:
            ap.error(f"argument --lip-params: {e}")
    spec = RewardSpec.for_lip(args.goal, params)
    t0 = time.perf_counter()
    train(params, spec, False, 10, args.seed)
    train(params, spec, True, 10, args.seed)
    print(f"warm-up (numba compile): {time.perf_counter() - t0:.2f} s; cpu count {os.cpu_count()}")
    print(f"{'mode':<11} {'trials':>9} {'time s':>7} {'trials/s':>10} {'steps':>11} {'steps/trial':>11} "
          f"{'M steps/s':>9} {'/ target':>8}")
    for ankle_only in (True, False):
        for n in (100_000, 1_000_000):
            dt = math.inf
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                res = train(params, spec, ankle_only, n, args.seed)
                dt = min(dt, time.perf_counter() - t0)
            mode = "ankle" if ankle_only else "ankle+foot"
            print(f"{mode:<11} {n:>9,} {dt:>7.2f} {n / dt:>10,.0f} {res.total_steps:>11,} "
                  f"{res.total_steps / n:>11.1f} {res.total_steps / dt / 1e6:>9.2f} "
                  f"{res.total_steps / dt / 1e6 / LEARNER_TARGET_M_STEPS_S:>8.2f}")


if __name__ == "__main__":
    main()
