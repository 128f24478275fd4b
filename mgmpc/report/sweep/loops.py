"""What the verdict table reads of a sweep: one row per closed loop and one per closed-loop step.

A sweep whose runs checked the exact feasibility of the next OCP (``analysis.exact_feasibility``:
``experiment=ground_truth``, ``experiment=verdicts``) gets two files in its report, committed
with the preset's report so that ``make reproduce`` builds the verdict table of
``reports/README.md`` from them without the run directories:

- ``loops.csv``: per run its row, reading, backend and transcription, and the figures the claims
  of ``conf/paper/claims.yaml`` are decided by (side, V*, reached, n_vars, covered time, the
  Theorem 1 candidates, the exact feasibility counts, the detection and commitment steps, solves
  stopped by a limit), and with the ground truth the same of the globally optimal loop
  (``gt_loop_*``);
- ``loop_steps.csv``: per run and step the solver's iterations and evaluations (what the effort
  verdicts count: machine-independent), its status and whether it succeeded.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from mgmpc.config import CANDIDATE_ALTERNATIVES
from mgmpc.report.sweep.ground_truth import readings
from mgmpc.store.records import STEPS

# Figures of a run, and the same of its globally optimal loop where the ground truth ran
LOOP_FIGURES = [
    "n_vars",
    "covered_s",
    "side",
    "cost",
    "reached",
    "failures",
    "iters_mean",
    "func_count_mean",
    "certificate_held",
    "certificate_checked",
    *(f"certificate_held_{name}" for name in CANDIDATE_ALTERNATIVES),
    "next_ocp_checked",
    "next_ocp_feasible",
    "next_ocp_infeasible",
    "next_ocp_undecided",
    "next_ocp_infeasible_steps",
    "next_ocp_max_violation",
    "commitment_step",
    "detection_step",
]
# The globally optimal loop's: the same figures but those of the run's OCP (its size, the time
# it covers) and of the local solver (iterations, evaluations, the feasible point's violation)
GLOBAL_FIGURES = [
    f for f in LOOP_FIGURES
    if f not in ("n_vars", "covered_s", "iters_mean", "func_count_mean", "next_ocp_max_violation")
]  # fmt: skip
LIMITED = "SOLVER_RET_LIMITED"  # a solve stopped by an iteration, evaluation or time limit
STEP_COLUMNS = ["step", "iterations", "solver_func_count", "success", "status", "return_code"]


def has_exact_feasibility(runs: pd.DataFrame) -> bool:
    """Whether the sweep's runs checked the next OCP's feasibility exactly."""
    return "next_ocp_checked" in runs and runs["next_ocp_checked"].notna().any()


def _steps(run_dir: str) -> pd.DataFrame:
    steps = pd.read_parquet(Path(run_dir) / STEPS)
    return steps[[c for c in STEP_COLUMNS if c in steps]]


def loop_tables(runs: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(``loops.csv``, ``loop_steps.csv``) of the solved runs of a sweep (module docstring)."""
    ok = runs[runs["status"] == "ok"].assign(reading=readings(runs))
    keys = ["job", "controller", "reading", "solver", "transcription", "scenario"]
    loops, steps = [], []
    for _, run in ok.iterrows():
        s = _steps(run["run_dir"])
        limited = s["return_code"] == LIMITED
        row = {k: run.get(k) for k in keys}
        row |= {k: run.get(k) for k in LOOP_FIGURES}
        row |= {
            "limited_solves": int(limited.sum()),
            "limited_status": ", ".join(sorted(set(s.loc[limited, "status"]))),
            "code": run.get("prov.git_sha"),
        }
        row |= {f"gt_loop_{k}": run.get(f"gt_loop_{k}") for k in GLOBAL_FIGURES}
        loops.append(row)
        steps.append(s.assign(job=run["job"]).rename(columns={"solver_func_count": "func_count"}))
    frame = pd.DataFrame(loops)
    frame = frame.dropna(axis=1, how="all")  # no ground truth: no gt_loop_* columns
    per_step = pd.concat(steps, ignore_index=True) if steps else pd.DataFrame()
    if len(per_step):
        per_step = per_step[["job", *(c for c in per_step.columns if c != "job")]]
    return frame, per_step
