"""The vehicle scenario's time per step against the paper's (benchmarks/test_bench_vehicle.py)."""

from __future__ import annotations

import pandas as pd

from mgmpc.report.bench.common import loop_stats, markdown, ratio_ci, yes

VEHICLE_TARGET = 3.0  # the vehicle's per-step time may be at most 3x the paper scenario's


def vehicle_section(data: dict) -> list[str]:
    """The vehicle scenario's closed loop against the paper scenario's at the same horizon
    (``benchmarks/test_bench_vehicle.py``): per-step figures and their ratio with an interval."""
    runs = data["vehicle"]
    if not {"paper", "vehicle"} <= set(runs):
        return []
    st = {name: loop_stats(runs[name]) for name in ("paper", "vehicle")}
    backend = runs["vehicle"].get("backend", "")
    rows = [
        {
            "scenario": name,
            "n_vars": s["n_vars"],
            "median ms/step": s["median_ms"],
            "mean ms/step": s["mean_ms"],
            "iterations/step": s["iters"],
            "ms/iteration": s["ms_per_iter"],
            "failed solves": s["failures"],
            "rounds": s["rounds"],
        }
        for name, s in st.items()
    ]
    r = st["vehicle"]["mean_ms"] / st["paper"]["mean_ms"]
    lo, hi = ratio_ci(st["vehicle"]["per_round_mean"], st["paper"]["per_round_mean"], False)
    stamp = runs["vehicle"]["datetime"][:19]
    return [
        "## The vehicle scenario against the paper's",
        "",
        f"The proposed scheme's Table I horizon (10 x 0.2 s with X_CI at k_s, then 3 x 0.4 s) "
        f"with {backend} on both scenarios: the nonlinear kinematic bicycle (RK4) with its "
        "function projection to a point mass and moving obstacles as parameters, against the "
        "double and single integrator with the matrix projection "
        f"(`benchmarks/test_bench_vehicle.py`, run of {stamp}; rounds of a 50-step closed loop "
        "each).",
        "",
        markdown(pd.DataFrame(rows).set_index("scenario")),
        "",
        f"Vehicle / paper mean time per step: **{r:.2f}** [{lo:.2f}, {hi:.2f}] (bootstrap 95 %, "
        f"rounds resampled independently); target ≤ {VEHICLE_TARGET:g}: "
        f"{yes(r <= VEHICLE_TARGET, (lo, hi), VEHICLE_TARGET)}.",
        "",
    ]
