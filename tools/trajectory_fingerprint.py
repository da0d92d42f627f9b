"""Fingerprint a fixed set of short episodes, to check that a change to the simulator keeps them bit for bit.

Each episode's fingerprint is a sha256 over, at every control tick, the MuJoCo state (qpos) and commands (ctrl)
after the tick and the tick's record (estimate, observations, pivot, support foot, policy action, degradations),
plus the episode's --json object. A refactoring or speed-up that claims to change no result must leave every
fingerprint unchanged: write one before the change, compare after it.

    python -m tools.trajectory_fingerprint --out before.json
    ... change the code ...
    python -m tools.trajectory_fingerprint --compare before.json     # exit 1 and the names if any differs

The set covers every scenario, both robots, controller on and off, sensor noise, lost readings and a dead force
sensor, foot placement and, when it is beside the checkout, the 2011 table. The fingerprints depend on the
machine's floating point (libm, OpenBLAS): compare runs made on the same machine and library versions.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

from lipctl.params import RL_PATH


def _cases() -> dict[str, Callable]:  # name -> () -> EpisodeResult
    from sim3d.low_bar import LowBar
    from sim3d.push import Push
    from sim3d.reverse import Reverse
    from sim3d.scenario import SENSOR_NOISE, ControllerChoice, run_episode
    from sim3d.sensors import SensorRealism
    from sim3d.step_obstacle import StepObstacle

    on, off = ControllerChoice("on"), ControllerChoice("off")
    cases = {
        "step 8 mm, nao, on": lambda: run_episode(StepObstacle(height_mm=8.0, duration_s=6), "nao_like", on, seed=0),
        "step 14 mm, nao, on": lambda: run_episode(StepObstacle(height_mm=14.0, duration_s=6), "nao_like", on, 3),
        "step 4 mm, cycloid, off": lambda: run_episode(StepObstacle(height_mm=4.0, duration_s=6), "cycloid_like",
                                                       off, 1),
        "step 14 mm, cycloid, on": lambda: run_episode(StepObstacle(height_mm=14.0, duration_s=6), "cycloid_like",
                                                       on, 2),
        "flat, nao, sensor noise": lambda: run_episode(StepObstacle(height_mm=0.0, duration_s=4), "nao_like", on, 5,
                                                       realism=SENSOR_NOISE),
        "flat, nao, foot placement": lambda: run_episode(StepObstacle(height_mm=0.0, duration_s=4), "nao_like",
                                                         ControllerChoice("on", foot_placement=True), 1),
        "flat, nao, dropouts and a dead FSR": lambda: run_episode(
            StepObstacle(height_mm=0.0, duration_s=4), "nao_like", on, 6,
            realism=SensorRealism(fsr_noise_n=0.5, dead_fsr="l_rl", dropout_prob=0.05)),
        "push, nao": lambda: run_episode(Push(duration_s=4), "nao_like", on, seed=2),
        "reverse, cycloid": lambda: run_episode(Reverse(duration_s=6), "cycloid_like", on, seed=2),
        "low bar, nao": lambda: run_episode(LowBar(duration_s=5), "nao_like", on, seed=2),
    }
    if RL_PATH.exists():
        table = ControllerChoice.parse(str(RL_PATH))
        cases["step 10 mm, nao, 2011 table"] = lambda: run_episode(StepObstacle(height_mm=10.0, duration_s=5),
                                                                   "nao_like", table, seed=4)
    return cases


@contextmanager
def _hashing_ticks():  # noqa: ANN202 (yields a sha256 object)
    """Every Walker.tick while inside feeds the yielded hash."""
    from sim3d import scenario

    digest = hashlib.sha256()
    original = scenario.Walker.tick

    def tick(walker):  # noqa: ANN001, ANN202
        fallen = original(walker)
        d, r = walker.phys.data, walker.last
        digest.update(d.qpos.tobytes())
        digest.update(d.ctrl.tobytes())
        ctl = r.control
        digest.update(repr((r.x_est_mm, r.xdot_est_mm_s, r.w_est_mm, r.t_ms, r.x_kin_mm, r.xdot_kin_mm_s,
                            r.pivot_mm, r.degraded, r.support, None if ctl is None else (ctl.c, ctl.a))).encode())
        return fallen

    scenario.Walker.tick = tick
    try:
        yield digest
    finally:
        scenario.Walker.tick = original


def fingerprints(names: list[str] | None = None) -> dict[str, str]:
    """name -> fingerprint (hex) of the chosen episodes (all by default)."""
    cases = _cases()
    out = {}
    for name in names or list(cases):
        with _hashing_ticks() as digest:
            result = cases[name]()
        digest.update(json.dumps(result.to_dict(), sort_keys=True).encode())
        out[name] = digest.hexdigest()
    return out


def _parse(argv: list[str] | None) -> tuple[argparse.Namespace, dict[str, str] | None]:
    """The flags and the fingerprints to compare with (None); a bad one ends with one line on stderr and
    SystemExit(2) (sim3d.cli.fail)."""
    from sim3d.cli import OneLineErrorParser, fail

    prog = "trajectory_fingerprint"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="write the fingerprints to this JSON file")
    ap.add_argument("--compare", type=Path, help="compare with the fingerprints in this JSON file (from --out)")
    ap.add_argument("--only", action="append", metavar="NAME",
                    help="only this episode (repeatable); the names are the keys of the JSON file")
    args = ap.parse_args(argv)
    known = list(_cases())
    for name in args.only or []:
        if name not in known:
            fail(prog, f"unknown episode {name!r}; valid: {' | '.join(known)}")
    before = None
    if args.compare is not None:
        try:
            before = json.loads(args.compare.read_text())
        except (OSError, ValueError) as err:
            fail(prog, f"--compare {args.compare}: cannot read it ({err})")
        if not isinstance(before, dict):
            fail(prog, f"--compare {args.compare}: not a file of fingerprints (from --out)")
    return args, before


def main(argv: list[str] | None = None) -> int:
    try:
        args, before = _parse(argv)
    except SystemExit as done:  # --help, or a bad flag (already reported)
        return int(done.code or 0)
    now = fingerprints(args.only)
    for name, fp in now.items():
        print(f"{fp[:16]}  {name}")
    if args.out is not None:
        args.out.write_text(json.dumps(now, indent=1) + "\n")
    if before is not None:
        missing = [n for n in now if n not in before]
        differ = [n for n in now if n in before and before[n] != now[n]]
        if missing:
            print(f"{len(missing)} not in {args.compare} (not compared): {'; '.join(missing)}")
        if differ:
            print(f"{len(differ)} of {len(now) - len(missing)} differ from {args.compare}: {'; '.join(differ)}")
            return 1
        print(f"all {len(now) - len(missing)} compared identical to {args.compare}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
