# fatrop (structure-exploiting interior point, CasADi plugin). `options` are CasADi's options of
# the fatrop plugin; fatrop's own go under `fatrop:`. The stages come from the stage-wise order
# of w and g (structure_detection: auto), the equality list from the OCP.
name: fatrop
options:
  structure_detection: auto
  fatrop:
    max_iter: 1000
    tol: 1.0e-8
