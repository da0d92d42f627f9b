"""Fig 10: P(fall) against step height in MuJoCo, both robots, every controller (sim3d.fall_curve)."""

from __future__ import annotations

import math
import time
import zlib
from pathlib import Path

import numpy as np

from tools.reproduce.common import (
    NOT,
    PARTLY,
    REPRODUCED,
    Context,
    FigureResult,
    fmt,
    user_error,
)

NAME = "fig10"
TITLE = "P(fall) against step height, with and without control"
CLAIM = ("\"With controller active the robot can reliably survive an extra 72% increase in step height\" (real "
         "robots; \"similar trends and results are seen in simulation\").")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("fig10_robots", "fig10_heights", "fig10_trials", "fig10_duration_s", "workers")
# how its verdict rule changed after a run (the report lists every figure's)
RULE_CHANGE = (
    "Fig 10's h50 (the crossing of an isotonic fit until a run showed that fit hiding a 4 mm crossing on the "
    "non-monotone curves; now the observed curve's first upward crossing)")


def gain_bootstrap(summary: list[dict], ctl: str, rng: np.random.Generator, n_boot: int = 2000) -> dict:
    """Parametric bootstrap of the h50 gain of `ctl` over 'off' (%): both curves' falls redrawn per height.

    sim3d.experiments.stats.gain_percent's rule: a replicate whose 'off' crossing is outside the range is undefined
    (NaN, left out of the percentiles and counted); one whose `ctl` curve never reaches 0.5 while 'off' does counts as
    +inf (a gain beyond the range), one whose `ctl` curve is at 0.5 already at the lowest height as -inf."""
    from sim3d.experiments import stats

    def arrays(c):  # noqa: ANN001, ANN202
        sel = sorted((s for s in summary if s["controller"] == c), key=lambda s: s["level"])
        return (np.array([s["level"] for s in sel]), np.array([s["falls"] for s in sel]),
                np.array([s["trials"] for s in sel]))

    h_on, k_on, n_on = arrays(ctl)
    h_off, k_off, n_off = arrays("off")
    p_on, p_off = k_on / np.maximum(n_on, 1), k_off / np.maximum(n_off, 1)

    gain = stats.gain_percent
    est = gain(stats.height_at_half(h_on, k_on, n_on), stats.height_at_half(h_off, k_off, n_off))
    reps = np.array([gain(stats.height_at_half(h_on, rng.binomial(n_on, p_on), n_on),
                          stats.height_at_half(h_off, rng.binomial(n_off, p_off), n_off)) for _ in range(n_boot)])
    ok = reps[~np.isnan(reps)]
    lo, hi = (np.quantile(ok, [0.025, 0.975], method="inverted_cdf") if len(ok) else (math.nan, math.nan))
    return {"estimate": est, "ci95": [float(lo), float(hi)], "undefined_replicates": int(np.isnan(reps).sum()),
            "n_boot": n_boot}


def fig10_verdict(g: dict) -> str:
    est, (lo, _hi) = g["estimate"], g["ci95"]
    if math.isnan(est) or est <= 0:
        return NOT
    if est >= 36.0 and lo > 0 and g["undefined_replicates"] <= 0.05 * g["n_boot"]:
        return REPRODUCED
    return PARTLY


def _falls_drop(summary: list[dict], ctl: str) -> bool:
    """True when P(fall) drops by more than 0.25 from its maximum at a higher step."""
    p = [s["p_fall"] for s in sorted((s for s in summary if s["controller"] == ctl), key=lambda s: s["level"])]
    return any(p[i] - min(p[i:]) > 0.25 for i in range(len(p)))


def _fig10_summary(robot: str, gains: dict, verdicts: dict, rl_path: Path | None) -> str:
    text = f"{robot}: gain {fmt(gains['on']['estimate'], '+.0f')} % ({verdicts[(robot, 'on')]})"
    if rl_path is not None:
        text += f", 2011 table {fmt(gains[str(rl_path)]['estimate'], '+.0f')} % ({verdicts[(robot, str(rl_path))]})"
    return text


# Fig 10's shipped tables: `on` (sim3d.scenario.DEFAULT_SHIPPED_LIP's set) and the other LIP's, ankle-only and with
# swing-foot placement; those trained for another walk than the robot's run as an experiment (the sweep allows the
# mismatch, and the report names it)
FIG10_SHIPPED = ("on", "on+foot", "paper", "paper+foot")
# the baselines a RoboCup team would run (sim3d.control.baselines, issue 22), on the same seeds
FIG10_BASELINES = ("gyro", "cp-ankle", "cp-step", "on+gyro")
FIG10_LABELS = {"on": "shipped tables (on)", "on+foot": "on, + foot placement", "paper": "paper-LIP tables",
                "paper+foot": "paper-LIP, + foot placement", "identified": "identified-LIP tables",
                "identified+foot": "identified-LIP, + foot placement", "off": "no control",
                "gyro": "Walk2014 gyro feedback", "cp-ankle": "capture point, ankle", "cp-step":
                "capture point, ankle + step", "on+gyro": "on + Walk2014 gyro"}


def fig10_sweeps(ctx: Context) -> tuple[list[float], list[str], dict[str, tuple[Path, list[dict]]]]:
    """Fig 10's heights, its controllers (the shipped tables, the baselines, off and the 2011 table if there is
    one) and, per robot, its
    sim3d.fall_curve folder and trial specs."""
    from sim3d.fall_curve import parse_range, trial_specs

    b = ctx.budget
    levels = parse_range(b.fig10_heights, "--fig10-heights")
    controllers = [*FIG10_SHIPPED, *FIG10_BASELINES, "off"] + ([str(ctx.rl_path)] if ctx.rl_path is not None else [])
    sweeps = {robot: (ctx.out / f"fig10_{robot}_{b.fig10_duration_s:g}s",
                      trial_specs("step_obstacle", robot, levels, controllers, b.fig10_trials, ctx.seed,
                                  b.fig10_duration_s))
              for robot in b.fig10_robots}
    return levels, controllers, sweeps


def check(ctx: Context) -> None:
    """Before any figure runs: each Fig 10 folder's trials.csv, if there is one, can be resumed (one line, exit 2, if
    it lacks a column this code writes, or its trials were made with other versions or another commit and not
    --resume-any: sim3d.experiments.sweep.claim_folder)."""
    from sim3d.experiments.sweep import ResumeError, check_resumable, claim_folder
    from sim3d.fall_curve import OUTCOME_COLUMNS

    for sub, specs in fig10_sweeps(ctx)[2].values():
        try:
            check_resumable(sub / "trials.csv", specs, OUTCOME_COLUMNS)
            claim_folder(sub / "trials.csv", ctx.resume_any, write=False)
        except ResumeError as err:
            user_error(str(err))


def run(ctx: Context) -> FigureResult:
    from sim3d.experiments.sweep import claim_folder
    from sim3d.fall_curve import run_trials, write_outputs

    b = ctx.budget
    levels, controllers, sweeps = fig10_sweeps(ctx)
    from sim3d.scenario import DEFAULT_SHIPPED_LIP, ControllerChoice, lip_mismatches, load_policies

    label = dict(FIG10_LABELS)
    label["on"] = f"shipped tables (on: {DEFAULT_SHIPPED_LIP} LIP)"
    if ctx.rl_path is not None:
        label[str(ctx.rl_path)] = "2011 table"
    md, pngs, verdicts, per_robot = [], [], {}, {}
    for robot in b.fig10_robots:
        sub, specs = sweeps[robot]
        sub.mkdir(parents=True, exist_ok=True)
        claim_folder(sub / "trials.csv", ctx.resume_any)  # provenance.json (checked before any figure ran)
        t0 = time.perf_counter()
        got, resumed = run_trials(specs, sub / "trials.csv", b.workers, ctx.progress, f"fig10 {robot}",
                                  ctx.executor, ctx.address)
        wall = time.perf_counter() - t0
        head, summary = write_outputs(sub, got, "step_obstacle", robot, levels, controllers, ctx.seed)
        png = f"fig10_{robot}.png"
        (ctx.out / png).write_bytes((sub / "fall_curve.png").read_bytes())
        pngs.append(png)
        gains = {c: gain_bootstrap(summary, c, ctx.rng(10, zlib.crc32(robot.encode()), i))
                 for i, c in enumerate(controllers) if c != "off"}
        per_robot[robot] = {"h50": head["h50"], "gains": gains, "wall_s": wall, "trials": len(got), "resumed": resumed,
                            "outcomes": {c: {f"{s['level']:g}": {k: s[f"n_{k}"] for k in head["outcomes"]}
                                             for s in summary if s["controller"] == c} for c in controllers},
                            "provenance": head["provenance"]}
        for c, g in gains.items():
            verdicts[(robot, c)] = fig10_verdict(g)
        md += [f"**{robot}** ({len(got)} trials, {b.fig10_trials} per point, {len(got) - resumed} run now in "
               f"{wall:.0f} s and {resumed} resumed from the folder; folder `{sub.name}/`):", "",
               "| controller | h50 mm (95 % bootstrap) | first crossed between (mm) | gain vs off % (95 % bootstrap) "
               "| verdict |",
               "|---|---|---|---|---|"]
        for c in controllers:
            h = head["h50"][c]
            cell_h = (f"{fmt(h['estimate'], '.2f')} ({fmt(h['ci95'][0], '.2f')} .. {fmt(h['ci95'][1], '.2f')}) | "
                      f"{fmt(h['between'][0], 'g')} .. {fmt(h['between'][1], 'g')}")
            if c == "off":
                md.append(f"| {label[c]} | {cell_h} | - | - |")
            else:
                g = gains[c]
                und = f", {g['undefined_replicates']}/{g['n_boot']} undefined" if g["undefined_replicates"] else ""
                md.append(f"| {label[c]} | {cell_h} | {fmt(g['estimate'], '+.0f')} ({fmt(g['ci95'][0], '+.0f')} .. "
                          f"{fmt(g['ci95'][1], '+.0f')}{und}) | {verdicts[(robot, c)]} |")
        md += ["", "Outcomes per height, fell / stalled / climbed of the trials (sim3d.step_obstacle: climbed = both "
               "feet on top and no fall; stalled = no fall, never both feet on top):", "",
               "| height mm | " + " | ".join(label[c] for c in controllers) + " |",
               "|---" * (len(controllers) + 1) + "|"]
        for level in levels:
            cells = []
            for c in controllers:
                s = next(s for s in summary if s["controller"] == c and s["level"] == level)
                cells.append(f"{s['n_fell']} / {s['n_stalled']} / {s['n_climbed']} of {s['trials']}")
            md.append(f"| {level:g} | " + " | ".join(cells) + " |")
        md.append("")
        censored = [label[c] for c in controllers if c != "off" and math.isinf(gains[c]["estimate"])]
        if censored:
            md += [f"Note: the gain of {', '.join(censored)} is +inf: its observed P(fall) never reaches 0.5 in the "
                   "swept range while no control's does, so the gain exceeds what the range can measure (censored); "
                   "read it with the table above.", ""]
        mono = [label[c] for c in controllers if _falls_drop(summary, c)]
        if mono:
            md += [f"Note: P(fall) is not monotone in step height for {', '.join(mono)} (it falls again by > 0.25 "
                   "at the high steps); h50 is the first crossing, so that second regime does not enter the gain: "
                   "read it in the table above.", ""]
    ours = [verdicts[(r, "on")] for r in b.fig10_robots]
    verdict = REPRODUCED if all(v == REPRODUCED for v in ours) else NOT if all(v == NOT for v in ours) else PARTLY
    prov = per_robot[b.fig10_robots[0]]["provenance"]
    notes = [f"Scenario sim3d.step_obstacle: {b.fig10_duration_s:g} s walks toward a step, a platform longer than the "
             f"walk (nothing steps down again); heights {b.fig10_heights} mm (0 = flat ground); the same seeds for "
             "every controller (common random numbers). The rule is on P(fall) as the paper's; a trial that did not "
             "fall either climbed (both feet on top) or stalled at the riser, which the outcome table separates.",
             f"Made with MuJoCo {prov['mujoco']}, Pinocchio {prov['pinocchio']}, numpy {prov['numpy']}, numba "
             f"{prov.get('numba', '?')}, filterpy {prov.get('filterpy', '?')}, Python {prov['python']}, commit "
             f"{prov['git_commit']} (also in each folder's headline.json; the trials' own in its provenance.json).",
             "h50 = the lowest height where the observed P(fall) reaches 0.5, interpolated at its first upward "
             "crossing (sim3d.experiments.stats); +-inf = outside the swept range: the gain is then censored (+-inf) "
             "when only the "
             "controller's crossing is outside, undefined when the one without control is (stats.gain_percent). "
             "The data only "
             "place that crossing between two swept heights (the 'first crossed between' column): the straight line "
             "between them is an assumption, and the bootstrap intervals cover the rates' sampling noise, not it, "
             "so with a coarse grid they are narrower than that bracket."]
    if ctx.rl_path is None:
        notes.append("The 2011 table was not found, so its curve is skipped (pass --rl-table PATH).")
    for robot in b.fig10_robots:
        for c in controllers:
            if c == "off":
                continue
            choice = ControllerChoice.parse(c, allow_mismatch=True)
            for line in lip_mismatches(load_policies(choice, robot), robot):
                notes.append(f"{robot}, {label[c]}: run although {line}.")
    resumed_all = sum(per_robot[r]["resumed"] for r in b.fig10_robots)
    if resumed_all:
        notes.append(f"{resumed_all} of {sum(per_robot[r]['trials'] for r in b.fig10_robots)} trials were resumed "
                     "from the folders: they were run by the code of an earlier run into them (a trial's id names its "
                     "settings, not the code), which the code stamp of this figure does not name.")
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule="per robot, on the gain of the P(fall) = 0.5 height with our shipped tables over no control: reproduced "
             "if the gain is >= +36 % (half the paper's +72 %) and its 95 % bootstrap interval excludes 0 (with <= 5 % "
             "undefined replicates); partly if the gain is positive but smaller or its interval includes 0; not "
             "reproduced if <= 0 or undefined. The 2011 table gets the same rule, reported beside. Figure verdict: "
             "reproduced if every robot is, not reproduced if none is at all, else partly.",
        verdict=verdict,
        summary="; ".join(_fig10_summary(r, per_robot[r]["gains"], verdicts, ctx.rl_path) for r in b.fig10_robots),
        measured_md=md, pngs=pngs, notes=notes,
        data={"per_robot": per_robot, "verdicts": {f"{r}|{c}": v for (r, c), v in verdicts.items()}})


