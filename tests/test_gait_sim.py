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
        assert r.max_tilt_deg < 12.5  # walking backward 11.1-11.9 deg at most in tools.walk_table (2026-12-24)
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
    """sim3d.walk_check.calibrate_speed, CI-sized (1 seed x 4 s, 2 rounds) from the uncalibrated scales: each
    round's speeds are no further from the command than the first's, and it stops once both are within 5 %."""
    from sim3d.walk_check import CALIBRATION_TOLERANCE, calibrate_speed

    c = calibrate_speed("nao_like", seeds=(0,), seconds=4.0, max_rounds=2)
    first, last = c.rounds[0], c.rounds[-1]
    assert first.scale_forward == first.scale_backward == 1.0 and len(c.rounds) <= 2
    assert abs(last.speed_forward_mm_s - 100.0) <= abs(first.speed_forward_mm_s - 100.0)
    assert abs(last.speed_backward_mm_s + 100.0) <= abs(first.speed_backward_mm_s + 100.0)
    within = [abs(abs(v) / 100.0 - 1.0) <= CALIBRATION_TOLERANCE for v in (last.speed_forward_mm_s,
                                                                            last.speed_backward_mm_s)]
    assert c.converged == all(within) and (c.converged or len(c.rounds) == 2)
    assert all(r.falls == 0 for r in c.rounds)


def test_speed_calibration_brackets_the_command_and_backs_off_a_fall(monkeypatch: pytest.MonkeyPatch) -> None:
    """calibrate_speed's steps (sim3d.walk_check._next_scale): once 100 mm/s is bracketed the next scale is the
    false position through the bracket, not the secant through the last two measurements (which, where the speed
    is not smooth in the scale, can leave the bracket); a round that falls goes half-way back to the last scale that
    stood (a made-up robot, _mean_speed replaced)."""
    import sim3d.walk_check as wc

    seen = [(1.0, 60.0), (2.0, 130.0), (1.5, 120.0)]  # the secant through the last two: 0.5, outside (1, 1.5)
    assert wc._next_scale(seen, 100.0) == pytest.approx(1.0 + 40.0 * 0.5 / 60.0)
    assert wc._next_scale([(1.0, 60.0)], 100.0) == pytest.approx(100.0 / 60.0)  # one measurement: the ratio

    def fake(robot, mode, scales, speed_mm_s, seeds, seconds, gait_overrides, on_run):  # noqa: ANN001, ARG001
        if mode == "backward":
            return -100.0, 0
        sc = scales["speed_scale_forward"]
        return (float("nan"), 1) if sc > 2.0 else (40.0 * sc, 0)

    monkeypatch.setattr(wc, "_mean_speed", fake)
    c = wc.calibrate_speed("nao_like", max_rounds=4)
    # 2.5 fell: half-way back to 1; then the ratio 100 / 70 asks for 2.5 again, kept below it: half-way to it
    assert [r.scale_forward for r in c.rounds] == [1.0, 2.5, 1.75, pytest.approx(2.125)]
    assert c.rounds[1].falls == 1 and c.rounds[3].falls == 1 and not c.converged and c.scale_backward == 1.0


def test_the_gait_never_reads_ground_truth() -> None:
    """Structural check: the gait module touches no simulator state (ground truth, MuJoCo data)."""
    import re

    import sim3d.control.gait as gait_mod

    with open(gait_mod.__file__) as f:
        src = f.read()
    for pattern in (r"\.truth\b", r"\bxpos\b", r"\bsubtree_com\b", r"\.data\.", r"\bimport mujoco\b"):
        assert re.search(pattern, src) is None, pattern


@pytest.mark.parametrize(("robot", "low_mm", "high_mm"), [("nao_like", 4.0, 16.0), ("cycloid_like", 4.0, 14.0)])
def test_open_loop_gait_is_toppled_by_a_step_but_not_by_a_lower_one(robot: str, low_mm: float, high_mm: float) -> None:
    """`python -m tools.walk_table --steps-only --step-heights 4,6,8,10,12,14,16 --step-seeds 10` (2026-12-24, the
    walk at the commanded speed): Nao-like 0/10 falls at 4-8 mm, 1/10 at 10 mm, 4/10 at 12 and 14 mm, 9/10 at
    16 mm; Cycloid-like 0/10 at 4-6 mm, 4-5/10 at 8-12 mm, 9/10 at 14 mm; most of them forward. Two walks each here
    (seeds 0, 1: both up at 4 mm, at least one down at the higher step)."""
    from sim3d.walk_check import run_step

    for seed in (0, 1):
        assert not run_step(robot, low_mm, seed).fell
    assert any(run_step(robot, high_mm, seed).fell for seed in (0, 1))
