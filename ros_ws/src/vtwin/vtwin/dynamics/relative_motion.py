"""Relative wave elevation at hull points: air gap, deck-edge and sponson immersion (issue 6 item 2).

The relative wave elevation at a hull point P is the free-surface elevation at P's horizontal position
minus P's vertical motion,

    r(t) = eta(x_P, y_P, t) - zeta_P(t),

positive when the water rises towards the point.  P's *clearance* (air gap) is its height above the
water, ``a(t) = c_P - r(t)`` with ``c_P`` the static height of P above the still water line; the
point is immersed (green water over a deck edge, the sponson underside of the dual-draft hull wetted,
water closing the air gap at a leg) while ``a < 0``.

Linear theory (the RAO and spectral forms):

* RAO ``H_r(w, beta) = exp(i k (x_P cos beta + y_P sin beta)) - H_zeta(w, beta)`` per metre of wave
  amplitude, with (x_P, y_P) P's rest position in the hydro frame (origin above the CoG), k from the
  dispersion relation at the vessel's water depth, and ``H_zeta`` the vertical displacement RAO of P
  (heave + roll and pitch lever arms, :meth:`vtwin.dynamics.response.RAO.point`).  Same phase convention as the
  motions, ``Re(H A e^{-i w t})`` (``docs/conventions.md``).
* **Diffraction and radiation** where the vessel has a free-surface database
  (:func:`vtwin.hydro.model.free_surface_database`, built with ``vtwin hydro VESSEL --free-surface``):
  ``H_r = exp(i k x) + H_diff + sum_j H_rad_j xi_j - H_zeta`` with the BEM's diffracted wave and the
  waves radiated by the motions at the point (:func:`vtwin.hydro.bem.free_surface_elevation`).  Points
  inside a leg well (its water column resonates undamped in potential flow) or inside the waterplane
  keep the incident wave only; a point on the waterline (a deck edge over a wall side) is evaluated
  0.3 m out on the water.  Without a database: the incident wave only, the "undisturbed relative
  motion" (:func:`elevation_model` says which).
* Immersion statistics from Rice's formula for a zero-mean Gaussian r with standard deviation sigma
  and mean zero-up-crossing period Tz: up-crossings of the level c per unit time
  ``nu = exp(-c^2 / (2 sigma^2)) / Tz``; assuming they form a Poisson stream, the probability of at
  least one immersion in an hour is ``1 - exp(-3600 nu)``.  A point below the still water line
  (c <= 0) is immersed with probability 1.

Time domain (:func:`relative_elevation_series`): the incident elevation at P's rest horizontal position
minus P's exact vertical displacement from the rigid-body kinematics (the horizontal excursion of P is
not followed, consistently with the linear RAO).  It holds the incident wave only, also where a
free-surface database exists: the live topics and the simulator's recordings carry the undisturbed
relative motion, while predictions (operability, limits, ``vtwin response``) add the diffracted and
radiated waves; a real vessel's measured relative elevation holds all three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ClearanceStatistics", "static_clearance", "relative_elevation_rao", "scattered_elevation_rao",
           "elevation_model", "immersion_rate",
           "immersion_probability", "immersion_probability_per_cycle", "clearance_statistics", "relative_elevation_series"]

HOUR_S = 3600.0


def static_clearance(model, r_body) -> float:
    """Height of a body-frame point above the still water line at rest (trim included), m."""
    return float(model.to_hydro(r_body)[2])


def relative_elevation_rao(model, rao, r_body, k: int = 0, *, fs="auto") -> np.ndarray:
    """Complex relative elevation RAO at a body-frame point, per m of wave amplitude (module docstring).

    Parameters
    ----------
    model : :class:`vtwin.hydro.model.VesselModel`
    rao : :class:`vtwin.dynamics.response.RAO` (its ``directions[k]`` is the wave direction, rad, going-towards)
    r_body : (3,) body-frame point, m
    k : direction index of ``rao``
    fs : the free-surface database of the watch points (:func:`vtwin.hydro.model.free_surface_database`):
        ``"auto"`` (default) looks it up for ``model`` (None if there is none), None or False: the
        incident wave only.  Where the database holds the point, its diffracted wave and the waves
        radiated by the RAO's motions are added (:func:`scattered_elevation_rao`).
    """
    from vtwin.hydro.hydrodb import wavenumber

    env = model.vessel.environment
    kw = wavenumber(rao.omega, env.gravity, env.water_depth)
    xh = model.to_hydro(r_body)
    b = float(rao.directions[k])
    incident = np.exp(1j * kw * (xh[0] * math.cos(b) + xh[1] * math.sin(b)))
    rel = incident - rao.point(r_body, k)["displacement"][:, 2]
    if isinstance(fs, str) and fs == "auto":
        from vtwin.hydro.model import free_surface_database

        fs = free_surface_database(model)
    if fs is not None and fs is not False:
        scat = scattered_elevation_rao(model, fs, rao, xh[:2], k)
        if scat is not None:
            rel = rel + scat
    return rel


def _point_index(fs, xy) -> int | None:
    d = np.hypot(np.asarray(fs.rest_x.values) - xy[0], np.asarray(fs.rest_y.values) - xy[1])
    i = int(np.argmin(d)) if d.size else -1
    return i if i >= 0 and d[i] < 1e-6 else None


def scattered_elevation_rao(model, fs, rao, rest_xy, k: int = 0):
    """Diffracted plus radiated elevation at a watch point, per m of wave amplitude, on ``rao.omega``
    for ``rao.directions[k]``; None when ``fs`` does not hold the point (rest position ``rest_xy``,
    hydro frame).

    ``eta_diffraction`` is interpolated linearly in omega and in direction (periodic) after removing the
    incident phase at the evaluation point, which leaves a smooth function; ``eta_radiation`` linearly in
    omega; the radiated part is ``sum_j eta_radiation_j xi_j`` with the RAO's motions ``xi_j``.  The RAO's
    motions must be about the database's rotation centre (the CoG, as every RAO of the project).
    """
    from vtwin.hydro.hydrodb import wavenumber

    i = _point_index(fs, rest_xy)
    if i is None:
        return None
    env = model.vessel.environment
    om_db = np.asarray(fs.omega.values, float)
    om = np.asarray(rao.omega, float)
    if om.min() < om_db.min() * (1 - 1e-9) or om.max() > om_db.max() * (1 + 1e-9):
        raise ValueError(f"RAO frequencies {om.min():.3f}-{om.max():.3f} rad/s outside the free-surface "
                         f"database's {om_db.min():.3f}-{om_db.max():.3f} rad/s")
    xe, ye = float(fs.point_x.values[i]), float(fs.point_y.values[i])
    betas = np.asarray(fs.wave_direction.values, float)
    k_db = wavenumber(om_db, env.gravity, env.water_depth)
    diff = np.asarray(fs.eta_diffraction.values[:, :, i], complex)  # (n_om_db, n_dir)
    ref = np.exp(1j * k_db[:, None] * (xe * np.cos(betas)[None, :] + ye * np.sin(betas)[None, :]))
    smooth = diff / ref
    b = float(np.mod(rao.directions[k], 2 * math.pi))
    order = np.argsort(betas)
    bs, sm = betas[order], smooth[:, order]
    # periodic linear interpolation in direction
    bs_ext = np.concatenate([bs[-1:] - 2 * math.pi, bs, bs[:1] + 2 * math.pi])
    sm_ext = np.concatenate([sm[:, -1:], sm, sm[:, :1]], axis=1)
    j = int(np.clip(np.searchsorted(bs_ext, b, side="right") - 1, 0, bs_ext.size - 2))
    wdir = (b - bs_ext[j]) / (bs_ext[j + 1] - bs_ext[j])
    s_b = (1 - wdir) * sm_ext[:, j] + wdir * sm_ext[:, j + 1]
    s_w = np.interp(om, om_db, s_b.real) + 1j * np.interp(om, om_db, s_b.imag)
    kw = wavenumber(om, env.gravity, env.water_depth)
    diffracted = s_w * np.exp(1j * kw * (xe * math.cos(b) + ye * math.sin(b)))
    rad = np.asarray(fs.eta_radiation.values[:, :, i], complex)  # (n_om_db, 6)
    radiated = np.zeros(om.size, complex)
    for d in range(6):
        h = np.interp(om, om_db, rad[:, d].real) + 1j * np.interp(om, om_db, rad[:, d].imag)
        radiated += h * rao.xi[k, :, d]
    return diffracted + radiated


def elevation_model(model, fs="auto") -> str:
    """One line saying what the relative elevation of ``model``'s watch points holds."""
    if isinstance(fs, str) and fs == "auto":
        from vtwin.hydro.model import free_surface_database

        fs = free_surface_database(model)
    n = len(model.vessel.watch_points)
    if fs is None or fs is False:
        return (f"relative elevation at the {n} watch points: incident wave only (no free-surface database; "
                f"build one with: vtwin hydro {model.vessel.name} --free-surface)")
    m = int(fs.sizes["point"])
    return (f"relative elevation: incident + diffracted + radiated waves (BEM) at {m} of {n} watch points, "
            "incident only at the others (inside wells or the waterplane)")


def immersion_rate(clearance_m, sigma_m, tz_s):
    """Mean number of immersions per second: up-crossings of r through the clearance c (Rice),
    ``exp(-c^2 / 2 sigma^2) / Tz``; for c <= 0 the rate of up-crossings of the mean, ``1 / Tz``
    (the point is under water at rest: see :func:`immersion_probability`)."""
    c = np.asarray(clearance_m, float)
    s = np.asarray(sigma_m, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(s > 0, np.exp(-np.maximum(c, 0.0) ** 2 / (2 * s ** 2)), np.where(c > 0, 0.0, 1.0))
        return z / np.asarray(tz_s, float)


def immersion_probability(clearance_m, sigma_m, tz_s, *, duration_s: float = HOUR_S):
    """Probability (0..1) that the point is immersed at least once in ``duration_s`` (default 1 h):
    ``1 - exp(-nu T)`` for a point above the water (Poisson up-crossings), 1 for a point at or below the
    still water line."""
    c = np.asarray(clearance_m, float)
    nu = immersion_rate(c, sigma_m, tz_s)
    p = -np.expm1(-np.nan_to_num(nu, nan=0.0) * duration_s)
    p = np.where(np.isfinite(np.asarray(tz_s, float)) | (c <= 0), p, np.nan)
    return np.where(c <= 0, 1.0, p)


def immersion_probability_per_cycle(clearance_m, sigma_m):
    """Probability (0..1) that one oscillation of the relative elevation reaches the point: the Rayleigh
    exceedance of the clearance by a crest, ``exp(-c^2 / 2 sigma^2)`` (1 for c <= 0).  The measure of
    NORDFORSK's deck-wetness criterion (probability 0.05 per oscillation)."""
    c = np.asarray(clearance_m, float)
    s = np.asarray(sigma_m, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(s > 0, np.exp(-np.maximum(c, 0.0) ** 2 / (2 * s ** 2)), 0.0)
    return np.where(c <= 0, 1.0, p)


@dataclass(frozen=True)
class ClearanceStatistics:
    """Relative elevation statistics at one point in one sea state.

    Attributes
    ----------
    point : name
    clearance_m : static height above the still water line, m
    sigma_m : standard deviation of the relative elevation, m
    significant_m : 2 sigma, m
    tz_s : mean zero-up-crossing period of the relative elevation, s
    mpm_m : most probable maximum of r in ``exposure_s``, m
    immersions_per_hour : Rice rate of immersion (up-crossings of the clearance), 1/h
    p_immersion_per_hour : probability of at least one immersion in an hour (0..1)
    exposure_s : s
    """

    point: str
    clearance_m: float
    sigma_m: float
    significant_m: float
    tz_s: float
    mpm_m: float
    immersions_per_hour: float
    p_immersion_per_hour: float
    exposure_s: float

    def to_json(self) -> dict:
        """Fields as a dict, non-finite numbers as None."""
        return {k: v if isinstance(v, str) or math.isfinite(v) else None for k, v in self.__dict__.items()}


def clearance_statistics(name: str, clearance_m: float, omega, spectrum_r, *,
                         exposure_s: float = 3 * HOUR_S) -> ClearanceStatistics:
    """:class:`ClearanceStatistics` from the one-sided relative elevation spectrum ``spectrum_r``
    (m^2 s/rad) on ``omega`` (rad/s)."""
    from vtwin.signals.statistics import narrowband

    sigma, tz, mpm = narrowband(omega, spectrum_r, exposure_s)
    nu = float(immersion_rate(clearance_m, sigma, tz)) if math.isfinite(tz) else float("nan")
    p = float(immersion_probability(clearance_m, sigma, tz))
    return ClearanceStatistics(point=name, clearance_m=float(clearance_m), sigma_m=sigma, significant_m=2 * sigma,
                               tz_s=tz, mpm_m=mpm, immersions_per_hour=nu * HOUR_S if clearance_m > 0 else math.nan,
                               p_immersion_per_hour=p, exposure_s=float(exposure_s))


def relative_elevation_series(model, waves, r_body, t, x, *, ramp_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Time series of the relative elevation and the air gap at a body-frame point.

    Parameters
    ----------
    model : :class:`vtwin.hydro.model.VesselModel`
    waves : :class:`vtwin.hydro.waves.WaveField` (or None: calm water)
    r_body : (3,) body-frame point, m
    t : (n,) times, s
    x : (n, 6) CoG displacements (m) and Euler angles (rad), as the time-domain twin's state
    ramp_s : the run's wave ramp-in, s (the elevation is ramped as the forcing was,
        :func:`vtwin.dynamics.timedomain.wave_ramp`)

    Returns
    -------
    (r, a) : relative elevation ``eta - zeta_P`` (m) and air gap ``c_P - r`` (m), each (n,)
    """
    from vtwin.dynamics.timedomain import rotation_matrices, wave_ramp

    t = np.asarray(t, float)
    x = np.asarray(x, float)
    # vertical displacement of the point, exact rigid body (point_kinematics' disp_earth z, without its
    # velocities and accelerations: this runs per watch point on every live chunk)
    r = model.point_offset(r_body)
    zeta = x[:, 2] + rotation_matrices(x[:, 3:6])[:, 2, :] @ r - r[2]
    xh = model.to_hydro(r_body)
    eta = (np.zeros_like(t) if waves is None else
           waves.elevation(t, float(xh[0]), float(xh[1])) * wave_ramp(t - waves.t0, ramp_s))
    r = eta - zeta
    return r, static_clearance(model, r_body) - r
