"""sim3d.experiments.stats: Wilson intervals, the P(fall) = 0.5 height, its bootstrap."""

import numpy as np
import pytest

from sim3d.experiments import stats


def test_wilson_matches_closed_form():
    r = stats.wilson(7, 20)
    z = 1.959963984540054
    p, n = 7 / 20, 20
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert r.p == pytest.approx(0.35)
    assert (r.low, r.high) == pytest.approx((centre - half, centre + half), abs=1e-12)


def test_wilson_extremes_stay_in_unit_interval():
    assert stats.wilson(0, 10).low == 0.0
    assert stats.wilson(10, 10).high == pytest.approx(1.0)


def test_height_at_half_interpolates_and_censors():
    h = np.array([0, 2, 4, 6])
    n = np.array([10, 10, 10, 10])
    assert stats.height_at_half(h, np.array([0, 2, 8, 10]), n) == pytest.approx(2 + (0.5 - 0.2) / 0.6 * 2)
    assert stats.height_at_half(h, np.array([0, 0, 1, 2]), n) == np.inf
    assert stats.height_at_half(h, np.array([6, 8, 9, 10]), n) == -np.inf


def test_height_at_half_takes_the_first_crossing_of_a_non_monotone_curve():
    # Rising above 0.5 at 4 mm, then falling again at the high steps (as once the step exceeds the foot lift):
    # the first crossing (between 2 and 4 mm) counts; later crossings do not move it.
    h = np.array([0, 2, 4, 6, 8, 10])
    falls = np.array([0, 2, 6, 9, 3, 0])
    assert stats.height_at_half(h, falls, np.full(6, 10)) == pytest.approx(2 + (0.5 - 0.2) / 0.4 * 2)


def test_bootstrap_interval_contains_estimate_and_shrinks_with_trials():
    h = np.arange(0, 21, 2)
    p = 1 / (1 + np.exp(-(h - 10) / 2))
    rng = np.random.default_rng(1)
    widths = []
    for n in (20, 500):
        trials = np.full(h.size, n)
        falls = np.round(p * n).astype(int)
        est, lo, hi = stats.bootstrap_height_at_half(h, falls, trials, rng, n_boot=400)
        assert lo <= est <= hi
        assert est == pytest.approx(10, abs=0.6)
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 2


def test_gain_percent_and_its_censored_values():
    assert stats.gain_percent(17.2, 10.0) == pytest.approx(72.0)
    # the controller's curve outside the range while no control crosses inside it: censored, in the right direction
    assert stats.gain_percent(np.inf, 10.0) == np.inf and stats.gain_percent(-np.inf, 10.0) == -np.inf
    for off in (np.inf, -np.inf, 0.0, np.nan):  # no control's own crossing outside the range: undefined
        assert np.isnan(stats.gain_percent(17.2, off))


def test_crossing_bracket_is_the_two_swept_heights_around_the_first_crossing():
    h, n = np.array([0.0, 2.0, 4.0, 6.0]), np.full(4, 50)
    assert stats.crossing_bracket(h, np.array([0, 43, 49, 50]), n) == (0.0, 2.0)  # a curve like the Nao-like's
    assert stats.crossing_bracket(h, np.array([0, 22, 46, 47]), n) == (2.0, 4.0)
    assert stats.crossing_bracket(h, np.array([30, 40, 45, 50]), n) == (-np.inf, 0.0)
    assert stats.crossing_bracket(h, np.array([0, 1, 2, 3]), n) == (6.0, np.inf)
    a, b = stats.crossing_bracket(h, np.array([0, 43, 49, 50]), n)
    assert a <= stats.height_at_half(h, np.array([0, 43, 49, 50]), n) <= b
