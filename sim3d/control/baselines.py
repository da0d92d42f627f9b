"""Baselines a RoboCup team would run, beside the learned tables (issue 22): Walk2014's gyro feedback and the LIP's
capture point, as the ankle policy and as swing-foot placement.

Every baseline reads only what the robot senses: the gyro (after the sensor model), the Kalman estimate of the
paper's state (x, x-dot, w, t) and the FSRs' CoP through the same section V-B c x p -> delta_f table the learned
policy goes through (sim3d.control.controller). Never MuJoCo's truth.

`GyroFeedback` (controller names `gyro`, `NAME+gyro`). rUNSWift's Walk2014 (the 2014 code release,
robot/motion/generator/Walk2014Generator.cpp, "7. Sagittal Balance"; facts in ../shared/reference/walk2014-feedback.md):
every 10 ms motion tick filteredGyroY = 0.8 filteredGyroY + 0.2 gyroY, and filteredGyroY / 25 (rad) is added to the
stance ankle's pitch while walking. Sign, mapped to the models (tested on a lean in tests/test_baselines.py): the
IMU's y is the robot's left, so pitching forward (nose down) is a positive y rate; the models' positive ankle pitch
turns the toe down (sim3d.control.controller's sign convention), which moves the CoP toward the toe and pushes the body
back. So a forward pitch rate gives a positive (toe-down) offset, as on the Nao, whose joint and gyro conventions are
the same (pitch about +y).

`CapturePointPolicy` (controller names `cp-ankle`, `cp-step`). The LIP's capture point, relative to the support
foot's centre, is xi = x + x-dot / omega, omega = sqrt(g / h), h the robot's CoM height in its walk posture
(sim3d.control.gait.GaitParams.com_height_m: 264 mm Nao-like, 188 mm Cycloid-like). Its analytic ankle answer "where
should the CoP go": c = the pivot nearest to xi among the three the tables use (-L/2, 0, +L/2 of the sensing span L),
i.e. c = sign(xi) with a dead band of +-L/4 -- the same thresholds sim3d.control.controller.discretise_cop puts on the
measured CoP p. With `cp-step` the policy also places the swing foot: its target w (the swing foot's x from the CoM, mm,
as the paper's w) is the capture point's, w_cp = x-dot / omega - b, where b = s / (exp(omega Ts) - 1) is the offset
at which a steady LIP walk of step s = v Ts (v the walk's speed command, Ts = T / 2 the step time) lands its foot
behind the capture point (Englsberger et al. 2011's DCM offset; b = 0 marking time, where stepping onto the capture
point brings the CoM to rest over the new foot). The policy's d moves the commanded w toward w_cp by one eq-4 step of
5 mm per tick, with a dead band of half a step, so it goes through the gait's same swing interface (its reach
limit sim3d.control.gait.GaitParams.max_x_m, its swing window) as the learned table's d.
"""

from __future__ import annotations

import math

from lipctl.params import SWING_STEP_MM

# Walk2014Generator.cpp's sagittal balance: filteredGyroY = 0.8 * filteredGyroY + 0.2 * gyroY per 10 ms tick;
# balanceAdjustment = filteredGyroY / 25 (rad per rad/s)
WALK2014_GYRO_KEEP = 0.8
WALK2014_GYRO_GAIN_S = 1.0 / 25.0
IMU_PITCH_AXIS = 1  # the IMU's y (left): a forward (nose-down) pitch is a positive rate about it


class GyroFeedback:
    """Walk2014's sagittal gyro feedback: the support ankle's pitch offset (rad, joint sign: + = toe down) from the
    low-passed gyro pitch rate. A dropped or non-finite reading leaves the filter where it was (the Nao's DCM
    repeats the last value)."""

    def __init__(self, keep: float = WALK2014_GYRO_KEEP, gain_s: float = WALK2014_GYRO_GAIN_S) -> None:
        self.keep = float(keep)
        self.gain_s = float(gain_s)
        self.filtered_rad_s = 0.0

    def reset(self) -> None:
        self.filtered_rad_s = 0.0

    def update(self, gyro_rad_s) -> float:  # noqa: ANN001 (the IMU's (3,) rates, rad/s)
        """One 10 ms tick on the sensed gyro (IMU frame): the ankle pitch offset to add (rad)."""
        rate = float(gyro_rad_s[IMU_PITCH_AXIS])
        if math.isfinite(rate):
            self.filtered_rad_s = self.keep * self.filtered_rad_s + (1.0 - self.keep) * rate
        return self.gain_s * self.filtered_rad_s


def capture_point_mm(x_mm: float, xdot_mm_s: float, omega_1_s: float) -> float:
    """The LIP's capture point xi = x + x-dot / omega (mm, from the support foot's centre, as x)."""
    return x_mm + xdot_mm_s / omega_1_s


def nearest_pivot(value_mm: float, span_mm: float) -> int:
    """-1, 0 or +1: the nearest of the pivots -L/2, 0, +L/2 (thresholds at +-L/4), as the measured CoP's p."""
    quarter = 0.25 * span_mm
    if value_mm > quarter:
        return 1
    if value_mm < -quarter:
        return -1
    return 0


def dcm_offset_mm(speed_mm_s: float, step_ms: float, omega_1_s: float) -> float:
    """b = s / (exp(omega Ts) - 1), s = v Ts: how far behind the capture point a steady LIP walk at v puts its next
    foot (mm, signed as v; 0 marking time)."""
    step_s = 1e-3 * step_ms
    return speed_mm_s * step_s / math.expm1(omega_1_s * step_s)


class CapturePointPolicy:
    """The capture point as a policy: `action(x, x-dot, w, t) -> (c, d)` on the estimated state (mm, mm/s, mm, ms),
    as a lipctl table answers it (see the module docstring). place_foot=False gives d = 0 (`cp-ankle`).

    speed_mm_s: the walk's speed command, for the steady walk's DCM offset of the foot placement (the control loop
    sets it every tick through `set_speed`); only `cp-step` uses it."""

    def __init__(self, com_height_mm: float, span_mm: float, step_ms: float, g_mm_s2: float,
                 place_foot: bool = False, goal: str = "balance") -> None:
        if not (com_height_mm > 0 and span_mm > 0 and step_ms > 0):
            raise ValueError(f"CoM height {com_height_mm} mm, span {span_mm} mm and step {step_ms} ms must be > 0")
        self.omega_1_s = math.sqrt(g_mm_s2 / com_height_mm)
        self.span_mm = float(span_mm)
        self.step_ms = float(step_ms)
        self.place_foot = bool(place_foot)
        self.goal = goal
        self.ankle_only = not place_foot
        self.speed_mm_s = 0.0

    def set_speed(self, speed_mm_s: float) -> None:
        self.speed_mm_s = float(speed_mm_s)

    def swing_target_mm(self, xdot_mm_s: float) -> float:
        """w_cp = x-dot / omega - b: the swing foot's target from the CoM (mm)."""
        return xdot_mm_s / self.omega_1_s - dcm_offset_mm(self.speed_mm_s, self.step_ms, self.omega_1_s)

    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:  # noqa: ARG002
        c = nearest_pivot(capture_point_mm(x_mm, xdot_mm_s, self.omega_1_s), self.span_mm)
        if not self.place_foot:
            return c, 0
        gap = self.swing_target_mm(xdot_mm_s) - w_mm
        d = 0 if abs(gap) <= 0.5 * SWING_STEP_MM else (1 if gap > 0 else -1)
        return c, d
