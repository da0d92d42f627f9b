"""The paper's LIP MDP (section III, Table I) as a gymnasium environment: `LipEnv`, registered as
`biped_feet/Lip-v0` when lipctl is imported with gymnasium installed (the optional extra `.[gym]`).

    import gymnasium, lipctl
    env = gymnasium.make("biped_feet/Lip-v0", robot="nao_like", goal="forward", ankle_only=True)

It runs the learner's own kernels (lipctl.lip.advance for eqs 1-7, lipctl.mdp.reward for Table I), so a Q-learning
loop over it sees exactly the transitions lipctl.qlearning's learner sees (tests/test_envs.py checks that Q tables
come out bit for bit equal).

- observation: float64 (x mm, x-dot mm/s, w mm, t ms): the CoM relative to the support-foot centre, its velocity,
  the swing-foot centre relative to the CoM (ankle-only: w = x / ankle_w_ratio, the rule of the mode) and the time
  in the walk cycle, the paper's units. The space is Table I's range twice over in x, x-dot and w (a state that left the
  range is returned with terminated = True, one step outside it); t in [0, T).
- action: Discrete(9) (c, d), or Discrete(3) with ankle_only (c only, d = 0): the index of lipctl.mdp's action
  tables (`ACTION_C_FOOT` / `ACTION_D_FOOT`, `ACTION_C_ANKLE`); index 0 is the no-op. `LipEnv.action_c_d(a)` says
  which (c, d) an index is; c in {-1 heel, 0 centre, +1 toe}, d in {-1, 0, +1} x 5 mm of w (eq 4).
- reward: Table I (lipctl.mdp.reward) on the state reached: -1000 on leaving the range, +1000 in the goal's
  states, -1 for c != 0, -10 for d != 0.
- terminated: the state left the range (|x| > 50 mm, |x-dot| > 300 mm/s or |w| > 50 mm); truncated: after
  `steps_per_trial` steps (100, the learner's trial).
- reset(seed=..., options=...): a start state drawn as the learner draws it (x, x-dot, w uniform in Table I's
  ranges, w = x ankle-only, t a whole ms of the phases the walk visits), from the environment's np_random;
  options={"state": (x, x-dot, w, t)} starts from that state instead.
- `state_index(obs)`: the Table I cell of an observation (lipctl.mdp's nearest-value rule), for tabular learners.
- render_mode="rgb_array": a picture of the pendulum (matplotlib, no display needed).

Constructor: robot (a lipctl.params preset, default nao_like), goal (balance / forward / backward), ankle_only,
foot_mm and h_mm (override the preset's), speed_mm_s (walk goals), lip (a LipParams, e.g. an identified one, instead
of robot / foot_mm / h_mm), steps_per_trial.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lipctl.lip import advance, lip_array, start_phase_ms
from lipctl.mdp import (
    DEFAULT_WALK_SPEED_MM_S,
    TABLE_I_GRID,
    RewardSpec,
    action_tables,
    reward,
    state_index,
    training_grid,
)
from lipctl.params import DEFAULT_ROBOT, LipParams, check_foot_mm, robot_preset

LIP_ENV_ID = "biped_feet/Lip-v0"  # registered by lipctl/__init__.py
MAX_H_MM = 5000.0  # a sanity bound on h_mm (a typo's, not a physical limit: the robots' LIPs are 170-300 mm)


class LipEnv(gym.Env):
    """The paper's LIP MDP; see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, robot: str = DEFAULT_ROBOT, goal: str = "balance", ankle_only: bool = False,
                 foot_mm: float | None = None, h_mm: float | None = None,
                 speed_mm_s: float = DEFAULT_WALK_SPEED_MM_S, lip: LipParams | None = None,
                 steps_per_trial: int = 100, render_mode: str | None = None):
        if lip is None:
            lip = robot_preset(robot)
            if foot_mm is not None:
                lip = lip.with_foot(check_foot_mm(foot_mm))
            if h_mm is not None:
                if not (math.isfinite(h_mm) and 0 < h_mm <= MAX_H_MM):
                    raise ValueError(f"h must be in (0, {MAX_H_MM:g}] mm, got {h_mm:g}")
                lip = replace(lip, h_mm=float(h_mm))
        elif foot_mm is not None or h_mm is not None:
            raise ValueError("foot_mm / h_mm do not apply with lip= (the LipParams carry them)")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(steps_per_trial, int) and steps_per_trial >= 1):
            raise ValueError(f"steps_per_trial must be a whole number >= 1, got {steps_per_trial!r}")
        self.params = lip
        self.ankle_only = bool(ankle_only)
        self.spec_reward = RewardSpec.for_lip(goal, lip, speed_mm_s)
        self.grid = training_grid(self.ankle_only)
        self.steps_per_trial = int(steps_per_trial)
        self.render_mode = render_mode
        self._lip = lip_array(lip)
        self._grid = self.grid.as_array()
        self._spec = self.spec_reward.as_array()
        self._act_c, self._act_d = action_tables(self.ankle_only)
        self.action_space = spaces.Discrete(len(self._act_c))
        # Table I's range twice over: one 10 ms step from inside it moves x by < 4 mm, x-dot by < 50 mm/s (|x''| <=
        # g/2) and w by 5 mm (ankle-only: w = x / ankle_w_ratio), so every state reached, the last included, lies inside
        g = TABLE_I_GRID
        bound = np.array([2 * g.x_mm.last, 2 * g.xdot_mm_s.last, 2 * g.w_mm.last / min(1.0, lip.ankle_w_ratio)])
        self.observation_space = spaces.Box(low=np.append(-bound, 0.0), high=np.append(bound, lip.period_ms),
                                            dtype=np.float64)
        self._state = (0.0, 0.0, 0.0, 0.0)
        self._steps = 0
        self._last_c = 0

    # -- helpers
    def action_c_d(self, action: int) -> tuple[int, int]:
        """(c, d) of an action index."""
        return int(self._act_c[action]), int(self._act_d[action])

    def state_index(self, obs: np.ndarray) -> int:
        """The flat Table I cell of an observation (C order over x, x-dot, w, t; no w axis ankle-only)."""
        x, xd, w, t = (float(v) for v in obs)
        return int(state_index(x, xd, w, t, self._grid))

    @property
    def n_states(self) -> int:
        return self.grid.n_states

    def _obs(self) -> np.ndarray:
        return np.array(self._state, dtype=np.float64)

    # -- gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        state = options.pop("state", None)
        if options:
            raise ValueError(f"unknown reset option(s): {', '.join(sorted(options))}; valid: state")
        if state is not None:
            x, xd, w, t = (float(v) for v in state)
            g = self.grid
            inside = (g.x_mm.start <= x <= g.x_mm.last and g.xdot_mm_s.start <= xd <= g.xdot_mm_s.last
                      and (g.w_mm is None or g.w_mm.start <= w <= g.w_mm.last))
            if not (inside and 0 <= t < self.params.period_ms):
                raise ValueError(f"options['state'] (x, x-dot, w, t) must lie in Table I's range with t in [0, T), "
                                 f"got {state}")
        else:  # as lipctl.qlearning.train_kernel draws a trial's start (there from float32 uniforms)
            g = TABLE_I_GRID
            u = self.np_random.random(4)
            x = g.x_mm.start + u[0] * (g.x_mm.n - 1) * g.x_mm.step
            xd = g.xdot_mm_s.start + u[1] * (g.xdot_mm_s.n - 1) * g.xdot_mm_s.step
            w = x if self.ankle_only else g.w_mm.start + u[2] * (g.w_mm.n - 1) * g.w_mm.step
            t = float(start_phase_ms(float(u[3]), self._lip))
        self._state = (x, xd, w, t)
        self._steps = 0
        self._last_c = 0
        return self._obs(), {}

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an index in [0, {self.action_space.n}), got {action!r}")
        c, d = self.action_c_d(int(action))
        x, xd, w, t = advance(*self._state, c, d, self._lip, self.ankle_only)
        self._state = (float(x), float(xd), float(w), float(t))
        r, failed = reward(*self._state, c, d, self._grid, self._spec)
        self._steps += 1
        self._last_c = c
        truncated = (not failed) and self._steps >= self.steps_per_trial
        return self._obs(), float(r), bool(failed), bool(truncated), {"c": c, "d": d}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        x, xd, w, t = self._state
        h, (heel, _, toe) = self.params.h_mm, self.params.pivot_mm
        p = self.params.pivot_mm[self._last_c + 1]
        fig = Figure(figsize=(4, 3), dpi=80)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ax.axhline(0.0, color="0.5", lw=1)
        ax.plot([heel, toe], [0, 0], color="k", lw=6, solid_capstyle="butt", label="support foot")
        ax.plot([x + w], [0.0], "s", color="tab:blue", label="swing foot")
        ax.plot([p, x], [0.0, h], color="tab:red", lw=2)
        ax.plot([x], [h], "o", color="tab:red", ms=10, label="CoM")
        ax.set_xlim(-150, 150)
        ax.set_ylim(-20, 1.2 * h)
        ax.set_xlabel("mm from the support-foot centre")
        ax.set_title(f"t {t:.0f} ms  x {x:.1f} mm  x-dot {xd:.0f} mm/s", fontsize=9)
        ax.legend(loc="upper right", fontsize=7)
        fig.tight_layout()
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
