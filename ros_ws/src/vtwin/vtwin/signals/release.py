"""Where free motion starts in a decay record (release detection).

A basin or sea-trial decay rarely starts at its first sample: the vessel is held at its heel for some
seconds (a line, a crane, a hand), then let go, sometimes with a push; a record may also begin after
the release (the logger started late).  The twin must be released where the vessel was, from the
state it had there, or every comparison of the decay is out of phase.

:func:`find_release` needs neither the hold length nor the natural period:

1. the dominant period ``T`` of the record is its spectral peak (the line of the detrended record);
2. rate and acceleration come from a quadratic Savitzky-Golay filter over ``T/6``; the noise ``s`` of
   the record from its second differences (median absolute deviation, floored by the quantisation
   step), and from it the noise of both estimates through the filter's coefficients;
3. free motion begins where the acceleration, or the change of rate from the rate the record starts
   with (a drift during the hold), exceeds ``k`` times its noise and 5 % of its largest value, for at
   least a quarter of ``T/6`` in a row;
4. the instant is refined by a broken-line fit: a straight line (the hold, drift included) up to the
   release, the line plus a cubic in ``t - t_r`` (rest or push, then the restoring acceleration) after
   it, over about half a period around the coarse instant; ``t_r`` is the least-squares minimum.  A
   "hold" whose line drifts at more than a tenth of the motion's largest rate is not one: near a zero
   crossing free motion is itself nearly a straight line.

A record whose best break is its first samples is "in motion" (released at or before its start).
The uncertainty of ``t_r`` is where the fit's residual grows by one noise variance (``delta SSE = s^2``).
The caller trims the record a little after ``t_r`` (:attr:`Release.start_s`): a twin started from the
*measured* state slightly after the release is right, one started before it (while the vessel was still
held) is out of phase by the difference.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from vtwin.base.errors import VtwinError

__all__ = ["Release", "ReleaseError", "find_release"]

K_NOISE = 8.0  # exceedance of the filter's noise that marks motion (false alarms ~1e-15 per sample if Gaussian)
FRACTION_OF_PEAK = 0.05  # ... and of the record's own largest acceleration (a bump in the hold is not a release)
HOLD_RATE_FRACTION = 0.1  # a hold drifts at less than this fraction of the free motion's largest rate
SG_FRACTION_OF_PERIOD = 1.0 / 6.0  # Savitzky-Golay window, in periods


class ReleaseError(VtwinError):
    """A decay record in which no free motion can be found."""


@dataclass(frozen=True)
class Release:
    """The release found in a decay record.

    Attributes
    ----------
    t_s : float
        Release instant, s (record time).
    held_s : float
        Time from the first sample to the release, s (0 when the record begins in motion).
    sd_s : float
        Standard uncertainty of ``t_s``, s.
    start_s : float
        Where to start the comparison: ``t_s`` plus two uncertainties and two samples (never before the
        first sample), s.
    value : float
        Value of the record at the release (the hold line), in the record's unit.
    rate : float
        Rate just after the release (hold drift plus push), the record's unit per s.
    period_s : float
        Dominant period of the record, s.
    noise : float
        Noise standard deviation of the record.
    in_motion : bool
        True when no hold is seen: the record begins in free motion.
    """

    t_s: float
    held_s: float
    sd_s: float
    start_s: float
    value: float
    rate: float
    period_s: float
    noise: float
    in_motion: bool

    def to_json(self) -> dict:
        return {k: (bool(v) if isinstance(v, bool) else float(v)) for k, v in asdict(self).items()}


def _dominant_period(t, y) -> float:
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1)
    yy = y - np.polyval(np.polyfit(t - t[0], y, 1), t - t[0])
    spec = np.abs(np.fft.rfft(yy * np.hanning(n))) ** 2
    f = np.fft.rfftfreq(n, dt)
    ok = f >= 2.0 / (t[-1] - t[0])  # at least two cycles in the record
    if not np.any(ok & (spec > 0)):
        raise ReleaseError("the record holds no oscillation (flat, or shorter than two cycles of any period)")
    i = int(np.flatnonzero(ok)[np.argmax(spec[ok])])
    if 0 < i < f.size - 1:  # parabolic peak interpolation on the log power
        a, b, c = np.log(spec[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den < 0 else 0.0
        return 1.0 / (f[i] + shift * (f[1] - f[0]))
    return 1.0 / f[i]


def _noise_sd(y) -> float:
    d2 = np.diff(y, 2)
    s = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    steps = np.abs(np.diff(y))
    steps = steps[steps > 0]
    q = float(steps.min()) if steps.size else 0.0
    return max(s, q / math.sqrt(12.0), 1e-12 * (float(np.max(np.abs(y))) + 1e-300))


def _broken_line_sse(tt, yy, tau):
    h = np.clip(tt - tau, 0.0, None)
    X = np.column_stack([np.ones_like(tt), tt, h, h * h, h ** 3])
    coef, *_ = np.linalg.lstsq(X, yy, rcond=None)
    r = yy - X @ coef
    return float(r @ r), coef


def find_release(t_s, y, *, period_s: float | None = None) -> Release:
    """Find the instant free motion starts in a decay record (module docstring).

    Parameters
    ----------
    t_s : array_like (n,)
        Sample times, s, increasing (uniform or nearly).
    y : array_like (n,)
        The decaying DOF (roll in rad, heave in m, ...).
    period_s : float, optional
        Natural period of the DOF, s; default: the record's dominant period.

    Returns
    -------
    Release

    Raises
    ------
    ReleaseError
        Fewer than 32 finite samples, no oscillation, or no free motion anywhere in the record.
    """
    from scipy.signal import savgol_coeffs, savgol_filter

    t = np.asarray(t_s, float)
    y = np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 32:
        raise ReleaseError(f"{t.size} finite samples; a release needs at least 32")
    dt = float(np.median(np.diff(t)))
    T = float(period_s) if period_s else _dominant_period(t, y)
    w = max(5, int(round(SG_FRACTION_OF_PERIOD * T / dt)) | 1)
    if w >= t.size:
        raise ReleaseError(f"the record ({t[-1] - t[0]:.3g} s) is shorter than a sixth of its period ({T:.3g} s)")
    s = _noise_sd(y)
    v = savgol_filter(y, w, 2, deriv=1, delta=dt, mode="interp")
    a = savgol_filter(y, w, 2, deriv=2, delta=dt, mode="interp")
    s_v = s * float(np.linalg.norm(savgol_coeffs(w, 2, deriv=1, delta=dt)))
    s_a = s * float(np.linalg.norm(savgol_coeffs(w, 2, deriv=2, delta=dt)))
    v0 = float(np.median(v[:w]))
    za = np.abs(a) / max(K_NOISE * s_a, FRACTION_OF_PEAK * float(np.max(np.abs(a))))
    dv = np.abs(v - v0)
    zv = dv / max(K_NOISE * s_v, FRACTION_OF_PEAK * float(np.max(dv)))
    moving = (np.maximum(za, zv) > 1.0).astype(int)
    run = max(2, w // 4)
    counts = np.convolve(moving, np.ones(run, int), "valid")  # samples in motion among run in a row
    hits = np.flatnonzero(counts == run)
    if hits.size == 0:
        raise ReleaseError("no free motion found: the record stays within its noise of a straight line")
    i1 = int(hits[0])
    # broken-line refinement over about half a period around the coarse instant
    lo, hi = max(0, i1 - 3 * w), min(t.size, i1 + 2 * w)
    tt, yy = t[lo:hi] - t[lo], y[lo:hi]
    cand = np.arange(max(lo, i1 - 2 * w), min(hi - 3, i1 + w)) - lo
    sse = np.array([_broken_line_sse(tt, yy, tt[j])[0] for j in cand])
    j = int(np.argmin(sse))
    tau = float(tt[cand[j]])
    if 0 < j < cand.size - 1:  # parabolic refinement between samples
        a3, b3, c3 = sse[j - 1:j + 2]
        den = a3 - 2 * b3 + c3
        if den > 0:
            tau += float(np.clip(0.5 * (a3 - c3) / den, -1.0, 1.0)) * dt
    # uncertainty: where the SSE exceeds its minimum by one noise variance
    above = sse - sse[j] > s * s
    left = np.flatnonzero(above[:j])
    right = np.flatnonzero(above[j + 1:])
    span_l = (j - left[-1]) if left.size else j
    span_r = (right[0] + 1) if right.size else (cand.size - 1 - j)
    sd = max(0.5 * (span_l + span_r) * dt / 2.0, dt / math.sqrt(12.0))
    _, coef = _broken_line_sse(tt, yy, tau)
    t_rel = t[lo] + tau
    # a hold is near rest: a "hold" drifting at more than HOLD_RATE_FRACTION of the motion's largest rate is
    # the record beginning in motion near a zero crossing (there the motion is nearly a straight line)
    in_motion = t_rel - t[0] <= 2 * dt + 2 * sd or abs(coef[1]) > HOLD_RATE_FRACTION * float(np.max(np.abs(v)))
    if in_motion:
        t_rel = float(t[0])
    value = float(coef[0] + coef[1] * (t_rel - t[lo]))
    rate = float(coef[1] + (0.0 if in_motion else coef[2]))
    start = float(t[0]) if in_motion else min(float(t[-1]), t_rel + 2 * sd + 2 * dt)
    return Release(t_s=float(t_rel), held_s=float(t_rel - t[0]), sd_s=float(sd), start_s=start, value=value,
                   rate=rate, period_s=T, noise=s, in_motion=bool(in_motion))
