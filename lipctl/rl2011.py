"""Import of UNSW's 2011 ankle-CoP table as shipped in the rUNSWift 2014 release (`controller.rl`).

Format (../shared/reference/README.md): `//` comment lines; a first line `3 21 21 25 3` (goals, x, x-dot, t,
actions); then `goal x xdot t action` integers, goal 0 walk backwards, 1 balance, 2 walk forward; x -50..50 mm
(5 mm), x-dot -250..250 mm/s (25 mm/s), t 0..480 ms (20 ms), action c in {-1, 0, 1}. It has no w dimension
(ankle-only: on the robots the swing foot followed a fixed rule); the release's loader returned action 0 for a
state off the grid, which `Policy` reproduces with outside="zero" (off the grid = nearest index outside [0, n)).

Metadata: h = 300 mm and the 120 mm CoP span are the rUNSWift 2014 Nao values (robot-parameters.md); the
desired walking velocity of goals 0 and 2 is not recorded in the file (velocity_mm_s = None).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lipctl.mdp import RL2011_GRID, check_goal
from lipctl.params import ROBOT_PRESETS
from lipctl.policy import Policy, PolicyError, PolicyMeta

RL_GOALS = {"backward": 0, "balance": 1, "forward": 2}  # goal name -> the file's goal number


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
    """One goal of the 2011 table as a `Policy` (ankle-only, d = 0, action (0, 0) off the grid)."""
    check_goal(goal)
    tables = read_rl_tables(path)
    c = tables[RL_GOALS[goal]]
    nao = ROBOT_PRESETS["nao_like"]  # the release's h = 300 mm, 120 mm lever span and 480 ms cycle (lipctl.params)
    meta = PolicyMeta(
        robot="runswift2014_nao",
        goal=goal,
        velocity_mm_s=0.0 if goal == "balance" else None,
        h_mm=nao.h_mm,
        period_ms=nao.period_ms,
        foot_mm=nao.foot_mm,
        ankle_only=True,
        grid=RL2011_GRID,
        outside="zero",
        source=f"rUNSWift 2014 controller.rl ({Path(path).name}), goal {RL_GOALS[goal]}",
    )
    return Policy(c, np.zeros_like(c), meta)
