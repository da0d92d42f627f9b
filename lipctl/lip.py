"""The paper's LIP simulator, eqs 1-7 (section II). Units: mm, mm/s, mm/s^2, ms.

`pendulum_accel_mm_s2` (eq 3) is the exact scalar reference the tests check the simulator against; `advance`
(numba) is one learner step of eqs 1-7 with support exchange, `step` its Python wrapper on a `LipState`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lipctl.params import G_MM_S2, LipParams


def pendulum_accel_mm_s2(x_mm: float, p_mm: float, h_mm: float, g_mm_s2: float = G_MM_S2) -> float:
    """Eq 3: x'' = g sin(theta) cos(theta) with theta = atan((x - p) / h).

    x_mm: CoM relative to the support-foot centre; p_mm: pivot (CoP) relative to the same centre;
    h_mm: constant CoM height. Returns the horizontal CoM acceleration in mm/s^2.
    """
    theta = math.atan((x_mm - p_mm) / h_mm)
    return g_mm_s2 * math.sin(theta) * math.cos(theta)


# ---- the full simulator: eqs 1-7 ----
#
# One learner action (c, d) is held for `physics_steps_per_action` physics steps of `physics_dt_ms`:
#   - eq 4 first: w <- w + d * swing_step_mm (once per action: d is the learner's "step change" in w);
#   - then per physics step k: eq 3 with the pivot p = c * foot/2 (heel -1, centre 0, toe +1, relative to the
#     support-foot centre), eqs 1-2 (x, x-dot), eq 5 (t <- t + dt);
#   - ankle-only mode: w <- x after every physics step (the swing foot mirrors the support foot, section IV);
#   - support exchange when t passes T/2 or T (eqs 6-7, applied simultaneously with the pre-exchange values):
#     x <- -w, w <- -x; x-dot is unchanged; t wraps: t >= T -> t - T.
# Eq 3 is evaluated as g*sin(theta)*cos(theta) = g*u*h/(h^2 + u^2) with u = x - p (tan(theta) = u/h): the same
# number without three transcendental calls (tests check it against `pendulum_accel_mm_s2`).


def lip_array(params: LipParams) -> np.ndarray:
    """LipParams as the float64 vector the numba kernels take:
    [h_mm, foot_mm, period_ms, physics_dt_ms, physics_steps_per_action, swing_step_mm, g_mm_s2]."""
    return np.array([params.h_mm, params.foot_mm, params.period_ms, params.physics_dt_ms,
                     float(params.physics_steps_per_action), params.swing_step_mm, params.g_mm_s2])


@njit
def advance(x, xd, w, t, c, d, lip, ankle_only):
    """One learner step (10 physics steps at the defaults) from (x mm, x-dot mm/s, w mm, t ms) with action (c, d).

    lip: `lip_array(params)`. Returns the new (x, x-dot, w, t)."""
    h = lip[0]
    p = c * 0.5 * lip[1]
    period = lip[2]
    half = 0.5 * period
    dt_ms = lip[3]
    dt_s = dt_ms * 1e-3
    n = int(lip[4])
    g = lip[6]
    if ankle_only:
        w = x
    else:
        w = w + d * lip[5]  # eq 4
    for _ in range(n):
        u = x - p
        acc = g * u * h / (h * h + u * u)  # eq 3
        x = x + xd * dt_s + 0.5 * acc * dt_s * dt_s  # eq 1
        xd = xd + acc * dt_s  # eq 2
        t_old = t
        t = t + dt_ms  # eq 5
        if ankle_only:
            w = x
        if (t_old < half and t >= half) or t >= period:  # support exchange, eqs 6-7
            x_pre = x
            x = -w
            w = -x_pre
            if t >= period:
                t = t - period
    return x, xd, w, t


@dataclass(frozen=True)
class LipState:
    """(x mm: CoM relative to the support-foot centre, x-dot mm/s, w mm: swing-foot centre relative to the CoM,
    t ms since the start of the walk cycle)."""

    x_mm: float
    xdot_mm_s: float
    w_mm: float
    t_ms: float


def step(state: LipState, c: int, d: int, params: LipParams, ankle_only: bool = False) -> LipState:
    """Python wrapper of `advance`: one learner step (see the comment block above)."""
    if c not in (-1, 0, 1) or d not in (-1, 0, 1):
        raise ValueError(f"actions must be in {{-1, 0, 1}}, got c={c}, d={d}")
    out = advance(float(state.x_mm), float(state.xdot_mm_s), float(state.w_mm), float(state.t_ms),
                  int(c), int(d), lip_array(params), bool(ankle_only))
    return LipState(*(float(v) for v in out))
