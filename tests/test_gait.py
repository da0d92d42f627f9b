"""Walk generator logic (sim3d.control.gait) on synthetic sensor readings: no MuJoCo needed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lipctl.params import W_RATIO
from sim3d.control import gait_kernel
from sim3d.control.gait import (
    DT_S,
    Gait,
    GaitParams,
    GaitRobot,
    WalkCommand,
    lip_sway_m,
    parabolic_return,
    parabolic_step,
)
from sim3d.robot.leg_ik import LegGeometry
from sim3d.robot.sensors import SensorReadings
from sim3d.robot.specs import LEG_JOINTS

NAMES = tuple(f"{s}_{j}" for s in ("l", "r") for j in LEG_JOINTS) + ("head_pitch",)
FSR = np.array([[0.07025, 0.0299], [0.07025, -0.0231], [-0.03025, 0.0299], [-0.02965, -0.0191]])
ROBOT = GaitRobot(
    actuator_names=NAMES,
    leg=LegGeometry(thigh_m=0.100, tibia_m=0.1029),
    hip_offset_y_m=0.050,
    ankle_to_sole_m=0.04519,
    foot_centre_x_m=0.02,
    foot_centre_y_m=0.0044,
    fsr_xy_m={"l": FSR, "r": FSR * [1, -1]},
    home_ctrl=np.zeros(len(NAMES)),
)
PARAMS = GaitParams(cycle_s=0.48, hip_height_m=0.23, foot_lift_m=0.012, com_height_m=0.26, start_ramp_s=0.2)


def readings(gait: Gait, on: str) -> SensorReadings:
    """All weight on foot `on` ('l', 'r' or 'both'); encoders = the last targets (perfect servos)."""
    w = {"l": 1.0 if on in ("l", "both") else 0.0, "r": 1.0 if on in ("r", "both") else 0.0}
    return SensorReadings(
        fsr_l_n=np.full(4, 13.0 * w["l"]),
        fsr_r_n=np.full(4, 13.0 * w["r"]),
        imu_acc_m_s2=np.array([0, 0, 9.81]),
        imu_gyro_rad_s=np.zeros(3),
        encoders_rad=gait.last_targets,
    )


def step_until_switch(g: Gait, on: str, cmd: WalkCommand | None = None, max_ticks: int = 500):
    """Step with the weight on `on` until the support foot changes; (ticks taken, the last targets). Fails (never
    hangs) when no switch comes within max_ticks (5 s, beyond the 3-step timeout)."""
    start = g.support
    for n in range(1, max_ticks + 1):
        targets = g.step(readings(g, on), cmd or WalkCommand())
        if g.support != start:
            return n, targets
    raise AssertionError(f"no support switch within {max_ticks} ticks")


def test_profiles_start_and_end_at_rest() -> None:
    assert parabolic_step(0.0) == 0.0 and parabolic_step(1.0) == 1.0 and parabolic_step(0.5) == 0.5
    assert parabolic_return(0.0) == 0.0 and parabolic_return(1.0) == 0.0 and parabolic_return(0.5) == 1.0
    u = np.linspace(0, 1, 1001)
    assert np.all(np.diff([parabolic_step(v) for v in u]) >= 0)
    ts, tau, b = 0.24, math.sqrt(0.26 / 9.81), 0.05
    assert lip_sway_m(0.0, ts, tau, b) == pytest.approx(0.0, abs=1e-15)
    assert lip_sway_m(ts, ts, tau, b) == pytest.approx(0.0, abs=1e-15)
    peak = lip_sway_m(ts / 2, ts, tau, b)
    assert peak == pytest.approx(b * (1 - 1 / math.cosh(ts / (2 * tau))))
    # the LIP with its pivot at the foot centre: p = y - tau^2 y'' stays at b over the whole step
    t = np.linspace(0.01, ts - 0.01, 50)
    y = np.array([lip_sway_m(v, ts, tau, b) for v in t])
    h = 1e-5
    ydd = np.array([(lip_sway_m(v + h, ts, tau, b) - 2 * lip_sway_m(v, ts, tau, b) + lip_sway_m(v - h, ts, tau, b))
                    / h**2 for v in t])
    assert np.allclose(y - tau**2 * ydd, b, atol=1e-4)


def test_coronal_cop_sign_follows_the_loaded_foot() -> None:
    g = Gait(ROBOT, PARAMS)
    g.step(readings(g, "both"), WalkCommand())
    assert g.coronal_cop_mm(readings(g, "l")) > 40
    assert g.coronal_cop_mm(readings(g, "r")) < -40
    assert g.coronal_cop_mm(readings(g, "none")) is None


def test_switch_waits_for_three_quarters_then_follows_the_cop() -> None:
    g = Gait(ROBOT, PARAMS, first_support="l")
    ts = PARAMS.step_s
    # the CoP is on the right foot from the first tick: the switch must wait for 3/4 of the step
    n, _ = step_until_switch(g, "r")
    assert n * DT_S == pytest.approx(math.ceil(0.75 * ts / DT_S - 1e-9) * DT_S)
    assert g.t_ms == pytest.approx(0.0)  # right support starts the cycle: t re-synchronised to 0
    # a late crossing: support lasts until the CoP moves, t clamps below T/2
    for _ in range(int(1.5 * ts / DT_S)):
        g.step(readings(g, "r"), WalkCommand())
    assert g.support == "r" and g.t_ms < 0.5 * PARAMS.cycle_s * 1000
    g.step(readings(g, "l"), WalkCommand())
    assert g.support == "l" and g.t_ms == pytest.approx(1000 * ts)
    assert g.state.last_step_s == pytest.approx(1.5 * ts + DT_S, abs=DT_S / 2)


def test_timeout_forces_a_switch_when_stuck_on_one_foot() -> None:
    g = Gait(ROBOT, PARAMS, first_support="l")
    n, _ = step_until_switch(g, "l")
    assert n * DT_S == pytest.approx(PARAMS.timeout_steps * PARAMS.step_s, abs=DT_S * 1.01)
    assert g.state.timeouts == 1


def run_rock(g: Gait, cmd_at, seconds: float) -> list[np.ndarray]:
    """Alternate the CoP at the nominal step period; return the targets of every tick."""
    out = []
    for k in range(int(round(seconds / DT_S))):
        t = k * DT_S
        on = "l" if int(t / PARAMS.step_s + 0.5) % 2 == 0 else "r"
        out.append(g.step(readings(g, on), cmd_at(t)).copy())
    return out


def test_forward_walk_moves_the_hips_over_the_feet_and_reverses_smoothly() -> None:
    g = Gait(ROBOT, PARAMS)
    xs = []

    def cmd(t: float) -> WalkCommand:
        xs.append(g.state.speed_m_s)
        return WalkCommand(forward_mm_s=100.0 if t < 2.03 else -100.0)

    tg = np.array(run_rock(g, cmd, 4.0))
    assert max(xs) == pytest.approx(0.1) and min(xs) == pytest.approx(-0.1)
    # no jump in any joint target between two ticks (servos could not follow one): at most the Nao's knee servo's
    # no-load speed, 6.4 rad/s, 0.064 rad per 10 ms (the knee's fastest is 6.1 rad/s since the swing's move along x
    # ends 40 ms before its lift, GaitParams.swing_x_lead_s; 5.8 before)
    assert np.abs(np.diff(tg[5:], axis=0)).max() < 0.064
    assert g.state.switches >= 14


def test_speed_scales_multiply_the_command_per_direction() -> None:
    from dataclasses import replace

    p = replace(PARAMS, speed_scale_forward=1.25, speed_scale_backward=1.5, max_accel_m_s2=100.0)
    assert p.feet_speed_m_s(100.0) == pytest.approx(0.125)
    assert p.feet_speed_m_s(-100.0) == pytest.approx(-0.15)
    assert p.feet_speed_m_s(0.0) == 0.0
    g = Gait(ROBOT, p)
    g.step(readings(g, "l"), WalkCommand(forward_mm_s=-40.0))
    assert g.state.speed_m_s == pytest.approx(-0.06)  # the feet move at the scaled speed
    with pytest.raises(ValueError, match="speed_scale_backward"):
        replace(PARAMS, speed_scale_backward=0.0)


def test_mark_time_keeps_the_feet_under_the_hips_and_lifts_the_swing_foot() -> None:
    g = Gait(ROBOT, PARAMS)
    lifts, xs = [], []
    for k in range(200):
        on = "l" if int(k * DT_S / PARAMS.step_s + 0.5) % 2 == 0 else "r"
        g.step(readings(g, on), WalkCommand.mark_time())
        f = g.last_foot_targets
        lifts.append(f[g.swing][2] - f[g.support][2])
        xs.append(abs(g.state.x_m) + abs(g.state.w_m))
    assert max(lifts) == pytest.approx(PARAMS.foot_lift_m, rel=0.05)
    assert max(xs) < 1e-12


def test_ankle_offset_goes_to_the_support_ankle_only() -> None:
    g0, g1 = Gait(ROBOT, PARAMS), Gait(ROBOT, PARAMS)
    a = g0.step(readings(g0, "both"), WalkCommand())
    b = g1.step(readings(g1, "both"), WalkCommand(ankle_offsets_lr_rad=(0.05, 0.05)))
    diff = b - a
    sup = NAMES.index(f"{g1.support}_ankle_pitch")
    assert diff[sup] == pytest.approx(0.05)
    assert np.count_nonzero(np.abs(diff) > 1e-12) == 1


def test_per_foot_offsets_follow_the_support_after_a_switch() -> None:
    g = Gait(ROBOT, PARAMS, first_support="l")
    cmd = WalkCommand(ankle_offsets_lr_rad=(0.01, 0.03))
    _, tg = step_until_switch(g, "r", cmd)
    base = g.targets_for(g.last_foot_targets)  # same feet, no offset
    assert tg[NAMES.index("r_ankle_pitch")] - base[NAMES.index("r_ankle_pitch")] == pytest.approx(0.03)
    assert tg[NAMES.index("l_ankle_pitch")] == pytest.approx(base[NAMES.index("l_ankle_pitch")])


def test_swing_target_is_the_commanded_x_over_1_2() -> None:
    """Section V-B's rule w = x / W_RATIO on the x the command carries (the estimator's): 12 mm -> 10 mm."""
    g = Gait(ROBOT, PARAMS, first_support="l")
    g.step(readings(g, "l"), WalkCommand(x_mm=12.0))
    assert g.support == "l"  # no switch on the first tick
    assert 1e-3 * 12.0 / W_RATIO < PARAMS.max_x_m  # the foot-placement limit does not bite
    assert g.state.w_target_m == pytest.approx(1e-3 * 12.0 / W_RATIO)
    assert g.w_target_mm == pytest.approx(10.0)


def test_on_a_switch_tick_the_swing_target_comes_from_the_gaits_own_x() -> None:
    """The command's x (the estimator's) is still measured from the old support foot on the tick the gait switches;
    the new swing foot's target then follows the gait's own x in the new frame (eqs 6-7: x = -w), not that x."""
    g = Gait(ROBOT, PARAMS, first_support="l")
    cmd = WalkCommand(x_mm=30.0)
    step_until_switch(g, "r", cmd)
    assert g.state.w_target_m == pytest.approx(g.state.x_m / W_RATIO)
    assert g.state.w_target_m != pytest.approx(1e-3 * 30.0 / W_RATIO)
    g.step(readings(g, "r"), cmd)  # the next tick: the command's x again
    assert g.state.w_target_m == pytest.approx(1e-3 * 30.0 / W_RATIO)


def test_policy_d_moves_the_swing_target_by_5_mm_per_tick() -> None:
    g = Gait(ROBOT, PARAMS)
    g.step(readings(g, "l"), WalkCommand(placement_d=0))
    w0 = g.w_target_mm
    for _ in range(3):
        g.step(readings(g, "l"), WalkCommand(placement_d=1))
    assert g.w_target_mm - w0 == pytest.approx(15.0)
    with pytest.raises(ValueError):
        WalkCommand(placement_d=2)


@pytest.mark.parametrize("pitch_rad", [None, 0.0])  # the torso frame; the ground frame of an upright torso
def test_a_d_after_the_move_along_x_is_not_applied_and_the_gait_says_where_the_swing_foot_went(pitch_rad) -> None:
    """A d moves the swing foot only while its move along x lasts (GaitParams.sagittal_swing_s): after it the gait
    applies none (d_applied 0, the target as it was; until 2026-12-25 such a d changed the target, not the foot, and
    the 'model' estimator still added it). It reports where the foot went, for the estimator's w: on the floor
    before the lift and after it; coming down, at the plan's w from the CoM (placed from the estimated x in the
    ground frame, carried by the hips in the torso frame), which moves back at the plan's speed (w_shift_m);
    placed from the plan's x (no estimate in the ground frame) it stays on the floor."""
    g = Gait(ROBOT, PARAMS, first_support="l")
    start_s, end_s = PARAMS.sagittal_swing_s
    lift_end_s = PARAMS.swing_s[1]
    seen = {"before": False, "during": False, "after": False}
    while g.state.tp_s + 0.01 < PARAMS.step_s:  # the weight stays on the left foot: no switch (nor timeout)
        tp_before = g.state.tp_s
        g.step_with(readings(g, "l"), 100.0, 12.0, 1, w_mm=10.0,  # the policy read w = 5 mm and sends d = +1
                    torso_pitch_rad=pitch_rad)
        speed_m_s = g.state.speed_m_s  # slew-limited from 0 (max_accel_m_s2), > 0 after the first tick
        if tp_before >= end_s - 1e-9:  # the whole tick after the move's end
            seen["after"] = True
            assert g.state.d_applied == 0.0
            assert g.w_target_mm == pytest.approx(5.0)  # the w the policy read, without the d
            coming_down = tp_before < lift_end_s - 1e-9  # with the hips (torso frame) or the estimated x
            assert g.state.swing_on_floor == (not coming_down)
            assert g.state.w_shift_m == pytest.approx(-speed_m_s * 0.01 if coming_down else 0.0)
            assert speed_m_s > 0.0
        else:
            assert g.state.d_applied == 1.0
            assert g.w_target_mm == pytest.approx(10.0)
            moving = g.state.tp_s > start_s
            seen["during" if moving else "before"] = True
            assert g.state.swing_on_floor == (not moving) and g.state.w_shift_m == 0.0
    assert g.support == "l" and all(seen.values()), seen
    if pitch_rad is not None:  # the ground frame without an estimated x: the foot stays where the plan puts it
        g = Gait(ROBOT, PARAMS, first_support="l")
        checked = 0
        while g.state.tp_s + 0.01 < lift_end_s:
            g.step_with(readings(g, "l"), 100.0, torso_pitch_rad=pitch_rad)
            if g.state.tp_s > end_s + 0.01:
                assert g.state.swing_on_floor and g.state.w_shift_m == 0.0
                checked += 1
        assert checked > 0  # ticks between the move's end and the lift's


def test_targets_beyond_the_leg_or_above_the_hip_are_clamped() -> None:
    """The compiled IK clamps, as the servos stop: a target beyond the straight leg onto its reach, one above the hip
    joint (the torso pitch estimate far off, a robot already falling) below it; each counted, neither raises."""
    g = Gait(ROBOT, PARAMS)
    far = {"l": np.array([0.3, 0.05, -0.1]), "r": np.array([0.0, -0.05, -0.18])}
    targets = g.targets_for(far)
    assert g.state.reach_clamps == 1 and np.all(np.isfinite(targets))
    above = g.targets_for({"l": np.array([0.0, 0.05, 0.01]), "r": np.array([0.0, -0.05, -0.18])})
    assert g.state.reach_clamps == 2 and np.all(np.isfinite(above))


def test_state_slots_read_and_write_the_kernel_state() -> None:
    g = Gait(ROBOT, PARAMS, first_support="r")
    assert g.support == g.state.support == "r" and g.state.cop_y_mm is None and math.isnan(g.state.last_step_s)
    assert g.last_foot_targets == {}
    g.step(readings(g, "r"), WalkCommand())
    assert set(g.last_foot_targets) == {"l", "r"} and g.state.cop_y_mm is not None
    g.state.x_m = 0.01
    assert g.x_mm == pytest.approx(10.0) and g.state.v[gait_kernel.S_X] == 0.01
    assert g.state.v[gait_kernel.S_SUPPORT] == 1.0  # the right foot (sim3d.robot.specs.SIDES order)


def _ground_frame(v: np.ndarray, pitch_rad: float) -> np.ndarray:
    """A torso-frame vector (x, y, z) in the ground frame of a torso pitched by pitch_rad (Ry, + leaning forward)."""
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.array([c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]])


def test_without_a_pitch_lean_the_ground_frame_swing_is_the_torso_frame_plan() -> None:
    g0, g1 = Gait(ROBOT, PARAMS, first_support="l"), Gait(ROBOT, PARAMS, first_support="l")
    for _ in range(30):  # the gait's own x (no estimate): nothing to change at pitch 0 but where the separation is
        g0.step_with(readings(g0, "l"), 100.0)  # measured from: the support ankle's encoders (here its last
        g1.step_with(readings(g1, "l"), 100.0, torso_pitch_rad=0.0)  # target, 1 mm behind this tick's at 100 mm/s)
        a, b = g0.last_foot_targets, g1.last_foot_targets
        np.testing.assert_allclose(b["l"], a["l"], atol=1e-12)  # the support foot
        assert np.all(np.abs(b["r"] - a["r"]) <= 1e-3 + 1e-12)  # m: that 1 mm at most, no rotation (a 0.06 rad
        # lean moves the landing ~14 mm)


@pytest.mark.parametrize("pitch_rad", [-0.06, 0.04])
def test_a_leaning_torso_lands_the_swing_foot_at_x_plus_w_in_the_ground_frame_parallel_to_it(pitch_rad) -> None:
    """Issue 20: the landing from the support foot and the estimated x (w = x / 1.2) in the ground frame, the swing
    foot parallel to the ground; in the torso frame (pitch not given) a lean of 0.06 rad moves it ~14 mm."""
    x_mm = 24.0
    g, g_torso = Gait(ROBOT, PARAMS, first_support="l"), Gait(ROBOT, PARAMS, first_support="l")
    while g.swing_fraction() < 1.0:
        tg = g.step_with(readings(g, "l"), 0.0, x_mm, torso_pitch_rad=pitch_rad)
        tt = g_torso.step_with(readings(g_torso, "l"), 0.0, x_mm)
    assert g.support == "l" and g.state.switches == 0
    f = g.last_foot_targets
    sep = _ground_frame(f["r"] - f["l"], pitch_rad)  # swing ankle from the support ankle, ground frame
    assert g.state.w_m == pytest.approx(1e-3 * x_mm / W_RATIO)  # landed at the target w
    assert 1e3 * sep[0] == pytest.approx(x_mm + x_mm / W_RATIO, abs=1e-9)  # CoM's x over the support + w
    assert 1e3 * sep[2] == pytest.approx(0.0, abs=1e-9)  # level with the support foot on the ground
    ft = g_torso.last_foot_targets
    torso_sep = _ground_frame(ft["r"] - ft["l"], pitch_rad)
    assert abs(1e3 * (torso_sep[0] - sep[0])) > 4.0  # what the torso-frame plan gets wrong under this lean
    i = NAMES.index("r_ankle_pitch")  # parallel to the ground: the torso's pitch taken off the swing ankle
    assert tg[i] - g.targets_for(f)[i] == pytest.approx(-pitch_rad)
    assert tt[i] == pytest.approx(g_torso.targets_for(ft)[i])
    # once down, the foot's correction stays that of its landing while the estimate of the lean moves on
    correction = g.last_foot_targets["r"] - g_torso.last_foot_targets["r"]
    g.step_with(readings(g, "l"), 0.0, x_mm, torso_pitch_rad=pitch_rad + 0.05)
    g_torso.step_with(readings(g_torso, "l"), 0.0, x_mm)
    np.testing.assert_allclose(g.last_foot_targets["r"] - g_torso.last_foot_targets["r"], correction, atol=1e-12)


def test_with_the_policys_w_the_swing_target_is_that_w_and_on_a_switch_minus_the_estimated_x() -> None:
    """Issue 21: with foot placement the swing foot goes where the policy's own w (the estimator's eq-4 w plus this
    tick's d) says, not to the gait's start (-x of its plan at the switch) moved by the d's; on a switch tick to
    -x + d, x the estimate from the old support foot (eqs 6-7, as the estimator exchanges it)."""
    g = Gait(ROBOT, PARAMS, first_support="l")
    for _ in range(5):
        g.step_with(readings(g, "l"), 0.0, 12.0, 1, w_mm=-7.0)
        assert g.w_target_mm == pytest.approx(-7.0)
    while True:
        before = g.support
        g.step_with(readings(g, "r"), 0.0, 20.0, -1, w_mm=33.0)
        if g.support != before:
            break
    assert g.w_target_mm == pytest.approx(-20.0 - 5.0)  # -x + d x 5 mm
    assert g.w_target_mm != pytest.approx(-1e3 * g.state.x_m)  # not the gait's own x's exchange
    g2 = Gait(ROBOT, PARAMS, first_support="l")  # without w_mm: the d's count from the gait's start, as before
    g2.step_with(readings(g2, "l"), 0.0, 12.0, 0)
    w0 = g2.w_target_mm
    g2.step_with(readings(g2, "l"), 0.0, 12.0, 1)
    assert g2.w_target_mm - w0 == pytest.approx(5.0)


def test_with_the_policys_w_the_landing_is_measured_from_where_the_support_ankle_is() -> None:
    """Issue 21: the support leg trails its target while it carries the weight; with the policy's w the swing foot's
    ground-frame place is the support ankle the encoders show plus x + w, so a support ankle 9 mm behind its target
    moves the swing target by those 9 mm."""
    x_mm, w_mm, lag_m = 15.0, 10.0, 0.009

    def lagging(g: Gait) -> SensorReadings:
        r = readings(g, "l")
        enc = np.array(g.last_targets, dtype=float)
        feet = g.last_foot_targets
        if feet:  # the left (support) ankle's encoders where its target is 9 mm further back
            lagged = dict(feet)
            lagged["l"] = feet["l"] + [-lag_m, 0.0, 0.0]
            idx = [NAMES.index(f"l_{j}") for j in LEG_JOINTS]
            enc[idx] = g.targets_for(lagged)[idx]
        return r._replace(encoders_rad=enc)

    g = Gait(ROBOT, PARAMS, first_support="l")
    while g.swing_fraction() < 1.0:
        g.step_with(lagging(g), 0.0, x_mm, 0, torso_pitch_rad=0.0, w_mm=w_mm)
    f = g.last_foot_targets
    assert 1e3 * (f["r"][0] - (f["l"][0] - lag_m)) == pytest.approx(x_mm + w_mm, abs=0.05)  # from the ankle
    assert 1e3 * (f["r"][0] - f["l"][0]) == pytest.approx(x_mm + w_mm - 9.0, abs=0.05)  # not from its target


def test_the_exchange_takes_the_landed_foot_where_the_encoders_put_it() -> None:
    """Ground frame, the CoM 10 mm behind the plan (servo lag): the swing foot lands at the estimated x + w, so
    short of where the plan thinks it is. At the exchange the plan's x over the new support foot comes from the
    encoders (gait_kernel.switch): over the next ticks the support ankle moves back under the hips at the walk's
    speed only (1 mm a 10 ms tick at 100 mm/s). Until 2026-12-24 the plan took the foot to be at its w, and the
    switch's blend pulled the hips back by the difference within 50 ms. (With a lean the blend also brings the
    torso upright over the foot: the plan is an upright one.)"""
    pitch_rad = 0.0
    g = Gait(ROBOT, PARAMS, first_support="l")
    for _ in range(200):  # walk on the left foot until the CoP crosses, after the swing foot has landed
        on = "l" if g.state.tp_s < 0.85 * g.p.step_s else "r"
        g.step_with(readings(g, on), 100.0, 1e3 * g.state.x_m - 10.0, torso_pitch_rad=pitch_rad)
        if g.state.switches:
            break
    assert g.support == "r" and g.state.switches == 1
    xs = []
    for _ in range(6):
        xs.append(g.last_foot_targets["r"][0])
        g.step_with(readings(g, "r"), 100.0, 1e3 * g.state.x_m, torso_pitch_rad=pitch_rad)
    moves_mm = 1e3 * np.diff(xs)
    assert np.all(np.abs(moves_mm + 1.0) < 0.3), moves_mm
