"""Window statistics of a monitor channel by prefix sums: the cost of an evaluation no longer grows with
the window (issue 16, item 4: a 1200 s window at 50 Hz took 49 ms per evaluation, most of it spent
recomputing the same sums over 60,000 samples ten times a second).

A :class:`RunningChannel` follows one channel of one :class:`vtwin.ops.monitor` sample buffer. At each
evaluation it derives the channel's values of the rows appended since the last one (vectorised, the
formulas of ``MotionMonitor._compute_channel``) and extends, in arrays aligned with the buffer's:

- prefix sums of ``x - ref`` and ``(x - ref)^2`` (``ref`` a recent value of the channel, so that the
  variance does not cancel against a large mean),
- prefix sums of the forward differences ``dx/dt`` and their squares (the spectral ``tz_s``),
- the maxima and minima of blocks of :data:`BLOCK` rows (``max_abs``: two partial blocks and the block
  maxima between them),
- with ``weighted``: the ISO 2631-1 W_f-weighted signal, by the digital filter of
  :func:`vtwin.ops.criteria.iso2631_wf_sos` run along the stream, and the prefix sums of its square.

The statistics of the window rows ``[i0, i1)`` are then differences of two prefix values, and they equal
:func:`vtwin.ops.monitor.window_statistics` of the same samples to rounding (``tests/test_monitor.py``),
except ``weighted_rms``, which is the rms of the filtered stream over the window (the standard's
time-domain definition, ISO 2631-1 Annex A) where ``window_statistics`` weights the window's own Fourier
transform: the filtered one is within 0.1 % of the closed form on a sine once the filter has settled,
where the transform of a window holding no whole number of periods is up to 4 % low (the tests). The
filter's step is the median of the stream's first :data:`FILTER_START` steps; a lasting change of rate
(the median of the last :data:`RATE_ROWS` steps more than :data:`RATE_TOL` off) restarts it after that row.
Whatever the prefix sums cannot give exactly, the caller computes from the window as before: a window
holding a non-finite value or one more than :data:`LIMIT` from the reference (or a difference quotient
beyond LIMIT per second: a sum of 10^5 squares of 10^6 still leaves the variance of a later window good
to ~1e-7 relative, and nothing overflows), or (weighted) one that begins before the filter's (re)start or
whose mean step differs by more than 1 % from the filter's (a gap).

Buffers slide their rows to the front or grow (``_Buffer._room``); ``shifted`` counts the rows slid
off, and the running arrays slide with them (the prefix sums are then summed anew from the rows kept:
amortised O(1) per sample, and the reference value follows the channel). A stream restart
(``_Buffer.restarts``) starts everything again, the filter included. Live and offline paths evaluate
the same rows with the same arithmetic except where a prefix sum was started, so their statistics
agree to about 1e-15 relative; the filter runs sample by sample in both, so its output is the same
whatever the chunks.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal as sp_signal

from vtwin.ops.criteria import ChannelStatistics, iso2631_wf_sos

__all__ = ["BLOCK", "FILTER_START", "RunningChannel"]

BLOCK = 256  # rows per max/min block: a query reads at most 2 * BLOCK rows and n / BLOCK block values
FILTER_START = 9  # samples whose median step fixes the W_f filter's sampling interval
MIN_FILTER_RATE_HZ = 2.0  # iso2631_wf_sos's bound (the W_f band reaches 0.63 Hz)
LIMIT = 1e6  # largest |x - ref| (SI) and |dx/dt| a row may have to enter the sums (module docstring)
RATE_ROWS, RATE_TOL = 64, 0.05  # a rate change: the mean of 64 steps 5 % off (a 10 % jitter averages to ~1 %)
_STEP_TOL = 0.01  # a window whose mean step is further than this from the filter's: computed from the window
FILTER_SETTLE_S = 20.0
FILTER_TRANSIENT_S, FILTER_TRANSIENT_TOL = 3.0, 0.005
"""A window starting less than FILTER_SETTLE_S after the filter's start or restart holds its start transient:
on sines of 3-20 s period at 10-50 Hz a cold start costs -9 % to +2 % of the rms of a 30-120 s window
(error x window length <= 2.8 s: FILTER_TRANSIENT_S), 1 % from 5 s, < 0.06 % from 20 s.  Such a window is
weighted by the filter only if it is long enough for that to stay within FILTER_TRANSIENT_TOL (600 s), else
from its own transform (tests/test_running.py)."""
_TWO_PI = 2.0 * math.pi


class RunningChannel:
    """Prefix sums of one channel along its buffer (module docstring).

    Parameters
    ----------
    derive : callable
        ``derive(buf, i0, i1) -> ndarray (i1 - i0,)``: the channel's values of buffer rows ``i0 .. i1 - 1``.
    weighted : bool
        Also run the W_f filter (``acc_z``).
    """

    def __init__(self, derive, *, weighted: bool = False):
        self.derive = derive
        self.weighted = weighted
        self.shifted = 0
        self.restarts = 0
        self._clear(0)

    def _clear(self, cap: int) -> None:
        self.end = 0  # rows [0, end) hold derived values
        self.base = 0  # prefix sums start at this row (rows before it were slid off or are another stream's)
        self.fresh = True  # the next rows start the prefix sums
        self.ref = 0.0
        self.x = np.empty(cap)
        self.bad = np.empty(cap)  # prefix count of non-finite values
        self.c1 = np.empty(cap)
        self.c2 = np.empty(cap)
        self.d1 = np.empty(cap)  # prefix sums of the difference of row i with row i - 1, stored at i
        self.d2 = np.empty(cap)
        self.y = np.empty(cap) if self.weighted else None
        self.cy = np.empty(cap) if self.weighted else None
        self.zi = None  # filter state after row end - 1
        self.sos = None
        self.step = None
        self.y_from = None  # first row the filter has run on (None: not started)
        self.unfilterable = False  # the stream's rate is too low for the digital filter
        self.last_in = 0.0  # last usable filter input (held over one that is not)
        self.fref = 0.0  # the filter's first input
        self.bmax = np.empty(cap // BLOCK + 1)
        self.bmin = np.empty(cap // BLOCK + 1)

    # ------------------------------------------------------------------ following the buffer
    def sync(self, buf) -> None:
        """Slide with the buffer, then derive the rows appended since the last call."""
        cap = buf.t.shape[0]
        if buf.restarts != self.restarts:  # the rows before buf.start belong to the stream before its restart
            self.restarts, self.shifted = buf.restarts, buf.shifted
            self._clear(cap)
            self.end = self.base = buf.start
        d = buf.shifted - self.shifted
        if d:
            self.shifted = buf.shifted
            self._slide(buf.t, d, cap)
        elif self.x.shape[0] < cap:
            self._grow(cap)
        if buf.end > self.end:
            self._extend(buf, self.end, buf.end)

    def _grow(self, cap: int) -> None:
        for name in ("x", "bad", "c1", "c2", "d1", "d2", "y", "cy"):
            a = getattr(self, name)
            if a is not None:
                b = np.empty(cap)
                b[:self.end] = a[:self.end]
                setattr(self, name, b)
        self.bmax = np.resize(self.bmax, cap // BLOCK + 1)
        self.bmin = np.resize(self.bmin, cap // BLOCK + 1)

    def _slide(self, t, d: int, cap: int) -> None:
        """The buffer slid ``d`` rows off its front: keep the derived values of the rows that remain and sum
        the prefixes anew from them."""
        keep = self.end - d
        if keep <= 0:
            self._clear(cap)  # every derived row was dropped unused: start again (the filter too)
            return
        lo = max(self.base - d, 0)  # the first kept row that is ours
        x = np.empty(cap)
        x[:keep] = self.x[d:self.end]
        filt = None
        if self.weighted and self.y_from is not None:
            y = np.empty(cap)
            y[:keep] = self.y[d:self.end]
            filt = (y, self.zi, self.sos, self.step, self.last_in, max(self.y_from - d, 0), self.fref)
        unfilterable = self.unfilterable
        self._clear(cap)
        self.x, self.end, self.base, self.unfilterable = x, keep, lo, unfilterable
        if filt is not None:
            self.y, self.zi, self.sos, self.step, self.last_in, self.y_from, self.fref = filt
        self._prefix(t, lo, keep)

    def _extend(self, buf, i0: int, i1: int) -> None:
        self.x[i0:i1] = self.derive(buf, i0, i1)
        self.end = i1
        if self.weighted and self._filter(buf.t, i0, i1):
            i0 = self.base  # the filter started now, from the base row: its prefix sums from there
            self.fresh = True
        if self.fresh:
            self.base = i0
        self._prefix(buf.t, i0, i1)

    def _filter(self, t, i0: int, i1: int) -> bool:
        """Run the W_f filter over rows [i0, i1); True if it started now (from the base row)."""
        started = False
        if self.y_from is None:
            if self.unfilterable or i1 - self.base < FILTER_START:
                return False
            step = float(np.median(np.diff(t[self.base:self.base + FILTER_START])))
            if not (step > 0 and 1.0 / step > MIN_FILTER_RATE_HZ):
                self.unfilterable = True  # the window's own transform weights it (the caller)
                return False
            self.y_from, self.step, started = self.base, step, True
            i0 = self.base
            self.sos = iso2631_wf_sos(1.0 / step)
            x0 = self.x[i0]
            self.last_in = self.fref = float(x0) if math.isfinite(x0) else 0.0
            # steady state for the first value: a constant offset (an IMU's bias) gives no transient
            self.zi = sp_signal.sosfilt_zi(self.sos) * self.last_in
        while i0 < i1:
            # a lasting change of the sampling rate (the median of the RATE_ROWS steps ending at a row more
            # than RATE_TOL off the filter's; a gap or jitter moves the median little) restarts the filter
            # after that row: decided row by row from the stamps, so the same whatever the chunks; windows
            # holding rows before the restart are weighted from their own transform until they have passed
            e0 = max(i0, self.y_from + RATE_ROWS)
            cut, step = i1, None
            if e0 < i1:
                m = (t[e0:i1] - t[e0 - RATE_ROWS:i1 - RATE_ROWS]) / RATE_ROWS  # the mean first: cheap
                cand = np.flatnonzero(np.abs(m - self.step) > RATE_TOL * self.step)
                if cand.shape[0]:
                    steps = np.diff(t[e0 - RATE_ROWS:i1])  # steps ending at rows e0 - RATE_ROWS + 1 .. i1 - 1
                    med = np.median(np.lib.stride_tricks.sliding_window_view(steps, RATE_ROWS)[cand], axis=1)
                    hit = np.flatnonzero(np.abs(med - self.step) > RATE_TOL * self.step)
                    if hit.shape[0]:
                        cut, step = e0 + int(cand[hit[0]]) + 1, float(med[hit[0]])
            self._run(i0, cut)
            if step is not None:
                if not (step > 0 and 1.0 / step > MIN_FILTER_RATE_HZ):
                    self.y_from, self.unfilterable = None, True  # too slow now: weighted by the window
                    return started
                self.y_from, self.step = cut, step
                self.sos = iso2631_wf_sos(1.0 / step)
                self.zi = sp_signal.sosfilt_zi(self.sos) * self.last_in
            i0 = cut
        return started

    def _run(self, i0: int, i1: int) -> None:
        """The filter over rows [i0, i1), holding the last usable input over one that is not (non-finite, or
        more than LIMIT from the filter's first input: a spike must not ring through its memory)."""
        if i1 <= i0:
            return
        u = self.x[i0:i1].copy()
        with np.errstate(invalid="ignore"):
            fin = np.isfinite(u) & (np.abs(u - self.fref) <= LIMIT)
        if not fin.all():
            idx = np.where(fin, np.arange(u.shape[0]), -1)
            np.maximum.accumulate(idx, out=idx)
            u = np.where(idx >= 0, u[np.maximum(idx, 0)], self.last_in)
        self.y[i0:i1], self.zi = sp_signal.sosfilt(self.sos, u, zi=self.zi)
        self.last_in = float(u[-1])

    def _prefix(self, t, i0: int, i1: int) -> None:
        """Prefix sums and block extrema of rows [i0, i1); from row i0 anew when ``fresh``."""
        x = self.x[i0:i1]
        restart = self.fresh
        self.fresh = False
        if restart:
            f = np.isfinite(x)
            self.ref = float(x[f][0]) if f.any() else 0.0
        # usable rows: finite and within LIMIT of the reference (so that no square overflows and no outlier
        # spoils the precision of the sums of the windows after it); a window holding another row, or a
        # difference quotient beyond LIMIT / s, is computed from the window instead
        with np.errstate(invalid="ignore"):
            fin = np.isfinite(x) & (np.abs(x - self.ref) <= LIMIT)
        xf = np.where(fin, x, self.ref)
        if restart:
            b0 = c1 = c2 = d1 = d2 = cy = 0.0
        else:
            b0, c1, c2 = self.bad[i0 - 1], self.c1[i0 - 1], self.c2[i0 - 1]
            d1, d2 = self.d1[i0 - 1], self.d2[i0 - 1]
            cy = self.cy[i0 - 1] if self.weighted else 0.0
        r = xf - self.ref
        self.c1[i0:i1] = c1 + np.cumsum(r)
        self.c2[i0:i1] = c2 + np.cumsum(r * r)
        lo = i0 + 1 if restart else i0  # the base row has no predecessor
        dd = np.zeros(i1 - i0)
        if i1 > lo:
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                q = (self.x[lo:i1] - self.x[lo - 1:i1 - 1]) / (t[lo:i1] - t[lo - 1:i1 - 1])
                good = np.abs(q) <= LIMIT
            fin[lo - i0:] &= good
            dd[lo - i0:] = np.where(good, q, 0.0)
        self.bad[i0:i1] = b0 + np.cumsum(~fin)
        self.d1[i0:i1] = d1 + np.cumsum(dd)
        self.d2[i0:i1] = d2 + np.cumsum(dd * dd)
        if self.weighted:
            if self.y_from is not None:  # the filter starts at the base row (_filter), so rows i0.. all have y
                y = np.clip(self.y[i0:i1], -LIMIT, LIMIT)  # bounded anyway: its input is (_run)
                self.cy[i0:i1] = cy + np.cumsum(y * y)
            else:
                self.cy[i0:i1] = 0.0
        # extrema of the blocks these rows completed (a query only reads blocks wholly inside its window)
        for b in range(i0 // BLOCK, i1 // BLOCK):
            seg = self.x[max(b * BLOCK, self.base):(b + 1) * BLOCK]
            segf = seg[np.isfinite(seg)]
            self.bmax[b] = segf.max() if segf.shape[0] else -math.inf
            self.bmin[b] = segf.min() if segf.shape[0] else math.inf

    # ------------------------------------------------------------------ queries
    def _sum(self, c, i0: int, i1: int) -> float:
        """Sum of the rows [i0, i1) of the prefix array c."""
        return float(c[i1 - 1] - (c[i0 - 1] if i0 > self.base else 0.0))

    def finite(self, i0: int, i1: int) -> bool:
        """No non-finite value in rows [i0, i1)."""
        return self._sum(self.bad, i0, i1) == 0

    def covers(self, i0: int) -> bool:
        return i0 >= self.base

    def max_abs(self, i0: int, i1: int) -> float:
        b0, b1 = -(-i0 // BLOCK), i1 // BLOCK
        if b1 <= b0:
            seg = self.x[i0:i1]
            return float(max(seg.max(), -seg.min()))
        parts_max = [self.bmax[b0:b1].max()]
        parts_min = [self.bmin[b0:b1].min()]
        for seg in (self.x[i0:b0 * BLOCK], self.x[b1 * BLOCK:i1]):
            if seg.shape[0]:
                parts_max.append(seg.max())
                parts_min.append(seg.min())
        return float(max(max(parts_max), -min(parts_min)))

    def statistics(self, t, i0: int, i1: int) -> ChannelStatistics | None:
        """:func:`vtwin.ops.monitor.window_statistics` of rows [i0, i1) (``t`` the buffer's stamps); None with
        fewer than 2 rows. The caller has checked :meth:`finite` and :meth:`covers`."""
        n = i1 - i0
        if n < 2:
            return None
        s1 = self._sum(self.c1, i0, i1) / n
        var = max(self._sum(self.c2, i0, i1) / n - s1 * s1, 0.0)
        mean = self.ref + s1
        rms = math.sqrt(var)
        duration = float(t[i1 - 1] - t[i0])
        tz = math.nan
        if n >= 3 and duration > 0 and var > 0:
            m = n - 1  # differences of rows i0 + 1 .. i1 - 1 with their predecessors
            q1 = self._sum(self.d1, i0 + 1, i1) / m
            vd = self._sum(self.d2, i0 + 1, i1) / m - q1 * q1
            if vd > 0:
                tz = _TWO_PI * math.sqrt(var / vd)
        wrms = None
        if self.weighted:
            wrms = self.weighted_rms(t, i0, i1)
        return ChannelStatistics(rms=rms, mean=mean, max_abs=self.max_abs(i0, i1), tz_s=tz, n=int(n),
                                 duration_s=duration, weighted_rms=wrms)

    def weighted_rms(self, t, i0: int, i1: int):
        """W_f-weighted rms of rows [i0, i1), or None when the filter cannot give it (not started, started
        inside the window or less than FILTER_SETTLE_S before a window too short to dilute its transient, or a
        window whose mean step is not the filter's)."""
        n = i1 - i0
        if self.y_from is None or i0 < self.y_from or n < 4:
            return None
        if (t[i0] - t[self.y_from] < FILTER_SETTLE_S
                and t[i1 - 1] - t[i0] < FILTER_TRANSIENT_S / FILTER_TRANSIENT_TOL):
            return None
        mean_step = float(t[i1 - 1] - t[i0]) / (n - 1)
        if abs(mean_step - self.step) > _STEP_TOL * self.step:
            return None
        return math.sqrt(max(self._sum(self.cy, i0, i1), 0.0) / n)
