"""Time-domain twin: the Cummins equation with optional nonlinear hydrostatics and Froude-Krylov.

Equation of motion about the CoG in the hydro frame (``docs/conventions.md``), free DOFs only:

    (M + A_inf) xdd + mu(t) + (C + K_moor) x + B_v xd + B_2 xd|xd| = F_exc(t) + R(x, t) + F_wells

* ``mu`` -- radiation memory, ``mu_i = sum_j int_0^t K_ij(t - tau) xd_j(tau) dtau``: by the state-space
  model of :mod:`vtwin.hydro.radiation` (default) or by direct convolution (the reference).
* ``F_exc`` -- linear wave excitation (Froude-Krylov + diffraction) of the hydrodynamic database at
  the components of a :class:`~vtwin.hydro.waves.WaveField`: ``Re sum_i A_i X(omega_i, beta) e^{-i omega_i t}``.
* ``R`` -- with ``nonlinear=True``: hydrostatic and incident-wave pressure integrated over the
  instantaneous wetted surface (:mod:`vtwin.hydro.nonlinear`) *replacing* ``C x`` and the linear
  Froude-Krylov part: ``R = F_p(x, t) - F_p(0, calm) + C x - F_FK(t)``; diffraction and radiation
  stay linear.  ``F_p`` is referenced to its own calm-water rest value, so the small volume
  difference between the nonlinear mesh and the hydrostatics mesh does not shift the equilibrium.
  ``R`` is evaluated once per step, at its start, and extrapolated linearly through the four RK4
  stages from its last two values, while the linear part ``-C x + F_FK`` is evaluated at every
  stage: the stiff, fast-changing part keeps fourth order, the (small) nonlinear remainder is
  second order in dt.  Time-step convergence
  is tested (dt 0.1 s vs 0.05 s).
* ``B_v``, ``B_2`` -- viscous damping of the vessel file: fractions of critical (``000_...`` Eq. 5,
  ``b_cr = 2 sqrt((M + A(w_n)) C)``) and quadratic coefficients; ``000_...`` Eq. 7's
  frequency-dependent damping is replaced in the time domain by the constant that dissipates the
  same mean power in the given sea state (see :func:`equivalent_eq7_damping`).
* ``F_wells`` -- the water column of each leg-spudcan well as an internal DOF (``wells="dynamic"``):
  column surface elevation zeta (earth frame), column mass ``m_c = rho A_w (T + dL)``,

      m_c zeta_dd = -rho g A_w (zeta - eta_e(t)) + F_r,
      F_r = -1/2 rho A_w K_o u |u|,   u = zeta_d - w_d,

  with ``w`` the vertical motion of the hull at the well, ``eta_e`` the incident-wave pressure head at
  the well's opening depth, and ``K_o = (A_w / (C_d A_o) - 1)^2`` the orifice loss coefficient of the
  restricted opening (legs retracted).  The restriction belongs to the hull, so the hull feels
  ``-F_r`` at the well.  Fully open (no restriction): the column follows the sea and the hull feels
  nothing -- the open-well hydrostatics already used.  Closed: the column moves with the hull and adds
  its mass and its waterplane stiffness ``rho g A_w`` (y_w^2 in roll), which *shortens* the roll
  period; the dissipation is largest in between.

Integration: classical RK4 at a fixed step; the linear path runs entirely in a numba kernel.
The time step is checked against the fastest mode of the linearised system and the highest
wave frequency before anything runs.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from vtwin import DOF_NAMES

from vtwin.hydro import hydrodb
from vtwin.base.errors import TimeDomainError
from vtwin.hydro.hydrocheck import notes_of
from vtwin.hydro.model import VesselModel, point_jacobian
from vtwin.hydro.nonlinear import nl_force_kernel
from vtwin.hydro.waves import WaveField, harmonic_series

LOG = logging.getLogger(__name__)

try:  # numba is a hard dependency of the fast path; the pure-python fallback is for checking only
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*a, **k):
        return (lambda f: f) if not a or not callable(a[0]) else a[0]


MAX_SUBSTEPS = 2000  # per step, for the stiff orifice flow of nearly closed wells
ROLL = DOF_NAMES.index("roll")

def wave_ramp(t_since_start, ramp_s: float):
    """Cosine ramp-in factor of the wave forcing, 0 at the start, 1 after ``ramp_s`` seconds
    (``ramp_s`` = 0: no ramp).  Apply it to recorded wave elevations too, so that a recording's
    waves are the ones that drove the run."""
    if ramp_s <= 0:
        return np.ones_like(np.asarray(t_since_start, float))
    q = np.clip(np.asarray(t_since_start, float) / ramp_s, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * q)


# ----------------------------------------------------------------------------- options
@dataclass(frozen=True)
class SimulationOptions:
    """How a run is made.

    Attributes
    ----------
    duration_s, dt_s : run length and fixed time step, s
    nonlinear : nonlinear hydrostatics + Froude-Krylov on the instantaneous wetted surface
    radiation : "state_space" (fast) or "convolution" (direct, the reference)
    wells : "static" (open wells as in hydrostatics) or "dynamic" (water columns as DOFs,
        for wells with an ``opening_area_m2``)
    viscous : apply the vessel file's viscous damping (False: potential-flow damping only)
    viscous_model : "constant" or "eq7" (``000_...`` Eq. 7, as its power-equivalent constant)
    initial_displacement, initial_velocity : (6,) at t = 0 (m, rad; m/s, rad/s)
    ramp_s : cosine ramp of the wave forcing over the first ramp_s seconds (0: none)
    output_every : keep every n-th step
    chunk_steps : steps per streamed chunk
    slow_drift : "exclude" (default, as in the model tests of ``000_...``: soft springs keep the
        model on station) or "include".  The nonlinear Froude-Krylov force has a mean (drift) part;
        on a soft mooring it makes the hull wander metres away while diffraction stays at the mean
        position.  "exclude" evaluates the nonlinear force with surge, sway and yaw reduced to their
        wave-frequency part (minus a first-order low-pass of time constant ``slow_drift_tau_s``) and
        removes the low-pass of the nonlinear remainder in surge, sway and yaw.  The twin has no
        other second-order force.
    """

    duration_s: float = 600.0
    dt_s: float = 0.1
    nonlinear: bool = False
    radiation: str = "state_space"
    wells: str = "static"
    viscous: bool = True
    viscous_model: str = "constant"
    initial_displacement: tuple = (0.0,) * 6
    initial_velocity: tuple = (0.0,) * 6
    ramp_s: float = 0.0
    output_every: int = 1
    chunk_steps: int = 8192
    slow_drift: str = "exclude"
    slow_drift_tau_s: float = 20.0

    def validate(self):
        if not (self.duration_s > 0 and math.isfinite(self.duration_s)):
            raise TimeDomainError(f"duration_s must be > 0, got {self.duration_s}")
        if not (self.dt_s > 0 and math.isfinite(self.dt_s)):
            raise TimeDomainError(f"dt_s must be > 0, got {self.dt_s}")
        if self.radiation not in ("state_space", "convolution"):
            raise TimeDomainError(f"radiation must be 'state_space' or 'convolution', got {self.radiation!r}")
        if self.wells not in ("static", "dynamic"):
            raise TimeDomainError(f"wells must be 'static' or 'dynamic', got {self.wells!r}")
        if self.viscous_model not in ("constant", "eq7"):
            raise TimeDomainError(f"viscous_model must be 'constant' or 'eq7', got {self.viscous_model!r}")
        if self.slow_drift not in ("exclude", "include"):
            raise TimeDomainError(f"slow_drift must be 'exclude' or 'include', got {self.slow_drift!r}")
        if not self.slow_drift_tau_s > 0:
            raise TimeDomainError("slow_drift_tau_s must be > 0 s")
        if self.output_every < 1 or self.chunk_steps < 1:
            raise TimeDomainError("output_every and chunk_steps must be >= 1")
        for name in ("initial_displacement", "initial_velocity"):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (6,) or not np.all(np.isfinite(v)):
                raise TimeDomainError(f"{name} must be 6 finite numbers (surge..yaw, m and rad)")


# ----------------------------------------------------------------------------- set-up
@dataclass
class _Wells:
    names: list
    J: np.ndarray  # (nw, 6) vertical displacement at the well per unit DOF
    loss: np.ndarray  # (nw,) 1/2 rho A_w K_o
    mass: np.ndarray  # (nw,) column mass, kg
    stiff: np.ndarray  # (nw,) rho g A_w
    head: np.ndarray  # (n_c, nw) complex coefficient of eta_e per component
    info: list


def _mass_and_added(model: VesselModel, ds: xr.Dataset) -> np.ndarray:
    a_inf = np.asarray(ds.added_mass_inf.values, float).T  # [influenced i, radiating j]
    return model.mass_matrix + a_inf


def _viscous(model: VesselModel, ds: xr.Dataset, opts: SimulationOptions, waves: WaveField | None):
    from vtwin.dynamics.response import linear_viscous_damping

    v = model.vessel
    # row 0: quadratic damping B2 v |v|; rows 1, 2: the restoring change above a knuckle heel (vessel file
    # ``restoring:``), the extra moment -s sign(x) (|x| - x_k) for |x| > x_k (knuckle x_k, stiffness s)
    B2 = np.zeros((3, 6))
    B2[1] = np.inf
    notes = []
    rc = v.restoring
    if rc and model.free[ROLL]:
        B2[1, ROLL] = rc["roll_knuckle_rad"]
        B2[2, ROLL] = rc["roll_stiffening"] * float(model.stiffness[ROLL, ROLL])
        notes.append(f"roll restoring {100 * rc['roll_stiffening']:+.0f} % of C44 above "
                     f"{math.degrees(rc['roll_knuckle_rad']):.2f} deg heel (vessel file restoring:)")
    if not opts.viscous:
        return np.zeros(6), B2, notes
    Bl = linear_viscous_damping(model, ds)
    for name, b2 in v.damping.quadratic.items():
        i = DOF_NAMES.index(name)
        if model.free[i]:
            B2[0, i] = b2
    if opts.viscous_model == "eq7" and waves is not None and waves.n > 0:
        Bl, note = equivalent_eq7_damping(model, ds, waves, Bl)
        notes.append(note)
    return Bl, B2, notes


def equivalent_eq7_damping(model: VesselModel, ds: xr.Dataset, waves: WaveField, base: np.ndarray):
    """Constant damping with the mean dissipated power of ``000_...`` Eq. 7's B_v(w) in this sea.

    Eq. 7 scales the viscous damping with the RAO shape, ``B_v(w) = B_v(w_n) RAO(w) / RAO(w_n)``;
    the time domain cannot carry a frequency-dependent damping without a filter, so each DOF gets
    ``B_eq = sum_i B_v(w_i) |w_i xi_i|^2 / sum_i |w_i xi_i|^2`` over the wave components (the same
    mean power ``B <xd^2>``).
    """
    from vtwin.dynamics.response import compute_rao, natural_frequency

    om = np.clip(waves.omega, float(ds.omega.min()), float(ds.omega.max()))
    rao = compute_rao(model, ds, headings=[waves.heading], omega=np.unique(om))
    out = base.copy()
    parts = []
    for i in np.flatnonzero(base > 0):
        wn = natural_frequency(model, ds, int(i))
        amp = np.abs(rao.xi[0, :, i])
        ratio = np.interp(om, rao.omega, amp) / np.interp(wn, rao.omega, amp)
        vel2 = np.abs(om * np.interp(om, rao.omega, amp) * waves.amplitude) ** 2
        out[i] = base[i] * float(np.sum(ratio * vel2) / max(np.sum(vel2), 1e-300))
        parts.append(f"{DOF_NAMES[i]} x{out[i] / base[i]:.3f}")
    return out, "Eq. 7 damping as its power-equivalent constant: " + ", ".join(parts)


def _wells(model: VesselModel, waves: WaveField | None, opts: SimulationOptions) -> _Wells:
    v = model.vessel
    rho, g = v.environment.water_density, v.environment.gravity
    names, J, loss, mass, stiff, heads, info = [], [], [], [], [], [], []
    if opts.wells == "dynamic":
        R, t = model.body_to_hydro
        h = v.environment.water_depth
        for w in v.wells:
            if not w.open_bottom or w.opening_area_m2 is None:
                continue
            Aw = float(w.size[0] * w.size[1])
            bottom = R @ np.array([w.center[0], w.center[1], 0.0]) + t  # hydro frame, keel at the well
            draft = -float(bottom[2])
            if draft <= 0:
                continue
            dL = w.column_added_length_m if w.column_added_length_m is not None else 0.41 * math.sqrt(Aw)
            Ao = float(w.opening_area_m2)
            Ko = (Aw / (w.discharge_coefficient * Ao) - 1.0) ** 2 if Ao < Aw else 0.0
            r = bottom - model.cog_hydro
            J.append(point_jacobian(r)[2])
            names.append(w.name)
            loss.append(0.5 * rho * Aw * Ko)
            mass.append(rho * Aw * (draft + dL))
            stiff.append(rho * g * Aw)
            if waves is not None and waves.n:
                k = waves.k
                depth_f = (np.exp(-k * draft) if not math.isfinite(h)
                           else np.cosh(k * (h - draft)) / np.cosh(k * h))
                heads.append(waves.at_point(bottom[0], bottom[1]) * depth_f)
            info.append({"name": w.name, "area_m2": Aw, "opening_area_m2": Ao, "loss_coefficient": Ko,
                         "column_length_m": draft + dL,
                         "piston_period_s": 2 * math.pi * math.sqrt((draft + dL) / g)})
        if not names:
            raise TimeDomainError(
                "wells='dynamic' but no well has an opening_area_m2 (the restricted opening with the legs "
                "retracted): add wells[i].opening_area_m2 to the vessel file, or run with wells='static'")
    nw = len(names)
    nc = waves.n if waves is not None else 0
    head = np.stack(heads, axis=1) if heads else np.zeros((nc, nw), complex)
    return _Wells(names, np.array(J, float).reshape(nw, 6), np.array(loss, float), np.array(mass, float),
                  np.array(stiff, float), head, info)


def excitation_coefficients(ds: xr.Dataset, waves: WaveField, var: str = "excitation_force") -> np.ndarray:
    """(n_c, 6) complex A_i X(omega_i, beta) of the database variable ``var``."""
    from vtwin.dynamics.response import excitation_at

    if waves.n == 0:
        return np.zeros((0, 6), complex)
    if var not in ds:
        raise TimeDomainError(f"the hydrodynamic database has no {var}: nonlinear Froude-Krylov needs the "
                              "Froude-Krylov/diffraction split (rebuild it with vtwin hydro)")
    return waves.amplitude[:, None] * excitation_at(hydrodb.interpolate(ds, waves.omega), waves.heading, var)


def _linear_system(Mi, K, Bl, Ar, Br, Cr, free):
    """State matrix of the linearised system (x, v, xr) over free DOFs, for the time-step check."""
    f = np.flatnonzero(free)
    nf, nr = f.size, Ar.shape[0]
    A = np.zeros((2 * nf + nr, 2 * nf + nr))
    A[:nf, nf:2 * nf] = np.eye(nf)
    Mf = Mi[np.ix_(f, f)]
    A[nf:2 * nf, :nf] = -Mf @ K[np.ix_(f, f)]
    A[nf:2 * nf, nf:2 * nf] = -Mf @ np.diag(Bl[f])
    if nr:
        A[nf:2 * nf, 2 * nf:] = -Mf @ Cr[f]
        A[2 * nf:, nf:2 * nf] = Br[:, f]
        A[2 * nf:, 2 * nf:] = Ar
    return A


def _csr(M):
    from scipy.sparse import csr_matrix

    c = csr_matrix(np.asarray(M, float))
    return c.indptr.astype(np.int64), c.indices.astype(np.int64), c.data.astype(float)


def _sparse_state_space(Ar, Br, Cr):
    """(nr, Ar, Br and Cr^T as compressed rows, DS) for the kernels: a block-diagonal Ar costs 2 nr
    multiplications per stage instead of nr^2.  DS (15, nr): where Ar is tridiagonal (the fit's 2x2
    blocks are), its three diagonals (rows 0-2: Ar[k, k-1], Ar[k, k], Ar[k, k+1]), Br^T (rows
    3-8) and Cr (rows 9-14) as dense rows, which the derivative reads in vectorised loops; (0, 0)
    otherwise (the compressed rows are used)."""
    nr = int(Ar.shape[0])
    if nr == 0:
        e_i, e_f = np.zeros(1, np.int64), np.zeros(0, np.int64)
        return (0, e_i, e_f, np.zeros(0), e_i, e_f, np.zeros(0), e_i, e_f, np.zeros(0), np.zeros((0, 0)))
    Ar, Br, Cr = np.asarray(Ar, float), np.asarray(Br, float), np.asarray(Cr, float)
    i, j = np.nonzero(Ar)
    DS = np.zeros((0, 0))
    if not len(i) or np.abs(i - j).max() <= 1:
        DS = np.zeros((15, nr))
        k = np.arange(nr)
        DS[0, 1:] = Ar[k[1:], k[1:] - 1]
        DS[1] = Ar[k, k]
        DS[2, :-1] = Ar[k[:-1], k[:-1] + 1]
        DS[3:9] = Br.T
        DS[9:15] = Cr
    return (nr, *_csr(Ar), *_csr(Br), *_csr(Cr.T), DS)


# ----------------------------------------------------------------------------- numba kernels
@njit(cache=True, _nrt=False)  # no allocation, no reference counting of its array arguments
def _deriv(y, f, frac, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
           conv, Kt, vhist, hist_n, dt, dy, force):
    """Fill dy = dy/dt at a stage; ``f`` is the forcing row at the stage time (excitation, [FK],
    well heads); ``frac`` the stage offset in half steps (0, 1, 2) for the convolution; ``force`` (6,)
    work array."""
    nw = wJ.shape[0]
    # (y indexed directly, no views of it)
    for i in range(6):
        force[i] = f[i] + Rnl[i] + Rs[i] * (0.5 * frac * dt) - Bl[i] * y[6 + i] - B2[0, i] * y[6 + i] * abs(y[6 + i])
        ex = abs(y[i]) - B2[1, i]
        if ex > 0.0:
            force[i] -= B2[2, i] * ex if y[i] > 0.0 else -B2[2, i] * ex
        s = 0.0
        for j in range(6):
            s += K[i, j] * y[j]
        force[i] -= s
    # radiation memory
    if conv:
        # trapezoid over the stored history at full steps, then the partial interval to the stage time
        n = hist_n - 1  # index of v_n (step start) in the history
        nl = Kt.shape[0]
        c2 = frac  # stage offset in half steps: 0, 1 or 2
        for i in range(6):
            s = 0.0
            for m in range(n, -1 if n > 0 else 0, -1):  # no history interval before the first step
                lag = 2 * (n - m) + c2
                if lag >= nl:
                    break
                w = 0.5 if (m == 0 or m == n) else 1.0
                for j in range(6):
                    s += w * dt * Kt[lag, i, j] * vhist[m, j]
            if c2 > 0:
                h = 0.25 * c2 * dt  # (c dt / 2) with c dt = c2 dt / 2
                for j in range(6):
                    s += h * (Kt[c2, i, j] * vhist[n, j] + Kt[0, i, j] * y[6 + j])
            force[i] -= s
    elif DS.shape[0] > 0:
        # state-space memory, Ar tridiagonal: dense rows (DS), contiguous loops over the states
        v0, v1, v2, v3, v4, v5 = y[6 + 0], y[6 + 1], y[6 + 2], y[6 + 3], y[6 + 4], y[6 + 5]
        for jd in range(6):
            acc = 0.0
            for k in range(nr):
                acc += DS[9 + jd, k] * y[12 + k]
            force[jd] -= acc
        for k in range(nr):
            dy[12 + k] = (DS[1, k] * y[12 + k] + DS[3, k] * v0 + DS[4, k] * v1 + DS[5, k] * v2 + DS[6, k] * v3
                          + DS[7, k] * v4 + DS[8, k] * v5)
        for k in range(1, nr):
            dy[12 + k] += DS[0, k] * y[11 + k]
        for k in range(nr - 1):
            dy[12 + k] += DS[2, k] * y[13 + k]
    else:
        # state-space memory; Ar, Br, Cr^T in compressed-row form
        for k in range(nr):
            xk = y[12 + k]
            for q in range(Cp[k], Cp[k + 1]):
                force[Ci[q]] -= Cv[q] * xk
            s = 0.0
            for q in range(Ap[k], Ap[k + 1]):
                s += Av[q] * y[12 + Ai[q]]
            for q in range(Bp[k], Bp[k + 1]):
                s += Bv[q] * y[6 + Bi[q]]
            dy[12 + k] = s
    # well water columns
    o = 12 + nr
    for w in range(nw):
        zeta = y[o + w]
        zd = y[o + nw + w]
        wd = 0.0
        for j in range(6):
            wd += wJ[w, j] * y[6 + j]
        u = zd - wd
        fr = -wloss[w] * u * abs(u)
        dy[o + w] = zd
        dy[o + nw + w] = (-wstiff[w] * (zeta - f[nf6 + w]) + fr) / wmass[w]
        for j in range(6):
            force[j] -= wJ[w, j] * fr
    for i in range(6):
        dy[i] = y[6 + i]
        s = 0.0
        for j in range(6):
            s += Minv[i, j] * force[j]
        dy[6 + i] = s


@njit(cache=True, _nrt=False)  # no allocation, no reference counting of its array arguments
def _row(F, pos, out):
    """Forcing at fractional half-step position ``pos`` (linear between the tabulated rows)."""
    i0 = int(pos)
    if i0 >= F.shape[0] - 1:
        i0 = F.shape[0] - 2 if F.shape[0] > 1 else 0
    a = pos - i0
    if F.shape[0] == 1:
        a = 0.0
    for c in range(F.shape[1]):
        out[c] = F[i0, c] + a * (F[i0 + 1, c] - F[i0, c]) if a != 0.0 else F[i0, c]


@njit(cache=True, _nrt=False)  # no allocation, no reference counting of its array arguments
def _substeps(y, dy, f, nf6, nr, wJ, wloss, wmass, wstiff, dt, max_sub):
    """Sub-steps per step for the stiff orifice flow of a restricted well.

    The loss term -L u|u| has the rate 2 L |u| / m_c.  A nearly closed opening locks the column
    to the hull: then |u| settles near u_eq = sqrt(F_drive / L), F_drive = rho g A |zeta - eta_e| +
    m_c |w_dd| (the head it holds back and the force that carries it with the hull).  The sub-step
    keeps 2 L max(|u|, u_eq) / m_c times the sub-step at <= 1 (RK4's real-axis limit is 2.8).
    """
    nw = wJ.shape[0]
    o = 12 + nr
    rate = 0.0
    for w in range(nw):
        wd = 0.0
        wdd = 0.0
        for j in range(6):
            wd += wJ[w, j] * y[6 + j]
            wdd += wJ[w, j] * dy[6 + j]
        u = abs(y[o + nw + w] - wd)
        drive = wstiff[w] * abs(y[o + w] - f[nf6 + w]) + wmass[w] * abs(wdd)
        ueq = np.sqrt(drive / wloss[w]) if wloss[w] > 0 else 0.0
        if ueq > u:
            u = ueq
        r = 2.0 * wloss[w] * u / wmass[w]
        if r > rate:
            rate = r
    n = int(np.ceil(rate * dt / 1.0))
    if n < 1:
        n = 1
    if n > max_sub:
        n = max_sub
    return n


@njit(cache=True)
def _rk4_chunk(y, k0, n_steps, dt, F, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
               conv, Kt, vhist, hist_n, out_every, step0, out_y, out_a, n_out0, max_sub):
    """Advance ``y`` by n_steps RK4 steps; F[k] is the forcing at half-step k (k0 = 2 * first step).

    Outputs y and the acceleration at the start of every step with (step0 + n) % out_every == 0.
    Returns (number of outputs written, new hist_n, largest number of sub-steps used).
    """
    work = np.empty((5, y.size))
    return _rk4_steps(y, k0, n_steps, dt, F, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss,
                      wmass, wstiff, Rnl, Rs, conv, Kt, vhist, hist_n, out_every, step0, out_y, out_a, n_out0, max_sub,
                      work, np.empty(F.shape[1]), np.empty(6))


@njit(cache=True, _nrt=False)  # no allocation, no reference counting of its array arguments
def _rk4_steps(y, k0, n_steps, dt, F, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
               conv, Kt, vhist, hist_n, out_every, step0, out_y, out_a, n_out0, max_sub, work, f, force):
    """_rk4_chunk with its work arrays given (``work`` (5, y.size), ``f`` a forcing row, ``force`` (6,)):
    the nonlinear loop calls it once per step without allocating."""
    n = y.size
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    tmp = work[4]
    n_out = n_out0
    most = 1
    for s in range(n_steps):
        ti = k0 + 2 * s
        _row(F, ti, f)
        _deriv(y, f, 0, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
               conv, Kt, vhist, hist_n, dt, k1, force)
        if (step0 + s) % out_every == 0:
            # 6 DOF displacements and velocities, then the well columns (not the radiation states)
            for i in range(12):
                out_y[n_out, i] = y[i]
            for i in range(12 + nr, n):
                out_y[n_out, i - nr] = y[i]
            for i in range(6):
                out_a[n_out, i] = k1[6 + i]
            n_out += 1
        nsub = 1
        if wJ.shape[0] > 0 and not conv:
            nsub = _substeps(y, k1, f, nf6, nr, wJ, wloss, wmass, wstiff, dt, max_sub)
        if nsub > most:
            most = nsub
        h = dt / nsub
        for sub in range(nsub):
            p0 = ti + 2.0 * sub / nsub
            if sub > 0:
                _row(F, p0, f)
                _deriv(y, f, 0, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
                       conv, Kt, vhist, hist_n, dt, k1, force)
            for i in range(n):
                tmp[i] = y[i] + 0.5 * h * k1[i]
            _row(F, p0 + 1.0 / nsub, f)
            _deriv(tmp, f, 1, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
                   conv, Kt, vhist, hist_n, dt, k2, force)
            for i in range(n):
                tmp[i] = y[i] + 0.5 * h * k2[i]
            _deriv(tmp, f, 1, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
                   conv, Kt, vhist, hist_n, dt, k3, force)
            for i in range(n):
                tmp[i] = y[i] + h * k3[i]
            _row(F, p0 + 2.0 / nsub, f)
            _deriv(tmp, f, 2, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs,
                   conv, Kt, vhist, hist_n, dt, k4, force)
            for i in range(n):
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if conv:
            if hist_n == vhist.shape[0]:  # shift the ring (kept simple: the reference path)
                for m in range(hist_n - 1):
                    for j in range(6):
                        vhist[m, j] = vhist[m + 1, j]
                hist_n -= 1
            for j in range(6):
                vhist[hist_n, j] = y[6 + j]
            hist_n += 1
    return n_out, hist_n, most


@njit(cache=True, _nrt=False)  # no allocation, no reference counting of its array arguments
def _nl_block(y, nblk, step0, t_rel0, dt, F, nf6, Minv, K, Khs, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci, Cv, DS,
              wJ, wloss, wmass, wstiff, Rnl, Rs, Rprev, state, conv, Kt, vhist, hist_n, out_every, out_y, out_a,
              max_sub, z, rot, ramp_s, F0, exclude, alpha, slow_x, slow_r, zr, x6, outF, counters, kargs, work, frow,
              force):
    """Nonlinear steps without leaving compiled code: per step the pressure force on the instantaneous
    wetted surface (vtwin.hydro.nonlinear.nl_force_kernel), the remainder R and its slope, one RK4 step, and
    the phasors advanced by exp(-i w dt).  ``state[0]`` = 1 once a previous R exists."""
    n_out = 0
    most = 1
    nc = z.shape[0]
    for s in range(nblk):
        t = t_rel0 + s * dt
        r = 1.0
        if ramp_s > 0.0:
            q = t / ramp_s
            if q > 1.0:
                q = 1.0
            r = 0.5 - 0.5 * np.cos(np.pi * q)
        for i in range(nc):
            zr[i] = z[i] * r
        for i in range(6):
            x6[i] = y[i]
        if exclude:
            for h in range(3):
                j = 0 if h == 0 else (1 if h == 1 else 5)
                slow_x[h] += alpha * (x6[j] - slow_x[h])
                x6[j] -= slow_x[h]
        nl_force_kernel(x6, zr, outF, counters, *kargs)
        for i in range(6):
            acc = outF[i] - F0[i] - F[2 * s, 6 + i]
            for j in range(6):
                acc += Khs[i, j] * x6[j]
            Rnl[i] = acc
        if exclude:
            for h in range(3):
                j = 0 if h == 0 else (1 if h == 1 else 5)
                slow_r[h] += alpha * (Rnl[j] - slow_r[h])
                Rnl[j] -= slow_r[h]
        if state[0] > 0:
            for i in range(6):
                Rs[i] = (Rnl[i] - Rprev[i]) / dt
        for i in range(6):
            Rprev[i] = Rnl[i]
        state[0] = 1
        n_out, hist_n, m = _rk4_steps(y, 2 * s, 1, dt, F, nf6, Minv, K, Bl, B2, nr, Ap, Ai, Av, Bp, Bi, Bv, Cp, Ci,
                                      Cv, DS, wJ, wloss, wmass, wstiff, Rnl, Rs, conv, Kt, vhist, hist_n, out_every,
                                      step0 + s, out_y, out_a, n_out, max_sub, work, frow, force)
        if m > most:
            most = m
        for i in range(nc):
            z[i] = z[i] * rot[i]
    return n_out, hist_n, most


# ----------------------------------------------------------------------------- result
@dataclass
class SimulationResult:
    """Time series of a run (CoG 6 DOF in the hydro frame; rotations as Euler angles, rad).

    ``t`` (n,), ``x``, ``v``, ``a`` (n, 6); ``wells`` (n, nw) column elevations (m, earth frame) and
    ``well_names``; ``info`` JSON-able run facts (steps, wall time, real-time factor, options, notes).
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    wells: np.ndarray
    well_names: list
    model: VesselModel = field(repr=False)
    waves: WaveField | None = field(repr=False, default=None)
    info: dict = field(default_factory=dict)

    def point(self, name_or_r) -> dict:
        """Kinematics of a named point (or a body-frame position): see :func:`point_kinematics`."""
        r = self.model.vessel.points[name_or_r] if isinstance(name_or_r, str) else name_or_r
        return point_kinematics(self.model, r, self.x, self.v, self.a)

    def wave_elevation(self, x: float = 0.0, y: float = 0.0) -> np.ndarray:
        if self.waves is None or self.waves.n == 0:
            return np.zeros_like(self.t)
        return self.waves.elevation(self.t, x, y)

    def to_dataset(self) -> xr.Dataset:
        """Everything of the run as one xarray Dataset (SI units, attributes say which).

        ``displacement``/``velocity``/``acceleration`` (time, dof) at the CoG; ``well_elevation`` (time,
        well); per named point (point, time, axis): ``disp_earth``, ``vel_earth``, ``acc_earth``,
        ``acc_ship``, ``specific_force`` (REP 145 IMU reading, body axes) and ``body_rates``.
        """
        import json

        from vtwin.base.jsonsafe import json_safe

        pts = list(self.model.vessel.points)
        coords = {"time": self.t, "dof": list(DOF_NAMES), "axis": ["x", "y", "z"], "point": pts,
                  "well": list(self.well_names)}
        dv = {"displacement": (("time", "dof"), self.x, "m, rad (Euler angles)"),
              "velocity": (("time", "dof"), self.v, "m/s, rad/s"),
              "acceleration": (("time", "dof"), self.a, "m/s^2, rad/s^2"),
              "well_elevation": (("time", "well"), self.wells, "m, earth frame")}
        units = {"disp_earth": "m", "vel_earth": "m/s", "acc_earth": "m/s^2", "acc_ship": "m/s^2",
                 "specific_force": "m/s^2", "body_rates": "rad/s"}
        kin = [self.point(p) for p in pts]
        for k, u in units.items():
            arr = np.stack([d[k] for d in kin]) if kin else np.zeros((0, self.t.size, 3))
            dv[k] = (("point", "time", "axis"), arr, u)
        ds = xr.Dataset({k: xr.Variable(dims, data, attrs={"units": u}) for k, (dims, data, u) in dv.items()},
                        coords=coords)
        ds.attrs.update(vessel=self.model.vessel.name, info_json=json.dumps(json_safe(self.info)),
                        conventions="docs/conventions.md (hydro frame, REP 103 axes, going-towards headings)")
        return ds

    def save(self, path) -> Path:
        """Write :meth:`to_dataset` to a netCDF file."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.to_dataset().to_netcdf(path, engine="netcdf4")
        return path

    def statistics(self, *, skip_s: float = 0.0) -> dict:
        """Counted statistics of the 6 DOF and of the points' accelerations (like ``vtwin response``)."""
        from dataclasses import asdict

        from vtwin.signals.statistics import time_series_statistics

        m = self.t >= self.t[0] + skip_s
        t = self.t[m]
        out = {"motions": {}, "points": {}}
        for i, (name, scale) in enumerate((("surge_m", 1.0), ("sway_m", 1.0), ("heave_m", 1.0),
                                           ("roll_deg", 180 / math.pi), ("pitch_deg", 180 / math.pi),
                                           ("yaw_deg", 180 / math.pi))):
            if self.model.free[i] and np.ptp(self.x[m, i]) > 0:
                out["motions"][name] = asdict(time_series_statistics(t, self.x[m, i] * scale))
        for p in self.model.vessel.points:
            k = self.point(p)
            ch = {"vertical_acc_m_s2": k["acc_earth"][m, 2], "lateral_acc_m_s2": k["acc_ship"][m, 1],
                  "longitudinal_acc_m_s2": k["acc_ship"][m, 0], "vertical_disp_m": k["disp_earth"][m, 2]}
            out["points"][p] = {c: asdict(time_series_statistics(t, s)) for c, s in ch.items() if np.ptp(s) > 0}
        return out


def rotation_matrices(angles: np.ndarray) -> np.ndarray:
    """(n, 3, 3) R = Rz(yaw) Ry(pitch) Rx(roll) for angles (n, 3) = roll, pitch, yaw (rad)."""
    a = np.atleast_2d(angles)
    cf, sf = np.cos(a[:, 0]), np.sin(a[:, 0])
    ct, st = np.cos(a[:, 1]), np.sin(a[:, 1])
    cp, sp = np.cos(a[:, 2]), np.sin(a[:, 2])
    R = np.empty((a.shape[0], 3, 3))
    R[:, 0, 0] = cp * ct
    R[:, 0, 1] = cp * st * sf - sp * cf
    R[:, 0, 2] = cp * st * cf + sp * sf
    R[:, 1, 0] = sp * ct
    R[:, 1, 1] = sp * st * sf + cp * cf
    R[:, 1, 2] = sp * st * cf - cp * sf
    R[:, 2, 0] = -st
    R[:, 2, 1] = ct * sf
    R[:, 2, 2] = ct * cf
    return R


def _euler_rate_matrix(a):
    """E with omega_earth = E @ (roll_d, pitch_d, yaw_d) for ZYX angles, and its time derivative factors."""
    ct, st = np.cos(a[:, 1]), np.sin(a[:, 1])
    cp, sp = np.cos(a[:, 2]), np.sin(a[:, 2])
    n = a.shape[0]
    E = np.zeros((n, 3, 3))
    E[:, 0, 0] = ct * cp
    E[:, 0, 1] = -sp
    E[:, 1, 0] = ct * sp
    E[:, 1, 1] = cp
    E[:, 2, 0] = -st
    E[:, 2, 2] = 1.0
    return E


def point_kinematics(model: VesselModel, r_body, x, v, a) -> dict:
    """Exact rigid-body kinematics of a body point from the CoG motion.

    Returns (n, 3) arrays: ``disp_earth`` (from the point's rest position), ``vel_earth``,
    ``acc_earth`` (hydro/earth axes); ``acc_ship`` (earth acceleration in body axes plus the
    gravity component along the tilted axes: an accelerometer's reading minus static gravity,
    ``docs/conventions.md``); ``specific_force`` (what a strapdown IMU at the point reads, REP 145:
    ``R^T (a + g e_z)``, gravity included, body axes); ``body_rates`` (rad/s, body axes).
    Rotational DOFs are Euler angles (roll, pitch, yaw) and their rates.
    """
    g = model.vessel.environment.gravity
    r = model.point_offset(r_body)  # rest offset from the CoG, hydro axes
    ang, dang, ddang = x[:, 3:6], v[:, 3:6], a[:, 3:6]
    R = rotation_matrices(ang)
    E = _euler_rate_matrix(ang)
    # dE/dt from the analytic derivative of E's entries
    ct, st = np.cos(ang[:, 1]), np.sin(ang[:, 1])
    cp, sp = np.cos(ang[:, 2]), np.sin(ang[:, 2])
    td, pd = dang[:, 1], dang[:, 2]
    dE = np.zeros_like(E)
    dE[:, 0, 0] = -st * td * cp - ct * sp * pd
    dE[:, 0, 1] = -cp * pd
    dE[:, 1, 0] = -st * td * sp + ct * cp * pd
    dE[:, 1, 1] = -sp * pd
    dE[:, 2, 0] = -ct * td
    w = np.einsum("nij,nj->ni", E, dang)
    alpha = np.einsum("nij,nj->ni", E, ddang) + np.einsum("nij,nj->ni", dE, dang)
    rr = np.einsum("nij,j->ni", R, r)
    disp = x[:, :3] + rr - r
    vel = v[:, :3] + np.cross(w, rr)
    acc = a[:, :3] + np.cross(alpha, rr) + np.cross(w, np.cross(w, rr))
    gvec = np.array([0.0, 0.0, g])
    f = np.einsum("nji,nj->ni", R, acc + gvec)
    return {"disp_earth": disp, "vel_earth": vel, "acc_earth": acc, "acc_ship": f - gvec,
            "specific_force": f, "body_rates": np.einsum("nji,nj->ni", R, w)}


# ----------------------------------------------------------------------------- the twin
_FIT_CACHE: dict = {}  # radiation fits by database content: twins of one database share one fit


def _fit_key(ds: xr.Dataset, free: np.ndarray, args: dict, content: str | None = None) -> str:
    """Hash of what a radiation fit depends on (the fit takes seconds; its inputs hash in microseconds):
    the coefficients (``content``, :func:`vtwin.hydro.hydrodb.content_hash` of ``ds`` by default), free DOFs
    and settings."""
    import hashlib

    from vtwin.hydro.hydrodb import content_hash

    h = hashlib.sha1((content or content_hash(ds)).encode())
    h.update(np.asarray(free, bool).tobytes())
    h.update(repr(sorted(args.items())).encode())
    return h.hexdigest()


class TimeDomainTwin:
    """A vessel set up for time-domain runs (radiation fit, matrices, wells, nonlinear model).

    Parameters
    ----------
    model, ds : vessel model and hydrodynamic database (:func:`vtwin.hydro.model.load_database`)
    """

    def __init__(self, model: VesselModel, ds: xr.Dataset, *, radiation_max_order: int = 10,
                 radiation_tol: float = 0.02, radiation_pair_threshold: float = 0.01,
                 strict_radiation: bool = False):
        if not np.any(model.free):
            raise TimeDomainError("the vessel has no free DOF (loading.free_dofs is empty): nothing to simulate")
        self.model = model
        self.ds = ds
        self.M = _mass_and_added(model, ds)  # with the database's A_inf; see mass_matrices()
        self.K = model.stiffness + model.mooring
        self._radiation = None
        # DOF pairs whose damping and added-mass coupling stay below 1 % of the geometric mean of their
        # diagonal terms are left out: at that level they are BEM noise (e.g. surge-roll of a symmetric hull)
        self._rad_args = dict(max_order=radiation_max_order, tol=radiation_tol,
                              pair_threshold=radiation_pair_threshold)
        self.strict_radiation = bool(strict_radiation)
        self._radiation_notes = None
        self._kernel_cache = {}

    def mass_matrices(self, radiation: str):
        """(M + A_inf, its inverse over the free DOFs) for a radiation mode.

        The state-space fit estimates its own A_inf (database value + a small correction that keeps
        the rational fit of the truncated frequency range proper; ``vtwin.hydro.radiation``); direct
        convolution uses the database's.
        """
        if self.radiation_mode(radiation) == "state_space":
            M = self.model.mass_matrix + self.radiation.a_inf
        else:
            M = _mass_and_added(self.model, self.ds)
        f = np.flatnonzero(self.model.free)
        Mi = np.zeros((6, 6))
        Mi[np.ix_(f, f)] = np.linalg.inv(M[np.ix_(f, f)])
        return M, Mi

    def _fit(self):
        """(model or None, notes) of :func:`vtwin.hydro.radiation.robust_fit`, cached per database and settings.
        A database moved to another centre (a KG being fitted, :func:`vtwin.hydro.model.derived_database`) takes
        its parent's fit moved with it (:func:`vtwin.hydro.radiation.moved`, exact) when the parent was fitted."""
        if self._radiation_notes is None:
            from vtwin.hydro.hydrodb import derivation
            from vtwin.hydro.radiation import moved, robust_fit

            settings = dict(self._rad_args, strict=self.strict_radiation)
            key = _fit_key(self.ds, self.model.free, settings)
            der = derivation(self.ds) if key not in _FIT_CACHE else None
            if der is not None:
                pkey = _fit_key(None, self.model.free, settings, content=der[0])
                parent = _FIT_CACHE.get(pkey)
                if parent is not None and parent[0] is not None:
                    m = moved(parent[0], der[1])
                    if m is not None:
                        _FIT_CACHE[key] = (m, list(parent[1]))
            if key not in _FIT_CACHE:
                t0 = time.perf_counter()
                fit, notes = robust_fit(self.ds, free=self.model.free, strict=self.strict_radiation,
                                        **self._rad_args)
                _FIT_CACHE[key] = (fit, notes)
                LOG.info("radiation fit: %s in %.1f s", f"{fit.Ar.shape[0]} states" if fit is not None else
                         "none (direct convolution)", time.perf_counter() - t0)
                for n in notes:
                    LOG.warning("%s: %s", self.model.vessel.name, n)
            self._radiation, self._radiation_notes = _FIT_CACHE[key]
        return self._radiation, self._radiation_notes

    @property
    def radiation(self):
        """The state-space radiation model (fitted on first use); None when no stable, passive fit exists
        (the runs then use the direct convolution, :meth:`radiation_mode`)."""
        return self._fit()[0]

    @property
    def radiation_notes(self) -> list:
        """What the radiation fit took (refined grid, inaccurate pairs, passivity enforced, fallback)."""
        return list(self._fit()[1])

    def radiation_mode(self, requested: str) -> str:
        """The radiation model a run uses: the requested one, or the convolution when no fit exists."""
        if requested == "state_space" and self.radiation is None:
            return "convolution"
        return requested

    def default_dt(self, radiation: str = "state_space", waves: WaveField | None = None,
                   cap_s: float = 0.1) -> float:
        """A time step for this vessel when none is given, s: the smallest of ``cap_s`` (0.1 s, what a
        full-scale vessel has always run at), 1/40 of the shortest natural period of the free heave, roll and
        pitch, 80 % of the RK4 stability limit 2.5 / |lambda|_max of the linearised twin (radiation states
        included), and 10 steps per period of the highest wave frequency.  A 1:50 model gets a step about
        7 times smaller, as Froude scaling wants."""
        from vtwin.dynamics.response import natural_frequency

        mode = self.radiation_mode(radiation)
        if mode == "state_space":
            rad = self.radiation
            Ar, Br, Cr = rad.Ar, rad.Br, rad.Cr
        else:
            Ar, Br, Cr = np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((6, 0))
        _, Minv = self.mass_matrices(mode)
        A = _linear_system(Minv, self.K, np.zeros((6, 6)), Ar, Br, Cr, self.model.free)
        lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
        dt = float(cap_s)
        if lam.size:
            dt = min(dt, 0.8 * 2.5 / float(np.max(np.abs(lam))))
        for i in (2, 3, 4):
            if self.model.free[i]:
                wn = natural_frequency(self.model, self.ds, i)
                if np.isfinite(wn) and wn > 0:
                    dt = min(dt, 2 * math.pi / wn / 40.0)
        if waves is not None and waves.n:
            dt = min(dt, 0.95 * math.pi / 5 / float(waves.omega.max()))
        return dt

    def _kernel_table(self, dt: float) -> np.ndarray:
        """K(m dt/2) for the convolution reference, (n_lag, 6, 6) [force i, motion j], truncated where
        every |K_ij| has fallen below 1e-3 of its scale (``vtwin.hydro.radiation.kernel_length``, the rule of
        ``ConvolutionRadiation``), at most 120 s."""
        if dt not in self._kernel_cache:
            from vtwin.hydro.radiation import kernel_length, retardation_kernel

            tt = np.arange(0.0, 120.0 + 1e-9, dt / 2)
            B = np.swapaxes(np.asarray(self.ds.radiation_damping.values, float), 1, 2)
            Kt = np.asarray(retardation_kernel(self.ds.omega.values, B, tt), float)
            free = self.model.free
            Kt[:, ~free, :] = 0.0
            Kt[:, :, ~free] = 0.0
            self._kernel_cache[dt] = Kt[:kernel_length(Kt)]
        return self._kernel_cache[dt]

    # -------------------------------------------------------------- run
    def simulate(self, waves: WaveField | None = None, options: SimulationOptions | None = None, *,
                 sink=None, keep: bool = True, nonlinear_model=None) -> SimulationResult:
        """Run the twin.

        Parameters
        ----------
        waves : incident waves (None or an empty field: calm water)
        options : :class:`SimulationOptions`
        sink : callable(chunk: dict) receiving each streamed chunk: ``t`` (n,), ``y`` (n, 12 + 2 nw) =
            6-DOF displacements, velocities, well column elevations and their rates, ``a`` (n, 6)
        keep : keep the time series in the result (False: memory stays flat; use ``sink``)
        nonlinear_model : a prepared :class:`vtwin.hydro.nonlinear.NonlinearHydro` (else built here)
        """
        run = self.run(waves, options, nonlinear_model=nonlinear_model)
        keep_t, keep_y, keep_a = [], [], []
        while True:
            try:
                chunk = next(run)
            except StopIteration as stop:
                info, waves_used, well_names = stop.value
                break
            if sink is not None:
                sink(chunk)
            if keep:
                keep_t.append(chunk["t"])
                keep_y.append(chunk["y"])
                keep_a.append(chunk["a"])
        nw = len(well_names)
        if keep:
            T = np.concatenate(keep_t)
            Y = np.concatenate(keep_y)
            A = np.concatenate(keep_a)
        else:
            T = np.zeros(0)
            Y = np.zeros((0, 12 + 2 * nw))
            A = np.zeros((0, 6))
        return SimulationResult(t=T, x=Y[:, :6], v=Y[:, 6:12], a=A, wells=Y[:, 12:12 + nw],
                                well_names=well_names, model=self.model, waves=waves_used, info=info)

    def run(self, waves: WaveField | None = None, options: SimulationOptions | None = None, *,
            nonlinear_model=None):
        """The run as a generator of chunks (see :meth:`simulate`), for callers that pace it (a live node).

        Chunks are computed when asked for; the generator's return value (``StopIteration.value``) is
        ``(info, waves used, well names)``.  To change the sea state in a live run, start a new run with
        ``initial_displacement``/``initial_velocity`` = the last state (the radiation memory restarts).
        """
        opts = options or SimulationOptions()
        opts.validate()
        model, ds = self.model, self.ds
        notes = []
        lo, hi = float(ds.omega.min()), float(ds.omega.max())
        if waves is not None and waves.n:
            env = model.vessel.environment
            h_w, h_v = waves.water_depth, env.water_depth
            depth_differs = (math.isfinite(h_w) != math.isfinite(h_v)) or (
                math.isfinite(h_v) and abs(h_w - h_v) > 1e-3 * h_v)
            if abs(waves.g - env.gravity) > 1e-6 * env.gravity or depth_differs:
                raise TimeDomainError(
                    f"the wave field was made for g = {waves.g} m/s^2 and water depth {h_w} m, the vessel's "
                    f"environment has {env.gravity} m/s^2 and {h_v} m: build the waves with the vessel's "
                    "g and water_depth (their wavenumbers and pressures depend on them)")
            waves, kept = waves.band_limited(lo, hi)
            if kept < 0.99:
                notes.append(f"{100 * (1 - kept):.1f} % of the wave variance lies outside the database's "
                             f"{lo:.2f}-{hi:.2f} rad/s and is not applied")
        else:
            waves = None
        dt = opts.dt_s
        n_steps = int(round(opts.duration_s / dt))
        # ---- model pieces
        Bl, B2, vnotes = _viscous(model, ds, opts, waves)
        notes += vnotes
        mode = self.radiation_mode(opts.radiation)
        notes += notes_of(ds)
        if opts.radiation == "state_space":
            notes += self.radiation_notes
        conv = mode == "convolution"
        if conv:
            Ar = np.zeros((0, 0))
            Br = np.zeros((0, 6))
            Cr = np.zeros((6, 0))
            Kt = self._kernel_table(dt)
        else:
            rad = self.radiation
            Ar, Br, Cr = rad.Ar, rad.Br, rad.Cr
            Kt = np.zeros((1, 6, 6))
        wl = _wells(model, waves, opts)
        nw = len(wl.names)
        _, Minv = self.mass_matrices(mode)
        self._check_time_step(dt, Minv, Bl, Ar, Br, Cr, waves, wl)
        SP = _sparse_state_space(Ar, Br, Cr)
        # ---- forcing at half steps
        n_half = 2 * n_steps + 1
        nf6 = 6 if not opts.nonlinear else 12
        cols = []
        if waves is not None:
            cols.append(excitation_coefficients(ds, waves))
            if opts.nonlinear:
                cols.append(excitation_coefficients(ds, waves, "Froude_Krylov_force"))
            if nw:
                cols.append(wl.head)
            coef = np.concatenate(cols, axis=1)
        else:
            coef = np.zeros((0, nf6 + nw), complex)
        # ---- nonlinear model
        nl = None
        if opts.nonlinear:
            from vtwin.hydro.nonlinear import NonlinearHydro

            if nonlinear_model is not None:
                nl = nonlinear_model
                om = waves.omega if waves is not None else np.zeros(0)
                head = waves.heading if waves is not None else nl.heading
                if (nl.omega.shape != om.shape or not np.allclose(nl.omega, om, rtol=1e-12, atol=0.0)
                        or abs(math.remainder(nl.heading - head, 2 * math.pi)) > 1e-9):
                    raise TimeDomainError(
                        f"the nonlinear model was built for {nl.omega.size} wave components at {math.degrees(nl.heading):.1f} deg, "
                        f"the run has {om.size} at {math.degrees(head):.1f} deg "
                        "(after dropping those outside the database's frequency range): build it from the same "
                        "waves, band-limited to the database (WaveField.band_limited)")
            else:
                om = waves.omega if waves is not None else np.zeros(0)
                amp = waves.amplitude if waves is not None else np.zeros(0, complex)
                head = waves.heading if waves is not None else 0.0
                nl = NonlinearHydro(model, omega=om, amplitude=amp, heading=head)
            nc = waves.n if waves is not None else 0
            F0 = np.asarray(nl.force(np.zeros(6), np.zeros(nc, complex)), float)
        # ---- state
        nr = Ar.shape[0]
        ny = 12 + nr + 2 * nw
        y = np.zeros(ny)
        y[:6] = np.where(model.free, opts.initial_displacement, 0.0)
        y[6:12] = np.where(model.free, opts.initial_velocity, 0.0)
        # well columns start at rest level with the sea (their static equilibrium, also after a held heel)
        vhist = np.zeros((Kt.shape[0] // 2 + 2, 6)) if conv else np.zeros((1, 6))
        hist_n = 0
        if conv:
            vhist[0] = y[6:12]
            hist_n = 1
        Rnl = np.zeros(6)
        Rs = np.zeros(6)  # slope of the nonlinear remainder over the step (linear extrapolation)
        R_prev = np.zeros(6)
        nl_state = np.zeros(1, np.int64)
        rot = np.exp(-1j * waves.omega * dt) if (waves is not None and opts.nonlinear) else np.zeros(0, complex)
        exclude = opts.nonlinear and opts.slow_drift == "exclude"
        alpha = dt / opts.slow_drift_tau_s
        slow_x = np.zeros(3)
        slow_r = np.zeros(3)
        # ---- outputs
        wall0 = time.perf_counter()
        step = 0
        t0 = waves.t0 if waves is not None else 0.0

        table = {}

        def forcing(k_from, k_to):
            """Forcing rows for half steps [k_from, k_to).

            Waves on a uniform (FFT) grid: one inverse FFT for the whole run, sliced (it holds
            8 bytes x channels x 2 per step: 10 MB for 3 h of 6 channels); other waves: direct sums
            per chunk (memory flat with duration)."""
            if waves is None:
                return np.zeros((k_to - k_from, nf6 + nw))
            tt = t0 + 0.5 * dt * np.arange(k_from, k_to)  # (also for the ramp)
            if waves.uniform:
                if "all" not in table:
                    table["all"] = harmonic_series(coef, waves.omega, t0 + 0.5 * dt * np.arange(n_half) - waves.t0,
                                                   uniform=True, d_omega=waves.d_omega)
                Fk = table["all"][k_from:k_to].copy()
            else:
                Fk = harmonic_series(coef, waves.omega, tt - waves.t0)
            if opts.ramp_s > 0:
                Fk *= wave_ramp(tt - t0, opts.ramp_s)[:, None]
            return Fk

        block = max(opts.chunk_steps, 1)
        out_y = np.empty((block // opts.output_every + 2, 12 + 2 * nw))
        out_a = np.empty((block // opts.output_every + 2, 6))
        n_done_out = 0
        max_sub_used = 1
        if nw and conv:
            why = ("no stable, passive state-space radiation fit exists for this database ("
                   + "; ".join(self.radiation_notes) + "), and " if opts.radiation == "state_space" else "")
            raise TimeDomainError(why + "wells='dynamic' needs radiation='state_space' (the convolution reference "
                                  "cannot sub-step the stiff orifice flow): run with wells='static'")
        while step < n_steps or step == n_steps:
            last = step == n_steps
            nblk = 0 if last else min(block, n_steps - step)
            Fb = forcing(2 * step, 2 * (step + nblk) + 1)
            n_out = 0
            if opts.nonlinear and nblk:
                z = (waves.phasors(t0 + step * dt) if waves is not None else np.zeros(0, complex)).astype(complex)
                n_out, hist_n, most = _nl_block(
                    y, nblk, step, step * dt, dt, Fb, nf6, Minv, self.K, model.stiffness, Bl, B2, *SP, wl.J, wl.loss,
                    wl.mass, wl.stiff, Rnl, Rs, R_prev, nl_state, conv, Kt, vhist, hist_n, opts.output_every,
                    out_y, out_a, MAX_SUBSTEPS, z, rot, float(opts.ramp_s), F0, exclude, alpha, slow_x, slow_r,
                    np.empty_like(z), np.empty(6), np.empty(6), nl._counters, nl.kernel_args,
                    np.empty((5, y.size)), np.empty(Fb.shape[1]), np.empty(6))
                max_sub_used = max(max_sub_used, most)
            elif nblk:
                n_out, hist_n, most = _rk4_chunk(y, 0, nblk, dt, Fb, nf6, Minv, self.K, Bl, B2, *SP,
                                                 wl.J, wl.loss, wl.mass, wl.stiff, Rnl, Rs, conv, Kt, vhist, hist_n,
                                                 opts.output_every, step, out_y, out_a, 0, MAX_SUBSTEPS)
                max_sub_used = max(max_sub_used, most)
            if last:
                if step % opts.output_every == 0:
                    dy = np.zeros(ny)
                    # (nonlinear: the remainder of the last step is kept for this final sample)
                    _deriv(y, Fb[0].copy(), 0, nf6, Minv, self.K, Bl, B2, *SP, wl.J, wl.loss, wl.mass,
                           wl.stiff, Rnl, Rs, conv, Kt, vhist, hist_n, dt, dy, np.empty(6))
                    out_y[0, :12] = y[:12]
                    out_y[0, 12:] = y[12 + nr:]
                    out_a[0] = dy[6:12]
                    n_out = 1
            if n_out:
                steps_out = np.arange(step, step + max(nblk, 1))
                steps_out = steps_out[steps_out % opts.output_every == 0][:n_out]
                tt = t0 + dt * steps_out
                chunk = {"t": tt, "y": out_y[:n_out].copy(), "a": out_a[:n_out].copy()}
                if not np.all(np.isfinite(chunk["y"])):
                    raise TimeDomainError(
                        f"the run diverged near t = {tt[0]:.1f}-{tt[-1]:.1f} s (NaN/inf states): reduce dt_s "
                        f"(now {dt} s) or check the damping, mooring and well-opening inputs")
                n_done_out += n_out
                yield chunk
            if last:
                break
            step += nblk
        wall = time.perf_counter() - wall0
        info = {"steps": n_steps, "dt_s": dt, "duration_s": n_steps * dt, "wall_s": wall,
                "real_time_factor": (n_steps * dt / wall) if wall > 0 else float("inf"),
                "radiation": mode, "radiation_states": int(nr), "nonlinear": opts.nonlinear,
                "wells": opts.wells, "dynamic_wells": wl.info, "wave_components": waves.n if waves else 0,
                "viscous_linear_N_s_m": Bl.tolist(), "viscous_quadratic": B2[0].tolist(), "notes": notes,
                "outputs": n_done_out, "well_substeps_max": int(max_sub_used)}
        if max_sub_used >= MAX_SUBSTEPS:
            notes.append(f"the well orifice flow hit the sub-step cap ({MAX_SUBSTEPS}): the opening is nearly "
                         "closed; its columns are effectively locked to the hull")
        if nl is not None:
            info["nonlinear_fallbacks"] = int(getattr(nl, "fallback_count", 0))
        return info, waves, wl.names

    def _check_time_step(self, dt, Minv, Bl, Ar, Br, Cr, waves, wl):
        A = _linear_system(Minv, self.K, Bl, Ar, Br, Cr, self.model.free)
        lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
        if lam.size and np.max(lam.real) > 1e-9 * max(1.0, np.max(np.abs(lam))):
            raise TimeDomainError(
                f"the linearised twin is unstable (eigenvalue {lam[np.argmax(lam.real)]:.4g} 1/s): check the "
                "stiffness (negative GM?), mooring and the radiation fit")
        fast = float(np.max(np.abs(lam))) if lam.size else 0.0
        if wl.mass.size:
            fast = max(fast, float(np.max(np.sqrt(wl.stiff / wl.mass))))
        if fast * dt > 2.5:  # RK4 stability boundary ~2.8 on the imaginary and real axes, with margin
            raise TimeDomainError(
                f"dt_s = {dt} s is too large: the fastest mode of the twin has |lambda| = {fast:.3g} rad/s "
                f"(RK4 needs |lambda| dt < 2.5); use dt_s <= {2.5 / fast:.3g} s")
        if waves is not None and waves.n:
            wmax = float(waves.omega.max())
            if wmax * dt > math.pi / 5:
                raise TimeDomainError(
                    f"dt_s = {dt} s resolves the highest wave frequency {wmax:.2f} rad/s with fewer than 10 "
                    f"steps per period; use dt_s <= {math.pi / 5 / wmax:.3g} s or band-limit the waves")


# ----------------------------------------------------------------------------- convenience
def decay_test(twin: TimeDomainTwin, dof: str, initial: float, *, nonlinear: bool = False,
               wells: str = "static", dt_s: float = 0.1, duration_s: float | None = None,
               radiation: str = "state_space", viscous: bool = True, n_periods: float = 12.0):
    """Free decay in calm water from an initial displacement of one DOF (m or rad).

    Returns (SimulationResult, :class:`vtwin.signals.decay.DecayAnalysis`).  The run lasts ``n_periods``
    undamped natural periods unless ``duration_s`` is given.
    """
    from vtwin.signals.decay import analyse_decay
    from vtwin.dynamics.response import natural_frequency

    if dof not in ("heave", "roll", "pitch"):
        raise TimeDomainError(f"decay tests are for heave, roll or pitch, got {dof!r}")
    i = DOF_NAMES.index(dof)
    if not twin.model.free[i]:
        raise TimeDomainError(f"{dof} is held in this vessel file (loading.free_dofs): it cannot decay")
    if duration_s is None:
        wn = natural_frequency(twin.model, twin.ds, i)
        if not np.isfinite(wn):
            raise TimeDomainError(f"{dof} has no restoring: no free decay")
        duration_s = n_periods * 2 * math.pi / wn
    x0 = np.zeros(6)
    x0[i] = initial
    opts = SimulationOptions(duration_s=duration_s, dt_s=dt_s, nonlinear=nonlinear, wells=wells,
                             initial_displacement=tuple(x0), radiation=radiation, viscous=viscous)
    res = twin.simulate(None, opts)
    C = twin.K[i, i]
    inertia = twin.mass_matrices(radiation)[0][i, i]
    ana = analyse_decay(res.t, res.x[:, i], mean=0.0, inertia=inertia, stiffness=C)
    return res, ana
