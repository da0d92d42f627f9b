"""Faults and randomisation of one episode: what the robot senses or how it acts, never the ground truth.

    --dead-fsr NAME      one force sensor reads 0 N throughout (NAME as the models' FSRs: {l,r}_{fl,fr,rl,rr});
                         sim3d.robot.sensors.SensorRealism.dead_fsr
    --fsr-dropout P      per control tick and per foot, the chance that the foot's 4 FSRs read NaN (a lost packet);
                         SensorRealism.fsr_dropout_prob
    --imu-bias DEG_S     a constant gyro pitch-rate (y, IMU frame) bias in deg/s, added to any --sensor-noise bias;
                         SensorRealism.imu_gyro_bias_rad_s
    --latency-ms MS      every servo command acts MS / 10 control ticks late (whole ticks of 10 ms, as the Nao's DCM
                         cycle delivers them): sim3d.control.controller.ControlLoop's command delay
    --mass-error PCT     every body of the simulated robot PCT % heavier (inertias too, the CoM where it was); the
                         gait, observer, estimator and controller keep the nominal robot: sim3d.robot.physics.build_spec
    --friction MU        the sliding friction of the feet on the floor and the obstacles (default the models' 0.7):
                         sim3d.robot.physics.build_spec

`Faults` carries them (all off by default); `Faults.text` is their canonical one-line form (only the ones set), which
sim3d.fall_curve and sim3d.fault_sweep put into their trial ids and trials.csv, and `Faults.from_text` reads back.

This module never imports MuJoCo (the CLIs' --help and flag checks start fast).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, fields, replace

from sim3d.robot.specs import FSR_ORDER, SIDES

DEAD_FSR_CHOICES: tuple[str, ...] = tuple(f"{s}_{p}" for s in SIDES for p in FSR_ORDER)  # sensors.DEAD_FSR_NAMES
CONTROL_TICK_MS = 10.0  # both robots' control tick (RobotSpec.control_dt_s; sim3d.control.gait_kernel.DT_S)
MAX_LATENCY_MS = 500.0  # a sanity bound: 50 ticks, a whole walk cycle
MAX_IMU_BIAS_DEG_S = 90.0
MASS_ERROR_RANGE_PCT = (-50.0, 100.0)  # exclusive below (a massless robot), inclusive above
FRICTION_RANGE = (0.0, 5.0)  # exclusive below, inclusive above


class FaultError(ValueError):
    """A fault value out of its range (one line for a CLI)."""


@dataclass(frozen=True)
class Faults:
    """One episode's faults; the defaults are no fault (`none`)."""

    dead_fsr: str | None = None
    fsr_dropout: float = 0.0  # probability per tick and foot
    imu_bias_deg_s: float = 0.0  # gyro pitch-rate bias
    latency_ms: float = 0.0  # servo commands this late (a multiple of CONTROL_TICK_MS)
    mass_error_pct: float = 0.0  # the simulated robot's masses (1 + pct / 100) times the nominal
    friction_mu: float | None = None  # the feet's sliding friction (None: the model's)

    def __post_init__(self) -> None:
        if self.dead_fsr is not None and self.dead_fsr not in DEAD_FSR_CHOICES:
            raise FaultError(f"--dead-fsr: unknown sensor {self.dead_fsr!r}; valid: {', '.join(DEAD_FSR_CHOICES)}")
        if not (math.isfinite(self.fsr_dropout) and 0.0 <= self.fsr_dropout <= 1.0):
            raise FaultError(f"--fsr-dropout must be a probability in [0, 1], got {self.fsr_dropout:g}")
        if not (math.isfinite(self.imu_bias_deg_s) and abs(self.imu_bias_deg_s) <= MAX_IMU_BIAS_DEG_S):
            raise FaultError(f"--imu-bias must be within +-{MAX_IMU_BIAS_DEG_S:g} deg/s, got {self.imu_bias_deg_s:g}")
        ticks = self.latency_ms / CONTROL_TICK_MS if math.isfinite(self.latency_ms) else math.nan
        if not (0.0 <= self.latency_ms <= MAX_LATENCY_MS and ticks == round(ticks)):
            raise FaultError(f"--latency-ms must be a whole number of {CONTROL_TICK_MS:g} ms control ticks in "
                             f"[0, {MAX_LATENCY_MS:g}] ms, got {self.latency_ms:g}")
        lo, hi = MASS_ERROR_RANGE_PCT
        if not (math.isfinite(self.mass_error_pct) and lo < self.mass_error_pct <= hi):
            raise FaultError(f"--mass-error must be in ({lo:g}, {hi:g}] %, got {self.mass_error_pct:g}")
        lo, hi = FRICTION_RANGE
        if self.friction_mu is not None and not (math.isfinite(self.friction_mu) and lo < self.friction_mu <= hi):
            raise FaultError(f"--friction must be in ({lo:g}, {hi:g}], got {self.friction_mu:g}")

    @property
    def none(self) -> bool:
        return self == Faults()

    @property
    def latency_ticks(self) -> int:
        """Whole control ticks the servo commands are late."""
        return int(round(self.latency_ms / CONTROL_TICK_MS))

    @property
    def mass_scale(self) -> float:
        return 1.0 + self.mass_error_pct / 100.0

    @property
    def text(self) -> str:
        """The faults set, canonical: 'name=value' joined by ',' in field order ('' for none)."""
        out = []
        for f in fields(self):
            v = getattr(self, f.name)
            if v != f.default:
                out.append(f"{f.name}={v if isinstance(v, str) else _num(v)}")
        return ",".join(out)

    @classmethod
    def from_text(cls, text: str) -> Faults:
        """`text`'s inverse (FaultError for a malformed one)."""
        kinds = {f.name: f for f in fields(cls)}
        values: dict = {}
        for part in filter(None, (p.strip() for p in text.split(","))):
            name, _, value = part.partition("=")
            if name not in kinds or not value:
                raise FaultError(f"unknown fault {part!r}; valid: {', '.join(kinds)} (name=value)")
            try:
                values[name] = value if name == "dead_fsr" else float(value)
            except ValueError:
                raise FaultError(f"fault {name}: expected a number, got {value!r}") from None
        return cls(**values)

    def realism(self, base):  # noqa: ANN001, ANN201 (sim3d.robot.sensors.SensorRealism | None, the same back)
        """`base` (None: ideal sensors) with this fault set's sensor faults added; None when there are none."""
        if self.dead_fsr is None and self.fsr_dropout == 0 and self.imu_bias_deg_s == 0:
            return base
        from sim3d.robot.sensors import SensorRealism

        r = SensorRealism() if base is None else base
        bx, by, bz = r.imu_gyro_bias_rad_s
        return replace(r, dead_fsr=self.dead_fsr if self.dead_fsr is not None else r.dead_fsr,
                       fsr_dropout_prob=self.fsr_dropout,
                       imu_gyro_bias_rad_s=(bx, by + math.radians(self.imu_bias_deg_s), bz))


def _num(v: float) -> str:
    """A number in the canonical text: '%g' when exact, else its repr."""
    short = f"{float(v):g}"
    return short if float(short) == float(v) else repr(float(v))


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def add_arguments(ap: argparse.ArgumentParser, per: str = "the episode") -> None:
    """The fault flags (all off by default) on a CLI's parser; `from_args` reads them."""
    g = ap.add_argument_group("faults (what the robot senses or how it acts; never the ground truth)")
    g.add_argument("--dead-fsr", default=None, choices=DEAD_FSR_CHOICES, metavar="NAME",
                   help=f"one force sensor reads 0 N in {per}: {', '.join(DEAD_FSR_CHOICES)}")
    g.add_argument("--fsr-dropout", type=_float, default=0.0, metavar="P",
                   help="chance per 10 ms tick and foot that the foot's 4 FSR readings are lost (NaN); default 0")
    g.add_argument("--imu-bias", type=_float, default=0.0, metavar="DEG_S",
                   help="constant gyro pitch-rate bias, deg/s (on top of --sensor-noise's); default 0")
    g.add_argument("--latency-ms", type=_float, default=0.0, metavar="MS",
                   help="servo commands act this late: whole 10 ms ticks (as the Nao's DCM cycle); default 0")
    g.add_argument("--mass-error", type=_float, default=0.0, metavar="PCT",
                   help="every body of the simulated robot PCT %% heavier (negative: lighter); the controller and "
                        "estimator keep the nominal robot; default 0")
    g.add_argument("--friction", type=_float, default=None, metavar="MU",
                   help="sliding friction of the feet on the floor and obstacles (default the models' 0.7)")


def from_args(args: argparse.Namespace) -> Faults:
    """The Faults of parsed `add_arguments` flags (FaultError, one line, for a value out of range)."""
    return Faults(dead_fsr=args.dead_fsr, fsr_dropout=args.fsr_dropout, imu_bias_deg_s=args.imu_bias,
                  latency_ms=args.latency_ms, mass_error_pct=args.mass_error, friction_mu=args.friction)
