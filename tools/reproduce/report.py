"""tools.reproduce's outputs: each figure's figN.json, and report.md assembled from all of them (so that `--only`
refreshes parts)."""

from __future__ import annotations

import json
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType

import numpy as np

from tools.reproduce.common import REPO, FigureResult

NUMBER_WORDS = ("No", "One", "Two", "Three", "Four", "Five", "Six", "Seven", "Eight", "Nine", "Ten")


def _json_default(v):  # noqa: ANN001, ANN202
    if isinstance(v, np.generic):
        return v.item()
    return str(v)  # Path and anything else


def save_result(out: Path, res: FigureResult) -> None:
    text = json.dumps(asdict(res), indent=1, default=_json_default, allow_nan=True)
    (out / f"{res.fig}.json").write_text(text + "\n")


def load_results(out: Path, names: tuple[str, ...]) -> dict[str, FigureResult]:
    """The figN.json of `names` in `out`; a missing or unreadable one is left out (the report says "not run")."""
    got = {}
    for name in names:
        p = out / f"{name}.json"
        if p.exists():
            try:
                got[name] = FigureResult(**json.loads(p.read_text()))
            except (ValueError, TypeError):
                continue  # an unreadable leftover: that figure shows as "not run"
    return got


def git_state() -> str:
    """'<commit> (+ uncommitted changes)' of the repository, or 'unknown'."""
    import subprocess

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True,
                              timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (head or "unknown") + (" + uncommitted changes" if dirty else "")


def rule_changes(modules: tuple[ModuleType, ...]) -> str:
    """The sentence of the report that lists the verdict rules changed after a run (each module's RULE_CHANGE)."""
    changes = [m.RULE_CHANGE for m in modules if m.RULE_CHANGE]
    n = len(changes)
    count = NUMBER_WORDS[n] if n < len(NUMBER_WORDS) else str(n)
    listed = (", ".join(changes[:-1]) + " and " + changes[-1]) if n > 1 else "".join(changes)
    if n == 0:
        return "No rule was changed after a run, none tuned to the results."
    return (f"{count} rule{'s were' if n > 1 else ' was'} changed after a run: {listed}; no other was tuned to the "
            "results.")


def write_report(out: Path, modules: tuple[ModuleType, ...], results: dict[str, FigureResult], run_now: list[str],
                 argv: list[str], total_s: float) -> Path:
    """report.md in `out`: the summary table, then per figure (in `modules`' order) its claim, rule, verdict,
    measurement, plots, notes and budget, from `results` (a figure without one shows as "not run")."""
    names = tuple(m.NAME for m in modules)
    modes = {r.mode for r in results.values()}
    lines = ["# Reproduction report: Hengst, Lange & White (2011), \"Learning to Control a Biped with Feet\"", ""]
    if "quick" in modes:
        lines += ["> **QUICK RUN** (`--quick`): every budget is tiny so that the whole pipeline runs in CI. The "
                  "numbers and verdicts below are NOT meaningful; run without `--quick` for the real ones.", ""]
    lines += [f"Generated {datetime.now(UTC):%Y-%m-%d %H:%M UTC} by `python -m tools.reproduce {' '.join(argv)}`; "
              f"figures run now: {', '.join(run_now) or 'none'} ({total_s:.0f} s wall); others come from earlier runs "
              "in this folder (their mode is in the table).", "",
              "## Summary", "", "| figure | mode | verdict | measured (this testbed) |", "|---|---|---|---|"]
    for name in names:
        r = results.get(name)
        if r is None:
            lines.append(f"| {name} | - | not run | - |")
        else:
            v = r.verdict + (" (quick: not meaningful)" if r.mode == "quick" else "")
            lines.append(f"| [{name}: {r.title}](#{name}) | {r.mode} | **{v}** | {r.summary} |")
    lines += ["", "Verdict rules are stated under each figure and fixed in its module, tools/reproduce/figN.py. "
              + rule_changes(modules), ""]
    for name in names:
        r = results.get(name)
        lines += [f"<a id=\"{name}\"></a>", f"## {name.replace('fig', 'Fig. ')}: "
                  + (r.title if r else "not run"), ""]
        if r is None:
            lines += [f"Not run in this folder (`--only {name}` runs it).", ""]
            continue
        lines += [f"**Paper:** {r.claim}", "", f"**Rule:** {r.rule}", "",
                  f"**Verdict:** **{r.verdict}**" + (" (quick run: not meaningful)" if r.mode == "quick" else ""), "",
                  f"**Measured** ({r.mode} mode, {r.wall_s:.0f} s, finished {r.finished_utc}):", ""]
        lines += r.measured_md + [""]
        lines += [f"![{name}]({p})" for p in r.pngs] + [""]
        lines += [f"- {n}" for n in r.notes] + [""]
        budget = ", ".join(f"{k}={v}" for k, v in r.budget.items())
        lines += [f"<sub>budget: {budget}</sub>", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


