"""Per-run overhead by phase, from the lines that ``sitecustomize.py`` writes during a sweep.

A run's phases are the calls made directly by its Hydra task (``validate``, ``resume``,
``perturb``, ``build``, ``loop``, ``certificate``, ``records``, ``rerun``), each with its nested
calls included, except that Rerun's per-step logging (called from inside the loop) is counted as
``rerun`` and the solves (``OCP.solve``: the solver, and copying its arguments in) as ``solve``,
not as ``loop``.
``hydra_job`` is Hydra's part of a job around the task (logging set-up, ``.hydra/`` files),
``compose`` every composition of a job's config (the sweeper composes each job once to check it,
the launcher once more), ``other`` the rest of the task. Per sweep: ``launch`` (command start to
the first job, and every worker's start to its first job), ``aggregation``.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

RUN_PHASES = ("validate", "resume", "perturb", "build", "loop", "certificate", "records", "rerun")
PER_RUN = ("compose", "hydra_job", *RUN_PHASES, "other")


def read_profile(path: Path) -> list[tuple]:
    """``(pid, name, parent, t0, t1)`` of every complete line of the profile file."""
    out = []
    for line in Path(path).read_text().splitlines():
        try:
            pid, name, parent, t0, t1 = json.loads(line)
        except ValueError:
            continue
        out.append((pid, name, parent, t0, t1))
    return out


def analyse(events: list[tuple], t_start: float, t_end: float) -> dict:
    """Per-run phase times (s; lists, one entry per run) and per-sweep figures.

    Parameters
    ----------
    events : list of tuple
        :func:`read_profile` of one sweep.
    t_start, t_end : float
        ``time.time()`` when the command was started and when it returned.
    """
    by_pid = defaultdict(list)
    for e in events:
        by_pid[e[0]].append(e)
    # a closed loop: a Hydra task, or in batch mode each "run" inside one
    anchor = "run" if any(e[1] == "run" for e in events) else "task"
    runs = []
    for pid, _, _, t0, t1 in sorted((e for e in events if e[1] == anchor), key=lambda e: e[3]):
        inside = [e for e in by_pid[pid] if t0 <= e[3] and e[4] <= t1 and e[1] != anchor]
        phase = dict.fromkeys((*RUN_PHASES, "solve"), 0.0)
        for _, name, parent, a, b in inside:
            if parent == anchor and name in phase:
                phase[name] += b - a
            elif name in ("rerun", "solve") and parent == "loop":
                phase[name] += b - a
                phase["loop"] -= b - a
        phase["other"] = (t1 - t0) - sum(phase.values())
        job = [e for e in by_pid[pid] if e[1] == "job" and e[3] <= t0 and t1 <= e[4]]
        if job:  # Hydra's share of the job (and in batch mode the task's own), per closed loop
            j0, j1 = job[0][3], job[0][4]
            mine = [e for e in by_pid[pid] if e[1] == anchor and j0 <= e[3] and e[4] <= j1]
            phase["hydra_job"] = ((j1 - j0) - sum(e[4] - e[3] for e in mine)) / len(mine)
        else:
            phase["hydra_job"] = 0.0
        runs.append(phase)
    n = max(len(runs), 1)
    compose = sum(e[4] - e[3] for e in events if e[1] == "compose")
    for r in runs:
        r["compose"] = compose / n
    first_job = min((e[3] for e in events if e[1] == "job"), default=t_end)
    worker_starts = []
    for evs in by_pid.values():
        start = [e[3] for e in evs if e[1] == "process"]
        jobs = [e[3] for e in evs if e[1] == "job"]
        if start and jobs:
            worker_starts.append(min(jobs) - min(start))
    aggregation = sum(e[4] - e[3] for e in events if e[1] == "aggregation")
    per_run = {k: [r[k] for r in runs] for k in PER_RUN}
    total = [sum(r[k] for k in PER_RUN) for r in runs]
    return {
        "n_runs": len(runs),
        "wall_s": t_end - t_start,
        "solve_per_run": [r["solve"] for r in runs],
        "first_job_s": first_job - t_start,
        "worker_start_to_first_job_s": worker_starts,
        "aggregation_s": aggregation,
        "per_run": per_run,
        "overhead_per_run": total,
        "wall_minus_solve_per_run": (t_end - t_start - sum(r["solve"] for r in runs)) / n,
    }
