"""sim3d.identify: the fit on synthetic records with known answers, the swing-foot timing rule, the CLI (one-line
errors; one short real run whose file lipctl reads back)."""

import json
import math

import numpy as np
import pytest
from cli_check import one_line_error

from lipctl.identified import LIP_FILE_FORMAT, LipFileError, read_lip_file
from sim3d import identify
from sim3d.identify import WalkRecord, fit_lip, swing_times

G_M_S2 = 9.81


def test_swing_times_ignore_a_touch_and_rebound():
    t = np.arange(0.0, 0.2, 0.001)
    loaded = np.ones(len(t), dtype=bool)
    loaded[5:100] = False  # lifts at 5 ms
    loaded[100:104] = True  # brushes the floor
    loaded[104:180] = False
    lift, down, i_lift, i_down = swing_times(t, loaded)  # down for good from 180 ms
    assert lift == pytest.approx(0.005) and down == pytest.approx(0.180) and (i_lift, i_down) == (5, 180)
    loaded[-1] = False
    assert math.isnan(swing_times(t, loaded)[1])
    assert math.isnan(swing_times(t, np.ones(len(t), dtype=bool))[0])


def synthetic(h_m: float, n: int, rng: np.random.Generator) -> WalkRecord:
    r = WalkRecord("forward", 0)
    p = rng.uniform(-0.030, 0.020, n)
    x = p + rng.normal(0.0, 0.01, n)
    r.single = [True] * n
    r.x_m, r.p_m = list(x), list(p)
    r.a_m_s2 = list(G_M_S2 / h_m * (x - p) + rng.normal(0.0, 0.05, n))
    r.com_z_m = [h_m] * n
    r.step_s = list(rng.choice([0.200, 0.210, 0.210, 0.220], 40))
    r.lift_off_s = list(np.full(40, 0.004))
    r.touch_down_s = list(np.full(40, 0.195))
    xt = rng.uniform(-0.02, 0.02, 40)
    r.x_td_m, r.w_td_m = list(xt), list(xt / 1.3)
    vt = rng.uniform(0.05, 0.15, 40)
    r.v_td_m_s = list(vt)
    r.v_lift_m_s = [math.nan] + list(0.9 * vt[:-1])  # the next step's lift-off keeps 90 % of it
    return r


def test_fit_recovers_known_parameters():
    rec = synthetic(0.180, 20000, np.random.default_rng(0))
    fit = fit_lip("nao_like", [rec], cycle_ms=483.4, gait_swing_ms=(24.2, 217.5))
    p, rep = fit.params, fit.report
    assert p.h_mm == pytest.approx(180.0, rel=0.01) and rep["h_fit_r2"] > 0.95
    heel, centre, toe = p.pivot_mm
    assert heel == pytest.approx(-30.0 + 0.02 * 50, abs=1.0) and toe == pytest.approx(20.0 - 0.02 * 50, abs=1.0)
    assert centre == 0.0 and p.foot_mm == toe - heel
    assert p.exchange_ms == 210.0 and p.period_ms == 483.4
    assert p.swing_window_ms == (24.0, 195.0)  # the gait starts moving the foot at 24 ms; it lands at 195 ms
    assert p.ankle_w_ratio == pytest.approx(1.3, rel=1e-9)
    assert p.exchange_xdot_ratio == pytest.approx(0.9, rel=1e-9) and rep["xdot_ratio_fit_exchanges"] == 39
    assert "h (mm)" in identify.table(rep, identify.paper_values("nao_like", 483.4))


def test_fit_refuses_too_little_data():
    rec = synthetic(0.18, 50, np.random.default_rng(1))
    with pytest.raises(RuntimeError, match="single-support samples"):
        fit_lip("nao_like", [rec], 483.4, (24.0, 217.0))


@pytest.mark.parametrize(("argv", "needle"), [
    (["--robot", "nao_like", "--out", "x.json", "--seeds", "0"], "--seeds"),
    (["--robot", "nao_like", "--out", "x.json", "--seconds", "1.5"], "--seconds"),
    (["--robot", "robbie", "--out", "x.json"], "--robot"),
    (["--robot", "nao_like", "--out", "/proc/nope/x.json"], "--out"),
    (["--robot", "nao_like", "--out", "x.json", "--plot", "x.nope"], "--plot"),
])
def test_bad_flags_are_one_line(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert needle in one_line_error(identify.main, argv, capsys)


def test_short_run_writes_a_file_lipctl_reads(tmp_path, capsys):
    out = tmp_path / "nao.json"
    assert identify.main(["--robot", "nao_like", "--out", str(out), "--seeds", "1", "--seconds", "3",
                          "--no-progress"]) == 0
    doc = json.loads(out.read_text())
    assert doc["format"] == LIP_FILE_FORMAT and doc["robot"] == "nao_like" and doc["seeds"] == [0]
    assert {"mujoco", "pinocchio", "numpy"} <= set(doc["versions"]) and doc["git_commit"]
    ident = read_lip_file(out, "nao_like")
    p = ident.params
    assert 100.0 < p.h_mm < 400.0 and p.pivot_mm[0] < 0.0 < p.pivot_mm[2]
    assert 0.5 * p.period_ms * 0.7 < p.exchange_ms <= 0.5 * p.period_ms
    assert 0.0 <= p.swing_window_ms[0] < p.swing_window_ms[1] <= p.exchange_ms
    assert 0.3 < p.exchange_xdot_ratio < 1.5 and doc["fitted"]["xdot_ratio_fit_exchanges"] > 4
    assert ident.source.startswith("identified nao.json sha256:")
    assert "pivot span" in capsys.readouterr().out
    with pytest.raises(LipFileError, match="cycloid_like"):
        read_lip_file(out, "cycloid_like")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**doc, "format": "other"}))
    with pytest.raises(LipFileError, match="not an identified-LIP file"):
        read_lip_file(bad)


def test_the_probe_holds_one_pivot_a_step_and_is_reported_not_used():
    probe = identify.PivotProbe(np.random.default_rng(0), 480.0)
    acts = [probe.action(0.0, 0.0, 0.0, t) for t in np.arange(0.0, 4800.0, 10.0) % 480.0]
    c = np.array([a[0] for a in acts]).reshape(20, 24)  # 20 steps of 240 ms, 24 ticks each
    assert (c == c[:, :1]).all() and set(c[:, 0]) == {-1, 0, 1} and all(a[1] == 0 for a in acts)
    rec = synthetic(0.180, 20000, np.random.default_rng(0))
    probe_c = np.repeat([-1, 0, 1], 50)
    probe_p = np.concatenate([np.full(50, -10.0), np.full(50, 1.0), np.full(50, 12.0)])
    with_probe = fit_lip("nao_like", [rec], 483.4, (24.2, 217.5), probe_c, probe_p)
    assert with_probe.report["probe_span_mm"] == pytest.approx(22.0)
    assert with_probe.report["probe_cop_under_c_mm"]["0"]["mean"] == pytest.approx(1.0)
    assert with_probe.params == fit_lip("nao_like", [rec], 483.4, (24.2, 217.5)).params  # the LIP does not use it
    assert "span 22.0" in identify.table(with_probe.report, identify.paper_values("nao_like", 483.4))


def test_servo_delay_finds_a_known_delay_within_steps():
    rng = np.random.default_rng(0)
    n = 3000
    target = np.cumsum(rng.normal(0.0, 1.0, n))
    encoders = np.r_[np.zeros(3), target[:-3]]  # the leg follows 3 ticks late
    step = np.arange(n) // 20
    swing = (np.arange(n) % 20) >= 2
    delay_ms, corr = identify.servo_delay_ms(target, encoders, swing, step, 10.0)
    assert int(np.nanargmax(corr)) == 3 and corr[3] == pytest.approx(1.0)
    assert delay_ms == pytest.approx(35.0, abs=1.0)  # (3 + 1/2) ticks of 10 ms
    assert math.isnan(identify.servo_delay_ms(target, encoders, np.zeros(n, dtype=bool), step, 10.0)[0])
