"""The twin as a live source: samples on demand, sea state changed while it runs.

:class:`LiveTwin` wraps :meth:`vtwin.dynamics.timedomain.TimeDomainTwin.run` for a caller that paces it
(the ``vessel_sim`` ROS node): it computes chunks only when asked for samples up to a time, and a
new sea state takes effect from the last sample handed out. A change restarts the run from that
sample's displacement and velocity; the radiation memory restarts with it (the fluid memory of the
last ~30 s is lost: a transient of the order of one roll period), the well columns restart at rest
and the new waves start at full height (no ramp) so that the forcing does not dip.

The outputs are those of the ``recording/1`` topic schema (``docs/conventions.md``): CoG pose and
twist, IMU specific force and body rates at every named point, wave elevation at the probes and the
relative wave elevation at every watch point (``Vessel.watch_points``).
Plain Python: no ROS here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from vtwin.dynamics.relative_motion import relative_elevation_series
from vtwin.base.sea_state import SeaStateSetting
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin, point_kinematics, wave_ramp
from vtwin.hydro.waves import WaveField

__all__ = ["Samples", "LiveTwin", "schema_samples", "waves_for", "watch_point_xy"]

UNLIMITED_S = 1.0e7  # run length of an "unlimited" live run (115 days); jittered waves do not repeat


def waves_for(model, ds, s: SeaStateSetting, *, method: str = "jittered",
              duration_s: float | None = None) -> WaveField | None:
    """The wave field of a setting (None for calm water or a zero height), inside the database's band.

    ``method``: "jittered" (``s.n_components`` components that never repeat: a live run) or "fft" (the
    uniform grid of a run of ``duration_s``, which it repeats after; ``WaveField.from_spectrum``).
    """
    from vtwin.signals.spectra import jonswap

    s.validate()
    env = model.vessel.environment
    beta = math.radians(s.heading_deg)
    if s.kind == "calm" or (s.kind == "irregular" and s.hs_m == 0) or (s.kind == "regular" and s.amplitude_m == 0):
        return None
    if s.kind == "regular":
        return WaveField.regular(s.amplitude_m, s.period_s, beta, g=env.gravity, water_depth=env.water_depth)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    return WaveField.from_spectrum(lambda w: jonswap(w, s.hs_m, s.tp_s, s.gamma), beta, seed=s.seed,
                                   omega_min=lo, omega_max=hi, method=method, n_components=s.n_components,
                                   duration_s=duration_s, g=env.gravity, water_depth=env.water_depth,
                                   info={"hs_m": s.hs_m, "tp_s": s.tp_s, "gamma": s.gamma})


def watch_point_xy(model) -> dict:
    """Rest horizontal position of every watch point (``model.vessel.watch_points``) in the hydro frame,
    i.e. relative to the mean CoG in the world frame: name -> (x, y), m. The x, y of the watch points'
    relative elevation messages, as a probe's position."""
    return {n: tuple(float(c) for c in model.to_hydro(r)[:2]) for n, r in model.vessel.watch_points.items()}


@dataclass
class Samples:
    """Schema outputs of n samples: ``t_s`` (n,), ``pose6``/``twist6`` (n, 6), ``imu`` point -> (f, w)
    (n, 3) each, ``probes`` probe -> eta (n,), ``state`` (n, 12) displacements and velocities,
    ``relative`` watch point -> relative wave elevation (n,), m (positive: water towards the point)."""

    t_s: np.ndarray
    pose6: np.ndarray
    twist6: np.ndarray
    imu: dict = field(default_factory=dict)
    probes: dict = field(default_factory=dict)
    state: np.ndarray | None = None
    relative: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.t_s)

    def take(self, sl) -> "Samples":
        return Samples(self.t_s[sl], self.pose6[sl], self.twist6[sl], {k: (f[sl], w[sl]) for k, (f, w) in self.imu.items()},
                       {k: e[sl] for k, e in self.probes.items()}, None if self.state is None else self.state[sl],
                       {k: r[sl] for k, r in self.relative.items()})

    @staticmethod
    def concat(parts: list["Samples"]) -> "Samples":
        if not parts:
            raise ValueError("nothing to concatenate")
        if len(parts) == 1:
            return parts[0]
        p0 = parts[0]
        return Samples(np.concatenate([p.t_s for p in parts]), np.concatenate([p.pose6 for p in parts]),
                       np.concatenate([p.twist6 for p in parts]),
                       {k: (np.concatenate([p.imu[k][0] for p in parts]), np.concatenate([p.imu[k][1] for p in parts]))
                        for k in p0.imu},
                       {k: np.concatenate([p.probes[k] for p in parts]) for k in p0.probes},
                       np.concatenate([p.state for p in parts]) if p0.state is not None else None,
                       {k: np.concatenate([p.relative[k] for p in parts]) for k in p0.relative})


def schema_samples(model, chunk: dict, waves: WaveField | None, probes: dict, *, ramp_s: float = 0.0,
                   t_offset_s: float = 0.0) -> Samples:
    """Schema outputs of one run chunk (``TimeDomainTwin.run``): pose, twist, point IMUs, probes and the
    relative wave elevation at every watch point of the vessel.

    ``probes``: name -> (x, y) relative to the mean CoG (m); their elevation carries the run's ramp so
    that the recorded waves are the waves that drove it. ``relative``: per ``model.vessel.watch_points``
    entry, :func:`vtwin.dynamics.relative_motion.relative_elevation_series` (incident elevation at the point's rest
    horizontal position, with the same ramp, minus its vertical displacement; calm water: minus the
    displacement). ``t_offset_s`` is added to the chunk times.
    """
    t = chunk["t"]
    y = chunk["y"]
    x, v, a = y[:, :6], y[:, 6:12], chunk["a"]
    imu = {}
    for n, r in model.vessel.points.items():
        k = point_kinematics(model, r, x, v, a)
        imu[n] = (k["specific_force"], k["body_rates"])
    rates = (next(iter(imu.values()))[1] if imu else
             point_kinematics(model, model.vessel.loading.cog, x, v, a)["body_rates"])  # same at every point
    pr = {}
    for n, (px, py) in probes.items():
        pr[n] = (np.zeros_like(t) if waves is None else
                 waves.elevation(t, px, py) * wave_ramp(t - waves.t0, ramp_s))
    rel = {n: relative_elevation_series(model, waves, r, t, x, ramp_s=ramp_s)[0]
           for n, r in model.vessel.watch_points.items()}
    return Samples(t + t_offset_s, x.copy(), np.hstack([v[:, :3], rates]), imu, pr, y[:, :12].copy(), rel)


class LiveTwin:
    """A time-domain run delivered on demand, whose sea state can change while it runs.

    Parameters
    ----------
    model, ds : vessel model and hydrodynamic database
    sea : the initial :class:`SeaStateSetting`
    rate_hz : output sample rate, Hz; the time step is 1/rate_hz divided into steps of at most ``max_dt_s``
    nonlinear, wells : as :class:`vtwin.dynamics.timedomain.SimulationOptions`; None: the vessel file's
        ``simulation:`` block, else linear and static wells
    ramp_s : cosine ramp-in of the first sea state, s
    duration_s : run length, s (None: unlimited)
    probes : wave probes name -> (x, y), m (default one probe at the mean CoG)
        (the relative wave elevation is computed at every ``model.vessel.watch_points`` entry; their
        rest positions are ``watch_xy``)
    chunk_s : simulated time computed per chunk, s
    """

    def __init__(self, model, ds, sea: SeaStateSetting, *, rate_hz: float = 20.0, nonlinear: bool | None = None,
                 wells: str | None = None, ramp_s: float = 20.0, duration_s: float | None = None,
                 probes: dict | None = None, chunk_s: float = 5.0, max_dt_s: float = 0.1):
        if not (math.isfinite(rate_hz) and 0.5 <= rate_hz <= 1000):
            raise ValueError(f"rate_hz = {rate_hz}: must be within [0.5, 1000]")
        if duration_s is not None and not duration_s > 0:
            raise ValueError(f"duration_s = {duration_s}: must be > 0 (or None for unlimited)")
        self.model, self.ds = model, ds
        self.twin = TimeDomainTwin(model, ds)
        self.rate_hz = float(rate_hz)
        period = 1.0 / self.rate_hz
        self.output_every = max(1, math.ceil(period / max_dt_s - 1e-9))
        self.dt_s = period / self.output_every
        sim = model.vessel.simulation  # the vessel file's defaults (``simulation:`` block)
        self.nonlinear = bool(sim.get("nonlinear", False) if nonlinear is None else nonlinear)
        self.wells = sim.get("wells", "static") if wells is None else wells
        self.duration_s = duration_s
        self.probes = dict({"origin": (0.0, 0.0)} if probes is None else probes)
        self.watch_xy = watch_point_xy(model)  # watch point -> rest (x, y) relative to the mean CoG, m
        self.chunk_steps = max(1, int(round(chunk_s / self.dt_s)))
        self._ramp_first = float(ramp_s)
        self.sea = sea.validate()
        self.restarts = 0
        self._buf: list[Samples] = []
        self._last: Samples | None = None  # last delivered sample (1 row)
        self._t_base = 0.0
        self._done = False
        self._start(sea, initial=None, ramp_s=self._ramp_first)

    # ------------------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Time of the last sample handed out (s; -inf before the first)."""
        return -math.inf if self._last is None else float(self._last.t_s[-1])

    @property
    def finished(self) -> bool:
        return self._done and not self._buf

    def _start(self, sea: SeaStateSetting, *, initial, ramp_s: float):
        waves = waves_for(self.model, self.ds, sea)
        remaining = UNLIMITED_S if self.duration_s is None else self.duration_s - max(self._t_base, 0.0)
        if remaining <= 0:
            self._done = True
            self._gen = None
            return
        opts = SimulationOptions(duration_s=remaining, dt_s=self.dt_s, nonlinear=self.nonlinear, wells=self.wells,
                                 ramp_s=ramp_s, output_every=self.output_every, chunk_steps=self.chunk_steps)
        if initial is not None:
            opts = replace(opts, initial_displacement=tuple(initial[:6]), initial_velocity=tuple(initial[6:12]))
        self._waves = waves
        self._ramp = ramp_s
        self._gen = self.twin.run(waves, opts)
        self._skip_first = initial is not None  # the restart's t = 0 sample is the last delivered one
        self._done = False

    def set_sea_state(self, sea: SeaStateSetting) -> None:
        """Change the waves from the last sample handed out on (computed samples after it are dropped)."""
        sea = sea.validate()
        self.sea = sea
        self._buf = []
        if self._last is None:  # nothing delivered yet: start afresh with the first-run ramp
            self._t_base = 0.0
            self._start(sea, initial=None, ramp_s=self._ramp_first)
            return
        self._t_base = float(self._last.t_s[-1])
        self.restarts += 1
        self._start(sea, initial=self._last.state[-1], ramp_s=0.0)

    def _pull(self) -> bool:
        if self._gen is None:
            self._done = True
            return False
        try:
            chunk = next(self._gen)
        except StopIteration:
            self._gen = None
            self._done = True
            return False
        s = schema_samples(self.model, chunk, self._waves, self.probes, ramp_s=self._ramp, t_offset_s=self._t_base)
        if self._skip_first:
            self._skip_first = False
            s = s.take(slice(1, None))
        if len(s):
            self._buf.append(s)
        return True

    def prepare(self) -> None:
        """Compute the first chunk now (the radiation fit and the first integration steps), so that a caller
        that starts a wall clock afterwards is not a chunk's computation behind it.  Nothing is handed out."""
        if not self._buf and not self._done and self._last is None:
            self._pull()

    def samples_until(self, t_s: float, *, max_samples: int | None = None) -> Samples | None:
        """Every sample with time <= t_s not handed out yet (at most ``max_samples``); None if none is due."""
        def buffered_end():
            return self._buf[-1].t_s[-1] if self._buf else self.t_s
        while buffered_end() < t_s and not self._done:
            if not self._pull():
                break
        if not self._buf:
            return None
        allbuf = Samples.concat(self._buf)
        k = int(np.searchsorted(allbuf.t_s, t_s, side="right"))
        if max_samples is not None:
            k = min(k, max_samples)
        if k == 0:
            self._buf = [allbuf]
            return None
        out, rest = allbuf.take(slice(0, k)), allbuf.take(slice(k, None))
        self._buf = [rest] if len(rest) else []
        self._last = out.take(slice(-1, None))
        return out

