"""Phase timer for the per-run overhead benchmark (benchmarks/test_bench_overhead.py).

Put this directory first on ``PYTHONPATH`` and set ``MGMPC_PROFILE=<file>``: every Python
process of a sweep (the launching one, joblib's workers, submitit's tasks) then wraps the
functions of a run's phases and appends one JSON line per call to ``<file>`` (``O_APPEND``: a
line per ``write``, whole even with several writers): ``[pid, name, parent, t0, t1]``, times
``time.time()``. Nothing in mgmpc knows about it, so the same timer measures any commit. Without
``MGMPC_PROFILE`` it does nothing.
"""

from __future__ import annotations

import os

PATH = os.environ.get("MGMPC_PROFILE")

if PATH:
    import functools
    import importlib
    import json
    import threading
    import time

    _fd = os.open(PATH, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    _stack = threading.local()
    _PID = os.getpid()

    def _emit(name: str, parent: str | None, t0: float, t1: float) -> None:
        os.write(_fd, (json.dumps([os.getpid(), name, parent, t0, t1]) + "\n").encode())

    _emit("process", None, time.time(), time.time())  # interpreter up, before any import

    def timed(name: str, fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            stack = _stack.__dict__.setdefault("names", [])
            parent = stack[-1] if stack else None
            stack.append(name)
            t0 = time.time()
            try:
                return fn(*args, **kwargs)
            finally:
                _emit(name, parent, t0, time.time())
                stack.pop()

        wrapper.__mgmpc_timed__ = True
        return wrapper

    def patch(module: str, attr: str, name: str) -> None:
        owner_path, _, leaf = attr.rpartition(".")
        owner = importlib.import_module(module)
        for part in owner_path.split(".") if owner_path else ():
            owner = getattr(owner, part)
        fn = getattr(owner, leaf, None)
        if fn is not None and not getattr(fn, "__mgmpc_timed__", False):
            setattr(owner, leaf, timed(name, fn))

    # Hydra: composing a job's config, and the job around the task function
    patch("hydra._internal.config_loader_impl", "ConfigLoaderImpl.load_sweep_config", "compose")
    import hydra.core.utils as _utils

    _run_job = _utils.run_job

    def _run_job_timed(task_function, *args, **kwargs):
        return _run_job(timed("task", task_function), *args, **kwargs)

    _utils.run_job = timed("job", _run_job_timed)
    # mgmpc's phases (imported inside the run function, so module attributes are looked up per
    # call; validate is imported by mgmpc.__main__ at its import, after this)
    PHASES = [
        ("mgmpc.config", "validate", "validate"),
        ("mgmpc.store.resume", "completed", "resume"),
        ("mgmpc.store.resume", "code_version", "resume"),
        ("mgmpc.jobs.batch", "one_run", "run"),
        ("mgmpc.problem.perturb", "perturb", "perturb"),
        ("mgmpc.problem.scenario", "build_scenario", "build"),
        ("mgmpc.mpc.horizon", "build_horizon", "build"),
        ("mgmpc.mpc.ocp", "build_ocp", "build"),
        ("mgmpc.closed_loop.loop", "run_closed_loop", "loop"),
        ("mgmpc.mpc.ocp", "OCP.solve", "solve"),
        ("mgmpc.closed_loop.certificate", "certify_closed_loop", "certificate"),
        ("mgmpc.closed_loop.summary", "steps_frame", "records"),
        ("mgmpc.closed_loop.summary", "predictions_frame", "records"),
        ("mgmpc.closed_loop.summary", "summarize", "records"),
        ("mgmpc.store.records", "provenance", "records"),
        ("mgmpc.store.records", "write_run", "records"),
        ("mgmpc.closed_loop.rerun_log", "RunLog.__init__", "rerun"),
        ("mgmpc.closed_loop.rerun_log", "RunLog.on_step", "rerun"),
        ("mgmpc.closed_loop.rerun_log", "RunLog.finish", "rerun"),
        ("mgmpc.callbacks", "Aggregate.on_multirun_end", "aggregation"),
    ]
    for _module, _attr, _name in PHASES:
        try:
            patch(_module, _attr, _name)
        except (ImportError, AttributeError):  # a phase another commit does not have
            pass
