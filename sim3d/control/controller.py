"""The learned policy in the loop: section V-B of the paper.

Per control tick (100 Hz):
1. the policy table pi(x, xdot, w, t) = (c, d) is looked up on the ESTIMATED state (sim3d.control.estimator);
2. the measured CoP of the support foot (eq 9) is discretised to p in {-1, 0, 1} (close to the back / between /
   close to the front), relative to the foot centre, with thresholds at +-`cop_threshold_frac` of the foot length;
3. inside the single-support windows of eq 9 only, the ankle action is the section V-B table (`ANKLE_TABLE`):
   no change when the CoP already is where c wants it, delta_f one bin away, 2 delta_f at the other end;
   outside the windows the action is 0;
4. the action sets the support ankle's pitch offset, which the gait adds to that ankle's pitch target
   (`ControllerConfig.ankle_mode`, see "The mapping" below);
5. with foot placement on, the policy's d goes to the gait, which moves the swing-foot target by d x 5 mm (eq 4);
   otherwise the gait keeps its own rule w = x / 1.2 (section V-B, sim3d.control.gait). In states from which the
   table's own LIP falls (Table I's range left within 1 s), the table's d was never learnt and the d that moves w
   toward the ankle-only mode's mirror x / 1.2 is used instead (lipctl.fallback; ControllerConfig.mirror_fallback).

Sign convention. The paper's table gives a in units of delta_f with a > 0 moving the CoP toward the heel (c = -1,
p = 0 -> a = +delta_f). The models' ankle pitch rotates about +y (y left), so a positive angle turns the foot's +x
(toe) toward -z: toe DOWN relative to the shank; with the foot flat on the ground that presses the toe and moves the
CoP forward. Hence the joint offset changes by -a * delta_f (`ANKLE_JOINT_SIGN` = -1): a CoP to the front (c = +1)
drives the ankle pitch positive. The table is equivalently a = p - c.

The mapping (issue 20). The paper: "If the control action is already in force there is no change. At the other
extreme, if the current CoP is at the other end of the foot we accelerate the ankle control action by moving it
through twice the usual rotation." Two readings, both here (`ANKLE_MODES`):
- 'displace' (default): a is the ankle's rotation from the gait's own ankle angle, this tick: offset = -a delta_f
  (joint sign), recomputed every tick from (c, p), so bounded by 2 delta_f. "Already in force" (p = c) leaves the
  gait's ankle as it is; "twice the usual rotation" is the CoP at the other end. The table is a = p - c, i.e. the
  rotation between the ankle angle that would hold the CoP at p and the one for c, which is what a bounded
  action moving the CoP toward c by the distance it lacks is.
- 'integrate' (the reading before issue 20): a is added to the offset on every tick (clipped at `max_offset_rad`):
  while p != c persists the ankle winds up, an integrator. Measured (issue 20): after a backward push p sits at -1
  and c = 0 / +1 add toe-down every tick; the held toe-down does not move the CoP forward but leans the whole body
  back about the ankle (torso pitch ~ -1.03 x offset), and the lean becomes a step error.
Measured (nao_like, backward pushes while marking time, 16 trials a level, the swing foot in the torso frame;
`python -m sim3d.fall_curve --scenario push --impulses 1.0:1.6:0.1 --trials 16`): falls at 1.0-1.6 N s 'integrate'
0/0/0/0/0/3/2, 'displace' 0/0/0/0/0/0/3, off 0/0/0/0/0/1/4; at 1.8 and 2.0 N s 6 and 16, 10 and 14, off 13 and 15;
Cycloid-like at 1.0/1.1/1.2 N s 0/3/16, 0/1/15, off 0/0/15. The two readings do not differ beyond the intervals;
'displace' is the default as the bounded action the paper's text describes. What the loop lost by was the lean's
step error (sim3d.control.gait_kernel.swing_in_ground_frame), not the ankle's reading.
The delta_f of each reading is its own (`DELTA_F_RAD`): 0.5 deg per tick to integrate (below); 1.5 deg to displace,
so that 2 delta_f = 3 deg, the offset whose torque kp * theta puts the whole weight's CoP at the foot edge (below).

Choices (stated, not tuned to an outcome). Measured on both models standing in `home` (both ankles +0.02 rad):
the CoP jumps forward at once (Nao-like 20.7 -> 47 mm from the ankle within 2 ms, Cycloid-like -1.5 -> 16 mm),
the CoM then accelerates backward and the CoP follows it back within ~200 ms -- the sign above is confirmed.
- delta_f = 0.5 deg (8.7 mrad) per 10 ms tick ('integrate'). With the ankle servo stiffness (kp 48.75 N m/rad
  Nao-like, 23.1 Cycloid-like) one delta_f changes the ankle torque by 0.42 / 0.20 N m, moving the CoP of the whole
  weight on one foot (52 / 25 N) by ~8 mm; 2 delta_f per tick sweeps half the foot in ~3-4 ticks, inside the 192 ms
  window.
- max_offset = 6 deg (0.105 rad): the offset whose torque kp * theta puts the whole weight's CoP at the foot edge
  is ~3 deg on both robots (Nao-like 52 N x 50 mm / 48.75; Cycloid-like 25 N x 53 mm / 23.1); twice that allows
  for the servo and contact compliance (0.02 rad gave 26 mm where a rigid foot would give 37 mm).
- cop_threshold_frac = 0.25: p is the nearest of the three pivot positions (-L/2, 0, +L/2) the policy was trained
  with, i.e. thresholds midway at +-L/4 of the foot length it is given (sim3d.scenario passes the sensing span:
  +-25 mm for the Nao-like's 100 mm).
- A foot outside its own single-support window has its offset returned toward 0 at 2 delta_f per tick, so that it
  starts its next support phase near flat. The gait adds the offset to the support foot only: the swing foot's
  ankle target is flat from the tick it stops supporting (section V: "the swing foot is kept parallel to the
  ground"), a change of up to max_offset in one tick that the servos' speed limit (sim3d.robot.physics) ramps.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numba import njit

from lipctl.fallback import MirrorFallback
from lipctl.mdp import GOALS
from lipctl.params import SWING_STEP_MM, W_RATIO, LipParams
from lipctl.policy import Policy, lookup
from sim3d.control.estimator import LipStateEstimator
from sim3d.control.gait import support_offset_rad
from sim3d.control.observe import KinematicObserver, true_x_mm, true_xdot_mm_s
from sim3d.robot.sensors import (
    MIN_CONTACT_FORCE_N,
    MOV_FRAC,
    Foot,
    FsrMonitor,
    SensorModel,
    SensorReadings,
    SupportWindows,
    cop_kernel,
    read_sensors,
)
from sim3d.robot.specs import SIDES

ANKLE_JOINT_SIGN = -1.0  # joint offset change = ANKLE_JOINT_SIGN * a * delta_f (see the module docstring)

# Section V-B, a in units of delta_f (positive = CoP toward the heel), keyed by (c, p)
ANKLE_TABLE: dict[tuple[int, int], int] = {
    (-1, -1): 0, (-1, 0): 1, (-1, 1): 2,
    (0, -1): -1, (0, 0): 0, (0, 1): 1,
    (1, -1): -2, (1, 0): -1, (1, 1): 0,
}


# section V-B's readings of a (see "The mapping" in the module docstring), and the kernel's code of each
ANKLE_MODES = ("displace", "integrate")
_MODE_CODE = {mode: i for i, mode in enumerate(ANKLE_MODES)}
MODE_DISPLACE, MODE_INTEGRATE = (_MODE_CODE[mode] for mode in ANKLE_MODES)
# delta_f per reading: 'integrate' adds it every tick; 'displace' holds up to 2 delta_f = 3 deg, the CoP at the edge
DELTA_F_RAD = {"displace": math.radians(1.5), "integrate": math.radians(0.5)}


class PolicyLike(Protocol):
    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]: ...


@dataclass(frozen=True)
class ControllerConfig:
    """Ankle / swing-foot control parameters (units in the names)."""

    ankle_mode: str = "displace"  # ANKLE_MODES: a as this tick's displacement, or added to the offset every tick
    delta_f_rad: float | None = None  # the paper's small ankle-pitch movement; None: DELTA_F_RAD[ankle_mode] (delta_f)
    max_offset_rad: float = math.radians(6.0)  # bound of the ankle offset
    cop_threshold_frac: float = 0.25  # |p| > frac * foot length (from the foot centre) -> back / front
    mov_frac: float = MOV_FRAC  # eq 9 windows (sim3d.robot.sensors.MOV_FRAC)
    foot_placement: bool = False  # True: the gait moves w by the policy's d (SWING_STEP_MM per tick, eq 4), else x/1.2
    # ankle + foot tables: where the table's own LIP falls from the estimated state (Table I's range left within
    # lipctl.fallback.FALLBACK_HORIZON_MS), the table's d was never learnt; the swing foot heads for the ankle-only
    # mode's mirror instead (lipctl.fallback.MirrorFallback). False: the table's d everywhere
    mirror_fallback: bool = True
    # ... the mirror it heads for, w = x / this: the ankle-only mode's live command, the gait's own rule
    # (GaitParams.w_ratio's default, section V-B), not the table's LIP's ankle_w_ratio (where that command ends at
    # touch-down: lipctl.fallback's docstring)
    fallback_mirror_ratio: float = W_RATIO

    def __post_init__(self) -> None:
        if self.ankle_mode not in ANKLE_MODES:
            raise ValueError(f"unknown ankle_mode {self.ankle_mode!r}; valid: {', '.join(ANKLE_MODES)}")
        if not (math.isfinite(self.delta_f) and self.delta_f >= 0):
            raise ValueError(f"delta_f_rad must be finite and >= 0, got {self.delta_f_rad}")
        if not self.max_offset_rad > 0:
            raise ValueError(f"max_offset_rad must be positive, got {self.max_offset_rad}")
        if not 0 < self.cop_threshold_frac < 0.5:
            raise ValueError(f"cop_threshold_frac must be in (0, 0.5), got {self.cop_threshold_frac}")
        if not (math.isfinite(self.fallback_mirror_ratio) and self.fallback_mirror_ratio > 0):
            raise ValueError(f"fallback_mirror_ratio must be positive, got {self.fallback_mirror_ratio}")

    @property
    def delta_f(self) -> float:
        """The ankle-pitch movement in force (rad): delta_f_rad, or the ankle mode's default when it is None (so
        that dataclasses.replace(cfg, ankle_mode=...) takes the new mode's)."""
        return DELTA_F_RAD[self.ankle_mode] if self.delta_f_rad is None else float(self.delta_f_rad)

    @property
    def ankle_mode_code(self) -> int:
        """ankle_mode as the kernel's code (MODE_DISPLACE / MODE_INTEGRATE)."""
        return _MODE_CODE[self.ankle_mode]


def discretise_cop(p_centre_mm: float | None, foot_mm: float, threshold_frac: float = 0.25) -> int | None:
    """p relative to the foot centre -> -1 (close to the back), 0 (between), 1 (close to the front); None if unknown."""
    if p_centre_mm is None:
        return None
    p = _discretise(float(p_centre_mm), float(foot_mm), float(threshold_frac))
    return None if p == NO_COP else p


NO_COP = -2  # _discretise's p for an unknown CoP


@njit(cache=True)
def _discretise(p_centre_mm: float, foot_mm: float, threshold_frac: float) -> int:
    if not math.isfinite(p_centre_mm):
        return NO_COP
    thr = threshold_frac * foot_mm
    return 1 if p_centre_mm > thr else -1 if p_centre_mm < -thr else 0


@njit(cache=True)
def foot_cops_centre(fsr_l: np.ndarray, fsr_r: np.ndarray, x_l_mm: np.ndarray, x_r_mm: np.ndarray,
                     centre_l_mm: float, centre_r_mm: float) -> tuple[float, float]:
    """Both feet's eq-8 CoPs (sim3d.robot.sensors.foot_cop_mm) from each foot's centre (mm; NaN: no contact)."""
    return (cop_kernel(fsr_l, x_l_mm, MIN_CONTACT_FORCE_N) - centre_l_mm,
            cop_kernel(fsr_r, x_r_mm, MIN_CONTACT_FORCE_N) - centre_r_mm)


@njit(cache=True)
def policy_ankle_tick(c_flat: np.ndarray, d_flat: np.ndarray, pgrid: np.ndarray, zero_outside: bool,
                      period_ms: float, d_window_ms: np.ndarray, x_mm: float, xdot_mm_s: float, w_mm: float,
                      t_policy_ms: float,
                      offsets: np.ndarray, table: np.ndarray, support: int, cop_l_mm: float, cop_r_mm: float,
                      foot_mm: float, threshold_frac: float, delta_f_rad: float, max_offset_rad: float,
                      mode: int) -> tuple[int, int, int, int, float]:
    """A lipctl Policy's lookup (lipctl.policy.lookup on its kernel_table; the state must be finite) and
    ankle_tick in one call: (c, d, p, a, delta_f)."""
    c, d = lookup(c_flat, d_flat, pgrid, zero_outside, period_ms, d_window_ms, x_mm, xdot_mm_s, w_mm, t_policy_ms)
    p, a, delta_f = ankle_tick(c, offsets, table, support, cop_l_mm, cop_r_mm, foot_mm, threshold_frac, delta_f_rad,
                               max_offset_rad, mode)
    return c, d, p, a, delta_f


_SIDE_INDEX = {side: i for i, side in enumerate(SIDES)}  # 'l' -> 0, 'r' -> 1, for the kernels

# ANKLE_TABLE as an array for the compiled tick: ANKLE_ARRAY[c + 1, p + 1]
ANKLE_ARRAY = np.array([[ANKLE_TABLE[(c, p)] for p in (-1, 0, 1)] for c in (-1, 0, 1)], dtype=np.int64)


@njit(cache=True)
def ankle_tick(c: int, offsets: np.ndarray, table: np.ndarray, support: int, cop_l_mm: float, cop_r_mm: float,
               foot_mm: float, threshold_frac: float, delta_f_rad: float, max_offset_rad: float, mode: int
               ) -> tuple[int, int, float]:
    """Section V-B's ankle action for policy action c and the support foot (0 left, 1 right, -1 none: outside the
    eq-9 windows) into offsets (rad, left and right): MODE_DISPLACE sets the support foot's offset to a x delta_f
    (joint sign), MODE_INTEGRATE adds it; every other foot returns toward flat at 2 delta_f per tick, and so does
    a support foot whose CoP is unknown under MODE_DISPLACE. Returns (p, or NO_COP when the support foot's CoP is
    unknown or there is no support foot; a; a x delta_f, joint sign: the change under MODE_INTEGRATE, the offset
    under MODE_DISPLACE)."""
    p = NO_COP
    a = 0
    if support >= 0:
        p = _discretise(cop_l_mm if support == 0 else cop_r_mm, foot_mm, threshold_frac)
        if p != NO_COP:
            a = table[c + 1, p + 1]
    step = 2.0 * delta_f_rad
    delta_f = ANKLE_JOINT_SIGN * a * delta_f_rad
    for foot in range(2):
        off = offsets[foot]
        if foot == support and mode == MODE_INTEGRATE:
            off += delta_f
        elif foot == support and p != NO_COP:
            off = delta_f
        else:  # back toward flat (parallel to the ground) once the foot leaves its window
            off -= math.copysign(min(abs(off), step), off)
        offsets[foot] = max(-max_offset_rad, min(max_offset_rad, off))
    return p, a, delta_f


class ControlOutput(NamedTuple):
    """What the controller decided this tick."""

    c: int  # policy CoP action (-1 heel, 0 centre, 1 toe)
    d: int  # policy swing-foot action (-1, 0, 1) x SWING_STEP_MM
    p: int | None  # discretised measured CoP of the support foot (None: no contact / unknown)
    a: int  # section V-B action in units of delta_f (paper sign)
    support: Foot | None  # foot in its single-support window (eq 9), else None
    delta_f_rad: float  # a x delta_f, joint sign, before the clip: the offset's change ('integrate') or the offset
    ankle_offset_l_rad: float  # add to l_ankle_pitch target (joint sign: + = toe down)
    ankle_offset_r_rad: float  # add to r_ankle_pitch target
    goal: str
    degraded_reasons: tuple[str, ...] = ()


class SagittalController:
    """Policy lookup + the c x p ankle table, with policies switchable at run time (balance / forward / backward).

    policies: one policy (used for every goal) or a mapping goal -> policy, e.g. from
    `lipctl.policy.shipped_policy(robot, goal)` or the 2011 table `lipctl.policy_file.load_policy(path, goal=goal)`.
    """

    def __init__(
        self,
        policies: PolicyLike | Mapping[str, PolicyLike],
        lip: LipParams,
        config: ControllerConfig | None = None,
        goal: str = "balance",
        foot_length_mm: float | None = None,
    ) -> None:
        self.lip = lip
        # length the CoP thresholds refer to: the robot's sensing span (RobotSpec.foot_length_m) or the LIP's foot
        self.foot_length_mm = lip.foot_mm if foot_length_mm is None else float(foot_length_mm)
        self.config = ControllerConfig() if config is None else config
        self.windows = SupportWindows(lip.period_ms, self.config.mov_frac)
        if isinstance(policies, Mapping):
            self.policies = dict(policies)
        else:
            self.policies = {g: policies for g in GOALS}
        for g in self.policies:
            if g not in GOALS:
                raise KeyError(f"unknown goal {g!r}; valid goals: {', '.join(GOALS)}")
        self._fallbacks: dict[Policy, MirrorFallback] = {}  # per table (by identity), made at its first set_goal
        self.goal = ""
        self.set_goal(goal)
        self.reset()
        self.fallback_ticks = 0  # steps whose d was the mirror's (MirrorFallback) instead of the table's

    def set_goal(self, goal: str) -> None:
        """Switch the policy immediately, even mid-stride (section IV: 'by switching controllers')."""
        if goal not in self.policies:
            have = ", ".join(sorted(self.policies)) or "none"
            raise KeyError(f"no policy for goal {goal!r}; goals available: {have}")
        self.goal = goal
        self._policy = self.policies[goal]  # read here, once per switch
        pol = self._policy  # a lipctl Policy (not a subclass with its own action()): its table goes to the kernel
        self._kernel_table = pol.kernel_table if type(pol).action is Policy.action else None
        self._fallback = self._fallback_of(pol) if self._kernel_table is not None else None
        # a policy that takes the walk's speed (sim3d.control.baselines)
        self._set_speed = getattr(pol, "set_speed", None)
        t_pol = getattr(getattr(self._policy, "meta", None), "period_ms", None)
        self._t_pol = None if t_pol is None or t_pol == self.lip.period_ms else float(t_pol)

    def _fallback_of(self, pol: Policy) -> MirrorFallback | None:
        """The table's MirrorFallback when the config asks for one and it is an ankle + foot table of a known LIP."""
        if not self.config.mirror_fallback or pol.ankle_only or pol.meta.lip_params is None:
            return None
        if pol not in self._fallbacks:
            self._fallbacks[pol] = MirrorFallback(pol, mirror_ratio=self.config.fallback_mirror_ratio)
        return self._fallbacks[pol]

    @property
    def has_fallback(self) -> bool:
        """Whether any goal's table runs with a MirrorFallback (an ankle + foot table, mirror_fallback on)."""
        return any(type(p).action is Policy.action and self._fallback_of(p) is not None
                   for p in self.policies.values())

    @property
    def fallback_active(self) -> bool:
        """Whether the last step's d was the mirror's (MirrorFallback) instead of the table's."""
        return self._fallback is not None and self._fallback.last_replaced

    def use_policies(self, policies: Mapping[str, PolicyLike]) -> None:
        """Replace the goal -> policy mapping (sim3d.learn's exploring policy) and re-read the current goal's."""
        self.policies = dict(policies)
        self.set_goal(self.goal)

    @property
    def policy(self) -> PolicyLike:
        """The table of the current goal (as it was at the last set_goal)."""
        return self._policy

    def policy_time_ms(self, t_ms: float) -> float:
        """The walk-cycle time in the policy's own period: t * T_policy / T (the same phase), when the policy's
        meta states a period that differs from this controller's T (e.g. a gait cycle tuned to the robot)."""
        if self._t_pol is None:
            return t_ms
        return t_ms * self._t_pol / self.lip.period_ms

    def reset(self) -> None:
        """Ankle offsets (rad) back to 0."""
        self._offsets = np.zeros(2)  # left, right (ankle_tick updates them in place)

    @property
    def offset_rad(self) -> dict[str, float]:
        """The ankle-pitch offsets (rad, joint sign) per foot."""
        return {"l": float(self._offsets[0]), "r": float(self._offsets[1])}

    def step(
        self,
        x_mm: float,
        xdot_mm_s: float,
        w_mm: float,
        t_ms: float,
        cop_l_centre_mm: float | None,
        cop_r_centre_mm: float | None,
        gait_support: Foot | None = None,
        speed_mm_s: float = 0.0,
    ) -> ControlOutput:
        """One control tick on the estimated state (x, xdot, w, t) and the feet's eq-8 CoPs (mm from the foot centre,
        None = no contact). Never returns NaN: a non-finite state gives c = d = 0; an unknown p gives a = 0.

        gait_support: the foot the gait stands on (switched at the CoP zero-crossing). Given, the eq-9 window of t
        only gates the action: a window naming the other foot (a step that outlasts its window) means no action,
        never an action on the swing foot. speed_mm_s: the walk's speed command, for a policy that takes it (the
        capture point's foot placement, sim3d.control.baselines.CapturePointPolicy); a table ignores it."""
        cfg = self.config
        if self._set_speed is not None:
            self._set_speed(speed_mm_s)
        reasons: list[str] = []
        finite = math.isfinite(x_mm) and math.isfinite(xdot_mm_s) and math.isfinite(w_mm) and math.isfinite(t_ms)
        support = self.windows.gated_support(t_ms, gait_support)
        side = -1 if support is None else _SIDE_INDEX[support]
        cop_l = math.nan if cop_l_centre_mm is None else float(cop_l_centre_mm)
        cop_r = math.nan if cop_r_centre_mm is None else float(cop_r_centre_mm)
        ankle = (self._offsets, ANKLE_ARRAY, side, cop_l, cop_r, self.foot_length_mm, cfg.cop_threshold_frac,
                 cfg.delta_f, cfg.max_offset_rad, cfg.ankle_mode_code)
        if finite and self._kernel_table is not None:  # a lipctl Policy: its lookup and the ankle in one call
            t_pol = float(self.policy_time_ms(t_ms))
            c, d, p, a, delta_f = policy_ankle_tick(*self._kernel_table, float(x_mm), float(xdot_mm_s), float(w_mm),
                                                    t_pol, *ankle)
            if self._fallback is not None:
                d = self._fallback.d(x_mm, xdot_mm_s, w_mm, t_pol, d)
                self.fallback_ticks += self._fallback.last_replaced
        else:
            if finite:
                c, d = self.policy.action(x_mm, xdot_mm_s, w_mm, self.policy_time_ms(t_ms))
                if c not in (-1, 0, 1) or d not in (-1, 0, 1):
                    raise ValueError(f"policy action (c, d) = {(c, d)}: each must be -1, 0 or 1")
            else:
                reasons.append(f"non-finite estimate {(x_mm, xdot_mm_s, w_mm, t_ms)}: c = d = 0")
                c, d = 0, 0
            p, a, delta_f = ankle_tick(int(c), *ankle)
        if p == NO_COP:
            p = None
            if support is not None:
                cop = cop_l_centre_mm if support == "l" else cop_r_centre_mm
                reasons.append(f"support foot {support}: no CoP ({cop!r}), no section V-B action")
        off_l, off_r = self._offsets.tolist()
        return ControlOutput(
            c=int(c), d=int(d), p=p, a=int(a), support=support, delta_f_rad=delta_f,
            ankle_offset_l_rad=off_l, ankle_offset_r_rad=off_r,
            goal=self.goal, degraded_reasons=tuple(reasons),
        )


# ----------------------------------------------------------------------------------------------------------------
# The closed loop on the simulated robot: sensors -> observations -> estimator -> controller -> gait -> servos


SWING_FRAME_DEFAULT = "ground"  # ControlLoop's swing_frame (issue 20; its docstring)


class TickRecord(NamedTuple):
    """One control tick of the loop (paper units). x_true_mm / xdot_true_mm_s are MuJoCo truth, for evaluation only."""

    time_s: float
    support: str  # the gait's support foot at the start of the tick
    t_ms: float  # estimator's walk-cycle time
    x_est_mm: float
    xdot_est_mm_s: float
    xddot_est_mm_s2: float
    w_est_mm: float
    x_kin_mm: float | None
    xddot_imu_mm_s2: float | None
    pivot_mm: float  # eq 9 pivot used for the prediction, from the support-foot centre
    control: ControlOutput | None
    ankle_offset_rad: float  # what the gait added to its support foot's ankle pitch (after this tick's switch)
    degraded: tuple[str, ...]
    x_true_mm: float | None = None
    xdot_true_mm_s: float | None = None
    xdot_kin_mm_s: float | None = None  # the observer's kinematic CoM velocity (None: none this tick)


class ControlLoop:
    """Runs the paper's section V pipeline at 100 Hz on a `sim3d.robot.physics.Physics` with a
    `sim3d.control.gait.Gait`.

    Per tick: readings (through the optional SensorModel) -> `KinematicObserver` (x, w, xddot from encoders + IMU)
    -> `LipStateEstimator` predict (eq 9 pivot) + update -> `SagittalController` (None = open loop, ankle offset 0)
    -> the gait's WalkCommand (ankle offset of the support foot, the estimated x for w = x / 1.2, or the policy's d
    when the controller's foot placement is on) -> servo targets.
    With `gyro` (sim3d.control.baselines.GyroFeedback), Walk2014's filtered gyro pitch rate is added to the support
    ankle's offset on every tick, on top of the controller's (or alone, open loop).
    When the gait switches the support foot, the estimator is told (eqs 6-7; the gait restarts w itself).
    Ground truth is only read when `record_truth` is True, into the record, never into the loop.

    w_rule_x: which x the swing-foot rule w = x / 1.2 uses (foot placement off): "estimate" (default) - the Kalman
    estimate, as on the paper's robots and as the ankle-only LIP assumes (w = x: the next step catches the CoM),
    or "gait" - the gait's own planned x (no catching step). Measured with the current estimator (nao_like,
    6 seeds; falls on / off): flat ground forward 8 s 0/0 either way; a 1.0 N s backward push while marking time
    0/0 with "estimate", 2/0 with "gait" (the policy counts on the catching step the gait then does not make).
    With the earlier estimator (accelerometer pitch, differenced x) "estimate" made the open-loop robot fall on
    flat ground 6/6.

    swing_frame: "ground" (default, issue 20: the swing foot placed at the support foot plus the estimated x + w in
    the ground frame of the observer's torso pitch, and kept parallel to the ground, section V) or "torso" (before:
    the gait's plan in the torso frame as if upright, the swing foot parallel to the torso). In the torso frame each
    degree of lean moved the landing by the ankle's depth below the hip times 17 mrad (Nao-like 0.185 m: 3.2 mm;
    the issue measured 4.8 mm per degree of ankle offset, the CoM moving too): after a 1.8 N s backward push the
    Nao-like's catching steps landed 33-120 mm ahead of the CoM where the rule asks for a step behind it, on and
    off alike (instrumented seeds 80000-80001: both fell; in the ground frame within 21 mm, both stood).
    """

    W_RULE_X = ("estimate", "gait")
    SWING_FRAMES = ("torso", "ground")

    def __init__(self, phys, gait, estimator, observer, controller: SagittalController | None = None,  # noqa: ANN001
                 sensor_model=None, record_truth: bool = True, w_rule_x: str = "estimate",  # noqa: ANN001
                 swing_frame: str = SWING_FRAME_DEFAULT, gyro=None,  # noqa: ANN001 (GyroFeedback)
                 command_delay_ticks: int = 0) -> None:
        if w_rule_x not in self.W_RULE_X:
            raise ValueError(f"unknown w_rule_x {w_rule_x!r}; valid: {', '.join(self.W_RULE_X)}")
        if swing_frame not in self.SWING_FRAMES:
            raise ValueError(f"unknown swing_frame {swing_frame!r}; valid: {', '.join(self.SWING_FRAMES)}")
        self.swing_frame = swing_frame
        self.gyro = gyro  # Walk2014's gyro feedback (sim3d.control.baselines.GyroFeedback), added to the support ankle
        self.w_rule_x = w_rule_x  # x for the swing-foot rule w = x / 1.2: the estimate, or the gait's own plan

        for lip in (estimator.lip,) + ((controller.lip,) if controller is not None else ()):
            cycle_ms = gait.lip(lip).period_ms  # the gait's walk cycle, as its LIPs carry it
            if lip.period_ms != cycle_ms:
                raise ValueError(f"LIP period {lip.period_ms} ms != the gait's cycle {cycle_ms} ms: "
                                 "build the estimator's and controller's LIP with gait.lip(...)")
        self.fsr_monitor = FsrMonitor()
        self.phys, self.gait, self.est, self.obs, self.ctl = phys, gait, estimator, observer, controller
        self.sensors = SensorModel() if sensor_model is None else sensor_model
        self.record_truth = record_truth
        spec = phys.spec
        self._fsr_x_mm = {s: np.array([1000.0 * p[0] for p in spec.fsr_pos_m(s)]) for s in ("l", "r")}
        self._centre_x_mm = {s: 1000.0 * spec.foot_centre_m(s)[0] for s in ("l", "r")}
        # eq 9 windows of the pivot: the controller's own (its period equals the estimator's, checked above)
        self.windows = (controller.windows if controller is not None
                        else SupportWindows(estimator.lip.period_ms, MOV_FRAC))
        self.estimator_synced = False
        self._last_d_mm = 0.0  # how far the gait moved w (mm) last tick: the estimator's eq 4 next tick
        self._swing_on_floor = False  # whether the swing foot kept its place on the floor last tick (the same)
        self.last_readings: SensorReadings | None = None  # what the loop got last tick (after the sensor model)
        # command latency (sim3d.robot.faults --latency-ms): the servo targets reach the physics this many ticks after
        # they were computed; until the first arrives the servos hold the targets they had at the start
        if not (isinstance(command_delay_ticks, int) and command_delay_ticks >= 0):
            raise ValueError(f"command_delay_ticks must be a whole number >= 0, got {command_delay_ticks!r}")
        self._commands = (deque([phys.targets_rad] * command_delay_ticks) if command_delay_ticks else None)

    def foot_cops_centre_mm(self, readings) -> dict[str, float | None]:  # noqa: ANN001
        """Eq 8 per foot, moved from the ankle origin to the foot centre (mm); None = no contact."""
        cl, cr = foot_cops_centre(np.ascontiguousarray(readings.fsr_l_n, dtype=float),
                                  np.ascontiguousarray(readings.fsr_r_n, dtype=float), self._fsr_x_mm["l"],
                                  self._fsr_x_mm["r"], self._centre_x_mm["l"], self._centre_x_mm["r"])
        return {"l": None if math.isnan(cl) else cl, "r": None if math.isnan(cr) else cr}

    def tick(self, forward_mm_s: float = 0.0) -> TickRecord:
        """One control tick: `command` this tick's servo targets, then advance the physics by one control period."""
        rec = self.command(forward_mm_s)
        self.phys.tick()
        return rec

    def command(self, forward_mm_s: float = 0.0) -> TickRecord:
        """Sense, estimate, control and set this tick's servo targets, without stepping the physics (a caller that
        records every physics step, sim3d.identify, steps it itself)."""
        est, gait = self.est, self.gait
        r = self.last_readings = self.sensors.apply(read_sensors(self.phys))
        support = gait.support
        if not self.estimator_synced:  # first tick: the estimator starts on the gait's support foot and time
            est.reset((0.0, 0.0, 0.0, 0.0, gait.t_ms), support=support)
            self.estimator_synced = True
        for problem in self.fsr_monitor.update(r):
            est.note_degraded(problem)
        o = self.obs.observe(r, support)
        cops = self.foot_cops_centre_mm(r)
        # eq 9: the support foot's CoP inside its window, else 0 (at the ankle, i.e. -centre from the foot centre)
        foot = self.windows.gated_support(est.t_ms + est.dt_ms, support)
        if foot is None:
            pivot = -self._centre_x_mm[support]
        else:
            pivot = cops[foot]  # None (no contact): the estimator holds the last pivot
        est.predict(pivot, self._last_d_mm, self._swing_on_floor)
        est.update(o.x_kin_mm, o.xddot_imu_mm_s2, o.w_kin_mm, o.xdot_kin_mm_s)  # (x, xddot, w, xdot)
        x_e, xd_e, xdd_e, w_e, t_e = est.values()  # this tick's estimate, on `support` (before any exchange)
        degraded = est.degraded_reasons
        out = None
        if self.ctl is not None:
            out = self.ctl.step(x_e, xd_e, w_e, t_e, cops["l"], cops["r"], gait_support=support,
                                speed_mm_s=forward_mm_s)
        placement = None
        d_mm = 0.0  # the policy's step of w this tick (eq 4)
        if out is not None and self.ctl.config.foot_placement:
            placement = out.d  # the gait moves w by d * 5 mm this tick, while its move along x lasts
            d_mm = out.d * SWING_STEP_MM
        x_for_w = x_e if self.w_rule_x == "estimate" else None  # None: the gait's planned x
        per_foot = None if out is None else (out.ankle_offset_l_rad, out.ankle_offset_r_rad)
        if self.gyro is not None:  # Walk2014: the same adjustment on whichever ankle the gait stands on
            gyro_rad = self.gyro.update(r.imu_gyro_rad_s)
            base_l, base_r = (0.0, 0.0) if per_foot is None else per_foot
            per_foot = (base_l + gyro_rad, base_r + gyro_rad)
        # a WalkCommand's fields (valid ones); the gait picks the support's offset after a switch
        pitch = o.pitch_rad if self.swing_frame == "ground" else None
        # with foot placement and the eq-4 w (w_source 'model'), the swing foot goes where the policy's w says: the
        # w it read plus this tick's d (the estimator's next w), not the gait's own count of the d's from its plan
        w_cmd = w_e + d_mm if placement is not None and est.w_source == "model" else None
        targets = gait.step_with(r, forward_mm_s, x_for_w, placement, per_foot, pitch, w_cmd)
        # for the estimator's next prediction of w: the d the gait applied (none once the swing foot's move along x
        # has ended: it would change the target, not the foot) or its plan's own move of the foot coming down, and
        # whether the foot kept its place on the floor instead (sim3d.control.gait, item 4). With late commands
        # (command_delay_ticks) these follow the commands' timeline, as the estimator's support exchange does
        gs = gait.state
        self._last_d_mm = gs.d_applied * SWING_STEP_MM + 1000.0 * gs.w_shift_m
        self._swing_on_floor = gs.swing_on_floor
        new_support = gait.support
        offset = support_offset_rad(per_foot, new_support)  # what the gait added, to the foot it now stands on
        if new_support != support:
            est.exchange_support(new_support)
        x_true = xdot_true = None
        if self.record_truth:
            x_true, xdot_true = true_x_mm(self.phys, support), true_xdot_mm_s(self.phys, support)
        rec = TickRecord(
            time_s=self.phys.time_s, support=support, t_ms=t_e, x_est_mm=x_e,
            xdot_est_mm_s=xd_e, xddot_est_mm_s2=xdd_e, w_est_mm=w_e, x_kin_mm=o.x_kin_mm,
            xddot_imu_mm_s2=o.xddot_imu_mm_s2, pivot_mm=float(pivot) if pivot is not None else math.nan,
            control=out, ankle_offset_rad=offset,
            degraded=degraded + (out.degraded_reasons if out is not None else ()),
            x_true_mm=x_true, xdot_true_mm_s=xdot_true, xdot_kin_mm_s=o.xdot_kin_mm_s,
        )
        if self._commands is not None:  # late commands: this tick's joins the queue, the oldest acts
            self._commands.append(np.array(targets, dtype=float))
            targets = self._commands.popleft()
        self.phys.set_targets_rad(targets)
        return rec


def open_loop(phys, gait, record_truth: bool = False) -> ControlLoop:  # noqa: ANN001 (Physics, Gait)
    """The open loop every scenario runs with `--controller off` (sim3d.scenario.Walker): the gait inside the
    ControlLoop, its swing foot landing in the ground frame at the estimated x plus w = x / 1.2, no ankle control,
    ideal sensors. sim3d.walk_check (the walk table, the speed calibration) and sim3d.identify walk this, so that
    what they measure is what the scenarios run. sim3d.scenario.Walker builds its own loop (sensor realism, faults,
    gyro feedback, a controller): with the controller off and none of those it is this one."""
    lip = gait.lip(phys.spec.lip)
    return ControlLoop(phys, gait, LipStateEstimator(lip, w_source="kinematic"), KinematicObserver(phys.spec.name),
                       None, record_truth=record_truth)
