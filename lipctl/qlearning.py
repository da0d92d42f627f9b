"""Watkins's Q(lambda) with replacing traces on the paper's LIP MDP (section III), compiled with numba.

Variant (Sutton & Barto 1998, 7.6, with replacing traces, 7.8):
  - each trial starts at a uniformly random state (x, x-dot, w within Table I's ranges; w = x in ankle-only mode;
    t a uniformly random whole millisecond of the phases the walk visits, lipctl.lip.start_phase_ms: [0, T) in the
    paper's LIP) and runs `steps_per_trial` = 100 transitions, or ends on a
    failure (leaving the range: terminal, no bootstrap);
  - epsilon-greedy behaviour: the current greedy action with probability 0.8, otherwise a uniformly random action
    (which may happen to be the greedy one);
  - delta = r + gamma * max_a' Q(s', a') - Q(s, a); replacing traces: e(s, .) <- 0 then e(s, a) <- 1;
    every traced pair: Q += alpha * delta * e; then e <- gamma * lambda * e if the next action is greedy,
    else all traces are cut (Watkins);
  - gamma = 0.9, alpha = 0.05 (the paper), lambda = 0.9 (our choice: the paper does not give it);
  - traces live only within a trial, so a list of the (at most 100) traced pairs replaces a full-table trace.
Q is float32, initialised to 0; greedy ties go to the lowest action index, index 0 being the no-op.

Randomness: every random number comes from the caller's `numpy.random.Generator` (PCG64), drawn as one float32
row of 4 + steps_per_trial + 1 numbers per trial (4 for the start state, one per action choice) and passed into
the compiled kernel; so the same seed gives bit-identical tables, independent of the chunk size used for the
progress bar. A uniform u picks greedy if u < 1 - epsilon, else action floor((u - (1 - epsilon)) / epsilon * n_a).

The learner's kernels (here, lipctl.lip's and lipctl.mdp's) are compiled with numba's `error_model="numpy"`: a
division by zero gives inf or nan instead of raising, so numba leaves out its check before every division (eq 3's is
in the inner loop; its denominator h^2 + u^2 is never 0). The same numbers either way; 5-15 % faster.
The learner's kernels are compiled without `cache=True` (about 2 s at the first call in a process). The kernels
the simulator calls at every tick are cached (lipctl.policy.lookup, sim3d's), which is safe only because
lipctl.numba_cache stamps them with all of lipctl's and sim3d's source: numba itself would not notice an edit to a
compiled function called from another file (the kernel here calls lipctl.lip.advance and lipctl.mdp.reward).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from lipctl.lip import advance, lip_array, start_phase_ms
from lipctl.mdp import (
    Grid,
    RewardSpec,
    action_tables,
    flat_index,
    goal_indices,
    out_of_range,
    reward_at,
    reward_indices,
    state_index,
    training_grid,
)
from lipctl.params import LipParams

# The most trials one training takes: it keeps a reward and a step count per trial (16 bytes), 1.6 GB at this bound,
# 1000 x the paper's 100,000 (and 12.5 x the shipped ankle + foot tables' 8,000,000)
MAX_TRAINING_TRIALS = 100_000_000


@dataclass(frozen=True)
class LearnerConfig:
    gamma: float = 0.9  # discount (paper)
    alpha: float = 0.05  # learning rate (paper)
    lam: float = 0.9  # trace decay lambda (our choice)
    # exploration (paper: "executes the latest best policy 80% of the time"): 20 % of actions are drawn uniformly
    # from all n_a actions, the greedy one included, so it is taken 80 % + 20 %/n_a of the time (86.7 % ankle-only)
    epsilon: float = 0.2
    steps_per_trial: int = 100  # transitions per trial (paper)

    def as_array(self) -> np.ndarray:
        return np.array([self.gamma, self.alpha, self.lam, self.epsilon, float(self.steps_per_trial)])


@njit(error_model="numpy")
def _greedy(Q, s, n_a):
    best = 0
    bq = Q[s, 0]
    for a in range(1, n_a):
        if Q[s, a] > bq:
            bq = Q[s, a]
            best = a
    return best


@njit(error_model="numpy")
def _epsilon_greedy(greedy, n_a, u, eps):
    """The greedy action with probability 1 - eps (u uniform in [0, 1)), else a uniformly drawn one."""
    if u < 1.0 - eps:
        return greedy
    a = int((u - (1.0 - eps)) / eps * n_a)
    if a > n_a - 1:
        a = n_a - 1
    return a


@njit(error_model="numpy")
def _trace_update(Q, tr_s, tr_a, tr_e, n_tr, s, a, ad, gl, cut):
    """One Watkins step on the traced pairs: the replacing trace for (s, a) (s's other entries dropped, (s, a) added
    with e = 1), Q += ad * e on every traced pair (ad = alpha * delta), then the traces cut (cut: the next action is
    not greedy, or the episode failed) or decayed by gamma * lambda. Returns the new trace count.

    One pass: a state is traced at most once (its older entry is dropped when it is visited again), so every Q entry
    gets at most one addition per step and the order of the additions does not change a bit of Q."""
    kept = 0
    for j in range(n_tr):
        sj = tr_s[j]
        if sj == s:
            continue
        e = tr_e[j]
        Q[sj, tr_a[j]] += ad * e
        if not cut:
            tr_s[kept] = sj
            tr_a[kept] = tr_a[j]
            tr_e[kept] = e * gl
            kept += 1
    Q[s, a] += ad
    if cut:
        return 0
    tr_s[kept] = s
    tr_a[kept] = a
    tr_e[kept] = gl
    return kept + 1


@njit(error_model="numpy")
def train_kernel(Q, rnd, lip, ankle_only, grid, spec, act_c, act_d, cfg, out_reward, out_steps):
    """Run len(rnd) trials, updating Q in place. rnd: (n_trials, 4 + steps + 1) float32 uniforms.

    out_reward[i], out_steps[i]: summed reward and number of transitions of trial i."""
    gamma = np.float32(cfg[0])
    alpha = np.float32(cfg[1])
    gl = np.float32(cfg[0] * cfg[2])
    eps = cfg[3]
    n_steps = int(cfg[4])
    n_a = Q.shape[1]
    tr_s = np.empty(n_steps, dtype=np.int64)
    tr_a = np.empty(n_steps, dtype=np.int64)
    tr_e = np.empty(n_steps, dtype=np.float32)
    x_lo = grid[0, 0]
    x_span = (grid[0, 2] - 1.0) * grid[0, 1]
    xd_lo = grid[1, 0]
    xd_span = (grid[1, 2] - 1.0) * grid[1, 1]
    targets = goal_indices(grid, spec)
    walk = spec[0] != 0.0
    has_w = grid[2, 2] > 1.0
    for i in range(rnd.shape[0]):
        x = x_lo + float(rnd[i, 0]) * x_span
        xd = xd_lo + float(rnd[i, 1]) * xd_span
        if ankle_only:
            w = x
        else:
            w = grid[2, 0] + float(rnd[i, 2]) * (grid[2, 2] - 1.0) * grid[2, 1]
        t = start_phase_ms(float(rnd[i, 3]), lip)
        s = state_index(x, xd, w, t, grid)
        a = _epsilon_greedy(_greedy(Q, s, n_a), n_a, rnd[i, 4], eps)
        n_tr = 0
        total = 0.0
        k = 0
        while k < n_steps:
            c = act_c[a]
            d = act_d[a]
            x, xd, w, t = advance(x, xd, w, t, c, d, lip, ankle_only)
            # mdp.reward, with the reached state's indices kept for its table index (and the goal's computed once)
            failed = out_of_range(x, xd, w, grid)
            ix, ixd, iw, it = reward_indices(x, xd, w, t, grid)
            r = reward_at(ix, ixd, iw, it, failed, c, d, walk, targets)
            total += r
            k += 1
            if failed:
                delta = np.float32(r) - Q[s, a]
                s2 = 0
                a2 = 0
                cut = True
            else:
                s2 = flat_index(ix, ixd, iw if has_w else 0, it, grid)  # state_index(x, xd, w, t, grid)
                a_star = _greedy(Q, s2, n_a)
                a2 = _epsilon_greedy(a_star, n_a, rnd[i, 4 + k], eps)
                delta = np.float32(r) + gamma * Q[s2, a_star] - Q[s, a]
                cut = Q[s2, a2] < Q[s2, a_star]
            n_tr = _trace_update(Q, tr_s, tr_a, tr_e, n_tr, s, a, alpha * delta, gl, cut)
            if failed:
                break
            s = s2
            a = a2
        out_reward[i] = total
        out_steps[i] = k


@dataclass
class TrainResult:
    """A learned Q table and its learning curve (average reward per step per block of trials, Fig. 3)."""

    q: np.ndarray  # (n_states, n_actions) float32, states in C order over grid.shape
    grid: Grid
    ankle_only: bool
    trials: int
    seed: int
    curve_trials: np.ndarray  # trials done at the end of each block
    curve_reward_per_step: np.ndarray  # average reward per step within each block
    config: LearnerConfig = field(default_factory=LearnerConfig)
    total_steps: int = 0  # learner transitions over all trials
    # train(snapshot_trials=...): the same training as it stood after each of those trials counts (trials -> result)
    snapshots: dict[int, TrainResult] = field(default_factory=dict)

    @property
    def final_reward_per_step(self) -> float:
        """Average reward per step over the last 10 % of the curve's blocks (at least one)."""
        n = max(1, len(self.curve_reward_per_step) // 10)
        return float(np.mean(self.curve_reward_per_step[-n:]))

    def greedy_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(c, d) int8 tables of shape grid.shape: the greedy action per state (ties: no-op first)."""
        act_c, act_d = action_tables(self.ankle_only)
        best = np.argmax(self.q, axis=1)  # first maximum, index 0 = no-op
        c = act_c[best].astype(np.int8).reshape(self.grid.shape)
        d = act_d[best].astype(np.int8).reshape(self.grid.shape)
        return c, d


def train(
    params: LipParams,
    spec: RewardSpec,
    ankle_only: bool,
    trials: int,
    seed: int,
    config: LearnerConfig | None = None,
    chunk_trials: int = 5000,
    curve_block: int | None = None,
    progress: Callable[[int], None] | None = None,
    snapshot_trials: tuple[int, ...] = (),
) -> TrainResult:
    """Train Q(lambda) for `trials` trials; `progress(n)` is called after each chunk of n trials.

    snapshot_trials: trial counts (each in [1, trials)) after which a copy of the training as it stood is kept in the
    result's `snapshots`: its Q, trials and learner steps those of a training of that many trials with this seed
    (the random numbers do not depend on the chunks); its curve is this training's blocks up to it (curve_block
    as here, a last block cut short if it does not divide the count), so its final_reward_per_step may differ."""
    if not 1 <= trials <= MAX_TRAINING_TRIALS:
        raise ValueError(f"trials must be in [1, {MAX_TRAINING_TRIALS:,}], got {trials}")
    snapshot_trials = tuple(snapshot_trials)
    if any(not 1 <= int(n) < trials for n in snapshot_trials):
        raise ValueError(f"snapshot trials must be in [1, {trials}), got {snapshot_trials}")
    config = config or LearnerConfig()
    grid = training_grid(ankle_only)
    if curve_block is None:
        curve_block = max(1, trials // 100)
    act_c, act_d = action_tables(ankle_only)
    q = np.zeros((grid.n_states, len(act_c)), dtype=np.float32)
    rng = np.random.default_rng(seed)
    width = 4 + config.steps_per_trial + 1
    rewards = np.empty(trials)
    steps = np.empty(trials, dtype=np.int64)
    g_arr, s_arr, l_arr, c_arr = grid.as_array(), spec.as_array(), lip_array(params), config.as_array()

    def result(done: int) -> TrainResult:
        n_blocks = math.ceil(done / curve_block)
        ends = np.minimum(np.arange(1, n_blocks + 1) * curve_block, done)
        starts = np.concatenate([[0], ends[:-1]])
        r_cum = np.concatenate([[0.0], np.cumsum(rewards[:done])])
        s_cum = np.concatenate([[0], np.cumsum(steps[:done])])
        curve = (r_cum[ends] - r_cum[starts]) / np.maximum(1, s_cum[ends] - s_cum[starts])
        return TrainResult(q.copy() if done < trials else q, grid, bool(ankle_only), int(done), int(seed),
                           ends.astype(np.int64), curve, config, int(steps[:done].sum()))

    pending = sorted({int(n) for n in snapshot_trials})
    snapshots = {}
    done = 0
    while done < trials:
        n = min(chunk_trials, trials - done, *(m - done for m in pending[:1]))
        rnd = rng.random((n, width), dtype=np.float32)
        train_kernel(q, rnd, l_arr, bool(ankle_only), g_arr, s_arr, act_c, act_d, c_arr,
                     rewards[done:done + n], steps[done:done + n])
        done += n
        if pending and done == pending[0]:
            snapshots[pending.pop(0)] = result(done)
        if progress is not None:
            progress(n)
    final = result(trials)
    final.snapshots.update(snapshots)
    return final


# ----------------------------------------------------------------------------------------------------------------
# The same update on a recorded episode (sim3d.learn: learning continued on full-body episodes)


@njit(error_model="numpy")
def replay_kernel(Q, states, actions, rewards, terminal, cfg):
    """Watkins Q(lambda) with replacing traces (as train_kernel) over one recorded episode, updating Q in place.

    states[k], actions[k]: the state index and the action taken at decision k (k = 0 .. n); rewards[k]: the reward of
    the transition k -> k + 1 (n of them). terminal: the last transition (n - 1) ended the episode (a failure: no
    bootstrap); else states[n] is the state the episode was cut at (bootstrapped, actions[n] is the behaviour's
    choice there, which decides whether the traces are cut). Returns the number of transitions applied."""
    gamma = np.float32(cfg[0])
    alpha = np.float32(cfg[1])
    gl = np.float32(cfg[0] * cfg[2])
    n = rewards.shape[0]
    n_a = Q.shape[1]
    tr_s = np.empty(n, dtype=np.int64)
    tr_a = np.empty(n, dtype=np.int64)
    tr_e = np.empty(n, dtype=np.float32)
    n_tr = 0
    for k in range(n):
        s = states[k]
        a = actions[k]
        failed = terminal and k == n - 1
        if failed:
            delta = np.float32(rewards[k]) - Q[s, a]
            cut = True
        else:
            s2 = states[k + 1]
            a2 = actions[k + 1]
            a_star = _greedy(Q, s2, n_a)
            delta = np.float32(rewards[k]) + gamma * Q[s2, a_star] - Q[s, a]
            cut = Q[s2, a2] < Q[s2, a_star]
        n_tr = _trace_update(Q, tr_s, tr_a, tr_e, n_tr, s, a, alpha * delta, gl, cut)
    return n


def replay(q: np.ndarray, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray, terminal: bool,
           config: LearnerConfig | None = None) -> int:
    """replay_kernel on one recorded episode (checked shapes): Q (float32, (n_states, n_actions)) updated in place;
    returns the transitions applied."""
    config = config or LearnerConfig()
    states = np.ascontiguousarray(states, dtype=np.int64)
    actions = np.ascontiguousarray(actions, dtype=np.int64)
    rewards = np.ascontiguousarray(rewards, dtype=np.float64)
    n = len(rewards)
    if q.dtype != np.float32 or q.ndim != 2:
        raise ValueError(f"Q must be a float32 (n_states, n_actions) array, got {q.dtype} {q.shape}")
    if len(states) != len(actions) or len(states) not in (n, n + 1) or (not terminal and len(states) != n + 1):
        raise ValueError(f"{len(states)} states, {len(actions)} actions and {n} rewards do not make an episode "
                         f"({'terminal' if terminal else 'cut'})")
    if n == 0:
        return 0
    if states.min() < 0 or states.max() >= q.shape[0] or actions.min() < 0 or actions.max() >= q.shape[1]:
        raise ValueError("a state or action index is outside Q")
    if len(states) == n:  # terminal: no state after the last transition
        states = np.append(states, 0)
        actions = np.append(actions, 0)
    return int(replay_kernel(q, states, actions, rewards, bool(terminal), config.as_array()))
