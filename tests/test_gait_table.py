"""tools/walk_table.py: one-line exit-2 errors and a tiny table."""

from __future__ import annotations

import pytest

from tools import walk_table


@pytest.mark.parametrize("argv", [["--robots", "foo"], ["--seeds", "0"], ["--step-heights", "a"],
                                  ["--gait", "nope=1"], ["--speed-table", "x"],
                                  ["--mark-seconds", "0.5"], ["--no-steps", "--steps-only"],
                                  ["--calibrate", "--gait", "speed_scale_forward=1.2"],
                                  ["--gait", "cycle_s=nan"], ["--gait", "cycle_s=-1"], ["--gait", "mov_frac=0.9"],
                                  ["--speed-table", "1e9"], ["--speed", "301"], ["--walk-seconds", "1e9"],
                                  ["--step-heights", "1e9"], ["--calibrate", "--speed-table", "50"]])
def test_bad_arguments_exit_2_with_one_line(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        walk_table.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("walk_table: error: ") and "\n" not in err


def test_tiny_table_prints_every_mode_and_the_step_row(capsys: pytest.CaptureFixture[str]) -> None:
    assert walk_table.main(["--robots", "nao_like", "--seeds", "1", "--mark-seconds", "2", "--walk-seconds", "2",
                            "--step-heights", "8", "--step-seeds", "1"]) == 0
    out = capsys.readouterr().out
    for mode in ("mark", "forward", "backward", "reverse"):
        assert f"nao_like      {mode}" in out
    assert "lowest toppling" in out and "0/1" in out


def test_speed_table_prints_the_command_and_the_ratio() -> None:
    # the table `--robots nao_like --speed-table 100` prints, from one seed x 2 s instead of the calibration's 3 x 10 s
    out = "\n".join(walk_table.speed_table(["nao_like"], [100.0], {}, seeds=(0,), seconds=2.0))
    assert "ratio" in out and "    100 " in out and "   -100 " in out
