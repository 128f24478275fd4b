"""Mutation testing of mgmpc's core with mutmut, and its survivors report.

``make mutation`` (or ``python tools/mutation.py run [MODULE ...]``) runs mutmut (pinned in the
``dev`` extra; configured in ``[tool.mutmut]`` of pyproject.toml) over each core module in turn.
mutmut copies the code into ``mutants/``, runs the test selection once to learn which tests call
which function, and then runs, for every mutant, only the tests that call the mutated function
(forked from the warm process, stopping at the first failure). The outcome of every module is
saved in ``reports/mutation/<module>.json``; ``reports/mutation.md`` is rendered from those files,
from ``tools/mutation_notes.yaml`` (equivalent mutants with their arguments, and the tests that
could not fail) and from the figures measured before the tests were improved
(``reports/mutation/before/``, ``run --label before``).

An equivalent mutant is recorded with the line mutmut writes for it: a record whose line no
longer matches the mutant of that name (the function changed and mutmut renumbered its mutants)
is reported as stale, not silently counted.
"""

from __future__ import annotations

import argparse
import ast
import datetime as dt
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "reports" / "mutation"
REPORT = ROOT / "reports" / "mutation.md"
NOTES = ROOT / "tools" / "mutation_notes.yaml"
# The core, in the order of the data flow (config -> horizon -> OCP -> loop -> records -> report),
# each with its own test file: a mutant runs the tests of that file that call the mutated function
# (tests/conftest.py deselects the others, through MGMPC_MUTATION_TESTS). Every module is called by
# most tests (every test builds an OCP); running all of those for every mutant that survives took
# ~2 min a mutant on the shared 2-core machine.
MODULE_TESTS = {
    "problem/models": ("test_models.py", "test_own_system.py"),  # the model classes: own systems
    "problem/projection": ("test_projection.py", "test_own_system.py"),
    "mpc/horizon": ("test_horizon.py",),
    "mpc/ocp": ("test_ocp.py",),
    "mpc/guess": ("test_guess.py",),
    "closed_loop/loop": ("test_loop.py",),
    "closed_loop/certificate": ("test_certificate.py",),
    "closed_loop/metrics": ("test_metrics.py", "test_summary.py"),
    "closed_loop/summary": ("test_summary.py", "test_loop.py"),  # the frames, summarize
    "store/records": ("test_summary.py", "test_records.py"),
    "store/resume": ("test_records.py", "test_resume.py"),
    # the tables are caught by the report's end-to-end tests too (Table I, LaTeX, flags)
    "report/sweep/tables": ("test_tables.py", "test_cli_report.py"),
}
MODULES = tuple(MODULE_TESTS)
STATUS = {1: "killed", 3: "killed", 0: "survived", 33: "no tests", 5: "no tests", None: "not run"}
STATUS.update({c: "timeout" for c in (24, -24, 36, 152, 255)})


def module_path(module: str) -> Path:
    return Path("mgmpc") / f"{module}.py"


def result_path(module: str, label: str) -> Path:
    base = OUT / "before" if label == "before" else OUT
    return base / f"{module.replace('/', '_')}.json"


def mutant_glob(module: str) -> str:
    return f"mgmpc.{module.replace('/', '.')}.*"


def load_notes() -> dict:
    return yaml.safe_load(NOTES.read_text()) or {}


def changed_line(module: str, name: str, diff: str) -> tuple[int | None, str, str]:
    """Line in the original file, original text and mutated text of mutant ``name`` (mutmut's
    diff is relative to the function; a removed argument shows as ``removed: ...``)."""
    from mutmut.utils.format_utils import orig_function_and_class_names_from_key

    func, cls = orig_function_and_class_names_from_key(name)
    tree = ast.parse((ROOT / module_path(module)).read_text())
    scope = tree.body
    if cls is not None:
        scope = next(n.body for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls)
    node = next(
        n for n in scope if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.name == func
    )
    first = node.decorator_list[0].lineno if node.decorator_list else node.lineno
    pos, removed, added = 1, [], []
    for line in diff.splitlines()[2:]:  # after the ---/+++ header
        hunk = re.match(r"@@ -(\d+)", line)
        if hunk:
            pos = int(hunk.group(1))
        elif line.startswith("+"):
            added.append(line[1:].strip())
        else:
            if line.startswith("-"):
                removed.append((pos, line[1:].strip()))
            pos += 1
    for text in list(added):  # lines only re-indented (a removed argument moves the ")")
        match = next((r for r in removed if r[1] == text), None)
        if match is not None:
            removed.remove(match)
            added.remove(text)
    line = first + removed[0][0] - 1 if removed else None
    original = " ".join(text for _, text in removed)
    return line, original, " ".join(added) if added else f"removed: {original}"


def collect(module: str, wall_s: float, testing_s: float | None) -> dict:
    """Outcome of every mutant of ``module`` from mutmut's files in ``mutants/`` (equivalence is
    applied when rendering, from the notes)."""
    from mutmut.mutation.data import SourceFileMutationData
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    path = module_path(module)
    data = SourceFileMutationData(path=path)
    data.load()
    mutants = []
    for name, code in sorted(data.exit_code_by_key.items(), key=lambda kv: _natural(kv[0])):
        entry = {"name": name, "status": STATUS.get(code, "suspicious")}
        if entry["status"] != "killed":
            diff = get_diff_for_mutant(name, path=path)
            entry["line"], entry["original"], entry["mutated"] = changed_line(module, name, diff)
            entry["diff"] = diff
        mutants.append(entry)
    return {
        "module": module,
        "file": str(path),
        "tests": list(MODULE_TESTS[module]),
        "mutmut": _version("mutmut"),
        "commit": _git("rev-parse", "--short", "HEAD"),
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "loadavg_end": [round(v, 1) for v in os.getloadavg()],
        "wall_s": round(wall_s, 1),
        "testing_s": None if testing_s is None else round(testing_s, 1),
        "mutants": len(mutants),
        "killed": sum(m["status"] == "killed" for m in mutants),
        "not_killed": [m for m in mutants if m["status"] != "killed"],
    }


_STATUSES = (
    "killed", "survived", "equivalent", "stale", "no tests", "timeout", "suspicious", "not run",
)  # fmt: skip


def judged(result: dict, notes: dict) -> dict:
    """``result`` with the equivalence notes applied: every survivor recorded as equivalent (with
    the same mutated line) counts as ``equivalent``, one recorded for another line as ``stale``;
    and the counts per status and the score."""
    out = {**result, "not_killed": []}
    for m in result["not_killed"]:
        note = notes.get(m["name"]) if m["status"] == "survived" else None
        if note is not None:
            m = {**m, "status": "equivalent" if note["line"] == m["mutated"] else "stale"}
            m["why"] = note["why"]
        out["not_killed"].append(m)
    for status in _STATUSES[1:]:
        out[status] = sum(m["status"] == status for m in out["not_killed"])
    out["score_pct"] = score(out)
    return out


def score(c: dict) -> float | None:
    """Killed share of the mutants run that are not equivalent (timeouts count as killed)."""
    real = c["mutants"] - c.get("equivalent", 0) - c.get("not run", 0)
    return None if real == 0 else round(100.0 * (c["killed"] + c.get("timeout", 0)) / real, 1)


def _natural(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def _version(pkg: str) -> str:
    from importlib import metadata

    return metadata.version(pkg)


def _git(*args: str) -> str:
    out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=False)
    return out.stdout.strip()


def _exit_codes(module: str) -> dict:
    """mutmut's outcome of every mutant of ``module`` that it generated (None: not run)."""
    from mutmut.mutation.data import SourceFileMutationData

    data = SourceFileMutationData(path=module_path(module))
    data.load()
    return data.exit_code_by_key


def _unrun(module: str) -> list[str]:
    """Mutants of ``module`` without an outcome (those of a function changed since the last run:
    mutmut resets them when it generates the mutants again, at the start of a run)."""
    return [n for n, c in _exit_codes(module).items() if c is None]


def _mutmut(module: str, targets: list[str], children: int, log: Path) -> str:
    """``mutmut run`` over ``targets`` with the tests of ``module``'s files; its output."""
    env = {**os.environ, "MGMPC_MUTATION_TESTS": ",".join(MODULE_TESTS[module])}
    with open(log, "a") as fh:
        proc = subprocess.run(
            [sys.executable, "-m", "mutmut", "run", "--max-children", str(children), *targets],
            cwd=ROOT,
            env=env,
            stdout=fh,
            stderr=subprocess.STDOUT,
            check=False,
        )
    text = log.read_text(errors="replace")
    if proc.returncode != 0:
        tail = text.replace("\r", "\n").strip().splitlines()[-15:]
        sys.exit(f"mutation: mutmut failed on {module}:\n" + "\n".join(tail))
    return text


def run(modules: list[str], label: str, children: int, again: bool = False) -> None:
    """mutmut over every mutant of each module, or with ``again`` over those its saved result
    did not count as killed and the notes do not argue equivalent (after tests were added: a
    killed mutant stays killed), keeping the full run's time and adding the rerun's
    (``again_s``); without a saved result (a full run stopped part-way), over every mutant that
    mutmut has not seen killed."""
    OUT.mkdir(parents=True, exist_ok=True)
    for module in modules:
        log = ROOT / "mutants" / f"{module.replace('/', '_')}{'.again' if again else ''}.log"
        log.parent.mkdir(exist_ok=True)
        print(f"mutation: {module} (mutmut log: {log.relative_to(ROOT)})", flush=True)
        targets = [mutant_glob(module)]
        if again and not result_path(module, label).exists():  # a full run that was stopped
            old = {"wall_s": 0.0, "testing_s": None}
            targets = [n for n, c in _exit_codes(module).items() if STATUS.get(c) != "killed"]
        elif again:
            old = json.loads(result_path(module, label).read_text())
            equivalent = load_notes().get("equivalent") or {}
            targets = [  # the survivors not argued equivalent (for the same mutated line)
                m["name"]
                for m in old["not_killed"]
                if equivalent.get(m["name"], {}).get("line") != m["mutated"]
            ]
            if not targets:  # still run mutmut: its mutants of functions changed since
                targets = [m["name"] for m in old["not_killed"]] or [mutant_glob(module)]
        log.write_text("")
        t0 = time.perf_counter()
        text = _mutmut(module, targets, children, log)
        if again and _unrun(module):  # functions changed since: their mutants anew
            text = _mutmut(module, _unrun(module), children, log)
        wall = time.perf_counter() - t0
        rate = re.findall(r"([\d.]+) mutations/second", text)
        tried = re.findall(r"(\d+)/(\d+) ", text.replace("\r", "\n"))
        testing = (
            int(tried[-1][0]) / float(rate[-1]) if rate and tried and float(rate[-1]) else None
        )
        if again:
            result = {**collect(module, old["wall_s"], old["testing_s"]), "again_s": round(wall, 1)}
            result["again_s"] += old.get("again_s", 0.0)
        else:
            result = collect(module, wall, testing)
        path = result_path(module, label)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=1) + "\n")
        result = judged(result, load_notes().get("equivalent") or {})
        print(
            f"mutation: {module}: {result['mutants']} mutants, {result['killed']} killed, "
            f"{result['survived']} survived, {result['equivalent']} equivalent, "
            f"score {result['score_pct']} %, {wall:.0f} s",
            flush=True,
        )
    render()


def _load(label: str) -> dict[str, dict]:
    notes = load_notes().get("equivalent") or {} if label == "after" else {}
    out = {}
    for module in MODULES:
        path = result_path(module, label)
        if path.exists():
            out[module] = judged(json.loads(path.read_text()), notes)
    return out


def recollect(modules: list[str], label: str) -> None:
    """Rewrite the saved results of ``modules`` from ``mutants/`` as it is (after a change to this
    tool), keeping the run's times and conditions."""
    for module in modules:
        path = result_path(module, label)
        old = json.loads(path.read_text())
        new = collect(module, old["wall_s"], old["testing_s"])
        keep = ("commit", "date", "loadavg_end", "tests", "mutmut", "cpus")
        path.write_text(json.dumps({**new, **{k: old[k] for k in keep}}, indent=1) + "\n")
    render()


def render() -> None:
    """reports/mutation.md from the saved results and the notes."""
    notes = load_notes()
    before, after = _load("before"), _load("after")
    lines = ["# Mutation testing of the core", "", notes.get("intro", "").strip(), ""]
    lines += ["## Tests that could not fail", "", notes.get("removed_intro", "").strip(), ""]
    lines += ["| test | why it could not fail | now |", "|:--|:--|:--|"]
    for t in notes.get("removed_tests") or []:
        lines.append(f"| `{t['test']}` | {t['why']} | {t['now']} |")
    lines += ["", "## Score per module", "", notes.get("score_intro", "").strip(), ""]
    lines += [
        "| module | mutants | killed | survived | equivalent | no tests | timeout | not run "
        "| score % | killed % | run s | again s |",
        "|:--|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for label, results in (("before", before), ("after", after)):
        rows = [(module, results[module]) for module in MODULES if module in results]
        if len(rows) > 1:
            total = {s: sum(r[s] for _, r in rows) for s in (*_STATUSES, "mutants")}
            total["score_pct"] = score(total)
            for key in ("wall_s", "again_s"):
                total[key] = sum(r.get(key, 0.0) for _, r in rows)
            rows.append(("**all**", total))
        for module, r in rows:
            raw = round(100.0 * r["killed"] / r["mutants"], 1) if r["mutants"] else None
            lines.append(
                f"| {module} ({label}) | {r['mutants']} | {r['killed']} | {r['survived']} | "
                f"{r['equivalent']} | {r['no tests']} | {r['timeout']} | {r['not run']} | "
                f"{r['score_pct']} | "
                f"{raw} | {r['wall_s']:.0f} | {r.get('again_s', 0.0):.0f} |"
            )
    conditions = sorted({(r["commit"], r["date"][:10], r["mutmut"]) for r in after.values()})
    if conditions:
        loads = [r["loadavg_end"][0] for r in after.values()]
        lines += [
            "",
            f"After: commit(s) {', '.join(c[0] for c in conditions)}, mutmut "
            f"{conditions[0][2]}, {after[next(iter(after))]['cpus']} cores, load average "
            f"{min(loads)}-{max(loads)} at the end of the module runs (the machine was shared).",
        ]
    lines += ["", "## Equivalent mutants", "", notes.get("equivalent_intro", "").strip(), ""]
    lines += ["| mutant | file:line | mutated to | why it is equivalent |", "|:--|:--|:--|:--|"]
    for r in after.values():
        for m in r["not_killed"]:
            if m["status"] == "equivalent":
                lines.append(_row(r, m, m["why"]))
    lines += ["", "## Survivors not shown equivalent", ""]
    rest = [(r, m) for r in after.values() for m in r["not_killed"] if m["status"] != "equivalent"]
    if not rest:
        lines.append("None.")
    else:
        lines += ["| mutant | file:line | mutated to | status |", "|:--|:--|:--|:--|"]
        for r, m in rest:
            why = m["status"] + (
                f": recorded as equivalent for another line ({m['why']})"
                if m["status"] == "stale"
                else ""
            )
            lines.append(_row(r, m, why))
    lines += ["", "## What mutmut does not mutate", "", notes.get("not_mutated", "").strip(), ""]
    REPORT.write_text("\n".join(lines).rstrip() + "\n")
    print(f"mutation: wrote {REPORT.relative_to(ROOT)}")


def _row(r: dict, m: dict, why: str) -> str:
    short = m["name"].removeprefix("mgmpc.")
    code = m["mutated"].replace("|", "\\|")
    return f"| `{short}` | {r['file']}:{m['line']} | `{code}` | {why} |"


def survivors(modules: list[str]) -> None:
    """Print the diff of every mutant of ``modules`` that is neither killed nor equivalent."""
    results = _load("after")
    for module in modules:
        for m in results.get(module, {}).get("not_killed", []):
            if m["status"] != "equivalent":
                print(f"# {m['name']} ({m['status']}) {module_path(module)}:{m['line']}")
                print(m["diff"], end="\n\n")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="tools/mutation.py", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    p_run = sub.add_parser("run", help="run mutmut over modules (all by default), then render")
    p_run.add_argument("modules", nargs="*", metavar="MODULE", help=", ".join(MODULES))
    p_run.add_argument("--label", choices=("after", "before"), default="after")
    p_run.add_argument("--children", type=int, default=os.cpu_count() or 2)
    p_run.add_argument(
        "--again", action="store_true", help="rerun only the mutants not killed in the saved result"
    )
    sub.add_parser("report", help="render reports/mutation.md from the saved results")
    p_col = sub.add_parser("collect", help="rewrite saved results from mutants/ (no run)")
    p_col.add_argument("modules", nargs="*", metavar="MODULE")
    p_col.add_argument("--label", choices=("after", "before"), default="after")
    p_surv = sub.add_parser("survivors", help="diffs of the survivors not shown equivalent")
    p_surv.add_argument("modules", nargs="*", metavar="MODULE")
    args = parser.parse_args(argv)
    os.chdir(ROOT)  # mutmut reads pyproject.toml and mutants/ from the working directory
    unknown = sorted(set(getattr(args, "modules", [])) - set(MODULES))
    if unknown:
        parser.error(f"unknown module(s) {unknown}; the core is {', '.join(MODULES)}")
    if args.cmd == "run":
        run(list(args.modules) or list(MODULES), args.label, args.children, args.again)
    elif args.cmd == "report":
        render()
    elif args.cmd == "collect":
        recollect(list(args.modules) or list(MODULES), args.label)
    else:
        survivors(list(args.modules) or list(MODULES))


if __name__ == "__main__":
    main()
