"""Which states make one ankle-only table fall more often than another on steps (issue 21): each table asked on the
states the other drives the robot through, and the first table driving with the second's c in one region of x.

    python -m tools.ankle_swap --robot nao_like --heights 12:14:2 --trials 50 --workers 2

Two ankle-only controllers (--a, default `on`: the identified-LIP tables; --b, default `paper`) run the same step
trials (`python -m sim3d.step_obstacle`; trial k at height index i seeded sim3d.fall_curve.trial_seed(seed, i, k), as in
`sim3d.fall_curve --heights` and so `tools.lip_counterfactual`). Ticks are counted after the first contact with the
step (Fig 10's stall at the riser) and inside a support window (where section V-B acts on c), in three regions of
the ESTIMATED x (CoM minus the support-foot centre): behind (x < -X), middle, ahead (x >= X), X = --ahead-mm.

1. The same states. With A driving and with B driving: the share of ticks each table asks for the heel (c = -1)
   and for the toe (c = +1), the driving table and the other one looked up on the same estimated state (x, x-dot,
   w and the walk-cycle time in its own period). Differences on the same states are the tables'; differences
   between the two drives are the states'.
2. Counterfactuals. A drives, but in a region B's c replaces A's:
       B ahead      B's c wherever x >= X
       B behind     B's c wherever x < -X
       A heel off   only A's heel requests where x >= X are replaced by B's c
   falls of each, against A and against B trial by trial (the trials only A (B) fell in / only this one /
   McNemar's exact p). --json keeps every trial's outcome.

Nothing of MuJoCo's truth reaches the controller: the regions are the estimate's. Prints the command, the commit and
the versions first; --json FILE also writes the numbers, --plot FILE.png draws both parts.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

PROG = "ankle_swap"
DEFAULT_AHEAD_MM = 5.0
REGIONS = ("behind", "middle", "ahead")
COUNTERFACTUALS = ("B ahead", "B behind", "A heel off")  # part 2's runs, A driving (module docstring)


class SwappedPolicy:
    """A table (`own`) whose c is replaced by `other`'s c on the states `replace(x_mm, c_own)` picks. Both are looked
    up at the same walk phase: t in the controller's period arrives in own's (SagittalController.policy_time_ms) and
    is turned into other's."""

    def __init__(self, own, other, replace):  # noqa: ANN001 (lipctl.policy.Policy; a callable)
        self.own, self.other, self.replace, self.meta = own, other, replace, own.meta
        self._t_other = other.meta.period_ms / own.meta.period_ms

    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:
        c, d = self.own.action(x_mm, xdot_mm_s, w_mm, t_ms)
        if self.replace(x_mm, c):
            c = self.other.action(x_mm, xdot_mm_s, w_mm, t_ms * self._t_other)[0]
        return c, d


def region_of(x_mm: float, ahead_mm: float) -> int:
    """0 behind (x < -ahead_mm), 1 middle, 2 ahead (x >= ahead_mm)."""
    return 0 if x_mm < -ahead_mm else 2 if x_mm >= ahead_mm else 1


def replacement_rule(name: str, ahead_mm: float):  # noqa: ANN201 (a (x_mm, c) -> bool)
    """Part 2's rule of each counterfactual (COUNTERFACTUALS)."""
    if name == "B ahead":
        return lambda x, c: x >= ahead_mm
    if name == "B behind":
        return lambda x, c: x < -ahead_mm
    if name == "A heel off":
        return lambda x, c: x >= ahead_mm and c == -1
    raise ValueError(f"unknown counterfactual {name!r}")


def _job(args: tuple) -> tuple:
    """One step trial: (run, trial key, fell, counts), counts[region, driving c + 1, other c + 1] over the ticks
    after the step's first contact inside a support window (part 1's runs A and B; zeros in part 2's)."""
    from sim3d.scenario import ControllerChoice, load_policies, make_walker
    from sim3d.step_obstacle import StepObstacle

    run, robot, a, b, key, height_mm, seed, ahead_mm = args
    scenario = StepObstacle(height_mm=height_mm)
    walker = make_walker(scenario, robot, ControllerChoice.parse(b if run == "B" else a, allow_mismatch=True), seed)
    ctl = walker.controller
    other = load_policies(ControllerChoice.parse(a if run == "B" else b, allow_mismatch=True), robot)
    if run in COUNTERFACTUALS:
        rule = replacement_rule(run, ahead_mm)
        ctl.use_policies({g: SwappedPolicy(p, other[g], rule) for g, p in ctl.policies.items()})
    counts = np.zeros((3, 3, 3), dtype=np.int64)
    period_ms = ctl.lip.period_ms
    for k in range(int(round(scenario.duration_s / walker.spec.control_dt_s))):
        scenario.before_tick(walker, k)
        fallen = walker.tick()
        r = walker.last
        out = r.control
        if (run in ("A", "B") and out is not None and out.support is not None
                and scenario.extras["first_contact_s"] is not None):
            pol = other[out.goal]
            c_other = pol.action(r.x_est_mm, r.xdot_est_mm_s, r.w_est_mm, r.t_ms * pol.meta.period_ms / period_ms)[0]
            counts[region_of(r.x_est_mm, ahead_mm), out.c + 1, c_other + 1] += 1
        if scenario.after_tick(walker, k) or fallen:
            break
    return run, key, bool(walker.fall.fallen), counts


def shares(counts: np.ndarray, axis: int) -> tuple[float, float]:
    """(heel share, toe share) of the ticks in counts[driving c + 1, other c + 1] for the driving table (axis 0) or
    the other one (axis 1); NaN without ticks."""
    per_c = counts.sum(axis=1 - axis)
    n = per_c.sum()
    return (float(per_c[0] / n), float(per_c[2] / n)) if n else (float("nan"), float("nan"))


def report(falls: dict[str, dict], counts: dict[str, np.ndarray], args: argparse.Namespace) -> tuple[list[str], dict]:
    """The printed lines and the --json numbers (module docstring)."""
    from tools.paired_falls import mcnemar

    n = len(falls["A"])
    lines = [f"{args.robot}, steps {args.heights} mm, {args.trials} trials a height ({n} trials); A = {args.a}, "
             f"B = {args.b}; regions of the estimated x: behind < -{args.ahead_mm:g} mm <= middle < "
             f"{args.ahead_mm:g} mm <= ahead",
             "1. the same states (after the first contact with the step, inside a support window): heel / toe "
             "share of the ticks"]
    data: dict = {"trials": n, "same_states": {}, "counterfactuals": {}}
    for drive, other in (("A", "B"), ("B", "A")):
        c = counts[drive]
        total = c.sum()
        lines.append(f"   {drive} drives: {sum(falls[drive].values())} falls; {total} ticks")
        for reg, name in enumerate(("all", *REGIONS)):
            sub = c.sum(axis=0) if reg == 0 else c[reg - 1]
            own, oth = shares(sub, 0), shares(sub, 1)
            lines.append(f"     {name:7s} {sub.sum() / total if total else 0:5.2f} of the ticks | {drive}: heel "
                         f"{own[0]:.2f} toe {own[1]:.2f} | {other} on the same states: heel {oth[0]:.2f} toe "
                         f"{oth[1]:.2f}")
            data["same_states"].setdefault(drive, {})[name] = {
                "ticks": int(sub.sum()), "heel": own[0], "toe": own[1], f"{other}_heel": oth[0],
                f"{other}_toe": oth[1]}
        data["same_states"][drive]["falls"] = sum(falls[drive].values())
    lines.append("2. counterfactuals, A driving: falls; against A and against B, the trials only A (B) fell in / "
                 "only this one / McNemar's exact p")
    for run in ("A", "B", *COUNTERFACTUALS):
        f = sum(falls[run].values())
        entry = {"falls": f}
        vs = []
        for base in ("A", "B"):
            if run != base:
                b, c, p = mcnemar(falls[base], falls[run])
                vs.append(f"against {base} {b} / {c} / {p:.2g}")
                entry[f"against_{base}"] = {f"only_{base}": b, "only_this": c, "mcnemar_p": p}
        lines.append(f"   {run:10s} {f:4d} of {n}   " + ";  ".join(vs))
        entry["fell"] = [[int(i), int(k), bool(v)] for (i, k), v in sorted(falls[run].items())]
        data["counterfactuals"][run] = entry
    return lines, data


def plot(data: dict, args: argparse.Namespace, path: Path) -> None:
    """Left: the heel share per region, each table on the states A drives through and on B's. Right: part 2's
    falls, with the two tables' own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    same = data["same_states"]
    x = np.arange(len(REGIONS))
    bars = [(f"A ({args.a}) on A's states", same["A"], "heel", "tab:blue", ""),
            (f"B ({args.b}) on A's states", same["A"], "B_heel", "tab:orange", ""),
            (f"A ({args.a}) on B's states", same["B"], "A_heel", "tab:blue", "//"),
            (f"B ({args.b}) on B's states", same["B"], "heel", "tab:orange", "//")]
    for j, (label, d, key, colour, hatch) in enumerate(bars):
        ax1.bar(x + (j - 1.5) * 0.2, [d[r][key] for r in REGIONS], 0.2, label=label, color=colour, hatch=hatch,
                edgecolor="white")
    ax1.set_xticks(x, [f"behind\nx < -{args.ahead_mm:g} mm", "middle", f"ahead\nx >= {args.ahead_mm:g} mm"])
    ax1.set_ylabel("share of ticks asking for the heel (c = -1)")
    ax1.set_title("1. the same estimated states, after the first contact", fontsize=10)
    ax1.legend(fontsize=8)
    runs = list(data["counterfactuals"])
    falls = [data["counterfactuals"][r]["falls"] for r in runs]
    ax2.bar(runs, falls, color=["tab:blue", "tab:orange"] + ["tab:grey"] * (len(runs) - 2))
    ax2.set_ylabel(f"falls of {data['trials']}")
    ax2.set_title("2. A driving, B's c put in", fontsize=10)
    ax2.tick_params(axis="x", labelsize=8)
    fig.suptitle(f"{args.robot}, steps {args.heights} mm: A = {args.a}, B = {args.b} (x: estimated CoM minus the "
                 f"support foot's centre)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from sim3d.cli import OneLineErrorParser, check_writable_file, fail, positive_float, worker_count
    from tools import step_trials

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    step_trials.add_arguments(ap)
    ap.add_argument("--a", default="on", help="the first ankle-only controller (default on: the identified tables)")
    ap.add_argument("--b", default="paper", help="the second (default paper: the paper-LIP tables)")
    ap.add_argument("--ahead-mm", type=positive_float, default=DEFAULT_AHEAD_MM,
                    help=f"the regions' bound on the estimated x, mm (default {DEFAULT_AHEAD_MM:g})")
    ap.add_argument("--workers", type=worker_count, default=1, help="worker processes (default 1)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the numbers here")
    ap.add_argument("--plot", default=None, metavar="FILE.png", help="also draw both parts here")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    heights = step_trials.checked_heights(PROG, args)
    try:
        for flag, text in (("--a", args.a), ("--b", args.b)):
            choice = ControllerChoice.parse(text, allow_mismatch=True)
            if choice.kind != "on" or choice.foot_placement or choice.gyro:
                fail(PROG, f"{flag} {text}: an ankle-only table is needed (on, paper, identified or PATH)")
            load_policies(choice, args.robot)
    except (UserError, ValueError) as err:
        fail(PROG, str(err))
    if args.json is not None:
        check_writable_file(PROG, Path(args.json), "--json")
    if args.plot is not None:
        check_writable_file(PROG, Path(args.plot), "--plot", image=True)
    from sim3d.experiments.sweep import provenance, provenance_line

    jobs = [(run, args.robot, args.a, args.b, (i, k), h, seed, args.ahead_mm)
            for run in ("A", "B", *COUNTERFACTUALS) for i, k, h, seed in step_trials.trials(heights, args.trials,
                                                                                              args.seed)]
    falls: dict[str, dict] = {run: {} for run in ("A", "B", *COUNTERFACTUALS)}
    counts = {run: np.zeros((3, 3, 3), dtype=np.int64) for run in ("A", "B")}
    with ProcessPoolExecutor(args.workers) as ex:
        for run, key, fell, c in tqdm(ex.map(_job, jobs), total=len(jobs), desc=PROG, unit="trial",
                                      disable=args.no_progress):
            falls[run][key] = fell
            if run in counts:
                counts[run] += c
    prov = provenance()
    command = "python -m tools.ankle_swap " + " ".join(sys.argv[1:] if argv is None else argv)
    print(f"command: {command}")
    print(provenance_line(prov))
    lines, data = report(falls, counts, args)
    print("\n".join(lines))
    if args.json is not None:
        with open(args.json, "w") as f:
            json.dump({"command": command, "provenance": prov, **data}, f, indent=1)
    if args.plot is not None:
        plot(data, args, Path(args.plot))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
