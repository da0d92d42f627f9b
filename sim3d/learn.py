"""Learning continued in MuJoCo, from a LIP table (the paper's future work; issue 23).

    python -m sim3d.learn --robot nao_like --from TABLE.npz --episodes N --out refined.npz

The paper ends: "We propose to improve the policy ... by continuing learning on the real robot using the simulated
policy as a starting point". Here the full-body model stands in for the real robot:

- The learner and the MDP are lipctl's: Watkins Q(lambda) with replacing traces (lipctl.qlearning.replay_kernel,
  the update of lipctl's own learner), gamma, alpha, lambda of the parent table's learner (the paper's 0.9, 0.05;
  lambda 0.9), the Table I state of the PARENT table's grid on the robot's ESTIMATED state (sim3d.control.estimator, at
  the policy's time t, as the controller looks tables up), the same actions, and the Table I reward per 10 ms
  control tick (lipctl.mdp.reward on the estimated state reached). A fall (sim3d.robot.fall's referee) or the estimated
  state leaving the grid's range (the MDP's own failure) is the terminal state: reward -1000, the episode ends.
- It starts from the parent table's Q when the file holds one (`lipctl.train --save-q`, or a table this module
  wrote). A table without Q starts from its greedy actions with an optimistic prior: Q = 0 for every action
  (above what the failures the learner has not yet seen will teach) and +1 on the table's action, so that the
  first greedy policy is the table itself.
- Episodes come from a scenario mix (`--mix`): flat ground, a step of random height up to `--max-step-mm` (forward
  tables only: the robot has to walk onto it), a push of random size up to `--max-push-ns`, random direction
  (front or back) and gait phase; the walk goal and speed are the table's (balance marks time). Each episode has
  its own seed, drawn from `--seed` and its index, at or above 2^40: disjoint from every sim3d.fall_curve /
  tools.reproduce seed, so that an evaluation sweep is on held-out episodes.
- Exploration as in the paper: the behaviour takes the greedy action with probability 1 - epsilon (0.8), else a
  uniformly drawn one (`--epsilon`).
- Parallel and reproducible: episodes run in blocks of `--block` (default 8) on worker processes (or Ray tasks,
  `--executor ray [--address ADDR]`), every episode of a block with the Q of the block's start; the learner then
  applies their transitions in episode order. A run is therefore the same for a seed whatever the number of
  workers and the executor. A checkpoint is written every `--checkpoint-every`
  episodes (and on Ctrl-C); `--resume` continues from it to the same table as an uninterrupted run.
- Outputs: the refined table (an ordinary policy file with Q; its metadata names the parent, the episodes, the
  mix and the versions; every CLI's --controller PATH runs it), a learning-curve CSV and PNG (reward per step and
  fall rate per block), REFINED.summary.json (visits per state, where the greedy action changed, the most visited
  states with their start and learned Q) and the visit counts per state in the checkpoint.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import math
import multiprocessing as mp
import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from lipctl.mdp import (
    COST_PIVOT,
    COST_SWING,
    DEFAULT_WALK_SPEED_MM_S,
    GOALS,
    REWARD_FAIL,
    RewardSpec,
    action_tables,
    reward,
    state_index,
)
from lipctl.qlearning import LearnerConfig, replay
from sim3d.cli import (
    OneLineErrorParser,
    add_executor_arguments,
    check_executor,
    check_writable_file,
    fail,
    nonnegative_int,
    positive_float,
    positive_int,
)

PROG = "sim3d.learn"
SEED_FLOOR = 2 ** 40  # every learning episode's seed is at or above this: held out from the sweeps' seeds
MIX_KINDS = ("flat", "step", "push")
DEFAULT_MIX = {"balance": "flat=1,push=2", "forward": "flat=1,step=2,push=1", "backward": "flat=1,push=1"}
OPTIMISTIC_Q = 0.0  # the prior of a table without Q, every action ...
PRIOR_MARGIN = 1.0  # ... and this much more on the table's own action (its greedy policy is then the table)
PUSH_AT_S = 2.0  # a push's earliest time (sim3d.push.Push.at_s: after the gait's start-up); its phase is random
MIN_PUSH_EPISODE_S = PUSH_AT_S + 1.0  # ... and a second to fall or recover after it
CURVE_COLUMNS = ("episodes", "transitions", "reward_per_step", "fall_rate", "left_range_rate", "mean_ticks",
                 "wall_s")


# ----------------------------------------------------------------------------------------------------------------
# what the learner starts from


def starting_q(policy) -> tuple[np.ndarray, str]:  # noqa: ANN001 (lipctl.policy.Policy)
    """(Q float32 (n_states, n_actions), how it was made) for a parent table."""
    if policy.q is not None:
        return np.array(policy.q, dtype=np.float32), "the parent's Q"
    act_c, act_d = action_tables(policy.ankle_only)
    n_a = len(act_c)
    q = np.full((policy.meta.grid.n_states, n_a), OPTIMISTIC_Q, dtype=np.float32)
    index = {(int(c), int(d)): i for i, (c, d) in enumerate(zip(act_c, act_d, strict=True))}
    greedy = np.array([index[(int(c), int(d))] for c, d in zip(policy.c.ravel(), policy.d.ravel(), strict=True)])
    q[np.arange(len(greedy)), greedy] += PRIOR_MARGIN
    return q, f"the parent's greedy actions with an optimistic prior (Q = {OPTIMISTIC_Q:g}, +{PRIOR_MARGIN:g} on " \
              "the table's action)"


# ----------------------------------------------------------------------------------------------------------------
# one episode on a worker


class ExploringPolicy:
    """The behaviour policy in the control loop: epsilon-greedy on a fixed Q over the parent's grid, recording what
    the learner needs (the state index and action of every decision, the reward of every transition). Looks like a
    lipctl Policy to sim3d.control.controller (action(x, x-dot, w, t) -> (c, d), and the parent's meta for the time
    rescaling)."""

    def __init__(self, q: np.ndarray, parent, spec: RewardSpec, epsilon: float,  # noqa: ANN001
                 rng: np.random.Generator) -> None:
        self.q, self.meta, self.epsilon, self.rng = q, parent.meta, float(epsilon), rng
        self.ankle_only = parent.ankle_only
        self.goal = parent.meta.goal
        self.grid = parent.meta.grid.as_array()
        self.spec = spec.as_array()
        self.act_c, self.act_d = action_tables(parent.ankle_only)
        self.states: list[int] = []
        self.actions: list[int] = []
        self.rewards: list[float] = []
        self.left_range = False

    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:
        w = x_mm if self.ankle_only else w_mm  # as lipctl's LIP: w = x without a w axis
        if self.actions:  # the reward of the last decision, on the state it led to
            a = self.actions[-1]
            r, failed = reward(x_mm, xdot_mm_s, w, t_ms, self.act_c[a], self.act_d[a], self.grid, self.spec)
            self.rewards.append(float(r))
            if failed:
                self.left_range = True
                return 0, 0  # the episode ends after this tick (run_learning_episode)
        s = int(state_index(x_mm, xdot_mm_s, w, t_ms, self.grid))
        row = self.q[s]
        greedy = int(np.argmax(row))  # first maximum: index 0 (the no-op) wins ties, as lipctl's learner
        u = self.rng.random()
        a = greedy if u < 1.0 - self.epsilon else min(int((u - (1.0 - self.epsilon)) / self.epsilon * len(row)),
                                                      len(row) - 1)
        self.states.append(s)
        self.actions.append(a)
        return int(self.act_c[a]), int(self.act_d[a])


@dataclass(frozen=True)
class EpisodeTask:
    """One learning episode: what it runs and its seeds (from draw_task)."""

    index: int
    kind: str  # one of MIX_KINDS
    level: float  # step height mm, push impulse N s; 0 for flat
    direction_deg: float  # push direction (0 front, 180 back)
    seed: int  # the episode's (>= SEED_FLOOR)
    explore_seed: int


def draw_task(seed: int, index: int, mix: dict[str, float], max_step_mm: float, max_push_ns: float) -> EpisodeTask:
    """Episode `index` of a run: drawn from its own generator (seed, index), so any worker count draws the same."""
    rng = np.random.default_rng([seed, index])
    kinds = [k for k in MIX_KINDS if mix.get(k, 0) > 0]
    weights = np.array([mix[k] for k in kinds], dtype=float)
    kind = kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]
    level = {"flat": 0.0, "step": float(rng.uniform(0.0, max_step_mm)),
             "push": float(rng.uniform(0.0, max_push_ns))}[kind]
    direction = float(rng.choice([0.0, 180.0]))
    ep_seed, explore_seed = (int(v) for v in rng.integers(SEED_FLOOR, 2 ** 62, size=2))
    return EpisodeTask(index, kind, level, direction, ep_seed, explore_seed)


def make_scenario(task: EpisodeTask, speed_mm_s: float, duration_s: float):  # noqa: ANN201
    from sim3d.push import Push
    from sim3d.scenario import Scenario
    from sim3d.step_obstacle import StepObstacle

    if task.kind == "push":
        return Push(duration_s=duration_s, speed_mm_s=speed_mm_s, impulse_ns=task.level,
                    direction_deg=task.direction_deg, at_s=PUSH_AT_S)
    if task.kind == "step":
        return StepObstacle(duration_s=duration_s, speed_mm_s=speed_mm_s, height_mm=task.level)
    return Scenario(duration_s=duration_s, speed_mm_s=speed_mm_s)  # flat ground, the goal's walk


def _ray_episode(task: EpisodeTask, settings: dict, q: np.ndarray) -> dict:
    """run_learning_episode as a Ray task (sim3d.experiments.sweep.ray_map hands the block's Q over once)."""
    return run_learning_episode((task, settings, q))


def run_learning_episode(job: tuple) -> dict:
    """Worker: one episode with the behaviour policy on a block's Q. job = (task, settings dict, Q)."""
    from lipctl.policy_file import load_policy
    from sim3d.scenario import ControllerChoice, make_walker

    task, st, q = job
    parent = load_policy(st["parent"])
    spec = RewardSpec.for_lip(parent.meta.goal, parent.meta.lip_params, st["speed_abs_mm_s"])
    scenario = make_scenario(task, st["speed_mm_s"], st["duration_s"])
    scenario.validate()
    choice = ControllerChoice("file", Path(st["parent"]), foot_placement=not parent.ankle_only, allow_mismatch=True)
    walker = make_walker(scenario, st["robot"], choice, seed=task.seed, record_truth=False)
    explorer = ExploringPolicy(q, parent, spec, st["epsilon"], np.random.default_rng(task.explore_seed))
    walker.controller.use_policies({g: explorer for g in GOALS})
    n = int(round(scenario.duration_s / walker.spec.control_dt_s))
    fell = False
    for k in range(n):
        scenario.before_tick(walker, k)
        fell = walker.tick()
        if fell or explorer.left_range or scenario.after_tick(walker, k):
            break
    states, actions, rewards = explorer.states, explorer.actions, explorer.rewards
    terminal = fell or explorer.left_range
    if fell and not explorer.left_range and actions:  # the last decision's transition is the fall
        a = actions[-1]
        costs = (COST_PIVOT if explorer.act_c[a] else 0.0) + (COST_SWING if explorer.act_d[a] else 0.0)
        rewards.append(REWARD_FAIL + costs)
    if not terminal:  # cut at the duration: the last decision is the bootstrap state
        rewards = rewards[:len(states) - 1]
    return {"index": task.index, "states": np.array(states, dtype=np.int64),
            "actions": np.array(actions, dtype=np.int64), "rewards": np.array(rewards, dtype=np.float64),
            "terminal": bool(terminal), "fell": bool(fell), "left_range": bool(explorer.left_range and not fell),
            "ticks": k + 1}


# ----------------------------------------------------------------------------------------------------------------
# the learner: blocks of episodes, applied in order; checkpoints


@dataclass
class LearnState:
    """What a checkpoint holds: Q, the visits per state, the episodes done and the curve so far."""

    q: np.ndarray
    visits: np.ndarray
    episodes_done: int
    curve: list[dict]

    def save(self, path: Path, settings: dict) -> None:
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as f:
            np.savez_compressed(f, q=self.q, visits=self.visits, episodes_done=self.episodes_done,
                                curve=json.dumps(self.curve), settings=json.dumps(settings, sort_keys=True))
        os.replace(tmp, path)

    @staticmethod
    def load(path: Path, settings: dict) -> LearnState:
        try:
            with np.load(path, allow_pickle=False) as z:
                stored = json.loads(str(z["settings"][()]))
                state = LearnState(np.array(z["q"], dtype=np.float32), np.array(z["visits"], dtype=np.int64),
                                   int(z["episodes_done"]), json.loads(str(z["curve"][()])))
        except (OSError, KeyError, ValueError, EOFError) as err:
            raise ValueError(f"--resume: {path} is not a readable checkpoint ({type(err).__name__})") from None
        differ = sorted(k for k in set(stored) | set(settings) if stored.get(k) != settings.get(k))
        if differ:
            raise ValueError(f"--resume: {path} was made with other settings ({', '.join(differ)})")
        return state


def apply_block(state: LearnState, results: list[dict], config: LearnerConfig, wall_s: float) -> dict:
    """Replay the block's episodes into Q in episode order; returns the block's curve row."""
    transitions = reward_sum = 0.0
    for res in sorted(results, key=lambda r: r["index"]):
        replay(state.q, res["states"], res["actions"], res["rewards"], res["terminal"], config)
        np.add.at(state.visits, res["states"], 1)
        transitions += len(res["rewards"])
        reward_sum += float(res["rewards"].sum())
    state.episodes_done += len(results)
    n = len(results)
    row = {"episodes": state.episodes_done, "transitions": int(transitions),
           "reward_per_step": reward_sum / max(1.0, transitions),
           "fall_rate": sum(r["fell"] for r in results) / n,
           "left_range_rate": sum(r["left_range"] for r in results) / n,
           "mean_ticks": sum(r["ticks"] for r in results) / n, "wall_s": round(wall_s, 3)}
    state.curve.append(row)
    return row


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def refined_policy(parent, state: LearnState, settings: dict, start: str, versions: dict):  # noqa: ANN001, ANN201
    """The refined table: greedy on Q, the parent's metadata plus what this run did (versions:
    sim3d.experiments.sweep.provenance taken when the run started, the code its episodes ran)."""
    from lipctl.policy import Policy

    act_c, act_d = action_tables(parent.ankle_only)
    best = np.argmax(state.q, axis=1)
    shape = parent.meta.grid.shape
    learner = dict(parent.meta.learner or {})
    learner["continued_in_mujoco"] = {
        "by": PROG, "parent": settings["parent_name"], "parent_sha256": settings["parent_sha256"], "start": start,
        "episodes": state.episodes_done, "transitions": int(sum(r["transitions"] for r in state.curve)),
        "scenario_mix": settings["mix"], "max_step_mm": settings["max_step_mm"],
        "max_push_ns": settings["max_push_ns"], "episode_s": settings["duration_s"], "epsilon": settings["epsilon"],
        "block": settings["block"], "seed": settings["seed"], "versions": versions}
    meta = replace(parent.meta, source=PROG, learner=learner)
    return Policy(act_c[best].astype(np.int8).reshape(shape), act_d[best].astype(np.int8).reshape(shape), meta,
                  state.q)


def table_change(parent, q0: np.ndarray, state: LearnState, top: int = 12) -> dict:  # noqa: ANN001
    """What learning did to the table: visits per state, where the greedy action changed (overall and among the
    states visited at least 100 times), and the most visited states with their start and learned Q."""
    act_c, act_d = action_tables(parent.ankle_only)
    visits = state.visits
    before, after = np.argmax(q0, axis=1), np.argmax(state.q, axis=1)
    changed = before != after
    busy = visits >= 100
    grid = parent.meta.grid
    axes = [grid.x_mm, grid.xdot_mm_s, grid.w_mm, grid.t_ms]
    rows = []
    for s in np.argsort(visits, kind="stable")[::-1][:top]:
        idx = np.unravel_index(int(s), grid.shape)
        cell = {name: (None if ax is None else ax.start + i * ax.step)
                for name, ax, i in zip(("x_mm", "xdot_mm_s", "w_mm", "t_ms"), axes, idx, strict=True)}
        rows.append({**cell, "visits": int(visits[s]), "q_start": [round(float(v), 1) for v in q0[s]],
                     "q_learned": [round(float(v), 1) for v in state.q[s]],
                     "action_start": [int(act_c[before[s]]), int(act_d[before[s]])],
                     "action_learned": [int(act_c[after[s]]), int(act_d[after[s]])]})
    seen = visits[visits > 0]
    return {"states": int(len(visits)), "visited": int(seen.size),
            "visits_quantiles_50_90_99": [float(v) for v in np.quantile(seen, [0.5, 0.9, 0.99])] if seen.size else [],
            "greedy_changed": int(changed.sum()), "visited_100_plus": int(busy.sum()),
            "greedy_changed_visited_100_plus": int((changed & busy).sum()),
            "c_counts_visited_100_plus_start": {str(c): int(np.sum(act_c[before[busy]] == c)) for c in (-1, 0, 1)},
            "c_counts_visited_100_plus_learned": {str(c): int(np.sum(act_c[after[busy]] == c)) for c in (-1, 0, 1)},
            "most_visited": rows}


def plot_curve(curve: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [r["episodes"] for r in curve]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), dpi=110, sharex=True)
    a1.plot(ep, [r["reward_per_step"] for r in curve], lw=0.8)
    k = max(1, len(curve) // 10)
    smooth = np.convolve([r["reward_per_step"] for r in curve], np.ones(k) / k, mode="valid")
    a1.plot(ep[k - 1:], smooth, lw=1.6, label=f"running mean of {k} blocks")
    a1.set_ylabel("reward per step")
    a1.legend(fontsize=7)
    a2.plot(ep, [r["fall_rate"] for r in curve], lw=0.8, label="fell (referee)")
    a2.plot(ep, [r["left_range_rate"] for r in curve], lw=0.8, label="left the MDP's range")
    a2.set_ylabel("rate per block")
    a2.set_xlabel("episodes")
    a2.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_curve_csv(curve: list[dict], path: Path) -> None:
    lines = [",".join(CURVE_COLUMNS)] + [",".join(str(r[c]) for c in CURVE_COLUMNS) for r in curve]
    path.write_text("\n".join(lines) + "\n")


def learn(settings: dict, episodes: int, state: LearnState, workers: int, checkpoint: Path,
          checkpoint_every: int, progress: bool, executor: str = "pool", address: str | None = None) -> LearnState:
    """Run blocks until `episodes` are done (checkpointing); Ctrl-C saves the last complete block and re-raises.
    executor 'pool': this machine's processes (one worker: this process); 'ray': Ray tasks (a local Ray of
    `workers` CPUs, or the cluster at `address`). The run is the same either way (a block's episodes are
    independent, applied in episode order)."""
    from tqdm import tqdm

    from sim3d.experiments.sweep import SweepStopped, ray_map, ray_session

    config = LearnerConfig(**settings["learner"])
    mix = parse_mix(settings["mix"])
    bar = tqdm(total=episodes, initial=state.episodes_done, desc=f"{PROG} {settings['robot']}", unit="episode",
               disable=not progress)
    last_saved = state.episodes_done
    with contextlib.ExitStack() as stack:
        if executor == "ray":
            stack.enter_context(ray_session(address, workers))

            def run(tasks: list[EpisodeTask], q: np.ndarray) -> list[dict]:
                return ray_map(_ray_episode, [(t, settings) for t in tasks], shared=q)
        else:
            # one worker: the episodes run in this process (no pool to start); else worker processes ("spawn":
            # each builds its own MuJoCo model, and ignores Ctrl-C, which this process handles)
            pool = (stack.enter_context(ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                                            initializer=_ignore_sigint)) if workers > 1 else None)
            mapper = map if pool is None else pool.map

            def run(tasks: list[EpisodeTask], q: np.ndarray) -> list[dict]:
                return list(mapper(run_learning_episode, [(t, settings, q) for t in tasks]))
        try:
            while state.episodes_done < episodes:
                first = state.episodes_done
                n = min(settings["block"], episodes - first)
                tasks = [draw_task(settings["seed"], i, mix, settings["max_step_mm"], settings["max_push_ns"])
                         for i in range(first, first + n)]
                t0 = time.perf_counter()
                results = run(tasks, state.q.copy())  # every episode of the block behaves on the block's Q
                row = apply_block(state, results, config, time.perf_counter() - t0)
                bar.update(n)
                bar.set_postfix(reward=f"{row['reward_per_step']:.2f}", falls=f"{row['fall_rate']:.2f}")
                if state.episodes_done - last_saved >= checkpoint_every or state.episodes_done >= episodes:
                    state.save(checkpoint, settings)
                    last_saved = state.episodes_done
        except (KeyboardInterrupt, SweepStopped):  # Ctrl-C, or a Ray worker lost too often: the blocks done are kept
            state.save(checkpoint, settings)
            bar.close()
            raise
    bar.close()
    return state


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ----------------------------------------------------------------------------------------------------------------
# command line


def parse_mix(text: str) -> dict[str, float]:
    """'flat=1,step=2,push=1' -> weights; ValueError naming what is wrong."""
    out: dict[str, float] = {}
    for part in text.split(","):
        name, sep, weight = part.strip().partition("=")
        if not sep or name not in MIX_KINDS:
            raise ValueError(f"--mix: {part.strip()!r} is not KIND=WEIGHT with KIND one of {', '.join(MIX_KINDS)}")
        try:
            w = float(weight)
        except ValueError:
            raise ValueError(f"--mix: weight {weight!r} of {name} is not a number") from None
        if not (math.isfinite(w) and w >= 0):
            raise ValueError(f"--mix: weight of {name} must be >= 0, got {weight}")
        out[name] = w
    if not any(v > 0 for v in out.values()):
        raise ValueError("--mix: at least one weight must be > 0")
    return out


def build_parser() -> argparse.ArgumentParser:
    ap = OneLineErrorParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="nao_like", help="nao_like (default) or cycloid_like")
    ap.add_argument("--from", dest="parent", type=Path, required=True, metavar="TABLE.npz",
                    help="the LIP table to start from (a lipctl policy file; with Q if it has one)")
    ap.add_argument("--episodes", type=positive_int, required=True, help="episodes in all (a resumed run's total)")
    ap.add_argument("--out", type=Path, required=True, metavar="REFINED.npz",
                    help="the refined table; beside it REFINED.curve.csv, .curve.png, .summary.json, .ckpt.npz")
    ap.add_argument("--mix", default=None, metavar="flat=W,step=W,push=W",
                    help="scenario weights (default by the table's goal: " +
                         "; ".join(f"{g} {m}" for g, m in DEFAULT_MIX.items()) + "); step needs a forward table")
    ap.add_argument("--max-step-mm", type=positive_float, default=14.0,
                    help="steps are U(0, this) mm high (default 14)")
    ap.add_argument("--max-push-ns", type=positive_float, default=1.6,
                    help="pushes are U(0, this) N s, front or back, at a random gait phase (default 1.6)")
    ap.add_argument("--episode-s", type=positive_float, default=6.0, help="simulated seconds per episode (default 6)")
    ap.add_argument("--epsilon", type=float, default=LearnerConfig.epsilon,
                    help=f"exploration: a uniformly drawn action with this probability (default "
                         f"{LearnerConfig.epsilon}, the paper's 80 %% greedy)")
    ap.add_argument("--block", type=positive_int, default=8,
                    help="episodes per block: they run in parallel on the block's Q (default 8; part of a run's "
                         "identity, unlike --workers)")
    ap.add_argument("--checkpoint-every", type=positive_int, default=64, metavar="K",
                    help="write the checkpoint every K episodes (default 64)")
    ap.add_argument("--resume", action="store_true", help="continue from REFINED.ckpt.npz (same settings)")
    ap.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the run (default 0)")
    ap.add_argument("--workers", type=positive_int, default=None,
                    help="worker processes, or Ray tasks in flight with --executor ray (default: all cores)")
    add_executor_arguments(ap, same="the same refined table either way")
    ap.add_argument("--allow-mismatch", action="store_true",
                    help="learn from a table trained for another walk period or pivot span than the robot's")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from lipctl.policy import PolicyError
    from lipctl.policy_file import load_policy
    from sim3d.experiments.sweep import ResumeError, SweepStopped, default_workers, provenance
    from sim3d.robot.specs import ROBOTS
    from sim3d.scenario import ControllerChoice, UserError, load_policies

    check_executor(PROG, args)
    if args.robot not in ROBOTS:
        fail(PROG, f"unknown robot {args.robot!r}; valid robots: {', '.join(sorted(ROBOTS))}")
    if not 0.0 <= args.epsilon <= 1.0:
        fail(PROG, f"--epsilon must be in [0, 1], got {args.epsilon:g}")
    if args.parent.suffix == ".rl":
        fail(PROG, "--from: the 2011 .rl table holds no Q and three goals; give a lipctl .npz table")
    try:
        parent = load_policy(args.parent)
        load_policies(ControllerChoice("file", args.parent, foot_placement=not parent.ankle_only,
                                       allow_mismatch=args.allow_mismatch), args.robot)
        mix = parse_mix(args.mix or DEFAULT_MIX[parent.meta.goal])
    except (PolicyError, UserError, ValueError, OSError) as err:
        fail(PROG, str(err))
    if mix.get("step", 0) > 0 and parent.meta.goal != "forward":
        fail(PROG, f"--mix step: a step is walked onto, and the table's goal is {parent.meta.goal}; give it weight 0")
    if mix.get("push", 0) > 0 and args.episode_s < MIN_PUSH_EPISODE_S:
        fail(PROG, f"--episode-s: a push comes at {PUSH_AT_S:g} s (after the gait's start-up), so episodes with pushes "
                   f"need at least {MIN_PUSH_EPISODE_S:g} s, got {args.episode_s:g}")
    if parent.meta.lip_params is None:
        fail(PROG, f"--from: {args.parent} does not say which LIP it was trained on")
    out = args.out
    stem = out.with_suffix("")
    csv_path, png_path, ckpt = (Path(f"{stem}.curve.csv"), Path(f"{stem}.curve.png"), Path(f"{stem}.ckpt.npz"))
    summary_path = Path(f"{stem}.summary.json")
    for p in (out, csv_path, png_path, ckpt, summary_path):
        check_writable_file(PROG, p, "--out", image=p is png_path)
    speed_abs = DEFAULT_WALK_SPEED_MM_S
    speed = {"balance": 0.0, "forward": speed_abs, "backward": -speed_abs}[parent.meta.goal]
    learner = parent.meta.learner or {}
    config = LearnerConfig(gamma=float(learner.get("gamma", LearnerConfig.gamma)),
                           alpha=float(learner.get("alpha", LearnerConfig.alpha)),
                           lam=float(learner.get("lambda", LearnerConfig.lam)), epsilon=float(args.epsilon))
    settings = {"robot": args.robot, "parent": str(args.parent.resolve()), "parent_name": args.parent.name,
                "parent_sha256": file_sha256(args.parent), "mix": ",".join(f"{k}={v:g}" for k, v in mix.items()),
                "max_step_mm": args.max_step_mm, "max_push_ns": args.max_push_ns, "duration_s": args.episode_s,
                "epsilon": float(args.epsilon), "block": args.block, "seed": args.seed,
                "speed_mm_s": speed, "speed_abs_mm_s": speed_abs,
                "learner": {k: v for k, v in asdict(config).items()}}
    q0, start = starting_q(parent)
    if args.resume:
        if not ckpt.exists():
            fail(PROG, f"--resume: no checkpoint {ckpt}")
        try:
            state = LearnState.load(ckpt, settings)
        except ValueError as err:
            fail(PROG, str(err))
        if state.episodes_done >= args.episodes:
            print(f"{PROG}: the checkpoint already has {state.episodes_done} episodes", file=sys.stderr)
    else:
        state = LearnState(q0.copy(), np.zeros(len(q0), dtype=np.int64), 0, [])  # q0 stays the start
    print(f"{PROG}: {args.robot} from {args.parent.name} ({parent.meta.goal}, "
          f"{'ankle-only' if parent.ankle_only else 'ankle + foot'}), starting from {start}; mix {settings['mix']}",
          file=sys.stderr)
    workers = default_workers() if args.workers is None else args.workers
    versions = provenance()  # at the start: the code the episodes run (the checkout may change meanwhile)
    t0 = time.perf_counter()
    try:
        state = learn(settings, args.episodes, state, workers, ckpt, args.checkpoint_every,
                      progress=not args.no_progress, executor=args.executor, address=args.address)
    except ResumeError as err:  # Ray could not be started or joined: before any episode
        fail(PROG, str(err))
    except SweepStopped as err:  # a Ray worker lost more often than Ray retries
        print(f"{PROG}: {err}; {state.episodes_done} episodes saved in {ckpt} (--resume continues)", file=sys.stderr)
        return err.status
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; {state.episodes_done} episodes saved in {ckpt} (--resume continues)",
              file=sys.stderr)
        return 130
    wall = time.perf_counter() - t0
    refined_policy(parent, state, settings, start, versions).save(out, include_q=True)
    write_curve_csv(state.curve, csv_path)
    plot_curve(state.curve, png_path, f"{args.robot}, {args.parent.name} continued in MuJoCo ({settings['mix']})")
    change = table_change(parent, q0, state)
    summary_path.write_text(json.dumps({"settings": settings, "start": start, "wall_s_this_run": round(wall, 1),
                                        **change}, indent=1) + "\n")
    print(f"{PROG}: {state.episodes_done} episodes in {wall:.0f} s this run; {change['visited']} of {len(q0)} states "
          f"visited (median {change['visits_quantiles_50_90_99'][0] if change['visited'] else 0:g} visits), greedy "
          f"action changed in {change['greedy_changed']} ({change['greedy_changed_visited_100_plus']} of the "
          f"{change['visited_100_plus']} visited 100 times or more); wrote {out}, {csv_path.name}, {png_path.name}, "
          f"{summary_path.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
