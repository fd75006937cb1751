r"""Radiation memory of the Cummins equation: retardation kernels and their state-space fit.

The time-domain equation of motion of the twin is Cummins' equation

    (M + A_inf) x'' + mu(t) + C x = F(t),
    mu_i(t) = sum_j int_0^t K_ij(t - tau) v_j(tau) dtau,     v = x',

with the retardation (memory) kernel

    K_ij(t) = (2 / pi) int_0^inf B_ij(w) cos(w t) dw                     (1)

and its frequency response (the one-sided Fourier transform, i.e. the Laplace
transform on the imaginary axis s = i w)

    Khat_ij(w) = int_0^inf K_ij(t) e^{-i w t} dt = B_ij(w) + i w (A_ij(w) - A_inf_ij).   (2)

All matrices use the ``M_ij`` convention: force on DOF ``i`` due to the motion of
DOF ``j`` (the database, in capytaine's layout, is transposed on reading).

Sign of the imaginary part
--------------------------
Ogilvie's relations read B(w) = int K cos(w t) dt and A(w) = A_inf - (1/w) int K sin(w t) dt,
so int K e^{-i w t} dt = B - i int K sin = B + i w (A - A_inf).  Note that (2) uses the
e^{-i w t} kernel of the Laplace transform (s = i w), *not* the project's phasor convention
Re(X e^{-i w t}) (in which the radiation force transfer function is the complex conjugate).
This is checked numerically in ``tests/test_radiation.py``: the sine and cosine transforms of
the kernel computed with :func:`retardation_kernel` from B alone reproduce B and
w (A_inf - A) of an analytic system, and of the shipped databases (Kramers-Kronig).

Kernel from B (:func:`retardation_kernel`)
------------------------------------------
B is known only on the database grid (e.g. 0.1 .. 2.0 rad/s).  It is interpolated with a
shape-preserving cubic (:class:`scipy.interpolate.PchipInterpolator`) and extended

* to w = 0 as ``B(w0) (w / w0)^2`` (``low="quadratic"``, default) or linearly
  (``low="linear"``): a rational Khat with Khat(0) = 0 has an even real part, B ~ w^2, so the
  quadratic choice is the one consistent with the state-space fit; the contribution of
  0 .. w0 is tiny for both (B(w0) is 1e-9 .. 4e-2 of the peak in the shipped databases);
* above the maximum frequency as ``B(w_max) (w_max / w)^3`` up to 50 w_max
  (``tail="cubic"``, default; the part beyond 50 w_max, 0.04 % of the tail's contribution to
  K(0), is dropped) or truncated to 0 (``tail="none"``, which makes K ring at w_max).

The integral (1) is evaluated on a fine grid (uniform, w_max/500, up to w_max, then 300
geometric steps) with Filon's rule for the piecewise-linear interpolant of B: each segment is
integrated against cos(w t) exactly, so the result is accurate for any t, however many
oscillations of cos(w t) a segment holds (4x finer grids change K by < 1e-4 of its peak).

State-space fit (:func:`fit_radiation`)
---------------------------------------
For each significant DOF pair (i <= j) the data (2), symmetrised ((X_ij + X_ji) / 2: reciprocity;
the difference is BEM noise), is fitted on the database grid (Perez & Fossen 2009) by

    Khat(s) ~ P(s) / Q(s) + s delta,   deg Q = n, deg P = n - 1 (relative degree 1: K(0) finite),
    P(0) = 0  (int_0^inf K dt = B(0) = 0),

the rational part being the memory model and ``delta`` a correction of A_inf (below), with
frequencies scaled by a reference frequency (that of the peak |Khat|) and Khat by its peak:

1. initial poles: linear least squares of P(s_k) - Khat_k Q(s_k) = 0 (Levy), iterated with the
   Sanathanan-Koerner weights 1 / |Q_prev(s_k)|; unstable poles are reflected into the left
   half plane (Re p -> -|Re p|) and the poles grouped into factors s^2 + 2 zeta w_n s + w_n^2
   (plus s + g when n is odd); a second start is the previous order's poles plus one pole at
   the frequency of its largest residual;
2. refinement by :func:`scipy.optimize.least_squares` of log w_n, log zeta, log g within
   bounds (w_n in [w_min / 20, 3 w_max], zeta in [0.05, 3]): every candidate is stable, no pole
   is faster than 3 w_max (a mild time step limit for the integrator) and no resonance is
   narrower than a database grid resolves (a pole allowed to be sharper places a spurious peak
   just outside the grid);
3. at each evaluation the numerators (partial fractions (c1 s + c0) / (s^2 + a s + b),
   r / (s + g)) and delta are solved for by linear least squares (variable projection) with
   the equality constraints P(0) = 0 and, for diagonal pairs, the sign of B near w = 0:
   B_fit = -k2 w^2 + k4 w^4 - ... (k_n the Taylor coefficients of Khat_fit at 0); when the free
   solution has B_fit < 0 at low frequency, k2 = 0 is imposed, then k4 = 0 (an active set).
   Off-diagonal pairs inherit the zeros of their diagonal pairs (|B_ij| <= sqrt(B_ii B_jj)).

Rows of the least-squares problem: real and imaginary parts on the grid, the real parts
weighted by sqrt(1.05 / (b / b_max + 0.05)) with b the damping scale (|B_ii|, or
sqrt(|B_ii B_jj|)), so that the small low-frequency damping keeps its sign; and soft rows for
Re Khat_fit beyond the grid, the extensions of :func:`retardation_kernel` (B(w0) (w/w0)^2 at
0.2 .. 0.8 w0, B(w_max) (w_max/w)^3 at 1.02 .. 4 w_max, weight ramped up from 0 at w_max to
full at 1.2 w_max).  Without these the data say nothing about B above w_max, and a fit that
meets ``tol`` on the grid can have a kernel off by 20-50 % at small t and be non-passive just
above the grid.  They are a prior, dropped when the data contradict it: at each order the
Levy/Sanathanan-Koerner poles are also solved without them, and after the search the chosen
order is refitted without them; if either is 10 times more accurate than the fit with them
(data with a resolved tail of their own, e.g. an analytic system) the order search is
repeated without the prior and its result used.  For a diagonal pair that no order fits
within ``tol`` with the prior, the search without it is tried too.

A_inf correction: the imaginary part of (2) on a truncated grid contains, besides the
response of the damping on the grid, the term -(2/pi) w int_{w_max}^inf B(v)/v^2 dv of the
damping above it (and any error of the BEM A_inf), a term ~ i w that a relative-degree-1
model can only follow with a fast pole of huge residue.  ``delta`` takes it up (0.4-6 % of
A_inf for the shipped databases); ``RadiationModel.a_inf`` is A_inf + delta, so that the model
reproduces A(w) and B(w) on the grid.  ``estimate_a_inf=False`` disables it.

Order selection: n = 2, 3, ... up to ``max_order``; the first n with normalised error
``||Khat_fit - Khat|| / ||Khat||`` (2-norm over the database grid, delta included) below ``tol``
and (diagonal pairs) Re Khat_fit >= -1e-3 max on the passivity grid is taken; else the first
below ``tol``; else the most accurate (off-diagonal: a warning; diagonal:
:class:`RadiationFitError` unless ``allow_inaccurate``).

Realisation: each second-order factor becomes the 2x2 block
A = [[0, w_n], [-w_n, -2 zeta w_n]], B = [0, 1]^T, C = [c0 / w_n, c1] (a companion form scaled so
that both states have the same magnitude: the block's norm is ~w_n, its conditioning
independent of the order), a first-order factor the 1x1 block (-g, 1, r).  ``Ar`` is block
diagonal; a diagonal pair (i, i) has one copy of its blocks (input v_i, output mu_i), an
off-diagonal pair two (v_j -> mu_i and v_i -> mu_j), since K_ij = K_ji.

Checks: every eigenvalue of ``Ar`` has a negative real part (else :class:`RadiationFitError`,
also when a :class:`RadiationModel` is built by hand); passivity: on 400 frequencies on
(0, 2 w_max] the symmetric part of Re Khat_fit over the free DOFs has no eigenvalue below
-1e-3 times its largest (else a warning in ``RadiationModel.warnings`` and the log, an error
when ``strict``).  That matrix mixes units (kg/s, kg m^2/s), so its eigenvalues are dominated
by the rotations; :meth:`RadiationModel.passivity` with ``scaled=True`` gives the
unit-independent measure (D^-1/2 R D^-1/2, D the peak diagonal values: the same signs of
eigenvalues), reported by :meth:`RadiationModel.report` for information: the pairwise fits
reach -1.4e-2 (wtiv) and -2.4e-3 (dual_draft) on it, just above w_max and at low frequencies
where the damping matrix of the data is nearly singular (surge-pitch, sway-roll); the brief's
measure is -2e-4 and -4e-6.

:class:`ConvolutionRadiation` is the reference: the tabulated kernel convolved with the
velocity history by the trapezoidal rule.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import least_squares

from vtwin import DOF_NAMES
from vtwin.base.errors import HydroDatabaseError, RadiationFitError
from vtwin.base.jsonsafe import json_safe

LOG = logging.getLogger(__name__)

_DB_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")

PASSIVITY_TOL = 1e-3
"""Passivity threshold: lowest allowed eigenvalue of Re Khat_fit (symmetric part), relative to its largest."""

A_INF_WARN = 0.1
"""Warn when a fitted A_inf correction exceeds this fraction of sqrt(A_inf_ii A_inf_jj)."""


# ----------------------------------------------------------------------------- database
def radiation_data(ds, *, symmetrise: bool = True):
    """Frequencies and radiation matrices of a database in the M_ij convention.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydrodynamic database (:mod:`vtwin.hydro.hydrodb` layout).
    symmetrise : bool
        Return (X + X^T) / 2 for A(w) and B(w) (reciprocity; the asymmetry is BEM noise).
        ``A_inf`` is returned as stored (transposed only).

    Returns
    -------
    omega : (n_omega,) rad/s
    A, B : (n_omega, 6, 6) added mass (kg, kg m, kg m^2) and damping (kg/s, ...), M_ij
    A_inf : (6, 6) infinite-frequency added mass, M_ij

    Raises
    ------
    HydroDatabaseError
        A variable or coordinate is missing.
    RadiationFitError
        A value is NaN or infinite.
    """
    for v in ("added_mass", "radiation_damping", "added_mass_inf"):
        if v not in ds:
            raise HydroDatabaseError(f"database has no {v!r}: cannot build the radiation memory; "
                                     "rebuild it (vtwin hydro)")
    for dim in ("radiating_dof", "influenced_dof"):
        if tuple(str(d) for d in ds[dim].values) != _DB_DOFS:
            raise HydroDatabaseError(f"database coordinate {dim} must be {list(_DB_DOFS)}")
    omega = np.asarray(ds["omega"].values, dtype=float)
    A = np.asarray(ds["added_mass"].transpose("omega", "radiating_dof", "influenced_dof").values,
                   dtype=float).transpose(0, 2, 1)
    B = np.asarray(ds["radiation_damping"].transpose("omega", "radiating_dof", "influenced_dof").values,
                   dtype=float).transpose(0, 2, 1)
    A_inf = np.asarray(ds["added_mass_inf"].transpose("radiating_dof", "influenced_dof").values, dtype=float).T
    for name, x in (("omega", omega), ("radiation_damping", B), ("added_mass", A), ("added_mass_inf", A_inf)):
        bad = ~np.isfinite(x)
        if bad.any():
            where = ""
            if x.ndim == 3:
                k, i, j = np.argwhere(bad)[0]
                where = f" (first at omega = {omega[k]:.4g} rad/s, force {DOF_NAMES[i]}, motion {DOF_NAMES[j]})"
            raise RadiationFitError(f"database {name} has {int(bad.sum())} NaN/infinite values{where}: "
                                    "cannot fit the radiation memory; rebuild or repair the database")
    if omega.size < 4 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise RadiationFitError("database omega must be positive, strictly increasing and have at least 4 "
                                "frequencies to fit the radiation memory")
    if symmetrise:
        A = 0.5 * (A + A.transpose(0, 2, 1))
        B = 0.5 * (B + B.transpose(0, 2, 1))
    return omega, A, B, A_inf


def _free_mask(free) -> np.ndarray:
    if free is None:
        return np.ones(6, dtype=bool)
    f = np.asarray(free)
    if f.shape != (6,) or f.dtype != bool:
        raise RadiationFitError(f"free must be a (6,) bool mask (surge .. yaw), got shape {f.shape} "
                                f"dtype {f.dtype}")
    return f.copy()


# ----------------------------------------------------------------------------- kernel from B
def _filon_weights(nodes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """W (n_t, n_nodes) with W @ f = int f(w) cos(w t) dw for f piecewise linear on ``nodes``.

    Segment [w_k, w_k + h]: int phi cos = h Re(e^{i w_k t} g(h t)) for the falling hat and
    h Re(e^{i w_{k+1} t} conj g(h t)) for the rising one, g(x) = (1 + i x - e^{i x}) / x^2.
    """
    h = np.diff(nodes)
    x = t[:, None] * h[None, :]
    small = np.abs(x) < 0.05
    xs = np.where(small, 1.0, x)
    g = (1.0 + 1j * xs - np.exp(1j * xs)) / xs ** 2
    ix = 1j * x
    g_series = 0.5 + ix / 6 + ix ** 2 / 24 + ix ** 3 / 120 + ix ** 4 / 720
    g = np.where(small, g_series, g)
    left = h * np.real(np.exp(1j * t[:, None] * nodes[None, :-1]) * g)
    right = h * np.real(np.exp(1j * t[:, None] * nodes[None, 1:]) * np.conj(g))
    W = np.zeros((t.size, nodes.size))
    W[:, :-1] += left
    W[:, 1:] += right
    return W


def _fine_grid(omega: np.ndarray, tail: str, n_fine: int = 500, tail_factor: float = 50.0,
               n_tail: int = 300) -> np.ndarray:
    wmax = float(omega[-1])
    base = np.linspace(0.0, wmax, n_fine + 1)
    base = np.union1d(base, omega)  # keep the database nodes (kinks of the extensions)
    if tail == "none":
        return base
    return np.concatenate([base, np.geomspace(wmax, tail_factor * wmax, n_tail + 1)[1:]])


def _extended_b(omega, B2, w, *, low: str, tail: str) -> np.ndarray:
    """B (n_omega, m) on the database grid -> (len(w), m) with the stated extensions."""
    w0, wmax = omega[0], omega[-1]
    out = np.empty((w.size, B2.shape[1]))
    mid = (w >= w0) & (w <= wmax)
    out[mid] = PchipInterpolator(omega, B2, axis=0)(w[mid])
    lo = w < w0
    if low == "quadratic":
        out[lo] = B2[0] * (w[lo, None] / w0) ** 2
    elif low == "linear":
        out[lo] = B2[0] * (w[lo, None] / w0)
    else:
        raise ValueError(f"low must be 'quadratic' or 'linear', got {low!r}")
    hi = w > wmax
    if tail == "cubic":
        out[hi] = B2[-1] * (wmax / w[hi, None]) ** 3
    elif tail == "none":
        out[hi] = 0.0
    else:
        raise ValueError(f"tail must be 'cubic' or 'none', got {tail!r}")
    return out


def damping_on_fine_grid(omega, B, *, low: str = "quadratic", tail: str = "cubic"):
    """(w, B(w)): damping of one entry (n_omega,) on the fine grid of :func:`retardation_kernel`, with its
    extensions (``low`` below the grid, ``tail`` above it): the B(w) that the kernel, and the
    Kramers-Kronig check of :mod:`vtwin.hydro.hydrocheck`, integrate."""
    omega = np.asarray(omega, dtype=float)
    w = _fine_grid(omega, tail)
    return w, _extended_b(omega, np.asarray(B, dtype=float).reshape(omega.size, 1), w, low=low, tail=tail)[:, 0]


def retardation_kernel(omega, B, t, *, low: str = "quadratic", tail: str = "cubic") -> np.ndarray:
    """Retardation kernel K(t) = (2/pi) int_0^inf B(w) cos(w t) dw from damping on a frequency grid.

    Parameters
    ----------
    omega : (n_omega,) array, rad/s
        Positive, increasing frequencies where B is known.
    B : (n_omega, ...) array
        Radiation damping (kg/s, kg m/s, kg m^2/s ...); any trailing shape (e.g. 6 x 6).
    t : (n_t,) array, s
        Times (>= 0).
    low : {"quadratic", "linear"}
        Extension of B from omega[0] down to B(0) = 0: as w^2 (default) or linearly.
    tail : {"cubic", "none"}
        Above omega[-1]: B(w_max) (w_max / w)^3 up to 50 w_max (default), or truncation.

    Returns
    -------
    (n_t, ...) array
        K(t) in N/(m/s)/s, ... (the units of B per second).

    Raises
    ------
    RadiationFitError
        B or omega contains NaN/inf.
    """
    omega = np.asarray(omega, dtype=float)
    B = np.asarray(B, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if B.shape[0] != omega.size:
        raise ValueError(f"B has {B.shape[0]} frequencies, omega {omega.size}")
    if not (np.all(np.isfinite(B)) and np.all(np.isfinite(omega))):
        raise RadiationFitError("radiation damping contains NaN/infinite values: cannot compute the "
                                "retardation kernel; repair the database")
    if omega.size < 2 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise ValueError("omega must be positive and strictly increasing")
    trail = B.shape[1:]
    B2 = B.reshape(omega.size, -1)
    w = _fine_grid(omega, tail)
    Bf = _extended_b(omega, B2, w, low=low, tail=tail)
    K = np.empty((t.size, B2.shape[1]))
    chunk = max(1, 2_000_000 // w.size)
    for k in range(0, t.size, chunk):
        K[k:k + chunk] = _filon_weights(w, t[k:k + chunk]) @ Bf
    return (2.0 / np.pi) * K.reshape((t.size,) + trail)


# ----------------------------------------------------------------------------- rational fit
@dataclass
class _Fit:
    """One pair's rational fit in physical units (plus the A_inf correction ``delta``)."""

    quad: np.ndarray  # (nq, 4): a, b, c0, c1 of (c1 s + c0) / (s^2 + a s + b)
    lin: np.ndarray  # (nl, 2): g, r of r / (s + g)
    order: int
    error: float
    delta: float = 0.0  # A_inf correction (kg, ...): data ~ rational(s) + s delta
    zeros: tuple = ()  # Taylor orders (2, 4) of Khat_fit at s = 0 forced to zero
    prior: bool = True  # made with the soft rows beyond the database grid
    theta: np.ndarray = None  # scaled pole parameters (for refits)
    has_lin: bool = False

    def response(self, s: np.ndarray) -> np.ndarray:
        """The rational part at complex frequencies s (rad/s)."""
        s = np.asarray(s)[:, None]
        h = np.zeros(s.shape[0], dtype=complex)
        if len(self.quad):
            a, b, c0, c1 = self.quad.T
            h = h + np.sum((c1 * s + c0) / (s * s + a * s + b), axis=1)
        if len(self.lin):
            g, r = self.lin.T
            h = h + np.sum(r / (s + g), axis=1)
        return h


def _sk_poles(s, H, n, n_iter=20):
    """Levy least squares with Sanathanan-Koerner reweighting; poles of the order-n fit."""
    wgt = np.ones(s.size)
    q = None
    for _ in range(n_iter):
        cols = [s ** m for m in range(1, n)] + [-H * s ** m for m in range(n)]
        M = np.column_stack(cols) * wgt[:, None]
        rhs = H * s ** n * wgt
        Mr = np.vstack([M.real, M.imag])
        rr = np.concatenate([rhs.real, rhs.imag])
        scale = np.linalg.norm(Mr, axis=0)
        scale[scale == 0] = 1.0
        x = np.linalg.lstsq(Mr / scale, rr, rcond=None)[0] / scale
        q_new = np.concatenate([x[n - 1:], [1.0]])  # q_0 .. q_{n-1}, 1
        wgt = 1.0 / np.maximum(np.abs(np.polyval(q_new[::-1], s)), 1e-12)
        done = q is not None and np.max(np.abs(q_new - q)) < 1e-8 * max(1.0, np.max(np.abs(q_new)))
        q = q_new
        if done:
            break
    return np.roots(q[::-1])


def _poles_to_theta(poles):
    """Stable factors from poles, unstable ones reflected into the left half plane.

    theta = [log w_n, log zeta] per factor s^2 + 2 zeta w_n s + w_n^2 (complex pairs, then real
    poles two by two), plus [log g] for a remaining real pole (factor s + g).
    """
    p = np.asarray(poles, dtype=complex)
    p = np.where(p.real > 0, -p.real + 1j * p.imag, p)
    mag = np.maximum(np.abs(p), 1e-6)
    p = np.where(p.real > -1e-4 * mag, -1e-4 * mag + 1j * p.imag, p)
    cplx = sorted([z for z in p if z.imag > 1e-9 * abs(z)], key=abs)
    real = sorted(z.real for z in p if abs(z.imag) <= 1e-9 * abs(z))
    theta = []
    for z in cplx:
        theta += [np.log(abs(z)), np.log(-z.real / abs(z))]
    while len(real) >= 2:
        p1, p2 = real.pop(0), real.pop(0)
        wn = np.sqrt(p1 * p2)
        theta += [np.log(wn), np.log(-(p1 + p2) / (2 * wn))]
    has_lin = bool(real)
    if has_lin:
        theta.append(np.log(-real[0]))
    return np.array(theta), has_lin


class _PairProblem:
    """Fit of one pair's Khat on the database grid, in scaled frequency s / w_ref and Khat / max|Khat|.

    Unknowns: the pole factors (nonlinear: log w_n in [w_min / 20, 3 w_max], log zeta in
    [0.05, 3], so every candidate is stable and no resonance is narrower than the grid can
    resolve), the partial-fraction numerators (linear, with P(0) = 0 and the low-frequency
    sign condition) and the A_inf correction delta (linear, basis function s).  Variable
    projection: the linear unknowns are solved for at each evaluation.

    Rows of the least-squares problem: real and imaginary parts on the database grid (the real
    parts weighted up where the damping scale ``b_profile`` is small, so that the sign of B is
    kept at the low frequencies), and soft rows for Re Khat_fit beyond the grid: the extensions
    of :func:`retardation_kernel` (B(w0) (w/w0)^2 below, B(w_max) (w_max/w)^3 above).
    """

    ZETA = (0.05, 3.0)
    POLE_FACTOR = 3.0  # highest natural frequency of a pole / w_max
    EXT_FACTOR = 4.0  # tail rows up to EXT_FACTOR * w_max
    EXT_WEIGHT = 1.0
    TAIL_RAMP = 5.0  # tail-row weight grows as min(1, TAIL_RAMP (w / w_max - 1))
    LOW_EPS = 0.05  # real-part weight^2 = (1 + eps) / (profile / max + eps)

    def __init__(self, omega, H, *, direct: bool, b_profile, zeros_required=(), sign_check: bool):
        self.h_scale = float(np.max(np.abs(H)))
        self.w_ref = float(omega[np.argmax(np.abs(H))])
        s = 1j * omega / self.w_ref
        self.s, self.n = s, omega.size
        self.H = H / self.h_scale
        self.hn = float(np.linalg.norm(self.H))
        self.direct = direct
        wmax, w0 = omega[-1] / self.w_ref, omega[0] / self.w_ref
        self.w_lo, self.w_hi = w0 / 20.0, self.POLE_FACTOR * wmax
        prof = np.asarray(b_profile, dtype=float)
        prof = prof / max(float(prof.max()), 1e-300)
        wr = np.sqrt((1 + self.LOW_EPS) / (prof + self.LOW_EPS))
        w_t = np.geomspace(1.02 * wmax, self.EXT_FACTOR * wmax, 16)
        w_l = w0 * np.array([0.2, 0.4, 0.6, 0.8])
        self.s_e = 1j * np.concatenate([w_l, w_t])
        b_e = np.concatenate([self.H[0].real * (w_l / w0) ** 2, self.H[-1].real * (wmax / w_t) ** 3])
        ramp = np.minimum(1.0, self.TAIL_RAMP * (w_t / wmax - 1.0))  # let the fit turn smoothly past w_max
        lam = np.concatenate([np.full(w_l.size, wr[0]), self.EXT_WEIGHT * np.sqrt(self.n / 16) * ramp])
        self.s_all = np.concatenate([s, self.s_e])
        # row weights and targets of the real-stacked problem: [Re grid, Im grid, Re ext]
        self._row_w = np.concatenate([wr, np.ones(self.n), lam]) / self.hn
        self.target = np.concatenate([self.H.real, self.H.imag, b_e])
        self.set_prior(True)
        self.zeros_required = tuple(zeros_required)
        self.sign_check = sign_check

    def set_prior(self, on: bool):
        """Use (or not) the soft rows beyond the database grid."""
        self.prior = bool(on)
        self.row_w = self._row_w.copy()
        if not on:
            self.row_w[2 * self.n:] = 0.0

    # ------------------------------------------------------------------ model pieces
    def bounds(self, nq, has_lin):
        lo = np.tile([np.log(self.w_lo), np.log(self.ZETA[0])], nq)
        hi = np.tile([np.log(self.w_hi), np.log(self.ZETA[1])], nq)
        if has_lin:
            lo, hi = np.append(lo, np.log(self.w_lo)), np.append(hi, np.log(self.w_hi))
        return lo, hi

    @staticmethod
    def factors(theta, has_lin):
        nq = (theta.size - has_lin) // 2
        wn = np.exp(theta[0:2 * nq:2])
        zeta = np.exp(theta[1:2 * nq:2])
        gam = np.exp(theta[-1]) if has_lin else None
        return 2 * zeta * wn, wn ** 2, gam

    @classmethod
    def basis(cls, theta, has_lin, s):
        """Columns 1/D, s/D per quadratic factor (and 1/(s+g)) at the points s."""
        a, b, gam = cls.factors(theta, has_lin)
        nq = a.size
        D = s[:, None] ** 2 + a * s[:, None] + b
        cols = np.empty((s.size, 2 * nq + has_lin), dtype=complex)
        cols[:, 0:2 * nq:2] = 1.0 / D
        cols[:, 1:2 * nq:2] = s[:, None] / D
        if has_lin:
            cols[:, -1] = 1.0 / (s + gam)
        return cols

    @classmethod
    def taylor(cls, theta, has_lin, n_max=4):
        """T (n_max + 1, n_coef): Taylor coefficients of the rational part at s = 0 are T @ c."""
        a, b, gam = cls.factors(theta, has_lin)
        nq = a.size
        T = np.zeros((n_max + 1, 2 * nq + has_lin))
        for q in range(nq):  # 1 / (1 + al s + be s^2) = sum e_m s^m
            al, be = a[q] / b[q], 1.0 / b[q]
            e = np.zeros(n_max + 1)
            e[0] = 1.0
            e[1] = -al
            for m in range(2, n_max + 1):
                e[m] = -al * e[m - 1] - be * e[m - 2]
            T[:, 2 * q] = e / b[q]
            T[1:, 2 * q + 1] = e[:-1] / b[q]
        if has_lin:
            T[:, -1] = (-1.0) ** np.arange(n_max + 1) / gam ** np.arange(1, n_max + 2)
        return T

    # ------------------------------------------------------------------ linear part
    def _lsq(self, Mfull, G):
        """min ||row_w (M x - target)|| with G c = 0 (x = [c, delta])."""
        nc = G.shape[1]
        N0 = np.linalg.svd(G)[2][G.shape[0]:].T  # null space of G (full row rank)
        if self.direct:
            N = np.zeros((nc + 1, N0.shape[1] + 1))
            N[:nc, :-1] = N0
            N[-1, -1] = 1.0
        else:
            N = N0
        M = (Mfull @ N) * self.row_w[:, None]
        scale = np.sqrt(np.einsum("ij,ij->j", M, M))
        scale[scale == 0] = 1.0
        y = np.linalg.lstsq(M / scale, self.target * self.row_w, rcond=None)[0] / scale
        x = N @ y
        return x

    def solve(self, theta, has_lin):
        """Numerators c, delta and the imposed Taylor zeros for the poles theta.

        Constraints: P(0) = 0 (T[0] c = 0); the Taylor orders in ``zeros_required``; and, with
        ``sign_check`` (diagonal pairs), B_fit = -k2 w^2 + k4 w^4 - ... >= 0 near w = 0 by an
        active set: k2 = 0 is imposed when the free fit has k2 > 0, then k4 = 0 if k4 < 0.
        """
        Phi = self.basis(theta, has_lin, self.s_all)
        n, nc = self.n, Phi.shape[1]
        Mfull = np.vstack([Phi[:n].real, Phi[:n].imag, Phi[n:].real])
        if self.direct:
            col = np.concatenate([np.zeros(n), np.abs(self.s), np.zeros(self.s_e.size)])  # Im(s) delta
            Mfull = np.column_stack([Mfull, col])
        T = self.taylor(theta, has_lin)
        zeros = [m for m in self.zeros_required if m < nc]
        while True:
            rows = ([0] + zeros)[:nc - 1]
            x = self._lsq(Mfull, T[rows])
            c = x[:nc]
            if not self.sign_check or len(rows) >= nc - 1:
                break
            if 2 not in zeros and T[2] @ c > 0:
                zeros = sorted(set(zeros) | {2})
            elif 2 in zeros and 4 not in zeros and T[4] @ c < 0:
                zeros = sorted(set(zeros) | {4})
            else:
                break
        delta = float(x[-1]) if self.direct else 0.0
        return c, delta, tuple(m for m in zeros if m in rows), Mfull @ x

    # ------------------------------------------------------------------ nonlinear part
    def rational(self, theta, has_lin, c, s=None):
        return self.basis(theta, has_lin, self.s if s is None else s) @ c

    def error(self, theta, has_lin, c, delta):
        """Normalised error ||Khat_fit - Khat|| / ||Khat|| on the database grid."""
        r = self.rational(theta, has_lin, c) + self.s * delta - self.H
        return float(np.linalg.norm(r) / self.hn)

    def refine(self, theta0, has_lin):
        """Variable-projection refinement of the poles from theta0 -> (theta, c, delta, zeros)."""
        nq = (theta0.size - has_lin) // 2
        lo, hi = self.bounds(nq, has_lin)
        theta0 = np.clip(theta0, lo + 1e-6, hi - 1e-6)

        def fun(th):
            return (self.solve(th, has_lin)[3] - self.target) * self.row_w

        try:
            theta = least_squares(fun, theta0, bounds=(lo, hi), method="trf", max_nfev=25 * theta0.size,
                                  xtol=1e-7, ftol=1e-9).x
        except (ValueError, np.linalg.LinAlgError):
            theta = theta0
        return (theta,) + self.solve(theta, has_lin)[:3]

    def physical(self, theta, has_lin, c, delta, zeros, order, error) -> _Fit:
        wr, hs = self.w_ref, self.h_scale
        a, b, gam = self.factors(theta, has_lin)
        nq = a.size
        quad = np.column_stack([a * wr, b * wr ** 2, c[0:2 * nq:2] * hs * wr ** 2, c[1:2 * nq:2] * hs * wr])
        lin = np.array([[gam * wr, c[-1] * hs * wr]]) if has_lin else np.zeros((0, 2))
        return _Fit(quad=quad.reshape(-1, 4), lin=lin, order=order, error=error, delta=float(delta * hs / wr),
                    zeros=zeros)


def _check_grid(omega):
    """The passivity check grid: 400 frequencies on (0, 2 w_max]."""
    return np.linspace(0.0, 2.0 * float(omega[-1]), 401)[1:]


def _search(prob: _PairProblem, *, max_order, tol, s_check):
    """Order search n = 2 .. max_order -> (accepted fit or None, most accurate fit, contradicted).

    With the prior on, each order also probes the Sanathanan-Koerner poles without it (one
    linear solve): ``contradicted`` (and an early return) when that is 10 times more accurate
    than the refined fit with the prior.
    """
    accurate = best = prev = None
    for n in range(2, max(2, max_order) + 1):
        cands = []
        try:
            cands.append(_poles_to_theta(_sk_poles(prob.s, prob.H, n)))
        except (np.linalg.LinAlgError, ValueError):
            pass
        probe = None
        if prob.prior and cands:
            prob.set_prior(False)
            th0, hl0 = cands[0]
            lo, hi = prob.bounds((th0.size - hl0) // 2, hl0)
            th0 = np.clip(th0, lo, hi)
            c0, d0, _, _ = prob.solve(th0, hl0)
            probe = prob.error(th0, hl0, c0, d0)
            prob.set_prior(True)
        if prev is not None:  # the previous poles plus one near the largest residual
            th, hl, c, delta = prev
            r = prob.rational(th, hl, c) + prob.s * delta - prob.H
            wk = float(np.abs(prob.s[np.argmax(np.abs(r))]))
            if hl:  # the real pole and a new one make a quadratic factor
                g = np.exp(th[-1])
                wn = np.sqrt(g * wk)
                cands.append((np.concatenate([th[:-1], [np.log(wn), np.log((g + wk) / (2 * wn))]]), False))
            else:
                cands.append((np.append(th, np.log(wk)), True))
        results = []
        for th0, hl in cands:
            th, c, delta, zeros = prob.refine(th0, hl)
            results.append((prob.error(th, hl, c, delta), th, hl, c, delta, zeros))
        if not results:
            continue
        err, th, hl, c, delta, zeros = min(results, key=lambda r: r[0])
        prev = (th, hl, c, delta)
        if probe is not None and probe < 0.1 * err:
            return None, None, True
        ok = True
        if s_check is not None:
            re = prob.rational(th, hl, c, s_check).real
            ok = bool(re.min() >= -PASSIVITY_TOL * max(re.max(), 1e-300))
        fit = prob.physical(th, hl, c, delta, zeros, n, err)
        fit.theta, fit.has_lin = th, hl
        if err < tol and ok:
            return fit, fit, False
        if err < tol and accurate is None:
            accurate = fit
        if best is None or err < best.error:
            best = fit
    return accurate, best, False


def _fit_pair(prob: _PairProblem, *, max_order, tol, w_check=None, fallback: bool = True):
    """The pair's fit (see the module docstring, "Order selection").

    With the soft rows beyond the grid first (each order probed without them, see
    :func:`_search`).  Then the chosen order refitted without them from the same poles; if
    that is 10 times more accurate, the data determine the
    extrapolation themselves and the order search is repeated without the prior; that search
    is also made when no order met ``tol`` with the prior (and ``fallback``: diagonal pairs,
    whose failure is an error), and its fit taken if it meets ``tol`` (or, failing that too, is
    10 times more accurate).
    """
    s_check = None if w_check is None else 1j * w_check / prob.w_ref
    prob.set_prior(True)
    accepted, best, contradicted = _search(prob, max_order=max_order, tol=tol, s_check=s_check)
    prob.set_prior(False)
    if contradicted:
        accepted0, best0, _ = _search(prob, max_order=max_order, tol=tol, s_check=s_check)
        best0.prior = False
        return accepted0 or best0
    fit = accepted or best
    th, c, delta, _ = prob.refine(fit.theta, fit.has_lin)
    if (accepted is None and fallback) or prob.error(th, fit.has_lin, c, delta) < 0.1 * fit.error:
        accepted0, best0, _ = _search(prob, max_order=max_order, tol=tol, s_check=s_check)
        if accepted0 is not None:
            accepted0.prior = False
            return accepted0
        if accepted is None and best0.error < 0.1 * best.error:
            best0.prior = False
            return best0
    return fit


# ----------------------------------------------------------------------------- realisation helpers
def _block_arrays(fit: _Fit):
    """Blocks (A_b, B_b, C_b) of one copy of a pair's realisation."""
    blocks = []
    for a, b, c0, c1 in fit.quad:
        w0 = np.sqrt(b)
        blocks.append((np.array([[0.0, w0], [-w0, -a]]), np.array([0.0, 1.0]), np.array([c0 / w0, c1])))
    for g, r in fit.lin:
        blocks.append((np.array([[-g]]), np.array([1.0]), np.array([r])))
    return blocks


def _expm2_blocks(A, t):
    """expm(A t) for a stack of 2x2 blocks A (nb, 2, 2) and times t (n_t,) -> (n_t, nb, 2, 2)."""
    tau = 0.5 * (A[:, 0, 0] + A[:, 1, 1])
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    d = np.sqrt((tau ** 2 - det).astype(complex))
    tt = t[:, None]
    z = d * tt
    e1 = np.exp((tau + d) * tt)
    e2 = np.exp((tau - d) * tt)
    ch = 0.5 * (e1 + e2)
    small = np.abs(z) < 1e-3
    dsafe = np.where(np.abs(d) > 0, d, 1.0)
    sh = np.where(small, np.exp(tau * tt) * tt * (1 + z ** 2 / 6 + z ** 4 / 120), 0.5 * (e1 - e2) / dsafe)
    ch, sh = ch.real, sh.real
    N = A - tau[:, None, None] * np.eye(2)
    return ch[..., None, None] * np.eye(2) + sh[..., None, None] * N


# ----------------------------------------------------------------------------- model
@dataclass(frozen=True)
class RadiationModel:
    """State-space radiation memory: mu = Cr @ xr, xr' = Ar @ xr + Br @ v.

    Attributes
    ----------
    Ar : (n, n) block diagonal (blocks of ``block_sizes``), 1/s
    Br : (n, 6) input matrix from the 6 DOF velocities (m/s, rad/s)
    Cr : (6, n) output matrix to the memory forces (N, N m)
    block_sizes : tuple of int, sizes (1 or 2) of the diagonal blocks of ``Ar``, in order
    pairs : list of dict
        ``dof_i``, ``dof_j`` (names of :data:`vtwin.DOF_NAMES`), ``order``, ``fit_error``
        (normalised, on the database grid), ``stable``, ``passive``, ``states``
        (list of ``[start, stop)`` state ranges: one per copy).
        ``a_inf_correction`` (kg, kg m, kg m^2: the fitted delta added to A_inf_ij).
    a_inf : (6, 6) infinite-frequency added mass to use with this memory model,
        M_ij convention (force i, motion j): the database's plus the fitted corrections, so that
        a_inf + Im Khat_fit / w reproduces A(w) on the database grid
    omega : (n_omega,) the database frequencies the fit was made on, rad/s
    free : (6,) bool, the DOFs the model acts on
    tol, max_order : the fit settings
    warnings : list of str (non-passivity, inaccurate off-diagonal fits, skipped DOFs)
    a_inf_database : (6, 6) the database's A_inf (M_ij), for reference
    """

    Ar: np.ndarray
    Br: np.ndarray
    Cr: np.ndarray
    block_sizes: tuple
    pairs: list
    a_inf: np.ndarray
    omega: np.ndarray
    free: np.ndarray
    tol: float = 0.02
    max_order: int = 10
    warnings: list = field(default_factory=list)
    a_inf_database: np.ndarray = None

    def __post_init__(self):
        n = self.Ar.shape[0]
        if self.Ar.shape != (n, n) or self.Br.shape != (n, 6) or self.Cr.shape != (6, n):
            raise RadiationFitError(f"inconsistent realisation shapes Ar {self.Ar.shape}, Br {self.Br.shape}, "
                                    f"Cr {self.Cr.shape}: expected (n, n), (n, 6), (6, n)")
        if sum(self.block_sizes) != n:
            raise RadiationFitError(f"block_sizes {self.block_sizes} do not add up to the {n} states")
        for p in self.pairs:
            for lo, hi in p["states"]:
                ev = np.linalg.eigvals(self.Ar[lo:hi, lo:hi]) if hi > lo else np.zeros(0)
                if ev.size and np.max(ev.real) >= 0:
                    raise RadiationFitError(
                        f"radiation fit of {p['dof_i']}-{p['dof_j']} is unstable (eigenvalue "
                        f"{ev[np.argmax(ev.real)]:.4g} 1/s with real part >= 0); refit with a higher max_order "
                        "or a database on a finer frequency grid")
        ev = np.linalg.eigvals(self.Ar) if n else np.zeros(0)
        if ev.size and np.max(ev.real) >= 0:
            raise RadiationFitError(f"radiation state matrix Ar has an eigenvalue {ev[np.argmax(ev.real)]:.4g} "
                                    "1/s with real part >= 0; refit with a higher max_order or a finer grid")

    @property
    def n_states(self) -> int:
        return int(self.Ar.shape[0])

    def _blocks(self):
        k = 0
        for m in self.block_sizes:
            yield k, m
            k += m

    def frequency_response(self, omega) -> np.ndarray:
        """Khat_fit(w) = Cr (i w I - Ar)^-1 Br, (n_omega, 6, 6) complex (kg/s, ...), M_ij convention."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        H = np.zeros((w.size, 6, 6), dtype=complex)
        s = 1j * w
        for k, m in self._blocks():
            A = self.Ar[k:k + m, k:k + m]
            Bb = self.Br[k:k + m]
            Cb = self.Cr[:, k:k + m]
            if m == 1:
                H += (Cb[:, 0][None, :, None] * Bb[0][None, None, :]) / (s - A[0, 0])[:, None, None]
            else:
                det = (s - A[0, 0]) * (s - A[1, 1]) - A[0, 1] * A[1, 0]
                inv = np.empty((w.size, 2, 2), dtype=complex)
                inv[:, 0, 0] = s - A[1, 1]
                inv[:, 0, 1] = A[0, 1]
                inv[:, 1, 0] = A[1, 0]
                inv[:, 1, 1] = s - A[0, 0]
                inv /= det[:, None, None]
                H += np.einsum("ik,wkl,lj->wij", Cb, inv, Bb)
        return H

    def kernel(self, t) -> np.ndarray:
        """Impulse response of the fit, Cr expm(Ar t) Br, (n_t, 6, 6) (kg/s^2, ...)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        K = np.zeros((t.size, 6, 6))
        two = [k for k, m in self._blocks() if m == 2]
        one = [k for k, m in self._blocks() if m == 1]
        if two:
            idx = np.array(two)
            A = np.stack([self.Ar[k:k + 2, k:k + 2] for k in idx])
            E = _expm2_blocks(A, t)  # (n_t, nb, 2, 2)
            Bb = np.stack([self.Br[k:k + 2] for k in idx])  # (nb, 2, 6)
            Cb = np.stack([self.Cr[:, k:k + 2] for k in idx])  # (nb, 6, 2)
            K += np.einsum("bik,tbkl,blj->tij", Cb, E, Bb)
        for k in one:
            K += np.exp(self.Ar[k, k] * t)[:, None, None] * np.outer(self.Cr[:, k], self.Br[k])[None]
        return K

    def passivity(self, omega=None, *, scaled: bool = False):
        """Lowest eigenvalue of the symmetric part of Re Khat_fit over the free DOFs, relative to its largest.

        Parameters
        ----------
        omega : array, rad/s, optional
            Frequencies; default 400 on (0, 2 w_max].
        scaled : bool
            Scale the matrix to D^-1/2 R D^-1/2, D the peak diagonal values (a congruence: the
            same signs of eigenvalues, a unit-independent threshold).  Default: as is (SI units).

        Returns
        -------
        (ratio, omega_at_min) : the fit is passive when ratio >= -1e-3 (``PASSIVITY_TOL``).
        """
        w = _check_grid(self.omega) if omega is None else np.asarray(omega, float)
        dofs = sorted({DOF_NAMES.index(p["dof_i"]) for p in self.pairs} & set(np.flatnonzero(self.free)))
        if not dofs:
            return 0.0, float("nan")
        R = self.frequency_response(w).real[:, dofs][:, :, dofs]
        R = 0.5 * (R + R.transpose(0, 2, 1))
        if scaled:
            d = np.max(np.abs(np.diagonal(R, axis1=1, axis2=2)), axis=0)
            d[d == 0] = 1.0
            R = R / np.sqrt(np.outer(d, d))
        ev = np.linalg.eigvalsh(R)
        top = max(float(ev.max()), 1e-300)
        k = int(np.argmin(ev.min(axis=1)))
        return float(ev[k].min() / top), float(w[k])

    def report(self) -> dict:
        """JSON-able summary: per pair order, error and states, total states, passivity, warnings."""
        ev = np.linalg.eigvals(self.Ar) if self.n_states else np.zeros(0)
        ratio, w_min = self.passivity()
        ratio_s, w_s = self.passivity(scaled=True)
        return {
            "n_states": self.n_states,
            "tol": float(self.tol),
            "max_order": int(self.max_order),
            "omega_rad_s": [float(self.omega[0]), float(self.omega[-1]), int(self.omega.size)],
            "free": [n for n, f in zip(DOF_NAMES, self.free) if f],
            "fastest_pole_rad_s": float(np.max(np.abs(ev))) if ev.size else 0.0,
            "slowest_decay_rate_1_s": float(np.min(-ev.real)) if ev.size else 0.0,
            "passivity": {"min_eig_ratio": json_safe(float(ratio)), "at_omega_rad_s": json_safe(float(w_min)),
                          "scaled_min_eig_ratio": json_safe(float(ratio_s)),
                          "scaled_at_omega_rad_s": json_safe(float(w_s)),
                          "threshold": -PASSIVITY_TOL},
            "pairs": [{"dof_i": p["dof_i"], "dof_j": p["dof_j"], "order": int(p["order"]),
                       "fit_error": float(p["fit_error"]), "stable": bool(p["stable"]),
                       "passive": bool(p["passive"]), "n_states": int(sum(h - lo for lo, h in p["states"])),
                       "a_inf_correction": float(p.get("a_inf_correction", 0.0))}
                      for p in self.pairs],
            "warnings": list(self.warnings),
        }


def _mark_passive_pairs(model: RadiationModel, w) -> list:
    """Set ``passive`` of each pair of ``model`` (its block of Re Khat_fit, symmetric part, over the pair's
    DOFs, has no eigenvalue below -PASSIVITY_TOL x its largest on ``w``); returns the pairs."""
    R = model.frequency_response(w).real
    R = 0.5 * (R + R.transpose(0, 2, 1))
    for p in model.pairs:
        i, j = DOF_NAMES.index(p["dof_i"]), DOF_NAMES.index(p["dof_j"])
        idx = [i] if i == j else [i, j]
        ev = np.linalg.eigvalsh(R[:, idx][:, :, idx])
        p["passive"] = bool(ev.min() >= -PASSIVITY_TOL * max(ev.max(), 1e-300))
    return model.pairs


def _significant_pairs(B, dA, free, threshold, warn):
    bmax = np.max(np.abs(B), axis=0)
    amax = np.max(np.abs(dA), axis=0)
    out = []
    for i in range(6):
        if not free[i]:
            continue
        if bmax[i, i] == 0 and amax[i, i] == 0:
            warn(f"{DOF_NAMES[i]}: no radiation damping and no frequency-dependent added mass: no memory states")
            continue
        out.append((i, i))
    diag = {i for i, _ in out}
    for i in range(6):
        for j in range(i + 1, 6):
            if i not in diag or j not in diag:
                continue
            rb = bmax[i, j] / max(np.sqrt(bmax[i, i] * bmax[j, j]), 1e-300)
            ra = amax[i, j] / max(np.sqrt(amax[i, i] * amax[j, j]), 1e-300)
            if rb >= threshold or ra >= threshold:
                out.append((i, j))
    return out


def fit_radiation(ds, *, free=None, max_order: int = 10, tol: float = 0.02, pair_threshold: float = 1e-3,
                  strict: bool = False, allow_inaccurate: bool = False,
                  estimate_a_inf: bool = True) -> RadiationModel:
    """Identify a state-space model of the radiation memory from a hydrodynamic database.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydrodynamic database (``added_mass``, ``radiation_damping``, ``added_mass_inf``).
    free : (6,) bool array, optional
        DOFs to model (default all); pairs involving a held DOF are dropped.
    max_order : int
        Highest order (number of states of one copy) tried per pair; orders start at 2.
    tol : float
        Target normalised fit error ||Khat_fit - Khat|| / ||Khat|| over the database grid.
    pair_threshold : float
        Off-diagonal pair (i, j) is skipped when max|B_ij| < pair_threshold sqrt(max|B_ii| max|B_jj|)
        and the same holds for A_ij - A_inf_ij.
    strict : bool
        Raise :class:`RadiationFitError` for a non-passive fit instead of warning.
    allow_inaccurate : bool
        Warn instead of raising when a diagonal pair cannot reach ``tol`` by ``max_order``.
    estimate_a_inf : bool
        Fit a correction delta_ij of A_inf with each pair (the term i w delta of the data that no
        relative-degree-1 model can represent; it stands for the database's A_inf error and the
        added-mass effect of damping above the grid).  ``RadiationModel.a_inf`` includes it.
        With False the database's A_inf is taken as exact.

    Returns
    -------
    RadiationModel

    Raises
    ------
    RadiationFitError
        NaN in the database, an unstable realisation, a diagonal fit above ``tol``
        (unless ``allow_inaccurate``) or a non-passive fit with ``strict``.
    """
    omega, A, B, A_inf = radiation_data(ds)
    free = _free_mask(free)
    if int(max_order) < 2:
        raise RadiationFitError(f"max_order must be >= 2, got {max_order}")
    if not tol > 0:
        raise RadiationFitError(f"tol must be positive, got {tol}")
    warnings: list[str] = []

    def warn(msg):
        warnings.append(msg)
        LOG.warning("radiation fit: %s", msg)

    A_inf_s = 0.5 * (A_inf + A_inf.T)
    dA = A - A_inf_s[None]
    Khat = B + 1j * omega[:, None, None] * dA
    selected = _significant_pairs(B, dA, free, pair_threshold, warn)

    w_check = _check_grid(omega)
    fits = {}
    for i, j in selected:  # diagonal pairs first: an off-diagonal pair inherits their Taylor zeros
        if i == j:
            prof, zeros, check = np.abs(B[:, i, i]), (), w_check
        else:
            prof = np.sqrt(np.abs(B[:, i, i] * B[:, j, j]))
            zeros, check = tuple(sorted(set(fits[(i, i)].zeros) | set(fits[(j, j)].zeros))), None
        prob = _PairProblem(omega, Khat[:, i, j], direct=estimate_a_inf, b_profile=prof, zeros_required=zeros,
                            sign_check=(i == j))
        fit = _fit_pair(prob, max_order=int(max_order), tol=tol, w_check=check, fallback=(i == j))
        name = f"{DOF_NAMES[i]}-{DOF_NAMES[j]}"
        if fit.error >= tol:
            msg = (f"fit of {name} has error {fit.error:.3g} >= tol {tol:g} at max_order {max_order}; "
                   "raise max_order or use a database on a finer frequency grid")
            if i == j and not allow_inaccurate:
                raise RadiationFitError(msg + " (or pass allow_inaccurate=True)")
            warn(msg)
        fits[(i, j)] = fit

    # realisation
    Ablocks, Brows, Ccols, sizes, pairs = [], [], [], [], []
    n = 0
    for (i, j), fit in fits.items():
        blocks = _block_arrays(fit)
        states = []
        for inp, out in ([(j, i)] if i == j else [(j, i), (i, j)]):
            start = n
            for Ab, Bb, Cb in blocks:
                m = Ab.shape[0]
                Ablocks.append(Ab)
                br = np.zeros((m, 6))
                br[:, inp] = Bb
                cc = np.zeros((6, m))
                cc[out] = Cb
                Brows.append(br)
                Ccols.append(cc)
                sizes.append(m)
                n += m
            states.append([start, n])
        ev = np.concatenate([np.linalg.eigvals(Ab) for Ab, _, _ in blocks]) if blocks else np.zeros(0)
        pairs.append({"dof_i": DOF_NAMES[i], "dof_j": DOF_NAMES[j], "order": fit.order,
                      "fit_error": float(fit.error), "stable": bool(ev.size == 0 or np.max(ev.real) < 0),
                      "passive": True, "states": states})
    Ar = np.zeros((n, n))
    k = 0
    for Ab in Ablocks:
        m = Ab.shape[0]
        Ar[k:k + m, k:k + m] = Ab
        k += m
    Br = np.vstack(Brows) if Brows else np.zeros((0, 6))
    Cr = np.hstack(Ccols) if Ccols else np.zeros((6, 0))
    a_inf = A_inf.copy()
    for (i, j), fit in fits.items():
        a_inf[i, j] += fit.delta
        if i != j:
            a_inf[j, i] += fit.delta
    for p, ((i, j), fit) in zip(pairs, fits.items()):
        p["a_inf_correction"] = fit.delta
    for p, ((i, j), fit) in zip(pairs, fits.items()):
        ref = np.sqrt(abs(A_inf[i, i] * A_inf[j, j]))
        if ref > 0 and abs(fit.delta) > A_INF_WARN * ref:
            warn(f"{p['dof_i']}-{p['dof_j']}: the fit needs A_inf corrected by {fit.delta:.4g} "
                 f"({abs(fit.delta) / ref:.1%} of sqrt(A_inf_ii A_inf_jj)): the database's A_inf and A(w) disagree "
                 "or its grid stops too low; check the database")
    model = RadiationModel(Ar=Ar, Br=Br, Cr=Cr, block_sizes=tuple(sizes), pairs=pairs, a_inf=a_inf,
                           omega=omega, free=free, tol=float(tol), max_order=int(max_order), warnings=warnings,
                           a_inf_database=A_inf.copy())

    # passivity, per pair and overall
    if pairs:
        _mark_passive_pairs(model, w_check)
        ratio, w_min = model.passivity(w_check)
        if ratio < -PASSIVITY_TOL:
            bad = [f"{p['dof_i']}-{p['dof_j']}" for p in pairs if not p["passive"]]
            msg = (f"fit is not passive: Re Khat_fit has eigenvalue {ratio:.3g} x its maximum at {w_min:.3g} "
                   f"rad/s (pairs: {', '.join(bad) or 'coupling of several'}); it can feed energy into the motion: "
                   "refit with another max_order/tol or check the database")
            if strict:
                raise RadiationFitError(msg)
            warn(msg)
        ratio_s, w_s = model.passivity(w_check, scaled=True)
        if ratio_s < -PASSIVITY_TOL:
            LOG.info("radiation fit: scaled Re Khat_fit has eigenvalue %.3g x its maximum at %.3g rad/s",
                     ratio_s, w_s)
    return model


# ----------------------------------------------------------------------------- robust fit for the twin
REFINED_MAX_ORDER = 12
"""Highest order of the second attempt, on the interpolated refined grid."""
REFINE_FACTOR = 1.5
"""The second attempt is made when a diagonal pair misses ``tol`` by this factor or more: a near miss is
used as it is (with a note), since the refined search costs 5-20 s per fit and the diagnosis fits
hundreds of twin variants."""


def refined_database(ds, factor: int = 3):
    """The radiation part of a database on a grid ``factor`` times finer, shape-preserving (pchip)
    interpolation of A(w) and B(w) between the solved frequencies (A_inf and the rest unchanged).

    The state-space fit weights each frequency equally; on a coarse grid a resonance of B is a few
    points and the order search trades it against the rest.  The interpolant adds no information but
    spreads the weight evenly along the curve."""
    import xarray as xr

    om = np.asarray(ds.omega.values, float)
    fine = np.unique(np.concatenate([np.linspace(om[k], om[k + 1], factor + 1) for k in range(om.size - 1)]))
    data = {}
    for name in ("added_mass", "radiation_damping"):
        v = np.asarray(ds[name].values, float)
        data[name] = (("omega", "radiating_dof", "influenced_dof"), PchipInterpolator(om, v, axis=0)(fine))
    data["added_mass_inf"] = (("radiating_dof", "influenced_dof"), np.asarray(ds.added_mass_inf.values, float))
    return xr.Dataset(data, coords={"omega": fine, "radiating_dof": ds.radiating_dof.values,
                                    "influenced_dof": ds.influenced_dof.values}, attrs=dict(ds.attrs))


def moved(model: RadiationModel, T: np.ndarray) -> RadiationModel | None:
    """The memory model about another point: velocities about the old point are ``T`` times those about
    the new one, forces go back by ``T^T`` (``vtwin.hydro.hydrodb.transformed``), so ``Br T``, ``T^T Cr`` and
    ``T^T A_inf T``; the kernel is exactly T^T K T and its passivity and stability are those of the model.
    None when a free DOF about the new point moves a DOF about the old one that the model leaves out
    (a held sway under a free roll whose centre moved): the memory of that DOF is missing, so refit."""
    T = np.asarray(T, float)
    free = np.asarray(model.free, bool)
    reached = np.any(np.abs(T[:, free]) > 1e-12, axis=1)
    if np.any(reached & ~free):
        return None
    pairs = [dict(p, moved=True) for p in model.pairs]
    a_db = None if model.a_inf_database is None else T.T @ model.a_inf_database @ T
    return RadiationModel(Ar=model.Ar, Br=model.Br @ T, Cr=T.T @ model.Cr, block_sizes=model.block_sizes,
                          pairs=pairs, a_inf=T.T @ model.a_inf @ T, omega=model.omega, free=model.free,
                          tol=model.tol, max_order=model.max_order, warnings=list(model.warnings),
                          a_inf_database=a_db)


def _scaled_pair(model: RadiationModel, index: int, alpha: float) -> RadiationModel:
    """The model with the memory of one off-diagonal pair scaled by ``alpha`` (its states' outputs)."""
    Cr = model.Cr.copy()
    for lo, hi in model.pairs[index]["states"]:
        Cr[:, lo:hi] *= alpha
    pairs = [dict(p) for p in model.pairs]
    pairs[index]["coupling_scale"] = float(alpha)
    return RadiationModel(Ar=model.Ar, Br=model.Br, Cr=Cr, block_sizes=model.block_sizes, pairs=pairs,
                          a_inf=model.a_inf, omega=model.omega, free=model.free, tol=model.tol,
                          max_order=model.max_order, warnings=list(model.warnings),
                          a_inf_database=model.a_inf_database)


def enforce_passivity(model: RadiationModel) -> tuple[RadiationModel, list[str]]:
    """A passive model: the memory of non-passive coupling pairs shrunk, by the least factor that does it.

    For each off-diagonal pair whose 2x2 block of Re Khat_fit has a negative eigenvalue, the factor
    alpha in [0, 1] of its memory is found by bisection (12 steps) so that the block, and then the whole
    matrix, pass the threshold :data:`PASSIVITY_TOL`; a diagonal pair is passive by construction of its
    fit (the sign constraints near w = 0) or it is not, and then nothing is changed here.

    Returns (model, notes); the model is the input itself when it is passive already.
    """
    w = _check_grid(model.omega)
    ratio, _ = model.passivity(w)
    if ratio >= -PASSIVITY_TOL:
        return model, []
    notes = []
    out = model
    for k, p in enumerate(model.pairs):
        if p["dof_i"] == p["dof_j"] or p["passive"]:
            continue
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            if _scaled_pair(out, k, mid).passivity(w)[0] >= -PASSIVITY_TOL:
                lo = mid
            else:
                hi = mid
        out = _scaled_pair(out, k, lo)
        notes.append(f"radiation fit: the {p['dof_i']}-{p['dof_j']} memory was scaled by {lo:.3f} to make the "
                     "fit passive (it fed energy into the motion)")
        if out.passivity(w)[0] >= -PASSIVITY_TOL:
            break
    ratio, w_min = out.passivity(w)
    if ratio < -PASSIVITY_TOL:
        return model, notes + [f"radiation fit: still not passive after scaling the coupling (eigenvalue {ratio:.3g} "
                               f"x its maximum at {w_min:.3g} rad/s)"]
    pairs = _mark_passive_pairs(out, w)
    warnings = [x for x in out.warnings if "not passive" not in x] + notes
    return RadiationModel(Ar=out.Ar, Br=out.Br, Cr=out.Cr, block_sizes=out.block_sizes, pairs=pairs,
                          a_inf=out.a_inf, omega=out.omega, free=out.free, tol=out.tol, max_order=out.max_order,
                          warnings=warnings, a_inf_database=out.a_inf_database), notes


def robust_fit(ds, *, free=None, strict: bool = False, **kwargs):
    """The radiation model the twin runs with, and what it took: ``(model or None, notes)``.

    1. :func:`fit_radiation` on the database grid;
    2. where a diagonal pair misses ``tol`` by :data:`REFINE_FACTOR` or more: again on the interpolated
       refined grid (:func:`refined_database`, orders up to :data:`REFINED_MAX_ORDER`), the more accurate kept;
    3. passivity enforced (:func:`enforce_passivity`);
    4. None when no stable, passive fit exists: the caller runs the direct convolution
       (:class:`ConvolutionRadiation`, passive whenever B(w) is positive semi-definite, which
       :mod:`vtwin.hydro.hydrocheck` ensures).

    Never raises for an inaccurate or non-passive fit unless ``strict`` (then :class:`RadiationFitError`
    with the reason); the notes say which fit is used and how far it is from the database.
    """
    notes: list[str] = []
    tol = kwargs.get("tol", 0.02)
    if strict:
        return fit_radiation(ds, free=free, strict=True, **kwargs), notes
    try:
        model = fit_radiation(ds, free=free, allow_inaccurate=True, **kwargs)
    except RadiationFitError as exc:
        model = None
        notes.append(f"radiation fit on the database grid failed ({exc})")

    def worst(m):
        return max((p["fit_error"] for p in m.pairs if p["dof_i"] == p["dof_j"]), default=0.0)

    if model is None or worst(model) >= REFINE_FACTOR * tol:
        args = dict(kwargs, max_order=max(int(kwargs.get("max_order", 10)), REFINED_MAX_ORDER))
        try:
            fine = fit_radiation(refined_database(ds), free=free, allow_inaccurate=True, **args)
        except RadiationFitError as exc:
            fine = None
            notes.append(f"radiation fit on the refined grid failed ({exc})")
        if fine is not None and (model is None or worst(fine) < worst(model)):
            notes.append(f"radiation fit on the interpolated grid ({fine.omega.size} frequencies, orders up to "
                         f"{args['max_order']}): worst diagonal error {worst(fine):.3g}"
                         + (f" (database grid: {worst(model):.3g})" if model is not None else ""))
            model = fine
    if model is None:
        return None, notes + ["no stable radiation fit: the direct convolution of the retardation kernel is used"]
    if worst(model) >= tol:
        bad = [f"{p['dof_i']}-{p['dof_j']} {p['fit_error']:.3g}" for p in model.pairs
               if p["dof_i"] == p["dof_j"] and p["fit_error"] >= tol]
        notes.append(f"radiation fit above its tolerance {tol:g} ({', '.join(bad)}): the most accurate fit is used")
    model, pn = enforce_passivity(model)
    notes += pn
    if model.passivity()[0] < -PASSIVITY_TOL:
        return None, notes + ["the radiation fit is not passive: the direct convolution of the retardation kernel "
                              "is used instead"]
    return model, notes


# ----------------------------------------------------------------------------- convolution reference
def kernel_length(K: np.ndarray, *, cutoff: float = 1e-3) -> int:
    """Samples of a tabulated kernel K (n_t, 6, 6) to keep: up to one past the last time any
    |K_ij| >= cutoff sqrt(max|K_ii| max|K_jj|) (the default truncation of the convolution)."""
    kmax = np.max(np.abs(K), axis=0)
    scale = np.sqrt(np.outer(np.diag(kmax), np.diag(kmax)))
    above = np.abs(K) >= cutoff * np.where(scale > 0, scale, np.inf)[None]
    rows = np.flatnonzero(above.any(axis=(1, 2)))
    return min(int(rows[-1]) + 2 if rows.size else 1, K.shape[0])


class ConvolutionRadiation:
    """Reference radiation memory: trapezoidal convolution of the velocity history with K.

    The kernel (symmetrised database B, :func:`retardation_kernel` with its default extensions)
    is tabulated at t_k = k dt and truncated at ``t_max``.  Velocities are pushed one per time
    step (the first one at t = 0, the motion starting from rest before it); the memory force at
    the newest time is

        mu_n = dt [ sum_{k=0}^{m-1} K_k v_{n-k} - K_0 v_n / 2 - K_{m-1} v_{n-m+1} / 2 ],

    m = min(steps pushed, n_lag) (mu = 0 after the first push), O(n_lag) per step with a ring
    buffer.

    Parameters
    ----------
    ds : xarray.Dataset
        Hydrodynamic database.
    dt : float, s
        Time step of the solver.
    free : (6,) bool, optional
        Held DOFs get no memory force and do not feed it.
    t_max : float, s, optional
        Kernel length; default: the last time any |K_ij(t)| >= cutoff sqrt(max|K_ii| max|K_jj|),
        capped at ``t_cap``.
    cutoff : float
        Relative level defining the default ``t_max``.
    t_cap : float, s
        Upper bound of the default ``t_max``.
    """

    def __init__(self, ds, dt: float, *, free=None, t_max: float | None = None, cutoff: float = 1e-3,
                 t_cap: float = 120.0):
        if not (dt > 0 and np.isfinite(dt)):
            raise RadiationFitError(f"time step dt must be positive, got {dt}")
        omega, _, B, _ = radiation_data(ds)
        self.free = _free_mask(free)
        self.dt = float(dt)
        t_end = float(t_cap if t_max is None else t_max)
        t = self.dt * np.arange(int(np.floor(t_end / self.dt + 1e-9)) + 1)
        K = retardation_kernel(omega, B, t)
        K[:, ~self.free, :] = 0.0
        K[:, :, ~self.free] = 0.0
        if t_max is None:
            K = K[:kernel_length(K, cutoff=cutoff)]
        self.kernel = K  # (n_lag, 6, 6)
        self.n_lag = K.shape[0]
        self.t_max = (self.n_lag - 1) * self.dt
        self._Kmat = np.ascontiguousarray(K[::-1].transpose(1, 0, 2).reshape(6, -1))  # oldest -> newest
        self.reset()

    def reset(self):
        """Forget the history (motion from rest)."""
        self._buf = np.zeros((2 * self.n_lag, 6))
        self._head = self.n_lag - 1  # position of the newest sample in [0, n_lag)
        self._count = 0

    @property
    def gain(self) -> np.ndarray:
        """d mu_n / d v_n = dt K(0) / 2 (6, 6), for implicit integrators (after the first step)."""
        return 0.5 * self.dt * self.kernel[0]

    def push(self, v):
        """Append the (6,) velocity (m/s, rad/s) at the next time step."""
        v = np.asarray(v, dtype=float).copy()
        v[~self.free] = 0.0
        self._head = (self._head + 1) % self.n_lag
        self._buf[self._head] = v
        self._buf[self._head + self.n_lag] = v
        self._count += 1

    def _window(self):
        return self._buf[self._head + 1:self._head + 1 + self.n_lag]  # oldest .. newest

    def force(self) -> np.ndarray:
        """Memory force mu (6,) (N, N m) at the newest pushed time."""
        m = min(self._count, self.n_lag)
        if m < 2:
            return np.zeros(6)
        win = self._window()
        mu = self._Kmat @ win.ravel()
        mu -= 0.5 * self.kernel[0] @ win[-1]
        mu -= 0.5 * self.kernel[m - 1] @ win[self.n_lag - m]
        return self.dt * mu

    def predict(self):
        """(mu_hist, G) such that after ``push(v)``, ``force() == mu_hist + G @ v``.

        For implicit time stepping: the memory force at the next step as an affine function
        of the next velocity.
        """
        if self._count == 0:
            return np.zeros(6), np.zeros((6, 6))
        m = min(self._count + 1, self.n_lag)
        win = self._window()  # after a push, lag k >= 1 is win[n_lag - k]
        lags = np.arange(1, m)
        mu = np.einsum("kij,kj->i", self.kernel[lags], win[self.n_lag - lags])
        mu -= 0.5 * self.kernel[m - 1] @ win[self.n_lag - (m - 1)]
        G = 0.5 * self.dt * self.kernel[0] * self.free[:, None] * self.free[None, :]
        return self.dt * mu, G

    def run(self, v_history) -> np.ndarray:
        """Memory forces (n_t, 6) for a velocity history (n_t, 6) starting at t = 0 from rest (resets first)."""
        v = np.asarray(v_history, dtype=float)
        self.reset()
        out = np.empty((v.shape[0], 6))
        for k in range(v.shape[0]):
            self.push(v[k])
            out[k] = self.force()
        return out
