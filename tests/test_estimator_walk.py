"""The estimator's accuracy against MuJoCo's truth while walking in the closed loop (both robots, marking time and
100 mm/s forward, the shipped policies on, one prod on the torso). Bounds are measured values with margin."""

import numpy as np
import pytest

from sim3d.scenario import ControllerChoice, Walker, episode_streams

# 100 ms on the torso; the forces of the runs that measured sim3d.control.estimator.MEASURED_NOISE
# (tools/fig9_estimate.py prods 4 N on both robots by default)
PROD_N = {"nao_like": 4.0, "cycloid_like": 2.0}


def walk_errors(robot: str, forward_mm_s: float, seconds: float = 6.0, seed: int = 0):
    w = Walker(robot, ControllerChoice("on"), episode_streams(seed))
    w.set_goal("forward" if forward_mm_s > 0 else "balance")
    w.forward_mm_s = forward_mm_s
    torso = w.phys.model.body(w.spec.torso_body).id
    errs = []
    for k in range(int(seconds * 100)):
        w.phys.data.xfrc_applied[torso, 0] = PROD_N[robot] if 300 <= k < 310 else 0.0
        assert not w.tick(), f"{robot} fell at {w.time_s:.2f} s"
        r = w.last
        if k >= 100:  # the first second (start-up) left out
            errs.append((r.x_est_mm - r.x_true_mm, r.xdot_est_mm_s - r.xdot_true_mm_s))
    e = np.array(errs)
    return np.sqrt(np.mean(e**2, axis=0)), np.percentile(np.abs(e), 95, axis=0)


# Bounds per robot and speed: (xdot RMS, xdot p95) in mm/s, about 1.25 x the measured worst of seeds 0-1 with the
# speed-calibrated gait (nao mark 8.9/18.6, nao fwd 23.0/56.2, cycloid mark 16.1/42.3, cycloid fwd 39.9/80.5);
# x RMS was 0.17-1.08 mm. Measured again with the sole-load FSRs and the floored perturbed start (2026-12-13):
# nao mark 10.2/20.7, nao fwd 22.9/56.0, cycloid mark 16.0/43.1, cycloid fwd 38.3/81.5; x RMS 0.21-1.12 mm.
# Measured again with the real soles, the rigid-plate FSRs and the tilted-foot gate (seeds 0-1, 2026-12-21, mujoco
# 4.2.0): nao mark 11.3/25.8, nao fwd 28.6/67.7, cycloid mark 16.1/43.2, cycloid fwd 37.5/81.2; x RMS 0.20-1.11 mm;
# the Nao-like's two bounds raised to 1.25 x these (the larger sole walks differently: the gate changes nothing
# while marking time, 25.8 mm/s either way; forward 64.4 without it).
# The former observations (accelerometer pitch, differenced x, w = x / 1.2) gave
# x RMS 2.8-3.6 mm and xdot RMS 43-66 mm/s, which fail every bound.
XDOT_BOUNDS = {("nao_like", 0.0): (14.0, 32.0), ("nao_like", 100.0): (36.0, 85.0),
               ("cycloid_like", 0.0): (20.0, 55.0), ("cycloid_like", 100.0): (50.0, 100.0)}


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
@pytest.mark.parametrize("forward_mm_s", [0.0, 100.0])
def test_estimate_tracks_truth_while_walking(robot, forward_mm_s):
    rms, p95 = walk_errors(robot, forward_mm_s)
    rms_max, p95_max = XDOT_BOUNDS[(robot, forward_mm_s)]
    assert rms[0] < 1.5, f"x RMS {rms[0]:.2f} mm"
    assert rms[1] < rms_max, f"xdot RMS {rms[1]:.1f} mm/s"
    assert p95[1] < p95_max, f"xdot p95 {p95[1]:.1f} mm/s"
