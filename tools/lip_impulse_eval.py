"""Impulse recovery in the LIP (section IV, Figs 4-5): which controllers keep the pendulum up after a push.

    python tools/lip_impulse_eval.py [--n 200] [--seed 0] [--big-trials 8000000]

For each robot's LIP (its h) at foot 40 mm and at the robot's own foot, each push dv in 100, 150, 200, 250 mm/s,
`--n` trials start upright at a random phase with x-dot = +-dv (lipctl.evaluate) and count those that stay in
Table I's range for 3 s. Controllers, all on the same start states per cell:
  none      c = 0 always, swing foot mirrors the support foot (w = x)
  2011      rUNSWift 2014 controller.rl, balance goal (ankle-only, w = x, its own grid, action 0 off it)
  ankle     our balance table, ankle-only   (robot's foot: the shipped table, 100,000 trials; 40 mm: trained here)
  foot      our balance table, ankle + foot placement (robot's foot: the shipped table, 8,000,000 trials; 40 mm:
            trained here)
  foot-big  ankle + foot trained with --big-trials trials (0 skips it; at the robot's foot the shipped table
            when --big-trials and --seed are its own, 8,000,000 and 0: training again gives the same table)
Tables trained here use --trials (default the paper's 100,000) and seed --seed. Also printed: the median time (ms)
from the push until x, x-dot (and w) are first all in the balance goal's bins, over the trials that survive
(Fig 5).

    python tools/lip_impulse_eval.py --identified [--n 400] [--seed 0]

instead takes each robot's identified LIP (lipctl/policies/identified_lip/<robot>.json, issue 21) and its shipped
identified balance tables, none / ankle / foot, at pushes of 100-350 mm/s (the 2011 table's period is not theirs).
Read the last two pushes with care: 300 mm/s is the end of Table I's x-dot range, so a trial survives it only if its
first action slows the pendulum (the failed ones last a median of 0 actions), and 350 mm/s starts outside it (in an
identified LIP only a support exchange in the first action, which scales x-dot down, saves one). They rank the
tables' first action in the range's edge cells, not how they recover (docs/notebook.md, 2026-12-24).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from lipctl.evaluate import impulse_table
from lipctl.identified import read_lip_file, shipped_lip_path
from lipctl.mdp import RewardSpec
from lipctl.params import RL_PATH, RL_SOURCE, RL_TABLE_HELP, ROBOT_PRESETS, robot_preset
from lipctl.policy import Policy, PolicyError, shipped_policy
from lipctl.qlearning import train
from lipctl.rl2011 import load_rl
from lipctl.train import FOOT_TRIALS, PAPER_TRIALS

PUSHES_MM_S = (100.0, 150.0, 200.0, 250.0)
IDENTIFIED_PUSHES_MM_S = (100.0, 150.0, 200.0, 250.0, 300.0, 350.0)  # the identified LIP survives harder pushes


def trained(robot: str, foot_mm: float, ankle_only: bool, trials: int, seed: int) -> Policy:
    params = robot_preset(robot).with_foot(foot_mm)
    spec = RewardSpec.for_goal("balance")
    res = train(params, spec, ankle_only, trials, seed)
    return Policy.from_training(res, robot, spec, params)


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, nonnegative_int, positive_int, training_trials

    ap = OneLineErrorParser(prog="lip_impulse_eval", description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=positive_int, default=200, help="trials per cell (default 200)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--rl-table", type=Path, default=None, metavar="PATH", help=RL_TABLE_HELP)
    ap.add_argument("--trials", type=training_trials, default=PAPER_TRIALS, help="training trials for the 40 mm tables")
    ap.add_argument("--big-trials", type=nonnegative_int, default=FOOT_TRIALS,
                    help="trials of the foot-big column (0: skip)")
    ap.add_argument("--identified", action="store_true",
                    help="each robot's identified LIP and its shipped identified tables (none, ankle, foot) instead")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    if args.identified:
        print(f"# impulse recovery in the identified LIPs: fraction of {args.n} trials in range for 3 s (seed "
              f"{args.seed}); median settle time ms in brackets")
        for robot in sorted(ROBOT_PRESETS):
            params = read_lip_file(shipped_lip_path(robot), robot).params
            ctrls = {"none": None, "ankle": shipped_policy(robot, "balance", True, lip="identified"),
                     "foot": shipped_policy(robot, "balance", False, lip="identified")}
            print(f"\n## {robot}: the identified LIP (h {params.h_mm:.1f} mm, pivots "
                  + " / ".join(f"{p:+.1f}" for p in params.pivot_mm) + " mm)")
            _print_table(ctrls, params, IDENTIFIED_PUSHES_MM_S, [args.seed, len(robot)], args.n)
        print(f"\n# total {time.perf_counter() - t_start:.0f} s")
        return 0
    try:
        rl = load_rl(RL_PATH if args.rl_table is None else args.rl_table, "balance")
    except PolicyError as err:  # the 2011 table lives beside the checkout (../shared/reference), or --rl-table
        ap.error(f"{err} (the 2011 table, from {RL_SOURCE}: --rl-table PATH)")
    print(f"# impulse recovery: fraction of {args.n} trials in range for 3 s (seed {args.seed}); "
          "median settle time ms in brackets")
    for robot in sorted(ROBOT_PRESETS):
        base = robot_preset(robot)
        for foot in (40.0, base.foot_mm):
            params = base.with_foot(foot)
            ctrls: dict[str, Policy | None] = {"none": None, "2011": rl}
            if foot == base.foot_mm:
                ctrls["ankle"] = shipped_policy(robot, "balance", True)
                ctrls["foot"] = shipped_policy(robot, "balance", False)
            else:
                ctrls["ankle"] = trained(robot, foot, True, args.trials, args.seed)
                ctrls["foot"] = trained(robot, foot, False, args.trials, args.seed)
            if args.big_trials > 0:
                shipped = ctrls["foot"]  # at the robot's foot: the shipped table, itself this training if it matches
                if foot == base.foot_mm and (shipped.meta.trials, shipped.meta.seed) == (args.big_trials, args.seed):
                    ctrls["foot-big"] = shipped
                else:
                    ctrls["foot-big"] = trained(robot, foot, False, args.big_trials, args.seed)
            print(f"\n## {robot}: h {params.h_mm:g} mm, foot {foot:g} mm")
            # the cells' streams (as measured for the README)
            _print_table(ctrls, params, PUSHES_MM_S, [args.seed, int(foot), len(robot)], args.n)
    print(f"\n# total {time.perf_counter() - t_start:.0f} s")
    return 0


def _print_table(ctrls: dict, params, pushes_mm_s: tuple[float, ...], seed_key: list[int], n: int  # noqa: ANN001
                 ) -> None:
    """One markdown table: survival (median settle ms) per push and controller; push j's start states from
    default_rng(seed_key[:-1] + [j, seed_key[-1]]), the same for every controller."""
    print("| push mm/s | " + " | ".join(ctrls) + " |")
    print("|---" * (len(ctrls) + 1) + "|")
    table = impulse_table(ctrls, params, pushes_mm_s, n,
                          lambda j, k=seed_key: np.random.default_rng([*k[:-1], j, k[-1]]))
    for dv in pushes_mm_s:
        cells = []
        for name in ctrls:
            cell = table[name][dv]
            med = "-" if cell["median_settle_ms"] is None else f"{cell['median_settle_ms']:.0f}"
            cells.append(f"{cell['survival']:.2f} ({med})")
        print(f"| {dv:g} | " + " | ".join(cells) + " |")
    sys.stdout.flush()


if __name__ == "__main__":
    sys.exit(main())
