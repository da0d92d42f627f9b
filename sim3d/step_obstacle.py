"""Stepping on an obstacle (the paper's section VI experiment).

The robot walks forward with the forward policy (or open loop with --controller off) and meets a rigid step of
--height mm placed across its path; it steps onto it with its toe, which pushes it backward. The run reports what
happened (`outcome`), when it fell if it did, the largest torso tilt, and whether the controller was on.

The step is a platform added to the scene through MjSpec, longer than any walk of the run's --duration at its
--speed (sim3d.robot.physics.platform_length_m: twice the commanded distance + 0.5 m) and as wide on either side of the
path, so that nothing steps down again, off its far end or its sides; --step-length MM makes it a plank of that
length and 600 mm wide instead (up and down again, a separate case). Its near edge lies --distance mm ahead of the
leading toe at the start; by default that distance is drawn from U(60, 110) mm with the episode's seed, which
spreads the gait phase at which the toe meets the edge over about two steps.

Outcome, from ground truth (the soles' corners, sim3d.robot.physics.Physics.sole_corners_m; never what the robot
senses):
    climbed   both feet on top of the step at once (every corner of both soles over its top) and no fall to the end
              of the run (so still up 2 s later, or at the end); on flat ground (--height 0): both feet past the line
              where the edge would be
    stalled   no fall, never both feet on top: stopped at the riser, or walking in place
    fell      a fall (sim3d.robot.fall), whenever it happened; `fall_where` says where the soles were then: near_edge
              (a sole within 20 mm of the near edge, either side: EDGE_BAND_MM; or the step touched and never both
              feet on top: stopped at the riser, feet further back), far_edge (a plank's far edge, within the same
              band), on_top (both soles over the top), elsewhere (before the step, beside it, beyond a plank, flat
              ground)
`fell` (true / false) is kept; `fall_direction` and `fall_time_s` say which way and when.
Also reported: the first contact with the step (time, body; contacts are looked for once per 10 ms control tick)
and the walk-cycle time t at that tick (the estimator's t, the policy's input), when both feet were first on top
(`on_top_s`), when a sole first went past the far edge or a side (`stepped_off_s`: None on a platform), and where
the true CoM ended, ahead of the near edge (`end_com_past_edge_mm`, negative: behind it).
Any robot part but a foot touching the step counts as a fall (sim3d.robot.fall), as on the floor: on a step higher than
a shin's lowest point in `home` (35 mm Nao-like, 32 mm Cycloid-like) that includes a shin stopped by the riser.

Examples:
    python -m sim3d.step_obstacle --height 8
    python -m sim3d.step_obstacle --height 12 --controller off --seed 3 --json
    python -m sim3d.step_obstacle --height 8 --step-length 300      # a plank: up and down again
    python -m sim3d.step_obstacle --height 8 --rrd step8.rrd     # then: rerun step8.rrd
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sim3d import cli
from sim3d.robot.physics import STEP_HALF_WIDTH_M, Box, Physics, platform_length_m, step_box
from sim3d.scenario import OBSTACLE_DISTANCE_DEFAULT_HELP, UserError, Walker, WalkIntoBox

MAX_HEIGHT_MM = 100.0  # above this the "step" is a wall for robots of this size
MAX_STEP_LENGTH_MM = 100_000.0  # a sanity bound on --step-length
EDGE_BAND_MM = 20.0  # a fall with a sole within this of an edge (either side of it) happened at that edge
ON_TOP_TOLERANCE_MM = 2.0  # a sole over the top is on it if no corner is lower than the top by more (contact depth)
OFF_EDGE_LOOK_M = 0.15  # soles' corners are looked at for `stepped_off_s` once a sole's centre is this close to the
#                         far edge or a side (more than a sole's half diagonal, 92 mm on the Nao-like)
OUTCOMES = ("climbed", "stalled", "fell")


@functools.cache  # a property of the model in `home`: once per robot and process
def leading_toe_x_m(robot: str) -> float:
    """World x of the foremost point of either sole in `home` (m; Physics.sole_corners_m)."""
    phys = Physics(robot)
    return float(phys.sole_corners_m()[:, 0, :].max())


@dataclass
class StepObstacle(WalkIntoBox):
    """distance_mm: the step's near edge ahead of the leading toe at the start; length_mm: a plank of that length
    (None: a platform longer than the walk)."""

    name = "step_obstacle"
    approach = "onto the step"
    obstacle = "step"
    outcomes = OUTCOMES
    height_mm: float = 8.0
    length_mm: float | None = None

    def validate(self) -> None:
        super().validate()
        if not (math.isfinite(self.height_mm) and 0 <= self.height_mm <= MAX_HEIGHT_MM):
            raise UserError(f"--height must be in [0, {MAX_HEIGHT_MM:g}] mm (0 = flat ground), got {self.height_mm:g}")
        if self.length_mm is not None:
            if not (math.isfinite(self.length_mm) and 0 < self.length_mm <= MAX_STEP_LENGTH_MM):
                raise UserError(f"--step-length must be in (0, {MAX_STEP_LENGTH_MM:g}] mm, got {self.length_mm:g}")
            if self.height_mm == 0:
                raise UserError("--step-length needs a step: --height > 0")

    def step_size_m(self) -> tuple[float, float]:
        """(length, half width): the plank's, or the platform's, longer than any walk of this duration at this speed
        and as wide on either side."""
        if self.length_mm is not None:
            return 1e-3 * self.length_mm, STEP_HALF_WIDTH_M
        length = platform_length_m(1e-3 * self.speed_mm_s, self.duration_s)
        return length, length

    def obstacles(self, spec, rng: np.random.Generator) -> tuple[Box, ...]:  # noqa: ANN001
        dist = self.distance_drawn_mm(rng)
        edge_x = leading_toe_x_m(spec.name) + 1e-3 * dist
        length_m, half_width_m = self.step_size_m()
        # height 0: the flat-ground baseline of a sweep, no step at all (its edges are lines on the floor)
        box = None if self.height_mm == 0 else step_box(1e-3 * self.height_mm, edge_x, length_m, half_width_m)
        self._edge_x_m, self._far_x_m, self._half_width_m = edge_x, edge_x + length_m, half_width_m
        return self.place(box, height_mm=float(self.height_mm), edge_distance_mm=float(dist), edge_x_m=edge_x,
                          step_length_mm=1000.0 * length_m, step_half_width_mm=1000.0 * half_width_m,
                          plank=self.length_mm is not None,
                          contact_phase_ms=None, on_top_s=None, stepped_off_s=None, end_com_past_edge_mm=None)

    def contact_extras(self, walker: Walker) -> dict[str, float]:
        return {"contact_phase_ms": walker.last.t_ms}

    def after_tick(self, walker: Walker, k: int) -> bool:
        super().after_tick(walker, k)
        e, phys = self.extras, walker.phys
        (lx, ly, _), (rx, ry, _) = phys.sole_centres_m().tolist()  # floats: cheaper than numpy reductions per tick
        # both feet on top: looked for once both soles' centres are past the edge (a cheap first look)
        if e["on_top_s"] is None and min(lx, rx) > self._edge_x_m and self.both_on_top(phys.sole_corners_m()):
            e["on_top_s"] = walker.time_s
            walker.note("both feet on top of the step" if self._box is not None
                        else "both feet past the edge line (flat ground: no step)")
        if e["stepped_off_s"] is None and (max(lx, rx) > self._far_x_m - OFF_EDGE_LOOK_M
                                           or max(abs(ly), abs(ry)) > self._half_width_m - OFF_EDGE_LOOK_M):
            c = phys.sole_corners_m()
            if c[:, 0, :].max() > self._far_x_m or np.abs(c[:, 1, :]).max() > self._half_width_m:
                e["stepped_off_s"] = walker.time_s
                walker.note("a foot past the step's far edge or side")
        return False

    def both_on_top(self, corners: np.ndarray) -> bool:
        """Every corner of both soles ((2, 3, 4) world m, Physics.sole_corners_m) over the step's top and not below it
        (by more than the contact depth); on flat ground, past the edge line."""
        x, y, z = corners[:, 0, :], corners[:, 1, :], corners[:, 2, :]
        top_m = 1e-3 * (self.height_mm - ON_TOP_TOLERANCE_MM)
        return bool((x > self._edge_x_m).all() and (x < self._far_x_m).all()
                    and (np.abs(y) < self._half_width_m).all() and (z > top_m).all())

    def fall_place(self, corners: np.ndarray) -> str:
        """Where a fall happened, from the soles' corners then ((2, 3, 4) world m) and whether the step had been
        touched and climbed: near_edge, far_edge (a plank's), on_top or elsewhere (see the module's docstring)."""
        if self._box is None:
            return "elsewhere"
        x = corners[:, 0, :]
        lo, hi, band = x.min(axis=1), x.max(axis=1), 1e-3 * EDGE_BAND_MM

        def at(line_x: float) -> bool:
            return bool(((lo < line_x + band) & (hi > line_x - band)).any())

        if at(self._edge_x_m):
            return "near_edge"
        if self.length_mm is not None and at(self._far_x_m):
            return "far_edge"
        if self.both_on_top(corners):
            return "on_top"
        if self.extras["first_contact_s"] is not None and self.extras["on_top_s"] is None:
            return "near_edge"  # at the riser, the soles further back (the body pitched over them, say)
        return "elsewhere"

    def outcome(self, walker: Walker) -> tuple[str, str | None]:
        self.extras["end_com_past_edge_mm"] = 1000.0 * (walker.phys.truth.com_m()[0] - self._edge_x_m)
        if walker.fall.fallen:
            return "fell", self.fall_place(walker.phys.sole_corners_m())
        return ("climbed" if self.extras["on_top_s"] is not None else "stalled"), None


def _summary(result) -> list[str]:  # noqa: ANN001
    e = result.extras
    kind = f"a plank {e['step_length_mm']:.0f} mm long" if e["plank"] else "a platform longer than the walk"
    lines = [f"step {e['height_mm']:g} mm ({kind}), near edge {e['edge_distance_mm']:.0f} mm ahead of the leading toe"]
    if e["first_contact_s"] is None:
        lines.append("the robot never touched the step (walk longer: --duration)")
    else:
        lines.append(f"first contact with the step at t = {e['first_contact_s']:.2f} s by {e['contact_body']} "
                     f"(walk-cycle time t = {e['contact_phase_ms']:.0f} ms)")
    if e["on_top_s"] is not None:
        lines.append(f"both feet on top at t = {e['on_top_s']:.2f} s")
    if e["stepped_off_s"] is not None:
        lines.append(f"a foot past the far edge or a side at t = {e['stepped_off_s']:.2f} s")
    lines.append(f"the CoM ended {e['end_com_past_edge_mm']:.0f} mm past the near edge (negative: behind it)")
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
    ap.add_argument("--step-length", type=float, default=None, metavar="MM",
                    help="make the step a plank this long, mm (up and down again); default: a platform longer "
                         "than the walk")
    args = ap.parse_args(argv)
    return cli.run_cli(prog, args, lambda: StepObstacle(height_mm=args.height, distance_mm=args.distance,
                                                       length_mm=args.step_length), _summary)


if __name__ == "__main__":
    raise SystemExit(main())
