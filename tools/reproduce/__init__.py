"""One command regenerates the paper's figures and claims (issue 8): Figs 3-7 in the LIP, 9 and 10 in MuJoCo.

    python -m tools.reproduce --out out/repro            # full mode (budgets below; well under an hour on 2 cores)
    python -m tools.reproduce --out out/quick --quick    # the whole pipeline on tiny budgets (CI; verdicts void)
    python -m tools.reproduce --out out/repro --only fig3,fig10   # re-run some figures; the report keeps the rest
    python -m tools.reproduce --out results/repro --report-only   # run nothing: rebuild report.md, docs/results.md

Writes into --out DIR: report.md (the paper's claim, what this run measured and a verdict per figure), one PNG per
figure (fig10 one per robot), figN.json (each figure's numbers, budget and mode; the report is assembled from all
of them, so `--only` refreshes parts) and fig10_<robot>_<duration>/ (the sim3d.fall_curve sweep: trials.csv,
provenance.json, summary.csv, headline.json with the MuJoCo, Pinocchio, numpy, numba, filterpy and Python versions
and the git commit that made it; resumable - an interrupted full run continues where it stopped, but only with the
versions and commit in its provenance.json unless --resume-any).

What is reused: lipctl.qlearning.train (Figs 3, 5, 6), lipctl.policy.shipped_policy (Figs 4, 7), lipctl.evaluate
(impulse trials, Figs 4, 5), tools.fig9_estimate.run (Fig 9), sim3d.fall_curve / sim3d.experiments.sweep (Fig 10). The
LIP figures use the Nao-like pendulum (h = 300 mm, T = 480 ms); Figs 3 and 5 the paper's 40 mm foot.

Verdicts follow fixed rules, written into the report beside each figure; numbers are computed in this run, never
typed in. Every random draw is seeded from --seed. Each figN.json also keeps the command, versions and commit that
made it (one written before it kept them gets the command its folder's report.md names, when that run made it).

The results page (--results-page PATH; docs/results.md by default whenever --out is results/repro): the figures in
--out as report.md has them, each with what made it, an index of the results/*/README.md folders (title and first
paragraph) and the measurement notebook, docs/notebook.md, verbatim. Only this command writes it: edit the notebook,
a folder's README or the code, then rebuild it with --report-only.

The code: tools/reproduce/__init__.py is the driver (flags, budgets, the run loop, FIGURE_MODULES: the figures in
order); figN.py one figure each (its claim, verdict rule, measurement and plot); common.py what they share;
report.py figN.json, report.md and the results page.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from dataclasses import asdict, replace
from datetime import UTC, datetime
from pathlib import Path

from lipctl.params import RL_PATH
from sim3d.cli import (
    OneLineErrorParser,
    add_executor_arguments,
    check_executor,
    check_writable_file,
    folder,
    make_writable_dir,
    nonnegative_int,
    positive_float,
    positive_int,
    training_trials,
    values_may_be_negative,
    worker_count,
)
from sim3d.experiments.sweep import ResumeError, SweepStopped, provenance
from tools.reproduce import fig3, fig4, fig5, fig6, fig7, fig9, fig10
from tools.reproduce.common import NOT, PARTLY, PROG, REPO, REPRODUCED, Budget, Context, log, user_error
from tools.reproduce.fig10 import fig10_verdict
from tools.reproduce.report import (
    NOTEBOOK,
    git_state,
    load_results,
    recover_command,
    save_result,
    write_report,
    write_results_page,
)

__all__ = ["FIGURES", "FIGURE_MODULES", "NOT", "PARTLY", "REPRODUCED", "RL_PATH", "fig10_verdict", "main",
           "parse_only"]

# The figures, in the report's order: one module each (tools/reproduce/figN.py: NAME, TITLE, CLAIM, BUDGET_KEYS,
# RULE_CHANGE, run(ctx) -> FigureResult, and optionally check(ctx), called before any figure runs). Adding a figure
# is adding its module here; a budget field it needs goes into common.Budget, FULL, QUICK and a flag below.
FIGURE_MODULES = (fig3, fig4, fig5, fig6, fig7, fig9, fig10)
FIGURES = tuple(m.NAME for m in FIGURE_MODULES)
MODULES = {m.NAME: m for m in FIGURE_MODULES}
REPRO_OUT = REPO / "results" / "repro"  # the project's figures; a run into it refreshes RESULTS_PAGE
RESULTS_PAGE = REPO / "docs" / "results.md"
MAX_IMPULSE_TRIALS = 1_000_000  # --impulse-n's bound (LIP episodes per push size; the full run takes 200)


# ---------------------------------------------------------------------------------------------------------------
# budgets


FULL = Budget("full", fig3_trials=1_000_000, paper_trials=100_000,
              fig6_feet_mm=(20.0, 40.0, 60.0, 80.0, 106.0, 120.0, 140.0, 160.0), fig6_long_trials=1_000_000,
              impulse_n=200, pushes_mm_s=(100.0, 150.0, 200.0, 250.0), switch_runs=24,
              fig9_robots=("cycloid_like", "nao_like"), fig9_seconds=20.0,
              fig10_robots=("nao_like", "cycloid_like"), fig10_heights="0:12:1", fig10_trials=30,
              fig10_duration_s=8.0)
QUICK = Budget("quick", fig3_trials=3000, paper_trials=2000, fig6_feet_mm=(40.0, 120.0), fig6_long_trials=0,
               impulse_n=10, pushes_mm_s=(100.0, 250.0), switch_runs=2, fig9_robots=("cycloid_like",),
               fig9_seconds=2.0, fig10_robots=("nao_like",), fig10_heights="0,8", fig10_trials=2,
               fig10_duration_s=3.0)


# ---------------------------------------------------------------------------------------------------------------
# CLI


def parse_only(text: str) -> list[str]:
    names = []
    for part in text.split(","):
        p = part.strip().lower()
        if not p:
            continue
        p = p if p.startswith("fig") else f"fig{p}"
        if p not in FIGURES:
            raise ValueError(f"--only: unknown figure {part.strip()!r}; valid: {', '.join(FIGURES)}")
        names.append(p)
    if not names:
        raise ValueError("--only needs at least one figure")
    return [f for f in FIGURES if f in names]


def build_parser() -> argparse.ArgumentParser:
    full = FULL
    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=folder, required=True, metavar="DIR", help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="tiny budgets for CI (verdicts not meaningful)")
    ap.add_argument("--only", default=None, metavar="LIST", help=f"comma list of figures to run ({','.join(FIGURES)})")
    ap.add_argument("--seed", type=nonnegative_int, default=0,
                    help="seed of every random draw and training run (default 0)")
    ap.add_argument("--rl-table", type=Path, default=None, metavar="PATH",
                    help=f"the 2011 controller.rl (default {os.path.relpath(RL_PATH, REPO)}, beside the "
                         "checkout; its curves are skipped "
                         "with a note if the default file is absent)")
    ap.add_argument("--workers", type=worker_count, default=None, help="Fig 10 worker processes (default: all cores)")
    ap.add_argument("--trials", type=training_trials, default=None,
                    help=f"Fig 3 learning-curve length and Fig 5's main tables (full {full.fig3_trials:,})")
    ap.add_argument("--paper-trials", type=training_trials, default=None,
                    help=f"the paper's budget: Fig 6, marked on Fig 3, Fig 5's second tables (full "
                         f"{full.paper_trials:,})")
    ap.add_argument("--fig6-long-trials", type=nonnegative_int, default=None,
                    help=f"a second, longer Fig 6 series (0: skip; full {full.fig6_long_trials:,})")
    ap.add_argument("--impulse-n", type=positive_int, default=None,
                    help=f"impulse trials per push size, Figs 4-5 (full {full.impulse_n})")
    ap.add_argument("--fig9-seconds", type=positive_float, default=None,
                    help=f"simulated seconds per robot, Fig 9 (full {full.fig9_seconds:g})")
    ap.add_argument("--fig9-robots", default=None, help=f"comma list (full {','.join(full.fig9_robots)})")
    ap.add_argument("--fig10-robots", default=None, help=f"comma list (full {','.join(full.fig10_robots)})")
    ap.add_argument("--fig10-heights", default=None, metavar="A:B:STEP",
                    help=f"step heights mm (full {full.fig10_heights})")
    ap.add_argument("--fig10-trials", type=positive_int, default=None,
                    help=f"trials per height and controller (full {full.fig10_trials})")
    ap.add_argument("--fig10-duration", type=positive_float, default=None,
                    help=f"simulated seconds per Fig 10 trial (full {full.fig10_duration_s:g})")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    ap.add_argument("--resume-any", action="store_true",
                    help="resume Fig 10 folders whose trials were made with other versions or another commit (their "
                         "provenance.json; refused otherwise)")
    add_executor_arguments(ap)  # Fig 10's sweeps
    ap.add_argument("--report-only", action="store_true",
                    help="run no figure: rebuild report.md (and the results page) from the figN.json in --out")
    ap.add_argument("--results-page", type=Path, default=None, metavar="PATH",
                    help=f"also write the results page there: the figures in --out, an index of results/*/README.md "
                         f"and {os.path.relpath(NOTEBOOK, REPO)} (default: {os.path.relpath(RESULTS_PAGE, REPO)} when "
                         f"--out is {os.path.relpath(REPRO_OUT, REPO)}, else none)")
    return ap


def budget_from_args(args: argparse.Namespace) -> Budget:
    from lipctl.qlearning import MAX_TRAINING_TRIALS
    from sim3d.fall_curve import MAX_TRIALS, check_levels, parse_range
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import MAX_DURATION_S

    b = QUICK if args.quick else FULL

    def robots(text: str | None, default: tuple[str, ...], flag: str) -> tuple[str, ...]:
        if text is None:
            return default
        names = tuple(r.strip() for r in text.split(",") if r.strip())
        bad = [r for r in names if r not in ROBOTS]
        if not names or bad:
            raise ValueError(f"{flag}: unknown robot {bad[0] if bad else text!r}; valid robots: "
                             f"{', '.join(sorted(ROBOTS))}")
        return names

    over = {
        "fig3_trials": args.trials, "paper_trials": args.paper_trials, "fig6_long_trials": args.fig6_long_trials,
        "impulse_n": args.impulse_n, "fig9_seconds": args.fig9_seconds, "fig10_trials": args.fig10_trials,
        "fig10_duration_s": args.fig10_duration, "fig10_heights": args.fig10_heights, "workers": args.workers,
        "fig9_robots": robots(args.fig9_robots, b.fig9_robots, "--fig9-robots"),
        "fig10_robots": robots(args.fig10_robots, b.fig10_robots, "--fig10-robots"),
    }
    b = replace(b, **{k: v for k, v in over.items() if v is not None})
    levels = parse_range(b.fig10_heights, "--fig10-heights")  # ValueError with a clear message
    if b.fig10_duration_s < 2.0:
        raise ValueError(f"--fig10-duration must be >= 2 s to reach a step, got {b.fig10_duration_s:g}")
    if not b.fig10_trials < MAX_TRIALS:
        raise ValueError(f"--fig10-trials must be below {MAX_TRIALS}, got {b.fig10_trials}")
    # each height's own limits, before any figure runs
    check_levels("step_obstacle", levels, b.fig10_duration_s, flag="--fig10-heights")
    if not 1.0 <= b.fig9_seconds <= MAX_DURATION_S:
        raise ValueError(f"--fig9-seconds must be in [1, {MAX_DURATION_S:g}], got {b.fig9_seconds:g}")
    if b.fig6_long_trials > MAX_TRAINING_TRIALS:
        raise ValueError(f"--fig6-long-trials must be at most {MAX_TRAINING_TRIALS:,}, got {b.fig6_long_trials}")
    if b.impulse_n > MAX_IMPULSE_TRIALS:
        raise ValueError(f"--impulse-n must be at most {MAX_IMPULSE_TRIALS:,}, got {b.impulse_n}")
    return b


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(values_may_be_negative(argv, {"--fig10-heights"}))
    check_executor(PROG, args)
    try:
        only = parse_only(args.only) if args.only is not None else list(FIGURES)
        budget = budget_from_args(args)
    except ValueError as err:
        user_error(str(err))
    if args.report_only and args.only is not None:
        user_error("--report-only runs no figure: drop --only")
    page = args.results_page
    if page is None and args.out.resolve() == REPRO_OUT.resolve():
        page = RESULTS_PAGE
    if page is not None and page.is_dir():
        user_error(f"--results-page {str(page)!r} is a folder; give the page's file name")
    if args.report_only:
        if not any((args.out / f"{n}.json").is_file() for n in FIGURES):
            user_error(f"--report-only: no figure results (figN.json) in {str(args.out)!r}")
        only = []
    rl_path: Path | None
    if args.report_only:
        rl_path = None
    elif args.rl_table is not None:
        if not args.rl_table.is_file():
            user_error(f"--rl-table {str(args.rl_table)!r}: no such file")
        rl_path = args.rl_table.resolve()
    else:
        default = RL_PATH.resolve()
        rl_path = default if default.is_file() else None
    if rl_path is not None:
        from lipctl.policy import PolicyError
        from lipctl.policy_file import load_policy

        try:
            load_policy(rl_path, "balance")
        except PolicyError as err:
            user_error(str(err))
    make_writable_dir(PROG, args.out)
    if page is not None:
        check_writable_file(PROG, page, flag="--results-page")
    if rl_path is None and not args.report_only:  # a note, after every error has had its say
        log(f"note: the 2011 table (rUNSWift's 2014 release, GPL-2, image/home/nao/data/controller.rl) is not at "
            f"{RL_PATH.resolve()}; its curves are skipped (--rl-table PATH)")
    ctx = Context(args.out, budget, args.seed, rl_path, progress=not args.no_progress, resume_any=args.resume_any,
                  executor=args.executor, address=args.address)
    for name in only:  # a figure's own checks (Fig 10: its folders can be resumed), before any figure runs
        check = getattr(MODULES[name], "check", None)
        if check is not None:
            check(ctx)
    t_all = time.perf_counter()
    for name in only:
        log(f"{name} ({budget.mode} mode) ...")
        t0 = time.perf_counter()
        code = git_state()  # the code the figure runs (workers import it at the start)
        made_with = provenance()  # the versions and commit it runs with
        try:
            res = MODULES[name].run(ctx)
        except SweepStopped as err:  # Fig 10's sweep: Ctrl-C or a dead worker; its finished trials are saved
            print(f"{PROG}: {name}: {err}", file=sys.stderr)
            return err.status
        except ResumeError as err:  # Fig 10's folder locked by another sweep, or unwritable
            user_error(f"{name}: {err}")
        res.mode = budget.mode
        res.budget = {k: v for k, v in asdict(budget).items() if k in MODULES[name].BUDGET_KEYS} | {"seed": args.seed}
        res.wall_s = time.perf_counter() - t0
        res.finished_utc = f"{datetime.now(UTC):%Y-%m-%d %H:%M UTC}, code {code}"
        res.command = shlex.join(["python", "-m", PROG, *argv])
        res.versions = made_with
        save_result(args.out, res)
        log(f"{name}: {res.verdict} - {res.summary} ({res.wall_s:.0f} s)")
    total = time.perf_counter() - t_all
    results = load_results(args.out, FIGURES)
    for res in results.values():  # a figN.json older than its `command` field: the command its report.md names
        if not res.command:
            res.command = recover_command(args.out, res)
            if res.command:
                save_result(args.out, res)  # kept with the numbers before report.md is rewritten
    path = write_report(args.out, FIGURE_MODULES, results, only, argv, total)
    print(f"wrote {path} ({total:.0f} s)")
    if page is not None:
        print(f"wrote {write_results_page(page, args.out, FIGURE_MODULES, results, argv)}")
    return 0
