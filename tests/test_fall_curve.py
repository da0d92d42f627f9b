"""sim3d.fall_curve: level ranges, a tiny sweep's outputs, resume, errored trials, exit-2 errors."""

import csv
import json

import pytest
from cli_check import one_line_error

from sim3d import fall_curve as fc


def test_parse_range():
    assert fc.parse_range("0:20:2", "--heights") == [float(v) for v in range(0, 21, 2)]
    assert fc.parse_range("0:3:0.5", "--impulses")[-1] == 3.0
    assert fc.parse_range("4,2,2", "--heights") == [2.0, 4.0]
    for bad, msg in (("0:20:0", "START:STOP:STEP"), ("5:1:1", "START:STOP:STEP"), ("a:b:c", "START:STOP:STEP"),
                     ("0:inf:1", "START:STOP:STEP"), (",", "no values"), ("0,nan", "must be finite"),
                     ("0:1e12:1", "gives 1000000000001 levels")):  # counted, never listed
        with pytest.raises(ValueError, match=msg):
            fc.parse_range(bad, "--heights")


def test_tiny_sweep_writes_every_output_and_resumes(tmp_path, capsys):
    argv = ["--heights", "0,4", "--trials", "2", "--duration", "1.5", "--workers", "1", "--no-progress",
            "--out", str(tmp_path)]
    assert fc.main(argv) == 0
    first = capsys.readouterr().out
    assert "8 trials (8 run now, 0 resumed)" in first
    for name in ("trials.csv", "provenance.json", "summary.csv", "headline.json", "fall_curve.png"):
        assert (tmp_path / name).is_file(), name
    header = next(csv.reader((tmp_path / "trials.csv").open()))
    assert header[-len(fc.OUTCOME_COLUMNS):] == list(fc.OUTCOME_COLUMNS)  # a finished trial's keys, in order
    rows = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert {(r["controller"], float(r["level"])) for r in rows} == {(c, h) for c in ("on", "off") for h in (0, 4)}
    assert all(int(r["trials"]) == 2 for r in rows)
    for r in rows:  # every trial has one outcome; 'fell' is the falls
        assert sum(int(r[f"n_{k}"]) for k in ("climbed", "stalled", "fell")) == 2 and r["n_fell"] == r["falls"]
        assert float(r["climbed_ci_low"]) <= float(r["p_climbed"]) <= float(r["climbed_ci_high"])
    trials = list(csv.DictReader((tmp_path / "trials.csv").open()))
    for t in trials:
        assert t["outcome"] in ("climbed", "stalled", "fell") and (t["outcome"] == "fell") == (t["fell"] == "1")
        assert (t["fall_where"] != "") == (t["fell"] == "1") and t["stepped_off_s"] == ""  # a platform
    head = json.loads((tmp_path / "headline.json").read_text())
    assert set(head["h50"]) == {"on", "off"} and head["outcomes"] == ["climbed", "stalled", "fell"]
    assert set(head["provenance"]) == {"mujoco", "pinocchio", "numpy", "numba", "filterpy", "python", "git_commit"}
    assert json.loads((tmp_path / "provenance.json").read_text()) == head["provenance"]
    import mujoco
    import numpy
    import pinocchio
    assert (head["provenance"]["mujoco"], head["provenance"]["pinocchio"], head["provenance"]["numpy"]) == (
        mujoco.__version__, pinocchio.__version__, numpy.__version__)
    assert fc.main(argv) == 0
    assert "8 trials (0 run now, 8 resumed)" in capsys.readouterr().out


def test_an_episode_error_is_recorded_not_raised():
    spec = fc.trial_specs("step_obstacle", "nao_like", [4.0], ["on"], 1, 0, 1.0)[0]
    spec["controller"] = "/no/such/policy.npz"
    out = fc.trial_worker(spec)
    assert out["fell"] == "" and "policy" in out["error"]
    assert set(out) == set(fc.OUTCOME_COLUMNS)


def test_trial_ids_name_the_duration_and_the_seed_packing_is_guarded():
    a = fc.trial_specs("step_obstacle", "nao_like", [0.0, 4.0], ["on"], 3, 0, 8.0)
    b = fc.trial_specs("step_obstacle", "nao_like", [0.0, 4.0], ["on"], 3, 0, 5.0)
    assert [s["seed"] for s in a] == [s["seed"] for s in b]
    assert not {s["trial_id"] for s in a} & {s["trial_id"] for s in b}  # a folder never resumes another duration
    for trials, levels, seed in ((fc.MAX_TRIALS, [0.0], 0), (1, [0.0] * fc.MAX_LEVELS, 0), (1, [0.0], -1)):
        with pytest.raises(ValueError, match="seed packing"):
            fc.trial_specs("step_obstacle", "nao_like", levels, ["on"], trials, seed, 8.0)
    with pytest.raises(ValueError, match="height"):
        fc.check_levels("step_obstacle", [0.0, 500.0], 8.0)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--trials", "0"], "--trials"),
        (["--trials", "10000"], "--trials"),
        (["--robot", "asimo"], "valid robots"),
        (["--heights", "0:20:0"], "--heights"),
        (["--scenario", "push", "--heights", "0:4:2"], "--impulses"),
        (["--bar-heights", "80"], "--bar-heights belongs"),
        (["--scenario", "low_bar", "--bar-heights", "5"], "each level of --bar-heights must be in"),
        (["--scenario", "push", "--step-length", "300"], "--step-length"),
        (["--scenario", "low_bar_speed", "--speeds", "0:100:50"], "--speed"),
        (["--speeds", "100"], "--speeds belongs"),
        (["--step-length", "-300"], "--step-length"),
        (["--controller", "on,on"], "distinct"),
        (["--controller", "on,identified"], "distinct"),  # 'on' is the identified set
        (["--controller", "on+foot,on", "--foot-placement"], "distinct"),
        (["--controller", "paper"], "--allow-mismatch"),
        (["--scenario", "push_forward", "--heights", "0:4:2"], "--impulses"),
        (["--heights", "0,500"], "each level of --heights must be in [0, 100] mm"),
        # issue 25: a range starting below zero is the flag's value (not a missing one), named as the sweep's flag
        (["--heights", "-4:4:2"], "each level of --heights must be in [0, 100] mm (0 = flat ground), got -4"),
        (["--scenario", "push", "--impulses", "-1:1:0.5"], "each level of --impulses must be in [0, "),
        (["--scenario", "low_bar_speed", "--speeds", "-50"], "into the bar: each level of --speeds > 0, got -50"),
        (["--workers", "100000"], "at most"),
        (["--seed", "-1"], "--seed"),
        (["--out", ""], "empty path"),  # the last --out wins over the test's folder
    ],
)
def test_bad_flags_exit_2(argv, needle, tmp_path, capsys):
    assert needle in one_line_error(fc.main, ["--out", str(tmp_path), *argv], capsys)


def test_the_foot_tables_with_and_without_the_mirror_fallback_are_distinct_controllers(tmp_path, capsys):
    """on+foot and on+rawfoot can share a sweep (fall_curve, fault_sweep): the run stops at the later bad flag."""
    from sim3d import fault_sweep

    for main in (fc.main, fault_sweep.main):
        err = one_line_error(main, ["--out", str(tmp_path), "--controller", "on+foot,on+rawfoot", "--duration", "0"],
                             capsys)
        assert "distinct" not in err and "--duration" in err
        err = one_line_error(main, ["--out", str(tmp_path), "--controller", "on+rawfoot,on+rawfoot"], capsys)
        assert "distinct" in err


def test_a_folder_written_before_a_column_was_added_exits_2_before_any_trial(tmp_path, monkeypatch, capsys):
    spec = fc.trial_specs("step_obstacle", "nao_like", [0.0], ["on"], 1, 0, 1.5)[0]
    old = [c for c in [*spec, *fc.OUTCOME_COLUMNS] if c not in ("sensor_noise", "fall_direction", "error")]
    (tmp_path / "trials.csv").write_text(",".join(old) + "\n")

    def no_trial(spec):
        raise AssertionError("a trial ran before the folder was checked")

    monkeypatch.setattr(fc, "trial_worker", no_trial)
    with pytest.raises(SystemExit) as exc:
        fc.main(["--heights", "0", "--trials", "1", "--duration", "1.5", "--workers", "1", "--no-progress",
                 "--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fall_direction, error" in err[0] and "new folder" in err[0]


def test_mujoco_trials_are_identical_with_one_or_two_workers(tmp_path):
    from sim3d.experiments.sweep import read_rows, run_sweep

    specs = fc.trial_specs("step_obstacle", "nao_like", [4.0], ["on", "off"], 2, 3, 1.5)
    keys = ("trial_id", "fell", "fall_time_s", "max_tilt_deg", "first_contact_s", "obstacle_distance_mm")
    runs = []
    for workers in (1, 2):
        run_sweep(specs, fc.trial_worker, tmp_path / f"w{workers}.csv", workers=workers, progress=False)
        runs.append(sorted(tuple(r[k] for k in keys) for r in read_rows(tmp_path / f"w{workers}.csv")))
    assert runs[0] == runs[1]


def test_an_unusable_policy_file_is_refused_before_the_sweep(tmp_path, capsys):
    """A file that is no policy, or an ankle-only table with --foot-placement, used to run the whole sweep with every
    trial of it an `error` row (exit 0); now one line, exit 2, and nothing is written."""
    from lipctl.policy import POLICY_DIR

    not_a_policy = tmp_path / "notes.txt"
    not_a_policy.write_text("not a table")
    ankle_only = str(POLICY_DIR / "nao_like_forward_ankle.npz")
    for extra, needle in ((["--controller", f"on,{not_a_policy}"], "not a policy file"),
                          (["--controller", ankle_only, "--foot-placement"], "ankle-only")):
        out = tmp_path / "sweep"
        assert needle in one_line_error(fc.main, ["--heights", "0", "--trials", "1", "--out", str(out), *extra],
                                        capsys)
        assert not out.exists()


def test_push_forward_is_the_push_toward_the_front():
    back, front = fc.make_scenario("push", 1.2, 5.0), fc.make_scenario("push_forward", 1.2, 5.0)
    assert (back.direction_deg, front.direction_deg) == (180.0, 0.0)
    assert front.impulse_ns == back.impulse_ns == 1.2 and front.name != back.name  # their own trial ids
    ids = {s["trial_id"].split("|")[0] for s in fc.trial_specs("push_forward", "nao_like", [1.2], ["off"], 1, 0, 5.0)}
    assert ids == {"push_forward"}


def test_a_level_that_g_would_round_keeps_its_exact_value():
    """'%g' wrote 0.333333333 as 0.333333: the trial ran at that level and matched none of the summary's."""
    assert fc.level_text(2.0) == "2" and fc.level_text(0.5) == "0.5"  # ids of older folders unchanged
    specs = fc.trial_specs("step_obstacle", "nao_like", [0.333333333], ["on"], 1, 0, 1.0)
    assert float(specs[0]["level"]) == 0.333333333
    rows = [{**specs[0], "fell": "1", "fall_direction": "forward"}]
    (cell,) = fc.summarise(rows, ["on"], [0.333333333])
    assert cell["trials"] == 1 and cell["falls"] == 1


def test_a_plank_has_its_own_trial_ids_and_the_platform_keeps_the_old_ones():
    platform = fc.trial_specs("step_obstacle", "nao_like", [0.0, 4.0], ["on"], 1, 0, 8.0)
    plank = fc.trial_specs("step_obstacle", "nao_like", [0.0, 4.0], ["on"], 1, 0, 8.0, step_length_mm=300.0)
    assert platform[1]["trial_id"] == "step_obstacle|nao_like|on|0|4|10000|8s"  # as before the platform
    assert plank[1]["trial_id"] == "step_obstacle|nao_like|on|0|4|10000|8s|plank300mm"
    assert plank[1]["step_length_mm"] == "300" and platform[1]["step_length_mm"] == ""
    assert plank[0]["trial_id"] == platform[0]["trial_id"]  # flat ground: no step, no plank
    out = fc.trial_worker(dict(plank[1], duration_s=1.0))
    assert out["error"] == "" and out["outcome"] in ("climbed", "stalled", "fell")


def test_a_low_bar_sweep_reports_its_outcomes(tmp_path, capsys):
    argv = ["--scenario", "low_bar", "--bar-heights", "230", "--trials", "1", "--duration", "2.5", "--workers", "1",
            "--no-progress", "--controller", "off", "--out", str(tmp_path)]
    assert fc.main(argv) == 0
    assert "stayed_up / no_contact / fell" in capsys.readouterr().out
    (t,) = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert t["scenario"] == "low_bar" and t["outcome"] in ("stayed_up", "no_contact", "fell")
    assert (t["outcome"] == "no_contact") == (t["first_contact_s"] == "") or t["outcome"] == "fell"
    assert float(t["obstacle_distance_mm"]) > 0
    (cell,) = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert sum(int(cell[f"n_{k}"]) for k in ("stayed_up", "no_contact", "fell")) == 1


def test_a_low_bar_speed_sweep_walks_at_each_speed():
    (spec,) = fc.trial_specs("low_bar_speed", "nao_like", [50.0], ["off"], 1, 0, 1.0)
    assert spec["trial_id"].startswith("low_bar_speed|") and spec["level"] == "50"
    scen = fc.make_scenario("low_bar_speed", 50.0, 1.0)
    assert scen.speed_mm_s == 50.0 and scen.height_mm is None  # the bar at hip height
    out = fc.trial_worker(spec)
    assert out["error"] == "" and out["outcome"] in fc.outcomes("low_bar_speed")
