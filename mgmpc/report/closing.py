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

import numpy as np
import pandas as pd

from mgmpc.report.sweep.aggregate import SCHEMA

# Columns of results.parquet that vary between identical runs or name where and when they ran
TIMING = tuple(name for name, _, _, meaning in SCHEMA if "(timing)" in meaning)
PROVENANCE_PREFIXES = ("prov.",)
PROVENANCE = ("code_version",)
RESULTS = "results.parquet"
# What a run ended with, beside the numbers it measured
OUTCOMES = (
    "side", "reached", "status", "failures", "fallbacks", "failures_feasible", "failed_steps",
    "certificate_held", "certificate_checked", "lanes_visited", "gt_loop_side",
    "gt_loop_failures",
)  # fmt: skip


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
    order = [c for c in ("job", "solver") if c in frame]
    return frame[keep].sort_values(order, kind="stable").reset_index(drop=True)


def _plain(value):
    """A cell as plain comparable data: a vector as a tuple, any missing value as ``None``
    (files written by other pandas versions spell them NaN, None or NA)."""
    if isinstance(value, np.ndarray | list | tuple):
        return tuple(_plain(v) for v in value)
    try:
        if pd.isna(value):
            return None
    except (TypeError, ValueError):
        pass
    return value.item() if isinstance(value, np.generic) else value


def _runs(n: int) -> str:
    return f"{n} run{'s' if n > 1 else ''}"


def committed_commits(repo: Path, reference: Path) -> str:
    """The commits the committed ``results.parquet`` of ``reference`` came from."""
    rel = (Path(reference).resolve() / RESULTS).relative_to(Path(repo).resolve())
    committed = _git(repo, "show", f"HEAD:{rel.as_posix()}")
    shas = pd.read_parquet(io.BytesIO(committed.stdout)).get("prov.git_sha", pd.Series([]))
    return ", ".join(sorted({str(sha)[:12] for sha in shas.dropna()})) or "unknown"


def result_difference(repo: Path, reference: Path) -> list[str] | None:
    """How ``reference``'s ``results.parquet`` differs from the committed one, timings and
    provenance apart: ``[]`` when it does not, else one phrase per kind of difference (outcomes
    such as the side or the failures; numbers, with the largest relative difference; the config
    as written); ``None`` when there is nothing to compare (no committed file, or no git)."""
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
        return [f"other runs ({len(added)} new, {len(gone)} no longer there)"]
    outcomes, numbers, config = [], [], []
    for col in sorted(set(old.columns) | set(new.columns)):
        if col not in old or col not in new:
            (config if col.startswith("cfg.") else outcomes).append(f"{col} (only one has it)")
            continue
        a, b = old[col], new[col]
        differ = pd.Series([_plain(x) != _plain(y) for x, y in zip(a, b, strict=True)])
        if not differ.any():
            continue
        n = int(differ.sum())
        if col.startswith("cfg."):
            config.append(f"{col} ({_runs(n)})")
        elif col not in OUTCOMES and all(map(pd.api.types.is_numeric_dtype, (a, b))):
            x, y = a[differ.to_numpy()].to_numpy(float), b[differ.to_numpy()].to_numpy(float)
            scale = np.maximum(np.abs(x), np.abs(y))
            rel = np.where(scale > 0, np.abs(x - y) / np.where(scale > 0, scale, 1.0), np.inf)
            worst = float(np.max(np.where(np.isnan(rel), np.inf, rel)))
            numbers.append(f"{col} in {_runs(n)} (at most {worst:.1e} relative)")
        else:
            outcomes.append(f"{col} in {_runs(n)}")
    out = []
    if outcomes:
        out.append("outcomes: " + ", ".join(outcomes))
    elif numbers or config:
        out.append("outcomes (sides, targets reached, failures, status): as committed")
    if numbers:
        out.append("numbers: " + ", ".join(numbers))
    if config:
        out.append("the config as written: " + ", ".join(config))
    return out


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
    if why == []:
        return [
            head,
            "  only in provenance and timings (the commit and time of the runs, the sweep's "
            "directory, the solve times and what is drawn from them): every result in "
            f"{Path(reference) / RESULTS} equals the committed one",
        ]
    if why is None:
        return [head, f"  (no committed {RESULTS} to compare the results with)"]
    return [
        head,
        f"  besides provenance and timings, the results differ from the committed ones, of "
        f"commit {committed_commits(repo, reference)} (git diff {reference}):",
        *(f"    {line}" for line in why),
    ]


def _verdict_lines(readme_text: str) -> list[str]:
    """``<claim>: <verdict>`` for every row of the report's verdict table (the first table whose
    header begins ``| claim | verdict |``), bold marks dropped."""
    rows, inside = [], False
    for line in readme_text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|"):
            if rows:
                break
            inside = False
        elif cells[:2] == ["claim", "verdict"]:
            inside = True
        elif inside and not all(set(c) <= set(":- ") for c in cells):
            rows.append(f"{cells[0]}: {cells[1].replace('**', '')}")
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
