"""The stalled robot's torso pitch at a step's riser, per controller: one trial each, tick by tick (issue 22).

    python -m tools.stall_pitch [--robot nao_like] [--height 14] [--seed 70003] [--controllers off,gyro,on]

Prints, for the ticks after the first contact with the step: MuJoCo's true torso pitch (mean, spread, extremes;
+ nose down), the sensed gyro pitch rate's RMS and the ankle offset the loop added (its RMS), and whether and when
the robot fell. Ground truth is read here for the report only; the controllers never see it.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from sim3d.cli import OneLineErrorParser, fail, nonnegative_int, positive_float
from sim3d.scenario import ControllerChoice, UserError, make_walker
from sim3d.step_obstacle import StepObstacle

PROG = "stall_pitch"


def torso_pitch_rad(walker) -> float:  # noqa: ANN001 (sim3d.scenario.Walker)
    """The torso's true pitch about the world's y (+ nose down), from its rotation matrix."""
    m = walker.phys.data.xmat[walker.phys.model.body(walker.spec.torso_body).id].reshape(3, 3)
    return math.asin(max(-1.0, min(1.0, -m[2, 0])))


def run(robot: str, height_mm: float, seed: int, controller: str, duration_s: float) -> str:
    sc = StepObstacle(height_mm=height_mm, duration_s=duration_s)
    sc.validate()
    walker = make_walker(sc, robot, ControllerChoice.parse(controller, allow_mismatch=True), seed=seed)
    pitch, rate, offset, times = [], [], [], []
    fell_at = None
    for k in range(int(round(duration_s / walker.spec.control_dt_s))):
        sc.before_tick(walker, k)
        fell = walker.tick()
        sc.after_tick(walker, k)
        pitch.append(torso_pitch_rad(walker))
        rate.append(float(walker.loop.last_readings.imu_gyro_rad_s[1]))
        offset.append(walker.last.ankle_offset_rad)
        times.append(walker.time_s)
        if fell:
            fell_at = walker.time_s
            break
    first = sc.extras.get("first_contact_s")
    if first is None:
        return f"{controller:10s} never touched the step"
    sel = np.array(times) >= first
    p, g, o = (np.degrees(np.array(pitch)[sel]), np.array(rate)[sel], np.degrees(np.array(offset)[sel]))
    fell = "no fall" if fell_at is None else f"fell at {fell_at:.2f} s"
    rms_rate, rms_offset = np.sqrt(np.mean(g ** 2)), np.sqrt(np.mean(o ** 2))
    return (f"{controller:10s} {fell:16s} first contact {first:.2f} s; then torso pitch {p.mean():+.1f} deg "
            f"(std {p.std():.1f}, {p.min():+.1f} .. {p.max():+.1f}), gyro pitch rate RMS {rms_rate:.2f} rad/s, "
            f"ankle offset RMS {rms_offset:.2f} deg")


def main(argv: list[str] | None = None) -> int:
    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like")
    ap.add_argument("--height", type=positive_float, default=14.0, help="step height, mm (default 14)")
    ap.add_argument("--seed", type=nonnegative_int, default=70003, help="episode seed (default 70003: a Fig 10 seed)")
    ap.add_argument("--controllers", default="off,gyro,on", help="comma list (default off,gyro,on)")
    ap.add_argument("--duration", type=positive_float, default=8.0, help="simulated seconds (default 8)")
    args = ap.parse_args(argv)
    try:
        lines = [run(args.robot, args.height, args.seed, c.strip(), args.duration)
                 for c in args.controllers.split(",") if c.strip()]
    except (UserError, KeyError) as err:
        fail(PROG, err.args[0] if err.args else str(err))
    print(f"{args.robot}, {args.height:g} mm step, seed {args.seed}:")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
