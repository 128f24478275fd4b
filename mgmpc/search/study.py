"""The study: its settings, storage and sampler, what counts as done, stale trials, the front.

Everything here reads or writes the Optuna study only (no CasADi, no run): the sweeper, the
Hydra jobs that run trials and the report share it.

Storage (``hydra.sweeper.storage``): ``null`` is a SQLite file ``study.db`` in the sweep
directory; any SQLAlchemy URL (``postgresql+psycopg://user@host/db``, ``mysql+pymysql://...``,
``sqlite:////abs/path.db``) is Optuna's RDB storage; ``journal:<path>`` is Optuna's journal file
storage (one append-only file, for a shared file system without a database server).

What a trial's end means:

- COMPLETE: its run's record was verified and told: the two objectives, and the three
  constraints with ``Trial.set_constraint`` (Optuna 5's way; the samplers' ``constraints_func``
  is deprecated there), which NSGA-II, TPE and ``best_trials`` read;
- PRUNED: refused before any solve, ``user_attrs["pruned"]`` says why;
- FAIL with ``user_attrs["failure"]`` starting ``interrupted``: its run was interrupted or its
  worker vanished; a new trial of the same parameters is enqueued (``retry_of``), and the
  interrupted one does not count towards ``n_trials``;
- FAIL otherwise: the run could not be made (e.g. a backend refused the problem); counted.

A RUNNING trial whose worker (``user_attrs["worker"]``: host and process id) is a process of this
host that no longer runs, or (RDB storage) whose heartbeat is older than the grace period, is
stale: :func:`fail_stale` ends it as interrupted.
"""

from __future__ import annotations

import logging
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

import optuna
from optuna.trial import FrozenTrial, TrialState

from mgmpc.config import ConfigError
from mgmpc.files import HOST, _alive
from mgmpc.search.objectives import check_compute

log = logging.getLogger("mgmpc")
optuna.logging.set_verbosity(optuna.logging.WARNING)  # a line per trial from mgmpc instead

KEY = "hydra.sweeper"
INFO = "search.json"  # in the sweep dir: storage, study name, what the runs share (the report)
JOURNAL = "journal:"
SAMPLERS = ("nsga2", "tpe")
MODES = ("auto", "batch", "workers")
INTERRUPTED = "interrupted"
WORKER_SEEDS = 100_000  # seed offset between workers (see open_study)
# trial user attributes
DESIGN, KEY_ATTR, RUN_DIR = "design", "design_key", "run_dir"
PRUNED, FAILURE, WORKER, RETRY_OF, MEASURES = "pruned", "failure", "worker", "retry_of", "measures"
GLOBAL = "global:"  # study user attribute per design key: the front's certified global run


def worker_id() -> str:
    """``host:pid`` of this process, the owner recorded on a trial it runs."""
    return f"{HOST}:{os.getpid()}"


@dataclass(frozen=True)
class Settings:
    """The sweeper's parameters (``hydra.sweeper``), checked (``conf/hydra/sweeper/optuna.yaml``
    says what each means)."""

    n_trials: int
    n_jobs: int
    storage: str
    study_name: str
    sampler: dict
    space: dict
    compute: str = "n_vars_iters"
    budget: int | None = None
    obstacle_tol: float = 1e-6
    workers: str = "auto"
    heartbeat_s: int = 30
    global_front: bool = True

    @classmethod
    def from_config(cls, node: Mapping, sweep_dir: Path) -> Settings:
        """From the plain ``hydra.sweeper`` node (``_target_`` dropped); relative paths of the
        default storage are taken inside ``sweep_dir`` (made absolute).

        Raises
        ------
        ConfigError
            One line naming the key.
        """
        defaults = {f.name: f.default for f in fields(cls) if f.default is not MISSING}
        data = {**defaults, **{k: v for k, v in dict(node).items() if k != "_target_"}}
        for key in ("n_trials", "n_jobs", "heartbeat_s"):
            v = data.get(key)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"{KEY}.{key}: must be an integer >= 1, got {v!r}")
        budget = data.get("budget")
        if budget is not None and (isinstance(budget, bool) or not isinstance(budget, int)
                                   or budget < 1):  # fmt: skip
            raise ConfigError(f"{KEY}.budget: must be an integer >= 1 or null, got {budget!r}")
        tol = data["obstacle_tol"]
        if (
            isinstance(tol, bool)
            or not isinstance(tol, int | float)
            or not (math.isfinite(tol) and tol >= 0)
        ):
            raise ConfigError(f"{KEY}.obstacle_tol: must be finite and >= 0, got {tol!r}")
        check_compute(str(data["compute"]))
        if data["workers"] not in MODES:
            raise ConfigError(
                f"{KEY}.workers: unknown '{data.get('workers')}', expected one of {MODES}"
            )
        sampler = dict(data.get("sampler") or {})
        if sampler.get("name", "nsga2") not in SAMPLERS:
            raise ConfigError(
                f"{KEY}.sampler.name: unknown '{sampler.get('name')}', expected one of {SAMPLERS}"
            )
        name = data.get("study_name")
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{KEY}.study_name: must be a non-empty string, got {name!r}")
        storage = data.get("storage")
        if storage is None:
            storage = f"sqlite:///{(Path(sweep_dir) / 'study.db').absolute()}"
        elif not isinstance(storage, str) or not storage:
            raise ConfigError(f"{KEY}.storage: must be a URL or journal:<path>, got {storage!r}")
        elif storage.startswith(JOURNAL):
            storage = JOURNAL + str(Path(storage[len(JOURNAL) :]).absolute())
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known - {"params"})
        if unknown:
            raise ConfigError(f"{KEY}.{unknown[0]}: unknown key, the sweeper has {sorted(known)}")
        return cls(**{**{k: v for k, v in data.items() if k in known}, "storage": storage,
                      "sampler": sampler, "space": dict(data.get("space") or {})})  # fmt: skip

    def mode(self, launcher_target: str) -> str:
        """``batch`` (the sweeper asks, the launcher runs ``n_jobs`` trials at a time) or
        ``workers`` (``n_jobs`` Hydra jobs each ask the storage until the study is done):
        ``auto`` takes workers for a SLURM launcher, whose every launch waits for its queue."""
        if self.workers != "auto":
            return self.workers
        return "workers" if launcher_target.endswith("SlurmLauncher") else "batch"


def open_storage(url: str, heartbeat_s: int | None = None):
    """The Optuna storage of ``url`` (see the module docstring); heartbeats every
    ``heartbeat_s`` seconds with a grace period of four of them (RDB storage only).

    Raises
    ------
    ConfigError
        The URL is not understood or the database cannot be reached (one line).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if url.startswith(JOURNAL):
            from optuna.storages.journal import JournalFileBackend, JournalStorage

            path = Path(url[len(JOURNAL) :])
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                return JournalStorage(JournalFileBackend(str(path)))
            except OSError as exc:
                raise ConfigError(f"{KEY}.storage: {path}: {exc.strerror}") from None
        kwargs = {}
        if url.startswith("sqlite:"):  # writers of one file wait for each other, not fail
            kwargs["engine_kwargs"] = {"connect_args": {"timeout": 120}}
            Path(url.split(":///", 1)[-1]).parent.mkdir(parents=True, exist_ok=True)
        if heartbeat_s is not None:
            kwargs.update(heartbeat_interval=heartbeat_s, grace_period=4 * heartbeat_s)
        try:
            return optuna.storages.RDBStorage(url, **kwargs)
        except Exception as exc:  # SQLAlchemy's ArgumentError, OperationalError, a missing driver
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ConfigError(f"{KEY}.storage: cannot open '{redacted(url)}' ({first})") from None


def redacted(url: str) -> str:
    """``url`` without a password (user:secret@host -> user:***@host)."""
    head, sep, rest = url.partition("://")
    if sep and "@" in rest:
        cred, _, host = rest.rpartition("@")
        if ":" in cred:
            cred = cred.split(":", 1)[0] + ":***"
        return f"{head}://{cred}@{host}"
    return url


def feasible(trial: FrozenTrial) -> bool:
    """Whether a complete trial meets every constraint (Optuna's convention: values <= 0)."""
    return bool(trial.constraints) and all(v <= 0 for v in trial.constraints.values())


def make_sampler(spec: Mapping, offset: int = 0):
    """The seeded sampler of ``hydra.sweeper.sampler``: ``name`` (nsga2 or tpe), ``seed``, and
    the sampler's own arguments (e.g. ``population_size``). ``offset`` is added to the seed: the
    workers of one study draw different streams."""
    args = {k: v for k, v in dict(spec).items() if k not in ("name", "seed")}
    seed = spec.get("seed")
    seed = None if seed is None else int(seed) + offset
    cls = {"nsga2": optuna.samplers.NSGAIISampler, "tpe": optuna.samplers.TPESampler}[
        spec.get("name", "nsga2")
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        try:
            return cls(seed=seed, **args)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{KEY}.sampler: {exc}") from None


def open_study(settings: Settings, worker: int = 0, create: bool = False) -> optuna.Study:
    """The study of ``settings`` (created with ``create`` if absent: two objectives, minimised).

    Its sampler's seed is offset by the trials already in the study (and by ``worker``, a
    worker's index, times :data:`WORKER_SEEDS`): a resumed search or a second worker draws a new
    stream instead of the first trials' designs again, and a search run from the start draws
    the same trials every time.
    """
    storage = open_storage(settings.storage, settings.heartbeat_s)
    if create:
        study = optuna.create_study(
            storage=storage,
            study_name=settings.study_name,
            directions=["minimize", "minimize"],
            load_if_exists=True,
        )
    else:
        study = optuna.load_study(study_name=settings.study_name, storage=storage)
    offset = len(study.get_trials(deepcopy=False)) + WORKER_SEEDS * worker
    study.sampler = make_sampler(settings.sampler, offset)
    return study


def interrupted(trial: FrozenTrial) -> bool:
    return trial.state == TrialState.FAIL and str(trial.user_attrs.get(FAILURE, "")).startswith(
        INTERRUPTED
    )


def counted(trials: list[FrozenTrial]) -> int:
    """Trials that count towards ``n_trials``: complete, pruned, or failed but not interrupted."""
    done = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)
    return sum(t.state in done and not interrupted(t) for t in trials)


def _stale_by_heartbeat(study: optuna.Study) -> set[int]:
    storage = study._storage
    from optuna.storages._heartbeat import BaseHeartbeat, is_heartbeat_enabled

    if isinstance(storage, BaseHeartbeat) and is_heartbeat_enabled(storage):
        return set(storage._get_stale_trial_ids(study._study_id))
    return set()


def fail_stale(study: optuna.Study) -> list[int]:
    """End every stale RUNNING trial as interrupted and enqueue it again; return their numbers."""
    stale_ids = _stale_by_heartbeat(study)
    ended = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        host, _, pid = str(t.user_attrs.get(WORKER, "")).rpartition(":")
        gone = host == HOST and pid.isdigit() and not _alive(int(pid))
        if gone or t._trial_id in stale_ids:
            if end_interrupted(study, t, "its worker is gone (killed, or out of time)"):
                ended.append(t.number)
    return ended


def end_interrupted(study: optuna.Study, trial: FrozenTrial, why: str) -> bool:
    """Mark ``trial`` FAIL as interrupted and enqueue its parameters again (``retry_of``);
    ``False`` if another process ended it first."""
    storage = study._storage
    try:
        storage.set_trial_user_attr(trial._trial_id, FAILURE, f"{INTERRUPTED}: {why}")
        if not storage.set_trial_state_values(trial._trial_id, TrialState.FAIL):
            return False
    except optuna.exceptions.UpdateFinishedTrialError:
        return False
    study.enqueue_trial(trial.params, user_attrs={RETRY_OF: trial.number})
    log.warning("trial %d interrupted (%s): enqueued again", trial.number, why)
    return True


def front(study: optuna.Study) -> list[FrozenTrial]:
    """The feasible Pareto-optimal trials (Optuna's ``best_trials``, which keeps to trials that
    satisfy every constraint), one per design (the lowest trial number)."""
    seen, out = set(), []
    for t in sorted(study.best_trials, key=lambda t: t.number):
        key = t.user_attrs.get(KEY_ATTR)
        if key not in seen:
            seen.add(key)
            out.append(t)
    return out
