"""Fall rates under faults: a fixed scenario set, each fault at a few levels, the controllers and the baselines.

    python -m sim3d.fault_sweep --robot nao_like --out out/faults_nao                  # the whole set, 5 trials a cell
    python -m sim3d.fault_sweep --robot nao_like --trials 20 --workers 2 --out out/faults_nao_20
    python -m sim3d.fault_sweep --scenarios push --faults latency_ms --controller on,off --trials 3 --out out/lat

Scenarios (SCENARIOS): flat ground for 60 s (sim3d.scenario.Scenario), the 8 mm step (sim3d.step_obstacle, its
default 8 s, seeded distance), a 1 N s backward push (sim3d.push, its default 6 s, seeded phase). Faults
(FAULT_LEVELS, sim3d.robot.faults; each alone, beside the fault-free 'none'): a dead FSR (front-left and rear-left of
the left foot), FSR packet dropout, a gyro pitch-rate bias, command latency in whole 10 ms ticks, a mass error of
the simulated robot (the controller keeps the nominal one) and the feet's friction. Controllers: the shipped tables
on and off and the baselines gyro, cp-ankle, cp-step, on+gyro (sim3d.control.baselines).

Trial k of a scenario gets the same seed under every fault and controller (common random numbers: the same initial
perturbation, step distance, push phase and sensor-noise stream), seed (SEED * 100 + scenario index) * 10000 + k.
Every fault reaches only what the robot senses or how it acts; the referee (sim3d.robot.fall) reads the ground truth.

Writes into --out DIR (sim3d.experiments.sweep's resumable pool, or --executor ray [--address ADDR]: rerun the same
command to resume):
    trials.csv        every trial, appended as it finishes
    provenance.json   the versions and the git commit that made the trials (a resume by others: --resume-any)
    fault_table.csv   per scenario, fault, level and controller: falls, trials, P(fall), 95 % Wilson interval
    fault_table.md    the same as a markdown table (one row per scenario, fault and level; a column per controller)
    fault_sweep.png   P(fall) against each fault's level, one panel per scenario and fault, 95 % Wilson bars
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

from sim3d.cli import (
    OneLineErrorParser,
    add_executor_arguments,
    check_executor,
    fail,
    folder,
    make_writable_dir,
    nonnegative_int,
    worker_count,
)
from sim3d.experiments import stats
from sim3d.experiments.sweep import (
    ERROR,
    ResumeError,
    SweepStopped,
    claim_folder,
    print_run_summary,
    provenance,
    run_sweep,
)
from sim3d.robot.faults import FaultError, Faults

PROG = "sim3d.fault_sweep"
SCENARIOS = ("flat", "step", "push")  # in the seed packing's order: append, never reorder
SCENARIO_TEXT = {"flat": "flat ground", "step": "8 mm step", "push": "1 N s backward push"}
FLAT_DURATION_S = 60.0
STEP_HEIGHT_MM = 8.0
PUSH_IMPULSE_NS = 1.0
# each fault (a sim3d.robot.faults.Faults field) and the levels it is swept at; 'none' is the fault-free reference
FAULT_LEVELS: dict[str, tuple] = {
    "dead_fsr": ("l_fl", "l_rl"),
    "fsr_dropout": (0.05, 0.2, 0.5),
    "imu_bias_deg_s": (1.0, 3.0, 10.0),
    "latency_ms": (10.0, 20.0, 40.0),
    "mass_error_pct": (-10.0, 10.0, 20.0),
    "friction_mu": (0.4, 0.2),
}
FAULT_UNITS = {"dead_fsr": "", "fsr_dropout": "", "imu_bias_deg_s": "deg/s", "latency_ms": "ms",
               "mass_error_pct": "%", "friction_mu": ""}
CONTROLLERS = ("on", "off", "gyro", "cp-ankle", "cp-step", "on+gyro")
DEFAULT_TRIALS = 5
MAX_TRIALS = 10_000  # the seed packing
COLUMNS = ("fell", "outcome", "fall_time_s", "fall_reason", "fall_direction", "max_tilt_deg", "wall_s", ERROR)


def make_scenario(name: str, duration_s: float | None):  # noqa: ANN201 (sim3d.scenario.Scenario)
    """The set's scenario `name`; duration_s None: its own (flat 60 s, the step's and the push's defaults)."""
    from sim3d.push import Push
    from sim3d.scenario import Scenario
    from sim3d.step_obstacle import StepObstacle

    if name == "flat":
        scen = Scenario(duration_s=FLAT_DURATION_S)
    elif name == "step":
        scen = StepObstacle(height_mm=STEP_HEIGHT_MM)
    else:
        scen = Push(impulse_ns=PUSH_IMPULSE_NS)
    if duration_s is not None:
        scen.duration_s = float(duration_s)
    return scen


def conditions(names: list[str]) -> list[tuple[str, str, Faults]]:
    """(fault, level text, Faults) per condition: 'none' first, then every level of each fault asked for. A name is
    'none', a fault (all its levels) or fault=value (that level alone)."""
    out = [("none", "", Faults())]
    for name in names:
        fault, _, value = name.partition("=")
        if fault == "none" and not value:
            continue
        if fault not in FAULT_LEVELS:
            raise FaultError(f"--faults: unknown fault {fault!r}; valid: none, {', '.join(FAULT_LEVELS)} "
                             "(each alone, or NAME=VALUE)")
        levels = FAULT_LEVELS[fault] if not value else (value if fault == "dead_fsr" else _number(fault, value),)
        for level in levels:
            f = Faults(**{fault: level})
            text = f.text.partition("=")[2]
            if (fault, text, f) not in out:
                out.append((fault, text, f))
    return out


def _number(fault: str, value: str) -> float:
    try:
        return float(value)
    except ValueError:
        raise FaultError(f"--faults: {fault}={value}: expected a number") from None


def trial_specs(robot: str, scenarios: list[str], conds: list[tuple[str, str, Faults]], controllers: list[str],
                trials: int, seed: int, duration_s: float | None) -> list[dict]:
    """Every trial; the id names the scenario, robot, controller, faults, seed and duration."""
    specs = []
    for name in scenarios:
        j = SCENARIOS.index(name)
        dur = make_scenario(name, duration_s).duration_s
        for k in range(trials):
            s = (seed * 100 + j) * MAX_TRIALS + k
            for fault, level, f in conds:
                for ctl in controllers:
                    specs.append({"trial_id": f"{name}|{robot}|{ctl}|{f.text or 'none'}|{s}|{dur:g}s",
                                  "scenario": name, "robot": robot, "controller": ctl, "fault": fault,
                                  "level": level, "faults": f.text, "seed": s, "duration_s": dur})
    return specs


def trial_worker(spec: dict) -> dict:
    """One trial (in a worker process): its outcome, or the error it raised (recorded, left out of the rates)."""
    from sim3d.scenario import ControllerChoice, run_episode

    t0 = time.perf_counter()
    try:
        choice = ControllerChoice.parse(spec["controller"], allow_mismatch=True)  # checked by main
        res = run_episode(make_scenario(spec["scenario"], float(spec["duration_s"])), spec["robot"], choice,
                          seed=int(spec["seed"]), faults=Faults.from_text(spec["faults"]))
    except Exception as err:  # noqa: BLE001 - recorded in the error column, the trial runs again on resume
        out = dict.fromkeys(COLUMNS, "")
        out.update({ERROR: f"{type(err).__name__}: {err}"[:300], "wall_s": round(time.perf_counter() - t0, 3)})
        return out
    return {"fell": int(res.fell), "outcome": res.outcome,
            "fall_time_s": "" if res.fall_time_s is None else round(res.fall_time_s, 3),
            "fall_reason": res.fall_reason or "", "fall_direction": res.fall_direction or "",
            "max_tilt_deg": round(res.max_tilt_deg, 3), "wall_s": round(time.perf_counter() - t0, 3), ERROR: ""}


def summarise(rows: list[dict], scenarios: list[str], conds: list[tuple[str, str, Faults]],
              controllers: list[str]) -> list[dict]:
    """Per scenario, condition and controller: falls of the finished trials, P(fall) and its Wilson interval."""
    out = []
    for name in scenarios:
        seconds = next((float(r["duration_s"]) for r in rows if r["scenario"] == name), math.nan)
        for fault, level, f in conds:
            for ctl in controllers:
                sel = [r for r in rows if r["scenario"] == name and r["faults"] == f.text and r["controller"] == ctl
                       and str(r["fell"]) in ("0", "1")]
                rate = stats.wilson(sum(int(r["fell"]) for r in sel), len(sel))
                out.append({"scenario": name, "duration_s": seconds, "fault": fault, "level": level, "controller": ctl,
                            "falls": rate.falls, "trials": rate.trials, "p_fall": rate.p, "ci_low": rate.low,
                            "ci_high": rate.high})
    return out


def markdown(summary: list[dict], controllers: list[str]) -> list[str]:
    lines = ["| scenario | fault | level | " + " | ".join(controllers) + " |",
             "|---|---|---|" + "---|" * len(controllers)]
    cells: dict = {}
    for s in summary:
        cells.setdefault((s["scenario"], s["duration_s"], s["fault"], s["level"]), {})[s["controller"]] = s
    for (name, seconds, fault, level), per in cells.items():
        unit = FAULT_UNITS.get(fault, "")
        row = [f"{SCENARIO_TEXT[name]} ({seconds:g} s)", fault, f"{level} {unit}".strip() if level else "-"]
        for ctl in controllers:
            s = per[ctl]
            row.append(f"{s['falls']}/{s['trials']} ({s['ci_low']:.2f}-{s['ci_high']:.2f})" if s["trials"] else "-")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def plot(summary: list[dict], scenarios: list[str], conds: list[tuple[str, str, Faults]], controllers: list[str],
         robot: str, path: Path) -> None:
    """One panel per scenario (rows) and fault (columns): P(fall) at 'none' and at each level, 95 % Wilson bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    faults = list(dict.fromkeys(f for f, _, _ in conds if f != "none")) or ["none"]
    fig, axes = plt.subplots(len(scenarios), len(faults), figsize=(3.2 * len(faults), 2.8 * len(scenarios) + 0.6),
                             dpi=110, sharey=True, squeeze=False)
    colours = plt.get_cmap("tab10").colors
    for r, name in enumerate(scenarios):
        for c, fault in enumerate(faults):
            ax = axes[r][c]
            levels = [("none", "")] + [(f, lv) for f, lv, _ in conds if f == fault and f != "none"]
            for i, ctl in enumerate(controllers):
                pts = [next(s for s in summary if s["scenario"] == name and s["fault"] == f and s["level"] == lv
                            and s["controller"] == ctl) for f, lv in levels]
                x = np.arange(len(pts)) + (i - (len(controllers) - 1) / 2) * 0.08  # side by side
                p = np.array([s["p_fall"] for s in pts], dtype=float)
                err = np.array([[s["p_fall"] - s["ci_low"] for s in pts], [s["ci_high"] - s["p_fall"] for s in pts]])
                ax.errorbar(x, p, yerr=np.nan_to_num(err), marker="o", markersize=3, linewidth=0.8, capsize=2,
                            color=colours[i % len(colours)], label=ctl)
            ax.set_xticks(range(len(levels)), ["none" if f == "none" else lv for f, lv in levels], fontsize=7)
            unit = FAULT_UNITS.get(fault, "")
            ax.set_title(f"{SCENARIO_TEXT[name]}: {fault}" + (f" ({unit})" if unit else ""), fontsize=8)
            ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
        axes[r][0].set_ylabel("P(fall)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=7, frameon=False)
    n = max((s["trials"] for s in summary), default=0)
    fig.suptitle(f"{robot}: fall rates under faults ({n} trials per point, 95 % Wilson intervals)", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path)
    plt.close(fig)


def _list(text: str) -> list[str]:
    return [v.strip() for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    from sim3d.experiments.sweep import default_workers
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="nao_like (default) or cycloid_like")
    ap.add_argument("--out", type=folder, required=True, metavar="DIR", help="output folder (created)")
    ap.add_argument("--trials", type=int, default=DEFAULT_TRIALS,
                    help=f"trials per scenario, fault level and controller (default {DEFAULT_TRIALS})")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), metavar="LIST",
                    help=f"comma list of {', '.join(SCENARIOS)} (default all)")
    ap.add_argument("--faults", default=",".join(FAULT_LEVELS), metavar="LIST",
                    help="comma list of faults, each at its levels (" + "; ".join(
                        f"{k} {', '.join(map(str, v))}" for k, v in FAULT_LEVELS.items())
                         + "), or NAME=VALUE for one level; 'none' (no fault) is always run (default all)")
    ap.add_argument("--controller", default=",".join(CONTROLLERS), metavar="LIST",
                    help=f"comma list of controllers as sim3d.fall_curve's (default {','.join(CONTROLLERS)})")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help=f"simulated seconds of every trial (default: flat {FLAT_DURATION_S:g}, the step's and the "
                         "push's own)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="base seed (default 0)")
    ap.add_argument("--workers", type=worker_count, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--resume-any", action="store_true",
                    help="resume a folder whose trials were made with other versions or another commit")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_executor_arguments(ap)
    args = ap.parse_args(argv)
    check_executor(PROG, args)

    if args.robot not in ROBOTS:
        fail(PROG, f"unknown robot {args.robot!r}; valid robots: {', '.join(sorted(ROBOTS))}")
    if not 1 <= args.trials < MAX_TRIALS:
        fail(PROG, f"--trials must be in [1, {MAX_TRIALS}), got {args.trials}")
    scenarios = _list(args.scenarios)
    bad = [s for s in scenarios if s not in SCENARIOS]
    if not scenarios or bad or len(set(scenarios)) != len(scenarios):
        fail(PROG, f"--scenarios: distinct names of {', '.join(SCENARIOS)}, got {args.scenarios!r}")
    controllers = _list(args.controller)
    try:
        conds = conditions(_list(args.faults))
        choices = [ControllerChoice.parse(c) for c in controllers]
        if not controllers or len(set(choices)) != len(choices):  # distinct as parsed (fall_curve's rule)
            raise UserError(f"--controller needs distinct entries, got {args.controller!r}")
        for ch in choices:
            load_policies(ch, args.robot)
        for name in scenarios:
            make_scenario(name, args.duration).validate()
    except (FaultError, UserError) as err:
        fail(PROG, str(err))
    make_writable_dir(PROG, args.out)
    specs = trial_specs(args.robot, scenarios, conds, controllers, args.trials, args.seed, args.duration)
    workers = default_workers() if args.workers is None else args.workers
    t0 = time.perf_counter()
    try:
        claim_folder(args.out / "trials.csv", args.resume_any)
        rows, resumed = run_sweep(specs, trial_worker, args.out / "trials.csv", workers=workers,
                                  progress=not args.no_progress, desc=f"{args.robot} faults", columns=COLUMNS,
                                  executor=args.executor, address=args.address)
    except ResumeError as err:
        fail(PROG, str(err))
    except SweepStopped as err:
        print(f"{PROG}: {err}", file=sys.stderr)
        return err.status
    wall = time.perf_counter() - t0
    summary = summarise(rows, scenarios, conds, controllers)
    with (args.out / "fault_table.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]))
        w.writeheader()
        w.writerows(summary)
    prov = provenance()
    table = markdown(summary, controllers)
    (args.out / "fault_table.md").write_text(
        f"# {args.robot}: falls / trials (95 % Wilson interval) under each fault\n\n" + "\n".join(table)
        + f"\n\nProvenance: {json.dumps(prov, sort_keys=True)}\n")
    plot(summary, scenarios, conds, controllers, args.robot, args.out / "fault_sweep.png")
    print_run_summary(rows, resumed, wall, workers, args.out)
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
