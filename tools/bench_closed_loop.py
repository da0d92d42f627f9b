"""Benchmark: the closed-loop trial's physics steps per second beside bare mj_step, and with rerun logging on.

All are measured in one run on the same robot and scene (the step_obstacle scenario, an 8 mm step by default as in
the README's main command, controller on, seed 0):
  bare, standing  mujoco.mj_step(model, data, nstep=N) from `home` with constant home targets: the cheapest physics
                  (both feet flat, nothing moving) and no Python in the loop
  bare, replay    the closed-loop trial's own physics, replayed: the same initial state, model and sequence of
                  mj_step calls with the same ctrl values, with nothing else in the loop. This is the same physical
                  work as the trial (the replay must end in the trial's final state, or the tool says so), so
                  closed (tick loop) / replay is the cost of the Python robot side alone; the whole-trial
                  ratio also counts the set-up
  wrapper replay  the trial's targets replayed through its Physics wrapper (set_targets_rad, the servo ramp and its
                  mj_step calls), nothing else: what the wrapper adds to the bare replay, and the base the two
                  rows below are measured from
  library floor   the trial replayed through its Physics wrapper (the same targets, servo ramp and mj_step calls)
                  with, at every control tick, only the library calls this observer and filter design makes: the
                  sensor gather, Pinocchio (the observer's two forward kinematics, CoM and its velocity, frame
                  placements and velocity) and filterpy (steady-state predict and update). A practical floor for
                  this design in Python; the tool prints how much time per tick the rest of the tick loop (robot
                  side, fall detector, scenario hooks) takes above it, and how much 0.8x the replay would leave
  robot side      the trial's control loop run again alone on the readings it got (a stand-in for Physics hands
  alone           them out; it must command the same targets, or the tool says so), beside what it costs in the
                  loop (tick loop - wrapper replay, which also holds the fall detector and the scenario's hooks).
                  The same Python costs more between physics steps than back to back, which the tool puts down to
                  mj_step's work displacing its code and data from the CPU caches (it shows this factor for the
                  floor's library calls too: floor - wrapper replay against the same calls back to back)
  closed          sim3d.scenario.run_episode: sensors -> observer (Pinocchio) -> Kalman filter -> policy -> gait IK ->
                  servos at 100 Hz; timed over the whole call (model build and set-up included) and over its tick
                  loop alone
  logged          the same episode with a rerun recording written to a temporary .rrd file
  per stage       where a control tick's time goes (the loop's stages timed one by one in a separate run)

The closed loop stops early if the robot falls, so the speeds are per simulated physics step, not per episode.

    python tools/bench_closed_loop.py --robot nao_like --seconds 8 --repeat 3
"""

from __future__ import annotations

import copy
import tempfile
import time
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

MIN_SECONDS = 0.1  # 10 control ticks: a shorter run leaves nothing to time
TARGET_RATIO = 0.8  # issue 6: closed loop >= 0.8x bare mj_step
LOGGING_TARGET = 1.5  # issue 6: rerun logging costs <= 1.5x


def bare_standing_steps_per_s(robot: str, seconds: float) -> float:
    from sim3d.robot.physics import Physics

    phys = Physics(robot)
    phys.reset("home")
    phys.data.ctrl[:] = phys.model.key(phys.spec.home_keyframe).ctrl
    n = int(round(seconds / phys.model.opt.timestep))
    t0 = time.perf_counter()
    mujoco.mj_step(phys.model, phys.data, nstep=n)
    return n / (time.perf_counter() - t0)


TRIAL_SEED = 0


def _trial(seconds: float, height_mm: float):  # noqa: ANN202
    """The benchmark's trial: (a fresh step_obstacle scenario, the controller choice); seed TRIAL_SEED."""
    from sim3d.scenario import ControllerChoice
    from sim3d.step_obstacle import StepObstacle

    return StepObstacle(height_mm=height_mm, duration_s=seconds), ControllerChoice("on")


def _episode(robot: str, seconds: float, height_mm: float, rrd: Path | None = None):  # noqa: ANN202
    from sim3d import log as slog
    from sim3d.scenario import run_episode

    log = slog.RunLog.open(rrd=rrd) if rrd is not None else None
    scenario, choice = _trial(seconds, height_mm)
    return run_episode(scenario, robot, choice, seed=TRIAL_SEED, log=log)


def closed_steps_per_s(robot: str, seconds: float, height_mm: float,
                       rrd: Path | None = None) -> tuple[float, float, bool]:
    """(steps/s over the whole run_episode call, steps/s over its tick loop, fell)."""
    from sim3d.robot.specs import get_robot

    dt = get_robot(robot).physics_dt_s
    t0 = time.perf_counter()
    res = _episode(robot, seconds, height_mm, rrd)
    wall = time.perf_counter() - t0
    return res.duration_s / dt / wall, res.rtf / dt, res.fell


class StepRecorder:
    """Wraps mujoco.mj_step while one episode runs: the model, a copy of the data at the first call and at the
    end, and every call's (ctrl, nstep); `replay` makes the same calls on a copy of the first and nothing else."""

    def __init__(self) -> None:
        self.model = self.start = self.end = None
        self.calls: list[tuple[np.ndarray, int]] = []
        self._orig = mujoco.mj_step

    def __enter__(self) -> StepRecorder:
        def recording(m, d, nstep=1):  # noqa: ANN001, ANN202
            if self.start is None:
                self.model, self.start, self.end = m, copy.copy(d), d
            self.calls.append((d.ctrl.copy(), nstep))
            self._orig(m, d, nstep=nstep)

        mujoco.mj_step = recording
        return self

    def __exit__(self, *exc: object) -> None:
        mujoco.mj_step = self._orig
        if self.end is not None:  # the trial's final state, kept from whatever later rewinds its data
            self.end = copy.copy(self.end)

    def replay(self) -> tuple[float, bool]:
        """(physics steps/s, whether the replay ended in the recorded final state exactly)."""
        m, d = self.model, copy.copy(self.start)
        step, calls, ctrl_view = self._orig, self.calls, d.ctrl
        t0 = time.perf_counter()
        for ctrl, n in calls:
            ctrl_view[:] = ctrl
            step(m, d, nstep=n)
        wall = time.perf_counter() - t0
        same = bool(np.array_equal(d.qpos, self.end.qpos) and np.array_equal(d.qvel, self.end.qvel))
        return sum(n for _, n in calls) / wall, same


class TargetRecorder:
    """Wraps sim3d.robot.physics.Physics.set_targets_rad while one episode runs: the Physics, a copy of its data at the
    first call (the trial's initial state: targets are set before the first physics step) and every tick's
    targets; `floor` replays them with only the library calls in between."""

    def __init__(self) -> None:
        from sim3d.robot.physics import Physics

        self._cls, self._orig = Physics, Physics.set_targets_rad
        self.phys = self.start = None
        self.targets: list[np.ndarray] = []

    def __enter__(self) -> TargetRecorder:
        def recording(phys, targets):  # noqa: ANN001, ANN202
            if self.phys is None:
                self.phys, self.start = phys, copy.copy(phys.data)
            self.targets.append(np.array(targets, dtype=float))
            self._orig(phys, targets)

        self._cls.set_targets_rad = recording
        return self

    def __exit__(self, *exc: object) -> None:
        self._cls.set_targets_rad = self._orig

    def _replay(self, call) -> tuple[float, bool]:  # noqa: ANN001 (targets -> None, before each tick)
        """(physics steps/s of the trial replayed through its Physics with `call(targets)` before each tick, whether
        it ended in the trial's final state); the trial's data are overwritten in place."""
        if self.phys is None:
            raise RuntimeError("no targets were recorded: run an episode inside the recorder first")
        phys = self.phys
        end_qpos, end_qvel = phys.data.qpos.copy(), phys.data.qvel.copy()
        mujoco.mj_copyData(phys.data, phys.model, self.start)
        t0 = time.perf_counter()
        for targets in self.targets:
            call(targets)
            phys.tick()
        wall = time.perf_counter() - t0
        same = bool(np.array_equal(phys.data.qpos, end_qpos) and np.array_equal(phys.data.qvel, end_qvel))
        return len(self.targets) * phys.spec.control_steps / wall, same

    def wrapper_replay(self) -> tuple[float, bool]:
        """The replay through Physics alone (targets, servo ramp, its mj_step calls): (steps/s, same end state)."""
        if self.phys is None:
            raise RuntimeError("no targets were recorded: run an episode inside the recorder first")
        return self._replay(self.phys.set_targets_rad)

    def floor(self) -> tuple[float, bool, float]:
        """(physics steps/s of the replay with the library calls, whether it ended in the trial's final state, the
        same library calls alone: us per tick with no physics in between, on the final state)."""
        import pinocchio as pin
        from filterpy.kalman import predict_steadystate, update_steadystate

        from sim3d.control.estimator import LipStateEstimator
        from sim3d.control.observe import KinematicObserver, upright_q

        if self.phys is None:
            raise RuntimeError("no targets were recorded: run an episode inside the recorder first")
        phys = self.phys
        kin = KinematicObserver(phys.spec).kin
        m, d = kin.model, kin.data
        foot, other = (kin.frame_id(phys.spec.foot_body(s)) for s in ("l", "r"))
        v = np.zeros(m.nv)
        kf = LipStateEstimator(phys.spec.lip).kf
        u, z = np.zeros((3, 1)), np.zeros((5, 1))
        q = kin.neutral()

        def library_calls(targets: np.ndarray) -> None:
            enc = phys.sensed()[4]
            upright_q(q, enc, kin.actuator_q_idx)  # the loop's own (compiled) q set-up, base upright
            pin.forwardKinematics(m, d, q)  # the foot-flat pitch
            pin.updateFramePlacement(m, d, foot)
            pin.centerOfMass(m, d, q, v, False)  # the CoM, its velocity and the frames' motion
            pin.updateFramePlacement(m, d, foot)  # the two feet's frames
            pin.updateFramePlacement(m, d, other)
            pin.getFrameVelocity(m, d, foot, pin.LOCAL_WORLD_ALIGNED)
            kf.x = predict_steadystate(kf.x, kf.F, u, kf.B)
            kf.x = update_steadystate(kf.x, z, kf.K, kf.H)
            phys.set_targets_rad(targets)

        steps_per_s, same = self._replay(library_calls)
        t0 = time.perf_counter()
        for targets in self.targets:  # the same calls back to back: what they cost without MuJoCo in between
            library_calls(targets)
        alone_us = 1e6 * (time.perf_counter() - t0) / len(self.targets)
        return steps_per_s, same, alone_us


class _RecordedPhysics:
    """Stands in for a trial's Physics under its ControlLoop: hands out the trial's readings one tick at a time
    and keeps the targets it is given (after its set-up the loop reads sensed(), time_s, set_targets_rad and
    tick)."""

    def __init__(self, readings: list[tuple[tuple[np.ndarray, ...], float]]) -> None:
        self._readings, self._k = readings, 0
        self.targets: list[np.ndarray] = []

    def sensed(self) -> tuple[np.ndarray, ...]:
        return self._readings[self._k][0]

    @property
    def time_s(self) -> float:
        return self._readings[self._k][1]

    def set_targets_rad(self, targets: np.ndarray) -> None:
        self.targets.append(np.array(targets, dtype=float))

    def tick(self) -> None:
        self._k += 1


class ReadingsRecorder:
    """Wraps sim3d.robot.physics.Physics.sensed (the control loop's one read per tick; run the episode unlogged, as the
    rerun log reads it again) while one episode runs; `robot_side` runs a fresh control loop of the same trial on
    those readings with no physics in between: the robot side's own cost, without MuJoCo evicting its code and
    data from the CPU caches."""

    def __init__(self) -> None:
        from sim3d.robot.physics import Physics

        self._cls, self._orig = Physics, Physics.sensed
        self.readings: list[tuple[tuple[np.ndarray, ...], float]] = []

    def __enter__(self) -> ReadingsRecorder:
        def recording(phys):  # noqa: ANN001, ANN202
            out = self._orig(phys)  # fresh arrays at every call (views of one copy of the sensor data)
            self.readings.append((out, phys.time_s))
            return out

        self._cls.sensed = recording
        return self

    def __exit__(self, *exc: object) -> None:
        self._cls.sensed = self._orig

    def robot_side(self, robot: str, seconds: float, height_mm: float,
                   targets: list[np.ndarray]) -> tuple[float, bool]:
        """(us per tick of the trial's control loop on the recorded readings alone, whether it commanded exactly
        `targets`, the trial's: a TargetRecorder's of the same episode). The trial must be
        `_episode(robot, seconds, height_mm)`."""
        from sim3d.scenario import make_walker

        if not self.readings:
            raise RuntimeError("no readings were recorded: run an episode inside the recorder first")
        scenario, choice = _trial(seconds, height_mm)
        walker = make_walker(scenario, robot, choice, seed=TRIAL_SEED, record_truth=False)
        stand_in = walker.loop.phys = _RecordedPhysics(self.readings)
        loop, forward = walker.loop, walker.forward_mm_s  # the step scenario's hooks do not change the command
        t0 = time.perf_counter()
        for _ in self.readings:
            loop.tick(forward)
        per_tick_us = 1e6 * (time.perf_counter() - t0) / len(self.readings)
        same = len(stand_in.targets) == len(targets) and all(
            np.array_equal(a, b) for a, b in zip(stand_in.targets, targets, strict=True))
        return per_tick_us, same


def stage_costs_us(robot: str, seconds: float, height_mm: float) -> tuple[Counter, int]:
    """Wall time per control tick (us) of each stage of the loop, from one instrumented episode."""
    import sim3d.control.controller as ctl
    import sim3d.control.estimator as est
    import sim3d.control.gait as gait
    import sim3d.control.observe as obs
    import sim3d.robot.fall as fall
    import sim3d.robot.physics as phys
    import sim3d.robot.sensors as sens
    import sim3d.scenario as scen

    stages = [(phys.Physics, "tick", "physics (servo ramp + mj_step)"), (ctl, "read_sensors", "read sensors"),
              (sens.FsrMonitor, "update", "FSR monitor"), (obs.KinematicObserver, "observe", "observer (Pinocchio)"),
              (ctl.ControlLoop, "foot_cops_centre_mm", "eq 8 CoPs"), (est.LipStateEstimator, "predict", "KF predict"),
              (est.LipStateEstimator, "update", "KF update"), (ctl.SagittalController, "step", "policy + ankle"),
              (gait.Gait, "step_with", "gait (CoP switch, IK)"), (phys.Physics, "set_targets_rad", "set targets"),
              (fall.FallDetector, "update", "fall detector"), (scen.Walker, "tick", "whole tick")]
    spent: Counter = Counter()
    saved = []
    try:
        for owner, name, label in stages:
            f = getattr(owner, name)
            saved.append((owner, name, f))

            def timed(*a, _f=f, _label=label, **k):  # noqa: ANN002, ANN003, ANN202
                t = time.perf_counter()
                try:
                    return _f(*a, **k)
                finally:
                    spent[_label] += time.perf_counter() - t

            setattr(owner, name, timed)
        res = _episode(robot, seconds, height_mm)
    finally:
        for owner, name, f in saved:
            setattr(owner, name, f)
    never = [label for _, _, label in stages if label not in spent]
    if never:  # the loop no longer calls what the list names: the breakdown would silently leave it out
        raise RuntimeError(f"stage(s) never called in the loop: {', '.join(never)}; update stage_costs_us")
    from sim3d.robot.specs import get_robot

    ticks = int(round(res.duration_s / get_robot(robot).control_dt_s))
    return Counter({k: 1e6 * v / ticks for k, v in spent.items()}), ticks


def _parse(argv: list[str] | None):  # noqa: ANN202 (argparse.Namespace)
    """The flags; a bad one ends with one line on stderr and SystemExit(2) (sim3d.cli.fail)."""
    import argparse

    from sim3d.cli import OneLineErrorParser, fail, positive_int
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import MAX_DURATION_S, UserError
    from sim3d.step_obstacle import MAX_HEIGHT_MM, StepObstacle

    prog = "bench_closed_loop"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="nao_like or cycloid_like (default nao_like)")
    ap.add_argument("--seconds", type=float, default=8.0,
                    help=f"simulated seconds per measurement, {MIN_SECONDS:g} to {MAX_DURATION_S:g} (default 8)")
    ap.add_argument("--repeat", type=positive_int, default=3,
                    help="repetitions; the best of each is reported (default 3)")
    ap.add_argument("--height", type=float, default=StepObstacle.height_mm,
                    help=f"step height (mm) of the trial, 0 to {MAX_HEIGHT_MM:g}; 0 = flat ground, a trial that "
                         f"does not fall (default {StepObstacle.height_mm:g})")
    args = ap.parse_args(argv)
    if not MIN_SECONDS <= args.seconds <= MAX_DURATION_S:  # one check, NaN included
        fail(prog, f"--seconds must be in [{MIN_SECONDS:g}, {MAX_DURATION_S:g}], got {args.seconds:g}")
    if args.robot not in ROBOTS:
        fail(prog, f"unknown robot {args.robot!r}; valid: {', '.join(ROBOTS)}")
    try:  # the scenario's own limit on the height
        StepObstacle(height_mm=args.height, duration_s=args.seconds).validate()
    except UserError as err:
        fail(prog, str(err))
    return args


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parse(argv)
    except SystemExit as done:  # --help, or bad flags (already reported): the status for callers of main()
        return int(done.code or 0)
    from sim3d.robot.specs import get_robot

    spec, h = get_robot(args.robot), args.height
    dt = spec.physics_dt_s
    _episode(args.robot, MIN_SECONDS, h)  # warm-up: numba kernels, imports
    standing, replay, wrapper, floor, closed, loop, logged, library_alone, side = [], [], [], [], [], [], [], [], []
    same = True
    with StepRecorder() as rec, TargetRecorder() as targets, ReadingsRecorder() as readings:
        _episode(args.robot, args.seconds, h)  # the trial recorded once (it is seeded); each repeat replays it
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            standing.append(bare_standing_steps_per_s(args.robot, args.seconds))
            c, lp, fell = closed_steps_per_s(args.robot, args.seconds, h)
            closed.append(c)
            loop.append(lp)
            r, ok = rec.replay()
            replay.append(r)
            side.append(readings.robot_side(args.robot, args.seconds, h, targets.targets))
            f, ok_floor, alone_us = targets.floor()
            floor.append(f)
            library_alone.append(alone_us)
            w, ok_wrapper = targets.wrapper_replay()
            wrapper.append(w)
            same = same and ok and ok_floor and ok_wrapper
            lg, _, _ = closed_steps_per_s(args.robot, args.seconds, h, Path(tmp) / f"bench{i}.rrd")
            logged.append(lg)
    side_us, side_same = min(us for us, _ in side), all(ok for _, ok in side)
    stages, ticks = stage_costs_us(args.robot, args.seconds, h)
    b, rp, wr, fl = max(standing), max(replay), max(wrapper), max(floor)
    c, lp, lg = max(closed), max(loop), max(logged)
    print(f"robot {args.robot}, {h:g} mm step, {args.seconds:g} s per run ({ticks} ticks, episode "
          f"{'fell' if fell else 'survived'}), best of {args.repeat}; physics steps/s (real-time factor)")
    print(f"  bare mj_step, standing        {b:8.0f}  ({b * dt:5.1f})")
    print(f"  bare mj_step, trial replayed  {rp:8.0f}  ({rp * dt:5.1f})"
          f"{'' if same else '  WARNING: a replay did not end in the trial state'}")
    print(f"  replayed through Physics      {wr:8.0f}  ({wr * dt:5.1f})  the same targets through the wrapper "
          "(servo ramp, its mj_step calls), nothing else")
    print(f"  library floor                 {fl:8.0f}  ({fl * dt:5.1f})  replayed through Physics + only the "
          "sensor gather, Pinocchio and filterpy calls")
    print(f"  closed loop, whole trial      {c:8.0f}  ({c * dt:5.1f})")
    print(f"  closed loop, tick loop only   {lp:8.0f}  ({lp * dt:5.1f})")
    print(f"  closed loop + rerun           {lg:8.0f}  ({lg * dt:5.1f})")
    print(f"  closed / bare replay = {c / rp:.3f} whole trial, {lp / rp:.3f} tick loop only "
          f"(target >= {TARGET_RATIO}: {'met' if lp / rp >= TARGET_RATIO else 'not met'} over the tick loop, "
          f"{'met' if c / rp >= TARGET_RATIO else 'not met'} over the whole trial);"
          f"  closed / bare standing = {c / b:.2f}")
    met = "met" if c / lg <= LOGGING_TARGET else "not met"
    print(f"  logging cost = {c / lg:.3f}x  (target <= {LOGGING_TARGET}x: {met})")
    tick_us = {k: 1e6 * spec.control_steps / v for k, v in (("replay", rp), ("wrapper", wr), ("floor", fl),
                                                             ("loop", lp))}
    budget = tick_us["replay"] / TARGET_RATIO - tick_us["floor"]
    print(f"  per {1000 * spec.control_dt_s:g} ms tick: replay {tick_us['replay']:.0f} us, "
          f"floor {tick_us['floor']:.0f} us (ceiling "
          f"{fl / rp:.2f}x the replay), tick loop {tick_us['loop']:.0f} us: the rest of the loop takes "
          f"{tick_us['loop'] - tick_us['floor']:.0f} us; {TARGET_RATIO}x the replay (tick loop) leaves it "
          f"{budget:.0f} us")
    lib_in_loop = tick_us["floor"] - tick_us["wrapper"]
    side_in_loop = tick_us["loop"] - tick_us["wrapper"]
    print(f"  the wrapper (servo ramp, Python mj_step calls) adds {tick_us['wrapper'] - tick_us['replay']:.0f} us per "
          "tick to the replay")
    print(f"  out of the CPU caches: the library calls take {min(library_alone):.0f} us per tick back to back, "
          f"{lib_in_loop:.0f} us between the physics steps (floor - wrapper replay, "
          f"{lib_in_loop / min(library_alone):.1f}x)")
    print(f"  robot side alone: the control loop on the trial's recorded readings takes {side_us:.0f} us per tick"
          f"{'' if side_same else ' (WARNING: it did not command the trial targets)'}, {side_in_loop:.0f} us in the "
          f"loop (tick loop - wrapper replay, also the fall detector and scenario hooks, "
          f"{side_in_loop / side_us:.1f}x); {TARGET_RATIO}x the replay leaves the wrapper and it "
          f"{tick_us['replay'] * (1 / TARGET_RATIO - 1):.0f} us in the loop")
    total = stages.pop("whole tick")
    print(f"  one control tick: {total:.0f} us, of which (single instrumented run)")
    for label, us in stages.most_common():
        print(f"    {label:32s} {us:6.1f} us  {100 * us / total:4.1f} %")
    rest = total - sum(stages.values())
    print(f"    {'the rest (loop glue, records)':32s} {rest:6.1f} us  {100 * rest / total:4.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
