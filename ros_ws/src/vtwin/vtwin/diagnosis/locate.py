"""Locate where a recording and the twin differ (issue 5, item 1 "Locate"): the mismatch map.

The twin is replayed on each trial (:func:`replay_twin`): a wave trial is driven by the trial's own
waves, reconstructed from its probe record (:meth:`vtwin.hydro.waves.WaveField.from_record`, band-limited
to the database); a decay starts from the recording's first pose sample (value and rate from a
quadratic fit over the first ``fit_s`` seconds).  The twin's outputs are put on the recording's
sample times, channel by channel, so the comparison is sample by sample.

:func:`locate` then measures, per channel, band and regime (the ``mismatches`` of the
``diagnosis/1`` report contract):

* ``nrmse`` -- time-domain error of the (mean-removed) twin against the recording; uncertainty =
  the recording's own noise floor (white noise from second differences, as a fraction of its std);
  significant when ``value > uncertainty + nrmse_margin``.
* ``gain_ratio`` / ``phase_diff_rad`` -- H1 of the channel per wave elevation at the hydro-frame
  origin, recording against twin, same estimator and segments on both
  (:func:`vtwin.signals.sysid.compare_transfer`), in bands around the roll, heave and pitch natural
  frequencies.  ``gain_ratio`` = recorded / twin; ``phase_diff_rad`` > 0: the recording lags.
* ``period_ratio``, ``damping_diff``, ``amplitude_trend`` -- decays
  (:func:`vtwin.signals.sysid.decay_comparison`): natural period **recorded / twin** (> 1: the real vessel
  rolls slower, e.g. a lower GM than the file's), damping ratio recorded minus twin, and the slope of
  damping against amplitude of the recording (significant when the recording's damping depends on
  amplitude and the twin's does not).
* ``lag_s`` -- lag of each recorded channel behind the twin's (:func:`vtwin.signals.sysid.time_lag`; > 0:
  the recording shows late), exposing sensor time offsets.
* ``amplitude_trend`` (regime "all") -- across wave trials, the power-law slope of the roll gain
  ratio (recorded / twin, roll band) against the wave rms (:func:`vtwin.signals.sysid.amplitude_dependence`):
  < 0 the real response per unit wave falls with the sea state, > 0 it grows.
* ``tail`` -- the recording's amplitude tail shape against Rayleigh (:func:`vtwin.signals.sysid.rayleigh_tail`),
  significant when the recording is non-Rayleigh and the twin is not.

No ROS here: a trial is a :class:`TrialData` of plain arrays; :func:`trial_from_recording` builds
one from any object with the attributes of ``vtwin_recording.recording.Recording`` (duck-typed).

Limits.  A wave trial's record starts with the vessel already moving: the twin is run over a
warm-up (``warmup_s``) of the periodic reconstruction before the record, so its state at the
record start is the periodic-steady one, not the true one; the first ``skip_s`` seconds are left
out of the time-domain metrics (nrmse, lag).  Steps that lack data (too short for a spectrum, no
waves, no pose) are skipped with a line in ``LocateResult.notes``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from vtwin import DOF_NAMES
from vtwin.base.errors import VtwinError
from vtwin.base.parallel import fork_map, resolve_jobs
from vtwin.signals.sysid import (amplitude_dependence, compare_transfer, decay_comparison, default_nperseg, nrmse,
                    rayleigh_tail, time_lag, transfer_functions)
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin, point_kinematics, rotation_matrices
from vtwin.hydro.waves import trial_heading_deg, WaveField

__all__ = ["METRICS", "LocateError", "TrialData", "TwinRun", "Mismatch", "LocateResult", "trial_from_recording",
           "probes_with_positions", "choose_probe", "replay_twin", "locate", "recorded_channels"]

METRICS = ("nrmse", "gain_ratio", "phase_diff_rad", "period_ratio", "damping_diff", "lag_s", "tail",
           "amplitude_trend")
_AX = "xyz"


class LocateError(VtwinError):
    """A trial cannot be compared with the twin as asked (missing waves, pose, samples)."""


@dataclass
class TrialData:
    """One recorded trial as plain arrays (SI units, project conventions).

    Attributes
    ----------
    kind : str
        "decay", "regular", "irregular", "white_noise" or "live".
    t_s : numpy.ndarray (n,)
        Time base of the trial, s (the pose's, else the first IMU's or probe's).
    pose6 : numpy.ndarray (n, 6) or None
        CoG displacement surge, sway, heave (m) and roll, pitch, yaw (rad) on ``t_s``.
    imu : dict of str to (t_s, f (m, 3), w (m, 3))
        Specific force (m/s^2, body axes, gravity included) and body rates (rad/s) per point.
    probes : dict of str to (t_s, xy (2,), eta (m,))
        Wave probes: position relative to the mean CoG (m) and elevation (m).
    heading_rad : float or None
        Wave direction of travel (going-towards, project convention), rad.
    initial_roll_rad : float or None
        Initial heel of a decay, rad (used when there is no pose).
    meta : dict
        The /trial description (name, hs_m, dof, ...).
    name : str
        Trial name (``meta['trial']`` by default).
    """

    kind: str
    t_s: np.ndarray
    pose6: np.ndarray | None
    imu: dict
    probes: dict
    heading_rad: float | None
    initial_roll_rad: float | None
    meta: dict = field(default_factory=dict)
    name: str = ""

    def __post_init__(self):
        if not self.name:
            self.name = str(self.meta.get("trial", self.kind))


def trial_from_recording(rec, *, name: str | None = None) -> TrialData:
    """A :class:`TrialData` from a ``vtwin_recording.recording.Recording`` (or any object with its attributes).

    The heading is converted to going-towards (``coming_from`` + pi).
    """
    trial = dict(rec.trial or {})
    kind = str(trial.get("kind", "live"))
    pose6 = None
    if rec.pose is not None:
        t, pose6 = np.asarray(rec.pose[0], float), np.asarray(rec.pose[1], float)
    elif rec.imu:
        t = np.asarray(next(iter(rec.imu.values()))[0], float)
    elif rec.probes:
        t = np.asarray(next(iter(rec.probes.values()))[0], float)
    else:
        raise LocateError(f"recording {name or trial.get('trial', '?')}: no pose, IMU or probe: nothing to compare")
    hdg = trial_heading_deg({**trial, "heading_convention": getattr(rec, "heading_convention", "going_towards")})
    heading = None if hdg is None else math.radians(hdg)
    roll0 = math.radians(float(trial["initial_roll_deg"])) if trial.get("initial_roll_deg") is not None else None
    return TrialData(kind=kind, t_s=t, pose6=pose6, imu=dict(rec.imu), probes=probes_with_positions(rec.probes, trial),
                     heading_rad=heading, initial_roll_rad=roll0, meta=trial, name=name or str(trial.get("trial", kind)))


def _trial_probe_positions(trial: dict) -> dict:
    """name -> (x, y) m from ``/trial``: ``probe_positions_m: {name: [x, y]}`` (docs/ros.md), or
    ``probes: {name: {x_m, y_m}}``."""
    out = {}
    pos = trial.get("probe_positions_m")
    if isinstance(pos, dict):
        for k, v in pos.items():
            if isinstance(v, (list, tuple)) and len(v) >= 2:
                out[str(k)] = (float(v[0]), float(v[1]))
    alt = trial.get("probes")
    if isinstance(alt, dict):
        for k, v in alt.items():
            if isinstance(v, dict) and "x_m" in v and "y_m" in v and str(k) not in out:
                out[str(k)] = (float(v["x_m"]), float(v["y_m"]))
    return out


def probes_with_positions(probes: dict, trial: dict) -> dict:
    """The recording's probes with their positions: the message's (x, y) where it gives one, else the
    position ``/trial`` states (a basin's probe list); a probe at (0, 0) in both is taken at the CoG."""
    stated = _trial_probe_positions(trial)
    out = {}
    for name, (t, xy, eta) in probes.items():
        xy = np.asarray(xy, float)
        if not np.any(xy) and name in stated:
            xy = np.asarray(stated[name], float)
        out[name] = (t, xy, eta)
    return out


def recorded_channels(trial: TrialData) -> dict:
    """Channel name -> (t_s, values) of the recording: the six DOF of the pose, ``<point>/acc_x``..
    ``acc_z`` (specific force) and ``<point>/gyro_x``..``gyro_z`` (body rates); channels that are all
    NaN (not measured) are left out."""
    out = {}
    if trial.pose6 is not None:
        for i, d in enumerate(DOF_NAMES):
            out[d] = (trial.t_s, trial.pose6[:, i])
    for p, (t, f, w) in trial.imu.items():
        for kind, arr in (("acc", f), ("gyro", w)):
            arr = np.asarray(arr, float)
            for j in range(3):
                if np.isfinite(arr[:, j]).any():
                    out[f"{p}/{kind}_{_AX[j]}"] = (np.asarray(t, float), arr[:, j])
    return out


@dataclass
class TwinRun:
    """The twin replayed on one trial.

    Attributes
    ----------
    trial : str
        Trial name.
    t_s : numpy.ndarray (n,)
        The trial's time base, s.
    pose6 : numpy.ndarray (n, 6)
        CoG displacement (m, rad) on ``t_s``.
    eta_origin : numpy.ndarray (n,) or None
        Reconstructed incident elevation at the hydro-frame origin on ``t_s``, m (wave trials).
    waves : WaveField or None
        Reconstructed field on the recording's clock (``t0`` = the record's start).
    sim_t_s, sim_x, sim_v, sim_a : numpy.ndarray
        The run on its own steps, mapped to the recording's clock (warm-up included).
    info : dict
        Run facts (warm-up, time step, initial state, variance kept by the band limit).
    """

    trial: str
    t_s: np.ndarray
    pose6: np.ndarray
    eta_origin: np.ndarray | None
    waves: WaveField | None
    sim_t_s: np.ndarray
    sim_x: np.ndarray
    sim_v: np.ndarray
    sim_a: np.ndarray
    model: object = field(repr=False, default=None)
    info: dict = field(default_factory=dict)
    _kin: dict = field(default_factory=dict, repr=False)
    sim_pose: np.ndarray | None = field(default=None, repr=False)  # pose of the recording's point (sim steps)

    def with_model(self, model) -> "TwinRun":
        """The same run seen through another model whose dynamics are the same (only the sensors differ:
        point positions, time offsets): the motions are shared, the channels recomputed."""
        src = self.sim_x if self.sim_pose is None else self.sim_pose
        tp = self.t_s - model.vessel.sensor_time_offsets.get("pose", 0.0)
        pose6 = np.column_stack([np.interp(tp, self.sim_t_s, src[:, i]) for i in range(6)])
        return replace(self, model=model, pose6=pose6, _kin={})

    def channel(self, name: str, t_s) -> np.ndarray:
        """The twin's value of a channel (as :func:`recorded_channels` names them) at times ``t_s``."""
        t_s = np.asarray(t_s, float)
        offsets = self.model.vessel.sensor_time_offsets  # the channel shows at t what happened at t - offset
        if name in DOF_NAMES:
            src = self.sim_x if self.sim_pose is None else self.sim_pose
            return np.interp(t_s - offsets.get("pose", 0.0), self.sim_t_s, src[:, DOF_NAMES.index(name)])
        point, _, comp = name.rpartition("/")
        kind, _, ax = comp.partition("_")
        if point not in self.model.vessel.points or kind not in ("acc", "gyro") or ax not in _AX:
            raise LocateError(f"channel {name!r}: unknown to the twin (points: {', '.join(self.model.vessel.points)})")
        k = self._kin.get(point)
        if k is None:
            k = self._kin[point] = point_kinematics(self.model, self.model.vessel.points[point], self.sim_x,
                                                    self.sim_v, self.sim_a)
        arr = k["specific_force" if kind == "acc" else "body_rates"][:, _AX.index(ax)]
        return np.interp(t_s - offsets.get(point, 0.0), self.sim_t_s, arr)


def _start_state(t, y, fit_s, n_sigma=3.0):
    """Value and rate at t[0] from a quadratic least-squares fit over the first fit_s seconds.

    The rate is kept only where it exceeds ``n_sigma`` of its standard error: a decay is released
    from rest, and a noise-made initial rate of a softly restrained DOF (sway or yaw on a soft mooring)
    would send the twin drifting further than the real motion."""
    m = t <= t[0] + fit_s
    if m.sum() < 5:
        m = np.zeros_like(t, bool)
        m[:min(5, t.size)] = True
    tt = t[m] - t[0]
    if tt.size < 4:
        return float(y[0]), 0.0
    c, cov = np.polyfit(tt, y[m], 2, cov=True)
    rate_se = math.sqrt(max(float(cov[1, 1]), 0.0))
    return float(c[2]), float(c[1]) if abs(c[1]) > n_sigma * rate_se else 0.0


def probe_wave_band(t, eta, lo, hi, fraction):
    """(omega_min, omega_max) of the waves in a probe record: where its Welch spectrum exceeds
    ``fraction`` of the peak, widened by one spectral line each side, clipped to [lo, hi]."""
    if fraction <= 0:
        return lo, hi
    from scipy.signal import welch

    dt = float(np.median(np.diff(t)))
    nps = min(t.size, max(256, 2 ** int(math.log2(max(t.size // 8, 1)))))
    f, p = welch(np.asarray(eta, float) - np.mean(eta), fs=1.0 / dt, nperseg=nps)
    w = 2 * math.pi * f
    p[0] = 0.0  # the zero-frequency line holds what the segment means leave, not waves
    if not np.any(p > 0):
        return lo, hi
    on = np.flatnonzero(p >= fraction * p.max())
    dw = w[1] - w[0]
    return max(lo, float(w[on[0]] - dw)), min(hi, float(w[on[-1]] + dw))


def _sim_dt(dt_rec, dt_max):
    return dt_rec / max(1, math.ceil(dt_rec / dt_max - 1e-9))


def trial_wave_probe(trial: TrialData):
    if not trial.probes:
        raise LocateError(f"trial {trial.name}: a wave trial without a wave probe: the twin cannot be driven by its "
                          "waves (record a probe, or compare statistics only)")
    name = trial.meta.get("wave_probe")
    if name not in trial.probes:
        name = choose_probe(trial.probes, trial.heading_rad)
    return name, trial.probes[name]


def choose_probe(probes: dict, heading_rad: float | None) -> str:
    """The probe to drive the twin with: among those upwave or abeam of the CoG (position along the wave
    direction <= a tenth of the distance: not in the hull's shadow or its reflection), the nearest;
    without a heading, or with every probe downwave, the nearest."""
    def dist(p):
        return float(np.hypot(*probes[p][1]))

    if heading_rad is not None:
        d = np.array([math.cos(heading_rad), math.sin(heading_rad)])
        up = [p for p in probes if float(np.asarray(probes[p][1], float) @ d) <= 0.1 * dist(p)]
        if up:
            return min(up, key=dist)
    return min(probes, key=dist)


def longest_natural_period(model, ds) -> float:
    """Longest undamped uncoupled natural period of the free DOFs that have restoring (hydrostatic or
    mooring), s; 0 when none has."""
    from vtwin.dynamics.response import natural_frequency

    out = 0.0
    for i in range(6):
        if model.free[i] and model.stiffness[i, i] + model.mooring[i, i] > 0:
            w = natural_frequency(model, ds, i)
            if np.isfinite(w) and w > 0:
                out = max(out, 2 * math.pi / w)
    return out


def replay_twin(model, ds, trial: TrialData, *, twin: TimeDomainTwin | None = None, dt_max_s: float = 0.1,
                warmup_s: float | None = None, ramp_s: float | None = None, fit_s: float | None = None,
                options: dict | None = None, wave_band_fraction: float = 1e-3, pose_point_m=None) -> TwinRun:
    """Drive the twin with the trial's own waves, or release it from the trial's initial state.

    Parameters
    ----------
    model : vtwin.hydro.model.VesselModel
        The twin.
    ds : xarray.Dataset
        Its hydrodynamic database.
    trial : TrialData
        The recorded trial.
    twin : TimeDomainTwin, optional
        A prepared twin of ``model``/``ds`` (reuses its radiation fit).
    dt_max_s : float
        Largest time step, s; the step is the recording's interval divided into equal parts.
    warmup_s : float, optional
        Wave trials: the twin runs this long on the (periodic) reconstruction before the record
        starts, s, so that its start-up transient has died out; default max(300 s, 4 T_max), ``T_max`` the
        longest natural period of the free DOFs (a soft mooring's, :func:`longest_natural_period`).
    ramp_s : float, optional
        Cosine ramp of the wave forcing at the start of the warm-up, s; default max(30 s, 2 T_max), at most
        half the warm-up: a ramp much shorter than a lightly damped mode's period leaves that mode swinging
        through the record (a 120 s sway mooring after a 30 s ramp: the recorded sway's nrmse was 2.3).
    fit_s : float, optional
        Decays: the initial value and rate of each DOF come from a quadratic fit over this
        many seconds of the pose, s; default min(1 s, T/16), ``T`` the record's period found by the release
        detection (``meta["release"]``, :func:`vtwin.diagnosis.diagnose_report.trim_at_release`), else 1 s.
    options : dict, optional
        Further :class:`vtwin.dynamics.timedomain.SimulationOptions` fields (``nonlinear``, ``wells``, ...);
        the vessel file's ``simulation:`` block gives the defaults.
    pose_point_m : array_like (3,), optional
        Body-frame point the recording's pose refers to (default: the model's CoG).  A recording's
        pose is the motion of the point its own vessel file calls the CoG; when the twin's CoG differs
        (a KG being fitted), the pose is compared at that point, and a decay's release state is
        moved from it to the twin's CoG.
    wave_band_fraction : float
        Wave trials: the reconstruction keeps the band where the probe's spectrum (Welch) exceeds this
        fraction of its peak, within the database's range.  Outside it the probe record holds noise and
        the leakage of a record that is not periodic, which would drive spurious low-frequency heave and
        roll (heave follows the waves 1:1 there); 0 keeps the database's whole range.

    Returns
    -------
    TwinRun

    Raises
    ------
    LocateError
        A wave trial without probe or heading, a decay without pose or initial heel.
    """
    td = twin or TimeDomainTwin(model, ds)
    t = np.asarray(trial.t_s, float)
    if t.size < 16:
        raise LocateError(f"trial {trial.name}: {t.size} samples; at least 16 are needed to replay it")
    dt_rec = float(np.median(np.diff(t)))
    dt = _sim_dt(dt_rec, dt_max_s)
    extra = {**model.vessel.simulation, **(options or {})}  # the vessel file's defaults, then the caller's
    lever = None  # rest offset of the pose point from the CoG, hydro axes
    if pose_point_m is not None:
        off = model.point_offset(np.asarray(pose_point_m, float))
        if np.linalg.norm(off) > 1e-9:
            lever = off
    info = {"dt_s": dt, "options": dict(extra)}
    if trial.kind == "decay":
        if fit_s is None:
            period = (trial.meta.get("release") or {}).get("period_s")
            fit_s = min(1.0, float(period) / 16.0) if period else 1.0
        x0, v0 = np.zeros(6), np.zeros(6)
        if trial.pose6 is not None:
            for i in range(6):
                x0[i], v0[i] = _start_state(t, trial.pose6[:, i], fit_s)
        elif trial.initial_roll_rad is not None:
            x0[3] = trial.initial_roll_rad
        else:
            raise LocateError(f"decay {trial.name}: neither a pose nor the initial heel (trial initial_roll_deg): "
                              "the twin's release state is unknown")
        if lever is not None and trial.pose6 is not None:  # the recorded point's displacement -> the CoG's
            R0 = rotation_matrices(x0[None, 3:6])[0]
            x0[:3] -= R0 @ lever - lever
        x0 = np.where(model.free, x0, 0.0)
        v0 = np.where(model.free, v0, 0.0)
        pose_off = abs(model.vessel.sensor_time_offsets.get("pose", 0.0))  # the other streams run this much longer
        opts = SimulationOptions(duration_s=float(t[-1] - t[0]) + dt + pose_off, dt_s=dt,
                                 initial_displacement=tuple(x0), initial_velocity=tuple(v0), **extra)
        res = td.simulate(None, opts)
        # the pose sample stamped t[0] shows the state at t[0] - the pose's clock offset
        st = res.t - res.t[0] + t[0] - model.vessel.sensor_time_offsets.get("pose", 0.0)
        waves, eta = None, None
        info.update(initial_displacement=x0.tolist(), initial_velocity=v0.tolist())
    else:
        if trial.heading_rad is None:
            raise LocateError(f"trial {trial.name}: no wave heading (trial heading_deg): the twin cannot be driven")
        pname, (tp, xy, eta_p) = trial_wave_probe(trial)
        tp = np.asarray(tp, float)
        env = model.vessel.environment
        lo, hi = probe_wave_band(tp, eta_p, float(ds.omega.min()), float(ds.omega.max()), wave_band_fraction)
        wf = WaveField.from_record(tp, eta_p, heading=trial.heading_rad, probe_xy=tuple(np.asarray(xy, float)),
                                   omega_min=lo, omega_max=hi, g=env.gravity, water_depth=env.water_depth)
        # sim time s <-> record time tp[0] - warmup + s: the periodic reconstruction run earlier
        t_max = longest_natural_period(model, ds)
        warmup_s = max(300.0, 4.0 * t_max) if warmup_s is None else float(warmup_s)
        ramp_s = max(30.0, 2.0 * t_max) if ramp_s is None else float(ramp_s)
        sim_waves = replace(wf, amplitude=wf.amplitude * np.exp(1j * wf.omega * warmup_s), t0=0.0)
        dur = warmup_s + float(t[-1] - tp[0]) + dt
        opts = SimulationOptions(duration_s=dur, dt_s=dt, ramp_s=min(ramp_s, 0.5 * warmup_s), **extra)
        res = td.simulate(sim_waves, opts)
        st = res.t + tp[0] - warmup_s
        waves = wf
        eta = wf.elevation(t, 0.0, 0.0)
        info.update(probe=pname, warmup_s=warmup_s, variance_kept_fraction=wf.info.get("variance_kept_fraction"),
                    wave_band_rad_s=(lo, hi))
    sim_pose = res.x
    if lever is not None:
        sim_pose = res.x.copy()
        R = rotation_matrices(res.x[:, 3:6])
        sim_pose[:, :3] += np.einsum("nij,j->ni", R, lever) - lever
        info["pose_point_m"] = [float(v) for v in pose_point_m]
    tp_pose = t - model.vessel.sensor_time_offsets.get("pose", 0.0)
    pose6 = np.column_stack([np.interp(tp_pose, st, sim_pose[:, i]) for i in range(6)])
    return TwinRun(trial=trial.name, t_s=t, pose6=pose6, eta_origin=eta, waves=waves, sim_t_s=st, sim_x=res.x,
                   sim_v=res.v, sim_a=res.a, model=model, info=info, sim_pose=sim_pose)


@dataclass
class Mismatch:
    """One entry of the mismatch map (``diagnosis/1`` report ``mismatches``).

    Attributes
    ----------
    channel : str
        "roll", "P3_fwd_jacking_guide/acc_z", ...
    band_rad_s : tuple of float
        (low, high), rad/s; the whole resolved range (0, Nyquist) for time-domain metrics.
    regime : str
        "decay_roll_5deg", "hs_3.0", "white_noise_hs_2.1", or "all" (across trials).
    metric : str
        One of :data:`METRICS`.
    value, uncertainty : float
        The measure and its standard deviation (nrmse: the recording's noise floor), in the metric's unit.
    significant : bool
        The mismatch exceeds its uncertainty (rule per metric: module docstring).
    trial : str
        Trial name ("" for across-trial entries).
    """

    channel: str
    band_rad_s: tuple
    regime: str
    metric: str
    value: float
    uncertainty: float
    significant: bool
    trial: str = ""

    def to_json(self) -> dict:
        def f(v):
            return float(v) if v is not None and math.isfinite(v) else None
        return {"channel": self.channel, "band_rad_s": [f(b) for b in self.band_rad_s], "regime": self.regime,
                "metric": self.metric, "value": f(self.value), "uncertainty": f(self.uncertainty),
                "significant": bool(self.significant), "trial": self.trial}


@dataclass
class LocateResult:
    """The mismatch map of a set of trials (:func:`locate`).

    ``mismatches`` (list of :class:`Mismatch`), ``runs`` (trial name -> :class:`TwinRun`), ``notes``
    (steps skipped for lack of data, one line each).
    """

    mismatches: list
    runs: dict
    notes: list

    def select(self, *, metric=None, channel=None, regime=None, significant=None) -> list:
        """Mismatches matching every criterion given (a channel ending in '/' matches a point's channels)."""
        out = []
        for m in self.mismatches:
            if metric is not None and m.metric != metric:
                continue
            if channel is not None and not (m.channel == channel or (channel.endswith("/")
                                                                     and m.channel.startswith(channel))):
                continue
            if regime is not None and m.regime != regime:
                continue
            if significant is not None and m.significant != significant:
                continue
            out.append(m)
        return out

    def to_json(self) -> list:
        return [m.to_json() for m in self.mismatches]


def _regime(trial: TrialData, eta) -> str:
    if trial.kind == "decay":
        roll0 = trial.initial_roll_rad
        if trial.pose6 is not None:
            roll0 = float(trial.pose6[0, 3])
        return f"decay_{trial.meta.get('dof', 'roll')}_{abs(math.degrees(roll0 or 0.0)):.0f}deg"
    hs = trial.meta.get("hs_m")
    hs = float(hs) if hs is not None else 4.0 * float(np.std(eta))
    return f"{'white_noise_' if trial.kind == 'white_noise' else ''}hs_{hs:.1f}"


def _noise_floor(y):
    """White-noise std of a record from its second differences (a smooth signal barely contributes)."""
    d2 = np.diff(y, 2)
    return float(np.std(d2) / math.sqrt(6.0))


def _bands(model, ds, df):
    from vtwin.dynamics.response import natural_frequency

    out = {}
    for d in ("roll", "heave", "pitch"):
        i = DOF_NAMES.index(d)
        if not model.free[i]:
            continue
        wn = natural_frequency(model, ds, i)
        if np.isfinite(wn):
            half = max(0.15 * wn, 1.5 * df)
            band = (max(0.5 * df, wn - half), wn + half)
            if band not in out.values():  # coarse resolution: one band may cover several modes
                out[d] = band
    return out


def _locate_trial(tr, model, ds, td, run, *, n_sigma, max_lag_s, nrmse_margin, min_lag_s, min_correlation, skip_s,
                  nperseg, replay_options):
    """The mismatches of one trial (:func:`locate`'s per-trial part): (mismatches, notes, the run or None
    when the twin could not replay it, roll gain entries (wave rms, gain ratio, std), the roll band)."""
    out, notes, roll_gain, roll_band = [], [], [], None
    try:
        run = run or replay_twin(model, ds, tr, twin=td, **replay_options)
    except VtwinError as e:
        notes.append(f"{tr.name}: not replayed: {e}")
        return out, notes, None, roll_gain, roll_band
    chans = recorded_channels(tr)
    regime = _regime(tr, run.eta_origin)
    twin_ch = {c: run.channel(c, t) for c, (t, _) in chans.items()}
    for c, (t, y) in chans.items():
        ok = np.isfinite(y)
        if ok.sum() < 16 or not ok.all():
            notes.append(f"{tr.name}/{c}: {int((~ok).sum())} NaN samples: left out")
            continue
        dt = float(np.median(np.diff(t)))
        full = (0.0, math.pi / dt)
        m = np.ones_like(t, bool)
        if tr.kind != "decay":
            s = skip_s if skip_s is not None else min(0.2 * (t[-1] - t[0]), 120.0)
            m = t >= t[0] + s
        yr, yt = y[m] - y[m].mean(), twin_ch[c][m] - twin_ch[c][m].mean()
        sd = float(np.std(yr))
        if sd == 0.0:
            continue
        floor = _noise_floor(yr) / sd
        v = nrmse(yr, yt)
        out.append(Mismatch(c, full, regime, "nrmse", v, floor, v > floor + nrmse_margin, tr.name))
        if np.std(yt) > 0:
            try:
                lag = time_lag(t[m], yt, yr, max_lag_s=min(max_lag_s, 0.45 * (t[m][-1] - t[m][0])))
            except VtwinError as e:
                notes.append(f"{tr.name}/{c}: no lag: {e}")
            else:
                if lag.correlation >= min_correlation:
                    unc = lag.phase_lag_std_s if math.isfinite(lag.phase_lag_std_s) else lag.resolution_s
                    unc = max(unc, 0.05 * lag.resolution_s)
                    thr = min_lag_s if min_lag_s is not None else 0.25 * dt
                    sig = abs(lag.lag_s) > max(n_sigma * unc, thr)
                    out.append(Mismatch(c, full, regime, "lag_s", lag.lag_s, unc, bool(sig), tr.name))
    if tr.kind == "decay":
        dof = str(tr.meta.get("dof", "roll"))
        if dof in chans:
            t, y = chans[dof]
            i = DOF_NAMES.index(dof)
            try:
                dc = decay_comparison(t, y, run.pose6[:, i], n_sigma=n_sigma)
            except VtwinError as e:
                notes.append(f"{tr.name}: no decay comparison: {e}")
            else:
                wr = 2 * math.pi / dc.recorded.period_s if hasattr(dc.recorded, "period_s") else math.nan
                wt = 2 * math.pi / dc.twin.period_s if hasattr(dc.twin, "period_s") else math.nan
                band = (float(np.nanmin([wr, wt])), float(np.nanmax([wr, wt]))) if np.isfinite([wr, wt]).any() \
                    else (math.nan, math.nan)
                out += [Mismatch(dof, band, regime, "period_ratio", dc.period_ratio, dc.period_ratio_uncertainty,
                                 dc.period_significant, tr.name),
                        Mismatch(dof, band, regime, "damping_diff", dc.damping_difference,
                                 dc.damping_difference_uncertainty, dc.damping_significant, tr.name),
                        Mismatch(dof, band, regime, "amplitude_trend", dc.amplitude_slope_recorded,
                                 dc.amplitude_slope_recorded_uncertainty, dc.amplitude_dependence_missing,
                                 tr.name)]
        else:
            notes.append(f"{tr.name}: decay of {dof} without a pose: no period/damping comparison")
        return out, notes, run, roll_gain, roll_band
    # wave trial: transfer functions per wave elevation at the origin, same estimator on both
    t = tr.t_s
    eta = run.eta_origin
    nps = nperseg or default_nperseg(t.size)
    df = 2 * math.pi / (nps * float(np.median(np.diff(t))))
    bands = _bands(model, ds, df)
    roll_band = bands.get("roll", roll_band)
    usable = [c for c, (tc, y) in chans.items() if np.isfinite(y).all() and tc.size == t.size]
    try:  # every channel against the one wave record: its segments are transformed once
        est = transfer_functions(t, eta, [v for c in usable for v in (chans[c][1], twin_ch[c])], nperseg=nps)
        pairs = {c: (est[2 * i], est[2 * i + 1]) for i, c in enumerate(usable)}
    except VtwinError:
        pairs = {}  # one channel's defect: each on its own below, so that the others still count
    for c in usable:
        y = chans[c][1]
        try:
            er, et = pairs[c] if c in pairs else transfer_functions(t, eta, [y, twin_ch[c]], nperseg=nps)
            cmp = compare_transfer(er, et, bands_rad_s=list(bands.values()), n_sigma=n_sigma)
        except VtwinError as e:
            notes.append(f"{tr.name}/{c}: no transfer function: {e}")
            continue
        for bname, bm in zip(bands, cmp):
            if bm.n_bins == 0:
                continue
            out.append(Mismatch(c, bm.band_rad_s, regime, "gain_ratio", bm.gain_ratio, bm.gain_ratio_uncertainty,
                                bm.significant, tr.name))
            out.append(Mismatch(c, bm.band_rad_s, regime, "phase_diff_rad", bm.phase_diff_rad,
                                bm.phase_diff_uncertainty_rad, bm.phase_significant, tr.name))
            if c == "roll" and bname == "roll" and math.isfinite(bm.gain_ratio) and bm.gain_ratio > 0:
                roll_gain.append((float(np.std(eta)), bm.gain_ratio, max(bm.gain_ratio_uncertainty, 1e-12)))
    if "roll" in chans:
        # 99 surrogates resolve p to 0.01; beyond an hour of 20 Hz record 39 (p to 0.025, still a 5 % test)
        # keep the cost of a 3 h trial to seconds
        n_sur = 99 if t.size <= 72000 else 39
        try:
            rt_r = rayleigh_tail(t, chans["roll"][1], n_surrogates=n_sur)
            # the twin's tail matters only when the recording's departs from Rayleigh
            rt_t = rayleigh_tail(t, run.pose6[:, 3], n_surrogates=n_sur) if rt_r.significant else None
        except VtwinError as e:
            notes.append(f"{tr.name}/roll: no tail test: {e}")
        else:
            k = int(np.argmax(rt_r.quantiles))
            unc = rt_r.ratio_std[k] if rt_r.ratio_std else math.nan
            sig = bool(rt_r.significant and not rt_t.significant) if rt_t is not None else False
            out.append(Mismatch("roll", (0.0, math.pi / float(np.median(np.diff(t)))), regime, "tail",
                                rt_r.tail_shape, unc, sig, tr.name))
    return out, notes, run, roll_gain, roll_band


def locate(model, ds, trials: list, *, n_sigma: float = 2.0, max_lag_s: float = 2.0, nrmse_margin: float = 0.25,
           min_lag_s: float | None = None, min_correlation: float = 0.7, skip_s: float | None = None,
           nperseg: int | None = None, runs: dict | None = None, jobs: int = 1, **replay_options) -> LocateResult:
    """The mismatch map: every metric of the module docstring for every trial and channel.

    Parameters
    ----------
    model, ds : the twin and its hydrodynamic database
    trials : list of TrialData
    n_sigma : float
        Significance threshold, standard deviations.
    max_lag_s : float
        Lags searched in +-max_lag_s, s.
    nrmse_margin : float
        An nrmse is significant when it exceeds the recording's noise floor by this much, -.
    min_lag_s : float, optional
        A lag must also exceed this, s (default: a quarter of the sample interval).
    min_correlation : float
        Lags are reported only where twin and recording correlate at least this well.
    skip_s : float, optional
        Wave trials: seconds at the record start left out of nrmse and lags (default
        min(20 % of the record, 120 s): the twin's start-up state is not the true one).
    nperseg : int, optional
        Welch segment length of the transfer functions (default :func:`vtwin.signals.sysid.default_nperseg`).
    runs : dict, optional
        Precomputed :class:`TwinRun` per trial name.
    jobs : int
        Trials compared side by side in this many forked processes (0: one per core; default 1: here).
    **replay_options
        Passed to :func:`replay_twin`.

    Returns
    -------
    LocateResult
    """
    td = TimeDomainTwin(model, ds)
    runs = dict(runs or {})
    out, notes = [], []
    roll_gain = []  # (wave rms, gain ratio, std) per wave trial
    roll_band = None
    if any(tr.name not in runs for tr in trials):
        try:
            td.radiation  # fitted once here, not in each worker
        except VtwinError:
            pass  # each trial's replay says so
    kw = dict(n_sigma=n_sigma, max_lag_s=max_lag_s, nrmse_margin=nrmse_margin, min_lag_s=min_lag_s,
              min_correlation=min_correlation, skip_s=skip_s, nperseg=nperseg, replay_options=replay_options)

    forked = resolve_jobs(jobs, len(trials)) > 1

    def one(tr):
        r = _locate_trial(tr, model, ds, td, runs.get(tr.name), **kw)
        if forked and r[2] is not None and r[2].model is model:
            r = (r[0], r[1], replace(r[2], model=None), *r[3:])  # the parent's model goes back in below
        return r
    for tr, (o, nt, run, rg, rb) in zip(trials, fork_map(one, trials, jobs)):
        out += o
        notes += nt
        roll_gain += rg
        roll_band = rb if rb is not None else roll_band
        if run is not None:
            runs[tr.name] = run if run.model is not None else replace(run, model=model)
    if len(roll_gain) >= 2 and len({g[0] for g in roll_gain}) >= 2:
        try:
            at = amplitude_dependence(roll_gain, n_sigma=n_sigma)
        except VtwinError as e:
            notes.append(f"roll gain vs wave level: {e}")
        else:
            out.append(Mismatch("roll", roll_band, "all", "amplitude_trend", at.slope, at.slope_uncertainty,
                                at.trend != "flat", ""))
    else:
        notes.append("roll gain vs wave level: fewer than two wave trials with a roll gain ratio")
    return LocateResult(out, runs, notes)
