"""Both MuJoCo models: compile, survive random control, stand in `home`, weigh themselves, match their spec."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim3d.robot.physics import SOLE_FIELDS, Physics, build_model
from sim3d.robot.specs import FSR_ORDER, G_M_S2, ROBOTS, SIDES, get_robot

ROBOT_NAMES = sorted(ROBOTS)


@pytest.fixture(scope="module", params=ROBOT_NAMES)
def standing(request):
    """Each robot after 10 s standing in `home` (targets = home), with the max torso tilt over those 10 s."""
    phys = Physics(request.param)
    phys.reset("home")
    max_tilt = 0.0
    for _ in range(1000):
        phys.tick()
        max_tilt = max(max_tilt, phys.truth.torso_tilt_rad())
    return phys, max_tilt


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_scene_compiles_with_the_contract_names(name):
    spec = get_robot(name)
    m = build_model(name)
    assert m.opt.timestep == spec.physics_dt_s
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert tuple(m.actuator(i).name for i in range(m.nu)) == spec.actuator_names
    for a in spec.actuator_names:
        assert m.actuator(a).trntype == mujoco.mjtTrn.mjTRN_JOINT
        assert m.joint(m.actuator(a).trnid[0]).name == a  # actuators are named as their joints
        assert m.sensor(f"{a}_pos").type == mujoco.mjtSensor.mjSENS_JOINTPOS
    for s in SIDES:
        for j in spec.leg_joints(s):
            m.joint(j)
        m.body(spec.foot_body(s))
        m.site(spec.sole_site(s))
        for n in spec.fsr_sensors(s):  # the FSR points are marked by sites; their readings come from the sole
            assert m.site(n).bodyid[0] == m.body(spec.foot_body(s)).id
        # one contact sensor per sole: every contact of the foot's collision geom, the foot first (normal outward)
        sensor = m.sensor(spec.sole_load_sensor(s))
        assert sensor.type == mujoco.mjtSensor.mjSENS_CONTACT and sensor.dim % SOLE_FIELDS == 0
        assert sensor.objtype[0] == mujoco.mjtObj.mjOBJ_GEOM and m.geom(int(sensor.objid[0])).name == \
            f"{s}_foot_collision"
        assert sensor.reftype[0] == mujoco.mjtObj.mjOBJ_UNKNOWN  # with anything
    assert m.sensor(spec.imu_acc_sensor).type == mujoco.mjtSensor.mjSENS_ACCELEROMETER
    assert m.sensor(spec.imu_gyro_sensor).type == mujoco.mjtSensor.mjSENS_GYRO
    imu = m.site(spec.imu_site)
    assert m.body(int(imu.bodyid[0])).name == spec.torso_body
    np.testing.assert_allclose(imu.pos, spec.imu_pos_in_torso_m, atol=1e-12)
    assert m.joint(spec.root_joint).type == mujoco.mjtJoint.mjJNT_FREE
    assert m.body(m.joint(spec.root_joint).bodyid[0]).name == spec.torso_body
    m.key("home")


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_random_control_across_the_ranges_two_seconds_no_warning(name):
    phys = Physics(name, servo_speed_limit=False)
    phys.reset("home")
    rng = np.random.default_rng(3)
    lo, hi = phys.model.actuator_ctrlrange.T
    for _ in range(200):  # 2 s of 100 Hz ticks, a new uniform target anywhere in each control range each tick
        phys.set_targets_rad(rng.uniform(lo, hi))
        phys.tick()
    assert phys.warnings() == {}
    assert np.all(np.isfinite(phys.data.qpos)) and np.all(np.isfinite(phys.data.qvel))
    assert phys.time_s == pytest.approx(2.0)


def test_standing_ten_seconds_torso_tilt_below_two_degrees(standing):
    phys, max_tilt = standing
    assert np.degrees(max_tilt) < 2.0
    # 8 foot contacts (the soles' box vertices), governed by the foot class (priority): solref 0.005, condim 3, mu 0.7
    d = phys.data
    assert d.ncon == 8
    for i in range(d.ncon):
        assert d.contact.solref[i][0] == pytest.approx(0.005)
        assert d.contact.dim[i] == 3 and d.contact.friction[i][0] == pytest.approx(0.7)
    assert not phys.truth.non_foot_floor_contact()
    assert phys.warnings() == {}


def test_standing_fsr_sum_is_the_weight_and_cop_is_under_the_com(standing):
    phys, _ = standing
    weight = phys.spec.mass_kg * G_M_S2
    f = phys.fsr_all_n()
    assert np.all(f > 0)  # all 8 sensing points carry load
    assert abs(f.sum() - weight) / weight < 0.01
    d, m = phys.data, phys.model
    pts = np.array([d.site_xpos[m.site(n).id] for s in SIDES for n in phys.spec.fsr_sensors(s)])
    cop = (f[:, None] * pts).sum(axis=0) / f.sum()
    com = phys.truth.com_m()
    assert np.hypot(*(cop[:2] - com[:2])) < 0.002


def test_accelerometer_reads_plus_g_upright(standing):
    phys, _ = standing
    acc = phys.imu_acc_m_s2()
    assert acc[2] == pytest.approx(G_M_S2, rel=1e-3)
    assert np.hypot(acc[0], acc[1]) < 0.05 * G_M_S2
    assert np.linalg.norm(phys.imu_gyro_rad_s()) < 1e-3


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_mass_and_link_lengths_match_the_spec(name):
    spec = get_robot(name)
    m = build_model(name)
    d = mujoco.MjData(m)
    torso = m.body("torso").id
    assert m.body_subtreemass[torso] == pytest.approx(spec.mass_kg, abs=1e-6)
    for s in SIDES:
        sg = 1 if s == "l" else -1
        pelvis = m.body(f"{s}_pelvis")
        assert pelvis.parentid[0] == torso
        np.testing.assert_allclose(pelvis.pos, spec.hip_pos_in_torso_m(s), atol=1e-9)
        # hip yaw, roll, pitch meet in one point; ankle pitch and roll in another
        for b in (f"{s}_hip", f"{s}_thigh", f"{s}_foot"):
            np.testing.assert_allclose(m.body(b).pos, 0.0, atol=1e-12)
        np.testing.assert_allclose(m.body(f"{s}_tibia").pos, (0, 0, -spec.thigh_m), atol=1e-9)
        np.testing.assert_allclose(m.body(f"{s}_ankle").pos, (0, 0, -spec.tibia_m), atol=1e-9)
        np.testing.assert_allclose(m.site(spec.sole_site(s)).pos, (0, 0, -spec.ankle_to_sole_m), atol=1e-9)
        np.testing.assert_allclose(m.jnt_axis[m.joint(f"{s}_hip_yaw").id], spec.hip_yaw_axis(s), atol=1e-9)
        for n, p in zip(spec.fsr_sensors(s), spec.fsr_pos_m(s), strict=True):
            np.testing.assert_allclose(m.site(n).pos, p, atol=1e-9)
        # the sole is the collision box (the visual sole the same size); the FSR rectangle lies inside it, on its
        # bottom face, and its centre is the LIP's foot centre
        g = m.geom(f"{s}_foot_collision")
        assert g.type == mujoco.mjtGeom.mjGEOM_BOX
        hx, hy, hz = g.size
        assert 2 * hx == pytest.approx(spec.sole_length_m, abs=1e-9)
        assert 2 * hy == pytest.approx(spec.sole_width_m, abs=1e-9)
        np.testing.assert_allclose(np.r_[g.pos[:2], g.pos[2] - hz], spec.sole_centre_m(s), atol=1e-9)
        vis = m.geom(f"{s}_sole_visual")
        np.testing.assert_allclose(vis.size[:2], g.size[:2], atol=1e-9)
        np.testing.assert_allclose(vis.pos[:2], g.pos[:2], atol=1e-9)
        fsr = np.array(spec.fsr_pos_m(s))
        assert np.all(np.abs(fsr[:, 0] - g.pos[0]) <= hx + 1e-12) and np.all(np.abs(fsr[:, 1] - g.pos[1]) <= hy + 1e-12)
        np.testing.assert_allclose(fsr[:, 2], g.pos[2] - hz, atol=1e-9)
        assert np.ptp(fsr[:, 0]) == pytest.approx(spec.foot_length_m, abs=1e-9)
        assert np.ptp(fsr[:, 1]) == pytest.approx(spec.foot_width_m, abs=1e-9)
        np.testing.assert_allclose(fsr.mean(axis=0), spec.foot_centre_m(s), atol=1e-9)
        # FSR order fl, fr, rl, rr: front pair ahead, left column at +y
        fl, fr, rl, rr = spec.fsr_pos_m(s)
        assert fl[0] > rl[0] and fr[0] > rr[0] and fl[1] > fr[1] and rl[1] > rr[1]
        assert sg * spec.foot_centre_m(s)[1] >= 0
    assert FSR_ORDER == ("fl", "fr", "rl", "rr")
    # servo torque limits in the spec are the MJCF forceranges
    for a, tau in zip(spec.actuator_names, spec.actuator_torque_nm, strict=True):
        np.testing.assert_allclose(m.actuator(a).forcerange, (-tau, tau), rtol=1e-5)
    assert all(0 < v < 30 for v in spec.actuator_speed_rad_s)
    # home posture: hip height and CoM height as the spec states, CoM over the middle between the foot centres
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    assert d.xpos[m.body("l_pelvis").id][2] == pytest.approx(spec.home_hip_height_m, abs=1e-4)
    assert d.subtree_com[torso][2] == pytest.approx(spec.home_com_height_m, abs=1e-3)
    centre_x = np.mean([d.site_xpos[m.site(n).id][0] for n in spec.fsr_sensors("l")])  # the FSR centre
    assert d.subtree_com[torso][0] == pytest.approx(centre_x, abs=1e-4)
    for s in SIDES:
        assert d.site_xpos[m.site(spec.sole_site(s)).id][2] == pytest.approx(0.0, abs=1e-6)
        np.testing.assert_allclose(d.xmat[m.body(spec.foot_body(s)).id].reshape(3, 3), np.eye(3), atol=1e-9)


def test_nao_hip_yaw_pitch_is_coupled():
    phys = Physics("nao_like")
    phys.reset("home")
    t = phys.targets_rad
    i = phys.spec.actuator_names.index("l_hip_yaw")
    j = phys.spec.actuator_names.index("r_hip_yaw")
    t[i] = t[j] = -0.3
    phys.set_targets_rad(t)
    for _ in range(50):
        phys.tick()
    ql, qr = phys.encoder_rad("l_hip_yaw"), phys.encoder_rad("r_hip_yaw")
    assert ql == pytest.approx(qr, abs=1e-3)
    assert ql == pytest.approx(-0.3, abs=0.05)


def _load_generator():
    import importlib.util
    import sys

    from sim3d.robot.specs import MODELS_DIR

    spec = importlib.util.spec_from_file_location("models_generate", MODELS_DIR / "generate.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["models_generate"] = mod  # dataclasses look their module up here
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_committed_mjcf_is_what_the_generator_writes(name):
    gen = _load_generator()
    r = gen.ROBOT_TABLES[name]()
    assert gen.output_path(r) == get_robot(name).robot_xml
    assert gen.render(r) == get_robot(name).robot_xml.read_text(), "run `python models/generate.py`"
    assert gen.total_mass(r["root"]) == pytest.approx(get_robot(name).mass_kg, abs=1e-9)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_servo_speeds_are_the_generators_motor_speeds(name):
    """The ramp of sim3d.robot.physics uses spec.actuator_speed_rad_s; the generator's motor classes hold the facts."""
    gen = _load_generator()
    motors = gen.ROBOT_TABLES[name]()["motors"]
    spec = get_robot(name)
    mjspec = mujoco.MjSpec.from_file(str(spec.robot_xml))  # kept alive: its elements point into it
    classes = {a.name: a.classname.name for a in mjspec.actuators}
    assert list(classes) == list(spec.actuator_names)
    assert [motors[classes[a]].speed_rad_s for a in spec.actuator_names] == list(spec.actuator_speed_rad_s)


def test_view_cli_help_and_no_display_exit_2(tmp_path):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = subprocess.run([sys.executable, "-m", "sim3d.view", "--help"], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert out.returncode == 0 and "--robot" in out.stdout
    out = subprocess.run([sys.executable, "-m", "sim3d.view", "--robot", "nao_like"], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=120)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and "display" in out.stderr
    out = subprocess.run([sys.executable, "-m", "sim3d.view", "--robot", "asimo"], capture_output=True, text=True,
                         env=env, cwd=tmp_path, timeout=120)
    assert out.returncode == 2 and "Traceback" not in out.stderr


def test_the_models_are_package_data_of_an_installed_wheel():
    """pyproject.toml installs models/ as the package sim3d.robot.specs.MODELS_PACKAGE: every file the robots load must
    match its package-data globs, or a non-editable install (a wheel) has no models."""
    import tomllib
    from pathlib import Path

    from sim3d.robot.specs import MODELS_PACKAGE

    root = Path(__file__).resolve().parent.parent
    cfg = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert MODELS_PACKAGE in cfg["packages"]
    models = root / cfg["package-dir"][MODELS_PACKAGE]
    shipped = {p.resolve() for g in cfg["package-data"][MODELS_PACKAGE] for p in models.glob(g)}  # setuptools' globs
    for name in ROBOT_NAMES:
        spec = get_robot(name)
        for path in (spec.robot_xml, spec.scene_xml):
            assert path.resolve() in shipped, f"{path} is not in the {MODELS_PACKAGE} package data"
