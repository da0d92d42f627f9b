"""sim3d.sweep: results land trial by trial, a rerun resumes, parallel and serial runs agree, an old file is refused."""

import numpy as np
import pytest

from sim3d import sweep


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
