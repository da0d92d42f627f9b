"""sim3d.experiments.sweep: results land trial by trial, a rerun resumes, parallel and serial runs agree, an old file is
refused."""

import numpy as np
import pytest

from sim3d.experiments import sweep


def square_worker(spec):
    rng = np.random.default_rng(spec["seed"])
    return {"value": spec["x"] ** 2, "noise": float(rng.random())}


class Interrupt(Exception):
    pass


def test_resume_skips_finished_trials(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(6)]
    calls = []

    def flaky(spec):
        calls.append(spec["trial_id"])
        if len(calls) == 4:
            raise Interrupt
        return square_worker(spec)

    try:
        sweep.run_sweep(specs, flaky, out, workers=1, progress=False)
    except Interrupt:
        pass
    assert [r["trial_id"] for r in sweep.read_rows(out)] == ["t0", "t1", "t2"]
    calls.clear()
    rows, resumed = sweep.run_sweep(specs, flaky, out, workers=1, progress=False)
    assert calls == ["t3", "t4", "t5"] and resumed == 3
    assert sorted(int(r["value"]) for r in rows) == [i * i for i in range(6)]


def test_torn_last_line_is_dropped(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(3)]
    sweep.run_sweep(specs[:2], square_worker, out, workers=1, progress=False)
    with out.open("a") as f:
        f.write("t2,2")  # a row cut off mid-write
    rows, _ = sweep.run_sweep(specs, square_worker, out, workers=1, progress=False)
    assert [r["trial_id"] for r in rows] == ["t0", "t1", "t2"]


def test_parallel_equals_serial(tmp_path):
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(8)]
    serial, _ = sweep.run_sweep(specs, square_worker, tmp_path / "a.csv", workers=1, progress=False)
    parallel, _ = sweep.run_sweep(specs, square_worker, tmp_path / "b.csv", workers=2, progress=False)
    key = lambda rows: sorted((r["trial_id"], r["value"], r["noise"]) for r in rows)  # noqa: E731
    assert key(serial) == key(parallel)


def test_an_errored_trial_runs_again_on_resume(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(3)]
    broken = {"t1"}

    def worker(spec):
        if spec["trial_id"] in broken:
            return {"value": "", "noise": "", "error": "RuntimeError: boom"}
        return {**square_worker(spec), "error": ""}

    rows, _ = sweep.run_sweep(specs, worker, out, workers=1, progress=False)
    assert [r["error"] for r in rows] == ["", "RuntimeError: boom", ""]
    broken.clear()
    rows, resumed = sweep.run_sweep(specs, worker, out, workers=1, progress=False)
    assert sorted((r["trial_id"], r["error"]) for r in rows) == [("t0", ""), ("t1", ""), ("t2", "")]
    assert resumed == 2  # the errored trial is not counted as resumed


def test_a_file_lacking_columns_is_refused_before_any_trial(tmp_path):
    out = tmp_path / "trials.csv"
    out.write_text("trial_id,x,seed,value,noise\nt0,0,0,0,0.5\n")  # written before the 'error' column existed
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(2)]
    before = out.read_text()

    def worker(spec):
        raise AssertionError("a trial ran before the header was checked")

    with pytest.raises(sweep.ResumeError, match=r"trials\.csv.*lacks the column\(s\) error.*new folder"):
        sweep.run_sweep(specs, worker, out, workers=1, progress=False, columns=("value", "noise", "error"))
    with pytest.raises(sweep.ResumeError, match="spec_only"):  # a spec column is known without `columns`
        sweep.run_sweep([{**s, "spec_only": 1} for s in specs], worker, out, workers=1, progress=False)
    assert out.read_text() == before  # the file is left as it was
    sweep.check_resumable(out, specs, ("value", "noise"))  # the matching columns pass


def crash_worker(spec):
    if spec["x"] == 3:
        import os

        os._exit(1)  # the worker process dies (as in a crash inside MuJoCo)
    return square_worker(spec)


def test_a_torn_first_row_or_a_duplicate_leaves_a_well_formed_file(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(3)]
    out.write_text("trial_id,x,seed,value,noise\nt0,0")  # killed while writing the first row
    rows, resumed = sweep.run_sweep(specs, square_worker, out, workers=1, progress=False)
    assert resumed == 0 and [r["trial_id"] for r in rows] == ["t0", "t1", "t2"]
    assert out.read_text().count("trial_id") == 1  # one header (a second one was appended onto the torn text)
    with out.open("a") as f:  # the same trial written twice (two runs racing, before the lock)
        f.write("t1,1,1,1,0.5\n")
    assert [r["trial_id"] for r in sweep.read_rows(out)] == ["t0", "t1", "t2"]
    assert {r["trial_id"]: r["noise"] for r in sweep.read_rows(out)}["t1"] == "0.5"  # the last one counts


@pytest.mark.parametrize("content", ["dir", b"\xff\xfe\x00binary", "trial_id,x,seed,value,noise,other\n",
                                     "trial_id,x,se"])  # the last: a header cut off while it was written
def test_an_unreadable_or_foreign_file_is_refused_in_one_line(tmp_path, content):
    out = tmp_path / "trials.csv"
    if content == "dir":
        out.mkdir()
    elif isinstance(content, bytes):
        out.write_bytes(content)
    else:
        out.write_text(content)  # a column this sweep does not write
    specs = [{"trial_id": "t0", "x": 0, "seed": 0}]
    with pytest.raises(sweep.ResumeError, match="trials.csv") as exc:
        sweep.run_sweep(specs, square_worker, out, workers=1, progress=False, columns=("value", "noise"))
    assert "\n" not in str(exc.value)  # one line for the CLI


def test_a_second_sweep_on_the_same_file_is_refused(tmp_path):
    out = tmp_path / "trials.csv"
    held = sweep._lock(out)  # another sweep holds the file
    try:
        with pytest.raises(sweep.ResumeError, match="another sweep is writing it"):
            sweep.run_sweep([{"trial_id": "t0", "x": 0, "seed": 0}], square_worker, out, workers=1, progress=False)
    finally:
        held.close()
    sweep.run_sweep([{"trial_id": "t0", "x": 0, "seed": 0}], square_worker, out, workers=1, progress=False)


def test_ctrl_c_stops_with_the_finished_trials_saved(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(5)]

    def interrupted(spec):
        if spec["x"] == 2:
            raise KeyboardInterrupt
        return square_worker(spec)

    with pytest.raises(sweep.SweepStopped, match="interrupted: 2 trial") as exc:
        sweep.run_sweep(specs, interrupted, out, workers=1, progress=False)
    assert exc.value.status == 130 and [r["trial_id"] for r in sweep.read_rows(out)] == ["t0", "t1"]


def test_a_dead_worker_stops_the_sweep_with_the_arrived_results_saved(tmp_path):
    out = tmp_path / "trials.csv"
    specs = [{"trial_id": f"t{i}", "x": i, "seed": i} for i in range(6)]
    with pytest.raises(sweep.SweepStopped, match="a worker process died") as exc:
        sweep.run_sweep(specs, crash_worker, out, workers=2, progress=False)
    assert exc.value.status == 1
    saved = {r["trial_id"] for r in sweep.read_rows(out)}
    assert "t3" not in saved
    rows, resumed = sweep.run_sweep(specs[:3] + specs[4:], square_worker, out, workers=1, progress=False)
    assert resumed == len(saved) and len(rows) == 5  # a rerun resumes them


_SLOW_SWEEP = """
import sys, time
from pathlib import Path
from sim3d.experiments import sweep

def slow(spec):
    time.sleep(0.3)
    return {"value": spec["x"]}

if __name__ == "__main__":
    specs = [{"trial_id": f"t{i}", "x": i} for i in range(200)]
    try:
        sweep.run_sweep(specs, slow, Path(sys.argv[1]), workers=2, progress=False)
    except sweep.SweepStopped as err:
        print(f"slow_sweep: {err}", file=sys.stderr)
        raise SystemExit(err.status)
"""


@pytest.mark.skipif(not hasattr(__import__("os"), "killpg"), reason="POSIX process groups")
def test_ctrl_c_on_a_parallel_sweep_is_one_line_and_exit_130(tmp_path):
    """SIGINT to the whole process group, as a terminal's Ctrl-C: the parent saves what arrived and stops at once,
    the workers print nothing."""
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "slow_sweep.py").write_text(_SLOW_SWEEP)
    out = tmp_path / "trials.csv"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    proc = subprocess.Popen([sys.executable, str(tmp_path / "slow_sweep.py"), str(out)], cwd=tmp_path, env=env,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    start = time.monotonic()
    while len(sweep.read_rows(out)) < 3 and proc.poll() is None and time.monotonic() < start + 60:
        time.sleep(0.1)  # until it runs and has saved some trials
    before = len(sweep.read_rows(out))
    # the Ctrl-C must reach a running sweep (200 trials of 0.3 s on 2 workers take 30 s)
    assert proc.poll() is None and before < 200, (proc.poll(), before, time.monotonic() - start, proc.stderr.read())
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and err.startswith("slow_sweep: interrupted:") and "Traceback" not in err, err
    # the 8 queued trials were not waited for: at most the 2 under way (and one arriving meanwhile) were saved
    assert before <= len(sweep.read_rows(out)) <= before + 3


def test_a_torn_last_record_with_a_quoted_line_break_is_dropped(tmp_path):
    """Records, not lines: an error text with a line break, its record cut off inside the quotes."""
    out = tmp_path / "trials.csv"
    out.write_text('trial_id,x,seed,value,error\r\nt0,0,0,0,\r\nt1,1,1,,"RuntimeError: two\nlines')
    assert [r["trial_id"] for r in sweep.read_rows(out)] == ["t0"]
    out.write_text('trial_id,x,seed,value,error\r\nt1,1,1,,"RuntimeError: two\nlines"\r\n')
    assert sweep.read_rows(out)[0]["error"] == "RuntimeError: two\nlines"  # whole: kept, with its break
