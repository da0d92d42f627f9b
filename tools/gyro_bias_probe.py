"""Why a gyro pitch-rate bias topples the open-loop walk: the observer's torso pitch and x against MuJoCo's truth,
with counterfactuals that take the estimate out of the walk one use at a time.

    python -m tools.gyro_bias_probe --bias 10 --seed 0 --seconds 20

The open-loop walk (`--controller off`) still reads the estimate in two places (sim3d.control.controller.ControlLoop):
the swing foot is placed in the ground frame of the observer's torso pitch (swing_frame "ground", issue 20) and its
target w = x / 1.2 takes the estimated x (w_rule_x "estimate"). Per variant the run prints when it fell (or not),
the mean and standard deviation of the observer's pitch minus the true torso pitch (deg, after the first second),
the mean x_est - x_true (mm) and the fraction of ticks on which the observer's foot-tilt gate held (the foot-flat
pitch disagreed beyond the gate: the pitch then follows the gyro alone, less the bias it has estimated, for up to
2 s, after which the pull toward the flat support foot resumes while the count goes on; before commit 66d8eda it
followed the accelerometer filter; sim3d.control.observe.pitch_update). Nao-like, flat ground,
100 mm/s forward; ground truth is read for this report only.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from sim3d.cli import OneLineErrorParser, fail, nonnegative_int, positive_float

PROG = "gyro_bias_probe"
VARIANTS = (("ground", "estimate"), ("torso", "estimate"), ("ground", "gait"), ("torso", "gait"))
SETTLE_TICKS = 100  # the first second (start-up) is left out of the statistics


def run(bias_deg_s: float, seed: int, seconds: float, swing_frame: str, w_rule_x: str) -> dict:
    from sim3d.robot.faults import Faults
    from sim3d.scenario import ControllerChoice, Scenario, make_walker

    scenario = Scenario(duration_s=seconds)
    walker = make_walker(scenario, "nao_like", ControllerChoice("off"), seed=seed,
                         faults=Faults(imu_bias_deg_s=bias_deg_s))
    walker.loop.swing_frame, walker.loop.w_rule_x = swing_frame, w_rule_x
    pitch_err_rad, x_err_mm, gated = [], [], 0
    fell, k = False, 0
    for k in range(int(round(seconds / walker.spec.control_dt_s))):
        scenario.before_tick(walker, k)
        fell = walker.tick()
        _, pitch_true_rad, _ = walker.phys.truth.torso_rpy_rad()
        obs = walker.loop.obs
        pitch_err_rad.append(obs.pitch_rad - pitch_true_rad)
        gated += obs.support_foot_tilted
        if walker.last.x_true_mm is not None:
            x_err_mm.append(walker.last.x_est_mm - walker.last.x_true_mm)
        if fell or scenario.after_tick(walker, k):
            break
    e_deg = np.degrees(np.asarray(pitch_err_rad[SETTLE_TICKS:] or [math.nan]))
    return {"swing_frame": swing_frame, "w_rule_x": w_rule_x,
            "fell_at_s": round((k + 1) * walker.spec.control_dt_s, 2) if fell else None,
            "pitch_err_mean_deg": round(float(e_deg.mean()), 2), "pitch_err_sd_deg": round(float(e_deg.std()), 2),
            "x_err_mean_mm": round(float(np.mean(x_err_mm[SETTLE_TICKS:] or [math.nan])), 1),
            "gate_frac": round(gated / (k + 1), 2)}


def main(argv: list[str] | None = None) -> int:
    from sim3d.robot.faults import MAX_IMU_BIAS_DEG_S

    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bias", type=float, default=10.0, help="gyro pitch-rate bias, deg/s (default 10)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="episode seed (default 0)")
    ap.add_argument("--seconds", type=positive_float, default=20.0, help="simulated seconds (default 20)")
    args = ap.parse_args(argv)
    if not abs(args.bias) <= MAX_IMU_BIAS_DEG_S:
        fail(PROG, f"--bias must be within +-{MAX_IMU_BIAS_DEG_S:g} deg/s, got {args.bias:g}")
    print(f"{PROG}: nao_like, off, flat, gyro bias {args.bias:g} deg/s, seed {args.seed}, {args.seconds:g} s")
    for swing_frame, w_rule_x in VARIANTS:
        print(run(args.bias, args.seed, args.seconds, swing_frame, w_rule_x), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
