"""sim3d.experiments.sweep on Ray (issue 24): the same trials.csv rows as the process pool, a lost worker's trial
re-run. Skipped when ray is not installed (pip install -e ".[ray]")."""

import csv
import os

import pytest

ray = pytest.importorskip("ray")

from sim3d import fall_curve as fc  # noqa: E402
from sim3d.experiments import sweep  # noqa: E402

TIMING = {"wall_s"}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def _rows(path):
    with path.open(newline="") as f:
        return sorted(({k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)),
                      key=lambda r: r["trial_id"])


def test_ray_writes_the_pools_rows(tmp_path, local_ray, capsys):
    argv = ["--scenario", "push", "--impulses", "1", "--trials", "2", "--duration", "2.5", "--controller",
            "off,gyro", "--no-progress"]
    assert fc.main([*argv, "--workers", "1", "--out", str(tmp_path / "pool")]) == 0
    assert fc.main([*argv, "--workers", "2", "--executor", "ray", "--out", str(tmp_path / "ray")]) == 0
    pool, on_ray = _rows(tmp_path / "pool" / "trials.csv"), _rows(tmp_path / "ray" / "trials.csv")
    assert len(pool) == 4 and pool == on_ray
    assert fc.main([*argv, "--workers", "2", "--executor", "ray", "--out", str(tmp_path / "ray")]) == 0
    assert "(0 run now, 4 resumed)" in capsys.readouterr().out


def test_a_lost_ray_worker_is_rerun(tmp_path, local_ray):
    marker = tmp_path / "died-once"

    def work(spec):  # a closure: Ray ships it by value to its workers
        if spec["trial_id"] == "t1" and not marker.exists():
            marker.write_text("x")
            os._exit(1)  # the worker process dies mid-trial, as on a lost node
        return {"value": spec["x"] * 2, sweep.ERROR: ""}

    specs = [{"trial_id": f"t{i}", "x": i} for i in range(4)]
    rows, _ = sweep.run_sweep(specs, work, tmp_path / "trials.csv", workers=2, progress=False, executor="ray")
    assert marker.exists()  # t1's first attempt died
    assert sorted((r["trial_id"], r["value"]) for r in rows) == [("t0", "0"), ("t1", "2"), ("t2", "4"), ("t3", "6")]


def test_address_needs_the_ray_executor(capsys):
    from cli_check import one_line_error

    assert "--address belongs to --executor ray" in one_line_error(
        fc.main, ["--address", "auto", "--out", "unused"], capsys)


def test_learning_on_ray_is_the_pools_run(tmp_path, local_ray):
    """sim3d.learn --executor ray: the same Q after the same episodes as on this machine's processes."""
    import numpy as np
    from test_learn import SHIPPED

    from sim3d import learn

    def run(name, *extra):
        argv = ["--from", SHIPPED, "--episodes", "4", "--episode-s", "3", "--block", "2", "--checkpoint-every", "2",
                "--out", str(tmp_path / f"{name}.npz"), "--no-progress", "--seed", "7", "--max-push-ns", "1.0",
                *extra]
        assert learn.main(argv) == 0
        with np.load(tmp_path / f"{name}.ckpt.npz") as z:
            return np.array(z["q"]), int(z["episodes_done"])

    q_pool, done_pool = run("pool", "--workers", "1")
    q_ray, done_ray = run("ray", "--workers", "2", "--executor", "ray")
    assert done_pool == done_ray == 4 and np.array_equal(q_pool, q_ray)


def test_ray_map_reruns_a_lost_worker_and_keeps_the_order(tmp_path, local_ray):
    marker = tmp_path / "died-once"

    def work(i, shared):
        if i == 1 and not marker.exists():
            marker.write_text("x")
            os._exit(1)
        return i * shared

    assert sweep.ray_map(work, [(i,) for i in range(4)], shared=10) == [0, 10, 20, 30] and marker.exists()


def test_a_finished_map_cancels_nothing(local_ray, monkeypatch):
    """Cancelling a task Ray is still completing aborts the driver (ray 2.60.1's "Tried to complete task that was
    not pending"; it killed CI's pytest): ray_map cancels only on the way out of an error."""
    cancelled = []
    monkeypatch.setattr(ray, "cancel", lambda ref, **kw: cancelled.append(ref))
    assert sweep.ray_map(lambda i, shared: i + shared, [(i,) for i in range(4)], shared=1) == [1, 2, 3, 4]
    assert cancelled == []
