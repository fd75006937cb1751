"""Exceedance statistics of response amplitudes against the Rayleigh law (van Kessel & van der Velde, Figs. 11-13).

A linear response in a Gaussian sea is a Gaussian process; if it is narrow-banded (roll is) its
single amplitudes are Rayleigh distributed with the process standard deviation ``sigma``
(:mod:`vtwin.signals.statistics`).  A hull whose restoring changes with the roll angle (the wider top section
of the Dual Draft vessel) bends the exceedance curve away from the Rayleigh line at large amplitudes:
this module measures how far, in which direction, and what it means for the expected maximum.

Definitions
-----------
* **Amplitudes** are single amplitudes above the record mean, counted by
  :func:`vtwin.signals.statistics.count_amplitudes` (``"zero_up"``: the crest of each zero-up-crossing
  cycle; ``"peaks"``: every local maximum above the mean).  ``sigma = std(x)`` of the same record.
* **Empirical exceedance**: the j-th largest of N amplitudes is given ``P = j / (N + 1)`` (Weibull
  plotting position).  It is the expected exceedance probability of that order statistic,
  ``E[1 - F(A_(j))] = j / (N + 1)`` whatever F is, so it is unbiased and never 0 or 1 (usable on
  a log axis and on Weibull paper); it is also what :func:`vtwin.diagnosis.diagnose_plots.plot_exceedance`
  uses.
* **Weibull tail**: ``P(A > a) = exp(-(a / a_c)^k)``; Rayleigh is ``k = 2``, ``a_c = sigma sqrt 2``.
  It is fitted to the upper ``tail_fraction`` of the amplitudes (default the upper half: the part of
  Figs. 12-13 where the departures show; the lower part of ``"peaks"`` holds the small riding
  crests of a broad-band signal, which are not Rayleigh even for a linear response) by rank
  regression on Weibull paper: ``log a_(j) = log a_c + (1/k) log(-log P_j)``, least squares with
  ``log a`` as the dependent variable (the amplitudes are the random quantity, the plotting
  positions are fixed; regressing the other way round is biased when the points scatter).  This is
  the engineer's Weibull-paper fit: the fitted line is the straight line through the plotted
  points, level and slope together, with no assumption on the amplitudes below the threshold.
* **Shape uncertainty**: circular moving-block bootstrap of the amplitude sequence (``n_boot``
  resamples, blocks of ``L`` consecutive amplitudes), refitting the tail each time.  The regression
  slope ``b = 1/k`` is the quantity with a near-symmetric sampling distribution (k itself is
  skewed and unbounded: a clipped record gives b -> 0, k -> inf), so ``inv_k_std`` is half the
  16-84 % inter-percentile range of the bootstrap slopes and ``k_std = inv_k_std k^2`` (delta
  method; only a display figure when k is far from 2).  Blocks are used because the
  amplitudes of a narrow-band process are *not* independent: they come in wave groups whose length
  grows as the bandwidth shrinks; ``L = max(ceil(N^(1/3)), first lag where the amplitude
  autocorrelation drops below 0.1)``, at most N/5.  An iid bootstrap or the asymptotic iid standard
  error would understate the uncertainty of a lightly damped roll record.
* **Verdict** (per counting method): ``"rayleigh"`` if ``|1/k - 1/2| <= 3 inv_k_std`` (for k near
  2 the same as ``|k - 2| <= 3 k_std``), else
  ``"heavier_than_rayleigh"`` (k < 2: large amplitudes more frequent than Rayleigh, a softening
  restoring) or ``"lighter_than_rayleigh"`` (k > 2: large amplitudes suppressed, a stiffening or
  clipped restoring, e.g. the Dual Draft top section immersing).  Three bootstrap standard errors,
  not two: on simulated 3 h Gaussian narrow-band records (Gaussian-shaped spectra at 0.5 rad/s of
  std 0.02, 0.04 and 0.08 rad/s, 30 seeds each) the fit is unbiased (mean k 2.00-2.02) but the
  block bootstrap understates the seed-to-seed scatter of k by 5-25 %; with this rule the verdict
  was ``"rayleigh"`` for all 60 records tried (0.02 and 0.04 rad/s), with ``|k - 2| <= 2 k_std``
  for 55 of them.
* **Most probable maximum (MPM)** in an exposure of N amplitudes: the characteristic largest value
  ``a_N`` with ``N P(A > a_N) = 1``, i.e. ``a_c (ln N)^(1/k)``; for Rayleigh ``sigma sqrt(2 ln N)``,
  the formula of :mod:`vtwin.signals.statistics`.  It is the mode of the asymptotic (Gumbel) distribution
  of the largest of N independent amplitudes.  The exact mode of that distribution, density
  ``N F^(N-1) f``, solves ``(N - 1) / (e^z - 1) = 1 - (k - 1) / (k z)`` with ``z = (a/a_c)^k``, i.e.
  ``z = ln N + (k - 1) / (k ln N) + O(1/N, 1/ln^2 N)``: 0.55 % above ``a_N`` for Rayleigh at N = 860
  (:func:`weibull_most_probable_max` with ``exact=True``).  The reported MPMs use ``a_N`` so that
  the Weibull MPM with ``k = 2``, ``a_c = sigma sqrt 2`` equals the Rayleigh one.
  Rayleigh: ``N = exposure / Tz`` (Tz the mean zero-up-crossing period of the record).  Weibull:
  ``N = exposure x (counted amplitudes per second)``, the number of amplitudes of the fitted kind in
  the exposure (``1/Tz`` per second for ``"zero_up"``, the peak rate for ``"peaks"``).
* **Kolmogorov-Smirnov** statistic ``D = sup |F_N(a) - F_R(a)|`` of all N amplitudes against the
  Rayleigh CDF with the record's sigma, and the 5 % critical value of the exact one-sample KS
  distribution for N (``scipy.stats.kstwo``).  The critical value assumes N independent
  amplitudes; the amplitudes of a narrow-band process are correlated (wave groups), so the
  effective N is smaller and the test rejects too often: treat D above the critical value as a
  flag, the verdict as the decision.  ``"peaks"`` amplitudes of a broad-band record are not
  Rayleigh at small amplitudes (riding crests), so their D is large even for a linear response.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, stats

from vtwin.base.errors import VtwinError
from vtwin.signals.statistics import (count_amplitudes, rayleigh_exceedance, rayleigh_mean_highest, rayleigh_pdf,
                         time_series_statistics)

__all__ = [
    "ExceedanceError",
    "WeibullFit",
    "MethodExceedance",
    "ExceedanceResult",
    "exceedance_analysis",
    "fit_weibull_tail",
    "weibull_exceedance",
    "weibull_most_probable_max",
    "plot_exceedance_analysis",
]

METHODS = ("zero_up", "peaks")
MIN_AMPLITUDES = 20
MIN_TAIL = 10
_Z_VERDICT = 3.0  # verdict threshold in bootstrap standard errors (module docstring)
_METHOD_WORDS = {"zero_up": "zero-up-crossing cycles", "peaks": "peaks above the mean"}


class ExceedanceError(VtwinError, ValueError):
    """A record cannot give exceedance statistics (too short, NaN, constant, bad time base, bad option)."""


# ----------------------------------------------------------------------------------------- Weibull
def weibull_exceedance(a, scale, shape):
    """Weibull probability of exceedance ``exp(-(a / scale)^shape)`` (1 below 0).

    Parameters
    ----------
    a : array_like
        Amplitudes, U.
    scale : float
        ``a_c``, U (> 0); ``sigma sqrt 2`` for Rayleigh.
    shape : float
        ``k`` (> 0); 2 for Rayleigh.
    """
    a = np.asarray(a, dtype=float)
    if not (scale > 0 and shape > 0):
        raise ExceedanceError(f"Weibull scale and shape must be > 0, got scale={scale}, shape={shape}")
    return np.where(a > 0, np.exp(-np.power(np.clip(a, 0, None) / scale, shape)), 1.0)


def weibull_most_probable_max(n, scale, shape, *, exact: bool = False) -> float:
    """Most probable largest of ``n`` independent Weibull amplitudes, U.

    Parameters
    ----------
    n : float
        Number of amplitudes in the exposure (> 1).
    scale, shape : float
        Weibull ``a_c`` (U) and ``k`` of ``P(A > a) = exp(-(a / a_c)^k)``.
    exact : bool, optional
        False (default): the characteristic largest value ``a_c (ln n)^(1/k)`` (``n P(A > a) = 1``;
        the mode of the asymptotic Gumbel law; ``sigma sqrt(2 ln n)`` for Rayleigh).  True: the exact
        mode of the density ``n F^(n-1) f`` of the maximum, from
        ``(n - 1) / (e^z - 1) = 1 - (k - 1) / (k z)``, ``z = (a / a_c)^k`` (module docstring).

    Returns
    -------
    float
        The most probable maximum, U; NaN for n <= 1 (no maximum to speak of).
    """
    n = float(n)
    if not (scale > 0 and shape > 0):
        raise ExceedanceError(f"Weibull scale and shape must be > 0, got scale={scale}, shape={shape}")
    if not n > 1 or not np.isfinite(shape):
        return float("nan") if not n > 1 else float(scale)
    if not exact:
        return float(scale * math.log(n) ** (1.0 / shape))
    k = float(shape)

    def g(z):
        return (n - 1.0) / math.expm1(z) - 1.0 + (k - 1.0) / (k * z)

    lo, hi = 1e-12, math.log(n) + 50.0
    if g(lo) <= 0:  # k < 1 and tiny n: the density of the maximum is largest at 0
        return 0.0
    z = optimize.brentq(g, lo, hi, xtol=1e-14, rtol=1e-14)
    return float(scale * z ** (1.0 / k))


@dataclass(frozen=True)
class WeibullFit:
    """Weibull tail ``P(A > a) = exp(-(a / scale)^shape_k)`` fitted to the upper amplitudes.

    Attributes
    ----------
    shape_k : float
        Shape k (2 = Rayleigh; inf if the tail amplitudes are all equal, e.g. clipped).
    scale : float
        Scale a_c, U.
    k_std : float
        Standard error of k, ``inv_k_std k^2`` (delta method).
    inv_k_std : float
        Block-bootstrap standard error of 1/k (half the 16-84 % range of the bootstrap slopes).
    threshold : float
        Smallest amplitude in the fit, U.
    n_tail : int
        Amplitudes in the fit.
    block_length : int
        Bootstrap block length, amplitudes.
    n_boot : int
        Bootstrap resamples.
    """

    shape_k: float
    scale: float
    k_std: float
    inv_k_std: float
    threshold: float
    n_tail: int
    block_length: int
    n_boot: int


def _rrx(log_a: np.ndarray, x: np.ndarray):
    """Rank regression on X, ``log a = c + b x`` along the last axis: (k = 1/b (inf if b <= 0), a_c = e^c)."""
    xm = x.mean()
    dx = x - xm
    ym = log_a.mean(axis=-1)
    b = ((log_a - ym[..., None]) * dx).sum(axis=-1) / (dx * dx).sum()
    c = ym - b * xm
    with np.errstate(divide="ignore"):
        k = np.where(b > 0, 1.0 / np.where(b > 0, b, 1.0), np.inf)
    return k, np.exp(c)


def _block_length(a: np.ndarray) -> int:
    n = a.size
    d = a - a.mean()
    var = float(d @ d)
    lag = 1
    if var > 0:
        max_lag = max(1, n // 5)
        while lag < max_lag and float(d[:-lag] @ d[lag:]) / var >= 0.1:
            lag += 1
    return int(min(max(math.ceil(n ** (1.0 / 3.0)), lag), max(1, n // 5)))


def fit_weibull_tail(amplitudes, *, tail_fraction: float = 0.5, n_boot: int = 400, seed: int = 0) -> WeibullFit:
    """Fit a 2-parameter Weibull exceedance to the largest amplitudes (module docstring: method, errors).

    Parameters
    ----------
    amplitudes : array_like
        Amplitudes in time order (the order matters for the block bootstrap), U.
    tail_fraction : float, optional
        Fraction of the amplitudes, the largest, used in the fit (0 < f <= 1; default the upper half).
    n_boot : int, optional
        Block-bootstrap resamples for ``k_std`` (>= 20).
    seed : int, optional
        Seed of the bootstrap (results are reproducible).

    Returns
    -------
    WeibullFit
    """
    a = np.asarray(amplitudes, dtype=float)
    n = a.size
    if not 0 < tail_fraction <= 1:
        raise ExceedanceError(f"tail_fraction must be in (0, 1], got {tail_fraction}: e.g. 0.5 fits the upper half")
    if n_boot < 20:
        raise ExceedanceError(f"n_boot must be >= 20 for a usable standard error, got {n_boot}")
    n_tail = int(math.floor(tail_fraction * n))
    if n_tail < MIN_TAIL:
        raise ExceedanceError(f"the Weibull tail would hold {n_tail} amplitudes ({tail_fraction} of {n}); it needs "
                              f">= {MIN_TAIL}: raise tail_fraction or give a longer record")
    desc = np.sort(a)[::-1]
    if not desc[n_tail - 1] > 0:
        raise ExceedanceError("the upper amplitudes include values <= 0: the signal is almost constant; lower "
                              "tail_fraction or check the channel")
    x = np.log(-np.log(np.arange(1, n_tail + 1) / (n + 1.0)))
    k, ac = _rrx(np.log(desc[:n_tail]), x)
    L = _block_length(a)
    rng = np.random.default_rng(seed)
    n_blocks = -(-n // L)
    starts = rng.integers(0, n, size=(n_boot, n_blocks))
    idx = ((starts[:, :, None] + np.arange(L)) % n).reshape(n_boot, -1)[:, :n]
    boot = -np.sort(-a[idx], axis=1)[:, :n_tail]
    if np.any(boot <= 0):
        boot = np.clip(boot, desc[n_tail - 1] * 1e-6, None)
    kb, _ = _rrx(np.log(boot), x)
    q16, q84 = np.percentile(1.0 / kb, [16.0, 84.0])  # slopes b = 1/k (1/inf = 0)
    inv_k_std = float(0.5 * (q84 - q16))
    k_std = inv_k_std * float(k) ** 2 if np.isfinite(k) else float("inf")
    return WeibullFit(shape_k=float(k), scale=float(ac), k_std=k_std, inv_k_std=inv_k_std,
                      threshold=float(desc[n_tail - 1]),
                      n_tail=n_tail, block_length=L, n_boot=int(n_boot))


# ----------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class MethodExceedance:
    """Exceedance statistics of the amplitudes of one counting method.

    Attributes
    ----------
    method : str
        ``"zero_up"`` or ``"peaks"`` (:func:`vtwin.signals.statistics.count_amplitudes`).
    n_amplitudes : int
        Counted amplitudes N.
    amplitude_rate_hz : float
        Amplitudes per second of record (1/Tz for ``"zero_up"``).
    bin_edges : numpy.ndarray (n_bins + 1,)
        Histogram bin edges, U (0 to the largest amplitude).
    bin_centres : numpy.ndarray (n_bins,)
        Bin centres, U.
    density : numpy.ndarray (n_bins,)
        Empirical probability density (integrates to 1), 1/U.
    rayleigh_density : numpy.ndarray (n_bins,)
        Rayleigh density with the record's sigma at the bin centres, 1/U.
    amplitude : numpy.ndarray (N,)
        Amplitudes sorted ascending, U.
    probability : numpy.ndarray (N,)
        Empirical P(A > amplitude): Weibull plotting position j/(N+1), j the rank from the top.
    rayleigh_probability : numpy.ndarray (N,)
        Rayleigh P(A > amplitude) with the record's sigma.
    weibull : WeibullFit
        Tail fit.
    n_exposure : float
        Amplitudes of this kind in the exposure (exposure x amplitude rate).
    rayleigh_mpm : float
        ``sigma sqrt(2 ln(exposure / Tz))``, U.
    weibull_mpm : float
        ``a_c (ln n_exposure)^(1/k)``, U.
    observed_max : float
        Largest counted amplitude of the record, U.
    rayleigh_mpm_record : float
        Rayleigh MPM for the record's own length (compare with ``observed_max``), U.
    quantile_ratio_p01 : float
        Empirical amplitude exceeded with P = 0.01 over the Rayleigh one ``sigma sqrt(2 ln 100)``
        (NaN if N < 99); > 1 heavier, < 1 lighter than Rayleigh.
    one_10_ratio : float
        Mean of the highest N/10 amplitudes over its Rayleigh value 2.54547 sigma.
    ks_statistic : float
        Kolmogorov-Smirnov D of the amplitudes against the Rayleigh CDF.
    ks_critical_5pct : float
        5 % critical value of D for N independent amplitudes (see the module docstring).
    verdict : str
        ``"rayleigh"``, ``"heavier_than_rayleigh"`` or ``"lighter_than_rayleigh"``.
    """

    method: str
    n_amplitudes: int
    amplitude_rate_hz: float
    bin_edges: np.ndarray
    bin_centres: np.ndarray
    density: np.ndarray
    rayleigh_density: np.ndarray
    amplitude: np.ndarray
    probability: np.ndarray
    rayleigh_probability: np.ndarray
    weibull: WeibullFit
    n_exposure: float
    rayleigh_mpm: float
    weibull_mpm: float
    observed_max: float
    rayleigh_mpm_record: float
    quantile_ratio_p01: float
    one_10_ratio: float
    ks_statistic: float
    ks_critical_5pct: float
    verdict: str

    def to_json(self, *, scale: float = 1.0, max_points: int | None = None) -> dict:
        """JSON-ready dict; amplitudes (and the scale a_c) multiplied by ``scale``, densities divided.

        ``max_points`` thins the exceedance curve to about that many points, log-uniform in rank
        from the top (every point of the tail is kept until the spacing exceeds one rank).
        """
        amp, prob = self.amplitude, self.probability
        if max_points is not None and amp.size > max_points:
            ranks = np.unique(np.round(np.geomspace(1, amp.size, int(max_points))).astype(int))
            sel = amp.size - ranks  # rank j from the top sits at ascending index N - j
            amp, prob = amp[sel][::-1], prob[sel][::-1]
        w = self.weibull
        return {
            "n_amplitudes": self.n_amplitudes,
            "amplitude_rate_hz": _num(self.amplitude_rate_hz),
            "rayleigh_mpm": _num(self.rayleigh_mpm * scale),
            "weibull": {"shape_k": _num(w.shape_k), "scale": _num(w.scale * scale), "k_std": _num(w.k_std),
                        "inv_k_std": _num(w.inv_k_std), "threshold": _num(w.threshold * scale),
                        "n_tail": w.n_tail,
                        "block_length": w.block_length, "n_boot": w.n_boot},
            "n_exposure": _num(self.n_exposure),
            "weibull_mpm": _num(self.weibull_mpm * scale),
            "observed_max": _num(self.observed_max * scale),
            "rayleigh_mpm_record": _num(self.rayleigh_mpm_record * scale),
            "quantile_ratio_p01": _num(self.quantile_ratio_p01),
            "one_10_ratio": _num(self.one_10_ratio),
            "ks_statistic": _num(self.ks_statistic),
            "ks_critical_5pct": _num(self.ks_critical_5pct),
            "verdict": self.verdict,
            "exceedance": {"amplitude": _nums(amp * scale), "probability": _nums(prob)},
            "density": {"bin_edges": _nums(self.bin_edges * scale), "density": _nums(self.density / scale),
                        "rayleigh_density": _nums(self.rayleigh_density / scale)},
        }


@dataclass(frozen=True)
class ExceedanceResult:
    """Exceedance statistics of one record (:func:`exceedance_analysis`).

    Attributes
    ----------
    n_samples : int
        Samples in the record.
    duration_s : float
        Record length t[-1] - t[0], s.
    mean : float
        Record mean (amplitudes are counted above it), U.
    sigma : float
        Standard deviation of the record, U (the Rayleigh parameter).
    tz_s : float
        Mean zero-up-crossing period of the record, s.
    exposure_s : float
        Exposure for the most probable maxima, s.
    n_cycles_exposure : float
        ``exposure_s / tz_s``.
    rayleigh_mpm : float
        ``sigma sqrt(2 ln n_cycles_exposure)``, U.
    tail_fraction : float
        Fraction of the amplitudes in the Weibull tail fits.
    methods : dict of str to MethodExceedance
        Per counting method.
    """

    n_samples: int
    duration_s: float
    mean: float
    sigma: float
    tz_s: float
    exposure_s: float
    n_cycles_exposure: float
    rayleigh_mpm: float
    tail_fraction: float
    methods: dict = field(default_factory=dict)

    def to_json(self, *, scale: float = 1.0, max_points: int | None = None) -> dict:
        """JSON-ready dict (NaN and inf as None); amplitude quantities multiplied by ``scale``."""
        return {
            "n_samples": self.n_samples, "duration_s": _num(self.duration_s), "mean": _num(self.mean * scale),
            "sigma": _num(self.sigma * scale), "tz_s": _num(self.tz_s), "exposure_s": _num(self.exposure_s),
            "n_cycles_exposure": _num(self.n_cycles_exposure), "rayleigh_mpm": _num(self.rayleigh_mpm * scale),
            "tail_fraction": self.tail_fraction,
            "methods": {k: m.to_json(scale=scale, max_points=max_points) for k, m in self.methods.items()},
        }


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _nums(a):
    return [_num(v) for v in np.asarray(a, dtype=float)]


# ----------------------------------------------------------------------------------------- analysis
def _check_record(t, x):
    try:
        t = np.asarray(t, dtype=float)
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ExceedanceError("t and x must be numeric arrays (times in s, signal in its unit)") from None
    if t.ndim != 1 or t.shape != x.shape:
        raise ExceedanceError(f"t and x must be 1-D arrays of equal length, got shapes {t.shape} and {x.shape}")
    if t.size < 3:
        raise ExceedanceError(f"record has {t.size} samples: give a record of many response cycles")
    bad = int(np.count_nonzero(~np.isfinite(x)))
    if bad:
        raise ExceedanceError(f"x holds {bad} NaN/inf samples (first at t = {t[np.flatnonzero(~np.isfinite(x))[0]]} "
                              "s): fill or cut them out before the analysis")
    if not np.all(np.isfinite(t)):
        raise ExceedanceError("t holds NaN/inf: give finite sample times in s")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise ExceedanceError(f"t is not strictly increasing (t[{i}] = {t[i]} s, t[{i + 1}] = {t[i + 1]} s): sort the "
                              "samples and drop repeated stamps")
    sigma = float(np.std(x))
    if not sigma > 1e-12 * max(1.0, float(np.max(np.abs(x)))):
        raise ExceedanceError(f"the signal is constant (std {sigma:.3g}): no amplitudes to count; check the channel")
    return t, x


def exceedance_analysis(t, x, *, methods=METHODS, exposure_s: float = 3 * 3600.0, tail_fraction: float = 0.5,
                        n_bins: int | None = None, n_boot: int = 400, seed: int = 0,
                        min_amplitudes: int = MIN_AMPLITUDES) -> ExceedanceResult:
    """Probability density and exceedance of a record's amplitudes against Rayleigh, with a Weibull tail.

    Parameters
    ----------
    t : array_like (n,)
        Strictly increasing sample times, s.
    x : array_like (n,)
        Response, U (m, rad, m/s^2, ...), finite.
    methods : sequence of {"zero_up", "peaks"}
        Amplitude counting methods (:func:`vtwin.signals.statistics.count_amplitudes`).
    exposure_s : float, optional
        Exposure for the most probable maxima, s (default 3 h).
    tail_fraction : float, optional
        Fraction of the amplitudes, the largest, in the Weibull tail fit (default 0.5, the upper half:
        module docstring).
    n_bins : int, optional
        Histogram bins; default ``clip(ceil(2 N^(1/3)), 10, 60)`` (Rice rule).
    n_boot : int, optional
        Block-bootstrap resamples for the shape's standard error.
    seed : int, optional
        Bootstrap seed.
    min_amplitudes : int, optional
        Fewest amplitudes accepted per method (default 20).

    Returns
    -------
    ExceedanceResult

    Raises
    ------
    ExceedanceError (a ValueError)
        NaN/inf, non-increasing t, constant signal, fewer than ``min_amplitudes`` amplitudes, bad options.
    """
    t, x = _check_record(t, x)
    methods = tuple(methods)
    if not methods or any(m not in METHODS for m in methods):
        raise ExceedanceError(f"methods must be a non-empty selection of {METHODS}, got {methods!r}")
    if not exposure_s > 0:
        raise ExceedanceError(f"exposure_s must be > 0 s, got {exposure_s}")
    if n_bins is not None and int(n_bins) < 1:
        raise ExceedanceError(f"n_bins must be >= 1, got {n_bins}")
    if not 0 < tail_fraction <= 1:
        raise ExceedanceError(f"tail_fraction must be in (0, 1], got {tail_fraction}: e.g. 0.5 fits the upper half")
    ts = time_series_statistics(t, x, duration_s=exposure_s, method="zero_up")
    sigma, tz, record = ts.sigma, ts.tz, ts.record_s
    if ts.n_amplitudes < min_amplitudes or not np.isfinite(tz):
        raise ExceedanceError(f"record has {ts.n_amplitudes} zero-up-crossing cycles; exceedance statistics need "
                              f">= {min_amplitudes}: give a longer record")
    n_cyc = exposure_s / tz
    rayleigh_mpm = float(sigma * math.sqrt(2.0 * math.log(n_cyc))) if n_cyc > 1 else float("nan")
    out = {}
    for m in methods:
        a = count_amplitudes(t, x, method=m)
        n = int(a.size)
        if n < min_amplitudes:
            raise ExceedanceError(f"record has {n} {_METHOD_WORDS[m]}; exceedance statistics need "
                                  f">= {min_amplitudes}: give a longer record")
        out[m] = _method(m, a, sigma=sigma, tz=tz, record=record, exposure_s=exposure_s, rayleigh_mpm=rayleigh_mpm,
                         tail_fraction=tail_fraction, n_bins=n_bins, n_boot=n_boot, seed=seed)
    return ExceedanceResult(n_samples=int(t.size), duration_s=record, mean=ts.mean, sigma=sigma, tz_s=tz,
                            exposure_s=float(exposure_s), n_cycles_exposure=float(n_cyc), rayleigh_mpm=rayleigh_mpm,
                            tail_fraction=float(tail_fraction), methods=out)


def _method(m, a, *, sigma, tz, record, exposure_s, rayleigh_mpm, tail_fraction, n_bins, n_boot, seed):
    n = a.size
    asc = np.sort(a)
    prob = (n - np.arange(n)) / (n + 1.0)  # ascending index i has rank j = N - i from the top
    nb = int(n_bins) if n_bins is not None else int(np.clip(math.ceil(2.0 * n ** (1.0 / 3.0)), 10, 60))
    edges = np.linspace(0.0, float(asc[-1]) * (1.0 + 1e-9), nb + 1)
    density, _ = np.histogram(np.clip(a, 0.0, None), bins=edges, density=True)
    centres = 0.5 * (edges[:-1] + edges[1:])
    fit = fit_weibull_tail(a, tail_fraction=tail_fraction, n_boot=n_boot, seed=seed)
    rate = 1.0 / tz if m == "zero_up" else n / record
    n_exp = exposure_s * rate
    wmpm = weibull_most_probable_max(n_exp, fit.scale, fit.shape_k) if fit.shape_k > 0 else float("nan")
    n_rec = record / tz
    desc = asc[::-1]
    pj = np.arange(1, n + 1) / (n + 1.0)
    q01 = float(np.interp(math.log(0.01), np.log(pj), desc)) if pj[0] <= 0.01 else float("nan")
    top10 = desc[: n // 10]
    f_r = 1.0 - rayleigh_exceedance(asc, sigma)
    i = np.arange(1, n + 1)
    ks = float(max(np.max(i / n - f_r), np.max(f_r - (i - 1) / n)))
    k = fit.shape_k
    if abs(1.0 / k - 0.5) <= _Z_VERDICT * fit.inv_k_std:
        verdict = "rayleigh"
    else:
        verdict = "heavier_than_rayleigh" if k < 2.0 else "lighter_than_rayleigh"
    return MethodExceedance(
        method=m, n_amplitudes=n, amplitude_rate_hz=float(rate), bin_edges=edges, bin_centres=centres,
        density=density, rayleigh_density=rayleigh_pdf(centres, sigma), amplitude=asc, probability=prob,
        rayleigh_probability=rayleigh_exceedance(asc, sigma), weibull=fit, n_exposure=float(n_exp),
        rayleigh_mpm=rayleigh_mpm, weibull_mpm=float(wmpm), observed_max=float(asc[-1]),
        rayleigh_mpm_record=float(sigma * math.sqrt(2.0 * math.log(n_rec))) if n_rec > 1 else float("nan"),
        quantile_ratio_p01=q01 / float(sigma * math.sqrt(2.0 * math.log(100.0))),
        one_10_ratio=float(top10.mean() / rayleigh_mean_highest(10, sigma)),
        ks_statistic=ks, ks_critical_5pct=float(stats.kstwo.ppf(0.95, n)), verdict=verdict)


# ----------------------------------------------------------------------------------------- plot
_COLORS = {"zero_up": "tab:blue", "peaks": "tab:orange"}
_MARKERS = {"zero_up": "o", "peaks": "x"}


def plot_exceedance_analysis(result: ExceedanceResult, path, *, title: str, unit_label: str,
                             scale: float = 1.0) -> Path:
    """Two-panel PNG like van Kessel & van der Velde Figs. 11-13.

    Left: probability density of the amplitudes (histograms per method) with the Rayleigh density.
    Right: probability of exceedance on a log axis: empirical points per method, the Rayleigh line,
    the fitted Weibull tails (dashed, from the fit threshold to beyond the MPM), the exposure level
    ``P = 1 / N`` (dotted) with the Rayleigh and Weibull most probable maxima on it.

    Parameters
    ----------
    result : ExceedanceResult
        From :func:`exceedance_analysis` (SI values).
    path : path-like
        PNG to write (parent folders created).
    title : str
        Figure title.
    unit_label : str
        Displayed amplitude unit, e.g. ``"deg"``.
    scale : float, optional
        Display factor applied to amplitudes (e.g. 180/pi for rad -> deg).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not result.methods:
        raise ExceedanceError("the result holds no counting method: nothing to plot")
    fig = Figure(figsize=(11.0, 4.6), dpi=110)
    FigureCanvasAgg(fig)
    ax_d, ax_e = fig.subplots(1, 2)
    s = float(scale)
    sig = result.sigma
    a_max = max(max(m.observed_max, m.weibull_mpm if np.isfinite(m.weibull_mpm) else 0.0)
                for m in result.methods.values())
    a_max = max(a_max, result.rayleigh_mpm if np.isfinite(result.rayleigh_mpm) else 0.0) * 1.08
    grid = np.linspace(0.0, a_max, 400)
    for name, m in result.methods.items():
        c = _COLORS.get(name, "tab:green")
        ax_d.stairs(m.density / s, m.bin_edges * s, color=c, fill=True, alpha=0.3,
                    label=f"{name} (N = {m.n_amplitudes})")
        ax_e.semilogy(m.amplitude * s, m.probability, _MARKERS.get(name, "."), color=c, ms=3.5, mfc="none",
                      label=f"{name}: {m.verdict.replace('_', ' ')}")
        w = m.weibull
        if np.isfinite(w.shape_k):
            ga = np.linspace(w.threshold, max(a_max, w.threshold), 200)
            ax_e.semilogy(ga * s, weibull_exceedance(ga, w.scale, w.shape_k), "--", color=c, lw=1.3,
                          label=f"Weibull tail k = {w.shape_k:.2f} +- {w.k_std:.2f}")
        if np.isfinite(m.weibull_mpm) and m.n_exposure > 1:
            ax_e.plot([m.weibull_mpm * s], [1.0 / m.n_exposure], "v", color=c, ms=8,
                      label=f"Weibull MPM {m.weibull_mpm * s:.3g} {unit_label}")
    ax_d.plot(grid * s, rayleigh_pdf(grid, sig) / s, "k-", lw=1.5,
              label=f"Rayleigh, sigma = {sig * s:.3g} {unit_label}")
    ax_d.set_xlabel(f"amplitude [{unit_label}]")
    ax_d.set_ylabel(f"probability density [1/{unit_label}]")
    ax_d.set_xlim(0.0, a_max * s)
    ax_d.legend(fontsize=8)
    ax_d.grid(alpha=0.3)
    ax_e.semilogy(grid * s, rayleigh_exceedance(grid, sig), "k-", lw=1.5, label="Rayleigh")
    if result.n_cycles_exposure > 1:
        p_exp = 1.0 / result.n_cycles_exposure
        ax_e.axhline(p_exp, color="0.4", ls=":", lw=1.0)
        ax_e.plot([result.rayleigh_mpm * s], [p_exp], "kD", ms=6,
                  label=f"Rayleigh MPM {result.exposure_s / 3600:.3g} h: {result.rayleigh_mpm * s:.3g} {unit_label}")
    p_lo = min([0.5 / m.n_exposure for m in result.methods.values() if m.n_exposure > 1]
               + [0.5 / (m.n_amplitudes + 1) for m in result.methods.values()])
    ax_e.set_ylim(p_lo, 1.2)
    ax_e.set_xlim(0.0, a_max * s)
    ax_e.set_xlabel(f"amplitude a [{unit_label}]")
    ax_e.set_ylabel("probability of exceedance P(A > a)")
    ax_e.legend(fontsize=7, loc="upper right")
    ax_e.grid(alpha=0.3, which="both")
    fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    return path
