"""The FSRs as a rigid sole on four load cells (sim3d.robot.physics: sole_load, rigid_plate_shares, fsr_readings).

The sole's load and CoP are checked against MuJoCo's contacts read another way (MjData.contact and
mj_contactForce, not the sole sensor), on a foot standing across a 2 mm step's edge under its mid-sole."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim3d.robot.physics import SOLE_FIELDS, Physics, fsr_rectangle_m, rigid_plate_shares, sole_load, step_box
from sim3d.robot.sensors import foot_cop_mm
from sim3d.robot.specs import ROBOTS, SIDES


def contact_load_and_cop_m(phys: Physics, side: str) -> tuple[float, np.ndarray]:
    """The sole-normal load (N) of every contact of the foot's collision geom and its load-weighted mean position
    (ankle frame x, y; m), from MjData.contact and mj_contactForce."""
    m, d = phys.model, phys.data
    g, b = m.geom(f"{side}_foot_collision").id, m.body(phys.spec.foot_body(side)).id
    rot, origin = d.xmat[b].reshape(3, 3), d.xpos[b]
    f6, load, moment = np.zeros(6), 0.0, np.zeros(2)
    for i in range(d.ncon):
        c = d.contact[i]
        if g not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        on_foot = c.frame.reshape(3, 3).T @ f6[:3] * (1.0 if c.geom2 == g else -1.0)  # the force on the foot, world
        fn = float(on_foot @ rot[:, 2])
        load += fn
        moment += fn * (rot.T @ (c.pos - origin))[:2]
    return load, moment / load


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_a_foot_across_a_2mm_edge_reads_its_load_and_its_cop(robot):
    """Both feet stand with a 2 mm step's edge under the middle of the sole: the readings sum to the sole's load
    within 2 % and, with the true CoP inside the FSR rectangle, eq 8 on them gives it within 1 mm."""
    spec = ROBOTS[robot]
    home = Physics(robot)
    mid_sole_x_m = home.truth.foot_pos_m("l")[0] + spec.sole_centre_m("l")[0]
    phys = Physics(robot, obstacles=[step_box(0.002, mid_sole_x_m)])
    phys.reset("home")
    for _ in range(100):
        phys.tick()
    mujoco.mj_forward(phys.model, phys.data)  # sensors and contacts of one instant
    step = phys.model.geom("step_geom").id
    on_edge = {s: any(step in (c.geom1, c.geom2) and phys.model.geom(f"{s}_foot_collision").id in (c.geom1, c.geom2)
                      for c in phys.data.contact) for s in SIDES}
    assert all(on_edge.values())  # both soles rest on the step
    for s in SIDES:
        load, cop = contact_load_and_cop_m(phys, s)
        f = phys.fsr_n(s)
        assert load > 5.0
        assert f.sum() == pytest.approx(load, rel=0.02)
        x_rear, x_front, _, _ = fsr_rectangle_m(spec.fsr_pos_m(s))
        assert x_rear < cop[0] < x_front
        sensor_x_mm = 1000.0 * np.array([p[0] for p in spec.fsr_pos_m(s)])
        assert foot_cop_mm(f, sensor_x_mm) == pytest.approx(1000.0 * cop[0], abs=1.0)
        assert phys.sole_contacts_found(s) <= phys.sole_contact_slots  # no contact left unread


def test_rigid_plate_shares_give_the_cop_inside_and_saturate_at_the_edge_outside():
    rng = np.random.default_rng(0)
    rect = np.array(fsr_rectangle_m(ROBOTS["nao_like"].fsr_pos_m("l")))
    corners = np.array([(rect[1], rect[3]), (rect[1], rect[2]), (rect[0], rect[3]), (rect[0], rect[2])])  # FSR_ORDER
    for _ in range(500):
        cop = rng.uniform((rect[0] - 0.05, rect[2] - 0.05), (rect[1] + 0.05, rect[3] + 0.05))
        w = rigid_plate_shares(cop[0], cop[1], rect)
        assert np.all(w >= 0.0) and w.sum() == pytest.approx(1.0, abs=1e-12)
        expected = np.clip(cop, (rect[0], rect[2]), (rect[1], rect[3]))  # inside: itself; outside: the edge
        np.testing.assert_allclose(w @ corners, expected, atol=1e-12)


def test_sole_load_is_the_normal_forces_along_the_sole_normal_at_their_weighted_mean():
    """The kernel against the formula in numpy, on random contact slots and foot poses: a contact whose force on
    the foot points away from the sole's normal (negative cosine) counts 0; empty slots (found 0) end the list."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    slots, used = 16, 11
    xmat = Rotation.random(3, random_state=4).as_matrix().reshape(3, 9)
    xpos = rng.normal(size=(3, 3))
    body = 1
    raw = np.zeros((slots, SOLE_FIELDS))
    raw[:used, 0] = used
    raw[:used, 1:4] = rng.normal(size=(used, 3)) + (5.0, 0.0, 0.0)
    raw[:used, 4:7] = xpos[body] + 0.05 * rng.normal(size=(used, 3))
    n = rng.normal(size=(used, 3))
    raw[:used, 7:10] = n / np.linalg.norm(n, axis=1)[:, None]
    rot = xmat[body].reshape(3, 3)
    cos = np.maximum(-(raw[:used, 7:10] @ rot[:, 2]), 0.0)
    f = raw[:used, 1] * cos
    local = (raw[:used, 4:7] - xpos[body]) @ rot
    load, cx, cy = sole_load(raw.ravel(), xpos, xmat, body)
    assert load == pytest.approx(f.sum(), rel=1e-12)
    np.testing.assert_allclose((cx, cy), (f @ local[:, :2]) / f.sum(), rtol=1e-10)
    assert sole_load(np.zeros(slots * SOLE_FIELDS), xpos, xmat, body)[0] == 0.0


def test_fsr_points_must_form_a_rectangle():
    fl, fr, rl, rr = ROBOTS["nao_like"].fsr_pos_m("l")
    with pytest.raises(ValueError, match="rectangle"):
        fsr_rectangle_m((fl, fr, rl, (rr[0] + 0.001, rr[1], rr[2])))
