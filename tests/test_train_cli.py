"""python -m lipctl.train: a small run writes a loadable policy; bad input prints one line and exits 2."""

import os
import subprocess
import sys

import pytest
from cli_check import one_line_error

from lipctl.policy_file import load_policy
from lipctl.qlearning import MAX_TRAINING_TRIALS


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lipctl.train", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_small_run_writes_policy(tmp_path):
    out = tmp_path / "fwd.npz"
    r = run("--robot", "cycloid_like", "--goal", "backward", "--velocity", "75", "--foot-mm", "40",
            "--trials", "300", "--seed", "4", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "final average reward per step" in r.stdout
    p = load_policy(out)
    m = p.meta
    assert (m.robot, m.goal, m.velocity_mm_s, m.foot_mm, m.h_mm, m.trials, m.seed, m.ankle_only) == (
        "cycloid_like", "backward", -75.0, 40.0, 260.0, 300, 4, False)


@pytest.mark.parametrize(
    "args, msg",
    [
        (["--robot", "asimo", "--goal", "balance"], "unknown robot 'asimo'; valid robots: cycloid_like, nao_like"),
        (["--goal", "walk"], "unknown goal 'walk'"),
        (["--goal", "balance", "--trials", "-5"], f"--trials must be in [1, {MAX_TRAINING_TRIALS:,}]"),
        (["--goal", "balance", "--trials", "1" + "0" * 20], f"--trials must be in [1, {MAX_TRAINING_TRIALS:,}]"),
        (["--goal", "balance", "--trials", "many"], "invalid int value"),
        (["--goal", "forward", "--velocity", "-20"], "--velocity must be in"),
        (["--goal", "balance", "--foot-mm", "0"], "--foot-mm: foot length must be in (0, 1000] mm, got 0"),
        (["--goal", "balance", "--foot-mm", "inf"], "--foot-mm: foot length must be in (0, 1000] mm, got inf"),
        (["--goal", "balance", "--foot-mm", "1e9"], "--foot-mm: foot length must be in (0, 1000] mm"),  # issue 25
        (["--goal", "balance", "--seed", "-1"], "--seed must be >= 0"),
        (["--goal", "balance", "--out", "/nonexistent_dir/p.npz"], "cannot write output file"),
        (["--goal", "balance", "--out", "."], "cannot write output file"),
        (["--goal", "balance", "--velocity", "100"], "forward/backward goals only"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, args, msg):
    if "--out" not in args:
        args = [*args, "--out", str(tmp_path / "p.npz")]
    if "--trials" not in args:
        args = [*args, "--trials", "10"]
    r = run(*args, "--quiet")
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and msg in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "p.npz").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write read-only directories")
def test_read_only_dir(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    r = run("--goal", "balance", "--trials", "10", "--out", str(ro / "p.npz"))
    assert r.returncode == 2 and "cannot write" in r.stderr


def test_an_unwritable_out_is_refused_before_training(monkeypatch, capsys):
    """/proc takes no new file, even from root (for whom os.access says yes): refused before any training."""
    import lipctl.train as cli

    def no_training(*a, **k):
        raise AssertionError("trained before checking --out")

    monkeypatch.setattr(cli, "train", no_training)
    err = one_line_error(cli.main, ["--goal", "balance", "--out", "/proc/p.npz", "--trials", "10", "--quiet"], capsys)
    assert "cannot write output file /proc/p.npz" in err
