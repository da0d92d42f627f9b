"""Benchmark: sim3d.learn's episode rate against the closed-loop trial rate, per core (issue 23: at least 0.8x).

    python tools/bench_learn.py [--robot nao_like] [--episodes 6] [--repeats 3]

Runs the same learning episodes (sim3d.learn.draw_task's first N of seed 0: their scenarios and seeds) twice in this
process, interleaved, best of --repeats: once as sim3d.learn runs them (the exploring policy recording states,
actions and rewards, in Python) and once as a closed-loop trial (sim3d.scenario.run_episode with the parent table,
its lookup compiled). Both stop at a fall. The ratio is measured in one run on one core; it says nothing about
other machines. A learning episode that falls at another tick than the trial (its exploration differs) simulates a
different number of ticks, so the rates are per simulated tick.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from lipctl.policy_file import load_policy
from sim3d import learn
from sim3d.scenario import ControllerChoice, run_episode

PARENT = "lipctl/policies/{robot}_balance_ankle_identified.npz"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like")
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    path = PARENT.format(robot=args.robot)
    parent = load_policy(path)
    q, _ = learn.starting_q(parent)
    mix = learn.parse_mix(learn.DEFAULT_MIX[parent.meta.goal])
    tasks = [learn.draw_task(0, i, mix, 14.0, 1.6) for i in range(args.episodes)]
    settings = {"parent": path, "robot": args.robot, "epsilon": 0.2, "speed_mm_s": 0.0,
                "speed_abs_mm_s": 100.0, "duration_s": 6.0}
    choice = ControllerChoice("file", Path(path))
    learn.run_learning_episode((tasks[0], settings, q))  # warm: numba kernels loaded
    best = {"learn": float("inf"), "trial": float("inf")}
    ticks = {"learn": 0, "trial": 0}
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        n = sum(learn.run_learning_episode((t, settings, q))["ticks"] for t in tasks)
        best["learn"], ticks["learn"] = min(best["learn"], time.perf_counter() - t0), n
        t0 = time.perf_counter()
        n = 0
        for t in tasks:
            res = run_episode(learn.make_scenario(t, 0.0, 6.0), args.robot, choice, seed=t.seed)
            n += int(round(res.duration_s / 0.01))
        best["trial"], ticks["trial"] = min(best["trial"], time.perf_counter() - t0), n
    rate = {k: ticks[k] / best[k] for k in best}
    print(f"{args.robot}, {args.episodes} episodes of seed 0's mix, best of {args.repeats}, one core:")
    for k in ("trial", "learn"):
        print(f"  {k:5s}: {ticks[k]} ticks in {best[k]:.2f} s = {rate[k]:.0f} ticks/s")
    print(f"  sim3d.learn / closed-loop trial, per tick: {rate['learn'] / rate['trial']:.2f}x (target >= 0.8x)")


if __name__ == "__main__":
    main()
