"""sim3d.log: a headless .rrd recording is written and read back with the expected entities."""

import mujoco
import numpy as np
import pytest
import rerun as rr
from rrd_read import entities, times

from sim3d import log as slog

_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <geom name="step" type="box" pos="0.3 0 0.01" size="0.05 0.2 0.01"/>
    <body name="bar" pos="0.5 0 0.2"><geom name="bar_geom" type="box" size="0.01 0.3 0.01"/></body>
    <body name="torso" pos="0 0 0.3">
      <freejoint name="root"/>
      <geom name="torso_geom" type="box" size="0.04 0.06 0.08" mass="1"/>
      <body name="leg" pos="0 0 -0.1">
        <joint name="hip" type="hinge" axis="0 1 0"/>
        <geom name="leg_geom" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.01" mass="0.2"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_rrd_round_trip(tmp_path):
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    rrd = tmp_path / "run.rrd"
    log = slog.RunLog.open(rrd=rrd, recording_id="test")
    log.log_model(model)
    n = 30
    for k in range(n):
        mujoco.mj_step(model, data)
        log.tick(data.time, data, series={slog.X_TRUE: 1.0 * k, slog.FSR_LEFT: np.arange(4.0)},
                 markers={slog.COM: data.subtree_com[1]})
    log.close()
    chunks = entities(rrd)
    paths = set(chunks)
    for expected in (slog.body_path("torso"), slog.body_path("leg"), slog.geom_path(slog.SCENE, "step"),
                     slog.geom_path(slog.scene_path("bar"), "bar_geom"),
                     slog.geom_path(slog.body_path("torso"), "torso_geom"), slog.X_TRUE, slog.FSR_LEFT, slog.COM):
        assert expected in paths, expected
    moving = [c for c in chunks[slog.body_path("torso")] if not c.is_static]
    assert sum(c.to_record_batch().num_rows for c in moving) == n
    assert slog.body_path("bar") not in paths  # welded to the world: logged once under the scene, never per tick
    xs = [c for c in chunks[slog.X_TRUE] if not c.is_static]
    values = np.concatenate([np.asarray(c.to_record_batch().column("Scalars:scalars").to_pylist()).ravel()
                             for c in xs])
    assert values.tolist() == pytest.approx(list(range(n)))


def test_null_log_is_inert():
    log = slog.RunLog.open(rrd=None, spawn=False)
    assert not log.enabled
    log.tick(0.0, None, series={slog.X_TRUE: 1.0})
    log.close()


def test_series_must_be_logged_every_tick(tmp_path):
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    log = slog.RunLog.open(rrd=tmp_path / "bad.rrd")
    log.tick(0.0, data, series={slog.X_TRUE: 1.0})
    log.tick(0.01, data)
    with pytest.raises(ValueError, match="every tick"):
        log.flush()


def test_loop_series_carry_their_own_time_and_markers_are_not_pinned(tmp_path):
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    rrd = tmp_path / "run.rrd"
    log = slog.RunLog.open(rrd=rrd)
    log.log_model(model)
    for k in range(5):
        mujoco.mj_step(model, data)
        log.tick(data.time, data, series={slog.TORSO_TILT: 1.0}, markers={slog.COM: [0.1 * k, 0.0, 0.3]},
                 loop_time_s=data.time - 0.5, loop_series={slog.X_EST: float(k)})
    log.close()
    chunks = entities(rrd)
    t_world = times(chunks, slog.TORSO_TILT)
    assert times(chunks, slog.X_EST) == pytest.approx([t - 0.5 for t in t_world])
    static = [c.to_record_batch().schema.names for c in chunks[slog.COM] if c.is_static]
    assert static and not any("Points3D:positions" in names for names in static)  # the style only
    assert len(times(chunks, slog.COM)) == 5


def test_rrd_and_viewer_both_get_the_whole_run(tmp_path, monkeypatch):
    viewer = tmp_path / "viewer.rrd"  # a file stands in for the viewer's gRPC sink
    monkeypatch.setattr(slog, "_viewer_sink", lambda port: rr.FileSink(str(viewer)))
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    log = slog.RunLog.open(rrd=tmp_path / "run.rrd", spawn=True)
    log.log_model(model)
    for _ in range(7):
        mujoco.mj_step(model, data)
        log.tick(data.time, data, series={slog.X_TRUE: 0.0})
    log.close()
    for path in (tmp_path / "run.rrd", viewer):
        assert len(times(entities(path), slog.body_path("torso"))) == 7, path


def test_events_are_text_entries_at_their_time(tmp_path):
    from rrd_read import entities

    rrd = tmp_path / "events.rrd"
    log = slog.RunLog.open(rrd=rrd)
    log.log_model(mujoco.MjModel.from_xml_string(_XML))
    log.event(0.25, "first contact with the step: l_foot")
    log.event(1.5, "fell forward (tilt) near_edge", level="WARN")
    log.close()
    rows = [c.to_record_batch() for c in entities(rrd)[slog.EVENTS] if not c.is_static]
    got = [(t.value, text[0]) for b in rows for t, text in zip(b.column("sim_time"),
                                                               b.column("TextLog:text").to_pylist(), strict=True)]
    assert got == [(250_000_000, "first contact with the step: l_foot"),
                   (1_500_000_000, "fell forward (tilt) near_edge")]
    slog.NullLog().event(0.0, "nothing")  # the same method, doing nothing


def test_the_reader_needs_no_pandas(tmp_path, monkeypatch):
    """issue 25: the times came back as Python timedeltas, which for nanoseconds need pandas; sim3d.log.read_series
    reads them as integers. pandas is made unimportable here."""
    import builtins

    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("no pandas here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    rrd = tmp_path / "run.rrd"
    log = slog.RunLog.open(rrd=rrd)
    model = mujoco.MjModel.from_xml_string(_XML)
    data = mujoco.MjData(model)
    log.log_model(model)
    for k in range(3):
        mujoco.mj_step(model, data)
        data.time = 0.1 * k + 1.599999999  # ns the microseconds of a timedelta cannot hold
        log.tick(data.time, data, series={slog.X_TRUE: float(k)}, loop_time_s=data.time, loop_series={})
    log.close()
    t, x = slog.read_series(rrd, slog.X_TRUE)
    assert t == pytest.approx([1.599999999, 1.699999999, 1.799999999], abs=1e-12) and x == [[0.0], [1.0], [2.0]]
    with pytest.raises(KeyError, match="no entity"):
        slog.read_series(rrd, "/nope")
