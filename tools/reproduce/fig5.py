"""Fig 5: impulse response with and without foot placement, 40 mm foot (the LIP)."""

from __future__ import annotations

import math

import numpy as np

from tools.reproduce.common import (
    LIP_ROBOT,
    NOT,
    PARTLY,
    REPRODUCED,
    SMALL_FOOT_MM,
    Context,
    FigureResult,
    cell,
    fmt,
    pyplot,
    settle_ms,
    simulate,
    timeseries,
)

NAME = "fig5"
TITLE = "Impulse response with and without foot placement, 40 mm foot"
CLAIM = ("\"For small feet, ankle control alone takes longer (and several steps) to rebalance the robot\"; "
         "with swing-foot placement the robot is rebalanced sooner (40 mm foot).")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("fig3_trials", "paper_trials", "impulse_n", "pushes_mm_s")
# how its verdict rule changed after a run (the report lists every figure's)
RULE_CHANGE = (
    "Fig 5's (a) (the survivors' median settle times, which compare different trials, replaced by the median over"
    " all trials with a fall counting as never settled; its summary gives both verdicts)")


def run(ctx: Context) -> FigureResult:
    b = ctx.budget
    budgets = sorted({min(b.paper_trials, b.fig3_trials), b.fig3_trials})
    tables = {}
    for trials in budgets:
        for ankle_only in (True, False):
            pol = ctx.policy(SMALL_FOOT_MM, ankle_only, trials)
            tables[(trials, ankle_only)] = pol
    from lipctl.evaluate import impulse_table
    from lipctl.params import robot_preset

    params = robot_preset(LIP_ROBOT).with_foot(SMALL_FOOT_MM)
    results = {}
    for trials in budgets:
        pols = {"ankle only": tables[(trials, True)], "ankle + foot": tables[(trials, False)]}
        results[trials] = impulse_table(pols, params, b.pushes_mm_s, b.impulse_n, lambda j: ctx.rng(5, j))
    main_t = b.fig3_trials
    r = results[main_t]
    # pooled over push sizes
    pooled = {}
    for name in ("ankle only", "ankle + foot"):
        surv = float(np.mean([r[name][dv]["survival"] for dv in b.pushes_mm_s]))
        meds = [r[name][dv]["median_settle_ms"] for dv in b.pushes_mm_s]
        every = [r[name][dv]["median_settle_all_ms"] for dv in b.pushes_mm_s]
        pooled[name] = (surv, meds, every)
    survives = pooled["ankle + foot"][0] >= pooled["ankle only"][0]

    def judge(ankle: list[float], foot: list[float]) -> str:
        """The rule on per-push medians (inf: never settled): (a) over the pushes where either is finite, (b)."""
        faster = [f < a for a, f in zip(ankle, foot, strict=True) if math.isfinite(a) or math.isfinite(f)]
        quicker = bool(faster) and sum(faster) > 0.5 * len(faster)
        return REPRODUCED if (quicker and survives) else PARTLY if (quicker or survives) else NOT

    def inf_for_none(meds: list) -> list[float]:  # noqa: ANN001
        return [math.inf if v is None else v for v in meds]

    verdict = judge(inf_for_none(pooled["ankle only"][2]), inf_for_none(pooled["ankle + foot"][2]))
    both = [a is not None and f is not None for a, f in zip(pooled["ankle only"][1], pooled["ankle + foot"][1],
                                                            strict=True)]  # the first rule: survivors' medians
    first_rule = judge([a for a, ok in zip(pooled["ankle only"][1], both, strict=True) if ok],
                       [f for f, ok in zip(pooled["ankle + foot"][1], both, strict=True) if ok])
    hardest = b.pushes_mm_s[-1]
    alive = {name: round(r[name][hardest]["survival"] * r[name][hardest]["n"]) for name in pooled}
    # example runs: the same push at the same phase for both tables
    dv_ex = b.pushes_mm_s[min(1, len(b.pushes_mm_s) - 1)]
    t_push_ms = 500.0
    runs = {}
    for ankle_only in (True, False):
        pol = tables[(main_t, ankle_only)]
        runs[ankle_only] = simulate(lambda _t, p=pol: p, params, 3500.0, ankle_only,
                                    {params.actions_in(t_push_ms): dv_ex})
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.8), dpi=110)
    for ax, ankle_only in zip(axs, (True, False), strict=True):
        s = settle_ms(runs[ankle_only], t_push_ms, ankle_only)
        timeseries(ax, runs[ankle_only], f"{'ankle only' if ankle_only else 'ankle + foot placement'}: "
                    f"{dv_ex:+g} mm/s at {t_push_ms / 1000:g} s, settled after {fmt(s, '.0f')} ms")
        ax.axvline(t_push_ms / 1000, color="orange", ls=":")
    fig.suptitle(f"Fig 5: foot {SMALL_FOOT_MM:g} mm, tables trained for {main_t:,} trials (seed {ctx.seed})",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(ctx.out / "fig5.png")
    plt.close(fig)
    md = []
    for trials in budgets:
        md += [f"Tables trained for {trials:,} trials; {b.impulse_n} random-phase impulse trials per push "
               "(fraction in range for 3 s; median settle time ms of the survivors / of all trials, a fall or no "
               "settling counting as never):", "",
               "| push mm/s | ankle only | ankle + foot |", "|---|---|---|"]
        for dv in b.pushes_mm_s:
            cells = [cell(results[trials][n][dv]) for n in ("ankle only", "ankle + foot")]
            md.append(f"| {dv:g} | " + " | ".join(cells) + " |")
        md.append("")
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule=f"on the tables trained for {main_t:,} trials: (a) ankle + foot settles sooner at more than half of "
             "the push sizes where either settles: the median settle time over all trials, the same start states "
             "for both, a fall or no settling counting as never; (b) its survival fraction pooled over push sizes "
             "is at least ankle-only's; reproduced if (a) and (b), partly if one, not reproduced if neither. (This "
             "rule replaced a first one after a run: (a) on the medians of each table's own survivors, where both "
             "have settled trials. An audit noted that those compare different trials - here at "
             f"{hardest:g} mm/s {alive['ankle + foot']} survivors of {b.impulse_n} against {alive['ankle only']} - "
             "so the table that loses its hard trials looks quicker; the summary gives the first rule's verdict "
             "too.)",
        verdict=verdict,
        summary=f"median settle ms over all trials ankle "
                f"{', '.join(fmt(v, '.0f', none='never') for v in pooled['ankle only'][2])} vs ankle+foot "
                f"{', '.join(fmt(v, '.0f', none='never') for v in pooled['ankle + foot'][2])} (survivors: "
                f"{', '.join(fmt(v, '.0f') for v in pooled['ankle only'][1])} vs "
                f"{', '.join(fmt(v, '.0f') for v in pooled['ankle + foot'][1])}); survival "
                f"{pooled['ankle only'][0]:.2f} vs {pooled['ankle + foot'][0]:.2f}; {first_rule} under the first "
                "rule",
        measured_md=md, pngs=["fig5.png"],
        notes=["Tables are the Fig 3 runs (same seed); settle = x, x-dot (and w) all in the balance goal's bins."],
        data={"results": {str(t): {n: {str(dv): v for dv, v in d.items()} for n, d in rr.items()}
                          for t, rr in results.items()}})


