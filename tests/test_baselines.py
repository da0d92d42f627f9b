"""The baselines of sim3d.control.baselines (issue 22): the sign of each, on MuJoCo's physics and on recorded
closed-loop states, and that they read only what the robot senses."""

import math
from pathlib import Path

import numpy as np
import pytest

from sim3d.control.baselines import (
    WALK2014_GYRO_GAIN_S,
    CapturePointPolicy,
    GyroFeedback,
    capture_point_mm,
    dcm_offset_mm,
    nearest_pivot,
)
from sim3d.push import PushForward
from sim3d.robot.physics import Physics
from sim3d.robot.sensors import read_sensors
from sim3d.scenario import ControllerChoice, UserError, make_walker


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_a_forward_pitch_reads_a_positive_gyro_rate_and_gives_a_toe_down_offset(robot):
    """Tip the standing robot forward (nose down): the sensed gyro's pitch rate is positive, and Walk2014's feedback
    answers with a positive ankle offset, which is toe down on these models (tests/test_controller_sign.py: + ankle
    pitch presses the toe, i.e. moves the CoP forward, against the forward fall)."""
    ph = Physics(robot)
    for _ in range(30):
        ph.tick()
    torso = ph.model.body(ph.spec.torso_body).id
    x_axis_z_before = ph.data.xmat[torso].reshape(3, 3)[2, 0]
    ph.data.qvel[3:6] = (0.0, 0.5, 0.0)  # free joint: body-frame angular velocity, +y = the robot's left
    ph.step(5)
    x_axis_z_after = ph.data.xmat[torso].reshape(3, 3)[2, 0]
    assert x_axis_z_after < x_axis_z_before - 3e-4  # the torso's forward axis went down: a forward pitch
    gyro = read_sensors(ph).imu_gyro_rad_s
    assert gyro[1] > 0.1  # rad/s, of the 0.5 given (the servos and the feet take the rest)
    fb = GyroFeedback()
    offset = fb.update(gyro)
    assert offset == pytest.approx(0.2 * gyro[1] * WALK2014_GYRO_GAIN_S)
    assert offset > 0


def test_gyro_filter_is_walk2014s_and_holds_on_a_dropped_reading():
    fb = GyroFeedback()
    outs = [fb.update((0.0, 1.0, 0.0)) for _ in range(3)]
    assert outs == pytest.approx([0.2 / 25, 0.36 / 25, 0.488 / 25])
    assert fb.update((0.0, math.nan, 0.0)) == pytest.approx(0.488 / 25)
    fb.reset()
    assert fb.update((0.0, -1.0, 0.0)) == pytest.approx(-0.2 / 25)


def test_capture_point_policy_signs():
    pol = CapturePointPolicy(264.0, 100.0, 240.0, 9810.0, place_foot=True)
    omega = math.sqrt(9810.0 / 264.0)
    assert capture_point_mm(10.0, 100.0, omega) == pytest.approx(10.0 + 100.0 / omega)
    assert [nearest_pivot(v, 100.0) for v in (-26.0, -24.0, 0.0, 24.0, 26.0)] == [-1, 0, 0, 0, 1]
    assert pol.action(0.0, 300.0, 0.0, 100.0) == (1, 1)  # falling forward: CoP to the toe, swing foot forward
    assert pol.action(0.0, -300.0, 0.0, 100.0) == (-1, -1)
    assert pol.action(0.0, 0.0, 0.0, 100.0) == (0, 0)
    # the steady walk's DCM offset: the foot lands behind the capture point walking forward, 0 marking time
    assert dcm_offset_mm(0.0, 240.0, omega) == 0.0
    pol.set_speed(100.0)
    assert pol.swing_target_mm(0.0) < 0.0 and dcm_offset_mm(100.0, 240.0, omega) == pytest.approx(
        100.0 * 0.24 / math.expm1(omega * 0.24))
    assert CapturePointPolicy(264.0, 100.0, 240.0, 9810.0).action(0.0, 300.0, 40.0, 0.0) == (1, 0)  # cp-ankle: d 0


def test_controller_names_parse_and_label():
    for text, label, kind, foot, gyro in [("gyro", "gyro", "off", False, True), ("cp-ankle", "cp-ankle", "cp", False,
                                                                                  False),
                                          ("cp-step", "cp-step", "cp", True, False),
                                          ("on+gyro", "on+gyro", "on", False, True),
                                          ("paper+foot+gyro", "paper+foot+gyro", "on", True, True),
                                          ("cp-ankle+gyro", "cp-ankle+gyro", "cp", False, True)]:
        c = ControllerChoice.parse(text)
        assert (c.label, c.kind, c.foot_placement, c.gyro, c.closed_loop) == (label, kind, foot, gyro, True)
    assert ControllerChoice.parse("cp-ankle", foot_placement=True).foot_placement is False
    for bad in ("off+gyro", "gyro+gyro", "cp-step+foot", "gyro+foot"):
        with pytest.raises(UserError):
            ControllerChoice.parse(bad)


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_cp_step_on_recorded_states_after_a_forward_push(robot):
    """A forward push, cp-step in the loop: on every recorded tick the policy's c is the pivot nearest the capture
    point of the ESTIMATED state, a forward-falling capture point (beyond the toe threshold) gives c = +1 and a
    toe-down (>= 0) support offset, and a swing target ahead of the commanded w gives d = +1 (and behind, -1)."""
    sc = PushForward(impulse_ns=1.2, duration_s=3.2, phase_ms=100.0)
    w = make_walker(sc, robot, ControllerChoice.parse("cp-step"), seed=5)
    pol = w.controller.policy
    span = pol.span_mm
    n_forward = n_step_forward = n_step_back = 0
    for k in range(int(round(sc.duration_s / 0.01))):
        sc.before_tick(w, k)
        if w.tick():
            break
        r, out = w.last, w.last.control
        xi = capture_point_mm(r.x_est_mm, r.xdot_est_mm_s, pol.omega_1_s)
        assert out.c == nearest_pivot(xi, span)
        if xi > 0.25 * span:
            n_forward += 1
            assert out.c == 1
            if out.support is not None and out.p is not None:
                assert r.ankle_offset_rad >= 0.0
        gap = pol.swing_target_mm(r.xdot_est_mm_s) - r.w_est_mm
        if gap > 2.5:
            n_step_forward += 1
            assert out.d == 1
        elif gap < -2.5:
            n_step_back += 1
            assert out.d == -1
    assert n_forward > 0 and n_step_forward > 0 and n_step_back > 0  # the push gave each case


def test_the_baselines_read_only_what_the_robot_senses():
    """sim3d.control.baselines imports nothing of MuJoCo or of the truth helpers; in the loop every baseline runs on a
    walker that records no truth at all."""
    import sim3d.control.baselines as b

    src = Path(b.__file__).read_text()
    assert "import mujoco" not in src and "true_" not in src and "physics" not in src.split('"""')[-1]
    sc = PushForward(impulse_ns=1.0, duration_s=0.5, phase_ms=100.0)
    for name in ("gyro", "cp-ankle", "cp-step", "on+gyro"):
        w = make_walker(sc, "nao_like", ControllerChoice.parse(name), seed=1, record_truth=False)
        for k in range(20):
            sc.before_tick(w, k)
            w.tick()
        assert w.last.x_true_mm is None and np.isfinite(w.last.ankle_offset_rad)
        assert (w.loop.gyro is not None) == name.endswith("gyro")


@pytest.mark.parametrize("name", ["gyro", "cp-ankle", "cp-step", "on+gyro"])
def test_step_obstacle_cli_runs_each_baseline_and_says_which(name):
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "sim3d.step_obstacle", "--height", "8", "--controller", name,
                          "--duration", "1", "--json"], capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["controller"] == name and got["controller_on"] is True
