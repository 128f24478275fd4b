"""Reading a sweep for its report: every record verified, every exclusion named.

A sweep directory is data (README, "Threat model"): its files are read as plain JSON and YAML
(:func:`mgmpc.files.read_yaml`), no interpolation is resolved, nothing is unpickled.
:func:`scan_sweep` finds every ``summary.json`` below the sweep directory and keeps a record
only if :func:`mgmpc.store.records.verify_record` finds it complete and whole (every file's size and
SHA-256 as written, V* the sum of the stage costs), of the sweep's code version (the version of
most records) and not a second record of one config. Everything else is listed with its reason
(:attr:`Scan.excluded`), logged as a warning and stated in the report's header.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from mgmpc.config import count_jobs
from mgmpc.files import read_yaml
from mgmpc.report.sweep.tables import ReportError
from mgmpc.store.records import CONFIG, SUMMARY, verify_record

log = logging.getLogger("mgmpc.report")


@dataclass
class Scan:
    """The verified records of a sweep and what was left out."""

    sweep_dir: Path
    records: list[tuple[Path, dict]] = field(default_factory=list)  # (run dir, summary)
    excluded: list[tuple[Path, str]] = field(default_factory=list)  # (run dir, why)
    found: int = 0
    code_version: str | None = None
    meta: dict = field(default_factory=dict)  # multirun.yaml: expected jobs, task overrides

    def count(self, status: str) -> int:
        return sum(s.get("status", "ok") == status for _, s in self.records)

    @property
    def expected(self) -> int | None:
        return self.meta.get("expected")

    def header(self) -> str:
        """One paragraph: runs found, used, rejected, failed, excluded and why."""
        ok, rejected, failed = self.count("ok"), self.count("rejected"), self.count("failed")
        of = f" of the {self.expected} runs the sweep defines" if self.expected else ""
        text = (
            f"**Runs:** {self.found} records found below `{self.sweep_dir}`, "
            f"**{ok} used**{of}"
            + (f", {rejected} rejected Monte-Carlo draws (counted)" if rejected else "")
            + (
                f", {failed} failed (every solve failed or the cost is not finite; not in the "
                "tables)"
                if failed
                else ""
            )
            + f", **{len(self.excluded)} excluded**"
        )
        if self.excluded:
            reasons = Counter(_kind(why) for _, why in self.excluded)
            text += " (" + ", ".join(f"{n} {k}" for k, n in reasons.most_common()) + "): "
            text += "; ".join(f"`{self.rel(d)}`: {why}" for d, why in self.excluded[:10])
            if len(self.excluded) > 10:
                text += f"; … {len(self.excluded) - 10} more in report.json"
        if self.code_version:
            text += f". Code version `{self.code_version}`."
        return text

    def rel(self, run_dir: Path) -> str:
        try:
            return str(run_dir.relative_to(self.sweep_dir))
        except ValueError:
            return str(run_dir)

    def as_json(self) -> dict:
        return {
            "sweep": str(self.sweep_dir),
            "found": self.found,
            "used": self.count("ok"),
            "rejected": self.count("rejected"),
            "failed": self.count("failed"),
            "expected": self.expected,
            "code_version": self.code_version,
            "excluded": [{"run": self.rel(d), "reason": why} for d, why in self.excluded],
        }


def _kind(why: str) -> str:
    """The class of an exclusion reason, for the header's tally."""
    for key, kind in (
        ("incomplete", "incomplete"),
        ("other code version", "other code version"),
        ("duplicate", "duplicate"),
        ("older mgmpc", "without checksums"),
    ):
        if key in why:
            return kind
    return "failed verification"


def run_config(run_dir: Path) -> dict:
    """A run's resolved config as plain data: the record's ``config.yaml``, else Hydra's
    ``.hydra/config.yaml`` read without resolving anything (interpolations stay text)."""
    for path in (run_dir / CONFIG, run_dir / ".hydra" / "config.yaml"):
        if path.is_file():
            try:
                data = read_yaml(path)
            except (OSError, yaml.YAMLError) as exc:
                log.warning("%s: unreadable config (%s)", path, str(exc).splitlines()[0])
                return {}
            return data if isinstance(data, dict) else {}
    return {}


def run_overrides(run_dir: Path, summary: dict) -> list[str]:
    """The job's overrides: from its summary, else Hydra's ``.hydra/overrides.yaml``."""
    if isinstance(summary.get("overrides"), list):
        return [str(o) for o in summary["overrides"]]
    path = run_dir / ".hydra" / "overrides.yaml"
    try:
        data = read_yaml(path) if path.is_file() else []
    except (OSError, yaml.YAMLError):
        return []
    return [str(o) for o in data] if isinstance(data, list) else []


def sweep_meta_data(sweep_dir: Path) -> dict:
    """The plain ``hydra`` node of ``<sweep>/multirun.yaml`` (``{}`` if absent or unreadable)."""
    path = Path(sweep_dir) / "multirun.yaml"
    try:
        data = read_yaml(path) if path.is_file() else {}
    except (OSError, yaml.YAMLError) as exc:
        log.warning("%s: unreadable (%s)", path, str(exc).splitlines()[0])
        return {}
    hydra = data.get("hydra") if isinstance(data, dict) else None
    return hydra if isinstance(hydra, dict) else {}


def scan_sweep(sweep_dir: Path) -> Scan:
    """Verify every record below ``sweep_dir`` (see the module docstring).

    Raises
    ------
    ReportError
        If ``sweep_dir`` is no directory or holds no usable record.
    """
    sweep_dir = Path(sweep_dir)
    if sweep_dir.exists() and not sweep_dir.is_dir():
        raise ReportError(f"{sweep_dir}: not a directory (give the sweep's directory)")
    if not sweep_dir.is_dir():
        raise ReportError(f"{sweep_dir}: sweep directory does not exist")
    scan = Scan(sweep_dir=sweep_dir)
    scan.meta = _parts_meta(sweep_dir, count_jobs)
    verified = []
    for path in sorted(sweep_dir.rglob(SUMMARY), key=_job_order):
        scan.found += 1
        data, why = verify_record(path.parent)
        if data is None:
            scan.excluded.append((path.parent, why))
        else:
            verified.append((path.parent, data))
    versions = Counter(str(s.get("code_version")) for _, s in verified)
    if versions:
        top = max(versions.values())
        newest = max(
            (s.get("provenance", {}).get("timestamp", ""), str(s.get("code_version")))
            for _, s in verified
            if versions[str(s.get("code_version"))] == top
        )
        scan.code_version = newest[1]
    seen: dict[str, Path] = {}
    for run_dir, s in verified:
        if str(s.get("code_version")) != scan.code_version:
            scan.excluded.append((run_dir, f"other code version {s.get('code_version')}"))
        elif s.get("config_hash") in seen:
            scan.excluded.append(
                (run_dir, f"duplicate of {scan.rel(seen[s['config_hash']])} (same config)")
            )
        else:
            seen[s.get("config_hash")] = run_dir
            scan.records.append((run_dir, s))
    for run_dir, why in scan.excluded:
        log.warning("excluded %s: %s", run_dir, why)
    if not scan.count("ok") and not scan.count("rejected"):
        raise ReportError(
            f"{sweep_dir}: holds no complete run ({scan.found} {SUMMARY} found, "
            f"{len(scan.excluded)} excluded)"
        )
    return scan


def _parts_meta(sweep_dir: Path, count_jobs) -> dict:
    """Task overrides and expected jobs of the sweep: from its ``multirun.yaml``, or, for a
    directory that holds several sweeps (``make reproduce``: the local Table I rows and the
    global ones), summed over the sweeps one level below (``parts``: each one's task)."""

    def one(d: Path) -> dict | None:
        hydra = sweep_meta_data(d)
        if not hydra:
            return None
        task = list((hydra.get("overrides") or {}).get("task") or [])
        sweeper = hydra.get("sweeper") or {}
        if "n_trials" in sweeper:  # a search (mgmpc.search): its runs are not known beforehand
            return {"task": task, "expected": None}
        return {"task": task, "expected": count_jobs(sweeper.get("params") or {}, task)}

    meta = one(sweep_dir)
    if meta is not None:
        return meta
    parts = [m for d in sorted(p for p in sweep_dir.iterdir() if p.is_dir()) if (m := one(d))]
    if not parts:
        return {"task": [], "expected": None}
    expected = [m["expected"] for m in parts]
    return {
        "task": [t for m in parts for t in m["task"]],
        "expected": None if None in expected else sum(expected),
        "parts": [m["task"] for m in parts],
    }


def _job_order(path: Path) -> tuple:
    """Run directories by job number (``<n>_...``), then by path."""
    head = path.parent.name.split("_", 1)[0]
    return (int(head) if head.isdigit() else 1 << 62, str(path))
