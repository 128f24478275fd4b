"""Aggregation of any sweep: one tidy ``results.parquet``, tables and plots chosen by its shape.

- ``results.parquet``: one row per verified record (rejected Monte-Carlo draws and failed runs
  included, ``status`` column), the summary's figures, the overrides of the run
  (``ov.<key>``), its whole resolved config flattened (``cfg.<dotted key>``) and provenance
  (``prov.*``).
- ``summary.{md,csv}``: one row per group of runs (the swept keys other than a Monte-Carlo
  index or a jitter seed).
- ``pareto.png``: closed-loop cost against computational effort across the groups, the
  Pareto-efficient ones marked.
- ``heatmap_<metric>.png``: for sweeps over two or more keys besides the controller, every pair
  of them (median over the others), one panel per controller.
- ``montecarlo.{png,csv,md}``: when the sweep runs ``scenario.perturbation.index``, the
  distribution of V*(proposed)/V*(standard_n10) and of the solve-time ratio proposed/gran,
  bootstrap 95 % confidence intervals, rejected draws, and the share of scenarios where the
  long horizon changes the path choice.
- ``sweep.md``: all of it in words, with the launcher and whether solve times were measured
  under contention.
"""

from __future__ import annotations

import copy
import functools
import json
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from mgmpc.config import CANDIDATE_ALTERNATIVES, PAPER_SCENARIO
from mgmpc.report.stats import bootstrap_ci
from mgmpc.report.sweep import ground_truth as gt
from mgmpc.report.sweep.figures import plot_heatmaps, plot_montecarlo, plot_pareto
from mgmpc.report.sweep.loops import has_exact_feasibility, loop_tables
from mgmpc.report.sweep.scan import Scan, run_config, run_overrides, sweep_meta_data
from mgmpc.report.sweep.tables import commit_note
from mgmpc.store.records import write_parquet

log = logging.getLogger("mgmpc.report")

INDEX_KEY = "scenario.perturbation.index"
# Keys whose values only replicate a run (Monte-Carlo draw, seed of the guess jitter): the table
# per group aggregates over them
REPLICATE_KEYS = (INDEX_KEY, "guess.jitter_seed")
BASELINE = "standard_n10"
N_BOOT = 2000
SCHEMA_VERSION = 2  # of results.parquet: raise it when a column changes meaning or type
# Columns of the per-group table that are timings (they vary between identical runs)
TIMING = ("solve_ms_mean", "solve_ms_median", "effort_pct")


# results.parquet, one row per run: (column, Parquet type, unit, meaning). The README's schema
# table is this list; tests/test_cli_report.py reads the types back. "<key>" stands for any key.
SCHEMA = [
    ("schema_version", "int64", "", f"version of this schema ({SCHEMA_VERSION})"),
    ("controller", "string", "", "Table I row or controller config name (`controller.name`)"),
    ("guess", "string", "", "initial-guess strategy (`guess.strategy`)"),
    ("config_hash", "string", "", "hash of the resolved config: the run's identity"),
    ("code_version", "string", "", "git commit without dirty flag (resuming matches on it)"),
    ("label", "string", "", "the controller's display label"),
    ("scenario", "string", "", "scenario name"),
    ("solver", "string", "", "solver backend (`solver.name`)"),
    ("transcription", "string", "", "`multiple_shooting` or `single_shooting` of the OCP"),
    (
        "status",
        "string",
        "",
        "`ok`; `failed` (every solve failed, or the cost is not finite: "
        "not in the tables, `reason` says which); or `rejected` for a Monte-Carlo draw that was "
        "not solved",
    ),
    ("reason", "string", "", "why a draw was rejected or a run failed (those rows only)"),
    ("complete", "bool", "", "the record is complete (always true here)"),
    ("n_vars", "int64", "", "decision variables of the OCP"),
    ("n_constraints", "int64", "", "constraints of the OCP"),
    ("plant_dt", "double", "s", "plant step"),
    ("n_steps", "int64", "", "closed-loop steps"),
    ("cost", "double", "", "V* = sum of l_s(x_{k+1}, u_k) over the loop (the paper's)"),
    ("cost_alt", "double", "", "sum of l_s(x_k, u_k) (the other bookkeeping)"),
    ("solve_ms_mean", "double", "ms", "mean solve time per step (timing)"),
    ("solve_ms_median", "double", "ms", "median solve time per step (timing)"),
    ("solve_ms_p95", "double", "ms", "95th percentile of the solve time (timing)"),
    ("solve_ms_max", "double", "ms", "largest solve time (timing)"),
    ("solver_ms_mean", "double", "ms", "mean of the solver's own t_wall_total (timing)"),
    ("solver_ms_median", "double", "ms", "median of the solver's own t_wall_total (timing)"),
    ("iters_mean", "double", "", "mean solver iterations per step"),
    ("iters_max", "int64", "", "most solver iterations in one step"),
    ("func_count_mean", "double", "", "function evaluations per step (black-box backends only)"),
    ("failures", "int64", "", "failed solves in the loop"),
    ("failures_feasible", "int64", "", "failed solves whose Theorem 1 candidate was feasible"),
    ("failed_steps", "list<int64>", "", "steps whose solve failed"),
    ("fallbacks", "int64", "", "steps that applied the fallback input"),
    ("side", "string", "", "side of the circular obstacle passed: above, below or none"),
    (
        "reached",
        "bool",
        "",
        "within `scenario.reach_tol` of the target at the end (null: rejected)",
    ),
    ("final_distance", "double", "m", "distance to the target at the end"),
    ("min_clearance", "double", "", "smallest ellipse level at a sample (< 1: inside an obstacle)"),
    ("max_penetration_m", "double", "m", "deepest penetration of an obstacle between samples"),
    ("time_inside_s", "double", "s", "time inside an obstacle between samples"),
    ("certificate_held", "int64", "", "steps whose Theorem 1 candidate was feasible"),
    ("certificate_checked", "int64", "", "steps whose Theorem 1 candidate was checked"),
    ("certificate_max_violation", "double", "", "largest constraint violation of a candidate"),
    (
        "candidate_below_optimum",
        "int64",
        "",
        "feasible candidates cheaper than the solve's optimum",
    ),
    (
        "certificate_held_{brake_at_boundary,hold_one_step,hold_all}",
        "int64",
        "",
        "steps whose alternative candidate was feasible (mgmpc/closed_loop/certificate.py)",
    ),
    (
        "next_ocp_checked",
        "int64",
        "",
        "steps after a successful solve whose OCP was checked "
        "exactly (`analysis.exact_feasibility`)",
    ),
    ("next_ocp_feasible", "int64", "", "of those, OCPs feasible (a point found by Gurobi)"),
    ("next_ocp_infeasible", "int64", "", "of those, OCPs certified infeasible"),
    ("next_ocp_undecided", "int64", "", "of those, OCPs neither (a time limit)"),
    ("next_ocp_infeasible_steps", "list<int64>", "", "steps whose OCP is certified infeasible"),
    ("next_ocp_max_violation", "double", "", "largest violation of a feasible point found"),
    (
        "commitment_step",
        "int64",
        "",
        "first step from which every plan passes the side obstacle on the loop's side",
    ),
    ("detection_step", "int64", "", "first step whose plan is level with another obstacle"),
    ("lanes_visited", "list<int64>", "", "lanes the plant drove in, in order (with `lanes`)"),
    ("gt_loop_cost", "double", "", "V* of the globally optimal MPC (`analysis.global_reference`)"),
    ("gt_loop_side", "string", "", "side the globally optimal MPC passes"),
    ("gt_loop_failures", "int64", "", "steps the globally optimal MPC did not solve to optimality"),
    (
        "gt_loop_{reached,iters_mean,certificate_*,next_ocp_*,commitment_step,detection_step}",
        "as above",
        "",
        "the same figures of the globally optimal MPC's loop",
    ),
    ("gt_max_suboptimality_pct", "double", "%", "largest excess of a local solve over the optimum"),
    ("gt_steps_other_side", "int64", "", "steps whose optimal plan passes the other side"),
    ("gt_steps_not_optimal", "int64", "", "steps whose global solve was not certified"),
    ("gt_not_optimal_status", "list<string>", "", "Gurobi statuses of those steps"),
    ("gt_steps_forced_not_certified", "int64", "", "steps a forced side was not certified"),
    ("gt_steps_side_out_of_reach", "int64", "", "steps where one side was infeasible"),
    ("gt_max_gap", "double", "", "largest relative MIP gap of a certified solve"),
    ("gt_deciding_step", "int64", "", "first step whose local plan passes on a definite side"),
    ("gt_margin_at_decision_pct", "double", "%", "cost margin between the two sides there"),
    ("gt_preferred_at_decision", "string", "", "the cheaper side (forced optima) there"),
    ("gt_first_preferred", "string", "", "the first definite cheaper side along the loop"),
    ("gt_flips", "int64", "", "changes of the cheaper side along the loop"),
    ("gt_time_s", "double", "s", "time of the global solves (timing)"),
    ("analysis_s", "double", "s", "time of the whole ground-truth analysis (timing)"),
    ("k_s", "int64", "steps", "steps of the first segment"),
    ("dt1", "double", "s", "step of the first segment"),
    ("n_long", "int64", "steps", "steps of all later segments together (Table I's k_f - k_s)"),
    ("dt2", "double", "s", "step of the second segment (Table I's Delta t_2; null: one segment)"),
    ("long_model", "string", "", "model of the second segment"),
    ("segments", "list<string>", "", "every segment as `model:steps×dt`, e.g. `coarse:3×0.4`"),
    ("covered_s", "double", "s", "time the horizon covers"),
    ("build_s", "double", "s", "time to build the OCP and solver (timing)"),
    ("wall_s", "double", "s", "wall time of the run (timing)"),
    ("mc.obstacle<i>.{x,y,a,b,vx}", "double", "m, m/s", "a Monte-Carlo draw's obstacle i"),
    ("mc.x0", "list<double>", "", "a Monte-Carlo draw's start state"),
    ("prov.git_sha", "string", "", "git commit of the run, `-dirty` with uncommitted code changes"),
    ("prov.pkg.<package>", "string", "", "version of each pinned package"),
    ("prov.{python,host,machine,timestamp}", "string", "", "interpreter, host, CPU, UTC time"),
    ("prov.cpu_count", "int64", "", "cores of the host"),
    (
        "ov.<key>",
        "as parsed",
        "",
        "the run's override `<key>=<value>`, as Hydra parses it (a list or dict: JSON text)",
    ),
    ("cfg.<key>", "as in the config", "", "the whole resolved config, dotted keys; vectors lists"),
    ("job", "string", "", "the run's directory name"),
    ("job_num", "int64", "", "the job number of the sweep (-1: none)"),
]


# --- reading ---------------------------------------------------------------------------------


def _flatten(data, prefix: str, out: dict) -> None:
    """Dotted keys of a config: mappings and lists of mappings by key or index, a vector or a
    matrix (list of numbers or of lists) one cell, as a list."""
    if isinstance(data, dict):
        for k, v in data.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(data, list) and any(isinstance(v, dict) for v in data):
        for i, v in enumerate(data):
            _flatten(v, f"{prefix}.{i}", out)
    else:
        out[prefix] = data


def _overrides(run_dir: Path, summary: dict) -> dict:
    """The run's command-line overrides, key -> value typed as Hydra parses it (``k_s=5`` is
    an int, ``guess.jitter=1e-13`` a float, ``scale_weights=true`` a bool)."""
    out = {}
    for item in run_overrides(run_dir, summary):
        key, value = _parsed_override(str(item))
        out[key] = copy.deepcopy(value)
    return out


@functools.lru_cache(maxsize=4096)
def _parsed_override(item: str) -> tuple[str, Any]:
    """``(key, value)`` of one override (the runs of a sweep repeat most of theirs)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        o = OverridesParser.create().parse_override(item)
        return o.key_or_group, o.value()
    except Exception:  # a grammar Hydra's parser does not take: keep the text
        key, _, value = item.partition("=")
        return key.lstrip("+~"), value


def _segments(cfg: dict) -> list[str] | None:
    """Every segment of the run's horizon as ``"model:steps×dt"`` (``"coarse:3×0.4"``)."""
    segs = (cfg.get("controller") or {}).get("segments")
    if not isinstance(segs, list):
        return None
    return [f"{s.get('model')}:{s.get('steps')}×{s.get('dt'):g}" for s in segs]


def _typed(col: pd.Series) -> pd.Series:
    """One Parquet type per column: booleans (nullable), integers, floats, lists, text; a
    column mixing kinds (numbers and text) becomes text."""
    missing = [v is None or (isinstance(v, float) and math.isnan(v)) for v in col]
    col = col.where(~pd.Series(missing, index=col.index), None)  # NaN of a missing key: None
    present = [v for v, m in zip(col, missing, strict=True) if not m]
    kinds = {type(v) for v in present}
    if not present or kinds == {str}:
        return col
    if kinds == {bool}:
        return col.astype("boolean")
    if kinds == {int}:
        return col.astype("int64" if len(present) == len(col) else "Int64")
    if kinds <= {int, float}:
        return col.astype(float)
    if kinds == {list}:
        try:
            pa.array(list(col))
            return col
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            pass
    return pd.Series([None if v is None else str(v) for v in col], index=col.index, dtype=object)


def load_runs(scan: Scan) -> pd.DataFrame:
    """One row per verified record of ``scan`` (see the module docstring): solved, rejected
    draws and failed runs, each with its ``status``."""
    rows = []
    for run_dir, summary in scan.records:
        s = dict(summary)
        s.setdefault("status", "ok")
        for k in ("files", "checksum", "overrides"):  # verified already; overrides: ov.*
            s.pop(k, None)
        row: dict = {}
        prov = s.pop("provenance", {}) or {}
        drawn = s.pop("perturbation", None)
        row["schema_version"] = SCHEMA_VERSION
        for k, v in s.items():
            row[k] = json.dumps(v) if isinstance(v, dict) else v
        if drawn:
            for i, o in enumerate(drawn.get("obstacles", [])):
                for k in ("x", "y", "a", "b", "vx"):
                    if k in o:
                        row[f"mc.obstacle{i}.{k}"] = o[k]
            row["mc.x0"] = drawn.get("x0")
        for k, v in prov.items():
            if k == "packages":
                for pkg, ver in (v or {}).items():
                    row[f"prov.pkg.{pkg}"] = ver
            else:
                row[f"prov.{k}"] = v
        for k, v in _overrides(run_dir, summary).items():  # a list or dict value as JSON text
            row[f"ov.{k}"] = json.dumps(v) if isinstance(v, dict | list) else v
        config = run_config(run_dir)
        row["segments"] = _segments(config)
        flat: dict = {}
        _flatten(config, "", flat)
        row |= {f"cfg.{k}": v for k, v in flat.items()}
        row["job"] = run_dir.name
        head = run_dir.name.split("_", 1)[0]
        row["job_num"] = int(head) if head.isdigit() else -1
        row["run_dir"] = str(run_dir)
        rows.append(row)
    df = pd.DataFrame(rows).sort_values(["job_num", "run_dir"], kind="stable")
    df = df.reset_index(drop=True)
    for col in df.columns:
        if df[col].dtype == object:
            df[col] = _typed(df[col])
    return _conform(df)


# SCHEMA's types: a column that happens to be empty or null in one sweep (no failed steps, no
# second segment) keeps its declared type in results.parquet
_DTYPES = {"int64": "Int64", "double": "float64", "bool": "boolean", "string": "string"}
_LISTS = {
    "list<int64>": pa.list_(pa.int64()),
    "list<double>": pa.list_(pa.float64()),
    "list<string>": pa.list_(pa.string()),
}


def _conform(df: pd.DataFrame) -> pd.DataFrame:
    """Cast the scalar columns SCHEMA names to their declared types (integers without nulls
    stay plain ``int64``); list columns get theirs from :func:`arrow_schema`."""
    for name, kind, _, _ in SCHEMA:
        if name not in df or kind not in _DTYPES:
            continue
        if kind == "int64" and df[name].notna().all():
            df[name] = df[name].astype("int64")
        else:
            df[name] = df[name].astype(_DTYPES[kind])
    return df


def arrow_schema(df: pd.DataFrame) -> pa.Schema:
    """The Parquet schema of ``df``, list columns of SCHEMA typed as declared."""
    schema = pa.Schema.from_pandas(df, preserve_index=False)
    for name, kind, _, _ in SCHEMA:
        if name in df and kind in _LISTS:
            i = schema.get_field_index(name)
            schema = schema.set(i, pa.field(name, _LISTS[kind]))
    return schema


def sweep_meta(sweep_dir: Path) -> dict:
    """Launcher, parallelism and experiment of the sweep, from its ``multirun.yaml``.

    A directory of sweeps without one of its own (``make reproduce``: ``local/`` and
    ``global/``) is contended if any of its sweeps is.
    """
    meta = {"launcher": "unknown", "n_jobs": None, "experiment": None, "contended": False}
    hydra = sweep_meta_data(sweep_dir)
    if not hydra:
        subs = [sweep_meta(p.parent) for p in sorted(Path(sweep_dir).glob("*/multirun.yaml"))]
        meta["contended"] = any(m["contended"] for m in subs)
        return meta
    launcher = hydra.get("launcher", {}) or {}
    target = str(launcher.get("_target_", ""))
    name = target.rsplit(".", 1)[-1] or "unknown"
    n_jobs = launcher.get("n_jobs")
    if "Slurm" in name or "Local" in name:
        n_jobs = launcher.get("array_parallelism", n_jobs)
    meta |= {
        "launcher": name,
        "n_jobs": n_jobs,
        "experiment": (hydra.get("runtime", {}).get("choices", {}) or {}).get("experiment"),
    }
    # Jobs of a parallel launcher share the cores: their solve times are contended.
    meta["contended"] = name != "BasicLauncher" and n_jobs not in (1, None)
    if name == "LocalLauncher":
        meta["contended"] = True  # submitit_local starts every job at once
    return meta


def swept_keys(runs: pd.DataFrame) -> list[str]:
    """Override keys that take more than one value across the runs, in override order."""
    keys = [c for c in runs.columns if c.startswith("ov.")]
    return [c[3:] for c in keys if runs[c].astype(str).nunique(dropna=False) > 1]


# --- statistics ------------------------------------------------------------------------------


def group_table(runs: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """One row per combination of ``keys`` over the runs that were solved."""
    ok = runs[runs["status"] == "ok"].copy()
    cols = [f"ov.{k}" for k in keys]
    ok = ok.drop(columns=[k for k in keys if k in ok]).rename(
        columns=dict(zip(cols, keys, strict=True))
    )
    if not keys:
        ok["all"] = "all"
        keys = ["all"]
    agg = []
    for vals, grp in ok.groupby(keys, sort=False, dropna=False):
        vals = vals if isinstance(vals, tuple) else (vals,)
        sides = grp["side"].value_counts()
        row = dict(zip(keys, vals, strict=True))
        row |= {
            "runs": len(grp),
            "cost_mean": grp["cost"].mean(),
            "cost_median": grp["cost"].median(),
            "solve_ms_mean": grp["solve_ms_mean"].mean(),
            "solve_ms_median": grp["solve_ms_median"].median(),
            "iters_mean": grp["iters_mean"].mean(),
            "n_vars": grp["n_vars"].median(),
            "covered_s": grp["covered_s"].median() if "covered_s" in grp else math.nan,
            "failures": int(grp["failures"].sum()),
            "runs_with_failures": int((grp["failures"] > 0).sum()),
            "collisions": int((grp["min_clearance"] < 1 - 1e-6).sum()),
            "reached_pct": 100.0 * grp["reached"].astype(bool).mean(),
            "side": " ".join(f"{k} {v}" for k, v in sides.items()),
            **(
                {
                    "lanes": " ".join(
                        f"{k} {v}" for k, v in grp["lanes_visited"].value_counts().items()
                    )
                }
                if "lanes_visited" in grp and grp["lanes_visited"].notna().any()
                else {}
            ),
            "certificate": f"{int(grp['certificate_held'].sum())}/"
            f"{int(grp['certificate_checked'].sum())}",
        }
        agg.append(row)
    t = pd.DataFrame(agg)
    base = t[t[keys[0]] == BASELINE] if keys[0] == "controller" else t.iloc[:0]
    if len(base) == 1:
        t.insert(t.columns.get_loc("solve_ms_median") + 1, "effort_pct", math.nan)
        t["effort_pct"] = 100.0 * t["solve_ms_mean"] / float(base["solve_ms_mean"].iloc[0])
    return t


def _pair_name(controller: str) -> str:
    """Short name of a controller in the Monte-Carlo quantities (``standard`` for the paper's
    baseline, the vehicle rows without their group and ``v_``)."""
    name = controller.rsplit("/", 1)[-1]  # a config-group choice: vehicle/proposed
    return "standard" if name == BASELINE else name.removeprefix("v_")


# The columns of a Monte-Carlo sweep's montecarlo.csv: one row per paired quantity
MC_STATS = ["quantity", "n", "mean", "mean_ci_low", "mean_ci_high", "median", "median_ci_low",
            "median_ci_high", "p05", "p95"]  # fmt: skip


def montecarlo(runs: pd.DataFrame) -> dict:
    """Paired per-scenario ratios and path changes of a Monte-Carlo sweep, with bootstrap CIs."""
    ctrl = "ov.controller" if "ov.controller" in runs else "controller"
    idx = runs[f"ov.{INDEX_KEY}"].astype(int)
    runs = runs.assign(_index=idx, _ctrl=runs[ctrl].astype(str))
    rejected = sorted(set(runs.loc[runs["status"] == "rejected", "_index"]))
    ok = runs[runs["status"] == "ok"]
    wide = ok.pivot_table(
        index="_index",
        columns="_ctrl",
        values=["cost", "solve_ms_mean", "failures", "min_clearance", "reached"],
        aggfunc="first",
    )
    side = ok.pivot_table(index="_index", columns="_ctrl", values="side", aggfunc="first")
    out: dict = {
        "scenarios_drawn": int(runs["_index"].nunique()),
        "rejected": len(rejected),
        "rejected_reasons": sorted(
            set(runs.loc[runs["status"] == "rejected", "reason"].astype(str))
        )
        if rejected
        else [],
        "controllers": sorted(set(ok["_ctrl"])),
        "scenarios_solved": int(ok["_index"].nunique()),
    }
    have = set(ok["_ctrl"])
    per: dict[str, pd.Series] = {}
    passed = side.isin(["above", "below"])  # "none": stopped before the circle (no target)

    def changed(a: str, b: str) -> pd.Series:
        # only scenarios where both passed the circle: a deadlock is no choice of path
        both = passed[a] & passed[b]
        return (side[a] != side[b]).astype(float).where(both)

    # the lanes driven, in order (the vehicle scenario): a lane choice, where the side of the
    # car ahead is no choice (it is passed on the left or not at all)
    lanes = None
    if "lanes_visited" in ok and ok["lanes_visited"].notna().any():
        lanes = (
            ok.set_index(["_index", "_ctrl"])["lanes_visited"]
            .map(lambda v: None if v is None else tuple(int(x) for x in v))
            .unstack()
        )

    def lanes_differ(a: str, b: str) -> pd.Series:
        both = lanes[a].notna() & lanes[b].notna()
        return (lanes[a] != lanes[b]).astype(float).where(both)

    def reached_more(a: str, b: str) -> pd.Series:
        r = ok.pivot_table(index="_index", columns="_ctrl", values="reached", aggfunc="first")
        return r[a].astype(float) - r[b].astype(float)

    order = list(dict.fromkeys(ok["_ctrl"]))  # sweep order
    if order:  # the baseline first; none without a solved run (every draw rejected)
        base = BASELINE if BASELINE in have else order[0]
        order = [base] + [c for c in order if c != base]
    # every pair, the later against the earlier: each row against the baseline first
    pairs = [(b, a) for i, a in enumerate(order) for b in order[i + 1 :]]
    names = {}  # quantity -> (controller, the one it is compared with), for the figure
    for a, b in pairs:
        sa, sb = _pair_name(a), _pair_name(b)
        names |= {f"{q}_ratio_{sa}_{sb}": (a, b) for q in ("cost", "time")}
        per[f"cost_ratio_{sa}_{sb}"] = wide["cost"][a] / wide["cost"][b]
        per[f"time_ratio_{sa}_{sb}"] = wide["solve_ms_mean"][a] / wide["solve_ms_mean"][b]
        per[f"path_changed_{sa}_vs_{sb}"] = changed(a, b)
        if lanes is not None:
            per[f"lanes_differ_{sa}_vs_{sb}"] = lanes_differ(a, b)
        per[f"reached_{sa}_minus_{sb}"] = reached_more(a, b)
    frame = pd.DataFrame(per)
    stats = []
    for name, col in frame.items():
        col = col.dropna()
        m, lo, hi = bootstrap_ci((col,), np.mean, n_resamples=N_BOOT)
        md, mlo, mhi = bootstrap_ci((col,), np.median, n_resamples=N_BOOT, seed=1)
        stats.append(
            {
                "quantity": name,
                "n": int(col.size),
                "mean": m,
                "mean_ci_low": lo,
                "mean_ci_high": hi,
                "median": md,
                "median_ci_low": mlo,
                "median_ci_high": mhi,
                "p05": float(col.quantile(0.05)) if col.size else math.nan,
                "p95": float(col.quantile(0.95)) if col.size else math.nan,
            }
        )
    out["per_scenario"] = frame
    # whether the side obstacle was passed on both sides in some scenario (else the side is no
    # choice here, as with the car ahead on a motorway)
    out["two_sided"] = bool(side.isin(["above"]).any().any() and side.isin(["below"]).any().any())
    out["stats"] = pd.DataFrame(stats, columns=MC_STATS)  # the columns also of no pair at all
    out["pairs"] = names
    if wide.empty:  # every draw rejected: no run to count
        out["runs_with_failures"], out["collisions"] = {}, {}
        return out
    fails = wide["failures"].fillna(0)
    out["runs_with_failures"] = {c: int((fails[c] > 0).sum()) for c in fails.columns}
    clear = wide["min_clearance"]
    out["collisions"] = {c: int((clear[c] < 1 - 1e-6).sum()) for c in clear.columns}
    return out


# --- the report ------------------------------------------------------------------------------


def _md(df: pd.DataFrame, digits: int = 1) -> str:
    shown = df.copy()
    for col in shown.columns:
        if shown[col].dtype.kind == "f":
            shown[col] = shown[col].round(digits)
    return shown.astype(object).where(shown.notna(), "–").to_markdown(index=False)


def path_choices(runs: pd.DataFrame, keys: list[str], paper: dict | None) -> pd.DataFrame | None:
    """Per variant (the swept keys other than the controller): how many of the paper's rows pass
    the circle on the paper's side. ``None`` unless the sweep holds every row of the paper."""
    ok = runs[runs["status"] == "ok"]
    if (
        not paper
        or not set(paper) <= set(ok["controller"])
        or set(ok["scenario"]) != {PAPER_SCENARIO}
    ):
        return None
    other = [k for k in keys if k not in ("controller", INDEX_KEY)]
    cells = ok[[f"ov.{k}" for k in other]].astype(object).fillna("–").astype(str)
    variant = cells.agg(", ".join, axis=1) if other else "all"
    out = []
    for v, grp in ok.assign(_variant=variant).groupby("_variant", sort=False):
        grp = grp.drop_duplicates("controller", keep="last")
        sides = dict(zip(grp["controller"], grp["side"], strict=True))
        wrong = [c for c in paper if c in sides and sides[c] != paper[c]["side"]]
        row = {"variant": v, "rows": sum(c in sides for c in paper)}
        row |= {c: sides.get(c, "") for c in paper}
        row |= {"matching": row["rows"] - len(wrong), "mismatched": ", ".join(wrong) or "-"}
        out.append(row)
    return pd.DataFrame(out)


def _init_statement(runs: pd.DataFrame, keys: list[str], paper: dict | None) -> str | None:
    """Which variants (e.g. initial-guess strategies) reproduce the paper's path choices."""
    pm = path_choices(runs, keys, paper)
    if pm is None:
        return None
    other = [k for k in keys if k not in ("controller", INDEX_KEY)]
    full = pm[pm["matching"] == len(paper)]["variant"].tolist()
    ref = ", ".join(f"{c} {paper[c]['side']}" for c in paper)
    lines = [
        "Side of the circle passed by every Table I row, per variant ("
        + (", ".join(f"`{k}`" for k in other) or "the sweep")
        + f"); the paper: {ref}.",
        "",
        _md(pm),
        "",
        f"Variants that reproduce the paper's path choices for all {len(paper)} rows: "
        + (", ".join(f"`{g}`" for g in full) if full else "**none**")
        + ".",
    ]
    return "\n".join(lines)


def _span(runs: pd.DataFrame) -> float | None:
    """Seconds from the start of the first run to the last record (provenance timestamps).

    A resumed sweep spans its interruption too."""
    if "prov.timestamp" not in runs:
        return None
    end = pd.to_datetime(runs["prov.timestamp"], utc=True, errors="coerce")
    took = pd.to_timedelta(runs["wall_s"].fillna(0.0), unit="s") if "wall_s" in runs else 0
    span = (end.max() - (end - took).min()).total_seconds()
    return span if math.isfinite(span) else None


def aggregate(scan: Scan, out: Path, paper: dict | None = None, figures: bool = True) -> dict:
    """Write ``results.parquet``, tables and plots of a sweep's verified records into ``out``.

    Parameters
    ----------
    scan : Scan
        The sweep's verified records (:func:`mgmpc.report.sweep.scan.scan_sweep`).
    out : Path
        Report directory (created).
    paper : dict, optional
        The paper's Table I rows (:func:`tables.load_paper`), for the init statement.
    figures : bool
        The Pareto plot and heatmaps over the swept keys (a horizon search has its own,
        :mod:`mgmpc.report.search`: its keys are one design each).

    Returns
    -------
    dict
        ``runs``, ``keys``, ``table``, ``meta`` and, for a Monte-Carlo sweep, ``montecarlo``.
    """
    sweep_dir, out = scan.sweep_dir, Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = load_runs(scan)
    meta = sweep_meta(sweep_dir)
    keys = swept_keys(runs)
    if "controller" in keys:  # the controller first: it colours and labels every plot
        keys = ["controller"] + [k for k in keys if k != "controller"]
    table_of_runs = runs.drop(columns=["run_dir"])
    write_parquet(out / "results.parquet", table_of_runs, schema=arrow_schema(table_of_runs))
    group_keys = [k for k in keys if k not in REPLICATE_KEYS]
    table = group_table(runs, group_keys)
    table.to_csv(out / "summary.csv", index=False)
    note = "contended cores" if meta["contended"] else ""
    result = {"runs": runs, "keys": keys, "table": table, "meta": meta}
    if figures and len(table) >= 2:
        plot_pareto(table, group_keys, out / "pareto.png", note)
    # the preset of a directory of several sweeps (make reproduce: table1 and table1_global)
    # partitions the runs; it is no axis of a heatmap
    heat = (
        plot_heatmaps(runs, [k for k in keys if k not in (*REPLICATE_KEYS, "experiment")], out)
        if figures
        else []
    )
    wall = _span(runs)
    commit, dirty = commit_note(runs.get("prov.git_sha", pd.Series(dtype=object)))
    lines = [
        f"# Sweep report: {meta['experiment'] or sweep_dir.name}",
        "",
        scan.header(),
        "",
        "Swept keys: "
        + (", ".join(f"`{k}`" for k in keys) or "none")
        + f". Launcher `{meta['launcher']}`"
        + (f" with {meta['n_jobs']} parallel jobs" if meta["n_jobs"] else "")
        + f". Code: {commit}. Which sweep, and when: at the end.",
        "",
        *([dirty, ""] if dirty else []),
    ]
    timing = [c for c in TIMING if c in table]
    lines += ["## Per group", "", _md(table.drop(columns=timing)), ""]
    lines += ["`certificate` is held/checked steps of the Theorem 1 candidate (recursive "]
    lines += ["feasibility certificate); `collisions` counts runs that entered an obstacle.", ""]
    lines += [
        "Timing (solve times per group, `effort_pct` relative to standard_n10): measured once "
        "per run, so they vary between identical runs; every other figure here is the same "
        "on every run of the same commit.",
        "",
        _md(table[group_keys + timing] if group_keys else table[timing]),
        "",
    ]
    if meta["contended"]:
        lines += [
            "**These solve times were measured by jobs running in parallel on shared cores "
            "(contended): compare them within this sweep only. `make bench` times one closed "
            "loop at a time.**",
            "",
        ]
    if figures and len(table) >= 2:
        lines += ["![pareto](pareto.png)", ""]
    for p in heat:
        lines += [f"![{p.stem}]({p.name})", ""]
    stmt = _init_statement(runs, keys, paper)
    if stmt:
        path_choices(runs, keys, paper).to_csv(out / "path_choices.csv", index=False)
        lines += ["## Path choice against the paper", "", stmt, ""]
    if f"ov.{INDEX_KEY}" in runs:
        result["montecarlo"], section = write_montecarlo(runs, out)
        lines += section
    lines += _path_claim_sections(runs, out, result)
    lines += _feasibility_section(runs, out, result)
    lines += [
        "## Which sweep, and when",
        "",
        f"Sweep `{sweep_dir}`"
        + (f"; {wall / 60:.1f} min from the first run's start to the last record" if wall else "")
        + ".",
        "",
    ]
    (out / "sweep.md").write_text("\n".join(lines))
    return result


def write_montecarlo(runs: pd.DataFrame, out: Path) -> tuple[dict, list[str]]:
    """A Monte-Carlo sweep's ``montecarlo.csv``, ``montecarlo_per_scenario.csv`` and
    ``montecarlo.png`` in ``out``; the comparison (:func:`montecarlo`) and sweep.md's section."""
    mc = montecarlo(runs)
    mc["stats"].to_csv(out / "montecarlo.csv", index=False)
    mc["per_scenario"].to_csv(out / "montecarlo_per_scenario.csv")
    return mc, montecarlo_section(mc, out)


def montecarlo_section(mc: dict, out: Path) -> list[str]:
    """The Monte-Carlo section of sweep.md (and montecarlo.png): the ratios and path changes of
    every pair of controllers, or why there is no pair."""
    drawn = (
        f"{mc['scenarios_drawn']} scenarios drawn, {mc['rejected']} rejected before solving ("
        + ("; ".join(mc["rejected_reasons"][:3]) or "none")
        + "), "
    )
    if mc["stats"].empty:  # one controller, or none solved a draw: nothing is paired
        return ["## Monte-Carlo", "", drawn + f"{mc['scenarios_solved']} solved (by "
                f"{', '.join(mc['controllers']) or 'no controller'}). A Monte-Carlo comparison "
                "pairs two controllers on each scenario; this sweep has no such pair, so there is "
                "no ratio to show (its runs are in results.parquet).", ""]  # fmt: skip
    drawn += (
        f"{len(mc['per_scenario'])} solved with every controller ({', '.join(mc['controllers'])})."
    )
    plot_montecarlo(mc, out / "montecarlo.png")
    return [
        "## Monte-Carlo",
        "",
        drawn,
        "",
        "Per-scenario ratios (paired by scenario index); 95 % CIs by percentile bootstrap "
        f"({N_BOOT} resamples); a ratio of V* has a long tail where the second controller's "
        "V* is small, so read its median. `path_changed_<a>_vs_<b>` is 1 when the two pass "
        "the scenario's side obstacle (`scenario.side_obstacle`: the circle, or car A) on "
        "different sides, counted over the scenarios where both passed it (`n`), so its mean "
        "is the share of scenarios where the horizon changes the path choice; "
        "`reached_<a>_minus_<b>` is +1 where only the first reached the target by the end of "
        "the loop (the other stopped in front of an obstacle), -1 the other way round; "
        "`lanes_differ_<a>_vs_<b>` (a scenario with lanes) is 1 when the two drove different "
        "sequences of lanes.",
        "",
        _md(mc["stats"], 3),
        "",
        f"Runs with failed solves: {mc['runs_with_failures']}; runs entering an obstacle: "
        f"{mc['collisions']}.",
        "",
        "![montecarlo](montecarlo.png)",
        "",
    ]


def _path_claim_sections(runs: pd.DataFrame, out: Path, result: dict) -> list[str]:
    """The ground truth of a sweep with ``analysis.global_reference``, and the share of loops
    passing below per controller when every controller has replicates (e.g. robustness)."""
    lines = []
    if gt.has_ground_truth(runs):
        table = gt.ground_truth_table(runs)
        result["ground_truth"] = table
        table.to_csv(out / "ground_truth.csv", index=False)
        lines += [
            "## Ground truth: the local loop against the globally optimal MPC",
            "",
            "Per run: the side and V* of the local closed loop and of the globally optimal "
            "MPC (`loop_side`, `loop_cost`: every OCP solved to a certified global optimum, from "
            "the same start); `deciding_step` is the first step at which the local plan passes "
            "the circle on a definite side, `preferred_at_decision` the side whose forced optimum "
            "is lower there and `margin_at_decision_pct` the margin (J_above − J_below)/J* in % "
            "(> 0: below is cheaper); `flips` counts the changes of the preferred side along the "
            "loop; `steps_other_side` the steps at which the local plan passes the other side "
            "than the global optimum of the same OCP; `max_suboptimality_pct` the largest "
            "suboptimality of a local solve; `steps_not_optimal` the steps whose global solve "
            "ended without a certificate, `max_gap` the largest relative gap of those that did.",
            "",
            _md(table.rename(columns=lambda c: c.removeprefix("gt_")), 3),
            "",
        ]
        if gt.plot_margins(runs, out / "margins.png"):
            lines += ["![margins](margins.png)", ""]
    sizes = runs[runs["status"] != "rejected"].groupby("controller").size()
    if len(sizes) and sizes.min() >= 8:
        shares = gt.side_shares(runs)
        result["side_shares"] = shares
        shares.to_csv(out / "side_shares.csv", index=False)
        lines += [
            "## Share of closed loops passing below the circle",
            "",
            "Per controller over all its runs in this sweep, with an exact (Clopper–Pearson) "
            "95 % interval; `none`: the loop did not pass the circle. The interval treats the "
            "runs as independent draws; where one swept key decides the side (below), they are "
            "not, and the share is that of the sweep's configurations.",
            "",
            _md(shares, 1),
            "",
        ]
        if "guess" in runs and runs["guess"].nunique() > 1:
            by_guess = gt.side_shares(runs, by="guess")
            by_guess.to_csv(out / "side_shares_by_guess.csv", index=False)
            wide = by_guess.pivot(index="controller", columns="guess", values="share_below_pct")
            wide = wide.loc[list(dict.fromkeys(by_guess["controller"]))].reset_index()
            wide.columns.name = None
            lines += [
                "Per initial-guess strategy (% of its loops passing below):",
                "",
                _md(wide, 0),
                "",
            ]
    return lines


def _counts(loops: pd.DataFrame, held: str, checked: str) -> list[str]:
    """``held/checked`` per run ("–" where the columns or a figure are missing)."""
    if held not in loops or checked not in loops:
        return ["–"] * len(loops)
    return [
        "–" if pd.isna(c) or pd.isna(h) else f"{int(h)}/{int(c)}"
        for h, c in zip(loops[held], loops[checked], strict=True)
    ]


def _feasibility_section(runs: pd.DataFrame, out: Path, result: dict) -> list[str]:
    """``loops.csv`` and ``loop_steps.csv`` (:mod:`mgmpc.report.sweep.loops`) of a sweep with the
    exact feasibility check, and its counts beside Theorem 1's candidates per run."""
    if not has_exact_feasibility(runs):
        return []
    loops, steps = loop_tables(runs)
    result["loops"], result["loop_steps"] = loops, steps
    loops.to_csv(out / "loops.csv", index=False)
    steps.to_csv(out / "loop_steps.csv", index=False)
    view = pd.DataFrame({"controller": loops["controller"], "reading": loops["reading"]})
    if loops["transcription"].nunique() > 1:
        view["transcription"] = loops["transcription"]
    for p, name in (("", "loop"), ("gt_loop_", "global loop")):
        if f"{p}next_ocp_checked" not in loops:
            continue
        view[f"{name}: next OCP feasible"] = _counts(
            loops, f"{p}next_ocp_feasible", f"{p}next_ocp_checked"
        )
        view[f"{name}: infeasible"] = loops[f"{p}next_ocp_infeasible"]
        for cand, key in (("candidate", ""), *((c, f"_{c}") for c in CANDIDATE_ALTERNATIVES)):
            view[f"{name}: {cand}"] = _counts(
                loops, f"{p}certificate_held{key}", f"{p}certificate_checked"
            )
    return [
        "## Recursive feasibility, exactly",
        "",
        "After every successful solve: whether the OCP at the next state is feasible at all "
        "(`next OCP feasible`: steps with a feasible next OCP / steps checked; `infeasible`: "
        "those certified infeasible; Gurobi on the OCP with a zero objective, its "
        "FeasibilityTol 1e-6: `mgmpc/closed_loop/feasibility.py`), beside Theorem 1's candidate "
        "on the same steps (`candidate`: the proof's construction; `brake_at_boundary`: the "
        "boundary input u_ks braking where it enters the next segment (NUSH) instead of zero; "
        "`hold_one_step`, `hold_all`: besides, the previous plan's input kept one more node, or "
        "as long as its horizon covers, before the CI-keeping inputs: "
        "`mgmpc/closed_loop/certificate.py`). Per run in "
        "[loops.csv](loops.csv), per step in [loop_steps.csv](loop_steps.csv).",
        "",
        _md(view, 0),
        "",
    ]
