"""Open a robot's scene in MuJoCo's interactive viewer, standing in a keyframe with its servos holding it.

    python -m sim3d.view --robot nao_like
    python -m sim3d.view --robot cycloid_like --step-height-mm 10

Needs a display (X11 or Wayland); without one it prints one line and exits with status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from sim3d.robot.specs import ROBOTS


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from sim3d.cli import OneLineErrorParser

    ap = OneLineErrorParser(
        prog="python -m sim3d.view",
        description="Show a robot model in mujoco.viewer, simulated in real time with its servos holding the "
        "keyframe posture (robot-agnostic: the same code runs both models).",
    )
    ap.add_argument("--robot", default="nao_like", choices=sorted(ROBOTS), help="which model (default nao_like)")
    ap.add_argument("--keyframe", default="home", help="keyframe to start from (default home)")
    ap.add_argument("--step-height-mm", type=float, default=0.0,
                    help="add a step (sim3d.robot.physics.step_box, STEP_LENGTH_M long) of this height, its near edge "
                         "at world x = 0.15 m (default 0: none)")
    ap.add_argument("--paused", action="store_true", help="show the posture without simulating")
    args = ap.parse_args(argv)
    if args.step_height_mm < 0:
        ap.error(f"--step-height-mm must be >= 0, got {args.step_height_mm}")
    return args


def has_display() -> bool:
    """True if GLFW can open a window system here (the viewer itself would exit the process if it cannot)."""
    if sys.platform not in ("darwin", "win32") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False
    import warnings

    import glfw

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ok = bool(glfw.init())
    if ok:
        glfw.terminate()
    return ok


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not has_display():
        print("error: no usable display (DISPLAY/WAYLAND_DISPLAY): mujoco.viewer cannot open here", file=sys.stderr)
        return 2
    import mujoco.viewer

    from sim3d.robot.physics import Physics, step_box

    obstacles = [step_box(args.step_height_mm / 1000.0, 0.15)] if args.step_height_mm > 0 else []
    phys = Physics(args.robot, obstacles=obstacles)
    try:
        phys.reset(args.keyframe)
    except KeyError as e:
        print(f"error: {e.args[0]}", file=sys.stderr)
        return 2
    try:
        viewer = mujoco.viewer.launch_passive(phys.model, phys.data)
    except Exception as e:  # noqa: BLE001 - GLFW / GL initialisation failures: one line, no traceback
        print(f"error: cannot open the MuJoCo viewer: {e}", file=sys.stderr)
        return 2
    with viewer:
        while viewer.is_running():
            t0 = time.perf_counter()
            if not args.paused:
                phys.tick()
            viewer.sync()
            time.sleep(max(0.0, phys.spec.control_dt_s - (time.perf_counter() - t0)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
