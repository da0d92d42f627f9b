"""The estimator's observations from what the robot senses, and the matching ground truth for evaluation.

Sensed (what the filter may use):
- torso roll from the IMU: a complementary filter (`ImuTiltFilter`) that integrates the gyro and pulls slowly toward
  the gravity direction seen by the accelerometer (yaw is unobservable without a compass and is not needed: x is
  measured along the walking direction, the torso's heading);
- torso pitch (pitch_source 'foot', the default): the gyro's pitch rate (its mean over the tick,
  sim3d.robot.physics.Physics.sensed) integrated and pulled (gain
  `foot_pitch_gain` 0.05 per tick, a 0.2 s time constant) toward the pitch the encoders give with the support foot
  flat on the ground -- section V: "the support foot is assumed to be close to flat on the ground" -- except while
  the foot-flat pitch and the gyro-carried one differ by more than a gate (`FOOT_TILT_GATE_RAD`: the foot stands
  across an edge or rolls), when the gyro alone carries it, less the bias the pull has estimated (`pitch_update`).
  The accelerometer's pitch (pitch_source 'imu', the filter above) sees the walk's fore-aft accelerations as tilt: its
  pitch error was 10-16 mrad RMS while walking, i.e. 2.7-3.4 mm of x over the ~250 mm lever, against 4-6 mrad
  for the foot-flat pitch (the true support-foot pitch), measured on both robots (marking time and 100 mm/s, 4 seeds,
  prods; at commit 7f918d9, before the gait's speed calibration). Roll stays from the accelerometer: the feet roll
  by 28-35 mrad while rocking, so foot-flat would be worse there, and roll hardly changes x;
- x_kin (mm): CoM minus support-foot centre along the walking direction, from the encoders plus that tilt through
  Pinocchio (sim3d.robot.kinematics): the base is put at the origin with the roll/pitch above and zero yaw, the joints
  at the encoder angles; the CoM and the support foot's centre (RobotSpec.foot_centre_m) are then compared (with the
  TRUE tilt this x equals the ground truth to 1e-13 mm: all of x_kin's error is the tilt's);
- xdot_kin (mm/s): the CoM's velocity relative to the support-foot centre, J(q) v through Pinocchio with v = the
  gyro (torso rate, body frame) and the differenced encoders (joint rates over the last tick), base linear velocity
  0 (it cancels in the difference). Differencing x_kin instead adds the tilt filter's correction steps to the
  velocity (k x tilt error / 10 ms: 0.02 x 0.1 rad / 0.01 s = 0.2 rad/s, ~50 mm/s over the lever). Measured error
  against the true CoM velocity: 17-31 mm/s RMS, against 50-68 for the difference, in the same runs (most of what
  is left comes from the encoders' 10 ms difference, ~5 mm/s with the true joint rates, and from the support
  exchange, when the gait's support foot is already unloading);
- w_kin (mm): swing-foot centre minus CoM, the same way;
- xddot_imu (mm/s^2): the accelerometer rotated into the gravity-aligned frame by the estimated tilt, minus g, forward
  component (the torso's acceleration, taken as the CoM's).

Ground truth (evaluation only, `true_x_mm`, `true_w_mm`): MuJoCo's whole-body CoM minus the true support-foot
centre, along that foot's heading.

Units: SI inside (m, rad), the paper's mm at the outputs (names say so).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sim3d.control.slots import Slot
from sim3d.robot.sensors import SensorReadings
from sim3d.robot.specs import SIDES, RobotSpec, get_robot


@njit(cache=True)
def rot_rp(roll: float, pitch: float) -> np.ndarray:
    """R = Ry(pitch) Rx(roll): body -> gravity-aligned frame with zero yaw."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


def tilt_from_acc(acc_m_s2: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) of the gravity direction seen by an accelerometer at rest (+g along the body z upright)."""
    ax, ay, az = (float(v) for v in acc_m_s2)
    return _tilt_from_acc(ax, ay, az)


@njit(cache=True)
def _tilt_from_acc(ax: float, ay: float, az: float) -> tuple[float, float]:
    return math.atan2(ay, az), math.atan2(-ax, math.hypot(ay, az))


# ImuTiltFilter's state slots
T_ROLL, T_PITCH, T_TICKS, T_INITIALISED, T_BAD_TICKS = range(5)
N_TILT = T_BAD_TICKS + 1


ROLL_ACC_GAIN = 0.005  # ImuTiltFilter's pull of the roll toward the accelerometer's, per tick (its docstring)


class ImuTiltFilter:
    """Complementary filter for torso roll and pitch (rad) at the control rate.

    Each tick: integrate the gyro through the Euler-angle kinematics, then move the pitch `acc_gain` and the roll
    `roll_acc_gain` of the way toward the accelerometer's tilt (pitch 0.02 at 100 Hz: a 0.5 s time constant, long
    against the walk's 0.24 s steps, so the walk's accelerations average out while gyro bias cannot accumulate; roll
    0.005, 2 s: the coronal rocking's lateral accelerations, a few m/s^2 at the walk's 2 Hz, read as tilt, and at
    0.02 the roll was 31-37 mrad RMS off on both robots walking at 100 mm/s, 11-22 mrad at 0.005, seed 0, the
    controller on; the 'foot' pitch turns the gyro into the gravity frame with this roll, ROLL_ACC_GAIN). For the
    first `startup_ticks` (20 = 0.2 s) the gain is `startup_gain` (0.2), so that a first reading taken while the
    robot settles does not linger. Readings that are not finite are skipped (the filter holds / integrates what it
    has) and counted in `bad_ticks`. The update is compiled (`tilt_update`) on the state vector `v`.
    """

    roll = Slot(T_ROLL)
    pitch = Slot(T_PITCH)
    ticks = Slot(T_TICKS, int)
    initialised = Slot(T_INITIALISED, bool)
    bad_ticks = Slot(T_BAD_TICKS, int)

    def __init__(self, dt_s: float = 0.01, acc_gain: float = 0.02, startup_gain: float = 0.2,
                 startup_ticks: int = 20, roll_acc_gain: float = ROLL_ACC_GAIN) -> None:
        self.dt_s, self.acc_gain, self.startup_gain, self.startup_ticks = dt_s, acc_gain, startup_gain, startup_ticks
        self.roll_acc_gain = roll_acc_gain
        self.v = np.zeros(N_TILT)

    def reset(self) -> None:
        self.v[:] = 0.0

    def update(self, acc_m_s2: np.ndarray, gyro_rad_s: np.ndarray) -> tuple[float, float]:
        tilt_update(self.v, self.dt_s, self.acc_gain, self.roll_acc_gain, self.startup_gain, self.startup_ticks,
                    np.ascontiguousarray(acc_m_s2, dtype=float), np.ascontiguousarray(gyro_rad_s, dtype=float))
        return float(self.v[T_ROLL]), float(self.v[T_PITCH])


@njit(cache=True)
def all_finite(a: np.ndarray) -> bool:
    for x in a.flat:
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True)
def tilt_update(v: np.ndarray, dt_s: float, acc_gain: float, roll_acc_gain: float, startup_gain: float,
                startup_ticks: int, acc: np.ndarray, gyr: np.ndarray) -> None:
    """One ImuTiltFilter tick on its state vector v (T_* slots)."""
    acc_ok = all_finite(acc) and math.sqrt(((0.0 + acc[0] * acc[0]) + acc[1] * acc[1]) + acc[2] * acc[2]) > 1.0
    gyr_ok = all_finite(gyr)
    if not (acc_ok and gyr_ok):
        v[T_BAD_TICKS] += 1.0
    if v[T_INITIALISED] == 0.0:
        if acc_ok:
            v[T_ROLL], v[T_PITCH] = _tilt_from_acc(acc[0], acc[1], acc[2])
            v[T_INITIALISED] = 1.0
        return
    roll, pitch = v[T_ROLL], v[T_PITCH]
    if gyr_ok:
        p, q, r = gyr[0], gyr[1], gyr[2]
        cr, sr = math.cos(roll), math.sin(roll)
        tp = math.tan(pitch)
        roll += dt_s * (p + sr * tp * q + cr * tp * r)
        pitch += dt_s * (cr * q - sr * r)
    if acc_ok:
        ar, ap = _tilt_from_acc(acc[0], acc[1], acc[2])
        starting = v[T_TICKS] < startup_ticks
        roll += (startup_gain if starting else roll_acc_gain) * (ar - roll)
        pitch += (startup_gain if starting else acc_gain) * (ap - pitch)
    v[T_ROLL], v[T_PITCH] = roll, pitch
    v[T_TICKS] += 1.0


class KinematicObservation(NamedTuple):
    """One tick's observations for sim3d.control.estimator (mm, mm/s^2); None where a reading was unusable."""

    x_kin_mm: float | None
    w_kin_mm: float | None
    xddot_imu_mm_s2: float | None
    roll_rad: float
    pitch_rad: float
    support: str
    xdot_kin_mm_s: float | None = None  # CoM velocity relative to the support foot (None: no previous encoders)


PITCH_SOURCES: tuple[str, ...] = ("foot", "imu")


class KinematicObserver:
    """x, xdot, w and xddot observations from encoders + IMU through Pinocchio (never from ground truth).

    pitch_source: 'foot' (default; gyro + support foot flat, see the module docstring) or 'imu' (the accelerometer
    complementary filter alone, as before). velocity: False leaves xdot_kin None (the estimator then differences
    x_kin, as before).
    """

    def __init__(self, robot: str | RobotSpec = "nao_like", pitch_source: str = "foot", foot_pitch_gain: float = 0.05,
                 velocity: bool = True, foot_tilt_gate_rad: float | None = None):
        import pinocchio  # only needed here (true_x_mm and friends work without it)

        from sim3d.robot.kinematics import Kinematics

        self._pin = pinocchio
        if pitch_source not in PITCH_SOURCES:
            raise ValueError(f"unknown pitch_source {pitch_source!r}; valid: {', '.join(PITCH_SOURCES)}")
        if not 0.0 < foot_pitch_gain <= 1.0:
            raise ValueError(f"foot_pitch_gain must be in (0, 1], got {foot_pitch_gain}")
        self.spec = get_robot(robot)
        self.kin = Kinematics(self.spec)
        self.tilt = ImuTiltFilter(dt_s=self.spec.control_dt_s)
        self.pitch_source = pitch_source
        self.foot_pitch_gain = foot_pitch_gain  # per control tick
        self.foot_tilt_gate_rad = (FOOT_TILT_GATE_RAD.get(self.spec.name, math.inf) if foot_tilt_gate_rad is None
                                   else float(foot_tilt_gate_rad))
        if not self.foot_tilt_gate_rad > 0.0:
            raise ValueError(f"foot_tilt_gate_rad must be positive (inf: never), got {self.foot_tilt_gate_rad}")
        self.velocity = velocity
        self._foot_fid = {s: self.kin.frame_id(self.spec.foot_body(s)) for s in SIDES}
        self._centre = {s: np.asarray(self.spec.foot_centre_m(s), dtype=float) for s in SIDES}
        # per support foot: (its frame, the other's, their placements, their centres in their frames);
        # the placements are live references into the Pinocchio data (as is _vcom), read after each update
        d = self.kin.data
        self._feet_of = {s: (self._foot_fid[s], self._foot_fid[o], d.oMf[self._foot_fid[s]], d.oMf[self._foot_fid[o]],
                             self._centre[s], self._centre[o]) for s, o in (("l", "r"), ("r", "l"))}
        self._vcom = d.vcom[0]
        self._pitch_foot = np.zeros(N_PITCH)  # the 'foot' pitch filter's state (pitch_update, P_* slots)
        n = len(self.spec.actuator_names)
        self._prev_enc = np.zeros(n)  # the last finite encoder reading, for the joint rates, if _has_prev
        self._has_prev = False
        self._last_pitch_rad = math.nan
        self._q = self.kin.neutral()  # the observer's configuration and velocity, filled in place each tick
        self._v = np.zeros(self.kin.model.nv)

    def reset(self) -> None:
        self.tilt.reset()
        self._pitch_foot[:] = 0.0
        self._has_prev = False
        self._last_pitch_rad = math.nan

    @property
    def pitch_rad(self) -> float:
        """The torso pitch (rad) the last observation used (NaN before the first)."""
        return self._last_pitch_rad

    @property
    def support_foot_tilted(self) -> bool:
        """Whether, at the last tick, the support foot's flat-foot pitch disagreed with the gyro's (pitch_update)."""
        return bool(self._pitch_foot[P_TILTED])

    def foot_flat_pitch_rad(self, encoders_rad: np.ndarray, support: str) -> float:
        """Torso pitch (rad, the Ry of rot_rp) that puts the support foot's sole flat, from the encoders alone."""
        q = self.kin.q_from_angles(np.asarray(encoders_rad, dtype=float))  # base at the origin, upright
        return foot_flat_pitch(self._upright_foot_rot(q, support))

    def _upright_foot_rot(self, q: np.ndarray, support: str) -> np.ndarray:
        """The support foot's rotation for q (its base at the origin, upright): the joints, then only that frame."""
        fid, _, pose, _, _, _ = self._feet_of[support]
        self._pin.forwardKinematics(self.kin.model, self.kin.data, q)
        self._pin.updateFramePlacement(self.kin.model, self.kin.data, fid)
        return pose.rotation

    def observe(self, readings: SensorReadings, support: str) -> KinematicObservation:
        """Observations for this tick; `support` is the gait's current support foot ('l' or 'r')."""
        pin, m, d, q, v, tilt = self._pin, self.kin.model, self.kin.data, self._q, self._v, self.tilt
        acc = np.ascontiguousarray(readings.imu_acc_m_s2, dtype=float)
        gyro = np.ascontiguousarray(readings.imu_gyro_rad_s, dtype=float)
        enc = np.ascontiguousarray(readings.encoders_rad, dtype=float)
        ok = observe_start(tilt.v, tilt.dt_s, tilt.acc_gain, tilt.roll_acc_gain, tilt.startup_gain,
                           tilt.startup_ticks, acc, gyro, enc, q, self.kin.actuator_q_idx)
        enc_ok, gyro_ok = bool(ok & ENC_OK), bool(ok & GYRO_OK)
        foot_pitch = self.pitch_source == "foot"
        fid, other, sup_pose, other_pose, centre, other_centre = self._feet_of[support]
        has_ref = foot_pitch and enc_ok  # then the flat-foot pitch of the support foot's upright rotation
        foot_rot = self._upright_foot_rot(q, support) if has_ref else _ID3
        moving = enc_ok and self.velocity and self._has_prev and gyro_ok
        pitch = observe_pose(self._pitch_foot, foot_pitch, has_ref, foot_rot, tilt.v, gyro_ok, enc_ok, moving, gyro,
                             enc, self._prev_enc, q, v, self.kin.actuator_v_idx, tilt.dt_s, self.foot_pitch_gain,
                             self.foot_tilt_gate_rad)
        roll = float(tilt.v[T_ROLL])
        self._last_pitch_rad = pitch
        self._has_prev = enc_ok  # no joint rates across a lost reading
        if enc_ok:
            if moving:  # forward kinematics (to first order) and the CoM (and its velocity)
                com = pin.centerOfMass(m, d, q, v, False)
            else:
                com = pin.centerOfMass(m, d, q, False)
            pin.updateFramePlacement(m, d, fid)  # only the feet's frames are read
            pin.updateFramePlacement(m, d, other)
            if moving:  # the support foot frame's velocity, (linear, angular)
                vcom, v_foot = self._vcom, pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
            else:
                vcom, v_foot = _ZERO3, _ZERO6
            x_kin, w_kin, xdot, xddot = observe_finish(
                sup_pose.rotation, sup_pose.act(centre), other_pose.act(other_centre),
                com, centre, moving, vcom, v_foot, roll, pitch, acc, bool(ok & ACC_OK))
        else:
            x_kin = w_kin = xdot = math.nan
            xddot = xddot_imu_mm_s2(roll, pitch, acc) if ok & ACC_OK else math.nan
        return KinematicObservation(  # NaN (v != v): None
            None if x_kin != x_kin else x_kin, None if w_kin != w_kin else w_kin,
            None if xddot != xddot else xddot, roll, pitch, support, None if xdot != xdot else xdot)


ENC_OK, GYRO_OK, ACC_OK = 1, 2, 4  # observe_start's bits: the encoders / gyro / accelerometer read numbers


@njit(cache=True)
def observe_start(tv: np.ndarray, dt_s: float, acc_gain: float, roll_acc_gain: float, startup_gain: float,
                  startup_ticks: int, acc: np.ndarray, gyro: np.ndarray, enc: np.ndarray, q: np.ndarray,
                  q_idx: np.ndarray) -> int:
    """The tilt filter's tick (tilt_update on tv) and, when the encoders read numbers, q upright at the origin with
    the joints at the encoder angles (upright_q); returns the ENC_OK | GYRO_OK | ACC_OK bits that hold."""
    tilt_update(tv, dt_s, acc_gain, roll_acc_gain, startup_gain, startup_ticks, acc, gyro)
    ok = 0
    if all_finite(enc):
        upright_q(q, enc, q_idx)
        ok |= ENC_OK
    if all_finite(gyro):
        ok |= GYRO_OK
    if all_finite(acc):
        ok |= ACC_OK
    return ok


@njit(cache=True)
def observe_pose(pitch_state: np.ndarray, foot_pitch: bool, has_ref: bool, foot_rot: np.ndarray, tv: np.ndarray,
                 gyro_ok: bool, enc_ok: bool, moving: bool, gyro: np.ndarray, enc: np.ndarray, prev_enc: np.ndarray,
                 q: np.ndarray, v: np.ndarray, v_idx: np.ndarray, dt_s: float, gain: float,
                 tilt_gate_rad: float) -> float:
    """The torso pitch (the 'foot' pitch filter's, pitch_update, pulled toward the foot-flat pitch of the support
    foot's rotation foot_rot in an upright base's frame when has_ref and the foot seems flat, else carried by the
    gyro; or the tilt filter's) and, with the encoders read, q and v for it (tilted_state); returns the pitch
    (rad)."""
    roll, pitch = tv[T_ROLL], tv[T_PITCH]
    if foot_pitch:
        ref = foot_flat_pitch(foot_rot) if has_ref else math.nan
        pitch = pitch_update(pitch_state, ref, pitch, gyro_ok, gyro, roll, dt_s, gain, tilt_gate_rad)
    if enc_ok:
        tilted_state(q, v, roll, pitch, enc, prev_enc, gyro, v_idx, dt_s, moving)
    return pitch


@njit(cache=True)
def observe_finish(rot: np.ndarray, centre_sup: np.ndarray, centre_swing: np.ndarray, com: np.ndarray,
                   centre_in_foot: np.ndarray, moving: bool, vcom: np.ndarray, v_foot: np.ndarray, roll: float,
                   pitch: float, acc: np.ndarray, acc_ok: bool) -> tuple[float, float, float, float]:
    """(x_kin, w_kin, xdot_kin, xddot_imu): foot_relative_mm (v_foot: the support foot frame's velocity, linear
    then angular) and xddot_imu_mm_s2 (NaN without an accelerometer reading)."""
    x, w, xdot = foot_relative_mm(rot, centre_sup, centre_swing, com, centre_in_foot, moving, vcom, v_foot[:3],
                                  v_foot[3:])
    return x, w, xdot, (xddot_imu_mm_s2(roll, pitch, acc) if acc_ok else math.nan)


_ZERO3 = np.zeros(3)
_ZERO6 = np.zeros(6)
_ID3 = np.asfortranarray(np.eye(3))  # a rotation of Pinocchio's layout, for observe_finish without encoders


@njit(cache=True)
def foot_flat_pitch(foot_rot: np.ndarray) -> float:
    """The torso pitch (rad) that puts a foot flat, from its rotation in an upright base's frame (the base in the
    foot's frame is the transpose: its [2, 0] is foot_rot[0, 2])."""
    return -math.asin(max(-1.0, min(1.0, foot_rot[0, 2])))


@njit(cache=True)
def upright_q(q: np.ndarray, enc: np.ndarray, q_idx: np.ndarray) -> None:
    """Pinocchio q with the base at the origin, upright, and the joints at the encoder angles (actuator order)."""
    q[0:3] = 0.0
    q[3], q[4], q[5], q[6] = 0.0, 0.0, 0.0, 1.0
    for i in range(enc.size):
        q[q_idx[i]] = enc[i]


# pitch_update's gate (rad): the support foot counts as not flat while its flat-foot pitch and the gyro-carried pitch
# differ by more. Measured by `python tools/edge_bias.py` (2 mm step trials, on and off, 4 seeds; x_est - x_true
# while the support sole touches floor and step) and its --height 0 (flat ground), with the gyro read as its mean
# rate over the tick (sim3d.robot.physics.Physics.sensed; the point sample drifted 4 mrad/s, which the foot-flat pull
# had to hide and so dragged the pitch onto a tilted sole): Nao-like, no gate +3.3 / +3.6 mm (on / off) on the edge,
# 8 mrad -1.2 / +0.9 mm, 0.2 mm RMS flat either way; Cycloid-like, no gate +2.1 / +2.3 mm, 8 mrad -0.2 / +0.7 mm,
# 0.4-0.5 mm RMS flat (0.5-0.6 mm without the gate). Before, with the sampled gyro, the gate made the Cycloid's flat
# tracking worse (its accelerometer pitch is biased while walking) and it had none. (Those numbers are from before
# the walk at the commanded speed and from when an open gate pulled toward the accelerometer; with the gyro carrying
# the pitch across the edge, pitch_update, `python -m tools.edge_bias --seeds 20` gives -0.10 / -0.08 mm on the
# edge for the Nao-like and -0.40 / -0.37 for the Cycloid-like, on / off.)
FOOT_TILT_GATE_RAD: dict[str, float] = {"nao_like": 0.008, "cycloid_like": 0.008}


# The 'foot' pitch filter's state slots (pitch_update): the pitch (rad), whether it has started, for how many ticks
# in a row the foot-flat pitch has disagreed with it beyond the gate (0: the foot is held as flat; the count goes
# on after GATE_MAX_TICKS, when the pull has resumed, and on ticks without a gyro reading), the ticks since the
# start, the gyro's pitch-rate bias estimate (rad/s)
P_PITCH, P_STARTED, P_TILTED, P_TICKS, P_BIAS = range(5)
N_PITCH = P_BIAS + 1

# For the first GATE_START_TICKS (0.5 s) there is no gate: the pitch is pulled toward the foot-flat one whatever
# their difference. A perturbed reset can leave a sole off the floor by a fraction of a degree; the filter's first
# value (the foot-flat pitch then) is off by that, and once the foot settled flat the gate would hold the difference
# as a tilted foot for good.
GATE_START_TICKS = 50
# While the gate is open the pitch is carried by the gyro alone (less its estimated bias), for at most
# GATE_MAX_TICKS in a row (2 s: longer than a sole stands across an edge, the Nao-like's 162 mm sole over a 2 mm edge
# up to 1.2 s); a disagreement that outlasts it is taken for the pitch's own error and pulled toward the foot-flat
# pitch (section V's assumption) again.
GATE_MAX_TICKS = 200
# The gyro's bias is estimated while the foot is flat (the pull's integral: bias -= BIAS_GAIN * innovation each
# tick, rad/s per rad of innovation; with the 0.05 pull it settles in about 2.3 s), so that the gyro can carry the
# pitch across an edge under SENSOR_NOISE's 0.01 rad/s bias. A bias above gate x pull / dt (0.04 rad/s, 2.3 deg/s)
# holds the pitch beyond the gate before it is learnt: the gate stays open, and after GATE_MAX_TICKS the pull holds
# the pitch (README, known limitations). The bias is also corrected during the first GATE_START_TICKS, from a first
# value that may be off (a few mrad/s for some seconds after a perturbed start); both left for a re-baseline.
BIAS_GAIN = 0.02


@njit(cache=True)
def pitch_update(state: np.ndarray, ref: float, imu_pitch: float, gyro_ok: bool, gyro: np.ndarray, roll: float,
                 dt_s: float, gain: float, tilt_gate_rad: float) -> float:
    """The 'foot' pitch filter (state: the P_* slots). The gyro's pitch rate, turned into the gravity frame with the
    tilt filter's roll and less the estimated bias, is integrated (not when gyro_ok is False); then, while the
    foot-flat pitch `ref` (NaN: none this tick) and the carried pitch agree within tilt_gate_rad, the pitch is pulled
    by `gain` toward ref and the bias is corrected (BIAS_GAIN). Where they differ by more, the support foot is not
    flat (it stands across an edge, or rolls on its toe or heel: the encoders then put the torso where a flat foot
    would have it, the gyro does not follow): P_TILTED counts the ticks in a row and the gyro alone carries the
    pitch, for at most GATE_MAX_TICKS of them (with no gyro reading the pull goes on regardless, and within
    GATE_START_TICKS of the start there is no gate). Its first value is ref, or the accelerometer's pitch
    (`imu_pitch`) without one. Returns the new pitch (rad).

    Before (commit a2afd8e) an open gate pulled the pitch toward the accelerometer's, and it latched: the
    Cycloid-like's accelerometer pitch is 20-25 mrad off while it walks with the controller on (the walk's
    accelerations read as tilt), the pull took the pitch there while its sole straddled a 2 mm edge, and on top of
    the step, its foot flat and the foot-flat pitch right to 1 mrad, the two still differed by more than the gate:
    open 92 % of those ticks, the pitch 27 mrad and x 5 mm off (4 seeds, instrumented). The gyro alone needs the
    roll it is turned with: with the tilt filter's roll at its old gain the Cycloid-like's gyro-integrated pitch
    drifted 6.9 mrad/s on a 2 mm step trial with the controller on and 4.3 mrad/s on a flat walk at 100 mm/s (seed
    0; 1.1 and 0.7 with the true roll; its torso yaws at 0.66 rad/s RMS), hence ROLL_ACC_GAIN."""
    if state[P_STARTED] == 0.0:
        state[P_PITCH], state[P_STARTED] = (imu_pitch if math.isnan(ref) else ref), 1.0
        return state[P_PITCH]
    state[P_TICKS] += 1.0
    if gyro_ok:
        state[P_PITCH] += dt_s * (math.cos(roll) * gyro[1] - math.sin(roll) * gyro[2] - state[P_BIAS])
    if math.isnan(ref):
        return state[P_PITCH]
    innovation = ref - state[P_PITCH]
    if abs(innovation) > tilt_gate_rad and state[P_TICKS] > GATE_START_TICKS:
        state[P_TILTED] += 1.0  # ticks in a row
        if gyro_ok and state[P_TILTED] <= GATE_MAX_TICKS:
            return state[P_PITCH]  # the gyro alone
    else:
        state[P_TILTED] = 0.0
        if gyro_ok:  # the bias of a rate it read
            state[P_BIAS] -= BIAS_GAIN * innovation
    state[P_PITCH] += gain * innovation
    return state[P_PITCH]


@njit(cache=True)
def tilted_state(q: np.ndarray, v: np.ndarray, roll: float, pitch: float, enc: np.ndarray, prev_enc: np.ndarray,
                 gyro: np.ndarray, v_idx: np.ndarray, dt_s: float, moving: bool) -> None:
    """q's base turned to Ry(pitch) Rx(roll) (its joints already at enc: upright_q), and with `moving` v = the gyro
    (Pinocchio's free-flyer angular velocity is in the body frame, as the gyro's) and the differenced encoders;
    enc is kept in prev_enc for the next tick's rates."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    q[3], q[4], q[5], q[6] = cp * sr, sp * cr, -sp * sr, cp * cr  # (x, y, z, w) of Ry(pitch) Rx(roll)
    if moving:
        v[:] = 0.0
        v[3:6] = gyro
        for i in range(enc.size):
            v[v_idx[i]] = (enc[i] - prev_enc[i]) / dt_s
    prev_enc[:] = enc


@njit(cache=True)
def foot_relative_mm(rot: np.ndarray, centre_sup: np.ndarray, centre_swing: np.ndarray, com: np.ndarray,
                     centre_in_foot: np.ndarray, moving: bool, vcom: np.ndarray, v_lin: np.ndarray,
                     v_ang: np.ndarray) -> tuple[float, float, float]:
    """(x_kin, w_kin, xdot_kin) in mm (xdot NaN unless `moving`) along the support foot's heading (its frame's x
    axis, rot's first column, made horizontal): CoM minus support-foot centre, swing-foot centre minus CoM, and the
    CoM velocity minus the support-foot centre's (v_lin + v_ang x (rot centre_in_foot), the frame's velocity)."""
    heading = _heading(rot)
    x = np.array([com[0] - centre_sup[0], com[1] - centre_sup[1]])
    w = np.array([centre_swing[0] - com[0], centre_swing[1] - com[1]])
    xdot = math.nan
    if moving:
        b = np.dot(rot, centre_in_foot)
        a0, a1, a2 = v_ang[0], v_ang[1], v_ang[2]
        cross = np.array([a1 * b[2] - a2 * b[1], a2 * b[0] - a0 * b[2], a0 * b[1] - a1 * b[0]])
        v_centre = v_lin + cross
        rel = np.array([vcom[0] - v_centre[0], vcom[1] - v_centre[1]])
        xdot = 1000.0 * np.dot(rel, heading)
    return 1000.0 * np.dot(x, heading), 1000.0 * np.dot(w, heading), xdot


@njit(cache=True)
def xddot_imu_mm_s2(roll: float, pitch: float, acc: np.ndarray) -> float:
    """The accelerometer's specific force turned into the gravity-aligned frame (rot_rp), forward component (mm/s^2)."""
    return 1000.0 * np.dot(rot_rp(roll, pitch), acc)[0]


@njit(cache=True)
def _heading(rot: np.ndarray) -> np.ndarray:
    """Unit horizontal direction of a frame's x axis (the walking direction of a foot)."""
    h = np.array([rot[0, 0], rot[1, 0]])
    n = math.sqrt(np.dot(h, h))
    return h / n if n > 1e-9 else np.array([1.0, 0.0])


# ---- ground truth (MuJoCo) -------------------------------------------------------------------------------------


def true_foot_centre_m(phys, side: str) -> np.ndarray:  # noqa: ANN001 (sim3d.robot.physics.Physics)
    """World position of the support-foot centre (RobotSpec.foot_centre_m in the true foot pose)."""
    return phys.truth.foot_pos_m(side) + phys.truth.foot_rot(side) @ np.asarray(phys.spec.foot_centre_m(side))


def true_x_mm(phys, support: str) -> float:  # noqa: ANN001
    """Ground-truth x: MuJoCo CoM minus the support-foot centre along that foot's heading (mm)."""
    d = phys.truth.com_m() - true_foot_centre_m(phys, support)
    return 1000.0 * float(np.dot(d[:2], _heading(phys.truth.foot_rot(support))))


def true_w_mm(phys, support: str) -> float:  # noqa: ANN001
    """Ground-truth w: swing-foot centre minus CoM along the support foot's heading (mm)."""
    swing = "r" if support == "l" else "l"
    d = true_foot_centre_m(phys, swing) - phys.truth.com_m()
    return 1000.0 * float(np.dot(d[:2], _heading(phys.truth.foot_rot(support))))


def true_xdot_mm_s(phys, support: str) -> float:  # noqa: ANN001
    """Ground-truth CoM velocity along the support foot's heading (mm/s)."""
    return 1000.0 * float(np.dot(phys.truth.com_vel_m_s()[:2], _heading(phys.truth.foot_rot(support))))
