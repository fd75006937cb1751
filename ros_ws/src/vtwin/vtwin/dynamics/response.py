"""Linear frequency-domain response: RAOs, viscous damping, point kinematics.

Equation of motion per unit wave amplitude, time dependence Re(. e^{-i w t})
(capytaine's, ``docs/conventions.md``), about the CoG in the hydro frame:

    [-w^2 (M + A(w)) - i w (B(w) + B_v) + C + K_moor] xi(w, beta) = X(w, beta)

Held DOFs are removed from the system (their motion is zero).  ``B_v`` is the
extra viscous damping of the vessel file:

* a linear fraction ``zeta`` of critical, ``b_cr = 2 sqrt((M + A(w_n)) C)``
  (``000_...`` Eq. 5) at the DOF's undamped natural frequency;
* a quadratic coefficient ``B2`` (``B2 xdot |xdot|``), replaced by its
  stochastic equivalent linearisation ``sqrt(8/pi) sigma_xdot B2`` (Gaussian
  response) and iterated with the sea state until sigma converges;
* optionally the frequency-dependent estimate of ``000_...`` Eq. 7:
  ``B_v(w) = B_v(w_n) RAO(w)/RAO(w_n)``, also iterated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from vtwin import DOF_NAMES

from vtwin.hydro import hydrodb
from vtwin.hydro.model import VesselModel, point_jacobian

_MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # y -> -y reflection of the 6 DOF


# ----------------------------------------------------------------------------- database access
def excitation_at(ds: xr.Dataset, heading: float, var: str = "excitation_force") -> np.ndarray:
    """Excitation X(omega, dof) for a wave direction (rad, going-towards, any angle).

    ``var`` picks the part: ``excitation_force`` (default), ``Froude_Krylov_force`` or
    ``diffraction_force``.

    Directions the database lacks are interpolated linearly (complex) between
    its nearest directions; directions in (pi, 2 pi) use port-starboard mirror
    symmetry of the hull when the database covers only [0, pi].
    """
    dirs = np.asarray(ds.wave_direction.values, float)
    X = np.asarray(ds[var].values)  # (omega, dir, dof)
    b = float(np.mod(heading, 2 * np.pi))
    mirror = False
    if dirs.max() <= np.pi + 1e-9 and b > np.pi + 1e-9:
        b, mirror = 2 * np.pi - b, True
    if b < dirs.min() - 1e-9 or b > dirs.max() + 1e-9:
        raise ValueError(f"wave direction {math.degrees(b):.1f} deg lies outside the database's "
                         f"{math.degrees(dirs.min()):.0f}-{math.degrees(dirs.max()):.0f} deg")
    if dirs.size == 1:  # a database of one direction (a 2-D beam-sea model test, many WAMIT runs)
        x = X[:, 0]
        return x * _MIRROR if mirror else x
    j = int(np.clip(np.searchsorted(dirs, b) - 1, 0, len(dirs) - 2))
    w = (b - dirs[j]) / (dirs[j + 1] - dirs[j])
    x = (1 - w) * X[:, j] + w * X[:, j + 1]
    return x * _MIRROR if mirror else x


def default_omega(ds: xr.Dataset, n: int = 400) -> np.ndarray:
    return np.linspace(float(ds.omega.min()), float(ds.omega.max()), n)


# ----------------------------------------------------------------------------- natural periods
def natural_frequency(model: VesselModel, ds: xr.Dataset, dof: int) -> float:
    """Undamped uncoupled natural frequency of a DOF, w = sqrt(C / (M + A(w))), rad/s.

    Solved by fixed-point iteration on A(w); NaN where the DOF has no restoring.
    """
    C = model.stiffness[dof, dof] + model.mooring[dof, dof]
    if C <= 0:
        return float("nan")
    om = ds.omega.values
    a = ds.added_mass.values[:, dof, dof]
    a_inf = float(ds.added_mass_inf.values[dof, dof])
    M = model.mass_matrix[dof, dof]
    w = math.sqrt(C / (M + a_inf))
    for _ in range(100):
        aw = float(np.interp(w, om, a)) if om[0] <= w <= om[-1] else (a[0] if w < om[0] else a_inf)
        w_new = math.sqrt(C / (M + aw))
        if abs(w_new - w) < 1e-10:
            break
        w = w_new
    return w


def critical_damping(model: VesselModel, ds: xr.Dataset, dof: int) -> float:
    """b_cr = 2 sqrt((M + A(w_n)) C) of a DOF (``000_...`` Eq. 5)."""
    wn = natural_frequency(model, ds, dof)
    if not np.isfinite(wn):
        raise ValueError(f"{DOF_NAMES[dof]} has no restoring: a fraction of critical damping is undefined")
    C = model.stiffness[dof, dof] + model.mooring[dof, dof]
    a = float(np.interp(wn, ds.omega.values, ds.added_mass.values[:, dof, dof]))
    return 2.0 * math.sqrt((model.mass_matrix[dof, dof] + a) * C)


def natural_periods(model: VesselModel, ds: xr.Dataset) -> dict:
    """Undamped uncoupled natural periods (s) of heave, roll and pitch."""
    return {n: 2 * math.pi / natural_frequency(model, ds, i) for i, n in ((2, "heave"), (3, "roll"), (4, "pitch"))}


def roll_damping_fractions(model: VesselModel, ds: xr.Dataset) -> dict:
    """Roll damping at the roll natural frequency as fractions of critical: radiation (BEM),
    the vessel file's linear viscous part, and their total; plus b_cr (N m s/rad)."""
    w = natural_frequency(model, ds, 3)
    b_cr = critical_damping(model, ds, 3)
    b_rad = float(np.interp(w, ds.omega.values, ds.radiation_damping.values[:, 3, 3]))
    visc = model.vessel.damping.linear_fraction_critical.get("roll", 0.0)
    return {"radiation_fraction_critical": b_rad / b_cr, "viscous_fraction_critical": visc,
            "total_fraction_critical": b_rad / b_cr + visc, "critical_N_m_s_rad": b_cr,
            "natural_frequency_rad_s": w}


def linear_viscous_damping(model: VesselModel, ds: xr.Dataset) -> np.ndarray:
    """(6,) diagonal viscous damping of the vessel file's fractions of critical (``000_...`` Eq. 5),
    N s/m or N m s/rad; zero for held DOFs."""
    b = np.zeros(6)
    for name, frac in model.vessel.damping.linear_fraction_critical.items():
        i = DOF_NAMES.index(name)
        if model.free[i] and frac > 0:
            b[i] = frac * critical_damping(model, ds, i)
    return b


# ----------------------------------------------------------------------------- RAO solve
@dataclass(frozen=True)
class WaveSpectrum:
    """A wave spectrum on a frequency grid: ``spectrum`` one-sided, m^2 s/rad."""

    omega: np.ndarray
    spectrum: np.ndarray
    heading: float  # rad, going-towards (mean direction)
    directions: np.ndarray | None = None  # rad, for short-crested seas
    weights: np.ndarray | None = None  # spreading weights, sum 1
    label: str = ""

    @classmethod
    def jonswap(cls, hs_m: float, tp_s: float, gamma: float, heading_deg: float, *, spreading_s: float = 0.0,
                n_directions: int = 15) -> "WaveSpectrum":
        """JONSWAP sea on the project's standard grid (0.05-3 rad/s, 600 points), long-crested
        or with cos-2s spreading (``spreading_s`` > 0) over +-90 deg."""
        from vtwin.signals.spectra import direction_grid, jonswap, spreading_cos2s

        om = np.linspace(0.05, 3.0, 600)
        beta = math.radians(heading_deg)
        label = f"JONSWAP Hs {hs_m} m, Tp {tp_s} s, gamma {gamma}"
        S = jonswap(om, hs_m, tp_s, gamma)
        if spreading_s:
            dirs = direction_grid(beta, n=n_directions, half_width=math.pi / 2)
            return cls(om, S, beta, dirs, spreading_cos2s(dirs, beta, spreading_s), label=label)
        return cls(om, S, beta, label=label)

    def components(self):
        if self.directions is None:
            return [(self.heading, 1.0)]
        return list(zip(self.directions, self.weights))


@dataclass
class RAO:
    """Motion RAOs of the 6 DOF at the CoG for one or several wave directions.

    ``xi`` has shape (n_dirs, n_omega, 6): m/m for translations, rad/m for rotations.
    """

    omega: np.ndarray
    directions: np.ndarray
    xi: np.ndarray
    viscous_damping: np.ndarray  # (n_omega, 6, 6) the B_v used, N s/m ...
    model: VesselModel = field(repr=False)
    iterations: int = 0
    notes: list = field(default_factory=list)

    def dof(self, name: str, k: int = 0) -> np.ndarray:
        return self.xi[k, :, DOF_NAMES.index(name)]

    # ------------------------------------------------------------- points
    def point(self, r_body, k: int = 0) -> dict:
        """Point response RAOs (complex, per m of wave) at a body-frame point.

        Returns displacement, velocity, acceleration in earth-fixed axes (3,)
        per omega, and ``acc_ship`` the ship-fixed acceleration an
        accelerometer fixed to the hull feels beyond static gravity: earth-fixed
        acceleration rotated into the body axes plus the gravity component
        along the tilted axes, ``(a_x - g theta, a_y + g phi, a_z)``
        (``001_...`` Eq. 19-21, linearised).
        """
        r = self.model.point_offset(r_body)
        J = point_jacobian(r)
        xi = self.xi[k]
        disp = xi @ J.T  # (n_omega, 3)
        iw = -1j * self.omega[:, None]
        vel = iw * disp
        acc = iw * vel
        g = self.model.vessel.environment.gravity
        acc_ship = acc.copy()
        acc_ship[:, 0] += -g * xi[:, 4]
        acc_ship[:, 1] += g * xi[:, 3]
        return {"displacement": disp, "velocity": vel, "acceleration": acc, "acc_ship": acc_ship}


def _solve_system(model: VesselModel, ds_i: xr.Dataset, X: np.ndarray, Bv: np.ndarray) -> np.ndarray:
    """xi(omega, 6) for excitation X(omega, 6) with extra damping Bv(omega, 6, 6)."""
    om = ds_i.omega.values
    A = ds_i.added_mass.values  # (n, 6, 6) [radiating, influenced]
    B = ds_i.radiation_damping.values
    # capytaine stores [radiating_dof, influenced_dof]: force on i from motion j is A[j, i]
    A = np.swapaxes(A, 1, 2)
    B = np.swapaxes(B, 1, 2)
    K = model.stiffness + model.mooring
    f = np.flatnonzero(model.free)
    Z = (-om[:, None, None] ** 2 * (model.mass_matrix + A) - 1j * om[:, None, None] * (B + Bv) + K)
    Zf = Z[:, f][:, :, f]
    xi = np.zeros((len(om), 6), complex)
    xi[:, f] = np.linalg.solve(Zf, X[:, f][..., None])[..., 0]
    return xi


def compute_rao(model: VesselModel, ds: xr.Dataset, *, headings, omega=None,
                sea_state: WaveSpectrum | None = None, viscous_model: str = "constant",
                max_iter: int = 50, tol: float = 1e-4) -> RAO:
    """RAOs of the 6 DOF at the CoG.

    Parameters
    ----------
    model, ds : vessel model and its hydrodynamic database
    headings : wave directions, rad (going-towards)
    omega : frequency grid, rad/s (default 400 points over the database range)
    sea_state : needed for quadratic damping (equivalent linearisation) and for
        ``viscous_model="eq7"``; the iteration uses the spectral response in
        this sea state
    viscous_model : "constant" (B_v from the fraction of critical, the same at
        every frequency) or "eq7" (``000_...`` Eq. 7 frequency dependence)
    """
    omega = default_omega(ds) if omega is None else np.asarray(omega, float)
    ds_i = hydrodb.interpolate(ds, omega)
    headings = np.atleast_1d(np.asarray(headings, float))
    Xs = [excitation_at(ds_i, b) for b in headings]
    v = model.vessel
    notes = []
    base = np.diag(linear_viscous_damping(model, ds))
    quad = {DOF_NAMES.index(k): b2 for k, b2 in v.damping.quadratic.items() if b2 > 0}
    Bv = np.broadcast_to(base, (len(omega), 6, 6)).copy()
    needs_iter = bool(quad) or viscous_model == "eq7"
    if needs_iter and sea_state is None:
        notes.append("quadratic damping / Eq. 7 need a sea state: linear damping only")
        needs_iter = False
    xis = [_solve_system(model, ds_i, X, Bv) for X in Xs]
    it = 0
    if needs_iter:
        S = np.interp(omega, sea_state.omega, sea_state.spectrum, left=0.0, right=0.0)
        comps = sea_state.components()
        X_sea = [excitation_at(ds_i, b) for b, _ in comps]
        eq7_dofs = {DOF_NAMES.index(k): natural_frequency(model, ds, DOF_NAMES.index(k))
                    for k in v.damping.linear_fraction_critical} if viscous_model == "eq7" else {}
        for it in range(1, max_iter + 1):
            xi_s = [_solve_system(model, ds_i, X, Bv) for X in X_sea]
            new = np.broadcast_to(base, (len(omega), 6, 6)).copy()
            for i, b2 in quad.items():
                var_v = sum(w * np.trapezoid(np.abs(omega * x[:, i]) ** 2 * S, omega)
                            for (b, w), x in zip(comps, xi_s))
                new[:, i, i] += math.sqrt(8.0 / math.pi) * math.sqrt(var_v) * b2
            for i, wn in eq7_dofs.items():
                amp = np.abs(xi_s[0][:, i])
                ratio = amp / np.interp(wn, omega, amp)
                new[:, i, i] = base[i, i] * ratio + (new[:, i, i] - base[i, i])
            change = np.max(np.abs(new - Bv)) / max(np.max(np.abs(new)), 1e-30)
            Bv = 0.5 * (Bv + new)  # under-relaxed: the fixed point can oscillate otherwise
            if change < tol:
                break
        else:
            notes.append(f"viscous damping iteration did not converge in {max_iter} steps")
        xis = [_solve_system(model, ds_i, X, Bv) for X in Xs]
    return RAO(omega=omega, directions=headings, xi=np.stack(xis), viscous_damping=Bv, model=model,
               iterations=it, notes=notes)


def needs_linearisation(model: VesselModel, viscous_model: str = "constant") -> bool:
    """Whether the response depends on the sea state (and so must be iterated with it): quadratic damping
    in the vessel file, or the frequency-dependent viscous model (``viscous_model="eq7"``)."""
    quad = any(b2 > 0 for b2 in model.vessel.damping.quadratic.values())
    return quad or viscous_model == "eq7"
