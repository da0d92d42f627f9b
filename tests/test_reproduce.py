"""tools.reproduce: the --quick pipeline writes a report naming every figure with its PNGs; --report-only rebuilds
report.md and the results page from stored figN.json; user errors exit 2."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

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
             ["--fig10-heights", "-4:4:2"], ["--report-only"], ["--report-only", "--only", "3"],
             ["--results-page", str(tmp_path)])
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


REPO = Path(__file__).resolve().parents[1]


def test_each_figure_keeps_what_made_it_and_report_only_runs_nothing(quick_out):
    before = {n: (quick_out / f"{n}.json").read_text() for n in FIGURES}
    for name, text in before.items():
        res = json.loads(text)
        assert res["command"].startswith("python -m tools.reproduce --out ") and "--quick" in res["command"], name
        assert res["versions"]["mujoco"] and res["versions"]["git_commit"], name
    page = quick_out / "page" / "results.md"
    page.parent.mkdir()
    p = _run("--out", str(quick_out), "--report-only", "--results-page", str(page), timeout=120)
    assert p.returncode == 0, p.stderr
    assert {n: (quick_out / f"{n}.json").read_text() for n in FIGURES} == before  # nothing ran, nothing rewritten
    text = (quick_out / "report.md").read_text()
    assert "figures run now: none" in text and all(f"## Fig. {n[3:]}:" in text for n in FIGURES)
    assert text.count("<sub>made by `python -m tools.reproduce --out ") == len(FIGURES)
    page_text = page.read_text()
    assert "QUICK RUN" in page_text and all(f"### Fig. {n[3:]}:" in page_text for n in FIGURES)
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page_text)
    assert len(images) >= len(FIGURES) and all((page.parent / img).is_file() for img in images)


def test_results_page_is_rebuilt_from_the_stored_fig10_json(tmp_path):
    """results/repro/fig10.json in the format before the `command` and `versions` fields: the page takes the command
    from the folder's report.md (which names that run) and the versions from the sweep's provenance, and indexes every
    results/*/README.md."""
    from tools import reproduce

    stored = REPO / "results" / "repro"
    out = tmp_path / "repro"
    out.mkdir()
    for f in ("fig10_nao_like.png", "fig10_cycloid_like.png"):
        shutil.copy(stored / f, out / f)
    old = json.loads((stored / "fig10.json").read_text())
    made_by = old.pop("command", None) or "python -m tools.reproduce --out results/repro --only fig10"
    old.pop("versions", None)  # the format before these fields (a rebuild adds them to the stored file)
    (out / "fig10.json").write_text(json.dumps(old))
    # the report.md the sweep's own run wrote: it names that run's command, finished when the figure did
    (out / "report.md").write_text(f"# Reproduction report\n\nGenerated {old['finished_utc'][:16]} UTC by "
                                   f"`{made_by}`; figures run now: fig10 ({old['wall_s']:.0f} s wall); others ...\n")
    report_cmd = made_by
    page = tmp_path / "docs" / "results.md"
    page.parent.mkdir()
    assert reproduce.main(["--out", str(out), "--report-only", "--results-page", str(page)]) == 0
    new = json.loads((out / "fig10.json").read_text())
    assert new["command"] == report_cmd and re.search(r"--only \S*fig10", report_cmd)
    assert {k: v for k, v in new.items() if k not in ("command", "versions")} == old  # the numbers as they were
    text = page.read_text()
    assert "### Fig. 10: P(fall) against step height" in text and old["summary"] in text
    assert all(line in text for line in old["measured_md"] if line)
    assert f"<sub>made by `{report_cmd}`; MuJoCo 4.2.0" in text
    assert all((page.parent / img).is_file() for img in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text))
    readmes = sorted((REPO / "results").glob("*/README.md"))
    assert {r.parent.name for r in readmes} >= {"learn", "push"}
    for readme in readmes:
        title = next(ln[2:].strip() for ln in readme.read_text().splitlines() if ln.startswith("# "))
        link = Path(re.search(rf"\]\(([^)]*results/{readme.parent.name}/README\.md)\)", text).group(1))
        assert (page.parent / link).resolve() == readme.resolve() and f"**{title}**" in text
    notebook = REPO / "docs" / "notebook.md"
    assert notebook.read_text().rstrip("\n") in text  # verbatim
    rebuilt = (out / "report.md").read_text()
    assert "figures run now: none" in rebuilt and f"<sub>made by `{report_cmd}`" in rebuilt
    # a second rebuild keeps the command (now in fig10.json) although report.md no longer names that run
    assert reproduce.main(["--out", str(out), "--report-only", "--results-page", str(page)]) == 0
    assert f"<sub>made by `{report_cmd}`" in page.read_text()


def test_the_committed_results_page_is_what_the_code_writes():
    """docs/results.md cannot drift: it equals the page tools.reproduce builds now from results/repro, the results
    READMEs and docs/notebook.md (but the sentence stamping when it was written)."""
    from tools.reproduce import FIGURE_MODULES
    from tools.reproduce.report import PAGE_STAMP, load_results, recover_command, results_page

    out, page = REPO / "results" / "repro", REPO / "docs" / "results.md"
    results = load_results(out, FIGURES)
    for res in results.values():
        res.command = res.command or recover_command(out, res)
    want = results_page(page, out, FIGURE_MODULES, results, ["--out", "results/repro", "--report-only"])

    def unstamped(text: str) -> list[str]:
        return [ln for ln in text.splitlines() if not ln.startswith(PAGE_STAMP)]

    assert unstamped(page.read_text()) == unstamped(want), (
        "docs/results.md is stale: rebuild it with python -m tools.reproduce --out results/repro --report-only")
