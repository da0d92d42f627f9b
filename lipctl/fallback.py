"""Where an ankle + foot table knows nothing, and the swing-foot move the controller makes there instead.

A table is learnt in its LIP only up to Table I's range (|x|, |w| <= 50 mm, |x-dot| <= 300 mm/s): a trial that
leaves it ends with -1000. From a state the LIP cannot bring back, every action ends there, sooner or later, so
the table's d ranks ways of putting the end off (gamma 0.9 a tick), or the learner's noise, not a recovery. The
ankle-only mode does not depend on it: its swing foot follows the mirror w = x / ankle_w_ratio (section IV), which is
a catching step after a push. The ankle + foot tables have no such default, and after a push on the full-body
robot their d in those states can hold the swing foot behind the CoM (issue 21; docs/notebook.md, 2026-12-24).

`lip_falls_within` asks the table's own LIP whether the table's greedy trajectory from a state leaves Table I's
range within a horizon (a state already outside it, e.g. x-dot beyond 300 mm/s after a push, counts as fallen:
the table was never trained there); `MirrorFallback.d` then gives the d that moves w toward the ankle-only mirror
x / ratio, 5 mm a tick (eq 4's step), in place of the table's. The ratio is the LIP's own (its ankle_w_ratio) unless
the caller gives one: on the robot (sim3d.control.controller) the fallback stands in for the ankle-only mode, whose
gait commands the live w = x / 1.2 (section V-B); an identified LIP's ankle_w_ratio (3.69 on the Cycloid-like) is
where that command ends at the foot's real touch-down (sim3d.identify: MuJoCo's w against x there; the move along x
stops ~35 ms before it and the leg follows ~37 ms late, while the CoM goes on), so commanded as a live target it
would count that loss twice. Units: mm, mm/s, ms.
"""

from __future__ import annotations

import math

from numba import njit

from lipctl.lip import advance, lip_array
from lipctl.mdp import TABLE_I_GRID, out_of_range
from lipctl.policy import Policy, in_d_window, lookup

# how far ahead the LIP is asked (ms): two of its steps at the robots' ~200-240 ms. A scratch sweep of the
# Cycloid-like's forward pushes (2026-12-24) gave the same falls at 500, 1000 and 2000 ms
FALLBACK_HORIZON_MS = 1000.0


@njit(cache=True)
def lip_falls_within(c_flat, d_flat, pgrid, zero_outside, period, d_window, lip, range_grid, n_actions,
                     x, xd, w, t):  # noqa: ANN001, ANN201
    """Whether the ankle + foot table (Policy.kernel_table's first six entries) run greedily in the LIP `lip`
    (lip_array) from (x mm, x-dot mm/s, w mm, t ms) leaves range_grid's range (Table I's) within n_actions
    actions; a state already outside it counts as fallen."""
    if out_of_range(x, xd, w, range_grid):
        return True
    for _ in range(n_actions):
        c, d = lookup(c_flat, d_flat, pgrid, zero_outside, period, d_window, x, xd, w, t)
        x, xd, w, t = advance(x, xd, w, t, c, d, lip, False)
        if out_of_range(x, xd, w, range_grid):
            return True
    return False


@njit(cache=True)
def mirror_d(x, w, ankle_w_ratio, swing_step_mm):  # noqa: ANN001, ANN201
    """The d (-1, 0, +1) that moves w toward the mirror x / ankle_w_ratio: 0 within half a step of it."""
    gap = x / ankle_w_ratio - w
    if gap > 0.5 * swing_step_mm:
        return 1
    if gap < -0.5 * swing_step_mm:
        return -1
    return 0


class MirrorFallback:
    """For one ankle + foot table: its d, or the mirror's (w toward x / mirror_ratio; None: the table's LIP's
    ankle_w_ratio) where its own LIP falls within `horizon_ms` (module docstring). Only inside the table's d window
    (lipctl.policy.lookup's): outside it the foot is on the floor."""

    def __init__(self, policy: Policy, horizon_ms: float = FALLBACK_HORIZON_MS,
                 mirror_ratio: float | None = None) -> None:
        if policy.ankle_only:
            raise ValueError("an ankle-only table has no d: its swing foot already follows the mirror")
        lip = policy.meta.lip_params
        if lip is None:
            raise ValueError("the table does not say which LIP it was trained on (foot length unknown)")
        if not (math.isfinite(horizon_ms) and horizon_ms > 0):
            raise ValueError(f"horizon_ms must be positive, got {horizon_ms}")
        if mirror_ratio is not None and not (math.isfinite(mirror_ratio) and mirror_ratio > 0):
            raise ValueError(f"mirror_ratio must be positive, got {mirror_ratio}")
        self.lip = lip
        self.mirror_ratio = float(lip.ankle_w_ratio if mirror_ratio is None else mirror_ratio)
        self._table = policy.kernel_table[:6]  # (c, d, grid, zero outside, period ms, d window ms): lookup's
        self._lip = lip_array(lip)
        self._range = TABLE_I_GRID.as_array()
        self._n_actions = lip.actions_in(horizon_ms)
        self.last_replaced = False  # whether the last call gave the mirror's d

    def d(self, x_mm: float, xdot_mm_s: float, w_mm: float, t_ms: float, table_d: int) -> int:
        """The d to apply at the state (x, x-dot, w, t in the table's own period): table_d, unless the LIP falls
        from here under the table; then the mirror's inside the d window, 0 outside it."""
        self.last_replaced = bool(lip_falls_within(*self._table, self._lip, self._range, self._n_actions,
                                                   float(x_mm), float(xdot_mm_s), float(w_mm), float(t_ms)))
        if not self.last_replaced:
            return int(table_d)
        period_ms, window_ms = self._table[4], self._table[5]  # as lookup wraps t and gates d
        if not in_d_window(float(t_ms) % period_ms, period_ms, window_ms):
            return 0
        return int(mirror_d(float(x_mm), float(w_mm), self.mirror_ratio, self.lip.swing_step_mm))
