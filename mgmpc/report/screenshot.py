"""``python -m mgmpc.report.screenshot [SWEEP_DIR] [--out PNG]``: the Rerun view of a sweep.

Merges every ``run.rrd`` below the sweep (``make reproduce``: ``<stamp>/local/`` and
``<stamp>/global/``), serves Rerun's web viewer (``rerun --serve-web``) and the merged recording
over HTTP on free local ports, opens the viewer in headless Chromium (its software rasterizer,
no GPU or display needed) through the DevTools protocol on a pipe and waits until the recording
is loaded and the picture stops changing. Then, as a reader would: it pauses the viewer and
types the step at which every run's plan reaches past the side obstacle into its time field
(the predictions, CI sets and applied input in view), widens the left panel so the recordings'
names read whole, and saves a screenshot (``make screenshot`` writes ``reports/rerun.png``).
The viewer shows one of the merged recordings, not always the same. Needs ``chromium``
(Debian: apt install chromium); without it, it stops with one line saying so.
"""

from __future__ import annotations

import argparse
import base64
import functools
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import quote

import pandas as pd

from mgmpc.config import REPO
from mgmpc.files import read_yaml
from mgmpc.store.records import CONFIG, PREDICTIONS

ROOT = REPO
RERUN = Path(sys.executable).parent / "rerun"
WINDOW = (1600, 1000)
CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    # the viewer ingests data and repaints on animation frames: never throttle them
    "--disable-renderer-backgrounding",
    "--disable-background-timer-throttling",
    "--disable-backgrounding-occluded-windows",
]


class ScreenshotError(RuntimeError):
    """The screenshot cannot be taken; the message is one line."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def recordings(sweep_dir: Path) -> list[Path]:
    """Every run's ``run.rrd`` at any depth below ``sweep_dir`` (``make reproduce`` writes
    ``<stamp>/local/<run>/`` and ``<stamp>/global/<run>/``), none in a hidden directory
    (``.mgmpc/``: records waiting for their job), in order of their paths."""
    root = Path(sweep_dir)
    found = [root / "run.rrd"] if (root / "run.rrd").is_file() else []
    found += [
        p for p in root.rglob("*/run.rrd")
        if not any(part.startswith(".") for part in p.relative_to(root).parts)
    ]  # fmt: skip
    return sorted(found)


def merge_files(runs: list[Path], out: Path) -> None:
    """Merge the recordings ``runs`` into ``out`` (``rerun rrd merge``)."""
    proc = subprocess.run(
        [str(RERUN), "rrd", "merge", "-o", str(out), *map(str, runs)],
        capture_output=True,
        text=True,
        env={**os.environ, "RUST_LOG": "warn"},
        check=False,
    )
    if proc.returncode != 0:
        raise ScreenshotError(f"rerun rrd merge failed: {proc.stderr.strip().splitlines()[-1]}")


class _Files(SimpleHTTPRequestHandler):
    """Serves the recording to the viewer (another port: needs CORS); notes when it was sent."""

    sent = threading.Event()

    def end_headers(self) -> None:
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def do_GET(self) -> None:
        super().do_GET()
        if self.path.endswith(".rrd"):
            type(self).sent.set()

    def log_message(self, *args) -> None:
        pass


class Browser:
    """Headless Chromium driven through the DevTools protocol on a pipe (fds 3 and 4)."""

    def __init__(self, profile: Path) -> None:
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if exe is None:
            raise ScreenshotError("chromium not found (Debian: apt install chromium)")
        to_r, self._to = os.pipe()
        self._from, from_w = os.pipe()

        def fds() -> None:
            os.dup2(to_r, 3)
            os.dup2(from_w, 4)

        w, h = WINDOW
        self.proc = subprocess.Popen(
            [
                exe,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={w},{h}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            pass_fds=(3, 4),
            preexec_fn=fds,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_r)
        os.close(from_w)
        self._buf, self._id, self.session = b"", 0, None

    def send(self, method: str, **params):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if self.session and not method.startswith(("Target.", "Browser.")):
            msg["sessionId"] = self.session
        os.write(self._to, json.dumps(msg).encode() + b"\0")
        while True:
            while b"\0" not in self._buf:
                chunk = os.read(self._from, 1 << 20)
                if not chunk:
                    raise ScreenshotError("chromium exited")
                self._buf += chunk
            raw, self._buf = self._buf.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise ScreenshotError(f"chromium: {method}: {reply['error'].get('message')}")
                return reply["result"]

    def open(self, url: str) -> None:
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.send("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        w, h = WINDOW
        self.send("Emulation.setDeviceMetricsOverride", width=w, height=h, deviceScaleFactor=1,
                  mobile=False)  # fmt: skip
        self.send("Emulation.setFocusEmulationEnabled", enabled=True)
        self.send("Page.enable")
        self.send("Page.bringToFront")
        self.send("Page.navigate", url=url)

    def png(self) -> bytes:
        return base64.b64decode(self.send("Page.captureScreenshot", format="png")["data"])

    def click(self, x: float, y: float) -> None:
        """A left click: the pointer there first, then a short press."""
        self.move(x, y)
        for kind in ("mousePressed", "mouseReleased"):
            self.send("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left",
                      clickCount=1)  # fmt: skip
            time.sleep(0.05)
        time.sleep(1.0)

    def key(self, key: str, code: str, keycode: int, modifiers: int = 0) -> None:
        for kind in ("keyDown", "keyUp"):
            self.send("Input.dispatchKeyEvent", type=kind, key=key, code=code,
                      windowsVirtualKeyCode=keycode, modifiers=modifiers)  # fmt: skip
            time.sleep(0.1)

    def type_text(self, text: str) -> None:
        self.send("Input.insertText", text=text)
        time.sleep(0.3)

    def move(self, x: float, y: float) -> None:
        self.send("Input.dispatchMouseEvent", type="mouseMoved", x=x, y=y)
        time.sleep(0.5)

    def drag(self, start: tuple[float, float], end: tuple[float, float], steps: int = 8) -> None:
        """Press at ``start``, move to ``end`` in ``steps``, release there."""
        self.send("Input.dispatchMouseEvent", type="mouseMoved", x=start[0], y=start[1])
        time.sleep(0.5)
        self.send("Input.dispatchMouseEvent", type="mousePressed", x=start[0], y=start[1],
                  button="left", clickCount=1)  # fmt: skip
        for i in range(1, steps + 1):
            x = start[0] + (end[0] - start[0]) * i / steps
            y = start[1] + (end[1] - start[1]) * i / steps
            self.send("Input.dispatchMouseEvent", type="mouseMoved", x=x, y=y, button="left",
                      buttons=1)  # fmt: skip
            time.sleep(0.2)
        self.send("Input.dispatchMouseEvent", type="mouseReleased", x=end[0], y=end[1],
                  button="left", clickCount=1)  # fmt: skip
        time.sleep(0.5)

    def resize(self, width: int, height: int) -> None:
        self.send("Emulation.setDeviceMetricsOverride", width=width, height=height,
                  deviceScaleFactor=1, mobile=False)  # fmt: skip

    def close(self) -> None:
        try:
            self.send("Browser.close")
            self.proc.wait(10)
        except (ScreenshotError, OSError, subprocess.TimeoutExpired):
            self.proc.kill()


def screenshot(
    rrds: list[Path],
    out: Path,
    timeout: float = 600.0,
    settle: float = 6.0,
    step: int | None = None,
) -> Path:
    """Serve ``rrds`` with Rerun's web viewer and save what headless Chromium shows to ``out``.

    Parameters
    ----------
    rrds : list of Path
        Recordings in one directory (runs, or merged sweeps); the viewer shows the first loaded,
        the first given.
    out : Path
        The PNG to write.
    timeout : float
        Seconds to wait for the viewer to load and the picture to settle (a 28-run sweep took
        five minutes with the software rasterizer on the shared 2-core machine).
    settle : float
        Seconds between two captures that must be identical before the picture is taken.
    step : int, optional
        The closed-loop step to show (:func:`set_time`), instead of the last, where the viewer
        opens.
    """
    web, grpc, files = free_port(), free_port(), free_port()
    viewer = subprocess.Popen(
        [str(RERUN), "--serve-web", "--web-viewer-port", str(web), "--port", str(grpc)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    url = f"http://127.0.0.1:{web}/?" + "&".join(
        "url=" + quote(f"http://127.0.0.1:{files}/{rrd.name}", safe="") for rrd in rrds
    )
    with tempfile.TemporaryDirectory(prefix="mgmpc-chromium-") as profile:
        browser = Browser(Path(profile))  # before the server thread: it forks
        _Files.sent.clear()
        server = ThreadingHTTPServer(
            ("127.0.0.1", files), functools.partial(_Files, directory=str(rrds[0].parent))
        )
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            _wait_for_port(web, timeout)
            browser.open(url)
            deadline = time.monotonic() + timeout
            if not _Files.sent.wait(timeout):
                raise ScreenshotError("the viewer never fetched the recording")
            shot = _settled(browser, deadline, settle, timeout)
            if step is not None:
                set_time(browser, step)
            browser.drag(*SIDE_PANEL_EDGE)  # wide enough for the recordings' names
            browser.move(*PARKED)  # no hover line, no tooltip
            shot = _settled(browser, time.monotonic() + timeout, settle, timeout)
        finally:
            browser.close()
            server.shutdown()
            server.server_close()
            viewer.terminate()
            viewer.wait(10)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(shot)
    return out


# Where Rerun 0.41's web viewer puts, in a WINDOW-sized page, the play/pause button and the
# field of the current time (read off screenshots of it)
PLAY_BUTTON = (25.0, 864.0)
TIME_FIELD = (461.0, 864.0)
# The right edge of the left panel (sources, blueprint) where it opens, and where it is dragged
SIDE_PANEL_EDGE = ((198.0, 500.0), (330.0, 500.0))
PARKED = (1200.0, 15.0)  # the pointer at the end: over the empty top bar


def set_time(browser: Browser, step: int) -> None:
    """Pause the viewer (it opens following the last step) and type ``step`` into its time
    field (a click or a drag on the timeline only paused it in headless Chromium)."""
    browser.click(*PLAY_BUTTON)
    browser.click(*TIME_FIELD)
    browser.key("a", "KeyA", 65, modifiers=2)  # Ctrl+A: the field's text, replaced
    browser.type_text(str(step))
    browser.key("Enter", "Enter", 13)
    time.sleep(1.0)


def _settled(browser: Browser, deadline: float, settle: float, timeout: float) -> bytes:
    """A capture identical to the one ``settle`` seconds before it."""
    last = b""
    while time.monotonic() < deadline:
        time.sleep(settle)
        shot = browser.png()
        if shot == last:
            return shot
        last = shot
    raise ScreenshotError(f"the view kept changing for {timeout:.0f} s")


def passing_step(run_dir: Path) -> int | None:
    """The first step of a run whose plan reaches past the side obstacle while the robot is
    still before it (its predictions, CI sets and applied input all in view then), or ``None``
    (no such step, or not the files to tell)."""
    try:
        config = read_yaml(run_dir / CONFIG)
        scenario = config["scenario"]
        ob = scenario["obstacles"][scenario.get("side_obstacle", 0)]
        plans = pd.read_parquet(run_dir / PREDICTIONS, columns=["step", "segment", "node", "p_x"])
    except (OSError, KeyError, IndexError, TypeError, ValueError):
        return None
    reach = plans.groupby("step")["p_x"].max()
    here = plans[(plans["segment"] == 0) & (plans["node"] == 0)].set_index("step")["p_x"]
    passing = reach.index[(reach >= ob["x"] + ob["a"]) & (here.reindex(reach.index) < ob["x"])]
    return int(passing[0]) if len(passing) else None


def _wait_for_port(port: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise ScreenshotError(f"the Rerun web viewer did not start on port {port}")


def latest_sweep(root: Path = ROOT / "runs" / "table1") -> Path:
    sweeps = sorted((p for p in root.glob("*/") if p.is_dir()), key=lambda p: p.stat().st_mtime)
    if not sweeps:
        raise ScreenshotError(f"no sweep under {root} (run `make reproduce` first)")
    return sweeps[-1]


def common_passing_step(runs: list[Path]) -> int | None:
    """A step at which every run's plan reaches past the side obstacle (:func:`passing_step`),
    whichever run the viewer shows (it opens one of a merged file's recordings, not always the
    same): the latest first such step of the runs."""
    steps = [s for s in (passing_step(r.parent) for r in runs) if s is not None]
    return max(steps) if steps else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mgmpc.report.screenshot", description=__doc__)
    parser.add_argument("sweep_dir", nargs="?", type=Path, help="default: latest runs/table1/*")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "rerun.png")
    parser.add_argument("--timeout", type=float, default=600.0)
    args = parser.parse_args(argv)
    try:
        sweep = args.sweep_dir or latest_sweep()
        runs = recordings(sweep)
        if not runs:
            raise ScreenshotError(f"{sweep}: no run.rrd (was the sweep run with RERUN=off?)")
        with tempfile.TemporaryDirectory(prefix="mgmpc-rrd-") as tmp:
            rrd = Path(tmp) / "sweep.rrd"
            merge_files(runs, rrd)
            step = common_passing_step(runs)
            print(f"merged {len(runs)} recordings of {sweep}"
                  + (f", shown at step {step}" if step is not None else "")
                  + "; serving them to headless Chromium ...")  # fmt: skip
            screenshot([rrd], args.out, args.timeout, step=step)
    except ScreenshotError as exc:
        print(f"mgmpc.report.screenshot: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
