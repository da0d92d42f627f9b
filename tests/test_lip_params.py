"""The identified LIP's parameters (issue 21): early exchange, swing window, asymmetric pivots, the ankle-only w
ratio; and that the defaults still give the paper's LIP bit for bit (against numbers recorded before the change)."""

import hashlib
import math
from dataclasses import replace

import numpy as np
import pytest

from lipctl.evaluate import impulse_table, walk_speed
from lipctl.lip import LipState, advance, lip_array, pendulum_accel_mm_s2, start_phase_ms, start_phases_ms, step
from lipctl.mdp import RewardSpec
from lipctl.params import LipParams, robot_preset
from lipctl.policy import shipped_policy
from lipctl.qlearning import train


def _h(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


# recorded with the code before issue 21's LIP fields (commit e8bb640), by the loops below
ADVANCE_BEFORE = {
    ("nao_like", None, True): "9bd611a8ba872572", ("nao_like", None, False): "bc05137dd228a387",
    ("nao_like", 40.0, True): "114bee030834a2b9", ("nao_like", 40.0, False): "2ebd748bc716f8c2",
    ("cycloid_like", None, True): "be400a6926237bdf", ("cycloid_like", None, False): "e71d7e21b458f7c6",
    ("cycloid_like", 40.0, True): "407125fbc73abb4b", ("cycloid_like", 40.0, False): "922f518b02276214",
}
TRAIN_BEFORE = {  # nao_like, 3000 trials, seed 7: (Q hash, learner steps)
    ("balance", True): ("540383e60bea2a23", 168261), ("balance", False): ("47766b19e292df3b", 82663),
    ("forward", True): ("64ea9090df032e9b", 168442), ("forward", False): ("9c6fc4172000d885", 82902),
}
IMPULSE_BEFORE = "ea1c23910e8bae40"
# the shipped 8,000,000-trial nao_like forward foot table (commit d57c696; the 1,000,000-trial one: 82.34 mm/s)
WALK_BEFORE = (1.0, 75.70595054276843, 3.686365675003864)


def test_default_params_advance_as_before():
    rng = np.random.default_rng(123)  # one stream over the cases, in this order
    for robot in ("nao_like", "cycloid_like"):
        for foot in (None, 40.0):
            p = robot_preset(robot) if foot is None else robot_preset(robot).with_foot(foot)
            lip = lip_array(p)
            for ankle in (True, False):
                x, xd, w, t = 3.0, 40.0, -7.0, 205.0
                traj = []
                for _ in range(300):
                    c, d = int(rng.integers(-1, 2)), int(rng.integers(-1, 2))
                    x, xd, w, t = advance(x, xd, w, t, c, d, lip, ankle)
                    traj.append((x, xd, w, t))
                assert _h(np.array(traj)) == ADVANCE_BEFORE[(robot, foot, ankle)], (robot, foot, ankle)


@pytest.mark.parametrize(("goal", "ankle_only"), list(TRAIN_BEFORE))
def test_default_params_train_as_before(goal, ankle_only):
    r = train(robot_preset("nao_like"), RewardSpec.for_goal(goal), ankle_only, 3000, 7)
    assert (_h(r.q), r.total_steps) == TRAIN_BEFORE[(goal, ankle_only)]


def test_default_params_evaluate_as_before():
    p = robot_preset("nao_like")
    pols = {"a": shipped_policy("nao_like", "balance", True), "f": shipped_policy("nao_like", "balance", False),
            "none": None}
    tab = impulse_table(pols, p, (100.0, 250.0), 200, lambda j: np.random.default_rng(50 + j))
    got = np.array([[tab[n][dv]["survival"], tab[n][dv]["settled"]] for n in tab for dv in tab[n]])
    assert _h(got) == IMPULSE_BEFORE
    assert walk_speed(shipped_policy("nao_like", "forward", False), p, 20, np.random.default_rng(3)) == WALK_BEFORE


def test_identified_fields_at_the_paper_values_change_nothing():
    paper = robot_preset("nao_like")
    same = LipParams(h_mm=300.0, foot_mm=120.0, pivots_given_mm=(-60.0, 0.0, 60.0), exchange_ms=240.0,
                     swing_window_ms=(0.0, 240.0), ankle_w_ratio=1.0)
    rng = np.random.default_rng(5)
    for ankle in (True, False):
        a = b = (4.0, -30.0, 6.0, 100.0)
        for _ in range(500):
            c, d = int(rng.integers(-1, 2)), int(rng.integers(-1, 2))
            a = advance(*a, c, d, lip_array(paper), ankle)
            b = advance(*b, c, d, lip_array(same), ankle)
            assert a == b


def one_ms(**kw) -> LipParams:
    return LipParams(**{"h_mm": 300.0, "foot_mm": 120.0, "physics_steps_per_action": 1, **kw})


def test_exchange_at_205_ms_then_t_jumps_to_the_next_step():
    p = one_ms(exchange_ms=205.0)
    s = step(LipState(10.0, 0.0, -20.0, 203.0), 0, 0, p)  # 203 -> 204: no exchange yet
    assert s.w_mm == -20.0 and s.x_mm > 10.0 and s.t_ms == 204.0
    s = step(s, 0, 0, p)  # 204 -> 205: exchange
    assert s.x_mm == 20.0 and s.w_mm < -10.0
    assert s.t_ms == 240.0  # the left foot's step starts (T/2)
    s = LipState(-5.0, 0.0, 30.0, 444.0)  # second step: exchange at T/2 + 205 = 445, t wraps to 0
    s = step(s, 0, 0, p)
    assert (s.x_mm, s.t_ms) == (-30.0, 0.0)
    # the paper's LIP would carry on to T/2
    assert step(LipState(10.0, 0.0, -20.0, 204.0), 0, 0, one_ms()).w_mm == -20.0


def test_exchange_period_of_an_identified_lip_over_many_steps():
    p = LipParams(h_mm=300.0, foot_mm=120.0, exchange_ms=205.0, period_ms=483.0)
    lip = lip_array(p)
    x, xd, w, t = 0.0, 0.0, 0.0, 0.0
    exchanges = []
    for k in range(200):  # 2 s, mirror mode: x flips sign at every exchange
        x_old = x
        x, xd, w, t = advance(1.0 if k == 0 else x, xd, w, t, 0, 0, lip, True)
        if x_old != 0 and np.sign(x) != np.sign(x_old):
            exchanges.append(k)
    gaps = np.diff(exchanges) * 10  # ms of learner steps between exchanges
    assert set(gaps) <= {200, 210}  # 205 ms steps, seen at 10 ms resolution
    assert np.mean(gaps) == pytest.approx(205.0, abs=5.0)


def test_d_has_no_effect_outside_the_swing_window():
    p = LipParams(h_mm=300.0, foot_mm=120.0, swing_window_ms=(30.0, 200.0))
    lip = lip_array(p)
    for t0 in (0.0, 10.0, 200.0, 230.0, 240.0, 260.0, 440.0):  # foot on the floor at the action's start
        a = advance(5.0, 50.0, 8.0, t0, 0, 1, lip, False)
        b = advance(5.0, 50.0, 8.0, t0, 0, 0, lip, False)
        assert a == b, t0
    for t0 in (30.0, 100.0, 270.0, 430.0):  # in the air: w moves by d * 5 mm
        a = advance(5.0, 50.0, 8.0, t0, 0, 1, lip, False)
        b = advance(5.0, 50.0, 8.0, t0, 0, 0, lip, False)
        assert a[2] - b[2] == pytest.approx(5.0), t0
        assert a[:2] == b[:2]


def test_d_late_in_the_swing_has_no_effect_under_a_swing_delay():
    p = LipParams(h_mm=300.0, foot_mm=120.0, swing_window_ms=(30.0, 200.0), swing_delay_ms=40.0)
    assert p.d_window_ms == (30.0, 160.0)
    lip, no_delay = lip_array(p), lip_array(replace(p, swing_delay_ms=0.0))
    for t0 in (160.0, 190.0, 400.0, 430.0):  # in the air, but the foot lands before it follows
        assert advance(5.0, 50.0, 8.0, t0, 0, 1, lip, False) == advance(5.0, 50.0, 8.0, t0, 0, 0, lip, False), t0
        assert advance(5.0, 50.0, 8.0, t0, 0, 1, no_delay, False) != advance(5.0, 50.0, 8.0, t0, 0, 0, lip, False)
    for t0 in (30.0, 150.0, 270.0, 390.0):  # early enough: eq 4 as without the delay
        assert advance(5.0, 50.0, 8.0, t0, 0, 1, lip, False) == advance(5.0, 50.0, 8.0, t0, 0, 1, no_delay, False)
    for t0 in (0.0, 100.0, 170.0, 195.0, 300.0):  # ankle-only mode: the delay is about d, the mirror is kept
        assert advance(5.0, 50.0, 8.0, t0, 1, 0, lip, True) == advance(5.0, 50.0, 8.0, t0, 1, 0, no_delay, True)


def test_swing_foot_on_the_floor_keeps_its_place():
    p = LipParams(h_mm=300.0, foot_mm=120.0, swing_window_ms=(30.0, 200.0))
    lip = lip_array(p)
    for ankle in (True, False):
        x, xd, w, t = advance(5.0, 80.0, 8.0, 200.0, 1, 1, lip, ankle)  # 200 -> 210: on the floor
        assert x + w == pytest.approx(13.0, abs=1e-12) and x > 5.0
        x2, _, w2, _ = advance(5.0, 80.0, 8.0, 100.0, 1, 0, lip, False)  # in the air: w fixed to the CoM
        assert w2 == 8.0 and x2 > 5.0


def test_ankle_only_w_ratio_in_the_air():
    p = LipParams(h_mm=300.0, foot_mm=120.0, ankle_w_ratio=1.5, swing_window_ms=(20.0, 200.0))
    lip = lip_array(p)
    x, _, w, _ = advance(9.0, 30.0, 0.0, 50.0, 0, 0, lip, True)
    assert w == pytest.approx(x / 1.5, rel=1e-15)


def test_exchange_xdot_ratio_scales_xdot_at_the_exchange_only():
    p = one_ms(exchange_xdot_ratio=0.8)
    s = step(LipState(10.0, 100.0, -20.0, 200.0), 0, 0, p)  # no exchange: x-dot as the paper's LIP
    assert s.xdot_mm_s == step(LipState(10.0, 100.0, -20.0, 200.0), 0, 0, one_ms()).xdot_mm_s
    s = step(LipState(10.0, 100.0, -20.0, 239.0), 0, 0, p)  # 239 -> 240: exchange
    ref = step(LipState(10.0, 100.0, -20.0, 239.0), 0, 0, one_ms())
    assert s.xdot_mm_s == pytest.approx(0.8 * ref.xdot_mm_s, rel=1e-15) and s.x_mm == ref.x_mm


def test_asymmetric_pivots():
    p = one_ms(pivots_given_mm=(-40.0, 5.0, 30.0), foot_mm=70.0)
    assert p.pivot_mm == (-40.0, 5.0, 30.0) and p.pivot_span_mm == 70.0
    for c, piv in ((-1, -40.0), (0, 5.0), (1, 30.0)):
        s = step(LipState(10.0, 0.0, 0.0, 100.0), c, 0, p)
        assert s.xdot_mm_s == pytest.approx(pendulum_accel_mm_s2(10.0, piv, 300.0) * 1e-3, rel=1e-12)


def test_start_phases_skip_the_phases_the_walk_never_visits():
    p = LipParams(h_mm=300.0, foot_mm=120.0, exchange_ms=205.0, period_ms=483.0)
    u = np.random.default_rng(0).random(20000)
    t = start_phases_ms(u, p)
    half = 241.5
    assert not np.any((t >= 205.0) & (t < half)) and not np.any(t >= half + 205.0)
    assert t.min() == 0.0 and t.max() == half + 204.0
    assert np.array_equal(t, [start_phase_ms(v, lip_array(p)) for v in u[:200]] + list(t[200:]))
    paper = robot_preset("nao_like")
    assert np.array_equal(start_phases_ms(u, paper), np.floor(u * 480.0))


@pytest.mark.parametrize("kw", [
    {"exchange_ms": 0.0}, {"exchange_ms": 250.0}, {"swing_window_ms": (50.0, 20.0)},
    {"exchange_ms": 200.0, "swing_window_ms": (20.0, 210.0)}, {"pivots_given_mm": (10.0, 0.0, 30.0)},
    {"pivots_given_mm": (-60.0, 0.0, 50.0)},  # foot_mm 120 is not the span 110
    {"ankle_w_ratio": 0.0}, {"exchange_xdot_ratio": -0.5}, {"h_mm": -1.0}, {"period_ms": math.nan},
    {"swing_delay_ms": 20.0},  # no window to count back from
    {"swing_window_ms": (30.0, 200.0), "swing_delay_ms": 170.0},
    {"swing_window_ms": (30.0, 200.0), "swing_delay_ms": -1.0},
])
def test_bad_params_are_refused(kw):
    with pytest.raises(ValueError):
        LipParams(**{"h_mm": 300.0, "foot_mm": 120.0, **kw})


def test_dict_round_trip_and_with_foot():
    p = LipParams(h_mm=180.0, foot_mm=60.0, period_ms=483.4, pivots_given_mm=(-33.0, 0.0, 27.0), exchange_ms=210.0,
                  swing_window_ms=(24.0, 205.0), ankle_w_ratio=1.4, exchange_xdot_ratio=0.9, swing_delay_ms=30.0)
    assert LipParams.from_dict(p.to_dict()) == p
    assert not p.is_paper and robot_preset("nao_like").is_paper
    with pytest.raises(ValueError):
        p.with_foot(40.0)
    with pytest.raises(ValueError, match="unknown"):
        LipParams.from_dict({**p.to_dict(), "bogus_mm": 1.0})


def test_walk_reward_at_the_middle_of_an_identified_step():
    from lipctl.mdp import TABLE_I_GRID, reward_of

    paper = robot_preset("nao_like")
    for goal in ("balance", "forward", "backward"):
        assert np.array_equal(RewardSpec.for_lip(goal, paper).as_array(), RewardSpec.for_goal(goal).as_array())
    ident = LipParams(h_mm=180.0, foot_mm=120.0, period_ms=483.0, exchange_ms=210.0)
    spec = RewardSpec.for_lip("forward", ident)
    assert list(spec.as_array()[2:]) == [105.0, 241.5 + 105.0]
    # x = 0 and x-dot = 100 mm/s: the goal's reward in the bin of the step's middle (105 ms), not of T/4 (121 ms)
    assert reward_of(0.0, 100.0, 0.0, 105.0, 0, 0, TABLE_I_GRID, spec)[0] == 1000.0
    assert reward_of(0.0, 100.0, 0.0, 125.0, 0, 0, TABLE_I_GRID, spec)[0] == 0.0
    assert reward_of(0.0, 100.0, 0.0, 125.0, 0, 0, TABLE_I_GRID, RewardSpec.for_goal("forward", period_ms=483.0))[0] \
        == 1000.0
