"""Code-generated NLP functions: CasADi writes C for every function the solver evaluates
(objective, constraints, their derivatives, the Hessian of the Lagrangian), the system C
compiler builds it once into a shared library, and the backend's solver loads it.

The library is cached under ``.cache/mgmpc/codegen/<hash>/`` (git-ignored; ``MGMPC_CACHE_DIR``
moves the root), ``<hash>`` being SHA-256 of the generated C source, the compiler command and
flags, and the CasADi version: the same problem is compiled once, a changed one never reuses a
stale library. Beside the library its own SHA-256 is recorded (``<stem>.so.sha256``); a cached
library is loaded only if it still has that hash, else it is compiled again. The solver itself
(fatrop by default) is the same as the plain backend's.

The compiler is a program name from :data:`COMPILERS` and every flag matches :data:`FLAGS`
(optimisation, target, warnings, defines): a config cannot run another program, or make the
compiler load one (``-wrapper``, ``-fplugin=``, ``-B``), unless the environment variable
``MGMPC_ANY_COMPILER=1`` says the person running it wants exactly that.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from mgmpc.config import REPO
from mgmpc.files import DirLock, sha256_file, write_atomic
from mgmpc.solvers import fatrop, ipopt, sqp
from mgmpc.solvers.common import SolverBuildError, Structure, condense, nlpsol
from mgmpc.solvers.schema import Choice, ChosenBy, Custom, Items, Table

BACKENDS = {"fatrop": fatrop, "ipopt": ipopt, "sqp": sqp}
log = logging.getLogger("mgmpc")
DEFAULTS = {"backend": "fatrop", "backend_options": {}, "compiler": "gcc", "flags": ["-O2"]}
SOURCE = "mgmpc_nlp.c"
ANY_COMPILER = "MGMPC_ANY_COMPILER"
COMPILERS = re.compile(r"(cc|gcc|clang)(-\d+(\.\d+)*)?")
FLAGS = re.compile(
    r"-O[0-3sz]?|-Ofast|-g[0-3]?|-pipe|-std=[\w+]+|-[DU][A-Za-z_]\w*(=[\w.+-]*)?"
    r"|-m[a-z0-9][\w=.,+-]*|-W(?!l,|a,|p,)[a-z][\w=+-]*"
    r"|-f(?!plugin|dump|profile|auto-profile|save|record)[a-zA-Z][\w+-]*(=[\w.+-]+)?"
)


def compiler_name(key: str, compiler) -> None:
    """Refuse a compiler outside :data:`COMPILERS` (unless ``MGMPC_ANY_COMPILER=1``)."""
    if os.environ.get(ANY_COMPILER) == "1" and isinstance(compiler, str):
        return
    if not isinstance(compiler, str) or not COMPILERS.fullmatch(compiler):
        raise SolverBuildError(
            f"{key}: '{compiler}' is not an allowed compiler name (cc, gcc, "
            f"clang, optionally -<version>; {ANY_COMPILER}=1 allows any)"
        )


def compiler_flag(key: str, flag) -> None:
    """Refuse a flag outside :data:`FLAGS` (unless ``MGMPC_ANY_COMPILER=1``)."""
    if os.environ.get(ANY_COMPILER) == "1" and isinstance(flag, str):
        return
    if not isinstance(flag, str) or not FLAGS.fullmatch(flag):
        raise SolverBuildError(
            f"{key.rsplit('[', 1)[0]}: '{flag}' is not an allowed compiler flag (-O, -g, -m, "
            f"-f, -W, -D, -std; {ANY_COMPILER}=1 allows any)"
        )


def check_compiler(compiler: str, flags: list[str], backend: str) -> None:
    """Refuse a compiler outside :data:`COMPILERS` or a flag outside :data:`FLAGS`.

    Raises
    ------
    SolverBuildError
        Naming the option, unless ``MGMPC_ANY_COMPILER=1``.
    """
    compiler_name("solver.options.compiler", compiler)
    for i, flag in enumerate(flags):
        compiler_flag(f"solver.options.flags[{i}]", flag)


def compiler_options(backend_options) -> dict:
    """The options of a backend that compiles: ``backend_options``, ``compiler``, ``flags``."""
    return {
        "backend_options": backend_options,
        "compiler": Custom(compiler_name),
        "flags": Items(compiler_flag, "compiler flags"),
    }


OPTIONS = Table(
    "codegen",
    {
        "backend": Choice(tuple(BACKENDS)),
        **compiler_options(
            ChosenBy("backend", DEFAULTS["backend"], {k: m.OPTIONS for k, m in BACKENDS.items()})
        ),
    },
)


def cache_root() -> Path:
    """``$MGMPC_CACHE_DIR/codegen``, else ``.cache/mgmpc/codegen`` in the repository (or cwd)."""
    if os.environ.get("MGMPC_CACHE_DIR"):
        return Path(os.environ["MGMPC_CACHE_DIR"]) / "codegen"
    repo = REPO
    base = repo if (repo / "pyproject.toml").exists() else Path.cwd()
    return base / ".cache" / "mgmpc" / "codegen"


def generate_source(solver: ca.Function) -> str:
    """C source of every function ``solver`` evaluates."""
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path.cwd()
        try:  # generate_dependencies writes into the working directory
            os.chdir(tmp)
            solver.generate_dependencies(SOURCE, {})
            return (Path(tmp) / SOURCE).read_text()
        except RuntimeError as exc:
            raise SolverBuildError(
                f"solver codegen: code generation failed: {condense(exc)}"
            ) from None
        finally:
            os.chdir(cwd)


def compile_library(
    source: str,
    compiler: str,
    flags: list[str],
    link: list[str] = (),
    stem: str = "mgmpc_nlp",
    backend: str = "codegen",
) -> Path:
    """The cached shared library ``<stem>.so`` of ``source`` (compiled now if not cached, or if
    the cached file no longer has its recorded SHA-256).

    ``link`` (libraries, include and rpath flags) goes after the source on the command line and
    into the hash like ``flags``.
    """
    check_compiler(compiler, flags, backend)
    if shutil.which(compiler) is None:
        raise SolverBuildError(f"solver {backend}: C compiler '{compiler}' not found on PATH")
    link = list(link)
    key = "\0".join([source, compiler, *flags, *link, ca.__version__])
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    out = cache_root() / digest
    # workers of a sweep that build the same solver at once: one compiles, the others wait for
    # it and load the library it wrote
    with DirLock(out, "compile", wait=True):
        return _compiled(out, source, compiler, flags, link, stem, backend)


def _compiled(out: Path, source: str, compiler: str, flags, link, stem: str, backend: str) -> Path:
    """The library ``<out>/<stem>.so``, compiled unless cached and whole (the caller holds the
    cache directory's lock)."""
    lib = out / f"{stem}.so"
    recorded = lib.with_name(lib.name + ".sha256")
    if lib.exists():
        try:
            if recorded.read_text().strip() == sha256_file(lib):
                return lib
        except OSError:
            pass
        log.warning("solver %s: cached %s does not match its recorded hash: compiling again",
                    backend, lib)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    log.info(
        "solver %s: compiling %d kB of generated C with %s %s (once; cached in %s)",
        backend, len(source) // 1024, compiler, " ".join(flags), out,
    )  # fmt: skip
    src = out / f"{stem}.c"
    write_atomic(src, source.encode())
    tmp = out / f".{stem}.{os.getpid()}.so"  # atomic: concurrent runs never load half a file
    cmd = [compiler, *flags, "-fPIC", "-shared", str(src), "-o", str(tmp), *link, "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), proc.stderr.strip())
        raise SolverBuildError(f"solver {backend}: '{' '.join(cmd[:2])} ...' failed: {first[:200]}")
    # the hash first: a library is never found without the record of what it should be
    write_atomic(recorded, (sha256_file(tmp) + "\n").encode())
    os.replace(tmp, lib)
    return lib


def build(nlp, options: dict, structure: Structure | None = None) -> ca.Function:
    """Build ``backend`` on code-generated, compiled NLP functions."""
    unknown = sorted(set(options) - set(DEFAULTS))
    if unknown:
        raise SolverBuildError(
            f"solver codegen: unknown option(s) {unknown}, expected some of {sorted(DEFAULTS)}"
        )
    cfg = {**DEFAULTS, **options}
    name = cfg["backend"]
    if name not in BACKENDS:
        raise SolverBuildError(
            f"solver codegen: backend '{name}' cannot be code-generated, expected one of "
            f"{sorted(BACKENDS)}"
        )
    check_compiler(cfg["compiler"], list(cfg["flags"]), "codegen")  # before any work
    module = BACKENDS[name]
    symbolic = module.build(nlp, cfg["backend_options"], structure)  # validates its options too
    lib = compile_library(generate_source(symbolic), cfg["compiler"], list(cfg["flags"]))
    opts = module.nlpsol_options(cfg["backend_options"], structure)
    return nlpsol("codegen", module.PLUGIN, str(lib), opts)
