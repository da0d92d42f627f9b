"""Fall detector (sim3d.robot.fall) on robots that are, and are not, knocked over."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim3d.robot.fall import FallConfig, FallDetector
from sim3d.robot.physics import Physics


def stand_and_push(robot: str, force_n: float, push_s: float = 0.1, seconds: float = 2.0,
                   config: FallConfig | None = None) -> FallDetector:
    """Hold the home posture; push the torso sideways at its origin (xfrc_applied) from t = 0.3 s."""
    phys = Physics(robot)
    phys.reset("home")
    det = FallDetector(phys, config)
    torso = phys.model.body(phys.spec.torso_body).id
    for k in range(int(seconds * 100)):
        t = k * 0.01
        phys.data.xfrc_applied[torso, 1] = force_n if 0.3 <= t < 0.3 + push_s else 0.0
        phys.tick()
        if det.update():
            break
    return det


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_a_big_push_knocks_the_robot_over_and_is_detected(robot: str) -> None:
    weight_n = Physics(robot).spec.mass_kg * 9.81
    det = stand_and_push(robot, force_n=2.0 * weight_n)
    assert det.fallen
    assert det.fall.reason == "tilt"  # the tilt criterion fires first, before the body lands
    assert 0.3 < det.fall.time_s < 1.0
    assert det.fall.direction == "left"  # pushed along +y, the robot's left (+roll = leaning right)
    # with the tilt and height criteria off, the body on the floor is caught by the contact criterion, later
    late = stand_and_push(robot, force_n=2.0 * weight_n, config=FallConfig(max_tilt_deg=179, min_height_frac=0.01))
    assert late.fallen and late.fall.reason == "contact"
    assert late.fall.time_s > det.fall.time_s and late.fall.tilt_deg > 45


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_standing_and_a_small_push_are_not_falls(robot: str) -> None:
    assert not stand_and_push(robot, force_n=0.0).fallen
    weight_n = Physics(robot).spec.mass_kg * 9.81
    assert not stand_and_push(robot, force_n=0.1 * weight_n).fallen


def test_height_criterion_and_latch() -> None:
    phys = Physics("nao_like")
    det = FallDetector(phys, FallConfig(min_height_frac=0.99), home_torso_height_m=10.0)
    assert det.update() and det.fall.reason == "height"
    first = det.fall
    assert det.tilt_deg == pytest.approx(np.degrees(phys.truth.torso_tilt_rad()), abs=1e-12)
    phys.data.qpos[3:7] = (np.cos(0.1), np.sin(0.1), 0.0, 0.0)  # 0.2 rad of roll
    phys.tick()
    assert det.update() and det.fall is first  # latched
    assert det.tilt_deg == pytest.approx(np.degrees(phys.truth.torso_tilt_rad()), abs=1e-12)  # still measured
    det.reset()
    assert not det.fallen and math.isnan(det.tilt_deg)
    assert not FallDetector(phys).update()
    with pytest.raises(ValueError):
        FallConfig(max_tilt_deg=0)
    assert np.isfinite(first.tilt_deg)
