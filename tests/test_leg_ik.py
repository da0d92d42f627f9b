"""Closed-form leg IK (sim3d.robot.leg_ik): self-consistency with its own forward kinematics (no MuJoCo needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim3d.robot.leg_ik import LegAngles, LegGeometry, UnreachableError, ankle_position_m, forward, solve

NAO = LegGeometry(thigh_m=0.100, tibia_m=0.1029)
OFFSET = LegGeometry(thigh_m=0.075, tibia_m=0.075, hip_roll_to_pitch_m=0.01)


@pytest.mark.parametrize("geom", [NAO, OFFSET], ids=["nao", "offset"])
def test_ik_then_fk_round_trip_over_the_walking_range(geom: LegGeometry) -> None:
    rng = np.random.default_rng(0)
    reach = geom.max_reach_m + geom.hip_roll_to_pitch_m
    worst_pos, worst_rot, solved = 0.0, 0.0, 0
    for _ in range(2000):
        # the gait's range: 70-97 % leg extension, +-35 % of the reach forward/back, +-20 % sideways
        z = -rng.uniform(0.70, 0.97) * reach
        x = rng.uniform(-0.35, 0.35) * reach
        y = rng.uniform(-0.2, 0.2) * reach
        try:
            ang = solve(geom, x, y, z)
        except UnreachableError:
            continue
        p, r = forward(geom, ang)
        worst_pos = max(worst_pos, float(np.abs(p - [x, y, z]).max()))
        worst_rot = max(worst_rot, float(np.abs(r - np.eye(3)).max()))
        assert ang.knee >= 0.0
        assert ang.hip_yaw == 0.0
        solved += 1
    assert solved > 1500  # the skipped (unreachable) samples are few: the check above really ran
    assert worst_pos < 1e-12
    assert worst_rot < 1e-12


def test_straight_leg_below_the_hip_gives_zero_angles() -> None:
    ang = solve(NAO, 0.0, 0.0, -NAO.max_reach_m + 1e-12)
    assert np.allclose(ang.as_array(), 0.0, atol=1e-5)


def test_signs_follow_the_model_conventions() -> None:
    z = -0.18
    ahead = solve(NAO, 0.03, 0.0, z)  # foot forward: hip flexes (negative pitch, as the Nao's HipPitch)
    behind = solve(NAO, -0.03, 0.0, z)
    assert ahead.hip_pitch < behind.hip_pitch
    assert ahead.hip_pitch < 0
    left = solve(NAO, 0.0, 0.02, z)  # foot to the left: positive roll about +x
    assert left.hip_roll > 0 and math.isclose(left.ankle_roll, -left.hip_roll)
    bent = solve(NAO, 0.0, 0.0, -0.17)
    straighter = solve(NAO, 0.0, 0.0, -0.19)
    assert bent.knee > straighter.knee > 0


def test_unreachable_points_raise() -> None:
    with pytest.raises(UnreachableError):
        solve(NAO, 0.0, 0.0, -0.25)
    with pytest.raises(UnreachableError):
        solve(NAO, 0.0, 0.0, 0.05)
    with pytest.raises(ValueError):
        LegGeometry(thigh_m=0.0, tibia_m=0.1)


def test_clamp_to_reach_keeps_reachable_targets_and_shortens_the_others():
    from sim3d.robot.leg_ik import clamp_to_reach

    geom = LegGeometry(thigh_m=0.075, tibia_m=0.075)
    inside = (0.02, 0.01, -0.12)
    assert clamp_to_reach(geom, *inside) == (inside, False)
    (x, y, z), clamped = clamp_to_reach(geom, 0.0633, 0.0, -0.1373)  # the target a Cycloid-like sweep asked for
    assert clamped
    assert math.hypot(x, z) == pytest.approx(0.995 * 0.15)
    assert math.atan2(x, -z) == pytest.approx(math.atan2(0.0633, 0.1373))  # same direction from the hip
    solve(geom, x, y, z)  # now solvable
    with pytest.raises(UnreachableError):
        solve(geom, 0.0633, 0.0, -0.1373)


@pytest.mark.parametrize("geom", [NAO, OFFSET], ids=["nao", "offset"])
def test_closed_form_ankle_position_equals_forward_kinematics(geom: LegGeometry) -> None:
    rng = np.random.default_rng(1)
    for roll, pitch, knee, a_pitch, a_roll in rng.uniform(-1.2, 1.2, (500, 5)):
        p, _ = forward(geom, LegAngles(0.0, roll, pitch, knee, a_pitch, a_roll))
        np.testing.assert_allclose(ankle_position_m(geom, roll, pitch, knee), p, rtol=0, atol=1e-15)


UNEQUAL = LegGeometry(thigh_m=0.09, tibia_m=0.06)  # a knee that cannot fold the ankle onto the hip


@pytest.mark.parametrize("geom", [NAO, OFFSET, UNEQUAL], ids=["nao", "offset", "unequal"])
def test_clamp_to_reach_makes_every_target_solvable_and_leaves_the_solvable_ones(geom: LegGeometry) -> None:
    """Above the hip, beside it, folded too close or beyond the straight leg: clamped onto a point solve reaches.
    A target solve already reaches is returned unchanged (the gait's trajectories do not move) unless it lies in
    the last 0.5 % of the straight leg (REACH_MARGIN, as before)."""
    from sim3d.robot.leg_ik import MIN_DEPTH_FRAC, REACH_MARGIN, clamp_to_reach

    rng = np.random.default_rng(2)
    reach = geom.thigh_m + geom.tibia_m
    for target in rng.uniform(-1.5 * reach, 1.5 * reach, (2000, 3)):
        (x, y, z), clamped = clamp_to_reach(geom, *target)
        solve(geom, x, y, z)
        try:
            solve(geom, *target)
        except UnreachableError:
            assert clamped
            continue
        below = math.hypot(target[1], target[2]) - geom.hip_roll_to_pitch_m
        if math.hypot(target[0], below) <= REACH_MARGIN * reach:
            assert not clamped and (x, y, z) == tuple(target)
    (x, y, z), clamped = clamp_to_reach(geom, 0.01, 0.0, 0.004)  # 4 mm above the hip (Fig 10's errored trial)
    assert clamped and y == 0.0 and z < 0.0
    depth = MIN_DEPTH_FRAC * reach
    if math.hypot(0.01, depth) >= abs(geom.thigh_m - geom.tibia_m):  # lowered only (else also unfolded)
        assert x == 0.01 and -z - geom.hip_roll_to_pitch_m == pytest.approx(depth)
