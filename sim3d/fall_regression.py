"""Regression of fall rates: a CI-sized, fixed-seed sweep compared with a checked-in baseline.

The baseline (`tests/fall_baseline.json`) holds, for every (scenario, controller, level) cell of the CI sweep, the
falls and trials of the run that made it and its outcome counts ("outcomes": {outcome: trials}, e.g. climbed /
stalled / fell for the step; a baseline written before outcomes existed has none, and only its falls are
checked until it is re-baselined), and optionally a full sweep's numbers at the reference step heights
(REFERENCE_LEVELS_MM, which the CI sweep includes), from which the direction of the controller's effect at each
of them is taken: asserted only where the full sweep shows a significant one (Fisher's exact test, p < 0.05).

What it can and cannot see. A cell passes while its falls, and each of its outcome counts, stay inside the
baseline's 95 % Wilson interval: with 6
trials, 0/6 accepts 0-2, 2/6 accepts 1-4, 6/6 accepts 4-6 (the pushes too). On one machine the sweep is
deterministic and reproduces the baseline exactly, so in practice it is a check that the counts did not move. The
slack does not make it robust to a change of rounding alone (another CPU's BLAS kernels, a reordered sum), after
which every trial is a fresh draw: six trials put some cells far from their rates (off at 2 mm: 5/6 here, 13/50 in
the full sweep, other seeds), and a fresh draw at 13/50 stays inside 5/6's 3-5 of 6 with probability 0.19
(binomial). After such a change, check the rates with the full sweep and re-baseline. It catches a cell that flips
(none to most falls, or back) and a controller effect reversed at a reference height, but not a moderate change of
rate: 2/6 -> a true 0.74 still passes about half the time (binomial). Rates are measured by the full sweep
(sim3d.fall_curve, 50 trials per point), not here.

Re-baseline on purpose, after a change that is meant to change behaviour:

    python -m sim3d.fall_regression --write                # CI sweep only; keeps the stored full-sweep section
    python -m sim3d.fall_regression --write --full out/fall_nao   # also read a full sweep's summary.csv
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from scipy.stats import fisher_exact

from sim3d.cli import OneLineErrorParser, fail
from sim3d.experiments import stats
from sim3d.fall_curve import outcomes, summarise, trial_specs, trial_worker

PROG = "sim3d.fall_regression"  # the name in its one-line errors and re-baseline hints
BASELINE = Path(__file__).resolve().parents[1] / "tests" / "fall_baseline.json"

# The CI sweep: seconds of CPU, fixed seeds. (scenario, levels, duration_s)
CI_ROBOT = "nao_like"
CI_CONTROLLERS = ["on", "off"]
CI_SEED = 7
# Reference step heights, chosen after the first full Nao-like sweep (`python -m sim3d.fall_curve --robot nao_like
# --heights 0:20:2 --trials 50`, the README's Fig 10 numbers) to stand for its two regimes:
# below the 12 mm foot lift the toe lands on the edge (forward falls), above it the toe is stopped at the face and
# the robot is pushed backward. The direction asserted at each is whatever the full sweep shows, favourable or not.
REFERENCE_LEVELS_MM = [2.0, 14.0]
# The push level: the one of `python -m sim3d.fall_curve --scenario push --impulses 1.1,1.2,1.25,1.3,1.4
# --trials 12` where the two controllers differed most (falls with / without the controller 1/0, 3/0, 8/0, 6/0, 10/7
# of 12: picked from that run, and the controller's counts wander between neighbouring levels); at 0.5 and 1.0 N s,
# the levels used before, none fell either way, so those cells could not tell the controllers apart
CI_PUSH_NS = 1.25
CI_SWEEPS = [("step_obstacle", [0.0, *REFERENCE_LEVELS_MM], 8.0), ("push", [CI_PUSH_NS], 5.0)]
CI_TRIALS_BY_SCENARIO = {"step_obstacle": 6, "push": 6}


def run_ci_sweep(progress: bool = False) -> list[dict]:
    """Every cell of the CI sweep: scenario, controller, level, falls, trials (serial, deterministic)."""
    from tqdm import tqdm

    cells = []
    for scenario, levels, duration in CI_SWEEPS:
        specs = trial_specs(scenario, CI_ROBOT, levels, CI_CONTROLLERS, CI_TRIALS_BY_SCENARIO[scenario], CI_SEED,
                            duration)
        rows = [{**s, **trial_worker(s)} for s in tqdm(specs, desc=scenario, disable=not progress)]
        kinds = outcomes(scenario)
        for cell in summarise(rows, CI_CONTROLLERS, levels, kinds):
            cells.append({"scenario": scenario, "controller": cell["controller"], "level": cell["level"],
                          "falls": cell["falls"], "trials": cell["trials"],
                          "outcomes": {k: cell[f"n_{k}"] for k in kinds}})
    return cells


def _outside(count: int, base_count: int, trials: int) -> tuple[float, float] | None:
    """The baseline's 95 % Wilson interval of base_count / trials when count / trials is outside it, else None."""
    interval = stats.wilson(base_count, trials)
    p = count / trials
    return None if interval.low - 1e-12 <= p <= interval.high + 1e-12 else (interval.low, interval.high)


def check(cells: list[dict], baseline: dict) -> list[str]:
    """Problems (empty = pass): a rate of falls, or of an outcome the baseline's cell counts, outside the
    baseline's 95 % Wilson interval, a cell missing from the baseline or from the CI sweep, or the direction of the
    controller's effect opposite to the one the full sweep showed. A baseline cell without "outcomes" (written
    before they existed) has only its falls checked."""
    problems = []
    base = {(c["scenario"], c["controller"], float(c["level"])): c for c in baseline["cells"]}
    swept = {(c["scenario"], c["controller"], float(c["level"])) for c in cells}
    for c in cells:
        key = (c["scenario"], c["controller"], float(c["level"]))
        if key not in base:
            problems.append(f"{key}: not in the baseline (re-baseline: python -m {PROG} --write)")
            continue
        b = base[key]
        if c["trials"] != b["trials"]:
            problems.append(f"{key}: {c['trials']} valid trials, the baseline has {b['trials']} (errored trials?)")
            continue
        band = _outside(c["falls"], b["falls"], b["trials"])
        if band is not None:
            problems.append(f"{key}: P(fall) {c['falls']}/{c['trials']} left the baseline's interval "
                            f"[{band[0]:.2f}, {band[1]:.2f}] (baseline {b['falls']}/{b['trials']})")
        for kind, base_n in (b.get("outcomes") or {}).items():
            n = (c.get("outcomes") or {}).get(kind, 0)
            band = _outside(n, base_n, b["trials"])
            if band is not None:
                problems.append(f"{key}: P({kind}) {n}/{c['trials']} left the baseline's interval "
                                f"[{band[0]:.2f}, {band[1]:.2f}] (baseline {base_n}/{b['trials']})")
    problems += [f"{key}: in the baseline but not in the CI sweep (re-baseline: python -m {PROG} --write)"
                 for key in base if key not in swept]
    full = baseline.get("full_sweep", {})
    for ref in full.get("references", []):
        direction, level = ref["direction"], float(ref["level"])
        if direction not in ("on<off", "on>off"):
            continue
        got = {c["controller"]: c["falls"] for c in cells
               if c["scenario"] == full["scenario"] and float(c["level"]) == level}
        if set(got) != {"on", "off"}:
            problems.append(f"{full['scenario']} {level:g}: the CI sweep lacks this reference level")
        elif (direction == "on<off" and got["on"] > got["off"]) or (direction == "on>off" and got["on"] < got["off"]):
            problems.append(f"{full['scenario']} {level:g}: the full sweep shows {direction}, the CI sweep has "
                            f"on {got['on']} vs off {got['off']} falls")
    return problems


def full_sweep_section(folder: Path) -> dict:
    """The full sweep's falls on and off at each reference level, and the direction of the effect there:
    'on<off' / 'on>off' where Fisher's exact test gives p < 0.05, else 'none' (then nothing is asserted)."""
    rows = list(csv.DictReader((folder / "summary.csv").open()))
    head = json.loads((folder / "headline.json").read_text())
    if (head.get("robot"), head.get("scenario")) != (CI_ROBOT, "step_obstacle"):
        raise ValueError(f"{folder}: a {head.get('scenario')} sweep of {head.get('robot')}; the reference levels are "
                         f"step_obstacle heights of the CI robot {CI_ROBOT}")
    refs = []
    for level in REFERENCE_LEVELS_MM:
        cell = {r["controller"]: r for r in rows if float(r["level"]) == level and r["controller"] in ("on", "off")}
        if set(cell) != {"on", "off"}:
            raise ValueError(f"{folder}: the full sweep has no on/off cells at {level:g}")
        k_on, n_on = int(cell["on"]["falls"]), int(cell["on"]["trials"])
        k_off, n_off = int(cell["off"]["falls"]), int(cell["off"]["trials"])
        _, pval = fisher_exact([[k_on, n_on - k_on], [k_off, n_off - k_off]])
        direction = "none" if pval >= 0.05 else ("on<off" if k_on / n_on < k_off / n_off else "on>off")
        refs.append({"level": level, "on": [k_on, n_on], "off": [k_off, n_off], "fisher_p": pval,
                     "direction": direction})
    return {"folder": str(folder), "scenario": head["scenario"], "robot": head["robot"], "references": refs}


def main(argv: list[str] | None = None) -> int:
    ap = OneLineErrorParser(prog=PROG, description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="run the CI sweep and write the baseline")
    ap.add_argument("--full", type=Path, default=None, metavar="DIR",
                    help="a sim3d.fall_curve output folder (its summary.csv and headline.json) that sets "
                         "the full-sweep section")
    args = ap.parse_args(argv)
    if args.full is not None and not args.write:
        fail(PROG, "--full only makes sense with --write")
    if args.full is not None and not all((args.full / f).is_file() for f in ("summary.csv", "headline.json")):
        fail(PROG, f"{str(args.full)!r} lacks summary.csv or headline.json (a fall_curve folder)")
    full = None
    if args.full is not None:  # read before the CI sweep: a bad folder should not cost a sweep
        try:
            full = full_sweep_section(args.full)
        except (ValueError, KeyError) as err:  # json.JSONDecodeError is a ValueError
            fail(PROG, f"--full: {err}")
    old = json.loads(BASELINE.read_text()) if BASELINE.exists() else {}
    if not args.write and not old:  # nothing to check against: no sweep
        print("no baseline yet: run with --write")
        return 1
    cells = run_ci_sweep(progress=True)
    if not args.write:
        problems = check(cells, old)
        print("\n".join(problems) if problems else "fall rates match the baseline")
        if not all("outcomes" in c for c in old.get("cells", [])):
            print(f"the baseline has no outcome counts (written before outcomes existed): only falls were checked; "
                  f"re-baseline with python -m {PROG} --write")
        return 1 if problems else 0
    baseline = {
        "about": f"CI fall-rate baseline; regenerate with: python -m {PROG} --write [--full DIR]",
        "robot": CI_ROBOT, "trials": CI_TRIALS_BY_SCENARIO, "seed": CI_SEED, "cells": cells,
        "full_sweep": full if full is not None else old.get("full_sweep", {}),
    }
    BASELINE.write_text(json.dumps(baseline, indent=1) + "\n")
    print(f"wrote {BASELINE} ({len(cells)} cells)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
