"""The whole fatrop solver as C: CasADi generates C code for the complete ``nlpsol`` (the NLP
functions *and* the interface that feeds them to fatrop stage by stage, ``Function.generate``),
the system C compiler builds it once against the fatrop and blasfeo libraries shipped with
CasADi, and mgmpc calls it through ctypes.

Same algorithm, options and stage structure as the ``fatrop`` backend (the very same fatrop
library solves the problem); what goes away is CasADi's C++ plumbing around it (the oracle
callbacks into the NLP functions, the C++ ``Function`` call machinery) and Python's call overhead.
A small C wrapper, appended to the generated source, times the solve with ``clock_gettime`` (the
solver's own wall time) and reads fatrop's statistics (iterations, return status).

The library is cached like ``codegen``'s: ``.cache/mgmpc/codegen/<hash>/mgmpc_fatrop.so``, the
hash covering the generated source, compiler, flags, link flags and CasADi version, loaded only
if it still has its recorded SHA-256; the compiler and flags are checked the same way.
"""

from __future__ import annotations

import ctypes
import os
import tempfile
import weakref
from pathlib import Path

import casadi as ca
import numpy as np

from mgmpc.solvers import fatrop
from mgmpc.solvers.codegen import check_compiler, compile_library, compiler_options
from mgmpc.solvers.common import Evaluator, SolverBuildError, Structure, condense
from mgmpc.solvers.schema import Table

DEFAULTS = {"backend_options": {}, "compiler": "gcc", "flags": ["-O2"]}
OPTIONS = Table("fatrop_c", compiler_options(fatrop.OPTIONS))
STEM = "mgmpc_fatrop"
NAME = "mgmpc_ocp"  # name of the generated function (its C symbols)
# Memories per library: every OCP built on the same problem loads the same library (one
# dlopen handle, one static memory array) and checks out its own memory.
MAX_MEMORIES = 64

# Unified return status of CasADi (casadi/core/nlpsol.hpp), as numbered in the generated code.
UNIFIED = {
    0: "SOLVER_RET_SUCCESS",
    1: "SOLVER_RET_UNKNOWN",
    2: "SOLVER_RET_LIMITED",
    3: "SOLVER_RET_NAN",
    4: "SOLVER_RET_INFEASIBLE",
    5: "SOLVER_RET_EXCEPTION",
}

WRAPPER = r"""

/* mgmpc: one solve, timed in C, with fatrop's statistics of memory `mem`. */
#include <time.h>
CASADI_SYMBOL_EXPORT int mgmpc_solve(const casadi_real** arg, casadi_real** res,
    casadi_int* iw, casadi_real* w, int mem, double* info) {
  struct timespec t0, t1;
  struct casadi_fatrop_data* d;
  int flag;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  flag = casadi_f0(arg, res, iw, w, mem);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  d = &casadi_f0_mem[mem];
  info[0] = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  info[1] = (double)d->stats.iterations_count;
  info[2] = (double)d->success;
  info[3] = (double)d->return_status;
  info[4] = (double)d->unified_return_status;
  return flag;
}
"""


def generate_source(solver: ca.Function) -> str:
    """C source of the whole ``solver`` plus :data:`WRAPPER`."""
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path.cwd()
        try:  # generate writes into the working directory
            os.chdir(tmp)
            solver.generate(f"{STEM}.c", {"with_header": False})
            source = (Path(tmp) / f"{STEM}.c").read_text()
        except RuntimeError as exc:
            raise SolverBuildError(
                f"solver fatrop_c: code generation failed: {condense(exc)}"
            ) from None
        finally:
            os.chdir(cwd)
    for needed in ("int casadi_f0(", "casadi_f0_mem[", "struct casadi_fatrop_data {"):
        if needed not in source:
            raise SolverBuildError(
                f"solver fatrop_c: generated code of casadi {ca.__version__} lacks '{needed}'"
            )
    return source + WRAPPER


def link_flags() -> list[str]:
    """Headers and libraries of fatrop and blasfeo as shipped in the casadi package."""
    root = Path(ca.__file__).resolve().parent
    if not (root / "include" / "fatrop").is_dir() or not list(root.glob("libfatrop.so*")):
        raise SolverBuildError(
            f"solver fatrop_c: casadi {ca.__version__} ships no fatrop headers or library"
        )
    return [
        f"-I{root / 'include'}",
        f"-L{root}",
        "-lfatrop",
        "-lblasfeo",
        f"-Wl,-rpath,{root}",
        "-Wl,-Bsymbolic",  # the library's own symbols bind to itself, never to another's
    ]


class CompiledFatrop:
    """The loaded library; :meth:`evaluator` checks out one memory per OCP."""

    def __init__(self, lib_path: Path, n_x: int, n_g: int, n_p: int):
        self.path = lib_path
        self.lib = ctypes.CDLL(str(lib_path))
        self.n_x, self.n_g, self.n_p = n_x, n_g, n_p
        sizes = [ctypes.c_longlong() for _ in range(4)]
        getattr(self.lib, f"{NAME}_work")(*[ctypes.byref(s) for s in sizes])
        self.sizes = [s.value for s in sizes]
        self.solve_fn = self.lib.mgmpc_solve
        self.solve_fn.restype = ctypes.c_int
        self.solve_fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int, ctypes.c_void_p]
        getattr(self.lib, f"{NAME}_incref")()

    def evaluator(self, lbx, ubx, lbg, ubg) -> CompiledEvaluator:
        return CompiledEvaluator(self, lbx, ubx, lbg, ubg)


class CompiledEvaluator(Evaluator):
    def __init__(self, solver: CompiledFatrop, lbx, ubx, lbg, ubg):
        lib = solver.lib
        mem = getattr(lib, f"{NAME}_checkout")()
        if mem < 0:
            raise SolverBuildError(
                f"solver fatrop_c: more than {MAX_MEMORIES} OCPs on one compiled problem"
            )
        weakref.finalize(self, getattr(lib, f"{NAME}_release"), mem)
        sz_arg, sz_res, sz_iw, sz_w = solver.sizes
        self.x0, self.p = np.zeros(solver.n_x), np.zeros(solver.n_p)
        bounds = [np.array(b, dtype=float) for b in (lbx, ubx, lbg, ubg)]
        self.x, self.f, self.g = np.zeros(solver.n_x), np.zeros(1), np.zeros(solver.n_g)
        self._info = np.zeros(5)
        self._iw = np.zeros(max(sz_iw, 1), dtype=np.int64)
        self._w = np.zeros(max(sz_w, 1))
        arg = (ctypes.c_void_p * max(sz_arg, 8))()
        res = (ctypes.c_void_p * max(sz_res, 6))()
        # inputs x0, p, lbx, ubx, lbg, ubg (lam_x0, lam_g0 NULL: zero); outputs x, f, g only
        for i, a in enumerate([self.x0, self.p, *bounds]):
            arg[i] = a.ctypes.data
        for i, a in enumerate([self.x, self.f, self.g]):
            res[i] = a.ctypes.data
        self._keep = (solver, bounds, arg, res)
        self._call = solver.solve_fn
        self._args = (
            ctypes.cast(arg, ctypes.c_void_p),
            ctypes.cast(res, ctypes.c_void_p),
            self._iw.ctypes.data,
            self._w.ctypes.data,
            mem,
            self._info.ctypes.data,
        )
        self._flag = 0

    def run(self) -> float:
        self._flag = self._call(*self._args)
        return float(self._info[0])

    def stats(self) -> dict:
        info = self._info
        if self._flag != 0:  # an NLP function failed to evaluate
            return {
                "success": False,
                "return_status": "evaluation failed",
                "unified_return_status": "SOLVER_RET_NAN",
                "iter_count": int(info[1]),
            }
        return {
            "success": bool(info[2]),
            "return_status": int(info[3]),
            "unified_return_status": UNIFIED.get(int(info[4]), "SOLVER_RET_UNKNOWN"),
            "iter_count": int(info[1]),
        }


def build(nlp, options: dict, structure: Structure | None = None) -> CompiledFatrop:
    """Generate, compile (cached) and load the whole fatrop solver of ``nlp``."""
    unknown = sorted(set(options) - set(DEFAULTS))
    if unknown:
        raise SolverBuildError(
            f"solver fatrop_c: unknown option(s) {unknown}, expected some of {sorted(DEFAULTS)}"
        )
    cfg = {**DEFAULTS, **options}
    check_compiler(cfg["compiler"], list(cfg["flags"]), "fatrop_c")  # before any work
    opts = fatrop.nlpsol_options(cfg["backend_options"], structure)
    fatrop.check_options(opts, "fatrop_c")
    opts["error_on_fail"] = False
    try:
        solver = ca.nlpsol(NAME, fatrop.PLUGIN, nlp, opts)
    except RuntimeError as exc:
        raise SolverBuildError(f"solver fatrop_c: {condense(exc)}") from None
    source = generate_source(solver)
    flags = [
        *cfg["flags"],
        "-fvisibility=hidden",
        "-DGCC_HASCLASSVISIBILITY",
        f"-DCASADI_MAX_NUM_THREADS={MAX_MEMORIES}",
    ]
    lib = compile_library(source, cfg["compiler"], flags, link_flags(), STEM, "fatrop_c")
    return CompiledFatrop(lib, solver.nnz_in("x0"), solver.nnz_in("lbg"), solver.nnz_in("p"))
