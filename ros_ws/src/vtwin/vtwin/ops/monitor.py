"""Rolling-window motion monitor: samples in, window statistics and criteria levels out.

The core of the ``motion_monitor`` node (issue 4, item 2), in plain Python: the ROS node converts
each message to one call (:meth:`MotionMonitor.add_pose`, :meth:`~MotionMonitor.add_twist`,
:meth:`~MotionMonitor.add_imu`, :meth:`~MotionMonitor.add_probe`) and calls
:meth:`MotionMonitor.evaluate` on a timer; offline tools (replay checks, the viewer) use the batch
methods and :func:`monitor_recording`.

Channels (``docs/conventions.md``, SI)
--------------------------------------
* location ``"vessel"``, from the pose: ``surge``, ``sway``, ``heave`` (m), ``roll``, ``pitch``,
  ``yaw`` (rad), ``inclination`` = arccos(cos(roll) cos(pitch)) (rad, tilt of the deck normal).
* location = a point of the vessel file, from the pose (exact rigid-body kinematics, as
  :func:`vtwin.dynamics.timedomain.point_kinematics`): ``disp_z`` = z + (R r)_z - r_z (m) with r the point's
  rest offset from the CoG; ``vel_z`` (m/s) = zdot + (R (omega_b x r))_z from the twist (linear
  velocity in the world frame, body rates) while the twist is fresh, else the second-order central
  difference (:func:`central_rate`, non-uniform stamps) of ``disp_z``.
* location = a point, from its IMU: ``acc_x``, ``acc_y``, ``acc_z`` = specific force (REP 145,
  body axes, gravity included) minus (0, 0, g), g from the vessel's environment; this is the
  ship-fixed acceleration ``acc_ship`` of :func:`~vtwin.dynamics.timedomain.point_kinematics`. Axes an IMU
  does not measure are NaN and left out; a channel with no finite sample has no data.

Window statistics (:class:`vtwin.ops.criteria.ChannelStatistics`)
-------------------------------------------------------------
Over the samples with ``now_s - window_s <= t <= now_s``: ``rms`` = standard deviation about the
window mean (population, 1/n), ``mean``, ``max_abs`` = max |x|, ``n``, ``duration_s`` = last - first
stamp.  ``tz_s`` is the spectral-moment estimate 2 pi sqrt(var(x) / var(dx/dt)) (= 2 pi sqrt(m0/m2)),
dx/dt by forward differences on the possibly non-uniform stamps (the rate at the mid-stamps).
Chosen over zero-up-crossing counting because (1) it is the definition the frequency-domain
criteria and the operability prediction use, so live and predicted Tz agree by construction; (2) it
has no hysteresis band to tune and needs no full crossings (defined on short windows during
warm-up); (3) it is one vectorised pass.  Its bias from the finite difference is 0.004 % for a 10 s
period at 20 Hz (a sine's difference quotient has amplitude sinc(omega dt / 2) times the true one,
so Tz comes out T (1 + (omega dt)^2 / 24)).  Broadband noise lowers it, as it lowers the counted Tz.

Most channels are served by prefix sums along their buffers (:mod:`vtwin.ops.running`, issue 16): the
same statistics of the same samples to rounding, at a cost that does not grow with the window.

``weighted_rms`` (``acc_z`` only): from the running sums, the rms over the window of the stream through the
ISO 2631-1 W_f digital filter (:mod:`vtwin.ops.running`, the standard's own time-domain definition).  Where
that cannot be had (a stream below 2 Hz, a gap or a change of rate in the window), and in
:func:`weighted_rms`: W_f (:func:`vtwin.ops.criteria.iso2631_wf`) applied in the frequency domain: the window is resampled linearly onto a uniform grid (spacing = median stamp
spacing, point count rounded up to an FFT-friendly size), the mean removed, and
``sqrt(sum_k |X_k|^2 |W_f(f_k)|^2)`` formed with Parseval's normalisation (one-sided, DC dropped).
No taper: leakage moves energy across the weighting where the window holds no whole number of periods
(4 % low for 7.5 periods of 8 s in 60 s, 0.5 % for 47.6 periods of 6.3 s in 300 s); gaps are
bridged by the linear interpolation (which slightly lowers the rms).

Staleness, warm-up, bad input
-----------------------------
A result whose input channel's newest sample is older than ``now_s - stale_after_s`` has level
``STALE`` whatever the data say (never a stale OK); a channel that had data once but has none in the
window is STALE too; a channel never seen gives ``NO_DATA`` (from :mod:`vtwin.ops.criteria`).  Until
the data cover ``min_fill * window_s`` the report says ``warming_up`` and the levels are those of the
partial window.  Malformed samples are rejected and counted per key (``pose``, ``twist``,
``imu/<point>``, ``probe/<name>``) and reason: ``bad_shape``, ``wrong_frame``, ``bad_stamp``
(non-finite), ``inf``, ``nan``, ``non_monotonic`` (stamp before the previous one), ``repeated_stamp``,
``unknown_point``, ``future_stamp``.  The ``add_*`` methods never raise on bad data: they return False.

One sample stamped far ahead (issue 16: one IMU sample 100 s in the future used to move that stream
ahead, so that every good sample after it was refused as non-monotonic and the monitor went blind).
A sample more than ``max_gap_s`` after its stream's previous one is *held*, not yet accepted: the next
sample decides.  Later than the held one, the jump was real (a gap, counted), and the held sample goes
in first; between the previous and the held one, the held sample was an outlier: dropped and counted
as ``future_stamp``.  A genuine gap therefore costs one sample of delay, and a wrong stamp at most
that sample.  A sample more than ``max_gap_s`` *before* its stream's previous one is held the same way as
a possible clock restart (a replay started again, a logger rebooted): when the next sample continues from
it (within ``max_gap_s`` after it), the stream restarted: its old samples are dropped (counted as
``clock_restart``) and the stream goes on from the new time; otherwise the held sample is counted
``non_monotonic``.  The batch path (``add_*_batch``) applies the same rules (live equals replay).

Buffers: one per source, contiguous numpy arrays with amortised O(1) appends (the live samples
are slid to the front, or the capacity doubled, when the end is reached; samples older than the
newest stamp minus ``window_s`` (plus a margin of 5 %, at least 10 s) are dropped then, and those
older than ``now_s - window_s`` at every evaluate).  A contiguous window is a
zero-copy slice, so the statistics need no gather; a classic wrap-around ring would need a
concatenation per evaluate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np
from scipy import fft as sp_fft

from vtwin.ops.criteria import WATCH_CHANNELS, ChannelStatistics, CriteriaSet, CriterionResult, evaluate, iso2631_wf
from vtwin.base.errors import RecordingError, VtwinError
from vtwin.dynamics.leg_impact import IMPACT_CHANNELS as _IMPACT
from vtwin.hydro.vessel import vessel_from_text
from vtwin.ops.running import RunningChannel

__all__ = [
    "VESSEL_CHANNELS", "POINT_CHANNELS", "LEVELS", "MonitorConfigError", "MonitorConfig", "MonitorResult",
    "MonitorReport", "MotionMonitor", "window_statistics", "weighted_rms", "central_rate", "monitor_recording",
]

VESSEL_CHANNELS = ("surge", "sway", "heave", "roll", "pitch", "yaw", "inclination", "impact_h", "impact_v")
POINT_CHANNELS = ("acc_x", "acc_y", "acc_z", "disp_z", "vel_z")
LEVELS = ("OK", "WARN", "ERROR", "NO_DATA", "STALE")
_TWO_PI = 2.0 * math.pi
_MAX_KEYS = 256  # distinct malformed keys kept (unknown point names could otherwise grow it forever)


class MonitorConfigError(VtwinError):
    """A monitor configuration value is out of range."""


@dataclass(frozen=True)
class MonitorConfig:
    """Settings of a :class:`MotionMonitor`.

    Attributes
    ----------
    window_s : float
        Length of the rolling window, s (default 20 min).
    stale_after_s : float
        A channel whose newest sample is older than this (relative to ``now_s``) is STALE, s.
    min_fill : float
        Warm-up until the window's data cover ``min_fill * window_s`` (0..1].
    max_gap_s : float
        A step between consecutive samples of one source larger than this is counted as a gap, s.
    world_frame : str
        Expected frame of pose, twist and probe samples.
    imu_frames : mapping of str to str, optional
        Expected IMU frame per point; by default the point's name (recording/1 schema).
    sea_state_min_s : float
        Shortest probe record (s) the sea state is estimated from (default 600 s, the estimator's:
        ``vtwin.ops.operability.estimate_sea_state``).
    """

    window_s: float = 1200.0
    stale_after_s: float = 2.0
    min_fill: float = 0.9
    max_gap_s: float = 1.0
    world_frame: str = "world"
    imu_frames: Mapping | None = None
    sea_state_min_s: float = 600.0

    def __post_init__(self):
        for name, lo in (("window_s", 0.0), ("stale_after_s", 0.0), ("max_gap_s", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise MonitorConfigError(f"MonitorConfig.{name} = {v!r}: must be a finite number > {lo:g} s")
        if not (isinstance(self.min_fill, (int, float)) and 0.0 < self.min_fill <= 1.0):
            raise MonitorConfigError(f"MonitorConfig.min_fill = {self.min_fill!r}: must be in (0, 1] "
                                     "(fraction of the window)")
        if not (isinstance(self.sea_state_min_s, (int, float)) and self.sea_state_min_s >= 0):
            raise MonitorConfigError(f"MonitorConfig.sea_state_min_s = {self.sea_state_min_s!r}: must be >= 0 s")


@dataclass(frozen=True)
class MonitorResult:
    """One (mode, criterion, location) of a :class:`MonitorReport`.

    Attributes
    ----------
    result : vtwin.ops.criteria.CriterionResult
        What the criteria module computed from the window (its ``level`` is OK/WARN/ERROR/NO_DATA).
    level : str
        ``result.level``, or ``"STALE"`` when an input channel is late (see the module docstring).
    age_s : float or None
        ``now_s`` minus the newest sample of the input channels (the oldest of them), s; None if
        no input channel has ever had data.
    max_gap_s : float or None
        Largest step between samples of the input channels in the window, s.
    channels : tuple of (str, str)
        The (location, channel) pairs the criterion was evaluated from.
    detail : str
        Human-readable reason (criteria detail plus staleness).
    """

    result: CriterionResult
    level: str
    age_s: float | None
    max_gap_s: float | None
    channels: tuple
    detail: str

    @property
    def criterion(self):
        return self.result.criterion

    @property
    def mode(self) -> str:
        return self.result.criterion.mode

    @property
    def location(self) -> str:
        return self.result.location

    @property
    def value(self):
        return self.result.value

    @property
    def limit(self) -> float:
        return self.result.limit

    @property
    def utilisation(self):
        return self.result.utilisation

    @property
    def name(self) -> str:
        """``<mode>/<criterion id>/<location>`` (the DiagnosticStatus name without ``motion_monitor/``)."""
        return f"{self.mode}/{self.result.criterion.id}/{self.location}"


@dataclass
class MonitorReport:
    """Everything one :meth:`MotionMonitor.evaluate` found.

    Attributes
    ----------
    t_s : float
        Evaluation time (``now_s``), s.
    window_s, filled_s : float
        Window length and how much of it the input data cover (min over the channels used), s.
    warming_up : bool
        ``filled_s < min_fill * window_s``.
    results : list of MonitorResult
        One per (mode, criterion, location), in criteria order.
    malformed : dict of str to dict of str to int
        Rejected samples per key and reason (cumulative since the monitor started).
    sea_state : dict or None
        ``vtwin.ops.operability.estimate_sea_state`` of the longest probe record in the window plus
        ``probe`` (name), ``xy_m`` (its position), ``age_s`` and ``resampled`` (stamps with jitter above 1 % of the step
        were interpolated to a uniform grid first); None without probes, with a record shorter
        than ``sea_state_min_s``, or without the estimator.
    samples : dict of str to int
        Accepted samples per key (cumulative).
    gaps : dict of str to int
        Steps larger than ``max_gap_s`` per key (cumulative).
    notes : list of str
        Criteria that match no point of the vessel, sea-state estimation failures.
    """

    t_s: float
    window_s: float
    filled_s: float
    warming_up: bool
    results: list
    malformed: dict
    sea_state: dict | None
    samples: dict = field(default_factory=dict)
    gaps: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def by_mode(self) -> dict:
        """Results grouped by operation mode id (criteria order kept)."""
        out: dict = {}
        for r in self.results:
            out.setdefault(r.mode, []).append(r)
        return out


# ----------------------------------------------------------------------------- statistics
def _dot(a, b) -> float:
    """Inner product of two 1-D arrays without BLAS.

    ``np.dot``/``@`` call a multi-threaded BLAS whose threads spin-wait for a core: on a loaded
    2-core machine a 24,000-point dot measured 5 us idle and up to 8 ms under load; einsum
    stays at about 10 us.
    """
    return np.einsum("i,i->", a, b)


def window_statistics(t, x, *, weighted: bool = False, dt=None) -> ChannelStatistics | None:
    """Statistics of one channel over a window (see the module docstring for the definitions).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Strictly increasing stamps, s.
    x : ndarray, shape (n,)
        Finite samples, SI.
    weighted : bool
        Also compute the ISO 2631-1 W_f weighted rms (for vertical acceleration, m/s^2).
    dt : ndarray, shape (n - 1,), optional
        ``numpy.diff(t)`` if already at hand (channels sharing stamps share it).

    Returns
    -------
    ChannelStatistics or None
        None with fewer than 2 samples.
    """
    n = x.shape[0]
    if n < 2:
        return None
    mean = float(x.sum()) / n
    d = x - mean
    var = float(_dot(d, d)) / n
    rms = math.sqrt(var)
    max_abs = float(max(x.max(), -x.min()))
    duration = float(t[-1] - t[0])
    tz = math.nan
    if n >= 3 and duration > 0 and var > 0:
        dx = np.diff(x) / (np.diff(t) if dt is None else dt)  # forward differences: rate at mid-stamps
        dd = dx - float(dx.sum()) / (n - 1)
        vd = float(_dot(dd, dd)) / (n - 1)
        if vd > 0:
            tz = _TWO_PI * math.sqrt(var / vd)
    wrms = weighted_rms(t, x, dt=dt) if weighted else None
    return ChannelStatistics(rms=rms, mean=mean, max_abs=max_abs, tz_s=tz, n=int(n), duration_s=duration,
                             weighted_rms=wrms)


_WF_CACHE: dict = {}


def _wf_gain2(n: int, dt: float) -> np.ndarray:
    """|W_f|^2 on the rfft frequencies of n points at spacing dt (cached: windows repeat their grid)."""
    key = (n, round(dt, 12))
    g = _WF_CACHE.get(key)
    if g is None:
        f = sp_fft.rfftfreq(n, dt)
        g = np.abs(np.asarray(iso2631_wf(f))) ** 2
        g[0] = 0.0  # the mean is removed; W_f(0) = 0 anyway
        if len(_WF_CACHE) > 32:
            _WF_CACHE.clear()
        _WF_CACHE[key] = g
    return g


def weighted_rms(t, x, *, dt=None) -> float:
    """ISO 2631-1 W_f frequency-weighted rms of an acceleration record, m/s^2.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Increasing stamps, s (non-uniform allowed: resampled linearly to a uniform grid).
    x : ndarray, shape (n,)
        Acceleration, m/s^2.
    dt : ndarray, shape (n - 1,), optional
        ``numpy.diff(t)`` if already at hand.

    Returns
    -------
    float
        ``sqrt(sum_k c_k |X_k|^2 |W_f(f_k)|^2) / N`` with X the rfft of the mean-removed resampled
        record, c_k = 2 except for the Nyquist bin (1); nan with fewer than 4 samples.
    """
    n0 = x.shape[0]
    if n0 < 4 or not t[-1] > t[0]:
        return math.nan
    span = float(t[-1] - t[0])
    step = float(np.median(np.diff(t) if dt is None else dt))
    if not step > 0:
        return math.nan
    n = sp_fft.next_fast_len(int(round(span / step)) + 1, real=True)
    dt = span / (n - 1)
    grid = t[0] + dt * np.arange(n)
    y = np.interp(grid, t, x)
    y -= y.mean()
    X = sp_fft.rfft(y)
    p = X.real ** 2 + X.imag ** 2
    p[1:] *= 2.0
    if n % 2 == 0:
        p[-1] *= 0.5  # the Nyquist bin has no negative-frequency twin
    return math.sqrt(float(_dot(p, _wf_gain2(n, dt)))) / n


# ----------------------------------------------------------------------------- buffers
class _Buffer:
    """Time-stamped samples of one source: ``t[start:end]``, ``v[start:end]`` (contiguous)."""

    __slots__ = ("t", "v", "start", "end", "width", "last_t", "count", "horizon", "key", "held_t", "held_row",
                 "held_back", "shifted", "restarts")

    def __init__(self, width: int, horizon_s: float, key: str, capacity: int = 1024):
        self.t = np.empty(capacity)
        self.v = np.empty((capacity, width))
        self.start = 0
        self.end = 0
        self.width = width
        self.last_t = -math.inf
        self.count = 0
        self.horizon = horizon_s
        self.key = key
        self.held_t = None  # a sample far ahead of (or behind) the previous one, waiting for the next
        self.held_row = None
        self.held_back = False  # the held sample is behind: a possible clock restart (module docstring)
        self.shifted = 0  # rows slid off the front by _room (vtwin.ops.running follows them)
        self.restarts = 0  # clock restarts: the rows before ``start`` are another stream's

    def __len__(self):
        return self.end - self.start

    def _room(self, n: int, t_new: float) -> None:
        """Make space for n more samples at the end (drop expired ones, slide or double)."""
        self.drop_before(t_new - self.horizon)
        live = self.end - self.start
        cap = self.t.shape[0]
        if live + n > cap // 2:
            cap = max(2 * cap, 1 << int(math.ceil(math.log2(2 * (live + n)))))
            t = np.empty(cap)
            v = np.empty((cap, self.width))
        else:
            t, v = self.t, self.v
        t[:live] = self.t[self.start:self.end]
        v[:live] = self.v[self.start:self.end]
        self.shifted += self.start
        self.t, self.v, self.start, self.end = t, v, 0, live

    def append(self, t: float, row) -> None:
        if self.end == self.t.shape[0]:
            self._room(1, t)
        i = self.end
        self.t[i] = t
        self.v[i] = row
        self.end = i + 1
        self.last_t = t
        self.count += 1

    def extend(self, t: np.ndarray, v: np.ndarray) -> None:
        n = t.shape[0]
        if n == 0:
            return
        if self.end + n > self.t.shape[0]:
            self._room(n, float(t[-1]))
        i = self.end
        self.t[i:i + n] = t
        self.v[i:i + n] = v
        self.end = i + n
        self.last_t = float(t[-1])
        self.count += n

    def drop_before(self, t_min: float) -> None:
        if self.end > self.start and self.t[self.start] < t_min:
            self.start += int(np.searchsorted(self.t[self.start:self.end], t_min, "left"))

    def rows(self, lo: float, hi: float) -> tuple[int, int]:
        """Array rows [i, j) of the samples with lo <= t <= hi."""
        t = self.t[self.start:self.end]
        return (self.start + int(np.searchsorted(t, lo, "left")), self.start + int(np.searchsorted(t, hi, "right")))

    def view(self, lo: float, hi: float):
        """(t, v) of the samples with lo <= t <= hi (views, not copies)."""
        i, j = self.rows(lo, hi)
        return self.t[i:j], self.v[i:j]


def _unwrap_pose(buf: _Buffer, row):
    """A pose row with roll and yaw unwrapped against the buffer's last sample (a quaternion gives (-pi, pi])."""
    if buf.end > buf.start:
        prev = buf.v[buf.end - 1]
        x, y, z, r, p, w = row
        return (x, y, z, _unwrap1(r, prev[3]), p, _unwrap1(w, prev[5]))
    return tuple(row)


def _unwrap_pose_rows(buf: _Buffer, vk: np.ndarray) -> np.ndarray:
    """:func:`_unwrap_pose` of consecutive rows, continuing from the buffer's last sample."""
    vk = vk.copy()
    for c in (3, 5):
        prev = buf.v[buf.end - 1, c] if buf.end > buf.start else vk[0, c]
        vk[:, c] = np.unwrap(np.concatenate([[prev], vk[:, c]]))[1:]
    return vk


def central_rate(t, x) -> np.ndarray:
    """Time derivative by second-order central differences on non-uniform stamps.

    Interior: the slopes of the two neighbouring intervals weighted by the opposite interval,
    ``(h2 s1 + h1 s2) / (h1 + h2)`` (the formula of ``numpy.gradient``, exact for quadratics, at a
    quarter of its cost); the end points take their one-sided slope.

    Parameters
    ----------
    t : ndarray, shape (n,), n >= 2
        Strictly increasing stamps, s.
    x : ndarray, shape (n,)
        Samples, U.

    Returns
    -------
    ndarray, shape (n,)
        dx/dt, U/s.
    """
    h = np.diff(t)
    sl = np.diff(x) / h
    out = np.empty(x.shape[0])
    h1, h2 = h[:-1], h[1:]
    out[1:-1] = (h2 * sl[:-1] + h1 * sl[1:]) / (h1 + h2)
    out[0] = sl[0]
    out[-1] = sl[-1]
    return out


# ----------------------------------------------------------------------------- the monitor
class MotionMonitor:
    """Rolling-window statistics of a vessel's motions checked against criteria.

    Parameters
    ----------
    vessel : vtwin.hydro.vessel.Vessel
        Points, CoG, static trim and gravity.
    criteria : vtwin.ops.criteria.CriteriaSet
        Expanded to the vessel's points (``CriteriaSet.for_vessel``); criteria matching no point
        are dropped and listed in every report's ``notes``.
    config : MonitorConfig, optional
    impact : vtwin.dynamics.leg_impact.ImpactCoefficients, optional
        Leg impact force per unit roll / pitch rate for the ``impact_h`` / ``impact_v`` channels.
        Default, when a criterion needs them and the vessel has legs: computed from the vessel with
        the added inertia of its hydrodynamic database if one is at hand (shipped or cached), else
        the dry inertia (a note in every report says so).

    Notes
    -----
    Relative wave elevation at the watch points (``vessel.watch_points``) comes in through
    ``add_relative`` / ``add_relative_batch``: ``rel_z`` is the sample, ``air_gap`` the point's static
    clearance minus it.

    Live: one ``add_pose`` / ``add_twist`` / ``add_imu`` / ``add_probe`` call per message (each a few
    microseconds of Python), ``evaluate(now_s)`` on a timer.  Offline: ``add_*_batch`` / ``add_many``
    (vectorised, the same validation: a batch gives the buffers and counts the live path would) and
    :func:`monitor_recording`.  ``statistics`` and ``series`` read the window without evaluating.
    """

    def __init__(self, vessel, criteria: CriteriaSet, config: MonitorConfig | None = None, *, impact=None):
        self.vessel = vessel
        self.config = cfg = config or MonitorConfig()
        watch = getattr(vessel, "watch_points", {}) or {}
        self.criteria, notes = criteria.for_vessel(list(vessel.points), list(watch))
        self._criteria_list = list(self.criteria.criteria())
        self._notes = list(notes)
        self.impact = impact
        if impact is None and any(c.location == "vessel" and c.channel in _IMPACT for c in self._criteria_list):
            self.impact, why = _impact_for(vessel)
            if why:
                self._notes.append(why)
        self.g = float(vessel.environment.gravity)
        # rest offset of each point from the CoG in hydro axes: R_trim (r - r_G) (= VesselModel.point_offset)
        R, _ = vessel.equilibrium_transform()
        cog = np.asarray(vessel.loading.cog, float)
        self.offsets = {p: R @ (np.asarray(r, float) - cog) for p, r in vessel.points.items()}
        # buffers drop samples older than their newest stamp minus this horizon: the window plus a
        # margin, so an evaluation clock a little behind the stamps still finds its whole window
        W = cfg.window_s + max(10.0, 0.05 * cfg.window_s)
        self._pose = _Buffer(6, W, "pose")
        self._twist = _Buffer(6, W, "twist")
        self._imu = {p: _Buffer(3, W, f"imu/{p}") for p in vessel.points}
        self._imu_frame = {p: (cfg.imu_frames or {}).get(p, p) for p in vessel.points}
        self._imu_seen = {p: [False, False, False] for p in vessel.points}
        self._probes: dict = {}
        self._probe_xy: dict = {}
        R_e, t_e = vessel.equilibrium_transform()
        self.clearance = {n: float((R_e @ np.asarray(r, float) + t_e)[2]) for n, r in watch.items()}
        self._rel = {n: _Buffer(1, W, f"relative/{n}") for n in watch}
        self._malformed: dict = {}
        self._gaps: dict = {}
        self._max_gap = cfg.max_gap_s
        self._world = cfg.world_frame
        self._sea_cache = (None, None)  # (key, value)
        self._running: dict = {}  # (location, channel) -> (buffer, RunningChannel) or None (vtwin.ops.running)

    # ------------------------------------------------------------------ bookkeeping
    def _bad(self, key: str, reason: str, n: int = 1) -> bool:
        d = self._malformed.get(key)
        if d is None:
            if len(self._malformed) >= _MAX_KEYS:
                key = key.split("/", 1)[0] + "/<other>"
                d = self._malformed.setdefault(key, {})
            else:
                d = self._malformed[key] = {}
        d[reason] = d.get(reason, 0) + n
        return False

    def _gap(self, key: str, n: int = 1) -> None:
        self._gaps[key] = self._gaps.get(key, 0) + n

    @property
    def malformed(self) -> dict:
        """Rejected samples per key and reason (copy)."""
        return {k: dict(v) for k, v in self._malformed.items()}

    def samples(self) -> dict:
        """Accepted samples per key (cumulative)."""
        out = {"pose": self._pose.count, "twist": self._twist.count}
        out.update({b.key: b.count for b in self._imu.values()})
        out.update({b.key: b.count for b in self._probes.values()})
        out.update({b.key: b.count for b in self._rel.values()})
        return out

    # ------------------------------------------------------------------ live inputs (one sample)
    def _resolve_held(self, buf: _Buffer, t: float) -> None:
        """The sample at ``t`` decides a held one (module docstring): a real jump (held sample appended, gap
        counted), an outlier (dropped, ``future_stamp``), a clock restart (old samples dropped, held sample
        appended) or a late sample (``non_monotonic``)."""
        h = buf.held_t
        if h is None:
            return
        if buf.held_back:
            if h < t <= h + self._max_gap:
                self._bad(buf.key, "clock_restart")
                buf.start = buf.end
                buf.restarts += 1
                buf.last_t = -math.inf
                buf.append(h, buf.held_row)
            else:
                self._bad(buf.key, "non_monotonic")
            buf.held_t = buf.held_row = None
            buf.held_back = False
        elif t > h:
            self._gap(buf.key)
            buf.append(h, buf.held_row)
            buf.held_t = buf.held_row = None
        elif buf.last_t < t < h:
            self._bad(buf.key, "future_stamp")
            buf.held_t = buf.held_row = None

    def _stamp_ok(self, buf: _Buffer, t: float):
        """True: append the sample; False: rejected (counted); "ahead" / "behind": hold it (more than
        ``max_gap_s`` after / before the previous sample)."""
        self._resolve_held(buf, t)
        last = buf.last_t
        if buf.held_t is not None and t == buf.held_t:
            return self._bad(buf.key, "repeated_stamp")
        if t <= last:
            if last - t > self._max_gap and buf.held_t is None:
                return "behind"
            return self._bad(buf.key, "repeated_stamp" if t == last else "non_monotonic")
        if t - last > self._max_gap and last != -math.inf and buf.held_t is None:
            return "ahead"
        return True

    def _seen_axes(self, point):
        """``on_accept`` of an IMU: the force axes it measures are those it has given a number for."""
        seen = self._imu_seen[point]

        def mark(row):
            for k in range(3):
                if row[k] == row[k]:
                    seen[k] = True
        return mark

    def _push(self, buf: _Buffer, t: float, row, prep=None, on_accept=None) -> bool:
        """One valid sample through the stamp rules: appended (True), held or rejected (False).
        ``prep(buf, row)``: the row as appended after the buffer's last one (unwrapping); ``on_accept(row)``:
        called for a sample appended now."""
        ok = self._stamp_ok(buf, t)
        if ok is False:
            return False
        if ok == "behind":  # kept raw: if the stream restarted, nothing before it is its predecessor
            buf.held_t, buf.held_row, buf.held_back = t, tuple(row), True
            return False
        if prep is not None:
            row = prep(buf, row)
        if ok == "ahead":
            buf.held_t, buf.held_row, buf.held_back = t, tuple(row), False
            return False
        buf.append(t, row)
        if on_accept is not None:
            on_accept(row)
        return True

    def add_pose(self, t_s, pose6, *, frame="world") -> bool:
        """One /vessel/pose sample: x, y, z (m), roll, pitch, yaw (rad) of the CoG from its mean.

        ``frame=None`` skips the frame check (offline data without frames).  Roll and yaw are
        unwrapped against the previous sample (a quaternion gives them in (-pi, pi]).
        Returns True if accepted; False (and counted) if malformed.
        """
        buf = self._pose
        if frame is not None and frame != self._world:
            return self._bad("pose", "wrong_frame")
        try:
            t = float(t_s)
            x, y, z, r, p, w = pose6
            x, y, z, r, p, w = float(x), float(y), float(z), float(r), float(p), float(w)
        except (TypeError, ValueError):
            return self._bad("pose", "bad_shape")
        if t - t != 0.0:
            return self._bad("pose", "bad_stamp")
        s = x + y + z + r + p + w
        if s - s != 0.0:
            vals = (x, y, z, r, p, w)
            return self._bad("pose", "nan" if any(v != v for v in vals) else "inf")
        return self._push(buf, t, (x, y, z, r, p, w), _unwrap_pose)

    def add_twist(self, t_s, twist6, *, frame="world") -> bool:
        """One /vessel/twist sample: CoG velocity (m/s, world) and body rates p, q, r (rad/s)."""
        buf = self._twist
        if frame is not None and frame != self._world:
            return self._bad("twist", "wrong_frame")
        try:
            t = float(t_s)
            a, b, c, d, e, f = twist6
            a, b, c, d, e, f = float(a), float(b), float(c), float(d), float(e), float(f)
        except (TypeError, ValueError):
            return self._bad("twist", "bad_shape")
        if t - t != 0.0:
            return self._bad("twist", "bad_stamp")
        s = a + b + c + d + e + f
        if s - s != 0.0:
            return self._bad("twist", "nan" if any(v != v for v in (a, b, c, d, e, f)) else "inf")
        return self._push(buf, t, (a, b, c, d, e, f))

    def add_imu(self, point, t_s, f3, w3=None, *, frame=None) -> bool:
        """One IMU sample of a named point: specific force (m/s^2, body axes, gravity included).

        ``w3`` (body rates, rad/s) is only used to tell a sample with every axis NaN (malformed)
        from one with unmeasured force axes.  ``frame`` must be the point's name (or
        ``config.imu_frames[point]``); None skips the check.
        """
        buf = self._imu.get(point)
        if buf is None:
            return self._bad(f"imu/{point}" if isinstance(point, str) else "imu/<invalid>", "unknown_point")
        key = buf.key
        if frame is not None and frame != self._imu_frame[point]:
            return self._bad(key, "wrong_frame")
        try:
            t = float(t_s)
            fx, fy, fz = f3
            fx, fy, fz = float(fx), float(fy), float(fz)
            if w3 is None:
                wx = wy = wz = math.nan
            else:
                wx, wy, wz = w3
                wx, wy, wz = float(wx), float(wy), float(wz)
        except (TypeError, ValueError):
            return self._bad(key, "bad_shape")
        if t - t != 0.0:
            return self._bad(key, "bad_stamp")
        s = fx + fy + fz
        partial = s - s != 0.0
        if partial or (w3 is not None and (wx + wy + wz) - (wx + wy + wz) != 0.0):
            vals = (fx, fy, fz, wx, wy, wz)
            if any(v in (math.inf, -math.inf) for v in vals):
                return self._bad(key, "inf")
            if all(v != v for v in vals):
                return self._bad(key, "nan")
        return self._push(buf, t, (fx, fy, fz), on_accept=self._seen_axes(point))

    def add_probe(self, probe, t_s, xy, eta, *, frame="world") -> bool:
        """One wave-probe sample: position (x, y) relative to the mean CoG (m, world) and elevation (m)."""
        if not isinstance(probe, str) or not probe:
            return self._bad("probe/<invalid>", "bad_shape")
        key = f"probe/{probe}"
        if frame is not None and frame != self._world:
            return self._bad(key, "wrong_frame")
        try:
            t = float(t_s)
            px, py = xy
            px, py, e = float(px), float(py), float(eta)
        except (TypeError, ValueError):
            return self._bad(key, "bad_shape")
        if t - t != 0.0:
            return self._bad(key, "bad_stamp")
        s = px + py + e
        if s - s != 0.0:
            return self._bad(key, "nan" if any(v != v for v in (px, py, e)) else "inf")
        buf = self._probe_buffer(probe)
        if buf is None:
            return self._bad(key, "bad_shape")
        return self._push(buf, t, (e,), on_accept=lambda row: self._probe_xy.__setitem__(probe, (px, py)))

    def add_relative(self, point, t_s, rel_m, *, frame="world") -> bool:
        """One relative wave elevation sample at a watch point (m, positive: water towards the point);
        ``frame`` the message's frame id (None: not checked), which must be the world frame."""
        buf = self._rel.get(point) if isinstance(point, str) else None
        if buf is None:
            return self._bad(f"relative/{point}" if isinstance(point, str) else "relative/<invalid>", "unknown_point")
        if frame is not None and frame != self._world:
            return self._bad(buf.key, "wrong_frame")
        try:
            t, r = float(t_s), float(rel_m)
        except (TypeError, ValueError):
            return self._bad(buf.key, "bad_shape")
        if t - t != 0.0:
            return self._bad(buf.key, "bad_stamp")
        if r - r != 0.0:
            return self._bad(buf.key, "nan" if r != r else "inf")
        return self._push(buf, t, (r,))

    def add_relative_batch(self, point, t, rel) -> int:
        """Many relative wave elevation samples at a watch point: ``t`` (n,) s, ``rel`` (n,) m."""
        buf = self._rel.get(point) if isinstance(point, str) else None
        if buf is None:
            self._bad(f"relative/{point}" if isinstance(point, str) else "relative/<invalid>", "unknown_point",
                      max(int(np.size(t)), 1))
            return 0
        r = self._batch_values(buf.key, t, rel, 1)
        if r is None:
            return 0
        tt, v, ok = r
        return self._admit_rows(buf, buf.key, tt, v, ok)

    def _probe_buffer(self, probe):
        buf = self._probes.get(probe)
        if buf is None:
            if len(self._probes) >= 64:  # a flood of probe names: refuse new ones (counted by the caller)
                return None
            buf = self._probes[probe] = _Buffer(1, self._pose.horizon, f"probe/{probe}")
        return buf

    # ------------------------------------------------------------------ batch inputs (offline)
    def _accept(self, buf: _Buffer, key: str, t: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """Mask of the samples to keep: value-valid (``ok``) and strictly after every earlier one.

        A rejected sample never moves the running maximum of accepted stamps, so the sequential
        rule of the live path equals ``t_i > max(last, t_j for valid j < i)``.
        """
        tv = t[ok]
        prev = np.maximum.accumulate(np.concatenate([[buf.last_t], tv]))[:-1]
        good = tv > prev
        rep = int(np.count_nonzero(tv == prev))
        back = int(np.count_nonzero(tv < prev))
        if rep:
            self._bad(key, "repeated_stamp", rep)
        if back:
            self._bad(key, "non_monotonic", back)
        keep = np.zeros(t.shape[0], bool)
        keep[np.flatnonzero(ok)[good]] = True
        tk = t[keep]
        if tk.shape[0]:
            steps = np.diff(np.concatenate([[buf.last_t], tk])) if buf.last_t != -math.inf else np.diff(tk)
            ng = int(np.count_nonzero(steps > self._max_gap))
            if ng:
                self._gap(key, ng)
        return keep

    def _first_irregular(self, buf: _Buffer, t: np.ndarray, ok: np.ndarray) -> int | None:
        """Index of the first valid sample a step of more than ``max_gap_s`` (forward or back) separates from
        the running maximum before it: where the vectorised path must hand over to :meth:`_push`."""
        idx = np.flatnonzero(ok)
        tv = t[idx]
        prev = np.maximum.accumulate(np.concatenate([[buf.last_t], tv]))[:-1]
        fin = prev != -math.inf
        bad = fin & (np.abs(tv - prev) > self._max_gap)
        return int(idx[np.argmax(bad)]) if bad.any() else None

    def _admit_rows(self, buf: _Buffer, key: str, t, v, ok, prep=None, on_accept=None, prep_vec=None,
                    on_accept_vec=None) -> int:
        """A validated batch through the live rules: vectorised where no sample is held and no step exceeds
        ``max_gap_s``, sample by sample (:meth:`_push`) from there until nothing is held.  Returns the samples
        appended (a held sample of an earlier batch that this one confirmed included)."""
        n0, i, n = buf.count, 0, t.shape[0]
        while i < n:
            if buf.held_t is None:
                j = self._first_irregular(buf, t[i:], ok[i:])
                end = n if j is None else i + j
                if end > i:
                    keep = self._accept(buf, key, t[i:end], ok[i:end])
                    tk, vk = t[i:end][keep], v[i:end][keep]
                    if tk.shape[0]:
                        if prep_vec is not None:
                            vk = prep_vec(buf, vk)
                        buf.extend(tk, vk)
                        if on_accept_vec is not None:
                            on_accept_vec(np.flatnonzero(keep) + i, vk)
                i = end
            while i < n:
                if ok[i]:
                    self._push(buf, float(t[i]), v[i], prep, (lambda row, k=i: on_accept_vec(np.array([k]),
                                                                                             np.asarray(row)[None, :]))
                               if on_accept_vec is not None else None)
                i += 1
                if buf.held_t is None:
                    break
        return buf.count - n0

    def _batch_values(self, key, t, vals, width, *, allow_partial_nan=False, frame_ok=True, extra=None):
        """Shared validation of a batch: returns (t, vals, ok) or None when the whole batch is rejected."""
        if not frame_ok:
            self._bad(key, "wrong_frame", max(int(np.size(t)), 1))
            return None
        try:
            t = np.asarray(t, dtype=float).reshape(-1)
            vals = np.asarray(vals, dtype=float)
            if vals.ndim == 1 and width == 1:
                vals = vals[:, None]
            if vals.shape != (t.shape[0], width):
                raise ValueError
        except (TypeError, ValueError):
            n = int(np.size(t)) if np.ndim(t) <= 1 else 1
            self._bad(key, "bad_shape", max(n, 1))
            return None
        allv = vals if extra is None else np.hstack([vals, extra])
        bad_t = ~np.isfinite(t)
        isinf = np.isinf(allv).any(axis=1) & ~bad_t
        isnan = np.isnan(allv)
        nan = (isnan.all(axis=1) if allow_partial_nan else isnan.any(axis=1)) & ~bad_t & ~isinf
        for reason, m in (("bad_stamp", bad_t), ("inf", isinf), ("nan", nan)):
            c = int(np.count_nonzero(m))
            if c:
                self._bad(key, reason, c)
        ok = ~(bad_t | isinf | nan)
        return t, vals, ok

    def add_pose_batch(self, t, pose, *, frame="world") -> int:
        """Many /vessel/pose samples: ``t`` (n,) s, ``pose`` (n, 6); same rules as :meth:`add_pose`.

        Returns the number of samples accepted.
        """
        r = self._batch_values("pose", t, pose, 6, frame_ok=frame is None or frame == self._world)
        if r is None:
            return 0
        t, v, ok = r
        return self._admit_rows(self._pose, "pose", t, v, ok, prep=_unwrap_pose, prep_vec=_unwrap_pose_rows)

    def add_twist_batch(self, t, twist, *, frame="world") -> int:
        """Many /vessel/twist samples: ``t`` (n,), ``twist`` (n, 6); see :meth:`add_twist`."""
        r = self._batch_values("twist", t, twist, 6, frame_ok=frame is None or frame == self._world)
        if r is None:
            return 0
        t, v, ok = r
        return self._admit_rows(self._twist, "twist", t, v, ok)

    def add_imu_batch(self, point, t, f, w=None, *, frame=None) -> int:
        """Many IMU samples of one point: ``t`` (n,), ``f`` (n, 3) specific force, ``w`` (n, 3) rates."""
        buf = self._imu.get(point)
        if buf is None:
            self._bad(f"imu/{point}" if isinstance(point, str) else "imu/<invalid>", "unknown_point",
                      max(int(np.size(t)), 1))
            return 0
        try:
            extra = None if w is None else np.asarray(w, dtype=float).reshape(-1, 3)
        except (TypeError, ValueError):
            self._bad(buf.key, "bad_shape", max(int(np.size(t)), 1))
            return 0
        if extra is not None and extra.shape[0] != np.size(t):
            self._bad(buf.key, "bad_shape", max(int(np.size(t)), 1))
            return 0
        r = self._batch_values(buf.key, t, f, 3, allow_partial_nan=True,
                               frame_ok=frame is None or frame == self._imu_frame[point], extra=extra)
        if r is None:
            return 0
        t, v, ok = r
        seen = self._imu_seen[point]

        def mark_seen(idx, vk):  # the axes measured, from the samples accepted now (as the live path)
            fin = np.isfinite(vk).any(axis=0)
            for k in range(3):
                seen[k] = seen[k] or bool(fin[k])
        return self._admit_rows(buf, buf.key, t, v, ok, on_accept_vec=mark_seen)

    def add_probe_batch(self, probe, t, xy, eta, *, frame="world") -> int:
        """Many wave-probe samples: ``t`` (n,), ``xy`` (2,) or (n, 2) m, ``eta`` (n,) m."""
        key = f"probe/{probe}" if isinstance(probe, str) and probe else "probe/<invalid>"
        try:
            tt = np.asarray(t, dtype=float).reshape(-1)
            xy = np.broadcast_to(np.asarray(xy, dtype=float), (tt.shape[0], 2))
        except (TypeError, ValueError):
            self._bad(key, "bad_shape", max(int(np.size(t)), 1))
            return 0
        buf = self._probe_buffer(probe) if key != "probe/<invalid>" else None
        if buf is None:
            self._bad(key, "bad_shape", max(tt.shape[0], 1))
            return 0
        r = self._batch_values(key, tt, eta, 1, frame_ok=frame is None or frame == self._world, extra=xy)
        if r is None:
            return 0
        t, v, ok = r

        def position(idx, vk):  # the position of the newest sample appended
            self._probe_xy[probe] = tuple(float(c) for c in xy[idx[-1]])
        return self._admit_rows(buf, key, t, v, ok, on_accept_vec=position)

    def add_many(self, *, pose=None, twist=None, imu=None, probes=None, relative=None) -> dict:
        """Several sources at once, in the layout of ``vtwin_recording.recording.Recording``.

        Parameters
        ----------
        pose, twist : (t (n,), values (n, 6)), optional
        imu : dict of str to (t (n,), f (n, 3), w (n, 3) or None), optional
        probes : dict of str to (t (n,), xy (2,) or (n, 2), eta (n,)), optional
        relative : dict of str to (t (n,), rel (n,)), optional: relative wave elevation at watch points

        Returns
        -------
        dict of str to int
            Accepted samples per key.  Frames are not checked (recorded arrays carry none).
        """
        out = {}
        if pose is not None:
            out["pose"] = self.add_pose_batch(pose[0], pose[1], frame=None)
        if twist is not None:
            out["twist"] = self.add_twist_batch(twist[0], twist[1], frame=None)
        for name, (t, f, w) in (imu or {}).items():
            out[f"imu/{name}"] = self.add_imu_batch(name, t, f, w)
        for name, (t, xy, eta) in (probes or {}).items():
            out[f"probe/{name}"] = self.add_probe_batch(name, t, xy, eta, frame=None)
        for name, (t, r) in (relative or {}).items():
            out[f"relative/{name}"] = self.add_relative_batch(name, t, r)
        return out

    # ------------------------------------------------------------------ channels
    def latest_stamp(self) -> float:
        """Newest accepted stamp over all sources, s (-inf before the first sample)."""
        bufs = [self._pose, self._twist, *self._imu.values(), *self._probes.values(), *self._rel.values()]
        return max(b.last_t for b in bufs)

    def _window(self, now: float):
        return now - self.config.window_s, now

    def _pose_terms(self, cache, now):
        """Pose window and the third row of R (depends on roll, pitch only), cached per evaluate."""
        got = cache.get("_pose")
        if got is None:
            lo, hi = self._window(now)
            t, P = self._pose.view(lo, hi)
            if t.shape[0]:
                sr, cr = np.sin(P[:, 3]), np.cos(P[:, 3])
                sp, cp = np.sin(P[:, 4]), np.cos(P[:, 4])
                got = (t, P, -sp, cp * sr, cp * cr)
            else:
                got = (t, P, None, None, None)
            cache["_pose"] = got
        return got

    def _channel(self, cache, location, channel, now):
        """(t, x, newest_t) of a channel in the window, or (None, None, newest_t | None)."""
        k = (location, channel)
        got = cache.get(k)
        if got is not None:
            return got
        got = self._compute_channel(cache, location, channel, now)
        cache[k] = got
        return got

    def _runner(self, location, channel):
        """(buffer, RunningChannel) of a channel the prefix sums serve (made on first use), or None: ``vel_z``
        and the impact channels (central differences) are computed from the window as before."""
        k = (location, channel)
        if k in self._running:
            return self._running[k]
        got = None
        if location == "vessel":
            if channel in VESSEL_CHANNELS[:6]:
                c = VESSEL_CHANNELS.index(channel)
                got = (self._pose, RunningChannel(lambda b, i, j, c=c: b.v[i:j, c]))
            elif channel == "inclination":
                got = (self._pose, RunningChannel(lambda b, i, j: _inclination(b.v[i:j])))
        elif channel in WATCH_CHANNELS:
            buf = self._rel.get(location)
            if buf is not None:
                if channel == "rel_z":
                    got = (buf, RunningChannel(lambda b, i, j: b.v[i:j, 0]))
                else:
                    got = (buf, RunningChannel(lambda b, i, j, c=self.clearance[location]: c - b.v[i:j, 0]))
        elif location in self.offsets and channel in ("acc_x", "acc_y", "acc_z"):
            ax = "xyz".index(channel[-1])
            g = self.g if ax == 2 else 0.0
            got = (self._imu[location], RunningChannel(lambda b, i, j, ax=ax, g=g: b.v[i:j, ax] - g,
                                                       weighted=channel == "acc_z"))
        elif location in self.offsets and channel == "disp_z":
            got = (self._pose, RunningChannel(lambda b, i, j, r=self.offsets[location]: _disp_z(b.v[i:j], r)))
        self._running[k] = got
        return got

    def _running_window(self, cache, location, channel, now):
        """(t, x, newest) of the window from the running arrays, or None: not served, no sample in the window,
        or one that is not finite (the window path then says what the channel has)."""
        got = self._runner(location, channel)
        if got is None:
            return None
        buf, rc = got
        if ("_sync", id(rc)) not in cache:  # once per evaluate
            rc.sync(buf)
            cache[("_sync", id(rc))] = True
        rows = cache.get(("_rows", id(buf)))
        if rows is None:
            lo, hi = self._window(now)
            i0, i1 = buf.rows(lo, hi)
            rows = cache[("_rows", id(buf))] = (i0, i1, buf.t[i0:i1])  # one stamp view per buffer (_steps)
        i0, i1, tv = rows
        if i1 <= i0 or not rc.covers(i0) or not rc.finite(i0, i1):
            return None
        cache[("_fast", location, channel)] = (rc, i0, i1)
        return tv, rc.x[i0:i1], float(tv[-1])

    def _compute_channel(self, cache, location, channel, now):
        """(t, x, newest) of a channel in the window; (None, None, newest) without samples there.

        ``newest`` is the stamp of the newest usable sample at or before ``now`` (the window's last),
        else the newest ever accepted (all expired: the channel went quiet), else None (never seen).
        A stamp ahead of ``now`` is not counted as fresh.  Served by the running prefix sums where they
        can (:meth:`_runner`), else computed from the window.
        """
        none = (None, None, None)
        if not (channel in ("acc_x", "acc_y", "acc_z") and location in self._imu_seen
                and not self._imu_seen[location]["xyz".index(channel[-1])]):
            fast = self._running_window(cache, location, channel, now)
            if fast is not None:
                return fast
        if location == "vessel":
            if channel not in VESSEL_CHANNELS:
                return none
            t, P, a, b, c = self._pose_terms(cache, now)
            if t.shape[0] == 0:
                return None, None, self._pose.last_t if self._pose.count else None
            if channel == "inclination":
                x = np.arccos(np.clip(c, -1.0, 1.0))
            elif channel in _IMPACT:  # force per unit angular velocity x the rate (vtwin.dynamics.leg_impact)
                if self.impact is None or t.shape[0] < 2:
                    return None, None, float(t[-1])
                attr, i = _IMPACT[channel]
                x = getattr(self.impact, attr) * central_rate(t, P[:, i])
            else:
                x = P[:, VESSEL_CHANNELS.index(channel)]
            return t, x, float(t[-1])
        if channel in WATCH_CHANNELS:
            buf = self._rel.get(location)
            if buf is None:
                return none
            lo, hi = self._window(now)
            t, R = buf.view(lo, hi)
            if t.shape[0] == 0:
                return None, None, buf.last_t if buf.count else None
            x = R[:, 0] if channel == "rel_z" else self.clearance[location] - R[:, 0]
            return t, x, float(t[-1])
        if location not in self.offsets or channel not in POINT_CHANNELS:
            return none
        if channel.startswith("acc_"):
            k = "xyz".index(channel[-1])
            buf = self._imu[location]
            if not self._imu_seen[location][k]:
                return none
            lo, hi = self._window(now)
            t, F = buf.view(lo, hi)
            x = F[:, k]
            fin = np.isfinite(x)
            if not fin.all():
                t, x = t[fin], x[fin]
            if t.shape[0] == 0:
                return None, None, buf.last_t
            if k == 2:
                x = x - self.g
            return t, x, float(t[-1])
        # pose-derived
        r = self.offsets[location]
        tp, P, a, b, c = self._pose_terms(cache, now)
        if tp.shape[0] == 0:
            return None, None, self._pose.last_t if self._pose.count else None
        if channel == "disp_z":
            return tp, P[:, 2] + a * r[0] + b * r[1] + (c - 1.0) * r[2], float(tp[-1])
        # vel_z: from the twist while it is fresh (its newest sample within stale_after_s of the
        # pose's), over the pose's time span (roll, pitch interpolated to the twist stamps if they differ)
        lo, hi = self._window(now)
        tt, V = self._twist.view(max(lo, float(tp[0])), min(hi, float(tp[-1])))
        if tt.shape[0] >= 2 and tt[-1] >= tp[-1] - self.config.stale_after_s:
            if tt.shape[0] == tp.shape[0] and np.array_equal(tt, tp):
                aa, bb, cc = a, b, c
            else:
                roll = np.interp(tt, tp, P[:, 3])
                pitch = np.interp(tt, tp, P[:, 4])
                cp_ = np.cos(pitch)
                aa, bb, cc = -np.sin(pitch), cp_ * np.sin(roll), cp_ * np.cos(roll)
            p, q, w = V[:, 3], V[:, 4], V[:, 5]
            # (R (omega_b x r))_z with omega_b the body rates
            x = (V[:, 2] + aa * (q * r[2] - w * r[1]) + bb * (w * r[0] - p * r[2])
                 + cc * (p * r[1] - q * r[0]))
            return tt, x, float(tt[-1])
        if tp.shape[0] < 2:
            return None, None, float(tp[-1])
        dz = self._channel(cache, location, "disp_z", now)[1]
        return tp, central_rate(tp, dz), float(tp[-1])

    def series(self, location: str, channel: str, *, now_s: float | None = None):
        """The samples of one channel in the window: ``(t (n,), x (n,))`` copies, or None without data.

        Parameters as :meth:`statistics`; for plots (the viewer) and checks against the twin.
        """
        now = self.latest_stamp() if now_s is None else float(now_s)
        t, x, _ = self._channel({}, location, channel, now)
        return None if t is None else (np.array(t), np.array(x))

    def statistics(self, location: str, channel: str, *, now_s: float | None = None) -> ChannelStatistics | None:
        """Window statistics of one channel (None: no data in the window or unknown channel).

        Parameters
        ----------
        location : str
            ``"vessel"`` or a point name.
        channel : str
            See :data:`VESSEL_CHANNELS`, :data:`POINT_CHANNELS`.
        now_s : float, optional
            End of the window, s; default the newest accepted stamp.
        """
        now = self.latest_stamp() if now_s is None else float(now_s)
        return self._stats({}, location, channel, now)

    def _steps(self, cache, t):
        """(diff(t), its max) for a stamp array, once per evaluate (pose channels share theirs)."""
        d = cache.setdefault("_dt", {})
        got = d.get(id(t))
        if got is None or got[0] is not t:
            dt = np.diff(t)
            got = d[id(t)] = (t, dt, float(dt.max()) if dt.shape[0] else None)
        return got[1], got[2]

    def _stats(self, cache, location, channel, now):
        sk = ("stats", location, channel)
        if sk in cache:
            return cache[sk]
        t, x, _ = self._channel(cache, location, channel, now)
        fast = cache.get(("_fast", location, channel))
        if t is None:
            s = None
        elif fast is not None:
            rc, i0, i1 = fast
            s = rc.statistics(self._running[(location, channel)][0].t, i0, i1)
            if s is not None and rc.weighted and s.weighted_rms is None:  # the filter cannot give it here
                s = replace(s, weighted_rms=weighted_rms(t, x, dt=self._steps(cache, t)[0]))
        else:
            dt = self._steps(cache, t)[0]
            s = window_statistics(t, x, weighted=(channel == "acc_z"), dt=dt)
        cache[sk] = s
        return s

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, now_s) -> MonitorReport:
        """Statistics of the window ending at ``now_s`` checked against every criterion.

        Parameters
        ----------
        now_s : float
            Evaluation time on the clock of the stamps (simulation time on replay), s.  Samples
            older than ``now_s - window_s`` are dropped.  A non-finite value means the newest stamp.

        Returns
        -------
        MonitorReport
        """
        try:
            now = float(now_s)
        except (TypeError, ValueError):
            now = math.nan
        if not math.isfinite(now):
            now = self.latest_stamp()
        cfg = self.config
        lo = now - cfg.window_s
        for b in (self._pose, self._twist, *self._imu.values(), *self._probes.values()):
            b.drop_before(lo)
        cache: dict = {}
        crs = evaluate(self._criteria_list, lambda loc, ch: self._stats(cache, loc, ch, now))
        results = []
        used_all: set = set()
        for res in crs:
            chans = tuple(res.criterion.channels())
            used_all.update(chans)
            results.append(self._result(cache, res, chans, now))
        filled = 0.0
        spans = []
        for loc, ch in used_all:
            t = self._channel(cache, loc, ch, now)[0]
            if t is not None and t.shape[0]:
                spans.append(now - float(t[0]))
        if spans:
            filled = min(max(min(spans), 0.0), cfg.window_s)
        notes = list(self._notes)
        sea = self._sea_state(now, notes)
        return MonitorReport(t_s=now, window_s=cfg.window_s, filled_s=filled,
                             warming_up=filled < cfg.min_fill * cfg.window_s, results=results,
                             malformed=self.malformed, sea_state=sea, samples=self.samples(),
                             gaps=dict(self._gaps), notes=notes)

    def _result(self, cache, res: CriterionResult, chans, now) -> MonitorResult:
        ages, gaps, seen = [], [], False
        for loc, ch in chans:
            t, _, last = self._channel(cache, loc, ch, now)
            if last is not None and last != -math.inf:
                seen = True
                ages.append(now - last)
            if t is not None:
                g = self._steps(cache, t)[1]
                if g is not None:
                    gaps.append(g)
        age = max(ages) if ages else None
        level, detail = res.level, res.detail
        stale_after = self.config.stale_after_s
        if age is not None and age > stale_after:
            level = "STALE"
            detail = f"newest sample {age:.3g} s old (> stale_after_s {stale_after:g} s); " + (detail or "")
        elif res.level == "NO_DATA" and seen:
            level = "STALE"
            detail = "no sample in the window; " + (detail or "")
        return MonitorResult(result=res, level=level, age_s=age, max_gap_s=max(gaps) if gaps else None,
                             channels=chans, detail=detail.strip().rstrip(";"))

    def _sea_state(self, now, notes):
        """Sea state of the longest probe record in the window (None: none long enough, no estimator)."""
        best, span = None, -1.0
        lo, hi = self._window(now)
        for name, buf in self._probes.items():
            t, v = buf.view(lo, hi)
            if t.shape[0] >= 2 and t[-1] - t[0] > span:
                best, span = name, float(t[-1] - t[0])
        if best is None or span < self.config.sea_state_min_s:
            return None
        try:
            from vtwin.ops.operability import estimate_sea_state
        except ImportError:
            return None
        t, v = self._probes[best].view(lo, hi)
        key = (best, float(t[0]), float(t[-1]), t.shape[0])
        if self._sea_cache[0] == key:
            est = self._sea_cache[1]
        else:
            tt, eta = np.array(t), np.array(v[:, 0])
            dt = np.diff(tt)
            step = float(np.median(dt))
            resampled = False
            if float(dt.max() - dt.min()) > 0.01 * step and float(dt.max()) <= self.config.max_gap_s:
                # stamp jitter (live clocks): the estimator wants uniform steps; interpolate linearly
                n = int(round((tt[-1] - tt[0]) / step)) + 1
                grid = np.linspace(tt[0], tt[-1], n)
                tt, eta, resampled = grid, np.interp(grid, tt, eta), True
            try:
                est = dict(estimate_sea_state(tt, eta, min_duration_s=self.config.sea_state_min_s))
            except Exception as exc:  # noqa: BLE001 -- the estimator's own errors must not stop the monitor
                notes.append(f"sea state from probe {best!r} not estimated: {exc}")
                self._sea_cache = (None, None)
                return None
            est["resampled"] = resampled
            self._sea_cache = (key, est)
        xy = self._probe_xy.get(best)
        return {**est, "probe": best, "xy_m": list(xy) if xy is not None else None, "age_s": now - float(t[-1])}


def _inclination(P: np.ndarray) -> np.ndarray:
    """Tilt of the deck normal, arccos(cos(roll) cos(pitch)), of pose rows (rad)."""
    return np.arccos(np.clip(np.cos(P[:, 4]) * np.cos(P[:, 3]), -1.0, 1.0))


def _disp_z(P: np.ndarray, r) -> np.ndarray:
    """Vertical displacement of a point at rest offset r, of pose rows (m): z + (R r)_z - r_z."""
    sr, cr = np.sin(P[:, 3]), np.cos(P[:, 3])
    sp, cp = np.sin(P[:, 4]), np.cos(P[:, 4])
    return P[:, 2] + (-sp) * r[0] + (cp * sr) * r[1] + (cp * cr - 1.0) * r[2]


def _unwrap1(a: float, prev: float) -> float:
    d = a - prev
    if d > math.pi or d < -math.pi:
        a -= _TWO_PI * round(d / _TWO_PI)
    return a


# ----------------------------------------------------------------------------- offline use
_IMPACT_CACHE: dict = {}  # vessel file text -> (coefficients, note): building the model takes ~2 s


def _impact_for(vessel):
    """(ImpactCoefficients or None, note or "") for a vessel's legs: with the added inertia of its
    database when one is shipped or cached (no BEM solve here), else the dry inertia.  Cached per
    vessel file text within the process."""
    if getattr(vessel, "legs", None) is None:
        return None, ""  # the impact criteria get NO_DATA; for_vessel kept them (vessel location)
    key = getattr(vessel, "text", "") or None
    if key is not None and key in _IMPACT_CACHE:
        return _IMPACT_CACHE[key]
    got = _impact_uncached(vessel)
    if key is not None:
        if len(_IMPACT_CACHE) >= 8:
            _IMPACT_CACHE.pop(next(iter(_IMPACT_CACHE)))
        _IMPACT_CACHE[key] = got
    return got


def _impact_uncached(vessel):
    from vtwin.dynamics.leg_impact import impact_coefficients
    from vtwin.hydro.model import build_model, load_database

    try:
        model = build_model(vessel, check=False)
    except VtwinError as exc:
        return None, f"leg impact: the vessel's model cannot be built ({exc}); impact channels without data"
    try:
        ds = load_database(model, build=False)
    except VtwinError:
        ds = None
    try:
        coef = impact_coefficients(model, ds)
    except VtwinError as exc:
        return None, f"leg impact: {exc}; impact channels without data"
    return coef, ("" if ds is not None else
                  "leg impact: no hydrodynamic database at hand, dry inertia only (forces low by sqrt(1 + A/I))")


def monitor_recording(recording, criteria: CriteriaSet, config: MonitorConfig | None = None, *,
                      every_s: float | None = 1.0, vessel=None, t_start_s: float | None = None,
                      t_end_s: float | None = None, at_samples: bool = False) -> list[MonitorReport]:
    """Evaluate a monitor along a recording as the live node would.

    Before each evaluation at ``now`` the samples with stamps in (previous now, now] are added
    (batch methods), so each report equals the one a live monitor fed the same messages would give.

    Parameters
    ----------
    recording : vtwin_recording.recording.Recording
        Anything with ``vessel_yaml``, ``pose``, ``twist``, ``imu``, ``probes`` as ``read_recording``
        returns them (the core does not import the ROS package).
    criteria : vtwin.ops.criteria.CriteriaSet
    config : MonitorConfig, optional
    every_s : float or None
        Evaluation interval, s (> 0); None: one evaluation only, at ``t_end_s`` (the final window).
    vessel : vtwin.hydro.vessel.Vessel, optional
        Default: parsed from ``recording.vessel_yaml``.
    t_start_s, t_end_s : float, optional
        First and last evaluation times; default first stamp + ``every_s`` and the last stamp.
    at_samples : bool
        Move each evaluation from its boundary ``b`` to the instant the live node evaluates it
        (``motion_monitor.monitor_node``): the latest, over the streams that reach ``b``, of each stream's
        first stamp at or after ``b``; boundaries at or before the previous instant are skipped. With
        ``t_start_s`` a multiple of ``every_s`` (the node's ``publish_period_s``) the reports are the node's.

    Returns
    -------
    list of MonitorReport

    Raises
    ------
    vtwin.base.errors.RecordingError
        No vessel description and no ``vessel`` given, or no samples.
    """
    if every_s is not None and not (isinstance(every_s, (int, float)) and math.isfinite(every_s) and every_s > 0):
        raise MonitorConfigError(f"every_s = {every_s!r}: must be a finite number of seconds > 0")
    if vessel is None:
        text = getattr(recording, "vessel_yaml", None)
        if not text:
            raise RecordingError("the recording has no /vessel/description: pass vessel= (a vtwin.hydro.vessel.Vessel)")
        vessel = vessel_from_text(text)
    mon = MotionMonitor(vessel, criteria, config)
    streams = []  # (t, adder(i, j))
    if recording.pose is not None:
        t, P = recording.pose
        streams.append((np.asarray(t, float), lambda i, j, P=P, t=t: mon.add_pose_batch(t[i:j], P[i:j], frame=None)))
    if getattr(recording, "twist", None) is not None:
        t, V = recording.twist
        streams.append((np.asarray(t, float), lambda i, j, V=V, t=t: mon.add_twist_batch(t[i:j], V[i:j], frame=None)))
    for name, (t, f, w) in (getattr(recording, "imu", None) or {}).items():
        streams.append((np.asarray(t, float),
                        lambda i, j, n=name, t=t, f=f, w=w: mon.add_imu_batch(n, t[i:j], f[i:j], w[i:j])))
    for name, (t, xy, eta) in (getattr(recording, "probes", None) or {}).items():
        streams.append((np.asarray(t, float),
                        lambda i, j, n=name, t=t, xy=xy, e=eta: mon.add_probe_batch(n, t[i:j], xy, e[i:j], frame=None)))
    for name, (t, r) in (getattr(recording, "relative", None) or {}).items():
        if name in mon.clearance:  # a watch point of another vessel file: not ours to judge
            streams.append((np.asarray(t, float),
                            lambda i, j, n=name, t=t, r=r: mon.add_relative_batch(n, t[i:j], r[i:j])))
    stamps = [s[0] for s in streams if s[0].shape[0]]
    if not stamps:
        raise RecordingError("the recording holds no pose, twist, IMU or probe samples to monitor")
    t0 = min(float(np.nanmin(s)) for s in stamps)
    t1 = max(float(np.nanmax(s)) for s in stamps)
    end = t1 if t_end_s is None else float(t_end_s)
    if every_s is None:
        times = np.array([end])
    else:
        start = t0 + every_s if t_start_s is None else float(t_start_s)
        n_eval = int(math.floor((end - start) / every_s + 1e-9)) + 1
        times = start + every_s * np.arange(max(n_eval, 0))
        if at_samples:
            times = _sample_instants(times, [s[0] for s in streams])
    done = [0] * len(streams)
    reports = []
    for now in times:
        for k, (t, add) in enumerate(streams):
            # messages in recorded order, up to the first stamp later than now (a non-finite stamp is
            # fed and counted as malformed; an out-of-order one is rejected as the live path would)
            later = np.flatnonzero(t[done[k]:] > now)
            j = done[k] + int(later[0]) if later.shape[0] else t.shape[0]
            if j > done[k]:
                add(done[k], j)
                done[k] = j
        reports.append(mon.evaluate(float(now)))
    return reports


def _sample_instants(boundaries, stamps) -> np.ndarray:
    """The live node's evaluation instants for these boundaries (:func:`monitor_recording`, ``at_samples``).

    Arithmetic in integer nanoseconds, as the node's (stamps of float seconds are rounded to ns).
    """
    ends = []
    for t in stamps:
        t = np.asarray(t, float)
        t = t[np.isfinite(t)]
        if t.shape[0]:
            ns = np.round(t * 1e9).astype(np.int64)
            ends.append(np.maximum.accumulate(ns))  # a stamp behind its predecessor is refused live
    out, last = [], None
    for b in boundaries:
        b_ns = int(round(float(b) * 1e9))
        if last is not None and b_ns <= last:
            continue
        firsts = [int(m[i]) for m in ends if (i := int(np.searchsorted(m, b_ns, "left"))) < m.shape[0]]
        if not firsts:
            break
        last = max(firsts)
        out.append(last * 1e-9)
    return np.array(out)
