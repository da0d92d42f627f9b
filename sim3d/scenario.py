"""Episodes: a closed-loop walker in a scene, driven and judged by a scenario object.

`Walker` assembles the paper's section V pipeline on one robot - physics (with the scenario's obstacles added
to the scene through MjSpec), the Walk2014-style gait, the kinematic observer, the steady-state Kalman filter,
optionally the policy controller (a table or a baseline, sim3d.control.baselines) - and the fall detector that referees
it (ground truth; never fed back).

A `Scenario` owns an episode: what obstacles the scene gets, what happens at every control tick (walk command,
policy goal, external forces), when the episode ends and what it reports: its `outcome` (one of the scenario's
`outcomes`, judged from ground truth: 'fell' whenever the referee saw a fall) and, for a fall, where it happened.
Events worth a look on the rerun timeline (first contact, a fall) are noted on the walker (`Walker.note`).
`run_episode` runs one; the CLIs (`sim3d.step_obstacle`, `sim3d.push`, `sim3d.low_bar`, `sim3d.reverse`) and the
fall-curve sweeps call it.

Randomness: one `numpy.random.Generator` per episode from its seed, split into independent streams for the
initial perturbation, the scenario's own draws (obstacle distance, push phase) and the sensor noise.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS, TABLE_I_GRID
from lipctl.params import LipParams
from sim3d import log as slog
from sim3d.control.baselines import CapturePointPolicy, GyroFeedback
from sim3d.control.controller import ControllerConfig, ControlLoop, SagittalController
from sim3d.control.estimator import LipStateEstimator
from sim3d.control.gait import Gait, make_gait
from sim3d.control.observe import KinematicObserver, true_foot_centre_m, true_w_mm
from sim3d.robot.fall import FallConfig, FallDetector
from sim3d.robot.faults import Faults
from sim3d.robot.physics import PERTURB_QPOS_RAD, PERTURB_QVEL, Box, Physics, any_contact_between
from sim3d.robot.sensors import MIN_CONTACT_FORCE_N, SensorModel, SensorRealism
from sim3d.robot.specs import get_robot

# `--sensor-noise`: one documented set of sensor imperfections (sim3d.robot.sensors.SensorRealism): encoders 1 mrad,
# gyro 0.01 rad/s noise and 0.01 rad/s pitch-rate bias, accelerometer 0.1 m/s^2, FSRs 0.5 N (2 % of the Nao FSR's
# 25 N range), plus one control tick of latency. They are plausible magnitudes for the Nao's sensors, not
# measurements of a particular robot.
SENSOR_NOISE = SensorRealism(fsr_noise_n=0.5, imu_acc_noise_m_s2=0.1, imu_gyro_noise_rad_s=0.01,
                             encoder_noise_rad=0.001, imu_gyro_bias_rad_s=(0.0, 0.01, 0.0), latency_ticks=1)


MAX_DURATION_S = 600.0  # the longest episode a scenario accepts (simulated s)
MIN_DURATION_S = 0.01  # the shortest: one 100 Hz control tick (RobotSpec.control_dt_s, both robots)
MAX_SPEED_MM_S = TABLE_I_GRID.xdot_mm_s.last  # the fastest walk command: the end of the policies' x-dot grid (300)


class UserError(ValueError):
    """A bad scenario input (flag value, file): the CLIs print it as one line and exit 2."""


# ---------------------------------------------------------------------------------------------------------------
# controller selection

CONTROLLER_CHOICES = ("on | off | paper | identified | PATH (a policy .npz from lipctl.train, or the 2011 .rl "
                      "table), each but off also NAME+foot for its ankle + swing-foot placement tables (NAME+rawfoot: "
                      "the same without the mirror where their LIP falls); the baselines "
                      "gyro (Walk2014's gyro feedback), cp-ankle, cp-step (the capture point, "
                      "sim3d.control.baselines); NAME+gyro adds Walk2014's gyro feedback to any of them (e.g. on+gyro)")
# the shipped tables `on` means: trained on the paper's LIP ('paper') or on the LIP identified from the robot
# ('identified', sim3d.identify; lipctl/policies/*_identified.npz)
SHIPPED_LIPS = ("paper", "identified")
FOOT_SUFFIX = "+foot"  # a controller name's suffix for its ankle + swing-foot placement tables
RAW_FOOT_SUFFIX = "+rawfoot"  # ... for them without the mirror fallback (ControllerConfig.mirror_fallback False)
GYRO_SUFFIX = "+gyro"  # ... for Walk2014's gyro feedback on the support ankle (sim3d.control.baselines.GyroFeedback)
GYRO_NAME = "gyro"  # Walk2014's gyro feedback alone, on the open-loop walk
CAPTURE_POINT_NAMES = {"cp-ankle": False, "cp-step": True}  # the capture-point baselines: name -> places the foot
DEFAULT_SHIPPED_LIP = "identified"


@dataclass(frozen=True)
class ControllerChoice:
    """What closes the sagittal loop: nothing ('off'), the shipped tables ('on', trained on the `lip` LIP), the
    tables of a file ('file') or the capture point ('cp', sim3d.control.baselines; foot_placement: cp-step), each with
    or without Walk2014's gyro feedback (`gyro`; 'off' with gyro is the `gyro` baseline). allow_mismatch: run tables
    trained for another walk period or pivot span than the robot's (load_policies refuses them otherwise)."""

    kind: str  # 'off', 'on', 'file' or 'cp'
    path: Path | None = None
    foot_placement: bool = False  # ankle + swing-foot placement tables (policy d) instead of ankle-only
    lip: str = DEFAULT_SHIPPED_LIP  # which shipped set 'on' loads (SHIPPED_LIPS)
    allow_mismatch: bool = False
    gyro: bool = False  # Walk2014's gyro feedback on the support ankle (sim3d.control.baselines.GyroFeedback)
    # with foot_placement: the swing foot follows the mirror where the table's LIP falls (lipctl.fallback); False:
    # the table's d everywhere (RAW_FOOT_SUFFIX)
    mirror_fallback: bool = True

    @property
    def label(self) -> str:
        if self.kind == "off":
            return GYRO_NAME if self.gyro else "off"
        if self.kind == "cp":
            base = next(name for name, foot in CAPTURE_POINT_NAMES.items() if foot == self.foot_placement)
        else:
            if self.kind == "file":
                base = f"file:{self.path.name}"
            elif self.lip != DEFAULT_SHIPPED_LIP:
                base = self.lip
            else:
                base = self.kind
            if self.foot_placement:
                base += FOOT_SUFFIX if self.mirror_fallback else RAW_FOOT_SUFFIX
        return base + (GYRO_SUFFIX if self.gyro else "")

    @property
    def closed_loop(self) -> bool:
        """Any feedback at all (a sagittal policy or the gyro)."""
        return self.kind != "off" or self.gyro

    @staticmethod
    def parse(text: str, foot_placement: bool = False, allow_mismatch: bool = False) -> ControllerChoice:
        """A --controller value; a name ending in '+foot' (on+foot, paper+foot, identified+foot, PATH+foot) asks for
        the ankle + swing-foot placement tables as --foot-placement does, so that one sweep can hold both modes
        ('+rawfoot': the same tables without the mirror fallback, ControllerConfig.mirror_fallback); a
        name ending in '+gyro' (after any '+foot') adds Walk2014's gyro feedback. The capture-point baselines
        choose their own foot placement (cp-ankle: none, cp-step: theirs), whatever --foot-placement says."""
        gyro = False
        if text.endswith(GYRO_SUFFIX) and text != GYRO_SUFFIX:
            text, gyro = text[:-len(GYRO_SUFFIX)], True
            if text in ("off", GYRO_NAME):
                raise UserError(f"--controller: {text}{GYRO_SUFFIX}: say {GYRO_NAME} for the gyro feedback alone")
        if text == GYRO_NAME:
            return ControllerChoice("off", None, False, allow_mismatch=allow_mismatch, gyro=True)
        if text in CAPTURE_POINT_NAMES:
            return ControllerChoice("cp", None, CAPTURE_POINT_NAMES[text], allow_mismatch=allow_mismatch, gyro=gyro)
        mirror = True
        for suffix in (FOOT_SUFFIX, RAW_FOOT_SUFFIX):
            if text.endswith(suffix) and text != suffix:
                text, foot_placement, mirror = text[:-len(suffix)], True, suffix == FOOT_SUFFIX
                if text in ("off", GYRO_NAME, *CAPTURE_POINT_NAMES):
                    raise UserError(f"--controller: {text}{suffix}: {text} has no foot-placement table "
                                    f"(the capture point's is cp-step)")
                break
        if text in ("on", "off"):
            return ControllerChoice(text, None, foot_placement and text != "off", allow_mismatch=allow_mismatch,
                                    gyro=gyro, mirror_fallback=mirror)
        if text in SHIPPED_LIPS:
            return ControllerChoice("on", None, foot_placement, lip=text, allow_mismatch=allow_mismatch, gyro=gyro,
                                    mirror_fallback=mirror)
        path = Path(text)
        if not path.is_file():
            raise UserError(f"--controller: {text!r} is neither on, off, {', '.join(SHIPPED_LIPS)}, a baseline "
                            f"({GYRO_NAME}, {', '.join(CAPTURE_POINT_NAMES)}) nor an existing policy file")
        return ControllerChoice("file", path, foot_placement, allow_mismatch=allow_mismatch, gyro=gyro,
                                mirror_fallback=mirror)


@functools.cache
def robot_lip_facts(robot: str) -> tuple[float, float, str]:
    """(walk period ms, heel-to-toe pivot span mm, where from) of the robot, for lipctl.policy.check_lip_match: the
    shipped identification (lipctl/policies/identified_lip/<robot>.json, sim3d.identify) when there is one, else the
    gait's cycle and the FSR span (the CoP the robot can sense)."""
    from lipctl.identified import LipFileError, read_lip_file, shipped_lip_path

    try:
        lip = read_lip_file(shipped_lip_path(robot), robot).params
        return float(lip.period_ms), float(lip.pivot_span_mm), f"identified ({shipped_lip_path(robot).name})"
    except LipFileError:
        phys = Physics(robot)
        return (1000.0 * make_gait(phys).p.cycle_s, 1000.0 * phys.spec.foot_length_m,
                "the gait's cycle and the FSR span")


def lip_mismatches(policies: dict, robot: str) -> list[str]:
    """One line per distinct table whose LIP does not fit the robot (lipctl.policy.check_lip_match)."""
    from lipctl.policy import check_lip_match

    period_ms, span_mm, source = robot_lip_facts(robot)
    out = []
    for pol in {id(p): p for p in policies.values()}.values():
        why = check_lip_match(pol, period_ms, span_mm)
        if why is not None:
            out.append(f"{why}; the {robot}'s from {source}")
    return out


# a table's meta robot that is one of the models (the 2011 table was the real Nao's, which the Nao-like models)
POLICY_ROBOT_OF = {"runswift2014_nao": "nao_like"}


def policy_robot_mismatch(policies: dict, robot: str) -> str | None:
    """The robot(s) the tables were trained for when it is not `robot` (comma-joined), else None: the result's
    policy_robot."""
    other = sorted({p.meta.robot for p in policies.values()
                    if POLICY_ROBOT_OF.get(p.meta.robot, p.meta.robot) != robot})
    return ", ".join(other) or None


def policy_goal_mismatch(policies: dict, goals) -> str | None:  # noqa: ANN001 (an iterable of goals)
    """'TABLE_GOAL for GOAL' for each of `goals` a table trained for another goal would drive (comma-joined), else
    None: the result's policy_goal. A goal without a table (the capture point's policies are no table) is none."""
    pairs = [f"{policies[g].meta.goal} for {g}" for g in goals if g in policies and policies[g].meta.goal != g]
    return ", ".join(pairs) or None


def load_policies(choice: ControllerChoice, robot: str, goals=()) -> dict:  # noqa: ANN001 (the goals it will drive)
    """goal -> Policy for every goal the choice's tables provide ({} for 'off' and the capture point).

    UserError (one line) for a file that is not a usable policy, that lacks the swing-foot action the choice asks
    for or has one it does not (an ankle + foot table without foot placement), or (unless choice.allow_mismatch)
    whose LIP's period or pivot span does not fit the robot, that was trained for another robot, or for another
    goal than one of `goals` (the scenario's, Scenario.goals) that it would drive."""
    if choice.kind in ("off", "cp"):
        return {}
    policies = _read_policies(choice, robot)
    if not choice.foot_placement:
        both = sorted({p.meta.goal for p in policies.values() if not p.ankle_only})
        if both:
            raise UserError(f"--controller {choice.label}: an ankle + swing-foot table ({', '.join(both)}): add "
                            f"--foot-placement (or NAME{FOOT_SUFFIX}) to use its d, which would be dropped without it")
    if not choice.allow_mismatch:
        problems = lip_mismatches(policies, robot)
        if problems:
            raise UserError(f"--controller {choice.label}: {problems[0]} (--allow-mismatch runs it anyway)")
        other = policy_robot_mismatch(policies, robot)
        if other is not None:
            raise UserError(f"--controller {choice.label}: a table trained for the {other}, not the {robot} "
                            f"(--allow-mismatch runs it anyway; the result's policy_robot says so)")
        wrong = policy_goal_mismatch(policies, goals)
        if wrong is not None:
            raise UserError(f"--controller {choice.label}: the {wrong.replace(' for ', ' table would drive the ')} "
                            f"goal (--allow-mismatch runs it anyway; the result's policy_goal says so)")
    return policies


def _read_policies(choice: ControllerChoice, robot: str) -> dict:
    from lipctl.policy import PolicyError, shipped_policy
    from lipctl.policy_file import load_policy
    if choice.kind == "on":
        try:
            return {g: shipped_policy(robot, g, ankle_only=not choice.foot_placement, lip=choice.lip) for g in GOALS}
        except (PolicyError, OSError) as err:
            raise UserError(f"--controller {choice.label}: {err}") from None
    try:
        if choice.path.suffix == ".rl":  # the 2011 table holds all three goals
            if choice.foot_placement:
                raise UserError("--foot-placement: the 2011 .rl table is ankle-only (no swing-foot action d)")
            return {g: load_policy(choice.path, goal=g) for g in GOALS}
        pol = load_policy(choice.path)
    except (PolicyError, OSError, ValueError) as err:
        raise UserError(str(err)) from None
    if choice.foot_placement and pol.ankle_only:
        raise UserError(f"--foot-placement: {choice.path.name} is an ankle-only table (it has no swing-foot action d)")
    return {g: pol for g in GOALS}  # one table: used whatever the goal (its meta says which it was trained for)


# ---------------------------------------------------------------------------------------------------------------
# the closed-loop walker


def capture_point_policies(gait: Gait, lip: LipParams, span_mm: float, place_foot: bool) -> dict:
    """goal -> the capture-point policy (sim3d.control.baselines) on this robot: h its CoM height in the walk posture
    (the gait's), the step time T/2 of the gait's cycle, the sensing span for the CoP thresholds."""
    return {goal: CapturePointPolicy(1000.0 * gait.p.com_height_m, span_mm, 0.5 * lip.period_ms, lip.g_mm_s2,
                                     place_foot=place_foot, goal=goal) for goal in GOALS}


def episode_streams(seed: int) -> list[np.random.Generator]:
    """The episode's independent random streams: [initial perturbation, scenario draws, sensor noise]."""
    return np.random.default_rng(seed).spawn(3)


class Walker:
    """One robot in one scene with the whole sensing -> estimation -> control -> gait loop, at 100 Hz."""

    def __init__(self, robot: str, controller: ControllerChoice, streams: list[np.random.Generator],
                 obstacles: tuple[Box, ...] = (), realism=None,  # noqa: ANN001 (sim3d.robot.sensors.SensorRealism)
                 fall_config: FallConfig | None = None, w_rule_x: str = "estimate", record_truth: bool = True,
                 faults: Faults | None = None):
        # faults (sim3d.robot.faults): the sensor ones join `realism`, the command latency the control loop, the mass
        # error and the friction the simulated world only (the gait, observer, estimator and controller below
        # are built from the nominal robot)
        faults = Faults() if faults is None else faults
        realism = faults.realism(realism)
        # the episode's three independent streams (episode_streams): initial perturbation, the scenario's draws
        # (the obstacles may already have taken theirs), sensor noise
        self.rng_init, self.rng_scenario, rng_sensors = streams
        self.phys = Physics(robot, obstacles=obstacles, mass_scale=faults.mass_scale, friction_mu=faults.friction_mu)
        self.phys.reset("home", rng=self.rng_init, perturb_qpos_rad=PERTURB_QPOS_RAD, perturb_qvel=PERTURB_QVEL)
        self.spec = self.phys.spec
        self.gait = make_gait(self.phys)
        self.lip = self.gait.lip(self.spec.lip)
        # with foot placement the policy reads the swing foot it commanded (eq 4, w + d: the LIP's w), not the measured
        # one: the gait's interpolation and the servos let the true w follow a d only over ~150 ms, so a policy fed
        # the measured w keeps pushing d, overshoots by 20-46 mm and lands where its target was ~110 ms before, and
        # x grows 1.5-2x a step until it falls (flat ground, Nao-like, 10/10; the commanded w: 0/5 in 20 s, |x|
        # after each exchange <= 2 mm; helper-4's instrumented episodes, 2026-12-21). Ankle-only: the measured w.
        w_source = "model" if controller.kind != "off" and controller.foot_placement else "kinematic"
        self.estimator = LipStateEstimator(self.lip, w_source=w_source)
        self.controller = None
        self.lip_mismatch: str | None = None  # what differs between the tables' LIP and the robot's, if allowed
        self.policy_robot: str | None = None  # the robot the tables were trained for, if another (allowed)
        self.policy_goals: dict[str, str] = {}  # goal -> the goal of the table that drove it, if another (allowed)
        span_mm = 1000.0 * self.spec.foot_length_m  # the sensing span: the CoP thresholds' length
        if controller.kind != "off":
            # the fallback's mirror is this gait's own rule (GaitParams.w_ratio), whatever it was set to
            cfg = ControllerConfig(foot_placement=controller.foot_placement,
                                   mirror_fallback=controller.mirror_fallback,
                                   fallback_mirror_ratio=self.gait.p.w_ratio)
            if controller.kind == "cp":
                policies = capture_point_policies(self.gait, self.lip, span_mm, controller.foot_placement)
            else:
                policies = load_policies(controller, robot)
                self.lip_mismatch = "; ".join(lip_mismatches(policies, robot)) or None
                self.policy_robot = policy_robot_mismatch(policies, robot)
            self.controller = SagittalController(policies, self.lip, cfg, foot_length_mm=span_mm)
        if realism is None:
            sensor_model = SensorModel()
        else:  # the noise stream comes from the episode's seed, not from the preset's own seed field
            sensor_model = SensorModel(replace(realism, seed=int(rng_sensors.integers(2**31))))
        self.loop = ControlLoop(self.phys, self.gait, self.estimator, KinematicObserver(robot), self.controller,
                                sensor_model=sensor_model, w_rule_x=w_rule_x, record_truth=record_truth,
                                gyro=GyroFeedback() if controller.gyro else None,
                                command_delay_ticks=faults.latency_ticks)
        self.fall = FallDetector(self.phys, fall_config)
        self.forward_mm_s = 0.0
        self.max_tilt_deg = 0.0
        self.last = None  # the last TickRecord
        self.events: list[tuple[float, str]] = []  # (simulated time s, what happened), for the rerun timeline
        self._geom_ids: dict[str, tuple] = {}  # name -> (id, its mask, all geoms), for bodies_touching
        self._foot_bodies = {self.phys.model.body(self.spec.foot_body(s)).id for s in ("l", "r")}
        self._foot_geom_mask: np.ndarray | None = None  # for true_cop_world_m

    @property
    def time_s(self) -> float:
        return self.phys.time_s

    def note(self, text: str) -> None:
        """Record an event at the current simulated time (a text entry on the rerun timeline)."""
        self.events.append((self.time_s, text))

    def set_goal(self, goal: str) -> None:
        """Switch the policy (no-op with the controller off)."""
        if self.controller is not None:
            self.controller.set_goal(goal)
            table_goal = getattr(getattr(self.controller.policy, "meta", None), "goal", goal)
            if table_goal != goal:
                self.policy_goals[goal] = table_goal

    def tick(self) -> bool:
        """One control tick; returns True once the robot has fallen."""
        self.last = self.loop.tick(self.forward_mm_s)
        fallen = self.fall.update()
        self.max_tilt_deg = max(self.max_tilt_deg, self.fall.tilt_deg)
        return fallen

    def bodies_touching(self, geom_name: str) -> list[str]:
        """Names of the bodies in contact with the named (obstacle) geom right now."""
        m, d = self.phys.model, self.phys.data
        found = self._geom_ids.get(geom_name)
        if found is None:
            g = m.geom(geom_name).id
            mask = np.zeros(m.ngeom, dtype=np.bool_)
            mask[g] = True
            found = self._geom_ids[geom_name] = (g, mask, np.ones(m.ngeom, dtype=np.bool_))
        g, mask, every = found
        if not any_contact_between(d.contact.geom, mask, every):  # the usual case, decided compiled
            return []
        out = []
        for g1, g2 in zip(d.contact.geom1.tolist(), d.contact.geom2.tolist(), strict=True):
            if g in (g1, g2):
                out.append(m.body(int(m.geom_bodyid[g2 if g1 == g else g1])).name)
        return out

    def true_cop_world_m(self) -> np.ndarray:
        """The centre of pressure under the feet in the world (m), from MuJoCo's contacts (ground truth): the points
        of every contact between a foot and the floor or an obstacle, weighted by their normal forces; NaN when no
        foot is loaded. For the log (a Python loop over the contacts)."""
        m, d = self.phys.model, self.phys.data
        if self._foot_geom_mask is None:  # geoms of the feet, once
            self._foot_geom_mask = np.isin(m.geom_bodyid, sorted(self._foot_bodies))
        f6, total, moment = np.zeros(6), 0.0, np.zeros(3)
        geoms, mask = d.contact.geom[:d.ncon], self._foot_geom_mask
        pos = d.contact.pos
        for i in np.flatnonzero(mask[geoms[:, 0]] | mask[geoms[:, 1]]).tolist():  # the feet's contacts, in order
            mujoco.mj_contactForce(m, d, i, f6)
            total += f6[0]
            moment += f6[0] * pos[i]
        return moment / total if total >= MIN_CONTACT_FORCE_N else np.full(3, np.nan)


def sensed_cop_world_m(fsr_n: np.ndarray, sites_m: np.ndarray) -> np.ndarray:
    """The CoP the robot's FSRs show (m): their 8 points (`sites_m`, (8, 3), where they were when read) weighted
    by the 8 readings as the loop got them (after any sensor model), left then right; NaN below
    MIN_CONTACT_FORCE_N in all."""
    f = np.asarray(fsr_n, dtype=float)
    total = float(np.sum(f))
    if not total >= MIN_CONTACT_FORCE_N:
        return np.full(3, np.nan)
    return (f[:, None] * sites_m).sum(axis=0) / total


# ---------------------------------------------------------------------------------------------------------------
# scenarios


@dataclass
class Scenario:
    """Base scenario: walk forward at `speed_mm_s` with the forward policy for `duration_s`."""

    name = "walk"
    outcomes = ("survived", "fell")  # what `outcome` can say
    duration_s: float = 8.0
    speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S
    extras: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> None:
        if not (math.isfinite(self.duration_s) and MIN_DURATION_S <= self.duration_s <= MAX_DURATION_S):
            raise UserError(f"--duration must be in [{MIN_DURATION_S:g}, {MAX_DURATION_S:g}] s (at least one "
                            f"{1000 * MIN_DURATION_S:g} ms control tick), got {self.duration_s:g}")
        if not (math.isfinite(self.speed_mm_s) and abs(self.speed_mm_s) <= MAX_SPEED_MM_S):
            raise UserError(f"--speed must be within +-{MAX_SPEED_MM_S:g} mm/s, got {self.speed_mm_s}")

    def obstacles(self, spec, rng: np.random.Generator) -> tuple[Box, ...]:  # noqa: ANN001 (RobotSpec)
        """Boxes to add to the scene; drawn before the walker exists (they are part of the compiled model)."""
        return ()

    def fall_config(self) -> FallConfig:
        """How the referee judges this scenario (sim3d.robot.fall)."""
        return FallConfig()

    def goals(self) -> tuple[str, ...]:
        """The policy goals the episode sets (load_policies checks a table file's goal against them)."""
        return ("forward" if self.speed_mm_s > 0 else "backward" if self.speed_mm_s < 0 else "balance",)

    def start(self, walker: Walker) -> None:
        walker.forward_mm_s = self.speed_mm_s
        walker.set_goal(self.goals()[0])

    def before_tick(self, walker: Walker, k: int) -> None:
        """Called before control tick k (commands, forces)."""

    def after_tick(self, walker: Walker, k: int) -> bool:
        """Called after control tick k; return True to end the episode early (the fall ends it anyway)."""
        return False

    def outcome(self, walker: Walker) -> tuple[str, str | None]:
        """After the last tick (a fall's tick, if it fell): (one of `outcomes`, where the fall happened or None),
        from ground truth. Here: 'fell' or 'survived', no place."""
        return ("fell", None) if walker.fall.fallen else ("survived", None)


# the walk-into-an-obstacle scenarios (sim3d.step_obstacle, sim3d.low_bar): how far ahead the box is placed
OBSTACLE_DISTANCE_MIN_MM = 60.0  # default: U(min, min + span) mm ahead, seeded: the gait phase at contact then
OBSTACLE_DISTANCE_SPAN_MM = 50.0  # spreads over about two steps
MAX_OBSTACLE_DISTANCE_MM = 2000.0  # a sanity bound on --distance: 20 s of walking at 100 mm/s
OBSTACLE_DISTANCE_DEFAULT_HELP = (  # the --distance default, for the CLIs' help
    f"seeded U({OBSTACLE_DISTANCE_MIN_MM:g}, {OBSTACLE_DISTANCE_MIN_MM + OBSTACLE_DISTANCE_SPAN_MM:g})")


@dataclass
class WalkIntoBox(Scenario):
    """Walk forward into one box `distance_mm` ahead (None: a seeded draw); `after_tick` records the first contact.

    Subclasses build the box in `obstacles` and hand it to `place` (None for no box) with what to report about its
    placement, and name the approach for the error messages; `contact_extras` adds what else to record at the
    first contact."""

    distance_mm: float | None = None
    approach = "into the obstacle"  # for the messages: "the robot must walk forward <approach>"
    obstacle = "obstacle"  # its name in the events
    _box = None  # the box `after_tick` watches (set by `place`; None: no box)

    def validate(self) -> None:
        super().validate()
        if self.distance_mm is not None and not (math.isfinite(self.distance_mm)
                                                 and 0 <= self.distance_mm <= MAX_OBSTACLE_DISTANCE_MM):
            raise UserError(f"--distance must be in [0, {MAX_OBSTACLE_DISTANCE_MM:g}] mm, got {self.distance_mm:g}")
        if self.speed_mm_s <= 0:
            raise UserError(f"the robot must walk forward {self.approach}: --speed > 0, got {self.speed_mm_s:g}")

    def distance_drawn_mm(self, rng: np.random.Generator) -> float:
        """distance_mm, or when None a draw from the scenario's stream."""
        if self.distance_mm is not None:
            return self.distance_mm
        return rng.uniform(OBSTACLE_DISTANCE_MIN_MM, OBSTACLE_DISTANCE_MIN_MM + OBSTACLE_DISTANCE_SPAN_MM)

    def place(self, box: Box | None, **placement: Any) -> tuple[Box, ...]:
        """Record the box (None: none) and `placement` in the extras, with the first contact still to come; returns
        the obstacles."""
        self._box = box
        self.extras.update(placement, first_contact_s=None, contact_body=None)
        return () if box is None else (box,)

    def contact_extras(self, walker: Walker) -> dict[str, Any]:
        return {}

    def after_tick(self, walker: Walker, k: int) -> bool:
        if self._box is not None and self.extras["first_contact_s"] is None:
            touching = walker.bodies_touching(self._box.geom_name)
            if touching:
                self.extras.update(first_contact_s=walker.time_s, contact_body=touching[0],
                                   **self.contact_extras(walker))
                walker.note(f"first contact with the {self.obstacle}: {touching[0]}")
        return False


@dataclass(frozen=True)
class EpisodeResult:
    """What an episode reports; `to_dict` is the CLIs' --json object."""

    scenario: str
    robot: str
    controller: str
    controller_on: bool
    seed: int
    duration_s: float  # simulated
    fell: bool
    outcome: str  # one of the scenario's `outcomes` ('fell' exactly when fell)
    fall_where: str | None  # for a fall, where it happened (scenario-specific; None: not a fall, or no place)
    fall_time_s: float | None
    fall_reason: str | None
    fall_direction: str | None  # 'forward', 'backward', 'left', 'right' (torso lean at the fall)
    max_tilt_deg: float  # largest torso tilt from the vertical (ground truth)
    extras: dict[str, Any]
    rtf: float  # simulated seconds per wall-clock second
    # allowed mismatches (--allow-mismatch), in to_dict only when set: the robot the tables were trained for, if not
    # this one; 'TABLE_GOAL for GOAL' for each goal a table of another goal drove
    policy_robot: str | None = None
    policy_goal: str | None = None
    # with an ankle + foot table and its mirror fallback (lipctl.fallback): the control ticks whose d was the
    # mirror's; None (and not in to_dict) otherwise
    mirror_fallback_ticks: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """The result without timing (rtf), so that the same seed gives the same object."""
        return {
            "scenario": self.scenario, "robot": self.robot, "controller": self.controller,
            "controller_on": self.controller_on, "seed": self.seed, "duration_s": round(self.duration_s, 3),
            "fell": self.fell, "outcome": self.outcome, "fall_where": self.fall_where,
            "fall_time_s": None if self.fall_time_s is None else round(self.fall_time_s, 3),
            "fall_reason": self.fall_reason, "fall_direction": self.fall_direction,
            "max_tilt_deg": round(self.max_tilt_deg, 4),
            **{k: _jsonable(v) for k, v in self.extras.items()},
            **{k: v for k, v in (("policy_robot", self.policy_robot), ("policy_goal", self.policy_goal),
                                 ("mirror_fallback_ticks", self.mirror_fallback_ticks)) if v is not None},
        }


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return round(v, 6) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def make_walker(scenario: Scenario, robot: str, controller: ControllerChoice, seed: int = 0,
                realism=None, record_truth: bool = True,  # noqa: ANN001 (sim3d.robot.sensors.SensorRealism)
                faults: Faults | None = None) -> Walker:
    """The walker of one episode, started: the scenario's obstacles drawn and built into the scene, its start hook
    run. run_episode's set-up; a scenario object draws its obstacles once, so use a fresh one per walker."""
    streams = episode_streams(seed)
    obstacles = scenario.obstacles(get_robot(robot), streams[1])  # the scenario's stream; Walker continues it
    walker = Walker(robot, controller, streams, obstacles, realism, fall_config=scenario.fall_config(),
                    record_truth=record_truth, faults=faults)
    scenario.start(walker)
    return walker


def run_episode(scenario: Scenario, robot: str, controller: ControllerChoice, seed: int = 0,
                log: slog.RunLog | slog.NullLog | None = None, realism=None,  # noqa: ANN001
                progress: bool = False, faults: Faults | None = None) -> EpisodeResult:
    """Run one episode and return its result; logs every tick to `log` if given. realism: the sensors'
    imperfections (sim3d.robot.sensors.SensorRealism, None: ideal); faults: sim3d.robot.faults.Faults (None: none)."""
    from tqdm import tqdm

    scenario.validate()
    log = log or slog.NullLog()
    note = _compile_note() if progress else None  # a note if the first tick is slow: numba compiling
    try:
        walker = make_walker(scenario, robot, controller, seed, realism,
                             record_truth=log.enabled, faults=faults)  # the true x in the records: for the log
    except BaseException:
        if note is not None:
            note.cancel()
        raise
    n = int(round(scenario.duration_s / walker.spec.control_dt_s))
    try:
        log.log_model(walker.phys.model)
        tick_log = _TickLog(log, walker) if log.enabled else None
        t0 = time.perf_counter()
        for k in tqdm(range(n), desc=f"{scenario.name} {robot}", unit="tick", disable=not progress, leave=False):
            scenario.before_tick(walker, k)
            fallen = walker.tick()
            if note is not None:  # the first tick has run: the kernels are compiled (or were in the cache)
                note.cancel()
                note = None
            if tick_log is not None:
                tick_log()
            if scenario.after_tick(walker, k) or fallen:
                break
        wall = time.perf_counter() - t0
        outcome, where = scenario.outcome(walker)  # on the last tick's state: a fall's, if it fell
        f = walker.fall.fall
        if f is not None:
            walker.events.append((f.time_s, f"fell {f.direction} ({f.reason})" + (f" {where}" if where else "")))
        walker.events.append((walker.time_s, f"outcome: {outcome}" + (f" ({where})" if where else "")))
        event = getattr(log, "event", None)  # a log without events (a hashing one, say) is given none
        if event is not None:
            for t, text in walker.events:
                event(t, text)
    finally:  # a recording cut short by an error still gets its footer (it can be read back)
        if note is not None:
            note.cancel()
        log.close()
    return EpisodeResult(
        scenario=scenario.name, robot=robot, controller=controller.label,
        controller_on=controller.closed_loop, seed=seed, duration_s=walker.time_s,
        fell=f is not None, outcome=outcome, fall_where=where,
        fall_time_s=None if f is None else f.time_s, fall_reason=None if f is None else f.reason,
        fall_direction=None if f is None else f.direction,
        max_tilt_deg=walker.max_tilt_deg,
        extras={**scenario.extras, "controller_lip_mismatch": walker.lip_mismatch},
        rtf=walker.time_s / wall if wall > 0 else math.nan,
        policy_robot=walker.policy_robot,
        policy_goal=", ".join(f"{t} for {g}" for g, t in walker.policy_goals.items()) or None,
        mirror_fallback_ticks=(walker.controller.fallback_ticks if walker.controller is not None
                               and walker.controller.has_fallback else None),
    )


COMPILE_NOTE_AFTER_S = 2.0  # a first tick (walker included) slower than this is numba compiling (cached: ~0.3 s)


def _compile_note():  # noqa: ANN202 (threading.Timer)
    """A started timer that writes, unless cancelled within COMPILE_NOTE_AFTER_S, that the kernels are compiling."""
    import threading

    from tqdm import tqdm

    timer = threading.Timer(COMPILE_NOTE_AFTER_S, lambda: tqdm.write(
        "compiling the control loop's numba kernels (first run only, after an install or an edit of lipctl/ or "
        "sim3d/; 15-30 s) ...", file=sys.stderr))
    timer.daemon = True
    timer.start()
    return timer


class _TickLog:
    """Logs every tick: the state the physics reached (poses, markers, tilt, the true w and CoP) at its time, and
    what the control loop decided (and the truth it is compared with, the readings it got and the CoP they show,
    the support foot and the walk command it used) at the time of its readings."""

    def __init__(self, log: slog.RunLog, walker: Walker):
        self.log, self.walker = log, walker
        self._sites_m = self._fsr_sites_m()  # where the FSRs were when the next tick's readings are taken

    def _fsr_sites_m(self) -> np.ndarray:
        phys = self.walker.phys
        return phys.data.site_xpos[phys.fsr_sites].copy()

    def __call__(self) -> None:
        walker = self.walker
        rec, phys = walker.last, walker.phys
        ctl, sensed = rec.control, walker.loop.last_readings
        com = phys.truth.com_m()
        fsr = np.concatenate([sensed.fsr_l_n, sensed.fsr_r_n])
        sensed_cop = sensed_cop_world_m(fsr, self._sites_m)
        self._sites_m = self._fsr_sites_m()
        self.log.tick(
            phys.time_s, phys.data,
            series={slog.TORSO_TILT: walker.fall.tilt_deg,  # measured by the referee on this state
                    slog.W_TRUE: true_w_mm(phys, walker.gait.support)},
            markers={
                slog.COM: com, slog.COM_GROUND: np.array([com[0], com[1], 0.0]),
                slog.COP_TRUE: walker.true_cop_world_m(),
                slog.SUPPORT_FOOT: true_foot_centre_m(phys, walker.gait.support),  # after this tick's switch, if any
            },
            loop_time_s=rec.time_s,
            loop_series={
                slog.X_TRUE: _nan(rec.x_true_mm), slog.X_EST: rec.x_est_mm,
                slog.XDOT_TRUE: _nan(rec.xdot_true_mm_s), slog.XDOT_EST: rec.xdot_est_mm_s,
                slog.FSR_LEFT: sensed.fsr_l_n, slog.FSR_RIGHT: sensed.fsr_r_n,
                slog.IMU_ACC: sensed.imu_acc_m_s2, slog.IMU_GYRO: sensed.imu_gyro_rad_s,
                slog.ACTION_C: math.nan if ctl is None else ctl.c,
                slog.DELTA_F: 0.0 if ctl is None else ctl.delta_f_rad,
                slog.PHASE_T: rec.t_ms,
                slog.COP: sensed_cop,  # a marker: the CoP the readings show, where the FSRs were when read
                slog.SUPPORT: slog.SUPPORT_VALUE[rec.support],
                slog.W_EST: rec.w_est_mm,
                slog.WALK_COMMAND: walker.forward_mm_s,
            },
        )


def _nan(v: float | None) -> float:
    return math.nan if v is None else float(v)
