"""The x estimate's bias while a support foot stands across a step's edge (issue 18), beside its flat-ground tracking.

Runs the step trials of `python -m sim3d.step_obstacle --height MM` (a platform longer than the walk, the scenario's
seeded edge distance) for --seeds seeds with each controller, and sorts every control tick by what the gait's
support sole touches in MuJoCo's ground truth, at the state the tick's readings were taken from:
    straddle  its collision geom ({l,r}_foot_collision) touches both the floor and the step (across the edge)
    floor     only the floor (before the step)
    step      only the step (on top of it)
    air       neither (the support exchange's last ticks, or a fall)
and prints, per robot, controller and class, the mean and RMS of x_est - x_true (the Kalman estimate against MuJoCo's
CoM minus the support-foot centre), the mean of x_kin - x_true (the kinematic observation the filter corrects
toward) and of xdot_est - xdot_true, the mean of the observer's torso pitch minus the true one (x_kin's error is
that pitch error times the CoM's lever, ~0.26 mm per mrad), the share of ticks its foot-tilt gate held the support
foot as not flat, and the falls; beside the x mean, its 95 % interval from a bootstrap over the seeds (whole
episodes: one episode's ticks are not independent). Ground truth is only read here, after the loop's tick: nothing
of it reaches the robot.

    python tools/edge_bias.py                                   # 20 seeds, on and off, both robots, 2 mm
    python tools/edge_bias.py --robot nao_like --seeds 8 --workers 1
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

CLASSES = ("straddle", "floor", "step", "air")
BOOTSTRAP_SEED = 0  # the seed bootstrap's numpy.random.Generator
BOOTSTRAP_DRAWS = 4000
DEFAULT_SEEDS = 20
DEFAULT_HEIGHT_MM = 2.0


def episode_rows(robot: str, height_mm: float, seed: int, controller: str,
                 noise: bool = False) -> tuple[list[tuple], bool]:
    """One step trial's per-tick rows (class, x_est - x_true mm, x_kin - x_true mm, xdot_est - xdot_true mm/s, the
    observer's torso pitch - the true one mrad, 1 if its foot-tilt gate held the support foot as not flat) and
    whether it fell; noise: with sim3d.scenario.SENSOR_NOISE (the CLIs' --noise)."""
    from sim3d.scenario import SENSOR_NOISE, ControllerChoice, make_walker
    from sim3d.step_obstacle import StepObstacle

    scenario = StepObstacle(height_mm=height_mm)
    scenario.validate()
    walker = make_walker(scenario, robot, ControllerChoice.parse(controller), seed,
                         realism=SENSOR_NOISE if noise else None, record_truth=True)
    m, d = walker.phys.model, walker.phys.data
    floor = m.geom("floor").id
    step = m.geom("step_geom").id if height_mm > 0 else -1
    sole = {s: m.geom(f"{s}_foot_collision").id for s in "lr"}
    rows = []
    for k in range(int(round(scenario.duration_s / walker.spec.control_dt_s))):
        scenario.before_tick(walker, k)
        g = sole[walker.gait.support]  # the support foot the tick's record will name, and the state it reads
        pairs = d.contact.geom[: d.ncon]
        mine = pairs[(pairs[:, 0] == g) | (pairs[:, 1] == g)]
        on_floor, on_step = bool((mine == floor).any()), bool(step >= 0 and (mine == step).any())
        cls = "straddle" if on_floor and on_step else "floor" if on_floor else "step" if on_step else "air"
        true_pitch_rad = float(walker.phys.truth.torso_rpy_rad()[1])  # the state the tick's readings describe
        fallen = walker.tick()
        r = walker.last
        if r.x_true_mm is not None and r.x_kin_mm is not None:
            obs = walker.loop.obs
            rows.append((cls, r.x_est_mm - r.x_true_mm, r.x_kin_mm - r.x_true_mm, r.xdot_est_mm_s - r.xdot_true_mm_s,
                         1e3 * (obs.pitch_rad - true_pitch_rad), float(obs.support_foot_tilted)))
        if scenario.after_tick(walker, k) or fallen:
            break
    return rows, walker.fall.fallen


def _job(args: tuple) -> tuple:
    robot, height_mm, seed, controller, noise = args
    rows, fell = episode_rows(robot, height_mm, seed, controller, noise)
    return robot, controller, seed, rows, fell


def summary(rows: list[tuple]) -> dict[str, dict[str, float]]:
    """Per class: ticks, x error mean / RMS, x_kin error mean, xdot error mean, pitch error mean, the share of ticks
    the observer's foot-tilt gate held the foot as not flat."""
    out = {}
    for cls in CLASSES:
        a = np.array([r[1:] for r in rows if r[0] == cls], dtype=float)
        if len(a):
            out[cls] = {"ticks": len(a), "x_mean_mm": float(a[:, 0].mean()),
                        "x_rms_mm": float(np.sqrt((a[:, 0] ** 2).mean())), "x_kin_mean_mm": float(a[:, 1].mean()),
                        "xdot_mean_mm_s": float(a[:, 2].mean()), "pitch_mean_mrad": float(a[:, 3].mean()),
                        "tilted_frac": float(a[:, 4].mean())}
    return out


def seed_bootstrap_mean(seeds: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """95 % interval of the pooled mean of `values`, resampling whole episodes (their `seeds`) with replacement."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    _, episode = np.unique(seeds, return_inverse=True)
    sums, counts = np.bincount(episode, weights=values), np.bincount(episode)
    pick = rng.integers(0, len(sums), size=(BOOTSTRAP_DRAWS, len(sums)))
    lo, hi = np.percentile(sums[pick].sum(axis=1) / counts[pick].sum(axis=1), [2.5, 97.5])
    return float(lo), float(hi)


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, fail, positive_int, worker_count
    from sim3d.robot.specs import ROBOTS

    prog = "edge_bias"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="both", help=f"{', '.join(ROBOTS)} or both (default both)")
    ap.add_argument("--seeds", type=positive_int, default=DEFAULT_SEEDS, help=f"seeds 0..N-1 (default {DEFAULT_SEEDS})")
    ap.add_argument("--height", type=float, default=DEFAULT_HEIGHT_MM, metavar="MM",
                    help=f"step height, mm (default {DEFAULT_HEIGHT_MM:g}; 0: flat ground)")
    ap.add_argument("--controllers", default="on,off", help="comma-separated --controller values (default on,off)")
    ap.add_argument("--noise", action="store_true", help="sensor noise, IMU bias and latency "
                    "(sim3d.scenario.SENSOR_NOISE, as the scenario CLIs' --noise)")
    ap.add_argument("--workers", type=worker_count, default=1, help="worker processes (default 1)")
    args = ap.parse_args(argv)
    robots = list(ROBOTS) if args.robot == "both" else [args.robot]
    if any(r not in ROBOTS for r in robots):
        fail(prog, f"unknown robot {args.robot!r}; valid: {', '.join(ROBOTS)}, both")
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    from sim3d.scenario import ControllerChoice, UserError
    from sim3d.step_obstacle import StepObstacle

    try:
        StepObstacle(height_mm=args.height).validate()
        for c in controllers:
            ControllerChoice.parse(c)
    except (UserError, ValueError) as err:
        fail(prog, str(err))
    if not controllers:
        fail(prog, "--controllers needs at least one controller")
    from sim3d.experiments.sweep import provenance, provenance_line

    jobs = [(r, args.height, s, c, args.noise) for r in robots for c in controllers for s in range(args.seeds)]
    agg: dict[tuple[str, str], dict] = {}
    with ProcessPoolExecutor(args.workers) as ex:
        for robot, controller, seed, rows, fell in ex.map(_job, jobs):
            a = agg.setdefault((robot, controller), {"falls": 0, "rows": [], "seeds": []})
            a["falls"] += fell
            a["rows"] += rows
            a["seeds"] += [seed] * len(rows)
    p = provenance()
    print("command: python tools/edge_bias.py " + " ".join(sys.argv[1:] if argv is None else argv))
    print(provenance_line(p))
    noise = ", sensor noise" if args.noise else ""
    print(f"{args.height:g} mm step, {args.seeds} seeds{noise}; x_est - x_true while the support sole touches ...")
    print(f"{'robot':13s} {'ctl':4s} {'falls':>5s} {'class':9s} {'ticks':>6s} {'x mean':>7s} "
          f"{'95 % (seeds)':>13s} {'x RMS':>6s} {'x_kin mean':>10s} {'xdot mean':>9s} {'pitch mean':>10s} "
          f"{'tilted':>6s}   (mm, mm/s, mrad, share)")
    for (robot, controller), a in agg.items():
        seeds = np.array(a["seeds"])
        for cls, s in summary(a["rows"]).items():
            mine = np.array([r[0] == cls for r in a["rows"]])
            lo, hi = seed_bootstrap_mean(seeds[mine], np.array([r[1] for r in a["rows"]])[mine])
            print(f"{robot:13s} {controller:4s} {a['falls']:5d} {cls:9s} {s['ticks']:6d} {s['x_mean_mm']:+7.2f} "
                  f"{lo:+6.2f}..{hi:+5.2f} "
                  f"{s['x_rms_mm']:6.2f} {s['x_kin_mean_mm']:+10.2f} {s['xdot_mean_mm_s']:+9.1f} "
                  f"{s['pitch_mean_mrad']:+10.2f} {s['tilted_frac']:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
