"""Kinematic observations (encoders + IMU tilt through Pinocchio) against MuJoCo's ground truth."""

import math

import numpy as np
import pytest

from sim3d.observe import ImuTiltFilter, KinematicObserver, rot_rp, tilt_from_acc, true_w_mm, true_x_mm
from sim3d.physics import Physics
from sim3d.sensors import read_sensors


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
    # stated bound 5 mm (measured 3.8 Nao-like, 1.3 Cycloid-like: the complementary filter's pitch lag x h)
    assert e.max() < 5.0
