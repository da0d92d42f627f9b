"""Eq 8 (CoP per foot), eq 9 (support windows), the coronal CoP and the sensor realism switches."""

import math

import numpy as np
import pytest

from sim3d.robot.sensors import (
    FsrMonitor,
    SensorModel,
    SensorReadings,
    SensorRealism,
    SupportWindows,
    coronal_cop_mm,
    foot_cop_mm,
)

# Nao left-foot FSR x positions from the ankle (mm), order fl, fr, rl, rr (robot-parameters.md)
NAO_X_MM = np.array([70.25, 70.25, -30.25, -29.65])


def test_eq8_hand_cases():
    # all load on the front pair -> the front x; equal load -> the mean of the positions
    assert foot_cop_mm([10, 10, 0, 0], NAO_X_MM) == pytest.approx(70.25)
    assert foot_cop_mm([5, 5, 5, 5], NAO_X_MM) == pytest.approx(NAO_X_MM.mean())
    # 3:1 front:back on a symmetric +-50 mm foot -> +25 mm
    assert foot_cop_mm([3, 0, 1, 0], [50, 50, -50, -50]) == pytest.approx(25.0)
    # weighted mean by hand: (70.25*2 + 70.25*4 - 30.25*6 - 29.65*8) / 20
    expect = (70.25 * 2 + 70.25 * 4 - 30.25 * 6 - 29.65 * 8) / 20
    assert foot_cop_mm([2, 4, 6, 8], NAO_X_MM) == pytest.approx(expect)


def test_eq8_no_contact_and_bad_readings_never_nan():
    assert foot_cop_mm([0, 0, 0, 0], NAO_X_MM) is None
    assert foot_cop_mm([0.2, 0.2, 0.2, 0.2], NAO_X_MM) is None  # 0.8 N < 1 N threshold
    assert foot_cop_mm([np.nan] * 4, NAO_X_MM) is None
    # one NaN sensor is left out; negative (noisy) readings count as 0 N
    assert foot_cop_mm([np.nan, 10, 0, 0], NAO_X_MM) == pytest.approx(70.25)
    assert foot_cop_mm([10, -3, 0, 10], [50, 50, -50, -50]) == pytest.approx(0.0)
    assert foot_cop_mm([np.inf, 1, 1, 1], NAO_X_MM) is not None
    with pytest.raises(ValueError):
        foot_cop_mm([1, 2, 3], NAO_X_MM)


def test_coronal_cop_sign():
    y = np.array([80, 30, 80, 30, -30, -80, -30, -80], float)  # left foot sensors at +y, right at -y
    on_right = np.array([0, 0, 0, 0, 10, 10, 10, 10], float)
    on_left = on_right[::-1].copy()
    assert coronal_cop_mm(on_right, y) < 0
    assert coronal_cop_mm(on_left, y) > 0
    assert coronal_cop_mm(np.ones(8), y) == pytest.approx(0.0)
    assert coronal_cop_mm(np.zeros(8), y) is None


def test_eq9_windows_at_the_boundaries():
    w = SupportWindows(480.0, 0.4)
    assert w.double_support_ms == pytest.approx(96.0)
    assert w.right_window_ms() == pytest.approx((24.0, 216.0))
    assert w.left_window_ms() == pytest.approx((264.0, 456.0))
    cases = {0: None, 23.999: None, 24: "r", 120: "r", 215.999: "r", 216: None, 240: None, 263.999: None,
             264: "l", 455.999: "l", 456: None, 479.999: None, 480 + 24: "r"}
    for t, foot in cases.items():
        assert w.support_foot(t) == foot, t
    assert w.support_foot(math.nan) is None
    with pytest.raises(ValueError):
        SupportWindows(480.0, 0.7)


def _readings(k=0):
    return SensorReadings(
        fsr_l_n=np.full(4, 5.0 + k), fsr_r_n=np.full(4, 6.0 + k), imu_acc_m_s2=np.array([0, 0, 9.81]),
        imu_gyro_rad_s=np.zeros(3), encoders_rad=np.zeros(12) + 0.01 * k, time_s=0.01 * k,
    )


def test_realism_off_by_default_is_identity():
    m = SensorModel()
    r = _readings()
    assert m.apply(r) is r


def test_realism_switches():
    cfg = SensorRealism(fsr_noise_n=0.5, imu_acc_noise_m_s2=0.1, imu_gyro_noise_rad_s=0.01, encoder_noise_rad=0.002,
                        dead_fsr="r_rl", imu_acc_bias_m_s2=(0.2, 0.0, 0.0), seed=3)
    a = [SensorModel(cfg).apply(_readings()) for _ in range(2)]
    np.testing.assert_array_equal(a[0].fsr_l_n, a[1].fsr_l_n)  # seeded: reproducible
    out = a[0]
    assert out.fsr_r_n[2] == 0.0  # the dead sensor
    assert np.all(out.fsr_l_n >= 0)
    assert not np.allclose(out.encoders_rad, 0)
    # bias shows in the mean over many ticks, noise in the spread
    m = SensorModel(cfg)
    acc = np.array([m.apply(_readings()).imu_acc_m_s2 for _ in range(2000)])
    assert acc[:, 0].mean() == pytest.approx(0.2, abs=0.01)
    assert acc[:, 1].std() == pytest.approx(0.1, rel=0.1)
    with pytest.raises(ValueError, match="valid names"):
        SensorRealism(dead_fsr="l_toe")
    with pytest.raises(ValueError):
        SensorRealism(fsr_noise_n=-1)


def test_one_tick_latency():
    m = SensorModel(SensorRealism(latency_ticks=1))
    outs = [m.apply(_readings(k)) for k in range(4)]
    assert [o.time_s for o in outs] == pytest.approx([0.0, 0.0, 0.01, 0.02])


def test_dropout_gives_nan_groups():
    m = SensorModel(SensorRealism(dropout_prob=0.5, seed=1))
    outs = [m.apply(_readings()) for _ in range(200)]
    frac = np.mean([np.isnan(o.encoders_rad).all() for o in outs])
    assert 0.35 < frac < 0.65
    assert all(np.isnan(o.fsr_l_n).all() or np.isfinite(o.fsr_l_n).all() for o in outs)


def test_fsr_monitor_flags_nan_at_once_and_dead_after_loaded_ticks():
    mon = FsrMonitor(dead_after_loaded_ticks=10)
    r = _readings()
    assert mon.update(r) == []
    bad = SensorReadings(np.array([np.nan, 5, 5, 5.0]), r.fsr_r_n, r.imu_acc_m_s2, r.imu_gyro_rad_s, r.encoders_rad)
    assert any("l_fl" in p for p in mon.update(bad))
    dead = SensorReadings(r.fsr_l_n, np.array([6, 6, 0.0, 6]), r.imu_acc_m_s2, r.imu_gyro_rad_s, r.encoders_rad)
    unloaded = SensorReadings(r.fsr_l_n, np.zeros(4), r.imu_acc_m_s2, r.imu_gyro_rad_s, r.encoders_rad)
    for k in range(9):
        assert mon.update(dead) == [], k
        assert mon.update(unloaded) == []  # unloaded ticks do not count
    assert any("r_rl dead" in p for p in mon.update(dead))
    assert mon.update(r) == []  # a positive reading revives it
