"""``python -m mgmpc.report.screenshot [SWEEP_DIR] [--out PNG]``: the Rerun view of a sweep.

Merges the sweep's ``run.rrd`` files, serves Rerun's web viewer (``rerun --serve-web``) and the
merged recording over HTTP on free local ports, opens the viewer in headless Chromium (its
software rasterizer, no GPU or display needed) through the DevTools protocol on a pipe, waits
until the recording is loaded and the picture stops changing, and saves a screenshot
(``make screenshot`` writes ``reports/rerun.png``). Needs ``chromium`` (Debian: apt install
chromium); without it, it stops with one line saying so.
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

from mgmpc.config import REPO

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


def merge(sweep_dir: Path, out: Path) -> int:
    """Merge every ``run.rrd`` below ``sweep_dir`` into ``out``; return how many."""
    runs = sorted(Path(sweep_dir).glob("*/run.rrd")) or sorted(Path(sweep_dir).glob("run.rrd"))
    if not runs:
        raise ScreenshotError(f"{sweep_dir}: no run.rrd (was the sweep run with RERUN=off?)")
    proc = subprocess.run(
        [str(RERUN), "rrd", "merge", "-o", str(out), *map(str, runs)],
        capture_output=True,
        text=True,
        env={**os.environ, "RUST_LOG": "warn"},
        check=False,
    )
    if proc.returncode != 0:
        raise ScreenshotError(f"rerun rrd merge failed: {proc.stderr.strip().splitlines()[-1]}")
    return len(runs)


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

    def close(self) -> None:
        try:
            self.send("Browser.close")
            self.proc.wait(10)
        except (ScreenshotError, OSError, subprocess.TimeoutExpired):
            self.proc.kill()


def screenshot(rrd: Path, out: Path, timeout: float = 600.0, settle: float = 6.0) -> Path:
    """Serve ``rrd`` with Rerun's web viewer and save what headless Chromium shows to ``out``.

    Parameters
    ----------
    rrd : Path
        A recording (one run or a merged sweep).
    out : Path
        The PNG to write.
    timeout : float
        Seconds to wait for the viewer to load and the picture to settle (a 28-run sweep took
        five minutes with the software rasterizer on the shared 2-core machine).
    settle : float
        Seconds between two captures that must be identical before the picture is taken.
    """
    web, grpc, files = free_port(), free_port(), free_port()
    viewer = subprocess.Popen(
        [str(RERUN), "--serve-web", "--web-viewer-port", str(web), "--port", str(grpc)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    url = f"http://127.0.0.1:{web}/?url=" + quote(f"http://127.0.0.1:{files}/{rrd.name}", safe="")
    with tempfile.TemporaryDirectory(prefix="mgmpc-chromium-") as profile:
        browser = Browser(Path(profile))  # before the server thread: it forks
        _Files.sent.clear()
        server = ThreadingHTTPServer(
            ("127.0.0.1", files), functools.partial(_Files, directory=str(rrd.parent))
        )
        threading.Thread(target=server.serve_forever, daemon=True).start()
        try:
            _wait_for_port(web, timeout)
            browser.open(url)
            deadline = time.monotonic() + timeout
            if not _Files.sent.wait(timeout):
                raise ScreenshotError("the viewer never fetched the recording")
            last = b""
            while time.monotonic() < deadline:
                time.sleep(settle)
                shot = browser.png()
                if shot == last:
                    break
                last = shot
            else:
                raise ScreenshotError(f"the view kept changing for {timeout:.0f} s")
        finally:
            browser.close()
            server.shutdown()
            server.server_close()
            viewer.terminate()
            viewer.wait(10)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(shot)
    return out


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mgmpc.report.screenshot", description=__doc__)
    parser.add_argument("sweep_dir", nargs="?", type=Path, help="default: latest runs/table1/*")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "rerun.png")
    parser.add_argument("--timeout", type=float, default=600.0)
    args = parser.parse_args(argv)
    try:
        sweep = args.sweep_dir or latest_sweep()
        with tempfile.TemporaryDirectory(prefix="mgmpc-rrd-") as tmp:
            rrd = Path(tmp) / "sweep.rrd"
            n = merge(sweep, rrd)
            print(f"merged {n} recordings of {sweep}; serving them to headless Chromium ...")
            screenshot(rrd, args.out, args.timeout)
    except ScreenshotError as exc:
        print(f"mgmpc.report.screenshot: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
