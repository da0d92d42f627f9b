"""Closed-loop runs of a policy table in the LIP (numba), e.g. the impulse-recovery experiment of section IV.

Impulse trial: start upright (x = 0, w = 0) at a uniformly random phase t (whole ms in [0, T), or in the phases an
identified LIP's walk visits: lipctl.lip.start_phases_ms) and add
delta-x-dot = +-dv (random sign) at once; the policy then acts greedily at 100 Hz for `duration_ms`. A trial
survives when x, x-dot and w stay within Table I's ranges (|x|, |w| <= 50 mm, |x-dot| <= 300 mm/s) at every
learner step, whatever the policy's own grid (the 2011 table's x-dot grid ends at 250 mm/s; off its grid it
returns 0, as its loader did).

Tables are looked up with `lipctl.policy.lookup`, `Policy.action`'s compiled rule (nearest grid value, t wraps at
T, clip or zero off the grid).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from lipctl.lip import advance, lip_array, start_phases_ms
from lipctl.mdp import TABLE_I_GRID, RewardSpec, out_of_range, reward
from lipctl.params import LipParams
from lipctl.policy import Policy, d_window_ms, lookup


@njit
def _survive_kernel(c_flat, d_flat, pgrid, zero_outside, d_window, has_policy, lip, ankle_only, starts, n_steps,
                    range_grid, balance_spec, out_steps, out_settle):
    period = lip[2]
    for i in range(starts.shape[0]):
        x, xd, w, t = starts[i, 0], starts[i, 1], starts[i, 2], starts[i, 3]
        if ankle_only:
            w = x
        k = 0
        out_settle[i] = -1
        while k < n_steps:
            if has_policy:
                c, d = lookup(c_flat, d_flat, pgrid, zero_outside, period, d_window, x, xd, w, t)
            else:
                c, d = 0, 0
            x, xd, w, t = advance(x, xd, w, t, c, d, lip, ankle_only)
            if out_of_range(x, xd, w, range_grid):
                break
            k += 1
            if out_settle[i] < 0:
                r, _ = reward(x, xd, w, t, 0, 0, range_grid, balance_spec)
                if r > 0.0:
                    out_settle[i] = k
        out_steps[i] = k


def impulse_starts(dv_mm_s: float, n: int, rng: np.random.Generator, params: LipParams) -> np.ndarray:
    """(n, 4) start states (x, x-dot, w, t): upright, +-dv, a random whole-ms phase the walk visits
    (lipctl.lip.start_phases_ms: [0, T) in the paper's LIP)."""
    sign = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    t = start_phases_ms(rng.random(n), params)
    return np.column_stack([np.zeros(n), sign * dv_mm_s, np.zeros(n), t])


def _check_period(policy: Policy, params: LipParams) -> None:
    if policy.meta.period_ms != params.period_ms:
        raise ValueError(f"policy period {policy.meta.period_ms} ms != LIP period {params.period_ms} ms")


def survival_steps(policy: Policy | None, params: LipParams, starts: np.ndarray, duration_ms: float = 3000.0,
                   settle: bool = False):
    """Learner steps survived (== duration / 10 ms when the trial survives) from each start state.

    policy None = no control (c = 0, d = 0, ankle-only); otherwise the policy's own mode.
    settle=True also returns, per trial, the first learner step at which x, x-dot and w are all "close to 0"
    (the balance goal's bins, lipctl.mdp; w = x in ankle-only mode), or -1 if never."""
    ankle_only = True if policy is None else policy.ankle_only
    n_steps = params.actions_in(duration_ms)
    out = np.zeros(len(starts), dtype=np.int64)
    out_settle = np.zeros(len(starts), dtype=np.int64)
    if policy is None:
        c = d = np.zeros(1, dtype=np.int8)
        pgrid = TABLE_I_GRID.as_array()
        zero, has, window = False, False, d_window_ms(None)
    else:
        c, d, pgrid, zero, _, window = policy.kernel_table
        has = True
        _check_period(policy, params)
    _survive_kernel(c, d, pgrid, zero, window, has, lip_array(params), bool(ankle_only),
                    np.ascontiguousarray(starts, dtype=float), n_steps, TABLE_I_GRID.as_array(),
                    RewardSpec.for_goal("balance").as_array(), out, out_settle)
    return (out, out_settle) if settle else out


def impulse_table(policies: dict[str, Policy | None], params: LipParams, pushes_mm_s: tuple[float, ...], n: int,
                  rng_for: Callable[[int], np.random.Generator], duration_ms: float = 3000.0) -> dict:
    """Per controller (name -> policy, None = no control) and push dv: the survival fraction over n impulse trials
    of duration_ms (see the module docstring), the median settle time (ms) of the survivors that settle, and the
    median settle time over all n trials with a fall or a trial that never settles counted as never settled (the
    same trials for every controller, whereas two controllers' survivors can be different, easier or harder, sets).
    rng_for(j) draws the start states of the j-th push; every controller gets the same ones.
    Returns {name: {dv: {"survival", "median_settle_ms" (None: none settled), "median_settle_all_ms" (None: at
    least half never settle), "settled", "n"}}}."""
    out: dict = {name: {} for name in policies}
    full = params.actions_in(duration_ms)
    for j, dv in enumerate(pushes_mm_s):
        starts = impulse_starts(dv, n, rng_for(j), params)
        for name, pol in policies.items():
            steps, settle = survival_steps(pol, params, starts, duration_ms, settle=True)
            ok = steps >= full
            st = settle[ok & (settle >= 0)] * params.action_dt_ms
            every = np.where(ok & (settle >= 0), settle * params.action_dt_ms, np.inf)
            med_all = float(np.median(every))
            out[name][dv] = {"survival": float(ok.mean()), "median_settle_ms": float(np.median(st)) if len(st)
                             else None, "median_settle_all_ms": med_all if np.isfinite(med_all) else None,
                             "settled": int(len(st)), "n": int(n)}
    return out


def walk_speed(policy: Policy, params: LipParams, n: int, rng: np.random.Generator, duration_ms: float = 3000.0,
               skip_ms: float = 1000.0) -> tuple[float, float, float]:
    """Run `policy` greedily from rest (x = x-dot = w = 0, random whole-ms phase as impulse_starts) for duration_ms.

    Returns (fraction of the n runs that stay in Table I's range, mean and standard deviation over the surviving
    runs of their mean x-dot in mm/s after skip_ms)."""
    _check_period(policy, params)
    lip = lip_array(params)
    n_steps, n_skip = params.actions_in(duration_ms), params.actions_in(skip_ms)
    g = TABLE_I_GRID.as_array()
    speeds = []
    for t0 in start_phases_ms(rng.random(n), params):
        x, xd, w, t = 0.0, 0.0, 0.0, float(t0)
        total, alive = 0.0, True
        for k in range(n_steps):
            c, d = policy.action(x, xd, w, t)
            x, xd, w, t = advance(x, xd, w, t, c, d, lip, policy.ankle_only)
            if out_of_range(x, xd, w, g):
                alive = False
                break
            if k >= n_skip:
                total += xd
        if alive:
            speeds.append(total / (n_steps - n_skip))
    if not speeds:
        return 0.0, float("nan"), float("nan")
    return len(speeds) / n, float(np.mean(speeds)), float(np.std(speeds))
