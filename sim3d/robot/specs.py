"""One frozen spec per robot: everything other code needs to know about a model, in one place.

Units are in the names (SI at this boundary: m, kg, rad, s); the LIP's own constants (mm, ms) stay in
`lipctl.params` and are carried here as `lip`. The numbers below are the ones the MJCF was written with
(models/generate.py); tests/test_models.py checks that the compiled models agree with them.

Frames: x forward, y left, z up. "In the ankle frame" = the foot body's frame (origin on the ankle pitch/roll axes,
axes aligned with the torso at zero joint angles). Per-side values are given for the left side and mirrored in y
for the right side by the `*(side)` methods.

This module never imports MuJoCo.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

from lipctl.params import LipParams, robot_preset

MODELS_PACKAGE = "biped_feet_models"  # models/ once installed from a wheel (pyproject.toml maps it)


def _models_dir() -> Path:
    """The folder of the MJCF models: models/ beside this package when that is a checkout (a source tree, or an
    editable install), so that this code never reads another install's copy; else the installed package
    MODELS_PACKAGE (a wheel)."""
    checkout = Path(__file__).resolve().parents[2] / "models"
    if (checkout / "nao_like" / "scene.xml").is_file():
        return checkout
    found = importlib.util.find_spec(MODELS_PACKAGE)
    if found is not None and found.submodule_search_locations:
        return Path(next(iter(found.submodule_search_locations))).resolve()
    return checkout  # neither: loading a model fails with MuJoCo naming the missing file


MODELS_DIR = _models_dir()
SIDES: tuple[str, str] = ("l", "r")
FSR_ORDER: tuple[str, ...] = ("fl", "fr", "rl", "rr")  # front-left, front-right, rear-left, rear-right
LEG_JOINTS: tuple[str, ...] = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
G_M_S2 = 9.81  # gravity of the models (MuJoCo default)


def check_side(side: str) -> str:
    """`side` if it is 'l' or 'r', else a KeyError naming the valid sides."""
    if side not in SIDES:
        raise KeyError(f"unknown side {side!r}; valid sides: l, r")
    return side


def _mirror(p: tuple[float, ...], side: str) -> tuple[float, ...]:
    return p if check_side(side) == "l" else (p[0], -p[1], *p[2:])


@dataclass(frozen=True)
class RobotSpec:
    name: str
    robot_xml: Path  # the robot alone (Pinocchio loads this file)
    scene_xml: Path  # robot + floor + light (MuJoCo loads this, obstacles are added to it)
    # actuators, named as their joints, in actuator (= ctrl) order; encoders `<joint>_pos` in the same order
    actuator_names: tuple[str, ...]
    actuator_speed_rad_s: tuple[float, ...]  # servo no-load speed per actuator (target rate limit in physics.py)
    actuator_torque_nm: tuple[float, ...]  # servo torque limit per actuator (= MJCF forcerange)
    # HipYawPitch coupling (Nao): both joints exist, each with an actuator, tied by an equality constraint
    hip_yaw_coupled: bool
    hip_yaw_axis_left: tuple[float, float, float]  # hip-yaw axis in the torso frame (Nao: the 45 deg HipYawPitch)
    hip_yaw_axis_right: tuple[float, float, float]
    # bodies, sites, sensors
    root_joint: str
    torso_body: str
    imu_site: str
    imu_acc_sensor: str
    imu_gyro_sensor: str
    imu_pos_in_torso_m: tuple[float, float, float]
    home_keyframe: str
    # kinematics for the closed-form leg IK (m); hip yaw, roll and pitch axes meet in one point per side, and
    # ankle pitch and roll axes meet in the ankle point
    hip_offset_y_m: float  # lateral distance of the hip point from the torso origin
    hip_offset_z_m: float  # hip point below the torso origin (positive number)
    hip_offset_x_m: float  # hip point ahead of the torso origin
    thigh_m: float  # hip point to knee axis
    tibia_m: float  # knee axis to ankle point
    ankle_to_sole_m: float  # ankle point to the sole plane (the `s_sole` site lies straight below the ankle)
    # feet: the sole (collision box `s_foot_collision`, what touches anything) and, inside it, the rectangle of
    # the 4 force-sensing points among which sim3d.robot.physics shares the sole's load
    fsr_pos_left_m: tuple[tuple[float, float, float], ...]  # ankle frame, FSR_ORDER, left foot (a rectangle)
    foot_centre_left_m: tuple[float, float, float]  # centre of the sensing rectangle on the sole, ankle frame
    foot_length_m: float  # sensing (FSR) rectangle length, x: the span the sensed CoP can show
    foot_width_m: float  # sensing rectangle width, y
    sole_centre_left_m: tuple[float, float, float]  # centre of the sole's bottom face, ankle frame, left foot
    sole_length_m: float  # sole length, x (on the Nao longer than the sensing span; see models README)
    sole_width_m: float  # sole width, y
    mass_kg: float  # total mass
    home_hip_height_m: float  # hip point above the ground in `home`
    home_com_height_m: float  # CoM above the ground in `home` (measured from the model, see README)
    physics_dt_s: float
    control_steps: int  # physics steps per control tick (10 -> 100 Hz)
    lip: LipParams
    # published sensor ranges, kept as facts: nothing applies them (the MJCF's readings are ideal, and
    # sim3d.robot.sensors.SensorRealism adds noise, bias, latency and faults, not saturation)
    fsr_max_n: float = math.inf  # per force sensor
    imu_acc_max_m_s2: float = math.inf  # per axis
    imu_gyro_max_rad_s: float = math.inf  # per axis

    # -- per-side helpers -----------------------------------------------------------------------------------
    def joint(self, side: str, leg_joint: str) -> str:
        """Full joint (= actuator) name, e.g. joint('l', 'knee') -> 'l_knee'."""
        if leg_joint not in LEG_JOINTS:
            raise KeyError(f"unknown leg joint {leg_joint!r}; valid: {', '.join(LEG_JOINTS)}")
        return f"{check_side(side)}_{leg_joint}"

    def leg_joints(self, side: str) -> tuple[str, ...]:
        """The 6 leg joints of one side, hip to ankle."""
        return tuple(self.joint(side, j) for j in LEG_JOINTS)

    def foot_body(self, side: str) -> str:
        return f"{check_side(side)}_foot"

    def sole_site(self, side: str) -> str:
        return f"{check_side(side)}_sole"

    def fsr_sensors(self, side: str) -> tuple[str, ...]:
        """The names of one foot's 4 FSR readings in FSR_ORDER, which are also the names of the sites that mark
        their points in the model (the readings are derived from `sole_load_sensor` by sim3d.robot.physics)."""
        return tuple(f"{check_side(side)}_fsr_{k}" for k in FSR_ORDER)

    def sole_load_sensor(self, side: str) -> str:
        """The contact sensor on one foot's sole (its contacts' force, position and normal)."""
        return f"{check_side(side)}_sole_load"

    def sole_centre_m(self, side: str) -> tuple[float, float, float]:
        """Centre of that foot's sole (bottom face of its collision box) in its ankle frame (m)."""
        return _mirror(self.sole_centre_left_m, side)

    def fsr_pos_m(self, side: str) -> tuple[tuple[float, float, float], ...]:
        """FSR sensing points in that foot's ankle frame (m), FSR_ORDER. Right foot: left mirrored in y, which
        also swaps fl/fr and rl/rr so that 'l' stays the +y column."""
        if check_side(side) == "l":
            return self.fsr_pos_left_m
        fl, fr, rl, rr = (_mirror(p, "r") for p in self.fsr_pos_left_m)
        return (fr, fl, rr, rl)

    def foot_centre_m(self, side: str) -> tuple[float, float, float]:
        """The LIP's 'centre of the support foot' in that foot's ankle frame (m)."""
        return _mirror(self.foot_centre_left_m, side)

    def hip_pos_in_torso_m(self, side: str) -> tuple[float, float, float]:
        return _mirror((self.hip_offset_x_m, self.hip_offset_y_m, -self.hip_offset_z_m), side)

    def hip_yaw_axis(self, side: str) -> tuple[float, float, float]:
        return self.hip_yaw_axis_left if check_side(side) == "l" else self.hip_yaw_axis_right

    @property
    def encoder_sensors(self) -> tuple[str, ...]:
        return tuple(f"{a}_pos" for a in self.actuator_names)

    @property
    def control_dt_s(self) -> float:
        return self.physics_dt_s * self.control_steps


# -- Nao-like ---------------------------------------------------------------------------------------------------
# Numbers: ../shared/reference/robot-parameters.md (Nao) and models/nao_like/README.md.
_NAO_ARM = ("shoulder_pitch", "shoulder_roll", "elbow_yaw", "elbow_roll", "wrist_yaw")
_NAO_ACT = (
    ("head_yaw", "head_pitch")
    + tuple(f"l_{j}" for j in _NAO_ARM)
    + tuple(f"r_{j}" for j in _NAO_ARM)
    + tuple(f"l_{j}" for j in LEG_JOINTS)
    + tuple(f"r_{j}" for j in LEG_JOINTS)
)
# legs: RP motor facts (no-load speed, stall torque); head/arms: source U's velocity and effort limits
_NAO_SPEED = {"hip_yaw": 4.2, "hip_roll": 4.2, "ankle_roll": 4.2, "hip_pitch": 6.4, "knee": 6.4, "ankle_pitch": 6.4,
              "head_yaw": 8.26797, "head_pitch": 7.19407, "shoulder_pitch": 8.26797, "shoulder_roll": 7.19407,
              "elbow_yaw": 8.26797, "elbow_roll": 7.19407, "wrist_yaw": 24.6229}
_NAO_TORQUE = {"hip_yaw": 6.0, "hip_roll": 12.0, "ankle_roll": 12.0, "hip_pitch": 7.8, "knee": 7.8, "ankle_pitch": 7.8,
               "head_yaw": 1.547, "head_pitch": 1.532, "shoulder_pitch": 1.329, "shoulder_roll": 1.7835,
               "elbow_yaw": 1.547, "elbow_roll": 1.532, "wrist_yaw": 0.4075}  # hip_yaw: half a motor per joint


def _per_actuator(names: tuple[str, ...], leg: dict[str, float], other: float) -> tuple[float, ...]:
    out = []
    for n in names:
        key = n[2:] if n[:2] in ("l_", "r_") else n
        out.append(leg.get(key, other))
    return tuple(out)


NAO_LIKE = RobotSpec(
    name="nao_like",
    robot_xml=MODELS_DIR / "nao_like" / "nao_like.xml",
    scene_xml=MODELS_DIR / "nao_like" / "scene.xml",
    actuator_names=_NAO_ACT,
    actuator_speed_rad_s=_per_actuator(_NAO_ACT, _NAO_SPEED, math.nan),
    actuator_torque_nm=_per_actuator(_NAO_ACT, _NAO_TORQUE, math.nan),
    hip_yaw_coupled=True,
    hip_yaw_axis_left=(0.0, 0.70710678118654757, -0.70710678118654757),
    hip_yaw_axis_right=(0.0, 0.70710678118654757, 0.70710678118654757),  # mirror image: one motor drives both
    root_joint="root",
    torso_body="torso",
    imu_site="imu",
    imu_acc_sensor="imu_acc",
    imu_gyro_sensor="imu_gyro",
    imu_pos_in_torso_m=(-0.008, 0.006, 0.027),
    home_keyframe="home",
    hip_offset_y_m=0.050,
    hip_offset_z_m=0.085,
    hip_offset_x_m=0.0,
    thigh_m=0.100,
    tibia_m=0.1029,
    ankle_to_sole_m=0.04519,
    fsr_pos_left_m=((0.07025, 0.0299, -0.04519), (0.07025, -0.0211, -0.04519),
                    (-0.02995, 0.0299, -0.04519), (-0.02995, -0.0211, -0.04519)),
    foot_centre_left_m=(0.02015, 0.0044, -0.04519),
    foot_length_m=0.1002,
    foot_width_m=0.0510,
    sole_centre_left_m=(0.033, 0.005, -0.04519),  # BH: front +114, back -48, outer 48, inner 38 mm
    sole_length_m=0.162,
    sole_width_m=0.086,
    mass_kg=5.30535,
    home_hip_height_m=0.230,
    home_com_height_m=0.2637,
    physics_dt_s=0.001,
    control_steps=10,
    lip=robot_preset("nao_like"),
    fsr_max_n=25.0,  # FSR range 0-25 N
    imu_acc_max_m_s2=2 * G_M_S2,  # +-2 g
    imu_gyro_max_rad_s=math.radians(500.0),  # +-500 deg/s
)

# -- Cycloid-like -----------------------------------------------------------------------------------------------
# Numbers: robot-parameters.md (Cycloid + relatives) and models/cycloid_like/README.md (many are guesses).
_CYC_ARM = ("shoulder_pitch", "shoulder_roll", "elbow_yaw", "elbow_roll")
_CYC_ACT = (
    ("waist_yaw", "waist_pitch", "head_pitch")
    + tuple(f"l_{j}" for j in _CYC_ARM)
    + tuple(f"r_{j}" for j in _CYC_ARM)
    + tuple(f"l_{j}" for j in LEG_JOINTS)
    + tuple(f"r_{j}" for j in LEG_JOINTS)
)
_DX117_RAD_S = 85 * 2 * math.pi / 60  # 85 rpm no-load
_AX12_RAD_S = 59 * 2 * math.pi / 60  # 59 rpm no-load

CYCLOID_LIKE = RobotSpec(
    name="cycloid_like",
    robot_xml=MODELS_DIR / "cycloid_like" / "cycloid_like.xml",
    scene_xml=MODELS_DIR / "cycloid_like" / "scene.xml",
    actuator_names=_CYC_ACT,
    actuator_speed_rad_s=_per_actuator(_CYC_ACT, dict.fromkeys(LEG_JOINTS, _DX117_RAD_S), _AX12_RAD_S),
    actuator_torque_nm=_per_actuator(_CYC_ACT, dict.fromkeys(LEG_JOINTS, 3.7), 1.5),
    hip_yaw_coupled=False,
    hip_yaw_axis_left=(0.0, 0.0, 1.0),
    hip_yaw_axis_right=(0.0, 0.0, 1.0),
    root_joint="root",
    torso_body="torso",
    imu_site="imu",
    imu_acc_sensor="imu_acc",
    imu_gyro_sensor="imu_gyro",
    imu_pos_in_torso_m=(0.0, 0.0, 0.0),
    home_keyframe="home",
    hip_offset_y_m=0.037,
    hip_offset_z_m=0.040,
    hip_offset_x_m=0.0,
    thigh_m=0.075,
    tibia_m=0.075,
    ankle_to_sole_m=0.032,
    fsr_pos_left_m=((0.053, 0.036, -0.032), (0.053, -0.028, -0.032), (-0.053, 0.036, -0.032),
                    (-0.053, -0.028, -0.032)),
    foot_centre_left_m=(0.0, 0.004, -0.032),
    foot_length_m=0.106,
    foot_width_m=0.064,
    sole_centre_left_m=(0.0, 0.004, -0.032),  # the foot plate, FSRs at its corners (guessed, see its README)
    sole_length_m=0.106,
    sole_width_m=0.064,
    mass_kg=2.53,
    home_hip_height_m=0.16926,
    home_com_height_m=0.1875,
    physics_dt_s=0.001,
    control_steps=10,
    lip=robot_preset("cycloid_like"),
)

ROBOTS: dict[str, RobotSpec] = {s.name: s for s in (NAO_LIKE, CYCLOID_LIKE)}


def get_robot(name: str | RobotSpec) -> RobotSpec:
    """The spec for `name` (a spec passes through); KeyError lists the valid names."""
    if isinstance(name, RobotSpec):
        return name
    try:
        return ROBOTS[name]
    except KeyError:
        raise KeyError(f"unknown robot {name!r}; valid robots: {', '.join(sorted(ROBOTS))}") from None
