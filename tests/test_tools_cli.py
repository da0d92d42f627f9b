"""The learner tools and the Fig 9 script in tools/: a bad flag, an output that cannot be written or a missing
2011 table gives one line on stderr and exit status 2, before any training or evaluation starts."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from cli_check import one_line_error

from lipctl.qlearning import MAX_TRAINING_TRIALS

MAX_TRIALS_TEXT = f"{MAX_TRAINING_TRIALS:,}"

CASES = [
    ("lip_impulse_eval", ["--n", "-3"], "--n: must be >= 1"),
    ("lip_impulse_eval", ["--seed", "-1"], "--seed: must be >= 0"),
    ("lip_impulse_eval", ["--trials", "0"], "--trials: must be >= 1"),
    ("lip_impulse_eval", ["--trials", "100000000000000000000"], f"--trials: must be at most {MAX_TRIALS_TEXT}"),
    ("train_all", ["--out-dir", "o", "--foot-trials", str(2 * MAX_TRAINING_TRIALS)],
     f"--foot-trials: must be at most {MAX_TRIALS_TEXT}"),
    ("lip_walk_eval", ["--n", "0"], "--n: must be >= 1"),
    ("foot_trials_convergence", ["--max-trials", "3000000"], "--max-trials must be 1,000,000 times a power of two"),
    ("foot_trials_convergence", ["--robots", "asimo"], "unknown robot ['asimo']"),
    ("foot_trials_convergence", ["--lip", "both2"], "invalid choice: 'both2'"),
    ("lip_walk_eval", ["--seed", "x"], "expected a whole number"),
    ("bench_learner", ["--robot", "asimo"], "invalid choice: 'asimo'"),
    ("bench_learner", ["--goal", "dance"], "invalid choice: 'dance'"),
    ("train_all", ["--out-dir", "o", "--foot-trials", "0"], "--foot-trials: must be >= 1"),
    ("train_all", ["--out-dir", "/proc/no/such"], "--out-dir '/proc/no/such' is not writable"),
    ("lip_learning_curves", ["--trials", "-1"], "--trials: must be >= 1"),
    ("lip_learning_curves", ["--robot", "asimo"], "invalid choice: 'asimo'"),
    # the defaults would train 16 x 100,000 trials before the figure: the path is checked first
    ("lip_learning_curves", ["--plot", "/proc/fig.png"], "--plot: cannot write '/proc/fig.png'"),
    ("fig9_estimate", ["--out", "/proc/fig9.png"], "--out: cannot write '/proc/fig9.png'"),
    ("fig9_estimate", ["--seed", "-1"], "--seed: must be >= 0"),
    ("fig9_estimate", ["--seconds", "inf"], "--seconds must exceed --skip-s"),
    ("fig9_estimate", ["--skip-s", "nan"], "--seconds must exceed --skip-s"),
    ("fig9_estimate", ["--push-n", "inf"], "all finite"),
    ("fig9_estimate", ["--push-every-s", "inf"], "all finite"),
    ("edge_bias", ["--robot", "asimo"], "unknown robot 'asimo'"),
    ("edge_bias", ["--height", "-1"], "--height must be in [0, 100] mm"),
    ("edge_bias", ["--controllers", "bogus"], "'bogus' is neither"),
    ("edge_bias", ["--seeds", "0"], "--seeds: must be >= 1"),
    ("stall_pitch", ["--robot", "asimo"], "unknown robot 'asimo'"),
    ("stall_pitch", ["--controllers", "bogus"], "'bogus' is neither"),
    ("stall_pitch", ["--height", "0"], "--height: must be a positive number"),
    ("gyro_bias_probe", ["--bias", "99"], "--bias must be within +-90 deg/s"),
    ("gyro_bias_probe", ["--seconds", "0"], "--seconds: must be a positive number"),
    ("lip_counterfactual", ["--out", "o", "--heights", "14:12:2"], "--heights must be START:STOP:STEP"),
    ("lip_counterfactual", ["--out", "o", "--probe-json", "/no/such.json"], "--probe-json /no/such.json: cannot read"),
    ("lip_counterfactual", ["--out", "/proc/no/such"], "--out '/proc/no/such' is not writable"),
    ("lip_counterfactual", ["--robot", "asimo", "--out", "o"], "invalid choice: 'asimo'"),
    ("lip_counterfactual", ["--out", "/no/such/run", "--report-only"], "--report-only: no earlier run"),
    ("foot_landing", ["--ticks", "2:1"], "--ticks: must be A:B seconds"),
    ("paired_falls", ["/no/such"], "cannot read /no/such/trials.csv"),
    ("foot_landing", ["--push", "push_forward"], "--push and --impulse go together"),
    ("foot_landing", ["--push", "push", "--impulse", "1.4"], "use --goal balance"),
    ("foot_landing", ["--ticks", "x"], "--ticks: must be A:B seconds"),
    ("ankle_swap", ["--a", "on+foot"], "--a on+foot: an ankle-only table is needed"),
    ("ankle_swap", ["--b", "off"], "--b off: an ankle-only table is needed"),
    ("ankle_swap", ["--heights", "14:12:2"], "--heights must be START:STOP:STEP"),
    ("ankle_swap", ["--json", "/no/such/x.json"], "--json: cannot write '/no/such/x.json'"),
    ("ankle_swap", ["--ahead-mm", "0"], "--ahead-mm: must be a positive number"),
    ("ankle_swap", ["--trials", "10000"], "--trials must be below 10000"),
    ("ankle_swap", ["--plot", "fig.xyz"], "--plot: matplotlib cannot write '.xyz'"),
    ("scenario_speed", ["--robots", "asimo"], "unknown robot 'asimo'"),
    ("scenario_speed", ["--speeds", "0"], "--speeds must be non-zero"),
    ("scenario_speed", ["--speeds", "x"], "--speeds must be a comma list of numbers"),
    ("scenario_speed", ["--from-s", "5", "--to-s", "4"], "--from-s and --to-s must satisfy"),
    ("scenario_speed", ["--controllers", "paper"], "--allow-mismatch runs it anyway"),
    ("speed_counterfactual", [], "the following arguments are required: --scale"),
    ("speed_counterfactual", ["--scale", "9"], "--scale must be at most 5"),
    ("speed_counterfactual", ["--scale", "1.8", "--trials", "10000"], "--trials must be below 10000"),
    ("speed_counterfactual", ["--scale", "0"], "--scale: must be a positive number"),
    ("speed_counterfactual", ["--scale", "1.8", "--controllers", "bogus"], "'bogus' is neither"),
    ("speed_counterfactual", ["--scale", "1.8", "--json", "/no/such/x.json"], "--json: cannot write"),
    ("armature_counterfactual", [], "the following arguments are required: --armature"),
    ("armature_counterfactual", ["--armature", "2"], "--armature must be in [0, 1] kg m^2"),
    ("armature_counterfactual", ["--armature", "nan"], "--armature must be in [0, 1] kg m^2"),
    ("armature_counterfactual", ["--armature", "0.003", "--joints", "elbow_knee"], "matches no hinge joint"),
    ("armature_counterfactual", ["--armature", "0.003", "--joints", "("], "--joints: not a regular expression"),
    ("armature_counterfactual", ["--armature", "0.003", "--speed", "-900"], "--speed must be within +-300"),
    ("armature_counterfactual", ["--armature", "0.003", "--seconds", "0.001"], "--seconds must be in [0.01, "),
    ("armature_counterfactual", ["--armature", "0.003", "--gait", "cycle_s=-1"], "--gait: cycle_s must be positive"),
    ("armature_counterfactual", ["--armature", "0.003", "--gait", "bogus=1"], "--gait wants NAME=VALUE"),
    ("armature_counterfactual", ["--armature", "0.003", "--json", "/no/such/x.json"], "--json: cannot write"),
]


def test_edge_bias_sorts_the_ticks_by_what_the_support_sole_touches():
    """tools/edge_bias.py on one 2 mm step trial: ticks on the floor, across the edge and on the step, and the x
    estimate tracks MuJoCo's on the floor within the README's 1.1 mm RMS."""
    from tools.edge_bias import episode_rows, summary

    rows, fell = episode_rows("nao_like", 2.0, 0, "off")
    s = summary(rows)
    assert not fell
    assert {"floor", "straddle", "step"} <= set(s)
    assert s["straddle"]["ticks"] > 20 and s["floor"]["x_rms_mm"] < 1.1


def test_edge_bias_interval_resamples_whole_episodes():
    """tools.edge_bias's seed bootstrap: one episode's ticks move together, so one long biased episode among short
    unbiased ones widens the interval as far as the episode count, not the tick count, says."""
    from tools.edge_bias import seed_bootstrap_mean

    same = seed_bootstrap_mean(np.repeat([0, 1, 2], 50), np.full(150, -1.0))
    assert same == pytest.approx((-1.0, -1.0))
    seeds = np.concatenate([np.zeros(1000), np.repeat(np.arange(1, 10), 10)])
    values = np.concatenate([np.full(1000, 2.0), np.zeros(90)])
    lo, hi = seed_bootstrap_mean(seeds, values)
    assert lo < 0.5 and hi == pytest.approx(2.0, abs=0.1)  # per tick the mean is 1.83 +- ~0.02


def test_ankle_swap_replaces_c_only_where_its_rule_says():
    """tools.ankle_swap's counterfactual table: the other table's c (looked up at the same walk phase in its own
    period) exactly where the rule picks a state, its own (c, d) elsewhere; the regions' bounds."""
    from lipctl.policy import shipped_policy
    from tools.ankle_swap import SwappedPolicy, region_of, replacement_rule

    own, other = (shipped_policy("nao_like", "forward", True, lip) for lip in ("identified", "paper"))
    assert own.meta.period_ms != other.meta.period_ms  # the phase conversion is exercised
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(-30, 30, 400), rng.uniform(-200, 200, 400), rng.uniform(-40, 40, 400),
                              rng.uniform(0, own.meta.period_ms, 400)])
    swapped = SwappedPolicy(own, other, replacement_rule("A heel off", 5.0))
    differ = 0
    for x, xd, w, t in states:
        c_own, d_own = own.action(x, xd, w, t)
        c_other = other.action(x, xd, w, t * other.meta.period_ms / own.meta.period_ms)[0]
        expect = c_other if (x >= 5.0 and c_own == -1) else c_own
        assert swapped.action(x, xd, w, t) == (expect, d_own)
        differ += expect != c_own
    assert differ > 0  # the tables disagree somewhere the rule reaches
    assert [region_of(x, 5.0) for x in (-5.1, -5.0, 4.9, 5.0)] == [0, 1, 1, 2]
    with pytest.raises(ValueError, match="unknown counterfactual"):
        replacement_rule("B middle", 5.0)


def test_ankle_swap_runs_the_sweeps_trials(tmp_path, capsys):
    """tools.ankle_swap on one 12 mm trial: its A and B runs are the plain episodes of sim3d.fall_curve's seed (the
    same fall or not), the JSON holds every run's outcome, and only A and B count ticks (the riser was reached)."""
    import json

    from sim3d.fall_curve import trial_seed
    from sim3d.scenario import ControllerChoice, run_episode
    from sim3d.step_obstacle import StepObstacle
    from tools.ankle_swap import COUNTERFACTUALS, main

    out = tmp_path / "swap.json"
    assert main(["--heights", "12", "--trials", "1", "--no-progress", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    seed = trial_seed(0, 0, 0)  # the sweep's seed 0, level 0, trial 0
    for run, name in (("A", "on"), ("B", "paper")):
        plain = run_episode(StepObstacle(height_mm=12.0), "nao_like", ControllerChoice.parse(name, allow_mismatch=True),
                            seed=seed)
        assert data["counterfactuals"][run]["fell"] == [[0, 0, plain.fell]]
        assert data["same_states"][run]["all"]["ticks"] > 50
    assert set(data["counterfactuals"]) == {"A", "B", *COUNTERFACTUALS}
    assert "command: python -m tools.ankle_swap" in capsys.readouterr().out


def test_scenario_speed_measures_the_com_over_the_ground():
    """tools.scenario_speed: the open loop's CoM advances at the commanded speed within 10 %, forward and backward:
    the speed scales are calibrated on the loop the scenarios run (sim3d.control.controller.open_loop). Until
    2026-12-24 they were calibrated on the gait alone and this walked at 76 mm/s of 100."""
    from tools.scenario_speed import com_speed_mm_s

    for robot in ("nao_like", "cycloid_like"):
        fwd, fell = com_speed_mm_s(robot, "off", 100.0, 0, 3.0, 6.0)
        back, fell_back = com_speed_mm_s(robot, "off", -100.0, 0, 3.0, 6.0)
        assert not (fell or fell_back)
        assert fwd == pytest.approx(100.0, rel=0.1) and back == pytest.approx(-100.0, rel=0.1), (robot, fwd, back)


def test_speed_counterfactual_sets_the_scale_of_one_robot_only():
    """tools.speed_counterfactual's override: the named robot's walkers get the scale, the other robot's keep the
    shipped one, and None puts the shipped gait back."""
    from sim3d.control.gait import GAIT_PRESETS
    from sim3d.scenario import ControllerChoice, Scenario, make_walker
    from tools.speed_counterfactual import _use_scale

    def scale_of(robot: str) -> float:
        walker = make_walker(Scenario(duration_s=0.1), robot, ControllerChoice.parse("off"), 0)
        return walker.gait.p.speed_scale_forward

    try:
        _use_scale("nao_like", 1.8)
        assert scale_of("nao_like") == 1.8
        assert scale_of("cycloid_like") == GAIT_PRESETS["cycloid_like"]["speed_scale_forward"]
    finally:
        _use_scale("nao_like", None)
    assert scale_of("nao_like") == GAIT_PRESETS["nao_like"]["speed_scale_forward"]


def test_armature_counterfactual_changes_one_robots_matched_joints_only():
    """tools.armature_counterfactual's override: the named robot's walkers get the armature on the matched hinge
    joints and the gait override, every other joint, and the other robot, keep the shipped model; _restore puts
    it back."""
    from sim3d.control.gait import GAIT_PRESETS
    from sim3d.scenario import ControllerChoice, Scenario, make_walker
    from tools.armature_counterfactual import _restore, _use_overrides

    def walker(robot: str):  # noqa: ANN202
        return make_walker(Scenario(duration_s=0.1), robot, ControllerChoice.parse("off"), 0)

    shipped = walker("cycloid_like").phys.model.dof_armature.copy()
    try:
        _use_overrides("cycloid_like", "knee", 0.003, {"speed_scale_forward": 1.3})
        w = walker("cycloid_like")
        m = w.phys.model
        knees = [m.jnt_dofadr[m.joint(f"{s}_knee").id] for s in "lr"]
        assert np.allclose(m.dof_armature[knees], 0.003)
        others = np.setdiff1d(np.arange(m.nv), knees)
        assert np.array_equal(m.dof_armature[others], shipped[others])
        assert w.gait.p.speed_scale_forward == 1.3
        nao = walker("nao_like")
        assert nao.gait.p.speed_scale_forward == GAIT_PRESETS["nao_like"]["speed_scale_forward"]
        assert not np.isclose(nao.phys.model.dof_armature, 0.003).any()
    finally:
        _restore()
    again = walker("cycloid_like")
    assert np.array_equal(again.phys.model.dof_armature, shipped)
    assert again.gait.p.speed_scale_forward == GAIT_PRESETS["cycloid_like"]["speed_scale_forward"]


def tool_error(tool: str, argv: list[str], capsys) -> str:  # noqa: ANN001
    """Run tools.<tool>.main(argv): one stderr line naming the tool and exit status 2 (cli_check), returned."""
    err = one_line_error(importlib.import_module(f"tools.{tool}").main, argv, capsys)
    assert err.startswith(f"{tool}: error: "), err
    return err


@pytest.mark.parametrize(("tool", "argv", "msg"), CASES, ids=[f"{t}{' '.join(a)}" for t, a, _ in CASES])
def test_bad_input_one_line_exit_2(tool, argv, msg, capsys):
    assert msg in tool_error(tool, argv, capsys)


@pytest.mark.parametrize("tool", ["lip_impulse_eval", "lip_walk_eval"])
def test_a_missing_2011_table_is_one_line(tool, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(importlib.import_module(f"tools.{tool}"), "RL_PATH", tmp_path / "controller.rl")
    argv = ["--n", "1", *(["--big-trials", "0"] if tool == "lip_impulse_eval" else [])]
    assert "controller.rl: cannot read" in tool_error(tool, argv, capsys)
    err = tool_error(tool, [*argv, "--rl-table", str(tmp_path / "elsewhere.rl")], capsys)
    assert "elsewhere.rl: cannot read" in err and "rUNSWift's 2014 code release (GPL-2)" in err and "--rl-table" in err


@pytest.mark.parametrize(("tool", "flag"), [("lip_learning_curves", "--plot"), ("fig9_estimate", "--out")])
def test_an_image_type_matplotlib_cannot_write_is_refused_up_front(tool, flag, tmp_path, capsys):
    assert "matplotlib cannot write '.xyz'" in tool_error(tool, [flag, str(tmp_path / "figure.xyz")], capsys)
    assert list(tmp_path.iterdir()) == []  # the probe left nothing behind


def test_paired_falls_counts_the_trials_only_one_controller_fell_in(tmp_path):
    from tools.paired_falls import mcnemar, read_falls, report

    rows = ["controller,foot_placement,level,seed,outcome"]
    for seed in range(10):  # 'on' falls on seeds 0-1, 'x' on seeds 1-9: 1 trial only 'on' fell in, 8 only 'x'
        rows.append(f"on,0,1.5,{seed},{'fell' if seed < 2 else 'survived'}")
        rows.append(f"x,1,1.5,{seed},{'fell' if seed >= 1 else 'survived'}")
    (tmp_path / "trials.csv").write_text("\n".join(rows) + "\n")
    falls = read_falls(tmp_path / "trials.csv")
    assert set(falls) == {"on", "x+foot"}
    b, c, p = mcnemar(falls["on"], falls["x+foot"])
    assert (b, c) == (1, 8) and p == pytest.approx(2 * 10 / 2**9)  # P(<= 1 of 9) twice
    assert any("x+foot" in line and "9 / 10" in line for line in report(falls, "on"))


def test_lip_impulse_eval_on_the_identified_lips_needs_no_2011_table(tmp_path, monkeypatch, capsys):
    from tools import lip_impulse_eval

    monkeypatch.setattr(lip_impulse_eval, "RL_PATH", tmp_path / "controller.rl")  # absent: not needed here
    assert lip_impulse_eval.main(["--identified", "--n", "20"]) == 0
    out = capsys.readouterr().out
    assert out.count("the identified LIP (h ") == 2 and "| push mm/s | none | ankle | foot |" in out
    rows = [line for line in out.splitlines() if line.startswith("| 100 |")]
    assert len(rows) == 2 and all(cell.strip().startswith("1.00") for r in rows for cell in r.split("|")[3:5])
