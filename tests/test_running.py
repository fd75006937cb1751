"""Running window statistics (vtwin.ops.running): the monitor's prefix sums against the window path.

The monitor serves most channels from prefix sums kept along its buffers (issue 16, item 4). These tests
run two monitors side by side on the same samples, one with the prefix sums and one without, through what
moves or breaks a buffer: slides and growth of the arrays, a held-then-accepted gap, a clock restart,
non-finite samples, jittered stamps, a large mean. Every statistic but the W_f-weighted rms must agree to
1e-9 relative (rounding of sums over up to 10^4 samples is ~1e-13; the margin is for the variance, a
difference of two sums); the weighted rms is the filtered stream's (module docstring), checked against
the closed form on sines instead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtwin.hydro.vessel import load_vessel
from vtwin.ops.criteria import iso2631_wf, load_criteria
from vtwin.ops.monitor import MonitorConfig, MotionMonitor, weighted_rms
from vtwin.ops.running import RunningChannel

VESSEL = load_vessel("wtiv")
CRITERIA = load_criteria(None)


def _pair(window_s):
    cfg = MonitorConfig(window_s=window_s, stale_after_s=2.0, min_fill=0.5)
    fast, slow = MotionMonitor(VESSEL, CRITERIA, cfg), MotionMonitor(VESSEL, CRITERIA, cfg)
    slow._runner = lambda location, channel: None  # the window path for every channel
    return fast, slow


def _signals(t, rng):
    ph = 2 * np.pi * t / 8.0
    n = t.shape[0]
    P = np.zeros((n, 6))
    P[:, 0] = 100.0 + 0.1 * np.sin(0.3 * ph)  # a large mean: the variance must not cancel against it
    P[:, 2] = 0.5 * np.sin(ph)
    P[:, 3] = 0.05 * np.sin(ph) + 0.01 * rng.standard_normal(n)
    P[:, 4] = 0.02 * np.cos(1.3 * ph)
    P[:, 5] = 3.0 + 0.01 * np.sin(ph)
    F = {p: np.column_stack([0.1 * np.sin(0.7 * ph), 9.81 * P[:, 3],
                             9.81 + 0.3 * np.sin(ph) + 0.05 * rng.standard_normal(n)]) for p in VESSEL.points}
    return P, F


def _count_served(monkeypatch):
    """A counter of the statistics the prefix sums gave (so that equality is not that of one path)."""
    n = [0]
    orig = RunningChannel.statistics

    def counted(self, *a):
        n[0] += 1
        return orig(self, *a)
    monkeypatch.setattr(RunningChannel, "statistics", counted)
    return n


def _compare(fast_reports, slow_reports):
    """Largest relative difference per statistic; asserts the levels and the NO_DATA pattern agree."""
    worst = {}
    compared = 0
    for ra, rb in zip(fast_reports, slow_reports):
        assert ra.t_s == rb.t_s and ra.filled_s == rb.filled_s
        for a, b in zip(ra.results, rb.results):
            assert a.name == b.name
            if a.criterion.statistic == "msi_iso":
                continue  # the filtered stream against the window's transform: test_weighted_rms_*
            assert a.level == b.level, (ra.t_s, a.name, a.value, b.value)
            if b.value is None:
                assert a.value is None, (ra.t_s, a.name)
                continue
            rel = abs(a.value - b.value) / max(abs(b.value), 1e-300)
            worst[a.criterion.statistic] = max(worst.get(a.criterion.statistic, 0.0), rel)
            compared += 1
    return worst, compared


@pytest.mark.parametrize("rate_hz,window_s", [
    (20.0, 30.0), (7.0, 20.0), pytest.param(50.0, 20.0, marks=pytest.mark.slow)])
def test_prefix_sums_equal_the_window_path_live(rate_hz, window_s, monkeypatch):
    """Sample by sample (the node's path) through jitter, slides, a gap, NaN axes and a clock restart."""
    served = _count_served(monkeypatch)
    rng = np.random.default_rng(int(rate_hz))
    n = int(8 * window_s * rate_hz)  # many slides of the arrays
    t = np.arange(n) / rate_hz + 0.02 / rate_hz * rng.standard_normal(n)
    t.sort()
    t[n // 3:] += 3.0  # a gap longer than max_gap_s: the sample after it is held, then accepted
    t[2 * n // 3:] -= t[2 * n // 3] - 5.0  # the clock restarts from 5 s (a replay started again)
    P, F = _signals(t, rng)
    bad = rng.choice(n, 12, replace=False)
    for p in F:
        F[p][bad, 0] = np.nan  # one axis missing: the sample is kept, that channel's window is not finite
    fast, slow = _pair(window_s)
    reps = ([], [])
    every = max(int(rate_hz * 1.3), 1)
    for i in range(n):
        for m in (fast, slow):
            m.add_pose(t[i], P[i])
            for p in VESSEL.points:
                m.add_imu(p, t[i], F[p][i], (0.0, 0.0, 0.0))
        if i % every == 0:
            for k, m in enumerate((fast, slow)):
                reps[k].append(m.evaluate(t[i] - 0.3 / rate_hz))
    assert fast.malformed == slow.malformed and fast.malformed["pose"]["clock_restart"] == 1
    assert fast._pose.shifted > 5 * len(fast._pose)  # the arrays slid many times
    worst, compared = _compare(*reps)
    assert compared > 1000 and served[0] > 0.5 * compared / 4  # most channels from the prefix sums
    assert max(worst.values()) < 1e-9, worst


def test_prefix_sums_equal_the_window_path_in_batches(monkeypatch):
    """The offline path (batches of uneven size) gives the window path's statistics too."""
    served = _count_served(monkeypatch)
    rng = np.random.default_rng(7)
    rate_hz, window_s = 10.0, 120.0
    n = int(2400 * rate_hz)
    t = np.arange(n) / rate_hz
    P, F = _signals(t, rng)
    cuts = [0]
    while cuts[-1] < n:
        cuts.append(min(n, cuts[-1] + int(rng.integers(1, 900))))
    reps = _feed_batches(window_s, t, P, F, cuts)
    worst, compared = _compare(*reps)
    assert compared > 1000 and served[0] > 0.5 * compared / 4 and max(worst.values()) < 1e-9, worst


def _feed_batches(window_s, t, P, F, cuts, after=None):
    """A prefix-sum and a window-path monitor fed the same batches rows cuts[k]..cuts[k+1], each evaluated
    after its batch; ``after()`` runs after every batch.  Returns their reports."""
    fast, slow = _pair(window_s)
    reps = ([], [])
    for i, j in zip(cuts[:-1], cuts[1:]):
        for k, m in enumerate((fast, slow)):
            m.add_pose_batch(t[i:j], P[i:j])
            for p in VESSEL.points:
                m.add_imu_batch(p, t[i:j], F[p][i:j], np.zeros((j - i, 3)))
            reps[k].append(m.evaluate(t[j - 1]))
        if after is not None:
            after()
    return reps


class _Buf:
    """The buffer attributes RunningChannel reads."""

    def __init__(self, t, x):
        self.t, self.v = t, x[:, None]
        self.start, self.end, self.shifted, self.restarts = 0, t.shape[0], 0, 0


@pytest.mark.parametrize("period_s,window_s,rate_hz", [(8.0, 60.0, 20.0), (6.3, 300.0, 10.0),
                                                       (3.0, 120.0, 50.0), (12.0, 600.0, 10.0)])
def test_weighted_rms_of_a_sine_is_the_closed_form(period_s, window_s, rate_hz):
    """The filtered stream's rms over a window is A/sqrt2 |W_f(1/T)| within 0.1 % once the filter has
    settled (100 s before the window), also where the window holds no whole number of periods: there the
    window's own transform (weighted_rms) leaks, -4.2 % for 7.5 periods of 8 s in 60 s."""
    n = int((window_s + 100.0) * rate_hz)
    t = np.arange(n) / rate_hz
    x = 0.3 * np.sin(2 * np.pi * t / period_s)
    rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
    rc.sync(_Buf(t, x))
    i0 = n - int(window_s * rate_hz)
    truth = 0.3 / math.sqrt(2) * abs(iso2631_wf(1.0 / period_s))
    assert rc.weighted_rms(t, i0, n) == pytest.approx(truth, rel=1e-3)
    if (period_s, window_s) == (8.0, 60.0):
        assert weighted_rms(t[i0:], x[i0:]) / truth - 1 < -0.03


def test_weighted_rms_is_left_to_the_window_where_the_filter_cannot_give_it():
    """A stream slower than the filter's 2 Hz, or a window whose steps are not the filter's: None (the
    monitor then weights the window's transform)."""
    t = np.arange(400) / 1.5
    rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
    rc.sync(_Buf(t, np.sin(t)))
    assert rc.weighted_rms(t, 100, 400) is None and rc.statistics(t, 100, 400).rms > 0
    t = np.arange(4000) / 20.0
    t[3000:] += 30.0  # a 30 s gap inside the window: its mean step is 4 % off the filter's
    rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
    rc.sync(_Buf(t, np.sin(t)))
    assert rc.weighted_rms(t, 2500, 4000) is None and rc.weighted_rms(t, 1000, 2500) is not None


def test_a_change_of_rate_restarts_the_filter():
    """50 Hz, then 1 kHz (the benchmark's sweep): the filter restarts at the new rate, and a window of the new
    rate only is weighted by it (within 0.5 % of the closed form, the filter settled 100 s) whatever the
    chunks the rows came in."""
    t = np.concatenate([np.arange(3000) / 50.0, 60.0 + np.arange(1, 160001) / 1000.0])
    x = 0.3 * np.sin(2 * np.pi * t / 7.0)
    truth = 0.3 / math.sqrt(2) * abs(iso2631_wf(1.0 / 7.0))
    got = []
    for chunks in ([t.shape[0]], [3000, 5, 17, 1000, 64, 10**6]):  # the last chunk: to the end
        rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
        buf = _Buf(t, x)
        end = 0
        for c in chunks:
            end = min(end + c, t.shape[0])
            buf.end = end
            rc.sync(buf)
        assert rc.step == pytest.approx(1e-3, rel=1e-6) and 3000 < rc.y_from < 3100
        i0 = t.shape[0] - 60000
        got.append(rc.weighted_rms(t, i0, t.shape[0]))
        assert rc.weighted_rms(t, 2000, 10000) is None  # rows of both rates: the window's own transform
    assert got[0] == pytest.approx(truth, rel=5e-3) and got[1] == pytest.approx(got[0], rel=1e-12)  # sums: rounding


def test_a_spike_affects_only_the_windows_that_hold_it(monkeypatch):
    """One acc_z sample of 1e12 m/s^2 and one pose sample 1e9 m off (issue 16: one bad sample affects at most
    its stream's window): the windows holding them are computed from the window, as before; the later ones
    come from the prefix sums again and equal the window path (the spike left no overflow and no lost
    precision behind it)."""
    served = _count_served(monkeypatch)
    rng = np.random.default_rng(3)
    rate_hz, window_s = 10.0, 30.0
    n = int(200 * rate_hz)
    t = np.arange(n) / rate_hz
    P, F = _signals(t, rng)
    P[300, 2] = 1e9
    for p in F:
        F[p][300, 2] = 1e12
    counts = []
    reps = _feed_batches(window_s, t, P, F, list(range(0, n + 1, 50)), after=lambda: counts.append(served[0]))
    # the evaluations whose windows hold the spike (rows 300-349 come in the 7th batch) take fewer channels
    # from the prefix sums; 150 s after it, as many as before it again, and equal to the window path's
    per_eval = np.diff(counts)
    assert per_eval[5] < per_eval[3] and per_eval[6] < per_eval[3]
    assert per_eval[-1] == per_eval[3] > 20
    worst, compared = _compare(*reps)
    assert max(worst.values()) < 1e-9, worst


@pytest.mark.parametrize("period_s,window_s,rate_hz,phase", [(8.0, 60.0, 20.0, 0.0), (12.0, 60.0, 10.0, 0.5),
                                                             (3.0, 60.0, 50.0, 2.0), (20.0, 120.0, 10.0, 0.3)])
def test_windows_in_the_filters_start_transient_are_left_to_the_window(period_s, window_s, rate_hz, phase):
    """A window starting less than FILTER_SETTLE_S after the filter's start gets None (the monitor weights its
    transform: a cold start costs -5 % to +2 % on these windows of 60-120 s); from FILTER_SETTLE_S on, the
    filtered rms is the closed form within 0.1 % (seen < 0.06 %)."""
    from vtwin.ops.running import FILTER_SETTLE_S

    t = np.arange(int((FILTER_SETTLE_S + window_s + 10) * rate_hz)) / rate_hz
    x = 0.3 * np.sin(2 * np.pi * t / period_s + phase)
    rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
    rc.sync(_Buf(t, x))
    n_w = int(window_s * rate_hz)
    assert rc.weighted_rms(t, 0, n_w) is None
    assert rc.weighted_rms(t, int((FILTER_SETTLE_S - 1) * rate_hz), int((FILTER_SETTLE_S - 1) * rate_hz) + n_w) is None
    i0 = int(FILTER_SETTLE_S * rate_hz)
    truth = 0.3 / math.sqrt(2) * abs(iso2631_wf(1.0 / period_s))
    assert rc.weighted_rms(t, i0, i0 + n_w) == pytest.approx(truth, rel=1e-3)


def test_a_long_window_holding_the_start_transient_is_filtered_within_the_tolerance():
    """A 20-min window from the filter's cold start (the monitor's first window): filtered, within
    FILTER_TRANSIENT_TOL of the closed form (8 s sine, 20 Hz: the largest transient of the settle test)."""
    from vtwin.ops.running import FILTER_TRANSIENT_TOL

    t = np.arange(int(1210 * 20.0)) / 20.0
    x = 0.3 * np.sin(2 * np.pi * t / 8.0)
    rc = RunningChannel(lambda b, i, j: b.v[i:j, 0], weighted=True)
    rc.sync(_Buf(t, x))
    got = rc.weighted_rms(t, 0, int(1200 * 20.0))
    truth = 0.3 / math.sqrt(2) * abs(iso2631_wf(1.0 / 8.0))
    assert got is not None and abs(got / truth - 1) < FILTER_TRANSIENT_TOL
