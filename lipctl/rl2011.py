"""Import of UNSW's 2011 ankle-CoP table as shipped in the rUNSWift 2014 release (`controller.rl`).

Format (../shared/reference/README.md): `//` comment lines; a first line `3 21 21 25 3` (goals, x, x-dot, t,
actions); then `goal x xdot t action` integers, goal 0 walk backwards, 1 balance, 2 walk forward; x -50..50 mm
(5 mm), x-dot -250..250 mm/s (25 mm/s), t 0..480 ms (20 ms), action c in {-1, 0, 1}. It has no w dimension
(ankle-only: on the robots the swing foot followed a fixed rule); the release's loader returned action 0 for a
state off the grid.

Read as the robot read it (issue 20; rUNSWift 2014 `RLPlanner.cpp`): the cell of a state is found by C's
float-to-int truncation, `int((x + 50) / 5)`, `int((xdot + 250) / 25)`, `int(t / 20)`, so a listed value is its
cell's LOWER EDGE, not its centre (x in [0, 5) mm is the line x = 0), an index outside the 21 x 21 x 25 grid gives
action 0, and, truncation being toward zero, x in (-55, -50) mm and x-dot in (-275, -250) mm/s still read cell 0.
`load_rl` gives a `Policy` whose nearest-value rule (lipctl.policy.lookup, everywhere a table is looked up) does
exactly that: its grid's values are the cells' centres (lower edge + step / 2), with one more cell below x and
x-dot holding cell 0's actions for that band (`robot_read_grid`, `robot_read_table`). `rl_goal` picks the goal as
the loader did from the forward command: forward above +20 mm/s, backward below -20, else balance.

Metadata: h = 300 mm and the 120 mm CoP span are the rUNSWift 2014 Nao values (robot-parameters.md); the
desired walking velocity of goals 0 and 2 is not recorded in the file (velocity_mm_s = None).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lipctl.mdp import RL2011_GRID, Axis, Grid, check_goal
from lipctl.params import ROBOT_PRESETS
from lipctl.policy import Policy, PolicyError, PolicyMeta

RL_GOALS = {"backward": 0, "balance": 1, "forward": 2}  # goal name -> the file's goal number
RL_GOAL_SPEED_MM_S = 20.0  # RLPlanner: goal 2 above +this forward command, 0 below -this, else 1


def rl_goal(forward_mm_s: float) -> str:
    """The goal RLPlanner read the table with for a forward walk command (mm/s)."""
    if forward_mm_s > RL_GOAL_SPEED_MM_S:
        return "forward"
    if forward_mm_s < -RL_GOAL_SPEED_MM_S:
        return "backward"
    return "balance"


def _cell_centres(axis: Axis, band_below: bool) -> Axis:
    """The axis of the robot's truncated cells as nearest values: lower edge + step / 2, and with band_below one
    more cell first, for (start - step, start), which C's truncation toward zero reads as cell 0."""
    extra = 1 if band_below else 0
    return Axis(axis.name, axis.start + 0.5 * axis.step - extra * axis.step, axis.step, axis.n + extra, axis.unit)


def robot_read_grid(grid: Grid = RL2011_GRID) -> Grid:
    """The grid whose nearest values read the 2011 table as RLPlanner's truncation did (module docstring): the band
    below x and x-dot (a negative quotient truncates to 0), none below t (t >= 0)."""
    return Grid(x_mm=_cell_centres(grid.x_mm, True), xdot_mm_s=_cell_centres(grid.xdot_mm_s, True),
                t_ms=_cell_centres(grid.t_ms, False), w_mm=None)


def robot_read_table(c: np.ndarray) -> np.ndarray:
    """One goal's c table (n_x, n_xdot, 1, n_t) on robot_read_grid: cell 0 of x and of x-dot repeated in front."""
    return np.concatenate([c[:1], c], axis=0)[:, np.r_[0, 0:c.shape[1]]]


def read_rl_tables(path: str | Path) -> np.ndarray:
    """All three goals' c tables: int8 array (3, n_x, n_xdot, 1, n_t) over RL2011_GRID. PolicyError on bad input."""
    path = Path(path)
    g = RL2011_GRID
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise PolicyError(f"{path}: cannot read ({type(e).__name__}: {e})") from None
    expected_dims = [3, g.x_mm.n, g.xdot_mm_s.n, g.t_ms.n, 3]
    table = np.zeros((3, *g.shape), dtype=np.int8)
    seen = np.zeros((3, *g.shape), dtype=bool)
    dims = None
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("//"):
            continue
        try:
            vals = [int(v) for v in line.split()]
        except ValueError:
            raise PolicyError(f"{path}:{lineno}: not integers: {line!r}") from None
        if dims is None:
            if vals != expected_dims:
                raise PolicyError(f"{path}:{lineno}: dimensions {vals}, expected {expected_dims}")
            dims = vals
            continue
        if len(vals) != 5:
            raise PolicyError(f"{path}:{lineno}: expected 5 integers 'goal x xdot t action', got {line!r}")
        goal, x, xd, t, a = vals
        ix = (x - g.x_mm.start) / g.x_mm.step
        ixd = (xd - g.xdot_mm_s.start) / g.xdot_mm_s.step
        it = (t - g.t_ms.start) / g.t_ms.step
        ok = (0 <= goal < 3 and a in (-1, 0, 1)
              and all(float(i).is_integer() for i in (ix, ixd, it))
              and 0 <= ix < g.x_mm.n and 0 <= ixd < g.xdot_mm_s.n and 0 <= it < g.t_ms.n)
        if not ok:
            raise PolicyError(f"{path}:{lineno}: value off the grid: {line!r}")
        key = (goal, int(ix), int(ixd), 0, int(it))
        if seen[key]:
            raise PolicyError(f"{path}:{lineno}: duplicate state: {line!r}")
        seen[key] = True
        table[key] = a
    if dims is None:
        raise PolicyError(f"{path}: no dimension line")
    if not seen.all():
        raise PolicyError(f"{path}: {int((~seen).sum())} states missing (truncated?)")
    return table


def load_rl(path: str | Path, goal: str = "balance") -> Policy:
    """One goal of the 2011 table as a `Policy` that reads it as the robot did (truncated cells, the module
    docstring; ankle-only, d = 0, action (0, 0) off the grid)."""
    check_goal(goal)
    tables = read_rl_tables(path)
    c = robot_read_table(tables[RL_GOALS[goal]])
    nao = ROBOT_PRESETS["nao_like"]  # the release's h = 300 mm, 120 mm lever span and 480 ms cycle (lipctl.params)
    meta = PolicyMeta(
        robot="runswift2014_nao",
        goal=goal,
        velocity_mm_s=0.0 if goal == "balance" else None,
        h_mm=nao.h_mm,
        period_ms=nao.period_ms,
        foot_mm=nao.foot_mm,
        ankle_only=True,
        grid=robot_read_grid(),
        outside="zero",
        source=f"rUNSWift 2014 controller.rl ({Path(path).name}), goal {RL_GOALS[goal]}",
    )
    return Policy(c, np.zeros_like(c), meta)
