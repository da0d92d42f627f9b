"""LIP constants and robot presets: the one place for the pendulum's numbers.

Units follow the paper (Hengst, Lange & White 2011, sections II-III): lengths in mm, velocities in mm/s,
times in ms. MuJoCo-side code converts at its own boundary (sim3d), never here.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

G_MM_S2 = 9810.0  # gravitational acceleration, mm/s^2
SWING_STEP_MM = 5.0  # eq 4: |d|, the change of the swing foot's w per action (the robot side uses it too)
W_RATIO = 1.2  # section V-B: without foot placement the robots put the swing foot at w = x / 1.2


PAPER_PERIOD_MS = 480.0  # the paper's walk cycle T (section III, the MDP instance)
# a sanity bound on a foot length (lipctl.train --foot-mm, lipctl.envs.LipEnv): the paper's feet are 40-160 mm
# (Figs 3-6); a metre under a 300 mm pendulum is far past any robot, so a larger value is a typo (1e9)
MAX_FOOT_MM = 1000.0


def check_foot_mm(foot_mm: float) -> float:
    """foot_mm as a float; ValueError (one line) unless finite and in (0, MAX_FOOT_MM] mm."""
    v = float(foot_mm)
    if not (math.isfinite(v) and 0 < v <= MAX_FOOT_MM):
        raise ValueError(f"foot length must be in (0, {MAX_FOOT_MM:g}] mm, got {foot_mm:g}")
    return v


@dataclass(frozen=True)
class LipParams:
    """Constants of the paper's linear inverted pendulum with a discretised pivot.

    The last five fields describe a LIP identified from a full-body robot (sim3d.identify, issue 21); each default
    (None, 1.0) is the paper's model, bit for bit: pivots at -foot/2, 0, +foot/2, the exchange at T/2 and T, the swing
    foot free the whole step, the ankle-only swing foot mirroring the support foot (w = x), x-dot kept through the
    exchange."""

    h_mm: float  # CoM height above the pivot (constant: a *linear* inverted pendulum)
    # support-foot length; pivots at -1/2, 0, +1/2 of it (heel, centre, toe). Read as the heel-to-toe pivot span:
    # the paper's "foot sizes ... 120mm and 106mm" (section IV) match the Nao's +75 / -45 mm CoP lever arms from
    # the ankle (robot-parameters.md), i.e. +-60 mm about the foot centre. Table I's "c: -40 to 40mm" is then the
    # instance of an 80 mm foot; Figs 3 and 5 use a 40 mm foot (+-20 mm)
    foot_mm: float
    period_ms: float = PAPER_PERIOD_MS  # walk cycle T; support/swing feet exchange at T/2 and T (see exchange_ms)
    physics_dt_ms: float = 1.0  # integration step of eqs 1-2
    physics_steps_per_action: int = 10  # the learner acts at 100 Hz
    swing_step_mm: float = SWING_STEP_MM  # |d|: change of w per action (eq 4)
    g_mm_s2: float = G_MM_S2
    # (heel, centre, toe) pivot offsets from the support-foot centre, mm, for c = -1, 0, +1 (may be asymmetric);
    # None: (-foot/2, 0, +foot/2). When given, foot_mm must be their span toe - heel
    pivots_given_mm: tuple[float, float, float] | None = None
    # time since the start of a step (t = 0 or T/2) at which the feet exchange, ms; None: T/2 (the paper). After an
    # early exchange t jumps to the next step's start (T/2, or 0 = T), as the robot's gait re-synchronises its t: the
    # phases [exchange, T/2) and [T/2 + exchange, T) are never visited
    exchange_ms: float | None = None
    # [lift-off, touch-down) of the swing foot, ms since the start of the step; None: the whole step. Outside it the
    # swing foot stands on the floor: d has no effect and w + x stays constant (w = swing-foot centre - CoM, so the
    # foot keeps its place while the CoM moves on, as sim3d.control.gait's foot on the ground does)
    swing_window_ms: tuple[float, float] | None = None
    # the swing leg's delay, ms: the robot's swing foot follows its commanded place this late (servos), so a d given
    # later than touch-down minus this lands after the foot: the LIP ignores it (d_window_ms). 0: the foot follows at
    # once (the paper). Needs a swing window
    swing_delay_ms: float = 0.0
    # ankle-only mode: while in the air the swing foot is put at w = x / ankle_w_ratio (1: the paper's mirror; the
    # robots' gait aims at x / 1.2, section V-B, and lands short: the per-step loss)
    ankle_w_ratio: float = 1.0
    # x-dot is multiplied by this at each support exchange (1: the paper's LIP, x-dot unchanged; < 1: the speed the
    # robot loses over its double support, the other half of the per-step loss)
    exchange_xdot_ratio: float = 1.0

    def __post_init__(self) -> None:
        half = 0.5 * self.period_ms
        if not (math.isfinite(self.h_mm) and self.h_mm > 0):
            raise ValueError(f"h must be positive, got {self.h_mm} mm")
        if not (math.isfinite(self.period_ms) and self.period_ms > 0):
            raise ValueError(f"period must be positive, got {self.period_ms} ms")
        if self.pivots_given_mm is not None:
            heel, centre, toe = (float(v) for v in self.pivots_given_mm)
            if not (all(map(math.isfinite, (heel, centre, toe))) and heel <= centre <= toe and heel < toe):
                raise ValueError(f"pivots must be finite with heel <= centre <= toe, heel < toe, got "
                                 f"{self.pivots_given_mm} mm")
            if self.foot_mm != toe - heel:
                raise ValueError(f"foot_mm {self.foot_mm} must be the pivot span toe - heel = {toe - heel} mm")
        ex = self.exchange_time_ms
        if not (math.isfinite(ex) and 0 < ex <= half):
            raise ValueError(f"exchange must be in (0, T/2 = {half:g}] ms after the step start, got {ex} ms")
        if self.swing_window_ms is not None:
            lo, hi = (float(v) for v in self.swing_window_ms)
            if not (0 <= lo < hi <= ex):
                raise ValueError(f"swing window must satisfy 0 <= lift-off < touch-down <= exchange ({ex:g} ms), "
                                 f"got {self.swing_window_ms} ms")
        if not (math.isfinite(self.swing_delay_ms) and self.swing_delay_ms >= 0):
            raise ValueError(f"swing_delay_ms must be >= 0, got {self.swing_delay_ms} ms")
        if self.swing_delay_ms > 0:
            if self.swing_window_ms is None:
                raise ValueError("swing_delay_ms needs a swing window (a touch-down to count back from)")
            lo, hi = self.swing_window_ms
            if not self.swing_delay_ms < hi - lo:
                raise ValueError(f"swing_delay_ms {self.swing_delay_ms:g} must be shorter than the swing window "
                                 f"{self.swing_window_ms} ms")
        if not (math.isfinite(self.ankle_w_ratio) and self.ankle_w_ratio > 0):
            raise ValueError(f"ankle_w_ratio must be positive, got {self.ankle_w_ratio}")
        if not (math.isfinite(self.exchange_xdot_ratio) and self.exchange_xdot_ratio > 0):
            raise ValueError(f"exchange_xdot_ratio must be positive, got {self.exchange_xdot_ratio}")

    @property
    def action_dt_ms(self) -> float:
        """Time between learner actions (10 ms at the defaults)."""
        return self.physics_dt_ms * self.physics_steps_per_action

    def actions_in(self, duration_ms: float) -> int:
        """Learner actions (steps) in duration_ms, rounded."""
        return int(round(duration_ms / self.action_dt_ms))

    @property
    def pivot_mm(self) -> tuple[float, float, float]:
        """Pivot offset from the support-foot centre for c = -1 (heel), 0 (centre), +1 (toe)."""
        if self.pivots_given_mm is not None:
            return tuple(float(v) for v in self.pivots_given_mm)
        half = 0.5 * self.foot_mm
        return (-half, 0.0, half)

    @property
    def pivot_span_mm(self) -> float:
        """Toe pivot minus heel pivot (= foot_mm)."""
        heel, _, toe = self.pivot_mm
        return toe - heel

    @property
    def exchange_time_ms(self) -> float:
        """When the feet exchange, ms after the start of a step (T/2 unless exchange_ms is given)."""
        return 0.5 * self.period_ms if self.exchange_ms is None else float(self.exchange_ms)

    @property
    def d_window_ms(self) -> tuple[float, float]:
        """[from, to) ms after a step's start in which d moves the swing foot (eq 4): lift-off to touch-down minus
        the swing delay; (-inf, inf) without a swing window (the paper: always)."""
        if self.swing_window_ms is None:
            return (-math.inf, math.inf)
        lo, hi = (float(v) for v in self.swing_window_ms)
        return (lo, hi - float(self.swing_delay_ms))

    @property
    def is_paper(self) -> bool:
        """True when the identified-LIP fields are all at their defaults (the paper's model)."""
        return (self.pivots_given_mm is None and self.exchange_ms is None and self.swing_window_ms is None
                and self.ankle_w_ratio == 1.0 and self.exchange_xdot_ratio == 1.0 and self.swing_delay_ms == 0.0)

    def to_dict(self) -> dict:
        """Plain JSON-able fields (lists for the tuples); LipParams.from_dict reads them back."""
        d = asdict(self)
        for k in ("pivots_given_mm", "swing_window_ms"):
            if d[k] is not None:
                d[k] = [float(v) for v in d[k]]
        return d

    @staticmethod
    def from_dict(d: dict) -> LipParams:
        """Inverse of to_dict; unknown keys are a ValueError (a file written by other code)."""
        names = {f.name for f in fields(LipParams)}
        extra = set(d) - names
        if extra:
            raise ValueError(f"unknown LIP parameter(s): {', '.join(sorted(extra))}")
        kw = dict(d)
        for k in ("pivots_given_mm", "swing_window_ms"):
            if kw.get(k) is not None:
                kw[k] = tuple(float(v) for v in kw[k])
        if "physics_steps_per_action" in kw:
            kw["physics_steps_per_action"] = int(kw["physics_steps_per_action"])
        return LipParams(**kw)

    def with_foot(self, foot_mm: float) -> LipParams:
        """The same pendulum with another foot length (the paper uses 40 mm in Figs 3, 5; sweeps it in Fig 6)."""
        if not foot_mm > 0:
            raise ValueError(f"foot length must be positive, got {foot_mm} mm")
        if self.pivots_given_mm is not None:
            raise ValueError("with_foot: this LIP has identified pivots; their span is its foot")
        return replace(self, foot_mm=float(foot_mm))


# Robot presets. ../shared/reference/robot-parameters.md: the rUNSWift 2014 release hard-codes h = 300 mm for
# the Nao and its CoP lever arms span 120 mm (+75/-45 mm); the Cycloid gets h = 260 mm and the 106 mm foot by
# elimination from the paper's two pairs (no direct source).
ROBOT_PRESETS: dict[str, LipParams] = {
    "nao_like": LipParams(h_mm=300.0, foot_mm=120.0),
    "cycloid_like": LipParams(h_mm=260.0, foot_mm=106.0),
}

DEFAULT_ROBOT = "nao_like"


def robot_preset(name: str) -> LipParams:
    """The preset for `name`; the error lists the valid names."""
    try:
        return ROBOT_PRESETS[name]
    except KeyError:
        valid = ", ".join(sorted(ROBOT_PRESETS))
        raise KeyError(f"unknown robot {name!r}; valid robots: {valid}") from None


# UNSW's 2011 table as the rUNSWift 2014 release ships it: ../shared/reference beside the checkout (not in the repo:
# GPL-2); the tools that use it take --rl-table PATH for a copy elsewhere
RL_PATH = Path(__file__).resolve().parents[2] / "shared" / "reference" / "runswift2014-controller.rl"
RL_SOURCE = "rUNSWift's 2014 code release (GPL-2), image/home/nao/data/controller.rl"  # where RL_PATH's file is from
RL_TABLE_HELP = (f"the 2011 table, controller.rl from {RL_SOURCE} (not shipped here; default: "
                 f"../shared/reference/{RL_PATH.name} beside the checkout)")
