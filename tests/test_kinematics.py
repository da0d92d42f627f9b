"""Pinocchio (loaded from the same MJCF) agrees with MuJoCo: CoM, foot/sole frames, velocities."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim3d.robot.kinematics import Kinematics, q_from_mujoco, qpos_from_pin, v_from_mujoco
from sim3d.robot.specs import ROBOTS, SIDES

ROBOT_NAMES = sorted(ROBOTS)


def random_qpos(m: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    qpos = np.zeros(m.nq)
    qpos[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    hinges = m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
    adr = m.jnt_qposadr[hinges]
    qpos[adr] = rng.uniform(m.jnt_range[hinges, 0], m.jnt_range[hinges, 1])
    return qpos


def random_moving_states(m: mujoco.MjModel, seed: int, n: int):  # noqa: ANN201 (generator of MjData)
    """n random configurations with random velocities, forwarded (the same MjData each time)."""
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        d.qpos[:] = random_qpos(m, rng)
        d.qvel[:] = rng.normal(size=m.nv)
        mujoco.mj_forward(m, d)
        yield d


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_pinocchio_matches_mujoco_com_and_foot_frames_100_random_configs(name):
    kin = Kinematics(name)
    m = mujoco.MjModel.from_xml_path(str(kin.spec.robot_xml))
    d = mujoco.MjData(m)
    assert kin.model.nq == m.nq and kin.model.nv == m.nv
    assert kin.total_mass_kg() == pytest.approx(kin.spec.mass_kg, abs=1e-9)
    rng = np.random.default_rng(11)
    frames = [kin.spec.foot_body(s) for s in SIDES] + [kin.spec.sole_site(s) for s in SIDES] + ["torso"]
    worst_pos = worst_rot = worst_com = 0.0
    for _ in range(100):
        d.qpos[:] = random_qpos(m, rng)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        q = q_from_mujoco(d.qpos)
        worst_com = max(worst_com, np.abs(kin.com_m(q) - d.subtree_com[m.body("torso").id]).max())
        for f in frames:
            pose = kin.frame_pose(q, f)
            if f.endswith("_sole"):
                pos, rot = d.site_xpos[m.site(f).id], d.site_xmat[m.site(f).id].reshape(3, 3)
            else:
                pos, rot = d.xpos[m.body(f).id], d.xmat[m.body(f).id].reshape(3, 3)
            worst_pos = max(worst_pos, np.abs(pose.translation - pos).max())
            worst_rot = max(worst_rot, np.abs(pose.rotation - rot).max())
    assert worst_com < 1e-9
    assert worst_pos < 1e-9
    assert worst_rot < 1e-9


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_velocity_mapping_foot_twist(name):
    kin = Kinematics(name)
    m = mujoco.MjModel.from_xml_path(str(kin.spec.robot_xml))
    for d in random_moving_states(m, seed=5, n=10):
        q, v = q_from_mujoco(d.qpos), v_from_mujoco(d.qpos, d.qvel)
        for s in SIDES:
            body = m.body(kin.spec.foot_body(s)).id
            vel6 = np.zeros(6)  # [angular; linear] at the body frame origin, world-aligned
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, body, vel6, 0)
            twist = kin.frame_jacobian(q, kin.spec.foot_body(s)) @ v  # [linear; angular], world-aligned
            np.testing.assert_allclose(twist[:3], vel6[3:], atol=1e-9)
            np.testing.assert_allclose(twist[3:], vel6[:3], atol=1e-9)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSubtreeCom(m, d, jac, m.body("torso").id)
        np.testing.assert_allclose(kin.com_vel_m_s(q, v), jac @ d.qvel, atol=1e-9)


def test_kinematics_share_the_model_not_the_data():
    a, b = Kinematics("nao_like"), Kinematics("nao_like")
    assert a.model is b.model and a.data is not b.data  # the MJCF is parsed once per process
    assert Kinematics("cycloid_like").model is not a.model
    q = a.q_from_angles({"l_knee": 0.8})
    a.forward(q)
    b.forward(b.neutral())
    assert not np.allclose(a.data.com[0], b.data.com[0])


def test_configuration_round_trip_and_named_angles():
    kin = Kinematics("nao_like")
    rng = np.random.default_rng(2)
    qpos = rng.normal(size=kin.model.nq)
    qpos[3:7] /= np.linalg.norm(qpos[3:7])
    np.testing.assert_array_equal(qpos_from_pin(q_from_mujoco(qpos)), qpos)
    q = kin.q_from_angles({"l_knee": 0.5, "l_hip_yaw": -0.2}, base_pos_m=(0, 0, 0.3))
    assert q[kin.q_idx("l_knee")] == 0.5
    assert q[kin.q_idx("r_hip_yaw")] == -0.2  # the Nao's coupled HipYawPitch
    with pytest.raises(KeyError, match="valid"):
        kin.q_idx("l_toe")
    # leg geometry in the torso frame: straight legs put the sole hip_z + thigh + tibia + foot below the torso
    s = kin.spec
    sole = kin.frame_in_torso(kin.neutral(), s.sole_site("l")).translation
    np.testing.assert_allclose(
        sole, (0, s.hip_offset_y_m, -(s.hip_offset_z_m + s.thigh_m + s.tibia_m + s.ankle_to_sole_m)), atol=1e-12
    )


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_pinocchio_reads_the_same_inertias_kinetic_energy(name):
    """Same masses, CoMs, inertia tensors and armature: the kinetic energy of random motions agrees."""
    kin = Kinematics(name)
    m = mujoco.MjModel.from_xml_path(str(kin.spec.robot_xml))
    mass_matrix = np.zeros((m.nv, m.nv))
    for d in random_moving_states(m, seed=9, n=20):
        mujoco.mj_fullM(m, d, mass_matrix)  # includes the joint armature
        e_mj = 0.5 * d.qvel @ mass_matrix @ d.qvel
        q, v = q_from_mujoco(d.qpos), v_from_mujoco(d.qpos, d.qvel)
        upper = pin.crba(kin.model, kin.data, q)  # Pinocchio adds model.armature (read from the MJCF) too
        e_pin = 0.5 * v @ (np.triu(upper) + np.triu(upper, 1).T) @ v
        assert e_pin == pytest.approx(e_mj, rel=1e-9)
