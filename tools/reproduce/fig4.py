"""Fig 4: impulse response and direction switching (the LIP, the shipped ankle-only tables)."""

from __future__ import annotations

import numpy as np

from tools.reproduce.common import (
    LIP_ROBOT,
    NOT,
    PARTLY,
    REPRODUCED,
    Context,
    FigureResult,
    cell,
    fmt,
    pyplot,
    settle_ms,
    simulate,
    timeseries,
)

NAME = "fig4"
TITLE = "Impulse response and direction switching (LIP, ankle only)"
CLAIM = ("Ankle actuation alone rebalances the pendulum after sudden changes in x-dot (\"the deceleration ... "
         "can persist over several walk cycles\"); switching from the forward to the backward controller is "
         "\"acted on immediately, even while the swing foot is in mid-stride\" and \"quickly achieves\" the "
         "change of direction.")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("impulse_n", "pushes_mm_s", "switch_runs")
RULE_CHANGE = None  # how its verdict rule changed after a run, if it did (the report lists them)


def run(ctx: Context) -> FigureResult:
    from lipctl.evaluate import impulse_table
    from lipctl.params import robot_preset
    from lipctl.policy import shipped_policy

    b = ctx.budget
    params = robot_preset(LIP_ROBOT)
    T = params.period_ms  # noqa: N806
    bal = shipped_policy(LIP_ROBOT, "balance", True)
    fwd = shipped_policy(LIP_ROBOT, "forward", True)
    bwd = shipped_policy(LIP_ROBOT, "backward", True)
    # (a) scripted impulses and random-phase impulse statistics
    script = [(500.0, 150.0), (3500.0, -200.0), (6500.0, 250.0)]  # (time ms, delta x-dot mm/s)
    imp = {params.actions_in(tm): dv for tm, dv in script}
    run_a = simulate(lambda _t: bal, params, 9500.0, True, imp)
    settles = [settle_ms(run_a, tm, True) if (run_a["fell_ms"] is None or run_a["fell_ms"] > tm) else None
               for tm, _ in script]
    ctrls = {"none": None, "ankle-only table": bal}
    rl = ctx.rl_policy("balance")
    if rl is not None:
        ctrls["2011 table"] = rl
    stats = impulse_table(ctrls, params, b.pushes_mm_s, b.impulse_n, lambda j: ctx.rng(4, j))
    surv_pol = [stats["ankle-only table"][dv]["survival"] for dv in b.pushes_mm_s]
    big = b.pushes_mm_s[-1]
    beats = stats["ankle-only table"][big]["survival"] > stats["none"][big]["survival"]
    va = REPRODUCED if (beats and min(surv_pol) >= 0.9) else PARTLY if beats else NOT
    # (b) direction switching forward -> backward at evenly spread phases of the cycle
    t_switch0 = 5 * T  # five walk cycles forward from rest
    tail = 5 * T
    half = params.actions_in(0.5 * T)
    switches = []
    example = None
    for i in range(b.switch_runs):
        ts = t_switch0 + (T / 4 + i * T / b.switch_runs) % T  # the first one at T/4: mid-stride
        run = simulate(lambda tm, ts=ts: fwd if tm < ts else bwd, params, ts + tail, True)
        if example is None:
            example = (run, ts)
        tm, xd = run["time_ms"], run["xdot"]
        ok = run["fell_ms"] is None
        pre = (tm > ts - T) & (tm <= ts)
        post = tm > ts + tail - T
        v_f = float(xd[pre].mean()) if pre.any() else float("nan")
        v_b = float(xd[post].mean()) if ok and post.any() else float("nan")
        t_rev = None
        k0 = int(np.searchsorted(tm, ts))
        for k in range(max(k0, half), len(tm)):
            if xd[k - half + 1:k + 1].mean() < 0:
                t_rev = float(tm[k] - ts)
                break
        switches.append({"switch_ms": ts, "survived": ok, "v_forward": v_f, "v_backward": v_b, "t_reverse_ms": t_rev})
    n_ok = sum(s["survived"] for s in switches)
    v_f = float(np.nanmean([s["v_forward"] for s in switches]))
    v_b_vals = [s["v_backward"] for s in switches if s["survived"]]
    v_b = float(np.mean(v_b_vals)) if v_b_vals else float("nan")
    t_revs = [s["t_reverse_ms"] for s in switches if s["t_reverse_ms"] is not None and s["survived"]]
    t_med = float(np.median(t_revs)) if t_revs else None
    reversed_ = v_f > 0 and v_b < 0 and n_ok >= 0.9 * len(switches)
    vb = REPRODUCED if (reversed_ and t_med is not None and t_med <= 2 * T) else PARTLY if reversed_ else NOT
    # figure: 2 x 2 (phase plots on top, time series below), impulses left, switching right
    plt = pyplot()
    fig, axs = plt.subplots(2, 2, figsize=(11, 7), dpi=110)
    run_b, ts_ex = example
    for col, (run, title) in enumerate(((run_a, "impulses " + ", ".join(f"{dv:+g} mm/s at {tm / 1000:g} s"
                                                                         for tm, dv in script)),
                                        (run_b, f"forward -> backward table at {ts_ex / 1000:.2f} s"))):
        ax = axs[0, col]
        ax.plot(run["x"], run["xdot"], lw=0.6, color="tab:purple")
        ax.plot(run["x"][-1], run["xdot"][-1], "ko", ms=4)
        ax.set(xlabel="x (mm)", ylabel="x-dot (mm/s)", xlim=(-55, 55), ylim=(-330, 330))
        ax.set_title(f"Fig 4 {'left' if col == 0 else 'right'}: {title}", fontsize=9)
        ax.grid(alpha=0.3)
        timeseries(axs[1, col], run, "x (red), x-dot (blue)")
        if col == 1:
            axs[1, col].axvline(ts_ex / 1000.0, color="grey", ls=":")
        else:
            for tm, _ in script:
                axs[1, col].axvline(tm / 1000.0, color="orange", ls=":")
    fig.suptitle(f"Fig 4: shipped ankle-only tables, {LIP_ROBOT} LIP (h {params.h_mm:g} mm, foot "
                 f"{params.foot_mm:g} mm)", fontsize=10)
    fig.tight_layout()
    fig.savefig(ctx.out / "fig4.png")
    plt.close(fig)
    names = list(ctrls)
    md = [f"Impulse recovery, {b.impulse_n} random-phase trials per push (fraction in range for 3 s; median settle "
          "time ms):", "", "| push mm/s | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for dv in b.pushes_mm_s:
        md.append(f"| {dv:g} | " + " | ".join(cell(stats[n][dv]) for n in names) + " |")
    md += ["", "Scripted run (plotted): " + "; ".join(
        f"{dv:+g} mm/s at {tm / 1000:g} s -> settled after {fmt(s, '.0f')} ms"
        + (f" ({s / T:.1f} cycles)" if s is not None else "") for (tm, dv), s in zip(script, settles, strict=True))
        + ("" if run_a["fell_ms"] is None else f"; out of range at {run_a['fell_ms'] / 1000:.2f} s"),
        "", f"Direction switching, {len(switches)} switches forward -> backward spread over the cycle: "
            f"{n_ok}/{len(switches)} stay in range; mean x-dot over the cycle before the switch {v_f:+.1f} mm/s, over "
            f"the last cycle {fmt(v_b, '+.1f')} mm/s; median time until x-dot averaged over T/2 turns negative "
            f"{fmt(t_med, '.0f')} ms (T = {T:g} ms)."]
    verdict = REPRODUCED if va == vb == REPRODUCED else NOT if va == vb == NOT else PARTLY
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule="impulses: reproduced if the ankle-only balance table keeps >= 90 % of random-phase trials in range "
             "at every push size and more than no control at the largest; partly if only the latter; "
             "switching: reproduced if >= 90 % of the switches stay in range, the mean x-dot is > 0 before and < 0 "
             "at the end, and the median reversal time is <= 2 T; partly if the direction reverses but slower. "
             "Figure verdict: reproduced if both parts are, not reproduced if neither is at all, else partly.",
        verdict=verdict,
        summary=f"impulses ({va}): survival {', '.join(f'{s:.2f}' for s in surv_pol)} at "
                f"{', '.join(f'{dv:g}' for dv in b.pushes_mm_s)} mm/s (none: "
                f"{stats['none'][big]['survival']:.2f} at {big:g}); switching ({vb}): {n_ok}/{len(switches)} ok, "
                f"reversal {fmt(t_med, '.0f')} ms",
        measured_md=md, pngs=["fig4.png"],
        notes=["Tables: the shipped nao_like ankle-only balance / forward / backward tables (100,000 trials, foot "
               "120 mm, forward / backward trained for +-100 mm/s); the swing foot mirrors the support foot "
               "(w = x), as in the paper's first experiments. x jumps at each support exchange (x <- -w), as x is "
               "measured from the support foot."],
        data={"impulse": {k: {str(dv): v for dv, v in d.items()} for k, d in stats.items()},
              "impulse_verdict": va, "switch_verdict": vb, "switches": switches})


