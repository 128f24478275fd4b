"""Compare the records of two sweeps run by run (``python tools/compare_sweeps.py A B``).

Runs are matched by their directory below the sweep (job number and subdir; a sweep of sweeps
such as ``make reproduce``'s local/ and global/ is searched whole), or with ``--by hash`` by their
identity, the config hash, when two sweeps name their runs differently. For every pair it compares
``summary.json`` (every key but timings and provenance), ``config.yaml`` byte for byte and the
columns of ``steps.parquet`` and ``predictions.parquet`` (timing columns apart), and prints how
many pairs are identical and, for the rest, by how much they differ: the summary keys that
differ in how many runs, the largest differences of V* and of each numeric steps column, and the
runs whose side, failures or target reached changed. Plain data only (JSON, Parquet).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

# timings, and provenance (the commit that ran a record is no result of it)
TIMING_KEYS = {
    "solve_ms_mean", "solve_ms_median", "solve_ms_p95", "solve_ms_max", "solver_ms_mean",
    "solver_ms_median", "build_s", "wall_s", "analysis_s", "gt_time_s", "provenance", "files",
    "checksum", "code_version",
}  # fmt: skip
TIMING_COLUMNS = ["solve_time_s", "t_wall_total_s"]


def _runs(sweep: Path, by: str = "name") -> dict[str, Path]:
    """The run directories below ``sweep`` (not the pool of displaced records), keyed by their
    path below it or by their config hash."""
    sweep = Path(sweep)
    found = [p.parent for p in sorted(sweep.rglob("summary.json")) if ".mgmpc" not in p.parts]
    if by == "hash":
        return {json.loads((r / "summary.json").read_text())["config_hash"]: r for r in found}
    return {str(r.relative_to(sweep)): r for r in found}


def _summary(run: Path) -> dict:
    data = json.loads((run / "summary.json").read_text())
    return {k: v for k, v in data.items() if k not in TIMING_KEYS}


def _frame(run: Path, name: str) -> pd.DataFrame | None:
    path = run / name
    if not path.exists():
        return None
    return pd.read_parquet(path).drop(columns=TIMING_COLUMNS, errors="ignore")


def _numeric_diff(a: pd.DataFrame, b: pd.DataFrame) -> dict[str, float]:
    out = {}
    for col in a.columns.intersection(b.columns):
        x, y = a[col], b[col]
        if len(x) == len(y) and pd.api.types.is_numeric_dtype(x) and not x.equals(y):
            d = np.abs(x.to_numpy(float) - y.to_numpy(float))
            out[col] = float(np.nanmax(d)) if np.isfinite(d).any() else float("nan")
    return out


def compare(a: Path, b: Path, by: str = "name") -> dict:
    """The comparison of sweeps ``a`` and ``b`` (see the module docstring), runs matched ``by``
    ``"name"`` or ``"hash"``."""
    ra, rb = _runs(a, by), _runs(b, by)
    common = sorted(set(ra) & set(rb))
    result = {
        "by": by,
        "runs": (len(ra), len(rb), len(common)),
        "identical": 0,
        "summary_keys": Counter(),
        "steps_columns": {},
        "steps_differ": 0,
        "predictions_differ": 0,
        "config_differs": 0,
        "cost_abs": [],
        "cost_rel": [],
        "changed": [],
    }
    for name in common:
        sa, sb = _summary(ra[name]), _summary(rb[name])
        keys = [k for k in sorted(set(sa) | set(sb)) if sa.get(k) != sb.get(k)]
        result["summary_keys"].update(keys)
        same_config = (ra[name] / "config.yaml").read_bytes() == (
            rb[name] / "config.yaml"
        ).read_bytes()
        result["config_differs"] += not same_config
        fa, fb = _frame(ra[name], "steps.parquet"), _frame(rb[name], "steps.parquet")
        steps_same = (fa is None and fb is None) or (
            fa is not None and fb is not None and fa.equals(fb)
        )
        if not steps_same and fa is not None and fb is not None:
            result["steps_differ"] += 1
            for col, d in _numeric_diff(fa, fb).items():
                result["steps_columns"][col] = max(result["steps_columns"].get(col, 0.0), d)
        pa, pb = _frame(ra[name], "predictions.parquet"), _frame(rb[name], "predictions.parquet")
        preds_same = (pa is None and pb is None) or (
            pa is not None and pb is not None and pa.equals(pb)
        )
        result["predictions_differ"] += not preds_same
        if not keys and same_config and steps_same and preds_same:
            result["identical"] += 1
        if isinstance(sa.get("cost"), float) and isinstance(sb.get("cost"), float):
            d = abs(sa["cost"] - sb["cost"])
            result["cost_abs"].append(d)
            result["cost_rel"].append(d / max(abs(sa["cost"]), 1.0))
        flips = [k for k in ("side", "failures", "reached", "status") if sa.get(k) != sb.get(k)]
        if flips:
            result["changed"].append((name, {k: (sa.get(k), sb.get(k)) for k in flips}))
    return result


def report(result: dict) -> str:
    na, nb, n = result["runs"]
    lines = [f"runs: {na} and {nb}, {n} matched by {result['by']}; identical (timings aside): "
             f"{result['identical']} of {n}"]  # fmt: skip
    if result["summary_keys"]:
        keys = ", ".join(f"{k} ({c})" for k, c in result["summary_keys"].most_common())
        lines.append(f"summary keys that differ (in how many runs): {keys}")
    lines.append(
        f"config.yaml differs in {result['config_differs']}, steps.parquet in "
        f"{result['steps_differ']}, predictions.parquet in {result['predictions_differ']} runs"
    )
    if result["cost_abs"]:
        lines.append(
            f"V*: largest difference {max(result['cost_abs']):.3g} "
            f"(relative {max(result['cost_rel']):.2g}); median {np.median(result['cost_abs']):.3g}"
        )
    if result["steps_columns"]:
        worst = sorted(result["steps_columns"].items(), key=lambda kv: -kv[1])
        lines.append("steps columns, largest difference: " + ", ".join(
            f"{c} {d:.2g}" for c, d in worst[:12]))  # fmt: skip
    lines.append(f"runs whose side, failures, reached or status changed: {len(result['changed'])}")
    lines += [f"  {name}: {what}" for name, what in result["changed"][:20]]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python tools/compare_sweeps.py", description=__doc__)
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--by", choices=("name", "hash"), default="name", help="how runs are matched")
    args = ap.parse_args(argv)
    print(report(compare(args.a, args.b, args.by)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
