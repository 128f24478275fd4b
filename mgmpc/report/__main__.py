"""``python -m mgmpc.report <sweep dir>``: Table I, path choices per guess, Fig. 2, deviations.

The report goes to ``<sweep dir>/report`` (or ``--out``). ``--reference DIR`` writes the
committed reference instead (``make reproduce``/``make report``: ``reports/``, with ``--readme
README.md`` for the README's block), and only for a whole, unchanged preset whose every run is
verified (:func:`reference_refusal`). Every report is built in a staging directory inside its
destination and moved into place file by file once it is whole, so a failure leaves the previous
report as it was; files of the previous report that this one does not write are removed. A report
replaces or removes only files that an earlier report wrote (its ``report.json`` lists them): a
destination holding another file of a name the report writes is refused before anything moves.
"""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import sys
from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path

import pandas as pd

from mgmpc.config import CLAIMS, CONF, PAPER_SCENARIO, PAPER_TABLE, REPO, register_configs
from mgmpc.files import (
    DirLock,
    os_error_line,
    read_json,
    remove_dead_temporaries,
    temporary_path,
    write_atomic,
)
from mgmpc.report.bench.common import DEFAULT_JSON
from mgmpc.report.bench.effort import table1_effort
from mgmpc.report.bench.fmincon import class_ratios
from mgmpc.report.search import build_search_report, is_search, search_refusal
from mgmpc.report.sweep.claims import cells, load_claims, load_evidence
from mgmpc.report.sweep.figures import guess_paths, trajectories
from mgmpc.report.sweep.readme import bench_note, render_readme
from mgmpc.report.sweep.scan import Scan, run_config, scan_sweep
from mgmpc.report.sweep.tables import (
    ReportError,
    collect,
    commit_note,
    fmt,
    guess_table,
    load_paper,
    pattern_matches,
    results_view,
    table1,
    table1_latex,
    to_markdown,
    with_bench_effort,
)
from mgmpc.report.sweep.verdict import render as render_verdicts
from mgmpc.report.sweep.verdict import render_paths
from mgmpc.store.records import dumps

log = logging.getLogger("mgmpc.report")


def default_guess() -> str:
    """The initial-guess strategy of ``conf/config.yaml`` (Table I's main rows)."""
    from hydra import compose, initialize_config_dir

    register_configs()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return str(compose("config").guess.strategy)


def _scene(runs):
    """Obstacles, target and |p_y| bound from the first run's config."""
    sc = run_config(Path(runs["run_dir"].iloc[0]))["scenario"]
    plant = sc["models"][sc["plant_model"]]
    target = [sc["x_ref"][i] for i in plant["position"]]
    return sc["obstacles"], target, plant["state_upper"][plant["position"][1]]


def publish(out: Path, build: Callable[[Path], dict]) -> dict:
    """Run ``build(stage)`` into a staging directory, then move its files into ``out``.

    ``build`` returns what ``report.json`` records; ``report.json`` (listing the files) is moved
    last. The report directory is locked meanwhile: a second report into it is refused.

    Raises
    ------
    ReportError
        If ``out`` cannot be created, written or is in use.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"{out}: cannot create the report directory ({exc.strerror})") from None
    try:
        lock = DirLock(out, "report").acquire()
    except OSError as exc:  # read-only, a file in the way, or another report running
        raise ReportError(f"{out}: cannot write the report ({os_error_line(exc)})") from None
    try:
        remove_dead_temporaries(out)
        stage = temporary_path(out / "report")
        os.mkdir(stage, 0o777)
        try:
            record = build(stage)
            files = sorted(p.name for p in stage.iterdir() if p.is_file())
            old = _previous_files(out)
            foreign = [n for n in [*files, "report.json"] if n not in old and (out / n).exists()]
            if foreign:
                raise ReportError(
                    f"{out}: holds {', '.join(foreign)}, which no earlier report wrote there "
                    "(report.json does not list it): not replaced; choose another --out"
                )
            write_atomic(stage / "report.json", dumps({**record, "files": files}).encode())
            for name in [*files, "report.json"]:
                os.replace(stage / name, out / name)
            for name in sorted(set(old) - set(files) - {"report.json"}):
                (out / name).unlink(missing_ok=True)  # left over from a report of another shape
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    finally:
        lock.release()
    return record


def _previous_files(out: Path) -> list[str]:
    """The files of the report in ``out`` (its ``report.json`` among them), ``[]`` for none."""
    try:
        files = read_json(out / "report.json").get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(files, list):
        return []
    names = [f for f in files if isinstance(f, str) and "/" not in f and not f.startswith(".")]
    return [*names, "report.json"]


def reference_refusal(scan: Scan) -> str | None:
    """Why the sweep may not replace a committed reference report, or ``None``.

    A reference is the whole preset (``-m experiment=<name>`` and no other override of the
    runs; for a directory of several sweeps, each of them), every run verified and present, of
    one code version.
    """
    if scan.excluded:
        d, why = scan.excluded[0]
        return f"{len(scan.excluded)} records excluded (first: {scan.rel(d)}: {why})"
    for task in scan.meta.get("parts") or [scan.meta.get("task") or []]:
        task = [str(t) for t in task]
        if len(task) != 1 or not task[0].startswith("experiment="):
            return f"not a whole preset (overrides of the runs: {' '.join(task) or 'none'})"
    if scan.expected is None or len(scan.records) != scan.expected:
        return f"partial sweep: {len(scan.records)} of {scan.expected or '?'} runs"
    return None


def _update_readme_block(readme: Path, t1, bench: dict | None) -> None:
    """Replace the reference table between the markers of the top-level README: reproducible
    figures only, so the block changes only when a result (or the saved bench run) does."""
    start, end = "<!-- table1:start -->", "<!-- table1:end -->"
    text = readme.read_text()
    if start not in text or end not in text:
        return
    cols = [
        "controller",
        "n_vars",
        "cost",
        "cost_alt",
        "paper_cost",
        "failures",
        "side",
        "paper_side",
        "global_side",
        "global_cost",
        "paper_effort_pct",
    ]
    block = (
        f"{start}\nGenerated by `make reproduce` (default initial guess); details in "
        f"[reports/README.md](reports/README.md). {bench_note(bench, 'reports/')}\n\n"
        f"{to_markdown(results_view(t1, cols))}\n{end}"
    )
    head, rest = text.split(start, 1)
    write_atomic(readme, (head + block + rest.split(end, 1)[1]).encode())


def _preset_results(out: Path) -> tuple:
    """The ground-truth table and the side shares of the committed preset reports in ``out``
    (``out/ground_truth``, ``out/robustness``, as ``make sweep`` writes them), and where each
    came from; None for a preset not run yet."""
    found, sources = [], {}
    for key, preset, name in (("gt", "ground_truth", "ground_truth.csv"),
                              ("shares", "robustness", "side_shares.csv"),
                              ("by_guess", "robustness", "side_shares_by_guess.csv")):  # fmt: skip
        path = out / preset / name
        if not path.is_file():
            found.append(None)
            continue
        found.append(pd.read_csv(path))
        shas = sorted(set(pd.read_parquet(out / preset / "results.parquet")["prov.git_sha"]))
        sources[key] = f"[{preset}/sweep.md]({preset}/sweep.md), code {', '.join(shas)}"
    gt, shares, by_guess = found
    return gt, shares, sources, by_guess


def verdict_sections(
    paper: dict, reports: Path = REPO / "reports"
) -> tuple[str, str, pd.DataFrame]:
    """(first screen, sections below it, every cell) of the verdicts: the claims of
    ``conf/paper/claims.yaml`` decided from the committed reports of ``experiment=ground_truth``
    and ``experiment=verdicts`` (``reports/<preset>/loops.csv``), the timed effort from the
    saved ``make bench`` run."""
    claims = load_claims(CLAIMS)
    ev = load_evidence(reports, paper=paper)
    table = cells(claims, ev)
    ratio = paper["proposed"]["effort_pct"] / paper["gran"]["effort_pct"]
    return (*render_verdicts(claims, table, ev, class_ratios(DEFAULT_JSON), ratio), table)


def build_report(
    scan: Scan, out: Path, paper_path: Path, guess: str, contended: bool = False
) -> dict:
    """Write the Table I report files of the sweep's verified records into ``out``
    (``contended``: its jobs shared the cores, from the aggregation's sweep metadata)."""
    paper = load_paper(paper_path)
    runs = collect(scan.records)
    # the effort of the saved bench run for the local rows' solver (the global rows time Gurobi)
    solvers = set(runs.loc[runs["method"] != "global", "solver"])
    bench = table1_effort(DEFAULT_JSON, solvers.pop()) if len(solvers) == 1 else None
    t1 = with_bench_effort(table1(runs, paper, guess), bench)
    gt = guess_table(runs, paper)
    pm = pattern_matches(runs, paper)
    fmt(t1).to_csv(out / "table1.csv", index=False)
    (out / "table1.md").write_text(to_markdown(results_view(t1)) + "\n")
    (out / "table1.tex").write_text(
        table1_latex(t1, f"mgmpc Table I, {commit_note(runs['git_sha'])[0]}")
    )
    gt.to_csv(out / "guesses.csv", index=False)
    runs.drop(columns=["run_dir"]).to_csv(out / "runs.csv", index=False)
    obstacles, target, y_bound = _scene(runs)
    sel = runs[runs["method"] == guess].drop_duplicates("controller", keep="last")
    trajectories(
        t1, sel, obstacles, target, y_bound, out / "trajectories.png", f"initial guess '{guess}'"
    )
    guess_paths(runs, obstacles, target, y_bound, out / "guesses.png")
    paths = render_paths(t1, *_preset_results(REPO / "reports"))
    screen, below, verdict_cells = verdict_sections(paper)
    verdict_cells.to_csv(out / "verdicts.csv", index=False)
    text = render_readme(
        t1, gt, pm, runs, guess, scan.sweep_dir, paths, bench, contended, (screen, below)
    )
    title, rest = text.split("\n", 1)
    (out / "README.md").write_text(f"{title}\n\n{scan.header()}\n{rest}")
    return {"table1": t1, "guesses": gt, "patterns": pm, "runs": runs, "bench": bench}


def table1_shaped(runs, paper: dict, guess: str) -> bool:
    """Whether a sweep is (part of) Table I: rows of the paper, swept over nothing but the row,
    the initial guess and the preset (table1 beside table1_global), with runs of ``guess``.
    Other sweeps get only the aggregation."""
    from mgmpc.report.sweep.aggregate import swept_keys

    ok = runs[runs["status"] == "ok"]
    return (
        set(ok["scenario"]) == {PAPER_SCENARIO}  # another scenario is never compared with the paper
        and set(swept_keys(runs)) <= {"controller", "guess.strategy", "experiment"}
        and set(ok["controller"]) <= set(paper)
        and (ok["guess"] == guess).any()
    )


def report_sweep(
    sweep_dir: Path,
    out: Path,
    paper_path: Path | None = None,
    guess: str | None = None,
    reference: Path | None = None,
    readme: Path | None = None,
    strict: bool = False,
) -> dict:
    """The report of any sweep: the aggregation (mgmpc.report.sweep.aggregate) always, Table I, the
    guesses and Fig. 2 (:func:`build_report`) when the sweep is Table I-shaped.

    Written to ``reference`` instead of ``out`` when the sweep may replace it
    (:func:`reference_refusal`; then ``readme``'s Table I block is updated too); otherwise a
    :class:`ReportError` with ``strict``, else a warning and the report goes to ``out``.
    """
    from mgmpc.report.sweep.aggregate import aggregate

    paper_path = paper_path or PAPER_TABLE
    paper = load_paper(paper_path)
    scan = scan_sweep(sweep_dir)
    search = is_search(sweep_dir)
    target = out
    if reference is not None:
        why = search_refusal(scan, sweep_dir) if search else reference_refusal(scan)
        if why is None:
            target = reference
        elif strict:
            raise ReportError(f"{reference} left unchanged: {why}")
        else:
            log.warning("%s left unchanged (%s): report written to %s", reference, why, out)
    guess = guess or default_guess()
    result: dict = {}

    def build(stage: Path) -> dict:
        result.update(aggregate(scan, stage, paper, figures=not search))
        if search:  # front.csv, front.png, search.md (mgmpc.report.search)
            result.update(build_search_report(scan, stage, REPO))
        elif table1_shaped(result["runs"], paper, guess):
            contended = result["meta"]["contended"]
            result.update(build_report(scan, stage, paper_path, guess, contended))
        else:
            log.info("not a Table I sweep (swept: %s): aggregation only", result["keys"])
        return {**scan.as_json(), "guess": guess, "n_runs": len(result["runs"])}

    # the reference and the README's block together, one report at a time: a second
    # `make reproduce` waits for the first's instead of failing after its sweep
    with DirLock(Path(target), "report", wait=True) if target == reference else nullcontext():
        publish(Path(target), build)
        if readme is not None and target == reference and "table1" in result:
            _update_readme_block(Path(readme), result["table1"], result.get("bench"))
    result["out"], result["guess"] = Path(target), guess
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mgmpc.report",
        description=__doc__.split("\n\n", 1)[0],
    )
    parser.add_argument("sweep_dir", type=Path, help="sweep directory (searched recursively)")
    parser.add_argument("--out", type=Path, help="report directory (default: <sweep_dir>/report)")
    parser.add_argument(
        "--reference",
        type=Path,
        help="write this committed reference instead, only for a whole, verified preset",
    )
    parser.add_argument(
        "--readme", type=Path, help="with --reference: update this README's Table I block"
    )
    parser.add_argument("--paper", type=Path, default=PAPER_TABLE)
    parser.add_argument(
        "--guess",
        default=None,
        help="strategy of Table I's main rows (default: guess.strategy of conf/config.yaml)",
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(levelname)s: %(message)s")
    out = args.out or args.sweep_dir / "report"
    try:
        result = report_sweep(
            args.sweep_dir, out, args.paper, args.guess, args.reference, args.readme, strict=True
        )
    except OSError as exc:  # e.g. the disk filled up or a file became unwritable mid-way
        print(f"mgmpc.report: error: {os_error_line(exc)}", file=sys.stderr)
        return 2
    except ReportError as exc:
        print(f"mgmpc.report: error: {exc}", file=sys.stderr)
        return 2
    log.info("report written to %s", result["out"])
    if args.reference is not None and result["out"] == args.reference:
        _closing(result, args.reference, args.readme)
    return 0


def _closing(result: dict, reference: Path, readme: Path | None) -> None:
    """The last lines of ``make reproduce``: the headline, and what changed in the reference."""
    from mgmpc.report.closing import describe, headline

    lines = []
    if "table1" in result:
        text = (reference / "README.md").read_text() if (reference / "README.md").is_file() else ""
        lines += headline(result["table1"], result.get("guess", ""), text)
    lines += describe(reference, readme)
    print("\n".join(lines))


if __name__ == "__main__":
    raise SystemExit(main())
