"""Fig 6: final reward per step against foot length (the LIP learner)."""

from __future__ import annotations

import numpy as np

from tools.reproduce.common import (
    NOT,
    PARTLY,
    REPRODUCED,
    Context,
    FigureResult,
    pyplot,
)

NAME = "fig6"
TITLE = "Average reward per step after N trials against foot length"
CLAIM = ("\"As one would expect with increase in foot size the difference is eroded\"; the advantage of foot "
         "placement \"is not significant in simulation for the feet size of the Nao and Cycloid\" (after "
         "100,000 trials); also a \"surprising drop in average reward with increase in foot size\".")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("paper_trials", "fig6_feet_mm", "fig6_long_trials")
# how its verdict rule changed after a run (the report lists every figure's)
RULE_CHANGE = (
    "Fig 6's (no advantage at the smallest foot was first partly if delta still fell and is now not reproduced; "
    "an advantage reversed beyond minus half its smallest-foot value at the largest foot was first reproduced and"
    " is now partly; a longer series got its own verdict)")


def _fig6_series(ctx: Context, trials: int) -> dict:
    out = {}
    for foot in ctx.budget.fig6_feet_mm:
        for ankle_only in (True, False):
            res, _, _ = ctx.train(foot, ankle_only, trials)
            out[(foot, ankle_only)] = res.final_reward_per_step
    return out


def fig6_delta(series: dict, feet: tuple[float, ...]) -> tuple[np.ndarray, float]:
    """delta(f) = reward(ankle + foot) - reward(ankle only) of one series over `feet`, and its least-squares slope
    over foot length (NaN for a single foot)."""
    delta = np.array([series[(f, False)] - series[(f, True)] for f in feet])
    slope = float(np.polyfit(feet, delta, 1)[0]) if len(feet) >= 2 else float("nan")
    return delta, slope


def fig6_verdict(delta: np.ndarray, slope: float) -> str:
    """delta: ankle + foot minus ankle-only reward per step over increasing foot lengths."""
    if not delta[0] > 0:
        return NOT  # no advantage at the smallest foot: nothing to erode
    if slope < 0 and abs(delta[-1]) <= 0.5 * delta[0]:
        return REPRODUCED
    if slope < 0 and delta[-1] < delta[0]:
        return PARTLY
    return NOT


def run(ctx: Context) -> FigureResult:
    from lipctl.params import ROBOT_PRESETS

    b = ctx.budget
    feet = b.fig6_feet_mm
    series = {b.paper_trials: _fig6_series(ctx, b.paper_trials)}
    if b.fig6_long_trials > 0:
        series[b.fig6_long_trials] = _fig6_series(ctx, b.fig6_long_trials)
    main = series[b.paper_trials]
    deltas = {t: fig6_delta(s, feet) for t, s in series.items()}
    delta, slope = deltas[b.paper_trials]
    verdict = fig6_verdict(delta, slope)
    others = {t: fig6_verdict(*d) for t, d in deltas.items() if t != b.paper_trials}
    robot_foot = {"Cycloid": ROBOT_PRESETS["cycloid_like"].foot_mm, "Nao": ROBOT_PRESETS["nao_like"].foot_mm}
    ankle = np.array([main[(f, True)] for f in feet])
    i_max = int(np.argmax(ankle))
    drop = i_max < len(feet) - 1 and ankle[-1] < ankle[i_max] - 0.05 * abs(ankle[i_max])
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6.5), dpi=110, sharex=True)
    for trials, ser in series.items():
        ls = "-" if trials == b.paper_trials else "--"
        ax1.plot(feet, [ser[(f, True)] for f in feet], "o" + ls, color="tab:blue", label=f"ankle only, {trials:,}")
        ax1.plot(feet, [ser[(f, False)] for f in feet], "s" + ls, color="tab:orange",
                 label=f"ankle + foot, {trials:,}")
        ax2.plot(feet, deltas[trials][0], "d" + ls, color="k", label=f"{trials:,} trials")
    for name, f_robot in robot_foot.items():
        for ax in (ax1, ax2):
            ax.axvline(f_robot, color="grey", ls=":", lw=0.8)
        ax1.text(f_robot, ax1.get_ylim()[1], name, fontsize=7, ha="center", va="top")
    ax2.axhline(0, color="grey", lw=0.6)
    ax1.set(ylabel="average reward per step (last 10 %)", title=f"Fig 6: balance, h 300 mm, seed {ctx.seed}")
    ax2.set(xlabel="foot length (mm)", ylabel="ankle + foot - ankle only")
    ax1.legend(fontsize=7)
    ax2.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.out / "fig6.png")
    plt.close(fig)
    md = []
    for trials, ser in series.items():
        md += [f"After {trials:,} trials (average reward per step over the last 10 %):", "",
               "| foot mm | ankle only | ankle + foot | foot - ankle |", "|---|---|---|---|"]
        md += [f"| {f:g} | {ser[(f, True)]:.1f} | {ser[(f, False)]:.1f} | {ser[(f, False)] - ser[(f, True)]:+.1f} |"
               for f in feet]
        md.append("")
    md.append(f"Advantage of foot placement at {b.paper_trials:,} trials: {delta[0]:+.1f} at {feet[0]:g} mm, "
              f"{delta[-1]:+.1f} at {feet[-1]:g} mm, least-squares slope {slope:+.2f} per mm."
              + "".join(f" The {t:,}-trial series by the same rule: {v}." for t, v in others.items()))
    shape = (f"rises all the way to {feet[-1]:g} mm ({ankle[-1]:.1f})" if i_max == len(feet) - 1 else
             f"peaks at {feet[i_max]:g} mm ({ankle[i_max]:.1f}) and is {ankle[-1]:.1f} at {feet[-1]:g} mm")
    md.append(f"The paper's \"surprising drop in average reward with increase in foot size\" (ankle only, "
              f"{b.paper_trials:,} trials): {'seen' if drop else 'not seen'} - the reward {shape} (rule: seen if the "
              "peak is at a smaller foot than the largest and the largest foot earns > 5 % less).")
    robot_feet = [f for f in feet if f in robot_foot.values()]
    if robot_feet:
        named = ", ".join(f"{name} {f:g} mm" for name, f in robot_foot.items())
        md.append(f"At the robots' feet ({named}) the advantage is " + ", ".join(
            f"{main[(f, False)] - main[(f, True)]:+.1f} at {f:g} mm" for f in robot_feet)
            + f" after {b.paper_trials:,} trials.")
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule=f"on the {b.paper_trials:,}-trial series (the paper's), with delta(f) = reward(ankle + foot) - "
             "reward(ankle only): not reproduced if delta <= 0 at the smallest foot (no advantage to erode); "
             "reproduced if delta > 0 there, the least-squares slope of delta over foot length is negative and "
             "abs(delta) at the largest foot is at most half of delta at the smallest (eroded, not reversed); partly "
             "if delta > 0 at the smallest foot and it decreases but is not eroded that way (e.g. it turns clearly "
             "negative); otherwise not reproduced. A longer series, if run, is judged by the same rule beside it. "
             "The drop at large feet is reported separately (no verdict).",
        verdict=verdict,
        summary=f"delta {delta[0]:+.1f} at {feet[0]:g} mm -> {delta[-1]:+.1f} at {feet[-1]:g} mm (slope "
                f"{slope:+.2f}/mm) after {b.paper_trials:,} trials"
                + "".join(f"; {t:,} trials: {v}" for t, v in others.items())
                + f"; drop at large feet {'seen' if drop else 'not seen'}",
        measured_md=md, pngs=["fig6.png"],
        notes=["One seeded run per cell (seed shared by all cells); the paper does not say how many runs it "
               "averaged."],
        data={"series": {str(t): {f"{f:g}|{'ankle' if a else 'foot'}": v for (f, a), v in s.items()}
                         for t, s in series.items()}, "slope": slope, "drop_seen": bool(drop),
              "other_verdicts": {str(t): v for t, v in others.items()}})


