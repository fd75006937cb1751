"""Statistics of the linear twin in a sea state: motions, point accelerations, relative wave elevation at
the watch points and leg impact, from the RAOs of :mod:`vtwin.dynamics.response`.

Above :mod:`vtwin.dynamics.response`, :mod:`vtwin.dynamics.relative_motion` and :mod:`vtwin.dynamics.leg_impact`, which it combines;
below the reports and operability that read its statistics.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
import xarray as xr

from vtwin.dynamics.leg_impact import impact_coefficients, impact_table, spectral_theta_over_t
from vtwin.hydro.model import VesselModel
from vtwin.dynamics.relative_motion import (
    clearance_statistics, elevation_model, relative_elevation_rao, static_clearance
)
from vtwin.dynamics.response import RAO, WaveSpectrum, compute_rao
from vtwin.signals.statistics import spectral_statistics

__all__ = ["SeaStateResponse", "sea_state_response"]


@dataclass
class SeaStateResponse:
    sea: WaveSpectrum
    rao: RAO  # on sea.omega, one direction per spreading component
    motions: dict  # name -> statistics dict (heave_m, roll_deg, pitch_deg, ...)
    points: dict  # point -> {channel: statistics}
    energy_fraction: float  # share of the wave m0 inside the database's frequency range
    notes: list
    # watch point -> vtwin.dynamics.relative_motion.ClearanceStatistics (relative wave elevation, immersion)
    watch_points: dict = field(default_factory=dict)
    # leg impact of DP jack-down (vtwin.dynamics.leg_impact): design max(theta/T) and forces, None without legs
    leg_impact: dict | None = None


def _stats(omega, s, duration_s, scale=1.0):
    st = spectral_statistics(omega, s * scale ** 2, duration_s=duration_s)
    d = asdict(st)
    d["mpm"] = d["most_probable_max"]
    return d


def sea_state_response(model: VesselModel, ds: xr.Dataset, sea: WaveSpectrum, *,
                       duration_s: float = 3 * 3600.0, viscous_model: str = "constant") -> SeaStateResponse:
    """Statistics of motions and point accelerations in a sea state (linear, equivalent-linearised)."""
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    inside = (sea.omega >= lo) & (sea.omega <= hi)
    m0_all = np.trapezoid(sea.spectrum, sea.omega)
    om = sea.omega[inside]
    S = sea.spectrum[inside]
    frac = float(np.trapezoid(S, om) / m0_all) if m0_all > 0 else 1.0
    notes = []
    if frac < 0.99:
        notes.append(f"only {100 * frac:.1f} % of the wave variance lies inside the database's "
                     f"{lo:.2f}-{hi:.2f} rad/s; statistics miss the rest")
    sea_in = WaveSpectrum(om, S, sea.heading, sea.directions, sea.weights, sea.label)
    comps = sea_in.components()
    rao = compute_rao(model, ds, headings=[b for b, _ in comps], omega=om, sea_state=sea_in,
                      viscous_model=viscous_model)
    notes += rao.notes
    w = np.array([wk for _, wk in comps])

    def spec(h_list):  # list over components of H(omega)
        return sum(wk * np.abs(h) ** 2 for wk, h in zip(w, h_list)) * S

    motions = {}
    for name, unit, scale in (("surge_m", 0, 1.0), ("sway_m", 1, 1.0), ("heave_m", 2, 1.0),
                              ("roll_deg", 3, 180 / math.pi), ("pitch_deg", 4, 180 / math.pi),
                              ("yaw_deg", 5, 180 / math.pi)):
        motions[name] = _stats(om, spec([rao.xi[k, :, unit] for k in range(len(w))]), duration_s, scale)
    points = {}
    for pname, r in model.vessel.points.items():
        pr = [rao.point(r, k) for k in range(len(w))]
        ch = {}
        for cname, key, axis in (("vertical_acc_m_s2", "acceleration", 2),
                                 ("lateral_acc_m_s2", "acc_ship", 1),
                                 ("longitudinal_acc_m_s2", "acc_ship", 0),
                                 ("lateral_acc_earth_m_s2", "acceleration", 1),
                                 ("vertical_disp_m", "displacement", 2),
                                 ("vertical_vel_m_s", "velocity", 2)):
            ch[cname] = _stats(om, spec([p[key][:, axis] for p in pr]), duration_s)
        points[pname] = ch
    if model.vessel.watch_points:
        notes.append(elevation_model(model))
    watch = {}
    for pname, r in model.vessel.watch_points.items():
        s_rel = spec([relative_elevation_rao(model, rao, r, k) for k in range(len(w))])
        watch[pname] = clearance_statistics(pname, static_clearance(model, r), om, s_rel, exposure_s=duration_s)
    impact = None
    if model.vessel.legs is not None:
        coef = impact_coefficients(model, ds)
        tor = {name: spectral_theta_over_t(om, spec([-1j * om * rao.xi[k, :, i] for k in range(len(w))]), duration_s)
               for name, i in (("roll", 3), ("pitch", 4))}
        impact = {"theta_over_t_per_s": tor, **{k: float(v) for k, v in impact_table(coef, tor).items()},
                  "coefficients": coef.to_json()}
    return SeaStateResponse(sea=sea_in, rao=rao, motions=motions, points=points,
                            energy_fraction=frac, notes=notes, watch_points=watch, leg_impact=impact)
