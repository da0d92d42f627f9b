"""What the scenario CLIs share: common flags, one-line user errors (exit 2), the summary or --json output (the
summary's first line is the outcome: FELL, or the scenario's other outcomes, e.g. climbed / stalled).

sim3d.scenario (MuJoCo, rerun, numba, ...) is imported only inside the functions that need it (the scenario CLIs'
parser and checks, and the episode itself), so that the tools which only take this module's argparse types and
output checks start fast on --help or a bad flag."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from lipctl.files import check_writable, probe_folder

if TYPE_CHECKING:
    from sim3d.scenario import ControllerChoice, EpisodeResult, Scenario


def _int_at_least(text: str, lowest: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < lowest:
        raise argparse.ArgumentTypeError(f"must be >= {lowest}, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: a whole number >= 0 (seeds, counts where 0 means none)."""
    return _int_at_least(text, 0)


def folder(text: str) -> Path:
    """argparse type: an output folder's path (Path("") would be the current folder: an empty one is refused)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("needs a folder for the run's files, got an empty path")
    return Path(text)


def worker_count(text: str) -> int:
    """argparse type: a number of sweep worker processes, 1 .. sim3d.experiments.sweep.MAX_WORKERS (4 per core)."""
    from sim3d.experiments.sweep import MAX_WORKERS

    v = _int_at_least(text, 1)
    if v > MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_WORKERS} (4 per core), got {text!r}")
    return v


def name_list(valid: tuple[str, ...], what: str) -> Callable[[str], list[str]]:
    """An argparse type: a comma list of names, each one of `valid` (what: 'robot', 'goal', ... for the error)."""
    def parse(text: str) -> list[str]:
        names = [v.strip() for v in text.split(",") if v.strip()]
        bad = [n for n in names if n not in valid]
        if not names or bad:
            raise argparse.ArgumentTypeError(f"unknown {what} {bad or text!r}; valid: {', '.join(valid)}")
        return names
    return parse


def training_trials(text: str) -> int:
    """argparse type: a learner's trial count, 1 .. lipctl.qlearning.MAX_TRAINING_TRIALS."""
    from lipctl.qlearning import MAX_TRAINING_TRIALS

    v = _int_at_least(text, 1)
    if v > MAX_TRAINING_TRIALS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_TRAINING_TRIALS:,} (lipctl.qlearning), got {text!r}")
    return v


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def values_may_be_negative(argv: list[str], flags: set[str]) -> list[str]:
    """argv with `FLAG VALUE` joined to `FLAG=VALUE` for the given flags when VALUE starts with '-' and a digit or
    a '.' (a range such as -4:4:2, which argparse would take for an unknown flag and report the flag's value as
    missing)."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in flags and i + 1 < len(argv) and len(argv[i + 1]) > 1 and argv[i + 1][0] == "-" \
                and (argv[i + 1][1].isdigit() or argv[i + 1][1] == "."):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def add_executor_arguments(ap: argparse.ArgumentParser, same: str = "the same trials.csv rows either way") -> None:
    """--executor pool|ray and --address ADDR of a sweep (sim3d.experiments.sweep.run_sweep); check_executor validates
    them."""
    from sim3d.experiments.sweep import EXECUTORS

    ap.add_argument("--executor", default="pool", choices=EXECUTORS,
                    help="pool: this machine's worker processes (default); ray: Ray tasks (pip install -e "
                         f"'.[ray]'), --workers of them in flight; {same}")
    ap.add_argument("--address", default=None, metavar="ADDR",
                    help="with --executor ray: a running Ray cluster's address (e.g. auto, or HOST:6379); default a "
                         "local Ray of --workers CPUs")


def check_executor(prog: str, args: argparse.Namespace) -> None:
    """One line, exit 2: --address without --executor ray, or --executor ray without ray installed."""
    from sim3d.experiments.sweep import ray_problem

    if args.address is not None and args.executor != "ray":
        fail(prog, "--address belongs to --executor ray")
    if args.executor == "ray":
        problem = ray_problem()
        if problem is not None:
            fail(prog, f"--executor ray: {problem}")


class OneLineErrorParser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2 (the usage dump is left out)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser(prog: str, description: str, default_duration_s: float,
           default_speed_mm_s: float) -> argparse.ArgumentParser:
    """The scenario CLIs' shared flags; the defaults shown are the scenario's own (its dataclass fields)."""
    from sim3d.scenario import CONTROLLER_CHOICES, DEFAULT_SHIPPED_LIP

    ap = OneLineErrorParser(prog=prog, description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="robot model: nao_like (default) or cycloid_like")
    ap.add_argument("--controller", default="on", metavar="on|off|paper|identified|gyro|cp-ankle|cp-step|PATH",
                    help=f"sagittal controller: {CONTROLLER_CHOICES}; default on ({DEFAULT_SHIPPED_LIP} tables)")
    ap.add_argument("--allow-mismatch", action="store_true",
                    help="run a table trained for another walk period or pivot span than the robot's, for another "
                         "robot, or a table file of another goal than the scenario's (refused otherwise; a warning "
                         "line each, and the result's controller_lip_mismatch, policy_robot, policy_goal say what "
                         "differs)")
    ap.add_argument("--foot-placement", action="store_true",
                    help="use the ankle + swing-foot placement tables (default: ankle-only, as on the real robots)")
    ap.add_argument("--seed", type=nonnegative_int, default=0,
                    help="seed of every random draw in the episode (default 0)")
    ap.add_argument("--duration", type=float, default=default_duration_s,
                    help=f"simulated seconds (default {default_duration_s:g})")
    ap.add_argument("--speed", type=float, default=None, metavar="MM_PER_S",
                    help=f"walk speed command in mm/s (default {default_speed_mm_s:g})")
    ap.add_argument("--rrd", type=Path, default=None, metavar="FILE", help="write a rerun recording (headless)")
    ap.add_argument("--spawn", action="store_true",
                    help="open the rerun viewer and stream the run to it (needs a screen, or a viewer already "
                         "listening on rerun's port, sim3d.log.VIEWER_PORT; else use --rrd)")
    ap.add_argument("--sensor-noise", action="store_true",
                    help="noisy, biased, one-tick-late sensors (sim3d.scenario.SENSOR_NOISE; default: ideal sensors)")
    ap.add_argument("--json", action="store_true",
                    help="print one JSON object on stdout instead of the summary (with the faults set and the "
                         "provenance: versions and git commit, sim3d.experiments.sweep.provenance)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    from sim3d.robot import faults

    faults.add_arguments(ap)
    return ap


def fail(prog: str, message: str) -> None:
    print(f"{prog}: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def make_writable_dir(prog: str, path: Path, flag: str = "--out") -> None:
    """Create the output folder and check that a file can be written there (else one line, exit 2), before any
    long run starts."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe_folder(path)
    except OSError as err:
        fail(prog, f"{flag} {str(path)!r} is not writable: {err.strerror}")


def check_writable_file(prog: str, path: Path, flag: str = "--out", image: bool = False) -> None:
    """Check, before a long run, that `path` can be written (its folder takes a probe file; an existing file must
    be writable); with `image`, also that matplotlib can save that file type. Else one line, exit 2."""
    try:
        check_writable(path)
    except OSError as err:
        fail(prog, f"{flag}: cannot write {str(path)!r}: {err.strerror}")
    if image:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        if path.suffix.lstrip(".").lower() not in kinds:
            fail(prog, f"{flag}: matplotlib cannot write {path.suffix or 'a file without a suffix'!r}; "
                       f"valid: {', '.join('.' + k for k in sorted(kinds))}")


def check_common(prog: str, args: argparse.Namespace) -> ControllerChoice:
    """Validate the shared flags; returns the controller choice. Exits 2 with one line on bad input."""
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    if args.robot not in ROBOTS:
        fail(prog, f"unknown robot {args.robot!r}; valid robots: {', '.join(sorted(ROBOTS))}")
    if args.rrd is not None:  # checked here, before rerun: its own failure comes with a log warning on stderr
        check_writable_file(prog, args.rrd, "--rrd")
    if args.spawn:
        from sim3d.log import spawn_problem

        problem = spawn_problem()
        if problem is not None:
            fail(prog, f"--spawn: {problem}")
    try:
        choice = ControllerChoice.parse(args.controller, foot_placement=args.foot_placement,
                                        allow_mismatch=args.allow_mismatch)
        if choice.kind != "off":  # a bad or mismatched table: one line now, before any file is opened
            load_policies(choice, args.robot)
        return choice
    except UserError as err:
        fail(prog, str(err))


def warn_mismatches(prog: str, policies: dict, robot: str, goals) -> None:  # noqa: ANN001
    """One line on stderr for each mismatch --allow-mismatch let through (the result records each: policy_robot,
    policy_goal, controller_lip_mismatch)."""
    from sim3d.scenario import lip_mismatches, policy_goal_mismatch, policy_robot_mismatch

    other = policy_robot_mismatch(policies, robot)
    if other is not None:
        print(f"{prog}: warning: a table trained for the {other} runs the {robot} (policy_robot)", file=sys.stderr)
    wrong = policy_goal_mismatch(policies, goals)
    if wrong is not None:
        print(f"{prog}: warning: tables of other goals drive this run: {wrong} (policy_goal)", file=sys.stderr)
    for line in lip_mismatches(policies, robot):
        print(f"{prog}: warning: {line} (controller_lip_mismatch)", file=sys.stderr)


def check_faults(prog: str, args: argparse.Namespace):  # noqa: ANN201 (sim3d.robot.faults.Faults)
    """The fault flags (sim3d.robot.faults.add_arguments) as a Faults; one line, exit 2, for a value out of range."""
    from sim3d.robot import faults

    try:
        return faults.from_args(args)
    except faults.FaultError as err:
        fail(prog, str(err))


def run_cli(prog: str, args: argparse.Namespace, make_scenario: Callable[[], Scenario],
            summary: Callable[[EpisodeResult], list[str]]) -> int:
    """Build the scenario, run it, print the summary lines (or --json). Returns the exit status (0)."""
    from sim3d import log as slog
    from sim3d.scenario import SENSOR_NOISE, UserError, load_policies, run_episode

    faults = check_faults(prog, args)
    choice = check_common(prog, args)
    try:
        scenario = make_scenario()
        if args.speed is not None:
            scenario.speed_mm_s = float(args.speed)
        scenario.duration_s = float(args.duration)
        scenario.validate()
        if choice.kind != "off":  # the goals the scenario sets, against a table file's (load_policies)
            warn_mismatches(prog, load_policies(choice, args.robot, scenario.goals()), args.robot, scenario.goals())
        # the recording goes to a fresh file beside --rrd, which replaces --rrd when the episode has run (or was cut
        # short by anything but a user error: that partial recording is kept, it can be read back); a user error
        # the scenario finds only once the robot exists (push --phase beyond its walk cycle) leaves --rrd as it was
        partial = None if args.rrd is None else args.rrd.with_name(f".{args.rrd.name}.partial")
        try:
            log = slog.RunLog.open(rrd=partial, spawn=args.spawn,
                                   application_id=f"biped_feet_{prog.split('.')[-1]}")
        except (RuntimeError, OSError) as err:  # rerun could not create the file or start the viewer
            raise UserError(f"--rrd/--spawn: {err}") from None
        try:
            result = run_episode(scenario, args.robot, choice, seed=args.seed, log=log,
                                 realism=SENSOR_NOISE if args.sensor_noise else None,
                                 progress=not (args.no_progress or args.json), faults=faults)
        except UserError:
            if partial is not None:
                partial.unlink(missing_ok=True)
            raise
        finally:
            if partial is not None and partial.exists():
                os.replace(partial, args.rrd)
    except UserError as err:
        fail(prog, str(err))
    if args.json:
        from sim3d.experiments.sweep import provenance

        print(json.dumps({**result.to_dict(), "faults": faults.text, "provenance": provenance()}, sort_keys=True))
    else:
        head = "FELL" if result.fell else result.outcome
        lines = [f"{head}: {result.robot}, controller {result.controller}, seed {result.seed}"
                 + (f", faults {faults.text}" if not faults.none else "")]
        if result.fell:
            where = f", {result.fall_where.replace('_', ' ')}" if result.fall_where else ""
            lines.append(f"  fell {result.fall_direction} at t = {result.fall_time_s:.2f} s "
                         f"({result.fall_reason}{where})")
        lines.append(f"  largest torso tilt {result.max_tilt_deg:.1f} deg over {result.duration_s:.2f} s simulated")
        if result.mirror_fallback_ticks is not None:
            lines.append(f"  the foot table's d replaced by the mirror's on {result.mirror_fallback_ticks} control "
                         "ticks (where its LIP falls, lipctl.fallback)")
        lines += [f"  {line}" for line in summary(result)]
        lines.append(f"  real-time factor {result.rtf:.1f}")
        if args.rrd is not None:
            lines.append(f"  rerun recording: {args.rrd}  (view: rerun {args.rrd})")
        print("\n".join(lines))
    return 0
