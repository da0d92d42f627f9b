"""Flat-ground walks with one controller: falls per robot and goal (issue 21's acceptance walks).

    python -m tools.flat_walks --controller on+foot --seconds 60 --seeds 0:20
    python -m tools.flat_walks --controller on --robots cycloid_like --goals backward --seeds 0:10

Each walk is sim3d.scenario's base scenario (no obstacle): balance marks time (0 mm/s), forward / backward walk at
+-`--speed` with that goal's table, `--seconds` long, one episode per seed (sim3d.scenario.run_episode: the
perturbed start and streams of that seed). Prints falls / walks per robot and goal, the fall times, and the versions
and commit (sim3d.experiments.sweep.provenance); `--json FILE` writes every episode's result too. One process
(`--workers` > 1: a process pool of that many).
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS
from sim3d.cli import OneLineErrorParser, name_list, positive_float, worker_count
from sim3d.robot.specs import ROBOTS

GOAL_SIGN = {"balance": 0.0, "forward": 1.0, "backward": -1.0}


def _seeds(text: str) -> list[int]:
    try:
        if ":" in text:
            a, b = (int(v) for v in text.split(":"))
            seeds = list(range(a, b))
        else:
            seeds = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B (B excluded) or a comma list of seeds, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"expected at least one seed >= 0, got {text!r}")
    return seeds


def _one(job: tuple) -> dict:
    robot, goal, seed, controller, seconds, speed, allow = job
    from sim3d.scenario import ControllerChoice, Scenario, run_episode

    choice = ControllerChoice.parse(controller, allow_mismatch=allow)
    res = run_episode(Scenario(duration_s=seconds, speed_mm_s=GOAL_SIGN[goal] * speed), robot, choice, seed)
    d = res.to_dict()
    d["goal"] = goal
    return d


def main(argv: list[str] | None = None) -> int:
    ap = OneLineErrorParser(prog="python -m tools.flat_walks", description=__doc__.split("\n\n")[0],
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--controller", default="on+foot", help="as the scenario CLIs' --controller (default on+foot)")
    ap.add_argument("--allow-mismatch", action="store_true")
    ap.add_argument("--robots", type=name_list(tuple(ROBOTS), "robot"), default=list(ROBOTS))
    ap.add_argument("--goals", type=name_list(GOALS, "goal"), default=list(GOALS))
    ap.add_argument("--seeds", type=_seeds, default=list(range(20)), help="A:B or a,b,c (default 0:20)")
    ap.add_argument("--seconds", type=positive_float, default=60.0, help="walk length, simulated s (default 60)")
    ap.add_argument("--speed", type=positive_float, default=DEFAULT_WALK_SPEED_MM_S,
                    help=f"forward / backward speed, mm/s (default {DEFAULT_WALK_SPEED_MM_S:g})")
    ap.add_argument("--workers", type=worker_count, default=1)
    ap.add_argument("--json", default=None, help="write every episode's result to this file")
    args = ap.parse_args(argv)
    from sim3d.experiments.sweep import provenance
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    try:
        choice = ControllerChoice.parse(args.controller, allow_mismatch=args.allow_mismatch)
        if choice.kind != "off":
            for robot in args.robots:
                load_policies(choice, robot)
    except UserError as e:
        print(f"python -m tools.flat_walks: {e}", file=sys.stderr)
        return 2
    if args.json:
        from lipctl.files import check_writable

        try:
            check_writable(Path(args.json))
        except (OSError, ValueError) as e:
            print(f"python -m tools.flat_walks: --json: {e}", file=sys.stderr)
            return 2
    jobs = [(r, g, s, args.controller, args.seconds, args.speed, args.allow_mismatch)
            for r in args.robots for g in args.goals for s in args.seeds]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(_one, jobs))
    else:
        results = [_one(j) for j in jobs]
    print(f"controller {args.controller}, {args.seconds:g} s, seeds {args.seeds[0]}..{args.seeds[-1]} "
          f"({len(args.seeds)}), speed {args.speed:g} mm/s; {provenance()}")
    for robot in args.robots:
        for goal in args.goals:
            rows = [d for d in results if d["robot"] == robot and d["goal"] == goal]
            falls = [d for d in rows if d["fell"]]
            times = ", ".join(f"s{d['seed']}@{d['fall_time_s']:.1f}s {d['fall_direction']}" for d in falls)
            print(f"{robot:13s} {goal:9s} fell {len(falls)}/{len(rows)}" + (f"  ({times})" if falls else ""))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"provenance": provenance(), "args": vars(args), "episodes": results}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
