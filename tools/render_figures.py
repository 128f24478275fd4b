"""Draw the figures of committed sweep reports again from their ``results.parquet``
(``python tools/render_figures.py reports/weights reports/init ...``).

The records of a committed report are not in the repository, its ``results.parquet`` is: one
row per run with every figure the plots are made of. This draws ``pareto.png``,
``heatmap_*.png`` and ``montecarlo.png`` from it with the current code of
:mod:`mgmpc.report.sweep.figures`, as the report's aggregation would, so that a fix of a figure
reaches the committed reports without running their sweeps again. Text files are left as they
are (only the figures are drawn from this file alone); a file the report does not already have
is not added.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from mgmpc.report.sweep.aggregate import (
    REPLICATE_KEYS,
    group_table,
    montecarlo,
    swept_keys,
)
from mgmpc.report.sweep.figures import heatmaps, plot_montecarlo, plot_pareto


def render(report: Path) -> list[str]:
    """Draw the figures ``report`` has again from its ``results.parquet``; their names."""
    runs = pd.read_parquet(report / "results.parquet")
    keys = swept_keys(runs)
    if "controller" in keys:
        keys = ["controller"] + [k for k in keys if k != "controller"]
    group_keys = [k for k in keys if k not in REPLICATE_KEYS]
    contended = "(contended)" in (report / "sweep.md").read_text()
    drawn = []
    if (report / "pareto.png").is_file():
        note = "contended cores" if contended else ""
        plot_pareto(group_table(runs, group_keys), group_keys, report / "pareto.png", note)
        drawn.append("pareto.png")
    axes = [k for k in keys if k not in (*REPLICATE_KEYS, "experiment")]
    for metric, fig in heatmaps(runs, axes).items():
        if (report / f"heatmap_{metric}.png").is_file():
            fig.savefig(report / f"heatmap_{metric}.png")
            drawn.append(f"heatmap_{metric}.png")
        plt.close(fig)
    if (report / "montecarlo.png").is_file():
        plot_montecarlo(montecarlo(runs), report / "montecarlo.png")
        drawn.append("montecarlo.png")
    return drawn


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    parser.add_argument("reports", nargs="+", type=Path, help="committed report directories")
    for report in parser.parse_args(argv).reports:
        print(f"{report}: {', '.join(render(report)) or 'no figure'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
