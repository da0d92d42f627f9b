"""Closed loop on the MuJoCo robots: estimator vs truth while walking, 60 s walks with the controller on, faults.

Each 60 s run is 6000 control ticks (a few seconds of wall time on one core).
"""


import numpy as np
import pytest

from lipctl.policy import shipped_policy
from sim3d.control.controller import ControlLoop, SagittalController
from sim3d.control.estimator import LipStateEstimator
from sim3d.control.gait import make_gait
from sim3d.control.observe import KinematicObserver
from sim3d.robot.fall import FallDetector
from sim3d.robot.physics import Physics
from sim3d.robot.sensors import SensorModel, SensorRealism

SPEED_MM_S = {"nao_like": 100.0, "cycloid_like": 70.0}  # moderate: the Cycloid's reported maximum is 70 mm/s
ROBOTS = ("nao_like", "cycloid_like")


def closed_loop(robot, controller=True, goal="balance", realism=None, seed=0):
    phys = Physics(robot)
    phys.reset("home", rng=np.random.default_rng(seed), perturb_qpos_rad=0.005)
    gait = make_gait(phys)
    lip = gait.lip(phys.spec.lip)
    ctl = None
    if controller:
        pols = {g: shipped_policy(robot, g) for g in ("balance", "forward", "backward")}
        ctl = SagittalController(pols, lip, foot_length_mm=1000.0 * phys.spec.foot_length_m, goal=goal)
    sensors = SensorModel(realism) if realism is not None else None
    loop = ControlLoop(phys, gait, LipStateEstimator(lip), KinematicObserver(robot), ctl, sensor_model=sensors)
    return phys, loop, FallDetector(phys)


def run(phys, loop, fall, seconds, speed_mm_s=0.0):
    recs = []
    for _ in range(int(round(seconds * 100))):
        recs.append(loop.tick(speed_mm_s))
        if fall.update():
            break
    return recs


def x_errors(recs, skip_s=1.0):
    return np.array([r.x_est_mm - r.x_true_mm for r in recs if r.time_s >= skip_s])


@pytest.mark.parametrize("robot", ROBOTS)
def test_estimator_tracks_true_x_while_walking(robot):
    """Stated bound: RMS(x_est - x_true) < 2 mm and 95 % of ticks within 4 mm, marking time (open loop) and walking
    forward with the controller on, 10 s each. Measured (seed 0, this test's runs, 2026-12-13): Nao-like RMS 0.07 /
    0.57 mm (p95 0.15 / 1.21), Cycloid-like 0.14 / 0.78 mm (p95 0.38 / 1.38): the bounds are 2.6x / 2.9x the worst;
    tests/test_estimator_walk.py holds the per-case ones."""
    for controller, goal, speed in ((False, "balance", 0.0), (True, "forward", SPEED_MM_S[robot])):
        phys, loop, fall = closed_loop(robot, controller, goal)
        recs = run(phys, loop, fall, 10.0, speed)
        assert not fall.fallen, (controller, fall.fall)
        e = x_errors(recs)
        assert np.sqrt(np.mean(e**2)) < 2.0, (controller, np.sqrt(np.mean(e**2)))
        assert np.percentile(np.abs(e), 95) < 4.0, (controller, np.percentile(np.abs(e), 95))


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("goal", ["balance", "forward"])
def test_with_the_controller_on_both_robots_walk_60_s(robot, goal):
    speed = 0.0 if goal == "balance" else SPEED_MM_S[robot]
    phys, loop, fall = closed_loop(robot, True, goal)
    recs = run(phys, loop, fall, 60.0, speed)
    assert not fall.fallen, fall.fall
    assert len(recs) == 6000
    assert loop.gait.state.switches > 200  # it stepped (~250 per minute at T ~ 0.4-0.5 s)
    assert any(r.control.a != 0 for r in recs)  # the ankle control was active
    if goal == "forward":
        assert phys.truth.com_m()[0] > 0.5 * speed / 1000.0 * 60.0 * 0.5  # at least a quarter of the commanded run


@pytest.mark.parametrize("robot", ROBOTS)
def test_dead_fsr_and_nan_readings_never_give_nan_and_say_so(robot):
    realism = SensorRealism(dead_fsr="l_fl", dropout_prob=0.02, seed=3)
    phys, loop, fall = closed_loop(robot, True, "balance", realism)
    recs = run(phys, loop, fall, 5.0)
    for r in recs:
        vals = (r.x_est_mm, r.xdot_est_mm_s, r.xddot_est_mm_s2, r.w_est_mm, r.t_ms, r.ankle_offset_rad,
                r.control.ankle_offset_l_rad, r.control.ankle_offset_r_rad)
        assert np.all(np.isfinite(vals)), r
    reasons = " ".join(" ".join(r.degraded) for r in recs)
    assert "nan" in reasons.lower()
    assert "l_fl dead" in reasons


def test_the_2011_table_closes_the_loop_with_goal_switches():
    """UNSW's controller.rl through the same path (load_policy(path, goal=...)), switching goal mid-walk:
    balance 4 s, forward 6 s, backward 6 s, from three perturbed starts (seeds 0-2 of the initial perturbation).
    It must run every goal and act; it need not be invulnerable: measured, seed 0 falls walking backward (at
    ~11.5 s), seeds 1 and 2 stay up (and seeds 0-3 of sim3d.scenario.Walker's larger perturbation all stay up).
    Asserted: at least 2 of the 3 starts stay up, and each start that stays up ran every goal for its whole span
    (400 / 600 / 600 control ticks, in that order)."""
    from lipctl.params import RL_PATH
    from lipctl.policy_file import load_policy

    if not RL_PATH.exists():
        pytest.skip("reference controller.rl not present")
    up = 0
    for seed in range(3):
        phys, loop, fall = closed_loop("nao_like", controller=False, seed=seed)
        pols = {g: load_policy(RL_PATH, goal=g) for g in ("balance", "forward", "backward")}
        loop.ctl = SagittalController(pols, loop.est.lip, foot_length_mm=1000.0 * phys.spec.foot_length_m)
        recs = run(phys, loop, fall, 4.0, 0.0)
        loop.ctl.set_goal("forward")
        recs += run(phys, loop, fall, 6.0, SPEED_MM_S["nao_like"])
        loop.ctl.set_goal("backward")
        recs += run(phys, loop, fall, 6.0, -SPEED_MM_S["nao_like"])
        up += not fall.fallen
        if not fall.fallen:  # every tick of each span on its own goal: 4 s balance, 6 s forward, 6 s backward
            assert [r.control.goal for r in recs] == ["balance"] * 400 + ["forward"] * 600 + ["backward"] * 600
        assert any(r.control.a != 0 for r in recs)
        assert all(np.isfinite(r.x_est_mm) and np.isfinite(r.ankle_offset_rad) for r in recs)
    assert up >= 2, f"only {up} of 3 starts stayed up"


def test_control_loop_rejects_a_lip_period_other_than_the_gaits():
    phys = Physics("nao_like")
    phys.reset("home")
    gait = make_gait(phys)
    assert phys.spec.lip.period_ms != 1000.0 * gait.p.cycle_s  # the robot's LIP keeps the paper's 480 ms
    with pytest.raises(ValueError, match=r"gait\.lip"):
        ControlLoop(phys, gait, LipStateEstimator(phys.spec.lip), KinematicObserver("nao_like"))
    ControlLoop(phys, gait, LipStateEstimator(gait.lip(phys.spec.lip)), KinematicObserver("nao_like"))
