# @package _global_
# Table I: the seven rows, each with every initial-guess strategy (the paper does not state
# fmincon's). Run with `python -m mgmpc -m experiment=table1` or `make reproduce`.
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      controller: standard_n10,standard_n13,standard_n16,standard_n8_dt04,nush,gran,proposed
      guess.strategy: hold,previous,shifted,multistart
  sweep:
    dir: runs/table1/${now:%Y-%m-%d_%H-%M-%S}
