"""tools.reproduce's outputs: each figure's figN.json, and report.md assembled from all of them (so that `--only`
refreshes parts)."""

from __future__ import annotations

import json
import os
import re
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
    if n == 0:
        return "No rule was changed after a run, none tuned to the results."
    count = NUMBER_WORDS[n] if n < len(NUMBER_WORDS) else str(n)
    listed = (", ".join(changes[:-1]) + " and " + changes[-1]) if n > 1 else changes[0]
    return (f"{count} rule{'s were' if n > 1 else ' was'} changed after a run: {listed}; no other was tuned to the "
            "results.")


# report.md's line naming the command that wrote it and the figures it ran (write_report)
_GENERATED = re.compile(r"^Generated (\d{4}-\d\d-\d\d \d\d:\d\d) UTC by `(python -m tools\.reproduce[^`]*)`; "
                        r"figures run now: ([^(]*) \((\d+) s wall\)", re.M)


def recover_command(out: Path, res: FigureResult) -> str:
    """The command that made `res` when its figN.json predates the `command` field: the one the folder's report.md
    names, if that report ran this figure and the figure finished within that run; else ''."""
    try:
        m = _GENERATED.search((out / "report.md").read_text())
        finished = datetime.strptime(res.finished_utc[:16], "%Y-%m-%d %H:%M")
    except (OSError, ValueError):
        return ""
    if m is None or res.fig not in [f.strip() for f in m.group(3).split(",")]:
        return ""
    written = datetime.strptime(m.group(1), "%Y-%m-%d %H:%M")
    slack_s = 120.0  # the stamps are to the minute
    if not -slack_s <= (written - finished).total_seconds() <= float(m.group(4)) + slack_s:
        return ""
    return m.group(2)


def made_with(res: FigureResult) -> str:
    """'MuJoCo 4.2.0, ..., commit X' from the figure's versions (or, for a Fig 10 figN.json older than that field,
    its sweep's provenance), or ''."""
    v = res.versions or next((r.get("provenance", {}) for r in res.data.get("per_robot", {}).values()), {})
    if not v:
        return ""
    names = {"mujoco": "MuJoCo", "pinocchio": "Pinocchio", "numpy": "numpy", "numba": "numba", "filterpy": "filterpy",
             "python": "Python", "git_commit": "commit"}
    return ", ".join(f"{names.get(k, k)} {val}" for k, val in v.items())


def figure_section(name: str, r: FigureResult | None, level: str = "##", images: str = "") -> list[str]:
    """One figure's part of report.md (and of the results page: `level` its heading, `images` the prefix from the
    page to the folder of the PNGs)."""
    lines = [f"<a id=\"{name}\"></a>", f"{level} {name.replace('fig', 'Fig. ')}: " + (r.title if r else "not run"),
             ""]
    if r is None:
        return lines + [f"Not run in this folder (`--only {name}` runs it).", ""]
    lines += [f"**Paper:** {r.claim}", "", f"**Rule:** {r.rule}", "",
              f"**Verdict:** **{r.verdict}**" + (" (quick run: not meaningful)" if r.mode == "quick" else ""), "",
              f"**Measured** ({r.mode} mode, {r.wall_s:.0f} s, finished {r.finished_utc}):", ""]
    lines += r.measured_md + [""]
    lines += [f"![{name}]({images}{p})" for p in r.pngs] + [""]
    lines += [f"- {n}" for n in r.notes] + [""]
    budget = ", ".join(f"{k}={v}" for k, v in r.budget.items())
    lines += [f"<sub>budget: {budget}</sub>", ""]
    made = [f"`{r.command}`" if r.command else "", made_with(r)]
    if any(made):
        lines += [f"<sub>made by {'; '.join(m for m in made if m)}</sub>", ""]
    return lines


def summary_table(names: tuple[str, ...], results: dict[str, FigureResult]) -> list[str]:
    lines = ["| figure | mode | verdict | measured (this testbed) |", "|---|---|---|---|"]
    for name in names:
        r = results.get(name)
        if r is None:
            lines.append(f"| {name} | - | not run | - |")
        else:
            v = r.verdict + (" (quick: not meaningful)" if r.mode == "quick" else "")
            lines.append(f"| [{name}: {r.title}](#{name}) | {r.mode} | **{v}** | {r.summary} |")
    return lines


QUICK_BANNER = ("> **QUICK RUN** (`--quick`): every budget is tiny so that the whole pipeline runs in CI. The numbers "
                "and verdicts below are NOT meaningful; run without `--quick` for the real ones.")


def write_report(out: Path, modules: tuple[ModuleType, ...], results: dict[str, FigureResult], run_now: list[str],
                 argv: list[str], total_s: float) -> Path:
    """report.md in `out`: the summary table, then per figure (in `modules`' order) its claim, rule, verdict,
    measurement, plots, notes, budget and what made it, from `results` (a figure without one shows as "not run")."""
    names = tuple(m.NAME for m in modules)
    lines = ["# Reproduction report: Hengst, Lange & White (2011), \"Learning to Control a Biped with Feet\"", ""]
    if "quick" in {r.mode for r in results.values()}:
        lines += [QUICK_BANNER, ""]
    lines += [f"Generated {datetime.now(UTC):%Y-%m-%d %H:%M UTC} by `python -m tools.reproduce {' '.join(argv)}`; "
              f"figures run now: {', '.join(run_now) or 'none'} ({total_s:.0f} s wall); others come from earlier runs "
              "in this folder (their mode is in the table).", "", "## Summary", ""]
    lines += summary_table(names, results)
    lines += ["", "Verdict rules are stated under each figure and fixed in its module, tools/reproduce/figN.py. "
              + rule_changes(modules), ""]
    for name in names:
        lines += figure_section(name, results.get(name))
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


# ---------------------------------------------------------------------------------------------------------------
# the results page (docs/results.md)

RESULTS_DIR = REPO / "results"  # its */README.md are indexed on the page
NOTEBOOK = REPO / "docs" / "notebook.md"  # the hand-written measurement history, included verbatim


def _link(target: Path, page_dir: Path) -> str:
    return Path(os.path.relpath(target, page_dir)).as_posix()


def _shown(path: Path) -> str:
    """A path as the page names it: from the checkout's top if inside it, else absolute."""
    path = path.resolve()
    return path.relative_to(REPO).as_posix() if path.is_relative_to(REPO) else str(path)


def readme_digest(readme: Path) -> tuple[str, str]:
    """A results README's title (its first '# ' heading, else the folder's name) and first paragraph (the first
    block of text lines after it, joined into one line)."""
    title, para, started = readme.parent.name, [], False
    for line in readme.read_text().splitlines():
        s = line.strip()
        if s.startswith("# ") and not started and not para:
            title, started = s[2:].strip(), True
        elif not s:
            if para:
                break
        elif s.startswith(("#", "|", "```")):
            if para:
                break
        else:
            para.append(s)
            started = True
    return title, " ".join(para)


def results_index(results_dir: Path, page_dir: Path) -> list[str]:
    """One entry per results/*/README.md: its title linked, and its first paragraph."""
    lines = []
    for readme in sorted(results_dir.glob("*/README.md")):
        title, para = readme_digest(readme)
        rel = _link(readme, page_dir)
        lines += [f"- [`{_shown(readme.parent)}/`]({rel}): **{title}**. {para}".rstrip(), ""]
    return lines or ["(no results/*/README.md)", ""]


PAGE_STAMP = "Page written "  # the start of the one sentence of the page that changes with every rebuild


def results_page(page: Path, out: Path, modules: tuple[ModuleType, ...], results: dict[str, FigureResult],
                 argv: list[str], results_dir: Path = RESULTS_DIR, notebook: Path = NOTEBOOK) -> str:
    """The results page's text, to be written at `page`: (1) the figures in `out` (report.md's content, with the
    command, commit and versions that made each), (2) an index of the results folders' READMEs, (3) the measurement
    notebook, verbatim."""
    names = tuple(m.NAME for m in modules)
    page_dir = page.parent.resolve()
    out_rel = _link(out.resolve(), page_dir)
    cmd = f"python -m tools.reproduce {' '.join(argv)}"
    lines = ["# Results", "",
             "<!-- Written by tools.reproduce: do not edit here. Edit docs/notebook.md, a results folder's README or "
             "the figures' code (tools/reproduce/), then rebuild with `python -m tools.reproduce --out results/repro "
             "--report-only`. -->", "",
             f"What this testbed measured, each number with the command that made it: (1) the paper's figures as "
             f"`tools.reproduce` last made them in [`{_shown(out)}/`]({out_rel}/report.md), (2) the "
             f"other results folders, each with its README, (3) the measurement notebook (`{_shown(notebook)}`, "
             "dated entries with their commands).", "",
             f"{PAGE_STAMP}{datetime.now(UTC):%Y-%m-%d %H:%M UTC} by `{cmd}`.", "",
             "## 1. The paper's figures", ""]
    if "quick" in {r.mode for r in results.values()}:
        lines += [QUICK_BANNER, ""]
    lines += summary_table(names, results)
    lines += ["", "Verdict rules are stated under each figure and fixed in its module, tools/reproduce/figN.py. "
              + rule_changes(modules), ""]
    for name in names:  # the figures not run in `out` are in the table only
        if name in results:
            lines += figure_section(name, results[name], level="###", images=f"{out_rel}/")
    lines += ["## 2. The other results folders", ""] + results_index(results_dir, page_dir)
    if notebook.is_file():
        lines += [notebook.read_text().rstrip("\n"), ""]
    else:
        lines += [f"(no measurement notebook at `{_shown(notebook)}`)", ""]
    return "\n".join(lines)


def write_results_page(page: Path, out: Path, modules: tuple[ModuleType, ...], results: dict[str, FigureResult],
                       argv: list[str]) -> Path:
    page.write_text(results_page(page, out, modules, results, argv))
    return page
