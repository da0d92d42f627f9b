"""A push: an impulse on the torso at a chosen gait phase.

The robot marks time with the balance policy (or walks, with --speed and the walk policies) and, once --at s have
passed, receives a horizontal impulse of --impulse N s on the torso's centre of mass, spread over --push-ms ms
(force = impulse / duration), starting at the first control tick at which the gait phase t reaches --phase ms.
Direction: forward, backward, left, right, or an angle in degrees (0 = forward, 90 = left).
The phase is drawn from U(0, T) with the seed when --phase is not given (T: the gait's walk cycle). The gait's t
moves in 10 ms ticks and jumps at each support switch (to T/2 or 0): a step that ends at the CoP crossing before
its nominal T/2 skips the phases up to it, and a phase there is reached at the switch. So the run reports both the
asked phase (phase_ms) and the gait phase at the push's first tick (push_phase_ms).

Examples:
    python -m sim3d.push --impulse 1.0 --direction backward
    python -m sim3d.push --impulse 1.5 --controller off --phase 120 --json
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim3d import cli
from sim3d.scenario import Scenario, UserError, Walker

DIRECTIONS_DEG = {"forward": 0.0, "backward": 180.0, "left": 90.0, "right": 270.0}
MAX_IMPULSE_NS = 20.0  # 20 N s moves the 5.3 kg Nao-like at ~3.8 m/s: beyond any push worth simulating


def parse_direction(text: str) -> float:
    """A direction name or an angle in degrees -> degrees (0 = forward, 90 = left)."""
    if text in DIRECTIONS_DEG:
        return DIRECTIONS_DEG[text]
    try:
        deg = float(text)
    except ValueError:
        raise UserError(f"--direction must be one of {', '.join(DIRECTIONS_DEG)} or an angle in degrees, "
                        f"got {text!r}") from None
    if not math.isfinite(deg):
        raise UserError(f"--direction angle must be finite, got {text!r}")
    return deg


PHASE_TOL_MS = 1e-6  # the gait's t sums 10 ms ticks in floating point: 120 ms may read 119.99999999999999


def phase_reached(phase_ms: float, prev_t_ms: float, t_ms: float) -> bool:
    """Whether the gait's t, moving from prev_t to t this tick, reached `phase` (in (prev_t, t], or across the
    wrap / a support switch's jump when t < prev_t), with PHASE_TOL_MS of slack for the summed ticks."""
    if t_ms >= prev_t_ms:
        return prev_t_ms + PHASE_TOL_MS < phase_ms <= t_ms + PHASE_TOL_MS
    return phase_ms > prev_t_ms + PHASE_TOL_MS or phase_ms <= t_ms + PHASE_TOL_MS


@dataclass
class Push(Scenario):
    name = "push"
    duration_s: float = 6.0
    speed_mm_s: float = 0.0
    impulse_ns: float = 1.0
    direction_deg: float = 180.0
    phase_ms: float | None = None  # None: seeded U(0, T)
    at_s: float = 2.0  # earliest push time (after the gait's start-up)
    push_ms: float = 50.0

    def validate(self) -> None:
        super().validate()
        if not (math.isfinite(self.impulse_ns) and 0 <= self.impulse_ns <= MAX_IMPULSE_NS):
            raise UserError(f"--impulse must be in [0, {MAX_IMPULSE_NS:g}] N s, got {self.impulse_ns:g}")
        if not (math.isfinite(self.push_ms) and 10 <= self.push_ms <= 1000):
            raise UserError(f"--push-ms must be in [10, 1000] ms, got {self.push_ms:g}")
        if not (math.isfinite(self.at_s) and 0 <= self.at_s < self.duration_s):
            raise UserError(f"--at must be in [0, duration) s, got {self.at_s:g}")
        if self.phase_ms is not None and not (math.isfinite(self.phase_ms) and self.phase_ms >= 0):
            raise UserError(f"--phase must be >= 0 ms, got {self.phase_ms:g}")

    def start(self, walker: Walker) -> None:
        super().start(walker)
        period_ms = walker.lip.period_ms
        if self.phase_ms is None:
            self.phase_ms = float(walker.rng_scenario.uniform(0.0, period_ms))
        elif self.phase_ms >= period_ms:
            raise UserError(f"--phase must be below the walk cycle T = {period_ms:.0f} ms, got {self.phase_ms:g}")
        self._torso = walker.phys.model.body(walker.spec.torso_body).id
        self._ticks = max(1, int(round(1e-3 * self.push_ms / walker.spec.control_dt_s)))
        self._force_n = self.impulse_ns / (self._ticks * walker.spec.control_dt_s)
        a = math.radians(self.direction_deg)
        self._dir = np.array([math.cos(a), math.sin(a), 0.0])
        self._start_k = None
        self._prev_t = None
        self.extras.update(impulse_ns=self.impulse_ns, direction_deg=self.direction_deg, phase_ms=self.phase_ms,
                           push_ms=self._ticks * 1000 * walker.spec.control_dt_s, push_force_n=self._force_n,
                           push_time_s=None, push_phase_ms=None)

    def before_tick(self, walker: Walker, k: int) -> None:
        t = walker.gait.t_ms
        if self._start_k is None and walker.time_s >= self.at_s and self._prev_t is not None:
            if phase_reached(self.phase_ms, self._prev_t, t):
                self._start_k = k
                self.extras.update(push_time_s=walker.time_s, push_phase_ms=t)
        self._prev_t = t
        on = self._start_k is not None and k < self._start_k + self._ticks
        walker.phys.data.xfrc_applied[self._torso, :3] = self._force_n * self._dir if on else 0.0


@dataclass
class PushForward(Push):
    """The same push toward the front (0 deg): sim3d.fall_curve's --scenario push_forward."""

    name = "push_forward"
    direction_deg: float = 0.0


def _summary(result) -> list[str]:  # noqa: ANN001
    e = result.extras
    if e["push_time_s"] is None:
        when = "never (run longer)"
    else:
        when = f"at t = {e['push_time_s']:.2f} s, gait phase {e['push_phase_ms']:.0f} ms"
    return [f"push {e['impulse_ns']:g} N s toward {e['direction_deg']:g} deg ({e['push_force_n']:.1f} N for "
            f"{e['push_ms']:.0f} ms) at phase {e['phase_ms']:.0f} ms: {when}"]


def main(argv: list[str] | None = None) -> int:
    prog = "sim3d.push"
    ap = cli.parser(prog, __doc__, default_duration_s=Push.duration_s,
                    default_speed_mm_s=Push.speed_mm_s)
    ap.add_argument("--impulse", type=float, default=Push.impulse_ns, metavar="N_S",
                    help=f"impulse in N s (default {Push.impulse_ns:g})")
    ap.add_argument("--direction", default="backward",
                    help="forward, backward (default), left, right, or an angle in degrees (0 forward, 90 left)")
    ap.add_argument("--phase", type=float, default=None, metavar="MS",
                    help="gait phase t (ms into the walk cycle) at which the push starts (default: seeded U(0, T))")
    ap.add_argument("--at", type=float, default=Push.at_s, metavar="S",
                    help=f"earliest push time in s (default {Push.at_s:g})")
    ap.add_argument("--push-ms", type=float, default=Push.push_ms,
                    help=f"duration of the push in ms (default {Push.push_ms:g})")
    args = ap.parse_args(argv)

    def make() -> Push:
        return Push(impulse_ns=args.impulse, direction_deg=parse_direction(args.direction), phase_ms=args.phase,
                    at_s=args.at, push_ms=args.push_ms)

    return cli.run_cli(prog, args, make, _summary)


if __name__ == "__main__":
    raise SystemExit(main())
