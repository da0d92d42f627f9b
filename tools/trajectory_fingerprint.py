"""Fingerprint a fixed set of short episodes, to check that a change to the simulator keeps them bit for bit.

Each episode's fingerprint is a sha256 over, at every control tick, the MuJoCo state (qpos) and commands (ctrl)
after the tick and what the loop logged (estimate and truth, readings, policy action, ankle change, phase), plus
the episode's --json object; the episode runs with run_episode's log hook (sim3d.log's interface) pointed at it.
A refactoring or speed-up that claims to change no result must leave every fingerprint unchanged: write one
before the change, compare after it.

    python -m tools.trajectory_fingerprint --out before.json
    ... change the code ...
    python -m tools.trajectory_fingerprint --compare before.json     # exit 1 and the names if any differs

The set covers every scenario, both robots, controller on and off, sensor noise, lost readings and a dead force
sensor, foot placement (on flat ground, and after a hard push where its mirror fallback acts) and, when it is
beside the checkout (or given with --rl-table PATH), the 2011 table (controller.rl from rUNSWift's 2014 code
release, GPL-2, image/home/nao/data/controller.rl; not shipped here).
The fingerprints depend on the machine's floating point (libm, OpenBLAS): compare runs made on the same machine
and library versions.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from lipctl.params import RL_PATH, RL_TABLE_HELP


def _cases(rl_path: Path | None = None) -> dict[str, tuple]:
    """name -> (scenario, robot, controller choice, seed, sensor realism or None); the 2011 table's episode when
    rl_path (default RL_PATH) is a file."""
    from sim3d.low_bar import LowBar
    from sim3d.push import Push, PushForward
    from sim3d.reverse import Reverse
    from sim3d.robot.sensors import SensorRealism
    from sim3d.scenario import SENSOR_NOISE, ControllerChoice
    from sim3d.step_obstacle import StepObstacle

    on, off = ControllerChoice("on"), ControllerChoice("off")
    cases = {
        "step 8 mm, nao, on": (StepObstacle(height_mm=8.0, duration_s=6), "nao_like", on, 0, None),
        "step 14 mm, nao, on": (StepObstacle(height_mm=14.0, duration_s=6), "nao_like", on, 3, None),
        "step 4 mm, cycloid, off": (StepObstacle(height_mm=4.0, duration_s=6), "cycloid_like", off, 1, None),
        "step 14 mm, cycloid, on": (StepObstacle(height_mm=14.0, duration_s=6), "cycloid_like", on, 2, None),
        "flat, nao, sensor noise": (StepObstacle(height_mm=0.0, duration_s=4), "nao_like", on, 5, SENSOR_NOISE),
        "flat, nao, foot placement": (StepObstacle(height_mm=0.0, duration_s=4), "nao_like",
                                      ControllerChoice("on", foot_placement=True), 1, None),
        "flat, nao, dropouts and a dead FSR": (StepObstacle(height_mm=0.0, duration_s=4), "nao_like", on, 6,
                                               SensorRealism(fsr_noise_n=0.5, dead_fsr="l_rl", dropout_prob=0.05)),
        "push, nao": (Push(duration_s=4), "nao_like", on, 2, None),
        # a hard push: the foot table's mirror fallback (lipctl.fallback) acts on some of its ticks
        "push forward 1.5 N s, cycloid, foot placement": (PushForward(impulse_ns=1.5, duration_s=3), "cycloid_like",
                                                           ControllerChoice("on", foot_placement=True), 50014, None),
        "reverse, cycloid": (Reverse(duration_s=6), "cycloid_like", on, 2, None),
        "low bar, nao": (LowBar(duration_s=5), "nao_like", on, 2, None),
    }
    rl_path = RL_PATH if rl_path is None else rl_path
    if rl_path.is_file():  # the choice's label names the file: a copy elsewhere must keep the name controller.rl has
        cases["step 10 mm, nao, 2011 table"] = (StepObstacle(height_mm=10.0, duration_s=5), "nao_like",
                                                # its LIP (the paper's Nao) does not fit the robot's: allowed, as
                                                # in Fig 10 (refused without it since the identified tables)
                                                ControllerChoice.parse(str(rl_path), allow_mismatch=True), 4, None)
    return cases


class _HashLog:
    """A run log (sim3d.log's interface, through run_episode's log hook) that hashes every tick it is given: the
    MuJoCo state and commands, and the loop's logged series (estimate, readings, action, phase)."""

    enabled = True

    def __init__(self) -> None:
        self.digest, self.ticks = hashlib.sha256(), 0

    def log_model(self, model) -> None:  # noqa: ANN001
        pass

    def tick(self, time_s, data, series=None, markers=None, loop_time_s=None, loop_series=None) -> None:  # noqa: ANN001
        self.ticks += 1
        self.digest.update(data.qpos.tobytes())
        self.digest.update(data.ctrl.tobytes())
        for name in sorted(loop_series or {}):
            self.digest.update(np.asarray(loop_series[name], dtype=float).tobytes())

    def close(self) -> None:
        pass


def fingerprint(name: str, rl_path: Path | None = None) -> tuple[str, int]:
    """(the fingerprint (hex) of the named episode, the ticks it hashed)."""
    from sim3d.scenario import run_episode

    scenario, robot, choice, seed, realism = _cases(rl_path)[name]
    log = _HashLog()
    result = run_episode(scenario, robot, choice, seed=seed, log=log, realism=realism)
    log.digest.update(json.dumps(result.to_dict(), sort_keys=True).encode())
    return log.digest.hexdigest(), log.ticks


def fingerprints(names: list[str] | None = None, rl_path: Path | None = None) -> dict[str, str]:
    """name -> fingerprint (hex) of the chosen episodes (all by default)."""
    return {name: fingerprint(name, rl_path)[0] for name in names or list(_cases(rl_path))}


def _parse(argv: list[str] | None) -> tuple[argparse.Namespace, dict[str, str] | None]:
    """The flags and the fingerprints to compare with (None); a bad one ends with one line on stderr and
    SystemExit(2) (sim3d.cli.fail)."""
    from sim3d.cli import OneLineErrorParser, check_writable_file, fail

    prog = "trajectory_fingerprint"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, help="write the fingerprints to this JSON file")
    ap.add_argument("--compare", type=Path, help="compare with the fingerprints in this JSON file (from --out)")
    ap.add_argument("--only", action="append", metavar="NAME",
                    help="only this episode (repeatable); the names are the keys of the JSON file")
    ap.add_argument("--rl-table", type=Path, default=None, metavar="PATH",
                    help=RL_TABLE_HELP + "; without it, the 2011 table's episode is left out")
    args = ap.parse_args(argv)
    if args.rl_table is not None and not args.rl_table.is_file():
        fail(prog, f"--rl-table {str(args.rl_table)!r}: no such file ({RL_TABLE_HELP})")
    known = list(_cases(args.rl_table))
    for name in args.only or []:
        if name not in known:
            fail(prog, f"unknown episode {name!r}; valid: {' | '.join(known)}")
    if args.out is not None:  # before the episodes: a folder, /proc, a missing folder, a path under a file
        check_writable_file(prog, args.out, "--out")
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
    now = fingerprints(args.only, args.rl_table)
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
