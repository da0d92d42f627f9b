"""The ankle sign convention of sim3d.control.controller, checked on both MuJoCo models (about 1 s of simulation
each)."""

import numpy as np
import pytest

from sim3d.control.controller import ANKLE_JOINT_SIGN
from sim3d.robot.physics import Physics
from sim3d.robot.sensors import foot_cop_mm, read_sensors


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_positive_ankle_pitch_presses_the_toe(robot):
    """ANKLE_JOINT_SIGN = -1 says: + ankle pitch = toe down = CoP forward (at once, before the body moves)."""
    assert ANKLE_JOINT_SIGN == -1.0
    ph = Physics(robot)
    x_mm = {s: np.array([p[0] for p in ph.spec.fsr_pos_m(s)]) * 1000 for s in "lr"}
    for _ in range(50):
        ph.tick()
    r = read_sensors(ph)
    before = foot_cop_mm(r.fsr_l_n, x_mm["l"]), foot_cop_mm(r.fsr_r_n, x_mm["r"])
    t = ph.targets_rad
    for s in "lr":
        t[ph.spec.actuator_names.index(f"{s}_ankle_pitch")] += 0.02
    ph.set_targets_rad(t)
    ph.step(4)
    r = read_sensors(ph)
    after = foot_cop_mm(r.fsr_l_n, x_mm["l"]), foot_cop_mm(r.fsr_r_n, x_mm["r"])
    for b, a in zip(before, after, strict=True):
        assert a > b + 10.0  # mm forward (measured: +26 Nao-like, +18 Cycloid-like)
