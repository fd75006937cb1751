"""Real-time factors of the nonlinear twin's three users, run by benchmarks/timedomain.py in a subprocess.

Imports only APIs that exist before and after issue 17 (so the same script measures the baseline tree
extracted from git and the working tree on the same machine in the same benchmark run):

* ``command``: ``vtwin simulate dual_draft --hs-m 4.5 --tp-s 8.5 --gamma 3.3 --heading-deg 90
  --duration-s 3600 --dt-s 0.1 --seed 1 --nonlinear --json`` (the CLI's own main, its own timing);
* ``replay``: ``vtwin.diagnosis.locate.replay_twin`` with ``nonlinear: true`` (``nonlinear_restoring``'s mesh
  hypothesis) on a 20-min probe record at 20 Hz: the waves rebuilt from the record's own FFT grid, its
  warm-up, nonlinear, dt 0.1 s -- the call diagnose makes per trial and hypothesis;
* ``live``: the simulator node's core (``vtwin.dynamics.live.LiveTwin``, nonlinear, 20 Hz output), unpaced
  for 600 s of simulated time.

The command is also run at 180 and 135 deg (3 runs each).  Prints one JSON line: {"command": [rtf...],
"command_head_seas": [...], "command_quartering_seas": [...], "replay": rtf, "live": rtf}.  Usage:
python _nonlinear_probe.py N_COMMAND_RUNS
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import sys
import time

import numpy as np


def command_rtf(heading_deg: float = 90.0) -> float:
    from vtwin.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        main(["simulate", "dual_draft", "--hs-m", "4.5", "--tp-s", "8.5", "--gamma", "3.3", "--heading-deg",
              f"{heading_deg:g}", "--duration-s", "3600", "--dt-s", "0.1", "--seed", "1", "--nonlinear", "--json"])
    return float(json.loads(buf.getvalue())["real_time_factor"])


def replay_rtf() -> float:
    """``vtwin.diagnosis.locate.replay_twin`` -- what diagnose runs per trial and hypothesis -- on a 20-min
    beam-sea trial at 20 Hz whose probe record comes from another seed's sea, with ``nonlinear: true``
    (the mesh hypothesis of ``nonlinear_restoring``); real-time factor = simulated time (warm-up
    included) over the call's wall time (wave reconstruction and nonlinear model build included)."""
    from vtwin.hydro.model import build_model, load_database
    from vtwin.diagnosis.locate import TrialData, replay_twin
    from vtwin.dynamics.timedomain import TimeDomainTwin
    from vtwin.hydro.waves import WaveField
    from vtwin.signals.spectra import jonswap

    m = build_model("dual_draft")
    ds = load_database(m, build=False)
    td = TimeDomainTwin(m, ds)
    _ = td.radiation
    env = m.vessel.environment
    truth = WaveField.from_spectrum(lambda w: jonswap(w, 3.0, 8.5, 3.3), math.radians(90), seed=4, omega_min=0.2,
                                    omega_max=2.5, n_components=400, g=env.gravity, water_depth=env.water_depth)
    t = np.arange(0.0, 1200.0, 0.05)
    trial = TrialData(kind="irregular", t_s=t, pose6=None, imu={}, probes={"probe": (t, np.zeros(2), truth.elevation(t))},
                      heading_rad=math.radians(90), initial_roll_rad=None, meta={"trial": "sea"})
    t0 = time.perf_counter()
    run = replay_twin(m, ds, trial, twin=td, options={"nonlinear": True})
    wall = time.perf_counter() - t0
    return float(run.sim_t_s[-1] - run.sim_t_s[0]) / wall


def live_rtf() -> float:
    from vtwin.hydro.model import build_model, load_database
    from vtwin.dynamics.live import LiveTwin
    from vtwin.base.sea_state import SeaStateSetting

    m = build_model("dual_draft")
    ds = load_database(m, build=False)
    sea = SeaStateSetting(kind="irregular", hs_m=4.5, tp_s=8.5, gamma=3.3, heading_deg=90, seed=1, n_components=200)
    lt = LiveTwin(m, ds, sea, rate_hz=20.0, nonlinear=True, duration_s=620.0)
    lt.prepare()
    t0 = time.perf_counter()
    lt.samples_until(600.0)
    return 600.0 / (time.perf_counter() - t0)


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    command_rtf()  # warm-up: numba compilation or cache load, database and radiation-fit caches
    out = {"command": [command_rtf() for _ in range(n)]}
    # the same command in head and quartering seas (the prismatic panels do not apply in head seas)
    out["command_head_seas"] = [command_rtf(180.0) for _ in range(3)]
    out["command_quartering_seas"] = [command_rtf(135.0) for _ in range(3)]
    replay_rtf()
    out["replay"] = replay_rtf()
    out["live"] = live_rtf()
    print(json.dumps(out))
