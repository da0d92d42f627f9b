"""Faults (issue 24): the flags' checks, what each fault reaches (the robot's senses and actions, never the ground
truth), fall_curve's trial ids with and without them, sim3d.fault_sweep's tiny run, provenance and --resume-any."""

import csv
import json

import numpy as np
import pytest
from cli_check import one_line_error

from sim3d import fall_curve as fc
from sim3d import fault_sweep, push, step_obstacle
from sim3d.experiments.sweep import PROVENANCE_FILE, ResumeError, claim_folder, provenance
from sim3d.robot.faults import FaultError, Faults
from sim3d.robot.physics import build_model
from sim3d.robot.sensors import read_sensors
from sim3d.scenario import ControllerChoice, Scenario, make_walker


def test_faults_text_round_trip_and_ranges():
    f = Faults(dead_fsr="l_rl", fsr_dropout=0.1, imu_bias_deg_s=-2.5, latency_ms=20, mass_error_pct=10,
               friction_mu=0.3)
    assert Faults.from_text(f.text) == f and Faults().text == "" and Faults().none
    assert f.text == "dead_fsr=l_rl,fsr_dropout=0.1,imu_bias_deg_s=-2.5,latency_ms=20,mass_error_pct=10,friction_mu=0.3"
    assert f.latency_ticks == 2 and f.mass_scale == pytest.approx(1.1)
    for bad in ({"latency_ms": 15}, {"latency_ms": -10}, {"fsr_dropout": 1.5}, {"dead_fsr": "l_xx"},
                {"mass_error_pct": -50}, {"friction_mu": 0.0}, {"imu_bias_deg_s": float("nan")}):
        with pytest.raises(FaultError):
            Faults(**bad)


@pytest.mark.parametrize(("argv", "says"), [
    (["--latency-ms", "15"], "whole number of 10 ms"), (["--fsr-dropout", "-0.1"], "probability"),
    (["--dead-fsr", "l_front"], "invalid choice"), (["--mass-error", "-70"], "--mass-error"),
    (["--friction", "-1"], "--friction"), (["--imu-bias", "x"], "expected a number"),
])
def test_bad_fault_flags_are_one_line_errors(argv, says, capsys):
    assert says in one_line_error(push.main, argv, capsys)
    assert says in one_line_error(fc.main, [*argv, "--out", "unused"], capsys)


def test_sensor_faults_reach_the_readings_only():
    """A dead FSR reads 0 N and a dropped foot NaN in what the loop got, while the physics (ground truth) reads
    the load; the gyro bias is in the sensed pitch rate only."""
    choice = ControllerChoice.parse("off")
    faults = Faults(dead_fsr="l_rl", fsr_dropout=0.3, imu_bias_deg_s=5.0)
    w = make_walker(Scenario(duration_s=1.0), "nao_like", choice, seed=1, faults=faults)
    dead_loaded = dropped = 0
    for _ in range(60):
        w.tick()
        sensed, phys = w.loop.last_readings, w.phys
        true_l = phys.fsr_n("l")  # the physics' reading after the tick (ground truth of the sole's load)
        dropped += bool(np.isnan(sensed.fsr_l_n).all() or np.isnan(sensed.fsr_r_n).all())
        if not np.isnan(sensed.fsr_l_n).any():
            assert sensed.fsr_l_n[2] == 0.0
        dead_loaded += bool(true_l[2] > 1.0)
    assert dead_loaded > 10 and 5 < dropped < 55  # the true rear-left sensor carried load; drops happened
    truth = read_sensors(w.phys)  # the gyro as the physics reads it now, and as the robot gets it
    sensed = w.loop.sensors.apply(truth)
    assert sensed.imu_gyro_rad_s[1] == pytest.approx(truth.imu_gyro_rad_s[1] + np.radians(5.0))
    assert sensed.imu_gyro_rad_s[0] == truth.imu_gyro_rad_s[0]


def test_command_latency_delays_the_servo_targets_by_whole_ticks():
    choice = ControllerChoice.parse("off")
    w = make_walker(Scenario(duration_s=1.0), "nao_like", choice, seed=2, faults=Faults(latency_ms=30))
    start = w.phys.targets_rad
    computed = []
    step_with = w.gait.step_with

    def spy(*a, **k):
        t = step_with(*a, **k)
        computed.append(np.array(t, dtype=float))
        return t

    w.gait.step_with = spy
    acted = []
    for _ in range(12):
        w.tick()
        acted.append(w.phys.targets_rad)
    for k in range(3):
        np.testing.assert_array_equal(acted[k], start)  # nothing computed has arrived yet
    for k in range(3, 12):
        np.testing.assert_array_equal(acted[k], np.clip(computed[k - 3], w.phys._ctrl_lo, w.phys._ctrl_hi))
    assert not np.array_equal(computed[0], start)  # the gait moved: the check compares different targets


def test_mass_error_and_friction_change_the_world_not_the_robots_model():
    nominal = build_model("nao_like")
    choice = ControllerChoice.parse("on")
    w = make_walker(Scenario(duration_s=1.0), "nao_like", choice, seed=0,
                    faults=Faults(mass_error_pct=20, friction_mu=0.3))
    m = w.phys.model
    np.testing.assert_allclose(m.body_mass, 1.2 * nominal.body_mass)
    np.testing.assert_allclose(m.body_ipos, nominal.body_ipos)  # the CoM of each body stays
    assert m.geom("l_foot_collision").friction[0] == 0.3 and m.geom("floor").friction[0] == 0.3
    plain = make_walker(Scenario(duration_s=1.0), "nao_like", choice, seed=0)
    assert w.lip == plain.lip and w.estimator.lip == plain.estimator.lip  # the controller's nominal robot
    for _ in range(30):
        w.tick()
    c = w.phys.data.contact
    feet = {m.geom("l_foot_collision").id, m.geom("r_foot_collision").id}
    frictions = [float(c.friction[i][0]) for i in range(w.phys.data.ncon) if {int(c.geom1[i]), int(c.geom2[i])} & feet]
    assert frictions and set(frictions) == {0.3}  # the contacts MuJoCo solves use it


def test_json_records_faults_and_provenance(capsys):
    assert step_obstacle.main(["--height", "4", "--duration", "0.5", "--latency-ms", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["faults"] == "latency_ms=10"
    assert out["provenance"] == provenance()
    assert set(out["provenance"]) >= {"mujoco", "pinocchio", "numpy", "numba", "filterpy", "git_commit"}


def test_fall_curve_ids_carry_faults_only_when_set():
    plain = fc.trial_specs("step_obstacle", "nao_like", [4.0], ["on"], 1, 0, 8.0)
    assert plain[0]["trial_id"] == "step_obstacle|nao_like|on|0|4|0|8s" and "faults" not in plain[0]
    faulty = fc.trial_specs("step_obstacle", "nao_like", [4.0], ["on"], 1, 0, 8.0, faults="latency_ms=20")
    assert faulty[0]["trial_id"] == "step_obstacle|nao_like|on|0|4|0|8s|faults:latency_ms=20"
    assert faulty[0]["faults"] == "latency_ms=20"


def test_fault_sweep_tiny_run_resumes_and_refuses_other_provenance(tmp_path, capsys):
    argv = ["--scenarios", "push", "--faults", "latency_ms=20", "--controller", "off", "--trials", "1",
            "--duration", "2.5", "--workers", "1", "--no-progress", "--out", str(tmp_path)]
    assert fault_sweep.main(argv) == 0
    assert "2 trials (2 run now, 0 resumed)" in capsys.readouterr().out
    for name in ("trials.csv", PROVENANCE_FILE, "fault_table.csv", "fault_table.md", "fault_sweep.png"):
        assert (tmp_path / name).is_file(), name
    rows = list(csv.DictReader((tmp_path / "fault_table.csv").open()))
    assert [(r["fault"], r["level"], r["trials"]) for r in rows] == [("none", "", "1"), ("latency_ms", "20", "1")]
    trials = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert {t["faults"] for t in trials} == {"", "latency_ms=20"} and len({t["seed"] for t in trials}) == 1
    assert fault_sweep.main(argv) == 0
    assert "(0 run now, 2 resumed)" in capsys.readouterr().out
    made = json.loads((tmp_path / PROVENANCE_FILE).read_text())
    (tmp_path / PROVENANCE_FILE).write_text(json.dumps({**made, "mujoco": "0.0.1"}))
    err = one_line_error(fault_sweep.main, argv, capsys)
    assert "mujoco 0.0.1" in err and "--resume-any" in err
    assert fault_sweep.main([*argv, "--resume-any"]) == 0
    assert json.loads((tmp_path / PROVENANCE_FILE).read_text())["resumed_by"] == [provenance()]


def test_a_folder_without_provenance_is_unknown(tmp_path):
    out = tmp_path / "trials.csv"
    out.write_text("trial_id,x,error\nt0,1,\n")  # older code: trials, no provenance.json
    with pytest.raises(ResumeError, match="unknown versions"):
        claim_folder(out)
    assert not (tmp_path / PROVENANCE_FILE).exists()
    claim_folder(out, resume_any=True)
    assert json.loads((tmp_path / PROVENANCE_FILE).read_text())["mujoco"] == "unknown"
    fresh = tmp_path / "new" / "trials.csv"
    fresh.parent.mkdir()
    assert claim_folder(fresh) == provenance() and (fresh.parent / PROVENANCE_FILE).is_file()


def test_fall_curve_refuses_a_folder_of_unknown_provenance(tmp_path, capsys):
    (tmp_path / "trials.csv").write_text("trial_id,error\nold,\n")  # made by code before provenance.json
    argv = ["--heights", "0", "--trials", "1", "--duration", "1", "--workers", "1", "--no-progress",
            "--out", str(tmp_path)]
    assert "unknown versions and commit" in one_line_error(fc.main, argv, capsys)
    assert not (tmp_path / PROVENANCE_FILE).exists()


def test_provenance_marks_changed_code_not_rewritten_results(tmp_path):
    """'+ uncommitted changes' for a changed or new file of the code, not for a results folder a sweep rewrites."""
    import shutil
    import subprocess

    from sim3d.experiments.sweep import provenance

    if shutil.which("git") is None:
        pytest.skip("no git")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(tmp_path)]
    (tmp_path / "sim3d").mkdir()
    (tmp_path / "results").mkdir()
    (tmp_path / "sim3d" / "a.py").write_text("x = 1\n")
    (tmp_path / "results" / "old.csv").write_text("1\n")
    for cmd in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "c"]):
        subprocess.run(git + cmd, check=True)

    def dirty():
        return provenance(tmp_path)["git_commit"].endswith("+ uncommitted changes")

    assert not dirty()
    (tmp_path / "results" / "old.csv").write_text("2\n")  # a committed result rewritten
    (tmp_path / "results" / "new.csv").write_text("3\n")
    assert not dirty()
    (tmp_path / "sim3d" / "b.py").write_text("y = 2\n")  # new code
    assert dirty()
    (tmp_path / "sim3d" / "b.py").unlink()
    (tmp_path / "sim3d" / "a.py").write_text("x = 2\n")  # changed code
    assert dirty()
