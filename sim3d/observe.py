"""The estimator's observations from what the robot senses, and the matching ground truth for evaluation.

Sensed (what the filter may use):
- torso roll from the IMU: a complementary filter (`ImuTiltFilter`) that integrates the gyro and pulls slowly toward
  the gravity direction seen by the accelerometer (yaw is unobservable without a compass and is not needed: x is
  measured along the walking direction, the torso's heading);
- torso pitch (pitch_source 'foot', the default): the gyro's pitch rate integrated and pulled (gain
  `foot_pitch_gain` 0.05 per tick, a 0.2 s time constant) toward the pitch the encoders give with the support foot
  flat on the ground -- section V: "the support foot is assumed to be close to flat on the ground". The
  accelerometer's pitch (pitch_source 'imu', the filter above) sees the walk's fore-aft accelerations as tilt: its
  pitch error was 10-16 mrad RMS while walking, i.e. 2.7-3.4 mm of x over the ~250 mm lever, against 4-6 mrad
  for the foot-flat pitch (the true support-foot pitch), measured on both robots (marking time and 100 mm/s, 4 seeds,
  prods; at commit 7f918d9, before the gait's speed calibration). Roll stays from the accelerometer: the feet roll
  by 28-35 mrad while rocking, so foot-flat would be worse there, and roll hardly changes x;
- x_kin (mm): CoM minus support-foot centre along the walking direction, from the encoders plus that tilt through
  Pinocchio (sim3d.kinematics): the base is put at the origin with the roll/pitch above and zero yaw, the joints at
  the encoder angles; the CoM and the support foot's centre (RobotSpec.foot_centre_m) are then compared (with the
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
from dataclasses import dataclass

import numpy as np

from sim3d.robots import SIDES, RobotSpec, get_robot
from sim3d.sensors import SensorReadings


def rot_rp(roll: float, pitch: float) -> np.ndarray:
    """R = Ry(pitch) Rx(roll): body -> gravity-aligned frame with zero yaw."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


def tilt_from_acc(acc_m_s2: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) of the gravity direction seen by an accelerometer at rest (+g along the body z upright)."""
    ax, ay, az = acc_m_s2
    return math.atan2(ay, az), math.atan2(-ax, math.hypot(ay, az))


@dataclass
class ImuTiltFilter:
    """Complementary filter for torso roll and pitch (rad) at the control rate.

    Each tick: integrate the gyro through the Euler-angle kinematics, then move `acc_gain` of the way toward the
    accelerometer's tilt (acc_gain 0.02 at 100 Hz: a 0.5 s time constant, long against the walk's 0.24 s steps,
    so the sway accelerations average out while gyro bias cannot accumulate). For the first `startup_ticks`
    (20 = 0.2 s) the gain is `startup_gain` (0.2), so that a first reading taken while the robot settles does not
    linger. Readings that are not finite are skipped (the filter holds / integrates what it has) and counted in
    `bad_ticks`.
    """

    dt_s: float = 0.01
    acc_gain: float = 0.02
    startup_gain: float = 0.2
    startup_ticks: int = 20
    ticks: int = 0
    roll: float = 0.0
    pitch: float = 0.0
    initialised: bool = False
    bad_ticks: int = 0

    def reset(self) -> None:
        self.roll = self.pitch = 0.0
        self.initialised = False
        self.bad_ticks = 0
        self.ticks = 0

    def update(self, acc_m_s2: np.ndarray, gyro_rad_s: np.ndarray) -> tuple[float, float]:
        acc = [float(v) for v in acc_m_s2]
        gyr = [float(v) for v in gyro_rad_s]
        acc_ok = all(map(math.isfinite, acc)) and math.sqrt(sum(v * v for v in acc)) > 1.0
        gyr_ok = all(map(math.isfinite, gyr))
        if not (acc_ok and gyr_ok):
            self.bad_ticks += 1
        if not self.initialised:
            if acc_ok:
                self.roll, self.pitch = tilt_from_acc(acc)
                self.initialised = True
            return self.roll, self.pitch
        if gyr_ok:
            p, q, r = gyr
            cr, sr = math.cos(self.roll), math.sin(self.roll)
            tp = math.tan(self.pitch)
            self.roll += self.dt_s * (p + sr * tp * q + cr * tp * r)
            self.pitch += self.dt_s * (cr * q - sr * r)
        if acc_ok:
            ar, ap = tilt_from_acc(acc)
            k = self.startup_gain if self.ticks < self.startup_ticks else self.acc_gain
            self.roll += k * (ar - self.roll)
            self.pitch += k * (ap - self.pitch)
        self.ticks += 1
        return self.roll, self.pitch


@dataclass(frozen=True)
class KinematicObservation:
    """One tick's observations for sim3d.estimator (mm, mm/s^2); None where a reading was unusable."""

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
                 velocity: bool = True):
        import pinocchio  # only needed here (true_x_mm and friends work without it)

        from sim3d.kinematics import Kinematics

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
        self.velocity = velocity
        self._foot_fid = {s: self.kin.frame_id(self.spec.foot_body(s)) for s in SIDES}
        self._feet = tuple(self._foot_fid.values())
        self._centre = {s: np.asarray(self.spec.foot_centre_m(s), dtype=float) for s in SIDES}
        self._pitch_foot: float | None = None  # rad, the 'foot' pitch filter's state
        self._prev_enc: np.ndarray | None = None  # last finite encoder reading, for the joint rates

    def reset(self) -> None:
        self.tilt.reset()
        self._pitch_foot = None
        self._prev_enc = None

    def foot_flat_pitch_rad(self, encoders_rad: np.ndarray, support: str) -> float:
        """Torso pitch (rad, the Ry of rot_rp) that puts the support foot's sole flat, from the encoders alone."""
        q = self.kin.q_from_angles(np.asarray(encoders_rad, dtype=float))  # base at the origin, upright
        pin, m, d = self._pin, self.kin.model, self.kin.data
        pin.forwardKinematics(m, d, q)  # the joints, then only the support foot's frame
        r_base = pin.updateFramePlacement(m, d, self._foot_fid[support]).rotation.T  # base in a flat-foot frame
        return -math.asin(max(-1.0, min(1.0, float(r_base[2, 0]))))

    def _pitch(self, enc: np.ndarray | None, gyro: np.ndarray | None, roll: float, imu_pitch: float,
               support: str) -> float:
        """The 'foot' pitch filter: gyro pitch rate integrated (gyro None: not finite), pulled toward the
        foot-flat pitch (enc None: not finite)."""
        ref = self.foot_flat_pitch_rad(enc, support) if enc is not None else None
        if self._pitch_foot is None:
            self._pitch_foot = ref if ref is not None else imu_pitch
            return self._pitch_foot
        if gyro is not None:
            _, q, r = gyro.tolist()
            self._pitch_foot += self.tilt.dt_s * (math.cos(roll) * q - math.sin(roll) * r)
        if ref is not None:
            self._pitch_foot += self.foot_pitch_gain * (ref - self._pitch_foot)
        return self._pitch_foot

    def _centres_and_com(self):
        """The feet's centres and the CoM from the frames and CoM Pinocchio last computed: (centres {side: (3,)},
        com (3,)), in the frame of q's base (the gravity-aligned, zero-yaw torso frame at the origin in `observe`)."""
        data = self.kin.data
        return {s: data.oMf[f].act(self._centre[s]) for s, f in self._foot_fid.items()}, data.com[0].copy()

    def com_vel_rel_support_m_s(self, q: np.ndarray, v: np.ndarray, support: str) -> np.ndarray:
        """CoM velocity minus the support-foot centre's velocity (m/s, the frame of q's base); also updates the
        frame placements and data.com for q."""
        pin, m, d = self._pin, self.kin.model, self.kin.data
        pin.centerOfMass(m, d, q, v, False)  # forward kinematics to first order + CoM and its velocity
        self.kin.update_frames(self._feet)  # only the feet's frames are read
        fid = self._foot_fid[support]
        vf = pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        v_centre = vf.linear + _cross(vf.angular, d.oMf[fid].rotation @ self._centre[support])
        return d.vcom[0] - v_centre

    def observe(self, readings: SensorReadings, support: str) -> KinematicObservation:
        """Observations for this tick; `support` is the gait's current support foot ('l' or 'r')."""
        roll, pitch = self.tilt.update(readings.imu_acc_m_s2, readings.imu_gyro_rad_s)
        swing = "r" if support == "l" else "l"
        enc = np.asarray(readings.encoders_rad, dtype=float)
        gyro = np.asarray(readings.imu_gyro_rad_s, dtype=float)
        enc_ok = bool(np.isfinite(enc).all())
        gyro_ok = bool(np.isfinite(gyro).all())
        if self.pitch_source == "foot":
            pitch = self._pitch(enc if enc_ok else None, gyro if gyro_ok else None, roll, pitch, support)
        x_kin = w_kin = xdot_kin = None
        if enc_ok:
            prev, self._prev_enc = self._prev_enc, enc.copy()
            q = self.kin.q_from_angles(enc, base_quat_wxyz=_quat_wxyz_from_rp(roll, pitch))
            vrel = None
            if self.velocity and prev is not None and gyro_ok:
                v = np.zeros(self.kin.model.nv)
                v[3:6] = gyro  # Pinocchio's free-flyer angular velocity is in the body frame, as the gyro's
                v[self.kin.actuator_v_idx] = (enc - prev) / self.tilt.dt_s
                vrel = self.com_vel_rel_support_m_s(q, v, support)
            else:
                self.kin.forward(q, self._feet)
            centres, com = self._centres_and_com()
            heading = _heading(self.kin.data.oMf[self._foot_fid[support]].rotation)
            x_kin = 1000.0 * float(np.dot(com[:2] - centres[support][:2], heading))
            w_kin = 1000.0 * float(np.dot(centres[swing][:2] - com[:2], heading))
            if vrel is not None:
                xdot_kin = 1000.0 * float(np.dot(vrel[:2], heading))
        else:
            self._prev_enc = None  # no joint rates across a lost reading
        acc = np.asarray(readings.imu_acc_m_s2, dtype=float)
        xddot = None
        if np.isfinite(acc).all():
            a_world = rot_rp(roll, pitch) @ acc  # specific force; + g on z
            xddot = 1000.0 * float(a_world[0])  # forward (zero-yaw torso heading)
        return KinematicObservation(x_kin, w_kin, xddot, roll, pitch, support, xdot_kin)


def _quat_wxyz_from_rp(roll: float, pitch: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return (cp * cr, cp * sr, sp * cr, -sp * sr)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (numpy.cross's arithmetic, without its ~14 us of generic set-up)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _heading(rot: np.ndarray) -> np.ndarray:
    """Unit horizontal direction of a frame's x axis (the walking direction of a foot)."""
    h = np.asarray(rot)[:2, 0]
    flat = h.ravel(order="K")
    n = math.sqrt(flat.dot(flat))  # numpy.linalg.norm(h)'s arithmetic, without its ~2 us of generic set-up
    return h / n if n > 1e-9 else np.array([1.0, 0.0])


# ---- ground truth (MuJoCo) -------------------------------------------------------------------------------------


def true_foot_centre_m(phys, side: str) -> np.ndarray:  # noqa: ANN001 (sim3d.physics.Physics)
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
