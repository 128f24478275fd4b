"""The house: one-way imports (import-linter's contracts in pyproject.toml), the report free of
the optimiser, and the names a lower layer keeps as data equal to what the higher one defines."""

from __future__ import annotations

import inspect
import json
import pydoc
import re
import subprocess
import sys

import pytest
from conftest import ROOT, make_cfg

import mgmpc
from mgmpc.config import (
    CALLBACK_NAMES,
    MODEL_CLASSES,
    PROJECTION_CLASSES,
    SOLVER_NAMES,
    config_hash,
)


def test_the_import_contracts_hold():
    """``lint-imports`` (also in ``make lint``): layers, no CasADi in store or report, no cycle."""
    proc = subprocess.run(
        [sys.executable, "-c", "from importlinter.cli import lint_imports; exit(lint_imports())"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert "0 broken" in proc.stdout


def _import_cycles(graph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on.discard(component[-1])
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_in_the_package_function_local_imports_included():
    """grimp reads every import statement, those inside functions too: none closes a circle."""
    import grimp

    g = grimp.build_graph("mgmpc")
    graph = {m: g.find_modules_directly_imported_by(m) for m in g.modules}
    assert _import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _import_cycles(graph) == []


@pytest.mark.parametrize("module", ["mgmpc.report", "mgmpc.store.resume"])
def test_reading_records_imports_no_optimiser(module):
    code = (
        f"import sys, runpy; sys.argv = ['x', '--help']\n"
        f"try:\n    runpy.run_module('{module}', run_name='__main__')\n"
        f"except SystemExit:\n    pass\n"
        "import json; print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('casadi', 'gurobipy', 'rerun') or m.startswith(('mgmpc.mpc', 'mgmpc.closed_loop')))))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == []


def test_names_kept_as_data_are_the_defined_ones():
    from mgmpc import callbacks
    from mgmpc.solvers import SOLVERS

    assert list(SOLVER_NAMES) == list(SOLVERS)
    hooks = {n for n, c in inspect.getmembers(callbacks, inspect.isclass)
             if c.__module__ == callbacks.__name__}  # fmt: skip
    assert set(CALLBACK_NAMES) == hooks
    classes = {n: getattr(mgmpc, n) for n in mgmpc.__all__ if inspect.isclass(getattr(mgmpc, n))}
    assert set(MODEL_CLASSES) == {n for n, c in classes.items() if issubclass(c, mgmpc.Model)}
    projections = {n for n, c in classes.items() if issubclass(c, mgmpc.Projection)}
    assert set(PROJECTION_CLASSES) == projections


@pytest.mark.parametrize(
    "target", ["mgmpc.DoubleIntegrator", "mgmpc.problem.models.DoubleIntegrator"]
)
def test_a_record_is_named_by_its_class_not_by_the_module_it_lives_in(target):
    """The config hash of the paper's scenario does not depend on how a config names mgmpc's
    own model class (public name, module path), and equals that of the first records."""
    cfg = make_cfg("controller=proposed", f"scenario.models.detailed._target_={target}")
    assert config_hash(cfg) == "e2f217a5f1eb"  # as recorded since the first reports
    other = make_cfg(
        "controller=proposed", "scenario.models.detailed._target_=mylab.DoubleIntegrator"
    )
    assert config_hash(other) != "e2f217a5f1eb"  # a user's class of the same name is another


def test_dir_and_help_list_the_api():
    assert {"DoubleIntegrator", "run", "summarize", "build_ocp", "Scenario"} <= set(dir(mgmpc))
    assert "importlib" not in dir(mgmpc)
    assert set(mgmpc.__all__) <= set(dir(mgmpc))
    # help(mgmpc): its first screen (the docstring) lists every exported name, and no other
    api = mgmpc.__doc__.split("The API", 1)[1]
    entries = [line.strip() for line in api.splitlines() if line.startswith("    ")]
    names = {n.strip() for line in entries for n in re.sub(r"\(.*?\)", "", line).split(",")}
    assert names - {""} == set(mgmpc.__all__)
    text = pydoc.render_doc(mgmpc, renderer=pydoc.plaintext)
    classes, functions = text.split("\nCLASSES\n")[1].split("\nFUNCTIONS\n")
    functions = functions.split("\nDATA\n")[0]
    for name in mgmpc.__all__:  # and documents each below, with its signature and docstring
        where = classes if inspect.isclass(getattr(mgmpc, name)) else functions
        assert re.search(rf"^    (class )?{name}\b", where, re.M), name
