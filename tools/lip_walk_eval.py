"""Walking in the LIP: the speed each goal's policy settles to, from rest, ours vs the 2011 table.

    python tools/lip_walk_eval.py [--n 50] [--seed 0]

Each robot's LIP at its own foot; shipped tables (ankle-only and ankle + foot) and the rUNSWift 2014
controller.rl (ankle-only, w = x). Runs start at rest at a random phase and last 3 s; the speed is the mean x-dot
over 1-3 s (lipctl.evaluate.walk_speed). Our walk goals target lipctl.mdp.DEFAULT_WALK_SPEED_MM_S.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from lipctl.evaluate import walk_speed
from lipctl.mdp import GOALS
from lipctl.params import RL_PATH, RL_SOURCE, RL_TABLE_HELP, ROBOT_PRESETS, robot_preset
from lipctl.policy import PolicyError, shipped_policy
from lipctl.rl2011 import load_rl


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, nonnegative_int, positive_int

    ap = OneLineErrorParser(prog="lip_walk_eval", description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=positive_int, default=50, help="runs per cell (default 50)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--rl-table", type=Path, default=None, metavar="PATH", help=RL_TABLE_HELP)
    args = ap.parse_args(argv)
    try:  # the 2011 table lives beside the checkout (../shared/reference), or --rl-table
        rl = {goal: load_rl(RL_PATH if args.rl_table is None else args.rl_table, goal) for goal in GOALS}
    except PolicyError as err:
        ap.error(f"{err} (the 2011 table, from {RL_SOURCE}: --rl-table PATH)")
    print("| robot | goal | 2011 table | ours ankle-only | ours ankle+foot |\n|---|---|---|---|---|")
    for robot in sorted(ROBOT_PRESETS):
        params = robot_preset(robot)
        for goal in GOALS:
            cells = []
            for pol in (rl[goal], shipped_policy(robot, goal, True), shipped_policy(robot, goal, False)):
                ok, v, sd = walk_speed(pol, params, args.n, np.random.default_rng(args.seed))
                cells.append(f"{v:+.0f} +- {sd:.0f} mm/s ({ok:.0%} up)")
            print(f"| {robot} | {goal} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
