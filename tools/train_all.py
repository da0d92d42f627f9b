"""Make the shipped policy tables: both robots x balance/forward/backward x ankle-only/ankle+foot (12 files per LIP).

    python tools/train_all.py --out-dir DIR [--trials 100000] [--foot-trials 8000000] [--seed 0]
    python tools/train_all.py --replace-shipped          # re-make the shipped tables in lipctl/policies
    python tools/train_all.py --lip identified --out-dir DIR [--lip-params-dir DIR2]   # DIR2/<robot>.json: identify's
    python tools/train_all.py --lip both --lip-params-dir DIR2 --out-dir DIR [--robots nao_like]

The tables go to --out-dir; the shipped ones (lipctl/policies, what --controller on / paper run) are replaced only
with --replace-shipped (or --out-dir naming that folder): without either the tool stops before training.

Each table: Table I bins, seed --seed (default 0), walking speed lipctl.mdp.DEFAULT_WALK_SPEED_MM_S (forward +,
backward -). Greedy tables only (int8, compressed), no Q. The LIP (--lip): `paper` (default), the robot's h and foot
of lipctl.params, named <robot>_<goal>_<mode>.npz; `identified`, the LIP `python -m sim3d.identify --robot R --out
DIR/R.json` fitted to the robot (DIR default lipctl/policies/identified_lip), named
<robot>_<goal>_<mode>_identified.npz (lipctl.policy.shipped_name); `both`. Each table's metadata records its LIP
and, for an identified one, the file's name and SHA-256.

Trials: the ankle-only tables use the paper's 100,000. The ankle + foot tables have a 3x larger action space
(9 actions, not 3) and a 21x larger state space (w); at 100,000 trials their learning curve is still climbing
steeply and they lose to the 2011 table in the LIP impulse test (tools/lip_impulse_eval.py). They are trained "until the
average reward per time-step settles" (paper, section III): for lipctl.train.FOOT_TRIALS = 8,000,000 trials, the first
doubling that raises it (over the last 1,000,000 trials) by less than 5 % for both robots and both LIPs
(`python tools/foot_trials_convergence.py`; at 1,000,000 the balance tables kept their own LIP in range after a
300 mm/s push less often than the ankle-only ones, which a converged ankle + foot table should not: docs/notebook.md,
2026-12-25).
"""

from __future__ import annotations

import argparse
import sys
import time

from tqdm import tqdm

from lipctl.identified import PAPER_SOURCE, SHIPPED_LIP_DIR, LipFileError, read_lip_file
from lipctl.mdp import DEFAULT_WALK_SPEED_MM_S, GOALS, RewardSpec
from lipctl.params import ROBOT_PRESETS, robot_preset
from lipctl.policy import LIP_VARIANTS, POLICY_DIR, Policy, shipped_name
from lipctl.qlearning import train
from lipctl.train import FOOT_TRIALS, PAPER_TRIALS


def main(argv=None) -> int:
    from sim3d.cli import OneLineErrorParser, folder, make_writable_dir, nonnegative_int, training_trials

    prog = "train_all"
    ap = OneLineErrorParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=training_trials, default=PAPER_TRIALS,
                    help=f"trials for the ankle-only tables (default {PAPER_TRIALS:,})")
    ap.add_argument("--foot-trials", type=training_trials, default=FOOT_TRIALS,
                    help=f"trials for the ankle + foot tables (default {FOOT_TRIALS:,}: see Trials above)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--out-dir", type=folder, default=None,
                    help="folder for the tables (created); required unless --replace-shipped")
    ap.add_argument("--replace-shipped", action="store_true",
                    help=f"write into {POLICY_DIR} (the shipped tables --controller on / paper run), replacing them")
    ap.add_argument("--lip", choices=(*LIP_VARIANTS, "both"), default="paper",
                    help="train on the paper's LIP (default), the identified one, or both sets")
    ap.add_argument("--lip-params-dir", type=folder, default=SHIPPED_LIP_DIR, metavar="DIR",
                    help="with --lip identified / both: the folder of <robot>.json files from sim3d.identify "
                    "(default lipctl/policies/identified_lip, the shipped ones)")
    ap.add_argument("--robots", default=",".join(sorted(ROBOT_PRESETS)),
                    help=f"comma-separated robots (default {','.join(sorted(ROBOT_PRESETS))})")
    args = ap.parse_args(argv)
    if args.out_dir is None:
        if not args.replace_shipped:
            ap.error(f"give --out-dir DIR for the new tables, or --replace-shipped to overwrite the shipped ones in "
                     f"{POLICY_DIR}")
        args.out_dir = POLICY_DIR
    elif args.replace_shipped and args.out_dir.resolve() != POLICY_DIR.resolve():
        ap.error("--replace-shipped writes into the shipped folder; it does not go with another --out-dir")
    robots = [r for r in args.robots.split(",") if r]
    for r in robots:
        if r not in ROBOT_PRESETS:
            ap.error(f"argument --robots: unknown robot {r!r}; valid: {', '.join(sorted(ROBOT_PRESETS))}")
    lips = list(LIP_VARIANTS) if args.lip == "both" else [args.lip]
    lip_of: dict[tuple[str, str], tuple] = {}  # (robot, variant) -> (LipParams, lip_source)
    for robot in robots:
        lip_of[(robot, "paper")] = (robot_preset(robot), PAPER_SOURCE)
        if "identified" in lips:
            try:
                ident = read_lip_file(args.lip_params_dir / f"{robot}.json", robot)
            except LipFileError as e:
                ap.error(f"argument --lip-params-dir: {e}")
            lip_of[(robot, "identified")] = (ident.params, ident.source)
    make_writable_dir(prog, args.out_dir, "--out-dir")
    jobs = [(r, v, g, a) for v in lips for r in robots for g in GOALS for a in (True, False)]
    t0 = time.perf_counter()
    total = sum(args.trials if a else args.foot_trials for *_, a in jobs)
    with tqdm(total=total, unit="trial", file=sys.stderr) as bar:
        for robot, variant, goal, ankle_only in jobs:
            params, source = lip_of[(robot, variant)]
            spec = RewardSpec.for_lip(goal, params, DEFAULT_WALK_SPEED_MM_S)
            n = args.trials if ankle_only else args.foot_trials
            t_job = time.perf_counter()
            res = train(params, spec, ankle_only, n, args.seed, progress=bar.update)
            path = args.out_dir / shipped_name(robot, goal, ankle_only, variant)
            Policy.from_training(res, robot, spec, params, source).save(path)
            tqdm.write(f"{path.name}: final avg reward/step {res.final_reward_per_step:8.1f}, "
                       f"{res.total_steps} steps, {time.perf_counter() - t_job:.1f} s, "
                       f"{path.stat().st_size // 1024} KiB", file=sys.stderr)
    print(f"wrote {len(jobs)} policies to {args.out_dir} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
