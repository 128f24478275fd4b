"""make screenshot: one-line errors before any work, and (slow, with chromium) a real picture."""

from __future__ import annotations

import shutil
import struct

import pytest
from conftest import make_cfg

from mgmpc.pipeline import run
from mgmpc.report import screenshot


def test_a_sweep_without_recordings_is_one_line(tmp_path, capsys):
    (tmp_path / "0_run").mkdir()
    assert screenshot.main([str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no run.rrd" in err
    assert not (tmp_path / "x.png").exists()


def test_missing_chromium_is_one_line(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(screenshot.ScreenshotError, match="chromium not found"):
        screenshot.Browser(tmp_path)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium not installed")
def test_screenshot_of_a_run(tmp_path):
    run_dir = tmp_path / "sweep" / "0_proposed"
    run(make_cfg("controller=proposed", "closed_loop.steps=8", "logging.rerun=true"), run_dir)
    out = tmp_path / "rerun.png"
    assert screenshot.main([str(tmp_path / "sweep"), "--out", str(out)]) == 0
    head = out.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", head[16:24]) == screenshot.WINDOW
    assert out.stat().st_size > 50_000  # a drawn viewer, not a blank or loading page
