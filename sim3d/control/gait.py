"""A Walk2014-style walk generator (seed section V; Walk2014 report sections 5.1-5.4), run at 100 Hz.

What it does each control tick (`Gait.step(readings, command) -> joint targets`):

1. Coronal rock by bang-bang switching of the support foot (section V-A; Walk2014 5.4 item 6). The coronal CoP over
   both feet (origin midway between the ankles; negative on the right foot, positive on the left) is computed from
   the 8 force sensors and the feet positions given by the encoders. The support foot changes when the CoP has moved
   to the other foot and the step is at least `switch_frac` (3/4) through its nominal length Ts = T/2, or when the
   step has lasted `timeout_steps` (3) times Ts without a crossing. The gait time t is re-synchronised at each switch:
   t = 0 when the right foot becomes the support foot, t = T/2 for the left (eq 9's windows).
2. The rock itself comes from the foot lift (Walk2014 5.1, which "does not use a sideways lean"): lifting the swing
   foot tips the robot over the support foot's edge, the foot comes down, the CoP crosses, the other foot lifts.
   Optionally (`sway_gain` > 0) the hips also sway over the support foot along the linear-inverted-pendulum
   trajectory whose CoP sits at the support-foot centre, y(t) = b (1 - cosh((t - Ts/2)/tau) / cosh(Ts/(2 tau))),
   tau = sqrt(h/g), b = the lateral distance from the midline to the foot centre (it crosses the midline at t = 0 and
   Ts with the velocity the pendulum needs to come back). Measured on both models (3 seeds x 10 s, see
   GAIT_PRESETS) the sway made the walk worse, so the presets use sway_gain = 0.
3. Swing phases from movFrac = 0.4: per step, D/4 of double support after the switch, the swing, D/4 before the next
   (D = T (1 - 2 movFrac)). The swing foot lifts by `foot_lift_m` along two parabolic steps (constant acceleration,
   Walk2014 5.1) and moves sagittally along a parabolic step towards its target, which it reaches `swing_x_lead_s`
   before the lift ends (Walk2014: with the lift's end); for the rest of the lift it comes down at the plan's w
   from the CoM without moving along x in the plan (the leg follows its target 33-53 ms late: with Walk2014's timing
   the sole met the floor at its swing's speed).
4. Sagittal: the hips move at the commanded speed over the support foot (Walk2014 5.3.1: constant velocity), times a
   per-robot, per-direction calibration factor (speed_scale_forward / _backward, Walk2014 5.4 item 1.6: the robot
   does not cover the ground the feet are driven for -- measured here on the scenarios' loop, see GAIT_PRESETS --
   so the feet are driven faster or slower than the command for the CoM to reach it); the speed is
   slew-limited (`max_accel_m_s2`) and may change at any tick, even mid-stride. The swing-foot target follows the
   paper's default rule w = x / 1.2 (section V-B), where x (CoM minus support-foot centre) is the estimator's value
   if the command carries one and otherwise the gait's own plan of it; with foot placement on
   (command.placement_d in {-1, 0, 1}) w moves instead by d * 5 mm per tick (eq 4), starting each step from the
   foot's actual place (eq 7). A d counts until the sagittal move ends (one sent before the lift moves the target
   the foot then goes to); after it the gait applies no d (GaitState.d_applied 0; until 2026-12-25 such a d
   changed the target, not the foot, and the estimator's w still added it). The gait tells the control loop's
   estimator where the foot went (GaitState.swing_on_floor, w_shift_m): on the floor, before and after the lift,
   it keeps its place (w falls back by the CoM's progress, as in lipctl's LIP outside its swing window); coming
   down after the move along x it goes with the CoM at the plan's w (in the ground frame placed from the
   estimated x, in the torso frame carried by the hips; placed from the plan's x, as without an estimate, it
   stays where it is).
5. Closed-form IK (sim3d.robot.leg_ik) for both legs, torso upright, feet parallel to the ground, hip yaw 0; the
   ankle-pitch offset of the command (the controller's delta-f, rad) is added to the support foot's ankle pitch. Given
   the estimated torso pitch (the control loop's, issue 20), the swing foot's landing is placed in the ground frame, at
   the support foot plus x + w, and the swing foot is kept parallel to the ground, not to a leaning torso
   (sim3d.control.gait_kernel.swing_in_ground_frame); at each exchange the plan's x over the new support foot is
   then taken from the encoders (where the foot landed), not from the plan's w (gait_kernel.switch).

Only sensed quantities enter: encoders (feet positions), the FSRs (CoP) and, if given, the estimator's x. Never
ground truth. Units: the gait works in m, s, rad internally; the command and the exposed phase are in the paper's
mm, mm/s, ms (converted here, at the boundary).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from lipctl.params import W_RATIO, LipParams
from sim3d.control import gait_kernel as gk
from sim3d.control.gait_kernel import DT_S, lip_sway_m, parabolic_return, parabolic_step
from sim3d.control.slots import Slot
from sim3d.robot.leg_ik import LegGeometry, ankle_position_m, clamp_to_reach, solve
from sim3d.robot.sensors import MOV_FRAC, SensorReadings
from sim3d.robot.specs import G_M_S2, LEG_JOINTS, SIDES, RobotSpec

# "mid-stride" (section IV's direction switch) as a swing-fraction window: chosen, not measured; 0.15 of the swing
# (~190 ms on the Nao-like, ~160 ms on the Cycloid-like) is 2-3 control ticks, so every step has a tick in it
MID_SWING_FRAC = (0.45, 0.6)
# parabolic_step, parabolic_return and lip_sway_m (the profiles) are compiled in sim3d.control.gait_kernel, with
# the tick


# ----------------------------------------------------------------------------------------------------------------
# Parameters, robot description, command


@dataclass(frozen=True)
class GaitParams:
    """Walk parameters of one robot (m, s). See GAIT_PRESETS for the chosen values and why."""

    cycle_s: float  # T: one walk cycle = two steps (the paper's 480 ms); a step lasts Ts = T/2 nominally
    hip_height_m: float  # hip joint above the sole while walking (constant: see the module README / report)
    foot_lift_m: float  # peak swing-foot lift
    com_height_m: float  # h of the coronal LIP that shapes the sway (the model's CoM height in the walk posture)
    sway_gain: float = 1.0  # 1 = the LIP sway whose CoP is at the foot centre, 0 = no sway (foot lift only)
    stance_y_m: float = 0.0  # extra lateral foot offset outwards from below the hip joint
    mov_frac: float = MOV_FRAC  # section V-A (sim3d.robot.sensors.MOV_FRAC)
    switch_frac: float = 0.75  # Walk2014 5.4 item 6: a CoP sign change counts after 3/4 of the step
    timeout_steps: float = 3.0  # ... or the switch is forced after 3 nominal steps
    w_ratio: float = W_RATIO  # section V-B: w = x / 1.2
    # The swing foot's move along x ends this long before its lift does, so that it comes down over its landing place
    # at rest. The leg follows its target 33-53 ms late (sim3d.identify's swing delay, both robots): with the move
    # ending with the lift (Walk2014's profile) the sole met the floor at +370..+430 mm/s, its swing's speed, and the
    # Cycloid-like's landings turned the robot +-50 deg/s (models/cycloid_like/README.md). 40 ms: about that delay,
    # the first and only value tried (not tuned to any result).
    swing_x_lead_s: float = 0.04
    # max_accel_m_s2, start_ramp_s, blend_s, max_x_m: design choices of the first gait (commit 0e88191), unchanged
    # since and not fitted to any result
    max_accel_m_s2: float = 0.5  # slew limit of the commanded forward speed
    start_ramp_s: float = 1.0  # sway and lift ramp up from 0 over this time after the start
    blend_s: float = 0.05  # a target jump at a support switch is blended out over this time
    com_x_rel_hip_m: float = 0.0  # CoM minus hip joint, forward, in the walk posture (calibrated, kinematics.py)
    max_x_m: float = 0.06  # |x| and |w| are kept below this (foot placement limit)
    # Walk2014 5.4 item 1.6: the commanded speed is multiplied by these before it drives the feet, so that the robot,
    # whose swing foot lands short of its target (not ground slip: see GAIT_PRESETS), reaches the commanded speed
    # (measured per robot: sim3d.walk_check.calibrate_speed)
    speed_scale_forward: float = 1.0  # for forward_mm_s > 0
    speed_scale_backward: float = 1.0  # for forward_mm_s < 0

    def __post_init__(self) -> None:
        for name in ("cycle_s", "hip_height_m", "com_height_m", "speed_scale_forward", "speed_scale_backward"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not 0 < self.mov_frac <= 0.5:
            raise ValueError(f"mov_frac must be in (0, 0.5], got {self.mov_frac}")
        if not self.foot_lift_m >= 0:
            raise ValueError(f"foot_lift_m must be >= 0, got {self.foot_lift_m}")
        if not 0 <= self.swing_x_lead_s < self.swing_s[1] - self.swing_s[0]:
            raise ValueError(f"swing_x_lead_s must be in [0, the swing's {self.swing_s[1] - self.swing_s[0]:g} s), "
                             f"got {self.swing_x_lead_s}")

    def feet_speed_m_s(self, forward_mm_s: float) -> float:
        """The speed the hips are driven at over the support foot (m/s) for a commanded forward speed (mm/s)."""
        scale = self.speed_scale_forward if forward_mm_s > 0 else self.speed_scale_backward
        return 1e-3 * forward_mm_s * scale

    @property
    def step_s(self) -> float:
        """Ts = T/2, the nominal length of one step."""
        return 0.5 * self.cycle_s

    @property
    def double_support_s(self) -> float:
        """D = T (1 - 2 movFrac), the total double support per cycle (D/2 per step)."""
        return self.cycle_s * (1.0 - 2.0 * self.mov_frac)

    @property
    def swing_s(self) -> tuple[float, float]:
        """(start, end) of the swing foot's lift, s into the step: [D/4, Ts - D/4]."""
        q = 0.25 * self.double_support_s
        return q, self.step_s - q

    @property
    def sagittal_swing_s(self) -> tuple[float, float]:
        """(start, end) of the swing foot's move along x, s into the step: the lift's start, swing_x_lead_s before
        its end (a foot-placement d sent before the end moves the foot, one sent after it does not)."""
        start, end = self.swing_s
        return start, end - self.swing_x_lead_s


@dataclass(frozen=True)
class GaitRobot:
    """What the gait needs to know about a robot (m), built from a RobotSpec by `from_spec`."""

    actuator_names: tuple[str, ...]
    leg: LegGeometry
    hip_offset_y_m: float  # hip joint from the torso's mid-plane, lateral (left leg +, right leg -)
    ankle_to_sole_m: float
    foot_centre_x_m: float  # foot centre forward of the ankle joint (the LIP's "centre of the support foot")
    foot_centre_y_m: float  # foot centre outwards of the ankle joint (left foot: +y)
    fsr_xy_m: dict[str, np.ndarray]  # per side: (4, 2) FSR (x, y) relative to the ankle, FSR_ORDER
    home_ctrl: np.ndarray  # actuator targets of the home posture (arms, head hold these)

    def leg_index(self, side: str) -> np.ndarray:
        return np.array([self.actuator_names.index(f"{side}_{j}") for j in LEG_JOINTS])

    @classmethod
    def from_spec(cls, spec: RobotSpec, home_ctrl: np.ndarray) -> GaitRobot:
        """From a sim3d.robot.specs.RobotSpec; home_ctrl = the actuator targets of its home keyframe."""
        if spec.hip_offset_x_m != 0.0:
            raise ValueError(f"{spec.name}: the gait assumes the hip points level with the torso origin in x")
        return cls(
            actuator_names=tuple(spec.actuator_names),
            leg=LegGeometry(thigh_m=spec.thigh_m, tibia_m=spec.tibia_m),
            hip_offset_y_m=spec.hip_offset_y_m,
            ankle_to_sole_m=spec.ankle_to_sole_m,
            foot_centre_x_m=float(spec.foot_centre_m("l")[0]),
            foot_centre_y_m=float(spec.foot_centre_m("l")[1]),
            fsr_xy_m={s: np.asarray(spec.fsr_pos_m(s), dtype=float)[:, :2] for s in SIDES},
            home_ctrl=np.asarray(home_ctrl, dtype=float).copy(),
        )


def check_command(forward_mm_s: float, placement_d: int | None) -> None:
    """ValueError unless the forward speed is finite and placement_d is None, -1, 0 or 1 (a WalkCommand's fields)."""
    if not math.isfinite(forward_mm_s):
        raise ValueError(f"forward speed must be finite, got {forward_mm_s} mm/s")
    if placement_d is not None and placement_d not in (-1, 0, 1):
        raise ValueError(f"placement_d must be -1, 0 or 1, got {placement_d}")


def support_offset_rad(ankle_offsets_lr_rad: tuple[float, float] | None, support: str) -> float:
    """The ankle-pitch offset of the support foot from per-foot offsets (left, right; None: no offset)."""
    if ankle_offsets_lr_rad is None:
        return 0.0
    return float(ankle_offsets_lr_rad[0 if support == "l" else 1])


@dataclass(frozen=True)
class WalkCommand:
    """One tick's command. forward_mm_s: walk speed (0 = mark time, < 0 backwards), mm/s.

    x_mm: the estimator's x (CoM minus support-foot centre, mm) for the w = x/1.2 rule; None = use kinematics.
    placement_d: the policy's d in {-1, 0, 1} (w changes by d * 5 mm per tick, eq 4); None = the w = x/1.2 rule.
    ankle_offsets_lr_rad: per-foot offsets (left, right) added to the support foot's ankle pitch (the controller's
      delta-f; + = toes down); the support foot's entry is chosen AFTER this tick's support switch (a switch never
      hands one foot's offset to the other). None = no offset.
    """

    forward_mm_s: float = 0.0
    x_mm: float | None = None
    placement_d: int | None = None
    ankle_offsets_lr_rad: tuple[float, float] | None = None

    def support_offset_rad(self, support: str) -> float:
        """The ankle-pitch offset for the given support foot."""
        return support_offset_rad(self.ankle_offsets_lr_rad, support)

    def __post_init__(self) -> None:
        check_command(self.forward_mm_s, self.placement_d)

    @classmethod
    def mark_time(cls) -> WalkCommand:
        return cls(0.0)


# ----------------------------------------------------------------------------------------------------------------
# The generator


class GaitState:
    """The gait's internal state, exposed for logging and for the estimator (m, s): named views of the state vector
    `v` that sim3d.control.gait_kernel updates in place (its S_* slots)."""

    tp_s = Slot(gk.S_TP)  # time since the last support switch
    elapsed_s = Slot(gk.S_ELAPSED)
    speed_m_s = Slot(gk.S_SPEED)  # slew-limited forward speed actually used
    x_m = Slot(gk.S_X)  # CoM minus support-foot centre (kinematic)
    w_m = Slot(gk.S_W)  # swing-foot centre minus CoM (the swing foot's commanded place)
    w_target_m = Slot(gk.S_W_TARGET)  # where the swing foot is going
    switches = Slot(gk.S_SWITCHES, int)
    last_step_s = Slot(gk.S_LAST_STEP)  # duration of the last completed step (NaN before the first)
    timeouts = Slot(gk.S_TIMEOUTS, int)
    reach_clamps = Slot(gk.S_REACH_CLAMPS, int)  # foot targets moved onto the reachable workspace
    blend_left_s = Slot(gk.S_BLEND_LEFT)
    d_applied = Slot(gk.S_D_APPLIED)  # the foot-placement d the last tick applied (0 after the move along x)
    swing_on_floor = Slot(gk.S_SWING_FLOOR, bool)  # the swing foot kept its place on the floor in the last tick
    w_shift_m = Slot(gk.S_W_SHIFT)  # the plan's own move of w in the last tick, as the foot came down with the CoM

    def __init__(self, support: str = "l") -> None:
        self.v = np.zeros(gk.N_STATE)
        self.v[gk.S_LAST_STEP] = math.nan
        self.v[gk.S_COP_Y] = math.nan
        self.support = support

    @property
    def support(self) -> str:
        """Support foot 'l' / 'r'."""
        return SIDES[int(self.v[gk.S_SUPPORT])]

    @support.setter
    def support(self, side: str) -> None:
        self.v[gk.S_SUPPORT] = SIDES.index(side)

    @property
    def cop_y_mm(self) -> float | None:
        """Coronal CoP of the last tick (mm; None: no contact)."""
        c = float(self.v[gk.S_COP_Y])
        return None if math.isnan(c) else c

    @property
    def blend(self) -> dict[str, np.ndarray]:
        """Per side, the target jump of the last switch still being blended out (m)."""
        return {side: self.v[gk.S_BLEND + 3 * i:gk.S_BLEND + 3 * i + 3].copy() for i, side in enumerate(SIDES)}


class Gait:
    """The walk generator. Call `step(readings, command)` once per 10 ms control tick; it returns actuator targets.

    Public read-outs: `support` ('l'/'r'), `t_ms` (gait time in the paper's cycle, 0 at right-support start, T/2 at
    left-support start), `x_mm`, `w_mm` (swing-foot centre minus CoM), `w_target_mm`, `state` (all internals),
    `last_foot_targets` (ankle positions relative to each hip joint, m).
    The tick's arithmetic is compiled (sim3d.control.gait_kernel.gait_tick); this class holds its parameters and state.
    """

    def __init__(self, robot: GaitRobot, params: GaitParams, first_support: str = "l") -> None:
        if first_support not in SIDES:
            raise ValueError(f"first_support must be 'l' or 'r', got {first_support!r}")
        self.robot = robot
        self.p = params
        self.state = GaitState(support=first_support)
        self._leg_idx = np.array([robot.leg_index(s) for s in SIDES], dtype=np.int64)  # (2, 6), LEG_JOINTS order
        self._fsr_y_m = np.ascontiguousarray([robot.fsr_xy_m[s][:, 1] for s in SIDES], dtype=float)  # (2, 4)
        self._home = np.ascontiguousarray(robot.home_ctrl, dtype=float)
        pv = np.zeros(gk.N_PARAMS)
        (q, lift_end), (_, x_end) = params.swing_s, params.sagittal_swing_s
        leg = robot.leg
        for slot, value in ((gk.P_STEP_S, params.step_s), (gk.P_SWING_Q, q), (gk.P_SWING_SPAN, lift_end - q),
                            (gk.P_SAGITTAL_SPAN, x_end - q), (gk.P_SWITCH_FRAC, params.switch_frac),
                            (gk.P_TIMEOUT_STEPS, params.timeout_steps), (gk.P_MAX_ACCEL, params.max_accel_m_s2),
                            (gk.P_W_RATIO, params.w_ratio),
                            (gk.P_MAX_X, params.max_x_m), (gk.P_START_RAMP, params.start_ramp_s),
                            (gk.P_SWAY_B, robot.hip_offset_y_m + params.stance_y_m + robot.foot_centre_y_m),
                            (gk.P_TAU, math.sqrt(params.com_height_m / G_M_S2)), (gk.P_SWAY_GAIN, params.sway_gain),
                            (gk.P_LIFT, params.foot_lift_m), (gk.P_BLEND_S, params.blend_s),
                            (gk.P_FOOT_Z, -(params.hip_height_m - robot.ankle_to_sole_m)),
                            (gk.P_COM_X_REL_HIP, params.com_x_rel_hip_m), (gk.P_CENTRE_X, robot.foot_centre_x_m),
                            (gk.P_STANCE_Y, params.stance_y_m), (gk.P_HIP_Y, robot.hip_offset_y_m),
                            (gk.P_THIGH, leg.thigh_m), (gk.P_TIBIA, leg.tibia_m),
                            (gk.P_ROLL_TO_PITCH, leg.hip_roll_to_pitch_m)):
            pv[slot] = value
        self._pv = pv
        self.last_targets = robot.home_ctrl.copy()

    # -- read-outs ------------------------------------------------------------------------------------------
    @property
    def support(self) -> str:
        return SIDES[int(self.state.v[gk.S_SUPPORT])]  # GaitState.support, one lookup less: read at every tick

    @property
    def swing(self) -> str:
        return "r" if self.state.support == "l" else "l"

    @property
    def t_ms(self) -> float:
        """Gait time in the paper's cycle (ms): [0, T/2) on the right foot, [T/2, T) on the left (clamped)."""
        ts = self.p.step_s
        tp = min(self.state.tp_s, ts - 1e-3)
        return 1000.0 * (tp + (0.0 if self.state.support == "r" else ts))

    @property
    def x_mm(self) -> float:
        return 1000.0 * self.state.x_m

    @property
    def w_mm(self) -> float:
        return 1000.0 * self.state.w_m

    @property
    def w_target_mm(self) -> float:
        return 1000.0 * self.state.w_target_m

    @property
    def last_foot_targets(self) -> dict[str, np.ndarray]:
        """The last tick's ankle targets (m from each hip joint, torso frame); {} before the first tick."""
        v = self.state.v
        if not v[gk.S_HAVE_FEET]:
            return {}
        return {side: v[gk.S_FEET + 3 * i:gk.S_FEET + 3 * i + 3].copy() for i, side in enumerate(SIDES)}

    def ankle_x_mm(self, angles_rad: np.ndarray, side: str) -> float:
        """Where this side's ankle is ahead of its hip joint (mm, torso frame; hip yaw taken as 0) for the joint
        angles angles_rad (actuator order: the encoders, the servo setpoints or targets), by the gait's
        closed-form leg (sim3d.robot.leg_ik.ankle_position_m): comparable with last_foot_targets' x."""
        _, roll, pitch, knee = np.asarray(angles_rad)[self.robot.leg_index(side)][:4]  # LEG_JOINTS order
        return 1e3 * ankle_position_m(self.robot.leg, roll, pitch, knee)[0]

    def lip(self, lip: LipParams) -> LipParams:
        """`lip` with this gait's walk cycle T (tuned to the robot's rocking): the estimator's and the controller's
        period, so that their eq-9 windows and t follow the gait's phase."""
        return replace(lip, period_ms=1000.0 * self.p.cycle_s)

    def in_mid_swing(self) -> bool:
        """The swing between MID_SWING_FRAC's bounds: where a scenario switches direction "mid-stride"."""
        lo, hi = MID_SWING_FRAC
        return lo <= self.swing_fraction() <= hi

    def swing_fraction(self, tp_s: float | None = None) -> float:
        """Progress of the swing in [0, 1] (0 before, 1 after the swing window of this step)."""
        return gk.swing_fraction(self._pv, self.state.tp_s if tp_s is None else float(tp_s))

    # -- sensing --------------------------------------------------------------------------------------------
    def coronal_cop_mm(self, readings: SensorReadings) -> float | None:
        """Coronal CoP over both feet (mm, origin midway between the ankles), from the FSRs and the encoders."""
        c = gk.coronal_cop_mm(self._pv, *self._readings(readings), self._leg_idx, self._fsr_y_m)
        return None if math.isnan(c) else c

    @staticmethod
    def _readings(r: SensorReadings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(encoders, left FSRs, right FSRs) as the kernel takes them (float64 vectors)."""
        return (np.asarray(r.encoders_rad, dtype=float), np.asarray(r.fsr_l_n, dtype=float),
                np.asarray(r.fsr_r_n, dtype=float))

    # -- one tick -------------------------------------------------------------------------------------------
    def step(self, readings: SensorReadings, command: WalkCommand) -> np.ndarray:
        """One 10 ms tick (the module docstring's steps 1-5): the actuator targets (rad)."""
        return self.step_with(readings, command.forward_mm_s, command.x_mm, command.placement_d,
                              command.ankle_offsets_lr_rad)

    def step_with(self, readings: SensorReadings, forward_mm_s: float, x_mm: float | None = None,
                  placement_d: int | None = None, ankle_offsets_lr_rad: tuple[float, float] | None = None,
                  torso_pitch_rad: float | None = None, w_mm: float | None = None) -> np.ndarray:
        """`step` on a command's fields, checked as WalkCommand checks them (the control loop's call at every
        tick, without building a WalkCommand). torso_pitch_rad (the estimate; None: the torso taken as upright):
        the swing foot lands in the ground frame, at the support foot plus x + w of the CoM, and is kept parallel
        to the ground (section V), so that a torso lean is not a step error
        (sim3d.control.gait_kernel.swing_in_ground_frame; issue 20). w_mm (with placement_d and x_mm; None: the gait's
        own): the policy's w after this tick's d, where the swing foot is aimed (sim3d.control.gait_kernel.gait_tick's
        has_w)."""
        check_command(forward_mm_s, placement_d)
        offset_l, offset_r = (0.0, 0.0) if ankle_offsets_lr_rad is None else ankle_offsets_lr_rad
        d = placement_d
        targets = np.empty(self._home.size)
        enc, fsr_l, fsr_r = self._readings(readings)
        status = gk.gait_tick(self.state.v, self._pv, enc, fsr_l, fsr_r, self._leg_idx, self._fsr_y_m, self._home,
                              self.p.feet_speed_m_s(forward_mm_s), x_mm is not None,
                              0.0 if x_mm is None else float(x_mm), d is not None, 0.0 if d is None else float(d),
                              float(offset_l), float(offset_r), targets, torso_pitch_rad is not None,
                              0.0 if torso_pitch_rad is None else float(torso_pitch_rad), w_mm is not None,
                              0.0 if w_mm is None else float(w_mm))
        if status == gk.UNREACHABLE:
            self._raise_unreachable(self.last_foot_targets)
        self.last_targets = targets
        return targets

    def targets_for(self, feet: dict[str, np.ndarray], ankle_offset_rad: float = 0.0) -> np.ndarray:
        """Actuator targets (rad) that put each ankle at feet[side] (m from its hip joint), feet flat."""
        arr = np.ascontiguousarray([feet[s] for s in SIDES], dtype=float)
        targets = np.empty_like(self._home)
        if gk.targets_for(self.state.v, self._pv, arr, float(ankle_offset_rad), self._leg_idx, self._home,
                          targets) == gk.UNREACHABLE:
            self._raise_unreachable(dict(zip(SIDES, arr, strict=True)))
        return targets

    def _raise_unreachable(self, feet: dict[str, np.ndarray]) -> None:
        """The UnreachableError of the first foot target the IK cannot reach after clamping
        (sim3d.robot.leg_ik.solve's)."""
        for side in SIDES:
            solve(self.robot.leg, *clamp_to_reach(self.robot.leg, *map(float, feet[side]))[0])
        raise AssertionError("the gait kernel reported an unreachable target that solves")

    def neutral_targets(self) -> np.ndarray:
        """The walk posture: both feet centred under the CoM at the walking hip height, no sway, no lift."""
        saved = (self.state.x_m, self.state.w_m)
        self.state.x_m = self.state.w_m = 0.0
        feet = np.empty((2, 3))
        gk.feet_m(self.state.v, self._pv, 0.0, 0.0, feet)
        self.state.x_m, self.state.w_m = saved
        return self.targets_for(dict(zip(SIDES, feet, strict=True)))


__all__ = [
    "DT_S",
    "GAIT_PRESETS",
    "Gait",
    "GaitParams",
    "GaitRobot",
    "GaitState",
    "WalkCommand",
    "lip_sway_m",
    "parabolic_return",
    "parabolic_step",
    "calibrate_com",
    "gait_params",
    "lip_cycle_s",
    "make_gait",
]


# ----------------------------------------------------------------------------------------------------------------
# Per-robot parameters


# cycle_s: T = 2 kappa sqrt(h/g) with kappa = 0.240 s / sqrt(0.26 m / g) = 1.474 from the real Nao (Walk2014: a
#   phase of 0.23-0.25 s at a 0.26 m CoM; the paper's T = 480 ms), i.e. the coronal LIP time constant sqrt(h/g) of
#   each model scaled alike (Froude scaling); h = the model's CoM height in the walk posture. See `lip_cycle_s`.
# hip_height_m (not in the presets): the robot's home posture, RobotSpec.home_hip_height_m: Walk2014's 0.23 m for
#   the Nao; for the Cycloid the same knee bend relative to its leg length.
# foot_lift_m: Walk2014's 12 mm for the Nao; scaled by leg length (150 / 203 mm) for the Cycloid.
# sway_gain: 0. Measured with `python -m tools.walk_table --seeds 3 --mark-seconds 10 --walk-seconds 10 --no-steps
#   [--gait sway_gain=1]`, before the speed scales (= 1): forward / backward speed reached at 100 mm/s, Nao-like
#   79.5 / -67.6 mm/s with gain 0 vs 62.9 / -42.4 with gain 1; Cycloid-like 61.9 / -50.3 vs 25.3 / +2.1 (it no
#   longer walks backwards); torso tilt 4.7 vs 6.4 deg (Nao). With the sway the CoP crosses early (0.8 Ts), which
#   cuts the sway short at every switch.
# T itself: `--cycle-factors 0.7,0.85,1,1.15,1.3` shows no resonance: the CoP-crossing step follows T (0.93 Ts),
#   no falls anywhere in 0.7-1.3 T_LIP; tilt grows with T (rock amplitude), speed tracking improves with T (scale 1).
WALK2014_KAPPA = 0.240 / math.sqrt(0.26 / G_M_S2)

# speed_scale_forward / _backward (Walk2014 5.4 item 1.6): measured with `python -m tools.walk_table --calibrate`
#   (sim3d.walk_check.calibrate_speed: 3 seeds x 10 s each way at +-100 mm/s, scale = command / reached, then
#   secant / false-position steps until within 5 %), on the walk the scenarios run: the gait inside
#   sim3d.control.controller.open_loop, whose swing foot lands at the estimated x + w in the ground frame, the plan
#   re-synchronised to the landed foot at each exchange (gait_kernel.switch). 2026-12-24 (mujoco 4.2.0): with scale 1
#   Nao-like 101.1 / -83.5 mm/s, Cycloid-like 75.4 / -97.8; with those scales (1.000 / 1.197, 1.249 / 1.000)
#   101.1 / -102.2 and 101.1 / -97.8. 2026-12-25 (the swing's x move ending swing_x_lead_s before its lift, the
#   Cycloid-like's armature by the rotor x ratio^2 rule): scale 1 102.4 / -84.6 and 71.0 / -93.7; with these
#   102.4 / -102.4 and 99.2 / -99.3 (on the shipped code `--speed-table 100`: 102.5 / -102.0, 100.3 / -98.9).
#   Before (to commit e4716b6) the scales were measured on the gait alone (sim3d.walk_check.run_walk(gait_only=True):
#   the plan's x for w, the swing foot in the torso frame), 1.333 / 1.585 and 1.632 / 1.607, with which the
#   scenarios' loop, whose exchange took the foot to be at the plan's w, walked at 76 / 52 mm/s (tools.scenario_speed).
#   The gait alone's swing foot lands short of its target (servo lag, kp/kv of the position actuators: Nao-like ~5 mm
#   of a 22 mm step, Cycloid-like ~8 mm of 20 mm); the loss is not ground slip (the support foot moves < 4 mm/s).
GAIT_PRESETS: dict[str, dict[str, float]] = {
    "nao_like": {"foot_lift_m": 0.012, "sway_gain": 0.0,
                 "speed_scale_forward": 1.000, "speed_scale_backward": 1.182},
    "cycloid_like": {"foot_lift_m": 0.009, "sway_gain": 0.0,
                     "speed_scale_forward": 1.338, "speed_scale_backward": 1.067},
}


def lip_cycle_s(com_height_m: float) -> float:
    """T = 2 kappa sqrt(h/g): the Nao's walk cycle (480 ms at h = 0.26 m) scaled with the coronal LIP time constant."""
    return 2.0 * WALK2014_KAPPA * math.sqrt(com_height_m / G_M_S2)


def calibrate_com(spec: RobotSpec, params: GaitParams, home_ctrl: np.ndarray, iterations: int = 4) -> GaitParams:
    """Set com_x_rel_hip_m and com_height_m from Pinocchio's CoM of the walk posture (torso upright, feet flat).

    The feet are placed so that the CoM is above the foot centre; as that moves the legs, a few fixed-point
    iterations settle it (to < 1e-6 m). Returns a copy of params with both fields set.
    """
    from sim3d.robot.kinematics import Kinematics  # Pinocchio; imported here so the pure gait logic does not need it

    kin = Kinematics(spec)
    robot = GaitRobot.from_spec(spec, home_ctrl)
    for _ in range(iterations):
        g = Gait(robot, params)
        q = kin.q_from_angles(g.neutral_targets())
        com = kin.com_m(q)
        sole_z = float(kin.sole_pose(q, "l").translation[2])
        params = replace(params, com_x_rel_hip_m=float(com[0]) - spec.hip_offset_x_m,
                         com_height_m=float(com[2]) - sole_z)
    return params


def gait_params(spec: RobotSpec, home_ctrl: np.ndarray, **overrides: float) -> GaitParams:
    """The chosen walk parameters of a robot: GAIT_PRESETS, CoM calibrated with Pinocchio, T from lip_cycle_s.

    overrides replace any GaitParams field; an overridden com_x_rel_hip_m / com_height_m / cycle_s is kept as given
    (otherwise the first two come from calibrate_com and cycle_s follows the calibrated CoM height)."""
    try:
        preset = GAIT_PRESETS[spec.name]
    except KeyError:
        raise KeyError(f"no gait preset for {spec.name!r}; valid robots: {', '.join(sorted(GAIT_PRESETS))}") from None
    base = {"hip_height_m": spec.home_hip_height_m, **preset, **overrides}
    p = GaitParams(cycle_s=base.pop("cycle_s", 0.48), com_height_m=spec.home_com_height_m, **base)
    cal = calibrate_com(spec, p, home_ctrl)
    p = replace(p, **{k: getattr(cal, k) for k in ("com_x_rel_hip_m", "com_height_m") if k not in overrides})
    if "cycle_s" not in overrides:
        p = replace(p, cycle_s=lip_cycle_s(p.com_height_m))
    return p


def make_gait(phys, **overrides: float) -> Gait:  # noqa: ANN001 (sim3d.robot.physics.Physics; not imported: no MuJoCo here)
    """The gait for a Physics wrapper's robot with the chosen parameters (see gait_params)."""
    if phys.spec.control_dt_s != DT_S:
        raise ValueError(f"{phys.spec.name}: control tick {phys.spec.control_dt_s} s, the gait runs at {DT_S} s")
    home = phys.model.key(phys.spec.home_keyframe).ctrl.copy()
    xml = phys.spec.robot_xml.stat()  # the calibration reads the robot file: a new version is calibrated again
    params = _gait_params_once(phys.spec, tuple(home.tolist()), tuple(sorted(overrides.items())),
                               (xml.st_mtime_ns, xml.st_size))
    return Gait(GaitRobot.from_spec(phys.spec, home), params)


@functools.lru_cache(maxsize=64)
def _gait_params_once(spec: RobotSpec, home: tuple[float, ...], overrides: tuple[tuple[str, float], ...],
                      robot_file_version: tuple[int, int]) -> GaitParams:
    """gait_params, worked out once per robot, home posture and overrides in a process (its Pinocchio calibration
    is the same for every episode; GaitParams is frozen)."""
    return gait_params(spec, np.array(home), **dict(overrides))
