"""The paper's MDP (section III, Table I): state grids held as data, actions, and the reward.

Discretisation rule (used everywhere, once): a continuous value maps to the NEAREST grid value,
index = floor((v - start) / step + 0.5) (ties go to the upper value). Table I's time variable is "24 bins of
20 ms"; it is held as the bin centres 10, 30, ..., 470 ms, so that the nearest-value rule gives exactly those
bins ([0, 20) -> 10, [20, 40) -> 30, ...). The 2011 rUNSWift table's time grid is 0, 20, ..., 480 ms (25 values).

"In range": x, x-dot and w must lie within [first, last] grid value (Table I: |x| <= 50 mm, |x-dot| <= 300 mm/s,
|w| <= 50 mm); leaving it is a failure (reward -1000, the trial ends). Time wraps and never leaves its range.

"Close to" a target (the one definition of the paper's "close to zero", "at the desired velocity", "near T/4"):
the value's grid index equals the target's grid index, i.e. both fall in the same bin. With Table I that is
-2.5 <= x < 2.5 mm (a value half-way between grid values goes to the upper one), |x-dot - v| < 12.5 mm/s (for v on
the grid, the same tie rule), -2.5 <= w < 2.5 mm, and t in the 20 ms bin containing T/4 or 3T/4 ([120, 140) and
[360, 380) ms: both fall on a bin edge, and the tie rule puts them at the start of the later bin).

Rewards per transition, on the state reached: -1000 on leaving the range (the trial ends; no goal reward);
otherwise +1000 when the goal's "close" conditions all hold; plus -1 if c != 0 (toe or heel pressure) and -10 if
d != 0 (swing-foot move), always.
Balance goal: x, x-dot and w close to 0. Walk goals: x close to 0, x-dot close to the desired velocity, t near
T/4 or 3T/4 (w is free; for a LIP identified with an earlier exchange E, near the middle of its step, E/2 and
T/2 + E/2: RewardSpec.for_lip).

Actions: c in {-1, 0, +1} (heel, centre, toe pivot), d in {-1, 0, +1} (w changes by d * 5 mm). Internally an
action is an index; index 0 is always the no-op (c = 0, d = 0), so that ties in Q (e.g. never-visited states)
resolve to "do nothing". Ankle-only mode has 3 actions (d = 0) and no w dimension in the table (w = x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lipctl.params import PAPER_PERIOD_MS

GOALS = ("balance", "forward", "backward")

# Default walking speed for the forward / backward goals, mm/s. Our choice (the paper gives none): a moderate
# speed on the x-dot grid (4 steps of 25 mm/s), well inside Table I's +-300 mm/s and below the Nao's full walking
# speed (22 cm/s in 2010, 30-34 cm/s in 2014, Walk2014 report); at 100 mm/s the CoM travels ~12 mm each quarter
# cycle (v * T/4), so the walk's x swing stays well inside the +-50 mm grid.
DEFAULT_WALK_SPEED_MM_S = 100.0

REWARD_FAIL = -1000.0  # leaving the range of x, x-dot or w (trial ends)
REWARD_GOAL = 1000.0  # goal states, see module docstring
COST_PIVOT = -1.0  # c != 0: toe or heel pressure
COST_SWING = -10.0  # d != 0: moving the swing foot

# action index -> (c, d); index 0 is the no-op (see module docstring)
ACTION_C_FOOT = np.array([0, -1, 1, 0, -1, 1, 0, -1, 1], dtype=np.int64)
ACTION_D_FOOT = np.array([0, 0, 0, -1, -1, -1, 1, 1, 1], dtype=np.int64)
ACTION_C_ANKLE = np.array([0, -1, 1], dtype=np.int64)
ACTION_D_ANKLE = np.array([0, 0, 0], dtype=np.int64)


def action_tables(ankle_only: bool) -> tuple[np.ndarray, np.ndarray]:
    """(c per action index, d per action index) for the mode."""
    if ankle_only:
        return ACTION_C_ANKLE, ACTION_D_ANKLE
    return ACTION_C_FOOT, ACTION_D_FOOT


def check_goal(goal: str) -> str:
    if goal not in GOALS:
        raise ValueError(f"unknown goal {goal!r}; valid goals: {', '.join(GOALS)}")
    return goal


@dataclass(frozen=True)
class Axis:
    """A uniform grid of `n` values start, start + step, ... (units in `unit`)."""

    name: str
    start: float
    step: float
    n: int
    unit: str

    def __post_init__(self):
        if self.n < 1 or not self.step > 0:
            raise ValueError(f"axis {self.name}: need n >= 1 and step > 0, got n={self.n}, step={self.step}")

    @property
    def last(self) -> float:
        return self.start + (self.n - 1) * self.step

    def to_dict(self) -> dict:
        return {"name": self.name, "start": self.start, "step": self.step, "n": self.n, "unit": self.unit}

    @staticmethod
    def from_dict(d: dict) -> Axis:
        return Axis(str(d["name"]), float(d["start"]), float(d["step"]), int(d["n"]), str(d["unit"]))


@dataclass(frozen=True)
class Grid:
    """The state discretisation: x, x-dot, t always; w only when the swing foot is an action (w=None: w = x)."""

    x_mm: Axis
    xdot_mm_s: Axis
    t_ms: Axis
    w_mm: Axis | None = None

    @property
    def has_w(self) -> bool:
        return self.w_mm is not None

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """Table shape (x, x-dot, w, t); the w extent is 1 without a w axis."""
        nw = self.w_mm.n if self.w_mm is not None else 1
        return (self.x_mm.n, self.xdot_mm_s.n, nw, self.t_ms.n)

    @property
    def n_states(self) -> int:
        return int(np.prod(self.shape))

    def without_w(self) -> Grid:
        return Grid(self.x_mm, self.xdot_mm_s, self.t_ms, None)

    def as_array(self) -> np.ndarray:
        """(4, 3) float64 [start, step, n] rows for x, x-dot, w, t (w row = [0, 1, 1] without w): numba's view."""
        w = self.w_mm
        rows = [self.x_mm, self.xdot_mm_s, None, self.t_ms]
        out = np.zeros((4, 3))
        for i, ax in enumerate(rows):
            if i == 2:
                out[i] = (w.start, w.step, w.n) if w is not None else (0.0, 1.0, 1.0)
            else:
                out[i] = (ax.start, ax.step, ax.n)
        return out

    def to_dict(self) -> dict:
        return {
            "x_mm": self.x_mm.to_dict(),
            "xdot_mm_s": self.xdot_mm_s.to_dict(),
            "t_ms": self.t_ms.to_dict(),
            "w_mm": None if self.w_mm is None else self.w_mm.to_dict(),
        }

    @staticmethod
    def from_dict(d: dict) -> Grid:
        return Grid(
            Axis.from_dict(d["x_mm"]),
            Axis.from_dict(d["xdot_mm_s"]),
            Axis.from_dict(d["t_ms"]),
            None if d.get("w_mm") is None else Axis.from_dict(d["w_mm"]),
        )


# Table I: x 21 values +-50 mm (5 mm), x-dot 25 values +-300 mm/s (25 mm/s), w 21 values +-50 mm (5 mm),
# t 24 bins of 20 ms over 0..479 ms (held as bin centres, see the module docstring).
TABLE_I_GRID = Grid(
    x_mm=Axis("x", -50.0, 5.0, 21, "mm"),
    xdot_mm_s=Axis("xdot", -300.0, 25.0, 25, "mm/s"),
    t_ms=Axis("t", 10.0, 20.0, 24, "ms"),
    w_mm=Axis("w", -50.0, 5.0, 21, "mm"),
)

# The rUNSWift 2014 controller.rl grid: x 21 (+-50, 5 mm), x-dot 21 (+-250, 25 mm/s), t 25 (0..480, 20 ms), no w.
RL2011_GRID = Grid(
    x_mm=Axis("x", -50.0, 5.0, 21, "mm"),
    xdot_mm_s=Axis("xdot", -250.0, 25.0, 21, "mm/s"),
    t_ms=Axis("t", 0.0, 20.0, 25, "ms"),
    w_mm=None,
)


def training_grid(ankle_only: bool) -> Grid:
    """Table I, without the w axis in ankle-only mode (w = x there)."""
    return TABLE_I_GRID.without_w() if ankle_only else TABLE_I_GRID


@dataclass(frozen=True)
class RewardSpec:
    """The goal's reward parameters (see the module docstring). Use `for_goal` (or `for_lip`) for the signed
    velocity."""

    goal: str
    velocity_mm_s: float  # desired x-dot (0 for balance)
    period_ms: float  # T; walk goals reward t near T/4 and 3T/4 (the middle of each step) ...
    # ... or, for a LIP whose feet exchange before T/2 (LipParams.exchange_ms), near the middle of its step:
    # mid_step_ms after each step's start (t = 0 and T/2); None: T/4
    mid_step_ms: float | None = None

    def __post_init__(self):
        check_goal(self.goal)

    @staticmethod
    def for_goal(goal: str, speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S,
                 period_ms: float = PAPER_PERIOD_MS, mid_step_ms: float | None = None) -> RewardSpec:
        """balance -> velocity 0; forward -> +speed; backward -> -speed."""
        check_goal(goal)
        v = {"balance": 0.0, "forward": abs(speed_mm_s), "backward": -abs(speed_mm_s)}[goal]
        return RewardSpec(goal, v, period_ms, mid_step_ms)

    @staticmethod
    def for_lip(goal: str, params, speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S) -> RewardSpec:  # noqa: ANN001
        """for_goal on a LIP (lipctl.params.LipParams): its period and, if it exchanges at a given time, the middle
        of its step (the paper's LIP: T/4 and 3T/4, as for_goal)."""
        mid = None if params.exchange_ms is None else 0.5 * params.exchange_ms
        return RewardSpec.for_goal(goal, speed_mm_s, params.period_ms, mid)

    def as_array(self) -> np.ndarray:
        """[walk (0/1), x-dot target mm/s, t target 1 ms, t target 2 ms] for numba."""
        walk = 0.0 if self.goal == "balance" else 1.0
        if self.mid_step_ms is None:
            return np.array([walk, self.velocity_mm_s, 0.25 * self.period_ms, 0.75 * self.period_ms])
        return np.array([walk, self.velocity_mm_s, self.mid_step_ms, 0.5 * self.period_ms + self.mid_step_ms])


# ---- numba kernels (shared by the learner and the Python wrappers below) ----


@njit(error_model="numpy")
def raw_nearest(v, start, step):
    """Nearest-value index, NOT clipped (may be < 0 or >= n): the module's one discretisation rule."""
    return int(math.floor((v - start) / step + 0.5))


@njit(error_model="numpy")
def nearest_index(v, start, step, n):
    """Nearest-value index clipped to [0, n - 1]."""
    i = raw_nearest(v, start, step)
    if i < 0:
        return 0
    if i > n - 1:
        return int(n) - 1
    return i


@njit(error_model="numpy")
def state_index(x, xd, w, t, grid):
    """Flat table index of a state, C order over (x, x-dot, w, t). grid: Grid.as_array()."""
    ix = nearest_index(x, grid[0, 0], grid[0, 1], grid[0, 2])
    ixd = nearest_index(xd, grid[1, 0], grid[1, 1], grid[1, 2])
    iw = nearest_index(w, grid[2, 0], grid[2, 1], grid[2, 2])
    it = nearest_index(t, grid[3, 0], grid[3, 1], grid[3, 2])
    return flat_index(ix, ixd, iw, it, grid)


@njit(error_model="numpy")
def flat_index(ix, ixd, iw, it, grid):
    """Flat table index of the axis indices, C order over (x, x-dot, w, t). grid: Grid.as_array()."""
    return ((ix * int(grid[1, 2]) + ixd) * int(grid[2, 2]) + iw) * int(grid[3, 2]) + it


@njit(error_model="numpy")
def out_of_range(x, xd, w, grid):
    """True when x, x-dot or w leaves [first, last] grid value (w unchecked without a w axis: w = x)."""
    if x < grid[0, 0] or x > grid[0, 0] + (grid[0, 2] - 1.0) * grid[0, 1]:
        return True
    if xd < grid[1, 0] or xd > grid[1, 0] + (grid[1, 2] - 1.0) * grid[1, 1]:
        return True
    if grid[2, 2] > 1.0 and (w < grid[2, 0] or w > grid[2, 0] + (grid[2, 2] - 1.0) * grid[2, 1]):
        return True
    return False


@njit(error_model="numpy")
def goal_indices(grid, spec):
    """The grid indices of the reward's targets (the 'close to' rule's right-hand sides): x 0; x-dot 0 (balance) or
    the desired velocity (walk); w 0 (on the x grid without a w axis); t's two mid-step times."""
    ix0 = nearest_index(0.0, grid[0, 0], grid[0, 1], grid[0, 2])
    ixd0 = nearest_index(0.0 if spec[0] == 0.0 else spec[1], grid[1, 0], grid[1, 1], grid[1, 2])
    if grid[2, 2] > 1.0:
        iw0 = nearest_index(0.0, grid[2, 0], grid[2, 1], grid[2, 2])
    else:
        iw0 = ix0
    it1 = nearest_index(spec[2], grid[3, 0], grid[3, 1], grid[3, 2])
    it2 = nearest_index(spec[3], grid[3, 0], grid[3, 1], grid[3, 2])
    return ix0, ixd0, iw0, it1, it2


@njit(error_model="numpy")
def reward_at(ix, ixd, iw, it, failed, c, d, walk, targets):
    """The reward of a transition from the reached state's reward_indices, whether it left the range (out_of_range),
    the action, the goal (walk: a walk goal, else balance) and its goal_indices."""
    r = 0.0
    if c != 0:
        r += COST_PIVOT
    if d != 0:
        r += COST_SWING
    if failed:
        return r + REWARD_FAIL
    ix0, ixd0, iw0, it1, it2 = targets
    goal = ix == ix0 and ixd == ixd0
    if walk:
        goal = goal and (it == it1 or it == it2)
    else:
        goal = goal and iw == iw0
    if goal:
        r += REWARD_GOAL
    return r


@njit(error_model="numpy")
def reward_indices(x, xd, w, t, grid):
    """(ix, ixd, iw, it): the grid indices the reward judges a state by (the 'close to' rule), x, x-dot and t on
    their axes, w on its own or, without a w axis (ankle-only: w = x), on the x axis."""
    wa = 2 if grid[2, 2] > 1.0 else 0
    return (nearest_index(x, grid[0, 0], grid[0, 1], grid[0, 2]),
            nearest_index(xd, grid[1, 0], grid[1, 1], grid[1, 2]),
            nearest_index(w, grid[wa, 0], grid[wa, 1], grid[wa, 2]),
            nearest_index(t, grid[3, 0], grid[3, 1], grid[3, 2]))


@njit(error_model="numpy")
def reward(x, xd, w, t, c, d, grid, spec):
    """Reward for reaching (x, x-dot, w, t) with action (c, d). Returns (reward, failed)."""
    ix, ixd, iw, it = reward_indices(x, xd, w, t, grid)
    failed = out_of_range(x, xd, w, grid)
    return reward_at(ix, ixd, iw, it, failed, c, d, spec[0] != 0.0, goal_indices(grid, spec)), failed


def reward_of(x_mm, xdot_mm_s, w_mm, t_ms, c, d, grid: Grid, spec: RewardSpec) -> tuple[float, bool]:
    """Python wrapper of `reward`: (reward, failed)."""
    r, f = reward(float(x_mm), float(xdot_mm_s), float(w_mm), float(t_ms), int(c), int(d),
                  grid.as_array(), spec.as_array())
    return float(r), bool(f)
