"""Sensor clocks from the data alone: lags between the streams of each trial, and a clock that slipped in one.

Every IMU measures the roll rate (``gyro_x``) and the pose measures the roll: its derivative is the same
signal.  Their cross-correlation gives each stream's lag behind the median IMU in every trial with
motion, without the twin (:func:`vtwin.signals.sysid.time_lag`).  A stream whose lag is the same in every trial
has a campaign-wide offset: that is the diagnosis's ``sensor_time_offset`` hypothesis, which measures it
against the twin and the wave probe.  A stream whose lag in one trial differs from its lag in the others
had its clock slip in that run; :func:`correct_clock_slips` shifts that trial's stamps back to the
stream's campaign lag, with a note (a slip is a fault of one recording, not a property of the vessel).

Rule (set on the concealed campaigns of ``truthgen``, a 2 s slip of the pose in one of four trials):
a slip is a per-trial lag that differs from the median of the stream's lags over the trials by more than
``max(4 sd, 2 samples, 0.1 s)``; it needs at least three trials with that stream and the reference.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from vtwin.base.errors import VtwinError

__all__ = ["stream_lags", "correct_clock_slips", "MIN_TRIALS_FOR_SLIP"]

MIN_TRIALS_FOR_SLIP = 3
ROLL = 3


def _roll_rate_streams(trial) -> dict:
    """stream -> (t, roll rate) of a trial: each IMU's gyro_x, and the pose's roll differentiated."""
    out = {}
    for p, (t, _f, w) in trial.imu.items():
        w = np.asarray(w, float)
        if w.ndim == 2 and np.isfinite(w[:, 0]).mean() > 0.9:
            out[p] = (np.asarray(t, float), w[:, 0])
    if trial.pose6 is not None:
        t = np.asarray(trial.t_s, float)
        roll = np.asarray(trial.pose6[:, ROLL], float)
        if np.isfinite(roll).mean() > 0.9 and t.size > 8:
            out["pose"] = (t, np.gradient(roll, t))
    return out


def stream_lags(trial, *, max_lag_s: float = 5.0) -> dict:
    """stream -> (lag s behind the reference, sd s) in one trial; the reference is the IMU whose lag is the
    median of the IMUs' (so a single late IMU does not move it).  Empty when fewer than two streams carry
    motion."""
    from vtwin.signals.sysid import SysIdError, time_lag

    streams = _roll_rate_streams(trial)
    imus = sorted(s for s in streams if s != "pose")
    if len(streams) < 2 or not imus:
        return {}
    t0 = max(s[0][0] for s in streams.values())
    t1 = min(s[0][-1] for s in streams.values())
    dt = float(np.median(np.diff(streams[imus[0]][0])))
    if not (t1 - t0 > 20 * dt and dt > 0):
        return {}
    grid = np.arange(t0, t1, dt)
    sig = {k: np.interp(grid, t, y) for k, (t, y) in streams.items()}
    lag_max = min(max_lag_s, 0.45 * (t1 - t0))
    ref0 = imus[0]
    raw = {}
    for k, y in sig.items():
        if k == ref0:
            raw[k] = (0.0, 0.0)
            continue
        try:
            est = time_lag(grid, sig[ref0], y, max_lag_s=lag_max)
        except (SysIdError, VtwinError, ValueError):
            continue
        if est.correlation < 0.7:
            continue
        sd = est.phase_lag_std_s if math.isfinite(est.phase_lag_std_s) else 0.1 * dt
        raw[k] = (float(est.lag_s), float(max(sd, 0.02 * dt)))
    imu_lags = [raw[k][0] for k in imus if k in raw]
    if not imu_lags:
        return {}
    med = float(np.median(imu_lags))
    return {k: (v[0] - med, v[1]) for k, v in raw.items()}


def correct_clock_slips(trials: list, notes: list) -> list:
    """The trials with every per-trial clock slip (module docstring) shifted back, each with a note."""
    lags = {tr.name: stream_lags(tr) for tr in trials}
    streams = sorted({s for d in lags.values() for s in d})
    out = {tr.name: tr for tr in trials}
    for s in streams:
        have = {n: d[s] for n, d in lags.items() if s in d}
        if len(have) < MIN_TRIALS_FOR_SLIP:
            continue
        med = float(np.median([v[0] for v in have.values()]))
        for n, (lag, sd) in have.items():
            tr = out[n]
            dt = float(np.median(np.diff(tr.t_s))) if tr.t_s.size > 1 else 0.0
            dev = lag - med
            if abs(dev) <= max(4 * sd, 2 * dt, 0.1):
                continue
            if s == "pose":
                tr = replace(tr, t_s=tr.t_s - dev)
            else:
                ti, f, w = tr.imu[s]
                tr = replace(tr, imu={**tr.imu, s: (np.asarray(ti, float) - dev, f, w)})
            out[n] = tr
            notes.append(f"{n}: the {s} stream lags the IMUs by {lag:+.2f} +- {sd:.2f} s in this trial against "
                         f"{med:+.2f} s in the others (median of {len(have)}): its clock slipped in this run; its "
                         f"stamps were moved by {-dev:+.2f} s before the diagnosis")
    return [out[tr.name] for tr in trials]
