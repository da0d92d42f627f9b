"""Controllers of one sim3d.fall_curve run compared trial by trial: each against a baseline on the same seeds.

    python -m tools.paired_falls results/push_lip/cycloid_like_push_forward --baseline on

A sweep gives every controller the same trials (common random numbers: level and seed), so two controllers can be
compared on the trials where only one of them fell. Per controller: its falls, the trials only the baseline fell
in, those only it fell in, and McNemar's exact test on those two counts (a two-sided binomial test at 1/2: the
chance of a split at least this uneven if either controller were as likely to be the one that falls). Reads
DIR/trials.csv; a controller is named as in it, with '+foot' for its ankle + foot tables.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

PROG = "paired_falls"


def read_falls(trials_csv: Path) -> dict[str, dict[tuple[str, str], bool]]:
    """controller (+foot when foot_placement) -> (level, seed) -> fell."""
    out: dict[str, dict[tuple[str, str], bool]] = {}
    with trials_csv.open() as f:
        for r in csv.DictReader(f):
            name = r["controller"]
            if r.get("foot_placement") in ("1", "True") and not name.endswith(("+foot", "+rawfoot")):
                name += "+foot"
            out.setdefault(name, {})[(r["level"], r["seed"])] = r["outcome"] == "fell"
    return out


def mcnemar(base: dict[tuple[str, str], bool], other: dict[tuple[str, str], bool]) -> tuple[int, int, float]:
    """(trials only base fell in, trials only other fell in, McNemar's exact two-sided p) over their common trials."""
    from scipy.stats import binomtest

    common = base.keys() & other.keys()
    b = sum(1 for k in common if base[k] and not other[k])
    c = sum(1 for k in common if other[k] and not base[k])
    return b, c, (float(binomtest(b, b + c).pvalue) if b + c else 1.0)


def report(falls: dict[str, dict[tuple[str, str], bool]], baseline: str) -> list[str]:
    """Lines: per controller its falls and, but for the baseline, mcnemar against it."""
    width = max(len(n) for n in falls)
    lines = [f"{'controller':<{width}}  falls / trials   only {baseline} fell / only this one / McNemar exact p"]
    for name, trials in falls.items():
        line = f"{name:<{width}}  {sum(trials.values()):>5d} / {len(trials):<6d}"
        if name != baseline:
            b, c, p = mcnemar(falls[baseline], trials)
            line += f"   {b:>4d} / {c:>4d} / {p:.3g}"
        lines.append(line)
    return lines


def main(argv: list[str] | None = None) -> int:
    from sim3d.cli import OneLineErrorParser, fail

    ap = OneLineErrorParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", type=Path, help="a sim3d.fall_curve --out folder (its trials.csv)")
    ap.add_argument("--baseline", default="on", help="the controller the others are compared with (default on)")
    args = ap.parse_args(argv)
    trials = args.dir / "trials.csv"
    try:
        falls = read_falls(trials)
    except (OSError, KeyError, csv.Error) as e:
        fail(PROG, f"cannot read {trials}: {e}")
    if args.baseline not in falls:
        fail(PROG, f"--baseline {args.baseline!r} is not in {trials}; its controllers: {', '.join(falls)}")
    print(f"{args.dir}: each controller against {args.baseline} on the same trials")
    print("\n".join(report(falls, args.baseline)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
