"""Closed-form leg kinematics for the walk (Walk2014 report section 5.3, eqs 1-3), for both robots.

Each leg is hip roll (about +x) -> hip pitch (+y) -> knee (+y, positive = flexion) -> ankle pitch (+y) ->
ankle roll (+x), with the hip yaw held at 0 (no turning). The hip pitch, knee and ankle pitch axes are parallel, so
the leg moves in one plane that the hip roll tilts; the closed form therefore needs only the thigh and tibia lengths
(and an optional offset between the hip roll and hip pitch axes, 0 on the Nao, whose three hip axes meet).

Frames and units: metres and radians. The ankle position is given relative to the leg's hip joint (the point where
the hip axes meet) in the torso frame, x forward, y left, z up; with the torso upright that is the world's
orientation, so `z` is minus the vertical distance from the hip joint down to the ankle joint. The solution keeps
the foot parallel to the torso (so flat on the ground while the torso is upright):
    ankle_pitch = -(hip_pitch + knee), ankle_roll = -hip_roll.

`forward` is the exact inverse (used by the tests; they also check both against Pinocchio's forward kinematics of
the real models, see tests/test_leg_ik_pinocchio.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class LegGeometry:
    """The link lengths the closed form needs (m)."""

    thigh_m: float  # hip pitch axis to knee axis
    tibia_m: float  # knee axis to ankle pitch axis
    hip_roll_to_pitch_m: float = 0.0  # hip pitch axis below the hip roll axis (0 when the hip axes meet)

    def __post_init__(self) -> None:
        if not (self.thigh_m > 0 and self.tibia_m > 0):
            raise ValueError(f"thigh and tibia must be positive, got {self.thigh_m}, {self.tibia_m} m")
        if not self.hip_roll_to_pitch_m >= 0:
            raise ValueError(f"hip roll-to-pitch offset must be >= 0, got {self.hip_roll_to_pitch_m} m")

    @property
    def max_reach_m(self) -> float:
        """Longest hip-pitch-to-ankle distance (straight knee)."""
        return self.thigh_m + self.tibia_m


@dataclass(frozen=True)
class LegAngles:
    """One leg's joint angles (rad), in the models' sign conventions."""

    hip_yaw: float
    hip_roll: float
    hip_pitch: float
    knee: float
    ankle_pitch: float
    ankle_roll: float

    def as_array(self) -> np.ndarray:
        """The angles in sim3d.robot.specs.LEG_JOINTS order."""
        return np.array([self.hip_yaw, self.hip_roll, self.hip_pitch, self.knee, self.ankle_pitch, self.ankle_roll])


class UnreachableError(ValueError):
    """The asked ankle position is out of the leg's reach."""


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


REACH_MARGIN = 0.995  # clamp_to_reach's default: the fraction of the straight leg a target is shortened to
# the least depth (m, in the leg plane) below the hip pitch axis that clamp_to_reach leaves a target at, as a fraction
# of the straight leg: a target at or above the hip (only when the torso pitch estimate is some 40 deg off, the robot
# already falling: 1 of Fig 10's 11,000 trials, 3 of the fault table's 2,448 raised here before) is lowered to it
MIN_DEPTH_FRAC = 0.05


def clamp_to_reach(geom: LegGeometry, x_m: float, y_m: float, z_m: float, margin: float = REACH_MARGIN
                   ) -> tuple[tuple[float, float, float], bool]:
    """The ankle target moved onto the reachable workspace if it lies outside it, as the servos stop at their limits:
    - beyond the straight leg: the hip-to-ankle line in the leg plane keeps its direction and is shortened to
      margin x (thigh + tibia);
    - closer to the hip than the folded knee reaches (|thigh - tibia|): lengthened to that over margin;
    - at or above the hip (z >= 0, or not below the hip pitch axis in the leg plane): lowered to MIN_DEPTH_FRAC of
      the straight leg below the hip pitch axis, x kept (the hip roll of a point above the hip is taken as 0), then
      the two rules above.
    Returns ((x, y, z), clamped). margin 0.995 is a design choice: the target stops 0.5 % short of a straight leg,
    away from the knee's straight-leg singularity, and rounding cannot carry it past solve's reach check."""
    x, y, z, clamped = clamp_kernel(geom.thigh_m, geom.tibia_m, geom.hip_roll_to_pitch_m, x_m, y_m, z_m, margin)
    return (x, y, z), clamped


@njit(cache=True)
def clamp_kernel(thigh_m: float, tibia_m: float, roll_to_pitch_m: float, x_m: float, y_m: float, z_m: float,
                 margin: float) -> tuple[float, float, float, bool]:
    """`clamp_to_reach` on the geometry's three lengths (compiled: the gait's kernel calls it): (x, y, z, clamped)."""
    min_depth = MIN_DEPTH_FRAC * (thigh_m + tibia_m)
    clamped = False
    if z_m < 0:
        roll = math.atan2(y_m, -z_m)
        below_pitch = math.hypot(y_m, z_m) - roll_to_pitch_m
    else:
        roll, below_pitch = 0.0, 0.0
    if not below_pitch > 0.0:  # at or above the hip: solve's BELOW_HIP_NEEDED / OUT_OF_REACH
        below_pitch, clamped = min_depth, True
    leg = math.hypot(x_m, below_pitch)
    reach = margin * (thigh_m + tibia_m)
    fold = abs(thigh_m - tibia_m)
    if leg > reach or leg < fold:
        k = (reach if leg > reach else fold / margin) / leg
        x_m, below_pitch, clamped = k * x_m, k * below_pitch, True
    if not clamped:
        return x_m, y_m, z_m, False
    r = below_pitch + roll_to_pitch_m
    return x_m, r * math.sin(roll), -r * math.cos(roll), True


def solve(geom: LegGeometry, x_m: float, y_m: float, z_m: float) -> LegAngles:
    """Joint angles that put the ankle joint at (x, y, z) from the hip joint with the foot parallel to the torso.

    Raises UnreachableError if the point is farther than the straight leg or the knee would have to bend backwards
    (the solution always has the knee in front, knee >= 0). z must be negative (ankle below the hip).
    """
    out = np.empty(6)
    status, leg = solve_kernel(geom.thigh_m, geom.tibia_m, geom.hip_roll_to_pitch_m, x_m, y_m, z_m, out)
    if status == BELOW_HIP_NEEDED:
        raise UnreachableError(f"ankle must be below the hip joint, got z = {z_m} m")
    if status != SOLVED:
        raise UnreachableError(f"ankle at ({x_m:.4f}, {y_m:.4f}, {z_m:.4f}) m is out of reach (leg extension "
                               f"{leg:.4f} m, thigh {geom.thigh_m} + tibia {geom.tibia_m} m)")
    return LegAngles(*out.tolist())


SOLVED, BELOW_HIP_NEEDED, OUT_OF_REACH = 0, 1, 2  # solve_kernel's status


@njit(cache=True)
def solve_kernel(thigh_m: float, tibia_m: float, roll_to_pitch_m: float, x_m: float, y_m: float, z_m: float,
                 out: np.ndarray) -> tuple[int, float]:
    """`solve` compiled (the gait's kernel calls it): writes the six angles in LEG_JOINTS order into out[:6] and
    returns (status, the leg extension in m); status SOLVED, BELOW_HIP_NEEDED or OUT_OF_REACH (out untouched)."""
    if not z_m < 0:
        return BELOW_HIP_NEEDED, math.nan
    # Hip roll tilts the leg plane; in that plane the ankle is |(y, z)| below the roll axis.
    hip_roll = math.atan2(y_m, -z_m)
    below_pitch = math.hypot(y_m, z_m) - roll_to_pitch_m
    # Walk2014 eq 1: the leg extension from hip pitch to ankle in the leg plane.
    leg = math.hypot(x_m, below_pitch)
    a, b = thigh_m, tibia_m
    if leg > a + b or leg < abs(a - b) or below_pitch <= 0:
        return OUT_OF_REACH, leg
    # Walk2014 eqs 2-3: the cosine rule for the thigh (beta1) and tibia (beta2) angles to the hip-ankle line.
    beta1 = math.acos(min(1.0, max(-1.0, (a * a + leg * leg - b * b) / (2.0 * a * leg))))
    beta2 = math.acos(min(1.0, max(-1.0, (b * b + leg * leg - a * a) / (2.0 * b * leg))))
    # Direction of the hip-ankle line: positive pitch swings the leg backwards (-x).
    psi = math.atan2(-x_m, below_pitch)
    hip_pitch = psi - beta1
    knee = beta1 + beta2
    out[0], out[1], out[2], out[3], out[4], out[5] = 0.0, hip_roll, hip_pitch, knee, -(hip_pitch + knee), -hip_roll
    return SOLVED, leg


def ankle_position_m(geom: LegGeometry, hip_roll: float, hip_pitch: float, knee: float) -> tuple[float, float, float]:
    """The ankle joint (x, y, z) relative to the hip joint (m, torso frame) for hip yaw 0: `forward`'s position in
    closed form (the pitch chain in the leg plane, tilted by the hip roll), for use at every control tick."""
    return ankle_kernel(geom.thigh_m, geom.tibia_m, geom.hip_roll_to_pitch_m, hip_roll, hip_pitch, knee)


@njit(cache=True)
def ankle_kernel(thigh_m: float, tibia_m: float, roll_to_pitch_m: float, hip_roll: float, hip_pitch: float,
                 knee: float) -> tuple[float, float, float]:
    """`ankle_position_m` compiled (the gait's kernel calls it)."""
    cum = hip_pitch + knee
    x = -thigh_m * math.sin(hip_pitch) - tibia_m * math.sin(cum)
    z_plane = -roll_to_pitch_m - thigh_m * math.cos(hip_pitch) - tibia_m * math.cos(cum)
    return x, -math.sin(hip_roll) * z_plane, math.cos(hip_roll) * z_plane


def forward(geom: LegGeometry, angles: LegAngles) -> tuple[np.ndarray, np.ndarray]:
    """Ankle joint position (3,) relative to the hip joint and the foot's rotation matrix (3, 3), torso frame.

    Hip yaw is applied first (about +z), so this is the full forward kinematics of the modelled chain when the yaw
    axis passes through the hip joint; the solver itself always returns yaw 0.
    """
    r = np.array([[math.cos(angles.hip_yaw), -math.sin(angles.hip_yaw), 0.0],
                  [math.sin(angles.hip_yaw), math.cos(angles.hip_yaw), 0.0],
                  [0.0, 0.0, 1.0]])
    r = r @ _rx(angles.hip_roll)
    p = r @ np.array([0.0, 0.0, -geom.hip_roll_to_pitch_m])
    r = r @ _ry(angles.hip_pitch)
    p = p + r @ np.array([0.0, 0.0, -geom.thigh_m])
    r = r @ _ry(angles.knee)
    p = p + r @ np.array([0.0, 0.0, -geom.tibia_m])
    r = r @ _ry(angles.ankle_pitch) @ _rx(angles.ankle_roll)
    return p, r
