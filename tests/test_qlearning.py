"""Q(lambda) learner: seeded bit-identity, and learning improves the reward on a small budget."""

import numpy as np
import pytest

from lipctl.mdp import RewardSpec
from lipctl.params import robot_preset
from lipctl.qlearning import LearnerConfig, train

NAO = robot_preset("nao_like")
BAL = RewardSpec.for_goal("balance")


@pytest.mark.parametrize("ankle_only", [True, False])
def test_same_seed_bit_identical_any_chunking(ankle_only):
    a = train(NAO, BAL, ankle_only, 600, seed=7, chunk_trials=600)
    b = train(NAO, BAL, ankle_only, 600, seed=7, chunk_trials=97)
    assert a.q.tobytes() == b.q.tobytes()
    assert np.array_equal(a.curve_reward_per_step, b.curve_reward_per_step)
    c = train(NAO, BAL, ankle_only, 600, seed=8)
    assert a.q.tobytes() != c.q.tobytes()


def test_learning_improves_average_reward():
    res = train(NAO.with_foot(120.0), BAL, True, 6000, seed=1, curve_block=1000)
    first, last = res.curve_reward_per_step[0], res.curve_reward_per_step[-1]
    assert last > first + 50.0, res.curve_reward_per_step


def test_curve_and_greedy_tables_shapes():
    res = train(NAO, RewardSpec.for_goal("forward"), False, 250, seed=0, curve_block=100)
    assert list(res.curve_trials) == [100, 200, 250]
    c, d = res.greedy_tables()
    assert c.shape == d.shape == (21, 25, 21, 24) and c.dtype == np.int8
    assert set(np.unique(c)) <= {-1, 0, 1} and set(np.unique(d)) <= {-1, 0, 1}
    assert res.total_steps > 250  # at least one transition per trial
    visited = np.any(res.q != 0, axis=1)
    assert not np.any(c.ravel()[~visited] | d.ravel()[~visited])  # never-visited states: the no-op


def test_q_changes_only_through_visits_and_config_defaults():
    cfg = LearnerConfig()
    assert (cfg.gamma, cfg.alpha, cfg.lam, cfg.epsilon, cfg.steps_per_trial) == (0.9, 0.05, 0.9, 0.2, 100)
    res = train(NAO, BAL, True, 1, seed=3)
    assert 1 <= np.count_nonzero(res.q) <= 100  # one trial touches at most 100 (s, a) pairs
    with pytest.raises(ValueError):
        train(NAO, BAL, True, 0, seed=3)


@pytest.mark.parametrize("ankle_only", [True, False])
def test_a_snapshot_is_the_training_of_that_many_trials(ankle_only):
    """train(snapshot_trials=...) keeps the training as it stood: the same Q and learner steps as a training of that
    many trials with the seed (chunks cut at the snapshot, the random numbers not), and the full run unchanged."""
    p, spec = robot_preset("nao_like"), RewardSpec.for_goal("balance")
    full = train(p, spec, ankle_only, 700, 3, snapshot_trials=(123, 500), chunk_trials=97)
    for n in (123, 500):
        alone = train(p, spec, ankle_only, n, 3)
        snap = full.snapshots[n]
        assert snap.trials == n and snap.total_steps == alone.total_steps
        assert np.array_equal(snap.q, alone.q) and snap.q is not full.q
    assert np.array_equal(full.q, train(p, spec, ankle_only, 700, 3).q)
    for bad in ((0,), (700,)):
        with pytest.raises(ValueError, match="snapshot trials must be in"):
            train(p, spec, ankle_only, 700, 3, snapshot_trials=bad)

