"""Fig. 9 equivalent: the estimated x against the true x while the robot marks time and is prodded now and then.

The paper (section V-A) compares the on-board estimate of x with markers tracked visually; here the "markers" are
MuJoCo's ground truth: whole-body CoM minus the support-foot centre along that foot's heading (sim3d.control.observe).
The estimate comes only from what the robot senses (encoders, IMU, FSRs) through sim3d.control.controller.ControlLoop.

    python tools/fig9_estimate.py --robot cycloid_like --seconds 12 --out fig9_cycloid.png

Prods: a horizontal force on the torso of --push-n newtons for --push-ms, every --push-every-s seconds, alternating
forward / backward. Prints the RMS errors (estimate - truth, kinematic x - truth) and writes a PNG.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

PROG = "fig9_estimate"  # the name in its one-line errors
PROD_N = 4.0  # default prod: force on the torso (N) ...
PROD_MS = 100.0  # ... for this long (ms) ...
PROD_EVERY_S = 3.0  # ... this often (s), alternating forward / backward


def _fail(msg: str) -> None:
    from sim3d.cli import fail

    fail(PROG, msg)


def run(robot: str, seconds: float, push_n: float, push_ms: float, push_every_s: float, gain: str,
        controller: bool, seed: int, w_source: str = "kinematic", progress: bool = True):  # noqa: ANN201
    """Simulate; returns (records, push start times, fell_at or None)."""
    from tqdm import tqdm

    from sim3d.control.controller import ControlLoop, SagittalController
    from sim3d.control.estimator import MEASURED_NOISE, LipStateEstimator
    from sim3d.control.gait import make_gait
    from sim3d.control.observe import KinematicObserver
    from sim3d.robot.fall import FallDetector
    from sim3d.robot.physics import Physics

    rng = np.random.default_rng(seed)
    phys = Physics(robot)
    phys.reset("home", rng=rng, perturb_qpos_rad=0.005)
    gait = make_gait(phys)
    lip = gait.lip(phys.spec.lip)
    # Q, R measured from truth runs (estimator.py); only the 'dare' gain uses them
    noise = MEASURED_NOISE[robot] if gain == "dare" else None
    est = LipStateEstimator(lip, gain=gain, w_source=w_source, noise=noise)
    ctl = None
    if controller:
        from lipctl.policy import shipped_policy

        pols = {gl: shipped_policy(robot, gl) for gl in ("balance", "forward", "backward")}
        ctl = SagittalController(pols, lip, foot_length_mm=1000.0 * phys.spec.foot_length_m)
    loop = ControlLoop(phys, gait, est, KinematicObserver(robot), ctl)
    fall = FallDetector(phys)
    torso = phys.model.body(phys.spec.torso_body).id
    rate_hz = round(1.0 / phys.spec.control_dt_s)  # control ticks per second (100)
    n_ticks = int(round(seconds * rate_hz))
    every = int(round(push_every_s * rate_hz))
    dur = max(1, int(round(push_ms * rate_hz / 1000.0)))
    pushes, recs, fell_at = [], [], None
    sign = 1.0
    for k in tqdm(range(n_ticks), desc=f"{robot} fig9", disable=not progress, file=sys.stderr):
        phase = k % every if every > 0 else -1
        if k >= every and phase == 0:
            pushes.append(k / rate_hz)
        if k >= every and 0 <= phase < dur:
            phys.data.xfrc_applied[torso, 0] = sign * push_n
        else:
            if phase == dur:
                sign = -sign
            phys.data.xfrc_applied[torso, 0] = 0.0
        recs.append(loop.tick(0.0))
        if fall.update():
            fell_at = phys.time_s
            break
    return recs, pushes, fell_at


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, check_writable_file, nonnegative_int

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="nao_like (default) or cycloid_like")
    ap.add_argument("--seconds", type=float, default=12.0, help="simulated time (s), default 12")
    ap.add_argument("--push-n", type=float, default=PROD_N, help=f"prod force on the torso (N), default {PROD_N:g}")
    ap.add_argument("--push-ms", type=float, default=PROD_MS, help=f"prod duration (ms), default {PROD_MS:g}")
    ap.add_argument("--push-every-s", type=float, default=PROD_EVERY_S,
                    help=f"time between prods (s), default {PROD_EVERY_S:g}")
    ap.add_argument("--gain", default="paper", help="estimator gain: paper (default) or dare")
    ap.add_argument("--w-source", default="kinematic",
                    help="estimator's w: kinematic (default, as sim3d.control.estimator), rule (x/1.2), model")
    ap.add_argument("--controller", action="store_true", help="close the loop with the shipped balance policy")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the initial perturbation, default 0")
    ap.add_argument("--skip-s", type=float, default=1.0, help="start-up time left out of the RMS (s), default 1")
    ap.add_argument("--out", default="fig9_estimate.png", help="PNG to write")
    args = ap.parse_args(argv)
    from sim3d.control.estimator import W_SOURCES
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import MAX_DURATION_S

    if args.robot not in ROBOTS:
        _fail(f"unknown robot {args.robot!r}; valid robots: {', '.join(sorted(ROBOTS))}")
    if args.gain not in ("paper", "dare"):
        _fail(f"unknown gain {args.gain!r}; valid: paper, dare")
    if args.w_source not in W_SOURCES:
        _fail(f"unknown --w-source {args.w_source!r}; valid: {', '.join(W_SOURCES)}")
    if not (args.seconds > args.skip_s >= 0 and args.seconds <= MAX_DURATION_S):
        _fail(f"--seconds must exceed --skip-s >= 0 and be at most {MAX_DURATION_S:g} s, "
              f"got {args.seconds} and {args.skip_s}")
    if not (math.isfinite(args.push_n + args.push_ms + args.push_every_s) and args.push_n >= 0 and args.push_ms > 0
            and args.push_every_s > 0):
        _fail("--push-n must be >= 0, --push-ms and --push-every-s > 0, all finite")
    out = Path(args.out)
    check_writable_file(PROG, out, image=True)

    recs, pushes, fell_at = run(args.robot, args.seconds, args.push_n, args.push_ms, args.push_every_s, args.gain,
                                args.controller, args.seed, args.w_source)
    t = np.array([r.time_s for r in recs])
    x_est = np.array([r.x_est_mm for r in recs])
    x_true = np.array([r.x_true_mm for r in recs])
    x_kin = np.array([np.nan if r.x_kin_mm is None else r.x_kin_mm for r in recs])
    m = t >= args.skip_s
    rms_est = float(np.sqrt(np.nanmean((x_est[m] - x_true[m]) ** 2)))
    rms_kin = float(np.sqrt(np.nanmean((x_kin[m] - x_true[m]) ** 2)))
    status = f"fell at {fell_at:.2f} s" if fell_at is not None else "stayed up"
    ctl = "on" if args.controller else "off"
    print(f"{args.robot} gain={args.gain} w={args.w_source} controller={ctl}: {len(recs)} ticks, "
          f"{len(pushes)} prods of {args.push_n} N x {args.push_ms:.0f} ms, {status}; "
          f"RMS(x_est - x_true) = {rms_est:.2f} mm, RMS(x_kin - x_true) = {rms_kin:.2f} mm (t >= {args.skip_s} s)")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, x_true, color="k", lw=1.6, label="true x (MuJoCo CoM - support-foot centre)")
    ax.plot(t, x_est, color="tab:red", lw=1.0, label=f"estimated x (RMS error {rms_est:.1f} mm)")
    ax.plot(t, x_kin, color="tab:blue", lw=0.6, alpha=0.6, label=f"kinematic x observation (RMS {rms_kin:.1f} mm)")
    for p in pushes:
        ax.axvspan(p, p + args.push_ms / 1000.0, color="orange", alpha=0.3)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("x (mm)")
    ax.set_title(f"{args.robot}: estimated vs true x, prodded every {args.push_every_s:g} s ({args.push_n:g} N, "
                 f"{args.push_ms:.0f} ms, orange); gain {args.gain}, w {args.w_source}; {status}", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
