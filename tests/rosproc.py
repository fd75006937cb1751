"""Helpers of the ROS integration tests: node processes on loopback DDS with a private domain id,
and a probe node in the test process that collects what the nodes publish."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROFILE = ROOT / "ros_ws/src/vessel_sim/config/fastdds_localhost.xml"

# one domain id per test session (CI sets ROS_DOMAIN_ID itself; a developer's other ROS work keeps its own)
_SESSION_DOMAIN = int(os.environ.get("VT_TEST_DOMAIN_ID", 0)) or random.Random(os.getpid()).randint(120, 220)


def ros_env(tmp_path: Path, *, domain_id: int | None = None) -> dict:
    """Environment of a node process: loopback-only Fast DDS, private domain, logs under tmp_path."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None else _SESSION_DOMAIN)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # the loopback profile alone (docs/ros.md "Network")
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    env["ROS_LOG_DIR"] = str(tmp_path / "roslog")
    env["ROS_HOME"] = str(tmp_path / "roshome")
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"  # node logs reach the log file at once
    env["PYTHONPATH"] = os.pathsep.join(str(ROOT / "ros_ws/src" / p) for p in ("vtwin", "vtwin_recording", "vessel_sim", "motion_monitor",
                                                                              "vtwin_viewer", "vtwin_bringup")) \
        + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def apply_env(env: dict):
    """Make the test process itself a participant of the same domain (before rclpy.init)."""
    for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_LOG_DIR",
              "ROS_HOME"):
        os.environ[k] = env[k]


def ros_args(params: dict) -> list:
    """``--ros-args -p k:=v ...``, as the launcher builds them."""
    from vtwin_bringup.launcher import _ros_args

    return _ros_args(params)


class NodeProcess:
    """A node (``python -m module``) in its own process group, output in a log file."""

    def __init__(self, module: str, params: dict, env: dict, log: Path, *, extra=None):
        self.log = log
        self.fh = log.open("w")
        cmd = [sys.executable, "-m", module, *(extra or []), *(ros_args(params) if params is not None else [])]
        self.proc = subprocess.Popen(cmd, stdout=self.fh, stderr=subprocess.STDOUT, env=env, start_new_session=True)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def text(self) -> str:
        self.fh.flush()
        return self.log.read_text(errors="replace")

    def wait_for(self, marker: str, timeout_s: float = 60.0) -> bool:
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if marker in self.text():
                return True
            if self.proc.poll() is not None:
                return marker in self.text()
            time.sleep(0.1)
        return False

    def stop(self, sig=signal.SIGINT, timeout_s: float = 15.0) -> int | None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self.fh.close()
        return self.proc.returncode


def spin_until(node, predicate, timeout_s: float) -> bool:
    """Spin the probe node until predicate() is true (steady-clock timeout)."""
    import rclpy

    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if predicate():
            return True
    return False
