"""Falling-probability curves: P(fall) against step height (or push impulse, or bar height, or walk speed into a
bar), with and without the controller, beside the probabilities of the other outcomes.

The testbed's version of the paper's Fig. 10. A Monte Carlo sweep over level x controller x trials; every trial is
one seeded episode of sim3d.step_obstacle (or sim3d.push, or sim3d.low_bar over the bar height or the walk speed).
Trial k at level i uses the same seed for every controller (common random numbers: the same obstacle distance /
push phase and initial perturbation), so the curves differ by the controller, not by the draws.

Every trial has an outcome (the scenario's, from ground truth): step_obstacle climbed / stalled / fell (a step a
platform longer than the walk, or with --step-length a plank), low_bar and low_bar_speed stayed_up / no_contact /
fell, push survived / fell. P(fall) is the paper's curve and the headline's; the others are reported beside it.

Writes into --out DIR:
    trials.csv      every trial, inputs and outcome, appended as each finishes (a rerun resumes; none is lost)
    provenance.json the versions (MuJoCo, Pinocchio, numpy, numba, filterpy, Python) and the git commit that made
                    the trials, written at the start: a rerun with others is refused unless --resume-any
    summary.csv     per controller and level: falls, trials, P(fall), 95 % Wilson interval, how many of the falls
                    were forward / backward (torso lean at the fall; the rest sideways), and per outcome its count
                    (n_<outcome>), rate (p_<outcome>) and 95 % Wilson interval (<outcome>_ci_low / _ci_high)
    headline.json   the lowest level at which P(fall) reaches 0.5 per controller (first upward crossing, linear
                    interpolation), its 95 % bootstrap interval, the gain of each controller over 'off' in %, and
                    the faults set (--dead-fsr ... --friction, sim3d.robot.faults) and the provenance (as
                    provenance.json's, this run's)
    fall_curve.png  one panel per outcome (P(fall) first), each curve with its interval

Examples:
    python -m sim3d.fall_curve --robot nao_like --heights 0:20:2 --trials 50 --out out/fall_nao
    python -m sim3d.fall_curve --heights 2:12:2 --step-length 300 --trials 20 --out out/plank_nao
    python -m sim3d.fall_curve --scenario push --impulses 0:3:0.5 --trials 20 --out out/push_nao
    python -m sim3d.fall_curve --scenario low_bar --bar-heights 80:240:40 --trials 20 --out out/bar_nao
    python -m sim3d.fall_curve --scenario low_bar_speed --speeds 50:200:50 --trials 20 --out out/bar_speed_nao
    python -m sim3d.fall_curve --controller on,off,../shared/reference/runswift2014-controller.rl --out out/f10
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from sim3d.cli import (
    OneLineErrorParser,
    add_executor_arguments,
    check_executor,
    fail,
    folder,
    make_writable_dir,
    nonnegative_int,
    values_may_be_negative,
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
from sim3d.robot import faults as fault_flags

# low_bar_speed: sim3d.low_bar (the bar at hip height) at each walk speed
SCENARIOS = ("step_obstacle", "push", "push_forward", "low_bar", "low_bar_speed")
UNITS = {"step_obstacle": "mm", "push": "N s", "push_forward": "N s", "low_bar": "mm", "low_bar_speed": "mm/s"}
LEVEL_NAME = {"step_obstacle": "step height", "push": "push impulse", "push_forward": "push impulse",
              "low_bar": "bar height", "low_bar_speed": "walk speed"}
LEVEL_FLAG = {"step_obstacle": "--heights", "push": "--impulses", "push_forward": "--impulses",
              "low_bar": "--bar-heights", "low_bar_speed": "--speeds"}
DEFAULT_LEVELS = {"step_obstacle": "0:20:2", "push": "0:3:0.5", "push_forward": "0:3:0.5", "low_bar": "80:240:40",
                  "low_bar_speed": "50:200:50"}


# ---------------------------------------------------------------------------------------------------------------
# one trial (runs in a worker process)


def scenario_class(scenario: str):  # noqa: ANN201
    """StepObstacle ('step_obstacle'), Push ('push': backward), PushForward ('push_forward') or LowBar ('low_bar',
    'low_bar_speed')."""
    if scenario == "step_obstacle":
        from sim3d.step_obstacle import StepObstacle

        return StepObstacle
    if scenario in ("low_bar", "low_bar_speed"):
        from sim3d.low_bar import LowBar

        return LowBar
    from sim3d.push import Push, PushForward

    return PushForward if scenario == "push_forward" else Push


def outcomes(scenario: str) -> tuple[str, ...]:
    """The outcomes a scenario's trials can have ('fell' among them)."""
    return scenario_class(scenario).outcomes


# the scenario field a sweep's level sets: the step height (mm), the push impulse (N s), the bar height (mm), the
# walk speed (mm/s)
LEVEL_FIELD = {"step_obstacle": "height_mm", "push": "impulse_ns", "push_forward": "impulse_ns",
               "low_bar": "height_mm", "low_bar_speed": "speed_mm_s"}


def make_scenario(scenario: str, level: float, duration_s: float, step_length_mm: float | None = None):  # noqa: ANN201
    """The sweep's scenario at one level; step_length_mm: a plank of that length (step_obstacle only; None: the
    platform longer than the walk)."""
    extra = {} if step_length_mm is None else {"length_mm": step_length_mm}
    return scenario_class(scenario)(**{LEVEL_FIELD[scenario]: level}, duration_s=duration_s, **extra)


OUTCOME_COLUMNS = ("fell", "outcome", "fall_where", "fall_time_s", "fall_reason", "fall_direction", "max_tilt_deg",
                   "first_contact_s", "contact_body", "contact_phase_ms", "on_top_s", "stepped_off_s",
                   "end_com_past_edge_mm", "obstacle_distance_mm", "push_phase_ms", "wall_s", ERROR)


def _blank(v, digits: int):  # noqa: ANN001, ANN202
    """A result for the CSV: '' for None (or a missing key), else rounded."""
    return "" if v is None else round(v, digits)


def trial_worker(spec: dict) -> dict:
    """Run one trial spec (see `trial_specs`) and return its outcome columns.

    An exception inside the episode (a bug, never a fall) is recorded in `error` with `fell` left empty, so one bad
    trial does not kill a sweep; such trials are left out of every rate and counted in the printed summary."""
    from sim3d.robot.faults import Faults
    from sim3d.scenario import SENSOR_NOISE, ControllerChoice, run_episode

    t0 = time.perf_counter()
    try:
        # the sweep's front end refused a mismatched table unless --allow-mismatch (main): not asked again here
        choice = ControllerChoice.parse(spec["controller"], foot_placement=bool(int(spec["foot_placement"])),
                                        allow_mismatch=True)
        length = spec.get("step_length_mm", "")
        scen = make_scenario(spec["scenario"], float(spec["level"]), float(spec["duration_s"]),
                             float(length) if length != "" else None)
        noisy = bool(int(spec["sensor_noise"]))
        res = run_episode(scen, spec["robot"], choice, seed=int(spec["seed"]),
                          realism=SENSOR_NOISE if noisy else None, faults=Faults.from_text(spec.get("faults", "")))
    except Exception as err:  # noqa: BLE001 - recorded, not hidden: see the docstring
        out = dict.fromkeys(OUTCOME_COLUMNS, "")
        out.update({ERROR: f"{type(err).__name__}: {err}"[:300], "wall_s": round(time.perf_counter() - t0, 3)})
        return out
    e = res.extras
    distance = e.get("edge_distance_mm", e.get("bar_distance_mm"))
    return {
        "fell": int(res.fell),
        "outcome": res.outcome,
        "fall_where": res.fall_where or "",
        "fall_time_s": _blank(res.fall_time_s, 3),
        "fall_reason": res.fall_reason or "",
        "fall_direction": res.fall_direction or "",
        "max_tilt_deg": round(res.max_tilt_deg, 3),
        "first_contact_s": _blank(e.get("first_contact_s"), 3),
        "contact_body": e.get("contact_body") or "",
        "contact_phase_ms": _blank(e.get("contact_phase_ms"), 1),
        "on_top_s": _blank(e.get("on_top_s"), 3),
        "stepped_off_s": _blank(e.get("stepped_off_s"), 3),
        "end_com_past_edge_mm": _blank(e.get("end_com_past_edge_mm"), 1),
        "obstacle_distance_mm": _blank(distance, 2),
        "push_phase_ms": _blank(e.get("push_phase_ms"), 1),  # as pushed
        "wall_s": round(time.perf_counter() - t0, 3),
        ERROR: "",
    }


MAX_TRIALS = 10_000  # trial_specs packs (seed, level index, trial) into one seed: fewer trials per level than this
MAX_LEVELS = 1_000  # ... and fewer levels than this


# the flag a single run of each scenario takes its level with (its CLI's, which its validate() names)
SINGLE_RUN_FLAG = {"step_obstacle": "--height", "push": "--impulse", "push_forward": "--impulse",
                   "low_bar": "--height", "low_bar_speed": "--speed"}


def check_levels(scenario: str, levels: list[float], duration_s: float, step_length_mm: float | None = None,
                 flag: str | None = None) -> None:
    """Before any trial runs: the level count trial_specs can pack, and each level's own scenario check
    (ValueError, or sim3d.scenario.UserError, one line each). A level's error names `flag` (default the sweep's,
    LEVEL_FLAG: --heights, not the single run's --height)."""
    from sim3d.scenario import UserError

    flag = LEVEL_FLAG[scenario] if flag is None else flag
    if not 1 <= len(levels) < MAX_LEVELS:
        raise ValueError(f"{flag}: 1 to {MAX_LEVELS - 1} levels per sweep, got {len(levels)}")
    if step_length_mm is not None and scenario != "step_obstacle":
        raise ValueError("--step-length belongs to --scenario step_obstacle")
    single = re.compile(re.escape(SINGLE_RUN_FLAG[scenario]) + r"(?![\w-])")  # --height, not --heights
    for level in levels:
        if step_length_mm is not None and level == 0:
            continue  # flat ground: no step to make a plank of (its trials run without one)
        try:
            make_scenario(scenario, level, duration_s, step_length_mm).validate()
        except UserError as err:  # the level's own range: "each level of --heights must be in ..."
            raise UserError(single.sub(f"each level of {flag}", str(err), count=1)) from None


def level_text(level: float) -> str:
    """A level as trials.csv and the trial ids write it: '%g' (older folders resume), or the exact repr when '%g'
    would round it (0.333333333 -> '0.333333' matched no trial and ran a different level)."""
    short = f"{level:g}"
    return short if float(short) == level else repr(float(level))


def trial_seed(seed: int, level_index: int, trial: int) -> int:
    """The episode seed of trial `trial` at level `level_index` of a sweep seeded `seed` (the same for every
    controller; distinct while trial < MAX_TRIALS and level_index < MAX_LEVELS)."""
    return (seed * MAX_LEVELS + level_index) * MAX_TRIALS + trial


def trial_specs(scenario: str, robot: str, levels: list[float], controllers: list[str], trials: int,
                seed: int, duration_s: float, foot_placement: bool = False, sensor_noise: bool = False,
                step_length_mm: float | None = None, faults: str = "") -> list[dict]:
    """Every trial of the sweep; trial k at level i gets seed trial_seed(seed, i, k) for every controller.
    The trial id names every setting of the trial (not the code, nor a policy file's contents), so a folder resumes
    only trials of the same settings. A plank (step_length_mm) adds '|plank<L>mm' to the id (the flat-ground level
    0 has no step, so no plank: its trials are the platform's); without one the ids are as before the platform
    replaced the 400 mm step, whose folders lack the outcome columns and are refused (sim3d.experiments.sweep). Faults
    (sim3d.robot.faults.Faults.text, '' for none) add '|faults:<text>' to the id and a 'faults' column, only when set,
    so that the folders of sweeps without faults resume as before."""
    if not (1 <= trials < MAX_TRIALS and len(levels) < MAX_LEVELS and seed >= 0):
        raise ValueError(f"the seed packing needs 1 <= trials < {MAX_TRIALS}, fewer than {MAX_LEVELS} levels and "
                         f"seed >= 0; got {trials} trials, {len(levels)} levels, seed {seed}")
    specs = []
    noise = "|noise" if sensor_noise else ""
    fault_id = f"|faults:{faults}" if faults else ""
    seconds = level_text(duration_s)  # exact (8 -> '8', as before; 8.0000001 no longer resumes 8 s trials)
    for i, level in enumerate(levels):
        text = level_text(level)
        length = "" if step_length_mm is None or level == 0 else level_text(step_length_mm)
        plank = f"|plank{length}mm" if length else ""
        for k in range(trials):
            s = trial_seed(seed, i, k)
            for ctl in controllers:
                specs.append({
                    "trial_id": f"{scenario}|{robot}|{ctl}|{int(foot_placement)}|{text}|{s}|{seconds}s{noise}{plank}"
                                f"{fault_id}",
                    # foot_placement: the sweep's --foot-placement flag; a NAME+foot controller is foot placement too
                    "scenario": scenario, "robot": robot, "controller": ctl, "foot_placement": int(foot_placement),
                    "level": text, "seed": s, "duration_s": duration_s, "sensor_noise": int(sensor_noise),
                    "step_length_mm": length, **({"faults": faults} if faults else {}),
                })
    return specs


def run_trials(specs: list[dict], out_csv: Path, workers: int | None, progress: bool, desc: str,
               executor: str = "pool", address: str | None = None) -> tuple[list[dict], int]:
    """The sweep's trials through sim3d.experiments.sweep.run_sweep (on its process pool, or on Ray), resuming
    `out_csv`: (this sweep's rows, how many of them were already there). sim3d.experiments.sweep.ResumeError, before any
    trial runs, if `out_csv` lacks some of its columns."""
    return run_sweep(specs, trial_worker, out_csv, workers=workers, progress=progress, desc=desc,
                     columns=OUTCOME_COLUMNS, executor=executor, address=address)


# ---------------------------------------------------------------------------------------------------------------
# summary, headline, figure


def summarise(rows: list[dict], controllers: list[str], levels: list[float],
              kinds: tuple[str, ...] | None = None) -> list[dict]:
    """Per controller and level: falls and P(fall) with its Wilson interval, forward / backward falls, and for
    each outcome in `kinds` (default: the rows' scenario's) its count n_<o>, rate p_<o> and Wilson interval."""
    if kinds is None:
        kinds = outcomes(rows[0]["scenario"]) if rows else ()
    out = []
    for ctl in controllers:
        for level in levels:
            sel = [r for r in rows if r["controller"] == ctl and float(r["level"]) == level
                   and str(r["fell"]) in ("0", "1")]  # errored trials (see trial_worker) are left out
            falls = sum(int(r["fell"]) for r in sel)
            rate = stats.wilson(falls, len(sel))
            by_dir = {d: sum(r.get("fall_direction") == d for r in sel) for d in ("forward", "backward")}
            cell = {"controller": ctl, "level": level, "falls": falls, "trials": len(sel),
                    "p_fall": rate.p, "ci_low": rate.low, "ci_high": rate.high,
                    "falls_forward": by_dir["forward"], "falls_backward": by_dir["backward"]}
            for kind in kinds:
                r = stats.wilson(sum(row.get("outcome") == kind for row in sel), len(sel))
                cell.update({f"n_{kind}": r.falls, f"p_{kind}": r.p, f"{kind}_ci_low": r.low,
                             f"{kind}_ci_high": r.high})
            out.append(cell)
    return out


def headline(summary: list[dict], controllers: list[str], rng: np.random.Generator, n_boot: int = 2000) -> dict:
    res: dict = {"h50": {}, "gain_percent_vs_off": {}}
    for ctl in controllers:
        sel = [s for s in summary if s["controller"] == ctl]
        h = np.array([s["level"] for s in sel])
        k = np.array([s["falls"] for s in sel])
        n = np.array([s["trials"] for s in sel])
        est, lo, hi = stats.bootstrap_height_at_half(h, k, n, rng, n_boot=n_boot)
        res["h50"][ctl] = {"estimate": est, "ci95": [lo, hi], "between": list(stats.crossing_bracket(h, k, n))}
    if "off" in res["h50"]:
        off = res["h50"]["off"]["estimate"]
        for ctl in controllers:
            if ctl != "off":
                res["gain_percent_vs_off"][ctl] = stats.gain_percent(res["h50"][ctl]["estimate"], off)
    return res


def _fmt_level(v: float, unit: str) -> str:
    if v == math.inf:
        return "above the swept range"
    if v == -math.inf:
        return "below the swept range"
    return f"{v:.2f} {unit}"


def plot(summary: list[dict], head: dict, controllers: list[str], scenario: str, robot: str, path: Path) -> None:
    """One panel per outcome, P(fall) first (with the backward falls dashed and each h50 dotted), the others beside
    it; every curve with its 95 % Wilson band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = ["fell", *(k for k in outcomes(scenario) if k != "fell")]
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.2 * len(kinds), 4.2 + 0.25 * (len(controllers) + 3) // 4),
                             dpi=110, sharey=True, squeeze=False)
    colours = plt.get_cmap("tab10" if len(controllers) <= 10 else "tab20").colors
    markers = "osD^v<>pXh*"
    for ax, kind in zip(axes[0], kinds, strict=True):
        for i, ctl in enumerate(controllers):
            sel = [s for s in summary if s["controller"] == ctl]
            h = np.array([s["level"] for s in sel])
            p = np.array([s[f"p_{kind}"] for s in sel])
            lo = np.array([s[f"{kind}_ci_low"] for s in sel])
            hi = np.array([s[f"{kind}_ci_high"] for s in sel])
            label = {"on": "with controller", "off": "without controller"}.get(ctl, Path(ctl).name)
            colour = colours[i % len(colours)]
            ax.plot(h, p, marker=markers[i % len(markers)], markersize=4, color=colour, label=label)
            ax.fill_between(h, lo, hi, color=colour, alpha=0.12, linewidth=0)
            if kind == "fell":
                back = np.array([s["falls_backward"] / s["trials"] if s["trials"] else np.nan for s in sel])
                ax.plot(h, back, linestyle="--", linewidth=0.8, color=colour)
                h50 = head["h50"][ctl]["estimate"]
                if math.isfinite(h50):
                    ax.axvline(h50, color=colour, linestyle=":", linewidth=1)
        if kind == "fell":
            ax.axhline(0.5, color="grey", linewidth=0.6)
        ax.set_xlabel(f"{LEVEL_NAME[scenario]} ({UNITS[scenario]})")
        ax.set_title(f"P({kind.replace('_', ' ')})" + (": dashed, backward falls; dotted, h50" if kind == "fell"
                                                       else ""), fontsize=9)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=7, frameon=False)
    axes[0][0].set_ylabel("probability")
    n = max(s["trials"] for s in summary)
    fig.suptitle(f"{robot}, {scenario}: outcomes ({n} trials per point, 95 % Wilson bands)", fontsize=9)
    fig.tight_layout(rect=(0, 0.06 + 0.035 * ((len(controllers) + 3) // 4), 1, 1))
    fig.savefig(path)
    plt.close(fig)


def write_outputs(out: Path, rows: list[dict], scenario: str, robot: str, levels: list[float],
                  controllers: list[str], seed: int) -> tuple[dict, list[dict]]:
    """summary.csv, headline.json and fall_curve.png in `out`; returns (the headline, the per-point summary)."""
    import csv

    summary = summarise(rows, controllers, levels)
    with (out / "summary.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]))
        w.writeheader()
        w.writerows(summary)
    head = headline(summary, controllers, np.random.default_rng(seed))
    head.update(scenario=scenario, robot=robot, unit=UNITS[scenario],
                trials_per_point=int(max(s["trials"] for s in summary)), outcomes=list(outcomes(scenario)),
                faults=rows[0].get("faults", "") if rows else "", provenance=provenance())
    (out / "headline.json").write_text(json.dumps(head, indent=2, default=_json_default) + "\n")
    plot(summary, head, controllers, scenario, robot, out / "fall_curve.png")
    return head, summary


def _json_default(v):  # noqa: ANN001, ANN202
    return float(v)


# ---------------------------------------------------------------------------------------------------------------
# CLI


def parse_range(text: str, what: str) -> list[float]:
    """'a:b:step' (inclusive of b) or a comma list -> sorted unique floats; ValueError with a clear message."""
    form = ValueError(f"{what} must be START:STOP:STEP (finite, STEP > 0, STOP >= START) or a comma list, "
                      f"got {text!r}")
    if ":" in text:
        try:
            a, b, step = (float(v) for v in text.split(":"))
        except ValueError:
            raise form from None
        if not (math.isfinite(a + b + step) and step > 0 and b >= a):
            raise form
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n >= MAX_LEVELS:  # counted before the list is made (0:1e9:1 would fill the memory)
            raise ValueError(f"{what}: {text!r} gives {n} levels, at most {MAX_LEVELS - 1} per sweep")
        vals = [round(a + i * step, 9) for i in range(n)]
    else:
        try:
            vals = [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise form from None
    if not vals:
        raise ValueError(f"{what}: no values in {text!r}")
    if any(not math.isfinite(v) for v in vals):
        raise ValueError(f"{what}: every value must be finite, got {text!r}")
    return sorted(set(vals))


PROG = "sim3d.fall_curve"  # the name in its one-line errors


def _fail(msg: str) -> None:
    fail(PROG, msg)


def main(argv: list[str] | None = None) -> int:
    from sim3d.experiments.sweep import default_workers
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    ap = OneLineErrorParser(prog=PROG, description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="nao_like (default) or cycloid_like")
    ap.add_argument("--scenario", default="step_obstacle", choices=SCENARIOS,
                    help="step_obstacle (default: levels are step heights, mm), push (backward; levels are "
                         "impulses, N s), push_forward (the same toward the front), "
                         "low_bar (levels are bar heights, mm) or low_bar_speed (the bar at hip height; levels are "
                         "walk speeds, mm/s)")
    ap.add_argument("--heights", default=None, metavar="A:B:STEP",
                    help=f"step heights in mm (step_obstacle), default {DEFAULT_LEVELS['step_obstacle']} "
                         "(0 = flat ground)")
    ap.add_argument("--step-length", type=float, default=None, metavar="MM",
                    help="make every step a plank this long, mm (up and down again; not at height 0); default: a "
                         "platform longer than the walk")
    ap.add_argument("--impulses", default=None, metavar="A:B:STEP",
                    help=f"push impulses in N s (push), default {DEFAULT_LEVELS['push']}")
    ap.add_argument("--bar-heights", default=None, metavar="A:B:STEP",
                    help=f"bar heights in mm (low_bar: the bar's centre above the floor), default "
                         f"{DEFAULT_LEVELS['low_bar']}")
    ap.add_argument("--speeds", default=None, metavar="A:B:STEP",
                    help=f"walk speeds in mm/s (low_bar_speed), default {DEFAULT_LEVELS['low_bar_speed']}")
    ap.add_argument("--trials", type=int, default=50, help="trials per level and controller (default 50)")
    ap.add_argument("--controller", default="on,off", metavar="LIST",
                    help="comma list of on, off, paper, identified or policy files (.npz / the 2011 .rl), each but "
                         "off also as NAME+foot (its ankle + swing-foot placement tables; NAME+rawfoot: without "
                         "the mirror where their LIP falls); the baselines gyro "
                         "(Walk2014's gyro feedback), cp-ankle and cp-step (the capture point), and NAME+gyro "
                         "(NAME with the gyro feedback, e.g. on+gyro), sim3d.control.baselines; default on,off")
    ap.add_argument("--foot-placement", action="store_true",
                    help="ankle + swing-foot placement tables: the shipped ones for 'on'; a policy file in the list "
                         "must have them (the 2011 .rl table has none)")
    ap.add_argument("--allow-mismatch", action="store_true",
                    help="run tables trained for another walk period or pivot span than the robot's, for another "
                         "robot or (a file) another goal than the scenario's (refused otherwise: "
                         "sim3d.scenario.load_policies)")
    ap.add_argument("--sensor-noise", action="store_true",
                    help="noisy, biased, one-tick-late sensors in every trial (sim3d.scenario.SENSOR_NOISE, seeded)")
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds per trial (default " + ", ".join(
                        f"{scenario_class(s).duration_s:g} for {s}" for s in SCENARIOS) + ")")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="base seed of the sweep (default 0)")
    ap.add_argument("--workers", type=worker_count, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--out", type=folder, required=True, metavar="DIR", help="output folder (created)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--resume-any", action="store_true",
                    help="resume into a folder whose trials were made with other versions or another commit "
                         "(its provenance.json; refused otherwise)")
    add_executor_arguments(ap)
    fault_flags.add_arguments(ap, per="every trial")
    args = ap.parse_args(values_may_be_negative(sys.argv[1:] if argv is None else argv, set(LEVEL_FLAG.values())))
    check_executor(PROG, args)

    if args.robot not in ROBOTS:
        _fail(f"unknown robot {args.robot!r}; valid robots: {', '.join(sorted(ROBOTS))}")
    if not 1 <= args.trials < MAX_TRIALS:
        _fail(f"--trials must be in [1, {MAX_TRIALS}), got {args.trials}")
    given = {"step_obstacle": args.heights, "push": args.impulses, "push_forward": args.impulses,
             "low_bar": args.bar_heights, "low_bar_speed": args.speeds}
    for other, text in given.items():
        if LEVEL_FLAG[other] != LEVEL_FLAG[args.scenario] and text is not None:
            _fail(f"{LEVEL_FLAG[other]} belongs to --scenario {other}; use {LEVEL_FLAG[args.scenario]} for "
                  f"{args.scenario}")
    if args.step_length is not None and args.scenario != "step_obstacle":
        _fail("--step-length belongs to --scenario step_obstacle")
    try:
        text = given[args.scenario]
        levels = parse_range(DEFAULT_LEVELS[args.scenario] if text is None else text, LEVEL_FLAG[args.scenario])
        controllers = [c.strip() for c in args.controller.split(",") if c.strip()]
        choices = [ControllerChoice.parse(c, foot_placement=args.foot_placement, allow_mismatch=args.allow_mismatch)
                   for c in controllers]
        # distinct as parsed (a ControllerChoice is a frozen dataclass): 'on' is the identified set, NAME+foot is
        # NAME with --foot-placement
        if not controllers or len(set(choices)) != len(choices):
            raise ValueError(f"--controller needs distinct entries, got {args.controller!r}")
        goals = scenario_class(args.scenario)().goals()  # every level's (forward; balance for the pushes)
        for choice in choices:  # load every table now: a file that is no usable policy fails here, not per trial
            if choice.kind != "off":
                load_policies(choice, args.robot, goals)
        duration = args.duration if args.duration is not None else scenario_class(args.scenario).duration_s
        check_levels(args.scenario, levels, duration, args.step_length)
        faults = fault_flags.from_args(args)  # a FaultError is a ValueError
    except (ValueError, UserError) as err:
        _fail(str(err))
    make_writable_dir(PROG, args.out)

    specs = trial_specs(args.scenario, args.robot, levels, controllers, args.trials, args.seed, duration,
                        args.foot_placement, args.sensor_noise, args.step_length, faults.text)
    workers = default_workers() if args.workers is None else args.workers
    t0 = time.perf_counter()
    try:
        claim_folder(args.out / "trials.csv", args.resume_any)
        rows, resumed = run_trials(specs, args.out / "trials.csv", workers, not args.no_progress,
                                   f"{args.robot} {args.scenario}", args.executor, args.address)
    except ResumeError as err:
        _fail(str(err))
    except SweepStopped as err:  # Ctrl-C or a dead worker: the finished trials are saved
        print(f"{PROG}: {err}", file=sys.stderr)
        return err.status
    wall = time.perf_counter() - t0
    head, summary = write_outputs(args.out, rows, args.scenario, args.robot, levels, controllers, args.seed)
    unit = UNITS[args.scenario]
    print_run_summary(rows, resumed, wall, workers, args.out)
    for ctl in controllers:
        h = head["h50"][ctl]
        lo, hi = h["ci95"]
        a, b = h["between"]
        print(f"  {ctl:>8}: P(fall) = 0.5 at {_fmt_level(h['estimate'], unit)}, first crossed between the swept "
              f"{_fmt_level(a, unit)} and {_fmt_level(b, unit)} (95 % bootstrap of the rates "
              f"{_fmt_level(lo, unit)} .. {_fmt_level(hi, unit)})")
    for ctl, g in head["gain_percent_vs_off"].items():
        text = ("not defined (no control's crossing is outside the swept range)" if math.isnan(g)
                else "above what the range measures" if g == math.inf
                else "below what the range measures" if g == -math.inf else f"{g:+.0f} %")
        print(f"  gain of {ctl} over off: {text} (paper: +72 %)")
    print("\n".join(outcome_table(summary, controllers, levels, args.scenario)))
    return 0


def outcome_table(summary: list[dict], controllers: list[str], levels: list[float], scenario: str) -> list[str]:
    """Lines of a plain table: per level, each controller's outcome counts (in `outcomes(scenario)`'s order)."""
    kinds = outcomes(scenario)
    lines = [f"  {LEVEL_NAME[scenario]} ({UNITS[scenario]}); per controller " + " / ".join(kinds) + " of trials:"]
    for level in levels:
        cells = []
        for ctl in controllers:
            s = next(s for s in summary if s["controller"] == ctl and s["level"] == level)
            cells.append(f"{ctl}: " + "/".join(str(s[f"n_{k}"]) for k in kinds) + f" of {s['trials']}")
        lines.append(f"  {level:>8g}  " + "   ".join(cells))
    return lines


if __name__ == "__main__":
    raise SystemExit(main())
