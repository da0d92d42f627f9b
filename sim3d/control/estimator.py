"""Steady-state Kalman filter over the paper's state (x, xdot, xddot, w, t), section V.

State (paper units): x_mm (CoM relative to the support-foot centre, forward), xdot_mm_s, xddot_mm_s2, w_mm (CoM to
swing-foot centre), t_ms (time in the walk cycle, wraps at T). One tick = lip.action_dt_ms (10 ms).

Prediction (filterpy's `predict_steadystate`, x <- F x + B u) with the LIP equations of the simulator:
  eqs 1-2  x' = x + xdot dt + xddot dt^2/2,  xdot' = xdot + xddot dt
  eq 3     xddot' = g (x' - p) / h   -- the linear-inverted-pendulum form of g sin(theta) cos(theta) with
           theta = atan((x - p)/h); it is linear in the state, as filterpy's F needs (at |x - p| = 110 mm and
           h = 300 mm it is 13 % larger than the exact eq 3; usual single-support values are far smaller)
  eq 4     w' = w + d,   eq 5  t' = t + dt (wrapped at T)
  with u = (p_mm, d_mm, 1): p the measured CoP pivot (eq 9, relative to the foot centre), d the swing-foot step.
Support exchange (eqs 6-7, x <- -w, w <- -x) is NOT triggered by t: the gait calls `exchange_support(foot)` when
the coronal CoP switches the support foot, which also re-synchronises t to 0 (right support starts) or T/2 (left),
as section V-A describes.

Correction (filterpy's `update_steadystate`, x <- x + K (z - H x)) with H = I (5x5) and
  z = (x from kinematics, xdot from kinematics, xddot from the accelerometer, w from kinematics, t).
xdot is sim3d.control.observe's CoM velocity relative to the support foot (gyro + differenced encoders through the
Pinocchio Jacobian) when the observer gives one, else the difference of successive x (the earlier observation; it
carries the tilt filter's correction steps into xdot: 43-66 mm/s RMS error while walking, against the Jacobian
velocity's figures in tests/test_estimator_walk.py, where they are measured).
The DEFAULT gain is the paper's constant gain [0.5 0.5 0.5 0 0], read as the diagonal K = diag(0.5, 0.5, 0.5, 0, 0)
on H = I: x, xdot, xddot move halfway to their observations each tick; t is never corrected (pure prediction), w is
set by `w_source`. It is the default because it is what the paper ran on both robots AND because the DARE gain
from measured noise (`MEASURED_NOISE`, gain='dare' with noise=MEASURED_NOISE[robot]) was not better in the same
runs (x RMS within 0.11 mm, xdot RMS 0.7-2.5 mm/s worse in all four robot x walk cases; replayed
readings of 2 walks x 4 seeds x 15 s per robot; measured at commit 7f918d9, before the gait's speed calibration,
and no tool in tools/ repeats it). `dare_gain` gives the
steady-state gain for stated noise levels (`DareNoise`) on the (x, xdot, xddot) block only: w and t have no
process noise and no observation in the paper's filter, so their rows stay 0 either way.

Faults: an observation that is None or not finite gets zero innovation for that tick (equivalent to gain 0 in that
column), a missing/NaN pivot is replaced by the last valid one, and `degraded` / `degraded_reasons` say so for the
tick. The estimate itself can never become NaN through a bad reading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from filterpy.kalman import KalmanFilter, predict_steadystate, update_steadystate
from numba import njit

from lipctl.params import W_RATIO, LipParams
from sim3d.robot.sensors import Foot

STATE_NAMES: tuple[str, ...] = ("x_mm", "xdot_mm_s", "xddot_mm_s2", "w_mm", "t_ms")
PAPER_GAIN: tuple[float, ...] = (0.5, 0.5, 0.5, 0.0, 0.0)  # section V, diagonal on H = I
W_SOURCES: tuple[str, ...] = ("rule", "kinematic", "model")
W_RULE, W_KINEMATIC = W_SOURCES.index("rule"), W_SOURCES.index("kinematic")  # after_update's w_mode values
OBSERVATION_NAMES: tuple[str, ...] = ("x_kin", "xdot_kin", "xddot_imu", "w_kin")  # the first four of z


def lip_matrices(lip: LipParams) -> tuple[np.ndarray, np.ndarray]:
    """F (5x5) and B (5x3) of the linear prediction x' = F x + B u, u = (p_mm, d_mm, 1); units as STATE_NAMES."""
    dt_ms = lip.action_dt_ms
    dt = dt_ms / 1000.0  # s: velocities are per second, accelerations per second^2
    w2 = lip.g_mm_s2 / lip.h_mm  # omega^2 (1/s^2)
    F = np.zeros((5, 5))
    F[0, :3] = (1.0, dt, 0.5 * dt * dt)
    F[1, :3] = (0.0, 1.0, dt)
    F[2, :3] = w2 * F[0, :3]  # xddot' = w2 (x' - p), x' from the first row
    F[3, 3] = 1.0
    F[4, 4] = 1.0
    B = np.zeros((5, 3))
    B[2, 0] = -w2  # pivot
    B[3, 1] = 1.0  # eq 4: w' = w + d
    B[4, 2] = dt_ms  # eq 5: t' = t + dt
    return F, B


@dataclass(frozen=True)
class DareNoise:
    """Noise levels (standard deviations per 10 ms tick) for the optional DARE gain. The defaults are stated
    assumptions for the older differenced-x velocity observation, not fits; `MEASURED_NOISE` holds measured ones.

    process_*: how far the full robot departs from the LIP prediction per tick (pushes, double support, servo
    compliance): x 0.05 mm, xdot 2 mm/s, xddot 300 mm/s^2.
    meas_*: x from encoders + IMU tilt through kinematics 1 mm (about 3 mrad of tilt or encoder error over a
    300 mm lever), xdot by differencing that x 1.41 mm / 10 ms = 141 mm/s, xddot from the torso accelerometer
    500 mm/s^2 (it sees the torso, not the CoM, plus tilt errors that leak g into x).
    """

    process_x_mm: float = 0.05
    process_xdot_mm_s: float = 2.0
    process_xddot_mm_s2: float = 300.0
    meas_x_mm: float = 1.0
    meas_xdot_mm_s: float = 141.0
    meas_xddot_mm_s2: float = 500.0

    def q(self) -> np.ndarray:
        return np.diag([self.process_x_mm, self.process_xdot_mm_s, self.process_xddot_mm_s2]) ** 2

    def r(self) -> np.ndarray:
        return np.diag([self.meas_x_mm, self.meas_xdot_mm_s, self.meas_xddot_mm_s2]) ** 2


# Measured (not assumed) noise, per robot: 2 walks (marking time, 100 mm/s forward) x 4 seeds x 15 s with the shipped
# balance / forward policies on and prods (Nao-like 4 N, Cycloid-like 2 N, 100 ms every 3 s), first second left out;
# measured at commit 7f918d9, before the gait's speed calibration (4be536a), by a script that was not kept.
# process_*: std of truth(k) - F truth(k-1) - B u over single-support ticks, truth = (MuJoCo x, CoM velocity, the
#   gradient of that velocity), u the eq-9 pivot from the FSRs -- how far the robot departs from the LIP per tick;
# meas_*: std of observation - truth for sim3d.control.observe.KinematicObserver's defaults (foot-flat pitch, Jacobian
#   velocity) -- x_kin, xdot_kin, xddot_imu.
MEASURED_NOISE: dict[str, DareNoise] = {
    "nao_like": DareNoise(process_x_mm=0.13, process_xdot_mm_s=2.2, process_xddot_mm_s2=660.0,
                          meas_x_mm=0.92, meas_xdot_mm_s=14.1, meas_xddot_mm_s2=496.0),
    "cycloid_like": DareNoise(process_x_mm=0.13, process_xdot_mm_s=6.8, process_xddot_mm_s2=1040.0,
                              meas_x_mm=0.42, meas_xdot_mm_s=15.3, meas_xddot_mm_s2=1208.0),
}


def dare_gain(lip: LipParams, noise: DareNoise | None = None) -> np.ndarray:
    """Steady-state Kalman gain (5x5, on H = I) from scipy.linalg.solve_discrete_are on the (x, xdot, xddot) block.

    P = DARE(F^T, H^T, Q, R) is the a-priori covariance, K = P H^T (H P H^T + R)^-1 (library-notes.md section 5).
    Rows and columns of w and t are 0, as in the paper's gain.
    """
    noise = DareNoise() if noise is None else noise
    F, _ = lip_matrices(lip)
    F3, H3 = F[:3, :3], np.eye(3)
    P = scipy.linalg.solve_discrete_are(F3.T, H3.T, noise.q(), noise.r())
    K3 = P @ H3.T @ np.linalg.inv(H3 @ P @ H3.T + noise.r())
    K = np.zeros((5, 5))
    K[:3, :3] = K3
    return K


def gain_matrix(gain: str | np.ndarray | tuple[float, ...], lip: LipParams,
                noise: DareNoise | None = None) -> np.ndarray:
    """'paper' (the default diag(0.5, 0.5, 0.5, 0, 0)), 'dare' (`dare_gain` with `noise`, default `DareNoise()`;
    e.g. noise=MEASURED_NOISE['nao_like']), a 5-vector (diagonal) or a 5x5 matrix."""
    if isinstance(gain, str):
        if gain == "paper":
            return np.diag(PAPER_GAIN)
        if gain == "dare":
            return dare_gain(lip, noise)
        raise ValueError(f"unknown gain {gain!r}; valid: 'paper', 'dare', a 5-vector or a 5x5 matrix")
    K = np.asarray(gain, dtype=float)
    if K.shape == (5,):
        K = np.diag(K)
    if K.shape != (5, 5) or not np.all(np.isfinite(K)):
        raise ValueError(f"gain must be a finite 5-vector or 5x5 matrix, got shape {K.shape}")
    return K


class LipStateEstimator:
    """The paper's steady-state Kalman filter on a filterpy `KalmanFilter` (state as STATE_NAMES, mm / ms units).
    `kf` holds F, B, H, K and x; each tick runs filterpy's steady-state functions (`filterpy.kalman.
    predict_steadystate` / `update_steadystate`, the arithmetic of the KalmanFilter methods of those names without
    their bookkeeping copies of x, P and z, which nothing here reads) on them.

    Per control tick: `predict(pivot_mm, d_mm, swing_on_floor)` then `update(x_kin_mm=..., xddot_imu_mm_s2=...)`
    (or `step`), and `exchange_support(foot)` whenever the gait switches the support foot.

    w_source: the paper's gain never corrects w, so where does it come from?
      'kinematic' (default): w = w_kin, the swing-foot centre measured from the encoders + tilt (the same
        observation chain as x_kin), whenever it is finite; otherwise the prediction. Equivalent to gain 1 on w.
        It is the default because w becomes x at every support exchange (eq 6): measured while walking (both
        robots, marking time and forward, 4 seeds; at commit 7f918d9, before the gait's speed calibration, when
        the ControlLoop's gait still planned w from its own x), w RMS error 0.3-1.1 mm against 9.5-17 mm with
        'rule', and x RMS error 0.4-1.1 mm against 0.9-2.4 mm.
      'rule': the gait's hard-coded swing-foot rule, w = x / W_RATIO after every update (section V-B,
        w = x / 1.2). Exact only if the gait puts the swing foot there and it stays there until the exchange
        (the ControlLoop's gait aims the swing foot at w = x / 1.2 from this estimate's x by default, w_rule_x
        'estimate', with foot placement off; the foot gets there only at the end of its swing).
      'model': eq 4 only (w + d from `predict`, foot placement by the policy), corrected by w_kin with K[3, 3].
    """

    def __init__(
        self,
        lip: LipParams,
        gain: str | np.ndarray | tuple[float, ...] = "paper",
        x0: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0),
        w_source: str = "kinematic",
        noise: DareNoise | None = None,
    ) -> None:
        self.lip = lip
        self.dt_ms = lip.action_dt_ms
        F, B = lip_matrices(lip)
        kf = KalmanFilter(dim_x=5, dim_z=5, dim_u=3)
        kf.F, kf.B, kf.H = F, B, np.eye(5)
        kf.K = gain_matrix(gain, lip, noise)  # filterpy's K defaults to zeros: always set it
        self.kf = kf
        if w_source not in W_SOURCES:
            raise ValueError(f"unknown w_source {w_source!r}; valid: {', '.join(W_SOURCES)}")
        self._w_source = w_source
        # which observations (OBSERVATION_NAMES) are reported when missing: those the gain (fixed from here on)
        # or the w source uses
        self._report_missing = tuple(bool(kf.K[:, i].any()) or (i == 3 and w_source == "kinematic")
                                     for i in range(len(OBSERVATION_NAMES)))
        self._period_ms = lip.period_ms
        self._w_mode = W_SOURCES.index(w_source)  # for after_update
        self._u = np.array([[0.0], [0.0], [1.0]])
        self._z = np.zeros((5, 1))
        self.reset(x0)  # eq 9: the right foot supports in the first half of the cycle

    # ---- state access
    @property
    def state(self) -> np.ndarray:
        """(x_mm, xdot_mm_s, xddot_mm_s2, w_mm, t_ms) as a flat copy."""
        return self.kf.x[:, 0].copy()

    @property
    def w_source(self) -> str:
        """Where w comes from (W_SOURCES; fixed at construction, as is which missing observations are reported)."""
        return self._w_source

    def values(self) -> list[float]:
        """(x_mm, xdot_mm_s, xddot_mm_s2, w_mm, t_ms) as a list of floats."""
        return self.kf.x[:, 0].tolist()

    x_mm = property(lambda self: float(self.kf.x[0, 0]))
    xdot_mm_s = property(lambda self: float(self.kf.x[1, 0]))
    xddot_mm_s2 = property(lambda self: float(self.kf.x[2, 0]))
    w_mm = property(lambda self: float(self.kf.x[3, 0]))
    t_ms = property(lambda self: float(self.kf.x[4, 0]))

    @property
    def gain(self) -> np.ndarray:
        return self.kf.K.copy()

    def reset(self, x0: tuple[float, float, float, float, float], support: Foot = "r") -> None:
        """Start again from x0 on `support`: the state, the held pivot and the fault record as after construction."""
        self.kf.x = np.asarray(x0, dtype=float).reshape(5, 1)
        self.support: Foot = support
        self._last_pivot_mm = 0.0  # held when a pivot is missing
        self._swing_on_floor = False  # the last predict's: update moves w with its correction of x then
        self._last_x_kin_mm: float | None = None
        self.degraded = False
        self.degraded_reasons: tuple[str, ...] = ()
        self._reasons: list[str] = []
        self.degraded_ticks = 0

    def note_degraded(self, reason: str) -> None:
        """Record a fault found outside the filter (e.g. a dead FSR) for this tick."""
        self._reasons.append(reason)

    # ---- filter steps
    def predict(self, pivot_mm: float | None, d_mm: float = 0.0, swing_on_floor: bool = False) -> None:
        """Eqs 1-5 with the measured CoP pivot (mm from the support-foot centre); starts a new tick.

        d_mm: how far w moves this tick besides the CoM (eq 4's d, or the gait's own move of the swing foot).
        swing_on_floor: the swing foot kept its place on the floor over the tick being predicted (the gait's
        GaitState.swing_on_floor), so w also falls back as the CoM moves on, here and by `update`'s correction of
        x: w <- w - (x' - x), as lipctl's LIP outside its swing window. False: the swing foot in the air goes with
        the CoM."""
        if pivot_mm is None or not math.isfinite(pivot_mm):
            self._reasons.append(f"pivot {pivot_mm!r}: held last valid {self._last_pivot_mm:.1f} mm")
            pivot_mm = self._last_pivot_mm
        else:
            self._last_pivot_mm = float(pivot_mm)
        if not math.isfinite(d_mm):
            self._reasons.append(f"d {d_mm!r}: used 0")
            d_mm = 0.0
        u, kf = self._u, self.kf  # u = (pivot, d, 1): filled in place, filterpy only reads it
        u[0, 0], u[1, 0] = pivot_mm, d_mm
        x_before_mm = float(kf.x[0, 0])
        x = kf.x = predict_steadystate(kf.x, kf.F, u, kf.B)
        x[4, 0] = x[4, 0] % self._period_ms  # eq 5 wrap: if t >= T then t -= T
        self._swing_on_floor = bool(swing_on_floor)
        if swing_on_floor:
            x[3, 0] -= x[0, 0] - x_before_mm

    def update(
        self,
        x_kin_mm: float | None = None,
        xddot_imu_mm_s2: float | None = None,
        w_kin_mm: float | None = None,
        xdot_kin_mm_s: float | None = None,
    ) -> None:
        """Correction from the observations that are available this tick; missing or non-finite ones are skipped.

        xdot_kin_mm_s: sim3d.control.observe's kinematic CoM velocity; when None, the difference of successive finite
        x_kin (reset at every support exchange).
        """
        kf, z = self.kf, self._z  # z: a skipped component has zero innovation (filterpy only reads it)
        x = kf.x
        good_x = x_kin_mm is not None and math.isfinite(x_kin_mm)
        if xdot_kin_mm_s is None and good_x and self._last_x_kin_mm is not None:
            xdot_kin_mm_s = (x_kin_mm - self._last_x_kin_mm) / (self.dt_ms / 1000.0)
        self._last_x_kin_mm = float(x_kin_mm) if good_x else None
        skipped = innovation_z(z, x, _nan_if_none(x_kin_mm), _nan_if_none(xdot_kin_mm_s),
                               _nan_if_none(xddot_imu_mm_s2), _nan_if_none(w_kin_mm))
        if skipped:
            for i, v in enumerate((x_kin_mm, xdot_kin_mm_s, xddot_imu_mm_s2, w_kin_mm)):
                if skipped & (1 << i) and self._report_missing[i] and not (i == 1 and good_x):
                    # (no xdot right after a (re)start is normal)
                    self._reasons.append(f"{OBSERVATION_NAMES[i]} {'missing' if v is None else v}: skipped")
        kf.x = update_steadystate(x, z, kf.K, kf.H)  # a new array: x stays the prior
        if self._swing_on_floor:  # the foot on the floor keeps its place under the corrected CoM too
            kf.x[3, 0] -= kf.x[0, 0] - x[0, 0]
        if not after_update(kf.x, self._period_ms, self._w_mode, _nan_if_none(w_kin_mm), W_RATIO):
            # cannot happen with finite inputs and gain: the last line of defence
            self._reasons.append("non-finite estimate: kept the prior")
            kf.x = x
        self.degraded_reasons = tuple(self._reasons)
        self.degraded = bool(self._reasons)
        self.degraded_ticks += int(self.degraded)
        self._reasons = []

    def step(
        self,
        pivot_mm: float | None,
        x_kin_mm: float | None = None,
        xddot_imu_mm_s2: float | None = None,
        w_kin_mm: float | None = None,
        d_mm: float = 0.0,
        xdot_kin_mm_s: float | None = None,
        swing_on_floor: bool = False,
    ) -> np.ndarray:
        """predict + update; returns the new state."""
        self.predict(pivot_mm, d_mm, swing_on_floor)
        self.update(x_kin_mm, xddot_imu_mm_s2, w_kin_mm, xdot_kin_mm_s)
        return self.state

    def exchange_support(self, new_support: Foot) -> None:
        """Eqs 6-7 when the support foot switches to `new_support` ('l' or 'r'); t <- 0 (right) or T/2 (left)."""
        if new_support not in ("l", "r"):
            raise ValueError(f"support foot must be 'l' or 'r', got {new_support!r}")
        x = self.kf.x
        x[0, 0], x[3, 0] = -x[3, 0], -x[0, 0]
        x[4, 0] = 0.0 if new_support == "r" else 0.5 * self.lip.period_ms
        self.support = new_support
        self._last_x_kin_mm = None  # x_kin jumps with the support foot: no differencing across it


def _nan_if_none(v: float | None) -> float:
    return math.nan if v is None else float(v)


@njit(cache=True)
def innovation_z(z: np.ndarray, x: np.ndarray, x_kin: float, xdot_kin: float, xddot_imu: float, w_kin: float) -> int:
    """z (5, 1) for the update: the observations (NaN: none), the prediction x (5, 1) in place of each missing one
    and of t; returns a bit per skipped observation (OBSERVATION_NAMES order)."""
    skipped = 0
    for i, v in enumerate((x_kin, xdot_kin, xddot_imu, w_kin)):
        if math.isfinite(v):
            z[i, 0] = v
        else:
            z[i, 0] = x[i, 0]
            skipped |= 1 << i
    z[4, 0] = x[4, 0]
    return skipped


@njit(cache=True)
def after_update(x: np.ndarray, period_ms: float, w_mode: int, w_kin: float, w_ratio: float) -> bool:
    """After filterpy's update: t wrapped at T, w by its source (W_RULE: w = x / w_ratio,
    W_KINEMATIC: w_kin when it is finite, else as updated); returns whether the state is finite."""
    x[4, 0] = x[4, 0] % period_ms
    if w_mode == W_RULE:  # the gait's hard-coded swing-foot rule w = x / 1.2 (section V-B)
        x[3, 0] = x[0, 0] / w_ratio
    elif w_mode == W_KINEMATIC and math.isfinite(w_kin):
        x[3, 0] = w_kin
    for i in range(5):
        if not math.isfinite(x[i, 0]):
            return False
    return True
