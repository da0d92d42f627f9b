"""Learned policy tables: one object (`Policy`) and its file format (.npz); the 2011 `.rl` import is lipctl.rl2011,
and lipctl.policy_file.load_policy reads either.

File format (version 1): a NumPy .npz (zip, compressed) holding
  - `c`, `d`: int8 arrays of shape grid.shape = (n_x, n_xdot, n_w, n_t) (n_w = 1 without a w axis), the greedy
    action per state, values in {-1, 0, 1};
  - `meta`: a 0-d unicode array with a JSON object: format_version, robot, goal, velocity_mm_s, h_mm,
    period_ms, foot_mm, ankle_only, grid (the bins, see `lipctl.mdp.Grid.to_dict`), trials, seed, learner
    (gamma, alpha, lambda, epsilon, steps per trial), learning_curve {trials, avg_reward_per_step},
    final_reward_per_step, outside ("clip" or "zero"), source, and (tables trained since issue 21) lip: the
    LipParams trained on (`LipParams.to_dict`) and lip_source: "paper" (lipctl.params' presets) or
    "identified <file> sha256:<hex>" (an identification file, lipctl.identified); files without them are read as
    before (lip None, lip_source None: not recorded);
  - optionally `q`: float16 Q table (n_states, n_actions).
`load_npz` checks all of it and raises `PolicyError` (a ValueError) naming the file.

`check_lip_match` says whether a table's LIP (period, pivot span) fits the robot it is to run on.

Lookup (`Policy.action`): t wraps at the period, each value maps to the nearest grid value (lipctl.mdp). Off the
grid, a policy with outside="clip" uses the nearest edge cell (the tables we learn); outside="zero" returns (0, 0)
(what the 2011 loader did).
"""

from __future__ import annotations

import functools
import json
import math
import os
import zipfile
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from numba import njit

from lipctl.identified import PAPER_SOURCE
from lipctl.lip import time_in_step_ms
from lipctl.mdp import GOALS, Grid, RewardSpec, action_tables, check_goal, flat_index, raw_nearest
from lipctl.params import LipParams, robot_preset

FORMAT_VERSION = 1
POLICY_DIR = Path(__file__).resolve().parent / "policies"


class PolicyError(ValueError):
    """A policy file that cannot be used; the message starts with the file name."""


@dataclass(frozen=True)
class PolicyMeta:
    robot: str
    goal: str
    velocity_mm_s: float | None  # desired x-dot (0 for balance; None if unknown, e.g. the 2011 table)
    h_mm: float
    period_ms: float  # T
    foot_mm: float | None
    ankle_only: bool
    grid: Grid
    trials: int | None = None
    seed: int | None = None
    learner: dict | None = None
    curve_trials: tuple[int, ...] = ()
    curve_reward_per_step: tuple[float, ...] = ()
    final_reward_per_step: float | None = None
    outside: str = "clip"
    source: str = "lipctl.train"
    format_version: int = FORMAT_VERSION
    lip: dict | None = None  # the LipParams trained on (LipParams.to_dict); None: not recorded (older files)
    lip_source: str | None = None  # "paper" or "identified <file> sha256:<hex>"; None: not recorded

    @property
    def lip_params(self) -> LipParams | None:
        """The LIP the table was trained on: `lip` if recorded, else the paper's LIP of h, period and foot (what
        every table before issue 21 was trained on), None when the foot is unknown."""
        if self.lip is not None:
            return LipParams.from_dict(self.lip)
        if self.foot_mm is None:
            return None
        return LipParams(h_mm=self.h_mm, foot_mm=self.foot_mm, period_ms=self.period_ms)

    @property
    def pivot_span_mm(self) -> float | None:
        """Toe pivot minus heel pivot of the LIP trained on (None: unknown)."""
        lip = self.lip_params
        return None if lip is None else lip.pivot_span_mm

    def to_json(self) -> str:
        d = asdict(self)
        d["grid"] = self.grid.to_dict()
        d["learning_curve"] = {"trials": list(d.pop("curve_trials")),
                               "avg_reward_per_step": list(d.pop("curve_reward_per_step"))}
        return json.dumps(d)

    @staticmethod
    def from_json(text: str) -> PolicyMeta:
        d = json.loads(text)
        curve = d.pop("learning_curve", {"trials": [], "avg_reward_per_step": []})
        return PolicyMeta(
            robot=str(d["robot"]),
            goal=str(d["goal"]),
            velocity_mm_s=None if d["velocity_mm_s"] is None else float(d["velocity_mm_s"]),
            h_mm=float(d["h_mm"]),
            period_ms=float(d["period_ms"]),
            foot_mm=None if d["foot_mm"] is None else float(d["foot_mm"]),
            ankle_only=bool(d["ankle_only"]),
            grid=Grid.from_dict(d["grid"]),
            trials=d.get("trials"),
            seed=d.get("seed"),
            learner=d.get("learner"),
            curve_trials=tuple(int(v) for v in curve["trials"]),
            curve_reward_per_step=tuple(float(v) for v in curve["avg_reward_per_step"]),
            final_reward_per_step=d.get("final_reward_per_step"),
            outside=str(d.get("outside", "clip")),
            source=str(d.get("source", "")),
            format_version=int(d["format_version"]),
            lip=None if d.get("lip") is None else dict(d["lip"]),
            lip_source=None if d.get("lip_source") is None else str(d["lip_source"]),
        )


class Policy:
    """A greedy policy table pi(x, x-dot, w, t) = (c, d) with its metadata."""

    def __init__(self, c: np.ndarray, d: np.ndarray, meta: PolicyMeta, q: np.ndarray | None = None,
                 name: str = "<in memory>"):
        """Checks the tables against meta (before narrowing them to int8); errors name `name` (e.g. the file)."""
        _check_tables(np.asarray(c), np.asarray(d), meta, q, name)
        self._c = np.array(c, dtype=np.int8)  # own read-only copies: lookups use kernel_table, built from them here
        self._d = np.array(d, dtype=np.int8)
        self._c.flags.writeable = self._d.flags.writeable = False
        self.meta = meta
        self.q = q
        # lookup's first arguments: the flat tables, the grid (Grid.as_array), the off-grid rule, the period (ms),
        # the trained LIP's swing window (ms after each step's start; d acts only inside it, see `lookup`)
        self.kernel_table = (self._c.ravel(), self._d.ravel(), meta.grid.as_array(), meta.outside == "zero",
                             float(meta.period_ms), d_window_ms(meta.lip_params))
        self._has_w = meta.grid.w_mm is not None

    @property
    def c(self) -> np.ndarray:
        """The table of c (int8, read-only), indexed [x, xdot, w, t]."""
        return self._c

    @property
    def d(self) -> np.ndarray:
        """The table of d (int8, read-only; all 0 in an ankle-only table)."""
        return self._d

    @property
    def ankle_only(self) -> bool:
        return self.meta.ankle_only

    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:
        """(c, d): c in {-1, 0, 1} (heel, centre, toe), d in {-1, 0, 1} (w change -5 / 0 / +5 mm).

        w is ignored by ankle-only tables (d is then always 0); t wraps at the period. ValueError for a state that
        is not finite."""
        if not (math.isfinite(x_mm) and math.isfinite(xdot_mm_s) and math.isfinite(t_ms)
                and (not self._has_w or math.isfinite(w_mm))):  # an ankle-only table does not look at w
            raise ValueError(f"policy lookup on a state that is not finite: {(x_mm, xdot_mm_s, w_mm, t_ms)}")
        return lookup(*self.kernel_table, float(x_mm), float(xdot_mm_s), float(w_mm), float(t_ms))

    def save(self, path: str | os.PathLike, include_q: bool = False) -> None:
        """Write the .npz file (see the module docstring). OSError if it cannot be written."""
        arrays = {"c": self.c, "d": self.d, "meta": np.array(self.meta.to_json())}
        if include_q and self.q is not None:
            arrays["q"] = self.q.astype(np.float16)
        with open(path, "wb") as f:
            np.savez_compressed(f, **arrays)

    @staticmethod
    def from_training(result, robot: str, spec: RewardSpec, params: LipParams, lip_source: str = PAPER_SOURCE
                      ) -> Policy:
        """Policy from a `lipctl.qlearning.TrainResult` trained on `params` (lip_source: where they came from,
        lipctl.identified.IdentifiedLip.source for an identification file)."""
        c, d = result.greedy_tables()
        cfg = result.config
        meta = PolicyMeta(
            robot=robot,
            goal=spec.goal,
            velocity_mm_s=float(spec.velocity_mm_s),
            h_mm=params.h_mm,
            period_ms=params.period_ms,
            foot_mm=params.foot_mm,
            ankle_only=result.ankle_only,
            grid=result.grid,
            trials=result.trials,
            seed=result.seed,
            learner={"method": "Watkins Q(lambda), replacing traces", "gamma": cfg.gamma, "alpha": cfg.alpha,
                     "lambda": cfg.lam, "epsilon": cfg.epsilon, "steps_per_trial": cfg.steps_per_trial},
            curve_trials=tuple(int(v) for v in result.curve_trials),
            curve_reward_per_step=tuple(float(v) for v in result.curve_reward_per_step),
            final_reward_per_step=result.final_reward_per_step,
            lip=params.to_dict(),
            lip_source=lip_source,
        )
        return Policy(c, d, meta, result.q)


def _check_tables(c, d, meta: PolicyMeta, q, name: str) -> None:
    if meta.format_version != FORMAT_VERSION:
        raise PolicyError(f"{name}: format version {meta.format_version}, this code reads {FORMAT_VERSION}")
    if meta.goal not in GOALS:
        raise PolicyError(f"{name}: unknown goal {meta.goal!r}; valid goals: {', '.join(GOALS)}")
    if meta.outside not in ("clip", "zero"):
        raise PolicyError(f"{name}: 'outside' must be 'clip' or 'zero', got {meta.outside!r}")
    shape = meta.grid.shape
    for key, arr in (("c", c), ("d", d)):
        if arr.shape != shape:
            raise PolicyError(f"{name}: table {key} has shape {arr.shape}, the bins give {shape}")
        if arr.size and (arr.min() < -1 or arr.max() > 1):
            raise PolicyError(f"{name}: table {key} has values outside {{-1, 0, 1}}")
    if meta.ankle_only == meta.grid.has_w:
        raise PolicyError(f"{name}: ankle_only={meta.ankle_only} but the bins {'have' if meta.grid.has_w else 'lack'}"
                          " a w axis")
    if meta.lip is not None:
        try:
            LipParams.from_dict(meta.lip)
        except (TypeError, ValueError) as e:
            raise PolicyError(f"{name}: bad lip in the metadata ({e})") from None
    if meta.ankle_only and np.any(d != 0):
        raise PolicyError(f"{name}: ankle-only table with non-zero d")
    if q is not None:
        n_a = len(action_tables(meta.ankle_only)[0])
        if q.shape != (meta.grid.n_states, n_a):
            raise PolicyError(f"{name}: Q has shape {q.shape}, expected {(meta.grid.n_states, n_a)}")


ZIP_MAGIC = b"PK\x03\x04"  # an .npz is a zip archive


def _load_npz(path: Path) -> Policy:
    name = str(path)
    try:
        with open(path, "rb") as fh:  # np.load would take any other file for a pickle, and say so
            if fh.read(len(ZIP_MAGIC)) != ZIP_MAGIC:
                raise PolicyError(f"{name}: not a policy file (a .npz from lipctl.train, or a 2011 table named *.rl)")
        with np.load(path, allow_pickle=False) as z:
            keys = set(z.files)
            missing = {"c", "d", "meta"} - keys
            if missing:
                raise PolicyError(f"{name}: not a policy file (missing {', '.join(sorted(missing))})")
            c = z["c"]
            d = z["d"]
            meta_text = str(z["meta"][()])
            q = z["q"] if "q" in keys else None
    except PolicyError:
        raise
    except FileNotFoundError:
        raise PolicyError(f"{name}: no such file") from None
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
        raise PolicyError(f"{name}: truncated or corrupt policy file ({type(e).__name__}: {e})") from None
    try:
        meta = PolicyMeta.from_json(meta_text)
    except (ValueError, KeyError, TypeError) as e:
        raise PolicyError(f"{name}: bad metadata ({type(e).__name__}: {e})") from None
    if not (np.issubdtype(c.dtype, np.integer) and np.issubdtype(d.dtype, np.integer)):
        raise PolicyError(f"{name}: tables must be integer, got {c.dtype}, {d.dtype}")
    return Policy(c, d, meta, q, name)


def load_npz(path: str | os.PathLike, goal: str | None = None) -> Policy:
    """Load a .npz policy; a given `goal` must match the file's. Raises PolicyError naming the file. (Either
    format, .npz or the 2011 .rl: lipctl.policy_file.load_policy.)"""
    path = Path(path)
    pol = _load_npz(path)
    if goal is not None and goal != pol.meta.goal:
        raise PolicyError(f"{path}: policy is for goal {pol.meta.goal!r}, asked for {goal!r}")
    return pol


LIP_VARIANTS = ("paper", "identified")  # the shipped tables' two sets: the paper's LIP, the robot's identified LIP


def check_lip_variant(lip: str) -> str:
    if lip not in LIP_VARIANTS:
        raise ValueError(f"unknown LIP variant {lip!r}; valid: {', '.join(LIP_VARIANTS)}")
    return lip


def shipped_name(robot: str, goal: str, ankle_only: bool, lip: str = "paper") -> str:
    """e.g. nao_like_balance_ankle.npz (the paper's LIP), nao_like_balance_ankle_foot_identified.npz."""
    suffix = "" if check_lip_variant(lip) == "paper" else f"_{lip}"
    return f"{robot}_{goal}_{'ankle' if ankle_only else 'ankle_foot'}{suffix}.npz"


def shipped_policy(robot: str, goal: str, ankle_only: bool = True, lip: str = "paper") -> Policy:
    """A policy shipped in lipctl/policies (made by tools/train_all.py), trained on the paper's LIP (lip="paper")
    or on the robot's identified one (lip="identified"). Read once per process and file version (every episode asks
    for three)."""
    robot_preset(robot)  # KeyError listing the valid robots
    check_goal(goal)
    path = POLICY_DIR / shipped_name(robot, goal, ankle_only, lip)
    try:
        st = path.stat()
    except OSError:
        return load_npz(path, goal)  # its error names the file
    return _shipped(str(path), goal, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=32)
def _shipped(path: str, goal: str, mtime_ns: int, size: int) -> Policy:
    return load_npz(path, goal)  # shared by every caller in the process: a Policy's tables are read-only


# check_lip_match's default tolerances (our choice): half a time bin of Table I (20 ms), two x bins (5 mm each)
PERIOD_TOLERANCE_MS = 10.0
PIVOT_SPAN_TOLERANCE_MM = 10.0


def check_lip_match(policy: Policy, period_ms: float, pivot_span_mm: float,
                    tol_period_ms: float = PERIOD_TOLERANCE_MS, tol_span_mm: float = PIVOT_SPAN_TOLERANCE_MM
                    ) -> str | None:
    """None if the table's LIP matches a robot whose walk cycle is period_ms and whose CoP can span pivot_span_mm
    (heel to toe) within the tolerances; else one line saying what differs. A table whose pivot span is unknown
    (no foot in its metadata) is judged on its period only."""
    meta = policy.meta
    where = "the paper's LIP" if meta.lip_source in (None, PAPER_SOURCE) else "an identified LIP"
    problems = []
    if not abs(meta.period_ms - period_ms) <= tol_period_ms:
        problems.append(f"period {meta.period_ms:g} ms, the robot's {period_ms:g} ms")
    span = meta.pivot_span_mm
    if span is not None and not abs(span - pivot_span_mm) <= tol_span_mm:
        problems.append(f"pivot span {span:g} mm, the robot's {pivot_span_mm:g} mm")
    if not problems:
        return None
    return (f"the {meta.robot} {meta.goal} table was trained on {where} with " + " and ".join(problems)
            + f" (tolerance {tol_period_ms:g} ms, {tol_span_mm:g} mm)")


_FAR = 1e15  # |v| beyond this (mm, mm/s, ms) is outside every grid: no float -> int conversion of it


@njit(cache=True)
def _axis_index(v, pgrid, k, zero_outside):  # noqa: ANN001, ANN202
    """Axis k's nearest index of v (mdp.raw_nearest); off the grid the edge (clip) or -1 (zero_outside)."""
    n = pgrid[k, 2]
    if abs(v) < _FAR:
        i = raw_nearest(v, pgrid[k, 0], pgrid[k, 1])
    else:
        i = -1 if v < pgrid[k, 0] else int(n)
    if zero_outside:
        return i if 0 <= i < n else -1
    return 0 if i < 0 else int(n) - 1 if i > n - 1 else i  # mdp.nearest_index's clip


def d_window_ms(lip: LipParams | None) -> np.ndarray:
    """[from, to) ms after each step's start (steps start at t = 0 and T/2) in which the LIP a table was trained on
    applies its d (LipParams.d_window_ms: lift-off to touch-down minus the swing delay; always, (-inf, inf), in the
    paper's LIP and for a table whose LIP is unknown)."""
    return np.array(lip.d_window_ms if lip is not None else (-math.inf, math.inf), dtype=float)


@njit(cache=True)
def in_d_window(t, period, d_window):  # noqa: ANN001, ANN201
    """Whether cycle time t (ms, in [0, period)) lies in d_window (`d_window_ms`, ms after its step's start)."""
    tp = time_in_step_ms(t, 0.5 * period)
    return d_window[0] <= tp < d_window[1]


@njit(cache=True)
def lookup(c_flat, d_flat, pgrid, zero_outside, period, d_window, x, xd, w, t):  # noqa: ANN001, ANN201
    """Policy.action compiled, on Policy.kernel_table (flat tables over pgrid = Grid.as_array()): (c, d) of the
    state's nearest cell, t wrapped at the period, off the grid clipped or (0, 0) (zero_outside); the state must be
    finite. The LIP evaluation (lipctl.evaluate) and the simulator's controller both look tables up here.

    d is 0 outside d_window (`d_window_ms`, ms after the step's start: the trained LIP's swing window, shortened by
    its swing delay): there that LIP ignores d (the foot is on the floor, or will land before it follows), so the
    table's d was never learnt, and on the robot it would move the swing-foot target and the estimator's w by 5 mm a
    tick that the LIP never counted."""
    t = t % period
    ix = _axis_index(x, pgrid, 0, zero_outside)
    ixd = _axis_index(xd, pgrid, 1, zero_outside)
    iw = 0 if int(pgrid[2, 2]) == 1 else _axis_index(w, pgrid, 2, zero_outside)  # no w axis: ankle-only
    it = _axis_index(t, pgrid, 3, zero_outside)
    if ix < 0 or ixd < 0 or iw < 0 or it < 0:
        return 0, 0
    s = flat_index(ix, ixd, iw, it, pgrid)
    d = int(d_flat[s]) if in_d_window(t, period, d_window) else 0
    return int(c_flat[s]), d
