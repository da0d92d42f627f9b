"""Sweep throughput: trials/s of one small sim3d.fall_curve sweep with 1 and 2 workers on sim3d.experiments.sweep's
process pool and on a local Ray (issue 24), and Ray's own cost per task.

    python tools/bench_sweep.py                      # 8 trials of a 1 N s push, 2.5 s each, Nao-like, open loop
    python tools/bench_sweep.py --trials 16 --duration 4 --no-ray

Each configuration runs the same trials into a fresh folder. The pool with 1 worker runs them in this process (no
spawn); with 2 it spawns its processes anew (each imports the project and loads the numba cache: that start is in
its time). Ray is started once (num_cpus=2), before the timing, and its worker processes are reused between its two
runs; Ray's per-task cost is timed on no-op tasks. Per-trial cost: the median of the rows' wall_s. Scaling to N
cores: trials/s ~ N / (per-trial cost + per-task overhead) while the machine's cores are free, so with trials of
seconds and a Ray task overhead of milliseconds the overhead is below 1 % of a trial.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: the checkout's packages
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, fail, positive_float, positive_int
    from sim3d.experiments.sweep import ray_problem, run_sweep
    from sim3d.fall_curve import OUTCOME_COLUMNS, trial_specs, trial_worker
    from sim3d.robot.specs import ROBOTS

    ap = OneLineErrorParser(prog="tools/bench_sweep.py", description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", choices=sorted(ROBOTS))
    ap.add_argument("--trials", type=positive_int, default=8, help="trials per configuration (default 8)")
    ap.add_argument("--duration", type=positive_float, default=2.5, help="simulated s per trial (default 2.5)")
    ap.add_argument("--no-ray", action="store_true", help="the pool only")
    args = ap.parse_args(argv)
    if args.duration <= 2.0:
        fail(ap.prog, "--duration must be above 2 s (the push comes at 2 s)")
    use_ray = not args.no_ray
    if use_ray and ray_problem() is not None:
        fail(ap.prog, f"{ray_problem()} (or --no-ray)")
    specs = trial_specs("push", args.robot, [1.0], ["off"], args.trials, 0, args.duration)
    results = []
    configs = [("pool", 1), ("pool", 2)] + ([("ray", 1), ("ray", 2)] if use_ray else [])
    if use_ray:
        import ray

        t0 = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
        start_s = time.perf_counter() - t0

        @ray.remote(num_cpus=1)
        def noop(x: int) -> int:
            return x

        ray.get([noop.remote(i) for i in range(20)])  # worker processes up
        t0 = time.perf_counter()
        n = 200
        for i in range(n):  # one at a time: the round trip a trial pays
            ray.get(noop.remote(i))
        task_ms = 1000 * (time.perf_counter() - t0) / n
    try:
        for executor, workers in configs:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                rows, _ = run_sweep(specs, trial_worker, Path(tmp) / "trials.csv", workers=workers, progress=False,
                                    columns=OUTCOME_COLUMNS, executor=executor)
                wall = time.perf_counter() - t0
            per_trial = statistics.median(float(r["wall_s"]) for r in rows)
            results.append((executor, workers, len(rows) / wall, per_trial, wall))
    finally:
        if use_ray:
            ray.shutdown()
    print(f"{args.trials} trials of a 1 N s push ({args.duration:g} s simulated, {args.robot}, open loop) per "
          "configuration")
    print("| executor | workers | trials/s | median trial s | wall s |")
    print("|---|---|---|---|---|")
    for executor, workers, rate, per_trial, wall in results:
        print(f"| {executor} | {workers} | {rate:.3f} | {per_trial:.2f} | {wall:.1f} |")
    if use_ray:
        print(f"Ray: start {start_s:.1f} s (once per sweep that starts its own), a task's round trip {task_ms:.2f} ms "
              f"= {100 * task_ms / 1000 / results[0][3]:.3f} % of a trial")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
