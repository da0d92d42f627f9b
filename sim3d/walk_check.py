"""Open-loop walk episodes for the gait's acceptance (issue 4): mark time, forward, backward, mid-stride reversal.

`run_walk(robot, mode, seconds, seed)` resets the robot to `home` with a small seeded random perturbation, runs the
gait in the open loop every scenario runs with the controller off (sim3d.control.controller.open_loop: no ankle
control, the swing foot landing at the estimated x + w) through the physics wrapper at 100 Hz, referees it with
sim3d.robot.fall, and returns a `WalkResult`: the fall (if any), torso-height variation, step period, forward speed
reached, torso tilt, real-time factor. The loop reads only the sensors (sim3d.robot.sensors.read_sensors); the
metrics read the ground truth.

Modes (speed = `speed_mm_s`, default lipctl.mdp.DEFAULT_WALK_SPEED_MM_S = 100 mm/s):
  mark      0 mm/s for the whole run
  forward   +speed;  backward  -speed
  reverse   +speed for the first half, then -speed, commanded at the first tick after half-time at which the swing
            foot is half-way through its swing (mid-stride); the speed is then measured after the reversal.

`calibrate_speed(robot)` measures the gait's speed scales (GaitParams.speed_scale_forward / _backward, Walk2014 5.4
item 1.6) from such walks; tools/walk_table.py --calibrate prints it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S
from sim3d.control.controller import open_loop
from sim3d.control.gait import WalkCommand, make_gait
from sim3d.robot.fall import Fall, FallDetector
from sim3d.robot.physics import PERTURB_QPOS_RAD, PERTURB_QVEL, Box, Physics, platform_length_m, step_box
from sim3d.robot.sensors import read_sensors
from sim3d.robot.specs import G_M_S2

MODES: tuple[str, ...] = ("mark", "forward", "backward", "reverse")
SETTLE_S = 1.0  # metrics start after the gait's start ramp


@dataclass(frozen=True)
class WalkResult:
    robot: str
    mode: str
    seed: int
    seconds: float  # simulated (less than asked if it fell)
    fall: Fall | None
    torso_z_range_mm: float  # max - min of the torso height after SETTLE_S
    torso_z_std_mm: float
    step_period_s: float  # mean time between support switches after SETTLE_S
    step_period_sd_s: float
    speed_mm_s: float  # mean forward speed of the CoM over the measuring window (see mode)
    max_tilt_deg: float
    timeouts: int  # support switches forced by the timeout (no CoP crossing)
    reversal_s: float  # when the reversal was commanded (nan unless mode == 'reverse')
    rtf: float  # simulated seconds per wall-clock second

    @property
    def fell(self) -> bool:
        return self.fall is not None


def run_walk(robot: str, mode: str, seconds: float, seed: int, speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S,
             obstacles: Sequence[Box] = (), gait_only: bool = False, **gait_overrides: float) -> WalkResult:
    """One open-loop walk episode: the gait inside sim3d.control.controller.open_loop, the loop every scenario runs
    with the controller off (its swing foot lands at the estimated x + w in the ground frame). gait_only: the gait
    alone (the plan's x for w, the swing foot placed in the torso frame), as this module walked before
    2026-12-24, when the speed scales were calibrated on it and the scenarios walked 24-48 % slower than commanded
    (tools.scenario_speed)."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; valid modes: {', '.join(MODES)}")
    if not seconds > SETTLE_S:
        raise ValueError(f"seconds must exceed the {SETTLE_S} s settling time, got {seconds}")
    phys = Physics(robot, obstacles=obstacles)
    rng = np.random.default_rng(seed)
    phys.reset("home", rng=rng, perturb_qpos_rad=PERTURB_QPOS_RAD, perturb_qvel=PERTURB_QVEL)
    gait = make_gait(phys, **gait_overrides)
    loop = None if gait_only else open_loop(phys, gait)
    det = FallDetector(phys)
    truth = phys.truth
    speed = {"mark": 0.0, "forward": speed_mm_s, "backward": -speed_mm_s, "reverse": speed_mm_s}[mode]
    n = int(round(seconds / phys.spec.control_dt_s))
    z, tilt, com_x, t_s, switch_t = [], [], [], [], []
    reversal_s = math.nan
    last_switches = 0
    t0 = time.perf_counter()
    for _ in range(n):
        if mode == "reverse" and math.isnan(reversal_s) and phys.time_s >= 0.5 * seconds and gait.in_mid_swing():
            speed, reversal_s = -speed_mm_s, phys.time_s
        if loop is None:
            phys.set_targets_rad(gait.step(read_sensors(phys), WalkCommand(forward_mm_s=speed)))
            phys.tick()
        else:
            loop.tick(speed)
        if gait.state.switches != last_switches:
            switch_t.append(phys.time_s)
            last_switches = gait.state.switches
        t_s.append(phys.time_s)
        fallen = det.update()
        z.append(float(truth.torso_pos_m()[2]))
        tilt.append(det.tilt_deg)
        com_x.append(float(truth.com_m()[0]))
        if fallen:
            break
    wall = time.perf_counter() - t0
    t_arr, z_arr, cx = np.array(t_s), np.array(z), np.array(com_x)
    ok = t_arr >= SETTLE_S
    steps = np.diff([t for t in switch_t if t >= SETTLE_S])
    # speed window: the second half of the run, or from 1 s after the reversal
    start = reversal_s + 1.0 if mode == "reverse" else 0.5 * seconds
    win = t_arr >= start
    if win.sum() >= 2:
        speed_meas = 1000.0 * (cx[win][-1] - cx[win][0]) / (t_arr[win][-1] - t_arr[win][0])
    else:
        speed_meas = math.nan
    return WalkResult(
        robot=robot, mode=mode, seed=seed, seconds=phys.time_s, fall=det.fall,
        torso_z_range_mm=1000.0 * float(np.ptp(z_arr[ok])) if ok.any() else math.nan,
        torso_z_std_mm=1000.0 * float(np.std(z_arr[ok])) if ok.any() else math.nan,
        step_period_s=float(np.mean(steps)) if len(steps) else math.nan,
        step_period_sd_s=float(np.std(steps)) if len(steps) else math.nan,
        speed_mm_s=float(speed_meas), max_tilt_deg=float(max(tilt)), timeouts=gait.state.timeouts,
        reversal_s=reversal_s, rtf=phys.time_s / wall if wall > 0 else math.nan,
    )


def com_height_profile(robot: str, speed_mm_s: float, cycles: float = 3.0, **gait_overrides: float) -> np.ndarray:
    """CoM height above the support sole (m) at every tick of the gait's own targets (kinematics only).

    The gait is driven with ideal sensing (encoders = its targets, the CoP on the support foot until 0.95 of each
    step, then on the other foot), the torso upright and the support sole flat: what the closed-form kinematics
    with a constant hip height do to the CoM height, measured with Pinocchio's whole-body CoM.
    """
    from sim3d.robot.kinematics import Kinematics
    from sim3d.robot.sensors import SensorReadings

    phys = Physics(robot)
    gait = make_gait(phys, **gait_overrides)
    kin = Kinematics(robot)
    out = []
    for _ in range(int(round(cycles * gait.p.cycle_s / phys.spec.control_dt_s))):
        on = gait.support if gait.state.tp_s < 0.95 * gait.p.step_s else gait.swing
        f = {s: np.full(4, 10.0 if s == on else 0.0) for s in ("l", "r")}
        r = SensorReadings(f["l"], f["r"], np.array([0.0, 0.0, G_M_S2]), np.zeros(3), gait.last_targets)
        targets = gait.step(r, WalkCommand(forward_mm_s=speed_mm_s))
        q = kin.q_from_angles(targets)
        out.append(float(kin.com_m(q)[2] - kin.sole_pose(q, gait.support).translation[2]))
    return np.array(out)


def run_step(robot: str, height_mm: float, seed: int, seconds: float = 7.0,
             speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S, edge_min_m: float = 0.15, **gait_overrides: float
             ) -> WalkResult:
    """Walk forward open loop into a step of height_mm, a platform longer and wider than the walk
    (physics.platform_length_m: nothing steps down again); the edge is at edge_min_m + U(0, 0.05) m (seeded), so
    the toe meets it at a random point of the stride. result.fell says if it toppled."""
    rng = np.random.default_rng(10_000 + seed)
    edge = edge_min_m + float(rng.uniform(0.0, 0.05))
    length_m = platform_length_m(1e-3 * speed_mm_s, seconds)
    step = step_box(1e-3 * height_mm, edge, length_m, half_width_m=length_m)
    return run_walk(robot, "forward", seconds, seed, speed_mm_s=speed_mm_s, obstacles=[step], **gait_overrides)


# ----------------------------------------------------------------------------------------------------------------
# Speed calibration (Walk2014 5.4 item 1.6)

CALIBRATION_SEEDS: tuple[int, ...] = (0, 1, 2)
CALIBRATION_SECONDS = 10.0  # per walk; the speed is measured over its second half (run_walk)
CALIBRATION_TOLERANCE = 0.05  # stop when |achieved / commanded - 1| is below this in both directions
CALIBRATION_MAX_ROUNDS = 6  # measurement rounds at most (the first measures the starting scales)


@dataclass(frozen=True)
class CalibrationRound:
    scale_forward: float
    scale_backward: float
    speed_forward_mm_s: float  # mean CoM speed reached over the seeds
    speed_backward_mm_s: float
    falls: int


@dataclass(frozen=True)
class SpeedCalibration:
    robot: str
    rounds: tuple[CalibrationRound, ...]  # in order; the last one's scales are the result
    converged: bool

    @property
    def scale_forward(self) -> float:
        return self.rounds[-1].scale_forward

    @property
    def scale_backward(self) -> float:
        return self.rounds[-1].scale_backward


def _mean_speed(robot: str, mode: str, scales: dict[str, float], speed_mm_s: float, seeds: Sequence[int],
                seconds: float, gait_overrides: dict[str, float], on_run) -> tuple[float, int]:  # noqa: ANN001
    res = []
    for s in seeds:
        res.append(run_walk(robot, mode, seconds, s, speed_mm_s=speed_mm_s, **{**gait_overrides, **scales}))
        if on_run is not None:
            on_run()
    return float(np.mean([r.speed_mm_s for r in res])), sum(r.fell for r in res)


def calibrate_speed(robot: str, speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S,
                    seeds: Sequence[int] = CALIBRATION_SEEDS, seconds: float = CALIBRATION_SECONDS,
                    tolerance: float = CALIBRATION_TOLERANCE,
                    max_rounds: int = CALIBRATION_MAX_ROUNDS, on_run=None,  # noqa: ANN001
                    **gait_overrides: float) -> SpeedCalibration:
    """Measure the speed scales of GaitParams (speed_scale_forward / _backward) for one robot.

    Procedure: walk open loop forward and backward at +-speed_mm_s for `seconds` from each seed with both scales
    1 (uncalibrated; a speed_scale_* in gait_overrides is replaced by the scales being measured), take the mean
    CoM speed reached over the seeds, and set each scale to scale * command / achieved; measure again with the new
    scales and from then on take the secant step through the last two measurements (see _next_scale); stop when
    both directions are within `tolerance` of the command, after at most `max_rounds` measurements (`converged`
    says which). A direction in which a walk fell goes half-way back to its last scale without a fall (the first
    round falling ends the calibration, not converged), and no later step goes back to a scale that fell. on_run()
    is called after every walk (progress). Falls are counted, never hidden: a round with a fall is reported as such;
    when it does not converge, the result is the last round's scales, whatever they did (walk_table says so).
    """
    if not speed_mm_s > 0:
        raise ValueError(f"speed_mm_s must be positive, got {speed_mm_s}")
    scale = {"forward": 1.0, "backward": 1.0}
    seen: dict[str, list[tuple[float, float]]] = {"forward": [], "backward": []}  # (scale, |speed| reached), no fall
    fell_at = {"forward": math.inf, "backward": math.inf}  # the smallest scale that fell so far
    rounds = []
    converged = False
    for _ in range(max_rounds):
        scales = {"speed_scale_forward": scale["forward"], "speed_scale_backward": scale["backward"]}
        vf, ff = _mean_speed(robot, "forward", scales, speed_mm_s, seeds, seconds, gait_overrides, on_run)
        vb, fb = _mean_speed(robot, "backward", scales, speed_mm_s, seeds, seconds, gait_overrides, on_run)
        rounds.append(CalibrationRound(scale["forward"], scale["backward"], vf, vb, ff + fb))
        reached = {"forward": vf, "backward": -vb}
        fell = {"forward": ff > 0, "backward": fb > 0}
        if not any(fell.values()) and all(abs(reached[d] / speed_mm_s - 1.0) <= tolerance for d in reached):
            converged = True
            break
        if not all(fell[d] or reached[d] > 0 for d in reached):  # not walking the commanded way: no ratio
            break
        for d in ("forward", "backward"):
            if fell[d]:  # too far: half-way back to the last scale that did not fall, if there was one
                if not seen[d]:
                    return SpeedCalibration(robot, tuple(rounds), False)
                fell_at[d] = min(fell_at[d], scale[d])
                scale[d] = 0.5 * (scale[d] + seen[d][-1][0])
                continue
            seen[d].append((scale[d], reached[d]))
            if abs(reached[d] / speed_mm_s - 1.0) > tolerance:
                scale[d] = _next_scale(seen[d], speed_mm_s)
                if scale[d] >= fell_at[d]:  # never back to a scale that fell, or beyond it
                    scale[d] = 0.5 * (seen[d][-1][0] + fell_at[d])
    return SpeedCalibration(robot, tuple(rounds), converged)


def _next_scale(seen: list[tuple[float, float]], target_mm_s: float) -> float:
    """The next scale: scale * command / achieved after one measurement; then the secant through the last two
    (the speed reached is not proportional to the scale: the robot drifts forward while marking time and falls
    shorter of its target at larger steps), falling back to the ratio if the two do not rise with the scale.
    Once the target is bracketed (a scale fell short of it, a larger one overshot), the secant through the bracket's
    two ends instead (false position): the speed is not smooth in the scale (Cycloid-like, 3 seeds: 2.339 -> 86.9,
    2.516 -> 110.8, 2.633 -> 108.7 mm/s), so a secant through the last two can leave the bracket."""
    below = [(sc, v) for sc, v in seen if v < target_mm_s]
    above = [(sc, v) for sc, v in seen if v > target_mm_s]
    if below and above:
        (s0, v0), (s1, v1) = max(below), min(above)
        if s0 < s1:
            return s0 + (target_mm_s - v0) * (s1 - s0) / (v1 - v0)
    s1, v1 = seen[-1]
    if len(seen) >= 2:
        s0, v0 = seen[-2]
        if s1 != s0 and (v1 - v0) / (s1 - s0) > 0:
            return s1 + (target_mm_s - v1) * (s1 - s0) / (v1 - v0)
    return s1 * target_mm_s / v1
