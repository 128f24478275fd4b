"""The Python API refuses what ``python -m mgmpc`` refuses, with the same one line."""

from __future__ import annotations

import pytest
from conftest import run_cli

import mgmpc
from mgmpc.config import ConfigError

# (overrides, the line of python -m mgmpc after "mgmpc: error: ")
CASES = [
    (["=3"], "Config group override must be a string or a list. Got int"),
    (["closed_loop.steps=0"], "closed_loop.steps: must be >= 1 and <= 10000, got 0"),
    (["solver.options.tol=nan"],
     "solver.options.tol: must be finite and > 0 and <= 1e+10, got nan"),
    (["scenario.x0=[10,0,0,0]"],
     "scenario.x0: position [10.0, 0.0] lies inside scenario.obstacles[0]"),
    (["+scenario.models.detailed.extra={_target_:os.getcwd}"],
     "scenario.models.detailed.extra._target_: 'os.getcwd' is not instantiated: a _target_ names "
     "the class of a model or projection entry (scenario.models.<name>._target_, "
     "scenario.projections[i]._target_), never one of its arguments"),
]  # fmt: skip


@pytest.mark.parametrize("overrides, line", CASES, ids=[c[0][0] for c in CASES])
def test_the_api_raises_the_line_the_command_prints(tmp_path, overrides, line):
    with pytest.raises(ConfigError) as err:
        mgmpc.run(*overrides, run_dir=tmp_path / "api")
    assert str(err.value) == line
    proc = run_cli(*overrides, f"hydra.run.dir={tmp_path / 'cli'}")
    assert (proc.returncode, proc.stderr) == (2, f"mgmpc: error: {line}\n")
    assert not list(tmp_path.rglob("summary.json"))
