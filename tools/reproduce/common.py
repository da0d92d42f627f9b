"""What every figure of tools.reproduce shares: the verdicts, the budget and result types, the run's context (seed,
cached LIP training, the 2011 table), the LIP simulator the LIP figures plot, and the plotting helpers."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim3d.cli import fail

REPO = Path(__file__).resolve().parents[2]
PROG = "tools.reproduce"  # the name in its one-line errors
REPRODUCED, PARTLY, NOT = "reproduced", "partly", "not reproduced"
LIP_ROBOT = "nao_like"  # the pendulum of the LIP figures (h = 300 mm)
SMALL_FOOT_MM = 40.0  # the paper's foot in Figs 3 and 5


def user_error(msg: str) -> None:
    """One line on stderr, exit 2 (sim3d.cli.fail)."""
    fail(PROG, msg)


def log(msg: str) -> None:
    print(f"[reproduce] {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------------------------
# budgets, results, the run's context


@dataclass(frozen=True)
class Budget:
    mode: str  # "full" or "quick"
    fig3_trials: int  # Fig 3's learning-curve length at 40 mm, and Fig 5's main tables ("until the reward settles")
    paper_trials: int  # the paper's budget (Fig 6: "after 100000 trials"), also marked on Fig 3
    fig6_feet_mm: tuple[float, ...]
    fig6_long_trials: int  # a second, longer Fig 6 series (0: skip)
    impulse_n: int  # random-phase impulse trials per push size (Figs 4, 5)
    pushes_mm_s: tuple[float, ...]
    switch_runs: int  # direction switches at evenly spread phases (Fig 4 right)
    fig9_robots: tuple[str, ...]
    fig9_seconds: float
    fig10_robots: tuple[str, ...]
    fig10_heights: str  # sim3d.fall_curve --heights syntax, mm
    fig10_trials: int  # per height and controller
    fig10_duration_s: float
    workers: int | None = None  # Fig 10 processes (None: all cores)




@dataclass
class FigureResult:
    """What one figure contributes to the report (also saved as figN.json)."""

    fig: str
    title: str
    claim: str  # the paper's claim, quoted or paraphrased
    rule: str  # how the verdict is computed
    verdict: str
    summary: str  # one line of measured numbers for the summary table
    measured_md: list[str] = field(default_factory=list)  # Markdown lines (tables, numbers)
    pngs: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    data: dict = field(default_factory=dict)
    mode: str = ""
    budget: dict = field(default_factory=dict)
    wall_s: float = 0.0
    finished_utc: str = ""
    # what made it (figN.json files written before these fields have neither: see report.recover_command)
    command: str = ""  # the tools.reproduce command line
    versions: dict = field(default_factory=dict)  # sim3d.experiments.sweep.provenance(): MuJoCo, ..., git commit


@dataclass
class Context:
    out: Path
    budget: Budget
    seed: int
    rl_path: Path | None
    progress: bool
    resume_any: bool = False  # resume Fig 10 folders made with other versions or another commit (provenance.json)
    executor: str = "pool"  # Fig 10's trials: sim3d.experiments.sweep's process pool or Ray (address: a cluster's)
    address: str | None = None
    _trained: dict = field(default_factory=dict)

    def rng(self, *keys: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, *keys])

    def train(self, foot_mm: float, ankle_only: bool, trials: int, curve_block: int | None = None):  # noqa: ANN201
        """lipctl.qlearning.train on the balance goal, cached; the same seed gives the same first trials."""
        # the curve's block size does not change the table, but the final reward per step averages the last 10 % of
        # the blocks: a run with other blocks is another result
        key = (foot_mm, ankle_only, trials, curve_block)
        if key not in self._trained:
            from tqdm import tqdm

            from lipctl.mdp import RewardSpec
            from lipctl.params import robot_preset
            from lipctl.qlearning import train

            params = robot_preset(LIP_ROBOT).with_foot(foot_mm)
            spec = RewardSpec.for_goal("balance")
            mode = "ankle" if ankle_only else "ankle+foot"
            with tqdm(total=trials, desc=f"train {mode} {foot_mm:g} mm", unit="trial", file=sys.stderr,
                      disable=not self.progress, leave=False) as bar:
                res = train(params, spec, ankle_only, trials, self.seed, curve_block=curve_block,
                            chunk_trials=min(5000, max(1, trials // 20)), progress=bar.update)
            self._trained[key] = (res, params, spec)
        return self._trained[key]

    def policy(self, foot_mm: float, ankle_only: bool, trials: int):  # noqa: ANN201
        from lipctl.policy import Policy

        done = [k for k in self._trained if k[:3] == (foot_mm, ankle_only, trials)]  # any curve blocks: same table
        res, params, spec = self._trained[done[0]] if done else self.train(foot_mm, ankle_only, trials)
        return Policy.from_training(res, LIP_ROBOT, spec, params)

    def rl_policy(self, goal: str = "balance"):  # noqa: ANN201
        if self.rl_path is None:
            return None
        from lipctl.policy_file import load_policy

        return load_policy(self.rl_path, goal)


# ---------------------------------------------------------------------------------------------------------------
# LIP helpers


def simulate(schedule: Callable[[float], object], params, duration_ms: float, ankle_only: bool,  # noqa: ANN001
             impulses: dict[int, float] | None = None) -> dict:
    """Run the LIP (lipctl.lip.advance) from rest (x = x-dot = w = 0, t = 0) under `schedule(time_ms) -> Policy or
    None` (None: c = 0, d = 0).

    impulses: learner step -> delta x-dot (mm/s) added before that step's action. Returns arrays per learner step
    (time_ms, x, xdot, w, t, c) and `fell_ms` (first time out of Table I's range, the run stops there) or None."""
    from lipctl.lip import advance, lip_array
    from lipctl.mdp import TABLE_I_GRID, out_of_range

    lip = lip_array(params)
    g = TABLE_I_GRID.as_array()
    dt = params.action_dt_ms
    n = params.actions_in(duration_ms)
    x, xd, w, t = 0.0, 0.0, 0.0, 0.0  # w = x also holds for ankle-only mode
    rows = [(0.0, x, xd, w, t, 0)]
    fell = None
    impulses = impulses or {}
    for k in range(n):
        xd += impulses.get(k, 0.0)
        pol = schedule(k * dt)
        c, d = (0, 0) if pol is None else pol.action(x, xd, w, t)
        x, xd, w, t = advance(x, xd, w, t, c, d, lip, ankle_only)
        rows.append(((k + 1) * dt, x, xd, w, t, c))
        if out_of_range(x, xd, w, g):
            fell = (k + 1) * dt
            break
    a = np.array(rows)
    return {"time_ms": a[:, 0], "x": a[:, 1], "xdot": a[:, 2], "w": a[:, 3], "t": a[:, 4], "c": a[:, 5],
            "fell_ms": fell}


def settle_ms(run: dict, after_ms: float, ankle_only: bool) -> float | None:
    """Time from `after_ms` until x, x-dot (and w) first lie in the balance goal's bins (lipctl.mdp), or None."""
    from lipctl.mdp import RewardSpec, reward_of, training_grid

    spec = RewardSpec.for_goal("balance")
    grid = training_grid(ankle_only)
    for tm, x, xd, w, t in zip(run["time_ms"], run["x"], run["xdot"], run["w"], run["t"], strict=True):
        if tm > after_ms and reward_of(x, xd, w, t, 0, 0, grid, spec)[0] > 0:
            return float(tm - after_ms)
    return None


def cell(d: dict) -> str:
    """'survival (median settle ms of the survivors / of all trials)' of one impulse-table entry."""
    return (f"{d['survival']:.2f} ({fmt(d['median_settle_ms'], '.0f')} / "
            f"{fmt(d['median_settle_all_ms'], '.0f', none='never')})")


def fmt(v, spec: str = ".1f", none: str = "-") -> str:  # noqa: ANN001
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return none
    if isinstance(v, float) and math.isinf(v):
        return "+inf" if v > 0 else "-inf"
    return format(v, spec)


def pyplot():  # noqa: ANN202
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def timeseries(ax, run: dict, title: str) -> None:  # noqa: ANN001
    """The paper's time-series style: x (red) and x-dot (blue) against time."""
    t_s = run["time_ms"] / 1000.0
    ax.plot(t_s, run["x"], color="tab:red", lw=1.0, label="x (mm)")
    ax.set_ylabel("x (mm)", color="tab:red")
    ax.set_ylim(-55, 55)
    ax2 = ax.twinx()
    ax2.plot(t_s, run["xdot"], color="tab:blue", lw=1.0, label="x-dot (mm/s)")
    ax2.set_ylabel("x-dot (mm/s)", color="tab:blue")
    ax2.set_ylim(-330, 330)
    ax.set_xlabel("time (s)")
    if run["fell_ms"] is not None:
        ax.axvline(run["fell_ms"] / 1000.0, color="k", ls="--", lw=1)
        title += f" - out of range at {run['fell_ms'] / 1000:.2f} s"
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
