"""Which tables a --controller value loads, and the refusal of tables trained for another walk than the robot's."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sim3d.scenario import (
    DEFAULT_SHIPPED_LIP,
    SHIPPED_LIPS,
    ControllerChoice,
    UserError,
    lip_mismatches,
    load_policies,
    robot_lip_facts,
)


def test_names_and_the_foot_suffix():
    c = ControllerChoice.parse("paper+foot")
    assert (c.kind, c.lip, c.foot_placement) == ("on", "paper", True)
    c = ControllerChoice.parse("identified")
    assert (c.kind, c.lip, c.foot_placement) == ("on", "identified", False)
    assert ControllerChoice.parse("on").lip == DEFAULT_SHIPPED_LIP
    other = next(lip for lip in SHIPPED_LIPS if lip != DEFAULT_SHIPPED_LIP)
    assert ControllerChoice.parse(other + "+foot").label == other + "+foot"
    assert ControllerChoice.parse("on+foot").label == "on+foot"
    raw = ControllerChoice.parse("paper+rawfoot+gyro")  # the foot tables without the mirror fallback
    assert (raw.lip, raw.foot_placement, raw.mirror_fallback, raw.gyro) == ("paper", True, False, True)
    assert raw.label == "paper+rawfoot+gyro"
    assert ControllerChoice.parse("on+foot").mirror_fallback
    with pytest.raises(UserError, match="off"):
        ControllerChoice.parse("off+rawfoot")
    with pytest.raises(UserError, match="off"):
        ControllerChoice.parse("off+foot")
    with pytest.raises(UserError, match="neither"):
        ControllerChoice.parse("no/such/table.npz")


@pytest.mark.parametrize("robot", ["nao_like", "cycloid_like"])
def test_paper_tables_do_not_fit_the_robots_and_need_allow_mismatch(robot):
    """The paper's LIP (T 480 ms, a 120 / 106 mm pivot span) against the robot's identified walk and pivots."""
    period_ms, span_mm, _ = robot_lip_facts(robot)
    paper = ControllerChoice.parse("paper")
    with pytest.raises(UserError, match="--allow-mismatch"):
        load_policies(paper, robot)
    allowed = ControllerChoice.parse("paper", allow_mismatch=True)
    pols = load_policies(allowed, robot)
    assert set(pols) == {"balance", "forward", "backward"}
    assert lip_mismatches(pols, robot)  # what differs is still said
    identified = load_policies(ControllerChoice.parse("identified"), robot)  # trained on this robot's LIP: fits
    assert lip_mismatches(identified, robot) == []
    meta = identified["balance"].meta
    assert abs(meta.period_ms - period_ms) <= 10 and abs(meta.pivot_span_mm - span_mm) <= 10


def test_a_refused_table_is_one_line_before_any_file_is_written(tmp_path):
    rrd = tmp_path / "run.rrd"
    p = subprocess.run([sys.executable, "-m", "sim3d.step_obstacle", "--height", "2", "--controller", "paper",
                        "--rrd", str(rrd)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and "--allow-mismatch" in p.stderr
    assert not rrd.exists()
