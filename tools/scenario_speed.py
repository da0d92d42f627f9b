"""The speed the robot actually walks at in the scenarios, beside the command and the gait's own calibration.

    python -m tools.scenario_speed                          # both robots, off and on, +100 mm/s, 3 seeds
    python -m tools.scenario_speed --variants --controllers off

Every scenario runs the gait inside sim3d.control.ControlLoop: the swing foot lands in the ground frame, at the
estimated x plus the w rule's w from the support foot (ControlLoop's swing_frame 'ground', w_rule_x 'estimate').
The gait's speed scales (sim3d.control.gait.GAIT_PRESETS, `python -m tools.walk_table --calibrate`) are measured
on that loop with the controller off (sim3d.control.controller.open_loop; until commit 0d05d8b on the gait alone,
and the scenarios then walked at 76 / 52 mm/s of 100). This tool walks sim3d.scenario's base scenario (flat
ground, the commanded --speeds, one episode per seed) and prints the CoM's ground speed between --from-s and --to-s
(MuJoCo's truth, after the start ramp), and the gait alone (sim3d.walk_check.run_walk(gait_only=True): the
plan's x for w, the swing foot in the torso frame) at the same command for comparison (--to-s long; its own
measure, the CoM's mean speed over the run's second half).
--variants also runs the open loop (controller off) with each of ControlLoop's swing frames and w rules
('torso' / 'ground' x 'gait' / 'estimate').

Prints the command, the commit and the versions first.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

PROG = "scenario_speed"
DEFAULT_SPEEDS = "100"
DEFAULT_SEEDS = 3
FROM_S, TO_S = 3.0, 8.0  # after the gait's start ramp and the speed's slew


def com_speed_mm_s(robot: str, controller: str, speed_mm_s: float, seed: int, from_s: float, to_s: float,
                   swing_frame: str | None = None, w_rule_x: str | None = None,
                   allow_mismatch: bool = False) -> tuple[float, bool]:
    """The CoM's ground speed (mm/s, world x, MuJoCo's truth) between from_s and to_s of one flat-ground episode of
    sim3d.scenario's base scenario, and whether it fell (NaN speed then); swing_frame / w_rule_x: ControlLoop's
    (None: as every scenario runs it)."""
    from sim3d.scenario import ControllerChoice, Scenario, make_walker

    scenario = Scenario(duration_s=to_s, speed_mm_s=speed_mm_s)
    walker = make_walker(scenario, robot, ControllerChoice.parse(controller, allow_mismatch=allow_mismatch), seed)
    if swing_frame is not None:
        walker.loop.swing_frame = swing_frame
    if w_rule_x is not None:
        walker.loop.w_rule_x = w_rule_x
    x_from_m = float("nan")
    dt_s = walker.spec.control_dt_s
    for k in range(int(round(to_s / dt_s))):
        scenario.before_tick(walker, k)
        if walker.tick():
            return float("nan"), True
        if abs(walker.phys.time_s - from_s) < 0.5 * dt_s:
            x_from_m = float(walker.phys.truth.com_m()[0])
    x_to_m = float(walker.phys.truth.com_m()[0])
    return 1e3 * (x_to_m - x_from_m) / (walker.phys.time_s - from_s), False


def _job(args: tuple) -> tuple:
    key, robot, controller, speed, seed, from_s, to_s, frame, rule, allow = args
    return key, com_speed_mm_s(robot, controller, speed, seed, from_s, to_s, frame, rule, allow)


def _walk_check_job(args: tuple) -> tuple:
    from sim3d.walk_check import run_walk

    key, robot, speed, seed, seconds = args
    mode = "forward" if speed > 0 else "backward"
    r = run_walk(robot, mode, seconds, seed, speed_mm_s=abs(speed), gait_only=True)
    return key, (float(r.speed_mm_s), bool(r.fell))


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from sim3d.cli import OneLineErrorParser, fail, positive_int, values_may_be_negative, worker_count
    from sim3d.control.controller import ControlLoop
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="both", help=f"{', '.join(ROBOTS)} or both (default both)")
    ap.add_argument("--controllers", default="off,on", help="comma-separated --controller values (default off,on)")
    ap.add_argument("--speeds", default=DEFAULT_SPEEDS, metavar="MM_S,...",
                    help=f"walk commands, mm/s, non-zero (default {DEFAULT_SPEEDS})")
    ap.add_argument("--seeds", type=positive_int, default=DEFAULT_SEEDS, help=f"seeds 0..N-1 (default {DEFAULT_SEEDS})")
    ap.add_argument("--from-s", type=float, default=FROM_S, help=f"start of the measured span, s (default {FROM_S:g})")
    ap.add_argument("--to-s", type=float, default=TO_S, help=f"its end, s (default {TO_S:g})")
    ap.add_argument("--variants", action="store_true",
                    help="also the open loop with each of ControlLoop's swing frames and w rules")
    ap.add_argument("--allow-mismatch", action="store_true",
                    help="run tables whose LIP does not fit the robot (e.g. paper), as the scenario CLIs' flag")
    ap.add_argument("--workers", type=worker_count, default=1, help="worker processes (default 1)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(values_may_be_negative(sys.argv[1:] if argv is None else argv, {"--speeds"}))
    robots = list(ROBOTS) if args.robots == "both" else [args.robots]
    if any(r not in ROBOTS for r in robots):
        fail(PROG, f"unknown robot {args.robots!r}; valid: {', '.join(ROBOTS)}, both")
    try:
        speeds = [float(v) for v in args.speeds.split(",") if v.strip()]
    except ValueError:
        fail(PROG, f"--speeds must be a comma list of numbers, got {args.speeds!r}")
    if not speeds or any(not (np.isfinite(v) and v != 0.0 and abs(v) <= 300.0) for v in speeds):
        fail(PROG, f"--speeds must be non-zero and within +-300 mm/s, got {args.speeds!r}")
    if not (np.isfinite(args.from_s) and np.isfinite(args.to_s) and 1.0 <= args.from_s < args.to_s <= 120.0):
        fail(PROG, f"--from-s and --to-s must satisfy 1 <= from < to <= 120 s, got {args.from_s:g}, {args.to_s:g}")
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if not controllers:
        fail(PROG, "--controllers needs at least one controller")
    try:
        for c in controllers:
            for robot in robots:
                load_policies(ControllerChoice.parse(c, allow_mismatch=args.allow_mismatch), robot)
    except UserError as err:
        fail(PROG, str(err))
    from sim3d.experiments.sweep import provenance, provenance_line

    rows = [(robot, c, v, None, None) for robot in robots for v in speeds for c in controllers]
    if args.variants:
        rows += [(robot, "off", v, frame, rule) for robot in robots for v in speeds
                 for frame in ControlLoop.SWING_FRAMES for rule in ControlLoop.W_RULE_X]
    jobs = [(i, robot, c, v, s, args.from_s, args.to_s, frame, rule, args.allow_mismatch)
            for i, (robot, c, v, frame, rule) in enumerate(rows) for s in range(args.seeds)]
    checks = [((robot, v), robot, v, s, args.to_s) for robot in robots for v in speeds for s in range(args.seeds)]
    got: dict = {}
    with ProcessPoolExecutor(args.workers) as ex:
        bar = tqdm(total=len(jobs) + len(checks), desc=PROG, unit="walk", disable=args.no_progress)
        for fn, batch in ((_job, jobs), (_walk_check_job, checks)):
            for key, result in ex.map(fn, batch):
                got.setdefault(key, []).append(result)
                bar.update()
        bar.close()
    prov = provenance()
    print("command: python -m tools.scenario_speed " + " ".join(sys.argv[1:] if argv is None else argv))
    print(provenance_line(prov))
    print(f"flat ground, {args.seeds} seeds; the CoM's ground speed from {args.from_s:g} to {args.to_s:g} s, mm/s "
          f"(mean, and the seeds' range; falls are left out)")
    print(f"{'robot':13s} {'command':>7s} {'walk':52s} {'speed':>7s} {'range':>15s} {'/ cmd':>6s} {'falls':>5s}")

    def line(robot: str, v: float, what: str, results: list) -> None:
        sp = np.array([r[0] for r in results if not r[1]])
        falls = sum(r[1] for r in results)
        if len(sp):
            print(f"{robot:13s} {v:+7.0f} {what:52s} {sp.mean():+7.1f} {sp.min():+7.1f}..{sp.max():+6.1f} "
                  f"{sp.mean() / v:6.2f} {falls:5d}")
        else:
            print(f"{robot:13s} {v:+7.0f} {what:52s} {'-':>7s} {'-':>15s} {'-':>6s} {falls:5d}")

    for robot in robots:
        for v in speeds:
            line(robot, v, "the gait alone (walk_check gait_only)", got[(robot, v)])
            for i, (r, c, vv, frame, rule) in enumerate(rows):
                if r == robot and vv == v:
                    what = (f"scenario, controller {c}" if frame is None else
                            f"open loop, swing frame {frame}, w rule {rule}")
                    line(robot, v, what, got[i])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
