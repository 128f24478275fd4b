# Code-generated NLP functions (CasADi C code generation, compiled once with the system compiler,
# cached in .cache/mgmpc/codegen/<hash of source + compiler + flags>) under `backend`'s solver.
name: codegen
options:
  backend: fatrop
  backend_options:
    structure_detection: auto
    fatrop:
      max_iter: 1000
      tol: 1.0e-8
  compiler: gcc
  flags: [-O2]
