"""Stepping on an obstacle (the paper's section VI experiment).

The robot walks forward with the forward policy (or open loop with --controller off) and meets a rigid step of
--height mm placed across its path; it steps onto it with its toe, which pushes it backward. The run reports
whether it survived or fell, when it fell, the largest torso tilt, and whether the controller was on.

The step is a platform 400 mm long and 600 mm wide (both feet step up onto it) added to the scene through MjSpec.
Its near edge lies --distance mm ahead of the leading toe at the start; by default that distance is drawn from
U(60, 110) mm with the episode's seed, which spreads the gait phase at which the toe meets the edge over about two
steps. Reported: the time of the first contact with the step and the body that made it (contacts are looked for
once per 10 ms control tick), and the walk-cycle time t at that tick (the estimator's t, the policy's input).
Any robot part but a foot touching the step counts as a fall (sim3d.fall), as on the floor: on a step higher than
a shin's lowest point in `home` (35 mm Nao-like, 32 mm Cycloid-like) that includes a shin stopped by the riser.

Examples:
    python -m sim3d.step_obstacle --height 8
    python -m sim3d.step_obstacle --height 12 --controller off --seed 3 --json
    python -m sim3d.step_obstacle --height 8 --rrd step8.rrd     # then: rerun step8.rrd
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sim3d import cli
from sim3d.physics import Box, Physics, step_box
from sim3d.scenario import OBSTACLE_DISTANCE_DEFAULT_HELP, UserError, Walker, WalkIntoBox

MAX_HEIGHT_MM = 100.0  # above this the "step" is a wall for robots of this size


@functools.cache  # a property of the model in `home`: once per robot and process
def leading_toe_x_m(robot: str) -> float:
    """World x of the foremost point of either foot's support rectangle in `home` (m)."""
    phys = Physics(robot)
    spec = phys.spec
    xs = []
    for side in ("l", "r"):
        centre = np.asarray(spec.foot_centre_m(side)) + np.array([0.5 * spec.foot_length_m, 0.0, 0.0])
        xs.append(float((phys.truth.foot_pos_m(side) + phys.truth.foot_rot(side) @ centre)[0]))
    return max(xs)


@dataclass
class StepObstacle(WalkIntoBox):
    """distance_mm: the step's near edge ahead of the leading toe at the start."""

    name = "step_obstacle"
    approach = "onto the step"
    height_mm: float = 8.0

    def validate(self) -> None:
        super().validate()
        if not (math.isfinite(self.height_mm) and 0 <= self.height_mm <= MAX_HEIGHT_MM):
            raise UserError(f"--height must be in [0, {MAX_HEIGHT_MM:g}] mm (0 = flat ground), got {self.height_mm:g}")

    def obstacles(self, spec, rng: np.random.Generator) -> tuple[Box, ...]:  # noqa: ANN001
        dist = self.distance_drawn_mm(rng)
        edge_x = leading_toe_x_m(spec.name) + 1e-3 * dist
        # height 0: the flat-ground baseline of a sweep, no step at all
        box = None if self.height_mm == 0 else step_box(1e-3 * self.height_mm, edge_x)
        return self.place(box, height_mm=float(self.height_mm), edge_distance_mm=float(dist), edge_x_m=edge_x,
                          contact_phase_ms=None)

    def contact_extras(self, walker: Walker) -> dict[str, float]:
        return {"contact_phase_ms": walker.last.t_ms}


def _summary(result) -> list[str]:  # noqa: ANN001
    e = result.extras
    lines = [f"step {e['height_mm']:g} mm, near edge {e['edge_distance_mm']:.0f} mm ahead of the leading toe"]
    if e["first_contact_s"] is None:
        lines.append("the robot never touched the step (walk longer: --duration)")
    else:
        lines.append(f"first contact with the step at t = {e['first_contact_s']:.2f} s by {e['contact_body']} "
                     f"(walk-cycle time t = {e['contact_phase_ms']:.0f} ms)")
    return lines


def main(argv: list[str] | None = None) -> int:
    prog = "sim3d.step_obstacle"
    ap = cli.parser(prog, __doc__, default_duration_s=StepObstacle.duration_s,
                    default_speed_mm_s=StepObstacle.speed_mm_s)
    ap.add_argument("--height", type=float, required=True, metavar="MM",
                    help=f"step height in mm, [0, {MAX_HEIGHT_MM:g}] (0 = flat ground)")
    ap.add_argument("--distance", type=float, default=None, metavar="MM",
                    help=f"near edge of the step ahead of the leading toe at the start, mm "
                         f"(default: {OBSTACLE_DISTANCE_DEFAULT_HELP})")
    args = ap.parse_args(argv)
    return cli.run_cli(prog, args, lambda: StepObstacle(height_mm=args.height, distance_mm=args.distance), _summary)


if __name__ == "__main__":
    raise SystemExit(main())
