"""Where the ankle + foot tables' swing foot lands on the robot against where the policy sent it (issue 21).

    python -m tools.foot_landing --robot cycloid_like --goal backward --seed 0 --seconds 20 [--steps 12]

One flat-ground episode (sim3d.scenario's base walk, `--controller`, default on+foot: the identified-LIP ankle +
foot tables). At every support exchange it takes, from the tick the gait switches on: the w the policy read (the
estimator's eq-4 w, its command) and the true w (MuJoCo's swing-foot centre minus CoM along the support foot's
heading: where the foot landed), their difference e = true - commanded (mm; > 0: ahead of where it was sent), the
true x and x-dot before the exchange and after it (the next tick, on the new support foot), and beside them what the
identified LIP (lipctl.lip.advance with the same table, greedy, and the controller's mirror fallback unless
`NAME+rawfoot`) does from the robot's true state at the previous exchange until its own exchange: its landing w and
its x, x-dot after it. Prints the mean and spread of e and of x after each exchange (robot and LIP), the first
`--steps` exchanges one a line, and the versions and commit (sim3d.experiments.sweep.provenance). The first second
(the gait's start ramp) is left out of the summary. --push push|push_forward --impulse N_S --goal balance replays a
push trial of sim3d.fall_curve instead (the same seed gives the same push phase and start). --ticks A:B also prints
every tick from A to B s the swing ankle ahead of the support ankle: where the gait sends it, where the servo
setpoints (after Physics's speed ramp) and the encoders put it, and where the swing foot truly is; the swing foot's
load and the leg servos at their force limit (does the leg follow its target, where does it lag, when does it land).
"""

from __future__ import annotations

import sys

import numpy as np

from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS
from sim3d.cli import OneLineErrorParser, nonnegative_int, positive_float
from sim3d.robot.specs import ROBOTS, SIDES

GOAL_SIGN = {"balance": 0.0, "forward": 1.0, "backward": -1.0}
SKIP_S = 1.0  # the start ramp (GaitParams.start_ramp_s) left out of the summary


def swing_line(walker) -> str:  # noqa: ANN001 (sim3d.scenario.Walker)
    """One tick of --ticks, the swing ankle ahead of the support ankle (mm) four ways: where the gait sends it (its
    last targets, torso frame); where the servo setpoints MuJoCo holds put it (the gait's joint targets after
    Physics's no-load-speed ramp, FK); where the encoders put it (FK); where MuJoCo says the swing foot is (along
    the support foot's heading). Then the swing foot's normal load (N) and the leg actuators at their force limit
    (torque-saturated servos)."""
    from sim3d.control import gait_kernel as gk
    from sim3d.control.observe import _heading

    st, phys = walker.gait.state, walker.phys
    truth = phys.truth
    sup = walker.gait.support
    sw = "r" if sup == "l" else "l"
    i_sup, i_sw = (0, 3) if sup == "l" else (3, 0)
    target_mm = 1e3 * (st.v[gk.S_FEET + i_sw] - st.v[gk.S_FEET + i_sup])
    ankle_x_mm = walker.gait.ankle_x_mm
    setpoint = np.asarray(phys.data.ctrl)
    setpoint_mm = ankle_x_mm(setpoint, sw) - ankle_x_mm(setpoint, sup)
    enc = phys.encoders_rad()
    enc_mm = ankle_x_mm(enc, sw) - ankle_x_mm(enc, sup)
    d = truth.foot_pos_m(sw) - truth.foot_pos_m(sup)
    true_mm = 1e3 * float(np.dot(d[:2], _heading(truth.foot_rot(sup))))
    load_n = float(truth.foot_contact_force_n(sw)[2])
    m = phys.model
    legs = np.concatenate([walker.gait.robot.leg_index(side) for side in SIDES])
    limit = np.abs(m.actuator_forcerange[:, 1])
    saturated = [m.actuator(i).name for i in legs
                 if m.actuator_forcelimited[i] and abs(phys.data.actuator_force[i]) >= 0.99 * limit[i]]
    return (f"{walker.time_s:6.2f} {1e3 * st.v[gk.S_TP]:5.0f} | {target_mm:+7.1f} {setpoint_mm:+7.1f} {enc_mm:+7.1f} "
            f"{true_mm:+7.1f} | {load_n:6.1f} | {' '.join(saturated) or '-'}")


def main(argv: list[str] | None = None) -> int:
    ap = OneLineErrorParser(prog="foot_landing", description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="nao_like", choices=ROBOTS)
    ap.add_argument("--goal", default="backward", choices=GOALS)
    ap.add_argument("--controller", default="on+foot", help="a foot-placement controller (default on+foot)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--seconds", type=positive_float, default=20.0, help="episode length, simulated s (default 20)")
    ap.add_argument("--speed", type=positive_float, default=DEFAULT_WALK_SPEED_MM_S,
                    help=f"forward / backward speed, mm/s (default {DEFAULT_WALK_SPEED_MM_S:g})")
    ap.add_argument("--steps", type=nonnegative_int, default=0, help="print the first N exchanges one a line")
    ap.add_argument("--ticks", default=None, metavar="A:B",
                    help="also print every tick from A to B s: the swing foot's target and true place against the "
                         "support foot, and its load")
    ap.add_argument("--push", default=None, choices=("push", "push_forward"),
                    help="instead of the flat walk, a sweep's push trial (sim3d.fall_curve --scenario push or "
                         "push_forward, marking time: --goal is balance) of --impulse N s with this --seed")
    ap.add_argument("--impulse", type=positive_float, default=None, metavar="N_S", help="the push's impulse (N s)")
    args = ap.parse_args(argv)
    if (args.push is None) != (args.impulse is None):
        ap.error("--push and --impulse go together")
    if args.push is not None and args.goal != "balance":
        ap.error("--push: the push trials mark time, use --goal balance")
    tick_window = None
    if args.ticks is not None:
        try:
            tick_window = tuple(float(v) for v in args.ticks.split(":"))
            if len(tick_window) != 2 or not 0.0 <= tick_window[0] < tick_window[1] < float("inf"):
                raise ValueError
        except ValueError:
            ap.error(f"argument --ticks: must be A:B seconds with 0 <= A < B, got {args.ticks!r}")

    from lipctl.identified import read_lip_file, shipped_lip_path
    from lipctl.lip import advance, lip_array
    from sim3d.control.observe import true_w_mm, true_x_mm, true_xdot_mm_s
    from sim3d.experiments.sweep import provenance
    from sim3d.scenario import ControllerChoice, UserError, Walker, episode_streams, make_walker

    scenario = None
    try:
        choice = ControllerChoice.parse(args.controller)
        if not choice.foot_placement:
            raise UserError(f"--controller {args.controller}: not a foot-placement controller (NAME+foot)")
        if args.push is None:
            walker = Walker(args.robot, choice, episode_streams(args.seed))
        else:  # the sweep's trial: its scenario at this level, its seed's streams (the same push phase)
            from sim3d.fall_curve import make_scenario

            scenario = make_scenario(args.push, args.impulse, args.seconds)
            scenario.validate()
            walker = make_walker(scenario, args.robot, choice, args.seed)
    except UserError as e:
        print(f"foot_landing: error: {e}", file=sys.stderr)
        return 2
    lip = read_lip_file(shipped_lip_path(args.robot), args.robot).params
    lipv = lip_array(lip)
    if scenario is None:
        walker.forward_mm_s = GOAL_SIGN[args.goal] * args.speed
        walker.set_goal(args.goal)
    policy = walker.controller.policies[args.goal]
    table = policy.kernel_table
    from lipctl.fallback import MirrorFallback
    from lipctl.policy import lookup

    # the rule the robot's controller runs (its mirror the gait's x / 1.2)
    fallback = (MirrorFallback(policy, mirror_ratio=walker.controller.config.fallback_mirror_ratio)
                if choice.mirror_fallback else None)

    def lip_step(x: float, xd: float, w: float, t: float) -> tuple[float, float, float]:
        """The LIP from (x, x-dot, w, t) to its next exchange: (landing w, x and x-dot after it)."""
        for _ in range(100):
            c, d = lookup(*table, x, xd, w, t)
            if fallback is not None:
                d = fallback.d(x, xd, w, t, d)
            t_old = t
            x_new, xd, w_new, t = advance(x, xd, w, t, c, d, lipv, False)
            if abs((t - t_old) % lip.period_ms - lip.action_dt_ms) > 1e-6:  # t jumped: an exchange
                return -x_new, x_new, xd
            x, w = x_new, w_new
        return float("nan"), float("nan"), float("nan")

    rows, start, fell = [], None, None
    if tick_window is not None:
        print("  time s  tp ms | swing ankle ahead of support, mm: | swing   | leg servos at\n"
              "                |  target setpoint encoders  true   | load N  | their force limit")
    for k in range(int(round(args.seconds * 100))):
        sup = walker.gait.support
        truth = (true_x_mm(walker.phys, sup), true_xdot_mm_s(walker.phys, sup), true_w_mm(walker.phys, sup))
        if scenario is not None:
            scenario.before_tick(walker, k)
        if walker.tick():
            fell = walker.time_s
            break
        if scenario is not None:
            scenario.after_tick(walker, k)
        rec = walker.last
        if tick_window is not None and tick_window[0] <= walker.time_s <= tick_window[1]:
            print("  " + swing_line(walker))
        if walker.gait.support != sup:  # exchanged on this tick: the landing, then the state on the new foot
            new = walker.gait.support
            after = (true_x_mm(walker.phys, new), true_xdot_mm_s(walker.phys, new))
            lip_out = lip_step(*start) if start is not None else (np.nan,) * 3
            rows.append(dict(time_s=rec.time_s, w_cmd=rec.w_est_mm, w_true=truth[2], x_pre=truth[0],
                             xd_pre=truth[1], x1=after[0], xd1=after[1], lip_w=lip_out[0], lip_x1=lip_out[1],
                             lip_xd1=lip_out[2]))
            start = (after[0], after[1], -truth[0], 0.0 if new == "r" else 0.5 * lip.period_ms)
    print(f"{args.robot} {args.controller} {args.goal} seed {args.seed}, {args.seconds:g} s: "
          f"{f'fell at {fell:.2f} s' if fell else 'no fall'}, {len(rows)} exchanges; {provenance()}")
    if args.steps:
        print("  time s | w sent  landed   e   | x, x-dot before  | robot x1  x-dot1 | LIP landed x1  x-dot1")
        for r in rows[:args.steps]:
            print(f"  {r['time_s']:6.2f} | {r['w_cmd']:6.1f} {r['w_true']:6.1f} {r['w_true'] - r['w_cmd']:6.1f} | "
                  f"{r['x_pre']:6.1f} {r['xd_pre']:6.0f} | {r['x1']:6.1f} {r['xd1']:6.0f} | "
                  f"{r['lip_w']:6.1f} {r['lip_x1']:6.1f} {r['lip_xd1']:6.0f}")
    use = [r for r in rows if r["time_s"] >= SKIP_S]
    if use:
        e = np.array([r["w_true"] - r["w_cmd"] for r in use])
        x1, lx1 = np.array([r["x1"] for r in use]), np.array([r["lip_x1"] for r in use])
        xd1, lxd1 = np.array([r["xd1"] for r in use]), np.array([r["lip_xd1"] for r in use])
        print(f"  after {SKIP_S:g} s ({len(use)} exchanges): landing e = true - sent {e.mean():+.1f} mm "
              f"(sd {e.std():.1f}); x after: robot {x1.mean():+.1f} (sd {x1.std():.1f}), LIP {np.nanmean(lx1):+.1f} "
              f"(sd {np.nanstd(lx1):.1f}) mm; x-dot after: robot {xd1.mean():+.0f}, LIP {np.nanmean(lxd1):+.0f} mm/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
