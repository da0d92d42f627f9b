"""LIP constants and robot presets: the one place for the pendulum's numbers.

Units follow the paper (Hengst, Lange & White 2011, sections II-III): lengths in mm, velocities in mm/s,
times in ms. MuJoCo-side code converts at its own boundary (sim3d), never here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

G_MM_S2 = 9810.0  # gravitational acceleration, mm/s^2
SWING_STEP_MM = 5.0  # eq 4: |d|, the change of the swing foot's w per action (the robot side uses it too)
W_RATIO = 1.2  # section V-B: without foot placement the robots put the swing foot at w = x / 1.2


PAPER_PERIOD_MS = 480.0  # the paper's walk cycle T (section III, the MDP instance)


@dataclass(frozen=True)
class LipParams:
    """Constants of the paper's linear inverted pendulum with a discretised pivot."""

    h_mm: float  # CoM height above the pivot (constant: a *linear* inverted pendulum)
    # support-foot length; pivots at -1/2, 0, +1/2 of it (heel, centre, toe). Read as the heel-to-toe pivot span:
    # the paper's "foot sizes ... 120mm and 106mm" (section IV) match the Nao's +75 / -45 mm CoP lever arms from
    # the ankle (robot-parameters.md), i.e. +-60 mm about the foot centre. Table I's "c: -40 to 40mm" is then the
    # instance of an 80 mm foot; Figs 3 and 5 use a 40 mm foot (+-20 mm)
    foot_mm: float
    period_ms: float = PAPER_PERIOD_MS  # walk cycle T; support/swing feet exchange at T/2 and T
    physics_dt_ms: float = 1.0  # integration step of eqs 1-2
    physics_steps_per_action: int = 10  # the learner acts at 100 Hz
    swing_step_mm: float = SWING_STEP_MM  # |d|: change of w per action (eq 4)
    g_mm_s2: float = G_MM_S2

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
        half = 0.5 * self.foot_mm
        return (-half, 0.0, half)

    def with_foot(self, foot_mm: float) -> LipParams:
        """The same pendulum with another foot length (the paper uses 40 mm in Figs 3, 5; sweeps it in Fig 6)."""
        if not foot_mm > 0:
            raise ValueError(f"foot length must be positive, got {foot_mm} mm")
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


# UNSW's 2011 table as the rUNSWift 2014 release ships it: ../shared/reference beside the checkout (not in the repo)
RL_PATH = Path(__file__).resolve().parents[2] / "shared" / "reference" / "runswift2014-controller.rl"
