"""Short-term statistics of a narrow-band response: from its spectrum or a time series.

Definitions (used by every function here)
------------------------------------------
* The response x(t) is a zero-mean (after removing the record mean) stationary
  Gaussian process with standard deviation ``sigma = sqrt(m0)``, in the response's
  unit U (m, rad, m/s^2, ...).
* An **amplitude** is a *single* amplitude, crest-to-mean: the height of a maximum
  above the mean level (half a crest-to-trough height for a narrow-band signal).
* For a narrow-band process the amplitudes are Rayleigh distributed with parameter
  ``sigma`` (van Kessel & van der Velde, Eq. 9-10: ``f(a) = a/sigma^2 exp(-a^2/2sigma^2)``,
  ``P(A > a) = exp(-a^2/2sigma^2)``; their "sigma, its standard deviation" is the
  standard deviation of the *process*, not of the amplitudes, which is
  ``sigma sqrt(2 - pi/2) = 0.655 sigma``).
* "Mean of the highest 1/n": the mean of the amplitudes above the level exceeded by
  a fraction 1/n of them.  For the Rayleigh law this level is ``a_n = sigma sqrt(2 ln n)``
  and the mean is the exact conditional mean ``E[A | A > a_n]``:
  2.00215, 2.54547, 3.33647, 3.96967 times sigma for n = 3, 10, 100, 1000
  (the often-quoted "2.0027" for n = 3 is not what the formula gives).
* **significant** is the spectral definition ``2 sqrt(m0)`` = Hm0 / 2 (2 sigma), as in
  ``Hs = 4 sqrt(m0)``; ``one_3`` is the mean of the highest third (Rayleigh-exact
  from a spectrum, counted from a time series), 0.11 % larger for a Rayleigh law.
* The most probable maximum of N Rayleigh amplitudes is ``sigma sqrt(2 ln N)``, with
  ``N = duration / Tz`` (Tz the mean zero-up-crossing period).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

from vtwin.signals.spectra import spectral_moment

__all__ = [
    "SpectralStatistics",
    "TimeSeriesStatistics",
    "count_amplitudes",
    "narrowband",
    "rayleigh_exceedance",
    "rayleigh_mean_above",
    "rayleigh_mean_highest",
    "rayleigh_pdf",
    "spectral_statistics",
    "time_series_statistics",
]

_FRACTIONS = (3, 10, 100, 1000)


# --------------------------------------------------------------------------- Rayleigh

def _check_sigma(sigma):
    sigma = np.asarray(sigma, dtype=float)
    if np.any(~(sigma > 0)):
        raise ValueError("sigma must be > 0")
    return sigma


def rayleigh_pdf(a, sigma):
    """Rayleigh probability density of amplitudes (van Kessel & van der Velde Eq. 9).

    Parameters
    ----------
    a : array_like
        Single amplitudes, U (0 density below 0).
    sigma : float or array_like
        Standard deviation of the underlying process, U.

    Returns
    -------
    numpy.ndarray
        ``a / sigma^2 exp(-a^2 / (2 sigma^2))`` in 1/U.
    """
    a = np.asarray(a, dtype=float)
    sigma = _check_sigma(sigma)
    return np.where(a >= 0, a / sigma**2 * np.exp(-(a**2) / (2.0 * sigma**2)), 0.0)


def rayleigh_exceedance(a, sigma):
    """Probability that an amplitude exceeds ``a`` (van Kessel & van der Velde Eq. 10).

    Parameters
    ----------
    a : array_like
        Threshold single amplitudes, U.
    sigma : float or array_like
        Standard deviation of the underlying process, U.

    Returns
    -------
    numpy.ndarray
        ``exp(-a^2 / (2 sigma^2))`` for a >= 0, 1 below.
    """
    a = np.asarray(a, dtype=float)
    sigma = _check_sigma(sigma)
    return np.where(a >= 0, np.exp(-(a**2) / (2.0 * sigma**2)), 1.0)


def rayleigh_mean_above(a, sigma):
    """Conditional mean ``E[A | A > a]`` of Rayleigh amplitudes, U.

    ``a + sigma sqrt(pi/2) exp(a^2 / 2 sigma^2) erfc(a / (sigma sqrt 2))``, evaluated
    with the scaled complementary error function (no overflow for large a).

    Parameters
    ----------
    a : array_like
        Threshold, U (>= 0).
    sigma : float or array_like
        Standard deviation of the underlying process, U.
    """
    a = np.asarray(a, dtype=float)
    sigma = _check_sigma(sigma)
    if np.any(a < 0):
        raise ValueError("threshold must be >= 0")
    z = a / (sigma * np.sqrt(2.0))
    return a + sigma * np.sqrt(np.pi / 2.0) * special.erfcx(z)


def rayleigh_mean_highest(n, sigma):
    """Mean of the highest 1/n of Rayleigh amplitudes (exact), U.

    ``E[A | A > a_n]`` with ``a_n = sigma sqrt(2 ln n)``, the level exceeded with
    probability 1/n.  2.00215 sigma for n = 3.

    Parameters
    ----------
    n : float or array_like
        Fraction denominator (>= 1; 3 gives the mean of the highest third).
    sigma : float or array_like
        Standard deviation of the underlying process, U.
    """
    n = np.asarray(n, dtype=float)
    if np.any(n < 1):
        raise ValueError("n must be >= 1")
    sigma = _check_sigma(sigma)
    return rayleigh_mean_above(sigma * np.sqrt(2.0 * np.log(n)), sigma)


def _most_probable_max(sigma: float, n_cycles: float) -> float:
    return float(sigma * np.sqrt(2.0 * np.log(n_cycles))) if n_cycles > 1 else float("nan")


def narrowband(omega, s, exposure_s: float) -> tuple[float, float, float]:
    """(sigma, Tz, most probable maximum in ``exposure_s``) of a one-sided spectrum ``s`` on ``omega``, with
    trapezoidal moments (those of :mod:`vtwin.ops.operability`'s predictions, so that the operations modules
    agree with them exactly; :func:`spectral_statistics` uses cell widths).  Tz is NaN without variance;
    the maximum is 0 for a zero spectrum and NaN when the exposure is shorter than one Tz."""
    om = np.asarray(omega, float)
    s = np.asarray(s, float)
    m0 = float(np.trapezoid(s, om))
    m2 = float(np.trapezoid(om ** 2 * s, om))
    sigma = float(np.sqrt(max(m0, 0.0)))
    tz = float(2 * np.pi * np.sqrt(m0 / m2)) if m0 > 0 and m2 > 0 else float("nan")
    if sigma == 0.0:
        return sigma, tz, 0.0
    return sigma, tz, _most_probable_max(sigma, exposure_s / tz) if np.isfinite(tz) else float("nan")


# --------------------------------------------------------------------------- spectrum

@dataclass(frozen=True)
class SpectralStatistics:
    """Short-term statistics of a response computed from its spectrum.

    Amplitudes are single amplitudes (crest-to-mean) in the response's unit U;
    see the module docstring for the exact definitions.

    Attributes
    ----------
    m0, m1, m2, m4 : float
        Spectral moments, U^2 (rad/s)^n.
    sigma : float
        ``sqrt(m0)``, U.
    tz : float
        Mean zero-up-crossing period ``2 pi sqrt(m0/m2)``, s.
    tm01 : float
        Mean period ``2 pi m0/m1``, s.
    tc : float
        Mean crest (maxima) period ``2 pi sqrt(m2/m4)``, s.
    tp : float
        Period of the largest grid value of S, s (grid resolution).
    epsilon : float
        Cartwright-Longuet-Higgins bandwidth ``sqrt(1 - m2^2/(m0 m4))`` (0 = narrow band).
    significant : float
        ``2 sqrt(m0)``, U -- the spectral significant amplitude (Hm0/2).
    one_3, one_10, one_100, one_1000 : float
        Exact Rayleigh mean of the highest 1/3, 1/10, 1/100, 1/1000 amplitudes, U.
    duration_s : float
        Exposure duration, s.
    n_cycles : float
        ``duration_s / tz``.
    most_probable_max : float
        ``sigma sqrt(2 ln n_cycles)``, U.
    expected_max : float
        ``sigma (sqrt(2 ln N) + 0.5772 / sqrt(2 ln N))`` (asymptotic mean of the maximum), U.
    """

    m0: float
    m1: float
    m2: float
    m4: float
    sigma: float
    tz: float
    tm01: float
    tc: float
    tp: float
    epsilon: float
    significant: float
    one_3: float
    one_10: float
    one_100: float
    one_1000: float
    duration_s: float
    n_cycles: float
    most_probable_max: float
    expected_max: float


def spectral_statistics(omega, s, *, duration_s: float = 3 * 3600.0) -> SpectralStatistics:
    """Rayleigh short-term statistics of a response from its one-sided spectrum.

    Parameters
    ----------
    omega : array_like
        Increasing angular frequencies, rad/s.
    s : array_like
        Response spectral density, U^2 s/rad, one-sided, on ``omega``.
    duration_s : float
        Exposure duration for the maxima, s (default 3 h).

    Returns
    -------
    SpectralStatistics
        The Rayleigh law assumes a narrow band; check ``epsilon`` (for epsilon
        approaching 1 the maxima are no longer Rayleigh, but amplitudes counted
        per zero-up-crossing remain close to it).
    """
    omega = np.asarray(omega, dtype=float)
    s = np.asarray(s, dtype=float)
    if duration_s <= 0:
        raise ValueError("duration_s must be > 0")
    m0, m1, m2, m4 = (spectral_moment(omega, s, n) for n in (0, 1, 2, 4))
    if not m0 > 0 or not m2 > 0:
        raise ValueError("spectrum has no energy (m0 or m2 is 0)")
    sigma = float(np.sqrt(m0))
    tz = float(2.0 * np.pi * np.sqrt(m0 / m2))
    n_cycles = duration_s / tz
    root = np.sqrt(2.0 * np.log(n_cycles)) if n_cycles > 1 else np.nan
    means = [float(rayleigh_mean_highest(n, sigma)) for n in _FRACTIONS]
    return SpectralStatistics(
        m0=m0, m1=m1, m2=m2, m4=m4, sigma=sigma, tz=tz,
        tm01=float(2.0 * np.pi * m0 / m1),
        tc=float(2.0 * np.pi * np.sqrt(m2 / m4)) if m4 > 0 else float("nan"),
        tp=float(2.0 * np.pi / omega[np.argmax(s)]),
        epsilon=float(np.sqrt(max(0.0, 1.0 - m2**2 / (m0 * m4)))) if m4 > 0 else float("nan"),
        significant=2.0 * sigma,
        one_3=means[0], one_10=means[1], one_100=means[2], one_1000=means[3],
        duration_s=float(duration_s), n_cycles=float(n_cycles),
        most_probable_max=_most_probable_max(sigma, n_cycles),
        expected_max=float(sigma * (root + np.euler_gamma / root)),
    )


# --------------------------------------------------------------------------- time series

def _check_series(t, x):
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.shape != x.shape:
        raise ValueError("t and x must be 1-D arrays of equal length")
    if t.size < 3:
        raise ValueError("need at least 3 samples")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if not np.all(np.isfinite(x)):
        raise ValueError("x contains NaN or inf")
    return t, x


def up_crossings(x0: np.ndarray) -> np.ndarray:
    """Indices i with x0[i] < 0 <= x0[i+1] (zero-up-crossing between samples i and i+1)."""
    return np.flatnonzero((x0[:-1] < 0) & (x0[1:] >= 0))


def count_amplitudes(t, x, *, method: str = "zero_up") -> np.ndarray:
    """Single amplitudes (crest heights above the record mean) counted in a time series.

    Parameters
    ----------
    t : array_like
        Strictly increasing times, s.
    x : array_like
        Signal, U.
    method : {"zero_up", "peaks"}
        ``"zero_up"``: one amplitude per complete zero-up-crossing interval (between
        consecutive up-crossings of the mean): the maximum of x - mean in it; the
        partial waves before the first and after the last crossing are dropped.
        ``"peaks"``: every local maximum lying above the mean (also the small
        riding crests of a broad-band signal).

    Returns
    -------
    numpy.ndarray
        Amplitudes in U, in time order.  Sampled maxima underestimate the true
        crest by at most a fraction (omega dt)^2 / 8 for a component at omega.
    """
    t, x = _check_series(t, x)
    x0 = x - x.mean()
    if method == "zero_up":
        up = up_crossings(x0)
        if up.size < 2:
            return np.empty(0)
        # segment k of reduceat spans samples up[k]+1 .. up[k+1] (inclusive);
        # the last segment runs to the end of the record (partial wave): dropped
        return np.maximum.reduceat(x0, up + 1)[:-1]
    if method == "peaks":
        i = np.flatnonzero((x0[1:-1] > x0[:-2]) & (x0[1:-1] >= x0[2:]) & (x0[1:-1] > 0)) + 1
        return x0[i]
    raise ValueError(f"method must be 'zero_up' or 'peaks', got {method!r}")


@dataclass(frozen=True)
class TimeSeriesStatistics:
    """Short-term statistics counted in a time series (fields parallel :class:`SpectralStatistics`).

    Attributes
    ----------
    method : str
        Amplitude counting method (:func:`count_amplitudes`).
    n_amplitudes : int
        Number of counted amplitudes.
    mean : float
        Record mean (removed before counting), U.
    sigma : float
        Standard deviation of the record, U.
    tz : float
        Mean zero-up-crossing period from the crossing times, s.
    significant : float
        ``2 sigma``, U -- the spectral-style significant amplitude.
    one_3, one_10, one_100, one_1000 : float
        Mean of the highest floor(N/n) counted amplitudes, U (NaN if floor(N/n) = 0).
        ``one_3`` is the counted significant amplitude.
    max_observed : float
        Largest counted amplitude, U.
    record_s : float
        Record length t[-1] - t[0], s.
    duration_s : float
        Duration used for ``most_probable_max``, s (the record length by default).
    n_cycles : float
        ``duration_s / tz``.
    most_probable_max : float
        ``sigma sqrt(2 ln n_cycles)``, U (Rayleigh extrapolation from sigma and tz).
    """

    method: str
    n_amplitudes: int
    mean: float
    sigma: float
    tz: float
    significant: float
    one_3: float
    one_10: float
    one_100: float
    one_1000: float
    max_observed: float
    record_s: float
    duration_s: float
    n_cycles: float
    most_probable_max: float


def _mean_highest(amps_desc: np.ndarray, n: int) -> float:
    k = amps_desc.size // n
    return float(amps_desc[:k].mean()) if k > 0 else float("nan")


def time_series_statistics(t, x, *, duration_s: float | None = None,
                           method: str = "zero_up") -> TimeSeriesStatistics:
    """Short-term statistics of a response by counting its amplitudes.

    Parameters
    ----------
    t : array_like
        Strictly increasing times, s.
    x : array_like
        Signal, U.
    duration_s : float, optional
        Exposure duration for ``most_probable_max``, s; the record length if None.
    method : {"zero_up", "peaks"}
        Amplitude counting, see :func:`count_amplitudes`.

    Returns
    -------
    TimeSeriesStatistics
    """
    t, x = _check_series(t, x)
    amps = np.sort(count_amplitudes(t, x, method=method))[::-1]
    x0 = x - x.mean()
    sigma = float(x0.std())
    up = up_crossings(x0)
    if up.size >= 2:
        # linear interpolation of the crossing instants
        tc = t[up] - x0[up] * (t[up + 1] - t[up]) / (x0[up + 1] - x0[up])
        tz = float((tc[-1] - tc[0]) / (up.size - 1))
    else:
        tz = float("nan")
    record = float(t[-1] - t[0])
    duration = record if duration_s is None else float(duration_s)
    if duration <= 0:
        raise ValueError("duration_s must be > 0")
    n_cycles = duration / tz if np.isfinite(tz) else float("nan")
    return TimeSeriesStatistics(
        method=method, n_amplitudes=int(amps.size), mean=float(x.mean()), sigma=sigma, tz=tz,
        significant=2.0 * sigma,
        one_3=_mean_highest(amps, 3), one_10=_mean_highest(amps, 10),
        one_100=_mean_highest(amps, 100), one_1000=_mean_highest(amps, 1000),
        max_observed=float(amps[0]) if amps.size else float("nan"),
        record_s=record, duration_s=duration, n_cycles=float(n_cycles),
        most_probable_max=_most_probable_max(sigma, n_cycles) if np.isfinite(n_cycles) else float("nan"),
    )
