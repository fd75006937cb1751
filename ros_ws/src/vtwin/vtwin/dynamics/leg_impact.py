"""Leg-seabed impact during DP jack-down and leg retrieval (``001_...`` section 4.2.2, Eq. 17-18).

When a jack-up lowers its legs on DP, the hull still rolls and pitches; the first spudcan to touch the
seabed is arrested while the platform keeps rotating.  The paper (after DNV 2015) estimates the largest
lateral and vertical impact forces under three conservative assumptions: (a) one leg is in contact,
(b) the whole impact energy goes into that one spudcan-leg-jacking system, (c) the spudcan is stopped
instantly by an infinitely rigid seabed.  The extracted text lost the formulas' layout; re-derived here
(also in ``docs/operations.md``):

Energy balance.  The platform rotates about a horizontal axis through its centre of gravity G with
angular velocity Omega.  Its kinetic energy of rotation, with the added inertia of the water,
``E = 1/2 I_m Omega^2``, is all stored in the leg system when the rotation is arrested.  The spudcan tip
sits a vertical distance ``h`` below G and a horizontal distance ``d`` from the rotation axis, so a
further rotation ``phi`` moves it by ``h phi`` laterally and ``d phi`` vertically (small angles), against
the lateral and vertical stiffnesses ``k_H`` and ``k_V`` of the leg system at the spudcan:

    1/2 I_m Omega^2 = 1/2 k_H (h phi)^2 + 1/2 k_V (d phi)^2
    =>  phi_max = Omega sqrt(I_m / (k_H h^2 + k_V d^2))

and the forces at that instant are ``P_H = k_H h phi_max`` and ``P_V = k_V d phi_max``:

    P_H,max = Omega sqrt( I_m k_H / (1 + (k_V / k_H) (d / h)^2) )        (Eq. 17)
    P_V,max = Omega sqrt( I_m k_V / (1 + (k_H / k_V) (h / d)^2) )        (Eq. 18)

For a harmonic motion of amplitude theta and period T the largest angular velocity is
``Omega = 2 pi theta / T``, which is the paper's ``2 pi max(theta / T)``: Eq. 17 with the roll amplitude,
period and inertia, Eq. 18 with pitch.  (Each rotation gives both forces; the paper pairs roll with the
lateral force and pitch with the vertical one, the larger lever arm of each.  :func:`impact_table` also
gives the other two combinations.)

Geometry used here (the paper names ``h`` "water depth" and ``d`` "leg spacing" without a figure):
the rotation axis passes through G (the twin's motions are about G), so ``h`` is the height of G above
the seabed, ``site_water_depth_m + z_G`` (z_G of G above the still water line), and ``d`` is the
horizontal distance of the contacting leg from the axis: ``|y_leg - y_G|`` for roll,
``|x_leg - x_G|`` for pitch.  The design value is the largest over the legs.

The design extreme of ``max(theta / T)``:

* frequency domain (a sea state): the most probable maximum of the angular velocity in the exposure,
  ``sigma_rate sqrt(2 ln(T_exp / Tz_rate))`` (Rayleigh maxima of the narrow-band rate), divided by 2 pi;
* time domain (a record): per zero-up-crossing cycle of the angle, ``theta_i / T_i`` with ``theta_i`` half
  the cycle's crest-to-trough range and ``T_i`` its duration, and the largest over the record (the
  paper's definition); also the largest |rate| / 2 pi of the record, which equals it for harmonic motion.

``I_m``: the rigid-body moment of inertia about G (``m r_xx^2``, ``m r_yy^2``) plus the potential-flow
added inertia ``A_44`` / ``A_55`` at the natural frequency of that rotation (the period of free
rotation the impact interrupts).  Trapped water in open wells is not included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vtwin.base.errors import VtwinError
from vtwin.base.jsonsafe import json_safe
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA

__all__ = ["IMPACT_CHANNELS", "LegImpactError", "ImpactCoefficients", "impact_forces", "impact_coefficients", "impact_table",
           "theta_over_t_cycles", "design_theta_over_t", "spectral_theta_over_t", "spectral_impact", "record_impact"]


# criteria channel at "vessel" -> (ImpactCoefficients attribute, DOF index of the rotation whose rate drives it):
# impact_h = lateral force from roll (Eq. 17), impact_v = vertical force from pitch (Eq. 18)
IMPACT_CHANNELS = {"impact_h": ("lateral_roll", 3), "impact_v": ("vertical_pitch", 4)}


class LegImpactError(VtwinError):
    """The vessel or the record cannot give a leg impact estimate (no legs, too short a record)."""


# ----------------------------------------------------------------------------- Eq. 17-18
def impact_forces(omega_rad_s, *, inertia_kg_m2: float, k_h_N_m: float, k_v_N_m: float, d_m: float,
                  h_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Lateral and vertical impact forces P_H, P_V (N) for an angular velocity Omega at contact.

    Parameters
    ----------
    omega_rad_s : array_like
        Angular velocity of the platform at contact, rad/s (``2 pi theta / T`` for harmonic motion).
    inertia_kg_m2 : float
        Moment of inertia about the rotation axis including added inertia, kg m^2.
    k_h_N_m, k_v_N_m : float
        Lateral and vertical stiffness of one leg system at the spudcan, N/m.
    d_m : float
        Horizontal distance from the rotation axis to the contacting leg, m (> 0).
    h_m : float
        Vertical distance from the rotation axis down to the spudcan tip, m (> 0).

    Returns
    -------
    (P_H, P_V) : arrays in N, the module docstring's Eq. 17 and 18 for this rotation.
    """
    for name, v in (("inertia_kg_m2", inertia_kg_m2), ("k_h_N_m", k_h_N_m), ("k_v_N_m", k_v_N_m),
                    ("d_m", d_m), ("h_m", h_m)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0 (got {v})")
    om = np.abs(np.asarray(omega_rad_s, float))
    ph = om * math.sqrt(inertia_kg_m2 * k_h_N_m / (1.0 + (k_v_N_m / k_h_N_m) * (d_m / h_m) ** 2))
    pv = om * math.sqrt(inertia_kg_m2 * k_v_N_m / (1.0 + (k_h_N_m / k_v_N_m) * (h_m / d_m) ** 2))
    return ph, pv


@dataclass(frozen=True)
class ImpactCoefficients:
    """Impact force per unit angular velocity (N per rad/s) of a vessel's legs.

    Attributes
    ----------
    lateral_roll, vertical_pitch : the paper's pairing (Eq. 17 roll, Eq. 18 pitch), the largest over the
        legs, N s/rad: ``P_H = lateral_roll * |roll rate|``, ``P_V = vertical_pitch * |pitch rate|``
    lateral_pitch, vertical_roll : the other two combinations, N s/rad
    governing_leg : per coefficient name, the leg giving it
    inertia_kg_m2 : {"roll", "pitch"} I_m used, kg m^2
    added_inertia_kg_m2 : {"roll", "pitch"} the added part (0 without a database)
    h_m : height of G above the seabed at touchdown, m
    arms_m : leg -> {"roll": d, "pitch": d}, m
    notes : what was assumed
    """

    lateral_roll: float
    vertical_pitch: float
    lateral_pitch: float
    vertical_roll: float
    governing_leg: dict
    inertia_kg_m2: dict
    added_inertia_kg_m2: dict
    h_m: float
    arms_m: dict
    k_h_N_m: float
    k_v_N_m: float
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"lateral_roll_N_s_rad": self.lateral_roll, "vertical_pitch_N_s_rad": self.vertical_pitch,
                "lateral_pitch_N_s_rad": self.lateral_pitch, "vertical_roll_N_s_rad": self.vertical_roll,
                "governing_leg": dict(self.governing_leg), "inertia_kg_m2": dict(self.inertia_kg_m2),
                "added_inertia_kg_m2": dict(self.added_inertia_kg_m2), "h_m": self.h_m,
                "arms_m": {k: dict(v) for k, v in self.arms_m.items()}, "k_h_N_m": self.k_h_N_m,
                "k_v_N_m": self.k_v_N_m, "notes": list(self.notes)}


def impact_coefficients(model, ds=None, *, site_water_depth_m: float | None = None) -> ImpactCoefficients:
    """Impact force per unit angular velocity for the legs of ``model``'s vessel.

    Parameters
    ----------
    model : :class:`vtwin.hydro.model.VesselModel` (its vessel needs a ``legs:`` block)
    ds : hydrodynamic database for the added inertia at the roll and pitch natural frequencies;
        None: dry inertia only (a note says so; the forces then come out low by
        ``sqrt(1 + A / I)``)
    site_water_depth_m : overrides ``legs.site_water_depth_m``, m

    Raises
    ------
    LegImpactError
        The vessel has no legs.
    """
    v = model.vessel
    if v.legs is None:
        raise LegImpactError(f"vessel {v.name!r} has no 'legs:' block: the leg impact estimate needs leg "
                             "positions and stiffnesses (docs/vessel_file.md)")
    legs = v.legs
    depth = legs.site_water_depth_m if site_water_depth_m is None else float(site_water_depth_m)
    if not (math.isfinite(depth) and depth > 0):
        raise ValueError(f"site_water_depth_m must be > 0 m (got {depth})")
    notes = []
    z_g = float(model.cog_hydro[2])
    h = depth + z_g
    if not h > 0:
        raise LegImpactError(f"the centre of gravity is {-z_g:g} m below the water line, deeper than the "
                             f"site ({depth:g} m): check legs.site_water_depth_m")
    inertia, added = {}, {}
    for name, i in (("roll", 3), ("pitch", 4)):
        a = 0.0
        if ds is not None:
            from vtwin.dynamics.response import natural_frequency

            wn = natural_frequency(model, ds, i)
            if math.isfinite(wn):
                a = float(np.interp(wn, ds.omega.values, ds.added_mass.values[:, i, i]))
            else:
                a = float(ds.added_mass_inf.values[i, i])
                notes.append(f"{name} has no restoring: added inertia at infinite frequency")
        inertia[name] = float(model.mass_matrix[i, i]) + a
        added[name] = a
    if ds is None:
        notes.append("no hydrodynamic database: dry inertia only, forces low by sqrt(1 + A/I)")
    best = {"lateral_roll": (0.0, None), "vertical_pitch": (0.0, None), "lateral_pitch": (0.0, None),
            "vertical_roll": (0.0, None)}
    arms = {}
    for leg in legs.legs:
        off = model.point_offset([leg.center[0], leg.center[1], v.loading.cog[2]])
        d_roll, d_pitch = abs(float(off[1])), abs(float(off[0]))
        arms[leg.name] = {"roll": d_roll, "pitch": d_pitch}
        for rot, d in (("roll", d_roll), ("pitch", d_pitch)):
            if d <= 0:
                notes.append(f"leg {leg.name}: on the {rot} axis, no vertical lever arm (left out for {rot})")
                continue
            ph, pv = impact_forces(1.0, inertia_kg_m2=inertia[rot], k_h_N_m=legs.k_h_N_m, k_v_N_m=legs.k_v_N_m,
                                   d_m=d, h_m=h)
            for key, val in ((f"lateral_{rot}", float(ph)), (f"vertical_{rot}", float(pv))):
                if val > best[key][0]:
                    best[key] = (val, leg.name)
    notes.append(f"rotation about G; h = site depth {depth:g} m + z_G {z_g:.2f} m = {h:.2f} m; "
                 "trapped well water not in I_m")
    return ImpactCoefficients(
        lateral_roll=best["lateral_roll"][0], vertical_pitch=best["vertical_pitch"][0],
        lateral_pitch=best["lateral_pitch"][0], vertical_roll=best["vertical_roll"][0],
        governing_leg={k: b[1] for k, b in best.items()}, inertia_kg_m2=inertia, added_inertia_kg_m2=added,
        h_m=h, arms_m=arms, k_h_N_m=legs.k_h_N_m, k_v_N_m=legs.k_v_N_m, notes=notes)


def impact_table(coef: ImpactCoefficients, theta_over_t: dict) -> dict:
    """Forces (N) from design ``max(theta/T)`` values ``{"roll": 1/s, "pitch": 1/s}`` (floats or arrays of
    the same shape): the paper's pair
    ``P_H`` (roll) and ``P_V`` (pitch) and the other two combinations."""
    om_r = 2 * math.pi * np.asarray(theta_over_t["roll"], float)
    om_p = 2 * math.pi * np.asarray(theta_over_t["pitch"], float)
    return {"P_H_N": coef.lateral_roll * om_r, "P_V_N": coef.vertical_pitch * om_p,
            "P_H_from_pitch_N": coef.lateral_pitch * om_p, "P_V_from_roll_N": coef.vertical_roll * om_r}


# ----------------------------------------------------------------------------- max(theta / T)
def theta_over_t_cycles(t, angle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per zero-up-crossing cycle of an angle record (about its mean): amplitude theta_i (half the
    crest-to-trough range, rad), period T_i (s, between interpolated up-crossings) and theta_i / T_i.

    Partial cycles at the ends are dropped.  Returns three empty arrays if there are fewer than two
    up-crossings.
    """
    t = np.asarray(t, float)
    x = np.asarray(angle, float)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError("t and angle must be 1-D arrays of the same length")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError("t and angle must be finite: cut or fill the gaps first")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must increase strictly")
    from vtwin.signals.statistics import up_crossings  # the same crossing rule as the amplitude counting

    x0 = x - x.mean()
    up = up_crossings(x0)
    if up.size < 2:
        return np.empty(0), np.empty(0), np.empty(0)
    tc = t[up] - x0[up] * (t[up + 1] - t[up]) / (x0[up + 1] - x0[up])  # linear interpolation
    hi = np.maximum.reduceat(x0, up + 1)[:-1]
    lo = np.minimum.reduceat(x0, up + 1)[:-1]
    theta = 0.5 * (hi - lo)
    period = np.diff(tc)
    return theta, period, theta / period


def design_theta_over_t(rate_std: float, tz_rate_s: float, exposure_s: float) -> float:
    """Most probable maximum of ``|rate| / (2 pi)`` in an exposure (1/s): ``sigma sqrt(2 ln N) / 2 pi``,
    ``N = exposure / Tz`` of the rate; 0 for a zero rate, NaN for an exposure shorter than one Tz."""
    if rate_std == 0:
        return 0.0
    n = exposure_s / tz_rate_s
    if not n > 1:
        return float("nan")
    return rate_std * math.sqrt(2 * math.log(n)) / (2 * math.pi)


def spectral_theta_over_t(omega, rate_spectrum, exposure_s: float) -> float:
    """Design ``max(theta/T)`` (1/s) of a one-sided angular-velocity spectrum (rad^2/s^2 per rad/s) on
    ``omega``: :func:`design_theta_over_t` with its ``sqrt(m0)`` and ``Tz = 2 pi sqrt(m0/m2)``
    (trapezoidal moments, as :mod:`vtwin.ops.operability`)."""
    from vtwin.signals.statistics import narrowband

    sigma, tz, _ = narrowband(omega, rate_spectrum, exposure_s)
    return design_theta_over_t(sigma, tz, exposure_s)


@dataclass
class ImpactEstimate:
    """Design impact per wave heading (frequency domain) or for a record (time domain).

    Attributes
    ----------
    headings_deg : (n,) going-towards headings, deg (empty for a record)
    theta_over_t : {"roll": (n,), "pitch": (n,)} design max(theta/T), 1/s
    forces_N : {"P_H", "P_V", "P_H_from_pitch", "P_V_from_roll"} -> (n,) N
    coefficients : the :class:`ImpactCoefficients`
    exposure_s : exposure of the design maxima, s
    source : "spectral" or "record"
    extra : method details (record: the cycle and rate figures)
    """

    headings_deg: np.ndarray
    theta_over_t: dict
    forces_N: dict
    coefficients: ImpactCoefficients
    exposure_s: float
    source: str
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        def lst(a):
            return json_safe(np.atleast_1d(np.asarray(a, float)))
        return {"source": self.source, "exposure_s": self.exposure_s,
                "headings_deg": lst(self.headings_deg),
                "theta_over_t_per_s": {k: lst(v) for k, v in self.theta_over_t.items()},
                "forces_N": {k: lst(v) for k, v in self.forces_N.items()},
                "coefficients": self.coefficients.to_json(), **self.extra}


def spectral_impact(model, ds, *, hs_m: float, tp_s: float, gamma: float = DEFAULT_SEA.gamma,
                    headings_deg=range(0, 360, 15), exposure_s: float = 3 * 3600.0,
                    site_water_depth_m: float | None = None) -> ImpactEstimate:
    """Design leg impact per wave heading in a long-crested JONSWAP sea state (linear twin).

    The roll and pitch rate spectra ``w^2 |RAO|^2 S`` give, per heading, the most probable maximum rate in
    ``exposure_s`` (:func:`design_theta_over_t`) and through :func:`impact_coefficients` the forces.
    Quadratic roll damping is linearised per heading (as :func:`vtwin.ops.operability.predict` does).
    """
    from vtwin.dynamics.response import WaveSpectrum, compute_rao, needs_linearisation

    coef = impact_coefficients(model, ds, site_water_depth_m=site_water_depth_m)
    heads = np.asarray([float(h) for h in headings_deg], float)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    tor = {"roll": np.zeros(heads.size), "pitch": np.zeros(heads.size)}
    for j, hd in enumerate(heads):
        sea = WaveSpectrum.jonswap(hs_m, tp_s, gamma, hd)
        keep = (sea.omega >= lo) & (sea.omega <= hi)
        om, s = sea.omega[keep], sea.spectrum[keep]
        sea_in = WaveSpectrum(om, s, sea.heading, sea.directions, sea.weights, sea.label)
        rao = compute_rao(model, ds, headings=[math.radians(hd)], omega=om,
                          sea_state=sea_in if needs_linearisation(model, "constant") else None)
        for name, i in (("roll", 3), ("pitch", 4)):
            tor[name][j] = spectral_theta_over_t(om, om ** 2 * np.abs(rao.xi[0, :, i]) ** 2 * s, exposure_s)
    forces = impact_table(coef, tor)
    return ImpactEstimate(headings_deg=heads, theta_over_t=tor, forces_N={k[:-2]: v for k, v in forces.items()},
                          coefficients=coef, exposure_s=float(exposure_s), source="spectral",
                          extra={"hs_m": hs_m, "tp_s": tp_s, "gamma": gamma})


def record_impact(t, roll, pitch, coef: ImpactCoefficients) -> ImpactEstimate:
    """Leg impact from recorded (or simulated) roll and pitch, rad, on times t (s).

    ``max(theta/T)`` is the largest per-cycle ``theta_i / T_i`` (:func:`theta_over_t_cycles`, the paper's
    definition); ``extra`` also holds the largest ``|rate| / 2 pi`` (central differences) and the cycle
    counts.  Raises :class:`LegImpactError` with fewer than 2 complete cycles of roll or pitch.
    """
    t = np.asarray(t, float)
    tor, extra = {}, {}
    for name, x in (("roll", roll), ("pitch", pitch)):
        th, per, ratio = theta_over_t_cycles(t, x)
        if ratio.size < 2:
            raise LegImpactError(f"{name}: {ratio.size} complete zero-up-crossing cycles in "
                                 f"{t[-1] - t[0]:.1f} s; max(theta/T) needs at least 2: give a longer record")
        i = int(np.argmax(ratio))
        tor[name] = np.array([ratio[i]])
        rate = np.gradient(np.asarray(x, float), t)
        extra[name] = {"cycles": int(ratio.size), "theta_at_max_rad": float(th[i]), "period_at_max_s": float(per[i]),
                       "max_rate_over_2pi_per_s": float(np.max(np.abs(rate)) / (2 * math.pi))}
    forces = impact_table(coef, {k: v[0] for k, v in tor.items()})
    return ImpactEstimate(headings_deg=np.empty(0), theta_over_t=tor,
                          forces_N={k[:-2]: np.array([v]) for k, v in forces.items()}, coefficients=coef,
                          exposure_s=float(t[-1] - t[0]), source="record", extra={"cycles": extra})
