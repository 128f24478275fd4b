"""``python -m mgmpc.report.bench [bench.json]``: reports/bench.md and reports/scaling_*.png from a
pytest-benchmark JSON file of the suite in ``benchmarks/`` (``make bench`` writes
``reports/bench/latest.json``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mgmpc.config import REPO
from mgmpc.report.bench.common import DEFAULT_JSON, load
from mgmpc.report.bench.render import render


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mgmpc.report.bench", description=__doc__)
    ap.add_argument("json", nargs="?", type=Path, default=DEFAULT_JSON)
    ap.add_argument("--out", type=Path, default=REPO / "reports")
    ap.add_argument(
        "--extra",
        type=Path,
        action="append",
        default=[],
        help="benchmarks of another run to add (each section names the run it comes from)",
    )
    args = ap.parse_args(argv)
    for path in (args.json, *args.extra):
        if not path.exists():
            print(
                f"mgmpc.report.bench: error: {path} not found (run `make bench`)",
                file=sys.stderr,
            )
            return 2
    data = load(args.json)
    for path in args.extra:
        for kind, entries in load(path).items():
            if kind != "meta":
                data[kind].update(entries)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        name = args.json.resolve().relative_to(REPO)
    except ValueError:
        name = args.json
    text = render(data, str(name), args.out)
    (args.out / "bench.md").write_text(text)
    print(f"wrote {args.out / 'bench.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
