"""One look for every figure of the reports: a colour per Table I row, markers, axis helpers.

Every figure takes a row's colour from :func:`row_color`, so a row has the same colour in the
paths, the Pareto plots and the histograms.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, ScalarFormatter

# One colour per Table I row (the paper's Fig. 2 rows in red, blue, green).
ROW_COLORS = {
    "standard_n10": "#d62728",
    "standard_n13": "#ff7f0e",
    "standard_n16": "#8c564b",
    "standard_n8_dt04": "#e377c2",
    "nush": "#9467bd",
    "gran": "#1f77b4",
    "proposed": "#2ca02c",
}
# Controllers of other presets drawn as the row they derive from (conf/controller/h_*.yaml), and
# the vehicle rows (conf/controller/vehicle/, by choice or by name) as their kind of Table I row:
# the short standard MPC as standard_n10, the long one as standard_n16.
ALIASES = {
    "h_proposed": "proposed",
    "h_gran": "gran",
    "h_standard": "standard_n10",
    **{
        f"{prefix}{row}": base
        for row, base in {
            "standard_short": "standard_n10",
            "standard_long": "standard_n16",
            "nush": "nush",
            "gran": "gran",
            "proposed": "proposed",
        }.items()
        for prefix in ("vehicle/", "v_")
    },
}
# Anything else: colours no Table I row uses, in order of appearance.
OTHER_COLORS = ["#17becf", "#bcbd22", "#7f7f7f", "#393b79", "#843c39", "#637939"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*", "<", ">"]
NEUTRAL = "0.45"  # for what is no row (histograms of ratios, shares)

plt.rcParams.update({"figure.dpi": 100, "savefig.dpi": 120, "font.size": 9})


def row_color(name: str, others: list[str] | None = None) -> str:
    """The colour of a Table I row (or of a controller derived from one).

    Parameters
    ----------
    name : str
        Controller name.
    others : list of str, optional
        Names seen so far that are no row; ``name`` is appended, and its position picks one of
        :data:`OTHER_COLORS`, so unknown names get distinct colours in order of appearance.
    """
    name = ALIASES.get(name, name)
    if name in ROW_COLORS:
        return ROW_COLORS[name]
    others = [] if others is None else others
    if name not in others:
        others.append(name)
    return OTHER_COLORS[others.index(name) % len(OTHER_COLORS)]


def plain_numbers(axis) -> None:
    """Tick labels as plain numbers: no offset (``1e-5 + 5.549e3``) and no scientific factor,
    which turn rounding noise into an unreadable axis."""
    fmt = ScalarFormatter(useOffset=False)
    fmt.set_scientific(False)
    axis.set_major_formatter(fmt)


def robust_upper(values) -> float:
    """The top of a colour or value scale: the largest value, unless a few outliers would
    stretch the scale to more than twice the range of the others (then the 90th percentile),
    so that the differences among most values stay visible."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    lo, q90, hi = v.min(), np.quantile(v, 0.9), v.max()
    return float(q90 if hi - q90 > q90 - lo > 0 else hi)


def log_axis(ax, which: str = "x", decades: float = 2.0) -> None:
    """A logarithmic axis labelled in plain numbers at 1, 2 and 5 times each power of ten; over
    more than ``decades`` powers of ten only the powers are labelled (the rest would overlap)."""
    getattr(ax, f"set_{which}scale")("log")
    axis = getattr(ax, f"{which}axis")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    axis.set_major_formatter(plain)
    axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    low, high = getattr(ax, f"get_{which}lim")()
    wide = low > 0 and high / low > 10**decades
    axis.set_minor_formatter(NullFormatter() if wide else plain)


def short_labels(keys: list[str]) -> dict[str, str]:
    """A readable, distinct label per dotted config key: its last part unless two keys share it
    (``controller.segments.0.terminal_set`` and ``...1.terminal_set`` keep the segment)."""
    out = {}
    for key in keys:
        parts = key.split(".")
        n = 1
        while True:
            tail = parts[-n:]
            if tail[0].isdigit() and n < len(parts):  # "0.terminal_set": name the list too
                n += 1
                continue
            label = ".".join(tail)
            clash = [k for k in keys if k != key and k.split(".")[-n:] == tail]
            if not clash or n == len(parts):
                break
            n += 1
        out[key] = label
    return out
