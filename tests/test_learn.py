"""Learning continued in MuJoCo (sim3d.learn, issue 23): the replayed update is lipctl's, a tiny run is reproducible
for a seed (and for any worker count), resumes from its checkpoint to the same Q, and changes Q only where it went."""

import numpy as np
import pytest

from lipctl.lip import advance, lip_array, start_phase_ms
from lipctl.mdp import RewardSpec, action_tables, reward, state_index, training_grid
from lipctl.params import robot_preset
from lipctl.policy_file import load_policy
from lipctl.qlearning import LearnerConfig, replay, train_kernel
from sim3d import learn

SHIPPED = "lipctl/policies/nao_like_balance_ankle_identified.npz"  # no Q in the file: the optimistic prior


@pytest.mark.parametrize("ankle_only", [True, False])
def test_replay_is_lipctls_update_on_the_same_trial(ankle_only):
    """With epsilon = 1 the LIP learner's actions depend only on its random numbers: the same trial re-simulated
    and replayed from a zero Q gives lipctl's Q bit for bit."""
    params = robot_preset("nao_like")
    lip, grid = lip_array(params), training_grid(ankle_only)
    g, spec = grid.as_array(), RewardSpec.for_goal("balance").as_array()
    act_c, act_d = action_tables(ankle_only)
    cfg = LearnerConfig(epsilon=1.0)
    rnd = np.random.default_rng(3).random((1, 4 + cfg.steps_per_trial + 1), dtype=np.float32)
    q_kernel = np.zeros((grid.n_states, len(act_c)), dtype=np.float32)
    train_kernel(q_kernel, rnd, lip, ankle_only, g, spec, act_c, act_d, cfg.as_array(), np.empty(1),
                 np.empty(1, dtype=np.int64))

    def pick(u):
        return min(int(float(u) * len(act_c)), len(act_c) - 1)

    x = g[0, 0] + float(rnd[0, 0]) * (g[0, 2] - 1) * g[0, 1]
    xd = g[1, 0] + float(rnd[0, 1]) * (g[1, 2] - 1) * g[1, 1]
    w = x if ankle_only else g[2, 0] + float(rnd[0, 2]) * (g[2, 2] - 1) * g[2, 1]
    t = start_phase_ms(float(rnd[0, 3]), lip)
    states, actions, rewards = [state_index(x, xd, w, t, g)], [pick(rnd[0, 4])], []
    terminal = False
    for k in range(1, cfg.steps_per_trial + 1):
        a = actions[-1]
        x, xd, w, t = advance(x, xd, w, t, act_c[a], act_d[a], lip, ankle_only)
        r, failed = reward(x, xd, w, t, act_c[a], act_d[a], g, spec)
        rewards.append(r)
        if failed:
            terminal = True
            break
        states.append(state_index(x, xd, w, t, g))
        actions.append(pick(rnd[0, 4 + k]))
    q = np.zeros_like(q_kernel)
    if terminal:
        replay(q, states, actions, rewards, True, cfg)
    else:  # the kernel does not bootstrap past its last step's update either: the last state closes the episode
        replay(q, states, actions, rewards, False, cfg)
    assert np.array_equal(q, q_kernel)


def test_replay_checks_its_episode():
    q = np.zeros((4, 3), dtype=np.float32)
    with pytest.raises(ValueError):
        replay(q, [0, 1], [0, 1], [1.0, 2.0], False)  # a cut episode needs the state after its last transition
    with pytest.raises(ValueError):
        replay(q, [0, 9], [0, 1], [1.0], False)
    with pytest.raises(ValueError):
        replay(q.astype(np.float64), [0, 1], [0, 1], [1.0], False)


def test_the_prior_of_a_table_without_q_is_the_table():
    parent = load_policy(SHIPPED)
    assert parent.q is None
    q, how = learn.starting_q(parent)
    act_c, _ = action_tables(True)
    assert "optimistic" in how
    assert np.array_equal(act_c[np.argmax(q, axis=1)].reshape(parent.c.shape), parent.c)


def test_tasks_are_drawn_per_episode_and_held_out():
    mix = {"flat": 1.0, "push": 2.0}
    a = [learn.draw_task(0, i, mix, 14.0, 1.6) for i in range(20)]
    assert a == [learn.draw_task(0, i, mix, 14.0, 1.6) for i in range(20)]
    assert all(t.seed >= learn.SEED_FLOOR for t in a) and {t.kind for t in a} == {"flat", "push"}
    assert all(0 <= t.level <= 1.6 for t in a)


def _run(tmp_path, name, episodes, workers=1, resume=False):
    out = tmp_path / f"{name}.npz"
    argv = ["--from", SHIPPED, "--episodes", str(episodes), "--episode-s", "3", "--block", "2",
            "--checkpoint-every", "2", "--out", str(out), "--workers", str(workers), "--no-progress", "--seed", "7",
            "--max-push-ns", "1.0"]
    assert learn.main(argv + (["--resume"] if resume else [])) == 0
    with np.load(tmp_path / f"{name}.ckpt.npz") as z:
        return np.array(z["q"]), np.array(z["visits"]), int(z["episodes_done"])


def test_a_tiny_run_is_reproducible_resumes_to_the_same_q_and_changes_only_visited_states(tmp_path):
    q_a, visits, done = _run(tmp_path, "a", 4)
    q_b, _, _ = _run(tmp_path, "b", 4)
    assert done == 4 and np.array_equal(q_a, q_b)
    q_0, _ = learn.starting_q(load_policy(SHIPPED))
    changed = np.any(q_a != q_0, axis=1)
    assert changed.any() and not np.any(changed & (visits == 0))  # Q moved only on visited states
    _run(tmp_path, "c", 2)
    q_c, _, done_c = _run(tmp_path, "c", 4, resume=True)
    assert done_c == 4 and np.array_equal(q_c, q_a)
    refined = load_policy(tmp_path / "a.npz")  # an ordinary policy file, with its parent in the metadata
    cont = refined.meta.learner["continued_in_mujoco"]
    assert cont["parent"] == "nao_like_balance_ankle_identified.npz" and cont["episodes"] == 4
    assert refined.q is not None and (tmp_path / "a.curve.csv").exists() and (tmp_path / "a.curve.png").exists()


def test_two_workers_learn_what_one_does(tmp_path):
    q_1, _, _ = _run(tmp_path, "one", 2)
    q_2, _, _ = _run(tmp_path, "two", 2, workers=2)
    assert np.array_equal(q_1, q_2)


@pytest.mark.parametrize("argv, says", [
    (["--from", "nope.npz"], "no such file"),
    (["--from", SHIPPED, "--mix", "flat=1,step=1"], "step"),
    (["--from", SHIPPED, "--mix", "stairs=1"], "KIND=WEIGHT"),
    (["--from", SHIPPED, "--epsilon", "2"], "--epsilon"),
    (["--from", SHIPPED, "--episode-s", "2"], "--episode-s"),
    (["--from", "lipctl/policies/cycloid_like_balance_ankle_identified.npz"], "pivot span"),
])
def test_bad_inputs_are_one_line_and_exit_2(tmp_path, capsys, argv, says):
    with pytest.raises(SystemExit) as e:
        learn.main(argv + ["--episodes", "2", "--out", str(tmp_path / "x.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and says in err[0]
    assert list(tmp_path.iterdir()) == []
