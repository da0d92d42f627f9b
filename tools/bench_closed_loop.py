"""Benchmark: the closed-loop trial's physics steps per second beside bare mj_step, and with rerun logging on.

All three are measured in one run on the same robot and scene:
  bare       mujoco.mj_step(model, data, nstep=N) from `home`, constant home targets (no Python in the loop)
  closed     sim3d.scenario.run_episode of the step_obstacle scenario (8 mm step) with the controller on:
             sensors -> observer (Pinocchio) -> Kalman filter -> policy -> gait IK -> servos, 100 Hz
  logged     the same episode with a rerun recording written to a temporary .rrd file

The closed loop stops early if the robot falls, so the speeds are per simulated physics step, not per episode.
Prints steps/s and the ratios closed/bare and logged/closed (cost of logging).

    python tools/bench_closed_loop.py --robot nao_like --seconds 8 --repeat 3
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import mujoco


def bare_steps_per_s(robot: str, seconds: float) -> float:
    from sim3d.physics import Physics

    phys = Physics(robot)
    phys.reset("home")
    phys.data.ctrl[:] = phys.model.key(phys.spec.home_keyframe).ctrl
    n = int(round(seconds / phys.model.opt.timestep))
    t0 = time.perf_counter()
    mujoco.mj_step(phys.model, phys.data, nstep=n)
    return n / (time.perf_counter() - t0)


def episode_steps_per_s(robot: str, seconds: float, rrd: Path | None) -> tuple[float, bool]:
    from sim3d import log as slog
    from sim3d.scenario import ControllerChoice, run_episode
    from sim3d.step_obstacle import StepObstacle

    log = slog.RunLog.open(rrd=rrd) if rrd is not None else None
    t0 = time.perf_counter()
    res = run_episode(StepObstacle(height_mm=8.0, duration_s=seconds), robot, ControllerChoice("on"), seed=0,
                      log=log)
    wall = time.perf_counter() - t0
    steps = res.duration_s / 1e-3
    return steps / wall, res.fell


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like")
    ap.add_argument("--seconds", type=float, default=8.0, help="simulated seconds per measurement (default 8)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions; the best of each is reported (default 3)")
    args = ap.parse_args(argv)
    if args.seconds <= 0 or args.repeat < 1:
        print("bench_closed_loop: error: --seconds must be > 0 and --repeat >= 1", file=sys.stderr)
        return 2
    bare, closed, logged = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            bare.append(bare_steps_per_s(args.robot, args.seconds))
            c, fell = episode_steps_per_s(args.robot, args.seconds, None)
            closed.append(c)
            lg, _ = episode_steps_per_s(args.robot, args.seconds, Path(tmp) / f"bench{i}.rrd")
            logged.append(lg)
    b, c, lg = max(bare), max(closed), max(logged)
    print(f"robot {args.robot}, {args.seconds:g} s simulated per run, best of {args.repeat} "
          f"(episode {'fell' if fell else 'survived'})")
    print(f"  bare mj_step          {b:9.0f} physics steps/s  (real-time factor {b * 1e-3:5.1f})")
    print(f"  closed loop           {c:9.0f} physics steps/s  (real-time factor {c * 1e-3:5.1f})")
    print(f"  closed loop + rerun   {lg:9.0f} physics steps/s  (real-time factor {lg * 1e-3:5.1f})")
    print(f"  closed / bare = {c / b:.2f}  (target >= 0.8);  logging cost = {c / lg:.2f}x  (target <= 1.5x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
