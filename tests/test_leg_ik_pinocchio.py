"""The closed-form leg IK against Pinocchio's forward kinematics of the real models, over the gait's range."""

from __future__ import annotations

import numpy as np
import pytest

from sim3d.control.gait import GAIT_PRESETS
from sim3d.robot.kinematics import Kinematics
from sim3d.robot.leg_ik import LegGeometry, solve
from sim3d.robot.specs import LEG_JOINTS, get_robot
from sim3d.walk_check import com_height_profile


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_closed_form_matches_pinocchio_to_1e_9_m(robot: str) -> None:
    spec = get_robot(robot)
    kin = Kinematics(spec)
    geom = LegGeometry(spec.thigh_m, spec.tibia_m)
    preset = GAIT_PRESETS[robot]
    rng = np.random.default_rng(1)
    worst_pos, worst_rot = 0.0, 0.0
    for _ in range(300):
        # beyond the gait's range: feet +-40 mm fore/aft of the hip (the walk at 100 mm/s uses +-15 mm), +-25 mm
        # sideways, lifted up to twice the foot lift, the hip 10 mm below to 3 mm above the walking height
        hip_h = spec.home_hip_height_m + rng.uniform(-0.01, 0.003)  # the gait walks at the home hip height
        angles = {}
        wanted = {}
        for side in ("l", "r"):
            p = np.array([rng.uniform(-0.04, 0.04), rng.uniform(-0.025, 0.025),
                          -(hip_h - spec.ankle_to_sole_m) + rng.uniform(0.0, 2.0 * preset["foot_lift_m"])])
            a = solve(geom, *p)
            angles.update({f"{side}_{j}": v for j, v in zip(LEG_JOINTS, a.as_array(), strict=True)})
            wanted[side] = p
        q = kin.q_from_angles(angles)
        for side in ("l", "r"):
            foot = kin.frame_in_torso(q, spec.foot_body(side))
            hip = np.asarray(spec.hip_pos_in_torso_m(side))
            worst_pos = max(worst_pos, float(np.abs(foot.translation - hip - wanted[side]).max()))
            worst_rot = max(worst_rot, float(np.abs(foot.rotation - np.eye(3)).max()))
    assert worst_pos < 1e-9  # m: the closed form is exact (~1e-15 m in practice)
    assert worst_rot < 1e-9  # feet parallel to the torso


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_constant_hip_height_keeps_the_com_height_within_2_mm(robot: str) -> None:
    """Measured: ~1.3-1.6 mm (Nao) and ~1.0-1.2 mm (Cycloid) peak to peak at 0 and +-100 mm/s."""
    for speed in (0.0, 100.0):
        h = com_height_profile(robot, speed, cycles=3.0)[50:]
        assert np.ptp(h) < 0.002
        assert abs(h.mean() - get_robot(robot).home_com_height_m) < 0.003
