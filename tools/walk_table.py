"""Issue 4 acceptance table: the open loop on flat ground from N seeds, and the step height that topples it.

    python -m tools.walk_table                       # 20 seeds: mark time 60 s, forward/backward/reverse 30 s
    python -m tools.walk_table --seeds 3 --mark-seconds 10 --walk-seconds 10 --robots nao_like
    python -m tools.walk_table --steps-only --step-heights 1,2,3,4,5,6 --step-seeds 10
    python -m tools.walk_table --seeds 3 --mark-seconds 10 --walk-seconds 10 --no-steps --gait sway_gain=1
    python -m tools.walk_table --cycle-factors 0.7,0.85,1,1.15,1.3      # sensitivity to the walk cycle T
    python -m tools.walk_table --calibrate             # measure the speed scales of sim3d.control.gait.GAIT_PRESETS
    python -m tools.walk_table --speed-table 50,100    # speed reached vs commanded, +-50 and +-100 mm/s

Every walk is sim3d.walk_check.run_walk: the gait inside the open loop the scenarios run with the controller off
(sim3d.control.controller.open_loop), so the speeds here and the scales --calibrate measures are the scenarios'.
For every robot and mode it prints: falls / runs, torso-height variation (peak to peak, mean over seeds, and the
worst seed), step period (mean and sd between CoP-crossing support switches), forward speed reached (CoM, mean and
range over seeds), the largest torso tilt, switches forced by the timeout, and the real-time factor (simulated /
wall-clock seconds, one core). Then, for each step height, how many walks into the step toppled, and the lowest
height that toppled at least one (and at least half) of them. With --cycle-factors, instead: 3 seeds x 10 s of
mark time / forward / backward at T = factor x the LIP-scaled cycle (sim3d.control.gait.lip_cycle_s). --gait NAME=VALUE
overrides any sim3d.control.gait.GaitParams field in every run. Runs one simulation at a time.

Speed calibration (Walk2014 5.4 item 1.6; sim3d.walk_check.calibrate_speed): --calibrate walks 3 seeds x 10 s
forward and backward at --speed with both scales 1, sets each scale to command / achieved, measures again and takes
secant steps until both directions are within 5 % (at most 6 rounds; a direction that fell goes half-way back),
and prints every round and the scales to put into GAIT_PRESETS. --speed-table S1,S2,... prints the speed reached
(3 seeds x 10 s, CoM over the second half) at
+-each speed with the presets' scales (add --gait speed_scale_forward=1 --gait speed_scale_backward=1 for none).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from tqdm import tqdm

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S
from sim3d.cli import OneLineErrorParser, positive_float, positive_int
from sim3d.control.gait import GaitParams, lip_cycle_s, make_gait
from sim3d.robot.physics import Physics
from sim3d.robot.specs import ROBOTS
from sim3d.scenario import MAX_DURATION_S, MAX_SPEED_MM_S
from sim3d.walk_check import (
    CALIBRATION_SECONDS,
    CALIBRATION_SEEDS,
    CALIBRATION_TOLERANCE,
    MODES,
    SETTLE_S,
    WalkResult,
    calibrate_speed,
    run_step,
    run_walk,
)


def _heights(text: str) -> list[float]:
    try:
        hs = [float(h) for h in text.split(",") if h.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated positive numbers, got {text!r}") from None
    if not hs or any(not (math.isfinite(h) and h > 0) for h in hs):
        raise argparse.ArgumentTypeError(f"expected comma-separated positive numbers, got {text!r}")
    return sorted(hs)


def _agg(fn, values) -> float:  # noqa: ANN001
    """fn over the finite values; nan (and no numpy warning) if there are none."""
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    return float(fn(a)) if a.size else math.nan


_GAIT_FIELDS = tuple(GaitParams.__dataclass_fields__)


def _override(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or name not in _GAIT_FIELDS:
        raise argparse.ArgumentTypeError(f"--gait wants NAME=VALUE with NAME one of {', '.join(_GAIT_FIELDS)}; "
                                         f"got {text!r}")
    try:
        v = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--gait {name}: not a number: {value!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"--gait {name}: must be finite, got {value!r}")
    return name, v


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = OneLineErrorParser(prog="walk_table", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robots", default="nao_like,cycloid_like",
                   help=f"comma-separated robots (valid: {', '.join(sorted(ROBOTS))})")
    p.add_argument("--seeds", type=positive_int, default=20, help="seeds per robot and mode (default 20)")
    p.add_argument("--mark-seconds", type=positive_float, default=60.0, help="mark-time run length, s (60)")
    p.add_argument("--walk-seconds", type=positive_float, default=30.0,
                   help="forward / backward / reverse run length, s (30)")
    p.add_argument("--speed", type=positive_float, default=DEFAULT_WALK_SPEED_MM_S,
                   help=f"walk speed, mm/s (default {DEFAULT_WALK_SPEED_MM_S:g}, lipctl.mdp)")
    p.add_argument("--step-heights", type=_heights, default=_heights("1,2,3,4,5,6,8,10"),
                   help="step heights to walk into, mm, comma-separated (default 1,2,3,4,5,6,8,10)")
    p.add_argument("--step-seeds", type=positive_int, default=10, help="walks per step height (default 10)")
    p.add_argument("--no-steps", action="store_true", help="skip the step-height sweep")
    p.add_argument("--steps-only", action="store_true", help="only the step-height sweep")
    p.add_argument("--gait", type=_override, action="append", default=[], metavar="NAME=VALUE",
                   help="override a GaitParams field in every run (repeatable), e.g. sway_gain=1")
    p.add_argument("--cycle-factors", type=_heights, default=None, metavar="F1,F2,...",
                   help="print only the T-sensitivity table at these multiples of the LIP-scaled cycle")
    p.add_argument("--calibrate", action="store_true",
                   help="measure the speed scales (speed_scale_forward / _backward) at --speed and print them")
    p.add_argument("--speed-table", type=_heights, default=None, metavar="S1,S2,...",
                   help="print only the speed reached at +- these commanded speeds (mm/s)")
    a = p.parse_args(argv)
    a.robot_list = [r.strip() for r in a.robots.split(",") if r.strip()]
    bad = [r for r in a.robot_list if r not in ROBOTS]
    if bad or not a.robot_list:
        p.error(f"unknown robot(s) {', '.join(bad) or '(none)'}; valid: {', '.join(sorted(ROBOTS))}")
    for name in ("mark_seconds", "walk_seconds"):
        if not SETTLE_S < getattr(a, name) <= MAX_DURATION_S:
            p.error(f"--{name.replace('_', '-')} must exceed the {SETTLE_S:g} s settling time and be at most "
                    f"{MAX_DURATION_S:g} s")
    for v in [a.speed, *(a.speed_table or ())]:
        if v > MAX_SPEED_MM_S:
            p.error(f"--speed / --speed-table: at most {MAX_SPEED_MM_S:g} mm/s (the policies' x-dot grid), got {v:g}")
    if a.no_steps and a.steps_only:
        p.error("--no-steps and --steps-only exclude each other")
    modes = [flag for flag, on in (("--calibrate", a.calibrate), ("--speed-table", a.speed_table is not None),
                                   ("--cycle-factors", a.cycle_factors is not None)) if on]
    if len(modes) > 1:
        p.error(f"{' and '.join(modes)} each print their own table: give one")
    from sim3d.step_obstacle import MAX_HEIGHT_MM

    if max(a.step_heights) > MAX_HEIGHT_MM:
        p.error(f"--step-heights: at most {MAX_HEIGHT_MM:g} mm, got {max(a.step_heights):g}")
    if a.calibrate and any(name.startswith("speed_scale_") for name, _ in a.gait):
        p.error("--calibrate measures speed_scale_forward / _backward from 1: a --gait speed_scale_* would be ignored")
    for r in a.robot_list if a.gait else ():  # GaitParams' own checks, before any run starts
        try:
            make_gait(Physics(r), **dict(a.gait))
        except ValueError as err:
            p.error(f"--gait on {r}: {err}")
    return a


def flat_table(robots: list[str], seeds: int, mark_s: float, walk_s: float, speed: float,
               gait: dict[str, float]) -> list[str]:
    jobs = [(r, m, s) for r in robots for m in MODES for s in range(seeds)]
    results: dict[tuple[str, str], list[WalkResult]] = {}
    for r, m, s in tqdm(jobs, desc="flat-ground walks", file=sys.stderr):
        secs = mark_s if m == "mark" else walk_s
        results.setdefault((r, m), []).append(run_walk(r, m, secs, s, speed_mm_s=speed, **gait))
    lines = [
        f"Open loop on flat ground, {seeds} seeds, speed {speed:g} mm/s; mark time {mark_s:g} s, walks {walk_s:g} s"
        + (f"; gait overrides {gait}" if gait else ""),
        f"{'robot':13s} {'mode':9s} {'falls':>6s} {'dz mean/max mm':>15s} {'step s (sd)':>14s} {'Ts nom':>7s} "
        f"{'speed mm/s (min..max)':>24s} {'tilt max':>9s} {'timeouts':>8s} {'RTF':>5s}",
    ]
    for r in robots:
        ts = make_gait(Physics(r), **gait).p.step_s
        for m in MODES:
            rs = results[(r, m)]
            dz = [x.torso_z_range_mm for x in rs]
            v = [x.speed_mm_s for x in rs]
            lines.append(
                f"{r:13s} {m:9s} {sum(x.fell for x in rs):>3d}/{len(rs):<2d} "
                f"{_agg(np.mean, dz):7.1f}/{_agg(np.max, dz):<7.1f} "
                f"{_agg(np.mean, [x.step_period_s for x in rs]):7.3f} "
                f"({_agg(np.mean, [x.step_period_sd_s for x in rs]):.3f})"
                f" {ts:7.3f} {_agg(np.mean, v):8.1f} ({_agg(np.min, v):6.1f}..{_agg(np.max, v):6.1f}) "
                f"{max(x.max_tilt_deg for x in rs):8.1f}° {sum(x.timeouts for x in rs):>8d} "
                f"{np.mean([x.rtf for x in rs]):5.1f}")
            for x in rs:
                if x.fell:
                    lines.append(f"    seed {x.seed}: fell at {x.fall.time_s:.2f} s ({x.fall.reason})")
    lines.append("mode 'reverse': forward, reversed mid-stride after half the run; its speed is measured after "
                 "the reversal (from +1 s)")
    return lines


def step_table(robots: list[str], heights: list[float], seeds: int, speed: float,
               gait: dict[str, float]) -> list[str]:
    jobs = [(r, h, s) for r in robots for h in heights for s in range(seeds)]
    falls: dict[tuple[str, float], list[bool]] = {}
    dirs: dict[tuple[str, float], list[str]] = {}
    for r, h, s in tqdm(jobs, desc="step walks", file=sys.stderr):
        res = run_step(r, h, s, speed_mm_s=speed, **gait)
        falls.setdefault((r, h), []).append(res.fell)
        if res.fell:
            dirs.setdefault((r, h), []).append(res.fall.direction[0].upper())
    lines = [f"Open loop, walking forward at {speed:g} mm/s onto a step (edge 0.15-0.20 m ahead, seeded), "
             f"{seeds} walks per height: falls / walks"]
    lines.append(f"{'robot':13s} " + " ".join(f"{h:>5g}mm" for h in heights) + "   lowest toppling (any / >= half)")
    for r in robots:
        row = [sum(falls[(r, h)]) for h in heights]
        any_h = next((h for h, f in zip(heights, row, strict=True) if f > 0), None)
        half_h = next((h for h, f in zip(heights, row, strict=True) if f >= 0.5 * seeds), None)
        lines.append(f"{r:13s} " + " ".join(f"{f:>4d}/{seeds:<2d}"[:7].rjust(7) for f in row)
                     + f"   {any_h if any_h is not None else '-'} / {half_h if half_h is not None else '-'} mm")
    for r in robots:
        lines.append(f"{r:13s} fall directions (F/B forward/backward, L/R sideways): " + ", ".join(
            f"{h:g}mm " + "".join(sorted(dirs.get((r, h), []))) for h in heights if dirs.get((r, h))))
    lines.append("(a step higher than the foot lift blocks the swing foot instead: the robot then marks time "
                 "against it)")
    return lines


def cycle_table(robots: list[str], factors: list[float], speed: float, gait: dict[str, float]) -> list[str]:
    seeds, secs, modes = 3, 10.0, ("mark", "forward", "backward")
    jobs = [(r, f, m, s) for r in robots for f in factors for m in modes for s in range(seeds)]
    res: dict[tuple[str, float, str], list[WalkResult]] = {}
    for r, f, m, s in tqdm(jobs, desc="cycle sweep", file=sys.stderr):
        t = f * lip_cycle_s(ROBOTS[r].home_com_height_m)
        res.setdefault((r, f, m), []).append(run_walk(r, m, secs, s, speed_mm_s=speed, **{**gait, "cycle_s": t}))
    lines = [f"Sensitivity to the walk cycle T ({seeds} seeds x {secs:g} s, {speed:g} mm/s; T_LIP from the model's "
             "home CoM height): falls, speed reached mm/s, largest tilt deg, mean step s",
             f"{'robot':13s} {'T/T_LIP':>7s} {'T s':>6s}   " + "   ".join(f"{m:^28s}" for m in modes)]
    for r in robots:
        for f in factors:
            t = f * lip_cycle_s(ROBOTS[r].home_com_height_m)
            cells = []
            for m in modes:
                rs = res[(r, f, m)]
                cells.append(f"{sum(x.fell for x in rs)}/{seeds} {_agg(np.mean, [x.speed_mm_s for x in rs]):6.1f} "
                             f"{max(x.max_tilt_deg for x in rs):4.1f}° "
                             f"{_agg(np.mean, [x.step_period_s for x in rs]):.3f}")
            lines.append(f"{r:13s} {f:7.2f} {t:6.3f}   " + "   ".join(f"{c:^28s}" for c in cells))
    return lines


def calibration_table(robots: list[str], speed: float, gait: dict[str, float]) -> list[str]:
    bar = tqdm(desc="speed calibration", file=sys.stderr, unit="walk")
    cals = [calibrate_speed(r, speed_mm_s=speed, on_run=bar.update, **gait) for r in robots]
    bar.close()
    lines = [f"Speed calibration at +-{speed:g} mm/s ({len(CALIBRATION_SEEDS)} seeds x {CALIBRATION_SECONDS:g} s "
             "per direction and round; speed = mean CoM speed over the second half)"
             + (f"; gait overrides {gait}" if gait else ""),
             f"{'robot':13s} {'round':>5s} {'scale fwd':>9s} {'reached':>8s} {'scale bwd':>9s} {'reached':>8s} "
             f"{'falls':>5s}"]
    for c in cals:
        for i, rd in enumerate(c.rounds):
            lines.append(f"{c.robot:13s} {i:5d} {rd.scale_forward:9.3f} {rd.speed_forward_mm_s:8.1f} "
                         f"{rd.scale_backward:9.3f} {rd.speed_backward_mm_s:8.1f} {rd.falls:5d}")
    missed = f"   (NOT within {100 * CALIBRATION_TOLERANCE:g} % after the last round)"
    for c in cals:
        lines.append(f"{c.robot}: speed_scale_forward={c.scale_forward:.3f}, speed_scale_backward="
                     f"{c.scale_backward:.3f}" + ("" if c.converged else missed))
    return lines


def speed_table(robots: list[str], speeds: list[float], gait: dict[str, float],
                seeds: tuple[int, ...] = CALIBRATION_SEEDS, seconds: float = CALIBRATION_SECONDS) -> list[str]:
    """Speed reached at +-each commanded speed, `seeds` x `seconds` per robot, speed and direction (the CLI uses
    the calibration's seeds and length)."""
    jobs = [(r, v, m, s) for r in robots for v in speeds for m in ("forward", "backward") for s in seeds]
    res: dict[tuple[str, float, str], list[WalkResult]] = {}
    for r, v, m, s in tqdm(jobs, desc="speed tracking", file=sys.stderr):
        res.setdefault((r, v, m), []).append(run_walk(r, m, seconds, s, speed_mm_s=v, **gait))
    lines = [f"Speed reached vs commanded ({len(seeds)} seeds x {seconds:g} s, CoM over the "
             "second half)" + (f"; gait overrides {gait}" if gait else ""),
             f"{'robot':13s} {'scale f/b':>11s} {'command':>8s} {'reached (min..max)':>26s} {'ratio':>6s} "
             f"{'falls':>5s}"]
    for r in robots:
        p = make_gait(Physics(r), **gait).p
        for v in speeds:
            for m, sign in (("forward", 1.0), ("backward", -1.0)):
                rs = res[(r, v, m)]
                vs = [x.speed_mm_s for x in rs]
                mean = _agg(np.mean, vs)
                lines.append(f"{r:13s} {p.speed_scale_forward:5.3f}/{p.speed_scale_backward:5.3f} {sign * v:8.0f} "
                             f"{mean:8.1f} ({_agg(np.min, vs):6.1f}..{_agg(np.max, vs):6.1f})   "
                             f"{mean / (sign * v):6.3f} {sum(x.fell for x in rs):5d}")
    return lines


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    gait = dict(a.gait)
    if a.calibrate:
        print("\n".join(calibration_table(a.robot_list, a.speed, gait)))
        return 0
    if a.speed_table is not None:
        print("\n".join(speed_table(a.robot_list, a.speed_table, gait)))
        return 0
    if a.cycle_factors is not None:
        print("\n".join(cycle_table(a.robot_list, a.cycle_factors, a.speed, gait)))
        return 0
    out: list[str] = []
    if not a.steps_only:
        out += flat_table(a.robot_list, a.seeds, a.mark_seconds, a.walk_seconds, a.speed, gait)
    if not a.no_steps:
        out += [""] + step_table(a.robot_list, a.step_heights, a.step_seeds, a.speed, gait)
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
