"""What ``make reproduce`` says last: the headline of its report (:func:`headline`: the verdict
lines where the report has them, else Table I's sides and V* beside the paper's), and what it
did to the committed reports (:func:`describe`): which files differ from the commit, and
whether any result did or only provenance and timings (the commit and time of the runs, the
sweep's directory, solve times), so that ``git status`` afterwards reads as expected, not as a
regression.

Every file of a report is made from its runs' records; the runs' results are the columns of
``results.parquet`` (:data:`mgmpc.report.sweep.aggregate.SCHEMA`). Where those equal the
committed ones, timings and provenance apart, every other changed file changed for those too.
"""

from __future__ import annotations

import io
import subprocess
from pathlib import Path

import pandas as pd

from mgmpc.report.sweep.aggregate import SCHEMA

# Columns of results.parquet that vary between identical runs or name where and when they ran
TIMING = tuple(name for name, _, _, meaning in SCHEMA if "(timing)" in meaning)
PROVENANCE_PREFIXES = ("prov.",)
PROVENANCE = ("code_version",)
RESULTS = "results.parquet"


def _git(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["git", "--no-optional-locks", "-C", str(repo), *args],
        capture_output=True, check=False,
    )  # fmt: skip


def changed_files(repo: Path, paths: list[Path]) -> list[str] | None:
    """The files under ``paths`` that differ from the commit, or are new (relative to the
    checkout ``repo``); ``None`` outside a git checkout."""
    proc = _git(repo, "status", "--porcelain", "--untracked-files=all", "--", *map(str, paths))
    if proc.returncode != 0:
        return None
    return sorted(line[3:].strip() for line in proc.stdout.decode().splitlines() if line.strip())


def _results(frame: pd.DataFrame) -> pd.DataFrame:
    keep = [
        c for c in frame.columns
        if c not in TIMING and c not in PROVENANCE and not c.startswith(PROVENANCE_PREFIXES)
    ]  # fmt: skip
    return frame[keep].sort_values("job", kind="stable").reset_index(drop=True)


def result_difference(repo: Path, reference: Path) -> str | None:
    """How ``reference``'s ``results.parquet`` differs from the committed one in anything but
    timings and provenance (``""``: it does not), or ``None`` when there is nothing to compare
    (no committed file, or no git)."""
    try:
        rel = (Path(reference).resolve() / RESULTS).relative_to(Path(repo).resolve())
    except ValueError:  # a reference outside the checkout: nothing committed to compare with
        return None
    committed = _git(repo, "show", f"HEAD:{rel.as_posix()}")
    if committed.returncode != 0 or not (Path(reference) / RESULTS).is_file():
        return None
    old = _results(pd.read_parquet(io.BytesIO(committed.stdout)))
    new = _results(pd.read_parquet(Path(reference) / RESULTS))
    if list(old["job"]) != list(new["job"]):
        gone, added = set(old["job"]) - set(new["job"]), set(new["job"]) - set(old["job"])
        return f"other runs ({len(added)} new, {len(gone)} no longer there)"
    columns = sorted(set(old.columns) ^ set(new.columns))
    for col in sorted(set(old.columns) & set(new.columns)):
        a, b = old[col].astype(str), new[col].astype(str)
        if not a.equals(b):
            n = int((a != b).sum())
            columns.append(f"{col} ({n} run{'s' if n > 1 else ''})")
    return ", ".join(columns)


def describe(reference: Path, readme: Path | None = None) -> list[str]:
    """Lines for the end of ``make reproduce``: the files of ``reference`` (and ``readme``) that
    differ from the commit of the checkout they are in, and why; none outside a checkout."""
    top = _git(Path(reference), "rev-parse", "--show-toplevel")
    if top.returncode != 0:
        return []
    repo = Path(top.stdout.decode().strip())
    paths = [Path(reference).resolve()] + ([Path(readme).resolve()] if readme else [])
    files = changed_files(repo, paths)
    if files is None:
        return []
    if not files:
        return [f"{reference}: every file as committed"]
    why = result_difference(repo, reference)
    listed = ", ".join(files) if len(files) <= 12 else ", ".join(files[:12]) + ", ..."
    what = f"{len(files)} files differ" if len(files) > 1 else "1 file differs"
    head = f"{what} from the commit: {listed}"
    if why == "":
        return [
            head,
            "  only in provenance and timings (the commit and time of the runs, the sweep's "
            "directory, the solve times and what is drawn from them): every result in "
            f"{Path(reference) / RESULTS} equals the committed one",
        ]
    if why is None:
        return [head, f"  (no committed {RESULTS} to compare the results with)"]
    return [head, f"  results changed: {why} (git diff {reference} shows them)"]


def _verdict_lines(readme_text: str) -> list[str]:
    """The rows of the first table under a heading that names a verdict, as ``a | b | c``."""
    lines, inside, rows = readme_text.splitlines(), False, []
    for line in lines:
        if line.startswith("#"):
            if rows:
                break
            inside = "verdict" in line.lower()
        elif inside and line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= set(":- ") for c in cells):
                rows.append(" | ".join(cells))
        elif rows:
            break
    return rows


def headline(table1: pd.DataFrame, guess: str, readme_text: str = "") -> list[str]:
    """The report's headline for the console: the verdict rows of ``readme_text`` (the report's
    README) where it has a verdict table, and Table I's V* and side per row beside the paper's
    and the globally optimal MPC's."""
    out = []
    verdicts = _verdict_lines(readme_text)
    if verdicts:
        out += ["Verdicts:", *(f"  {row}" for row in verdicts)]
    out.append(f"Table I (initial guess '{guess}'): V* and side of the circle; the paper's, and "
               "the globally optimal MPC's")  # fmt: skip
    width = max(len(str(r)) for r in table1["controller"])
    for _, r in table1.iterrows():
        line = f"  {r['controller']:<{width}}  {r['cost']:6.0f} {r['side']:<5}"
        if pd.notna(r.get("paper_cost")):
            line += f"  paper {r['paper_cost']:.0f} {r.get('paper_side') or '?'}"
        if pd.notna(r.get("global_cost")):
            line += f"  global {r['global_cost']:.0f} {r['global_side']}"
        out.append(line)
    return out
