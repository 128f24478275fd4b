"""``python -m mgmpc.report.bench.regression NEW.json [--baseline SAVED.json]``: the gate of
``make bench-compare``.

Compares every benchmark of a pytest-benchmark run of ``benchmarks/`` with the same benchmark of
a saved run (default ``reports/bench/latest.json``, which ``make bench`` writes) and exits 1 if
one got slower by more than ``--threshold`` percent (``--flagged FILE`` lists those, one pytest
node id a line, for the confirming re-run of ``make bench-compare``).

Slower means both figures of a benchmark grew by more than the threshold: the median over its
rounds of the round time divided by the calibration workload timed around that round
(``benchmarks/conftest.py: calibrated``), and the median round time itself. A machine running
slower for a while, as shared machines do, moves the raw time but not the calibrated one; a
calibration caught by interference that spares the benchmark (a pure-Python workload beside a
compiled solver) moves the calibrated one but not the raw time; a slower program moves both.
pytest-benchmark's own ``--benchmark-compare-fail`` compares raw times, which on the machine this
was developed on moved by up to 70 % between two back-to-back runs of unchanged code.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from mgmpc.config import REPO

ROOT = REPO
DEFAULT_BASELINE = ROOT / "reports" / "bench" / "latest.json"


class RegressionInputError(ValueError):
    """A run file is missing or is not a calibrated pytest-benchmark run (one-line message)."""


def benchmark_names(path: Path) -> list[str]:
    """The names of the benchmarks in the run file ``path``."""
    return [b.get("fullname", "?") for b in _benchmarks(path)]


def _benchmarks(path: Path) -> list[dict]:
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise RegressionInputError(f"{path}: cannot read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise RegressionInputError(f"{path}: not a JSON file ({exc.msg})") from None
    if not isinstance(data, dict) or "benchmarks" not in data:
        raise RegressionInputError(f"{path}: not a pytest-benchmark run (no 'benchmarks')")
    return data["benchmarks"]


def medians(path: Path, only: set[str] | None = None) -> dict[str, tuple[float, float]]:
    """(calibrated, raw) median of every benchmark in the run file ``path`` (of those named in
    ``only``, if given): the median of round time / calibration time, and the median round
    time (s). ``make bench`` also records benchmarks the gate does not run, without
    calibration; only those compared must have it."""
    out = {}
    for b in _benchmarks(path):
        if only is not None and b.get("fullname") not in only:
            continue
        info = b.get("extra_info", {})
        rounds, cal = info.get("round_s"), info.get("calibration_s")
        if not rounds or not cal or len(rounds) != len(cal):
            raise RegressionInputError(
                f"{path}: benchmark {b.get('fullname', '?')} has no calibrated rounds "
                "(recorded before calibration existed: run `make bench` for a new baseline)"
            )
        r = np.asarray(rounds, float)
        out[b["fullname"]] = (float(np.median(r / np.asarray(cal, float))), float(np.median(r)))
    return out


def compare(baseline: dict, new: dict, threshold_pct: float):
    """One row per benchmark in both runs: the change (%) of the calibrated and of the raw median,
    regressed when both exceed ``threshold_pct``; and the names found only in ``new``."""
    common = [k for k in new if k in baseline]

    def change(i):
        return [100.0 * (new[k][i] / baseline[k][i] - 1.0) for k in common]

    table = pd.DataFrame(
        {"benchmark": common, "change_pct": change(0), "raw_change_pct": change(1)}
    )
    table["regressed"] = (table["change_pct"] > threshold_pct) & (
        table["raw_change_pct"] > threshold_pct
    )
    only_new = sorted(set(new) - set(baseline))
    return table.sort_values("change_pct", ascending=False), only_new


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m mgmpc.report.bench.regression", description=__doc__
    )
    ap.add_argument("new", type=Path, help="pytest-benchmark JSON of the run to check")
    ap.add_argument("--baseline", type=Path, default=DEFAULT_BASELINE)
    ap.add_argument("--threshold", type=float, default=10.0, help="percent (default 10)")
    ap.add_argument("--flagged", type=Path, help="write the regressed benchmarks' node ids here")
    args = ap.parse_args(argv)
    try:
        new = medians(args.new)
        base = medians(args.baseline, only=set(new))
        only_base = set(benchmark_names(args.baseline)) - set(new)
    except RegressionInputError as exc:
        print(f"mgmpc.report.bench.regression: error: {exc}", file=sys.stderr)
        return 2
    table, only_new = compare(base, new, args.threshold)
    if table.empty:
        print("mgmpc.report.bench.regression: error: no benchmark in both runs", file=sys.stderr)
        return 2
    bad = table[table["regressed"]]
    cal, raw = table["change_pct"], table["raw_change_pct"]
    print(
        f"{len(table)} benchmarks against {args.baseline}: median change calibrated "
        f"{cal.median():+.1f} % (range {cal.min():+.1f} % to {cal.max():+.1f} %), raw "
        f"{raw.median():+.1f} % ({raw.min():+.1f} % to {raw.max():+.1f} %); {len(bad)} slower "
        f"by more than {args.threshold:g} % in both."
    )
    for name in only_new:
        print(f"new, not in the baseline: {name}")
    if only_base:
        print(f"{len(only_base)} benchmarks of the baseline not in this run (not compared)")
    if args.flagged is not None:
        args.flagged.write_text("".join(f"{name}\n" for name in bad["benchmark"]))
    if len(bad):
        cols = ["benchmark", "change_pct", "raw_change_pct"]
        print(bad[cols].to_string(index=False, float_format="%+.1f"))
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
