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
