"""Statistics for falling-probability curves: binomial intervals, the height at P(fall) = 0.5, bootstrap.

Pure numpy/scipy; no simulation here. Heights are in mm (the paper's unit for step heights).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest


@dataclass(frozen=True)
class Rate:
    """Falls (or trials of any one outcome: sim3d.fall_curve counts climbed and stalled ones too) out of trials at
    one setting, with a 95 % Wilson score interval."""

    falls: int
    trials: int
    low: float
    high: float

    @property
    def p(self) -> float:
        return self.falls / self.trials if self.trials else float("nan")


def wilson(falls: int, trials: int, confidence: float = 0.95) -> Rate:
    """P(fall), or of any outcome counted in `falls`, with its Wilson score interval (scipy's binomtest)."""
    if trials <= 0:
        return Rate(falls, trials, float("nan"), float("nan"))
    ci = binomtest(int(falls), int(trials)).proportion_ci(confidence_level=confidence, method="wilson")
    return Rate(int(falls), int(trials), float(ci.low), float(ci.high))


def _sorted_rates(heights_mm: np.ndarray, falls: np.ndarray, trials: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(heights, observed P(fall)) sorted by height, heights without trials left out."""
    order = np.argsort(heights_mm)
    h = np.asarray(heights_mm, dtype=float)[order]
    n = np.asarray(trials, dtype=float)[order]
    k = np.asarray(falls, dtype=float)[order]
    keep = n > 0
    return h[keep], k[keep] / n[keep]


def _first_crossing(p: np.ndarray) -> int | None:
    """The index of the first rate >= 0.5 (None: none reaches it)."""
    above = np.nonzero(p >= 0.5)[0]
    return int(above[0]) if above.size else None


def height_at_half(heights_mm: np.ndarray, falls: np.ndarray, trials: np.ndarray) -> float:
    """The lowest height at which the observed P(fall) reaches 0.5: linear interpolation at its first upward
    crossing of 0.5 (heights sorted; heights without trials skipped).

    Returns -inf if P(fall) >= 0.5 already at the lowest height, +inf if it stays below 0.5 everywhere (censored:
    no crossing in the swept range). Sampling wiggles near 0.5 move the first crossing; the bootstrap interval
    (`bootstrap_height_at_half`) shows by how much.

    (An isotonic fit was used first; it was dropped because the testbed's curves are not monotone - P(fall) falls
    again once the step is higher than the foot lift - and pooling the falling tail hides a crossing altogether:
    in the README's Fig. 10 table, Cycloid-like with the controller falls 36/50 = 72 % at 4 mm, but the isotonic
    fit pools 4-20 mm into one level of 0.498 and so "never reaches 0.5".)
    """
    h, p = _sorted_rates(heights_mm, falls, trials)
    if h.size == 0:
        return float("nan")
    i = _first_crossing(p)
    if i is None:
        return float("inf")
    if i == 0:
        return float("-inf")
    h0, h1, p0, p1 = h[i - 1], h[i], p[i - 1], p[i]
    return float(h0 + (0.5 - p0) * (h1 - h0) / (p1 - p0))


def crossing_bracket(heights_mm: np.ndarray, falls: np.ndarray, trials: np.ndarray) -> tuple[float, float]:
    """The two swept heights between which `height_at_half`'s first crossing lies (mm): all the data say about
    it, since the interpolation between them is an assumption. (-inf, lowest) when P(fall) >= 0.5 at the lowest
    height, (highest, +inf) when it never reaches 0.5, (nan, nan) with no trials."""
    h, p = _sorted_rates(heights_mm, falls, trials)
    if h.size == 0:
        return float("nan"), float("nan")
    i = _first_crossing(p)
    if i is None:
        return float(h[-1]), float("inf")
    return (float("-inf"), float(h[0])) if i == 0 else (float(h[i - 1]), float(h[i]))


def bootstrap_height_at_half(
    heights_mm: np.ndarray,
    falls: np.ndarray,
    trials: np.ndarray,
    rng: np.random.Generator,
    n_boot: int = 2000,
    confidence: float = 0.95,
) -> tuple[float, float, float]:
    """(estimate, low, high) of `height_at_half` with a parametric bootstrap percentile interval.

    Each replicate redraws the falls at every height from Binomial(trials, observed rate). Censored replicates
    (+-inf) take part in the percentiles, so an interval may be open-ended (inf) - report it as such. The interval
    covers the rates' sampling noise only, not the straight line assumed between swept heights: a height swept
    at 0/n or n/n never varies, so with a coarse grid it can be much narrower than `crossing_bracket`.
    """
    heights_mm, falls, trials = (np.asarray(a) for a in (heights_mm, falls, trials))
    est = height_at_half(heights_mm, falls, trials)
    rates = np.where(trials > 0, falls / np.maximum(trials, 1), 0.0)
    reps = np.empty(n_boot)
    for b in range(n_boot):
        reps[b] = height_at_half(heights_mm, rng.binomial(trials, rates), trials)
    alpha = (1.0 - confidence) / 2
    low, high = np.quantile(reps, [alpha, 1 - alpha], method="inverted_cdf")
    return est, float(low), float(high)


def gain_percent(h50_with_mm: float, h50_without_mm: float) -> float:
    """Relative increase of the P(fall) = 0.5 height with the controller, in % (the paper reports +72 %).

    Censored, when the crossing without control lies inside the range (finite, > 0): +inf if the controller's curve
    never reaches 0.5 (a gain beyond what the range measures), -inf if it is at 0.5 already at the lowest height (a
    loss at least that large). Undefined (NaN) when the crossing without control is outside the range or <= 0."""
    if not np.isfinite(h50_without_mm) or h50_without_mm <= 0 or np.isnan(h50_with_mm):
        return float("nan")
    if np.isinf(h50_with_mm):
        return float(h50_with_mm)
    return 100.0 * (h50_with_mm / h50_without_mm - 1.0)
