"""Which part of the identified LIP makes its tables fall more often on steps than the paper-LIP ones (issue 21).

    python -m tools.lip_counterfactual --robot nao_like --heights 12:14:2 --trials 50 --workers 2 --out DIR

Trains, like the shipped tables (Watkins Q(lambda), 100,000 trials, seed 0; ankle-only, or ankle + foot with
--foot-placement at 8,000,000), one table per LIP variant for --goal:
    identified     the shipped identified LIP (lipctl/policies/identified_lip/<robot>.json)
    identified-h / -pivots / -timing / -w-ratio / -xdot-ratio
                   the same with ONE part set back to the robot's paper preset (lipctl.params.robot_preset):
                   h; the pivots (+-foot/2); the period, exchange and swing window; the ankle-only w = x / r;
                   x-dot kept at the exchange
    paper-h        the paper preset with only h identified
    paper          the paper preset
    probe          (with --probe-json FILE, a sim3d.identify output) the identified LIP with its pivots at the
                   probe walks' mean CoP under c = -1 / 0 / +1 (the ankle's authority)
then runs them all in one sim3d.fall_curve sweep (the step trials of `python -m sim3d.step_obstacle`, the same
seeds for every table: common random numbers, --allow-mismatch since most variants do not match the robot) into
DIR/sweep, and prints the falls per variant and height, and each variant against 'identified' trial by trial
(McNemar's exact test on the trials only one of the two fell in). The tables are in DIR/tables; --report-only
prints the report of an earlier run again.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from lipctl.train import FOOT_TRIALS, PAPER_TRIALS

PROG = "lip_counterfactual"
TRIALS = {True: PAPER_TRIALS, False: FOOT_TRIALS}  # the shipped tables' (tools.train_all): ankle-only, ankle + foot
SEED = 0


def variants(robot: str, probe_json: Path | None) -> dict:
    """name -> LipParams (see the module docstring)."""
    from lipctl.identified import read_lip_file, shipped_lip_path
    from lipctl.params import robot_preset

    ident = read_lip_file(shipped_lip_path(robot), robot).params
    paper = robot_preset(robot)
    back = dataclasses.replace
    out = {
        "identified": ident,
        "identified-h": back(ident, h_mm=paper.h_mm),
        "identified-pivots": back(ident, pivots_given_mm=None, foot_mm=paper.foot_mm),
        "identified-timing": back(ident, period_ms=paper.period_ms, exchange_ms=None, swing_window_ms=None),
        "identified-w-ratio": back(ident, ankle_w_ratio=1.0),
        "identified-xdot-ratio": back(ident, exchange_xdot_ratio=1.0),
        "paper-h": back(paper, h_mm=ident.h_mm),
        "paper": paper,
    }
    if probe_json is not None:
        under = json.loads(probe_json.read_text())["fitted"]["probe_cop_under_c_mm"]
        heel, toe = float(under["-1"]["mean"]), float(under["1"]["mean"])
        out["probe"] = back(ident, pivots_given_mm=(heel, 0.0 if heel < 0.0 < toe else float(under["0"]["mean"]),
                                                    toe), foot_mm=toe - heel)
    return out


def report(out: Path, names: list[str], args: argparse.Namespace) -> None:
    """Falls per variant and height from DIR/sweep/trials.csv, and each variant against 'identified' trial by trial
    (tools.paired_falls: the trials only one of the two fell in, McNemar's exact test on them)."""
    from tools.paired_falls import mcnemar, read_falls

    by_stem = {Path(k.removesuffix("+foot")).stem: v for k, v in read_falls(out / "sweep" / "trials.csv").items()}
    fell = {n: by_stem.get(n, {}) for n in names}
    levels = sorted({lv for n in names for lv, _ in fell[n]}, key=float)
    print(f"\nfalls of {args.trials} a height ({args.robot}, {args.goal} tables, "
          f"{'ankle + foot' if args.foot_placement else 'ankle-only'}); against 'identified' on the same trials:")
    print(f"{'variant':<24}" + "".join(f"{float(lv):>7g} mm" for lv in levels)
          + "    total   only identified fell / only this one / McNemar exact p")
    for n in names:
        counts = [sum(f for (lv, _), f in fell[n].items() if lv == level) for level in levels]
        line = f"{n:<24}" + "".join(f"{c:>10d}" for c in counts) + f"{sum(counts):>9d}"
        if n != "identified" and fell.get("identified"):
            b, c, p = mcnemar(fell["identified"], fell[n])
            line += f"   {b:>4d} / {c:>4d} / {p:.3f}"
        print(line)


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, fail, make_writable_dir, positive_int, worker_count
    from sim3d.robot.specs import ROBOTS

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", choices=ROBOTS)
    ap.add_argument("--goal", default="forward", choices=("balance", "forward", "backward"),
                    help="the tables' goal (default forward: the step trials walk forward)")
    ap.add_argument("--foot-placement", action="store_true", help="ankle + foot tables (default ankle-only)")
    ap.add_argument("--heights", default="12:14:2", metavar="A:B:STEP", help="step heights, mm (default 12:14:2)")
    ap.add_argument("--trials", type=positive_int, default=50, help="trials a height and table (default 50)")
    ap.add_argument("--probe-json", type=Path, default=None, metavar="FILE",
                    help="a sim3d.identify output: adds the 'probe' variant from its probe walks")
    ap.add_argument("--workers", type=worker_count, default=1)
    ap.add_argument("--out", type=Path, required=True, metavar="DIR")
    ap.add_argument("--report-only", action="store_true", help="print the report of an earlier run in DIR")
    args = ap.parse_args(argv)
    from sim3d.fall_curve import check_levels, parse_range, scenario_class
    from sim3d.scenario import UserError

    try:  # the heights before any training
        check_levels("step_obstacle", parse_range(args.heights, "--heights"),
                     scenario_class("step_obstacle").duration_s)
    except (ValueError, UserError) as e:
        fail(PROG, str(e))
    try:
        lips = variants(args.robot, args.probe_json)
    except (OSError, ValueError, KeyError) as e:
        fail(PROG, f"--probe-json {args.probe_json}: cannot read the probe's pivots ({e})")
    if args.report_only:
        if not (args.out / "sweep" / "trials.csv").is_file():
            fail(PROG, f"--report-only: no earlier run in {args.out} ({args.out / 'sweep' / 'trials.csv'} is missing)")
        report(args.out, list(lips), args)
        return 0
    make_writable_dir(PROG, args.out)

    from lipctl.mdp import RewardSpec
    from lipctl.policy import Policy
    from lipctl.qlearning import train
    from sim3d import fall_curve

    ankle_only = not args.foot_placement
    tables = args.out / "tables"
    tables.mkdir(exist_ok=True)
    paths = []
    for name, lip in lips.items():
        spec = RewardSpec.for_lip(args.goal, lip)
        res = train(lip, spec, ankle_only, TRIALS[ankle_only], SEED)
        path = tables / f"{name}.npz"
        Policy.from_training(res, args.robot, spec, lip, f"tools.lip_counterfactual {name}").save(path)
        paths.append(path)
        print(f"trained {name}: final reward per step {res.final_reward_per_step:.1f}", flush=True)
    controllers = ",".join(str(p) + ("+foot" if args.foot_placement else "") for p in paths)
    rc = fall_curve.main(["--robot", args.robot, "--heights", args.heights, "--trials", str(args.trials),
                          "--controller", controllers, "--allow-mismatch", "--workers", str(args.workers),
                          "--out", str(args.out / "sweep"), "--no-progress"])
    if rc:
        return rc
    report(args.out, list(lips), args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
