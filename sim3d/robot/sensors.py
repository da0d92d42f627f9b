"""What the robot senses, turned into the quantities of the paper's section V-A.

- Eq 8: the sagittal CoP of one foot from its 4 force sensors, in mm from the ankle joint (x forward).
- Eq 9: the single-support windows (movFrac = 0.4) in which that CoP is used as the LIP pivot.
- The coronal CoP over both feet (y left, origin midway between the feet) whose zero-crossing switches the support
  foot (negative while standing on the right foot, positive on the left).
- Sensor realism switches (noise, a dead FSR, IMU bias, one control tick of latency), all OFF by default.

Units: this module works in the paper's units (mm, ms) for CoP and time, and in the sensors' own units for readings
(N, m/s^2, rad/s, rad). Nothing here imports MuJoCo: a `SensorReadings` record is filled by the physics wrapper.

FSR order everywhere in this module: (fl, fr, rl, rr) = front-left, front-right, rear-left, rear-right, as the sensor
names `s_fsr_{fl,fr,rl,rr}` of the models.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple

import numpy as np
from numba import njit

from lipctl.params import PAPER_PERIOD_MS
from sim3d.robot.specs import FSR_ORDER, SIDES

MOV_FRAC = 0.4  # section V-A: fraction of the walk cycle each foot swings
MIN_CONTACT_FORCE_N = 1.0  # below this total normal force a foot (or both feet) is "not in contact"

Foot = Literal["l", "r"]


# ----------------------------------------------------------------------------------------------------------------
# Eq 8: CoP of one foot


def foot_cop_mm(
    forces_n: np.ndarray, sensor_x_mm: np.ndarray, min_total_n: float = MIN_CONTACT_FORCE_N
) -> float | None:
    """Eq 8: p(foot) = sum(d_i f_i) / sum(f_i), mm from the ankle joint along the foot's x (forward).

    forces_n: the foot's 4 sensor readings (N); sensor_x_mm: each sensor's x distance from the ankle (mm).
    Non-finite readings (NaN, inf) are left out of both sums; negative readings (noise) count as 0 N, since a
    force sensor cannot pull. Returns None ("no contact") when the usable total force is below `min_total_n`,
    so the result is never NaN.
    """
    f = np.asarray(forces_n, dtype=float)
    d = np.asarray(sensor_x_mm, dtype=float)
    if f.shape != d.shape or f.ndim != 1:
        raise ValueError(f"forces {f.shape} and sensor positions {d.shape} must be two vectors of one length")
    p = cop_kernel(np.ascontiguousarray(f), np.ascontiguousarray(d), float(min_total_n))
    return None if math.isnan(p) else p


@njit(cache=True)
def cop_kernel(f: np.ndarray, d: np.ndarray, min_total_n: float) -> float:
    """`foot_cop_mm` compiled, NaN for None (the control loop's kernels call it)."""
    n = f.size
    fo, do = np.empty(n), np.empty(n)
    for i in range(n):
        if math.isfinite(f[i]) and math.isfinite(d[i]):
            fo[i] = f[i] if f[i] > 0.0 else 0.0  # numpy.maximum(f, 0.0)
            do[i] = d[i]
        else:
            fo[i] = do[i] = 0.0
    total = np.sum(fo)
    if not total >= min_total_n:
        return math.nan
    return np.dot(do, fo) / total


def coronal_cop_mm(
    forces_n: np.ndarray, sensor_y_mm: np.ndarray, min_total_n: float = MIN_CONTACT_FORCE_N
) -> float | None:
    """Coronal CoP over both feet (section V-A): force-weighted mean of the 8 sensors' lateral positions.

    forces_n: the 8 readings (N), e.g. left (fl, fr, rl, rr) then right (fl, fr, rl, rr); sensor_y_mm: each sensor's
    lateral (y, left positive) position relative to the point midway between the feet (mm), which the caller
    computes from kinematics. Negative while the robot stands on its right foot, positive on its left.
    Same NaN / negative handling as `foot_cop_mm`; None when both feet are (nearly) unloaded.
    """
    return foot_cop_mm(forces_n, sensor_y_mm, min_total_n)


# ----------------------------------------------------------------------------------------------------------------
# Eq 9: support-phase windows


@dataclass(frozen=True)
class SupportWindows:
    """The single-support windows of eq 9 over one walk cycle of `period_ms` (T).

    D = T (1 - 2 movFrac) is the total double-support time; the right foot supports (the left swings) for
    D/4 <= t < T/2 - D/4, the left foot for T/2 + D/4 <= t < T - D/4 (eq 9: pR = p(R) in the first window).
    With T = 480 ms and movFrac = 0.4: D = 96 ms, right [24, 216), left [264, 456) ms.
    """

    period_ms: float = PAPER_PERIOD_MS
    mov_frac: float = MOV_FRAC

    def __post_init__(self) -> None:
        if not self.period_ms > 0:
            raise ValueError(f"period must be positive, got {self.period_ms} ms")
        if not 0.0 < self.mov_frac <= 0.5:
            raise ValueError(f"movFrac must be in (0, 0.5], got {self.mov_frac}")

    @property
    def double_support_ms(self) -> float:
        """D = T (1 - 2 movFrac)."""
        return self.period_ms * (1.0 - 2.0 * self.mov_frac)

    def right_window_ms(self) -> tuple[float, float]:
        q = self.double_support_ms / 4.0
        return (q, self.period_ms / 2.0 - q)

    def left_window_ms(self) -> tuple[float, float]:
        q = self.double_support_ms / 4.0
        return (self.period_ms / 2.0 + q, self.period_ms - q)

    @functools.cached_property
    def _bounds_ms(self) -> tuple[float, float, float, float]:
        """(right start, right end, left start, left end): support_foot runs twice per control tick."""
        return self.right_window_ms() + self.left_window_ms()

    def support_foot(self, t_ms: float) -> Foot | None:
        """'r' or 'l' inside that foot's single-support window, None otherwise (double support). t wraps at T."""
        if not math.isfinite(t_ms):
            return None
        t = t_ms % self.period_ms
        r0, r1, l0, l1 = self._bounds_ms
        if r0 <= t < r1:
            return "r"
        if l0 <= t < l1:
            return "l"
        return None

    def gated_support(self, t_ms: float, gait_support: Foot | None = None) -> Foot | None:
        """support_foot(t), and with the gait's support foot given None unless it is that foot (a step that outlasts
        its window names the other foot: then there is no single-support pivot)."""
        foot = self.support_foot(t_ms)
        return foot if gait_support is None or foot == gait_support else None


# ----------------------------------------------------------------------------------------------------------------
# Readings record and realism switches


class SensorReadings(NamedTuple):
    """One control tick of what the robot senses (the sensors' own units).

    fsr_l_n, fsr_r_n: (4,) normal forces (N) in FSR_ORDER; imu_acc_m_s2: (3,) accelerometer, IMU frame (+g upright);
    imu_gyro_rad_s: (3,) gyro, IMU frame (the mean rate over the last tick: sim3d.robot.physics.Physics.sensed);
    encoders_rad: (n,) joint positions in the robot spec's actuator order; time_s: simulation time of the reading.
    """

    fsr_l_n: np.ndarray
    fsr_r_n: np.ndarray
    imu_acc_m_s2: np.ndarray
    imu_gyro_rad_s: np.ndarray
    encoders_rad: np.ndarray
    time_s: float = 0.0

    @property
    def fsr_n(self) -> np.ndarray:
        """All 8 forces: left (fl, fr, rl, rr) then right (fl, fr, rl, rr)."""
        return np.concatenate([self.fsr_l_n, self.fsr_r_n])


def read_sensors(phys) -> SensorReadings:
    """The readings of a `sim3d.robot.physics.Physics` (duck-typed, anything with its `sensed()` and `time_s`: this
    module does not import MuJoCo)."""
    fl, fr, acc, gyro, enc = phys.sensed()
    return SensorReadings(fsr_l_n=fl, fsr_r_n=fr, imu_acc_m_s2=acc, imu_gyro_rad_s=gyro, encoders_rad=enc,
                          time_s=phys.time_s)


@dataclass(frozen=True)
class SensorRealism:
    """Sensor imperfections, all OFF by default (then `SensorModel.apply` returns its input unchanged).

    Noise is zero-mean Gaussian with these standard deviations, drawn from a numpy Generator seeded by `seed`:
      fsr_noise_n (N, per sensor; FSR readings are then clipped at 0 N, as a force sensor cannot pull),
      imu_acc_noise_m_s2 (m/s^2, per axis), imu_gyro_noise_rad_s (rad/s, per axis), encoder_noise_rad (rad, per joint).
    dead_fsr: one sensor that reads 0 N from then on, named '<foot>_<pos>' e.g. 'l_fl', 'r_rr' (None = all working).
    imu_acc_bias_m_s2, imu_gyro_bias_rad_s: constant offsets (IMU frame) added to every reading.
    latency_ticks: 0 or 1; with 1 every reading is delivered one control tick (10 ms) late.
    dropout_prob: per tick and per channel group (FSRs of one foot, accelerometer, gyro, encoders), the chance
      that the whole group reads NaN for that tick (a lost packet), to exercise the NaN paths.
    fsr_dropout_prob: per tick and per foot, the chance that that foot's 4 FSRs alone read NaN (--fsr-dropout).
    """

    fsr_noise_n: float = 0.0
    imu_acc_noise_m_s2: float = 0.0
    imu_gyro_noise_rad_s: float = 0.0
    encoder_noise_rad: float = 0.0
    dead_fsr: str | None = None
    imu_acc_bias_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    imu_gyro_bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    latency_ticks: int = 0
    dropout_prob: float = 0.0
    fsr_dropout_prob: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("fsr_noise_n", "imu_acc_noise_m_s2", "imu_gyro_noise_rad_s", "encoder_noise_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite non-negative number, got {v}")
        if self.dead_fsr is not None and self.dead_fsr not in DEAD_FSR_NAMES:
            raise ValueError(f"unknown dead_fsr {self.dead_fsr!r}; valid names: {', '.join(DEAD_FSR_NAMES)}")
        for name in ("dropout_prob", "fsr_dropout_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.latency_ticks not in (0, 1):
            raise ValueError(f"latency_ticks must be 0 or 1, got {self.latency_ticks}")
        if len(self.imu_acc_bias_m_s2) != 3 or len(self.imu_gyro_bias_rad_s) != 3:
            raise ValueError("IMU biases need 3 components (x, y, z)")

    @property
    def is_ideal(self) -> bool:
        return self == replace(SensorRealism(), seed=self.seed)


DEAD_FSR_NAMES: tuple[str, ...] = tuple(f"{s}_{p}" for s in SIDES for p in FSR_ORDER)


@dataclass
class SensorModel:
    """Applies a `SensorRealism` to a stream of readings, one control tick at a time (holds the rng and the delay)."""

    realism: SensorRealism = field(default_factory=SensorRealism)

    def __post_init__(self) -> None:
        self.is_ideal = self.realism.is_ideal  # then apply returns its input
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.realism.seed)
        self._held: SensorReadings | None = None

    def apply(self, r: SensorReadings) -> SensorReadings:
        """The readings the controller gets this tick (with latency: the previous tick's, the first tick repeated)."""
        cfg = self.realism
        if self.is_ideal:
            return r
        fl = np.array(r.fsr_l_n, dtype=float)
        fr = np.array(r.fsr_r_n, dtype=float)
        acc = np.array(r.imu_acc_m_s2, dtype=float) + np.asarray(cfg.imu_acc_bias_m_s2, dtype=float)
        gyr = np.array(r.imu_gyro_rad_s, dtype=float) + np.asarray(cfg.imu_gyro_bias_rad_s, dtype=float)
        enc = np.array(r.encoders_rad, dtype=float)
        if cfg.fsr_noise_n > 0:
            fl = np.maximum(fl + self.rng.normal(0.0, cfg.fsr_noise_n, fl.shape), 0.0)
            fr = np.maximum(fr + self.rng.normal(0.0, cfg.fsr_noise_n, fr.shape), 0.0)
        if cfg.imu_acc_noise_m_s2 > 0:
            acc = acc + self.rng.normal(0.0, cfg.imu_acc_noise_m_s2, 3)
        if cfg.imu_gyro_noise_rad_s > 0:
            gyr = gyr + self.rng.normal(0.0, cfg.imu_gyro_noise_rad_s, 3)
        if cfg.encoder_noise_rad > 0:
            enc = enc + self.rng.normal(0.0, cfg.encoder_noise_rad, enc.shape)
        if cfg.dead_fsr is not None:
            foot, pos = cfg.dead_fsr.split("_")
            (fl if foot == "l" else fr)[FSR_ORDER.index(pos)] = 0.0
        if cfg.dropout_prob > 0:
            lost = self.rng.random(5) < cfg.dropout_prob
            for arr, gone in zip((fl, fr, acc, gyr, enc), lost, strict=True):
                if gone:
                    arr[:] = np.nan
        if cfg.fsr_dropout_prob > 0:  # drawn after the others: a set without it keeps its draws
            lost = self.rng.random(2) < cfg.fsr_dropout_prob
            for arr, gone in zip((fl, fr), lost, strict=True):
                if gone:
                    arr[:] = np.nan
        out = SensorReadings(fl, fr, acc, gyr, enc, r.time_s)
        if cfg.latency_ticks == 1:
            held = self._held if self._held is not None else out
            self._held = out
            return held
        return out


class FsrMonitor:
    """Finds force sensors that are not working, from the readings alone.

    - a NaN / inf reading is reported on the tick it happens;
    - a sensor is declared dead after it read exactly <= 0 N on `dead_after_loaded_ticks` ticks in a row on which
      the other three sensors of its foot carried more than `loaded_n` (a positive reading resets the count; ticks
      with the foot unloaded do not count). 150 loaded ticks (~3 s of walking): the longest legitimate zero run
      measured in closed-loop walking on both models was 51 loaded ticks (edges lift during the coronal rock).
    `update(readings)` returns this tick's problems as strings naming the sensor ('l_fl', ...), [] when all is well.
    """

    def __init__(self, loaded_n: float = 5.0, dead_after_loaded_ticks: int = 150) -> None:
        self.loaded_n = float(loaded_n)
        self.dead_after = int(dead_after_loaded_ticks)
        self.zero_run = np.zeros(8, dtype=np.int64)  # loaded ticks in a row at <= 0 N, per sensor (DEAD_FSR_NAMES)
        self.dead_flags = np.zeros(8, dtype=np.bool_)

    def update(self, r: SensorReadings) -> list[str]:
        fl = np.ascontiguousarray(r.fsr_l_n, dtype=float)
        fr = np.ascontiguousarray(r.fsr_r_n, dtype=float)
        bad = fsr_monitor_tick(self.zero_run, self.dead_flags, fl, fr, self.loaded_n, self.dead_after)
        if bad == NO_FSR_PROBLEM:
            return []
        values = np.concatenate([fl, fr]).tolist()
        problems = [f"sensor: {DEAD_FSR_NAMES[i]} reads {values[i]}" for i in range(8) if bad & (1 << i)]
        problems.extend(f"sensor: {name} dead (0 N while its foot is loaded)"
                        for name, d in zip(DEAD_FSR_NAMES, self.dead_flags.tolist(), strict=True) if d)  # sorted order
        return problems


NO_FSR_PROBLEM = 0  # fsr_monitor_tick's answer when every sensor reads a number and none is dead
ANY_FSR_DEAD = 1 << 8  # its bit for "some sensor is dead" (bits 0-7: that sensor's reading is not finite)


@njit(cache=True)
def fsr_monitor_tick(run: np.ndarray, dead: np.ndarray, fl: np.ndarray, fr: np.ndarray, loaded_n: float,
                     dead_after: int) -> int:
    """One FsrMonitor tick on its counters: bit i set for each non-finite reading i (DEAD_FSR_NAMES order),
    ANY_FSR_DEAD when any sensor is dead; NO_FSR_PROBLEM when all is well."""
    bad = 0
    for foot in range(2):
        f = fl if foot == 0 else fr
        total = 0.0
        for j in range(4):
            if math.isfinite(f[j]):
                total += f[j]
        for j in range(4):
            i = 4 * foot + j
            v = f[j]
            if not math.isfinite(v):
                bad |= 1 << i
            elif v > 0.0:
                run[i] = 0
                dead[i] = False
            elif total - v > loaded_n:  # the other three sensors of its foot carry the load
                run[i] += 1
                if run[i] >= dead_after:
                    dead[i] = True
    for i in range(8):
        if dead[i]:
            bad |= ANY_FSR_DEAD
    return bad
