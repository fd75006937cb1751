"""Free-decay records (roll, heave, pitch): natural period, log decrement, linear + quadratic damping.

Definitions
-----------
* The record ``x(t)`` is one DOF released from an initial offset in calm water, in its own unit U
  (m for heave, rad for roll and pitch).  ``y = x - mean`` is the motion about the equilibrium.
* An **extreme** is a local maximum or minimum of ``y``; its **amplitude** ``a_n = |y_n|`` is a
  single amplitude (extreme to mean).  Successive extremes alternate in sign (peak, trough, ...).
* Log decrement per half cycle (``001_...`` Eq. 1, ``docs/conventions.md`` "Damping")::

      mu_n = (1/pi) ln(a_n / a_{n+1})

  For a linear oscillator ``I xdd + B xd + C x = 0`` the extremes are exactly half a damped period
  apart and ``a_{n+1} / a_n = exp(-pi zeta / sqrt(1 - zeta^2))``, so ``mu = zeta / sqrt(1 - zeta^2)``
  and ``zeta = mu / sqrt(1 + mu^2)``, with ``zeta = B / (2 sqrt(I C))``.
  The paper's Table 6 value, 0.0504, is this ``mu``.
* The period is the mean time between successive extremes of the same sign (the damped period
  ``T_d = 2 pi / (w_n sqrt(1 - zeta^2))``); ``natural_period_s = T_d sqrt(1 - zeta^2)``.

Linear + quadratic damping from the decay (equivalent linearisation)
---------------------------------------------------------------------
Model: ``I xdd + B1 xd + B2 xd|xd| + C x = 0`` with ``I = M + A`` (kg, or kg m^2 for a rotation),
``C`` (N/m, or N m/rad), ``w_n = sqrt(C / I)``.  Over one half cycle of amplitude ``a`` the
motion is close to ``x = a cos(w t)``, ``0 <= w t <= pi``, with ``w = w_n`` (the damping changes
the frequency only at second order), so ``xd = -a w sin(w t)`` and the energy the dampers take
out of the oscillator in that half cycle is::

    E1 = int B1 xd^2 dt   = B1 a^2 w^2 int_0^{pi/w} sin^2(w t) dt   = (pi/2) B1 w a^2
    E2 = int B2 |xd|^3 dt = B2 a^3 w^3 int_0^{pi/w} |sin(w t)|^3 dt = (4/3) B2 w^2 a^3

(``int_0^pi sin^2 = pi/2``, ``int_0^pi sin^3 = 4/3``).  The linear damper ``B_eq`` that takes the
same energy, ``(pi/2) B_eq w a^2 = E1 + E2``, is::

    B_eq(a) = B1 + (8 / (3 pi)) w a B2

and dividing by the critical damping ``b_cr = 2 sqrt(I C) = 2 I w_n``::

    zeta_eq(a) = B1 / (2 sqrt(I C)) + (8 / (3 pi)) w a B2 / (2 I w_n)
               = zeta1 + (4 / (3 pi)) (B2 / I) a            (w = w_n)

So a straight line ``zeta(a) = p1 + p2 a`` fitted to the per-half-cycle ``zeta_n`` (from each
``mu_n``) against the half cycle's mean amplitude ``(a_n + a_{n+1}) / 2`` gives::

    zeta1 = p1,   B1 = 2 p1 sqrt(I C),   B2 = (3 pi / 4) I p2

Check on the amplitude used: for pure quadratic damping the energy balance gives
``da/dt = -(4 / (3 pi)) (B2 / I) w a^2``, i.e. ``1/a_{n+1} - 1/a_n = (4/3) B2 / I`` over a half cycle;
then ``ln(a_n / a_{n+1}) = pi zeta_eq((a_n + a_{n+1}) / 2)`` holds to second order in the
decrement (the error is ``v^3 / 6`` with ``v = (4/3)(B2/I) a_n``), so the arithmetic mean amplitude is
the right abscissa.  The fit is weighted by ``1 / (1/a_n^2 + 1/a_{n+1}^2)``, the inverse variance of
``mu_n`` when the amplitudes carry the same absolute noise; its standard errors are the usual
weighted least-squares ones scaled by the residual variance (successive ``mu_n`` share one
amplitude, so they are slightly optimistic).

Direct time-domain fit (``fit_ode=True``)
-----------------------------------------
Least squares (``scipy.optimize.least_squares``) of the record against the solution of
``ydd + b1 yd + b2 yd|yd| + w_n^2 y = 0`` (``b1 = B1/I`` in 1/s, ``b2 = B2/I`` in 1/U), integrated
with ``scipy.integrate.solve_ivp`` (DOP853) together with its sensitivity equations, which give the
exact Jacobian from one integration per iterate.  The unknowns are ``w_n``, ``b1``, ``b2``, the
initial condition ``(y0, yd0)`` at the first retained extreme and the mean; ``w_n`` is fixed to
``sqrt(C/I)`` when both ``inertia`` and ``stiffness`` are given.  ``b2 >= 0`` is imposed (a negative
quadratic damping blows up in finite time).  Standard errors come from the Jacobian,
``cov = s^2 (J^T J)^-1`` with ``s^2`` the residual variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize
from scipy.integrate import solve_ivp

from vtwin.base.errors import VtwinError
from vtwin.base.jsonsafe import json_safe

__all__ = [
    "DecayAnalysis",
    "DecayAnalysisError",
    "DecayODEFit",
    "DecayPeak",
    "QuadraticDampingFit",
    "analyse_decay",
]

_WINDOW_PERIODS = 1.0 / 8.0  # half-width of the parabola window around an extreme, in periods
_HYSTERESIS_SIGMAS = 3.0  # zero-crossing hysteresis, in noise standard deviations (pass 2)
_MIN_SAMPLES_PER_PERIOD = 6  # below this a parabola through 3 samples cannot locate an extreme


class DecayAnalysisError(VtwinError):
    """A free-decay record cannot be analysed (NaNs, bad time base, too few extremes, not decaying)."""


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class DecayPeak:
    """One extreme of the record (parabola-refined).

    Attributes
    ----------
    t_s : float
        Time of the extreme, s.
    value : float
        Value of the record at the extreme, U (mean included).
    amplitude : float
        ``|value - mean|``, U.
    """

    t_s: float
    value: float
    amplitude: float

    def as_dict(self) -> dict:
        return json_safe({"t_s": self.t_s, "value": self.value, "amplitude": self.amplitude})


@dataclass(frozen=True)
class QuadraticDampingFit:
    """Weighted straight line ``zeta(a) = p1 + p2 a`` through the per-half-cycle damping ratios.

    See the module docstring for the derivation (``p1 = zeta1``, ``p2 = 4 B2 / (3 pi I)``).
    Standard errors are NaN (``None`` in JSON) when only two half cycles are available.

    Attributes
    ----------
    p1, p1_se : float
        Linear damping ratio ``zeta1`` (-) and its standard error.
    p2, p2_se : float
        Slope of the damping ratio with amplitude, 1/U, and its standard error.
    n_half_cycles : int
        Number of ``(zeta_n, mean amplitude)`` points fitted.
    inertia, stiffness : float or None
        ``I = M + A`` (kg or kg m^2) and ``C`` (N/m or N m/rad) used for ``b1``, ``b2``; ``None`` when
        neither was given.  A missing one is derived from the measured natural frequency
        (``C = I w_n^2``); ``inertia_source`` / ``stiffness_source`` say which ("given" or "period").
    b1, b1_se : float or None
        Linear damping ``B1 = 2 p1 sqrt(I C)``, N s/m (heave) or N m s/rad (roll, pitch).
    b2, b2_se : float or None
        Quadratic damping ``B2 = (3 pi / 4) I p2``, N s^2/m^2 or N m s^2/rad^2.
    """

    p1: float
    p1_se: float
    p2: float
    p2_se: float
    n_half_cycles: int
    inertia: float | None = None
    stiffness: float | None = None
    inertia_source: str | None = None
    stiffness_source: str | None = None
    b1: float | None = None
    b1_se: float | None = None
    b2: float | None = None
    b2_se: float | None = None

    def as_dict(self) -> dict:
        return json_safe(dict(self.__dict__))


@dataclass(frozen=True)
class DecayODEFit:
    """Least-squares fit of ``ydd + b1 yd + b2 yd|yd| + w_n^2 y = 0`` to the record.

    Attributes
    ----------
    omega_n_rad_s : float
        Undamped natural frequency, rad/s (fixed to ``sqrt(C/I)`` when both were given).
    b1_over_inertia : float
        ``B1 / I``, 1/s.
    b2_over_inertia : float
        ``B2 / I``, 1/U (constrained >= 0).
    y0, yd0 : float
        Fitted displacement from the mean (U) and velocity (U/s) at ``t0_s``.
    mean : float
        Fitted equilibrium level, U.
    t0_s, t_end_s : float
        Fitted time window, s: from the first retained extreme to the last extreme above
        ``min_amplitude_fraction`` of the first (the noise floor does not shorten it: every sample
        counts in a least-squares fit).
    std_errors : dict
        Standard error of each of the above fitted quantities, same keys
        (0 for ``omega_n_rad_s`` when it was fixed).
    zeta1, zeta1_se : float
        Linear damping ratio ``b1 / (2 w_n)`` and its standard error.
    natural_period_s : float
        ``2 pi / w_n``, s.
    inertia, stiffness : float or None
        ``I`` and ``C`` when at least one was given (the other is ``C = I w_n^2`` with the fitted
        ``w_n``).
    b1, b1_se, b2, b2_se : float or None
        ``B1 = I b1`` and ``B2 = I b2`` with standard errors (units as in :class:`QuadraticDampingFit`).
    rms_residual : float
        Root-mean-square misfit, U.
    n_samples : int
        Number of samples fitted.
    n_evaluations : int
        Number of integrations of the ODE (one per least-squares iterate).
    """

    omega_n_rad_s: float
    b1_over_inertia: float
    b2_over_inertia: float
    y0: float
    yd0: float
    mean: float
    t0_s: float
    t_end_s: float
    std_errors: dict
    zeta1: float
    zeta1_se: float
    natural_period_s: float
    rms_residual: float
    n_samples: int
    n_evaluations: int
    inertia: float | None = None
    stiffness: float | None = None
    b1: float | None = None
    b1_se: float | None = None
    b2: float | None = None
    b2_se: float | None = None

    def as_dict(self) -> dict:
        return json_safe(dict(self.__dict__))


@dataclass(frozen=True)
class DecayAnalysis:
    """Result of :func:`analyse_decay` (record unit U: m or rad).

    Attributes
    ----------
    peaks : tuple of DecayPeak
        The retained extremes, alternating in sign, in time order.
    mean : float
        Equilibrium level the amplitudes are measured from, U.
    mean_source : str
        "given" or "estimated".
    period_s, period_std_s : float
        Mean and standard deviation of the times between successive same-sign extremes (damped
        period), s (std NaN with a single interval).
    natural_period_s : float
        Undamped estimate ``period_s sqrt(1 - zeta^2)``, s.
    log_decrement_mu, log_decrement_mu_std : float
        Mean and standard deviation of ``mu_n`` (``001_...`` Eq. 1), -.
    mu_n : tuple of float
        ``(1/pi) ln(a_n / a_{n+1})`` for each pair of successive extremes.
    damping_ratio : float
        ``zeta = mu / sqrt(1 + mu^2)``, fraction of critical.
    zeta_n : tuple of float
        Damping ratio of each half cycle, from ``mu_n``.
    half_cycle_amplitudes : tuple of float
        ``(a_n + a_{n+1}) / 2`` for each half cycle, U.
    quadratic_fit : QuadraticDampingFit
        ``zeta(a) = p1 + p2 a`` and, with ``inertia`` / ``stiffness``, ``B1`` and ``B2``.
    noise_std : float
        Noise standard deviation estimated from the residuals of a quartic through the samples
        around each extreme, U (0 when no window had more than 6 samples).
    amplitude_threshold : float
        Extremes from the first one below this amplitude on were dropped, U.
    n_skipped : int
        Leading extremes dropped by ``skip_first``.
    ode_fit : DecayODEFit or None
        The time-domain fit when asked for.
    """

    peaks: tuple
    mean: float
    mean_source: str
    period_s: float
    period_std_s: float
    natural_period_s: float
    log_decrement_mu: float
    log_decrement_mu_std: float
    mu_n: tuple
    damping_ratio: float
    zeta_n: tuple
    half_cycle_amplitudes: tuple
    quadratic_fit: QuadraticDampingFit
    noise_std: float
    amplitude_threshold: float
    n_skipped: int
    ode_fit: DecayODEFit | None = field(default=None)

    @property
    def amplitudes(self) -> np.ndarray:
        """Amplitudes of the retained extremes, U."""
        return np.array([p.amplitude for p in self.peaks])

    @property
    def peak_times_s(self) -> np.ndarray:
        """Times of the retained extremes, s."""
        return np.array([p.t_s for p in self.peaks])

    def as_dict(self) -> dict:
        """JSON-able dictionary (NaN as ``None``)."""
        d = dict(self.__dict__)
        d["peaks"] = [p.as_dict() for p in self.peaks]
        d["quadratic_fit"] = self.quadratic_fit.as_dict()
        d["ode_fit"] = None if self.ode_fit is None else self.ode_fit.as_dict()
        return json_safe(d)


# --------------------------------------------------------------------------- extremes

def _check_record(t, x) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise DecayAnalysisError(f"t and x must be 1-D arrays of the same length, got shapes {t.shape} and "
                                 f"{x.shape}")
    if t.size < 5:
        raise DecayAnalysisError(f"the record has {t.size} samples: a decay needs at least one and a half "
                                 "cycles of samples")
    for name, a in (("t", t), ("x", x)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise DecayAnalysisError(f"{name} has {bad.size} NaN/inf values (first at index {bad[0]}): "
                                     "remove or interpolate the gaps before the decay analysis")
    if float(np.ptp(x)) == 0.0:
        raise DecayAnalysisError("x is constant: there is no decay to analyse")
    steps = np.diff(t)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = bad[0]
        raise DecayAnalysisError(f"t is not strictly increasing at index {i + 1} (t = {t[i]:g} then {t[i + 1]:g} s): "
                                 "sort the record and drop duplicate time stamps")
    return t, x


def _half_cycle_extremes(y: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample index and sign of the largest |y| in each half cycle, half cycles split by a
    zero crossing with hysteresis ``h`` (the sign changes only when y passes the opposite level).
    Extremes on the first or last sample are dropped (not proven to be extremes)."""
    state = np.zeros(y.size, dtype=int)
    state[y > h] = 1
    state[y < -h] = -1
    last = np.where(state != 0, np.arange(y.size), -1)
    last = np.maximum.accumulate(last)
    filled = np.where(last >= 0, state[np.maximum(last, 0)], 0)
    edges = np.flatnonzero(np.diff(filled)) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [y.size]))
    idx, sgn = [], []
    for a, b in zip(starts, ends):
        s = filled[a]
        if s == 0:
            continue
        i = a + int(np.argmax(s * y[a:b]))
        if 0 < i < y.size - 1:
            idx.append(i)
            sgn.append(s)
    return np.array(idx, dtype=int), np.array(sgn, dtype=int)


def _refine(t, x, idx, sgn, half_width):
    """Parabola through the samples within ``half_width`` of each extreme (at least the 3 around it).

    Returns vertex times, vertex values, and the residual sum of squares and degrees of freedom of
    a quartic through the same windows (those with more than 6 samples), for the noise estimate.
    A parabola of the wrong curvature or with its vertex outside the samples falls back to the
    sample itself.
    """
    n = t.size
    tv = t[idx].astype(float).copy()
    xv = x[idx].astype(float).copy()
    ss, dof = 0.0, 0
    lo_all = np.minimum(np.searchsorted(t, t[idx] - half_width, side="left"), idx - 1)
    hi_all = np.maximum(np.searchsorted(t, t[idx] + half_width, side="right"), idx + 2)
    for k, (i, s) in enumerate(zip(idx, sgn)):
        lo, hi = max(int(lo_all[k]), 0), min(int(hi_all[k]), n)
        fit = _parabola(t, x, i, lo, hi, s)
        if fit is not None and hi - lo > 3:
            # re-centre the window on the vertex: the largest sample is often pushed there by noise
            tc = fit[0]
            lo2 = max(min(int(np.searchsorted(t, tc - half_width, side="left")), i - 1), 0)
            hi2 = min(max(int(np.searchsorted(t, tc + half_width, side="right")), i + 2), n)
            fit2 = _parabola(t, x, i, lo2, hi2, s, centre=tc, half_width=half_width)
            if fit2 is not None:
                fit, lo, hi = fit2, lo2, hi2
        if hi - lo > 6:
            # noise from a quartic through the same window (a parabola's own misfit of the
            # oscillation, ~5e-4 of the amplitude over +-1/8 period, would be taken for noise)
            tau = (t[lo:hi] - t[i]) / half_width
            v4 = np.vander(tau, 5)
            coef, *_ = np.linalg.lstsq(v4, x[lo:hi], rcond=None)
            r = x[lo:hi] - v4 @ coef
            ss += float(r @ r)
            dof += hi - lo - 5
        if fit is not None:
            tv[k], xv[k] = fit
    return tv, xv, ss, dof


def _parabola(t, x, i, lo, hi, s, centre=None, half_width=None):
    """Least-squares parabola through samples lo:hi; its vertex (t, x), or None when the curvature has
    the wrong sign or the vertex lies outside the samples.

    With ``centre`` and ``half_width`` the samples are weighted by ``1 - ((t - centre) / half_width)^2``
    (floored at 5 %), so that a sample entering or leaving the window as the sampling phase drifts
    moves the vertex continuously instead of by a jump."""
    tau = t[lo:hi] - t[i]
    scale = float(np.max(np.abs(tau)))
    u = tau / scale
    v = np.vander(u, 3)  # u^2, u, 1
    if centre is None:
        coef, *_ = np.linalg.lstsq(v, x[lo:hi], rcond=None)
    else:
        sw = np.sqrt(np.maximum(1.0 - ((t[lo:hi] - centre) / half_width) ** 2, 0.05))
        coef, *_ = np.linalg.lstsq(v * sw[:, None], x[lo:hi] * sw, rcond=None)
    c2, c1, c0 = coef
    if s * c2 >= 0:
        return None
    us = -c1 / (2.0 * c2)
    if not (u[0] <= us <= u[-1]):
        return None
    return t[i] + us * scale, c0 - c1 * c1 / (4.0 * c2)


def _find_extremes(t, x, m0, frac):
    """Two passes: hysteresis from the amplitude fraction, then from the noise estimate."""
    y = x - m0
    ymax = float(np.max(np.abs(y)))
    h = 0.5 * frac * ymax
    noise = 0.0
    for _ in range(2):
        idx, sgn = _half_cycle_extremes(y, h)
        if idx.size < 2:
            break
        # rough period from the leading extremes above 10 % of the largest (the tail may be noise)
        big = np.abs(y[idx]) >= 0.1 * float(np.max(np.abs(y[idx])))
        n_lead = max(int(np.argmin(big)) if not big.all() else idx.size, min(3, idx.size))
        period = 2.0 * float(np.median(np.diff(t[idx[:n_lead]])))
        dt = float(np.median(np.diff(t)))
        if period < _MIN_SAMPLES_PER_PERIOD * dt:
            raise DecayAnalysisError(f"the record has {period / dt:.1f} samples per period "
                                     f"(period ~{period:.3g} s, dt {dt:.3g} s): at least "
                                     f"{_MIN_SAMPLES_PER_PERIOD} are needed, record at a higher rate")
        # an extreme whose parabola window is cut by an end of the record is not trusted
        inside = (t[idx] - _WINDOW_PERIODS * period >= t[0]) & (t[idx] + _WINDOW_PERIODS * period <= t[-1])
        idx, sgn = idx[inside], sgn[inside]
        tv, xv, ss, dof = _refine(t, x, idx, sgn, _WINDOW_PERIODS * period)
        noise = math.sqrt(ss / dof) if dof > 0 else 0.0
        h_noise = _HYSTERESIS_SIGMAS * noise
        if h_noise <= h:
            return tv, xv, sgn, noise
        h = h_noise
    if idx.size < 2:
        return t[idx], x[idx], sgn, noise
    return tv, xv, sgn, noise


def _estimate_mean(xv, sgn, m0):
    """Equilibrium level that makes ln(amplitude) smoothest along the extremes.

    An offset ``e`` of the mean adds ``-s_n e / a_n`` to ``ln a_n``, which alternates in sign from
    one extreme to the next, whereas the envelope of a free decay is smooth (exactly linear in n for
    linear damping).  The level minimising the weighted sum of squared second differences of
    ``ln a_n`` removes the alternation.
    """
    if xv.size < 3:
        return m0
    lo = float(np.max(xv[sgn < 0]))
    hi = float(np.min(xv[sgn > 0]))
    if not lo < hi:
        return m0
    a0 = np.maximum(sgn * (xv - m0), 1e-300)
    w = 1.0 / (1.0 / a0[:-2] ** 2 + 4.0 / a0[1:-1] ** 2 + 1.0 / a0[2:] ** 2)

    def f(m):
        la = np.log(sgn * (xv - m))
        d2 = la[:-2] - 2.0 * la[1:-1] + la[2:]
        return float(np.sum(w * d2 * d2))

    span = hi - lo
    res = optimize.minimize_scalar(f, bounds=(lo + 1e-6 * span, hi - 1e-6 * span), method="bounded",
                                   options={"xatol": 1e-9 * span})
    return float(res.x) if res.success else m0


def _wls_line(x, y, w):
    """Weighted least squares y = p1 + p2 x; standard errors scaled by the residual variance."""
    a = np.column_stack([np.ones_like(x), x])
    sw = np.sqrt(w)
    p, *_ = np.linalg.lstsq(a * sw[:, None], y * sw, rcond=None)
    n = x.size
    if n > 2:
        r = (y - a @ p) * sw
        s2 = float(r @ r) / (n - 2)
        cov = s2 * np.linalg.inv((a * w[:, None]).T @ a)
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    else:
        se = np.array([np.nan, np.nan])
    return p, se


# --------------------------------------------------------------------------- ODE fit

class _DecayODE:
    """Integrates y'' + b1 y' + b2 y'|y'| + w^2 y = 0 with its sensitivities; caches the last iterate."""

    def __init__(self, t_eval, x_obs, t0, omega_fixed):
        self.t = t_eval
        self.x = x_obs
        self.t0 = t0
        self.omega_fixed = omega_fixed
        self.key = None
        self.nsolve = 0

    def _unpack(self, p):
        if self.omega_fixed is None:
            w, b1, b2, y0, v0, m = p
        else:
            w = self.omega_fixed
            b1, b2, y0, v0, m = p
        return w, b1, b2, y0, v0, m

    def _solve(self, p):
        key = p.tobytes()
        if key == self.key:
            return
        w, b1, b2, y0, v0, m = self._unpack(p)
        w2 = w * w

        def rhs(_t, s):
            y, v, sy0, sy1, sy2, sy3, sy4, sv0, sv1, sv2, sv3, sv4 = s.tolist()
            av = abs(v)
            k = b1 + 2.0 * b2 * av
            return [v, -b1 * v - b2 * v * av - w2 * y,
                    sv0, sv1, sv2, sv3, sv4,
                    -k * sv0 - w2 * sy0 - 2.0 * w * y,  # d/d omega
                    -k * sv1 - w2 * sy1 - v,  # d/d b1
                    -k * sv2 - w2 * sy2 - v * av,  # d/d b2
                    -k * sv3 - w2 * sy3,  # d/d y0
                    -k * sv4 - w2 * sy4]  # d/d v0

        s0 = [y0, v0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        scale = max(abs(y0), 1e-300)
        sol = solve_ivp(rhs, (self.t0, float(self.t[-1])), s0, method="DOP853", t_eval=self.t,
                        rtol=1e-8, atol=1e-10 * scale)
        self.nsolve += 1
        if sol.status != 0 or sol.y.shape[1] != self.t.size:
            raise DecayAnalysisError(f"the decay ODE could not be integrated ({sol.message}); "
                                     "use fit_ode=False or check the record")
        self.key = key
        self.res = m + sol.y[0] - self.x
        jac = np.column_stack([sol.y[2], sol.y[3], sol.y[4], sol.y[5], sol.y[6], np.ones(self.t.size)])
        self.jac = jac if self.omega_fixed is None else jac[:, 1:]

    def fun(self, p):
        self._solve(p)
        return self.res

    def jacobian(self, p):
        self._solve(p)
        return self.jac


def _fit_ode(t, x, t0, t1, guess, omega_fixed, inertia, stiffness):
    sel = (t >= t0) & (t <= t1)
    ode = _DecayODE(t[sel], x[sel], t0, omega_fixed)
    w0 = guess["omega"] if omega_fixed is None else omega_fixed
    p0 = [guess["b1"], guess["b2"], guess["y0"], 0.0, guess["mean"]]
    lb = [-w0, 0.0, -np.inf, -np.inf, -np.inf]
    ub = [4.0 * w0, np.inf, np.inf, np.inf, np.inf]
    if omega_fixed is None:
        p0, lb, ub = [w0] + p0, [0.5 * w0] + lb, [2.0 * w0] + ub
    p0 = np.clip(np.array(p0), lb, ub)
    res = optimize.least_squares(ode.fun, p0, jac=ode.jacobian, bounds=(lb, ub), method="trf",
                                 x_scale="jac", max_nfev=60)
    if res.status <= 0:
        raise DecayAnalysisError(f"the decay ODE fit did not converge ({res.message}); "
                                 "use fit_ode=False or check the record")
    p = res.x
    r = ode.fun(p)
    jac = ode.jacobian(p)
    n, k = jac.shape
    s2 = float(r @ r) / max(n - k, 1)
    cov = s2 * np.linalg.pinv(jac.T @ jac)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if omega_fixed is not None:
        p = np.concatenate(([omega_fixed], p))
        se = np.concatenate(([0.0], se))
        cov = np.pad(cov, ((1, 0), (1, 0)))
    w, b1, b2, y0, v0, m = (float(v) for v in p)
    names = ("omega_n_rad_s", "b1_over_inertia", "b2_over_inertia", "y0", "yd0", "mean")
    std = {nm: float(s) for nm, s in zip(names, se)}
    zeta1 = b1 / (2.0 * w)
    # zeta1 = b1 / (2 w): first-order propagation with the covariance of (w, b1)
    g = np.array([-b1 / (2.0 * w * w), 1.0 / (2.0 * w)])
    zeta1_se = float(math.sqrt(max(g @ cov[:2, :2] @ g, 0.0)))
    inertia_i, stiffness_c = inertia, stiffness
    if inertia_i is None and stiffness_c is not None:
        inertia_i = stiffness_c / (w * w)
    if inertia_i is not None and stiffness_c is None:
        stiffness_c = inertia_i * w * w
    extra = {}
    if inertia_i is not None:
        extra = {"inertia": inertia_i, "stiffness": stiffness_c,
                 "b1": inertia_i * b1, "b1_se": inertia_i * std["b1_over_inertia"],
                 "b2": inertia_i * b2, "b2_se": inertia_i * std["b2_over_inertia"]}
    return DecayODEFit(omega_n_rad_s=w, b1_over_inertia=b1, b2_over_inertia=b2, y0=y0, yd0=v0, mean=m,
                       t0_s=float(t0), t_end_s=float(ode.t[-1]), std_errors=std, zeta1=zeta1, zeta1_se=zeta1_se,
                       natural_period_s=2.0 * math.pi / w, rms_residual=float(math.sqrt(np.mean(r * r))),
                       n_samples=int(n), n_evaluations=ode.nsolve, **extra)


# --------------------------------------------------------------------------- analysis

def analyse_decay(t, x, *, mean: float | None = None, min_amplitude_fraction: float = 0.02,
                  skip_first: int = 0, inertia: float | None = None, stiffness: float | None = None,
                  fit_ode: bool = False, noise_floor: float = 20.0) -> DecayAnalysis:
    """Period, log decrement and linear + quadratic damping of a free-decay record.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times, s (uniform sampling not required).
    x : array_like, shape (n,)
        The decaying DOF, U (m for heave, rad for roll and pitch).
    mean : float, optional
        Equilibrium level, U.  By default it is estimated: first the mean of the last quarter of the
        record, then refined as the level that makes ``ln(amplitude)`` smooth along the extremes
        (an offset makes it alternate), which also works on a record that has not settled.
    min_amplitude_fraction : float
        Extremes are kept from the first one (after ``skip_first``) up to, not including, the first
        whose amplitude is below this fraction of the first amplitude, 0 < f < 1.
    skip_first : int
        Number of leading extremes to ignore (e.g. the release, when the record starts with a hold).
    inertia : float, optional
        ``I = M + A`` of the DOF, kg (heave) or kg m^2 (roll, pitch), for ``B1`` and ``B2``.
    stiffness : float, optional
        Restoring coefficient ``C``, N/m or N m/rad.  With only one of ``inertia`` / ``stiffness``
        the other follows from the measured natural frequency.
    fit_ode : bool
        Also fit the decay ODE in the time domain (module docstring); a 300 s record at 20 Hz takes
        well under 2 s.
    noise_floor : float
        Extremes are also dropped from the first one below ``noise_floor`` times the noise standard
        deviation estimated around the extremes (0 disables).  The mean of ``mu_n`` telescopes to
        ``ln(a_first / a_last) / (pi N)``, so its error is set by the last amplitude: at 20 sigma
        (amplitude error ~0.3 sigma) 1 % noise costs about 1 % on ``zeta``; at 10 sigma about 2 %.

    Returns
    -------
    DecayAnalysis

    Raises
    ------
    DecayAnalysisError
        NaN/inf samples, non-increasing ``t``, fewer than 6 samples per period, fewer than 3
        extremes above the threshold, or a record that grows (``mu <= 0``).

    Notes
    -----
    Extremes: half cycles are split by the crossings of the mean (with a hysteresis of half the
    amplitude fraction, raised to 3 noise standard deviations when the record is noisy); the largest
    sample of each is refined by a parabola through the 3 samples around it, or, when the extreme is
    sampled more finely, the least-squares parabola through the samples within 1/8 of a period of
    it (window re-centred once on the vertex), so that period and amplitudes do not depend on the
    sample rate and noise is averaged.  The parabola's misfit of the cosine over that window biases
    every amplitude by the same factor, which cancels in ``a_n / a_{n+1}``.  Extremes whose window
    is cut by an end of the record are dropped (e.g. the release sample).  The
    linear + quadratic damping derivation (energy balance over a half cycle) is in the module
    docstring: ``zeta_eq(a) = zeta1 + (4 / (3 pi)) (B2 / I) a``.
    """
    t, x = _check_record(t, x)
    if not 0.0 < min_amplitude_fraction < 1.0:
        raise DecayAnalysisError(f"min_amplitude_fraction = {min_amplitude_fraction!r}: it must be in (0, 1)")
    if int(skip_first) != skip_first or skip_first < 0:
        raise DecayAnalysisError(f"skip_first = {skip_first!r}: it must be a non-negative integer")
    skip_first = int(skip_first)
    for name, v in (("inertia", inertia), ("stiffness", stiffness)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise DecayAnalysisError(f"{name} = {v!r}: it must be a positive finite number (or None)")
    if mean is not None and not math.isfinite(mean):
        raise DecayAnalysisError(f"mean = {mean!r}: it must be finite (or None to estimate it)")
    if not noise_floor >= 0:
        raise DecayAnalysisError(f"noise_floor = {noise_floor!r}: it must be >= 0")

    if mean is not None and not float(np.min(x)) < mean < float(np.max(x)):
        raise DecayAnalysisError(f"mean = {mean:.6g} is outside the record's range [{np.min(x):.6g}, "
                                 f"{np.max(x):.6g}]: give the equilibrium level, or None to estimate it")
    m0 = float(mean) if mean is not None else float(np.mean(x[t >= t[0] + 0.75 * (t[-1] - t[0])]))
    tv, xv, sgn, noise = _find_extremes(t, x, m0, min_amplitude_fraction)
    tv, xv, sgn = tv[skip_first:], xv[skip_first:], sgn[skip_first:]

    def leading_run(a, thr):
        below = np.flatnonzero(~(a >= thr))
        return int(below[0]) if below.size else a.size

    def retained(m):
        a = sgn * (xv - m)
        if a.size == 0:
            return 0, a, 0.0
        thr = max(min_amplitude_fraction * a[0], noise_floor * noise)
        return leading_run(a, thr), a, thr

    if mean is None:
        n_keep, _, _ = retained(m0)
        m = _estimate_mean(xv[:n_keep], sgn[:n_keep], m0) if n_keep >= 3 else m0
    else:
        m = m0
    n_keep, amp, thr = retained(m)
    # the ODE fit uses every sample, so its window ends with the amplitude fraction, not the noise floor
    n_ode = leading_run(amp, min_amplitude_fraction * amp[0]) if amp.size else 0
    t_ode_end = float(tv[max(n_ode, n_keep) - 1]) if max(n_ode, n_keep) > 0 else float(t[-1])
    if n_keep < 3:
        raise DecayAnalysisError(f"found {n_keep} extremes with an amplitude above {thr:.3g} (after skipping "
                                 f"{skip_first}): at least 3 (one and a half cycles) are needed; give a longer "
                                 "record, a smaller skip_first or min_amplitude_fraction")
    tv, xv, amp = tv[:n_keep], xv[:n_keep], amp[:n_keep]

    mu_n = np.log(amp[:-1] / amp[1:]) / math.pi
    mu = float(np.mean(mu_n))
    if not mu > 0:
        raise DecayAnalysisError(f"mean log decrement mu = {mu:.4g} <= 0: the record grows: not a free decay, "
                                 "or the sign convention of the mean is wrong")
    mu_std = float(np.std(mu_n, ddof=1)) if mu_n.size > 1 else math.nan
    zeta = mu / math.sqrt(1.0 + mu * mu)
    intervals = tv[2:] - tv[:-2]
    period = float(np.mean(intervals))
    period_std = float(np.std(intervals, ddof=1)) if intervals.size > 1 else math.nan
    t_nat = period * math.sqrt(1.0 - zeta * zeta)
    omega_n = 2.0 * math.pi / t_nat

    # zeta(a) = p1 + p2 a, weighted by the inverse variance of mu_n under constant amplitude noise
    zeta_n = mu_n / np.sqrt(1.0 + mu_n * mu_n)
    abar = 0.5 * (amp[:-1] + amp[1:])
    w = 1.0 / (1.0 / amp[:-1] ** 2 + 1.0 / amp[1:] ** 2)
    (p1, p2), (p1_se, p2_se) = _wls_line(abar, zeta_n, w)
    qfit = {"p1": float(p1), "p1_se": float(p1_se), "p2": float(p2), "p2_se": float(p2_se),
            "n_half_cycles": int(zeta_n.size)}
    if inertia is not None or stiffness is not None:
        i_val = inertia if inertia is not None else stiffness / omega_n**2
        c_val = stiffness if stiffness is not None else inertia * omega_n**2
        sqrt_ic = math.sqrt(i_val * c_val)
        qfit.update(inertia=float(i_val), stiffness=float(c_val),
                    inertia_source="given" if inertia is not None else "period",
                    stiffness_source="given" if stiffness is not None else "period",
                    b1=2.0 * p1 * sqrt_ic, b1_se=2.0 * p1_se * sqrt_ic,
                    b2=0.75 * math.pi * i_val * p2, b2_se=0.75 * math.pi * i_val * p2_se)
    quadratic_fit = QuadraticDampingFit(**qfit)

    ode = None
    if fit_ode:
        omega_fixed = math.sqrt(stiffness / inertia) if (inertia is not None and stiffness is not None) else None
        guess = {"omega": omega_n, "b1": 2.0 * omega_n * (p1 if p1 > 0 else zeta),
                 "b2": 0.75 * math.pi * max(float(p2), 0.0), "y0": float(xv[0] - m), "mean": m}
        ode = _fit_ode(t, x, float(tv[0]), t_ode_end, guess, omega_fixed, inertia, stiffness)

    peaks = tuple(DecayPeak(float(ti), float(xi), float(ai)) for ti, xi, ai in zip(tv, xv, amp))
    return DecayAnalysis(peaks=peaks, mean=m, mean_source="given" if mean is not None else "estimated",
                         period_s=period, period_std_s=period_std, natural_period_s=t_nat,
                         log_decrement_mu=mu, log_decrement_mu_std=mu_std, mu_n=tuple(float(v) for v in mu_n),
                         damping_ratio=zeta, zeta_n=tuple(float(v) for v in zeta_n),
                         half_cycle_amplitudes=tuple(float(v) for v in abar), quadratic_fit=quadratic_fit,
                         noise_std=float(noise), amplitude_threshold=float(thr), n_skipped=skip_first, ode_fit=ode)
