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
#   - eq 4 first: w <- w + d * swing_step_mm (once per action: d is the learner's "step change" in w), if the swing
#     foot is in the air at the action's start and will still follow it before it lands (LipParams.d_window_ms:
#     lift-off to touch-down minus the swing delay; always, in the paper's LIP);
#   - then per physics step k: eq 3 with the pivot p = pivot_mm[c] (heel -1, centre 0, toe +1, relative to the
#     support-foot centre; the paper's -foot/2, 0, +foot/2 by default), eqs 1-2 (x, x-dot), eq 5 (t <- t + dt);
#   - ankle-only mode: w <- x / ankle_w_ratio (the paper: w <- x, the swing foot mirrors the support foot,
#     section IV) after every physics step that starts with the swing foot in the air; a step that starts with it
#     on the floor (outside LipParams.swing_window_ms, in either mode) keeps the foot's place: w <- w - (x' - x);
#   - support exchange when t passes the exchange time of a step (T/2 and T in the paper; E and T/2 + E for an
#     identified exchange E after each step's start): eqs 6-7, applied simultaneously with the pre-exchange
#     values, x <- -w, w <- -x; x-dot is unchanged (times exchange_xdot_ratio, 1 in the paper); t moves on to the
#     next step's start by the same amount (t <- t + T/2 - E, then wraps: t >= T -> t - T; with E = T/2 that is
#     the paper's t unchanged / t - T).
# Eq 3 is evaluated as g*sin(theta)*cos(theta) = g*u*h/(h^2 + u^2) with u = x - p (tan(theta) = u/h): the same
# number without three transcendental calls (tests check it against `pendulum_accel_mm_s2`).

# lip_array's slots (the numba kernels' view of LipParams)
(L_H, L_FOOT, L_PERIOD, L_DT, L_STEPS, L_SWING_STEP, L_G, L_HEEL, L_CENTRE, L_TOE, L_EXCHANGE, L_LIFT_OFF,
 L_TOUCH_DOWN, L_W_RATIO, L_XDOT_RATIO, L_D_END) = range(16)
N_LIP = L_D_END + 1


def lip_array(params: LipParams) -> np.ndarray:
    """LipParams as the float64 vector the numba kernels take (the L_* slots): [h_mm, foot_mm, period_ms,
    physics_dt_ms, physics_steps_per_action, swing_step_mm, g_mm_s2, heel, centre and toe pivots mm, exchange ms
    after a step's start, swing lift-off and touch-down ms after it (-inf, +inf: always in the air), ankle_w_ratio,
    exchange_xdot_ratio, the end of d's window (ms after a step's start; +inf: always)]."""
    lift_off, touch_down = params.swing_window_ms if params.swing_window_ms is not None else (-math.inf, math.inf)
    return np.array([params.h_mm, params.foot_mm, params.period_ms, params.physics_dt_ms,
                     float(params.physics_steps_per_action), params.swing_step_mm, params.g_mm_s2,
                     *params.pivot_mm, params.exchange_time_ms, float(lift_off), float(touch_down),
                     params.ankle_w_ratio, params.exchange_xdot_ratio, params.d_window_ms[1]])


@njit(error_model="numpy")
def time_in_step_ms(t, half_period):
    """Cycle time t (ms, in [0, T)) from the start of its step: steps start at t = 0 and T/2 = half_period."""
    return t if t < half_period else t - half_period


@njit(error_model="numpy")
def swing_in_air(t, lip):
    """Whether the swing foot is in the air at cycle time t (ms): lift-off <= t - step start < touch-down."""
    tp = time_in_step_ms(t, 0.5 * lip[L_PERIOD])
    return lip[L_LIFT_OFF] <= tp < lip[L_TOUCH_DOWN]


@njit(error_model="numpy")
def start_phase_ms(u, lip):
    """A trial's start time from a uniform u in [0, 1): a whole ms in the phases the walk visits, [0, E) and
    [T/2, T/2 + E) (E the exchange time); floor(u T) in the paper's LIP (E = T/2)."""
    ex = lip[L_EXCHANGE]
    t = math.floor(u * (2.0 * ex))
    if t >= ex:
        t = t + (0.5 * lip[L_PERIOD] - ex)
    return t


def start_phases_ms(u: np.ndarray, params: LipParams) -> np.ndarray:
    """`start_phase_ms` of an array of uniforms u in [0, 1) (numpy; the same numbers)."""
    ex = params.exchange_time_ms
    t = np.floor(np.asarray(u, dtype=float) * (2.0 * ex))
    return np.where(t >= ex, t + (0.5 * params.period_ms - ex), t)


@njit(error_model="numpy")
def advance(x, xd, w, t, c, d, lip, ankle_only):
    """One learner step (10 physics steps at the defaults) from (x mm, x-dot mm/s, w mm, t ms) with action (c, d).

    lip: `lip_array(params)`. Returns the new (x, x-dot, w, t)."""
    h = lip[L_H]
    p = lip[L_CENTRE + c]
    period = lip[L_PERIOD]
    half = 0.5 * period
    ex1 = lip[L_EXCHANGE]
    ex2 = half + ex1
    skip1 = half - ex1  # t's jump at an exchange (0 in the paper's LIP)
    skip2 = period - ex2
    lift_off = lip[L_LIFT_OFF]
    touch_down = lip[L_TOUCH_DOWN]
    dt_ms = lip[L_DT]
    dt_s = dt_ms * 1e-3
    n = int(lip[L_STEPS])
    g = lip[L_G]
    inv_ratio = 1.0 / lip[L_W_RATIO]
    xdot_ratio = lip[L_XDOT_RATIO]
    always_in_air = lift_off == -math.inf and touch_down == math.inf  # the paper's LIP: no phase test per step
    tp = time_in_step_ms(t, half)
    if always_in_air or lift_off <= tp < touch_down:
        if ankle_only:
            w = x * inv_ratio
        elif tp < lip[L_D_END]:  # the foot still follows before it lands (+inf in the paper's LIP)
            w = w + d * lip[L_SWING_STEP]  # eq 4
    for _ in range(n):
        u = x - p
        acc = g * u * h / (h * h + u * u)  # eq 3
        x_old = x
        x = x + xd * dt_s + 0.5 * acc * dt_s * dt_s  # eq 1
        xd = xd + acc * dt_s  # eq 2
        if always_in_air:
            if ankle_only:
                w = x * inv_ratio
        else:
            tp = time_in_step_ms(t, half)
            if lift_off <= tp < touch_down:
                if ankle_only:
                    w = x * inv_ratio
            else:  # the swing foot stands on the floor while the CoM moves on
                w = w - (x - x_old)
        t_old = t
        t = t + dt_ms  # eq 5
        if t_old < ex1 and t >= ex1:  # support exchange, eqs 6-7
            x_pre = x
            x = -w
            w = -x_pre
            xd = xd * xdot_ratio
            t = t + skip1
        elif t_old < ex2 and t >= ex2:
            x_pre = x
            x = -w
            w = -x_pre
            xd = xd * xdot_ratio
            t = t + skip2 - period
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
