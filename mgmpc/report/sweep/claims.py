"""The paper's claims decided from the data: claim x reading x solver class -> a verdict cell.

Inputs (all committed, so ``make reproduce`` needs no long runs):

- ``conf/paper/claims.yaml``: each claim, its quotes and how it is decided (``decide.kind``, one
  of :data:`KINDS`);
- the loops of ``experiment=ground_truth`` (``reports/ground_truth/loops.csv``): per row and
  reading the local loop (IPOPT, default guess: class ``local``) and the globally optimal MPC's
  loop (class ``global``), and of ``experiment=verdicts`` (``reports/verdicts/loops.csv``): the
  fmincon-class stand-in's loops (``fmincon_like SS`` and ``fmincon_like MS``), each with its
  per-step iterations and evaluations (``loop_steps.csv``, :mod:`mgmpc.report.sweep.loops`);
- the paper's values (``conf/paper/table1.yaml``) where a claim compares with one.

A reading is a ``conf/reading/`` name; the proposed row's tail read as 6 x 0.4 s
(``controller=proposed_6x04``) is the reading ``<name>+tail_6x04`` of the row ``proposed``,
under which every other row is as under ``<name>``. A cell is ``holds``, ``fails`` or
``undecided`` (the data cannot decide it: an interval containing 1, no counterexample to a claim
that a guarantee is missing, a loop that never settles on a side), with the figure that decides
it; a cell whose runs are missing is left out.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from mgmpc.config import CANDIDATE_ALTERNATIVES
from mgmpc.report.stats import bootstrap_ci, ratio_of_means
from mgmpc.report.sweep.tables import TABLE1_ROWS

CLASSES = ("local", "global", "fmincon_like SS", "fmincon_like MS")
CLASS_SHORT = {"local": "IPOPT", "global": "global", "fmincon_like SS": "fmincon SS",
               "fmincon_like MS": "fmincon MS"}  # fmt: skip
VERDICTS = ("holds", "fails", "undecided")
DEFAULT = "default"
TAIL_ROW, TAIL = "proposed_6x04", "tail_6x04"  # the proposed row's tail read as 6 x 0.4 s
SCENARIO_READINGS = ("circle_only",)  # scenarios a claim names, not readings of the text
# Order of the readings in every table (others after them, alphabetically)
READING_ORDER = ("default", "vks_free", "zci_standstill", "hold_rest", "barrier_monotone",
                 "fmincon_budget_1e5")  # fmt: skip
N_BOOT = 2000
# What counts the effort of a solver class, per step (machine-independent)
EFFORT_COUNT = {"local": "iterations", "fmincon_like SS": "func_count",
                "fmincon_like MS": "func_count"}  # fmt: skip
EFFORT_NAME = {"iterations": "iterations", "func_count": "evaluations"}


@dataclass
class Evidence:
    """The loops the claims are decided on (one row per row x reading x class, :func:`cells`'
    figures), the per-step effort counts by (source, job), and where each source comes from."""

    loops: pd.DataFrame
    steps: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    # effort ratios computed so far, by the two loops' (source, job): a tail reading and several
    # claims ask for the same pair (the per-step counts never change once loaded)
    ratios: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        # (controller, reading, class) -> the loop's figures, the last of duplicates
        self.index = {
            (r["controller"], r["reading"], r["class"]): r for r in self.loops.to_dict("records")
        }

    def loop(self, row: str, reading: str, cls: str) -> dict | None:
        """The loop of ``row`` under ``reading`` in solver class ``cls``, or None."""
        base, _, tail = reading.partition("+")
        controller = TAIL_ROW if (tail == TAIL and row == "proposed") else row
        return self.index.get((controller, base, cls))

    def effort_steps(self, loop: dict) -> np.ndarray | None:
        """The per-step effort count of ``loop`` (:data:`EFFORT_COUNT` of its class)."""
        count = EFFORT_COUNT.get(loop["class"])
        steps = self.steps.get((loop["source"], loop["job"]))
        if count is None or steps is None or count not in steps:
            return None
        values = steps[count].to_numpy(float)
        return values if np.isfinite(values).any() else None

    def readings(self) -> list[str]:
        """Every reading of the text in the data (the tail as ``<name>+tail_6x04``)."""
        found = set(self.loops["reading"]) - set(SCENARIO_READINGS)
        tails = set(self.loops.loc[self.loops["controller"] == TAIL_ROW, "reading"])
        ordered = sorted(found, key=_reading_key)
        return ordered + [f"{r}+{TAIL}" for r in sorted(tails & found, key=_reading_key)]


def _reading_key(name: str) -> tuple:
    return (READING_ORDER.index(name) if name in READING_ORDER else len(READING_ORDER), name)


def reading_label(reading: str) -> str:
    """How a reading is shown: ``vks_free+tail_6x04`` as ``vks_free, tail 6×0.4 s``,
    ``default+tail_6x04`` as ``tail 6×0.4 s``."""
    base, _, tail = reading.partition("+")
    if not tail:
        return base
    return "tail 6×0.4 s" if base == DEFAULT else f"{base}, tail 6×0.4 s"


def load_claims(path: Path) -> dict:
    """``conf/paper/claims.yaml`` as data; raises ValueError for a claim of an unknown kind."""
    data = yaml.safe_load(Path(path).read_text())
    for c in data["claims"]:
        if c["decide"]["kind"] not in KINDS:
            raise ValueError(f"{path}: claim {c['id']}: unknown kind '{c['decide']['kind']}'")
    return data


def _parse_list(value) -> list:
    if isinstance(value, list):
        return value
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return []
    return list(ast.literal_eval(str(value)))


GLOBAL_KEYS = ("side", "cost", "reached", "failures", "certificate_held", "certificate_checked",
               *(f"certificate_held_{name}" for name in CANDIDATE_ALTERNATIVES),
               "next_ocp_checked", "next_ocp_feasible", "next_ocp_infeasible",
               "next_ocp_undecided", "next_ocp_infeasible_steps", "commitment_step",
               "detection_step")  # fmt: skip


def loop_rows(loops: pd.DataFrame, source: str) -> list[dict]:
    """A preset's ``loops.csv`` as one row per loop and solver class: the local loop (its
    backend's class) and, with the ground truth, the globally optimal loop (``global``)."""
    out = []
    for _, r in loops.iterrows():
        base = {k: (None if _missing(v) else v) for k, v in r.items() if not k.startswith("gt_")}
        base |= {"source": source}
        if r["solver"] == "fmincon_like":
            short = "SS" if r["transcription"] == "single_shooting" else "MS"
            out.append(base | {"class": f"fmincon_like {short}"})
        elif r["solver"] == "ipopt":
            out.append(base | {"class": "local"})
        if "gt_loop_side" in r and not _missing(r["gt_loop_side"]):
            glob = {k: r.get(f"gt_loop_{k}") for k in GLOBAL_KEYS}
            glob = {k: (None if _missing(v) else v) for k, v in glob.items()}
            out.append(base | glob | {"class": "global", "limited_solves": 0, "limited_status": ""})
    for row in out:
        row["next_ocp_infeasible_steps"] = _parse_list(row.get("next_ocp_infeasible_steps"))
    return out


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA


def load_evidence(reports: Path, presets=("ground_truth", "verdicts"), paper=None) -> Evidence:
    """The loops of the committed preset reports ``reports/<preset>/loops.csv`` (and their
    ``loop_steps.csv``); a preset not run yet is named in ``sources`` as missing."""
    rows, steps, sources = [], {}, {}
    for preset in presets:
        path = Path(reports) / preset / "loops.csv"
        if not path.is_file():
            sources[preset] = f"not run: `make sweep EXP={preset} JOBS=2`"
            continue
        loops = pd.read_csv(path)
        rows += loop_rows(loops, preset)
        per_step = Path(reports) / preset / "loop_steps.csv"
        if per_step.is_file():
            for job, grp in pd.read_csv(per_step).groupby("job", sort=False):
                steps[(preset, job)] = grp.reset_index(drop=True)
        codes = ", ".join(sorted({str(c)[:12] for c in loops.get("code", pd.Series()).dropna()}))
        sources[preset] = f"[{preset}/sweep.md]({preset}/sweep.md), code {codes or '?'}"
    columns = ["controller", "reading", "class", "source", "job"]
    frame = pd.DataFrame(rows) if rows else pd.DataFrame(columns=columns)
    return Evidence(frame, steps, sources, paper or {})


# --- the kinds: (claim's decide, evidence, reading, class) -> (verdict, figure) or None ---------


# A loop with more solves stopped at a limit than this share of its steps did not converge: its
# effort is the budget's, and its path and V* are flagged (as in reports/bench.md)
NOT_CONVERGED = 0.1
STEPS = 50


def _capped(loop: dict) -> bool:
    return bool(loop.get("limited_solves")) and loop["limited_solves"] > NOT_CONVERGED * STEPS


def _sc(loop: dict) -> str:
    capped = f", {int(loop['limited_solves'])} solves budget-capped" if _capped(loop) else ""
    return f"{loop['side']} (V* {loop['cost']:.0f}{capped})"


def _loops(ev: Evidence, rows, reading: str, cls: str) -> dict | None:
    found = {row: ev.loop(row, reading, cls) for row in rows}
    return None if any(v is None for v in found.values()) else found


def side(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None:
        return None
    ok = all(lp["side"] == d["side"] for lp in loops.values())
    return ("holds" if ok else "fails"), ", ".join(f"{r} {_sc(lp)}" for r, lp in loops.items())


def _step(v) -> int | None:
    return None if _missing(v) else int(v)


def decision(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None:
        return None
    verdicts, parts = [], []
    for row, lp in loops.items():
        seen, kept = _step(lp.get("detection_step")), _step(lp.get("commitment_step"))
        parts.append(
            f"{row} ({lp['side']}): ellipse in view from step "
            f"{'–' if seen is None else seen}, side kept from step {'–' if kept is None else kept}"
        )
        if kept is None:
            verdicts.append("undecided")  # the loop never settles on a definite side
        elif d["order"] == "before":
            verdicts.append("holds" if seen is not None and seen <= kept else "fails")
        else:
            verdicts.append("holds" if seen is None or seen > kept else "fails")
    return _all(verdicts), "; ".join(parts)


def _all(verdicts: list[str]) -> str:
    """One verdict of several rows: fails if one fails, holds if all hold, else undecided."""
    if "fails" in verdicts:
        return "fails"
    return "holds" if all(v == "holds" for v in verdicts) else "undecided"


def cost_below(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, [*d["rows"], d["than"]], reading, cls)
    if loops is None:
        return None
    ref = loops[d["than"]]["cost"]
    ok = all(loops[r]["cost"] < ref for r in d["rows"])
    text = ", ".join(f"{r} {loops[r]['cost']:.0f}" for r in d["rows"])
    return ("holds" if ok else "fails"), f"V* {text} against {d['than']} {ref:.0f}"


def cost_equal(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None:
        return None
    a, b = (loops[r]["cost"] for r in d["rows"])
    ok = abs(a - b) <= d["tolerance"]
    return ("holds" if ok else "fails"), (
        f"V* {d['rows'][0]} {a:.0f}, {d['rows'][1]} {b:.0f}: {abs(a - b):.0f} apart "
        f"({'≤' if ok else '>'} {d['tolerance']:g})"
    )


def paper_cost(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None or not all(r in ev.paper for r in d["rows"]):
        return None
    diffs = {r: loops[r]["cost"] - ev.paper[r]["cost"] for r in d["rows"]}
    ok = all(abs(v) <= d["tolerance"] for v in diffs.values())
    text = ", ".join(
        f"{r} {loops[r]['cost']:.0f} (paper {ev.paper[r]['cost']:.0f})" for r in d["rows"]
    )
    return ("holds" if ok else "fails"), f"V* {text}"


def cheaper_path(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None:
        return None
    by_side = {
        s: [lp["cost"] for lp in loops.values() if lp["side"] == s] for s in ("above", "below")
    }
    if not by_side["above"] or not by_side["below"]:
        passed = "above" if by_side["above"] else "below"
        return "undecided", f"every loop passes {passed}: no path to compare with"
    ok = max(by_side["below"]) < min(by_side["above"])
    return ("holds" if ok else "fails"), (
        f"V* below {min(by_side['below']):.0f}–{max(by_side['below']):.0f}, above "
        f"{min(by_side['above']):.0f}–{max(by_side['above']):.0f}"
    )


def reached(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None:
        return None
    missed = [r for r, lp in loops.items() if not bool(lp["reached"])]
    return ("fails" if missed else "holds"), (
        f"missed the target: {', '.join(missed)}" if missed else "all reach the target"
    )


def fewer_vars(d: dict, ev: Evidence, reading: str, cls: str):
    (row,), than = d["rows"], d["than"]
    loops = _loops(ev, [row, than], reading, cls)
    if loops is None:
        return None
    a, b = loops[row], loops[than]
    fewer = int(a["n_vars"]) < int(b["n_vars"])
    same = abs(float(a["covered_s"]) - float(b["covered_s"])) < 1e-9
    ok = fewer and (same or not d.get("same_horizon"))
    return ("holds" if ok else "fails"), (
        f"{row} {int(a['n_vars'])} variables over {float(a['covered_s']):.1f} s, {than} "
        f"{int(b['n_vars'])} over {float(b['covered_s']):.1f} s"
    )


def _feasibility(lp: dict) -> str:
    text = f"{int(lp['next_ocp_feasible'])}/{int(lp['next_ocp_checked'])} next OCPs feasible"
    if lp.get("next_ocp_infeasible"):
        steps = ", ".join(str(s) for s in lp["next_ocp_infeasible_steps"])
        text += f", {int(lp['next_ocp_infeasible'])} certified infeasible (steps {steps})"
    if lp.get("next_ocp_undecided"):
        text += f", {int(lp['next_ocp_undecided'])} undecided"
    if not _missing(lp.get("certificate_checked")):
        text += f" (candidate {int(lp['certificate_held'])}/{int(lp['certificate_checked'])})"
    return text


def always_feasible(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None or any(_missing(lp.get("next_ocp_checked")) for lp in loops.values()):
        return None
    verdicts = []
    for lp in loops.values():
        if lp["next_ocp_infeasible"]:
            verdicts.append("fails")
        else:
            verdicts.append("undecided" if lp["next_ocp_undecided"] else "holds")
    verdict = _all(verdicts)
    text = "; ".join(f"{r}: {_feasibility(lp)}" for r, lp in loops.items())
    return verdict, text + ("; no counterexample" if verdict == "holds" else "")


def infeasible_once(d: dict, ev: Evidence, reading: str, cls: str):
    loops = _loops(ev, d["rows"], reading, cls)
    if loops is None or any(_missing(lp.get("next_ocp_checked")) for lp in loops.values()):
        return None
    found = any(lp["next_ocp_infeasible"] for lp in loops.values())
    return ("holds" if found else "undecided"), "; ".join(
        f"{r}: {_feasibility(lp)}" for r, lp in loops.items()
    )


def effort_ratio(ev: Evidence, row: str, than: str, reading: str, cls: str):
    """(ratio, low, high, count name, loops) of the per-step effort of ``row`` over ``than``:
    a percentile bootstrap over each loop's steps; None without the counts."""
    a, b = ev.loop(row, reading, cls), ev.loop(than, reading, cls)
    if a is None or b is None:
        return None
    key = ((a["source"], a["job"]), (b["source"], b["job"]), cls)
    if key not in ev.ratios:
        xa, xb = ev.effort_steps(a), ev.effort_steps(b)
        ev.ratios[key] = (
            None
            if xa is None or xb is None
            else bootstrap_ci((xa, xb), ratio_of_means, n_resamples=N_BOOT, seed=0)
        )
    if ev.ratios[key] is None:
        return None
    r, lo, hi = ev.ratios[key]
    return r, lo, hi, EFFORT_NAME[EFFORT_COUNT[cls]], (a, b)


def _limited(*loops: dict) -> str:
    """Loops whose solves stopped at a limit, named (they did not converge)."""
    notes = [
        f"{lp['controller']}: {int(lp['limited_solves'])} of its solves stopped by "
        f"{lp['limited_status']}"
        for lp in loops
        if lp.get("limited_solves")
    ]
    return f" ({'; '.join(notes)})" if notes else ""


def _interval(r: float, lo: float, hi: float) -> str:
    return f"{r:.2f} [{lo:.2f}, {hi:.2f}]"


def _below_one(lo: float, hi: float, loops=()) -> str:
    """holds below 1, fails above, undecided across 1 or when a loop did not converge."""
    if any(_capped(lp) for lp in loops):
        return "undecided"
    return "holds" if hi < 1 else "fails" if lo > 1 else "undecided"


def _not_converged(*loops: dict) -> str:
    capped = [lp["controller"] for lp in loops if _capped(lp)]
    return f"; {', '.join(capped)} did not converge: no verdict" if capped else ""


def effort_below(d: dict, ev: Evidence, reading: str, cls: str):
    (row,), than = d["rows"], d["than"]
    found = effort_ratio(ev, row, than, reading, cls)
    if found is None:
        return None
    r, lo, hi, name, loops = found
    return _below_one(lo, hi, loops), (
        f"{row}/{than} {name} per step {_interval(r, lo, hi)}{_limited(*loops)}"
        f"{_not_converged(*loops)}"
    )


def effort_lowest(d: dict, ev: Evidence, reading: str, cls: str):
    than = d["than"]
    ratios = {}
    for row in TABLE1_ROWS:
        if row != than:
            found = effort_ratio(ev, row, than, reading, cls)
            if found is not None:
                ratios[row] = found
    if not ratios:
        return None
    lowest = min(ratios, key=lambda k: ratios[k][0])
    verdicts = [
        "undecided" if any(_capped(lp) for lp in lps) else
        "holds" if lo > 1 else "fails" if hi < 1 else "undecided"
        for _, lo, hi, _, lps in ratios.values()
    ]  # fmt: skip
    capped = sorted({lp["controller"] for *_, lps in ratios.values() for lp in lps if _capped(lp)})
    r, lo, hi, name, loops = ratios[lowest]
    return _all(verdicts), (
        f"the least of the other rows: {lowest}/{than} {name} per step "
        f"{_interval(r, lo, hi)}{_limited(*loops)}"
        + (f"; {', '.join(capped)} did not converge: no verdict for them" if capped else "")
    )


KINDS = {
    "side": side,
    "decision": decision,
    "cost_below": cost_below,
    "cost_equal": cost_equal,
    "paper_cost": paper_cost,
    "cheaper_path": cheaper_path,
    "reached": reached,
    "fewer_vars": fewer_vars,
    "always_feasible": always_feasible,
    "infeasible_once": infeasible_once,
    "effort_below": effort_below,
    "effort_lowest": effort_lowest,
}


def _involves_proposed(decide: dict) -> bool:
    rows = decide.get("rows") or [r for r in TABLE1_ROWS if r != decide.get("than")]
    return "proposed" in [*rows, decide.get("than")]


def cells(claims: dict, ev: Evidence, only: list[str] | None = None) -> pd.DataFrame:
    """Every claim (of ``only``, if given) x reading x solver class with data: ``claim``,
    ``reading``, ``class``, ``verdict``, ``figure``. A tail reading (``+tail_6x04``) changes the
    proposed row only, so it is evaluated for the claims that involve that row."""
    out = []
    for c in claims["claims"]:
        if only is not None and c["id"] not in only:
            continue
        readings = ev.readings()
        if not _involves_proposed(c["decide"]):
            readings = [r for r in readings if "+" not in r]
        for reading in [c["readings"]] if c.get("readings") else readings:
            for cls in CLASSES:
                found = KINDS[c["decide"]["kind"]](c["decide"], ev, reading, cls)
                if found is not None:
                    verdict, figure = found
                    out.append(
                        {"claim": c["id"], "reading": reading, "class": cls, "verdict": verdict,
                         "figure": figure}
                    )  # fmt: skip
    return pd.DataFrame(out, columns=["claim", "reading", "class", "verdict", "figure"])
