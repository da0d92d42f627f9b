"""tools/fig9_estimate.py: a short run writes a PNG and reports RMS; bad flags exit 2 with one line."""

import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "fig9_estimate.py"


def _run(*args):
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, timeout=300)


def test_short_run_writes_png(tmp_path):
    out = tmp_path / "fig9.png"
    p = _run("--robot", "cycloid_like", "--seconds", "2.5", "--skip-s", "1", "--push-every-s", "1.5",
             "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 10_000
    assert "RMS(x_est - x_true)" in p.stdout


def test_user_errors_exit_2_with_one_line(tmp_path):
    for args in (["--robot", "asimo"], ["--gain", "optimal"], ["--seconds", "0.5"],
                 ["--out", str(tmp_path / "missing" / "x.png")], ["--w-source", "guess"], ["--seconds", "abc"]):
        p = _run(*args)
        assert p.returncode == 2, (args, p.stderr)
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in p.stderr
