"""Rerun logging for sim3d: the one module that owns entity paths, the blueprint and the model's static geometry.

A run is logged as follows:
- the robot's and the scene's geometry once, static: one entity per MuJoCo body under ``/world/robot/<body>``
  (the world body's geoms - floor, obstacles - under ``/world/scene``), each geom a child with its local pose;
- every control tick, each body's world pose (``Transform3D``) and the 3-D markers (CoM, the true CoP, the
  support foot), at the simulated time after the tick (the state the physics reached);
- time series under ``/plots/...`` (true and estimated x and x-dot, the FSR forces and IMU the robot sensed, the
  policy action c and the ankle change delta-f as step-style lines, the walk-cycle time t, the support foot, the
  estimated w and the walk command) and the CoP marker of the sensed FSRs, at the time of the readings the control
  loop decided them from, one control tick before the state above (the torso tilt and the true w, properties of
  that state, go with it);
- events (first contact with an obstacle, both feet on top of a step, a fall and its direction, the episode's
  outcome at its end) as text entries under ``/events`` at the time they happened (`RunLog.event`).

Per-tick values are buffered in numpy arrays and written with ``send_columns`` every ``flush_every`` ticks, so a
tick costs a few array copies; ``NullLog`` has the same methods and does nothing (logging off costs nothing).
Quaternions: MuJoCo stores (w, x, y, z), rerun wants (x, y, z, w); the conversion happens here only.
"""

from __future__ import annotations

import os
import socket
import sys
from collections import defaultdict
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

TIMELINE = "sim_time"  # seconds of simulated time (rerun duration timeline)
VIEWER_PORT = 9876  # rerun's default gRPC port (0.41-0.47): spawn() uses a viewer listening there, else starts one

WORLD = "/world"
ROBOT = "/world/robot"
SCENE = "/world/scene"
COM = "/world/markers/com"  # ground truth CoM, m
COM_GROUND = "/world/markers/com_ground"  # CoM projected on the floor, m
COP = "/world/markers/cop"  # CoP over both feet the robot senses: the 8 FSR points weighted by the readings the
#                             control loop got (after any sensor model), where the FSRs were when read, m
COP_TRUE = "/world/markers/cop_true"  # CoP of MuJoCo's foot contacts (points weighted by normal forces; truth), m
SUPPORT_FOOT = "/world/markers/support_foot"  # centre of the gait's support foot (RobotSpec.foot_centre_m), true, m

X_TRUE = "/plots/x/true"  # mm, CoM relative to the support-foot centre (MuJoCo ground truth)
X_EST = "/plots/x/estimate"  # mm, Kalman estimate
XDOT_TRUE = "/plots/xdot/true"  # mm/s
XDOT_EST = "/plots/xdot/estimate"  # mm/s
FSR_LEFT = "/plots/fsr/left"  # N, order fl, fr, rl, rr, as the control loop got them (after any sensor model)
FSR_RIGHT = "/plots/fsr/right"  # N
IMU_ACC = "/plots/imu/acc"  # m/s^2, x y z in the IMU frame, as the control loop got them
IMU_GYRO = "/plots/imu/gyro"  # rad/s, as the control loop got them
ACTION_C = "/plots/control/c"  # policy ankle action, -1 heel / 0 centre / +1 toe
DELTA_F = "/plots/control/delta_f"  # commanded support-ankle pitch change this tick (ControlOutput.delta_f_rad), rad
PHASE_T = "/plots/phase/t"  # t, the time in the walk cycle (the estimator's: the policy's input, re-synchronised
#                             to the gait's at each support switch), ms
TORSO_TILT = "/plots/torso/tilt"  # deg, ground truth
SUPPORT = "/plots/gait/support"  # the gait's support foot at the start of the tick: SUPPORT_VALUE (1 left, -1 right)
SUPPORT_VALUE = {"l": 1.0, "r": -1.0}
W_EST = "/plots/w/estimate"  # mm, w (swing-foot centre minus CoM) as the loop had it
W_TRUE = "/plots/w/true"  # mm, MuJoCo ground truth
WALK_COMMAND = "/plots/gait/command"  # mm/s, the forward speed the walk was commanded this tick
EVENTS = "/events"  # text entries: what happened when

# Static series styling: names per component and whether the series is piecewise constant.
_SERIES: dict[str, tuple[tuple[str, ...], bool]] = {
    X_TRUE: (("x true",), False),
    X_EST: (("x estimate",), False),
    XDOT_TRUE: (("xdot true",), False),
    XDOT_EST: (("xdot estimate",), False),
    FSR_LEFT: (("L fl", "L fr", "L rl", "L rr"), False),
    FSR_RIGHT: (("R fl", "R fr", "R rl", "R rr"), False),
    IMU_ACC: (("acc x", "acc y", "acc z"), False),
    IMU_GYRO: (("gyro x", "gyro y", "gyro z"), False),
    ACTION_C: (("c",), True),
    DELTA_F: (("delta f",), True),
    PHASE_T: (("t",), False),
    TORSO_TILT: (("tilt",), False),
    SUPPORT: (("support (1 left, -1 right)",), True),
    W_EST: (("w estimate",), False),
    W_TRUE: (("w true",), False),
    WALK_COMMAND: (("walk command",), True),
}
_MARKER_COLOURS = {
    COM: (230, 60, 60),
    COM_GROUND: (230, 60, 60),
    COP: (60, 120, 230),
    COP_TRUE: (240, 170, 40),
    SUPPORT_FOOT: (60, 200, 90),
}


def parent_path(path: str) -> str:
    """The entity path one level up (a view's origin from one of its series)."""
    return path.rsplit("/", 1)[0]


def body_path(name: str) -> str:
    """Entity path of a moving MuJoCo body (the robot's)."""
    return f"{ROBOT}/{name}"


def scene_path(name: str) -> str:
    """Entity path of a body welded to the world (an obstacle); the world body's own geoms sit at SCENE."""
    return f"{SCENE}/{name}"


def geom_path(parent: str, geom: str) -> str:
    """Entity path of a geom under its body's path (or SCENE for the world body's own geoms)."""
    return f"{parent}/{geom}"


def blueprint() -> rrb.Blueprint:
    """The default layout: the 3-D scene and the events on the left, the time series in three columns on the right.
    c (-1..1) and delta-f (~0.01 rad) get a view each: on one axis delta-f would be a flat line."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(name="scene", origin=WORLD),
                rrb.TextLogView(name="events", origin=EVENTS),
                row_shares=[4, 1],
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="x (mm)", origin=parent_path(X_TRUE)),
                rrb.TimeSeriesView(name="x-dot (mm/s)", origin=parent_path(XDOT_TRUE)),
                rrb.TimeSeriesView(name="w (mm)", origin=parent_path(W_EST)),
                rrb.TimeSeriesView(name="torso tilt (deg)", origin=parent_path(TORSO_TILT)),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="FSR (N)", origin=parent_path(FSR_LEFT)),
                rrb.TimeSeriesView(name="IMU", origin=parent_path(IMU_ACC)),
                rrb.TimeSeriesView(name="support foot (1 left, -1 right), walk command (mm/s)",
                                   origin=parent_path(SUPPORT)),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="policy action c (-1 heel, 0 centre, 1 toe)", origin=ACTION_C),
                rrb.TimeSeriesView(name="ankle change delta-f (rad)", origin=DELTA_F),
                rrb.TimeSeriesView(name="walk-cycle time t (ms)", origin=parent_path(PHASE_T)),
            ),
            column_shares=[3, 2, 2, 2],
        ),
        collapse_panels=True,
    )


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def _geom_archetype(model: mujoco.MjModel, g: int):
    """A rerun archetype for geom g in its own frame, or None for types not drawn."""
    size = model.geom_size[g]
    rgba = (np.clip(model.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
    kind = model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[rgba], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[rgba], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[rgba], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # rerun's capsule runs from its origin along +z
        return rr.Capsules3D(
            lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=[rgba]
        )
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[rgba], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:  # draw a finite floor patch
        half = [size[0] or 2.0, size[1] or 2.0, 1e-4]
        return rr.Boxes3D(half_sizes=[half], colors=[rgba], fill_mode="solid")
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        return rr.Mesh3D(
            vertex_positions=model.mesh_vert[v0 : v0 + nv],
            triangle_indices=model.mesh_face[f0 : f0 + nf],
            albedo_factor=rgba,
        )
    return None


def spawn_problem(port: int | None = None) -> str | None:
    """Why a spawned viewer could not show a run on this machine, or None when it can (as far as can be told).

    On Linux with neither DISPLAY nor WAYLAND_DISPLAY set (a container, an ssh session) the viewer that spawn()
    starts cannot open a window: the run itself goes on, but rerun drops the data and waits about 15 s on exit.
    A viewer already listening on `port` (one started by hand, or forwarded from another machine) is used instead
    of a new one, so that case is fine. port: None = VIEWER_PORT, the one RunLog.open spawns on."""
    port = VIEWER_PORT if port is None else port
    if not sys.platform.startswith("linux") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        if s.connect_ex(("127.0.0.1", port)) == 0:
            return None
    return (f"no display for the rerun viewer (DISPLAY and WAYLAND_DISPLAY are unset) and no viewer listening on "
            f"port {port}; write a recording with --rrd FILE and open it with `rerun FILE` where there is a screen")


def _viewer_sink(port: int) -> rr.GrpcSink:
    """Start a viewer on `port` (rerun starts none when one already listens there) and return a sink to it."""
    rr.spawn(port=port, connect=False)
    return rr.GrpcSink(f"rerun+http://127.0.0.1:{port}/proxy")


class RunLog:
    """Logs one run to a rerun recording (a file, a spawned viewer, or both)."""

    def __init__(self, rec: rr.RecordingStream, flush_every: int = 500):
        self._rec = rec
        self._flush_every = int(flush_every)
        self._times: list[float] = []  # s, the state after each tick (poses, markers, `series`)
        self._loop_times: list[float] = []  # s, the readings each tick's `loop_series` was decided from
        self._columns: dict[str, list[np.ndarray]] = defaultdict(list)
        self._loop_columns: dict[str, list[np.ndarray]] = defaultdict(list)
        self._body_names: list[str] = []
        self._moving: list[int] = []  # bodies not welded to the world: their poses are logged every tick
        self._xpos: list[np.ndarray] = []
        self._xquat: list[np.ndarray] = []
        for path, (names, step) in _SERIES.items():
            style = rr.SeriesLines(names=list(names), interpolation_mode="StepAfter" if step else None)
            rec.log(path, style, static=True)

    @classmethod
    def open(
        cls,
        rrd: str | Path | None = None,
        spawn: bool = False,
        application_id: str = "biped_feet",
        recording_id: str | None = None,
    ) -> RunLog | NullLog:
        """A RunLog writing to `rrd` and/or a spawned viewer (both get everything); a NullLog when neither is asked
        for. recording_id: None = a new random one (rerun merges recordings that share an id)."""
        if rrd is None and not spawn:
            return NullLog()
        rec = rr.RecordingStream(application_id, recording_id=recording_id)
        sinks = [rr.FileSink(str(rrd))] if rrd is not None else []
        if spawn:
            sinks.append(_viewer_sink(VIEWER_PORT))
        rec.set_sinks(*sinks, default_blueprint=blueprint())  # one sink each: save() and spawn() replace each other
        return cls(rec)

    @property
    def enabled(self) -> bool:
        return True

    def log_model(self, model: mujoco.MjModel) -> None:
        """Log every geom once, static; bodies then move by their per-tick transforms."""
        rec = self._rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._body_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                            for b in range(model.nbody)]
        self._moving = [b for b in range(1, model.nbody) if model.body_weldid[b] != 0]
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        for b in range(1, model.nbody):
            if model.body_weldid[b] == 0:  # static: its pose once
                rec.log(scene_path(self._body_names[b]),
                        rr.Transform3D(translation=data.xpos[b], quaternion=_xyzw(data.xquat[b])), static=True)
        for g in range(model.ngeom):
            arch = _geom_archetype(model, g)
            if arch is None:
                continue
            b = model.geom_bodyid[g]
            gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            if b == 0:
                parent = SCENE
            elif model.body_weldid[b] == 0:
                parent = scene_path(self._body_names[b])
            else:
                parent = body_path(self._body_names[b])
            path = geom_path(parent, gname)
            rec.log(path, rr.Transform3D(translation=model.geom_pos[g], quaternion=_xyzw(model.geom_quat[g])),
                    static=True)
            rec.log(path, arch, static=True)
        for path, colour in _MARKER_COLOURS.items():  # the style only: static positions would hide the per-tick ones
            rec.log(path, rr.Points3D.from_fields(radii=[0.008], colors=[colour]), static=True)

    def tick(
        self,
        time_s: float,
        data: mujoco.MjData,
        series: Mapping[str, float | np.ndarray] | None = None,
        markers: Mapping[str, np.ndarray] | None = None,
        loop_time_s: float | None = None,
        loop_series: Mapping[str, float | np.ndarray] | None = None,
    ) -> None:
        """Buffer one control tick, by entity path: body poses from `data`, scalar `series` and 3-D `markers`, all
        of the state at `time_s`; `loop_series`, what the control loop decided from the readings it took at
        `loop_time_s` (default time_s), stamped with that time (a marker's path among them is logged as a marker)."""
        self._times.append(float(time_s))
        self._loop_times.append(float(time_s if loop_time_s is None else loop_time_s))
        self._xpos.append(data.xpos.copy())
        self._xquat.append(data.xquat.copy())
        # the values as given (the caller hands over fresh ones each tick), made float64 columns once, at the flush
        for path, value in (series or {}).items():
            self._columns[path].append(value)
        for path, value in (loop_series or {}).items():
            self._loop_columns[path].append(value)
        for path, value in (markers or {}).items():
            self._columns[path].append(value)
        if len(self._times) >= self._flush_every:
            self.flush()

    def event(self, time_s: float, text: str, level: str = "INFO") -> None:
        """A text entry on the timeline at `time_s` (simulated s): what happened then."""
        self._rec.send_columns(EVENTS, indexes=[rr.TimeColumn(TIMELINE, duration=np.array([float(time_s)]))],
                               columns=rr.TextLog.columns(text=[text], level=[level]))  # stamped as a tick is

    def flush(self) -> None:
        """Write the buffered ticks as columns."""
        if not self._times:
            return
        rec = self._rec
        index = [rr.TimeColumn(TIMELINE, duration=np.asarray(self._times))]
        loop_index = [rr.TimeColumn(TIMELINE, duration=np.asarray(self._loop_times))]
        n = len(self._times)
        xpos, xquat = np.stack(self._xpos), _xyzw(np.stack(self._xquat))
        for b in self._moving if self._body_names else range(1, xpos.shape[1]):
            rec.send_columns(
                body_path(self._body_names[b] if self._body_names else f"body{b}"),
                indexes=index,
                columns=rr.Transform3D.columns(translation=xpos[:, b], quaternion=xquat[:, b]),
            )
        for columns, idx in ((self._columns, index), (self._loop_columns, loop_index)):
            for path, values in columns.items():
                if len(values) != n:
                    raise ValueError(f"{path}: {len(values)} values for {n} ticks (log it every tick)")
                arr = np.asarray(values, dtype=np.float64).reshape(n, -1)  # a scalar series: (n, 1)
                if path in _MARKER_COLOURS:
                    rec.send_columns(path, indexes=idx, columns=rr.Points3D.columns(positions=arr))
                else:
                    rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=arr))
        for buffer in (self._times, self._loop_times, self._xpos, self._xquat, self._columns, self._loop_columns):
            buffer.clear()

    def close(self) -> None:
        """Flush and write the file footer (needed before the recording can be read back)."""
        self.flush()
        self._rec.disconnect()


class NullLog:
    """Logging switched off: the same methods as RunLog, doing nothing."""

    @property
    def enabled(self) -> bool:
        return False

    def log_model(self, model: mujoco.MjModel) -> None:
        pass

    def tick(self, time_s, data, series=None, markers=None, loop_time_s=None, loop_series=None) -> None:
        pass

    def event(self, time_s: float, text: str, level: str = "INFO") -> None:
        pass

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


# ---------------------------------------------------------------------------------------------------------------
# reading a recording back (rerun 0.41's RrdReader and pyarrow, both installed with rerun-sdk: no pandas)


def read_entities(path: str | Path) -> dict[str, list]:
    """entity path -> its chunks (rerun.chunk chunks) of a finished .rrd (RunLog.close writes the footer a read
    needs)."""
    from rerun.chunk import RrdReader

    chunks: dict[str, list] = {}
    for c in RrdReader(str(path)).stream().to_chunks():
        chunks.setdefault(c.entity_path, []).append(c)
    return chunks


def read_series(path_or_chunks: str | Path | dict, entity: str, column: str | None = "Scalars:scalars"
                ) -> tuple[np.ndarray, list]:
    """(sim_time s as float64, the values of `column`, one list per row; None: the times only) of an entity's
    per-tick rows, in the order written; path_or_chunks: the .rrd or read_entities' dict of it. The times are read
    as integer nanoseconds (rerun's duration[ns]; turning them into Python timedeltas is what needs pandas).

        times_s, x = read_series("run.rrd", X_EST)          # x: [[x0], [x1], ...] mm, the Kalman estimate
        times_s, fsr = read_series("run.rrd", FSR_LEFT)     # 4 forces (N) a row
        _, text = read_series("run.rrd", EVENTS, "TextLog:text")
    """
    import pyarrow as pa

    chunks = path_or_chunks if isinstance(path_or_chunks, dict) else read_entities(path_or_chunks)
    if entity not in chunks:
        raise KeyError(f"no entity {entity!r} in the recording; it has {len(chunks)} entities")
    batches = [c.to_record_batch() for c in chunks[entity] if not c.is_static]
    ns = [b.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False) for b in batches]
    times_s = 1e-9 * np.concatenate(ns).astype(np.float64) if ns else np.zeros(0)
    return times_s, [] if column is None else [v for b in batches for v in b.column(column).to_pylist()]
