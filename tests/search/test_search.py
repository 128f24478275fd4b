"""The horizon search (mgmpc/search/, hydra_plugins/mgmpc_optuna): pruning, the count of
decision variables, constraints, the front, resume, determinism, and the sweeps end to end."""

from __future__ import annotations

import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import optuna
import pandas as pd
import pytest
from conftest import ROOT, UNDER_WAY, local_slurm_env, make_cfg, run_python
from optuna.trial import TrialState

from mgmpc.config import ConfigError
from mgmpc.files import HOST
from mgmpc.mpc.horizon import build_horizon
from mgmpc.mpc.ocp import build_ocp
from mgmpc.pipeline import validate
from mgmpc.problem.models import SingleIntegrator
from mgmpc.problem.projection import LinearProjection
from mgmpc.search import study as st
from mgmpc.search.objectives import constraints, objectives
from mgmpc.search.prune import count_vars, prune_reason
from mgmpc.search.space import SearchSpace, SegmentDesign, design_key
from mgmpc.search.trials import ask_design, tell_record

SPACE = {
    "segments": [1, 3],
    "models": None,
    "dt": [0.2, 0.4, 0.6, 0.8],
    "steps": [1, 16],
    "terminal_set": ["none", "ci"],
}


def seg(model, steps, dt=0.2, terminal_set="none"):
    return SegmentDesign(model, dt, steps, terminal_set)


PROPOSED = (seg("detailed", 10, 0.2, "ci"), seg("coarse", 3, 0.4, "ci"))


@pytest.fixture(scope="module")
def paper():
    return validate(make_cfg())


@pytest.fixture(scope="module")
def vehicle():
    return validate(make_cfg("scenario=vehicle"))


def settings(**kw) -> st.Settings:
    base = {
        "n_trials": 10,
        "n_jobs": 1,
        "storage": "sqlite:///unused",
        "study_name": "s",
        "sampler": {"name": "nsga2", "seed": 0, "population_size": 4},
        "space": SPACE,
    }
    return st.Settings(**{**base, **kw})


def memory_study(seed: int = 0, population: int = 4) -> optuna.Study:
    sampler = st.make_sampler({"name": "nsga2", "seed": seed, "population_size": population})
    return optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)


def enqueue(study, design, n_max=3):
    """Enqueue the parameters that make ``design`` (unused segments filled with the first)."""
    params = {"n_segments": len(design)}
    for j in range(n_max):
        s = design[min(j, len(design) - 1)]
        params |= {
            f"model_{j}": s.model,
            f"dt_{j}": s.dt,
            f"steps_{j}": s.steps,
            f"terminal_set_{j}": s.terminal_set,
        }
    study.enqueue_trial(params)


def summary(cost=5500.0, n_vars=76, iters=10.0, failures=0, clearance=1.0, distance=0.1):
    return {
        "status": "ok",
        "cost": cost,
        "n_vars": n_vars,
        "iters_mean": iters,
        "solve_ms_mean": 5.0,
        "failures": failures,
        "min_clearance": clearance,
        "final_distance": distance,
        "side": "below",
        "reached": distance <= 0.5,
    }


# --- decision variables counted without the OCP ----------------------------------------------

DESIGNS = [
    (seg("detailed", 10),),
    PROPOSED,
    (seg("detailed", 10), seg("coarse", 6)),
    (seg("detailed", 4, 0.4, "ci"), seg("detailed", 3, 0.8), seg("coarse", 5, 0.6, "ci")),
    (seg("detailed", 1), seg("coarse", 1)),
    (seg("detailed", 2), seg("coarse", 2, 0.4), seg("coarse", 3, 0.8)),
]


@pytest.mark.parametrize("transcription", ["multiple_shooting", "single_shooting"])
@pytest.mark.parametrize("design", DESIGNS, ids=design_key)
def test_count_vars_equals_the_built_ocp(paper, design, transcription):
    controller = {"segments": [s.as_config() for s in design], "transcription": transcription}
    horizon = build_horizon(controller, paper)
    ocp = build_ocp(horizon, paper, {"name": "ipopt", "options": {}}, transcription=transcription)
    assert count_vars(design, paper, transcription) == ocp.n_vars


def test_count_vars_equals_the_built_ocp_of_the_vehicle(vehicle):
    design = (seg("detailed", 5, 0.2, "ci"), seg("coarse", 4, 0.6, "ci"))
    horizon = build_horizon({"segments": [s.as_config() for s in design]}, vehicle)
    ocp = build_ocp(horizon, vehicle, {"name": "ipopt", "options": {}})
    assert count_vars(design, vehicle) == ocp.n_vars


# --- pruning before solving ------------------------------------------------------------------


def narrow_zci(scenario):
    """The scenario with a coarse model whose Z_CI (|p_y| <= 1) is smaller than the projection
    of X_CI (|p_y| <= 5): Assumption 3 fails for detailed -> coarse. Built as an object, as the
    Python API may; a scenario from config refuses such a projection when it is built."""
    c = scenario.models["coarse"]
    coarse = SingleIntegrator(
        name="coarse",
        state_names=c.state_names,
        input_names=c.input_names,
        position=list(c.position),
        state_lower=c.state_lower,
        state_upper=c.state_upper,
        input_lower=c.input_lower,
        input_upper=c.input_upper,
        Q=c.Q,
        R=c.R,
        ci_lower=[-np.inf, -1.0],
        ci_upper=[np.inf, 1.0],
    )
    p = scenario.projections[("detailed", "coarse")]
    models = {**scenario.models, "coarse": coarse}
    bound = LinearProjection(p.matrix).bind(models["detailed"], coarse)
    return replace(scenario, models=models, projections={("detailed", "coarse"): bound})


def test_a_design_violating_assumption3_is_pruned_with_its_reason(paper):
    scenario = narrow_zci(paper)
    assert prune_reason(PROPOSED, paper, None) is None  # the shipped scenario keeps it
    reason = prune_reason(PROPOSED, scenario, None)
    assert reason.startswith("Assumption 3 fails") and "Z_CI of 'coarse'" in reason
    assert prune_reason((seg("detailed", 10, 0.2, "ci"),), scenario, None) is None  # no boundary
    # through a trial: pruned before any run, the reason stored on it
    study = memory_study()
    enqueue(study, PROPOSED)
    space = SearchSpace.from_config(SPACE, scenario)
    assert ask_design(study, space, scenario, settings(), "multiple_shooting") is None
    (trial,) = study.trials
    assert trial.state == TrialState.PRUNED
    assert trial.user_attrs[st.PRUNED] == reason
    assert trial.user_attrs[st.KEY_ATTR] == design_key(PROPOSED)


def test_model_orders_the_projections_do_not_allow_and_the_budget_are_pruned(paper):
    back = (seg("detailed", 5), seg("coarse", 3), seg("detailed", 2))
    assert prune_reason(back, paper, None).startswith(
        "model order: controller.segments[2].model: no projection from 'coarse' to 'detailed'"
    )
    long = (seg("detailed", 16), seg("detailed", 16))
    n = count_vars(long, paper)
    assert prune_reason(long, paper, n) is None
    assert prune_reason(long, paper, n - 1) == (
        f"budget: {n} decision variables, more than the budget of {n - 1}"
    )


def test_the_first_segment_is_drawn_from_the_plant_models_only(paper):
    space = SearchSpace.from_config(SPACE, paper)
    assert space.first_models == ("detailed",) and space.models == ("detailed", "coarse")
    study = memory_study(seed=3)
    for _ in range(30):
        design = space.suggest(study.ask())
        assert design[0].model == "detailed" and 1 <= len(design) <= 3


# --- objectives and constraints --------------------------------------------------------------


def test_objectives_and_constraints_of_a_record():
    assert objectives(summary(cost=5000.0, n_vars=76, iters=11.0), "n_vars_iters") == (5000, 836)
    assert objectives(summary(cost=5000.0), "solve_ms") == (5000, 5.0)
    assert objectives({**summary(), "func_count_mean": 321.0}, "evaluations")[1] == 321.0
    with pytest.raises(ConfigError, match="'evaluations' needs a backend that reports"):
        objectives({**summary(), "solver": "ipopt"}, "evaluations")
    assert objectives({**summary(), "status": "failed"}, "n_vars_iters") is None
    ok = constraints(summary(), reach_tol=0.5, obstacle_tol=1e-6)
    assert all(v <= 0 for v in ok)
    assert constraints(summary(failures=2), 0.5, 1e-6)[0] == 2
    assert constraints(summary(clearance=0.95), 0.5, 1e-6)[1] > 0
    assert constraints(summary(clearance=1 - 1e-8), 0.5, 1e-6)[1] <= 0  # within obstacle_tol
    assert constraints(summary(distance=0.6), 0.5, 1e-6)[2] > 0


def test_the_constraints_exclude_a_design_with_failures(paper, tmp_path):
    study = memory_study()
    space = SearchSpace.from_config(SPACE, paper)
    designs = [PROPOSED, (seg("detailed", 10, 0.2, "ci"),)]
    for d in designs:
        enqueue(study, d)
    cheap_but_failing, feasible = (
        ask_design(study, space, paper, settings(), "multiple_shooting") for _ in designs
    )
    # the failing design is better in both objectives: only its constraint keeps it out
    tell_record(study, cheap_but_failing[0], summary(cost=5000, failures=1), settings(), 0.5, "a")
    tell_record(study, feasible[0], summary(cost=5500), settings(), 0.5, "b")
    assert [t.number for t in st.front(study)] == [feasible[0].number]
    tell_again = memory_study()
    for d in designs:
        enqueue(tell_again, d)
    trials = [
        ask_design(tell_again, space, paper, settings(), "multiple_shooting")[0] for _ in designs
    ]
    tell_record(tell_again, trials[0], summary(cost=5000, failures=0), settings(), 0.5, "a")
    tell_record(tell_again, trials[1], summary(cost=5500), settings(), 0.5, "b")
    assert [t.number for t in st.front(tell_again)] == [trials[0].number]  # now it dominates


# --- the front -------------------------------------------------------------------------------


def brute_front(points):
    """Numbers of the feasible points no other feasible point dominates (ties kept)."""
    feas = [p for p in points if p[3]]
    return sorted(
        n
        for n, a, b, _ in feas
        if not any(c <= a and d <= b and (c < a or d < b) for _, c, d, _ in feas)
    )


def test_the_front_is_exactly_the_non_dominated_set_of_the_stored_trials():
    rng = random.Random(7)
    study = optuna.create_study(directions=["minimize", "minimize"])
    points = []
    for n in range(60):
        t = study.ask()
        t.set_user_attr(st.KEY_ATTR, f"design{n}")
        a, b = rng.randint(0, 12), rng.randint(0, 12)  # small integers: ties and equal points
        ok = rng.random() < 0.7
        t.set_constraint("failures", 0.0 if ok else 1.0)
        study.tell(t, [a, b])
        points.append((n, a, b, ok))
    for _ in range(5):  # pruned trials are never on the front
        study.tell(study.ask(), state=TrialState.PRUNED)
    assert sorted(t.number for t in st.front(study)) == brute_front(points)
    assert len(brute_front(points)) > 1  # the draw has a front to compare


# --- resume ----------------------------------------------------------------------------------


def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_resume_redoes_an_interrupted_trial_and_never_a_finished_one(paper):
    study = memory_study()
    space = SearchSpace.from_config(SPACE, paper)
    for d in (PROPOSED, (seg("detailed", 13, 0.2, "ci"),)):
        enqueue(study, d)
    done, _ = ask_design(study, space, paper, settings(), "multiple_shooting")
    tell_record(study, done, summary(), settings(), 0.5, "a")
    cut, _ = ask_design(study, space, paper, settings(), "multiple_shooting")
    cut.set_user_attr(st.WORKER, f"{HOST}:{dead_pid()}")  # its worker was killed mid-run
    alive, _ = ask_design(study, space, paper, settings(), "multiple_shooting")  # this process
    before = study.trials[done.number]
    assert st.fail_stale(study) == [cut.number]
    trials = study.get_trials()
    assert trials[done.number].state == TrialState.COMPLETE
    assert trials[done.number].datetime_complete == before.datetime_complete
    assert trials[alive.number].state == TrialState.RUNNING  # a live worker's trial is left
    assert st.interrupted(trials[cut.number]) and st.counted(trials) == 1
    redo = study.ask()  # the next trial asked is the interrupted one's design
    space.suggest(redo)
    assert redo.params == trials[cut.number].params
    assert redo.user_attrs[st.RETRY_OF] == cut.number
    assert st.fail_stale(study) == []  # ended once, enqueued once


# --- determinism -----------------------------------------------------------------------------


def fake_search(scenario, n: int, seed: int) -> list:
    """Ask, prune and tell ``n`` trials in memory, told a deterministic function of the design
    (the closed loop is deterministic; here it is not run)."""
    study = memory_study(seed=seed)
    space = SearchSpace.from_config(SPACE, scenario)
    for _ in range(n):
        asked = ask_design(study, space, scenario, settings(budget=80), "multiple_shooting")
        if asked is not None:
            trial, design = asked
            cost = sum(s.steps * s.dt * (3 if s.model == "coarse" else 1) for s in design)
            tell_record(
                study,
                trial,
                summary(cost=1000 + cost, n_vars=count_vars(design, scenario)),
                settings(),
                0.5,
                "x",
            )
    return [(t.number, t.state, t.params, t.values) for t in study.trials]


def test_the_tpe_sampler_takes_the_same_constrained_trials(paper):
    sampler = st.make_sampler({"name": "tpe", "seed": 1, "n_startup_trials": 3})
    assert isinstance(sampler, optuna.samplers.TPESampler)
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    space = SearchSpace.from_config(SPACE, paper)
    for _ in range(6):  # past its start-up trials: the multivariate model asks with constraints
        asked = ask_design(study, space, paper, settings(), "multiple_shooting")
        if asked is not None:
            tell_record(study, asked[0], summary(), settings(), 0.5, "x")
    assert len(study.trials) == 6 and all(t.state != TrialState.RUNNING for t in study.trials)


def test_one_worker_with_a_fixed_seed_asks_the_same_trials_twice(paper):
    first = fake_search(paper, 16, seed=5)
    assert fake_search(paper, 16, seed=5) == first
    assert fake_search(paper, 16, seed=6) != first  # the seed matters (and beyond generation 0)
    assert any(state == TrialState.PRUNED for _, state, _, _ in first)


# --- settings --------------------------------------------------------------------------------


def test_settings_refuse_bad_values_in_one_line(tmp_path):
    good = {
        "n_trials": 4,
        "n_jobs": 2,
        "storage": None,
        "study_name": "s",
        "space": SPACE,
        "sampler": {"name": "nsga2"},
        "compute": "n_vars_iters",
    }
    s = st.Settings.from_config(good, tmp_path)
    assert s.storage == f"sqlite:///{tmp_path.absolute() / 'study.db'}"
    journal = st.Settings.from_config({**good, "storage": "journal:j.log"}, tmp_path)
    assert journal.storage == f"journal:{Path('j.log').absolute()}"
    for bad, line in (
        ({"n_trials": 0}, "hydra.sweeper.n_trials: must be an integer >= 1, got 0"),
        ({"compute": "flops"}, "hydra.sweeper.compute: unknown 'flops'"),
        ({"sampler": {"name": "grid"}}, "hydra.sweeper.sampler.name: unknown 'grid'"),
        ({"workers": "threads"}, "hydra.sweeper.workers: unknown 'threads'"),
        ({"budget": -3}, "hydra.sweeper.budget: must be an integer >= 1 or null, got -3"),
        ({"n_trails": 3}, "hydra.sweeper.n_trails: unknown key"),
    ):
        with pytest.raises(Exception, match="^" + line.replace("[", r"\[").replace("(", r"\(")):
            st.Settings.from_config({**good, **bad}, tmp_path)


def test_space_refuses_bad_values_in_one_line(paper):
    for bad, line in (
        ({"models": ["detailed", "bogus"]}, "hydra.sweeper.space.models: unknown 'bogus'"),
        ({"models": ["coarse"]}, "hydra.sweeper.space.models: none of ['coarse'] has the plant"),
        ({"steps": [0, 4]}, "hydra.sweeper.space.steps: expected [min, max]"),
        ({"dt": [0.2, -1]}, "hydra.sweeper.space.dt: steps must be finite numbers > 0, got -1"),
        ({"terminal_set": ["ci", "end"]}, "hydra.sweeper.space.terminal_set: unknown 'end'"),
        ({"segment": [1, 2]}, "hydra.sweeper.space.segment: unknown key"),
    ):
        with pytest.raises(Exception, match="^" + line.replace("[", r"\[").replace("(", r"\(")):
            SearchSpace.from_config({**SPACE, **bad}, paper)


def test_a_storage_that_cannot_be_opened_is_one_line(tmp_path):
    with pytest.raises(
        Exception, match=r"^hydra.sweeper.storage: cannot open 'nosuch://u:\*\*\*@h/db'"
    ):
        st.open_storage("nosuch://u:secret@h/db")


def test_journal_storage_keeps_the_study_for_the_next_process(tmp_path):
    url = f"journal:{tmp_path / 'study.log'}"
    study = optuna.create_study(storage=st.open_storage(url), directions=["minimize"] * 2)
    t = study.ask()
    t.set_user_attr(st.KEY_ATTR, "d")
    study.tell(t, [1.0, 2.0])
    again = optuna.load_study(study_name=study.study_name, storage=st.open_storage(url))
    (stored,) = again.trials
    assert stored.values == [1.0, 2.0] and stored.user_attrs[st.KEY_ATTR] == "d"


# --- end to end: python -m mgmpc -m experiment=horizon_search --------------------------------

SMALL = ["-m", "mgmpc", "-m", "experiment=horizon_search", "hydra.sweeper.global_front=false"]


def search(sweep_dir: Path, *args: str, env: dict | None = None, timeout: float = 600):
    proc = run_python(*SMALL, f"hydra.sweep.dir={sweep_dir}", *args, env=env, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def stored(sweep_dir: Path, url: str | None = None) -> list:
    url = url or f"sqlite:///{sweep_dir / 'study.db'}"
    storage = st.open_storage(url)
    try:
        return optuna.load_study(study_name="horizon_search_paper", storage=storage).get_trials()
    finally:
        if hasattr(storage, "engine"):  # close the database connections now, not at exit
            storage.remove_session()
            storage.engine.dispose()


def record_sha(sweep_dir: Path, trial) -> str:
    from mgmpc.files import sha256_file

    return sha256_file(sweep_dir / trial.user_attrs[st.RUN_DIR] / "summary.json")


@pytest.mark.slow
def test_a_search_is_deterministic_and_resumes_without_repeating_a_trial(tmp_path):
    short = ["closed_loop.steps=5", "hydra.sweeper.n_trials=4"]
    search(tmp_path / "a", *short)
    search(tmp_path / "b", *short)
    a, b = stored(tmp_path / "a"), stored(tmp_path / "b")
    assert [(t.params, t.state, t.values) for t in a] == [(t.params, t.state, t.values) for t in b]
    assert st.counted(a) == 4
    shas = {t.number: record_sha(tmp_path / "a", t) for t in a if t.state == TrialState.COMPLETE}
    assert shas
    search(tmp_path / "a", "closed_loop.steps=5", "hydra.sweeper.n_trials=6")
    resumed = stored(tmp_path / "a")
    assert st.counted(resumed) == 6 and len(resumed) == 6
    for t in a:  # the finished trials as they were, their records not written again
        assert resumed[t.number].datetime_complete == t.datetime_complete
        if t.number in shas:
            assert record_sha(tmp_path / "a", resumed[t.number]) == shas[t.number]
    front = (tmp_path / "a" / "report" / "front.csv").read_text()
    for t in st.front(
        optuna.load_study(
            study_name="horizon_search_paper", storage=f"sqlite:///{tmp_path / 'a' / 'study.db'}"
        )
    ):
        assert t.user_attrs[st.KEY_ATTR] in front


def _closed_loop_under_way(sweep_dir: Path, trial, log: str) -> bool:
    """``trial`` is RUNNING, its design drawn, and its run logged its first closed-loop step
    (a RUNNING trial may still be between the sampler's ask and its design)."""
    key = trial.user_attrs.get(st.KEY_ATTR)
    if trial.state != TrialState.RUNNING or key is None:
        return False
    run = sweep_dir / key  # a design drawn again whose record is complete is not under way
    logged = any(UNDER_WAY in line and line.endswith(f"-> {run}") for line in log.splitlines())
    return logged and not (run / "summary.json").exists()


@pytest.mark.slow
def test_sigkill_during_a_search_loses_no_trial_and_runs_none_twice(tmp_path):
    cmd = [sys.executable, *SMALL, f"hydra.sweep.dir={tmp_path}", "hydra.sweeper.n_trials=8"]
    log_path = tmp_path.parent / f"{tmp_path.name}.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
    try:
        deadline = time.monotonic() + 300
        while True:  # until a trial is complete and another one's closed loop is under way
            assert proc.poll() is None and time.monotonic() < deadline, log_path.read_text()
            # the study is read once the sweeper has made it (its first line), not while it does
            text = log_path.read_text()
            trials = stored(tmp_path) if "horizon search: study" in text else []
            complete = any(t.state == TrialState.COMPLETE for t in trials)
            if complete and any(_closed_loop_under_way(tmp_path, t, text) for t in trials):
                break
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweeper and its workers, as a node lost
        proc.wait()
    before = stored(tmp_path)
    done = {
        t.number: (t.values, record_sha(tmp_path, t))
        for t in before
        if t.state == TrialState.COMPLETE
    }
    cut = [t.number for t in before if t.state == TrialState.RUNNING]
    assert any(before[n].params for n in cut)  # killed with a closed loop under way
    search(tmp_path, "hydra.sweeper.n_trials=8")
    after = stored(tmp_path)
    assert st.counted(after) == 8
    for n, (values, sha) in done.items():  # not lost, not run again
        assert after[n].state == TrialState.COMPLETE and after[n].values == values
        assert record_sha(tmp_path, after[n]) == sha
    for n in cut:  # ended as interrupted, redone exactly once
        assert st.interrupted(after[n])
        (redo,) = [t for t in after if t.user_attrs.get(st.RETRY_OF) == n]
        assert redo.state != TrialState.RUNNING
        if after[n].params:  # a trial killed before its design was drawn is drawn anew
            assert redo.params == after[n].params
    assert not any(t.state == TrialState.RUNNING for t in after)


@pytest.mark.slow
def test_two_workers_share_one_sqlite_storage(tmp_path):
    search(
        tmp_path,
        "hydra.sweeper.workers=workers",
        "hydra.sweeper.n_trials=6",
        "closed_loop.steps=10",
    )
    trials = stored(tmp_path)
    assert st.counted(trials) >= 6 and not any(t.state == TrialState.RUNNING for t in trials)
    workers = {t.user_attrs[st.WORKER] for t in trials}
    assert len(workers) == 2, workers  # two processes asked the one storage
    assert sorted(t.number for t in trials) == list(range(len(trials)))


@pytest.fixture
def postgres():
    """A throwaway PostgreSQL cluster on a Unix socket in a tmp dir (initdb + pg_ctl, as the
    ``postgres`` user when run as root: pytest's own tmp tree is root's alone); skipped without
    PostgreSQL or psycopg."""
    pytest.importorskip("psycopg")
    initdb, pg_ctl = shutil.which("initdb"), shutil.which("pg_ctl")
    if not initdb or not pg_ctl:
        pytest.skip("no PostgreSQL server programs (initdb, pg_ctl) on PATH")
    with tempfile.TemporaryDirectory(prefix="mgmpc-pg-") as tmp:
        yield from _cluster(Path(tmp), initdb, pg_ctl)


def _cluster(base: Path, initdb: str, pg_ctl: str):
    as_user = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
    if as_user:
        shutil.chown(base, "postgres")
    data, sock = base / "data", base
    run = lambda *c: subprocess.run([*as_user, *c], check=True, capture_output=True)  # noqa: E731
    run(initdb, "-D", str(data), "-U", "postgres", "--auth=trust")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    run(
        pg_ctl,
        "-D",
        str(data),
        "-w",
        "-l",
        str(base / "log"),
        "start",
        "-o",
        f"-p {port} -k {sock} -c listen_addresses=''",
    )
    try:
        run(
            shutil.which("createdb") or "createdb",
            "-h",
            str(sock),
            "-p",
            str(port),
            "-U",
            "postgres",
            "optuna",
        )
        yield f"postgresql+psycopg://postgres@/optuna?host={sock}&port={port}"
    finally:
        run(pg_ctl, "-D", str(data), "-w", "-m", "fast", "stop")


@pytest.mark.slow
def test_a_search_on_postgresql_with_two_workers(tmp_path, postgres):
    search(
        tmp_path,
        f"hydra.sweeper.storage='{postgres}'",
        "hydra.sweeper.workers=workers",
        "hydra.sweeper.n_trials=4",
        "closed_loop.steps=5",
    )
    trials = stored(tmp_path, postgres)
    assert st.counted(trials) >= 4 and not (tmp_path / "study.db").exists()
    assert len({t.user_attrs[st.WORKER] for t in trials}) == 2


@pytest.mark.slow
def test_slurm_array_tasks_share_one_storage(tmp_path):
    env = local_slurm_env()
    url = f"journal:{tmp_path / 'study.log'}"
    search(
        tmp_path / "sweep",
        "hydra/launcher=submitit_slurm",
        f"hydra.sweeper.storage={url}",
        "hydra.sweeper.n_trials=4",
        "closed_loop.steps=5",
        env=env,
        timeout=900,
    )
    trials = stored(tmp_path, url)
    assert st.counted(trials) >= 4 and not any(t.state == TrialState.RUNNING for t in trials)
    assert len({t.user_attrs[st.WORKER] for t in trials}) == 2  # two array tasks asked
    assert list((tmp_path / "sweep" / ".submitit").glob("*_0"))  # ran as a SLURM job array


def test_the_base_config_is_checked_without_its_controller_segments():
    from hydra_plugins.mgmpc_optuna._search import validate_base

    cfg = make_cfg()
    cfg.controller.segments[0].model = "fine"  # a model of another scenario
    with pytest.raises(ConfigError, match="unknown model 'fine'"):
        validate(cfg)
    assert validate_base(cfg).name == "paper"
    cfg.closed_loop.steps = 0  # the rest is checked as for any run
    with pytest.raises(ConfigError, match=r"^closed_loop\.steps"):
        validate_base(cfg)


@pytest.mark.filterwarnings(
    "ignore:\\s*'hydra/launcher/\\w+' is validated against ConfigStore schema"
)
@pytest.mark.parametrize(
    ("preset", "scenario", "trials", "steps"),
    [("horizon_search", "paper", 100, 50), ("horizon_search_vehicle", "vehicle", 60, 60)],
)
def test_the_search_presets_compose(preset, scenario, trials, steps):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from mgmpc.callbacks import sweep_size
    from mgmpc.config import check_controller_scenario, check_targets
    from mgmpc.search import SWEEPER_TARGET

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("config", overrides=[f"experiment={preset}"], return_hydra_config=True)
        # every trial keeps the preset's controller choice (a design replaces its segments):
        # the vehicle search once ran standard_n10, a controller of the paper's scenario
        check_controller_scenario(cfg.hydra.runtime.choices, GlobalHydra.instance().config_loader())
    check_targets(cfg)  # the sweeper is one mgmpc may instantiate
    sweeper = OmegaConf.to_container(cfg.hydra.sweeper, resolve=True)
    assert sweeper["_target_"] == SWEEPER_TARGET and sweeper["n_trials"] == trials
    assert sweeper["study_name"] == f"horizon_search_{scenario}"
    assert cfg.scenario.name == scenario and cfg.closed_loop.steps == steps
    assert str(cfg.hydra.sweep.dir).startswith(f"runs/{preset}/")
    assert sweep_size(cfg) is None  # trials are asked as the search goes: no run count
    st.Settings.from_config(sweeper, Path("/tmp/unused"))  # every value valid


def test_the_findings_count_a_design_drawn_twice_once():
    """The sampler may draw a design again (NSGA-II drew 27 of the paper search's 93 again):
    'N feasible designs' counts designs, not the trials that asked them."""
    import json

    from mgmpc.report.search import findings

    def seg(model):
        return json.dumps([{"model": model, "dt": 0.2, "steps": 10}])

    rows = [  # design, side, cost, compute, model; "d1" asked three times
        ("d1", "below", 5300.0, 600.0, "coarse"), ("d1", "below", 5300.0, 600.0, "coarse"),
        ("d1", "below", 5300.0, 600.0, "coarse"), ("d2", "below", 5200.0, 900.0, "detailed"),
        ("d3", "above", 5500.0, 500.0, "detailed"),
    ]  # fmt: skip
    trials = pd.DataFrame(
        [{"trial": i, "state": "complete", "feasible": True, "design": d, "side": side,
          "told_cost": cost, "told_compute": compute, "n_vars": 60, "segments": seg(model)}
         for i, (d, side, cost, compute, model) in enumerate(rows)]
    )  # fmt: skip
    front = trials.iloc[[0, 3, 4]].rename(columns={"told_cost": "V*", "told_compute": "compute"})
    ref = pd.DataFrame(columns=["controller", "cost", "compute", "failures", "min_clearance",
                                "reached"])  # fmt: skip
    text = "\n".join(findings(trials, front.reset_index(drop=True), ref,
                              {"scenario": "paper", "plant_model": "detailed"}))  # fmt: skip
    assert "2 feasible designs pass below" in text and "1 feasible designs pass above" in text
    assert "Feasible designs with a coarser segment: 1;" in text
    assert "Feasible designs with the plant's model only: 2;" in text
