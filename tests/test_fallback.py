"""lipctl.fallback: which states an ankle + foot table's own LIP falls from, and the mirror's d the controller uses
there instead of the table's (issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

from lipctl.evaluate import survival_steps
from lipctl.fallback import FALLBACK_HORIZON_MS, MirrorFallback, mirror_d
from lipctl.lip import time_in_step_ms
from lipctl.params import W_RATIO
from lipctl.policy import shipped_policy
from sim3d.control.controller import ControllerConfig, SagittalController


def test_mirror_d_heads_for_x_over_the_ratio():
    assert mirror_d(30.0, 0.0, 1.5, 5.0) == 1  # the mirror is at +20 mm, w at 0: forward
    assert mirror_d(-30.0, 0.0, 1.5, 5.0) == -1
    assert mirror_d(30.0, 19.0, 1.5, 5.0) == 0  # within half a step of it
    assert mirror_d(30.0, 40.0, 1.5, 5.0) == -1


@pytest.fixture(scope="module")
def foot_table():
    return shipped_policy("cycloid_like", "balance", ankle_only=False, lip="identified")


def _states(fb, n, rng):
    lip = fb.lip
    return np.column_stack([rng.uniform(-50, 50, n), rng.uniform(-300, 300, n), rng.uniform(-50, 50, n),
                            rng.uniform(0, lip.period_ms, n)])


def test_falls_where_the_lip_evaluation_says_it_falls(foot_table):
    """lip_falls_within agrees, state by state, with lipctl.evaluate's greedy runs of the same table."""
    fb = MirrorFallback(foot_table)
    starts = _states(fb, 400, np.random.default_rng(0))
    steps = survival_steps(foot_table, fb.lip, starts, FALLBACK_HORIZON_MS)
    falls = steps < fb.lip.actions_in(FALLBACK_HORIZON_MS)
    for (x, xd, w, t), fell in zip(starts, falls, strict=True):
        fb.d(x, xd, w, t, 0)
        assert fb.last_replaced == fell
    assert 0.05 < falls.mean() < 0.95  # both kinds of state are in the sample


def test_the_table_d_where_the_lip_survives_the_mirror_where_it_falls(foot_table):
    fb = MirrorFallback(foot_table)
    lip = fb.lip
    assert fb.d(0.0, 0.0, 0.0, 100.0, -1) == -1  # at rest the LIP survives: the table's own d
    assert not fb.last_replaced
    lo, hi = lip.d_window_ms
    in_air, on_floor = 0.5 * (lo + hi), 0.5 * (hi + lip.exchange_time_ms)
    assert time_in_step_ms(on_floor, 0.5 * lip.period_ms) >= hi
    # beyond Table I's x-dot: fallen already; the mirror of x = 40 mm is ahead of w = 0
    assert fb.d(40.0, 400.0, 0.0, in_air, -1) == 1
    assert fb.last_replaced
    assert fb.d(40.0, 400.0, 0.0, on_floor, -1) == 0  # the foot is on the floor: no d at all
    assert fb.d(-40.0, -400.0, 0.0, in_air, 1) == -1


def test_only_foot_tables_of_a_known_lip_get_one(foot_table):
    ankle = shipped_policy("cycloid_like", "balance", ankle_only=True, lip="identified")
    with pytest.raises(ValueError, match="ankle-only"):
        MirrorFallback(ankle)
    lip = foot_table.meta.lip_params
    on = SagittalController(foot_table, lip, ControllerConfig(foot_placement=True))
    off = SagittalController(foot_table, lip, ControllerConfig(foot_placement=True, mirror_fallback=False))
    t = 0.5 * sum(lip.d_window_ms)
    out_on, out_off = (c.step(40.0, 400.0, 0.0, t, 0.0, None, gait_support="l") for c in (on, off))
    assert on.fallback_active and not off.fallback_active
    assert out_on.c == out_off.c  # the pivot stays the table's
    assert out_on.d == 1
    assert not SagittalController(ankle, lip, ControllerConfig()).fallback_active


def test_a_falling_state_inside_the_range_gets_the_mirror_and_outside_it_counts_as_fallen(foot_table):
    fb = MirrorFallback(foot_table)
    lip = fb.lip
    lo, hi = lip.d_window_ms
    rng = np.random.default_rng(1)
    starts = _states(fb, 2000, rng)
    starts[:, 3] = rng.uniform(lo, hi, len(starts))  # in the first step's d window
    steps = survival_steps(foot_table, lip, starts, FALLBACK_HORIZON_MS)
    x, xd, w, t = starts[np.argmax(steps < lip.actions_in(FALLBACK_HORIZON_MS))]
    got = fb.d(x, xd, w, t, 0)
    assert fb.last_replaced and got == mirror_d(x, w, lip.ankle_w_ratio, lip.swing_step_mm)
    fb.d(0.0, 301.0, 0.0, t, 0)  # just off Table I's x-dot range: the table was never trained there
    assert fb.last_replaced


def test_the_robots_fallback_heads_for_the_gaits_own_mirror_not_the_lips_touch_down_ratio(foot_table):
    """On the robot the fallback stands in for the ankle-only mode, which commands w = x / 1.2 (section V-B); the
    identified LIP's ankle_w_ratio (3.69 here) is where that command ends at touch-down, not a command."""
    lip = foot_table.meta.lip_params
    assert lip.ankle_w_ratio > 3.0
    t = 0.5 * sum(lip.d_window_ms)  # in the air
    own = MirrorFallback(foot_table)
    robot = MirrorFallback(foot_table, mirror_ratio=W_RATIO)
    # x = -48 mm after a backward push, the swing foot 20 mm behind the CoM: the LIP's mirror (-13 mm) is ahead of
    # it, the gait's (-40 mm) behind it
    assert own.d(-48.0, -400.0, -20.0, t, 0) == 1 and own.last_replaced
    assert robot.d(-48.0, -400.0, -20.0, t, 0) == -1 and robot.last_replaced
    ctl = SagittalController(foot_table, lip, ControllerConfig(foot_placement=True))
    assert ctl.config.fallback_mirror_ratio == W_RATIO == 1.2
    assert ctl.step(-48.0, -400.0, -20.0, t, 0.0, None, gait_support="l").d == -1
    with pytest.raises(ValueError, match="mirror_ratio must be positive"):
        MirrorFallback(foot_table, mirror_ratio=0.0)
    with pytest.raises(ValueError, match="fallback_mirror_ratio must be positive"):
        ControllerConfig(fallback_mirror_ratio=float("nan"))


def test_a_paper_lip_table_mirrors_w_equals_x_at_any_phase():
    paper = shipped_policy("nao_like", "balance", ankle_only=False, lip="paper")
    fb = MirrorFallback(paper)
    assert fb.lip.ankle_w_ratio == 1.0 and fb.lip.swing_window_ms is None
    for t in (5.0, 235.0, 470.0):  # the paper's foot is in the air the whole step
        assert fb.d(40.0, 400.0, 10.0, t, 0) == 1  # toward w = x = 40 mm
        assert fb.d(40.0, 400.0, 60.0, t, 0) == -1


def test_the_walker_passes_the_choice_on():
    from sim3d.scenario import ControllerChoice, make_walker
    from sim3d.step_obstacle import StepObstacle

    for name, mirror in (("on+foot", True), ("on+rawfoot", False)):
        walker = make_walker(StepObstacle(height_mm=0.0, duration_s=0.1), "cycloid_like", ControllerChoice.parse(name))
        assert walker.controller.config.mirror_fallback is mirror
        assert (walker.controller._fallback is not None) is mirror


def test_an_episode_reports_how_often_the_mirror_acted():
    """After a hard push (1.5 N s forward, the Cycloid-like's foot tables) the fallback acts, and says so; an
    ankle-only episode has no such field."""
    from sim3d.push import PushForward
    from sim3d.scenario import ControllerChoice, run_episode

    def run(name):
        return run_episode(PushForward(impulse_ns=1.5, duration_s=3), "cycloid_like", ControllerChoice.parse(name),
                           seed=50014)

    foot = run("on+foot")
    assert foot.mirror_fallback_ticks > 0 and foot.to_dict()["mirror_fallback_ticks"] == foot.mirror_fallback_ticks
    assert "mirror_fallback_ticks" not in run("on").to_dict()
    assert run("on+rawfoot").mirror_fallback_ticks is None
