"""Walking into a low bar (the paper's section VI: "a robot with the controller active can survive walking into an
object such as a chair or low bar, but fall over otherwise").

The robot walks forward with the forward policy into a rigid horizontal bar (20 x 20 mm section, 600 mm wide) across
its path at --height mm above the floor (default: the robot's hip height in `home`; there the first part to meet
it is a hand on the Nao-like, a forearm on the Cycloid-like: the arms hang ahead of the hips). The bar stops the
body while the gait keeps stepping. Touching the bar is not a fall; falling over is (sim3d.robot.fall: a body on the
floor, torso tilt > 45 deg, or a collapsed torso height).

The bar's near face lies --distance mm ahead of the robot's foremost colliding point at the bar's height in `home`
(default: seeded U(60, 110) mm). Reported: the outcome - stayed_up (it touched the bar and did not fall: pushed
back and still up at the end), no_contact (it never reached the bar and did not fall) or fell, and for a fall
`fall_where`: at_bar (touching it at the fall), after_bar (it had touched it before) or elsewhere (never touched) -
the first contact time with the bar and the body part that touched it. `sim3d.fall_curve --scenario low_bar` sweeps
the bar height.

Examples:
    python -m sim3d.low_bar
    python -m sim3d.low_bar --controller off --height 150 --json
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from sim3d import cli
from sim3d.robot.fall import FallConfig
from sim3d.robot.physics import Box, Physics
from sim3d.scenario import OBSTACLE_DISTANCE_DEFAULT_HELP, UserError, WalkIntoBox

BAR_HALF_M = (0.01, 0.3, 0.01)  # half extents: x (thickness), y (width), z
MIN_BAR_HEIGHT_MM, MAX_BAR_HEIGHT_MM = 20.0, 1000.0  # --height's range (the bar's centre above the floor)
OUTCOMES = ("stayed_up", "no_contact", "fell")


def _geom_extent_m(m: mujoco.MjModel, d: mujoco.MjData, g: int, axis: int) -> tuple[float, float]:
    """(lowest, highest) world coordinate along `axis` (0 = x, 2 = z) of geom g: exact for spheres, capsules and
    boxes, else its rotated local AABB's."""
    pos, rot, size = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
    kind = m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = size[0]
        centre = pos[axis]
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # segment of half-length size[1] along the local z, radius size[0]
        half = abs(rot[axis, 2]) * size[1] + size[0]
        centre = pos[axis]
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        half = np.abs(rot[axis]) @ size[:3]
        centre = pos[axis]
    else:
        box_centre, box_half = m.geom_aabb[g][:3], m.geom_aabb[g][3:]
        half = np.abs(rot[axis]) @ box_half
        centre = pos[axis] + rot[axis] @ box_centre
    return float(centre - half), float(centre + half)


@functools.cache  # a property of the model in `home`: once per robot, bar height and process
def foremost_x_m(robot: str, z_low_m: float = -math.inf, z_high_m: float = math.inf) -> float:
    """World x of the robot's foremost colliding point in `home` among the geoms that reach into the heights
    [z_low_m, z_high_m] (a bar's; all of them if none does), m. Geoms that cannot touch the bar, such as visual-only
    soles and shells, do not count."""
    phys = Physics(robot)
    m, d = phys.model, phys.data
    colliding = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and (m.geom_contype[g] or m.geom_conaffinity[g])]
    at_height = [g for g in colliding if _geom_extent_m(m, d, g, 2)[1] >= z_low_m
                 and _geom_extent_m(m, d, g, 2)[0] <= z_high_m]
    return max(_geom_extent_m(m, d, g, 0)[1] for g in (at_height or colliding))


@dataclass
class LowBar(WalkIntoBox):
    """distance_mm: the bar's near face ahead of the robot's foremost point at the start."""

    name = "low_bar"
    approach = "into the bar"
    obstacle = "bar"
    outcomes = OUTCOMES
    height_mm: float | None = None  # bar centre above the floor; None = the robot's hip height in home

    def validate(self) -> None:
        super().validate()
        if self.height_mm is not None and not (math.isfinite(self.height_mm)
                                               and MIN_BAR_HEIGHT_MM <= self.height_mm <= MAX_BAR_HEIGHT_MM):
            raise UserError(f"--height must be in [{MIN_BAR_HEIGHT_MM:g}, {MAX_BAR_HEIGHT_MM:g}] mm, "
                            f"got {self.height_mm:g}")

    def fall_config(self) -> FallConfig:
        return FallConfig(obstacle_contact_is_fall=False)

    def obstacles(self, spec, rng: np.random.Generator) -> tuple[Box, ...]:  # noqa: ANN001
        height_mm = self.height_mm if self.height_mm is not None else 1000.0 * spec.home_hip_height_m
        dist = self.distance_drawn_mm(rng)
        z_m = 1e-3 * height_mm
        face_x = foremost_x_m(spec.name, z_m - BAR_HALF_M[2], z_m + BAR_HALF_M[2]) + 1e-3 * dist
        bar = Box("bar", pos_m=(face_x + BAR_HALF_M[0], 0.0, z_m), half_size_m=BAR_HALF_M)
        return self.place(bar, bar_height_mm=float(height_mm), bar_distance_mm=float(dist))

    def outcome(self, walker) -> tuple[str, str | None]:  # noqa: ANN001 (sim3d.scenario.Walker)
        touched = self.extras["first_contact_s"] is not None
        if walker.fall.fallen:
            at_bar = bool(walker.bodies_touching(self._box.geom_name))
            return "fell", "at_bar" if at_bar else "after_bar" if touched else "elsewhere"
        return ("stayed_up" if touched else "no_contact"), None


def _summary(result) -> list[str]:  # noqa: ANN001
    e = result.extras
    where = f"bar at {e['bar_height_mm']:.0f} mm, {e['bar_distance_mm']:.0f} mm ahead"
    if e["first_contact_s"] is None:
        return [where, "the robot never reached the bar (walk longer: --duration)"]
    return [where, f"first contact at t = {e['first_contact_s']:.2f} s by {e['contact_body']}"]


def main(argv: list[str] | None = None) -> int:
    prog = "sim3d.low_bar"
    ap = cli.parser(prog, __doc__, default_duration_s=LowBar.duration_s,
                    default_speed_mm_s=LowBar.speed_mm_s)
    ap.add_argument("--height", type=float, default=None, metavar="MM",
                    help="bar centre above the floor in mm (default: the robot's hip height in home)")
    ap.add_argument("--distance", type=float, default=None, metavar="MM",
                    help=f"bar ahead of the robot's foremost point at the bar's height at the start, mm (default: "
                         f"{OBSTACLE_DISTANCE_DEFAULT_HELP})")
    args = ap.parse_args(argv)
    return cli.run_cli(prog, args, lambda: LowBar(height_mm=args.height, distance_mm=args.distance), _summary)


if __name__ == "__main__":
    raise SystemExit(main())
