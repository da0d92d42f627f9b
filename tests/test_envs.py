"""The gymnasium environments (issue 25): lipctl.envs.LipEnv and sim3d.envs.StepObstacleEnv."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import lipctl  # noqa: E402, F401 (registers biped_feet/Lip-v0)
from lipctl.lip import lip_array, start_phase_ms  # noqa: E402
from lipctl.mdp import RewardSpec  # noqa: E402
from lipctl.params import robot_preset  # noqa: E402
from lipctl.qlearning import LearnerConfig, train  # noqa: E402


@pytest.mark.parametrize("ankle_only", [False, True])
def test_lip_env_passes_check_env(ankle_only):
    env = gym.make("biped_feet/Lip-v0", goal="forward", ankle_only=ankle_only, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert env.action_space.n == (3 if ankle_only else 9)


def test_lip_env_terminates_on_leaving_the_range_and_truncates_at_the_trial():
    env = gym.make("biped_feet/Lip-v0", goal="balance", ankle_only=True, steps_per_trial=5).unwrapped
    # a CoM 45 mm ahead of the foot centre moving forward at 290 mm/s leaves the range within a few steps
    env.reset(seed=0, options={"state": (45.0, 290.0, 45.0, 10.0)})
    for _ in range(5):
        obs, r, term, trunc, _ = env.step(0)
        if term:
            break
    assert term and not trunc and r == -1000.0 and (obs[0] > 50.0 or obs[1] > 300.0)
    assert env.observation_space.contains(obs)
    env.reset(seed=0, options={"state": (0.0, 0.0, 0.0, 10.0)})  # balanced: stays in range, cut after 5 steps
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])
    with pytest.raises(ValueError, match="Table I's range"):
        env.reset(options={"state": (80.0, 0.0, 0.0, 10.0)})


def test_lip_env_constructor_arguments_change_the_pendulum():
    a = gym.make("biped_feet/Lip-v0", foot_mm=40.0).unwrapped
    b = gym.make("biped_feet/Lip-v0", foot_mm=120.0, h_mm=260.0).unwrapped
    assert a.params.pivot_mm == (-20.0, 0.0, 20.0) and b.params.h_mm == 260.0
    with pytest.raises(ValueError, match="foot length"):
        gym.make("biped_feet/Lip-v0", foot_mm=1e9)


def _q_learning_over_env(env, rnd, config: LearnerConfig) -> np.ndarray:
    """Plain one-step Q-learning (Watkins, no traces) over the environment, its random numbers taken from `rnd`
    as lipctl.qlearning.train_kernel takes them (one row per trial: 4 for the start, one per action choice),
    float32 as the learner's."""
    gamma, alpha, eps = np.float32(config.gamma), np.float32(config.alpha), config.epsilon
    n_a = env.action_space.n
    q = np.zeros((env.n_states, n_a), dtype=np.float32)
    lip = lip_array(env.params)
    g = env.grid

    def choose(s: int, u: float) -> tuple[int, int]:
        greedy = int(np.argmax(q[s]))  # first maximum: the learner's tie rule
        if u < 1.0 - eps:
            return greedy, greedy
        return min(int((u - (1.0 - eps)) / eps * n_a), n_a - 1), greedy

    for row in rnd:
        x = g.x_mm.start + float(row[0]) * (g.x_mm.n - 1) * g.x_mm.step
        xd = g.xdot_mm_s.start + float(row[1]) * (g.xdot_mm_s.n - 1) * g.xdot_mm_s.step
        w = x if env.ankle_only else g.w_mm.start + float(row[2]) * (g.w_mm.n - 1) * g.w_mm.step
        obs, _ = env.reset(options={"state": (x, xd, w, start_phase_ms(float(row[3]), lip))})
        s = env.state_index(obs)
        a = choose(s, float(row[4]))[0]
        for k in range(1, config.steps_per_trial + 1):
            obs, r, terminated, truncated, _ = env.step(a)
            if terminated:
                q[s, a] += alpha * (np.float32(r) - q[s, a])
                break
            s2 = env.state_index(obs)
            a2, a_star = choose(s2, float(row[4 + k]))
            q[s, a] += alpha * (np.float32(r) + gamma * q[s2, a_star] - q[s, a])
            s, a = s2, a2
            if truncated:
                break
    return q


@pytest.mark.parametrize("ankle_only, goal", [(True, "forward"), (False, "balance")])
def test_lipctl_learner_and_q_learning_over_lip_env_agree(ankle_only, goal):
    """lipctl's learner with lambda = 0 is one-step Q-learning; run on the same random numbers, a plain Q-learning
    loop over LipEnv must see the same transitions and rewards, hence end with the same Q table, bit for bit."""
    params = robot_preset("nao_like").with_foot(40.0)
    config = LearnerConfig(lam=0.0)
    trials, seed = 300, 7
    result = train(params, RewardSpec.for_lip(goal, params), ankle_only, trials, seed, config=config,
                   chunk_trials=trials)
    rnd = np.random.default_rng(seed).random((trials, 4 + config.steps_per_trial + 1), dtype=np.float32)
    env = gym.make("biped_feet/Lip-v0", goal=goal, ankle_only=ankle_only, foot_mm=40.0).unwrapped
    q = _q_learning_over_env(env, rnd, config)
    assert np.count_nonzero(result.q) > 1000  # the comparison is not between two empty tables
    assert np.array_equal(q, result.q)


def test_lip_env_same_seed_same_episode():
    env = gym.make("biped_feet/Lip-v0", goal="forward").unwrapped
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        traj = [obs]
        for a in (0, 1, 2, 3, 4, 5, 6, 7, 8) * 3:
            traj.append(env.step(a)[0])
        runs.append(np.array(traj))
    assert np.array_equal(runs[0], runs[1]) and math.isfinite(runs[0].sum())


# ---- StepObstacleEnv

_INF_BOX = "ignore:.*Box observation space m.*infinity"  # the sensed readings have no physical bound to state


@pytest.mark.filterwarnings(_INF_BOX)
def test_step_obstacle_env_passes_check_env():
    import sim3d  # noqa: F401 (registers biped_feet/StepObstacle-v0)

    env = gym.make("biped_feet/StepObstacle-v0", height_mm=8.0, duration_s=1.0)
    check_env(env.unwrapped)
    assert env.action_space.n == 3 and env.observation_space.shape == (19,)
    env.close()
    env = gym.make("biped_feet/StepObstacle-v0", foot_placement=True, duration_s=0.5)
    assert env.action_space.n == 9
    obs, info = env.reset(seed=2, options={"robot": "cycloid_like", "height_mm": 0.0, "sensor_noise": True})
    assert info["seed"] == 2 and env.observation_space.contains(obs)
    from sim3d.robot.sensors import SensorRealism

    obs2, _ = env.reset(seed=2, options={"realism": SensorRealism(dead_fsr="l_rl")})
    assert env.unwrapped.settings["robot"] == "cycloid_like"  # options hold for the following episodes
    assert obs2[6] == 0.0 and not np.array_equal(obs, obs2)  # the dead FSR (left rl) reads nothing
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"hieght_mm": 3.0})
    env.close()


class _QposLog:
    """run_episode's log hook: the MuJoCo state after every tick."""

    enabled = True

    def __init__(self):
        self.qpos = []

    def log_model(self, model):  # noqa: ANN001
        pass

    def tick(self, time_s, data, **_):  # noqa: ANN001
        self.qpos.append(data.qpos.copy())

    def close(self):
        pass


@pytest.mark.filterwarnings(_INF_BOX)
@pytest.mark.parametrize("robot, height_mm, seed", [("nao_like", 12.0, 3), ("cycloid_like", 8.0, 1)])
def test_step_obstacle_env_runs_the_clis_closed_loop(robot, height_mm, seed):
    """The shipped forward table as the agent, looked up on the observation, gives run_episode's episode (the CLI's
    --controller on) bit for bit: the same MuJoCo state after every tick and the same result."""
    import sim3d  # noqa: F401
    from lipctl.policy import shipped_policy
    from sim3d.scenario import ControllerChoice, run_episode
    from sim3d.step_obstacle import StepObstacle

    duration = 4.0
    log = _QposLog()
    ref = run_episode(StepObstacle(height_mm=height_mm, duration_s=duration), robot, ControllerChoice("on"),
                      seed=seed, log=log).to_dict()
    env = gym.make("biped_feet/StepObstacle-v0", robot=robot, height_mm=height_mm, duration_s=duration).unwrapped
    pol = shipped_policy(robot, "forward", ankle_only=True, lip="identified")
    obs, _ = env.reset(seed=seed)
    period_ms = env.walker.lip.period_ms
    qpos, c_seen = [], set()
    while True:
        x, xd, w, t = obs[:4]
        if pol.meta.period_ms != period_ms:  # as SagittalController.policy_time_ms (t * T / T may not be t)
            t = t * pol.meta.period_ms / period_ms
        c, d = pol.action(x, xd, w, t)
        c_seen.add(c)
        obs, r, terminated, truncated, info = env.step(int(np.flatnonzero(env._act_c == c)[0]))
        qpos.append(env.walker.phys.data.qpos.copy())
        if terminated or truncated:
            break
    env.close()
    assert len(c_seen) > 1  # the table acted
    assert len(qpos) == len(log.qpos) and all(np.array_equal(a, b) for a, b in zip(qpos, log.qpos, strict=True))
    got = info["result"]
    for key in ("controller", "controller_lip_mismatch"):
        ref.pop(key, None)
        got.pop(key, None)
    ref.pop("controller_on")
    got.pop("controller_on")
    assert got == ref
    assert terminated == ref["fell"] and truncated == (not ref["fell"])


@pytest.mark.filterwarnings(_INF_BOX)
def test_step_obstacle_env_terminates_on_a_fall_and_never_reads_truth(monkeypatch):
    """Always heel (c = -1) on a 20 mm step (seed 1: a fall at 3.25 s; on 14 mm it no longer fell there once the
    observer's pitch stopped latching onto the accelerometer's): the episode terminates with the fall's reward; the
    observation comes from the estimator and the readings only (MuJoCo's truth helpers are made to fail)."""
    import sim3d  # noqa: F401
    import sim3d.control.controller as controller

    def no_truth(*_a, **_k):
        raise AssertionError("the loop read MuJoCo truth")

    monkeypatch.setattr(controller, "true_x_mm", no_truth)
    monkeypatch.setattr(controller, "true_xdot_mm_s", no_truth)
    env = gym.make("biped_feet/StepObstacle-v0", height_mm=20.0, duration_s=6.0).unwrapped
    env.reset(seed=1)
    heel = int(np.flatnonzero(env._act_c == -1)[0])
    steps = 0
    while True:
        obs, r, terminated, truncated, info = env.step(heel)
        steps += 1
        if terminated or truncated:
            break
    env.close()
    assert terminated and not truncated and info["result"]["fell"] and r == -1001.0
    assert steps < 600 and env.observation_space.contains(obs)
