"""Scenario CLIs (issue 6): headless short runs, the --json schema, --rrd read-back, determinism, exit-2 errors."""

import json
import subprocess
import sys

import numpy as np
import pytest
from cli_check import one_line_error
from rerun.chunk import RrdReader
from rrd_read import entities, temporal

from sim3d import log as slog
from sim3d import low_bar, push, reverse, step_obstacle
from sim3d.robot.specs import get_robot
from sim3d.scenario import OBSTACLE_DISTANCE_MIN_MM, OBSTACLE_DISTANCE_SPAN_MM

COMMON_KEYS = {"scenario", "robot", "controller", "controller_on", "seed", "duration_s", "fell", "outcome",
               "fall_where", "fall_time_s", "fall_reason", "fall_direction", "max_tilt_deg"}


def run_json(main, argv, capsys):
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1, out
    return json.loads(out[0])


@pytest.mark.parametrize(
    ("main", "argv", "extra_keys", "values"),
    [
        (step_obstacle.main, ["--height", "8", "--duration", "2.5"],
         {"height_mm", "edge_distance_mm", "first_contact_s", "contact_phase_ms", "contact_body", "on_top_s",
          "stepped_off_s", "step_length_mm", "step_half_width_mm", "plank", "end_com_past_edge_mm"},
         lambda o: o["height_mm"] == 8.0 and OBSTACLE_DISTANCE_MIN_MM <= o["edge_distance_mm"]
         <= OBSTACLE_DISTANCE_MIN_MM + OBSTACLE_DISTANCE_SPAN_MM),
        (push.main, ["--impulse", "0.5", "--duration", "2.5", "--at", "1.0"],
         {"impulse_ns", "direction_deg", "phase_ms", "push_time_s", "push_force_n", "push_phase_ms"},
         lambda o: o["impulse_ns"] == 0.5 and o["push_time_s"] >= 1.0
         and o["direction_deg"] == push.Push.direction_deg),
        (low_bar.main, ["--duration", "2.0", "--controller", "off"], {"bar_height_mm", "first_contact_s"},
         lambda o: o["bar_height_mm"] == pytest.approx(1000 * get_robot("nao_like").home_hip_height_m)
         and o["controller_on"] is False),
        (reverse.main, ["--duration", "3.0", "--switch-at", "1.5"],
         {"switch_time_s", "time_to_reverse_s", "speed_before_mm_s", "speed_end_mm_s"},
         lambda o: 1.5 <= o["switch_time_s"] < 2.0 and o["speed_before_mm_s"] > 0),
    ],
)
def test_cli_json_schema(main, argv, extra_keys, values, capsys):
    out = run_json(main, argv, capsys)
    assert COMMON_KEYS | extra_keys <= set(out)
    assert isinstance(out["fell"], bool)
    assert out["duration_s"] > 0
    assert (out["fall_time_s"] is None) == (not out["fell"])
    assert (out["outcome"] == "fell") == out["fell"] and (out["fall_where"] is None) == (not out["fell"])
    assert values(out), out


def test_step_obstacle_reports_controller_state(capsys):
    on = run_json(step_obstacle.main, ["--height", "4", "--duration", "1.0"], capsys)
    off = run_json(step_obstacle.main, ["--height", "4", "--duration", "1.0", "--controller", "off"], capsys)
    assert on["controller_on"] is True and off["controller_on"] is False
    assert on["max_tilt_deg"] != off["max_tilt_deg"]  # the flag is not only reported: the ankle acted


@pytest.mark.parametrize(("main", "argv", "varies"), [
    (step_obstacle.main, ["--height", "8", "--duration", "2.5"], "edge_distance_mm"),  # the seeded step distance
    (low_bar.main, ["--duration", "1.5"], "max_tilt_deg"),
    (reverse.main, ["--duration", "2.5", "--switch-at", "1.2"], "max_tilt_deg"),
])
def test_same_seed_gives_identical_json(main, argv, varies, capsys):
    a = run_json(main, [*argv, "--seed", "3"], capsys)
    assert a == run_json(main, [*argv, "--seed", "3"], capsys)
    other = run_json(main, [*argv, "--seed", "5"], capsys)
    assert a[varies] != other[varies]  # another seed, another run (not only another 'seed' field)


def test_rrd_recording_has_the_expected_entities(tmp_path, capsys):
    rrd = tmp_path / "step.rrd"
    step_obstacle.main(["--height", "8", "--duration", "1.0", "--rrd", str(rrd), "--json"])
    capsys.readouterr()
    chunks = entities(rrd)
    step_geom = slog.geom_path(slog.scene_path("step"), "step_geom")
    for path in (slog.body_path("torso"), slog.body_path("l_foot"), step_geom, slog.geom_path(slog.SCENE, "floor"),
                 slog.COM, slog.COM_GROUND, slog.COP, slog.COP_TRUE, slog.SUPPORT_FOOT, slog.X_TRUE, slog.X_EST,
                 slog.XDOT_TRUE, slog.XDOT_EST, slog.FSR_LEFT, slog.FSR_RIGHT, slog.IMU_ACC, slog.IMU_GYRO,
                 slog.ACTION_C, slog.DELTA_F, slog.PHASE_T, slog.TORSO_TILT, slog.SUPPORT, slog.W_EST, slog.W_TRUE,
                 slog.WALK_COMMAND):  # the events: test_the_rrd_has_the_events_... (1 s meets no step)
        assert path in chunks, path
    torso_rows = sum(c.to_record_batch().num_rows for c in chunks[slog.body_path("torso")] if not c.is_static)
    assert torso_rows == 100  # 1 s at 100 Hz
    assert all(c.is_static for c in chunks[step_geom])
    assert len(RrdReader(str(rrd)).blueprints()) == 1

    for marker in (slog.COM, slog.COP, slog.COP_TRUE, slog.SUPPORT_FOOT):  # static data would hide per-tick ones
        assert not any("Points3D:positions" in c.to_record_batch().schema.names
                       for c in chunks[marker] if c.is_static), marker
        times, positions = temporal(chunks, marker, "Points3D:positions")
        assert len(times) == 100 and len({tuple(p[0]) for p in positions}) > 1, marker  # it moves
    # the support-foot marker is one foot's centre (RobotSpec.foot_centre_m in that foot's logged pose), every tick
    from scipy.spatial.transform import Rotation

    spec = get_robot("nao_like")
    centres = []
    for side in ("l", "r"):
        _, trans = temporal(chunks, slog.body_path(spec.foot_body(side)), "Transform3D:translation")
        _, quat = temporal(chunks, slog.body_path(spec.foot_body(side)), "Transform3D:quaternion")
        trans, quat = np.asarray(trans)[:, 0], np.asarray(quat)[:, 0]  # one instance per row (xyzw)
        centres.append(trans + Rotation.from_quat(quat).apply(spec.foot_centre_m(side)))
    marker = np.asarray([p[0] for p in temporal(chunks, slog.SUPPORT_FOOT, "Points3D:positions")[1]])
    gap = np.minimum(*(np.linalg.norm(marker - c, axis=1) for c in centres))
    assert gap.max() < 1e-6, gap.max()
    # what the loop decided is stamped with its readings' time, one tick before the state the physics then reached
    est_t, _ = temporal(chunks, slog.X_EST, "Scalars:scalars")
    tilt_t, _ = temporal(chunks, slog.TORSO_TILT, "Scalars:scalars")
    assert est_t[0] == 0.0 and tilt_t[0] == pytest.approx(0.01) and est_t[1:] == pytest.approx(tilt_t[:-1])


@pytest.mark.parametrize(
    ("main", "argv", "needle"),
    [
        (step_obstacle.main, ["--height", "-1"], "--height"),
        (step_obstacle.main, ["--height", "1e6"], "--height"),
        (step_obstacle.main, ["--height", "8", "--robot", "asimo"], "valid robots"),
        (step_obstacle.main, ["--height", "8", "--controller", "/no/such/file.npz"], "--controller"),
        (step_obstacle.main, ["--height", "8", "--duration", "0"], "--duration"),
        (step_obstacle.main, ["--height", "8", "--rrd", "/no/such/dir/x.rrd"], "--rrd"),
        (push.main, ["--at", "9", "--duration", "6"], "--at"),
        (push.main, ["--push-ms", "5"], "--push-ms"),
        (reverse.main, ["--switch-at", "0.5"], "--switch-at"),
        (low_bar.main, ["--height", "5"], "--height"),
        (step_obstacle.main, ["--height", "8", "--step-length", "0"], "--step-length"),
        (step_obstacle.main, ["--height", "0", "--step-length", "300"], "--step-length"),
    ],
)
def test_bad_input_exits_2_with_one_line(main, argv, needle, capsys):
    assert needle in one_line_error(main, argv, capsys)


def test_corrupt_policy_file_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"not a policy")
    proc = subprocess.run([sys.executable, "-m", "sim3d.step_obstacle", "--height", "8", "--controller", str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "broken.npz" in proc.stderr


def test_push_rejects_bad_direction(capsys):
    with pytest.raises(SystemExit) as exc:
        push.main(["--direction", "sideways"])
    assert exc.value.code == 2
    assert "--direction" in capsys.readouterr().err


def test_sensor_noise_is_seeded_and_changes_the_run(capsys):
    argv = ["--impulse", "0.5", "--duration", "2.5", "--at", "1.0"]
    ideal = run_json(push.main, argv, capsys)
    noisy = run_json(push.main, [*argv, "--sensor-noise"], capsys)
    again = run_json(push.main, [*argv, "--sensor-noise"], capsys)
    assert noisy == again
    assert noisy["max_tilt_deg"] != ideal["max_tilt_deg"]


def test_unwritable_rrd_and_ankle_only_table_with_foot_placement_exit_2(tmp_path, capfd):
    from lipctl.policy import POLICY_DIR

    for bad in ("/proc/x.rrd", str(tmp_path)):  # a place no file can be made, a directory
        # at the fd level (capfd): rerun's own log lines would show there
        assert one_line_error(step_obstacle.main, ["--height", "8", "--rrd", bad], capfd).startswith(
            "sim3d.step_obstacle: error: --rrd")
    table = POLICY_DIR / "nao_like_forward_ankle.npz"
    with pytest.raises(SystemExit) as exc:
        step_obstacle.main(["--height", "8", "--controller", str(table), "--foot-placement"])
    assert exc.value.code == 2 and "ankle-only" in capfd.readouterr().err


LINUX_ONLY = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the display check reads Linux's DISPLAY / WAYLAND_DISPLAY")


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@LINUX_ONLY
def test_spawn_without_a_display_or_viewer_exits_2_before_the_run(monkeypatch, capfd):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(slog, "VIEWER_PORT", _free_port())  # nothing listens there
    assert one_line_error(step_obstacle.main, ["--height", "8", "--spawn"], capfd).startswith(
        "sim3d.step_obstacle: error: --spawn: no display")


@LINUX_ONLY
def test_spawn_is_allowed_with_a_display_or_a_listening_viewer(monkeypatch):
    import socket

    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    assert slog.spawn_problem(_free_port()) is None
    monkeypatch.delenv("DISPLAY")
    port = _free_port()
    assert slog.spawn_problem(port) is not None
    with socket.socket() as viewer:  # stands in for a viewer already running (or forwarded) on that port
        viewer.bind(("127.0.0.1", port))
        viewer.listen()
        assert slog.spawn_problem(port) is None


def test_rrd_plots_the_readings_the_loop_got(tmp_path, capsys):
    """With --sensor-noise (one tick of latency among others) the logged FSR and IMU are what the loop received: the
    first reading twice, then each one tick late -- not the simulator's own values."""
    rrd = tmp_path / "noisy.rrd"
    step_obstacle.main(["--height", "8", "--duration", "0.3", "--sensor-noise", "--rrd", str(rrd), "--json"])
    capsys.readouterr()
    chunks = entities(rrd)
    rows = {path: temporal(chunks, path, "Scalars:scalars")[1] for path in (slog.FSR_LEFT, slog.IMU_ACC)}
    assert all(rows.values())
    for path, values in rows.items():
        assert values[0] == values[1] and values[1] != values[2], path


def test_a_push_starts_on_the_tick_its_phase_is_reached():
    """The gait's t sums 10 ms ticks (120 ms reads 119.99999999999999): 120 is reached on that tick, not the next;
    0 is reached when t wraps to exactly 0; a phase skipped by an early switch is reached at the switch."""
    assert push.phase_reached(120.0, 109.99999999999999, 119.99999999999999)
    assert not push.phase_reached(130.0, 109.99999999999999, 119.99999999999999)
    assert push.phase_reached(0.0, 470.0, 0.0) and not push.phase_reached(0.0, 0.0, 10.0)
    assert push.phase_reached(230.0, 220.0, 241.7)  # left support starts at T/2: 230 was skipped
    assert push.phase_reached(475.0, 470.0, 0.0) and not push.phase_reached(465.0, 470.0, 0.0)


def test_push_reports_the_phase_it_happened_at(capsys):
    out = run_json(push.main, ["--impulse", "0.5", "--duration", "2.5", "--at", "1.0", "--phase", "120"], capsys)
    assert out["phase_ms"] == 120.0 and out["push_phase_ms"] == pytest.approx(120.0)


def test_the_bar_distance_is_measured_from_the_foremost_colliding_point():
    """At --distance 0 the bar (at hip height, where the Nao-like's hands are its foremost point at that height; the
    toes, further ahead, are far below) almost touches the robot: the distance used to count the visual-only geoms'
    bounding spheres too, 24 mm more."""
    import mujoco

    from sim3d.robot.physics import Physics
    bar = low_bar.LowBar(distance_mm=0.0).obstacles(get_robot("nao_like"), np.random.default_rng(0))
    phys = Physics("nao_like", obstacles=bar)
    phys.reset("home")
    m, d = phys.model, phys.data
    bar_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.body_weldid[m.geom_bodyid[g]] == 0]
    robot_geoms = [g for g in range(m.ngeom) if m.body_weldid[m.geom_bodyid[g]] != 0
                   and (m.geom_contype[g] or m.geom_conaffinity[g])]
    gap = min(mujoco.mj_geomDistance(m, d, b, g, 0.1, None) for b in bar_geoms for g in robot_geoms)
    assert 0.0 <= gap < 0.002, gap


def test_foot_placement_in_the_loop_moves_the_swing_target_by_the_policys_d():
    """With --foot-placement the ankle + foot tables' d reaches the gait (the swing target is the policy's w plus
    d x 5 mm, eq 4) and the estimator's next prediction while the swing foot's move along x lasts, and after it
    neither; the run makes no MuJoCo warning."""
    from lipctl.params import SWING_STEP_MM
    from sim3d.scenario import ControllerChoice, Walker, episode_streams

    w = Walker("nao_like", ControllerChoice("on", foot_placement=True), episode_streams(0))
    w.set_goal("balance")
    torso = w.phys.model.body(w.spec.torso_body).id
    x_end_ms = 1000.0 * w.gait.p.sagittal_swing_s[1]
    applied = 0
    for k in range(150):  # marking time the table answers d = 0 throughout: a 1.5 N s push backward makes it step
        w.phys.data.xfrc_applied[torso, 0] = -15.0 if 50 <= k < 60 else 0.0
        tp_ms, support = 1000.0 * w.gait.state.tp_s, w.gait.support
        w.tick()
        d = w.last.control.d
        if d != 0 and w.gait.support == support:  # no switch this tick (a switch resets the target)
            d_applied = w.gait.state.d_applied
            assert d_applied == (0.0 if tp_ms >= x_end_ms - 1e-6 else d)
            target = w.last.w_est_mm + d_applied * SWING_STEP_MM
            assert w.gait.w_target_mm == pytest.approx(target, abs=1e-9) or \
                abs(w.gait.w_target_mm) == pytest.approx(1000 * w.gait.p.max_x_m)  # or at the placement limit
            assert w.loop._last_d_mm == d_applied * SWING_STEP_MM
            applied += d_applied != 0.0
    assert applied > 0
    assert w.phys.warnings() == {}


def test_a_step_episode_makes_no_mujoco_warning():
    from sim3d.scenario import ControllerChoice, make_walker

    scen = step_obstacle.StepObstacle(height_mm=14.0, duration_s=3.0)
    w = make_walker(scen, "nao_like", ControllerChoice("on"), seed=1)
    for k in range(300):
        scen.before_tick(w, k)
        if w.tick() or scen.after_tick(w, k):
            break
    assert scen.extras["first_contact_s"] is not None  # it met the step
    assert w.phys.warnings() == {}


# ---------------------------------------------------------------------------------------------------------------
# the step experiment's outcome (issue 19)


def _run_step(scen, controller="on", seed=0, robot="nao_like"):
    """Run a step episode tick by tick as run_episode does, with the soles' foremost x over the run (truth)."""
    from sim3d.scenario import ControllerChoice, make_walker

    w = make_walker(scen, robot, ControllerChoice(controller), seed=seed)
    front_x, side_y = -np.inf, 0.0
    for k in range(int(round(scen.duration_s / w.spec.control_dt_s))):
        scen.before_tick(w, k)
        fallen = w.tick()
        corners = w.phys.sole_corners_m()
        front_x = max(front_x, float(corners[:, 0, :].max()))
        side_y = max(side_y, float(np.abs(corners[:, 1, :]).max()))
        if scen.after_tick(w, k) or fallen:
            break
    outcome, where = scen.outcome(w)
    w.side_y_m = side_y  # the soles' farthest reach to either side of the path (truth)
    return w, outcome, where, front_x


def test_the_step_is_a_platform_no_walk_of_the_run_leaves():
    """At 2 mm (8 s at 100 mm/s, the default) no sole goes past the far edge or a side, and the platform is longer
    than twice the commanded walk and as wide either side; the outcome is climbed with both feet on top, or a fall.
    (The Cycloid-like veers most: 0.3 m sideways in 8 s, beyond the 400 x 600 mm step of old.)"""
    scen = step_obstacle.StepObstacle(height_mm=2.0)
    w, outcome, where, front_x = _run_step(scen, seed=20000, robot="cycloid_like")
    e = scen.extras
    far_x = e["edge_x_m"] + 1e-3 * e["step_length_mm"]
    assert e["step_length_mm"] >= 2 * scen.speed_mm_s * scen.duration_s and not e["plank"]
    assert e["step_half_width_mm"] == e["step_length_mm"]
    assert front_x < far_x - 0.5 and w.side_y_m < 1e-3 * e["step_half_width_mm"] - 0.5
    assert e["stepped_off_s"] is None
    assert outcome in ("climbed", "fell"), outcome
    if outcome == "climbed":
        assert e["on_top_s"] is not None and scen.both_on_top(w.phys.sole_corners_m())
    else:
        assert where in ("near_edge", "on_top", "elsewhere")


def test_a_plank_is_stepped_up_onto_and_down_from():
    """--step-length makes a plank: a trial that does not fall first gets both feet on top, then a sole past the
    far edge (recorded when the soles' truth says so, not before)."""
    down = []
    for seed in range(3):
        scen = step_obstacle.StepObstacle(height_mm=2.0, length_mm=300.0, distance_mm=0.0, duration_s=6.0)
        w, outcome, where, front_x = _run_step(scen, controller="off", seed=seed)
        e = scen.extras
        far_x = e["edge_x_m"] + 0.3
        assert e["plank"] and e["step_length_mm"] == pytest.approx(300.0)
        assert (e["stepped_off_s"] is not None) == (front_x > far_x)
        if e["stepped_off_s"] is not None:
            assert e["on_top_s"] is not None and e["on_top_s"] < e["stepped_off_s"]
            down.append(seed)
        if outcome == "fell":
            assert where in ("near_edge", "far_edge", "on_top", "elsewhere")
    assert down, "no plank trial stepped down"


def test_a_high_step_open_loop_is_stalled_or_fell_never_climbed_without_both_feet_on_top():
    scen = step_obstacle.StepObstacle(height_mm=20.0, duration_s=5.0)
    w, outcome, where, _ = _run_step(scen, controller="off", seed=2)
    assert outcome in ("stalled", "fell", "climbed")
    if outcome == "climbed":
        assert scen.extras["on_top_s"] is not None and scen.both_on_top(w.phys.sole_corners_m())
    else:
        assert scen.extras["on_top_s"] is None or outcome == "fell"
    if outcome == "stalled":  # stopped at the riser: the CoM behind the edge, no sole fully on top
        assert scen.extras["end_com_past_edge_mm"] < 100.0


def test_outcome_and_fall_place_are_judged_from_the_soles_corners():
    """Synthetic corners ((2, 3, 4): foot, axis, corner) against a 10 mm step whose edge is at x = 0.2 m."""
    scen = step_obstacle.StepObstacle(height_mm=10.0, length_mm=400.0, distance_mm=0.0)
    scen._box = object()  # a step is there
    scen._edge_x_m, scen._far_x_m, scen._half_width_m = 0.2, 0.6, 0.3
    scen.extras.update(first_contact_s=None, on_top_s=None)  # not yet at the step

    def corners(x_rear, x_front, z=0.010):  # both feet alike, 100 mm apart in y
        x = np.array([x_front, x_front, x_rear, x_rear])
        return np.stack([np.stack([x, y, np.full(4, z)]) for y in (np.array([.1, .05, .1, .05]),
                                                                  -np.array([.1, .05, .1, .05]))])

    assert scen.both_on_top(corners(0.25, 0.4)) and scen.fall_place(corners(0.25, 0.4)) == "on_top"
    assert not scen.both_on_top(corners(0.15, 0.3)) and scen.fall_place(corners(0.15, 0.3)) == "near_edge"
    assert scen.fall_place(corners(0.0, 0.185)) == "near_edge"  # the toe 15 mm behind the riser
    assert scen.fall_place(corners(0.0, 0.17, z=0.0)) == "elsewhere"  # 30 mm behind it: beyond EDGE_BAND_MM
    scen.extras["first_contact_s"] = 1.0  # ... unless it had met the riser and never got on top (stopped there)
    assert scen.fall_place(corners(0.0, 0.17, z=0.0)) == "near_edge"
    scen.extras["on_top_s"] = 2.0  # it had climbed: a fall back there is no longer at the edge
    assert scen.fall_place(corners(0.0, 0.17, z=0.0)) == "elsewhere"
    scen.extras.update(first_contact_s=None, on_top_s=None)
    assert scen.fall_place(corners(-0.1, 0.05, z=0.0)) == "elsewhere"  # on the floor, 150 mm before the edge
    assert scen.fall_place(corners(0.55, 0.7, z=0.0)) == "far_edge"
    assert not scen.both_on_top(corners(0.25, 0.4, z=0.005))  # below the top: not on it
    scen._half_width_m = 0.08  # a sole beside the step, on the floor
    assert not scen.both_on_top(corners(0.25, 0.4)) and scen.fall_place(corners(0.25, 0.4, z=0.0)) == "elsewhere"
    scen._half_width_m = 0.3
    scen.length_mm = None  # a platform has no far edge to fall at
    assert scen.fall_place(corners(0.65, 0.8, z=0.0)) == "elsewhere"


def _rows(chunks, path, column):
    """(sim_time in ns, values of `column`) of an entity's per-tick rows (rrd_read.temporal's, read as integers: a
    3 s run has times such as 1599999999 ns, which datetime's microseconds cannot hold)."""
    batches = [c.to_record_batch() for c in chunks[path] if not c.is_static]
    return ([t.value for b in batches for t in b.column("sim_time")],
            [v for b in batches for v in b.column(column).to_pylist()])


def test_the_rrd_has_the_events_the_sensed_cop_and_the_gait_series(tmp_path, capsys):
    rrd = tmp_path / "step.rrd"
    out = run_json(step_obstacle.main, ["--height", "8", "--duration", "3", "--rrd", str(rrd)], capsys)
    chunks = entities(rrd)
    _, texts = _rows(chunks, slog.EVENTS, "TextLog:text")
    texts = [t[0] for t in texts]
    assert any(t.startswith("first contact with the step") for t in texts), texts
    assert any(t.startswith("fell") for t in texts) == out["fell"], texts
    assert any("both feet on top" in t for t in texts) == (out["on_top_s"] is not None), texts
    assert texts[-1].startswith(f"outcome: {out['outcome']}"), texts
    est_t, _ = _rows(chunks, slog.X_EST, "Scalars:scalars")
    tilt_t, _ = _rows(chunks, slog.TORSO_TILT, "Scalars:scalars")
    cop_t, cop = _rows(chunks, slog.COP, "Points3D:positions")
    true_t, true_cop = _rows(chunks, slog.COP_TRUE, "Points3D:positions")
    assert cop_t == est_t and true_t == tilt_t  # sensed: the readings' time; true: the state's
    cop, true_cop = np.array([p[0] for p in cop]), np.array([p[0] for p in true_cop])
    both = ~np.isnan(cop[1:, 0]) & ~np.isnan(true_cop[:-1, 0])  # the same state: the readings one tick on
    assert both.sum() > 100
    assert np.median(np.linalg.norm(cop[1:][both, :2] - true_cop[:-1][both, :2], axis=1)) < 0.03  # 30 mm
    _, support = _rows(chunks, slog.SUPPORT, "Scalars:scalars")
    _, command = _rows(chunks, slog.WALK_COMMAND, "Scalars:scalars")
    assert {v[0] for v in support} == {1.0, -1.0} and {v[0] for v in command} == {100.0}
