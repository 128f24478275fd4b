# The whole fatrop solver generated to C by CasADi (NLP functions and the stage-wise interface
# to fatrop), compiled once with the system compiler against CasADi's fatrop and blasfeo, cached
# in .cache/mgmpc/codegen/<hash of source + compiler + flags + link flags + CasADi version>,
# called through ctypes. Same fatrop, same options and stages as solver=fatrop.
name: fatrop_c
options:
  backend_options:
    structure_detection: auto
    fatrop:
      max_iter: 1000
      tol: 1.0e-8
  compiler: gcc
  flags: [-O2]
