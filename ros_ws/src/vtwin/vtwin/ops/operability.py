"""Operability advice: predicted criteria utilisation per wave heading, sea state from probes, trends.

What an onboard decision-support display needs (issue 4, item 3):

* :func:`predict` -- for a sea state in force, the linear frequency-domain statistics of every
  (location, channel) the seakeeping criteria need, for each relative wave heading, checked with
  :func:`vtwin.ops.criteria.evaluate_criterion`; per operation mode the utilisation (value / limit, the
  largest over the mode's criteria), the governing criterion and the best heading;
* :func:`estimate_sea_state` -- Hs, Tp, Tz of a wave-probe record (Welch spectrum);
* :func:`time_to_limit` -- linear trend of a utilisation history and the time until it reaches 1;
* :func:`polar_plot` -- the polar operability diagram (PNG).

Headings are the project's relative wave direction (``docs/conventions.md``): the direction the waves
travel *towards*, measured from the bow towards port: 180 deg head seas, 0 following seas,
90 deg waves travelling to port (coming from starboard), 270 deg coming from port.

Spectral channel statistics (one-sided response spectra ``S_x = sum_k w_k |H_k|^2 S_eta`` over the
spreading components k, on the sea state's frequency grid inside the database range -- the grid
:func:`vtwin.dynamics.seakeeping.sea_state_response` uses):

* ``rms = sqrt(m0)``, ``mean = 0`` (linear response about the static equilibrium),
  ``tz_s = 2 pi sqrt(m0/m2)``, ``significant = 2 rms``;
* ``max_abs`` = most probable maximum single amplitude ``rms sqrt(2 ln(T/Tz))`` in the exposure T:
  the criterion's ``parameters["exposure_s"]`` if it has one, else :func:`predict`'s ``exposure_s``,
  else 3 h;
* ``weighted_rms`` (``acc_z`` only): ``sqrt(integral |W_f(f)|^2 S_acc dw)``, ISO 2631-1 W_f
  (:func:`vtwin.ops.criteria.iso2631_wf`, ``f = w / 2 pi``);
* ``impact_h`` / ``impact_v`` (vessel): the leg impact force of :mod:`vtwin.dynamics.leg_impact` per unit roll /
  pitch rate times the rate, ``H = c (-i w) H_rotation``: its ``max_abs`` is the design impact load
  (most probable maximum rate in the exposure, Eq. 17 / 18);
* ``rel_z`` / ``air_gap`` at a watch point (:attr:`vtwin.hydro.vessel.Vessel.watch_points`): the relative
  wave elevation RAO of :func:`vtwin.dynamics.relative_motion.relative_elevation_rao` (incident wave minus the
  point's vertical motion); ``air_gap`` has the static clearance as its mean;
* ``inclination`` (total tilt ``arccos(cos roll cos pitch) ~ sqrt(roll^2 + pitch^2)``): treated as one
  narrow-band process with the spectrum ``S_roll + S_pitch`` (so ``m0 = m0_roll + m0_pitch``, the exact
  mean square of the small-angle tilt whatever the roll-pitch phase). Its ``max_abs`` is then exact
  when roll and pitch move in phase or one of them is zero, and conservative otherwise (for
  uncorrelated roll and pitch of equal variance the true maximum of the tilt magnitude is lower by
  up to a factor sqrt(2)).

Quadratic (and ``eq7``) viscous damping is linearised per heading: the equivalent damping depends on
the response, hence on the heading, so those vessels get one :func:`vtwin.dynamics.response.compute_rao`
iteration per heading (exactly what :func:`vtwin.dynamics.seakeeping.sea_state_response` does for that
heading); vessels with linear damping only get one call for all directions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtwin import DOF_NAMES
from vtwin.ops.criteria import WATCH_CHANNELS, ChannelStatistics, CriteriaSet, evaluate_criterion, iso2631_wf
from vtwin.base.errors import WaveRecordError
from vtwin.dynamics.leg_impact import IMPACT_CHANNELS as _IMPACT
from vtwin.dynamics.response import WaveSpectrum, compute_rao, needs_linearisation
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA

__all__ = ["ModePrediction", "OperabilityPrediction", "estimate_sea_state", "polar_plot", "predict",
           "time_to_limit", "DEFAULT_EXPOSURE_S", "VESSEL_CHANNELS", "POINT_CHANNELS"]

DEFAULT_EXPOSURE_S = 3 * 3600.0
VESSEL_CHANNELS = ("surge", "sway", "heave", "roll", "pitch", "yaw", "inclination")
POINT_CHANNELS = ("acc_x", "acc_y", "acc_z", "disp_z", "vel_z")
# point channel -> (key of RAO.point(), axis)
_POINT_KEYS = {"acc_x": ("acc_ship", 0), "acc_y": ("acc_ship", 1), "acc_z": ("acc_ship", 2),
               "disp_z": ("displacement", 2), "vel_z": ("velocity", 2)}
_TIE_RTOL = 1e-6  # utilisations this close count as equal when choosing the best heading


# ----------------------------------------------------------------------------- result objects
@dataclass
class ModePrediction:
    """Predicted utilisation of one operation mode over the headings.

    Attributes
    ----------
    mode, description : the operation mode's id and text
    utilisation : (n,) largest utilisation (value / limit) over the mode's criteria per heading
        (NaN where no criterion could be evaluated)
    governing : (n,) list of (criterion id, location) giving that maximum, None where NaN
    per_criterion : (criterion id, location) -> (n,) utilisation (NaN: no data)
    best_heading_deg, best_utilisation : heading of the smallest ``utilisation`` (ties: the one closest
        to the current heading, else the first); NaN when every heading is NaN
    current_utilisation, current_governing : at the current heading (None if not given)
    """

    mode: str
    description: str
    utilisation: np.ndarray
    governing: list
    per_criterion: dict
    best_heading_deg: float
    best_utilisation: float
    current_utilisation: float | None = None
    current_governing: tuple | None = None

    def governing_at(self, i: int) -> dict:
        """``{"criterion", "location", "utilisation"}`` at heading index i (None values if no data)."""
        g = self.governing[i]
        u = float(self.utilisation[i])
        return {"criterion": g[0] if g else None, "location": g[1] if g else None,
                "utilisation": u if math.isfinite(u) else None}


@dataclass
class OperabilityPrediction:
    """Result of :func:`predict`.

    Attributes
    ----------
    headings_deg : (n,) relative wave headings, deg (going-towards, 180 head seas)
    hs_m, tp_s, gamma, spreading_s : the JONSWAP sea state (spreading_s 0: long-crested)
    exposure_s : default exposure for the most probable maxima, s
    modes : mode id -> :class:`ModePrediction`
    current_heading_deg : the heading in force, deg (None if not given)
    results : per heading, the list of :class:`vtwin.ops.criteria.CriterionResult`
    current_results : the same at the current heading (None if not given)
    vessel : vessel name
    notes : what the prediction left out (criteria matching no point, energy outside the database, ...)
    """

    headings_deg: np.ndarray
    hs_m: float
    tp_s: float
    gamma: float
    spreading_s: float
    exposure_s: float
    modes: dict
    current_heading_deg: float | None = None
    results: list = field(default_factory=list, repr=False)
    current_results: list | None = field(default=None, repr=False)
    vessel: str = ""
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        """JSON-able dict: the sea state and per mode the ``/operability`` "predicted" block
        (``current_heading_deg``, ``utilisation_at_current``, ``best_heading_deg``,
        ``utilisation_at_best``, ``polar: {headings_deg, utilisation}``) plus the governing criterion
        at the best and current headings and per heading (``polar.governing``, "id@location")."""
        def num(x):
            return float(x) if x is not None and math.isfinite(float(x)) else None

        modes = {}
        for mid, m in self.modes.items():
            ib = _index_of(self.headings_deg, m.best_heading_deg)
            cur_g = None
            if m.current_governing is not None or self.current_heading_deg is not None:
                g = m.current_governing
                cur_g = {"criterion": g[0] if g else None, "location": g[1] if g else None,
                         "utilisation": num(m.current_utilisation)}
            modes[mid] = {
                "current_heading_deg": num(self.current_heading_deg),
                "utilisation_at_current": num(m.current_utilisation),
                "best_heading_deg": num(m.best_heading_deg),
                "utilisation_at_best": num(m.best_utilisation),
                "polar": {"headings_deg": [float(h) for h in self.headings_deg],
                          "utilisation": [num(u) for u in m.utilisation],
                          "governing": [f"{g[0]}@{g[1]}" if g else None for g in m.governing]},
                "governing_at_best": m.governing_at(ib) if ib is not None else None,
                "governing_at_current": cur_g,
            }
        return {"vessel": self.vessel, "hs_m": self.hs_m, "tp_s": self.tp_s, "gamma": self.gamma,
                "spreading_s": self.spreading_s, "exposure_s": self.exposure_s,
                "heading_convention": "going_towards_from_bow_to_port_180_head_seas",
                "modes": modes, "notes": list(self.notes)}

    def table(self) -> str:
        """Plain-text table: mode, best heading, utilisation at best / current, governing criterion."""
        cur = self.current_heading_deg
        head = (f"{'mode':28s} {'best deg':>8s} {'util best':>9s} "
                f"{'util @' + (f'{cur:g}' if cur is not None else '-'):>9s}  governing (best / current)")
        lines = [head]
        for mid, m in self.modes.items():
            ib = _index_of(self.headings_deg, m.best_heading_deg)
            gb = m.governing[ib] if ib is not None else None
            gc = m.current_governing
            ub = _fmt(m.best_utilisation)
            uc = _fmt(m.current_utilisation) if m.current_utilisation is not None else "-"
            bh = f"{m.best_heading_deg:g}" if math.isfinite(m.best_heading_deg) else "-"
            lines.append(f"{mid:28s} {bh:>8s} {ub:>9s} {uc:>9s}  {_g(gb)}"
                         + (f" / {_g(gc)}" if cur is not None else ""))
        return "\n".join(lines)


def _fmt(u):
    return f"{u:.3f}" if u is not None and math.isfinite(u) else "n/a"


def _g(g):
    return f"{g[0]}@{g[1]}" if g else "no data"


def _index_of(headings, h):
    if h is None or not math.isfinite(h):
        return None
    return int(np.argmin(np.abs(np.asarray(headings) - h)))


def _angle_distance_deg(a, b):
    d = np.mod(np.asarray(a, float) - b, 360.0)
    return np.minimum(d, 360.0 - d)


# ----------------------------------------------------------------------------- spectral channels
class _HeadingSpectra:
    """Lazy, cached spectral moments of the channels for one heading (its spreading components)."""

    def __init__(self, model, raos, weights, omega, s_eta, wf2, point_cache, impact=None):
        self.model = model
        self.impact = impact  # vtwin.dynamics.leg_impact.ImpactCoefficients or None
        self.raos = raos  # list over components of (RAO, k)
        self.w = weights
        self.omega = omega
        self.s = s_eta
        self.wf2 = wf2  # |W_f|^2 on omega
        self.points = point_cache
        self.cache = {}

    def _point(self, name, rao, k):
        key = (id(rao), k, name)
        if key not in self.points:
            self.points[key] = rao.point(self.model.vessel.points[name], k)
        return self.points[key]

    def _transfer(self, location, channel):
        """List over components of H(omega) (complex), or None if unknown."""
        if location == "vessel":
            if channel in DOF_NAMES:
                i = DOF_NAMES.index(channel)
                return [r.xi[k, :, i] for r, k in self.raos]
            if channel in _IMPACT and self.impact is not None:
                # impact force = coefficient x angular velocity (-i w theta): vtwin.dynamics.leg_impact
                attr, i = _IMPACT[channel]
                c = getattr(self.impact, attr)
                return [c * (-1j * self.omega) * r.xi[k, :, i] for r, k in self.raos]
            return None
        if channel in WATCH_CHANNELS:
            wp = self.model.vessel.watch_points
            if location not in wp:
                return None
            from vtwin.dynamics.relative_motion import relative_elevation_rao

            key = ("rel", location) + tuple((id(r), k) for r, k in self.raos)
            if key not in self.points:
                self.points[key] = [relative_elevation_rao(self.model, r, wp[location], k) for r, k in self.raos]
            return self.points[key]
        if location not in self.model.vessel.points or channel not in _POINT_KEYS:
            return None
        key, axis = _POINT_KEYS[channel]
        return [self._point(location, r, k)[key][:, axis] for r, k in self.raos]

    def spectrum(self, location, channel):
        if location == "vessel" and channel == "inclination":
            sr, sp = self.spectrum("vessel", "roll"), self.spectrum("vessel", "pitch")
            return sr + sp
        h = self._transfer(location, channel)
        if h is None:
            return None
        return sum(wk * np.abs(hk) ** 2 for wk, hk in zip(self.w, h)) * self.s

    def moments(self, location, channel):
        """(m0, m2, m0 of the W_f-weighted spectrum or None) or None if the channel is unknown."""
        key = (location, channel)
        if key not in self.cache:
            sx = self.spectrum(location, channel)
            if sx is None:
                self.cache[key] = None
            else:
                om = self.omega
                m0 = float(np.trapezoid(sx, om))
                m2 = float(np.trapezoid(om ** 2 * sx, om))
                mw = float(np.trapezoid(self.wf2 * sx, om)) if channel == "acc_z" else None
                self.cache[key] = (m0, m2, mw)
        return self.cache[key]

    def statistics(self, location, channel, exposure_s) -> ChannelStatistics | None:
        mom = self.moments(location, channel)
        if mom is None:
            return None
        m0, m2, mw = mom
        rms = math.sqrt(max(m0, 0.0))
        tz = 2 * math.pi * math.sqrt(m0 / m2) if m0 > 0 and m2 > 0 else float("nan")
        n_cycles = exposure_s / tz if math.isfinite(tz) else float("nan")
        if rms == 0.0:
            mpm = 0.0
        elif n_cycles > 1:
            mpm = rms * math.sqrt(2 * math.log(n_cycles))
        else:  # exposure shorter than one mean period: no Rayleigh maximum
            mpm = float("nan")
        mean = 0.0
        if channel == "air_gap":  # the air gap's mean is the static clearance; rel_z and the motions are zero-mean
            from vtwin.dynamics.relative_motion import static_clearance

            mean = static_clearance(self.model, self.model.vessel.watch_points[location])
        return ChannelStatistics(rms=rms, mean=mean, max_abs=mpm, tz_s=tz, n=0, duration_s=float(exposure_s),
                                 weighted_rms=math.sqrt(max(mw, 0.0)) if mw is not None else None)


def _best_index(headings, utilisation, current_heading_deg=None):
    """Index of the smallest finite utilisation; among ties (within ``_TIE_RTOL``) the heading closest
    to ``current_heading_deg`` (angular distance), else the first; None if none is finite."""
    u = np.asarray(utilisation, float)
    if not np.any(np.isfinite(u)):
        return None
    umin = float(np.nanmin(u))
    cand = np.flatnonzero(np.isfinite(u) & (u <= umin * (1 + _TIE_RTOL) + 1e-12))
    if current_heading_deg is not None and cand.size > 1:
        return int(cand[np.argmin(_angle_distance_deg(np.asarray(headings, float)[cand], current_heading_deg))])
    return int(cand[0])


def _dir_key(b):
    return round(float(np.mod(b, 2 * math.pi)), 9)


# ----------------------------------------------------------------------------- prediction
def predict(model, ds, criteria: CriteriaSet, *, hs_m: float, tp_s: float, gamma: float = DEFAULT_SEA.gamma,
            headings_deg=range(0, 360, 15), exposure_s: float | None = None, spreading_s: float = 0.0,
            current_heading_deg: float | None = None, viscous_model: str = "constant",
            n_directions: int = 15) -> OperabilityPrediction:
    """Predicted utilisation of every criterion per relative wave heading, per operation mode.

    Parameters
    ----------
    model, ds : :class:`vtwin.hydro.model.VesselModel` and its hydrodynamic database
    criteria : the criteria set; glob locations are expanded to the vessel's points
        (``criteria.for_vessel``), criteria matching no point are dropped (listed in ``notes``)
    hs_m, tp_s, gamma : JONSWAP significant wave height (m), peak period (s), peak enhancement
    headings_deg : relative wave headings, deg (going-towards; 180 head seas, 90 waves from starboard)
    exposure_s : exposure for most probable maxima, s, for criteria without ``parameters["exposure_s"]``
        (default 3 h)
    spreading_s : cos-2s spreading exponent (0: long-crested), ``n_directions`` components over +-90 deg
    current_heading_deg : the heading in force, deg: its utilisation is computed too (exactly, also
        off the heading grid) and breaks ties between equally good headings
    viscous_model : "constant" or "eq7" (see :func:`vtwin.dynamics.response.compute_rao`)

    Returns
    -------
    OperabilityPrediction
    """
    if not (hs_m > 0 and tp_s > 0 and gamma >= 1):
        raise ValueError(f"sea state needs hs_m > 0, tp_s > 0, gamma >= 1 (got {hs_m}, {tp_s}, {gamma})")
    if exposure_s is not None and not exposure_s > 0:
        raise ValueError(f"exposure_s must be > 0 s (got {exposure_s})")
    default_exposure = DEFAULT_EXPOSURE_S if exposure_s is None else float(exposure_s)
    headings = np.asarray([float(h) for h in headings_deg], float)
    if headings.size == 0:
        raise ValueError("headings_deg is empty: give at least one heading")
    crit, notes = criteria.for_vessel(list(model.vessel.points), list(model.vessel.watch_points))
    notes = list(notes)
    if any(c.channel in WATCH_CHANNELS for c in crit.criteria()):
        from vtwin.dynamics.relative_motion import elevation_model

        notes.append(elevation_model(model))
    impact = None
    if any(c.location == "vessel" and c.channel in _IMPACT for c in crit.criteria()):
        from vtwin.dynamics.leg_impact import LegImpactError, impact_coefficients

        try:
            impact = impact_coefficients(model, ds)
        except LegImpactError as exc:
            notes.append(str(exc))
    all_h = list(headings)
    i_cur = None
    if current_heading_deg is not None:
        current_heading_deg = float(current_heading_deg)
        close = np.flatnonzero(_angle_distance_deg(headings, current_heading_deg) < 1e-9)
        if close.size:
            i_cur = int(close[0])
        else:
            all_h.append(current_heading_deg)
            i_cur = len(all_h) - 1

    # the sea state per heading, on sea_state_response's grid (inside the database range)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    seas = [WaveSpectrum.jonswap(hs_m, tp_s, gamma, h, spreading_s=spreading_s, n_directions=n_directions)
            for h in all_h]
    inside = (seas[0].omega >= lo) & (seas[0].omega <= hi)
    om = seas[0].omega[inside]
    s_eta = seas[0].spectrum[inside]
    m0_all = float(np.trapezoid(seas[0].spectrum, seas[0].omega))
    frac = float(np.trapezoid(s_eta, om)) / m0_all
    if frac < 0.99:
        notes.append(f"only {100 * frac:.1f} % of the wave variance lies inside the database's "
                     f"{lo:.2f}-{hi:.2f} rad/s; statistics miss the rest")
    seas = [WaveSpectrum(om, s_eta, s.heading, s.directions, s.weights, s.label) for s in seas]

    # RAOs: one call for every direction (linear damping), else one linearisation per heading
    comps = [s.components() for s in seas]
    per_heading = []  # list over headings of list over components of (RAO, k)
    if not needs_linearisation(model, viscous_model):
        keys, dirs = {}, []
        for cs in comps:
            for b, _ in cs:
                kb = _dir_key(b)
                if kb not in keys:
                    keys[kb] = len(dirs)
                    dirs.append(b)
        rao = compute_rao(model, ds, headings=dirs, omega=om, viscous_model=viscous_model)
        notes += rao.notes
        per_heading = [[(rao, keys[_dir_key(b)]) for b, _ in cs] for cs in comps]
    else:
        for h, s, cs in zip(all_h, seas, comps):
            rao_h = compute_rao(model, ds, headings=[b for b, _ in cs], omega=om, sea_state=s,
                                viscous_model=viscous_model)
            notes += [f"heading {h:g} deg: {n}" for n in rao_h.notes]
            per_heading.append([(rao_h, k) for k in range(len(cs))])

    wf2 = np.abs(np.asarray(iso2631_wf(om / (2 * math.pi)))) ** 2
    point_cache = {}
    crit_list = crit.criteria()
    results = []
    for cs, raos in zip(comps, per_heading):
        spec = _HeadingSpectra(model, raos, np.array([w for _, w in cs]), om, s_eta, wf2, point_cache, impact)
        res_h = []
        for c in crit_list:
            exp_c = float(c.parameters.get("exposure_s", default_exposure)) if c.parameters else default_exposure
            res_h.append(evaluate_criterion(c, lambda loc, ch, e=exp_c: spec.statistics(loc, ch, e)))
        results.append(res_h)
    unknown = sorted({f"{r.criterion.id}@{r.location} ({r.criterion.channel})" for r in results[0]
                      if r.utilisation is None})
    if unknown:
        notes.append("no spectral prediction for: " + ", ".join(unknown))

    n = len(headings)
    modes = {}
    for mid, mode in crit.modes.items():
        keys = [(c.id, c.location) for c in mode.criteria]
        if not keys:  # for_vessel noted why
            continue
        u_all = np.full((len(all_h), len(keys)), np.nan)
        col = {k: i for i, k in enumerate(keys)}
        for j, res_h in enumerate(results):
            for r in res_h:
                i = col.get((r.criterion.id, r.location))
                if r.criterion.mode == mid and i is not None and r.utilisation is not None:
                    u_all[j, i] = float(r.utilisation)
        has = np.any(np.isfinite(u_all), axis=1)
        util = np.where(has, np.nanmax(np.where(np.isfinite(u_all), u_all, -np.inf), axis=1), np.nan)
        gov = [keys[int(np.nanargmax(np.where(np.isfinite(u_all[j]), u_all[j], -np.inf)))] if has[j] else None
               for j in range(len(all_h))]
        u_grid = util[:n]
        ib = _best_index(headings, u_grid, current_heading_deg)
        best_h, best_u = (float(headings[ib]), float(u_grid[ib])) if ib is not None else (math.nan, math.nan)
        modes[mid] = ModePrediction(
            mode=mid, description=mode.description, utilisation=u_grid, governing=gov[:n],
            per_criterion={k: u_all[:n, i] for i, k in enumerate(keys)}, best_heading_deg=best_h,
            best_utilisation=best_u,
            current_utilisation=float(util[i_cur]) if i_cur is not None else None,
            current_governing=gov[i_cur] if i_cur is not None else None)
    return OperabilityPrediction(
        headings_deg=headings, hs_m=float(hs_m), tp_s=float(tp_s), gamma=float(gamma),
        spreading_s=float(spreading_s), exposure_s=default_exposure, modes=modes,
        current_heading_deg=current_heading_deg, results=results[:n],
        current_results=results[i_cur] if i_cur is not None else None, vessel=model.vessel.name,
        notes=notes)


# ----------------------------------------------------------------------------- sea state from a probe
MIN_RECORD_S = 600.0
WELCH_SEGMENT_S = 256.0  # longest Welch segment, s: resolution 1/256 Hz (3.5 % of 1/9 s)
WELCH_MIN_SEGMENTS = 8  # shorter records: an eighth of the record (15 half-overlapping segments)


def estimate_sea_state(t_s, eta_m, *, min_duration_s: float = MIN_RECORD_S, f_max_hz: float = 1.0) -> dict:
    """Hs, Tp, Tz of a wave-probe elevation record.

    * ``m0`` is the variance of the record about its mean (m^2) and ``hs_m = 4 sqrt(m0)``;
    * ``tp_s`` is the period of the peak of a Welch spectrum (Hann windows, 50 % overlap), refined by a
      parabola through the largest bin and its neighbours.  Segment length: 256 s (resolution
      ``df_hz`` = 0.0039 Hz, 3.5 % of the peak frequency of a 9 s sea), or an eighth of the record when
      that is shorter (records under 34 min); a longer record averages more segments
      (``n_segments = 2 T / T_seg - 1``), and each bin's relative standard error is
      ``bin_rel_std = sqrt(1.06 / n_segments)`` (Welch 1967, Hann windows with 50 % overlap);
    * ``tz_s = 2 pi sqrt(m0/m2)`` with the moments of the Welch spectrum up to ``f_max_hz``
      (default 1 Hz, above the energy of sea waves; probe noise beyond it would inflate m2).

    Parameters
    ----------
    t_s : (n,) sample times, s: uniform (within 1 % of the mean step) and increasing
    eta_m : (n,) surface elevation, m, finite
    min_duration_s : shortest record accepted, s (default 600 s: its 75 s segments resolve 0.013 Hz,
        12 % of the peak frequency of a 9 s sea; 20 min is the usual record)

    Returns
    -------
    dict
        ``hs_m, tp_s, tz_s, m0`` (m^2), ``duration_s``, ``dt_s``, ``nperseg``, ``n_segments``, ``df_hz``,
        ``bin_rel_std``,
        ``tp_q4_s`` (the period of the S^4-weighted mean frequency ``int f S^4 / int S^4``, Young 1995:
        about half the scatter of the peak from a 20 min record, but biased short by about 1 % for a
        JONSWAP gamma 3.3 and 5 % for Pierson-Moskowitz spectra),
        ``hs_rel_std`` (relative standard error of Hs from the record length,
        ``0.5 sqrt(2 pi integral S^2 dw / T) / m0`` with the Welch spectrum S).

    Raises
    ------
    WaveRecordError
        Records with NaN, non-uniform or non-increasing stamps, too few samples or too short.
    """
    from scipy.signal import welch

    t = np.asarray(t_s, float).ravel()
    x = np.asarray(eta_m, float).ravel()
    if t.shape != x.shape:
        raise WaveRecordError(f"wave record: {t.size} times but {x.size} elevations; give one per sample")
    bad = int(np.count_nonzero(~np.isfinite(x))) + int(np.count_nonzero(~np.isfinite(t)))
    if bad:
        raise WaveRecordError(f"wave record has {bad} NaN/inf values; drop or fill them before estimating "
                              "the sea state")
    if t.size < 64:
        raise WaveRecordError(f"wave record has {t.size} samples; at least 64 are needed")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise WaveRecordError("wave record times are not strictly increasing; sort the samples and drop "
                              "repeated stamps")
    dt_mean = float((t[-1] - t[0]) / (t.size - 1))
    if np.max(np.abs(dt - dt_mean)) > 0.01 * dt_mean:
        raise WaveRecordError(f"wave record is not uniformly sampled (steps {dt.min():.4g}-{dt.max():.4g} s); "
                              "resample it to a constant step")
    duration = float(t[-1] - t[0] + dt_mean)
    if duration < min_duration_s:
        raise WaveRecordError(f"wave record covers {duration:.0f} s; at least {min_duration_s:.0f} s are needed "
                              "for a spectral estimate (20 min is usual)")
    if dt_mean > 1.0:
        raise WaveRecordError(f"wave record step {dt_mean:.3g} s is too coarse: sample at 1 Hz or faster "
                              "(wind-sea energy reaches 0.5 Hz)")
    x = x - x.mean()
    m0 = float(np.mean(x ** 2))
    if not m0 > 0:
        raise WaveRecordError("wave record is flat (zero variance): no sea state to estimate")
    fs = 1.0 / dt_mean
    nperseg = max(16, min(x.size // WELCH_MIN_SEGMENTS, int(round(WELCH_SEGMENT_S / dt_mean))))
    n_seg = (x.size - nperseg) // (nperseg - nperseg // 2) + 1
    f, p = welch(x, fs=fs, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant")
    df = float(f[1] - f[0])
    j = int(np.argmax(p[1:])) + 1
    fp = f[j]
    if 1 <= j < len(p) - 1:
        a, b, c = p[j - 1], p[j], p[j + 1]
        den = a - 2 * b + c
        if den < 0:
            fp = f[j] + 0.5 * (a - c) / den * df
    keep = f <= f_max_hz
    w = 2 * math.pi * f[keep]
    s_w = p[keep] / (2 * math.pi)  # one-sided per rad/s
    m0_w = float(np.trapezoid(s_w, w))
    m2_w = float(np.trapezoid(w ** 2 * s_w, w))
    rel_var_m0 = 2 * math.pi * float(np.trapezoid(s_w ** 2, w)) / duration / m0_w ** 2
    fq = float(np.trapezoid(f * p ** 4, f) / np.trapezoid(p ** 4, f))
    return {"hs_m": 4.0 * math.sqrt(m0), "tp_s": float(1.0 / fp), "tp_q4_s": 1.0 / fq,
            "tz_s": 2 * math.pi * math.sqrt(m0_w / m2_w), "m0": m0, "duration_s": duration, "dt_s": dt_mean,
            "nperseg": int(nperseg), "n_segments": int(n_seg), "df_hz": df,
            "bin_rel_std": math.sqrt(1.06 / n_seg), "hs_rel_std": 0.5 * math.sqrt(rel_var_m0)}


# ----------------------------------------------------------------------------- trend
def time_to_limit(t_s, utilisation, *, horizon_s: float = 3600.0) -> dict:
    """Linear trend of a utilisation history and the time until it reaches 1.

    Least-squares line ``u = a + b t`` through the finite samples (NaN / None: no data, dropped).
    The present value is the line at the last sample time, ``u_now``.

    Parameters
    ----------
    t_s : (n,) sample times, s
    utilisation : (n,) utilisation (value / limit) at those times
    horizon_s : largest time to the limit reported, s (a trend extrapolated further is not advice)

    Returns
    -------
    dict
        ``trend_per_h`` (utilisation change per hour, b * 3600), ``time_to_limit_s``: 0 if ``u_now >= 1``,
        ``(1 - u_now) / b`` if rising and within ``horizon_s``, else None (falling, flat or beyond the
        horizon); ``r2`` the coefficient of determination (None when the samples do not vary),
        ``u_now``, ``n`` samples used.  With fewer than 3 samples or a zero time span every value is None.
    """
    t = np.asarray(t_s, float).ravel()
    u = np.asarray([np.nan if v is None else v for v in np.asarray(utilisation, dtype=object).ravel()], float)
    if t.shape != u.shape:
        raise ValueError(f"time_to_limit: {t.size} times but {u.size} utilisations")
    if not horizon_s > 0:
        raise ValueError(f"horizon_s must be > 0 (got {horizon_s})")
    ok = np.isfinite(t) & np.isfinite(u)
    t, u = t[ok], u[ok]
    out = {"trend_per_h": None, "time_to_limit_s": None, "r2": None, "u_now": None, "n": int(t.size)}
    if t.size < 3 or np.ptp(t) <= 0:
        return out
    tc = t - t.mean()
    b = float(np.sum(tc * (u - u.mean())) / np.sum(tc ** 2))
    a = float(u.mean())
    fit = a + b * tc
    ss_tot = float(np.sum((u - u.mean()) ** 2))
    r2 = 1.0 - float(np.sum((u - fit) ** 2)) / ss_tot if (np.ptp(u) > 0 and ss_tot > 0) else None
    u_now = a + b * float(tc[np.argmax(t)])
    out.update(trend_per_h=b * 3600.0, r2=r2, u_now=u_now)
    if u_now >= 1.0:
        out["time_to_limit_s"] = 0.0
    elif b > 0:
        dt = (1.0 - u_now) / b
        out["time_to_limit_s"] = dt if dt <= horizon_s else None
    return out


# ----------------------------------------------------------------------------- polar diagram
R_MAX_PLOT = 3.0  # utilisation axis limit: beyond 3 times the limit the exact value is no advice


def polar_plot(prediction: OperabilityPrediction, path, *, current_heading_deg: float | None = None,
               title: str | None = None) -> Path:
    """Polar operability diagram (PNG): utilisation per mode against the relative wave heading.

    The ship points up; the angle is the heading of :func:`predict` (waves going towards, from the bow
    towards port) drawn with 180 deg (head seas, waves from ahead) at the top, 0 (following seas) at the
    bottom and 90 deg (waves travelling to port, i.e. coming from starboard) on the right -- the side the
    waves come from, as the ship's officer sees it.  One closed trace per mode, the limit circle
    utilisation = 1 (red, dashed), a marker at each mode's best heading and a radial line at the current
    heading (``current_heading_deg`` or the prediction's).

    Returns
    -------
    pathlib.Path of the PNG written
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cur = current_heading_deg if current_heading_deg is not None else prediction.current_heading_deg
    h = np.asarray(prediction.headings_deg, float)
    order = np.argsort(np.mod(h, 360.0))
    th = np.radians(np.mod(h[order], 360.0))
    fig = plt.figure(figsize=(9.0, 7.5))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("S")
    ax.set_theta_direction(1)  # counter-clockwise from the bottom: 90 on the right (from starboard)
    umax = 1.2
    n_modes = len(prediction.modes)
    cmap = plt.get_cmap("tab10" if n_modes <= 10 else "tab20")
    for i, (mid, m) in enumerate(prediction.modes.items()):
        u = np.asarray(m.utilisation, float)[order]
        if not np.any(np.isfinite(u)):
            continue
        umax = max(umax, float(np.nanmax(u)) * 1.08)
        closed = np.abs(np.mod(h.max() - h.min() + 360.0 / max(len(h), 1), 360.0)) < 1e-6
        tt, uu = (np.append(th, th[0]), np.append(u, u[0])) if closed and len(h) > 2 else (th, u)
        col = cmap(i % cmap.N)
        ax.plot(tt, uu, ("-", "--", "-.")[(i // cmap.N) % 3], marker="o", ms=3, lw=1.5, color=col, label=mid)
        if math.isfinite(m.best_heading_deg):
            ax.plot([math.radians(m.best_heading_deg)], [m.best_utilisation], marker="*", ms=15, color=col,
                    mec="k", ls="none")
    circle = np.linspace(0, 2 * np.pi, 361)
    ax.plot(circle, np.ones_like(circle), "--", color="red", lw=1.5, label="limit (utilisation 1)")
    if cur is not None:
        ax.plot([math.radians(cur)] * 2, [0, umax], ":", color="k", lw=1.5, label=f"current {cur:g} deg")
    clipped = umax > R_MAX_PLOT
    ax.set_rlim(0, min(umax, R_MAX_PLOT))
    ax.set_thetagrids(np.arange(0, 360, 30))
    ax.set_rlabel_position(202.5)  # radial labels between 195 and 210 deg, off the traces' usual peaks
    ax.set_title(title or (f"{prediction.vessel}: operability, JONSWAP Hs {prediction.hs_m:g} m, "
                           f"Tp {prediction.tp_s:g} s, gamma {prediction.gamma:g}\n"
                           "(ship bow up: 180 deg = head seas at the top)"),
                 pad=22, fontsize=10)
    fig.text(0.01, 0.01, "angle: wave heading, going towards (deg); 180 = head seas (top), 0 = following, "
                         "90 = waves from starboard (right)\nradius: utilisation (value/limit, max over the "
                         "mode's criteria); star: best heading"
             + (f"; radius clipped at {R_MAX_PLOT:g}" if clipped else ""), fontsize=7, va="bottom")
    ax.legend(loc="upper left", bbox_to_anchor=(1.05, 1.0), fontsize=8)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path
