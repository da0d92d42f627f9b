"""The step trials tools.ankle_swap and tools.speed_counterfactual run: those of `python -m sim3d.fall_curve
--heights` (the step_obstacle scenario, its default 8 s, trial k at height index i seeded
sim3d.fall_curve.trial_seed(seed, i, k)), with their flags and the checks made before anything runs."""

from __future__ import annotations

import argparse

DEFAULT_HEIGHTS = "12:14:2"
DEFAULT_TRIALS = 50


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """--robot, --heights, --trials and --seed."""
    from sim3d.cli import nonnegative_int, positive_int
    from sim3d.robot.specs import ROBOTS

    ap.add_argument("--robot", default="nao_like", choices=ROBOTS)
    ap.add_argument("--heights", default=DEFAULT_HEIGHTS, metavar="A:B:STEP",
                    help=f"step heights, mm (default {DEFAULT_HEIGHTS})")
    ap.add_argument("--trials", type=positive_int, default=DEFAULT_TRIALS,
                    help=f"trials a height (default {DEFAULT_TRIALS})")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="the sweep seed (default 0, sim3d.fall_curve's)")


def checked_heights(prog: str, args: argparse.Namespace) -> list[float]:
    """The heights (mm) of --heights, after sim3d.fall_curve's own checks of them and of the seed packing; else one
    line and exit 2."""
    from sim3d.cli import fail
    from sim3d.fall_curve import MAX_TRIALS, check_levels, parse_range
    from sim3d.scenario import UserError
    from sim3d.step_obstacle import StepObstacle

    if args.trials >= MAX_TRIALS:  # the seed packing of sim3d.fall_curve.trial_seed
        fail(prog, f"--trials must be below {MAX_TRIALS}, got {args.trials}")
    try:
        heights = parse_range(args.heights, "--heights")
        check_levels("step_obstacle", heights, StepObstacle.duration_s)
    except (UserError, ValueError) as err:
        fail(prog, str(err))
    return heights


def trials(heights: list[float], n: int, seed: int) -> list[tuple[int, int, float, int]]:
    """(height index i, trial k, height mm, episode seed) of every trial, sim3d.fall_curve's seeds."""
    from sim3d.fall_curve import trial_seed

    return [(i, k, h, trial_seed(seed, i, k)) for i, h in enumerate(heights) for k in range(n)]
