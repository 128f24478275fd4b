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


def test_recordings_are_found_at_any_depth_but_not_in_hidden_directories(tmp_path):
    # make reproduce: <stamp>/local/<run>/run.rrd and <stamp>/global/<run>/run.rrd
    for rel in ("local/0_standard_n10_hold", "global/0_standard_n10_global", ".mgmpc/pool/x"):
        (tmp_path / rel).mkdir(parents=True)
        (tmp_path / rel / "run.rrd").write_bytes(b"")
    assert screenshot.recordings(tmp_path) == [
        tmp_path / "global/0_standard_n10_global/run.rrd",
        tmp_path / "local/0_standard_n10_hold/run.rrd",
    ]


def test_the_picture_is_taken_where_every_plan_reaches_past_the_circle(tmp_path):
    # proposed (coarse tail, 3.2 s) sees past the circle sooner than standard_n10 (2 s)
    sweep = tmp_path / "sweep"
    for row in ("standard_n10", "proposed"):
        run(make_cfg(f"controller={row}", "closed_loop.steps=20", "logging.rerun=false"),
            sweep / f"0_{row}")  # fmt: skip
    first = {
        row: screenshot.passing_step(sweep / f"0_{row}") for row in ("standard_n10", "proposed")
    }
    assert 0 < first["proposed"] < first["standard_n10"] < 20
    runs = [sweep / f"0_{row}" / "run.rrd" for row in first]
    assert screenshot.common_passing_step(runs) == first["standard_n10"]
    assert screenshot.passing_step(tmp_path) is None  # no record: no step
