"""IPOPT through CasADi: the closest analogue of fmincon's interior-point algorithm."""

from __future__ import annotations

import casadi as ca

# Silent and timed; everything else comes from conf/solver/ipopt.yaml.
BASE_OPTIONS = {"print_time": False, "record_time": True, "ipopt.print_level": 0, "ipopt.sb": "yes"}


def build(nlp: dict, options: dict) -> ca.Function:
    """Return ``nlpsol('ocp', 'ipopt', nlp, ...)``; ``options`` are IPOPT's own option names."""
    opts = dict(BASE_OPTIONS)
    opts.update({f"ipopt.{k}": v for k, v in options.items()})
    return ca.nlpsol("ocp", "ipopt", nlp, opts)
