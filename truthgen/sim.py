"""Sway-heave-roll of the truth in the time domain: Cummins with direct convolution, Newmark.

State x = (sway m, heave m, roll rad) of the CoG, hydro-frame axes.  The equation

    (M + A_inf) a + dt sum_m w_m K(m dt) v(t - m dt) + (C + C_moor) x = F_exc(t) - N(x, v)

is stepped by the average-acceleration Newmark rule (unconditionally stable for the linear part) with the
convolution's own lag-0 term implicit and the nonlinear roll terms N (linear and quadratic viscous damping,
a restoring change above a knuckle heel) evaluated at the predicted state and corrected twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np


@dataclass
class Truth:
    """Everything the integrator needs: matrices (3, 3), kernel (n_k, 3, 3), roll nonlinearity."""

    M: np.ndarray
    A_inf: np.ndarray
    C: np.ndarray
    K: np.ndarray
    dt: float
    b1_roll: float = 0.0           # linear viscous roll damping, N m s/rad
    b2_roll: float = 0.0           # quadratic roll damping, N m s^2/rad^2
    knuckle_rad: float = math.inf  # above this heel the restoring moment grows by ...
    knuckle_gain: float = 0.0      # ... knuckle_gain x C44 x (|phi| - knuckle)


@numba.njit(cache=True)
def _step_all(Mt, K, C, F, dt, x0, v0, n_hold, b1, b2, phik, gk, c44):
    n = F.shape[0]
    nk = K.shape[0]
    x = np.zeros((n, 3))
    v = np.zeros((n, 3))
    a = np.zeros((n, 3))
    # a_j from  Mt a_j + (dt/2) K0 v_j + C x_j = F_j - H_j - N,  v_j = vp + dt/2 a_j,  x_j = xp + dt^2/4 a_j
    Sinv = np.linalg.inv(Mt + 0.25 * dt * dt * (K[0] + C))
    for i in range(min(n_hold + 1, n)):
        x[i] = x0
    start = min(n_hold, n - 1)
    v[start] = v0
    # acceleration at release: from the equation with no memory yet
    r0 = F[start] - C @ x[start] - 0.5 * dt * K[0] @ v[start]
    r0[2] -= b1 * v[start, 2] + b2 * abs(v[start, 2]) * v[start, 2] + _knuckle(x[start, 2], phik, gk, c44)
    a[start] = np.linalg.solve(Mt, r0)
    for i in range(start, n - 1):
        j = i + 1
        H = np.zeros(3)
        mmax = min(j - start, nk - 1)
        for m in range(1, mmax + 1):
            w = 0.5 if m == j - start else 1.0
            H += w * (K[m] @ v[j - m])
        H *= dt
        xp = x[i] + dt * v[i] + 0.25 * dt * dt * a[i]
        vp = v[i] + 0.5 * dt * a[i]
        aj = a[i].copy()
        for _ in range(3):
            xs = xp + 0.25 * dt * dt * aj
            vs = vp + 0.5 * dt * aj
            nl = np.zeros(3)
            nl[2] = b1 * vs[2] + b2 * abs(vs[2]) * vs[2] + _knuckle(xs[2], phik, gk, c44)
            rhs = F[j] - H - nl - 0.5 * dt * (K[0] @ vp) - C @ xp
            aj = Sinv @ rhs
        a[j] = aj
        x[j] = xp + 0.25 * dt * dt * aj
        v[j] = vp + 0.5 * dt * aj
    return x, v, a


@numba.njit(cache=True)
def _knuckle(phi, phik, gk, c44):
    e = abs(phi) - phik
    if e <= 0.0 or gk == 0.0:
        return 0.0
    return gk * c44 * e * (1.0 if phi > 0 else -1.0)


def integrate(truth: Truth, F: np.ndarray, *, x0=(0.0, 0.0, 0.0), v0=(0.0, 0.0, 0.0), hold_steps: int = 0):
    """States (x, v, a), each (n, 3), at t = i dt for the excitation F (n, 3); held at ``x0`` (at rest) for
    the first ``hold_steps`` steps, then released with velocity ``v0``."""
    Mt = np.ascontiguousarray(truth.M + truth.A_inf)
    return _step_all(Mt, np.ascontiguousarray(truth.K), np.ascontiguousarray(truth.C),
                     np.ascontiguousarray(F, dtype=np.float64), float(truth.dt), np.asarray(x0, float),
                     np.asarray(v0, float), int(hold_steps), float(truth.b1_roll), float(truth.b2_roll),
                     float(truth.knuckle_rad), float(truth.knuckle_gain), float(truth.C[2, 2]))


# ------------------------------------------------------------------ waves
def jonswap(omega, hs, tp, gamma=3.3):
    """One-sided JONSWAP spectrum per rad/s, normalised to Hs (m^2 s/rad)."""
    w = np.asarray(omega, float)
    wp = 2 * math.pi / tp
    sig = np.where(w <= wp, 0.07, 0.09)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = np.where(w > 0, w ** -5.0 * np.exp(-1.25 * (wp / w) ** 4) * gamma ** np.exp(-0.5 * ((w - wp) / (sig * wp)) ** 2), 0.0)
    m0 = np.trapezoid(s, w)
    return s * (hs * hs / 16.0) / m0


@dataclass
class Sea:
    """Wave components at the origin: omega (n,), complex amplitude a (n,) (eta = Re sum a e^{-i w t}),
    direction of travel beta (rad, from +x towards +y)."""

    omega: np.ndarray
    a: np.ndarray
    beta: float

    @staticmethod
    def irregular(hs, tp, *, gamma=3.3, beta=math.pi / 2, w_lo=0.2, w_hi=2.0, n=500, seed=0, white=False):
        rng = np.random.default_rng(seed)
        edges = np.linspace(w_lo, w_hi, n + 1)
        w = edges[:-1] + rng.uniform(0.0, 1.0, n) * np.diff(edges)  # jittered: the record does not repeat
        if white:
            S = np.full(n, hs * hs / 16.0 / (w_hi - w_lo))
        else:
            S = jonswap(w, hs, tp, gamma)
        amp = np.sqrt(2.0 * S * np.diff(edges))
        return Sea(w, amp * np.exp(1j * rng.uniform(0, 2 * math.pi, n)), beta)

    def elevation(self, t, x=0.0, y=0.0, g=9.81):
        k = self.omega ** 2 / g
        ph = np.exp(1j * k * (x * math.cos(self.beta) + y * math.sin(self.beta)))
        return _sum_components(np.asarray(t, float), self.omega, self.a * ph)

    def force(self, t, omega_x, X):
        """Excitation (n_t, 3) from X (n_w, 3) per unit amplitude at the origin, interpolated."""
        out = np.zeros((np.size(t), 3))
        for j in range(3):
            xr = np.interp(self.omega, omega_x, X[:, j].real, left=0.0, right=0.0)
            xi = np.interp(self.omega, omega_x, X[:, j].imag, left=0.0, right=0.0)
            out[:, j] = _sum_components(np.asarray(t, float), self.omega, self.a * (xr + 1j * xi))
        return out


def _sum_components(t, w, c):
    out = np.empty(t.size)
    for s in range(0, t.size, 20000):
        tt = t[s:s + 20000]
        out[s:s + 20000] = (np.exp(-1j * np.outer(tt, w)) @ c).real
    return out
