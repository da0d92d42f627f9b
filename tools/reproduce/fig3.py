"""Fig 3: learning curves at 40 mm (the LIP learner, ankle only against ankle + foot placement)."""

from __future__ import annotations

import numpy as np

from tools.reproduce.common import (
    NOT,
    PARTLY,
    REPRODUCED,
    SMALL_FOOT_MM,
    Context,
    FigureResult,
    pyplot,
)

NAME = "fig3"
TITLE = "Learning curves, 40 mm foot"
CLAIM = ("\"With a relatively small foot size (40mm) controlling both ankle and foot placement (top curve) shows "
         "a better performance than with ankle control alone\" (average reward per step during learning).")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("fig3_trials", "paper_trials")
RULE_CHANGE = None  # how its verdict rule changed after a run, if it did (the report lists them)


def run(ctx: Context) -> FigureResult:
    b = ctx.budget
    block = max(1, b.fig3_trials // 1000)
    mark = min(b.paper_trials, b.fig3_trials)
    curves, at_mark, at_end = {}, {}, {}
    for ankle_only in (True, False):
        res, _, _ = ctx.train(SMALL_FOOT_MM, ankle_only, b.fig3_trials, curve_block=block)
        ends, r = np.asarray(res.curve_trials), np.asarray(res.curve_reward_per_step)
        curves[ankle_only] = (ends, r)
        sel = (ends <= mark) & (ends > 0.9 * mark)  # the last 10 % of the first `mark` trials
        at_mark[ankle_only] = float(np.mean(r[sel])) if sel.any() else float(r[0])
        at_end[ankle_only] = res.final_reward_per_step
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    for ankle_only, label in ((False, "ankle + foot placement"), (True, "ankle only")):
        ends, r = curves[ankle_only]
        k = max(1, len(r) // 100)  # light smoothing for the eye: running mean over 1 % of the run
        rs = np.convolve(r, np.ones(k) / k, mode="valid")
        ax.plot(ends[k - 1:], rs, label=label)
    if mark < b.fig3_trials:
        ax.axvline(mark, color="grey", ls=":", lw=1)
        ax.text(mark, ax.get_ylim()[0], f" {mark:,} trials (paper's Fig 6 budget)", fontsize=7, va="bottom")
    ax.set(xlabel="trials", ylabel="average reward per step",
           title=f"Fig 3: balance, foot {SMALL_FOOT_MM:g} mm, h 300 mm, seed {ctx.seed}")
    ax.set_xscale("log")
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.out / "fig3.png")
    plt.close(fig)
    win_end = at_end[False] > at_end[True]
    win_mark = at_mark[False] > at_mark[True]
    verdict = REPRODUCED if (win_end and win_mark) else PARTLY if (win_end or win_mark) else NOT
    md = ["| trials | ankle only | ankle + foot | foot - ankle |", "|---|---|---|---|",
          f"| {mark:,} (last 10 %) | {at_mark[True]:.1f} | {at_mark[False]:.1f} | "
          f"{at_mark[False] - at_mark[True]:+.1f} |",
          f"| {b.fig3_trials:,} (last 10 %) | {at_end[True]:.1f} | {at_end[False]:.1f} | "
          f"{at_end[False] - at_end[True]:+.1f} |"]
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule=f"reproduced if ankle + foot earns a higher average reward per step than ankle-only over the last 10 % "
             f"of both the first {mark:,} trials and the whole {b.fig3_trials:,}-trial run; partly if at only one "
             "of the two; not reproduced if at neither.",
        verdict=verdict,
        summary=f"reward/step ankle {at_end[True]:.1f} vs ankle+foot {at_end[False]:.1f} after {b.fig3_trials:,} "
                f"trials ({at_mark[True]:.1f} vs {at_mark[False]:.1f} after {mark:,})",
        measured_md=md, pngs=["fig3.png"],
        notes=["Average reward per step is the training (epsilon-greedy) reward per block of trials, as in the "
               "paper; the plot smooths it over 1 % of the run.",
               "Both modes use the same seed; ankle-only learns over 12,600 states x 3 actions, ankle + foot over "
               "264,600 states x 9 actions, so the latter needs many more trials to settle."],
        data={"at_mark": {str(k): v for k, v in at_mark.items()}, "at_end": {str(k): v for k, v in at_end.items()},
              "mark_trials": mark, "end_trials": b.fig3_trials})


