"""Policy files: round trip, each corruption error, the 2011 .rl import, the shipped tables."""

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lipctl.evaluate import impulse_table, lookup
from lipctl.identified import read_lip_file, shipped_lip_path
from lipctl.mdp import GOALS, RewardSpec
from lipctl.params import RL_PATH, ROBOT_PRESETS, robot_preset
from lipctl.policy import Policy, PolicyError, d_window_ms, shipped_policy
from lipctl.policy_file import load_policy
from lipctl.qlearning import train
from lipctl.rl2011 import load_rl
from lipctl.train import FOOT_TRIALS, PAPER_TRIALS

NAO = robot_preset("nao_like")
RL = RL_PATH  # ../shared/reference/runswift2014-controller.rl beside the checkout (not shipped in the repo)
needs_rl = pytest.mark.skipif(not RL.exists(), reason=f"reference table {RL} not present beside the checkout")


@pytest.fixture(scope="module")
def small_policy():
    spec = RewardSpec.for_goal("forward", 150.0)
    res = train(NAO, spec, False, 300, seed=2)
    return Policy.from_training(res, "nao_like", spec, NAO)


def test_round_trip(tmp_path, small_policy):
    f = tmp_path / "p.npz"
    small_policy.save(f, include_q=True)
    p = load_policy(f)
    assert np.array_equal(p.c, small_policy.c) and np.array_equal(p.d, small_policy.d)
    assert p.meta == small_policy.meta
    assert p.meta.velocity_mm_s == 150.0 and p.meta.goal == "forward" and not p.meta.ankle_only
    assert p.meta.trials == 300 and p.meta.seed == 2 and len(p.meta.curve_trials) == 100
    assert p.q.dtype == np.float16 and p.q.shape == small_policy.q.shape
    x, xd, w, t = 12.0, -40.0, 3.0, 130.0
    assert p.action(x, xd, w, t) == small_policy.action(x, xd, w, t)
    small_policy.save(f)
    assert load_policy(f).q is None


def _resave(src: Path, dst: Path, **changes):
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"][()]))
    for k, v in changes.items():
        if k in ("c", "d"):
            arrays[k] = v
        else:
            meta[k] = v
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(dst, **arrays)


def test_corruptions_raise_policy_error_naming_file(tmp_path, small_policy):
    good = tmp_path / "good.npz"
    small_policy.save(good)
    data = good.read_bytes()
    cases = {}
    (tmp_path / "trunc.npz").write_bytes(data[: len(data) // 2])
    cases["trunc.npz"] = "truncated or corrupt"
    (tmp_path / "noise.npz").write_bytes(bytes(range(256)) * 10)
    cases["noise.npz"] = "not a policy file"
    (tmp_path / "text.npz").write_text("a text file is not taken for a pickle\n")
    cases["text.npz"] = "not a policy file"
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(flipped))
    cases["flip.npz"] = "flip.npz"
    _resave(good, tmp_path / "version.npz", format_version=99)
    cases["version.npz"] = "format version 99"
    g = small_policy.meta.grid.to_dict()
    g["xdot_mm_s"]["n"] = 21
    _resave(good, tmp_path / "bins.npz", grid=g)
    cases["bins.npz"] = "the bins give"
    _resave(good, tmp_path / "values.npz", c=np.full(small_policy.c.shape, 3, np.int8))
    cases["values.npz"] = "outside"
    _resave(good, tmp_path / "mode.npz", ankle_only=True)
    cases["mode.npz"] = "ankle_only"
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    cases["other.npz"] = "missing"
    cases["absent.npz"] = "no such file"
    for name, msg in cases.items():
        with pytest.raises(PolicyError, match=msg) as e:
            load_policy(tmp_path / name)
        assert name in str(e.value)
    with pytest.raises(PolicyError, match="asked for 'balance'"):
        load_policy(good, goal="balance")


# hand-read from runswift2014-controller.rl: goal x xdot t action
HAND_LINES = [
    ("backward", -50, -250, 0, 0),
    ("backward", -50, -250, 60, -1),
    ("backward", -50, -250, 220, 1),
    ("balance", 0, 0, 0, 0),
    ("balance", 0, 25, 40, 1),
    ("balance", 0, 25, 240, 0),
    ("balance", 0, 25, 460, 1),
    ("balance", -50, 250, 480, 0),
    ("forward", 0, 100, 60, -1),
    ("forward", 0, 100, 120, 0),
]


@needs_rl
def test_rl_import_matches_hand_read_lines():
    pols = {g: load_policy(RL, goal=g) for g in GOALS}
    for goal, x, xd, t, c in HAND_LINES:
        p = pols[goal]
        # the table as the robot read it (lipctl.rl2011): one cell more below x and x-dot
        assert p.c[(x + 50) // 5 + 1, (xd + 250) // 25 + 1, 0, t // 20] == c, (goal, x, xd, t)
        if t < 480:
            assert p.action(x + 4.0, xd + 20.0, 99.0, t + 19.0) == (c, 0)  # truncated to the listed value; w ignored
    bal = pols["balance"]
    assert bal.meta.ankle_only and bal.meta.grid.shape == (22, 22, 1, 25) and bal.meta.outside == "zero"
    assert bal.action(0.0, 25.0, 0.0, 475.0) == (int(bal.c[11, 12, 0, 23]), 0)  # truncated t: the line t = 460
    assert bal.action(0.0, 280.0, 0.0, 40.0) == (0, 0)  # off the grid (x-dot cell 21): action 0
    assert bal.action(0.0, 25.0, 0.0, 40.0 + 480.0) == (1, 0)  # t wraps


@needs_rl
def test_rl_import_errors(tmp_path):
    lines = RL.read_text().splitlines()
    (tmp_path / "short.rl").write_text("\n".join(lines[:5000]) + "\n")
    with pytest.raises(PolicyError, match="short.rl.*missing"):
        load_rl(tmp_path / "short.rl")
    bad = list(lines)
    bad[20] = "1 3 0 0 0"  # x not on the 5 mm grid
    (tmp_path / "bad.rl").write_text("\n".join(bad))
    with pytest.raises(PolicyError, match=r"bad.rl:21: value off the grid"):
        load_rl(tmp_path / "bad.rl")
    shutil.copy(RL, tmp_path / "ok.rl")
    with pytest.raises(ValueError, match="valid goals"):
        load_policy(tmp_path / "ok.rl", goal="sideways")


def _policies_for_lookup(which: str, small: Policy) -> list[Policy]:
    if which == "2011":
        if not RL.exists():
            pytest.skip(f"reference table {RL} not present beside the checkout")
        return [load_policy(RL, goal="balance")]
    zero = Policy(small.c, small.d, replace(small.meta, outside="zero"))  # the 2011 table's rule, in the repo
    return [small, zero]


@pytest.mark.parametrize("which", ["in repo", "2011"])
def test_compiled_lookup_agrees_with_policy_action(small_policy, which):
    rng = np.random.default_rng(0)
    for pol in _policies_for_lookup(which, small_policy):
        c, d, g = pol.c.ravel(), pol.d.ravel(), pol.meta.grid.as_array()
        zero = pol.meta.outside == "zero"
        for _ in range(500):
            x, xd, w, t = rng.uniform(-60, 60), rng.uniform(-320, 320), rng.uniform(-60, 60), rng.uniform(0, 480)
            assert lookup(c, d, g, zero, 480.0, d_window_ms(None), x, xd, w, t) == pol.action(x, xd, w, t)


@pytest.mark.parametrize("robot", sorted(ROBOT_PRESETS))
def test_shipped_policies_load(robot):
    for goal in GOALS:
        for ankle_only in (True, False):
            p = shipped_policy(robot, goal, ankle_only)
            assert p.meta.robot == robot and p.meta.goal == goal and p.meta.ankle_only == ankle_only
            assert p.meta.foot_mm == ROBOT_PRESETS[robot].foot_mm and p.meta.h_mm == ROBOT_PRESETS[robot].h_mm
            assert p.meta.trials >= PAPER_TRIALS and p.meta.seed == 0
            assert p.meta.velocity_mm_s == {"balance": 0.0, "forward": 100.0, "backward": -100.0}[goal]


@pytest.mark.parametrize("robot", sorted(ROBOT_PRESETS))
def test_shipped_balance_recovers_from_pushes_far_more_often_than_no_control(robot):
    params = robot_preset(robot)
    policy = shipped_policy(robot, "balance", True)
    # 200 trials of 3 s per push, both controllers on the same start states (a fresh default_rng(5) per push)
    table = impulse_table({"policy": policy, "none": None}, params, (150.0, 200.0), 200,
                          lambda j: np.random.default_rng(5))
    rate = {dv: (table["policy"][dv]["survival"], table["none"][dv]["survival"]) for dv in (150.0, 200.0)}
    # c = 0 with the mirrored swing foot (w = x) survives many 150 mm/s pushes (the LIP walks off);
    # the policy must survive at least as often there, and far more often at 200 mm/s
    assert rate[150.0][0] >= 0.95 and rate[150.0][0] >= rate[150.0][1], rate
    assert rate[200.0][0] >= 0.9 and rate[200.0][1] <= 0.6, rate


@pytest.mark.parametrize("lip", ["paper", "identified"])
@pytest.mark.parametrize("robot", sorted(ROBOT_PRESETS))
def test_shipped_foot_tables_recover_in_their_own_lip_at_least_as_often_as_the_ankle_only_ones(robot, lip):
    """The ankle + foot mode can do what the ankle-only one does (bar following the mirror at 5 mm a tick), so a
    table learnt long enough must not lose to the ankle-only one after a push in the LIP both were trained on; at
    1,000,000 trials the balance tables did at 300 mm/s (0.36 against 0.64 on the identified Cycloid-like LIP:
    tools/foot_trials_convergence.py, which this repeats for the shipped tables)."""
    params = robot_preset(robot) if lip == "paper" else read_lip_file(shipped_lip_path(robot), robot).params
    foot = shipped_policy(robot, "balance", False, lip=lip)
    assert foot.meta.trials == FOOT_TRIALS
    pushes = (200.0, 250.0, 300.0)
    table = impulse_table({"foot": foot, "ankle": shipped_policy(robot, "balance", True, lip=lip)}, params, pushes,
                          400, lambda j: np.random.default_rng([0, j, len(robot)]))
    kept = {k: [table[k][p]["survival"] for p in pushes] for k in table}
    assert all(f >= a for f, a in zip(kept["foot"], kept["ankle"], strict=True)), kept
    assert 0.0 < kept["ankle"][-1] < 1.0, kept  # 300 mm/s is hard enough to tell them apart, not beyond both


def test_shipped_policy_bad_names():
    with pytest.raises(KeyError, match="valid robots"):
        shipped_policy("asimo", "balance")
    with pytest.raises(ValueError, match="valid goals"):
        shipped_policy("nao_like", "dance")


def _synthetic_rl(path, action=lambda goal, x, xd, t: (goal - 1) if t % 40 else int(np.sign(x))):  # noqa: ANN001
    """A complete table in the 2011 format (comments, the dimension line, every state once), written fresh: the
    parser's coverage does not depend on ../shared (absent beside a clean clone)."""
    lines = ["// synthetic table in the controller.rl format", "3 21 21 25 3"]
    for goal in range(3):
        for x in range(-50, 51, 5):
            for xd in range(-250, 251, 25):
                for t in range(0, 481, 20):
                    lines.append(f"{goal} {x} {xd} {t} {action(goal, x, xd, t)}")
    path.write_text("\n".join(lines) + "\n")
    return lines


def test_a_synthetic_rl_table_loads_per_goal_and_looks_up_its_actions(tmp_path):
    rl = tmp_path / "synthetic.rl"
    _synthetic_rl(rl)
    pols = {g: load_rl(rl, goal=g) for g in GOALS}
    for goal, number in (("backward", 0), ("balance", 1), ("forward", 2)):
        assert pols[goal].action(0.0, 0.0, 0.0, 20.0) == (number - 1, 0)  # t = 20: the goal's own value
    assert pols["balance"].action(-30.0, 0.0, 0.0, 40.0) == (-1, 0)  # t = 40: the sign of x
    assert pols["balance"].action(30.0, 0.0, 0.0, 40.0) == (1, 0)
    assert pols["balance"].action(0.0, 280.0, 0.0, 20.0) == (0, 0)  # off the grid: action 0
    assert load_policy(rl, goal="forward").meta.ankle_only


def test_synthetic_rl_errors_name_the_line(tmp_path):
    lines = _synthetic_rl(tmp_path / "good.rl")
    cases = {
        "dims.rl": (1, "3 21 21 24 3", "dimensions"),
        "grid.rl": (5, "1 3 0 0 0", "value off the grid"),
        "action.rl": (5, "1 0 0 0 2", "value off the grid"),
        "words.rl": (5, "1 0 zero 0 0", "not integers"),
        "dup.rl": (7, lines[6], "duplicate state"),  # the line before, again
    }
    for name, (i, text, needle) in cases.items():
        bad = list(lines)
        bad[i] = text
        (tmp_path / name).write_text("\n".join(bad) + "\n")
        with pytest.raises(PolicyError, match=f"{name}:{i + 1}: {needle}"):
            load_rl(tmp_path / name)
    (tmp_path / "short.rl").write_text("\n".join(lines[:5000]) + "\n")
    with pytest.raises(PolicyError, match="short.rl.*missing"):
        load_rl(tmp_path / "short.rl")


def _action_by_the_rule(pol: Policy, x: float, xd: float, w: float, t: float) -> tuple[int, int]:
    """Policy.action as the module's rule reads in Python: raw_nearest per axis, t wrapped at the period, clipped
    into the grid (or (0, 0) outside a zero-outside grid)."""
    import math

    from lipctl.mdp import raw_nearest

    g = pol.meta.grid
    t = math.fmod(t, pol.meta.period_ms)
    t = t + pol.meta.period_ms if t < 0 else t
    idx = []
    for axis, v in ((g.x_mm, x), (g.xdot_mm_s, xd), (g.w_mm, w), (g.t_ms, t)):
        if axis is None:  # the w of an ankle-only table
            idx.append(0)
            continue
        i = raw_nearest.py_func(v, axis.start, axis.step)
        if not 0 <= i < axis.n:
            if pol.meta.outside == "zero":
                return 0, 0
            i = 0 if i < 0 else axis.n - 1
        idx.append(i)
    return int(pol.c[tuple(idx)]), int(pol.d[tuple(idx)])


@pytest.mark.parametrize("outside", ["clip", "zero"])
def test_compiled_lookup_is_the_rule(small_policy, outside):
    pol = Policy(small_policy.c, small_policy.d, replace(small_policy.meta, outside=outside))
    rng = np.random.default_rng(7)
    states = np.column_stack([rng.uniform(-150, 150, 3000), rng.uniform(-600, 600, 3000),
                              rng.uniform(-120, 120, 3000), rng.uniform(-1000, 1500, 3000)])
    for x, xd, w, t in states.tolist() + [[1e300, 0.0, 0.0, 0.0], [0.0, -1e300, 0.0, -0.0]]:
        assert pol.action(x, xd, w, t) == _action_by_the_rule(pol, x, xd, w, t), (x, xd, w, t)
    with pytest.raises(ValueError, match="not finite"):
        pol.action(float("nan"), 0.0, 0.0, 0.0)
