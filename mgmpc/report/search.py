"""The report of a horizon search: its Pareto front, against the reference rows, certified.

Reads the sweep's verified records (:func:`mgmpc.report.sweep.scan.scan_sweep`) and its Optuna study
(``<sweep>/search.json`` names the storage and study), nothing else of the run side. Writes
into the report directory:

- ``front.csv``: every Pareto-optimal design (feasible: no failed solve, no obstacle entered,
  target reached; not dominated in V* and the compute measure): its segments, V*, the compute
  measures, side, certificate, and the globally optimal V* and side of the same design
  (``solver=global``), or the global backend's one-line refusal;
- ``trials.csv``: every trial, with its state and the reason of a pruned or failed one;
- ``front.png``: V* against the compute measure, every complete trial, the front, and the
  reference rows (Table I's seven for the paper's scenario) as labelled points;
- ``search.md``: the front in a table and what it shows, in words made from the figures.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from mgmpc.config import ConfigError
from mgmpc.report.style import NEUTRAL, plain_numbers, row_color
from mgmpc.report.sweep.scan import run_config
from mgmpc.report.sweep.tables import ReportError, to_markdown
from mgmpc.search import study as st
from mgmpc.search.objectives import COMPUTE

log = logging.getLogger("mgmpc.report")

# Committed records of the reference rows, by scenario (the same solver and guess are taken)
REFERENCE_ROWS = {"paper": "reports/results.parquet", "vehicle": "reports/vehicle/results.parquet"}
PROPOSED = {"paper": "proposed", "vehicle": "v_proposed"}  # the paper's proposed scheme's row
COMPUTE_LABEL = {
    "n_vars_iters": "decision variables x solver iterations per step (mean)",
    "evaluations": "objective and constraint evaluations per step (mean)",
    "solve_ms": "solve time per step (ms, mean)",
}


def is_search(sweep_dir: Path) -> bool:
    return (Path(sweep_dir) / st.INFO).is_file()


def read_info(sweep_dir: Path) -> dict:
    try:
        return json.loads((Path(sweep_dir) / st.INFO).read_text())
    except (OSError, ValueError) as exc:
        raise ReportError(f"{sweep_dir / st.INFO}: unreadable ({exc})") from None


def load_study(sweep_dir: Path, info: dict):
    """The study named in ``search.json`` (read only; the report never tells a trial)."""
    import optuna

    try:
        storage = st.open_storage(info["storage"])
        return optuna.load_study(study_name=info["study_name"], storage=storage)
    except (ConfigError, KeyError) as exc:  # the storage cannot be opened, no such study
        raise ReportError(f"{sweep_dir}: cannot open the search's study ({exc})") from None


def trials_table(study, records: dict[str, dict]) -> pd.DataFrame:
    """One row per trial: state, design, why pruned or failed, and its record's figures."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        rel = t.user_attrs.get(st.RUN_DIR)
        s = records.get(rel, {}) if rel else {}
        row = {
            "trial": t.number,
            "state": t.state.name.lower(),
            "design": t.user_attrs.get(st.KEY_ATTR),
            "segments": json.dumps(t.user_attrs.get(st.DESIGN)),
            "n_segments": len(t.user_attrs.get(st.DESIGN) or []),
            "run_dir": rel,
            "verified": bool(s),
            "pruned": t.user_attrs.get(st.PRUNED),
            "failure": t.user_attrs.get(st.FAILURE),
            "retry_of": t.user_attrs.get(st.RETRY_OF),
            "feasible": st.feasible(t) if t.state.name == "COMPLETE" else None,
            **{f"constraint.{k}": v for k, v in t.constraints.items()},
        }
        for key in ("cost", "n_vars", "iters_mean", "solve_ms_mean", "func_count_mean", "side",
                    "failures", "reached", "min_clearance", "max_penetration_m",
                    "certificate_held", "certificate_checked", "covered_s"):  # fmt: skip
            row[key] = s.get(key)
        row["told_cost"], row["told_compute"] = (t.values or [math.nan, math.nan])[:2]
        rows.append(row)
    return pd.DataFrame(rows)


def global_results(study, records: dict[str, dict]) -> dict[str, dict]:
    """Per design key: the global run's V*, side, failures, or the backend's refusal."""
    out = {}
    for key, note in study.user_attrs.items():
        if not key.startswith(st.GLOBAL):
            continue
        design = key[len(st.GLOBAL) :]
        if "refused" in note:
            out[design] = {"global_status": f"refused: {note['refused']}"}
            continue
        s = records.get(note.get("run_dir"))
        if s is None:
            out[design] = {"global_status": "record not verified"}
            continue
        out[design] = {
            "global_status": "ok" if s.get("failures") == 0 else f"{s['failures']} failed solves",
            "global_cost": s.get("cost"),
            "global_side": s.get("side"),
        }
    return out


def reference_rows(root: Path, info: dict) -> pd.DataFrame:
    """The reference rows of the search's scenario (same solver, guess and loop length), with
    the search's compute measure and constraints; empty if there are none."""
    path = REFERENCE_ROWS.get(info.get("scenario"))
    if path is None or not (root / path).is_file():
        return pd.DataFrame()
    ref = pd.read_parquet(root / path)
    keep = (
        (ref["scenario"] == info["scenario"])
        & (ref["solver"] == info["solver"])
        & (ref["guess"] == info["guess"])
        & (ref["n_steps"] == info["steps"])
        & (ref["status"] == "ok")
    )
    ref = ref[keep].drop_duplicates("controller", keep="last").copy()
    if ref.empty:
        return ref
    measure = COMPUTE[info["compute"]]
    ref["compute"] = [measure(r) for r in ref.to_dict("records")]
    ref["feasible"] = (
        (ref["failures"] == 0)
        & (1.0 - ref["min_clearance"] - info["obstacle_tol"] <= 0)
        & ref["reached"].astype(bool)
    )
    ref["source"] = path
    return ref.reset_index(drop=True)


def dominates(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether (V*, compute) ``a`` dominates ``b``: no worse in both, better in one."""
    return a[0] <= b[0] and a[1] <= b[1] and (a[0] < b[0] or a[1] < b[1])


def front_table(trials: pd.DataFrame, front_numbers: list[int], glob: dict) -> pd.DataFrame:
    """The front's designs with their record's figures and the global run's."""
    front = trials[trials["trial"].isin(front_numbers)].copy()
    front = front.rename(columns={"told_cost": "V*", "told_compute": "compute"})
    for col in ("global_status", "global_cost", "global_side"):
        front[col] = [glob.get(d, {}).get(col) for d in front["design"]]
    front["certificate"] = [
        f"{int(h)}/{int(c)}" if pd.notna(c) else None
        for h, c in zip(front["certificate_held"], front["certificate_checked"], strict=True)
    ]
    cols = ["design", "n_segments", "segments", "V*", "compute", "n_vars", "iters_mean",
            "solve_ms_mean", "func_count_mean", "side", "failures", "min_clearance",
            "max_penetration_m", "certificate", "global_cost", "global_side", "global_status",
            "trial", "run_dir"]  # fmt: skip
    return front[[c for c in cols if c in front]].sort_values("compute").reset_index(drop=True)


def plot_front(trials, front, ref, info, path: Path) -> None:
    """V* against the compute measure: trials (hollow: infeasible), the front, reference rows."""
    fig, ax = plt.subplots(figsize=(10.5, 5.5), layout="constrained")
    done = trials[trials["state"] == "complete"]
    for feasible, style in ((False, {"facecolors": "none"}), (True, {})):
        sel = done[done["feasible"] == feasible]
        label = f"{'feasible' if feasible else 'infeasible'} trials ({len(sel)})"
        ax.scatter(sel["told_compute"], sel["told_cost"], s=22, edgecolors=NEUTRAL,
                   color=NEUTRAL, label=label, zorder=2, **style)  # fmt: skip
    order = front.sort_values("compute")
    ax.step(order["compute"], order["V*"], where="post", color="k", lw=1.0, zorder=3)
    ax.scatter(order["compute"], order["V*"], s=40, color="k", zorder=4,
               label=f"front ({len(order)} designs)")  # fmt: skip
    for i, (x, y) in enumerate(zip(order["compute"], order["V*"], strict=True)):
        ax.annotate(str(i + 1), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    others: list[str] = []  # distinct colours for rows that are not Table I's
    for r in ref.itertuples():
        label = f"{r.controller}{'' if r.feasible else ' (infeasible)'}"
        ax.scatter([r.compute], [r.cost], marker="*" if r.feasible else "x", s=110,
                   color=row_color(r.controller, others), zorder=5, label=label)  # fmt: skip
    # framed on the feasible trials and the reference rows: far-off infeasible trials are
    # counted in the title, not drawn as a squashed plot
    xs = [*done.loc[done["feasible"] == True, "told_compute"], *ref.get("compute", [])]  # noqa: E712
    ys = [*done.loc[done["feasible"] == True, "told_cost"], *ref.get("cost", [])]  # noqa: E712
    outside = 0
    if xs:
        x_hi, y_lo, y_hi = 1.15 * max(xs), min(ys), max(ys)
        pad = 0.08 * (y_hi - y_lo or abs(y_hi) or 1.0)
        ax.set_xlim(0, x_hi)
        ax.set_ylim(y_lo - pad, y_hi + 2 * pad)
        outside = int(((done["told_compute"] > x_hi) | (done["told_cost"] > y_hi + 2 * pad)
                       | (done["told_cost"] < y_lo - pad)).sum())  # fmt: skip
    ax.set_xlabel(COMPUTE_LABEL[info["compute"]])
    ax.set_ylabel("closed-loop cost V*")
    plain_numbers(ax.yaxis)
    where = f"{info['scenario']} scenario, {info['solver']}, guess '{info['guess']}'"
    beyond = f", {outside} infeasible trials beyond the frame" if outside else ""
    ax.set_title(f"Horizon search: {len(trials)} trials, {where}\nnumbers: the front's rows in "
                 f"front.csv{beyond}")  # fmt: skip
    fig.legend(fontsize=7, loc="outside right upper")
    fig.savefig(path)
    plt.close(fig)


def _fmt(x) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.0f}"


def coarser(segments_json: str, plant_model: str) -> bool:
    """Whether a design (its ``segments`` as JSON) uses a model other than the plant's."""
    return any(s["model"] != plant_model for s in json.loads(segments_json))


def findings(trials, front, ref, info) -> list[str]:
    """What the front shows, in sentences built from the figures."""
    lines = []
    points = list(zip(front["V*"], front["compute"], front["design"], strict=True))
    proposed = PROPOSED.get(info["scenario"])
    for r in ref.itertuples():
        row = (r.cost, r.compute)
        over = [d for c, x, d in points if dominates((c, x), row)]
        under = [d for c, x, d in points if dominates(row, (c, x))]
        what = "the paper's proposed row" if r.controller == proposed else f"row {r.controller}"
        broken = [why for why, bad in (
            (f"{r.failures} failed solve{'s' if r.failures != 1 else ''}", r.failures > 0),
            ("a sample inside an obstacle", 1.0 - r.min_clearance > info["obstacle_tol"]),
            ("target missed", not r.reached),
        ) if bad]  # fmt: skip
        state = f", infeasible: {', '.join(broken)}" if broken else ""
        text = f"- {what} (V* {_fmt(r.cost)}, compute {_fmt(r.compute)}{state}): "
        same = [d for c, x, d in points if (c, x) == row]
        if over:
            text += f"dominated by {len(over)} front design(s): " + ", ".join(
                f"`{d}`" for d in over
            )
        elif same:
            text += "on the front, the same figures as " + ", ".join(f"`{d}`" for d in same)
        elif r.feasible:
            text += "dominated by no front design: the search did not find this design"
        else:
            text += "no front design dominates it"
        if under:
            text += "; it dominates front design(s) " + ", ".join(f"`{d}`" for d in under)
        lines.append(text + ".")
    feasible = trials[(trials["state"] == "complete") & (trials["feasible"] == True)]  # noqa: E712
    feasible = feasible.drop_duplicates("design")  # a design the sampler drew again counts once
    for side in ("below", "above", "none"):  # the paper's Fig. 2: gran and proposed pass below
        sel = feasible[feasible["side"] == side].sort_values("told_compute")
        if len(sel):
            b = sel.iloc[0]
            lines.append(
                f"- The cheapest feasible design that passes {side}: `{b['design']}` (compute "
                f"{_fmt(b['told_compute'])}, V* {_fmt(b['told_cost'])}, {int(b['n_vars'])} "
                f"variables; {len(sel)} feasible designs pass {side})."
            )
        elif side == "below" and info["scenario"] == "paper":  # the paper's shorter path
            lines.append("- No feasible design passes below the side obstacle.")
    coarse = feasible["segments"].map(lambda text: coarser(text, info["plant_model"])).astype(bool)
    for name, sel in (("with a coarser segment", feasible[coarse]),
                      ("with the plant's model only", feasible[~coarse])):  # fmt: skip
        if len(sel):
            best, cheap = sel.loc[sel["told_cost"].idxmin()], sel.loc[sel["told_compute"].idxmin()]
            lines.append(
                f"- Feasible designs {name}: {len(sel)}; lowest V* {_fmt(best['told_cost'])} "
                f"(`{best['design']}`, compute {_fmt(best['told_compute'])}), cheapest compute "
                f"{_fmt(cheap['told_compute'])} (`{cheap['design']}`, "
                f"V* {_fmt(cheap['told_cost'])})."
            )
    uses = front["segments"].map(lambda text: coarser(text, info["plant_model"])).to_numpy(bool)
    for name, pick in (("with a coarser segment", uses), ("with the plant's model only", ~uses)):
        sel = front[pick]
        if len(sel):
            rows = ", ".join(f"#{i + 1}" for i in front.index[pick])
            lines.append(
                f"- Front designs {name}: {rows} (V* {_fmt(sel['V*'].min())}-"
                f"{_fmt(sel['V*'].max())}, compute {_fmt(sel['compute'].min())}-"
                f"{_fmt(sel['compute'].max())}, sides: {', '.join(sorted(set(sel['side'])))})."
            )
    detailed = feasible[~coarse]
    for i, r in front[uses].iterrows():  # what the same V* costs without a coarser model
        match = detailed[detailed["told_cost"] <= r["V*"]]
        if len(match):
            best = match.loc[match["told_compute"].idxmin()]
            what = (
                f"the cheapest design as good with the plant's model only, `{best['design']}`, "
                "takes compute "
                f"{_fmt(best['told_compute'])} ({best['told_compute'] / r['compute']:.2f}x)"
            )
        else:
            what = "no design of the plant's model only reaches its V* in the search"
        lines.append(
            f"- Front #{i + 1} (V* {_fmt(r['V*'])}, compute {_fmt(r['compute'])}): {what}."
        )
    return lines


def build_search_report(scan, out: Path, root: Path) -> dict:
    """Write the files of the module docstring for the scanned search sweep into ``out``."""
    info = read_info(scan.sweep_dir)
    study = load_study(scan.sweep_dir, info)
    records = {scan.rel(d): s for d, s in scan.records}
    info["plant_model"] = run_config(scan.records[0][0])["scenario"]["plant_model"]
    trials = trials_table(study, records)
    glob = global_results(study, records)
    front_trials = [t for t in st.front(study) if records.get(t.user_attrs.get(st.RUN_DIR))]
    missing = len(st.front(study)) - len(front_trials)
    if missing:
        log.warning("%d front designs without a verified record left out of the front", missing)
    front = front_table(trials, [t.number for t in front_trials], glob)
    ref = reference_rows(root, info)
    trials.to_csv(out / "trials.csv", index=False)
    front.to_csv(out / "front.csv", index=False)
    plot_front(trials, front, ref, info, out / "front.png")
    counts = trials["state"].value_counts().to_dict()
    interrupted = int(trials["failure"].fillna("").str.startswith(st.INTERRUPTED).sum())
    reasons = trials["pruned"].dropna().str.split(":").str[0].value_counts()
    shown = front.drop(columns=["segments", "run_dir"]).dropna(axis=1, how="all")
    shown.insert(0, "#", range(1, len(shown) + 1))
    text = [
        f"# Horizon search: {info['scenario']} scenario",
        "",
        scan.header(),
        "",
        f"Study `{info['study_name']}`: {len(trials)} trials ({counts.get('complete', 0)} "
        f"complete, {counts.get('pruned', 0)} pruned before solving, {counts.get('fail', 0)} "
        f"failed of which {interrupted} interrupted and redone), {info['n_trials']} asked for. "
        f"Runs: solver `{info['solver']}`, initial guess `{info['guess']}`, {info['steps']} "
        f"closed-loop steps. Objectives: V* and {COMPUTE_LABEL[info['compute']]}; "
        "constraints: no failed solve, no sample inside an obstacle, target reached.",
        "",
        "## The front (front.csv, front.png)",
        "",
        to_markdown(shown),
        "",
        "## What it shows",
        "",
        *findings(trials, front, ref, info),
        "",
        "Reference rows: "
        + (
            f"the records of `{ref['source'].iloc[0]}` with the same solver, guess and loop "
            "length, their compute measure computed as the trials'."
            if len(ref)
            else "none with the same solver, guess and loop length."
        ),
        "",
        "Pruned before solving, by reason: "
        + (
            "; ".join(f"{n} {why}" for why, n in reasons.items()) + "." if len(reasons) else "none."
        ),
        "",
    ]
    (out / "search.md").write_text("\n".join(text))
    return {"front": front, "trials": trials, "reference": ref}


def search_refusal(scan, sweep_dir: Path) -> str | None:
    """Why the search may not replace a committed reference report, or ``None``: the whole
    preset (``-m experiment=<name>`` alone), every record verified, the study done (``n_trials``
    counted, none running) and every front design run with the global backend or refused."""
    if scan.excluded:
        d, why = scan.excluded[0]
        return f"{len(scan.excluded)} records excluded (first: {scan.rel(d)}: {why})"
    task = [str(t) for t in scan.meta.get("task") or []]
    if len(task) != 1 or not task[0].startswith("experiment="):
        return f"not a whole preset (overrides of the runs: {' '.join(task) or 'none'})"
    info = read_info(sweep_dir)
    study = load_study(sweep_dir, info)
    trials = study.get_trials(deepcopy=False)
    if st.counted(trials) < info["n_trials"] or any(t.state.name == "RUNNING" for t in trials):
        return f"search not finished: {st.counted(trials)} of {info['n_trials']} trials"
    missing = [t.number for t in st.front(study)
               if st.GLOBAL + t.user_attrs[st.KEY_ATTR] not in study.user_attrs]  # fmt: skip
    if missing:
        return f"front designs without their global run: trials {missing}"
    return None
