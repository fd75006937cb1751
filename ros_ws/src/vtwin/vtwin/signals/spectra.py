"""Wave spectra, directional spreading and random-phase wave components.

Conventions (``docs/conventions.md``)
-------------------------------------
* Frequencies are angular, ``omega`` in rad/s.
* Every spectrum is **one-sided and per rad/s**: ``S(omega)`` in m^2 s/rad for a
  wave elevation in m, with ``m0 = integral_0^inf S domega = Hs^2 / 16``
  (``Hs = Hm0 = 4 sqrt(m0)``).  A spectrum per Hz is ``S_f(f) = 2 pi S(omega)``.
* Directions are directions of wave *propagation*, rad, from +x towards +y
  (pi = head seas), as in :mod:`vtwin.hydro.hydrodb`.
* Phasors follow ``Re(A e^{-i omega t})``: a component with complex amplitude
  ``A = a e^{i phi}`` has elevation ``a cos(omega t - phi)`` at the origin.

Sources
-------
JONSWAP with Goda's alpha and sigma = 0.07 / 0.09, the trapezoidal white-noise
spectrum (1.4, 1.8, 8, 10 rad/s at model scale, 0.22 m^2 s/rad for Hs = 2.1 m
full scale, scale 1:35): Xiahou et al., Appl. Sci. 2025, 15, 12701, §2.4
(``../shared/reference/001_d0cec220d5bc6832.txt``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
from scipy import integrate, special

__all__ = [
    "PAPER_WHITE_NOISE_CORNERS",
    "PAPER_SCALE",
    "WaveComponents",
    "cos2s_density",
    "direction_grid",
    "froude_scale_frequency",
    "froude_scale_spectrum",
    "goda_alpha",
    "jonswap",
    "jonswap_alpha",
    "pierson_moskowitz",
    "spectral_moment",
    "spreading_cos2s",
    "trapezoid_level",
    "trapezoid_white_noise",
    "wave_components",
]

PAPER_WHITE_NOISE_CORNERS = (1.4, 1.8, 8.0, 10.0)
"""Corner frequencies (rad/s, *model scale*) of the white-noise target spectrum of
Xiahou et al. 2025 §2.4: rising ramp 1.4-1.8, flat 1.8-8, falling ramp 8-10."""

PAPER_SCALE = 35.0
"""Geometric scale ratio lambda = L_full / L_model of the Xiahou et al. model tests."""

_PM_C = 1.25  # the 5/4 in exp(-5/4 (omega_p/omega)^4)


# --------------------------------------------------------------------------- helpers

def _as_omega(omega) -> np.ndarray:
    omega = np.asarray(omega, dtype=float)
    if np.any(omega < 0) or not np.all(np.isfinite(omega)):
        raise ValueError("omega must be finite and >= 0 (rad/s)")
    return omega


def _check_positive(**kw):
    for name, value in kw.items():
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")


def _pm_shape(x: np.ndarray) -> np.ndarray:
    """Unit-area Pierson-Moskowitz shape in x = omega / omega_p: 5 x^-5 exp(-1.25 x^-4).

    Exactly zero at x = 0 (the limit), so no inf * 0 appears.
    """
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    pos = x > 0
    xp = x[pos]
    with np.errstate(over="ignore", under="ignore"):
        out[pos] = 5.0 * xp**-5 * np.exp(-_PM_C * xp**-4)
    return out


def _peak_factor(x: np.ndarray, gamma: float, sigma_a: float, sigma_b: float) -> np.ndarray:
    """gamma ** exp(-(x - 1)^2 / (2 sigma^2)), sigma_a for x <= 1, sigma_b above."""
    sigma = np.where(x <= 1.0, sigma_a, sigma_b)
    return gamma ** np.exp(-((x - 1.0) ** 2) / (2.0 * sigma**2))


@lru_cache(maxsize=128)
def _jonswap_shape_integral(gamma: float, sigma_a: float, sigma_b: float) -> float:
    """Integral over x in (0, inf) of the PM shape times the peak factor (= 1 for gamma = 1).

    Computed by adaptive quadrature split at the peak (relative accuracy ~1e-13),
    independent of any caller's frequency grid; cached per (gamma, sigma_a, sigma_b).
    """
    if gamma == 1.0:
        return 1.0

    def f(x):
        return float(_pm_shape(np.array([x]))[0] * _peak_factor(np.array([x]), gamma, sigma_a, sigma_b)[0])

    # Below x = 0.2 the integrand is < 5 * 0.2^-5 * exp(-1.25 * 625) ~ 1e-335: zero.
    lo, _ = integrate.quad(f, 0.2, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)
    hi, _ = integrate.quad(f, 1.0, np.inf, epsabs=0.0, epsrel=1e-13, limit=200)
    return lo + hi


def goda_alpha(gamma: float) -> float:
    """Goda's approximation of the JONSWAP alpha for given Hs and Tp (dimensionless).

    ``alpha = 0.0624 / (0.230 + 0.0336 gamma - 0.185 / (1.9 + gamma))``, the form of
    Xiahou et al. 2025 §2.4, with ``S(f) = alpha Hs^2 Tp^-4 f^-5 exp(-1.25 (Tp f)^-4) gamma^r``.
    The same alpha multiplies ``Hs^2 omega_p^4 omega^-5 ...`` in the per-rad/s form.

    Goda's original (1988) expression carries a further factor (1.094 - 0.01915 ln gamma);
    it refers to H_1/3 from zero-crossing analysis, not Hm0 = 4 sqrt(m0), and would
    overestimate m0 by 9.3 % (gamma = 1) / 6.8 % (gamma = 3.3) here, so it is not used.
    """
    _check_positive(gamma=gamma)
    return 0.0624 / (0.230 + 0.0336 * gamma - 0.185 / (1.9 + gamma))


def jonswap_alpha(gamma: float, *, sigma_a: float = 0.07, sigma_b: float = 0.09) -> float:
    """The alpha that makes the JONSWAP variance exactly Hs^2 / 16 (dimensionless).

    ``alpha = (5/16) / I(gamma, sigma_a, sigma_b)`` with ``I`` the integral of the
    unit-area PM shape times the peak-enhancement factor (:func:`jonswap`).
    """
    _check_positive(gamma=gamma, sigma_a=sigma_a, sigma_b=sigma_b)
    return (5.0 / 16.0) / _jonswap_shape_integral(float(gamma), float(sigma_a), float(sigma_b))


# --------------------------------------------------------------------------- spectra

def jonswap(omega, hs: float, tp: float, gamma: float = 3.3, *, sigma_a: float = 0.07,
            sigma_b: float = 0.09, normalise: str = "exact") -> np.ndarray:
    """JONSWAP wave spectrum, one-sided, per rad/s.

    ``S(omega) = alpha Hs^2 omega_p^4 omega^-5 exp(-1.25 (omega_p/omega)^4) gamma^r``,
    ``r = exp(-(omega - omega_p)^2 / (2 sigma^2 omega_p^2))``, ``omega_p = 2 pi / tp``,
    ``sigma = sigma_a`` for ``omega <= omega_p`` else ``sigma_b``.  The peak is at
    ``omega_p`` exactly.

    Parameters
    ----------
    omega : array_like
        Angular frequencies, rad/s, >= 0 (S(0) = 0).
    hs : float
        Significant wave height Hm0 = 4 sqrt(m0), m.
    tp : float
        Peak period, s.
    gamma : float, default 3.3
        Peak-enhancement factor (1 gives Pierson-Moskowitz).
    sigma_a, sigma_b : float, default 0.07, 0.09
        Peak widths below / above the peak (dimensionless).
    normalise : {"exact", "goda"}
        ``"exact"``: alpha from :func:`jonswap_alpha`, so the integral over 0..inf
        is Hs^2/16 to ~1e-13 (normalising integral computed once per
        (gamma, sigma_a, sigma_b) by adaptive quadrature, not on the caller's grid).
        ``"goda"``: Goda's alpha (:func:`goda_alpha`) as in Xiahou et al. §2.4.
        Measured against exact (sigma 0.07/0.09): alpha is low by 0.064 % for
        gamma = 1 (0.31230 vs 5/16), 0.416 % for gamma = 2, 0.262 % for gamma = 3.3
        (0.204387 vs 0.204925), 0.026 % for gamma = 5; m0 is low by the same
        fraction, Hs by half of it.

    Returns
    -------
    numpy.ndarray
        Spectral density in m^2 s/rad, one-sided, same shape as ``omega``.
    """
    omega = _as_omega(omega)
    _check_positive(hs=hs, tp=tp, gamma=gamma, sigma_a=sigma_a, sigma_b=sigma_b)
    if normalise == "exact":
        alpha = jonswap_alpha(gamma, sigma_a=sigma_a, sigma_b=sigma_b)
    elif normalise == "goda":
        alpha = goda_alpha(gamma)
    else:
        raise ValueError(f"normalise must be 'exact' or 'goda', got {normalise!r}")
    wp = 2.0 * np.pi / tp
    x = omega / wp
    # alpha Hs^2 wp^4 omega^-5 exp(...) = (alpha / 5) Hs^2 / wp * pm_shape(x)
    return (alpha / 5.0) * hs**2 / wp * _pm_shape(x) * _peak_factor(x, gamma, sigma_a, sigma_b)


def pierson_moskowitz(omega, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectrum (JONSWAP with gamma = 1), closed form.

    ``S(omega) = (5/16) Hs^2 omega_p^4 omega^-5 exp(-1.25 (omega_p/omega)^4)``; its
    integral over 0..inf is exactly Hs^2/16 and its peak is at ``omega_p = 2 pi / tp``.

    Parameters
    ----------
    omega : array_like
        Angular frequencies, rad/s, >= 0.
    hs : float
        Significant wave height Hm0, m.
    tp : float
        Peak period, s.

    Returns
    -------
    numpy.ndarray
        Spectral density in m^2 s/rad, one-sided.
    """
    omega = _as_omega(omega)
    _check_positive(hs=hs, tp=tp)
    wp = 2.0 * np.pi / tp
    return (hs**2 / 16.0) / wp * _pm_shape(omega / wp)


def _check_corners(omega_corners) -> tuple[float, float, float, float]:
    c = tuple(float(v) for v in omega_corners)
    if len(c) != 4 or not (0 <= c[0] <= c[1] < c[2] <= c[3]) or not np.all(np.isfinite(c)):
        raise ValueError(f"omega_corners must be 4 rad/s values w1 <= w2 < w3 <= w4, got {omega_corners!r}")
    return c  # type: ignore[return-value]


def trapezoid_level(hs: float, *, omega_corners=PAPER_WHITE_NOISE_CORNERS) -> float:
    """Flat level of the trapezoidal white-noise spectrum, m^2 s/rad.

    The trapezoid's area is ``S0 (w3 + w4 - w1 - w2) / 2``; setting it to Hs^2/16
    gives ``S0 = Hs^2 / (8 (w3 + w4 - w1 - w2))``.

    Parameters
    ----------
    hs : float
        Significant wave height Hm0 at the scale of ``omega_corners``, m.
    omega_corners : 4 floats, rad/s
        (w1, w2, w3, w4): zero below w1, linear to S0 at w2, flat to w3, linear to 0 at w4.
    """
    _check_positive(hs=hs)
    w1, w2, w3, w4 = _check_corners(omega_corners)
    return hs**2 / (8.0 * (w3 + w4 - w1 - w2))


def trapezoid_white_noise(omega, hs: float, *, omega_corners=PAPER_WHITE_NOISE_CORNERS) -> np.ndarray:
    """Trapezoidal 'white-noise' spectrum of model-basin RAO tests, one-sided, per rad/s.

    Flat at :func:`trapezoid_level` between w2 and w3, linear ramps w1-w2 and w3-w4,
    zero outside; the integral is exactly Hs^2/16.  The default corners are the
    paper's *model-scale* ones (:data:`PAPER_WHITE_NOISE_CORNERS`); for full scale
    pass ``froude_scale_frequency(PAPER_WHITE_NOISE_CORNERS, scale=35)`` and a
    full-scale Hs (the paper's Hs = 2.1 m gives S0 = 0.2203 m^2 s/rad, the paper's 0.22).

    Parameters
    ----------
    omega : array_like
        Angular frequencies, rad/s.
    hs : float
        Significant wave height Hm0, m, at the same scale as the corners.
    omega_corners : 4 floats, rad/s
        (w1, w2, w3, w4).

    Returns
    -------
    numpy.ndarray
        Spectral density in m^2 s/rad, one-sided.
    """
    omega = _as_omega(omega)
    w1, w2, w3, w4 = _check_corners(omega_corners)
    s0 = trapezoid_level(hs, omega_corners=(w1, w2, w3, w4))
    # np.interp is exactly the piecewise-linear trapezoid (zero outside [w1, w4]).
    return s0 * np.interp(omega, [w1, w2, w3, w4], [0.0 if w1 < w2 else 1.0, 1.0, 1.0, 0.0 if w3 < w4 else 1.0],
                          left=0.0, right=0.0)


def froude_scale_frequency(omega, *, scale: float):
    """Angular frequencies at another scale under Froude similarity, rad/s.

    Parameters
    ----------
    omega : array_like
        Angular frequencies at the original scale, rad/s.
    scale : float
        Length ratio lambda = L_target / L_original (35 for model -> full scale of a
        1:35 model; 1/35 for full -> model).

    Returns
    -------
    numpy.ndarray or tuple
        ``omega / sqrt(scale)``; a tuple if a tuple was given (e.g. corners).
    """
    _check_positive(scale=scale)
    out = np.asarray(omega, dtype=float) / np.sqrt(scale)
    return tuple(float(v) for v in out) if isinstance(omega, tuple) else out


def froude_scale_spectrum(omega, s, *, scale: float):
    """A wave spectrum at another scale under Froude similarity.

    Lengths scale by lambda, time by sqrt(lambda): omega -> omega / sqrt(lambda) and
    S -> S lambda^2.5 (m^2 s/rad), so m0 -> m0 lambda^2 and Hs -> Hs lambda.

    Parameters
    ----------
    omega : array_like
        Angular frequencies at the original scale, rad/s.
    s : array_like
        Spectral density at the original scale, m^2 s/rad, one-sided.
    scale : float
        Length ratio lambda = L_target / L_original (use 1/lambda for the way back).

    Returns
    -------
    omega_scaled : numpy.ndarray
        rad/s.
    s_scaled : numpy.ndarray
        m^2 s/rad, one-sided.
    """
    _check_positive(scale=scale)
    return (np.asarray(omega, dtype=float) / np.sqrt(scale),
            np.asarray(s, dtype=float) * scale**2.5)


# --------------------------------------------------------------------------- spreading

def _wrap(angle):
    """Angle wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def cos2s_density(directions, mean_direction: float, s: float) -> np.ndarray:
    """Continuous cos-2s (Longuet-Higgins) spreading density, 1/rad.

    ``D(theta) = C(s) cos^{2s}((theta - theta_m) / 2)``, ``C(s) = Gamma(s+1) /
    (2 sqrt(pi) Gamma(s+1/2))``, integrating to 1 over any 2 pi interval.
    (The half-angle form; DNV's ``cos^n(theta - theta_m)`` on +-pi/2 is a different
    function.)

    Parameters
    ----------
    directions : array_like
        Propagation directions, rad.
    mean_direction : float
        Mean propagation direction, rad.
    s : float
        Spreading exponent (> 0; larger is narrower; s = 1 is very broad).
    """
    _check_positive(s=s)
    c = np.exp(special.gammaln(s + 1.0) - special.gammaln(s + 0.5)) / (2.0 * np.sqrt(np.pi))
    half = 0.5 * _wrap(np.asarray(directions, dtype=float) - mean_direction)
    return c * np.cos(half) ** (2.0 * s)


def direction_grid(mean_direction: float, *, n: int = 15, half_width: float = np.pi) -> np.ndarray:
    """n equally spaced propagation directions symmetric about the mean, rad.

    The directions are the midpoints of n equal cells covering
    ``mean_direction +- half_width`` (n odd includes the mean itself).  Use with
    :func:`spreading_cos2s`.

    Parameters
    ----------
    mean_direction : float
        rad.
    n : int
        Number of directions (>= 1).
    half_width : float
        Half the covered sector, rad (pi = all directions).
    """
    if n < 1:
        raise ValueError("n must be >= 1")
    _check_positive(half_width=half_width)
    d = 2.0 * half_width / n
    return mean_direction + (np.arange(n) - (n - 1) / 2.0) * d


def spreading_cos2s(directions, mean_direction: float, s: float) -> np.ndarray:
    """Discrete cos-2s spreading weights for a set of directions; they sum to 1.

    ``w_i = D(theta_i) dtheta_i / sum_j D(theta_j) dtheta_j`` with D from
    :func:`cos2s_density` and ``dtheta_i`` the width of the cell around theta_i
    (bounded by midpoints to the neighbours, end cells mirrored; all equal on a
    uniform grid such as :func:`direction_grid`'s, whose weights are then symmetric
    about the mean).  The variance of direction i is ``w_i m0``.

    Parameters
    ----------
    directions : array_like
        Increasing propagation directions, rad (not wrapped; span <= 2 pi).
    mean_direction : float
        Mean propagation direction, rad.
    s : float
        Spreading exponent (> 0).

    Returns
    -------
    numpy.ndarray
        Dimensionless weights, same length as ``directions``, sum 1.
    """
    th = np.atleast_1d(np.asarray(directions, dtype=float))
    if th.ndim != 1:
        raise ValueError("directions must be 1-D")
    if th.size > 1 and (np.any(np.diff(th) <= 0) or th[-1] - th[0] > 2.0 * np.pi + 1e-12):
        raise ValueError("directions must be strictly increasing and span at most 2 pi")
    w = cos2s_density(th, mean_direction, s) * _cell_widths(th)
    total = w.sum()
    if not total > 0:
        raise ValueError("no direction carries energy (all at the opposite of the mean direction?)")
    return w / total


def _cell_widths(x: np.ndarray) -> np.ndarray:
    """Widths of cells bounded by midpoints between points, end cells mirrored."""
    if x.size == 1:
        return np.ones(1)
    mid = 0.5 * (x[1:] + x[:-1])
    edges = np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])
    return np.diff(edges)


# --------------------------------------------------------------------------- moments

def spectral_moment(omega, s, n: int) -> float:
    """n-th spectral moment ``m_n = integral omega^n S(omega) domega`` (trapezoidal rule).

    Parameters
    ----------
    omega : array_like
        Increasing angular frequencies, rad/s.
    s : array_like
        One-sided spectral density per rad/s (unit U^2 s/rad for a signal in U).
    n : int
        Order (0, 1, 2, 4, ...).

    Returns
    -------
    float
        m_n in U^2 (rad/s)^n.  Accuracy is that of the trapezoidal rule on the
        given grid; the part of the spectrum outside the grid is not counted.
    """
    omega = np.asarray(omega, dtype=float)
    s = np.asarray(s, dtype=float)
    if omega.shape != s.shape or omega.ndim != 1:
        raise ValueError("omega and s must be 1-D arrays of equal length")
    if np.any(np.diff(omega) <= 0):
        raise ValueError("omega must be strictly increasing")
    return float(np.trapezoid(omega**n * s, omega))


# --------------------------------------------------------------------------- components

@dataclass(frozen=True)
class WaveComponents:
    """Random-phase harmonic components of a long-crested sea at the origin.

    Attributes
    ----------
    omega : (n,) ndarray
        Component angular frequencies, rad/s.
    amplitude : (n,) ndarray
        Single amplitudes a_i, m.
    phase : (n,) ndarray
        Phases phi_i, rad, uniform on [0, 2 pi).
    d_omega : (n,) ndarray
        Frequency bin widths, rad/s.
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    d_omega: np.ndarray

    @property
    def complex_amplitude(self) -> np.ndarray:
        """``a e^{i phi}`` (m), the phasor of each component in the ``Re(A e^{-i omega t})`` convention."""
        return self.amplitude * np.exp(1j * self.phase)

    @property
    def variance(self) -> float:
        """Ensemble variance ``sum a_i^2 / 2`` of the elevation, m^2."""
        return float(0.5 * np.sum(self.amplitude**2))

    def elevation(self, t, *, chunk: int = 4096) -> np.ndarray:
        """Wave elevation at the origin, ``eta(t) = sum a_i cos(omega_i t - phi_i)``, m.

        Parameters
        ----------
        t : array_like
            Times, s.
        chunk : int
            Times evaluated per block (bounds memory to chunk x n components).
        """
        t = np.asarray(t, dtype=float)
        flat = t.ravel()
        out = np.empty_like(flat)
        for start in range(0, flat.size, chunk):
            tt = flat[start:start + chunk]
            out[start:start + chunk] = np.cos(np.outer(tt, self.omega) - self.phase) @ self.amplitude
        return out.reshape(t.shape)


def wave_components(spectrum: Callable | np.ndarray, omega_grid, *, seed,
                    random_amplitudes: bool = False) -> WaveComponents:
    """Random-phase components realising a wave spectrum.

    Each grid frequency omega_i represents the bin between the midpoints to its
    neighbours (end bins mirrored; all equal to the spacing on a uniform grid).

    * ``random_amplitudes=False`` (default, "deterministic spectral amplitude"):
      ``a_i = sqrt(2 S(omega_i) d_omega_i)``.  The ensemble variance is exactly
      ``sum S_i d_omega_i`` (the midpoint-rule m0) and the realised spectrum
      matches the target in every bin -- what a wave basin calibrates to, and
      why it is the default.  The price: the record repeats after 2 pi / d_omega and
      its short-record statistics vary less than those of a real sea.
    * ``random_amplitudes=True``: ``a_i`` Rayleigh-distributed with
      ``E[a_i^2] = 2 S_i d_omega_i`` (equivalently Gaussian real and imaginary
      parts), so the record is a true sample of a Gaussian process (Tucker,
      Challenor & Carter 1984); its variance scatters around m0.

    Phases are drawn first from ``numpy.random.default_rng(seed)``, so the same seed
    gives the same phases with either amplitude model.

    Parameters
    ----------
    spectrum : callable or array_like
        ``S(omega)`` (a function of rad/s returning m^2 s/rad, e.g.
        ``lambda w: jonswap(w, 2.0, 8.0)``) or its values on ``omega_grid``.
    omega_grid : array_like
        Strictly increasing component frequencies, rad/s, > 0.
    seed : int, numpy.random.SeedSequence or numpy.random.Generator
        Random seed (keyword-only, no default: realisations are reproducible).
    random_amplitudes : bool
        See above.

    Returns
    -------
    WaveComponents
    """
    w = np.asarray(omega_grid, dtype=float)
    if w.ndim != 1 or w.size < 1 or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("omega_grid must be 1-D, positive and strictly increasing (rad/s)")
    s = np.asarray(spectrum(w) if callable(spectrum) else spectrum, dtype=float)
    if s.shape != w.shape:
        raise ValueError(f"spectrum values have shape {s.shape}, omega_grid {w.shape}")
    if np.any(s < 0) or not np.all(np.isfinite(s)):
        raise ValueError("spectral density must be finite and >= 0")
    dw = _cell_widths(w)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=w.size)
    if random_amplitudes:
        amp = rng.rayleigh(scale=np.sqrt(s * dw))
    else:
        amp = np.sqrt(2.0 * s * dw)
    return WaveComponents(omega=w, amplitude=amp, phase=phase, d_omega=dw)
