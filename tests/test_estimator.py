"""The steady-state Kalman filter on synthetic LIP data (no MuJoCo): convergence, DARE gain, faults."""

import math

import numpy as np
import pytest

from lipctl.lip import pendulum_accel_mm_s2
from lipctl.params import robot_preset
from sim3d.control.estimator import PAPER_GAIN, LipStateEstimator, dare_gain, lip_matrices
from sim3d.robot.sensors import foot_cop_mm

LIP = robot_preset("nao_like")


def synthetic_walk(lip, seconds=6.0, seed=0, x_noise_mm=1.0, acc_noise_mm_s2=300.0, xdot0_mm_s=150.0):
    """Truth from eqs 1-3 (exact eq 3, 1 ms steps), pivot chosen at 100 Hz by a capture-point rule with noise,
    support exchange at T/2 and T with the swing foot placed by w = x / 1.2; noisy x and xddot observations."""
    rng = np.random.default_rng(seed)
    x, xd, t = 0.0, xdot0_mm_s, 0.0
    omega = math.sqrt(lip.g_mm_s2 / lip.h_mm)
    rows = []
    for _ in range(int(seconds * 100)):
        cp = x + xd / omega + rng.normal(0, 20)
        p = lip.pivot_mm[2] if cp > 20 else lip.pivot_mm[0] if cp < -20 else 0.0
        exchange = None
        for _ in range(10):
            a = pendulum_accel_mm_s2(x, p, lip.h_mm, lip.g_mm_s2)
            x, xd, t = x + xd * 1e-3 + a * 0.5e-6, xd + a * 1e-3, t + 1.0
            t = t - lip.period_ms if t >= lip.period_ms else t
            if t in (0.0, lip.period_ms / 2):
                x = -x / 1.2  # eq 6 with w = x / 1.2
                exchange = "r" if t == 0.0 else "l"
        a = pendulum_accel_mm_s2(x, p, lip.h_mm, lip.g_mm_s2)
        rows.append(dict(x=x, xd=xd, a=a, t=t, p=p, exchange=exchange,
                         zx=x + rng.normal(0, x_noise_mm), za=a + rng.normal(0, acc_noise_mm_s2)))
    return rows


def run(est, rows, skip=50):
    err = []
    for r in rows:
        est.predict(r["p"])
        if r["exchange"]:
            est.exchange_support(r["exchange"])
        est.update(x_kin_mm=r["zx"], xddot_imu_mm_s2=r["za"])
        err.append((est.x_mm - r["x"], est.xdot_mm_s - r["xd"], est.t_ms - r["t"]))
    e = np.array(err)[skip:]
    return np.sqrt((e**2).mean(axis=0))


def test_paper_gain_is_the_default_and_diagonal():
    est = LipStateEstimator(LIP)
    np.testing.assert_array_equal(est.gain, np.diag(PAPER_GAIN))


def test_converges_on_synthetic_lip_walk_paper_gain():
    # stated bound: with 1 mm x noise and 300 mm/s^2 accelerometer noise, RMS x error < 1.5 mm (measured 0.7)
    # and RMS xdot error < 100 mm/s (measured 59: differencing 1 mm noise at 10 ms gives 141 mm/s per tick)
    est = LipStateEstimator(LIP, x0=(30.0, -100.0, 0.0, 0.0, 0.0), w_source="rule")  # the synthetic walk's w rule
    rms_x, rms_xd, rms_t = run(est, synthetic_walk(LIP))
    assert rms_x < 1.5
    assert rms_xd < 100.0
    assert rms_t < 1e-9


def test_converges_from_a_wrong_start():
    rows = synthetic_walk(LIP, seconds=1.0, x_noise_mm=0.0, acc_noise_mm_s2=0.0)
    est = LipStateEstimator(LIP, x0=(40.0, 300.0, 0.0, 0.0, 0.0), w_source="rule")
    run(est, rows[:30], skip=0)
    assert abs(est.x_mm - rows[29]["x"]) < 0.5


def test_dare_gain_finite_stable_and_better_on_velocity():
    K = dare_gain(LIP)
    assert np.all(np.isfinite(K))
    assert not K[3:].any() and not K[:, 3:].any()
    F, _ = lip_matrices(LIP)
    closed = (np.eye(3) - K[:3, :3]) @ F[:3, :3]
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0
    rows = synthetic_walk(LIP, seed=1)
    rms_paper = run(LipStateEstimator(LIP, gain="paper", w_source="rule"), rows)
    rms_dare = run(LipStateEstimator(LIP, gain="dare", w_source="rule"), rows)
    assert rms_dare[0] < 1.5 and rms_dare[1] < rms_paper[1]


def test_w_sources():
    assert LipStateEstimator(LIP).w_source == "kinematic"  # the default (measured: w and x far closer to truth)
    est = LipStateEstimator(LIP, w_source="kinematic")
    est.step(0.0, x_kin_mm=10.0, xddot_imu_mm_s2=0.0, w_kin_mm=-7.0)
    assert est.w_mm == -7.0
    est.step(0.0, x_kin_mm=10.0, xddot_imu_mm_s2=0.0, w_kin_mm=math.nan)  # keeps the prediction
    assert est.w_mm == -7.0
    est = LipStateEstimator(LIP, w_source="rule")
    est.step(0.0, x_kin_mm=12.0, xddot_imu_mm_s2=0.0, w_kin_mm=-7.0)
    assert est.w_mm == pytest.approx(est.x_mm / 1.2)
    with pytest.raises(ValueError, match="valid"):
        LipStateEstimator(LIP, w_source="guess")


def test_a_held_swing_foot_keeps_its_place_as_the_com_moves():
    """'model' w: eq 4 (w + d) while the swing foot is in the air; on the floor, w falls back by the CoM's move
    (w <- w - (x' - x), lipctl's LIP outside its swing window)."""
    free = LipStateEstimator(LIP, x0=(10.0, 200.0, 0.0, 30.0, 100.0), w_source="model")
    held = LipStateEstimator(LIP, x0=(10.0, 200.0, 0.0, 30.0, 100.0), w_source="model")
    free.predict(0.0, 5.0)
    held.predict(0.0, 0.0, swing_on_floor=True)
    assert free.x_mm == pytest.approx(held.x_mm) and free.x_mm - 10.0 > 1.5  # 200 mm/s for 10 ms
    assert free.w_mm == pytest.approx(35.0)
    assert held.w_mm == pytest.approx(30.0 - (held.x_mm - 10.0))
    # with update's correction of x the foot still keeps its place: x + w as before the tick (plus d)
    for d_mm in (0.0, 5.0):
        est = LipStateEstimator(LIP, x0=(10.0, 200.0, 0.0, 30.0, 100.0), w_source="model")
        est.step(0.0, x_kin_mm=14.0, xddot_imu_mm_s2=0.0, d_mm=d_mm, swing_on_floor=True)
        assert est.x_mm == pytest.approx(13.0)  # the paper gain: half way from the predicted 12 mm to x_kin
        assert est.x_mm + est.w_mm == pytest.approx(10.0 + 30.0 + d_mm)


def test_bad_gain_names_are_listed():
    with pytest.raises(ValueError, match="valid"):
        LipStateEstimator(LIP, gain="optimal")
    with pytest.raises(ValueError):
        LipStateEstimator(LIP, gain=np.ones(4))


def test_support_exchange_and_time_wrap():
    est = LipStateEstimator(LIP, x0=(10.0, 0.0, 0.0, -20.0, 470.0), w_source="model")
    est.predict(0.0)
    assert est.t_ms == pytest.approx(0.0)  # 480 wraps to 0
    est.exchange_support("l")
    assert est.x_mm == pytest.approx(20.0, abs=0.5) and est.t_ms == 240.0 and est.support == "l"
    with pytest.raises(ValueError):
        est.exchange_support("left")


def test_nan_and_missing_readings_never_give_nan_and_flag_degraded():
    est = LipStateEstimator(LIP, x0=(5.0, 50.0, 0.0, 0.0, 0.0), w_source="rule")
    est.step(0.0, x_kin_mm=5.5, xddot_imu_mm_s2=0.0)
    assert not est.degraded
    est.step(math.nan, x_kin_mm=math.nan, xddot_imu_mm_s2=math.inf)
    assert est.degraded and np.all(np.isfinite(est.state))
    text = " ".join(est.degraded_reasons)
    assert "pivot" in text and "x_kin" in text and "xddot_imu" in text
    for _ in range(20):  # keeps predicting on the model alone
        est.step(None, None, None)
        assert np.all(np.isfinite(est.state))
    est.step(0.0, x_kin_mm=6.0, xddot_imu_mm_s2=0.0)
    assert not est.degraded and est.degraded_ticks == 21


def test_reset_forgets_the_held_pivot_and_the_fault_record():
    est = LipStateEstimator(LIP, w_source="rule")
    est.step(30.0, x_kin_mm=1.0)
    est.step(None)  # holds the 30 mm pivot, degraded
    est.note_degraded("sensor: l_fl dead")  # noted for the next tick
    est.reset((0.0, 0.0, 0.0, 0.0, 0.0))
    fresh = LipStateEstimator(LIP, w_source="rule")
    assert est.degraded_ticks == 0 and not est.degraded and est.degraded_reasons == ()
    est.step(None), fresh.step(None)  # no pivot yet: both hold the same (initial) one
    assert np.array_equal(est.state, fresh.state) and est.degraded_reasons == fresh.degraded_reasons


def test_dead_fsr_gives_finite_pivot_and_estimate():
    x_mm = np.array([70.25, 70.25, -30.25, -29.65])
    forces = np.array([0.0, 8.0, 9.0, 9.0])  # front-left sensor dead (reads 0)
    p = foot_cop_mm(forces, x_mm)
    assert p is not None and math.isfinite(p)
    est = LipStateEstimator(LIP)
    est.note_degraded("sensor: l_fl reads 0 while the foot is loaded")
    est.step(p - 20.0, x_kin_mm=1.0, xddot_imu_mm_s2=10.0)
    assert est.degraded and "l_fl" in est.degraded_reasons[0]
    assert np.all(np.isfinite(est.state))


def test_measured_noise_dare_gain_for_both_robots():
    from sim3d.control.estimator import MEASURED_NOISE

    for robot, noise in MEASURED_NOISE.items():
        lip = robot_preset(robot)
        est = LipStateEstimator(lip, gain="dare", noise=noise)
        K = est.gain
        assert np.all(np.isfinite(K)) and not K[3:].any() and not K[:, 3:].any()
        F, _ = lip_matrices(lip)
        assert np.max(np.abs(np.linalg.eigvals((np.eye(3) - K[:3, :3]) @ F[:3, :3]))) < 1.0
        assert not np.allclose(K, dare_gain(lip))  # the measured noise, not the stated defaults
