"""Tables trained on an identified LIP (issue 21): lipctl.train --lip-params, the metadata that says which LIP a
table was trained on, check_lip_match, the shipped names of both sets."""

import json
import subprocess
import sys

import numpy as np
import pytest

from lipctl.identified import LIP_FILE_FORMAT, PAPER_SOURCE, read_lip_file
from lipctl.mdp import RewardSpec, nearest_index
from lipctl.params import LipParams, robot_preset
from lipctl.policy import (
    POLICY_DIR,
    Policy,
    PolicyError,
    check_lip_match,
    shipped_name,
    shipped_policy,
)
from lipctl.policy_file import load_policy
from lipctl.qlearning import train

IDENTIFIED = LipParams(h_mm=178.0, foot_mm=62.0, period_ms=483.4, pivots_given_mm=(-33.0, 0.0, 29.0),
                       exchange_ms=210.0, swing_window_ms=(24.0, 205.0), ankle_w_ratio=1.45)


def lip_file(tmp_path, robot="nao_like", params=IDENTIFIED):
    path = tmp_path / f"{robot}.json"
    path.write_text(json.dumps({"format": LIP_FILE_FORMAT, "robot": robot, "lip_params": params.to_dict(),
                                "fitted": {"h_mm": params.h_mm}}))
    return path


def run_train(*args):
    return subprocess.run([sys.executable, "-m", "lipctl.train", *args, "--quiet"], capture_output=True, text=True,
                          timeout=120)


def test_train_on_an_identified_lip_records_it(tmp_path):
    src = lip_file(tmp_path)
    out = tmp_path / "t.npz"
    r = run_train("--lip-params", str(src), "--goal", "forward", "--trials", "300", "--out", str(out))
    assert r.returncode == 0, r.stderr
    m = load_policy(out).meta
    assert m.robot == "nao_like" and m.h_mm == 178.0 and m.period_ms == 483.4 and m.foot_mm == 62.0
    assert m.lip_params == IDENTIFIED and m.pivot_span_mm == 62.0
    assert m.lip_source == read_lip_file(src).source and m.lip_source.startswith("identified nao_like.json sha256:")
    assert check_lip_match(load_policy(out), 483.4, 62.0) is None


@pytest.mark.parametrize(("extra", "msg"), [
    (["--foot-mm", "40"], "--foot-mm does not apply with --lip-params"),
    (["--robot", "cycloid_like"], "identified on robot 'nao_like', asked for 'cycloid_like'"),
])
def test_train_lip_params_errors(tmp_path, extra, msg):
    r = run_train("--lip-params", str(lip_file(tmp_path)), "--goal", "balance", "--trials", "10",
                  "--out", str(tmp_path / "p.npz"), *extra)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and msg in r.stderr, r.stderr


def test_train_bad_lip_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    r = run_train("--lip-params", str(bad), "--goal", "balance", "--out", str(tmp_path / "p.npz"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not JSON" in r.stderr, r.stderr


def test_metadata_round_trip_and_older_files(tmp_path):
    res = train(IDENTIFIED, RewardSpec.for_goal("balance", period_ms=IDENTIFIED.period_ms), True, 200, 0)
    pol = Policy.from_training(res, "nao_like", RewardSpec.for_goal("balance"), IDENTIFIED, "identified x sha256:0")
    pol.save(tmp_path / "p.npz")
    m = load_policy(tmp_path / "p.npz").meta
    assert m.lip == IDENTIFIED.to_dict() and m.lip_source == "identified x sha256:0"
    paper = Policy.from_training(res, "nao_like", RewardSpec.for_goal("balance"), robot_preset("nao_like"))
    assert paper.meta.lip_source == PAPER_SOURCE
    old = shipped_policy("nao_like", "balance").meta  # written before issue 21: no lip recorded
    assert old.lip is None and old.lip_source is None
    assert old.lip_params == robot_preset("nao_like") and old.pivot_span_mm == 120.0


def test_check_lip_match():
    paper = shipped_policy("nao_like", "balance")  # 480 ms, 120 mm
    assert check_lip_match(paper, 480.0, 120.0) is None
    assert check_lip_match(paper, 489.0, 111.0) is None  # within 10 ms, 10 mm
    why = check_lip_match(paper, 483.4, 62.0)
    assert "pivot span 120 mm, the robot's 62 mm" in why and "period" not in why and "\n" not in why
    why = check_lip_match(paper, 400.0, 62.0)
    assert "period 480 ms, the robot's 400 ms" in why and "pivot span" in why
    assert check_lip_match(paper, 483.4, 62.0, tol_span_mm=60.0) is None
    rl = load_policy(POLICY_DIR / shipped_name("nao_like", "balance", True))
    object.__setattr__(rl.meta, "foot_mm", None)  # a table whose foot is unknown: judged on its period only
    assert check_lip_match(rl, 480.0, 10.0) is None


def test_shipped_names_of_both_sets():
    assert shipped_name("nao_like", "balance", True) == "nao_like_balance_ankle.npz"
    assert shipped_name("nao_like", "balance", False, "paper") == "nao_like_balance_ankle_foot.npz"
    assert shipped_name("cycloid_like", "forward", False, "identified") == \
        "cycloid_like_forward_ankle_foot_identified.npz"
    with pytest.raises(ValueError, match="unknown LIP variant"):
        shipped_name("nao_like", "balance", True, "2011")
    assert shipped_policy("nao_like", "forward", False, lip="paper").meta.goal == "forward"


def test_shipped_identified_policy_missing_names_the_file(monkeypatch, tmp_path):
    import lipctl.policy as policy

    monkeypatch.setattr(policy, "POLICY_DIR", tmp_path)
    with pytest.raises(PolicyError, match="nao_like_balance_ankle_identified.npz: no such file"):
        policy.shipped_policy("nao_like", "balance", True, lip="identified")


def test_lipctl_reads_identified_files_without_mujoco():
    code = ("import sys, lipctl.train, lipctl.identified, lipctl.policy, lipctl.evaluate; "
            "assert not {'mujoco', 'pinocchio'} & set(sys.modules), 'lipctl imported MuJoCo'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_d_acts_only_in_the_trained_lips_swing_window(robot):
    """Outside its LIP's swing window the LIP ignores d, so the table's d there was never learnt: the lookup (LIP and
    robot alike) returns d = 0 there and the table's own d inside."""
    pol = shipped_policy(robot, "forward", ankle_only=False, lip="identified")
    lo, hi = pol.meta.lip_params.swing_window_ms
    half = 0.5 * pol.meta.period_ms
    grid = pol.meta.grid
    rng = np.random.default_rng(0)
    inside = outside = 0
    for _ in range(3000):
        x, xd, w = rng.uniform(-45, 45), rng.uniform(-250, 250), rng.uniform(-45, 45)
        t = rng.uniform(0, pol.meta.period_ms)
        tp = t if t < half else t - half
        c, d = pol.action(x, xd, w, t)
        cell = tuple(nearest_index(v, a.start, a.step, a.n)
                     for v, a in zip((x, xd, w, t), (grid.x_mm, grid.xdot_mm_s, grid.w_mm, grid.t_ms), strict=True))
        assert c == pol.c[cell]
        if lo <= tp < hi:
            inside += int(pol.d[cell] != 0)
            assert d == pol.d[cell]
        else:
            outside += int(pol.d[cell] != 0)
            assert d == 0
    assert inside > 100 and outside > 10  # both kinds of cell were met, with d != 0 in the table


def test_paper_tables_keep_every_d():
    pol = shipped_policy("nao_like", "forward", ankle_only=False)
    assert pol.meta.lip_params.swing_window_ms is None
    table = pol.kernel_table
    assert list(table[5]) == [-np.inf, np.inf]
