"""LIP simulator: eqs 1-7 on hand-computed cases."""

import math

import pytest

from lipctl.lip import LipState, pendulum_accel_mm_s2, step
from lipctl.params import LipParams, robot_preset

G = 9810.0


def one_ms(h=300.0, foot=120.0):
    """A LIP whose learner step is a single 1 ms physics step."""
    return LipParams(h_mm=h, foot_mm=foot, physics_steps_per_action=1)


def test_eq3_identity_matches_trig_form():
    # sin(atan(u/h)) cos(atan(u/h)) = u h / (h^2 + u^2); u = 10, h = 300: 9810 * 3000 / 90100 = 326.6371
    acc = pendulum_accel_mm_s2(10.0, 0.0, 300.0)
    assert acc == pytest.approx(9810.0 * 10.0 * 300.0 / (300.0**2 + 10.0**2), rel=1e-12)
    assert acc == pytest.approx(326.6371, abs=1e-3)


def test_one_physics_step_centre_pivot():
    # x = 10 mm, xdot = 100 mm/s, c = 0: acc = 9810 * 10*300/(90000+100) = 326.6371 mm/s^2
    s = step(LipState(10.0, 100.0, 0.0, 100.0), 0, 0, one_ms())
    acc = 9810.0 * 3000.0 / 90100.0
    assert s.x_mm == pytest.approx(10.0 + 100.0 * 1e-3 + 0.5 * acc * 1e-6, abs=1e-12)  # eq 1
    assert s.xdot_mm_s == pytest.approx(100.0 + acc * 1e-3, abs=1e-12)  # eq 2
    assert s.t_ms == 101.0  # eq 5
    assert s.w_mm == 0.0


def test_pivot_is_c_times_half_foot():
    # toe pivot (c = +1) on a 120 mm foot: p = +60 mm, so x = 10 gives u = -50 (pushed back)
    s = step(LipState(10.0, 0.0, 0.0, 0.0), 1, 0, one_ms())
    acc = 9810.0 * (-50.0) * 300.0 / (300.0**2 + 50.0**2)
    assert acc == pytest.approx(pendulum_accel_mm_s2(10.0, 60.0, 300.0))
    assert s.xdot_mm_s == pytest.approx(acc * 1e-3)
    heel = step(LipState(10.0, 0.0, 0.0, 0.0), -1, 0, one_ms())  # p = -60: u = 70
    assert heel.xdot_mm_s == pytest.approx(pendulum_accel_mm_s2(10.0, -60.0, 300.0) * 1e-3)


def test_d_moves_w_once_per_action():
    p = robot_preset("nao_like")  # 10 physics steps per action
    s = step(LipState(0.0, 0.0, 10.0, 0.0), 0, 1, p)
    assert s.w_mm == 15.0  # eq 4, once, not per physics step
    s = step(s, 0, -1, p)
    assert s.w_mm == 10.0
    assert s.t_ms == 20.0


def test_support_exchange_at_half_period_uses_pre_swap_values():
    # t = 239 -> 240 = T/2: x <- -w, w <- -x with the values after eqs 1-5
    s = step(LipState(10.0, 0.0, -20.0, 239.0), 0, 0, one_ms())
    x_pre = 10.0 + 0.5 * (9810.0 * 3000.0 / 90100.0) * 1e-6
    assert s.x_mm == 20.0
    assert s.w_mm == pytest.approx(-x_pre, abs=1e-12)
    assert s.xdot_mm_s == pytest.approx(9810.0 * 3000.0 / 90100.0 * 1e-3)  # unchanged by the exchange
    assert s.t_ms == 240.0


def test_no_exchange_before_half_period():
    s = step(LipState(10.0, 0.0, -20.0, 238.0), 0, 0, one_ms())
    assert s.x_mm > 10.0 and s.w_mm == -20.0


def test_wrap_at_period_exchanges_and_wraps():
    s = step(LipState(-5.0, 0.0, 30.0, 479.0), 0, 0, one_ms())
    assert s.t_ms == 0.0
    assert s.x_mm == -30.0
    assert 5.0 < s.w_mm < 5.0 + 1e-3  # w = -x_pre, and x_pre is slightly below -5 (falling back)


def test_ten_step_action_equals_ten_single_steps_across_an_exchange():
    p10 = robot_preset("nao_like")
    p1 = LipParams(h_mm=p10.h_mm, foot_mm=p10.foot_mm, physics_steps_per_action=1)
    a = step(LipState(3.0, 80.0, -7.0, 475.0), 1, 0, p10)
    b = LipState(3.0, 80.0, -7.0, 475.0)
    for _ in range(10):
        b = step(b, 1, 0, p1)
    assert a == b
    assert a.t_ms == 5.0


def test_ankle_only_mirrors_swing_foot():
    p = robot_preset("nao_like")
    s = step(LipState(12.0, 50.0, -40.0, 235.0), 0, 1, p, ankle_only=True)  # d ignored, w = x
    assert s.w_mm == s.x_mm
    assert s.x_mm < 0  # exchanged at 240 ms: x <- -x
    assert s.t_ms == 245.0


def test_released_pendulum_falls_away_from_pivot():
    p = robot_preset("nao_like")
    s = LipState(1.0, 0.0, 1.0, 0.0)
    for _ in range(20):  # 200 ms, no exchange yet
        s = step(s, 0, 0, p)
    omega = math.sqrt(G / 300.0)
    assert s.x_mm == pytest.approx(math.cosh(omega * 0.2), rel=2e-3)  # small-angle LIP solution


def test_bad_action_rejected():
    with pytest.raises(ValueError):
        step(LipState(0, 0, 0, 0), 2, 0, robot_preset("nao_like"))
