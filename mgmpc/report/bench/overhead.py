"""The per-run overhead of a sweep by phase (benchmarks/test_bench_overhead.py), before and now."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mgmpc.config import REPO
from mgmpc.report.bench.common import in_order, load, markdown

# The overhead benchmark run at the start commit of issue 18, against which reports/bench.md
# shows the per-run overhead (benchmarks/test_bench_overhead.py, MGMPC_BENCH_REPO)
OVERHEAD_BEFORE = REPO / "reports" / "bench" / "overhead_before.json"


# ... and its latest run alone, shown when the benchmark file has no overhead benchmark (a run of
# benchmarks/test_bench_overhead.py by itself, --benchmark-json=reports/bench/overhead.json)
OVERHEAD_NOW = REPO / "reports" / "bench" / "overhead.json"


# Phases of a run in benchmarks/overhead/phases.py, as the report names them
PHASES = {
    "compose": "Hydra: compose the job's config (sweeper check + launcher)",
    "hydra_job": "Hydra: the job around the task (logging, `.hydra/`)",
    "validate": "validate the config",
    "resume": "identity and resume check (code version, record lookup)",
    "perturb": "Monte-Carlo draw",
    "build": "build scenario, horizon, OCP",
    "loop": "closed loop without its solves",
    "certificate": "Theorem 1 certificate",
    "records": "records (frames, summary, files)",
    "rerun": "Rerun logging",
    "other": "rest of the run",
}


MODES = {
    "basic": "basic",
    "joblib": "joblib (2 jobs)",
    "batch_basic": "batch, basic",
    "batch_joblib": "batch, joblib (2 jobs)",
}


def overhead_table(runs: dict, before: dict) -> pd.DataFrame:
    """Median / p95 over a sweep's runs of every phase (ms), per mode, before and now."""
    cols = {}
    for label, src in (("before", before), ("now", runs)):
        for mode in in_order(src, list(MODES)):
            info = src[mode]
            per_run = {**info["per_run"], "total overhead": info["overhead_per_run"]}
            per_run["solves (not overhead)"] = info["solve_per_run"]
            cols[f"{MODES.get(mode, mode)}, {label}"] = {
                PHASES.get(k, k): f"{1e3 * np.median(v):.0f} / {1e3 * np.percentile(v, 95):.0f}"
                for k, v in per_run.items()
            }
    return pd.DataFrame(cols)


def overhead_section(runs: dict, before: dict, separate: bool = False) -> list[str]:
    """Per-run overhead of a sweep by phase (benchmarks/test_bench_overhead.py); ``separate``:
    from its own run (``reports/bench/overhead.json``), not the run of this report."""
    some = next(iter(runs.values()))
    sweeps = {}
    for label, src in (("before", before), ("now", runs)):
        for mode in in_order(src, list(MODES)):
            i = src[mode]
            sweeps[f"{MODES.get(mode, mode)}, {label}"] = {
                "commit": i.get("commit", ""),
                "runs": i["n_runs"],
                "wall (s)": f"{i['wall_s']:.1f}",
                "wall per run without its solves (s)": f"{i['wall_minus_solve_per_run']:.3f}",
                "command start to first job (s)": f"{i['first_job_s']:.1f}",
                "aggregation (s)": f"{i['aggregation_s']:.1f}",
                "load average at the end (1 min)": f"{i['load'][0]:.1f}",
            }
    return [
        "## Per-run overhead of a sweep",
        "",
        f"`benchmarks/test_bench_overhead.py`: one real sweep of {some['n_runs']} closed loops "
        "(draws 0-7 of the `montecarlo` preset x its three rows, IPOPT, Rerun logging on) per "
        "launcher, every phase of every run timed in every process of the sweep by "
        "`benchmarks/overhead/sitecustomize.py` (the same timer for any commit; 'before' is the "
        "start commit of issue 18, `reports/bench/overhead_before.json`). Overhead: a run's wall "
        "time without its solves. Median / p95 over the runs, ms; Hydra's composition is the "
        "sweep's total divided by its runs. One sweep each on the shared 2-core machine: the load "
        "average beside each shows how contended it was; differences of a few ms mean nothing."
        + (
            " These figures come from a run of the overhead benchmark by itself "
            "(`reports/bench/overhead.json`, commit in the second table), not from the run above."
            if separate
            else ""
        ),
        "",
        markdown(overhead_table(runs, before).fillna("")),
        "",
        "Per sweep (launch and aggregation are paid once):",
        "",
        markdown(pd.DataFrame(sweeps).fillna("")),
        "",
    ]


def overhead_of(data: dict) -> list[str]:
    """The overhead section of ``data``, or of the overhead benchmark's own run
    (:data:`OVERHEAD_NOW`) when ``data`` has none, against :data:`OVERHEAD_BEFORE`; nothing
    without either."""
    overhead = data["overhead"] or (load(OVERHEAD_NOW)["overhead"] if OVERHEAD_NOW.exists() else {})
    if not overhead:
        return []
    before = load(OVERHEAD_BEFORE)["overhead"] if OVERHEAD_BEFORE.exists() else {}
    return ["", *overhead_section(overhead, before, separate=not data["overhead"])]
