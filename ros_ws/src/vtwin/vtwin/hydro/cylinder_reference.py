"""Heave added mass and damping of a truncated vertical cylinder in finite depth, without panels.

The reference of the hull family's cylinder (``vtwin.pages.validation_hulls``): the eigenfunction matching of
R. W. Yeung (1981), *Added mass and damping of a vertical cylinder in finite-depth waters*, Applied
Ocean Research 3(3), 119-133 (doi:10.1016/0141-1187(81)90101-2), in the form of C. J. R. Garrett
(1971), *Wave forces on a circular dock*, J. Fluid Mech. 46, 129-139.  Both papers give their results
as figures, so this module computes the numbers from the published formulation; it shares no code with
the BEM path.

A cylinder of radius ``a`` and draft ``d`` heaves with unit velocity amplitude in water of depth ``h``
(time factor e^{-i w t}, u = z + h, s = h - d):

* under the cylinder (r < a, 0 < u < s) phi = (u^2 - r^2 / 2) / (2 s) + sum_n B_n cos(l_n u) I0(l_n r) /
  I0(l_n a), l_n = n pi / s: the particular part meets the moving bottom (d phi/du = 1 at u = s) and the
  sea bed;
* outside (r > a) phi = A_0 Z_0(u) H0(k_0 r) / H0(k_0 a) + sum_m A_m Z_m(u) K0(k_m r) / K0(k_m a), Z_0 =
  cosh(k_0 u) / cosh(k_0 h), Z_m = cos(k_m u), with w^2 / g = k_0 tanh(k_0 h) = -k_m tan(k_m h);
* at r = a the potential is continuous over the gap (projected on cos(l_n u)) and the radial velocity
  is continuous over the gap and zero on the wall (projected on Z_m over the whole depth).

The force on the bottom gives A33 = rho Re(I) and B33 = w rho Im(I), I = the integral of phi over the
bottom.  The damping also follows from the energy flux of the outgoing wave, B33 = 4 rho w N_0 |A_0 /
H0(k_0 a)|^2 (N_0 the norm of Z_0 over the depth): :func:`heave_coefficients` returns both, and they must
agree.  The truncation converges algebraically (the 270 degree corner at the bilge); the returned
``truncation_change`` is the relative change from half the terms.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special


def wavenumbers(omega: float, depth: float, g: float, n: int) -> tuple[float, np.ndarray]:
    """k_0 (propagating) and the first ``n - 1`` evanescent roots k_m of w^2 / g = -k tan(k h)."""
    nu = omega * omega / g
    k0 = optimize.brentq(lambda k: k * math.tanh(k * depth) - nu, 1e-14, nu + 1.0 / depth + 1.0)
    km = np.empty(max(n - 1, 0))
    for m in range(1, n):
        lo, hi = (m - 0.5) * math.pi / depth, m * math.pi / depth
        km[m - 1] = optimize.brentq(lambda k: nu + k * math.tan(k * depth), lo + 1e-12 / depth, hi - 1e-12 / depth)
    return k0, km


def _solve(omega, a, d, h, g, n_gap):
    s = h - d
    n_out = max(n_gap, int(round(n_gap * h / s)))  # the same vertical resolution inside and outside
    k0, km = wavenumbers(omega, h, g, n_out)
    xg, wg = np.polynomial.legendre.leggauss(max(400, 8 * (n_gap + n_out)))
    u = 0.5 * s * (xg + 1.0)
    wu = 0.5 * s * wg
    lam = np.arange(n_gap) * math.pi / s
    c = np.cos(np.outer(lam, u))
    z = np.empty((n_out, u.size))
    # cosh(k0 u) / cosh(k0 h) without overflow
    z[0] = np.exp(k0 * (u - h)) * (1.0 + np.exp(-2.0 * k0 * u)) / (1.0 + math.exp(-2.0 * k0 * h))
    z[1:] = np.cos(np.outer(km, u))
    norm = np.empty(n_out)
    e = math.exp(-2.0 * k0 * h)
    # int_0^h cosh^2(k0 u) du / cosh^2(k0 h) = (h / 2 + sinh(2 k0 h) / (4 k0)) / cosh^2(k0 h)
    norm[0] = (2.0 * h * e + (1.0 - e * e) / (2.0 * k0)) / (1.0 + e) ** 2
    norm[1:] = h / 2.0 + np.sin(2.0 * km * h) / (4.0 * km)
    L = (c * wu) @ z.T  # (n_gap, n_out): int_0^s cos(l_n u) Z_m(u) du
    cn2 = np.full(n_gap, s / 2.0)
    cn2[0] = s
    # the particular solution on r = a, projected
    pn = np.empty(n_gap)
    pn[0] = (s ** 3 / 3.0 - a * a * s / 2.0) / (2.0 * s)
    pn[1:] = (-1.0) ** np.arange(1, n_gap) / lam[1:] ** 2
    qm = (-a / (2.0 * s)) * (z * wu).sum(axis=1)
    h0, h1 = special.hankel1(0, k0 * a), special.hankel1(1, k0 * a)
    dlog = np.empty(n_out, complex)
    dlog[0] = -k0 * h1 / h0
    dlog[1:] = -km * special.k1e(km * a) / special.k0e(km * a)
    ilog = np.zeros(n_gap)
    ilog[1:] = lam[1:] * special.ive(1, lam[1:] * a) / special.ive(0, lam[1:] * a)
    m_, n_ = n_out, n_gap
    mat = np.zeros((m_ + n_, m_ + n_), complex)
    rhs = np.zeros(m_ + n_, complex)
    mat[:n_, :m_] = L
    mat[np.arange(n_), m_ + np.arange(n_)] = -cn2
    rhs[:n_] = pn
    mat[n_:, :m_] = np.diag(dlog * norm)
    mat[n_:, m_:] = -(L * ilog[:, None]).T
    rhs[n_:] = qm
    x = np.linalg.solve(mat, rhs)
    A, B = x[:m_], x[m_:]
    n = np.arange(1, n_)
    integral = 2.0 * math.pi * (s * s * a * a / 2.0 - a ** 4 / 8.0) / (2.0 * s) + B[0] * math.pi * a * a
    integral += np.sum(2.0 * math.pi * B[1:] * (-1.0) ** n * a * special.ive(1, lam[1:] * a)
                       / (lam[1:] * special.ive(0, lam[1:] * a)))
    b_far = 4.0 * omega * norm[0] * abs(A[0]) ** 2 / abs(h0) ** 2
    return complex(integral), float(b_far), k0


def heave_coefficients(omega: float, radius: float, draft: float, depth: float, *, rho: float = 1025.0,
                       g: float = 9.81, n_gap: int = 160) -> dict:
    """A33 (kg), B33 (N s/m) of the truncated cylinder at ``omega`` by eigenfunction matching with
    ``n_gap`` terms under it; also B33 from the far-field energy flux, k_0, and the relative change of
    A33 and B33 from ``n_gap // 2`` terms (the truncation error is about that change)."""
    if not (0.0 < draft < depth and radius > 0.0 and omega > 0.0):
        raise ValueError(f"need 0 < draft < depth, radius > 0, omega > 0 (got draft {draft}, depth {depth}, "
                         f"radius {radius}, omega {omega})")
    if not math.isfinite(depth):
        raise ValueError("the eigenfunction expansion needs a finite depth; use depth >= 20 x draft for deep water")
    integral, b_far, k0 = _solve(omega, radius, draft, depth, g, n_gap)
    half, _, _ = _solve(omega, radius, draft, depth, g, max(n_gap // 2, 4))
    a33, b33 = rho * integral.real, omega * rho * integral.imag
    return {"a33": a33, "b33": b33, "b33_energy_flux": rho * b_far, "k0": k0,
            "truncation_change": max(abs(half.real / integral.real - 1.0), abs(half.imag / integral.imag - 1.0))}
