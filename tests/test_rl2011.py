"""The 2011 table read as rUNSWift's RLPlanner read it (issue 20): cells by truncation, action 0 off the grid, the
goal from the forward command. On a synthetic table (the real one is GPL-2 and not in the repo) whose every cell
holds a different pattern, so that a half-cell error shows."""

import pytest

from lipctl.mdp import RL2011_GRID
from lipctl.rl2011 import load_rl, read_rl_tables, rl_goal


def _cell_action(goal: int, ix: int, ixd: int, it: int) -> int:
    """A pattern in which neighbouring cells of every axis differ."""
    return (goal + ix + 2 * ixd + it) % 3 - 1


def _write_table(path) -> None:  # noqa: ANN001
    g = RL2011_GRID
    lines = ["// synthetic table in the controller.rl format", "3 21 21 25 3"]
    for goal in range(3):
        for ix in range(g.x_mm.n):
            for ixd in range(g.xdot_mm_s.n):
                for it in range(g.t_ms.n):
                    x, xd, t = -50 + 5 * ix, -250 + 25 * ixd, 20 * it
                    lines.append(f"{goal} {x} {xd} {t} {_cell_action(goal, ix, ixd, it)}")
    path.write_text("\n".join(lines) + "\n")


def _robot_read(goal: int, x: float, xd: float, t: float) -> int:
    """RLPlanner's rule as the issue states it: C's truncation toward zero, action 0 outside 21 x 21 x 25."""
    ix, ixd, it = int((x + 50) / 5), int((xd + 250) / 25), int(t / 20)
    if not (0 <= ix < 21 and 0 <= ixd < 21 and 0 <= it < 25):
        return 0
    return _cell_action(goal, ix, ixd, it)


# (x mm, x-dot mm/s, t ms): hand-picked where truncation and the nearest value differ, at the edges, off the grid
HAND_STATES = [
    (0.0, 0.0, 0.0),  # a listed value: its own cell
    (4.9, 0.0, 0.0),  # nearest would be x = 5; truncation keeps x = 0
    (-2.4, 0.0, 0.0),  # nearest would be x = 0; truncation (47.6 / 5 = 9.52) the cell of x = -5
    (2.6, 24.0, 19.0),  # nearest x 5, xdot 25, t 20; truncated 0, 0, 0
    (-50.0, -250.0, 0.0),  # the grid's first cell
    (-52.0, -260.0, 10.0),  # below the first edge: a quotient in (-1, 0) truncates to cell 0
    (-56.0, 0.0, 0.0),  # (x + 50) / 5 = -1.2 -> -1: off the grid
    (0.0, -276.0, 0.0),  # x-dot's quotient -1.04 -> -1: off the grid
    (54.9, 274.0, 479.0),  # the last cell of every axis (t before the wrap)
    (55.0, 0.0, 0.0),  # (55 + 50) / 5 = 21: off the grid
    (0.0, 275.0, 0.0),  # x-dot cell 21: off
    (12.5, 37.5, 30.0),  # mid-cell of x = 10, x-dot = 25, t = 20
    (-12.5, -37.5, 250.0),  # negative mid-cells: truncation (x + 50) / 5 = 7.5 -> 7 (x = -15)
]


@pytest.mark.parametrize("state", HAND_STATES)
def test_the_table_is_read_by_truncation_as_on_the_robot(tmp_path, state):
    rl = tmp_path / "synthetic.rl"
    _write_table(rl)
    for goal, number in (("backward", 0), ("balance", 1), ("forward", 2)):
        pol = load_rl(rl, goal)
        assert pol.action(*state[:2], 0.0, state[2]) == (_robot_read(number, *state), 0), (goal, state)


def test_hand_picked_cells_by_value(tmp_path):
    """The same rule spelled out on values, not through _robot_read: x = 4.9 is the line x = 0, x = 5.0 the line 5."""
    rl = tmp_path / "synthetic.rl"
    _write_table(rl)
    pol = load_rl(rl, "balance")
    assert pol.action(4.9, 0.0, 0.0, 0.0)[0] == _cell_action(1, 10, 10, 0)
    assert pol.action(5.0, 0.0, 0.0, 0.0)[0] == _cell_action(1, 11, 10, 0)
    assert pol.action(0.0, 24.9, 0.0, 39.9)[0] == _cell_action(1, 10, 10, 1)
    assert pol.action(-50.1, -250.1, 0.0, 0.0)[0] == _cell_action(1, 0, 0, 0)  # truncated toward zero: cell 0
    assert pol.action(-55.1, 0.0, 0.0, 0.0) == (0, 0)
    assert _cell_action(1, 10, 10, 0) != _cell_action(1, 11, 10, 0)  # the pattern tells the cells apart


def test_the_file_tables_stay_on_the_listed_values(tmp_path):
    rl = tmp_path / "synthetic.rl"
    _write_table(rl)
    tables = read_rl_tables(rl)
    assert tables.shape == (3, *RL2011_GRID.shape)
    assert tables[2, 3, 4, 0, 5] == _cell_action(2, 3, 4, 5)


@pytest.mark.parametrize(("forward_mm_s", "goal"), [(0.0, "balance"), (20.0, "balance"), (20.5, "forward"),
                                                     (-20.0, "balance"), (-21.0, "backward"), (100.0, "forward")])
def test_the_goal_from_the_forward_command(forward_mm_s, goal):
    assert rl_goal(forward_mm_s) == goal


def test_no_state_off_the_hand_list_disagrees(tmp_path):
    """A sweep over a fine lattice across the whole grid and past its edges (values off the 2.5 mm lattice)."""
    rl = tmp_path / "synthetic.rl"
    _write_table(rl)
    pol = load_rl(rl, "forward")
    for x in [-57.3 + 1.7 * k for k in range(70)]:
        for xd in [-281.1 + 13.3 * k for k in range(44)]:
            for t in (0.0, 7.7, 19.99, 20.01, 233.3, 479.9):
                assert pol.action(x, xd, 0.0, t) == (_robot_read(2, x, xd, t), 0), (x, xd, t)
