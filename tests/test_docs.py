"""The documentation site builds with --strict: every page in the nav, no broken link or anchor,
every API reference found (mkdocs.yml)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

MKDOCS = Path(sys.executable).with_name("mkdocs")


@pytest.mark.skipif(not MKDOCS.exists(), reason="mkdocs not installed (the [docs] extra)")
def test_the_site_builds_strictly(tmp_path):
    proc = subprocess.run(
        [str(MKDOCS), "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    assert ("run_closed_loop" in api and "PredictionModel" not in api) or "Backend" in api
    shutil.rmtree(tmp_path / "site")


def test_every_page_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text()
    pages = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert pages == {p for p in pages if f": {p}" in nav}, pages - {
        p for p in pages if f": {p}" in nav
    }
