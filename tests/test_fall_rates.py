"""Regression on fall rates (issue 7): the CI-sized fixed-seed sweep against tests/fall_baseline.json.

Re-baseline on purpose with: python -m sim3d.fall_regression --write [--full DIR]
"""

import json

import pytest

from sim3d import fall_regression as fr


@pytest.fixture(scope="module")
def cells():
    return fr.run_ci_sweep()


def test_fall_rates_match_the_baseline(cells):
    baseline = json.loads(fr.BASELINE.read_text())
    problems = fr.check(cells, baseline)
    assert not problems, "\n".join(problems)


def test_the_check_catches_a_changed_rate(cells):
    baseline = {"cells": [dict(c) for c in cells]}
    assert fr.check(cells, baseline) == []
    moved = dict(baseline["cells"][0], falls=0 if cells[0]["falls"] >= 3 else cells[0]["trials"])
    assert fr.check(cells, {"cells": [moved, *baseline["cells"][1:]]})


def test_the_band_the_docstring_states():
    """2/6 accepts 1-4 of 6; 0/6 accepts 0-2; 6/6 accepts 4-6 (fall_regression's docstring)."""
    def passes(base_falls, falls):  # noqa: ANN001, ANN202
        cell = {"scenario": "step_obstacle", "controller": "on", "level": 2.0, "trials": 6}
        return not fr.check([dict(cell, falls=falls)], {"cells": [dict(cell, falls=base_falls)]})

    for base, accepted in ((2, {1, 2, 3, 4}), (0, {0, 1, 2}), (6, {4, 5, 6})):
        assert {k for k in range(7) if passes(base, k)} == accepted, base


def test_the_check_reports_a_cell_missing_on_either_side():
    on = {"scenario": "push", "controller": "on", "level": 0.5, "falls": 1, "trials": 5}
    off = dict(on, controller="off", falls=3)
    assert fr.check([on, off], {"cells": [on, off]}) == []
    assert [p for p in fr.check([on, off], {"cells": [on]}) if "not in the baseline" in p]
    assert [p for p in fr.check([on], {"cells": [on, off]}) if "not in the CI sweep" in p]


def test_the_check_asserts_the_full_sweeps_direction(cells):
    level = fr.REFERENCE_LEVELS_MM[-1]
    got = {c["controller"]: c["falls"] for c in cells if c["scenario"] == "step_obstacle" and c["level"] == level}
    if got["on"] == got["off"]:
        pytest.skip("the CI sweep has equal falls on and off at the reference level: no direction to contradict")
    wrong = "on>off" if got["on"] < got["off"] else "on<off"
    baseline = {"cells": cells, "full_sweep": {"scenario": "step_obstacle",
                                               "references": [{"level": level, "direction": wrong}]}}
    assert any("full sweep shows" in p for p in fr.check(cells, baseline))


def test_write_full_rejects_a_folder_of_another_robot_before_any_sweep(tmp_path, monkeypatch, capsys):
    (tmp_path / "summary.csv").write_text("controller,level,falls,trials\non,2.0,1,10\noff,2.0,2,10\n"
                                          "on,14.0,1,10\noff,14.0,9,10\n")
    (tmp_path / "headline.json").write_text(json.dumps({"robot": "cycloid_like", "scenario": "step_obstacle"}))

    def no_sweep(progress=False):
        raise AssertionError("the CI sweep ran before the folder was checked")

    monkeypatch.setattr(fr, "run_ci_sweep", no_sweep)
    monkeypatch.setattr(fr, "BASELINE", tmp_path / "baseline.json")
    with pytest.raises(SystemExit) as done:
        fr.main(["--write", "--full", str(tmp_path)])
    assert done.value.code == 2
    assert "cycloid_like" in capsys.readouterr().err and not (tmp_path / "baseline.json").exists()
    # a folder of the CI robot is read
    (tmp_path / "headline.json").write_text(json.dumps({"robot": "nao_like", "scenario": "step_obstacle"}))
    section = fr.full_sweep_section(tmp_path)
    assert [r["level"] for r in section["references"]] == fr.REFERENCE_LEVELS_MM


def test_the_check_counts_outcomes_not_only_falls():
    """The same falls with the climbs turned into stalls is caught; a baseline without outcome counts (written
    before they existed) is checked on its falls alone."""
    base = {"scenario": "step_obstacle", "controller": "on", "level": 14.0, "falls": 1, "trials": 6,
            "outcomes": {"climbed": 5, "stalled": 0, "fell": 1}}
    now = dict(base, outcomes={"climbed": 0, "stalled": 5, "fell": 1})
    problems = fr.check([now], {"cells": [base]})
    assert any("P(climbed)" in p for p in problems) and any("P(stalled)" in p for p in problems)
    assert not any("P(fall)" in p for p in problems)
    old = {k: v for k, v in base.items() if k != "outcomes"}
    assert fr.check([now], {"cells": [old]}) == []


def test_the_ci_sweep_cells_carry_outcome_counts(cells):
    for c in cells:
        assert sum(c["outcomes"].values()) == c["trials"] and c["outcomes"]["fell"] == c["falls"], c


def test_write_stores_the_outcome_counts_and_the_check_reads_them_back(tmp_path, monkeypatch, capsys):
    cells = [{"scenario": "step_obstacle", "controller": "on", "level": 14.0, "falls": 1, "trials": 6,
              "outcomes": {"climbed": 0, "stalled": 5, "fell": 1}}]
    monkeypatch.setattr(fr, "run_ci_sweep", lambda progress=False: [dict(c) for c in cells])
    monkeypatch.setattr(fr, "BASELINE", tmp_path / "baseline.json")
    assert fr.main(["--write"]) == 0
    written = json.loads((tmp_path / "baseline.json").read_text())
    assert written["cells"][0]["outcomes"] == cells[0]["outcomes"]
    assert fr.main([]) == 0 and "match the baseline" in capsys.readouterr().out
    cells[0]["outcomes"] = {"climbed": 5, "stalled": 0, "fell": 1}  # the same falls, the stalls now climbs
    assert fr.main([]) == 1 and "P(climbed)" in capsys.readouterr().out
