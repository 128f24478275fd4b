# @package _global_
# The paper's effort claim, solution side: every Table I row x {ipopt, fmincon_like, slsqp} x both
# transcriptions (multiple shooting: states and inputs as variables; single shooting: the inputs
# only, the paper's decision vector). The report (reports/effort/sweep.md) shows each
# fmincon-class loop's V*, side and failed solves beside IPOPT's; the timed comparison with
# intervals is `make bench` (reports/bench.md, "The effort claim with an fmincon-class solver").
# fmincon_like takes ~0.2-1 s a step: about 15 min for the 42 runs one after another (basic
# launcher, so the solve times are not contended by a parallel job). On a shared machine run
# with OPENBLAS_NUM_THREADS=1 (see mgmpc/solvers/fmincon_like.py).
logging:
  rerun: false

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      solver: ipopt,fmincon_like,slsqp
      controller.transcription: multiple_shooting,single_shooting
  sweep:
    dir: runs/effort/${now:%Y-%m-%d_%H-%M-%S}
