"""MDP: Table I grids as data, nearest-value discretisation, reward cases."""

import numpy as np
import pytest

from lipctl.mdp import RL2011_GRID, TABLE_I_GRID, Grid, RewardSpec, nearest_index, reward_of, training_grid

BAL = RewardSpec.for_goal("balance")
FWD = RewardSpec.for_goal("forward", 100.0)
BWD = RewardSpec.for_goal("backward", 100.0)


def test_table_i_sizes_and_ranges():
    g = TABLE_I_GRID
    assert g.shape == (21, 25, 21, 24)
    assert (g.x_mm.start, g.x_mm.last) == (-50, 50)
    assert (g.xdot_mm_s.start, g.xdot_mm_s.last) == (-300, 300)
    assert training_grid(True).shape == (21, 25, 1, 24)
    assert RL2011_GRID.shape == (21, 21, 1, 25)
    assert RL2011_GRID.t_ms.last == 480


def test_nearest_value_discretisation():
    def index(ax, values):  # the learner's and the lookup's rule, mdp.nearest_index
        return [nearest_index(v, ax.start, ax.step, ax.n) for v in values]

    assert index(TABLE_I_GRID.x_mm, [-50, -47.6, -47.4, 0, 2.49, 2.5, 50, 60]) == [0, 0, 1, 10, 10, 11, 20, 20]
    # 24 bins of 20 ms as centres 10..470
    assert index(TABLE_I_GRID.t_ms, [0, 19.9, 20, 479]) == [0, 0, 1, 23]


def test_grid_dict_round_trip():
    for g in (TABLE_I_GRID, RL2011_GRID):
        assert Grid.from_dict(g.to_dict()) == g


@pytest.mark.parametrize(
    "state, c, d, expected",
    [
        ((0, 0, 0, 100), 0, 0, 1000.0),
        ((2.4, -12.4, -2.4, 300), 0, 0, 1000.0),  # within the zero bins
        ((0, 0, 0, 100), 1, 0, 999.0),  # -1 for toe pressure
        ((0, 0, 0, 100), -1, 1, 989.0),  # -1 heel, -10 swing-foot move
        ((3, 0, 0, 100), 0, 0, 0.0),  # x not close to 0
        ((0, 13, 0, 100), 0, 0, 0.0),  # x-dot not close
        ((0, 0, 3, 100), 0, 0, 0.0),  # w not close
        ((0, 0, 0, 100), 0, -1, 990.0),  # -10 for moving the swing foot
        ((10, 0, 0, 100), 0, -1, -10.0),
    ],
)
def test_balance_rewards(state, c, d, expected):
    r, failed = reward_of(*state, c, d, TABLE_I_GRID, BAL)
    assert r == expected and not failed


@pytest.mark.parametrize("state", [(50.5, 0, 0, 0), (-51, 0, 0, 0), (0, 301, 0, 0), (0, -300.1, 0, 0),
                                   (0, 0, 50.01, 0)])
def test_leaving_range_fails(state):
    r, failed = reward_of(*state, 0, 0, TABLE_I_GRID, BAL)
    assert failed and r == -1000.0
    r, failed = reward_of(*state, 1, 1, TABLE_I_GRID, BAL)
    assert failed and r == -1011.0


def test_range_edges_are_inside():
    assert not reward_of(50, 300, -50, 0, 0, 0, TABLE_I_GRID, BAL)[1]


def test_walk_rewards_need_velocity_and_quarter_phase():
    g = TABLE_I_GRID
    assert reward_of(0, 100, 40, 125, 0, 0, g, FWD) == (1000.0, False)  # w is free; t in [120, 140)
    assert reward_of(0, 95, 0, 365, 0, 0, g, FWD) == (1000.0, False)  # 3T/4 bin [360, 380)
    assert reward_of(0, 100, 0, 119, 0, 0, g, FWD) == (0.0, False)  # outside the T/4 bin
    assert reward_of(0, 100, 0, 240, 0, 0, g, FWD) == (0.0, False)
    assert reward_of(0, 0, 0, 125, 0, 0, g, FWD) == (0.0, False)  # standing still is not walking
    assert reward_of(0, -100, 0, 125, 0, 0, g, BWD) == (1000.0, False)
    assert reward_of(0, 100, 0, 125, 0, 0, g, BWD) == (0.0, False)
    assert reward_of(4, 100, 0, 125, 0, 0, g, FWD) == (0.0, False)


def test_ankle_only_grid_judges_w_as_x():
    g = training_grid(True)
    assert reward_of(0, 0, 0, 0, 0, 0, g, BAL) == (1000.0, False)
    assert reward_of(0, 0, 60, 0, 0, 0, g, BAL)[1] is False  # w is not a state there (w = x in the LIP)


def test_goal_and_velocity_sign():
    assert BAL.velocity_mm_s == 0 and FWD.velocity_mm_s == 100 and BWD.velocity_mm_s == -100
    with pytest.raises(ValueError, match="valid goals"):
        RewardSpec.for_goal("walk")
    assert np.allclose(FWD.as_array(), [1, 100, 120, 360])
