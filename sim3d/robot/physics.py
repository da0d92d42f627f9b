"""MuJoCo wrapper: what the robot senses, kept apart from the ground truth; 100 Hz control through the servos.

    phys = Physics("nao_like", obstacles=[Box("step", pos_m=(0.2, 0, 0.004), half_size_m=(0.05, 0.3, 0.004))])
    phys.reset("home", rng=np.random.default_rng(0), perturb_qpos_rad=0.01)
    phys.set_targets_rad(targets)          # (nu,), actuator order = spec.actuator_names
    phys.tick()                             # one control tick = spec.control_steps (10) physics steps of 1 ms
    phys.fsr_n("l"), phys.imu_acc_m_s2(), phys.imu_gyro_rad_s(), phys.encoders_rad()   # sensed
    phys.truth.com_m(), phys.truth.torso_tilt_rad(), phys.truth.non_foot_floor_contact()   # ground truth

Servo speed: with `servo_speed_limit=True` (default) the position targets handed to MuJoCo move towards the commanded
ones at most at each servo's no-load speed (spec.actuator_speed_rad_s), ramped per physics step. This emulates a
servo that cannot follow a faster setpoint; the position actuator (kp, kv, forcerange from the motor facts) does the
rest. Obstacles are boxes added to the scene through MjSpec at build time, never in the robot file.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from sim3d.robot.specs import SIDES, RobotSpec, check_side, get_robot


@dataclass(frozen=True)
class Box:
    """A static box obstacle in the world (m). pos_m is its centre; half_size_m its half extents."""

    name: str
    pos_m: tuple[float, float, float]
    half_size_m: tuple[float, float, float]
    rgba: tuple[float, float, float, float] = (0.6, 0.45, 0.3, 1.0)

    @functools.cached_property
    def geom_name(self) -> str:
        """The name of its geom in the scene (build_spec)."""
        return f"{self.name}_geom"


STEP_LENGTH_M = 0.4  # a step's length (x) when none is given: a plank (the viewer, a test's fixture)
STEP_HALF_WIDTH_M = 0.3  # a step's half width (y) when none is given: both feet step up onto it
WALK_DISTANCE_FACTOR = 2.0  # a walk covers at most this times its command's distance (the calibrated walks: <= 1.03)
PLATFORM_MARGIN_M = 0.5  # and a platform for a walk is this much longer still


def platform_length_m(speed_m_s: float, duration_s: float) -> float:
    """The length of a step longer than any walk of `duration_s` at a `speed_m_s` command, so that nothing walks
    off its far end: WALK_DISTANCE_FACTOR times the commanded distance plus PLATFORM_MARGIN_M. Such a platform
    is as wide on either side of the path as it is long (half width = length), so that a walk that veers does not
    step off its side either (the Cycloid-like drifts up to 0.3 m sideways in 8 s)."""
    return WALK_DISTANCE_FACTOR * abs(speed_m_s) * duration_s + PLATFORM_MARGIN_M


def step_box(height_m: float, edge_x_m: float, length_m: float = STEP_LENGTH_M,
             half_width_m: float = STEP_HALF_WIDTH_M) -> Box:
    """A step of height_m, length_m (x) and half_width_m (y, either side of the path) whose near edge is at
    x = edge_x_m (world), across the robot's path: a platform (`platform_length_m`) or a plank (up and down
    again)."""
    if not height_m > 0:
        raise ValueError(f"step height must be positive, got {height_m} m")
    if not (length_m > 0 and half_width_m > 0):
        raise ValueError(f"step length and half width must be positive, got {length_m} m, {half_width_m} m")
    return Box("step", pos_m=(edge_x_m + 0.5 * length_m, 0.0, 0.5 * height_m),
               half_size_m=(0.5 * length_m, half_width_m, 0.5 * height_m))


# the episodes' seeded start (Physics.reset's perturbation of `home`, in sim3d.scenario and sim3d.walk_check)
PERTURB_QPOS_RAD = 0.01  # uniform +- on every hinge angle of `home`
PERTURB_QVEL = 0.05  # uniform +- on every velocity (m/s, rad/s)


@functools.lru_cache(maxsize=8)
def _parsed_scene(files: tuple[str, ...], mtimes_ns: tuple[int, ...]) -> mujoco.MjSpec:
    """The scene file (files[0], which includes the robot's) parsed once per process and version of the model
    folder's XML files (files); callers get a copy (MjSpec.copy: a tenth of the parse)."""
    return mujoco.MjSpec.from_file(files[0])


def build_spec(robot: str | RobotSpec, obstacles: Sequence[Box] = (), mass_scale: float = 1.0,
               friction_mu: float | None = None) -> mujoco.MjSpec:
    """The scene's MjSpec with the obstacles added (static bodies with one box geom each).

    Faults of the simulated world (sim3d.robot.faults; the robot's gait, observer, estimator and controller keep the
    nominal model): mass_scale multiplies every robot body's mass and inertia (its CoM stays where it was);
    friction_mu (None: the models') is the sliding friction of the feet's collision geoms, which govern every
    contact of a foot (priority 1), and of the floor, which the obstacles copy."""
    spec_r = get_robot(robot)
    files = (spec_r.scene_xml, *sorted(set(spec_r.scene_xml.parent.glob("*.xml")) - {spec_r.scene_xml}))
    spec = _parsed_scene(tuple(str(f) for f in files), tuple(f.stat().st_mtime_ns for f in files)).copy()
    if mass_scale != 1.0:
        if not (math.isfinite(mass_scale) and mass_scale > 0):
            raise ValueError(f"mass_scale must be a positive number, got {mass_scale}")
        for body in spec.bodies:
            if body.mass > 0:  # the world body and the static scene have none
                body.mass = body.mass * mass_scale
                body.inertia = [v * mass_scale for v in body.inertia]
                body.fullinertia = [v * mass_scale for v in body.fullinertia]  # NaN (unset) stays NaN
    if friction_mu is not None:
        if not (math.isfinite(friction_mu) and friction_mu > 0):
            raise ValueError(f"friction_mu must be a positive number, got {friction_mu}")
        for name in ("floor", *(f"{s}_foot_collision" for s in SIDES)):
            g = spec.geom(name)
            g.friction = [friction_mu, *list(g.friction)[1:]]
    # an obstacle's friction is the floor's (scene.xml). It never decides a contact with the robot: a foot's
    # contacts take the foot geom's own (priority 1 in the models), any other the larger of the two geoms'
    # (MuJoCo's mixing rule), the robot geom's default 1 here
    friction = list(spec.geom("floor").friction)
    for ob in obstacles:
        if any(h <= 0 for h in ob.half_size_m):
            raise ValueError(f"obstacle {ob.name!r}: half sizes must be positive, got {ob.half_size_m}")
        body = spec.worldbody.add_body(name=ob.name, pos=list(ob.pos_m))
        body.add_geom(
            name=ob.geom_name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(ob.half_size_m),
            contype=1, conaffinity=1, condim=3, friction=friction, rgba=list(ob.rgba),
        )
    return spec


def build_model(robot: str | RobotSpec, obstacles: Sequence[Box] = (), mass_scale: float = 1.0,
                friction_mu: float | None = None) -> mujoco.MjModel:
    """Compiled scene model (robot + floor + obstacles; the faults as build_spec's)."""
    return build_spec(robot, obstacles, mass_scale, friction_mu).compile()


class Truth:
    """Ground truth from the simulator: NOT available to a controller on a real robot."""

    def __init__(self, phys: Physics):
        self._p = phys
        m = phys.model
        self._xpos, self._xmat = phys.data.xpos, phys._xmat  # views of phys.data's arrays, read every tick
        self._torso = m.body(phys.spec.torso_body).id
        self._feet = {s: m.body(phys.spec.foot_body(s)).id for s in SIDES}
        self._soles = {s: m.site(phys.spec.sole_site(s)).id for s in SIDES}
        self._floor = m.geom("floor").id
        foot_bodies = set(self._feet.values())
        robot_bodies = {b for b in range(m.nbody) if m.body_rootid[b] == self._torso}
        robot_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in robot_bodies}
        foot_geoms = {g for g in robot_geoms if m.geom_bodyid[g] in foot_bodies}
        # masks over geom ids, for non_foot_floor_contact's compiled loop
        self._body_geom_mask = np.zeros(m.ngeom, dtype=np.bool_)  # robot geoms that are not a foot's
        self._body_geom_mask[sorted(robot_geoms - foot_geoms)] = True
        self._world_mask = np.zeros(m.ngeom, dtype=np.bool_)  # floor and obstacles
        self._world_mask[sorted(set(range(m.ngeom)) - robot_geoms)] = True
        self._floor_mask = np.zeros(m.ngeom, dtype=np.bool_)
        self._floor_mask[self._floor] = True

    def com_m(self) -> np.ndarray:
        """Whole-robot CoM in the world (m)."""
        return self._p.data.subtree_com[self._torso].copy()

    def com_vel_m_s(self) -> np.ndarray:
        """Whole-robot CoM velocity in the world (m/s)."""
        m, d = self._p.model, self._p.data
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSubtreeCom(m, d, jac, self._torso)
        return jac @ d.qvel

    def torso_pos_m(self) -> np.ndarray:
        return self._xpos[self._torso].copy()

    def torso_height_m(self) -> float:
        """The torso origin's height above the world origin (m)."""
        return float(self._xpos[self._torso, 2])

    def torso_quat_wxyz(self) -> np.ndarray:
        return self._p.data.xquat[self._torso].copy()

    def torso_rot(self) -> np.ndarray:
        return self._p.data.xmat[self._torso].reshape(3, 3).copy()

    def torso_tilt_rad(self) -> float:
        """Angle between the torso's z axis and the world vertical."""
        c = float(self._xmat[self._torso, 8])
        return float(np.arccos(min(1.0, max(-1.0, c)))) if math.isfinite(c) else math.nan

    def torso_rpy_rad(self) -> np.ndarray:
        """Roll, pitch, yaw (x-y-z extrinsic = z-y-x intrinsic) of the torso."""
        r = self.torso_rot()
        roll = np.arctan2(r[2, 1], r[2, 2])
        pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
        return np.array([roll, pitch, np.arctan2(r[1, 0], r[0, 0])])

    def foot_pos_m(self, side: str) -> np.ndarray:
        """Ankle point (foot body origin) in the world."""
        return self._p.data.xpos[self._feet[side]].copy()

    def foot_rot(self, side: str) -> np.ndarray:
        return self._p.data.xmat[self._feet[side]].reshape(3, 3).copy()

    def sole_pos_m(self, side: str) -> np.ndarray:
        return self._p.data.site_xpos[self._soles[side]].copy()

    def contacts(self) -> list[tuple[str, str]]:
        """(geom1 name or id, geom2 name or id) of every active contact."""
        m, d = self._p.model, self._p.data
        out = []
        for i in range(d.ncon):
            c = d.contact[i]
            out.append(tuple(m.geom(int(g)).name or str(int(g)) for g in (c.geom1, c.geom2)))
        return out

    def non_foot_floor_contact(self, include_obstacles: bool = True) -> bool:
        """True if any robot geom other than a foot touches the floor (or, by default, an obstacle): a fall.
        Non-foot robot geoms: torso, head, arms, thighs, shins (rough primitives, see the model READMEs)."""
        env = self._world_mask if include_obstacles else self._floor_mask
        return any_contact_between(self._p.data.contact.geom, self._body_geom_mask, env)

    def foot_contact_force_n(self, side: str) -> np.ndarray:
        """Total contact force (world frame, N) the environment exerts on one foot."""
        return self.feet_contact_sums()[check_side(side)][:3].copy()

    def feet_contact_sums(self) -> dict[str, np.ndarray]:
        """Per foot, from every contact of that foot (one pass over MjData.contact, mj_contactForce): [sum fx,
        sum fy, sum fz, sum fz * px, sum fz * py] of the forces the environment exerts on it (world frame, N and
        N m; p the contact point, m), so that the vertical-force CoP is the last two over the third."""
        m, d = self._p.model, self._p.data
        out = {s: np.zeros(5) for s in SIDES}
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            for s in SIDES:
                fb = self._feet[s]
                if fb not in (b1, b2):
                    continue
                mujoco.mj_contactForce(m, d, i, f6)
                fw = c.frame.reshape(3, 3).T @ f6[:3]  # force on geom2 from geom1, world frame
                if b1 == fb:
                    fw = -fw
                o = out[s]
                o[:3] += fw
                o[3] += fw[2] * c.pos[0]
                o[4] += fw[2] * c.pos[1]
        return out


@njit(cache=True)
def clip(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """numpy.clip(x, lo, hi) of three vectors (NaN stays NaN), as a new array."""
    out = np.empty(x.size)
    for i in range(x.size):
        v = x[i]
        if not math.isnan(v):
            v = v if v > lo[i] else lo[i]
            v = v if v < hi[i] else hi[i]
        out[i] = v
    return out


@njit(cache=True)
def any_contact_between(geoms: np.ndarray, mask_a: np.ndarray, mask_b: np.ndarray) -> bool:
    """Whether a contact (geoms: MjData.contact.geom, (ncon, 2) geom ids) joins a geom of mask_a to one of mask_b
    (either way round)."""
    for k in range(geoms.shape[0]):
        g1, g2 = geoms[k, 0], geoms[k, 1]
        if (mask_a[g1] and mask_b[g2]) or (mask_a[g2] and mask_b[g1]):
            return True
    return False


SOLE_FIELDS = 10  # a sole-load sensor's numbers per contact: found, force (3, contact frame), position (3), normal (3)


@njit(cache=True)
def sole_load(raw: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, body: int) -> tuple[float, float, float]:
    """(load N, CoP x m, CoP y m) of one sole from its sensor's contact slots (raw: SOLE_FIELDS numbers a slot, the
    strongest contact first, empty slots zero; the normal points from the foot outward): the load is the sum of
    the contacts' normal forces fn times the cosine between the force on the foot (along minus the normal) and the
    sole's normal (the foot body's z axis), a contact with a negative cosine left out; the CoP is the mean of the
    contacts' positions weighted by those loads, in the foot body's (ankle) frame. What presses the sole counts,
    not a push across it (a step's riser on the toe: cosine 0) nor friction. (0, NaN, NaN) without load."""
    zx, zy, zz = xmat[body, 2], xmat[body, 5], xmat[body, 8]
    load = 0.0
    mx = 0.0
    my = 0.0
    for c in range(raw.size // SOLE_FIELDS):
        k = c * SOLE_FIELDS
        if raw[k] <= 0.0:  # found = 0: this slot and the rest are empty
            break
        cos = -(raw[k + 7] * zx + raw[k + 8] * zy + raw[k + 9] * zz)
        if cos <= 0.0:
            continue
        f = raw[k + 1] * cos
        dx, dy, dz = raw[k + 4] - xpos[body, 0], raw[k + 5] - xpos[body, 1], raw[k + 6] - xpos[body, 2]
        load += f
        mx += f * (dx * xmat[body, 0] + dy * xmat[body, 3] + dz * xmat[body, 6])  # along the foot's x axis
        my += f * (dx * xmat[body, 1] + dy * xmat[body, 4] + dz * xmat[body, 7])  # along its y axis
    if load <= 0.0:
        return 0.0, math.nan, math.nan
    return load, mx / load, my / load


@njit(cache=True)
def rigid_plate_shares(cop_x: float, cop_y: float, rect: np.ndarray) -> np.ndarray:
    """The shares (fl, fr, rl, rr; sum 1) of a rigid plate's load on four push-only cells at the corners of the
    rectangle rect = (x_rear, x_front, y_right, y_left) (m, foot frame; 'l' is the +y column) for a CoP at
    (cop_x, cop_y): bilinear weights, whose force-weighted mean of the corners is the CoP itself inside the
    rectangle; outside it the CoP is taken to the rectangle's nearest edge (no cell can pull), as the sensed CoP of
    a real foot saturates at its sensors' span."""
    u = (cop_x - rect[0]) / (rect[1] - rect[0])
    v = (cop_y - rect[2]) / (rect[3] - rect[2])
    u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
    v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
    return np.array([u * v, u * (1.0 - v), (1.0 - u) * v, (1.0 - u) * (1.0 - v)])


@njit(cache=True)
def fsr_readings(raw: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, foot_bodies: np.ndarray,
                 rects: np.ndarray) -> np.ndarray:
    """(2, 4) FSR readings (N), left then right foot, FSR_ORDER: each sole's load (`sole_load`, from raw: the two
    sole sensors' slots, left then right) shared among its four FSR points (rects[side]) as a rigid plate on four
    load cells shares it (`rigid_plate_shares`). The readings sum to the sole's load; eq 8 on them gives its CoP
    inside the FSR rectangle and the rectangle's edge beyond it."""
    n = raw.size // 2
    out = np.zeros((2, 4))
    for side in range(2):
        load, cx, cy = sole_load(raw[side * n:(side + 1) * n], xpos, xmat, foot_bodies[side])
        if load > 0.0:
            out[side] = load * rigid_plate_shares(cx, cy, rects[side])
    return out


@njit(cache=True)
def servo_ramp(ctrl: np.ndarray, target: np.ndarray, max_step: np.ndarray, n: int) -> np.ndarray:
    """The setpoints of the next physics steps while they ramp towards `target` (rad), at most `max_step` (rad per
    step) per joint: row k is ctrl after k + 1 steps of ctrl += clip(target - ctrl, -max_step, max_step). The rows
    stop (at most n of them) once every setpoint equals its target; an empty array when ctrl already does (or n <= 0).
    The ramp is worked out at the start of a tick from ctrl: if MuJoCo changed ctrl during the tick (its automatic
    reset after a diverged step, which the models' tests rule out), the remaining rows would not follow."""
    rows = np.empty((max(n, 0), ctrl.size))
    c = ctrl.copy()
    k = 0
    while k < n:
        moving = False
        for j in range(c.size):
            if abs(target[j] - c[j]) > 0.0:
                moving = True
                break
        if not moving:
            break
        for j in range(c.size):
            c[j] += min(max(target[j] - c[j], -max_step[j]), max_step[j])
        rows[k] = c
        k += 1
    return rows[:k]


def fsr_rectangle_m(fsr_pos_m) -> tuple[float, float, float, float]:  # noqa: ANN001 (RobotSpec.fsr_pos_m)
    """(x_rear, x_front, y_right, y_left) of a foot's 4 FSR points (FSR_ORDER fl, fr, rl, rr; ankle frame, m),
    which must form a rectangle (the models place them so)."""
    (fl, fr, rl, rr) = (np.asarray(p, dtype=float) for p in fsr_pos_m)
    if not (fl[0] == fr[0] and rl[0] == rr[0] and fl[1] == rl[1] and fr[1] == rr[1] and fl[0] > rl[0]
            and fl[1] > fr[1]):
        raise ValueError(f"the FSR points must form a rectangle in FSR order (fl, fr, rl, rr), got {fsr_pos_m}")
    return float(rl[0]), float(fl[0]), float(fr[1]), float(fl[1])


class Physics:
    """MjModel/MjData of one robot's scene with named readings, 100 Hz servo control and ground truth."""

    def __init__(self, robot: str | RobotSpec = "nao_like", obstacles: Sequence[Box] = (),
                 servo_speed_limit: bool = True, mass_scale: float = 1.0, friction_mu: float | None = None):
        self.spec: RobotSpec = get_robot(robot)
        self.obstacles = tuple(obstacles)
        self.mjspec = build_spec(self.spec, self.obstacles, mass_scale, friction_mu)  # faults: see build_spec
        self.model = self.mjspec.compile()
        self.data = mujoco.MjData(self.model)  # never replaced: the views below are of its arrays
        self._ctrl, self._sensordata, self._xmat = self.data.ctrl, self.data.sensordata, self.data.xmat
        self._xpos = self.data.xpos
        self.servo_speed_limit = servo_speed_limit
        m = self.model
        names = [m.actuator(i).name for i in range(m.nu)]
        if tuple(names) != self.spec.actuator_names:
            raise RuntimeError(f"{self.spec.name}: model actuators {names} differ from the spec")
        # each foot's sole-load sensor: its contacts' (found, force, position, normal), read by `fsr_readings`
        data = mujoco.mjtConDataField
        fields = sum(1 << int(f) for f in (data.mjCONDATA_FOUND, data.mjCONDATA_FORCE, data.mjCONDATA_POS,
                                           data.mjCONDATA_NORMAL))
        sole_ids = [m.sensor(self.spec.sole_load_sensor(s)).id for s in SIDES]
        dims = {int(m.sensor_dim[i]) for i in sole_ids}
        if ({int(m.sensor_type[i]) for i in sole_ids} != {int(mujoco.mjtSensor.mjSENS_CONTACT)}
                or {int(m.sensor_intprm[i, 0]) for i in sole_ids} != {fields} or len(dims) != 1
                or dims.pop() % SOLE_FIELDS):
            raise RuntimeError(f"{self.spec.name}: the sole-load sensors must be contact sensors with "
                               f'data="found force pos normal"')
        self._sole_dim = int(m.sensor_dim[sole_ids[0]])
        sole_adr = np.concatenate([m.sensor_adr[i] + np.arange(self._sole_dim) for i in sole_ids])
        self._foot_bodies = np.array([m.body(self.spec.foot_body(s)).id for s in SIDES])
        fsr_names = [n for s in SIDES for n in self.spec.fsr_sensors(s)]  # left then right, FSR_ORDER
        self.fsr_sites = [m.site(n).id for n in fsr_names]  # markers of the FSR points (no sensing of their own)
        self._fsr_rects = np.array([fsr_rectangle_m(self.spec.fsr_pos_m(s)) for s in SIDES])
        self._sole_geoms = [m.geom(f"{s}_foot_collision").id for s in SIDES]
        self._acc_adr = m.sensor(self.spec.imu_acc_sensor).adr[0]
        self._gyro_adr = m.sensor(self.spec.imu_gyro_sensor).adr[0]
        self._imu_xmat = self.data.site_xmat[int(m.sensor_objid[m.sensor(self.spec.imu_gyro_sensor).id])]  # a view
        self._physics_dt_s = float(m.opt.timestep)
        self._imu_quat = np.zeros(4)  # the IMU site's orientation at the state the sensor data describe
        self._imu_quat_before = np.zeros(4)  # ... and at the start of the last step() call
        self._tick_gyro = np.zeros(3)  # the mean angular rate (IMU frame) over the last step() call
        self._tick_gyro_valid = False  # False after a reset, until a step that spans some time (then the sample)
        self._stepped = False  # whether a physics step ran since the reset (the sensor data then lag qpos by one)
        self._enc_adr = np.array([m.sensor(n).adr[0] for n in self.spec.encoder_sensors])
        # everything the robot senses in one gather: sole contacts l, r, acc (3), gyro (3), encoders
        self._sensed_adr = np.concatenate([sole_adr, self._acc_adr + np.arange(3), self._gyro_adr + np.arange(3),
                                           self._enc_adr])
        self._max_step_rad = np.asarray(self.spec.actuator_speed_rad_s) * m.opt.timestep
        self._ctrl_lo = m.actuator_ctrlrange[:, 0].copy()
        self._ctrl_hi = m.actuator_ctrlrange[:, 1].copy()
        self._target = np.zeros(m.nu)
        self.truth = Truth(self)
        self.reset()
        servo_ramp(self.data.ctrl, self._target, self._max_step_rad, 1)  # numba loads the kernel here (~0.2 s, once)
        self.fsr_all_n()  # and this one

    # -- set-up ---------------------------------------------------------------------------------------------
    def reset(self, keyframe: str | None = "home", rng: np.random.Generator | None = None,
              perturb_qpos_rad: float = 0.0, perturb_qvel: float = 0.0) -> None:
        """Reset to a keyframe (None = the model's qpos0), optionally perturbing the joint angles (uniform
        +-perturb_qpos_rad on every hinge) and velocities (uniform +-perturb_qvel on every dof, m/s or rad/s)."""
        m, d = self.model, self.data
        if keyframe is None:
            mujoco.mj_resetData(m, d)
        else:
            try:
                key = m.key(keyframe).id
            except KeyError:
                valid = ", ".join(m.key(i).name for i in range(m.nkey))
                raise KeyError(f"unknown keyframe {keyframe!r}; valid keyframes: {valid}") from None
            mujoco.mj_resetDataKeyframe(m, d, key)
        if perturb_qpos_rad or perturb_qvel:
            if rng is None:
                raise ValueError("a perturbed reset needs an explicit rng (numpy.random.Generator)")
            d.qpos[7:] += rng.uniform(-perturb_qpos_rad, perturb_qpos_rad, m.nq - 7)
            d.qvel[:] += rng.uniform(-perturb_qvel, perturb_qvel, m.nv)
            self._hold_joint_couplings()
            self._put_lowest_sole_corner_on_the_floor()
        mujoco.mj_forward(m, d)
        self._tick_gyro_valid = self._stepped = False
        self._target = d.ctrl.copy() if keyframe is not None else self.encoders_rad()
        d.ctrl[:] = self._target

    def _hold_joint_couplings(self) -> None:
        """Joint equalities (the Nao-like's HipYawPitch, l_hip_yaw == r_hip_yaw) made exact again after a perturbed
        reset, in position: MuJoCo's joint1 - its qpos0 = polynomial (eq_data[:5]) of joint2 - its qpos0 (a
        constant without joint2). Otherwise the constraint snaps them together in the first steps. The velocities
        are left as perturbed (up to 2 x PERTURB_QVEL = 0.1 rad/s apart), which the constraint reconciles within
        a few ms: setting them too would change every recorded episode for an effect far below the floor impact
        fixed here."""
        m, d = self.model, self.data
        for e in range(m.neq):
            if m.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or not m.eq_active0[e]:
                continue
            a1 = m.jnt_qposadr[m.eq_obj1id[e]]
            j2 = m.eq_obj2id[e]
            x = d.qpos[m.jnt_qposadr[j2]] - m.qpos0[m.jnt_qposadr[j2]] if j2 >= 0 else 0.0
            d.qpos[a1] = m.qpos0[a1] + sum(c * x**i for i, c in enumerate(m.eq_data[e, :5]))

    def sole_centres_m(self) -> np.ndarray:
        """(2, 3) world position of each sole box's centre, left then right (MjData.geom_xpos; ground truth)."""
        return self.data.geom_xpos[self._sole_geoms]

    def sole_corners_m(self) -> np.ndarray:
        """(2, 3, 4): [foot (left, right), axis (x, y, z), corner (front-left, front-right, rear-left, rear-right of
        the box)] world positions of the 4 bottom corners of each sole, m, from the current kinematics (ground
        truth: what stands on the floor or a step)."""
        m, d = self.model, self.data
        out = np.empty((2, 3, 4))
        for i, g in enumerate(self._sole_geoms):
            hx, hy, hz = m.geom_size[g]
            rot = d.geom_xmat[g].reshape(3, 3)
            for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
                out[i, :, k] = d.geom_xpos[g] + rot @ np.array([sx * hx, sy * hy, -hz])
        return out

    def _put_lowest_sole_corner_on_the_floor(self) -> None:
        """Move the base up or down so that the lowest of the 8 sole corners is at z = 0 after a perturbed reset
        (perturbed hinges left a sole up to ~1.4 mm in the floor or above it: an impact at the start instead of the
        intended small offset)."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        d.qpos[2] -= float(self.sole_corners_m()[:, 2, :].min())

    # -- control --------------------------------------------------------------------------------------------
    def set_targets_rad(self, targets: np.ndarray) -> None:
        """Commanded joint angles (rad), actuator order; clipped to each joint's range."""
        t = np.asarray(targets, dtype=float)
        if t.shape != (self.model.nu,):
            raise ValueError(f"expected {self.model.nu} targets (spec.actuator_names), got shape {t.shape}")
        self._target = clip(t, self._ctrl_lo, self._ctrl_hi)

    @property
    def targets_rad(self) -> np.ndarray:
        return self._target.copy()

    def step(self, n: int = 1, after_each=None) -> None:  # noqa: ANN001 (a callable of no arguments)
        """n physics steps (1 ms each) towards the current targets. after_each(): called after every one of them
        (sim3d.identify records the truth at each); the gyro's mean rate is the one over all n either way."""
        m, d, ctrl, mj_step = self.model, self.data, self._ctrl, mujoco.mj_step
        mujoco.mju_mat2Quat(self._imu_quat_before, self._imu_xmat)
        t_before = d.time - (self._physics_dt_s if self._stepped else 0.0)  # the state the sensor data describe
        left = n
        if self.servo_speed_limit:
            for row in servo_ramp(ctrl, self._target, self._max_step_rad, n):
                ctrl[:] = row
                mj_step(m, d)
                left -= 1
                if after_each is not None:
                    after_each()
        if left > 0:  # setpoints reached: the remaining steps in one call (same result, less Python overhead)
            ctrl[:] = self._target
            if after_each is None:
                mj_step(m, d, nstep=left)
            else:
                for _ in range(left):
                    mj_step(m, d)
                    after_each()
        if n > 0:  # the mean rate between the states the sensor data described before and after (an integrating gyro)
            self._stepped = True
            interval_s = (d.time - self._physics_dt_s) - t_before  # 0 for one step right after a reset
            self._tick_gyro_valid = interval_s > 0.0
            if self._tick_gyro_valid:
                mujoco.mju_mat2Quat(self._imu_quat, self._imu_xmat)
                mujoco.mju_subQuat(self._tick_gyro, self._imu_quat, self._imu_quat_before)
                self._tick_gyro /= interval_s

    def tick(self) -> None:
        """One control tick (spec.control_steps physics steps = 10 ms)."""
        self.step(self.spec.control_steps)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    # -- what the robot senses ------------------------------------------------------------------------------
    def _fsr_from(self, raw: np.ndarray) -> np.ndarray:
        """(2, 4) FSR readings (N) from the two sole sensors' contact slots: see `fsr_readings`."""
        return fsr_readings(raw, self._xpos, self._xmat, self._foot_bodies, self._fsr_rects)

    def sole_load(self, side: str) -> tuple[float, float, float]:
        """(load N, CoP x m, CoP y m in the ankle frame) of one sole, before it is shared among the FSRs: what a
        perfect plate would measure (see `sole_load`); the FSR readings are this, split."""
        i = SIDES.index(check_side(side))
        raw = self.data.sensordata[self._sensed_adr[i * self._sole_dim:(i + 1) * self._sole_dim]]
        return sole_load(raw, self._xpos, self._xmat, int(self._foot_bodies[i]))

    def sole_contacts_found(self, side: str) -> int:
        """How many contacts the sole's sensor matched (more than its slots: the weakest were not read)."""
        i = SIDES.index(check_side(side))
        return int(self.data.sensordata[self._sensed_adr[i * self._sole_dim]])

    @property
    def sole_contact_slots(self) -> int:
        return self._sole_dim // SOLE_FIELDS

    def fsr_n(self, side: str) -> np.ndarray:
        """The 4 FSR readings (N) of one foot in FSR order fl, fr, rl, rr: the load along the sole's normal."""
        i = 4 * SIDES.index(check_side(side))
        return self.fsr_all_n()[i:i + 4]

    def sensed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(fsr_n("l"), fsr_n("r"), imu_acc_m_s2(), the gyro, encoders_rad()) from one copy of the sensor data (the
        per-tick read). Like all of MuJoCo's sensor data after mj_step, they describe the state at the start of the
        last physics step, 1 ms before `time_s` and qpos (a 1 ms sensing delay, not corrected). The gyro is the
        IMU's mean angular rate (IMU frame, rad/s) since the previous read's state, over the last `step` call
        (the rotation between the IMU site's orientations then and now, over the time between them), as an IMU
        that integrates its rate between readouts delivers it; right after a reset, MuJoCo's instantaneous gyro
        (imu_gyro_rad_s). A point sample at 100 Hz aliases the walk's impacts: integrated alone over 8 s of
        walking it drifted 28-44 mrad from MuJoCo's torso pitch, the mean rate 0.2-6 mrad (both robots, flat
        ground and a 2 mm step, open loop, seed 0)."""
        v = self._sensordata[self._sensed_adr]
        k = 2 * self._sole_dim
        fsr = self._fsr_from(v[:k])
        gyro = self._tick_gyro.copy() if self._tick_gyro_valid else v[k + 3:k + 6]
        return fsr[0], fsr[1], v[k:k + 3], gyro, v[k + 6:]

    def fsr_all_n(self) -> np.ndarray:
        """All 8: left (fl, fr, rl, rr) then right."""
        return self._fsr_from(self.data.sensordata[self._sensed_adr[:2 * self._sole_dim]]).ravel()

    def imu_acc_m_s2(self) -> np.ndarray:
        """Accelerometer (IMU site frame): +g along z when upright and still."""
        return self.data.sensordata[self._acc_adr:self._acc_adr + 3].copy()

    def imu_gyro_rad_s(self) -> np.ndarray:
        return self.data.sensordata[self._gyro_adr:self._gyro_adr + 3].copy()

    def encoders_rad(self) -> np.ndarray:
        """Joint angles (rad) in actuator order."""
        return self.data.sensordata[self._enc_adr].copy()

    def encoder_rad(self, joint: str) -> float:
        return float(self.data.sensor(f"{joint}_pos").data[0])

    # -- health ---------------------------------------------------------------------------------------------
    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far (name -> count), only the non-zero ones."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out
