"""Benchmark of the motion monitor core (issue 4, item 2): evaluate time and the highest sample rate.

Setup: the shipped criteria (``vtwin/data/criteria/default.yaml``) on ``wtiv`` (6 points), a full
20 min window at 20 Hz: pose, twist and 6 IMUs (24,000 samples each), optionally one wave probe.

Reported:
  1. ``MotionMonitor.evaluate`` (every criterion of every mode, W_f weighting included): median and
     95th percentile over repeated calls;
  2. the baseline in the same run: plain ``numpy.std`` of every buffered column (pose 6 + twist 6 +
     IMU 6 x 3 = 30 columns of 24,000), i.e. the least any window-rms monitor must do;
  3. per-sample cost of ``add_imu`` and ``add_pose`` (pure Python, a few microseconds);
  4. evaluate on the same 20 min window filled at 200 Hz (10x the samples): most window statistics are
     prefix sums (``vtwin.ops.running``), which do not grow with the samples; ``vel_z``, the leg impact
     channels (central differences) and each buffer's largest step still scan the window; and evaluate
     after 20 new samples per stream (what a 1 Hz evaluate at 20 Hz has to take in first);
  5. the highest rate R (Hz per sensor) one core sustains with 6 IMUs + pose + twist published at R
     and a 1 Hz evaluate: R (8 c_add) + E(200 Hz) <= 1 s per s (E measured at 200 Hz, not scaled);
  6. evaluate with one wave probe (sea state by ``vtwin.ops.operability.estimate_sea_state``; cached
     between evaluates while the probe has no new samples, so this is the cost with new data).

Usage: python benchmarks/monitor.py [--repeat N] [--save]   (--save writes results/monitor.json/.txt)
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from vtwin.ops.criteria import load_criteria
from vtwin.ops.monitor import MonitorConfig, MotionMonitor
from vtwin.hydro.vessel import load_vessel

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

OUT = Path(__file__).resolve().parent / "results"


def _filled_monitor(vessel, criteria, *, rate_hz=20.0, window_s=1200.0, probe=False, seed=0):
    rng = np.random.default_rng(seed)
    n = int(round(window_s * rate_hz))
    t = np.arange(n) / rate_hz
    w = rng.uniform(0.4, 1.2, 30)
    ph = rng.uniform(0, 2 * np.pi, (6, 30))
    amp = np.array([0.2, 0.3, 0.8, 0.02, 0.01, 0.005])
    pose = np.stack([amp[i] * np.cos(np.outer(t, w) + ph[i]).mean(axis=1) * 3 for i in range(6)], axis=1)
    mon = MotionMonitor(vessel, criteria, MonitorConfig(window_s=window_s))
    mon.add_pose_batch(t, pose)
    mon.add_twist_batch(t, np.gradient(pose, t, axis=0))
    for p in vessel.points:
        f = rng.normal(0.0, 0.3, (n, 3)) + [0.0, 0.0, vessel.environment.gravity]
        mon.add_imu_batch(p, t, f, rng.normal(0.0, 0.01, (n, 3)))
    if probe:
        mon.add_probe_batch("origin", t, (0.0, 0.0), np.cos(np.outer(t, w) + ph[0]).sum(axis=1) * 0.2)
    return mon, t


def _timeit(fn, repeat):
    fn()  # warm caches (W_f table, imports)
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return np.array(out)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--save", action="store_true", help="write results/monitor.json and .txt")
    args = ap.parse_args(argv)
    vessel = load_vessel("wtiv")
    criteria = load_criteria()
    res = {"machine": machine(), "load_average": os.getloadavg(), "window_s": 1200.0, "rate_hz": 20.0,
           "points": len(vessel.points), "criteria": len(criteria.for_vessel(vessel.points)[0].criteria())}

    mon, t = _filled_monitor(vessel, criteria)
    now = float(t[-1])
    ev = _timeit(lambda: mon.evaluate(now), args.repeat)

    cols = [mon._pose.v[mon._pose.start:mon._pose.end], mon._twist.v[mon._twist.start:mon._twist.end]]
    cols += [b.v[b.start:b.end] for b in mon._imu.values()]

    def baseline():
        for c in cols:
            for j in range(c.shape[1]):
                np.std(c[:, j])

    base = _timeit(baseline, args.repeat)

    m2 = MotionMonitor(vessel, criteria)
    f3, w3, p6 = (0.1, 0.2, 9.8), (0.0, 0.0, 0.0), (0.1, 0.2, 0.3, 0.01, 0.02, 0.03)
    n = 100_000
    t0 = time.perf_counter()
    for i in range(n):
        m2.add_imu("P1_main_crane_rest", i * 0.05, f3, w3, frame="P1_main_crane_rest")
    c_imu = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for i in range(n):
        m2.add_pose(i * 0.05, p6)
    c_pose = (time.perf_counter() - t0) / n
    c_add = (6 * c_imu + 2 * c_pose) / 8  # twist costs about what pose does
    e20 = float(np.median(ev))
    m200, t200 = _filled_monitor(vessel, criteria, rate_hz=200.0)
    ev200 = _timeit(lambda: m200.evaluate(float(t200[-1])), args.repeat)
    e200 = float(np.median(ev200))
    share200 = 8 * 200.0 * c_add + e200  # one core's seconds per second at 200 Hz, evaluate at 1 Hz (both measured)
    state20 = {"k": 0}

    def with_new_samples():  # 20 new samples of every stream, then evaluate
        k0 = state20["k"]
        state20["k"] += 20
        tt = now + 0.05 * np.arange(k0 + 1, k0 + 21)
        mon.add_pose_batch(tt, np.zeros((20, 6)))
        mon.add_twist_batch(tt, np.zeros((20, 6)))
        for pt in vessel.points:
            mon.add_imu_batch(pt, tt, np.tile([0.0, 0.0, 9.81], (20, 1)), np.zeros((20, 3)))
        mon.evaluate(float(tt[-1]))

    evn = _timeit(with_new_samples, args.repeat)

    mp, tp = _filled_monitor(vessel, criteria, probe=True)
    nowp = float(tp[-1])
    state = {"k": 0}

    def with_new_probe_sample():  # one new probe sample per call: the sea-state cache misses every time
        state["k"] += 1
        mp.add_probe("origin", nowp + 0.05 * state["k"], (0.0, 0.0), 0.0)
        mp.evaluate(nowp + 0.05 * state["k"])

    evp = _timeit(with_new_probe_sample, max(5, args.repeat // 3))
    sea = mp.evaluate(nowp + 0.05 * state["k"]).sea_state

    res.update({
        "evaluate_ms": {"median": 1e3 * e20, "p95": 1e3 * float(np.percentile(ev, 95))},
        "baseline_numpy_std_ms": {"median": 1e3 * float(np.median(base)), "columns": sum(c.shape[1] for c in cols)},
        "evaluate_over_baseline": e20 / float(np.median(base)),
        "add_imu_us": 1e6 * c_imu, "add_pose_us": 1e6 * c_pose,
        "core_share_at_200hz": share200,
        "evaluate_200hz_ms": {"median": 1e3 * e200, "p95": 1e3 * float(np.percentile(ev200, 95))},
        "evaluate_200hz_over_20hz": e200 / e20,
        "evaluate_with_20_new_samples_ms": {"median": 1e3 * float(np.median(evn))},
        "evaluate_with_probe_ms": {"median": 1e3 * float(np.median(evp)), "sea_state": sea is not None},
    })
    lines = [
        f"motion monitor benchmark: wtiv, {res['criteria']} criteria, 20 min x 20 Hz, pose + twist + "
        f"{res['points']} IMUs; {res['machine']}; load average {res['load_average'][0]:.2f}",
        f"evaluate: median {res['evaluate_ms']['median']:.1f} ms, p95 {res['evaluate_ms']['p95']:.1f} ms; "
        f"baseline numpy std of {res['baseline_numpy_std_ms']['columns']} columns "
        f"{res['baseline_numpy_std_ms']['median']:.2f} ms (ratio {res['evaluate_over_baseline']:.1f})",
        f"add_imu {res['add_imu_us']:.2f} us, add_pose {res['add_pose_us']:.2f} us per sample",
        f"evaluate on the window filled at 200 Hz (10x the samples): median {1e3 * e200:.1f} ms "
        f"({e200 / e20:.2f}x the 20 Hz figure); after 20 new samples per stream: "
        f"{res['evaluate_with_20_new_samples_ms']['median']:.1f} ms",
        f"one core's share at 200 Hz (6 IMUs + pose + twist, evaluate at 1 Hz on the 200 Hz window): "
        f"{100 * share200:.1f} % (measured at 200 Hz; no extrapolation to higher rates, evaluate grows with them)",
        f"evaluate with a 20 min probe record (new sample each time, sea state estimated): "
        f"{res['evaluate_with_probe_ms']['median']:.1f} ms",
    ]
    print("\n".join(lines))
    if args.save:
        OUT.mkdir(exist_ok=True)
        (OUT / "monitor.json").write_text(json.dumps(res, indent=2, default=float))
        (OUT / "monitor.txt").write_text("\n".join(lines) + "\n")
    return res


if __name__ == "__main__":
    main()
