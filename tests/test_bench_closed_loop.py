"""tools/bench_closed_loop.py: the replayed physics is the trial's own, and the tool runs (no timing asserted)."""

from __future__ import annotations

import numpy as np
import pytest

from tools import bench_closed_loop as bench


def test_replay_repeats_the_trials_physics_exactly():
    with bench.StepRecorder() as rec:
        res = bench._episode("nao_like", 0.3, 8.0)
    from sim3d.robot.specs import get_robot

    assert rec.calls and sum(n for _, n in rec.calls) == round(res.duration_s / get_robot("nao_like").physics_dt_s)
    _, same = rec.replay()  # (a speed: not asserted)
    assert same
    # the recorder only wraps while it is active
    import mujoco

    assert mujoco.mj_step is rec._orig
    assert np.isfinite(rec.end.qpos).all()


def test_library_floor_replays_the_trial_through_its_physics_exactly():
    with bench.TargetRecorder() as rec:
        res = bench._episode("nao_like", 0.3, 8.0)
    assert len(rec.targets) == round(res.duration_s / rec.phys.spec.control_dt_s)
    _, same, _ = rec.floor()
    assert same
    from sim3d.robot.physics import Physics

    assert Physics.set_targets_rad is rec._orig


def test_bench_runs_and_prints_every_row(capsys: pytest.CaptureFixture[str]):
    assert bench.main(["--seconds", "0.2", "--repeat", "1", "--height", "0"]) == 0
    out = capsys.readouterr().out
    for row in ("bare mj_step, standing", "trial replayed", "replayed through Physics", "library floor",
                "closed loop, whole trial",
                "closed loop + rerun", "0.8x the replay (tick loop) leaves it", "robot side alone",
                "between the physics steps",
                "observer (Pinocchio)", "the rest"):
        assert row in out
    assert "WARNING" not in out


def test_bench_rejects_bad_flags(capsys: pytest.CaptureFixture[str]):
    assert bench.main(["--seconds", "-1"]) == 2
    assert bench.main(["--robot", "asimo"]) == 2
    assert "valid: nao_like, cycloid_like" in capsys.readouterr().err


def test_robot_side_alone_commands_the_trials_targets_exactly():
    with bench.TargetRecorder() as targets, bench.ReadingsRecorder() as rec:
        res = bench._episode("nao_like", 0.3, 8.0)
    assert len(rec.readings) == len(targets.targets) == round(res.duration_s / targets.phys.spec.control_dt_s)
    _, same = rec.robot_side("nao_like", 0.3, 8.0, targets.targets)
    assert same
    # the check can fail: every encoder reading of one tick shifted by 10 mrad changes the commanded targets
    (fl, fr, acc, gyro, enc), t = rec.readings[5]
    rec.readings[5] = ((fl, fr, acc, gyro, enc + 0.01), t)
    _, same = rec.robot_side("nao_like", 0.3, 8.0, targets.targets)
    assert not same
    from sim3d.robot.physics import Physics

    assert Physics.sensed is rec._orig
