"""Rerun web viewer served on 127.0.0.1 and looked at by headless Chromium (DevTools protocol over a pipe).

Chromium renders the Rerun web viewer (WebGL through SwiftShader) only after some 20 s of real time;
the screenshot is polled through DevTools until the panels show data. Without Chromium the test
skips, unless VT_REQUIRE_CHROMIUM=1 (CI), where it fails. The screenshot is kept in the test's
tmp directory and copied to $VT_ARTIFACTS_DIR if set.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from test_viewer import write_monitor_recording
from vtwin_viewer import viewer as V

WIDTH, HEIGHT = 1600, 1000
LOAD_TIMEOUT_S = 90.0  # measured: the panels show data after about 20-25 s of wall time on 2 cores


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


class DevTools:
    """Minimal Chrome DevTools protocol client over ``--remote-debugging-pipe`` (fd 3 in, fd 4 out, NUL-framed)."""

    def __init__(self, exe: str, *, width: int, height: int):
        self.profile = tempfile.mkdtemp(prefix="vt_chromium_")
        cmd_r, self._cmd_w = os.pipe()
        self._res_r, res_w = os.pipe()

        def fds():
            os.dup2(cmd_r, 3)
            os.dup2(res_w, 4)

        args = [exe, "--headless=new", "--no-sandbox", "--remote-debugging-pipe", f"--user-data-dir={self.profile}",
                f"--window-size={width},{height}", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--disable-default-apps", "--hide-scrollbars",
                "--mute-audio", "about:blank"]
        self.proc = subprocess.Popen(args, pass_fds=(3, 4), preexec_fn=fds, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        os.close(cmd_r)
        os.close(res_w)
        self._buf = b""
        self._id = 0
        self.session = None

    def call(self, method: str, params: dict | None = None, *, session: bool = True, timeout_s: float = 60.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session and self.session:
            msg["sessionId"] = self.session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                d = json.loads(raw)
                if d.get("id") == self._id:
                    if "error" in d:
                        raise RuntimeError(f"DevTools {method}: {d['error']}")
                    return d.get("result", {})
            chunk = os.read(self._res_r, 1 << 20)
            if not chunk:
                raise RuntimeError(f"chromium closed the DevTools pipe during {method}")
            self._buf += chunk
        raise TimeoutError(f"DevTools {method}: no answer in {timeout_s} s")

    def open(self, url: str, *, width: int, height: int) -> None:
        target = self.call("Target.createTarget", {"url": "about:blank"}, session=False)["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True},
                                 session=False)["sessionId"]
        self.call("Page.enable")
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.navigate", {"url": url})

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", {"format": "png"})["data"])

    def close(self) -> None:
        try:
            self.call("Browser.close", session=False, timeout_s=5.0)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, 9)
            self.proc.wait(timeout=10)
        for fd in (self._cmd_w, self._res_r):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self.profile, ignore_errors=True)


def panel_checks(png: bytes) -> dict:
    """Pixel statistics of a screenshot of the blueprint layout (3D + polar + text left, 4 time series right).

    ``coloured`` counts saturated pixels (max - min channel > 80 of 255): plot lines, markers, the
    polar's red limit circle; the viewer's own chrome is grey.
    """
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    h, w, _ = img.shape
    sat = img.max(axis=2) - img.min(axis=2) > 80
    redish = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    grey = img.mean(axis=2)
    top, bottom = int(0.05 * h), int(0.95 * h)  # below the top bar, above the time panel
    right = int(0.60 * w)  # the time-series column starts at 1.3 / 2.3 = 57 % of the width
    bands = np.linspace(top, bottom, 5).astype(int)
    scene = grey[top:int(0.55 * h), int(0.02 * w):int(0.53 * w)]
    polar = redish[int(0.62 * h):bottom, :int(0.27 * w)]
    return {"std": float(grey.std()),
            "scene_std": float(scene.std()),
            "scene_nonwhite": float((scene < 200).mean()),
            "series_coloured": [int(sat[bands[i]:bands[i + 1], right:].sum()) for i in range(4)],
            "polar_red": int(polar.sum())}


def panels_ok(c: dict) -> bool:
    # thresholds: a blank or loading page has std < 5 and no saturated pixels; a plot line of a
    # 400 px wide panel gives hundreds of saturated pixels, the 1.0 circle of the polar a few hundred red ones
    return (c["std"] > 15 and c["scene_std"] > 8 and c["scene_nonwhite"] > 0.01
            and all(n > 200 for n in c["series_coloured"]) and c["polar_red"] > 100)


def _listeners(pids: set[int]) -> list[tuple[str, int]]:
    """(address, port) of the TCP listening sockets of these processes, from ``ss -tlnp``."""
    out = subprocess.run(["ss", "-H", "-tlnp"], capture_output=True, text=True, check=True).stdout
    found = []
    for line in out.splitlines():
        owners = {int(p) for p in re.findall(r"pid=(\d+)", line)}
        if owners & pids:
            local = line.split()[3]
            addr, port = local.rsplit(":", 1)
            found.append((addr.strip("[]"), int(port)))
    return found


def _group_pids(pgid: int) -> set[int]:
    """Live (not zombie) processes of a process group, from /proc/<pid>/stat."""
    pids = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()  # after "pid (comm)": state ppid pgrp ...
            if int(fields[2]) == pgid and fields[0] != "Z":
                pids.add(int(d.name))
    return pids


@pytest.mark.slow  # 25-75 s measured on 2 shared cores: Chromium's software WebGL needs ~20 s to the first frame
def test_web_viewer_screenshot(tmp_path):
    exe = _chromium()
    if exe is None:
        if os.environ.get("VT_REQUIRE_CHROMIUM") == "1":
            pytest.fail("VT_REQUIRE_CHROMIUM=1 but no chromium on PATH (apt-get install -y chromium)")
        pytest.skip("chromium is not installed (set VT_REQUIRE_CHROMIUM=1 to make this a failure)")
    if shutil.which("ss") is None:
        pytest.skip("ss (iproute2) is not installed: cannot check the listening sockets")
    write_monitor_recording(tmp_path / "rec")
    rrd = tmp_path / "view.rrd"
    res = V.to_rerun(tmp_path / "rec", rrd)
    assert res.diagnostics_source == "recording" and res.operability_messages > 0

    t0 = time.perf_counter()
    viewer = V.serve_web(rrd, log_path=tmp_path / "rerun.log")
    browser = None
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        pids = _group_pids(viewer.process.pid)
        socks = _listeners(pids)
        assert {p for _, p in socks} >= {viewer.web_port, viewer.grpc_port}, socks
        assert all(a == "127.0.0.1" for a, _ in socks), f"a viewer socket listens beyond loopback: {socks}"

        browser = DevTools(exe, width=WIDTH, height=HEIGHT)
        browser.open(viewer.url, width=WIDTH, height=HEIGHT)
        png, checks = b"", {}
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        time.sleep(10.0)  # nothing renders before this (measured ~20 s to the first full frame)
        while time.monotonic() < deadline:
            png = browser.screenshot()
            checks = panel_checks(png)
            if panels_ok(checks):
                break
            time.sleep(2.0)
        loaded_s = time.perf_counter() - t0
        shot = tmp_path / "viewer.png"
        shot.write_bytes(png)
        if os.environ.get("VT_ARTIFACTS_DIR"):
            Path(os.environ["VT_ARTIFACTS_DIR"]).mkdir(parents=True, exist_ok=True)
            shutil.copy(shot, Path(os.environ["VT_ARTIFACTS_DIR"]) / "viewer_web.png")
        print(f"viewer loaded after {loaded_s:.1f} s: {checks}; screenshot {shot}")
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert panels_ok(checks), f"the web viewer did not show the panels in {LOAD_TIMEOUT_S:g} s: {checks} ({shot})"
    finally:
        if browser is not None:
            browser.close()
        viewer.stop()
    assert viewer.process.poll() is not None
    assert not _group_pids(viewer.process.pid), "viewer processes left running after stop()"
