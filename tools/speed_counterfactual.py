"""Step trials with the gait's forward speed scale set to another value: how much the step results depend on the
walk speed the scenarios deliver (see tools.scenario_speed).

    python -m tools.speed_counterfactual --robot nao_like --scale 0.8 --heights 12:14:2 --trials 50 --workers 2

It was made when the scenarios walked slower than commanded (until commit 0d05d8b, which fixed the gait's exchange
and re-calibrated the scales on the scenarios' loop); it still asks how the step results depend on the speed
(--scale 0.8 walks slower than the command, 1.2 faster). This tool runs, in its
own worker processes only, every gait with `speed_scale_forward` = --scale for --robot (sim3d.control.gait.make_gait's
override; sim3d.control.gait.GAIT_PRESETS holds the shipped value), and then:
1. the CoM's ground speed on flat ground from 3 to 8 s at the 100 mm/s command, per controller (3 seeds;
   tools.scenario_speed's measure), at --scale and at the shipped scale;
2. the step trials of `python -m sim3d.step_obstacle` at --heights, --trials a height (trial k at height index i has
   the seed sim3d.fall_curve.trial_seed(seed, i, k), as sim3d.fall_curve --heights gives them), for each controller, at
   --scale and at the shipped scale: falls and climbs per height, and each controller against the first trial by
   trial (the trials only the first fell in / only this one / McNemar's exact p).
Tables whose LIP does not fit the robot run anyway (as with --allow-mismatch). Nothing is written into the
project; --json FILE keeps the numbers and whether each trial fell.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

PROG = "speed_counterfactual"
SPEED_SEEDS = 3
SPEED_MM_S = 100.0
MAX_SCALE = 5.0


def _use_scale(robot: str, scale: float | None) -> None:
    """In this process, every walker of `robot` gets a gait with speed_scale_forward = scale (None: the shipped)."""
    import sim3d.scenario as scenario
    from sim3d.control import gait

    if scale is None:
        scenario.make_gait = gait.make_gait
        return

    def make_gait(phys, **overrides):  # noqa: ANN001, ANN202 (sim3d.control.gait.make_gait's)
        if phys.spec.name == robot:
            overrides = {"speed_scale_forward": scale, **overrides}
        return gait.make_gait(phys, **overrides)

    scenario.make_gait = make_gait


def _speed_job(args: tuple) -> tuple:
    from tools.scenario_speed import com_speed_mm_s

    scale, robot, controller, seed = args
    _use_scale(robot, scale)
    return ("speed", scale, controller, seed), com_speed_mm_s(robot, controller, SPEED_MM_S, seed, 3.0, 8.0,
                                                              allow_mismatch=True)


def _step_job(args: tuple) -> tuple:
    from sim3d.scenario import ControllerChoice, run_episode
    from sim3d.step_obstacle import StepObstacle

    scale, robot, controller, i, k, height_mm, seed = args
    _use_scale(robot, scale)
    r = run_episode(StepObstacle(height_mm=height_mm), robot, ControllerChoice.parse(controller, allow_mismatch=True),
                    seed)
    return ("step", scale, controller, i, k), (bool(r.fell), r.outcome)


def _dispatch(args: tuple) -> tuple:
    return (_speed_job if args[0] == "speed" else _step_job)(args[1:])


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from sim3d.cli import OneLineErrorParser, check_writable_file, fail, positive_float, worker_count
    from sim3d.control.gait import GAIT_PRESETS
    from sim3d.robot.specs import ROBOTS
    from tools import step_trials

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    step_trials.add_arguments(ap)
    shipped_text = ", ".join(f"{r} {GAIT_PRESETS[r]['speed_scale_forward']:g}" for r in ROBOTS)
    ap.add_argument("--scale", type=positive_float, required=True,
                    help=f"the forward speed scale to try (the shipped: {shipped_text})")
    ap.add_argument("--controllers", default="on,paper,off",
                    help="comma-separated --controller values, the first the baseline (default on,paper,off)")
    ap.add_argument("--workers", type=worker_count, default=1, help="worker processes (default 1)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the numbers and whether each trial fell")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.scale > MAX_SCALE:
        fail(PROG, f"--scale must be at most {MAX_SCALE:g}, got {args.scale:g}")
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    heights = step_trials.checked_heights(PROG, args)

    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if not controllers:
        fail(PROG, "--controllers needs at least one controller")
    try:
        for c in controllers:
            load_policies(ControllerChoice.parse(c, allow_mismatch=True), args.robot)
    except (UserError, ValueError) as err:
        fail(PROG, str(err))
    if args.json is not None:
        check_writable_file(PROG, Path(args.json), "--json")
    from sim3d.experiments.sweep import provenance, provenance_line
    from tools.paired_falls import mcnemar

    shipped = GAIT_PRESETS[args.robot]["speed_scale_forward"]
    scales = (args.scale, None)  # None: the shipped gait
    jobs = [("speed", s, args.robot, c, seed) for s in scales for c in controllers for seed in range(SPEED_SEEDS)]
    jobs += [("step", s, args.robot, c, i, k, h, seed)
             for s in scales for c in controllers for i, k, h, seed in step_trials.trials(heights, args.trials,
                                                                                         args.seed)]
    got: dict = {}
    with ProcessPoolExecutor(args.workers) as ex:
        for key, value in tqdm(ex.map(_dispatch, jobs), total=len(jobs), desc=PROG, unit="episode",
                               disable=args.no_progress):
            got[key] = value
    prov = provenance()
    command = "python -m tools.speed_counterfactual " + " ".join(sys.argv[1:] if argv is None else argv)
    print(f"command: {command}")
    print(provenance_line(prov))
    names = {args.scale: f"{args.scale:g}", None: f"{shipped:g} (shipped)"}
    print(f"{args.robot}: the CoM's ground speed on flat ground, 3-8 s, at {SPEED_MM_S:g} mm/s ({SPEED_SEEDS} seeds), "
          f"mm/s; falls and climbs of {args.trials * len(heights)} step trials at {args.heights} mm")
    out: dict = {"command": command, "provenance": prov, "robot": args.robot, "heights_mm": heights, "rows": []}
    base = controllers[0]
    for s in scales:
        for c in controllers:
            sp = [got[("speed", s, c, seed)] for seed in range(SPEED_SEEDS)]
            speeds = [v for v, fell in sp if not fell]
            trials = {(i, k): got[("step", s, c, i, k)] for i in range(len(heights)) for k in range(args.trials)}
            fell = {key: v[0] for key, v in trials.items()}
            per_h = [sum(fell[(i, k)] for k in range(args.trials)) for i in range(len(heights))]
            climbed = sum(v[1] == "climbed" for v in trials.values())
            vs = ""
            row = {"scale": s if s is not None else shipped, "controller": c, "speeds_mm_s": speeds,
                   "falls": sum(fell.values()), "falls_per_height": per_h, "climbed": climbed,
                   "fell": [[i, k, v] for (i, k), v in sorted(fell.items())]}
            if c != base:
                base_fell = {key: got[("step", s, base, *key)][0] for key in trials}
                b, d, p = mcnemar(base_fell, fell)
                vs = f"  against {base}: {b} / {d} / p {p:.2g}"
                row["against_first"] = {"only_first": b, "only_this": d, "mcnemar_p": p}
            speed_text = f"{sum(speeds) / len(speeds):6.1f}" if speeds else "  fell"
            print(f"  scale {names[s]:16s} {c:8s} speed {speed_text}   falls {sum(fell.values()):4d} "
                  f"({' / '.join(map(str, per_h))})   climbed {climbed:4d}{vs}")
            out["rows"].append(row)
    if args.json is not None:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
