"""mgmpc's SLURM launcher (``hydra/launcher=submitit_slurm``), in the package Hydra takes
launchers from. What it changes and why: :mod:`mgmpc.jobs.slurm`."""

from __future__ import annotations

import contextlib
import io
import logging
import shutil
from collections.abc import Sequence
from pathlib import Path

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn
from hydra_plugins.hydra_submitit_launcher import submitit_launcher
from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf
from omegaconf import OmegaConf

from mgmpc.jobs.slurm import IncompleteSweep, SubmitError, wait_for_tasks

log = logging.getLogger("mgmpc")


class SlurmLauncher(submitit_launcher.SlurmLauncher):
    """One SLURM job array per sweep; waits for every task (see :mod:`mgmpc.jobs.slurm`).

    Its parameters are those of ``conf/hydra/launcher/submitit_slurm.yaml`` (checked against the
    plugin's schema).
    """

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> list[JobReturn]:
        # submitted as the plugin's own launch does (same executor, parameters, job arguments)
        import submitit

        missing = [cmd for cmd in ("sbatch", "srun") if shutil.which(cmd) is None]
        if missing:  # submitit's own check is a RuntimeError traceback about srun alone
            raise SubmitError(f"{' and '.join(missing)} not found on PATH")
        params = dict(self.params)
        executor = submitit.AutoExecutor(
            cluster="slurm",
            folder=params.pop("submitit_folder"),
            slurm_max_num_timeout=params.pop("max_num_timeout"),
        )
        shared = set(OmegaConf.structured(BaseQueueConf).keys())
        executor.update_parameters(
            **{k if k in shared else f"slurm_{k}": v for k, v in params.items()}
        )
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        nums = range(initial_job_idx, initial_job_idx + len(job_overrides))
        state = Singleton.get_state()
        try:  # submitit prints sbatch's stderr on a failure, which the one line below holds
            with contextlib.redirect_stderr(io.StringIO()):
                jobs = executor.map_array(
                    self,
                    [list(ov) for ov in job_overrides],
                    ["hydra.sweep.dir"] * len(nums),
                    list(nums),
                    [f"job_id_for_{n}" for n in nums],
                    [state] * len(nums),
                )
        except (submitit.core.utils.FailedJobError, OSError) as exc:  # no SLURM here, or down
            raise SubmitError(str(exc)) from None
        from mgmpc.jobs.batch import SWEEPER_TARGET

        # a job of the batch sweeper is a task of several runs (mgmpc.jobs.batch)
        what = "batch tasks" if self.config.hydra.sweeper._target_ == SWEEPER_TARGET else "runs"
        array = jobs[0].job_id.split("_")[0]
        log.info("submitted %d %s as SLURM job array %s", len(jobs), what, array)
        missing = wait_for_tasks(jobs)
        if missing:
            ids = ", ".join(j.job_id for j in missing[:8]) + (", ..." if len(missing) > 8 else "")
            raise IncompleteSweep(
                f"sweep incomplete: {len(missing)} of {len(jobs)} {what} ended without a result "
                f"(SLURM tasks {ids}: cancelled, killed, failed or out of time; logs in "
                f"{sweep_dir}/.submitit/); re-run with hydra.sweep.dir={sweep_dir} to finish them"
            )
        return [j.results()[0] for j in jobs]
