"""tools/train_all.py --lip: both sets of tables (paper, identified) with distinct names and their LIPs recorded,
selected by lipctl.policy.shipped_policy(lip=...)."""

import json

import pytest
from cli_check import one_line_error

import lipctl.policy as policy
from lipctl.identified import LIP_FILE_FORMAT
from lipctl.params import LipParams, robot_preset
from tools import train_all

IDENTIFIED = LipParams(h_mm=172.0, foot_mm=60.0, period_ms=483.4, pivots_given_mm=(-33.0, 0.0, 27.0),
                       exchange_ms=210.0, swing_window_ms=(24.0, 205.0), ankle_w_ratio=1.37)


def test_both_sets_for_one_robot(tmp_path, monkeypatch):
    lips = tmp_path / "lips"
    lips.mkdir()
    (lips / "nao_like.json").write_text(json.dumps({"format": LIP_FILE_FORMAT, "robot": "nao_like",
                                                    "lip_params": IDENTIFIED.to_dict()}))
    out = tmp_path / "pol"
    assert train_all.main(["--lip", "both", "--lip-params-dir", str(lips), "--robots", "nao_like",
                           "--trials", "20", "--foot-trials", "20", "--out-dir", str(out)]) == 0
    assert len(list(out.glob("*.npz"))) == 12
    monkeypatch.setattr(policy, "POLICY_DIR", out)
    for goal in ("balance", "forward", "backward"):
        for ankle_only in (True, False):
            ident = policy.shipped_policy("nao_like", goal, ankle_only, lip="identified").meta
            paper = policy.shipped_policy("nao_like", goal, ankle_only).meta
            assert ident.lip_params == IDENTIFIED and ident.lip_source.startswith("identified nao_like.json sha256:")
            assert paper.lip_params == robot_preset("nao_like") and paper.lip_source == "paper"
            assert (ident.goal, ident.ankle_only, ident.trials) == (goal, ankle_only, 20)


@pytest.mark.parametrize(("argv", "needle"), [
    (["--lip", "identified", "--lip-params-dir", "/nonexistent"], "/nonexistent/cycloid_like.json: cannot read"),
    (["--lip", "identified", "--lip-params-dir", "."], "cycloid_like.json: cannot read"),
    (["--robots", "asimo"], "unknown robot 'asimo'"),
    (["--lip", "2011"], "invalid choice"),
])
def test_bad_lip_flags(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = one_line_error(train_all.main, [*argv, "--out-dir", str(tmp_path / "o")], capsys)
    assert err.startswith("train_all: error: ") and needle in err


def test_the_shipped_tables_are_replaced_only_when_asked(tmp_path, monkeypatch, capsys):
    """issue 25: without --out-dir the tool overwrote lipctl/policies; now it stops before training."""
    monkeypatch.setattr(train_all, "train", lambda *a, **k: pytest.fail("trained"))
    err = one_line_error(train_all.main, ["--trials", "20"], capsys)
    assert err.startswith("train_all: error: give --out-dir DIR for the new tables, or --replace-shipped")
    err = one_line_error(train_all.main, ["--replace-shipped", "--out-dir", str(tmp_path / "o")], capsys)
    assert "does not go with another --out-dir" in err
    assert list(tmp_path.iterdir()) == []
