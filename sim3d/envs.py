"""The full-body step experiment as a gymnasium environment: `StepObstacleEnv`, registered as
`biped_feet/StepObstacle-v0` when sim3d is imported with gymnasium installed (the optional extra `.[gym]`).

    import gymnasium, sim3d
    env = gymnasium.make("biped_feet/StepObstacle-v0", robot="nao_like", height_mm=8.0)
    obs, info = env.reset(seed=3, options={"height_mm": 12.0, "sensor_noise": True})

A thin wrapper over the closed loop the CLIs run (`python -m sim3d.step_obstacle`): the episode's walker is
sim3d.scenario.make_walker's on sim3d.step_obstacle.StepObstacle, ticked by Walker.tick at the 100 Hz control tick
as run_episode ticks it; the agent takes the place of the policy table, nothing else changes (the walk, the
sensors, the Kalman estimate, the section V-B ankle table that turns c into an ankle action, the swing-foot rule
or, with foot_placement, the policy's d). The same seed and the actions a table would choose give the CLI's
episode bit for bit (tests/test_envs.py).

- observation (float64, 19): what the robot knows at the tick, never MuJoCo's truth: the estimated state the policy
  table would be looked up on (x mm, x-dot mm/s, w mm, t ms: sim3d.control.estimator's, the paper's units), then what it
  senses as the loop got it (after the sensor model): the 8 FSR forces (N; left fl, fr, rl, rr, then right), the
  accelerometer (3, m/s^2) and the gyro (3, rad/s) in the IMU frame, and the gait's support foot (+1 left, -1 right).
  `OBS_NAMES` names the slots.
- action: the policy's (c, d) as lipctl.envs.LipEnv's index: Discrete(3) (c only; the gait keeps its swing-foot
  rule w = x / 1.2) or, with foot_placement=True, Discrete(9) (d moves the swing foot by d x 5 mm, eq 4).
- reward: Table I (lipctl.mdp.reward, on the Table I grid; ankle-only without its w axis) on the estimated state
  the step reached, with the walk goal of the command (forward at speed_mm_s, the robot's walk period); its -1000 for
  an estimate outside Table I's range does not end the episode, a fall does: then the reward is -1000 plus the
  action's costs.
- terminated: a fall (sim3d.robot.fall's referee, ground truth); truncated: the episode's duration (duration_s) is over.
  On the last step info carries the episode's result as the CLI's --json reports it (`result`: outcome climbed /
  stalled / fell, fall_where, first contact, ...).
- reset(seed=..., options=...): the episode's seed (as `--seed`; without one, drawn from the env's np_random) and,
  for this and the following episodes, any of height_mm, robot, sensor_noise (sim3d.scenario.SENSOR_NOISE, the
  CLIs' --sensor-noise), realism (a sim3d.robot.sensors.SensorRealism: noise, bias, latency, dropouts, a dead FSR; it
  overrides sensor_noise), distance_mm (None: seeded), duration_s, speed_mm_s, step_length_mm (the constructor's
  arguments of those names).

Timing: at each control tick the loop reads the sensors, updates the estimate and asks the policy for (c, d); here
that question is the observation, and the action is the answer, used in the same tick (no extra latency over the
CLIs). The loop runs in a helper thread that waits inside that question; close() (or reset()) ends it. A tick whose
estimate is not finite is run with c = d = 0, as in the CLIs, without asking. The observation of the last step is
the robot's estimate of the state the last tick reached (the loop senses once more, then stops).
"""

from __future__ import annotations

import queue
import threading
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lipctl.mdp import COST_PIVOT, COST_SWING, REWARD_FAIL, RewardSpec, action_tables, reward, training_grid

STEP_OBSTACLE_ENV_ID = "biped_feet/StepObstacle-v0"  # registered by sim3d/__init__.py
OBS_NAMES = ("x_est_mm", "xdot_est_mm_s", "w_est_mm", "t_ms",
             "fsr_l_fl_n", "fsr_l_fr_n", "fsr_l_rl_n", "fsr_l_rr_n", "fsr_r_fl_n", "fsr_r_fr_n", "fsr_r_rl_n",
             "fsr_r_rr_n", "acc_x_m_s2", "acc_y_m_s2", "acc_z_m_s2", "gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s",
             "support")
_OPTIONS = ("height_mm", "robot", "sensor_noise", "realism", "distance_mm", "duration_s", "speed_mm_s",
            "step_length_mm")


class _Stop(BaseException):  # noqa: N818 (not an error: unwinds the loop's thread from inside the policy's call)
    pass


_STOP = object()


class _AgentPolicy:
    """A policy (sim3d.control.controller.PolicyLike) whose answer is the agent's: action() hands the question over to
    the environment and waits for the action."""

    def __init__(self, env: StepObstacleEnv):
        self.env = env

    def action(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:
        return self.env._ask(x_mm, xdot_mm_s, w_mm, t_ms)


@dataclass
class _Episode:
    walker: Any
    scenario: Any
    to_env: queue.Queue
    to_loop: queue.Queue
    thread: threading.Thread | None = None
    final: bool = False  # the loop is past its last tick: the next question is the last observation
    done: bool = False


class StepObstacleEnv(gym.Env):
    """The full-body step experiment's closed loop; see the module docstring."""

    metadata = {"render_modes": []}

    def __init__(self, robot: str = "nao_like", height_mm: float = 8.0, foot_placement: bool = False,
                 sensor_noise: bool = False, distance_mm: float | None = None, duration_s: float = 8.0,
                 speed_mm_s: float | None = None, step_length_mm: float | None = None,
                 realism=None, render_mode: str | None = None):  # noqa: ANN001 (sim3d.robot.sensors.SensorRealism)
        from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S

        if render_mode is not None:
            raise ValueError(f"StepObstacleEnv renders nothing (record with python -m sim3d.step_obstacle --rrd); "
                             f"got render_mode={render_mode!r}")
        self.render_mode = None
        self.foot_placement = bool(foot_placement)
        self.settings = {"robot": robot, "height_mm": float(height_mm), "sensor_noise": bool(sensor_noise),
                         "distance_mm": distance_mm, "duration_s": float(duration_s),
                         "speed_mm_s": DEFAULT_WALK_SPEED_MM_S if speed_mm_s is None else float(speed_mm_s),
                         "step_length_mm": step_length_mm, "realism": realism}
        self._make_scenario(self.settings)  # bad settings: ValueError now, not at the first reset
        self._act_c, self._act_d = action_tables(not self.foot_placement)
        self.action_space = spaces.Discrete(len(self._act_c))
        low = np.full(len(OBS_NAMES), -np.inf)
        high = np.full(len(OBS_NAMES), np.inf)
        low[OBS_NAMES.index("support")], high[OBS_NAMES.index("support")] = -1.0, 1.0
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float64)
        self.grid = training_grid(not self.foot_placement)
        self._grid = self.grid.as_array()
        self._ep: _Episode | None = None
        self._obs = np.zeros(len(OBS_NAMES))
        self.seed_used: int | None = None

    # -- set-up
    def _make_scenario(self, s: dict):
        from sim3d.robot.specs import ROBOTS
        from sim3d.step_obstacle import StepObstacle

        if s["robot"] not in ROBOTS:
            raise ValueError(f"unknown robot {s['robot']!r}; valid robots: {', '.join(sorted(ROBOTS))}")
        scenario = StepObstacle(height_mm=s["height_mm"], distance_mm=s["distance_mm"], length_mm=s["step_length_mm"],
                                duration_s=s["duration_s"], speed_mm_s=s["speed_mm_s"])
        scenario.validate()  # sim3d.scenario.UserError, a ValueError
        return scenario

    @staticmethod
    def _realism(settings: dict, sensor_noise):  # noqa: ANN001, ANN205
        """The episode's sensor model: `realism` (a sim3d.robot.sensors.SensorRealism: any of its switches, seeded by
        the episode), else SENSOR_NOISE with sensor_noise, else ideal sensors (None)."""
        if settings["realism"] is not None:
            return settings["realism"]
        return sensor_noise if settings["sensor_noise"] else None

    def action_c_d(self, action: int) -> tuple[int, int]:
        """(c, d) of an action index (lipctl.mdp's tables)."""
        return int(self._act_c[action]), int(self._act_d[action])

    @property
    def walker(self):  # noqa: ANN201 (sim3d.scenario.Walker)
        """The current episode's walker (for inspection; reading its truth is the referee's business, not the
        agent's)."""
        return None if self._ep is None else self._ep.walker

    # -- the loop's side (its thread)
    def _ask(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float) -> tuple[int, int]:
        ep = self._ep
        walker = ep.walker
        r = walker.loop.last_readings  # this tick's, after the sensor model: what the estimate was made from
        obs = np.concatenate([[x_mm, xdot_mm_s, w_mm, t_ms], r.fsr_l_n, r.fsr_r_n, r.imu_acc_m_s2, r.imu_gyro_rad_s,
                              [1.0 if walker.gait.support == "l" else -1.0]]).astype(np.float64)
        ep.to_env.put(("obs", obs))
        if ep.final:
            raise _Stop
        got = ep.to_loop.get()
        if got is _STOP:
            raise _Stop
        return got

    def _run(self, ep: _Episode) -> None:
        """run_episode's loop (sim3d.scenario), the policy's call being the agent's."""
        walker, scenario = ep.walker, ep.scenario
        try:
            n = int(round(scenario.duration_s / walker.spec.control_dt_s))
            fallen = False
            for k in range(n):
                scenario.before_tick(walker, k)
                fallen = walker.tick()
                if scenario.after_tick(walker, k) or fallen:
                    break
            outcome, where = scenario.outcome(walker)
            ep.to_env.put(("end", (fallen, outcome, where)))
            ep.final = True
            walker.tick()  # senses and estimates the state reached, then stops in the policy's call (_Stop)
            ep.to_env.put(("obs", None))  # the estimate was not finite: the policy was not asked
        except _Stop:
            pass
        except BaseException as err:  # noqa: BLE001 (handed to the environment's thread, which raises it)
            ep.to_env.put(("error", err))

    def _receive(self) -> tuple[str, Any]:
        kind, payload = self._ep.to_env.get()
        if kind == "error":
            self._stop_episode()
            raise payload
        return kind, payload

    def _stop_episode(self) -> None:
        ep, self._ep = self._ep, None
        if ep is None:
            return
        if ep.thread is not None and ep.thread.is_alive():
            ep.to_loop.put(_STOP)
            ep.thread.join()

    # -- gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        from sim3d.control.controller import GOALS as CONTROLLER_GOALS
        from sim3d.scenario import SENSOR_NOISE, ControllerChoice, make_walker

        super().reset(seed=seed)
        self._stop_episode()
        options = dict(options or {})
        unknown = set(options) - set(_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset option(s): {', '.join(sorted(unknown))}; valid: {', '.join(_OPTIONS)}")
        settings = {**self.settings, **options}
        scenario = self._make_scenario(settings)
        self.settings = settings
        self.seed_used = int(self.np_random.integers(2**31)) if seed is None else int(seed)
        # the shipped tables' controller (the CLIs' --controller on), whose table lookup is then the agent's
        walker = make_walker(scenario, settings["robot"], ControllerChoice("on", foot_placement=self.foot_placement),
                             seed=self.seed_used, realism=self._realism(settings, SENSOR_NOISE),
                             record_truth=False)
        agent = _AgentPolicy(self)
        walker.controller.policies = {g: agent for g in CONTROLLER_GOALS}
        walker.controller.set_goal(walker.controller.goal)
        # the goal the scenario set (forward: StepObstacle walks forward), the reward's walk period the robot's
        self._spec = RewardSpec.for_goal(walker.controller.goal, abs(scenario.speed_mm_s),
                                         walker.lip.period_ms).as_array()
        ep = self._ep = _Episode(walker, scenario, queue.Queue(), queue.Queue())
        ep.thread = threading.Thread(target=self._run, args=(ep,), name="StepObstacleEnv loop", daemon=True)
        ep.thread.start()
        kind, obs = self._receive()
        if kind != "obs" or obs is None:  # a zero-tick episode cannot start (duration checked above)
            self._stop_episode()
            raise RuntimeError(f"the episode ended before its first tick ({kind})")
        self._obs = obs
        return obs.copy(), {"seed": self.seed_used, "time_s": walker.time_s}

    def step(self, action):
        ep = self._ep
        if ep is None or ep.done:
            raise RuntimeError("call reset() first (the episode is over)")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an index in [0, {self.action_space.n}), got {action!r}")
        c, d = self.action_c_d(int(action))
        ep.to_loop.put((c, d))
        kind, payload = self._receive()
        info: dict[str, Any] = {"c": c, "d": d}
        terminated = truncated = False
        if kind == "obs":
            self._obs = payload
            x, xd, w, t = (float(v) for v in payload[:4])
            r, _ = reward(x, xd, w, t, c, d, self._grid, self._spec)
        else:  # "end": the loop's last tick is done; then the estimate of the state it reached
            fallen, outcome, where = payload
            kind, last = self._receive()
            if last is not None:
                self._obs = last
            ep.done = True
            ep.thread.join()
            terminated, truncated = bool(fallen), not fallen
            x, xd, w, t = (float(v) for v in self._obs[:4])
            if fallen:
                r = REWARD_FAIL + (COST_PIVOT if c != 0 else 0.0) + (COST_SWING if d != 0 else 0.0)
            else:
                r, _ = reward(x, xd, w, t, c, d, self._grid, self._spec)
            info["result"] = self._result(outcome, where)
        info["time_s"] = ep.walker.time_s
        return self._obs.copy(), float(r), terminated, truncated, info

    def _result(self, outcome: str, where: str | None) -> dict[str, Any]:
        """The episode's result as run_episode reports it (EpisodeResult.to_dict, without the controller fields)."""
        from sim3d.scenario import EpisodeResult

        walker, scenario = self._ep.walker, self._ep.scenario
        f = walker.fall.fall
        res = EpisodeResult(
            scenario=scenario.name, robot=self.settings["robot"], controller="agent", controller_on=True,
            seed=self.seed_used, duration_s=walker.time_s, fell=f is not None, outcome=outcome, fall_where=where,
            fall_time_s=None if f is None else f.time_s, fall_reason=None if f is None else f.reason,
            fall_direction=None if f is None else f.direction, max_tilt_deg=walker.max_tilt_deg,
            extras=dict(scenario.extras), rtf=float("nan"))
        return res.to_dict()

    def close(self) -> None:
        self._stop_episode()
        super().close()
