"""The paper's LIP simulator, eqs 1-7 (section II). Units: mm, mm/s, mm/s^2, ms.

This module starts with the scalar pendulum acceleration (eq 3) that the sim3d estimator also uses for its
prediction step; the full step function and support exchange are added by the lipctl work (issue 2).
"""

from __future__ import annotations

import math

from lipctl.params import G_MM_S2


def pendulum_accel_mm_s2(x_mm: float, p_mm: float, h_mm: float, g_mm_s2: float = G_MM_S2) -> float:
    """Eq 3: x'' = g sin(theta) cos(theta) with theta = atan((x - p) / h).

    x_mm: CoM relative to the support-foot centre; p_mm: pivot (CoP) relative to the same centre;
    h_mm: constant CoM height. Returns the horizontal CoM acceleration in mm/s^2.
    """
    theta = math.atan((x_mm - p_mm) / h_mm)
    return g_mm_s2 * math.sin(theta) * math.cos(theta)
