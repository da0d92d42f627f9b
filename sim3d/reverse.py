"""Direction reversal: walk forward, then switch to the backward policy mid-stride (section IV, Fig. 4 right).

The robot walks forward at --speed mm/s with the forward policy; after --switch-at s, at the first tick at which
the swing foot is half-way through its swing (mid-stride), the walk command becomes -speed and the controller
switches to the backward policy (with --controller off only the command changes).

Time to reverse: from the switch until the CoM's forward velocity (ground truth), averaged over the trailing walk
cycle (so up to one cycle of the motion before the switch is still in it), first becomes negative. A run that falls
backward also "reverses": read it with `fell`. Also reported: the mean CoM speeds over the last cycle before the
switch and over the last second of the run.

Examples:
    python -m sim3d.reverse
    python -m sim3d.reverse --controller off --json
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from sim3d import cli
from sim3d.scenario import Scenario, UserError, Walker


@dataclass
class Reverse(Scenario):
    name = "reverse"
    duration_s: float = 10.0
    switch_at_s: float = 4.0

    def validate(self) -> None:
        super().validate()
        if self.speed_mm_s <= 0:
            raise UserError(f"--speed must be > 0 (the robot walks forward first), got {self.speed_mm_s:g}")
        if not (math.isfinite(self.switch_at_s) and 1.0 <= self.switch_at_s < self.duration_s - 1.0):
            raise UserError(f"--switch-at must be in [1, duration - 1) s, got {self.switch_at_s:g}")

    def goals(self) -> tuple[str, ...]:
        return ("forward", "backward")

    def start(self, walker: Walker) -> None:
        super().start(walker)
        self._window = max(2, int(round(1e-3 * walker.lip.period_ms / walker.spec.control_dt_s)))
        self._x = deque(maxlen=self._window + 1)
        self._late = deque(maxlen=int(round(1.0 / walker.spec.control_dt_s)) + 1)
        self.extras.update(switch_time_s=None, time_to_reverse_s=None, speed_before_mm_s=None,
                           speed_end_mm_s=None)

    def _speed_mm_s(self, xs, dt_s: float) -> float:  # noqa: ANN001
        return 1000.0 * (xs[-1] - xs[0]) / ((len(xs) - 1) * dt_s)

    def before_tick(self, walker: Walker, k: int) -> None:
        e = self.extras
        if e["switch_time_s"] is None and walker.time_s >= self.switch_at_s and walker.gait.in_mid_swing():
            e["switch_time_s"] = walker.time_s
            e["speed_before_mm_s"] = self._speed_mm_s(self._x, walker.spec.control_dt_s)
            walker.forward_mm_s = -self.speed_mm_s
            walker.set_goal("backward")

    def after_tick(self, walker: Walker, k: int) -> bool:
        e = self.extras
        dt = walker.spec.control_dt_s
        x = float(walker.phys.truth.com_m()[0])
        self._x.append(x)
        self._late.append(x)
        if len(self._late) > 1:
            e["speed_end_mm_s"] = self._speed_mm_s(self._late, dt)
        if e["switch_time_s"] is not None and e["time_to_reverse_s"] is None and len(self._x) > self._window:
            if self._speed_mm_s(self._x, dt) < 0.0:
                e["time_to_reverse_s"] = walker.time_s - e["switch_time_s"]
        return False


def _summary(result) -> list[str]:  # noqa: ANN001
    e = result.extras
    if e["switch_time_s"] is None:
        return ["the switch never happened (run longer)"]
    rev = "never reversed" if e["time_to_reverse_s"] is None else f"reversed in {e['time_to_reverse_s']:.2f} s"
    return [f"switched to backward at t = {e['switch_time_s']:.2f} s (mid-stride); {rev}",
            f"CoM speed before the switch {e['speed_before_mm_s']:.0f} mm/s, over the last second "
            f"{e['speed_end_mm_s']:.0f} mm/s"]


def main(argv: list[str] | None = None) -> int:
    prog = "sim3d.reverse"
    ap = cli.parser(prog, __doc__, default_duration_s=Reverse.duration_s,
                    default_speed_mm_s=Reverse.speed_mm_s)
    ap.add_argument("--switch-at", type=float, default=Reverse.switch_at_s, metavar="S",
                    help=f"earliest time of the switch to backward in s (default {Reverse.switch_at_s:g})")
    args = ap.parse_args(argv)
    return cli.run_cli(prog, args, lambda: Reverse(switch_at_s=args.switch_at), _summary)


if __name__ == "__main__":
    raise SystemExit(main())
