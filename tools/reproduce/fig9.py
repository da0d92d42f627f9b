"""Fig 9: estimated against true x in MuJoCo (the steady-state Kalman filter, prodded robot)."""

from __future__ import annotations

import numpy as np

from tools.reproduce.common import (
    NOT,
    PARTLY,
    REPRODUCED,
    Context,
    FigureResult,
    fmt,
    pyplot,
)

NAME = "fig9"
TITLE = "Estimated against true x in MuJoCo"
CLAIM = ("On the Cycloid, the steady-state Kalman filter's estimate of x follows the x observed by tracking "
         "markers while the robot is prodded occasionally (a plot, no number).")
# the budget fields it uses (shown under it in the report)
BUDGET_KEYS = ("fig9_robots", "fig9_seconds")
RULE_CHANGE = None  # how its verdict rule changed after a run, if it did (the report lists them)


def run(ctx: Context) -> FigureResult:
    from tools.fig9_estimate import PROD_EVERY_S, PROD_MS, PROD_N, run

    b = ctx.budget
    skip_s = min(1.0, 0.5 * b.fig9_seconds)
    plt = pyplot()
    fig, axs = plt.subplots(len(b.fig9_robots), 1, figsize=(11, 3.6 * len(b.fig9_robots)), dpi=110, squeeze=False)
    rows, verdicts = [], []
    for i, robot in enumerate(b.fig9_robots):
        recs, pushes, fell_at = run(robot, b.fig9_seconds, push_n=PROD_N, push_ms=PROD_MS, push_every_s=PROD_EVERY_S,
                                    gain="paper", controller=True, seed=ctx.seed + i, progress=ctx.progress)
        t = np.array([r.time_s for r in recs])
        x_est = np.array([r.x_est_mm for r in recs])
        x_true = np.array([r.x_true_mm for r in recs])
        m = (t >= skip_s) & np.isfinite(x_est) & np.isfinite(x_true)
        err = x_est[m] - x_true[m]
        rms = float(np.sqrt(np.mean(err ** 2))) if m.any() else float("nan")
        sd = float(np.std(x_true[m])) if m.any() else float("nan")
        corr = float(np.corrcoef(x_est[m], x_true[m])[0, 1]) if m.sum() > 2 and np.std(x_est[m]) > 0 else float("nan")
        v = REPRODUCED if (corr >= 0.9 and rms <= 0.5 * sd) else PARTLY if corr >= 0.6 else NOT
        if fell_at is not None:
            v = PARTLY if v == REPRODUCED else v
        verdicts.append(v)
        rows.append({"robot": robot, "rms_mm": rms, "sd_true_mm": sd, "corr": corr, "prods": len(pushes),
                     "fell_at_s": fell_at, "verdict": v})
        ax = axs[i, 0]
        ax.plot(t, x_true, color="k", lw=1.4, label="true x (MuJoCo CoM - support-foot centre)")
        ax.plot(t, x_est, color="tab:red", lw=0.9, label=f"estimated x (RMS error {rms:.1f} mm, corr {corr:.2f})")
        for p in pushes:
            ax.axvspan(p, p + 1e-3 * PROD_MS, color="orange", alpha=0.3)
        ax.set(xlabel="time (s)", ylabel="x (mm)")
        ax.set_title(f"Fig 9: {robot}, controller on, prodded {PROD_N:g} N x {PROD_MS:g} ms every {PROD_EVERY_S:g} s "
                     "(orange)"
                     + ("" if fell_at is None else f"; fell at {fell_at:.2f} s"), fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.out / "fig9.png")
    plt.close(fig)
    order = [REPRODUCED, PARTLY, NOT]
    first = rows[0]
    verdict = first["verdict"]  # the paper's robot (cycloid_like first); the others are reported beside it
    md = ["| robot | RMS(est - true) mm | SD of true x mm | correlation | prods | fell | verdict |",
          "|---|---|---|---|---|---|---|"]
    md += [f"| {r['robot']} | {r['rms_mm']:.2f} | {r['sd_true_mm']:.2f} | {r['corr']:.3f} | {r['prods']} | "
           f"{fmt(r['fell_at_s'], '.2f', 'no')} | {r['verdict']} |" for r in rows]
    worst = max(verdicts, key=order.index)
    return FigureResult(
        NAME, TITLE,
        claim=CLAIM,
        rule=f"per robot, over t >= {skip_s:g} s: reproduced if corr(estimate, truth) >= 0.9 and the RMS error <= "
             "half the standard deviation of the true x (and the robot stays up); partly if corr >= 0.6 (or it "
             "fell); not reproduced otherwise. The figure verdict is the first robot's (the paper's Cycloid).",
        verdict=verdict,
        summary="; ".join(f"{r['robot']}: RMS {r['rms_mm']:.1f} mm, corr {r['corr']:.2f}" for r in rows)
                + (f" (worst verdict: {worst})" if len(rows) > 1 else ""),
        measured_md=md, pngs=["fig9.png"],
        notes=["Ground truth is MuJoCo's CoM relative to the support-foot centre (the paper's visual markers); the "
               "estimate uses only encoders, IMU and FSRs (tools/fig9_estimate.run, gain [0.5 0.5 0.5 0 0], "
               "shipped ankle-only balance table in the loop).",
               "The sensors are noise-free here (sim3d.robot.sensors realism switches off, their default), unlike the "
               "paper's real FSRs, IMU and encoders, so a close match is easier than on the robots."],
        data={"rows": rows})


