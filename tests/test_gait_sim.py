"""Open-loop walking in MuJoCo (issue 4 acceptance, CI-sized: 3 seeds x 10 s per robot and mode).

The full 20-seed table (60 s mark time, 30 s walks) is printed by tools/walk_table.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S
from sim3d.robot.physics import Physics
from sim3d.walk_check import run_walk

SEEDS = (0, 1, 2)
SECONDS = 10.0


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
@pytest.mark.parametrize("mode", ["mark", "forward", "backward", "reverse"])
def test_open_loop_walk_stays_up(robot: str, mode: str) -> None:
    res = [run_walk(robot, mode, SECONDS, seed) for seed in SEEDS]
    assert not any(r.fell for r in res), [r.fall for r in res]
    for r in res:
        assert r.seconds == pytest.approx(SECONDS)
        assert r.timeouts == 0  # every support switch came from a coronal CoP crossing
        assert r.max_tilt_deg < 10.0
        assert r.torso_z_range_mm < 15.0
    speed = np.mean([r.speed_mm_s for r in res])
    if mode == "mark":
        assert abs(speed) < 25.0
    elif mode == "forward":  # the calibrated speed scales (GAIT_PRESETS): measured within 3 % of 100 mm/s
        assert speed == pytest.approx(DEFAULT_WALK_SPEED_MM_S, rel=0.1)
    else:  # backward, and forward-then-backward measured after the reversal
        assert speed == pytest.approx(-DEFAULT_WALK_SPEED_MM_S, rel=0.1)
    if mode == "reverse":
        assert all(0.5 * SECONDS <= r.reversal_s < SECONDS for r in res)  # it reversed (nan: never), in the run


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_step_period_follows_the_cop_crossings_near_the_nominal_step(robot: str) -> None:
    from sim3d.control.gait import make_gait

    r = run_walk(robot, "mark", 6.0, 0)
    ts = make_gait(Physics(robot)).p.step_s
    assert 0.75 * ts <= r.step_period_s <= 1.05 * ts
    assert r.step_period_sd_s < 0.1 * ts


def test_speed_calibration_moves_the_scale_towards_the_command() -> None:
    """sim3d.walk_check.calibrate_speed, CI-sized (1 seed x 4 s, 2 rounds) from the uncalibrated scales."""
    from sim3d.walk_check import calibrate_speed

    c = calibrate_speed("nao_like", seeds=(0,), seconds=4.0, max_rounds=2)
    first, second = c.rounds[0], c.rounds[-1]
    assert len(c.rounds) == 2 and first.scale_forward == first.scale_backward == 1.0
    assert second.scale_forward > 1.0 and second.scale_backward > 1.0  # the robot falls short with scale 1
    assert abs(second.speed_forward_mm_s - 100.0) < abs(first.speed_forward_mm_s - 100.0)
    assert abs(second.speed_backward_mm_s + 100.0) < abs(first.speed_backward_mm_s + 100.0)
    assert first.falls == second.falls == 0


def test_the_gait_never_reads_ground_truth() -> None:
    """Structural check: the gait module touches no simulator state (ground truth, MuJoCo data)."""
    import re

    import sim3d.control.gait as gait_mod

    with open(gait_mod.__file__) as f:
        src = f.read()
    for pattern in (r"\.truth\b", r"\bxpos\b", r"\bsubtree_com\b", r"\.data\.", r"\bimport mujoco\b"):
        assert re.search(pattern, src) is None, pattern


@pytest.mark.parametrize(("robot", "low_mm", "high_mm"), [("nao_like", 4.0, 10.0), ("cycloid_like", 4.0, 10.0)])
def test_open_loop_gait_is_toppled_by_a_step_but_not_by_a_lower_one(robot: str, low_mm: float, high_mm: float) -> None:
    """tools/walk_table.py (10 walks per height, the real soles, 2026-12-21): Nao-like 0/10 falls at 1-6 mm, 1/10
    at 8 mm, 4/10 at 10 mm; Cycloid-like 0/10 at 1-5 mm, 2/10 at 6 mm, 9/10 at 10 mm. Two walks each here (seeds 0,
    1: both up at 4 mm, at least one down at 10 mm; the earlier model, on a sole the size of the FSR span, fell at
    8 mm on the Nao-like 10 times of 10)."""
    from sim3d.walk_check import run_step

    for seed in (0, 1):
        assert not run_step(robot, low_mm, seed).fell
    assert any(run_step(robot, high_mm, seed).fell for seed in (0, 1))
