"""tools.reproduce: the --quick pipeline writes a report naming every figure with its PNGs; user errors exit 2."""

import json
import re
import subprocess
import sys

import pytest

from tools.reproduce import FIGURES, NOT, PARTLY, REPRODUCED, fig10_verdict, parse_only


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "tools.reproduce", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    p = _run("--out", str(out), "--quick", "--fig10-trials", "1", "--no-progress")
    assert p.returncode == 0, p.stderr
    return out


def test_quick_report_names_every_figure_and_png(quick_out):
    text = (quick_out / "report.md").read_text()
    assert "QUICK RUN" in text and "NOT meaningful" in text
    for name in FIGURES:
        assert f"## Fig. {name[3:]}:" in text, name
        res = json.loads((quick_out / f"{name}.json").read_text())
        assert res["verdict"] in (REPRODUCED, PARTLY, NOT)
        assert res["mode"] == "quick" and res["pngs"]
        for png in res["pngs"]:
            assert (quick_out / png).stat().st_size > 5_000, png
            assert f"]({png})" in text
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert all((quick_out / img).is_file() for img in images)
    assert "not run |" not in text


def test_only_reruns_a_part_and_keeps_the_rest(quick_out):
    before = json.loads((quick_out / "fig4.json").read_text())
    p = _run("--out", str(quick_out), "--quick", "--only", "7", "--no-progress")
    assert p.returncode == 0, p.stderr
    text = (quick_out / "report.md").read_text()
    assert "figures run now: fig7" in text
    assert all(f"## Fig. {n[3:]}:" in text for n in FIGURES)
    assert json.loads((quick_out / "fig4.json").read_text()) == before  # not rerun: its finish time and wall time too


def test_user_errors_exit_2_with_one_line(tmp_path):
    cases = (["--only", "fig8"], ["--fig10-robots", "asimo"], ["--fig10-heights", "5:1:1"], ["--trials", "0"],
             ["--fig10-heights", "0,500"], ["--fig10-trials", "10000"],
             ["--rl-table", str(tmp_path / "missing.rl")], ["--impulse-n", "x"], ["--bogus"], [],
             ["--seed", "-1"], ["--fig6-long-trials", "-2"], ["--fig9-seconds", "1e300"], ["--impulse-n", "10000000"],
             ["--workers", "100000"], ["--trials", "100000000000000000000"], ["--fig6-long-trials", "200000000"],
             ["--fig10-heights", "-4:4:2"])
    for extra in cases:
        args = extra if extra == [] else ["--out", str(tmp_path / "o"), "--quick", *extra]
        p = _run(*args, timeout=60)
        assert p.returncode == 2, (extra, p.stderr)
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in p.stderr, (extra, p.stderr)


def test_errors_come_before_the_2011_table_note_and_name_the_flag(tmp_path, monkeypatch, capsys):
    """issue 25: `--out /proc/x` printed the note about the missing 2011 table first; a height out of range named
    --height."""
    from cli_check import one_line_error

    from tools import reproduce

    monkeypatch.setattr(reproduce, "RL_PATH", tmp_path / "controller.rl")  # absent
    line = one_line_error(reproduce.main, ["--out", "/proc/x", "--quick"], capsys)
    assert line.startswith("tools.reproduce: error: --out '/proc/x' is not writable")
    line = one_line_error(reproduce.main, ["--out", str(tmp_path / "o"), "--quick", "--fig10-heights", "-4:4:2"],
                          capsys)
    assert "each level of --fig10-heights must be in [0, 100] mm" in line
    assert not (tmp_path / "o").exists()


def test_parse_only_and_fig10_rule():
    assert parse_only("fig10,3") == ["fig3", "fig10"]
    with pytest.raises(ValueError, match="valid"):
        parse_only("fig1")
    g = {"n_boot": 100, "undefined_replicates": 0}
    assert fig10_verdict({**g, "estimate": 72.0, "ci95": [10.0, 150.0]}) == REPRODUCED
    assert fig10_verdict({**g, "estimate": 72.0, "ci95": [-5.0, 150.0]}) == PARTLY
    assert fig10_verdict({**g, "estimate": 20.0, "ci95": [5.0, 40.0]}) == PARTLY
    assert fig10_verdict({**g, "estimate": -3.0, "ci95": [-20.0, 10.0]}) == NOT
    assert fig10_verdict({**g, "estimate": float("nan"), "ci95": [float("nan")] * 2}) == NOT
