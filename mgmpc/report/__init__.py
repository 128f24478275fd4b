"""Reports: of a sweep's records (``python -m mgmpc.report``, :mod:`mgmpc.report.sweep`) and of a
benchmark run (:mod:`mgmpc.report.bench`). Reads files only: never CasADi, the OCP or the loop."""
