"""Issue 25's bad inputs that slipped through: each one line on stderr and exit 2, no file left behind; or, where the
mismatch is a legitimate experiment, refused unless --allow-mismatch, then a warning line and a recorded field."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from cli_check import one_line_error

from lipctl.policy import POLICY_DIR
from sim3d import reverse, step_obstacle

CYCLOID_FORWARD = POLICY_DIR / "cycloid_like_forward_ankle_identified.npz"
NAO_BALANCE = POLICY_DIR / "nao_like_balance_ankle_identified.npz"
NAO_FORWARD = POLICY_DIR / "nao_like_forward_ankle_identified.npz"
NAO_FORWARD_FOOT = POLICY_DIR / "nao_like_forward_ankle_foot_identified.npz"


@pytest.mark.parametrize(("main", "argv", "needle"), [
    (step_obstacle.main, ["--height", "0", "--controller", str(CYCLOID_FORWARD)], "cycloid_like"),
    (step_obstacle.main, ["--height", "0", "--controller", str(NAO_BALANCE)],
     "the balance table would drive the forward goal (--allow-mismatch"),
    (reverse.main, ["--controller", str(NAO_FORWARD)], "the forward table would drive the backward goal"),
    (step_obstacle.main, ["--height", "0", "--controller", str(NAO_FORWARD_FOOT)],
     "an ankle + swing-foot table (forward): add --foot-placement"),
    (step_obstacle.main, ["--height", "0", "--controller", str(NAO_FORWARD_FOOT), "--allow-mismatch"],
     "--foot-placement"),  # dropping d is never allowed: the table's c counts on its d
    (step_obstacle.main, ["--height", "0", "--duration", "0.001"], "--duration must be in [0.01, 600] s"),
    (step_obstacle.main, ["--height", "0", "--duration", "0"], "at least one 10 ms control tick"),
])
def test_a_mismatched_table_or_a_zero_tick_run_is_one_line(main, argv, needle, tmp_path, capfd):
    rrd = tmp_path / "run.rrd"
    line = one_line_error(main, [*argv, "--rrd", str(rrd)], capfd)
    assert needle in line, line
    assert list(tmp_path.iterdir()) == []


def _json_run(argv: list[str]) -> tuple[dict, list[str]]:
    p = subprocess.run([sys.executable, "-m", "sim3d.step_obstacle", *argv, "--json"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), p.stderr.strip().splitlines()


def test_an_allowed_mismatch_warns_and_is_recorded():
    res, warnings = _json_run(["--height", "0", "--duration", "0.3", "--controller", str(CYCLOID_FORWARD),
                               "--allow-mismatch"])
    assert res["policy_robot"] == "cycloid_like" and res["controller_lip_mismatch"]
    assert "policy_goal" not in res  # a forward table on a forward walk
    assert any("warning: a table trained for the cycloid_like runs the nao_like" in w for w in warnings)
    res, warnings = _json_run(["--height", "0", "--duration", "0.3", "--controller", str(NAO_BALANCE),
                               "--allow-mismatch"])
    assert res["policy_goal"] == "balance for forward" and "policy_robot" not in res
    assert warnings == ["sim3d.step_obstacle: warning: tables of other goals drive this run: balance for forward "
                        "(policy_goal)"]


def test_a_matching_table_file_records_no_mismatch():
    res, warnings = _json_run(["--height", "0", "--duration", "0.3", "--controller", str(NAO_FORWARD)])
    assert "policy_robot" not in res and "policy_goal" not in res and warnings == []


def test_a_bad_table_leaves_an_existing_recording_untouched(tmp_path, capfd):
    """issue 25: --rrd run.rrd with a corrupt --controller exited 2 but had replaced run.rrd."""
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"a good recording")
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(b"not a policy")
    for controller in (str(bad), str(NAO_BALANCE)):
        one_line_error(step_obstacle.main, ["--height", "8", "--rrd", str(rrd), "--controller", controller], capfd)
        assert rrd.read_bytes() == b"a good recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["corrupt.npz", "run.rrd"]


def test_fall_curve_refuses_a_table_of_another_goal(tmp_path, capsys):
    from sim3d import fall_curve

    line = one_line_error(fall_curve.main, ["--out", str(tmp_path / "o"), "--controller", f"on,{NAO_BALANCE}",
                                            "--heights", "0"], capsys)
    assert "the balance table would drive the forward goal" in line
    assert not (tmp_path / "o").exists()


def test_an_error_found_once_the_robot_exists_leaves_the_recording_as_it_was(tmp_path, capfd):
    """push --phase beyond the robot's walk cycle is found when the walker starts, after the recording opened: it
    went to a fresh file, removed on the error, so run.rrd is untouched and nothing else is left."""
    from sim3d import push

    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"a good recording")
    line = one_line_error(push.main, ["--phase", "600", "--rrd", str(rrd), "--no-progress"], capfd)
    assert "--phase must be below the walk cycle" in line
    assert rrd.read_bytes() == b"a good recording" and [p.name for p in tmp_path.iterdir()] == ["run.rrd"]


def test_a_slow_first_tick_gets_the_compiling_note_and_a_fast_one_none(monkeypatch):
    """The note while numba compiles: written when the walker and the first tick outlast COMPILE_NOTE_AFTER_S
    (here 0 s, and the walker waits for it), not once the first tick has run (here 1000 s: cancelled)."""
    import threading

    import tqdm

    import sim3d.scenario as sc
    from sim3d.step_obstacle import StepObstacle

    written, fired = [], threading.Event()

    def write(text, *a, **k):  # noqa: ANN001, ANN002, ANN003
        written.append(text)
        fired.set()

    monkeypatch.setattr(tqdm.tqdm, "write", staticmethod(write))
    real_make = sc.make_walker

    def slow_make(*a, **k):  # noqa: ANN002, ANN003
        walker = real_make(*a, **k)
        fired.wait(10.0)
        return walker

    monkeypatch.setattr(sc, "make_walker", slow_make)
    monkeypatch.setattr(sc, "COMPILE_NOTE_AFTER_S", 0.0)
    sc.run_episode(StepObstacle(height_mm=0.0, duration_s=0.05), "nao_like", sc.ControllerChoice("off"), progress=True)
    assert len(written) == 1 and written[0].startswith("compiling the control loop's numba kernels (first run only")
    written.clear()
    fired.set()
    monkeypatch.setattr(sc, "COMPILE_NOTE_AFTER_S", 1000.0)
    sc.run_episode(StepObstacle(height_mm=0.0, duration_s=0.05), "nao_like", sc.ControllerChoice("off"), progress=True)
    assert written == []
