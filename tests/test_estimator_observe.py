"""Kinematic observations (encoders + IMU tilt through Pinocchio) against MuJoCo's ground truth."""

import math

import numpy as np
import pytest

from sim3d.control.observe import ImuTiltFilter, KinematicObserver, rot_rp, tilt_from_acc, true_w_mm, true_x_mm
from sim3d.robot.physics import Physics
from sim3d.robot.sensors import read_sensors


def test_tilt_from_acc_and_rotation_agree():
    for roll, pitch in ((0.0, 0.0), (0.1, -0.2), (-0.3, 0.25)):
        acc_body = rot_rp(roll, pitch).T @ np.array([0.0, 0.0, 9.81])  # specific force at rest
        assert tilt_from_acc(acc_body) == pytest.approx((roll, pitch), abs=1e-12)


def test_tilt_filter_follows_the_gyro_and_ignores_nan():
    f = ImuTiltFilter(acc_gain=0.0, startup_ticks=0)
    f.update(np.array([0.0, 0.0, 9.81]), np.zeros(3))
    for _ in range(100):  # 0.1 rad/s about y for 1 s
        f.update(np.array([np.nan, 0.0, 9.81]), np.array([0.0, 0.1, 0.0]))
    assert f.pitch == pytest.approx(0.1, abs=1e-9) and f.bad_ticks == 100
    f.update(np.full(3, np.nan), np.full(3, np.nan))
    assert math.isfinite(f.pitch) and math.isfinite(f.roll)


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_kinematic_x_matches_truth_while_standing_and_pushed_by_the_ankles(robot):
    ph = Physics(robot)
    ph.reset("home", rng=np.random.default_rng(0), perturb_qpos_rad=0.02)
    obs = KinematicObserver(robot)
    errs = []
    for k in range(150):
        if k == 50:  # both ankles +0.03 rad: the body sways backward
            t = ph.targets_rad
            for s in "lr":
                t[ph.spec.actuator_names.index(f"{s}_ankle_pitch")] += 0.03
            ph.set_targets_rad(t)
        ph.tick()
        o = obs.observe(read_sensors(ph), "l")
        if k >= 30:
            errs.append((o.x_kin_mm - true_x_mm(ph, "l"), o.w_kin_mm - true_w_mm(ph, "l")))
    e = np.abs(np.array(errs))
    # measured 0.92 mm Nao-like, 0.83 Cycloid-like with the default foot-flat pitch (3.3 / 1.2 mm with
    # pitch_source='imu', the complementary filter's pitch lag x h, for which the former 5 mm bound was set)
    assert e.max() < 2.0


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_kinematic_velocity_and_foot_pitch_while_swaying(robot):
    """Standing, swayed by both ankles: xdot_kin (gyro + differenced encoders through the Jacobian) follows the
    true CoM velocity, and the foot-flat pitch is closer to the truth than the accelerometer's."""
    from sim3d.control.observe import true_xdot_mm_s

    ph = Physics(robot)
    ph.reset("home", rng=np.random.default_rng(1), perturb_qpos_rad=0.02)
    obs, obs_imu = KinematicObserver(robot), KinematicObserver(robot, pitch_source="imu", velocity=False)
    assert obs.velocity and obs.pitch_source == "foot"
    ev, ep, ep_imu = [], [], []
    for k in range(150):
        if k == 50:
            t = ph.targets_rad
            for s in "lr":
                t[ph.spec.actuator_names.index(f"{s}_ankle_pitch")] += 0.03
            ph.set_targets_rad(t)
        ph.tick()
        r = read_sensors(ph)
        o, o_imu = obs.observe(r, "l"), obs_imu.observe(r, "l")
        assert (o.xdot_kin_mm_s is None) == (k == 0) and o_imu.xdot_kin_mm_s is None
        if k >= 30:
            pitch = ph.truth.torso_rpy_rad()[1]
            ev.append(o.xdot_kin_mm_s - true_xdot_mm_s(ph, "l"))
            ep.append(o.pitch_rad - pitch)
            ep_imu.append(o_imu.pitch_rad - pitch)
    # stated bounds while the CoM sways at up to ~60 mm/s: xdot RMS error < 6 mm/s (measured 2.6 Nao-like, 0.5
    # Cycloid-like; the tick of the ankle step itself is 24 / 3.5 mm/s off, as the 10 ms encoder difference lags the
    # servos' jump) and < 5 mm/s on every tick from 100 ms after the step (measured 2.8 / 0.8); the foot-flat pitch
    # error RMS is below the accelerometer filter's
    ev = np.abs(np.array(ev))
    assert np.sqrt(np.mean(ev**2)) < 6.0
    assert ev[30:].max() < 5.0  # k >= 60
    assert np.sqrt(np.mean(np.square(ep))) < np.sqrt(np.mean(np.square(ep_imu)))


def test_observer_nan_encoders_and_bad_options():
    ph = Physics("nao_like")
    ph.reset("home")
    obs = KinematicObserver("nao_like")
    ph.tick()
    good = read_sensors(ph)
    obs.observe(good, "r")
    assert obs.observe(good, "r").xdot_kin_mm_s is not None
    bad = good._replace(encoders_rad=np.full_like(good.encoders_rad, np.nan))
    o = obs.observe(bad, "r")
    assert o.x_kin_mm is None and o.xdot_kin_mm_s is None and math.isfinite(o.pitch_rad)
    assert obs.observe(good, "r").xdot_kin_mm_s is None  # no joint rate across the lost reading
    assert math.isfinite(obs.observe(good, "r").xdot_kin_mm_s)
    with pytest.raises(ValueError, match="valid"):
        KinematicObserver("nao_like", pitch_source="guess")


def _pitch_filter_run(state, ticks, ref, imu_pitch, gyro_y, gyro_ok=True):
    """Run the 'foot' pitch filter for `ticks` ticks on constant inputs (roll 0, the observer's gains); the pitch."""
    from sim3d.control.observe import FOOT_TILT_GATE_RAD, pitch_update

    gyro = np.array([0.0, gyro_y, 0.0])
    for _ in range(ticks):
        p = pitch_update(state, ref, imu_pitch, gyro_ok, gyro, 0.0, 0.01, 0.05, FOOT_TILT_GATE_RAD["nao_like"])
    return p


def test_pitch_filter_carries_the_gyro_across_a_tilted_foot_and_never_latches_on_the_accelerometer():
    """A sole across an edge (the foot-flat pitch 25 mrad off) while the accelerometer reads 25 mrad the other way
    (the walk's accelerations): the torso's true pitch stays 0 and so does the filter's (it pulled toward the
    accelerometer before commit 66d8eda and then held the gate open once the foot was flat again); back on a flat
    foot the gate closes."""
    from sim3d.control.observe import GATE_START_TICKS, N_PITCH, P_TILTED

    state = np.zeros(N_PITCH)
    assert _pitch_filter_run(state, GATE_START_TICKS + 10, 0.0, -0.025, 0.0) == pytest.approx(0.0, abs=1e-12)
    p = _pitch_filter_run(state, 40, 0.025, -0.025, 0.0)  # the foot tilted: the gyro (0) alone
    assert abs(p) < 1e-9 and state[P_TILTED] == 40
    p = _pitch_filter_run(state, 5, 0.0, -0.025, 0.0)  # flat again
    assert abs(p) < 1e-9 and state[P_TILTED] == 0


def test_pitch_filter_learns_the_gyro_bias_while_the_foot_is_flat():
    """A gyro reading 0.01 rad/s too much (SENSOR_NOISE's bias) on a still torso with a flat foot: the filter's bias
    estimate approaches it, so that the gyro can carry the pitch over a tilted foot without running off."""
    from sim3d.control.observe import N_PITCH, P_BIAS

    state = np.zeros(N_PITCH)
    _pitch_filter_run(state, 2000, 0.0, 0.0, 0.01)  # 20 s
    assert state[P_BIAS] == pytest.approx(0.01, rel=0.05)
    p = _pitch_filter_run(state, 100, 0.03, 0.0, 0.01)  # then 1 s on a tilted foot: the biased gyro alone
    assert abs(p) < 0.002  # 10 mrad without the bias estimate


def test_pitch_filter_does_not_latch_on_its_first_value():
    """The filter's first value is the foot-flat pitch of the first reading; a sole that starts off the floor by a
    fraction of a degree (a perturbed reset) makes it 15 mrad off. Within the start-up the pull brings the pitch to
    the settled foot's, so the gate does not hold the difference as a tilted foot."""
    from sim3d.control.observe import GATE_START_TICKS, N_PITCH, P_TILTED

    state = np.zeros(N_PITCH)
    _pitch_filter_run(state, 1, 0.015, 0.0, 0.0)
    p = _pitch_filter_run(state, GATE_START_TICKS + 50, 0.0, 0.0, 0.0)
    assert abs(p) < 1e-3 and state[P_TILTED] == 0


def test_pitch_filter_pulls_again_after_the_gate_s_limit_and_without_a_gyro():
    """A disagreement beyond the gate that outlasts GATE_MAX_TICKS is taken for the pitch's own error (pulled toward
    the foot-flat pitch again); without a gyro reading nothing can carry the pitch, so the pull goes on at once."""
    from sim3d.control.observe import GATE_MAX_TICKS, GATE_START_TICKS, N_PITCH, P_TILTED

    state = np.zeros(N_PITCH)
    _pitch_filter_run(state, GATE_START_TICKS + 1, 0.0, 0.0, 0.0)
    assert abs(_pitch_filter_run(state, GATE_MAX_TICKS, 0.03, 0.0, 0.0)) < 1e-12  # the gyro alone
    assert _pitch_filter_run(state, 1, 0.03, 0.0, 0.0) == pytest.approx(0.05 * 0.03)  # pulled: the limit is past
    assert state[P_TILTED] == GATE_MAX_TICKS + 1
    p = _pitch_filter_run(state, 100, 0.03, 0.0, 0.0)  # within the gate once pulled there: held flat again
    assert p == pytest.approx(0.03, abs=2e-3) and state[P_TILTED] == 0
    state = np.zeros(N_PITCH)
    _pitch_filter_run(state, GATE_START_TICKS + 1, 0.0, 0.0, 0.0)
    assert _pitch_filter_run(state, 1, 0.03, 0.0, 0.0, gyro_ok=False) == pytest.approx(0.05 * 0.03)
