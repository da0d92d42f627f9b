"""Section V-B: the c x p -> delta_f table, the windows, offsets, run-time policy switching (no MuJoCo)."""

import math
from dataclasses import replace

import pytest

from lipctl.params import robot_preset
from sim3d.control.controller import (
    ANKLE_JOINT_SIGN,
    ANKLE_TABLE,
    SWING_FRAME_DEFAULT,
    ControllerConfig,
    ControlLoop,
    SagittalController,
    discretise_cop,
)

LIP = robot_preset("nao_like")  # T = 480 ms: right window [24, 216), left [264, 456)
T_RIGHT, T_LEFT, T_DOUBLE = 100.0, 300.0, 240.0


class FakePolicy:
    def __init__(self, c, d=0):
        self.c, self.d = c, d
        self.calls = []

    def action(self, x_mm, xdot_mm_s, w_mm, t_ms):
        self.calls.append((x_mm, xdot_mm_s, w_mm, t_ms))
        return self.c, self.d


def test_table_all_nine_cells_inside_the_windows_only():
    expect = {(-1, -1): 0, (-1, 0): 1, (-1, 1): 2, (0, -1): -1, (0, 0): 0, (0, 1): 1,
              (1, -1): -2, (1, 0): -1, (1, 1): 0}
    cop_for_p = {-1: -50.0, 0: 0.0, 1: 50.0}  # 120 mm foot: thresholds +-30 mm from the centre
    for (c, p), a in expect.items():
        assert ANKLE_TABLE[(c, p)] == a == p - c
        ctl = SagittalController(FakePolicy(c), LIP)
        cop = cop_for_p[p]
        for t in (T_RIGHT, T_LEFT):
            out = ctl.step(0.0, 0.0, 0.0, t, cop_l_centre_mm=cop, cop_r_centre_mm=cop)
            assert (out.p, out.a) == (p, a)
        for t in (0.0, 23.9, 216.0, T_DOUBLE, 263.9, 456.0, 479.0):
            out = ctl.step(0.0, 0.0, 0.0, t, cop_l_centre_mm=cop, cop_r_centre_mm=cop)
            assert out.support is None and out.a == 0


def test_discretise_cop_thresholds():
    # 120 mm foot, thresholds +-30 mm from the foot centre
    assert discretise_cop(0.0, 120.0) == 0
    assert discretise_cop(29.9, 120.0) == 0 and discretise_cop(30.1, 120.0) == 1
    assert discretise_cop(-30.1, 120.0) == -1
    assert discretise_cop(None, 120.0) is None and discretise_cop(math.nan, 120.0) is None


@pytest.mark.parametrize("c,cop_mm,joint_steps", [(1, -50.0, 2), (1, 0.0, 1), (1, 50.0, 0), (-1, 50.0, -2),
                                                   (0, 50.0, -1), (0, -50.0, 1)])
@pytest.mark.parametrize("mode", ["displace", "integrate"])
def test_first_tick_offset_is_a_delta_f_on_the_support_ankle_with_the_joint_sign(c, cop_mm, joint_steps, mode):
    cfg = ControllerConfig(ankle_mode=mode)
    ctl = SagittalController(FakePolicy(c), LIP, cfg)
    out = ctl.step(0.0, 0.0, 0.0, T_RIGHT, cop_l_centre_mm=None, cop_r_centre_mm=cop_mm)
    assert out.support == "r"
    assert out.a == ANKLE_TABLE[(c, out.p)]
    # a CoP wanted to the front (c = +1) -> the ankle pitch goes positive (toe down)
    assert out.ankle_offset_r_rad == pytest.approx(ANKLE_JOINT_SIGN * out.a * cfg.delta_f)
    assert out.ankle_offset_r_rad == pytest.approx(joint_steps * cfg.delta_f)
    assert out.ankle_offset_l_rad == 0.0


def test_integrate_accumulates_while_p_differs_from_c():
    cfg = ControllerConfig(ankle_mode="integrate")
    ctl = SagittalController(FakePolicy(1), LIP, cfg)
    for k in range(5):
        ctl.step(0.0, 0.0, 0.0, 30.0 + 10 * k, None, -50.0)
    assert ctl.offset_rad["r"] == pytest.approx(10 * cfg.delta_f)


def test_displace_is_bounded_while_p_differs_from_c_and_follows_p():
    """Issue 20: the paper's a as this tick's rotation from the gait's ankle, not added up while p != c persists."""
    cfg = ControllerConfig()
    assert cfg.ankle_mode == "displace" and cfg.delta_f == pytest.approx(math.radians(1.5))
    assert replace(cfg, ankle_mode="integrate").delta_f == pytest.approx(math.radians(0.5))  # the new mode's default
    ctl = SagittalController(FakePolicy(1), LIP, cfg)
    for k in range(10):  # CoP at the heel, wanted at the toe: twice the usual rotation, held, not wound up
        out = ctl.step(0.0, 0.0, 0.0, 30.0 + 10 * k, None, -50.0)
        assert out.ankle_offset_r_rad == pytest.approx(2 * cfg.delta_f)
    out = ctl.step(0.0, 0.0, 0.0, 140.0, None, 0.0)  # the CoP moved to the middle: one delta_f
    assert out.ankle_offset_r_rad == pytest.approx(cfg.delta_f)
    out = ctl.step(0.0, 0.0, 0.0, 150.0, None, 50.0)  # the action is in force: the gait's own ankle
    assert out.a == 0 and out.ankle_offset_r_rad == 0.0
    out = ctl.step(0.0, 0.0, 0.0, 160.0, None, None)  # no CoP: no action, back toward flat
    assert out.p is None and out.ankle_offset_r_rad == 0.0


def test_ankle_mode_is_checked():
    with pytest.raises(ValueError, match="ankle_mode"):
        ControllerConfig(ankle_mode="sum")


def test_no_action_outside_windows_and_offset_returns_to_flat():
    cfg = ControllerConfig(ankle_mode="integrate")
    ctl = SagittalController(FakePolicy(1), LIP, cfg)
    for k in range(5):
        ctl.step(0.0, 0.0, 0.0, 30.0 + 10 * k, None, -50.0)
    assert ctl.offset_rad["r"] == pytest.approx(10 * cfg.delta_f)
    out = ctl.step(0.0, 0.0, 0.0, T_DOUBLE, -50.0, -50.0)
    assert out.a == 0 and out.support is None
    assert out.ankle_offset_r_rad == pytest.approx(8 * cfg.delta_f)  # ramps back at 2 delta_f per tick
    for _ in range(10):
        out = ctl.step(0.0, 0.0, 0.0, T_DOUBLE, -50.0, -50.0)
    assert out.ankle_offset_r_rad == 0.0


def test_integrated_offset_is_clipped():
    cfg = ControllerConfig(ankle_mode="integrate")
    ctl = SagittalController(FakePolicy(1), LIP, cfg)
    for _ in range(100):
        out = ctl.step(0.0, 0.0, 0.0, T_LEFT, -50.0, None)
    assert out.ankle_offset_l_rad == pytest.approx(cfg.max_offset_rad)


def test_policy_on_estimate_and_goal_switch():
    pols = {"balance": FakePolicy(0), "forward": FakePolicy(1), "backward": FakePolicy(-1)}
    ctl = SagittalController(pols, LIP, goal="balance")
    assert ctl.step(1.0, 2.0, 3.0, T_RIGHT, None, 0.0).c == 0
    assert pols["balance"].calls == [(1.0, 2.0, 3.0, T_RIGHT)]
    ctl.set_goal("forward")
    assert ctl.step(1.0, 2.0, 3.0, T_RIGHT, None, 0.0).c == 1
    ctl.set_goal("backward")
    out = ctl.step(1.0, 2.0, 3.0, T_RIGHT, None, 0.0)
    assert out.c == -1 and out.goal == "backward"
    with pytest.raises(KeyError, match="balance"):
        ctl.set_goal("sideways")


def test_bad_inputs_never_nan():
    ctl = SagittalController(FakePolicy(1), LIP)
    out = ctl.step(math.nan, 0.0, 0.0, T_RIGHT, None, math.nan)
    assert out.c == 0 and out.a == 0 and out.p is None and out.degraded_reasons
    assert all(math.isfinite(v) for v in (out.ankle_offset_l_rad, out.ankle_offset_r_rad))


def test_the_2011_table_runs_through_the_same_path():
    from lipctl.params import RL_PATH as rl
    from lipctl.policy_file import load_policy

    if not rl.exists():
        pytest.skip("reference controller.rl not present")
    pols = {g: load_policy(rl, goal=g) for g in ("balance", "forward", "backward")}
    ctl = SagittalController(pols, LIP)
    seen = set()
    for goal in pols:
        ctl.set_goal(goal)
        for x in (-40.0, 0.0, 40.0):
            for xd in (-200.0, 0.0, 200.0):
                out = ctl.step(x, xd, 0.0, T_RIGHT, None, 0.0)
                seen.add(out.c)
    assert seen <= {-1, 0, 1} and len(seen) >= 2


def test_policy_time_is_rescaled_to_the_policy_period():
    from dataclasses import replace

    class Meta:
        period_ms = 480.0

    pol = FakePolicy(0)
    pol.meta = Meta()
    ctl = SagittalController(pol, replace(LIP, period_ms=400.0))
    ctl.step(0.0, 0.0, 0.0, 100.0, None, 0.0)
    assert pol.calls[-1][3] == pytest.approx(120.0)  # same phase (1/4 cycle)


def test_no_ankle_action_on_the_swing_foot_when_a_step_outlasts_its_window():
    """The eq-9 window of t names the left foot, but the gait still stands on the right (a long step): no action."""
    ctl = SagittalController(FakePolicy(1), LIP)  # always c = +1 (toe), d = 0
    t_left_window = 0.75 * ctl.lip.period_ms  # inside [T/2 + D/4, T - D/4)
    assert ctl.windows.support_foot(t_left_window) == "l"
    out = ctl.step(0.0, 0.0, 0.0, t_left_window, 0.0, 0.0, gait_support="r")
    assert out.support is None and out.a == 0
    assert out.ankle_offset_l_rad == 0.0 and out.ankle_offset_r_rad == 0.0
    out = ctl.step(0.0, 0.0, 0.0, t_left_window, 0.0, 0.0, gait_support="l")
    assert out.support == "l" and out.a != 0


def test_a_lipctl_policy_gives_what_any_policy_like_gives():
    """The compiled path (a lipctl Policy's table looked up and the ankle action in one kernel) decides exactly what
    the generic path does for the same table behind a plain action() method."""
    import numpy as np

    from lipctl.policy import shipped_policy

    class Plain:  # the same table, seen only through action()
        def __init__(self, pol):
            self.pol, self.meta = pol, pol.meta

        def action(self, *state):
            return self.pol.action(*state)

    pol = shipped_policy("nao_like", "forward")
    fast, slow = SagittalController(pol, LIP), SagittalController(Plain(pol), LIP)
    assert fast._kernel_table is not None and slow._kernel_table is None
    rng = np.random.default_rng(3)
    for _ in range(2000):
        x, xd, w, t = rng.uniform(-60, 60), rng.uniform(-300, 300), rng.uniform(-40, 40), rng.uniform(0, 480)
        cops = [None if rng.random() < 0.1 else rng.uniform(-60, 60) for _ in "lr"]
        support = ("l", "r", None)[rng.integers(3)]
        assert fast.step(x, xd, w, t, *cops, gait_support=support) == slow.step(x, xd, w, t, *cops,
                                                                                   gait_support=support)


def test_the_loop_places_the_swing_foot_in_the_ground_frame_by_default_and_checks_the_frame():
    assert SWING_FRAME_DEFAULT == "ground" and SWING_FRAME_DEFAULT in ControlLoop.SWING_FRAMES
    with pytest.raises(ValueError, match="swing_frame"):
        ControlLoop(None, None, None, None, swing_frame="hip")
