"""One measured configuration in a fresh interpreter: the runner the BEM benchmarks share.

The worker is the benchmark script itself, run as ``SCRIPT --worker SPEC``; it writes ``RESULT.json``
(its info: times, peak RSS, ...) and optionally ``RESULT.npz`` (arrays).  A fresh process per
configuration makes each peak RSS its own and keeps capytaine's caches from leaking between runs.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def launch_worker(script: str, spec: Path, result: str, timeout_s: float):
    """Run ``script --worker spec``; (arrays, info with ``wall_s``) or (None, info with ``error``)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "ros_ws" / "src" / "vtwin"), env.get("PYTHONPATH", "")])
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, script, "--worker", str(spec)], env=env,
                              capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return None, dict(error=f"timed out after {timeout_s} s")
    wall = time.perf_counter() - t0
    if proc.returncode != 0 or not Path(result + ".json").exists():
        tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-6:]
        return None, dict(error=f"exit code {proc.returncode}: " + " | ".join(tail), wall_s=wall)
    info = json.loads(Path(result + ".json").read_text())
    info["wall_s"] = wall
    arrays = dict(np.load(result + ".npz")) if Path(result + ".npz").exists() else {}
    return arrays, info

