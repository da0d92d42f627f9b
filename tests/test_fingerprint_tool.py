"""tools/trajectory_fingerprint.py: the same code gives the same fingerprint, a changed one is reported, bad input
is one line and exit 2."""

from __future__ import annotations

import json

import pytest

from tools import trajectory_fingerprint as fp

CASE = "push, nao"  # one of the shortest episodes


def test_the_fingerprint_covers_every_tick():
    digest, ticks = fp.fingerprint(CASE)
    assert ticks == 400 and len(digest) == 64  # the push episode's 4 s at 100 Hz, each tick hashed


def test_same_code_same_fingerprint_and_a_difference_is_reported(tmp_path, capsys):
    out = tmp_path / "fp.json"
    assert fp.main(["--only", CASE, "--out", str(out)]) == 0
    assert fp.main(["--only", CASE, "--compare", str(out)]) == 0
    assert "all 1 compared identical" in capsys.readouterr().out
    changed = json.loads(out.read_text())
    changed[CASE] = "0" * 64
    out.write_text(json.dumps(changed))
    assert fp.main(["--only", CASE, "--compare", str(out)]) == 1
    assert f"1 of 1 differ from {out}: {CASE}" in capsys.readouterr().out
    out.write_text(json.dumps({}))
    assert fp.main(["--only", CASE, "--compare", str(out)]) == 0
    assert f"1 not in {out} (not compared): {CASE}" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "msg"), [(["--only", "nope"], "unknown episode 'nope'; valid: step 8 mm"),
                                           (["--compare", "/no/such.json"], "cannot read it")])
def test_bad_input_is_one_line_and_exit_2(argv, msg, capsys):
    assert fp.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("trajectory_fingerprint: error: ") and msg in err


@pytest.mark.parametrize("where", ["proc", "folder", "under_a_file", "missing_folder"])
def test_an_unwritable_out_is_refused_before_any_episode(where, tmp_path, capsys, monkeypatch):
    """issue 25: --out was written after all the episodes had run, then a traceback."""
    (tmp_path / "file").write_text("x")
    out = {"proc": "/proc/x.json", "folder": str(tmp_path), "under_a_file": str(tmp_path / "file" / "x.json"),
           "missing_folder": str(tmp_path / "missing" / "x.json")}[where]
    monkeypatch.setattr(fp, "fingerprints", lambda *a, **k: pytest.fail("an episode ran"))
    assert fp.main(["--only", CASE, "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("trajectory_fingerprint: error: --out: cannot write")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_missing_rl_table_is_one_line(tmp_path, capsys):
    assert fp.main(["--rl-table", str(tmp_path / "controller.rl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--rl-table" in err and "rUNSWift's 2014 code release (GPL-2)" in err
