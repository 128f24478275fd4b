"""Draw the figures of committed sweep reports again from their ``results.parquet``
(``python tools/render_figures.py reports/weights reports/init ...``).

The records of a committed report are not in the repository, its ``results.parquet`` is: one
row per run with every figure the plots are made of. This draws ``pareto.png``,
``heatmap_*.png`` and ``montecarlo.png`` from it with the current code of
:mod:`mgmpc.report.sweep.figures`, as the report's aggregation would, so that a fix of a figure
reaches the committed reports without running their sweeps again. Of the text, only what is
made from this file alone is written again, so that it says what the figures show: a
Monte-Carlo report's ``montecarlo.csv``, ``montecarlo_per_scenario.csv`` and the Monte-Carlo
section of its ``sweep.md``. Every other text is left as it is, and a file the report does not
already have is not added.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from mgmpc.report.sweep.aggregate import REPLICATE_KEYS, group_table, swept_keys, write_montecarlo
from mgmpc.report.sweep.figures import heatmaps, plot_pareto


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
    if (report / "montecarlo.csv").is_file():  # a Monte-Carlo report (montecarlo.png with it)
        drawn += rewrite_montecarlo(runs, report)
    return drawn


def rewrite_montecarlo(runs: pd.DataFrame, report: Path) -> list[str]:
    """A Monte-Carlo report's tables, montecarlo.png and sweep.md's section from ``runs``, as
    the aggregation writes them; the names of the files written."""
    sweep_md = (report / "sweep.md").read_text()
    head, found, tail = sweep_md.partition("## Monte-Carlo\n")
    if not found:
        raise SystemExit(f"{report / 'sweep.md'}: no Monte-Carlo section to write again")
    rest = tail[tail.index("\n## ") + 1 :] if "\n## " in tail else ""
    _, section = write_montecarlo(runs, report)
    (report / "sweep.md").write_text(head + "\n".join(section) + "\n" + rest)
    return ["montecarlo.csv", "montecarlo_per_scenario.csv", "sweep.md", "montecarlo.png"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    parser.add_argument("reports", nargs="+", type=Path, help="committed report directories")
    for report in parser.parse_args(argv).reports:
        print(f"{report}: {', '.join(render(report)) or 'no figure'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
