"""``vtwin exceedance``: amplitude exceedance of one recorded channel against Rayleigh (the adapter).

Reads a ``recording/1`` recording, picks one channel and runs :func:`vtwin.signals.exceedance.exceedance_analysis`
(van Kessel & van der Velde Figs. 11-13: probability density and exceedance of the amplitudes, the
Rayleigh law of the same record, a fitted Weibull tail, most probable maxima in an exposure).

Channels (:func:`vtwin.diagnosis.locate.recorded_channels`, plus the wave probes):

* ``surge``, ``sway``, ``heave`` (m); ``roll``, ``pitch``, ``yaw`` (reported in deg);
* ``<point>/acc_x`` .. ``acc_z`` (m/s^2, specific force), ``<point>/gyro_x`` .. ``gyro_z`` (reported in deg/s);
* ``probe/<name>`` (wave elevation, m).

The JSON carries a top-level ``"unit"``: every amplitude-like value (sigma, mean, MPMs, maxima, Weibull
scale and threshold, exceedance amplitudes, histogram edges) is in it, densities in 1/unit; shapes,
probabilities, ratios and KS statistics are dimensionless, times in s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from vtwin.base.errors import VtwinError

__all__ = ["main", "channel_series", "ExceedanceInputError"]

_ANGLES = ("roll", "pitch", "yaw")
_MAX_POINTS = 200
_MAX_NAN_FRACTION = 0.01


class ExceedanceInputError(VtwinError):
    """The command line or the recording cannot give the asked channel."""


def _all_channels(trial) -> dict:
    from vtwin.diagnosis.locate import recorded_channels

    out = dict(recorded_channels(trial))
    for name, (t, _xy, eta) in (trial.probes or {}).items():
        out[f"probe/{name}"] = (np.asarray(t, float), np.asarray(eta, float))
    return out


def _unit(channel: str) -> tuple[str, float]:
    """(display unit, factor from SI)."""
    if channel in _ANGLES:
        return "deg", 180.0 / math.pi
    if "/gyro_" in channel:
        return "deg/s", 180.0 / math.pi
    if "/acc_" in channel:
        return "m/s^2", 1.0
    return "m", 1.0


def channel_series(rec, channel: str):
    """(t_s, values in SI) of ``channel`` in a read recording; :class:`ExceedanceInputError` listing the
    available channels if it is not there."""
    from vtwin.diagnosis.locate import trial_from_recording

    chans = _all_channels(trial_from_recording(rec))
    if channel not in chans:
        raise ExceedanceInputError(f"channel {channel!r} is not in the recording; available: "
                                   f"{', '.join(chans) or 'none'}")
    t, y = chans[channel]
    return np.asarray(t, float), np.asarray(y, float)


def _fill_nans(t, y, channel):
    bad = ~np.isfinite(y)
    n = int(bad.sum())
    if n == 0:
        return y, 0
    if n > _MAX_NAN_FRACTION * y.size or n == y.size:
        raise ExceedanceInputError(f"channel {channel} has {n} NaN samples of {y.size} (more than "
                                   f"{_MAX_NAN_FRACTION:.0%}): cut the record with --skip-s or use another channel")
    y = y.copy()
    y[bad] = np.interp(t[bad], t[~bad], y[~bad])
    return y, n


def _parser():
    p = argparse.ArgumentParser(
        prog="vtwin exceedance",
        description="probability density and exceedance of a recorded channel's amplitudes against the Rayleigh "
                    "law, with a fitted Weibull tail and the most probable maximum in an exposure")
    p.add_argument("recording", help="rosbag2 directory or .mcap file (recording/1)")
    p.add_argument("--channel", default="roll",
                   help="channel: surge|sway|heave|roll|pitch|yaw, <point>/acc_x.., <point>/gyro_x.., probe/<name> "
                        "(default roll)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("--plot", metavar="FILE.png", help="write the two-panel density / exceedance plot")
    p.add_argument("--exposure-h", type=float, default=3.0, help="exposure for the most probable maxima, h "
                                                                   "(default 3)")
    p.add_argument("--skip-s", type=float, default=0.0, help="leave out the first SKIP_S seconds (start-up transient)")
    p.add_argument("--tail-fraction", type=float, default=0.5,
                   help="fraction of the amplitudes, the largest, in the Weibull tail fit (default 0.5)")
    from vtwin.cli import guard_numbers

    guard_numbers(p, command="exceedance")
    return p


def main(argv=None) -> int:
    """Run ``vtwin exceedance`` with ``argv`` (the arguments after the word ``exceedance``); exit code."""
    try:
        a = _parser().parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error (2), already printed by argparse
        return int(e.code or 0)
    try:
        return _run(a)
    except VtwinError as e:
        print(f"vtwin: error: {e}", file=sys.stderr)
        return 2


def _run(a) -> int:
    from vtwin.signals.exceedance import exceedance_analysis, plot_exceedance_analysis

    from vtwin_recording.recording import read_recording

    if not a.exposure_h > 0:
        raise ExceedanceInputError(f"--exposure-h must be > 0, got {a.exposure_h}")
    if not a.skip_s >= 0:
        raise ExceedanceInputError(f"--skip-s must be >= 0, got {a.skip_s}")
    path = Path(a.recording)
    if not path.exists():
        raise ExceedanceInputError(f"{path}: no such recording (give a rosbag2 directory or an .mcap file)")
    rec = read_recording(path)
    t, y = channel_series(rec, a.channel)
    if t.size and a.skip_s > 0:
        keep = t >= t[0] + a.skip_s
        if keep.sum() < 3:
            raise ExceedanceInputError(f"--skip-s {a.skip_s} leaves {int(keep.sum())} samples of a "
                                       f"{t[-1] - t[0]:.1f} s record: skip less")
        t, y = t[keep], y[keep]
    y, n_filled = _fill_nans(t, y, a.channel)
    unit, scale = _unit(a.channel)
    res = exceedance_analysis(t, y, exposure_s=a.exposure_h * 3600.0, tail_fraction=a.tail_fraction)
    out = {"channel": a.channel, "unit": unit, "recording": str(path), "skip_s": float(a.skip_s),
           "exposure_h": float(a.exposure_h), "n_nan_filled": n_filled}
    out.update(res.to_json(scale=scale, max_points=_MAX_POINTS))
    if a.plot:
        p = plot_exceedance_analysis(res, a.plot, title=f"{a.channel} amplitudes: {path.name}", unit_label=unit,
                                     scale=scale)
        out["plot"] = str(p)
    if a.json:
        print(json.dumps(out, indent=1, allow_nan=False))
        return 0
    print(f"{a.channel} ({path.name}): {res.n_samples} samples, {res.duration_s:.0f} s, sigma {out['sigma']:.4g} "
          f"{unit}, Tz {res.tz_s:.2f} s" + (f", {n_filled} NaN samples filled" if n_filled else ""))
    print(f"Rayleigh most probable max in {a.exposure_h:g} h: {out['rayleigh_mpm']:.4g} {unit}")
    for m, d in out["methods"].items():
        w = d["weibull"]
        k = "inf" if w["shape_k"] is None else f"{w['shape_k']:.2f}"
        ks = "inf" if w["k_std"] is None else f"{w['k_std']:.2f}"
        wm = "-" if d["weibull_mpm"] is None else f"{d['weibull_mpm']:.4g}"
        print(f"  {m:8s} N {d['n_amplitudes']:5d}  Weibull tail k {k} +- {ks}  MPM {wm} {unit}  observed max "
              f"{d['observed_max']:.4g} {unit}  KS {d['ks_statistic']:.3f} (5 % {d['ks_critical_5pct']:.3f})  "
              f"-> {d['verdict']}")
    if a.plot:
        print(f"wrote {out['plot']}")
    return 0
