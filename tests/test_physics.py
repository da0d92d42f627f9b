"""sim3d.robot.physics: named readings, control ticks, servo speed limit, obstacles, ground truth, errors."""

from __future__ import annotations

import numpy as np
import pytest

from sim3d.robot.physics import Box, Physics, build_model, servo_ramp
from sim3d.robot.specs import G_M_S2, get_robot


def test_get_robot_lists_valid_names():
    with pytest.raises(KeyError, match="cycloid_like, nao_like"):
        get_robot("asimo")
    assert get_robot("nao_like").lip.h_mm == 300.0
    assert get_robot("cycloid_like").lip.foot_mm == 106.0


def test_readings_shapes_and_tick_length():
    phys = Physics("nao_like")
    n = len(phys.spec.actuator_names)
    assert phys.fsr_n("l").shape == (4,) and phys.fsr_n("r").shape == (4,) and phys.fsr_all_n().shape == (8,)
    assert phys.imu_acc_m_s2().shape == (3,) and phys.imu_gyro_rad_s().shape == (3,)
    assert phys.encoders_rad().shape == (n,)
    np.testing.assert_allclose(phys.encoders_rad(), phys.targets_rad, atol=1e-9)  # home: targets = posture
    phys.tick()
    assert phys.time_s == pytest.approx(0.010)
    with pytest.raises(ValueError, match="targets"):
        phys.set_targets_rad(np.zeros(n + 1))
    with pytest.raises(KeyError):
        phys.fsr_n("x")
    with pytest.raises(KeyError, match="valid keyframes: home"):
        phys.reset("crouch")


def test_perturbed_reset_needs_an_rng_and_is_reproducible():
    phys = Physics("cycloid_like")
    with pytest.raises(ValueError, match="rng"):
        phys.reset("home", perturb_qpos_rad=0.01)
    phys.reset("home", rng=np.random.default_rng(7), perturb_qpos_rad=0.01)
    a = phys.data.qpos.copy()
    phys.reset("home", rng=np.random.default_rng(7), perturb_qpos_rad=0.01)
    np.testing.assert_array_equal(a, phys.data.qpos)
    phys.reset("home")
    assert 0 < np.abs(a - phys.data.qpos).max() <= 0.01


def test_servo_speed_limit_ramps_the_target():
    phys = Physics("nao_like")
    i = phys.spec.actuator_names.index("l_knee")
    t = phys.targets_rad
    t[i] += 1.0
    phys.set_targets_rad(t)
    k0 = phys.data.ctrl[i]
    phys.tick()
    speed = phys.spec.actuator_speed_rad_s[i]
    assert phys.data.ctrl[i] - k0 == pytest.approx(speed * 0.010, rel=1e-9)
    fast = Physics("nao_like", servo_speed_limit=False)
    fast.set_targets_rad(t)
    fast.tick()
    assert fast.data.ctrl[i] == pytest.approx(t[i])


def test_servo_ramp_rows_are_the_per_step_clipped_moves_until_the_targets_are_reached():
    rng = np.random.default_rng(3)
    ctrl, target = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    target[2] = ctrl[2]  # one joint already there
    max_step = rng.uniform(0.05, 0.5, 6)
    rows = servo_ramp(ctrl, target, max_step, 50)
    c, expected = ctrl.copy(), []
    while np.any(c != target):  # the rule: ctrl += clip(target - ctrl, -max_step, max_step) per physics step
        c = c + np.clip(target - c, -max_step, max_step)
        expected.append(c.copy())
    assert 1 < len(expected) < 50
    np.testing.assert_array_equal(rows, np.array(expected))  # bit for bit, and it stops once there
    assert servo_ramp(ctrl, target, max_step, 2).shape == (2, 6)  # at most n rows
    assert servo_ramp(target, target, max_step, 10).shape == (0, 6)
    assert servo_ramp(ctrl, target, max_step, 0).shape == (0, 6) == servo_ramp(ctrl, target, max_step, -3).shape


def test_sensed_block_equals_the_named_readings():
    phys = Physics("cycloid_like")
    phys.reset("home", rng=np.random.default_rng(0), perturb_qpos_rad=0.02)
    phys.step(300)
    fl, fr, acc, gyro, enc = phys.sensed()
    for got, want in ((fl, phys.fsr_n("l")), (fr, phys.fsr_n("r")), (acc, phys.imu_acc_m_s2()),
                      (enc, phys.encoders_rad())):
        np.testing.assert_array_equal(got, want)
    assert fl.sum() + fr.sum() > 10.0  # standing: the feet carry the robot
    assert np.linalg.norm(gyro) < 0.2  # the mean rate over the 300 ms of settling
    phys.step(10)
    assert np.linalg.norm(phys.sensed()[3] - phys.imu_gyro_rad_s()) < 1e-2  # standing: near the sample
    phys.reset("home")
    np.testing.assert_array_equal(phys.sensed()[3], phys.imu_gyro_rad_s())  # after a reset: the sample


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_the_gyro_integrated_over_a_walk_follows_the_torso_pitch(robot):
    """The sensed gyro is the mean rate over each tick: integrated alone through 3 s of open-loop walking it stays
    within 3 mrad of MuJoCo's torso pitch (the instantaneous gyro, sampled at 100 Hz, can drift by several mrad)."""
    import math

    from sim3d.scenario import ControllerChoice, make_walker
    from sim3d.step_obstacle import StepObstacle

    walker = make_walker(StepObstacle(height_mm=0.0), robot, ControllerChoice("off"), seed=0)
    truth = walker.phys.truth
    pitch = sampled = truth.torso_rpy_rad()[1]  # at the state of the first reading (the reset's)
    assert not walker.tick()
    for _ in range(300):  # each reading: the rate since the previous one's state
        roll = truth.torso_rpy_rad()[0]
        mean, sample = walker.phys.sensed()[3], walker.phys.imu_gyro_rad_s()
        pitch += 0.01 * (math.cos(roll) * mean[1] - math.sin(roll) * mean[2])
        sampled += 0.01 * (math.cos(roll) * sample[1] - math.sin(roll) * sample[2])
        assert not walker.tick()
    true_pitch = truth.torso_rpy_rad()[1]  # the state the next reading describes: where the last interval ends
    roll = truth.torso_rpy_rad()[0]
    mean, sample = walker.phys.sensed()[3], walker.phys.imu_gyro_rad_s()
    pitch += 0.01 * (math.cos(roll) * mean[1] - math.sin(roll) * mean[2])
    sampled += 0.01 * (math.cos(roll) * sample[1] - math.sin(roll) * sample[2])
    err, err_sampled = abs(pitch - true_pitch), abs(sampled - true_pitch)
    # the instantaneous gyro's drift depends on the walk (2026-12-24's open loop, 3 s from seed 0: 1.1 mrad on the
    # Cycloid-like); the mean rate's bound does not
    assert err < 3e-3, (err, err_sampled)


def test_torso_tilt_is_nan_for_a_nan_orientation_not_a_fall_angle():
    phys = Physics("nao_like")
    assert phys.truth.torso_tilt_rad() < 0.05
    phys.data.xmat[phys.truth._torso, 8] = np.nan
    assert np.isnan(phys.truth.torso_tilt_rad())


def test_obstacle_box_is_added_to_the_scene_not_the_robot():
    box = Box("step", pos_m=(0.0, 0.0, 0.01), half_size_m=(0.2, 0.3, 0.01))
    m = build_model("nao_like", obstacles=[box])
    assert m.geom("step_geom").size[2] == pytest.approx(0.01)
    assert m.body("step").parentid[0] == 0
    with pytest.raises(ValueError, match="half sizes"):
        build_model("nao_like", obstacles=[Box("bad", (0, 0, 0), (0.1, 0.0, 0.1))])
    # the robot stands on a 2 cm slab: the soles rest on its top and the FSRs carry the weight
    phys = Physics("nao_like", obstacles=[box])
    phys.reset("home")
    phys.data.qpos[2] += 0.02
    for _ in range(100):
        phys.tick()
    assert phys.truth.sole_pos_m("l")[2] == pytest.approx(0.02, abs=2e-4)
    assert any("step_geom" in c for c in phys.truth.contacts())
    assert phys.fsr_all_n().sum() == pytest.approx(phys.spec.mass_kg * G_M_S2, rel=0.01)


def test_truth_knocked_over_robot_touches_the_floor_with_a_non_foot_geom():
    phys = Physics("nao_like")
    phys.reset("home")
    assert not phys.truth.non_foot_floor_contact()
    phys.data.qvel[0] = 1.5  # shove the torso forward at 1.5 m/s
    for _ in range(200):
        phys.tick()
    assert phys.truth.non_foot_floor_contact()
    assert phys.truth.torso_tilt_rad() > np.radians(45)
    assert phys.warnings() == {}


def test_truth_com_and_feet_at_home():
    phys = Physics("nao_like")
    phys.reset("home")
    com = phys.truth.com_m()
    assert com[2] == pytest.approx(phys.spec.home_com_height_m, abs=1e-3)
    assert phys.truth.foot_pos_m("l")[1] > 0 > phys.truth.foot_pos_m("r")[1]
    assert phys.truth.torso_tilt_rad() < 1e-6
    np.testing.assert_allclose(phys.truth.torso_quat_wxyz(), (1, 0, 0, 0), atol=1e-9)
    for _ in range(50):
        phys.tick()
    f = sum(phys.truth.foot_contact_force_n(s) for s in "lr")
    assert f[2] == pytest.approx(phys.spec.mass_kg * G_M_S2, rel=1e-3)


def test_fsrs_read_the_load_on_the_sole_not_a_riser_pushing_on_the_toe():
    """Toes 0.5 mm into a 4 mm step's riser: the riser pushes on each toe face. The FSRs read the normal forces of
    the floor's contacts on the soles (the sole's load), not the riser's push."""
    import mujoco

    from sim3d.robot.physics import step_box
    from sim3d.step_obstacle import leading_toe_x_m

    phys = Physics("nao_like", obstacles=[step_box(0.004, leading_toe_x_m("nao_like") - 0.0005)])
    phys.reset("home")
    m, d = phys.model, phys.data
    phys.tick()  # the riser pushes the robot off within ~20 ms: read it on the first tick
    floor, riser, f6 = 0.0, 0.0, np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        names = {m.geom(d.contact[i].geom1).name, m.geom(d.contact[i].geom2).name}
        if "floor" in names:
            floor += f6[0]
        elif "step_geom" in names:
            riser += f6[0]
    assert riser > 2.0  # the riser pushes the toes
    assert phys.fsr_all_n().sum() == pytest.approx(floor, abs=0.01)  # (times cos(foot tilt): within 1e-3 N)


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])  # the Cycloid-like has no joint equality
def test_a_perturbed_reset_keeps_the_hip_coupling_and_stands_on_the_floor(robot):
    phys = Physics(robot)
    m, d = phys.model, phys.data
    for seed in range(3):
        phys.reset("home", rng=np.random.default_rng(seed), perturb_qpos_rad=0.01, perturb_qvel=0.01)
        yaw = [d.qpos[m.jnt_qposadr[m.joint(j).id]] for j in ("l_hip_yaw", "r_hip_yaw")]
        if m.neq:
            assert yaw[0] == yaw[1]  # the equality constraint holds from the start (in position: the docstring)
        corners = phys.sole_corners_m()[:, 2, :]
        assert corners.min() == pytest.approx(0.0, abs=1e-12) and corners.max() > 1e-4  # one on, others above


def test_targets_are_clipped_to_the_ranges_as_numpy_clips():
    ph = Physics("nao_like")
    lo, hi = ph.model.actuator_ctrlrange[:, 0], ph.model.actuator_ctrlrange[:, 1]
    rng = np.random.default_rng(0)
    for _ in range(200):
        t = rng.uniform(lo - 1.0, hi + 1.0)
        t[rng.random(t.size) < 0.05] = np.nan
        ph.set_targets_rad(t)
        assert np.array_equal(ph.targets_rad, np.clip(t, lo, hi), equal_nan=True)
