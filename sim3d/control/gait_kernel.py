"""One control tick of the walk generator, compiled: the arithmetic of `sim3d.control.gait.Gait.step` (that module's
docstring describes what it does and why; this one only holds it in a form numba compiles).

The gait's state lives in one float64 vector (the `S_*` slots) and its parameters in another (`P_*`), which
`sim3d.control.gait` builds and reads back through `GaitState`. Support foot: 0 = left, 1 = right
(sim3d.robot.specs.SIDES). Native float arithmetic: the same seed gives the same trajectory with the same versions on
the same machine.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lipctl.params import SWING_STEP_MM
from sim3d.robot.leg_ik import REACH_MARGIN, SOLVED, ankle_kernel, clamp_kernel, solve_kernel
from sim3d.robot.sensors import MIN_CONTACT_FORCE_N, cop_kernel

DT_S = 0.01  # control tick (s): both robots' RobotSpec.control_dt_s, checked in sim3d.control.gait.make_gait
SWING_STEP_M = SWING_STEP_MM / 1000.0  # |d| of eq 4 per tick (lipctl.params.SWING_STEP_MM, in m)

# state slots (m, s; counters as floats; cop_y NaN = no contact)
(S_SUPPORT, S_TP, S_ELAPSED, S_SPEED, S_X, S_W, S_W_TARGET, S_SWITCHES, S_LAST_STEP, S_COP_Y, S_TIMEOUTS,
 S_REACH_CLAMPS, S_BLEND_LEFT, S_HAVE_FEET) = range(14)
S_BLEND = S_HAVE_FEET + 1  # 6 slots: the blend offsets of the left then the right ankle target (m)
S_FEET = S_BLEND + 6  # 6 slots: the last ankle targets (m from each hip joint), left then right
S_SWING_CORR = S_FEET + 6  # 3 slots: the swing target's ground-frame correction at landing (m, torso frame)
S_D_APPLIED = S_SWING_CORR + 3  # the d this tick's swing target took: the command's (also where P_MAX_X clamps
# the target), or 0 after the move along x
# where the swing foot went this tick, for the estimator's w (swing foot minus CoM): S_SWING_FLOOR 1 = it kept its
# place on the floor (before the lift and after it); else it moved with the policy's d (along x) or, coming down
# after that move, went with the CoM at the plan's w, which moved by S_W_SHIFT (m)
S_SWING_FLOOR = S_D_APPLIED + 1
S_W_SHIFT = S_SWING_FLOOR + 1
N_STATE = S_W_SHIFT + 1

# parameter slots (sim3d.control.gait.Gait fills them from GaitParams and GaitRobot)
(P_STEP_S, P_SWING_Q, P_SWING_SPAN, P_SWITCH_FRAC, P_TIMEOUT_STEPS, P_MAX_ACCEL, P_W_RATIO, P_MAX_X, P_START_RAMP,
 P_SWAY_B, P_TAU, P_SWAY_GAIN, P_LIFT, P_BLEND_S, P_FOOT_Z, P_COM_X_REL_HIP, P_CENTRE_X, P_STANCE_Y, P_HIP_Y, P_THIGH,
 P_TIBIA, P_ROLL_TO_PITCH, P_SAGITTAL_SPAN) = range(23)
N_PARAMS = P_SAGITTAL_SPAN + 1

UNREACHABLE = -1  # gait_tick's status when a leg target is out of reach after clamping: sim3d.control.gait raises


@njit(cache=True)
def parabolic_step(u: float) -> float:
    """0 -> 1 over u in [0, 1] at constant acceleration then constant deceleration (Walk2014 parabolicStep)."""
    u = min(1.0, max(0.0, u))
    return 2.0 * u * u if u < 0.5 else 1.0 - 2.0 * (1.0 - u) * (1.0 - u)


@njit(cache=True)
def parabolic_return(u: float) -> float:
    """0 -> 1 -> 0 over u in [0, 1]: two parabolic steps, up then down (the swing foot's lift)."""
    u = min(1.0, max(0.0, u))
    return parabolic_step(2.0 * u) if u < 0.5 else parabolic_step(2.0 * (1.0 - u))


@njit(cache=True)
def lip_sway_m(tp_s: float, step_s: float, tau_s: float, half_width_m: float) -> float:
    """Lateral CoM offset towards the support foot (m, >= 0) at time tp_s of a step of length step_s.

    The LIP with its pivot at the support-foot centre, half_width_m from the midline, that crosses the midline at
    tp = 0 and tp = step_s: y = b (1 - cosh((tp - Ts/2)/tau) / cosh(Ts/(2 tau))).
    """
    tp = min(max(tp_s, 0.0), step_s)
    return half_width_m * (1.0 - math.cosh((tp - 0.5 * step_s) / tau_s) / math.cosh(0.5 * step_s / tau_s))


@njit(cache=True)
def swing_fraction(p: np.ndarray, tp_s: float) -> float:
    """Progress of the swing (the foot's lift) in [0, 1] at tp_s into the step (0 before, 1 after its window)."""
    return min(1.0, max(0.0, (tp_s - p[P_SWING_Q]) / p[P_SWING_SPAN]))


@njit(cache=True)
def sagittal_fraction(p: np.ndarray, tp_s: float) -> float:
    """Progress of the swing foot's move along x in [0, 1] at tp_s into the step: it starts with the lift and ends
    GaitParams.swing_x_lead_s before it (P_SAGITTAL_SPAN), so that the foot is over its landing place as it comes
    down."""
    return min(1.0, max(0.0, (tp_s - p[P_SWING_Q]) / p[P_SAGITTAL_SPAN]))


@njit(cache=True)
def sign(side: int) -> float:
    return 1.0 if side == 0 else -1.0


@njit(cache=True)
def coronal_cop_mm(p: np.ndarray, enc: np.ndarray, fsr_l: np.ndarray, fsr_r: np.ndarray, leg_idx: np.ndarray,
                   fsr_y_m: np.ndarray) -> float:
    """The coronal CoP over both feet (mm, origin midway between the ankles; NaN: no contact), from the FSRs and
    each ankle's lateral place given by the encoders (hip yaw taken as 0)."""
    y = np.empty(2)
    for side in range(2):
        i = leg_idx[side]
        y[side] = sign(side) * p[P_HIP_Y] + ankle_kernel(p[P_THIGH], p[P_TIBIA], p[P_ROLL_TO_PITCH], enc[i[1]],
                                                         enc[i[2]], enc[i[3]])[1]
    mid = 0.5 * (y[0] + y[1])
    f, ys = np.empty(8), np.empty(8)
    for k in range(4):
        f[k], f[4 + k] = fsr_l[k], fsr_r[k]
        ys[k] = 1000.0 * (y[0] - mid + fsr_y_m[0, k])
        ys[4 + k] = 1000.0 * (y[1] - mid + fsr_y_m[1, k])
    return cop_kernel(f, ys, MIN_CONTACT_FORCE_N)


@njit(cache=True)
def feet_m(s: np.ndarray, p: np.ndarray, sway_m: float, lift_m: float, out: np.ndarray) -> None:
    """The two ankle targets (m from each hip joint; out (2, 3), left then right): the support foot under the
    hips by -x, the swing foot at w, both shifted by -sway, the swing foot lifted."""
    z = p[P_FOOT_Z]
    x_sup = p[P_COM_X_REL_HIP] - s[S_X] - p[P_CENTRE_X]
    x_sw = p[P_COM_X_REL_HIP] + s[S_W] - p[P_CENTRE_X]
    for side in range(2):
        y = sign(side) * p[P_STANCE_Y] - sway_m
        if side == int(s[S_SUPPORT]):
            out[side, 0], out[side, 1], out[side, 2] = x_sup, y, z
        else:
            out[side, 0], out[side, 1], out[side, 2] = x_sw, y, z + lift_m


@njit(cache=True)
def switch(s: np.ndarray, p: np.ndarray, new_support_x_m: float = math.nan) -> None:
    """Exchange support and swing feet (eqs 6-7), re-synchronise the step time and blend out the target jump.

    new_support_x_m (NaN: the plan): where the encoders put the new support ankle (its x from the hip joint, m, in
    the ground frame of the estimated torso pitch). The plan's x over the new support foot is then taken from it
    instead of the plan's w, so that the hips go on from where they are over the foot that has landed, upright
    (the ankle's x in the torso frame instead kept the torso's lean: the Nao-like walking backward tilted 11-18 deg
    against 7-10 deg, 3 seeds x 10 s). In the ground frame (has_pitch) the swing foot lands at the
    estimated x + w from the support foot, not at the plan's w; with the plan's w the blend then moved the hips back
    over the grounded foot by the difference, every step, and the scenarios' loop walked 40 % (Nao-like) and 73 %
    (Cycloid-like) slower than the gait alone at speed scale 1 (tools.walk_table --calibrate, 2026-12-24); keeping
    the plan's hips without re-synchronising lets the plan drift from the robot by the landing errors, step after
    step, until the Nao-like falls (4 of 6 walks in 10 s)."""
    x_old, w_old = s[S_X], s[S_W]
    s[S_LAST_STEP] = s[S_TP]
    s[S_SUPPORT] = 1.0 - s[S_SUPPORT]
    s[S_TP] = 0.0
    s[S_X], s[S_W] = -w_old, -x_old  # eqs 6-7: the feet stay where they are on the floor
    if not math.isnan(new_support_x_m):
        s[S_X] = p[P_COM_X_REL_HIP] - p[P_CENTRE_X] - new_support_x_m  # feet_m's x_sup, inverted
    s[S_W_TARGET] = s[S_W]
    s[S_SWITCHES] += 1.0
    for k in range(3):
        s[S_SWING_CORR + k] = 0.0
    if s[S_HAVE_FEET] != 0.0:
        after = np.empty((2, 3))
        feet_m(s, p, 0.0, 0.0, after)
        for side in range(2):
            for k in range(3):
                s[S_BLEND + 3 * side + k] = s[S_FEET + 3 * side + k] - after[side, k]
        s[S_BLEND_LEFT] = p[P_BLEND_S]


@njit(cache=True)
def swing_in_ground_frame(s: np.ndarray, feet: np.ndarray, x_sep_m: float, pitch_rad: float, progress: float,
                          landed: bool, support_x_m: float = math.nan) -> None:
    """Move the swing foot's target (feet, m from each hip joint, torso frame; in place) toward its place in the
    ground frame: the support foot's target plus the planned separation, its x taken as x_sep_m (the CoM's x over
    the support foot plus w), rotated into a torso pitched by pitch_rad (Ry, + = leaning forward). The move grows
    with progress (0 at lift-off: the foot where it is, 1 at touch-down: the lift's, swing_fraction, so that the
    correction, which turns the lifted foot's offset too, ends with the lift); once landed, the correction of the
    touch-down is held (S_SWING_CORR), so that a foot on the floor is not dragged by a changing pitch.
    support_x_m (NaN: the support foot's target): where the support ankle is (its x from the hip joint, m; the
    encoders'), to measure the separation from: the support leg trails its target while it carries the weight
    (Nao-like ~2.5 mm, Cycloid-like ~9 mm at touch-down walking at 100 mm/s), and a separation measured from the
    target lands the swing foot short by that much."""
    sup = int(s[S_SUPPORT])
    sw = 1 - sup
    if not landed:
        c, sn = math.cos(pitch_rad), math.sin(pitch_rad)
        dy = feet[sw, 1] - feet[sup, 1]
        dz = feet[sw, 2] - feet[sup, 2]
        sup_x = feet[sup, 0] if math.isnan(support_x_m) else support_x_m
        ground = (sup_x + c * x_sep_m - sn * dz, feet[sup, 1] + dy, feet[sup, 2] + sn * x_sep_m + c * dz)
        for k in range(3):
            s[S_SWING_CORR + k] = progress * (ground[k] - feet[sw, k])
    for k in range(3):
        feet[sw, k] = feet[sw, k] + s[S_SWING_CORR + k]


@njit(cache=True)
def targets_for(s: np.ndarray, p: np.ndarray, feet: np.ndarray, ankle_offset_rad: float, leg_idx: np.ndarray,
                home_ctrl: np.ndarray, out: np.ndarray, swing_offset_rad: float = 0.0) -> int:
    """Actuator targets (rad, into out) that put each ankle at feet[side] (m from its hip joint), feet parallel to
    the torso, the offset added to the support foot's ankle pitch and swing_offset_rad to the swing foot's (-pitch:
    parallel to the ground); a target outside the leg's workspace is clamped (leg_ik.clamp_kernel; counted in
    S_REACH_CLAMPS). Returns 0, or UNREACHABLE (not after clamping: a guard)."""
    out[:] = home_ctrl
    ang = np.empty(6)
    for side in range(2):
        x, y, z, clamped = clamp_kernel(p[P_THIGH], p[P_TIBIA], p[P_ROLL_TO_PITCH], feet[side, 0], feet[side, 1],
                                        feet[side, 2], REACH_MARGIN)
        if clamped:
            s[S_REACH_CLAMPS] += 1.0
        status, _ = solve_kernel(p[P_THIGH], p[P_TIBIA], p[P_ROLL_TO_PITCH], x, y, z, ang)
        if status != SOLVED:
            return UNREACHABLE
        ang[4] += ankle_offset_rad if side == int(s[S_SUPPORT]) else swing_offset_rad
        for k in range(6):
            out[leg_idx[side, k]] = ang[k]
    return 0


@njit(cache=True)
def gait_tick(s: np.ndarray, p: np.ndarray, enc: np.ndarray, fsr_l: np.ndarray, fsr_r: np.ndarray,
              leg_idx: np.ndarray, fsr_y_m: np.ndarray, home_ctrl: np.ndarray, v_cmd: float, has_x: bool,
              x_mm: float, has_d: bool, d: float, offset_l_rad: float, offset_r_rad: float,
              out: np.ndarray, has_pitch: bool = False, pitch_rad: float = 0.0, has_w: bool = False,
              w_mm: float = 0.0) -> int:
    """One 10 ms tick (sim3d.control.gait.Gait.step) at the commanded feet speed v_cmd (m/s, GaitParams.feet_speed_m_s):
    the targets go into out; returns 0, or UNREACHABLE. has_pitch: the swing foot is placed in the ground frame of
    a torso pitched by pitch_rad (the estimate) and kept parallel to the ground (swing_in_ground_frame). has_w (with
    has_d and has_x): the swing foot's target is w_mm, the policy's own w after this tick's d (the estimator's eq-4
    w, which the policy reads), instead of the gait's own start (-x of its plan at the switch) moved by the d's; on
    a switch tick -x_mm + d (eqs 6-7 on the estimate, as the estimator exchanges it)."""
    ts = p[P_STEP_S]
    s[S_TP] += DT_S
    s[S_ELAPSED] += DT_S

    # 1. support switch at the coronal CoP zero-crossing (or timeout)
    cop = coronal_cop_mm(p, enc, fsr_l, fsr_r, leg_idx, fsr_y_m)
    s[S_COP_Y] = cop
    on_other_foot = (not math.isnan(cop)) and (cop < 0.0 if s[S_SUPPORT] == 0.0 else cop > 0.0)
    switched = (on_other_foot and s[S_TP] >= p[P_SWITCH_FRAC] * ts) or s[S_TP] >= p[P_TIMEOUT_STEPS] * ts
    sup_ax = sup_az = math.nan  # ground frame: where the encoders put this tick's support ankle (after any switch)
    if has_pitch:
        i = leg_idx[1 - int(s[S_SUPPORT]) if switched else int(s[S_SUPPORT])]
        sup_ax, _, sup_az = ankle_kernel(p[P_THIGH], p[P_TIBIA], p[P_ROLL_TO_PITCH], enc[i[1]], enc[i[2]], enc[i[3]])
    if switched:
        if not on_other_foot:
            s[S_TIMEOUTS] += 1.0
        # the ground frame: the plan re-synchronised to the landed foot (see switch); NaN otherwise: the plan
        switch(s, p, math.cos(pitch_rad) * sup_ax + math.sin(pitch_rad) * sup_az)

    # 2. the commanded speed (calibrated for the distance lost per step by the caller), slew-limited
    dv = p[P_MAX_ACCEL] * DT_S
    s[S_SPEED] += min(dv, max(-dv, v_cmd - s[S_SPEED]))

    # 3. sagittal: hips at constant speed over the support foot; swing foot to its target
    s_prev = swing_fraction(p, s[S_TP] - DT_S)  # the lift's progress
    s_now = swing_fraction(p, s[S_TP])
    s[S_X] += s[S_SPEED] * DT_S
    x_prev = sagittal_fraction(p, s[S_TP] - DT_S)
    x_now = sagittal_fraction(p, s[S_TP])
    moving_x = x_prev < 1.0 and x_now > 0.0  # the swing foot moves along x (and a d moves it)
    if has_d and x_prev >= 1.0 and not switched:  # the move along x has ended: a d can no longer move the foot,
        if has_w:  # so it is not applied (the policy's w_mm carries it: take it out)
            w_mm -= d * SWING_STEP_MM
        d = 0.0
    s[S_D_APPLIED] = d if has_d else 0.0
    # after the move along x, until the lift ends, the foot comes down at the plan's w from the CoM: in the ground
    # frame placed from the estimated x (swing_in_ground_frame, whose blend is then 0.93-1), in the torso frame
    # carried by the hips; only in the ground frame without an estimated x is it placed from the plan's x over the
    # support foot, i.e. kept where it is. Before the lift and after it the foot is on the floor
    coming_down = (not moving_x) and s_prev < 1.0 and s_now > 0.0 and (has_x or not has_pitch)
    s[S_SWING_FLOOR] = 0.0 if moving_x or coming_down else 1.0
    s[S_W_SHIFT] = -s[S_SPEED] * DT_S if coming_down else 0.0
    if has_d and has_w and has_x:  # the policy's own w (the estimator's): one number for where the foot goes
        s[S_W_TARGET] = -1e-3 * x_mm + d * SWING_STEP_M if switched else 1e-3 * w_mm
    elif has_d:
        s[S_W_TARGET] += d * SWING_STEP_M
    else:  # on a switch tick the command's x is still measured from the old support foot: use the gait's own
        x_for_w = s[S_X] if (not has_x) or switched else 1e-3 * x_mm
        s[S_W_TARGET] = x_for_w / p[P_W_RATIO]
    max_x = p[P_MAX_X]
    s[S_W_TARGET] = min(max_x, max(-max_x, s[S_W_TARGET]))
    if moving_x:
        a0, a1 = parabolic_step(x_prev), parabolic_step(x_now)
        s[S_W] += (s[S_W_TARGET] - s[S_W]) * (a1 - a0) / max(1e-9, 1.0 - a0)
    else:  # foot on the ground, or coming down: its w in the plan falls back at the plan's speed (it keeps its
        # place in the plan's floor frame while the hips move on); coming down in the ground frame it is then placed
        # from the estimated x at this w (S_SWING_FLOOR above)
        s[S_W] -= s[S_SPEED] * DT_S
    s[S_X] = min(max_x, max(-max_x, s[S_X]))
    s[S_W] = min(max_x, max(-max_x, s[S_W]))

    # 4. lateral sway and foot lift, ramped in at the start
    ramp = min(1.0, s[S_ELAPSED] / p[P_START_RAMP]) if p[P_START_RAMP] > 0 else 1.0
    support = int(s[S_SUPPORT])
    tp = s[S_TP]
    if tp <= ts:
        sway = sign(support) * lip_sway_m(tp, ts, p[P_TAU], p[P_SWAY_B])
    else:  # late crossing: carry on towards the other foot as if the step had ended on time
        sway = -sign(support) * lip_sway_m(min(tp - ts, 0.5 * ts), ts, p[P_TAU], p[P_SWAY_B])
    sway *= p[P_SWAY_GAIN] * ramp
    lift = p[P_LIFT] * ramp * parabolic_return(s_now) if 0.0 < s_now < 1.0 else 0.0

    # 5. feet relative to the hip joints, then IK
    feet = np.empty((2, 3))
    feet_m(s, p, sway, lift, feet)
    if s[S_BLEND_LEFT] > 0.0:
        k = s[S_BLEND_LEFT] / p[P_BLEND_S]
        for side in range(2):
            for j in range(3):
                feet[side, j] = feet[side, j] + k * s[S_BLEND + 3 * side + j]
        s[S_BLEND_LEFT] = max(0.0, s[S_BLEND_LEFT] - DT_S)
    swing_offset = 0.0
    if has_pitch:
        x_over_support = 1e-3 * x_mm if has_x and not switched else s[S_X]
        # the separation is measured from where the encoders put the support ankle (sup_ax), not from its target,
        # which it trails while it carries the weight (until 2026-12-24 only with the policy's w: the ankle-only and
        # open loops' swing foot landed w = x / 16.8 ahead of the CoM at touch-down, Nao-like forward, not x / 1.2)
        swing_in_ground_frame(s, feet, x_over_support + s[S_W], pitch_rad, parabolic_step(s_now), s_prev >= 1.0,
                              sup_ax)
        swing_offset = -pitch_rad
    for side in range(2):
        for j in range(3):
            s[S_FEET + 3 * side + j] = feet[side, j]
    s[S_HAVE_FEET] = 1.0
    offset = offset_l_rad if support == 0 else offset_r_rad
    return targets_for(s, p, feet, offset, leg_idx, home_ctrl, out, swing_offset)
