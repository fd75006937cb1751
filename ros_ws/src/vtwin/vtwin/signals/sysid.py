"""Locate where a twin and a recording differ: transfer functions, lags, amplitude trends, tails, decays.

Pure metrics on arrays (no ROS, no vessel model): the first building block of ``vtwin diagnose``.
Every function takes time series in SI units (s, and the channel's own unit U: m, rad, m/s^2, ...)
and returns a dataclass with the estimate *and* its random error, so that a caller can tell a real
mismatch from the scatter of a finite record.

Conventions (``docs/conventions.md``)
------------------------------------
* Time dependence ``Re(X e^{-i w t})``.  A transfer function ``H`` of ``y`` per ``x`` means: for
  ``x = Re(a e^{-i w t})``, ``y = Re(H a e^{-i w t}) = |H| a cos(w t - arg H)``, so **a positive phase
  means y lags x** by ``arg H / w`` seconds.  ``scipy.signal.csd`` forms ``conj(X) Y`` with the
  forward transform ``X = sum x e^{-i w t}`` (the ``e^{+i w t}`` time dependence), whose ratio has the
  phase ``-w tau`` for a delay ``tau``; :func:`transfer_function` returns the complex conjugate.
* Spectra are one-sided, per rad/s (``S(w) = S(f) / (2 pi)``).
* A lag of ``b`` behind ``a`` is positive when ``b(t) = a(t - lag)``.

Random errors (Bendat & Piersol, *Random Data*, 4th ed., ch. 9)
---------------------------------------------------------------
With ``n_d`` independent averages and the (estimated) coherence ``gamma^2``, the normalised random
error of the H1 gain and the standard deviation of its phase (rad) are both::

    eps = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d))

Welch's overlapped segments are not independent: the effective number of averages is
``n_d = K / (1 + 2 sum_j (1 - j/K) rho_j^2)`` with ``rho_j`` the correlation of the window with itself
shifted by ``j`` segment steps (Welch 1967; 0.947 K for a Hann window at 50 % overlap).  Neighbouring
frequency bins are correlated too (a windowed DFT mixes bins): the squared correlation of estimates
``d`` bins apart is ``|sum w^2 e^{2 pi i d n / N}|^2 / (sum w^2)^2`` (0.444 and 0.028 at d = 1, 2 for
Hann), used when bins are averaged over a band.  These are first-order (small-error) formulas; the
coherence estimate is itself biased upward by about ``(1 - gamma^2)^2 / n_d``.

H1 is biased low by noise on the *input* (``H1 = H / (1 + S_nn / S_xx)``, e.g. wave-probe noise) and,
near a lightly damped resonance, by the finite segment: a response memory ``1 / (zeta w_n)`` not short
against the segment lowers the coherence and the gain (leakage and resolution).  Measured on
noise-free oscillators (3 h at 2 Hz, default 2048-sample segments, ``df`` = 0.0061 rad/s): in the
half-power band the gain is within 13 %, 7 % and 5 % of the truth for ``zeta`` = 0.02, 0.03 and 0.05 at
``w_n`` = 0.4 rad/s (lowest coherence 0.83, 0.90, 0.96).  Part of it shows up in ``eps`` through the
lowered coherence; pass a larger ``nperseg`` for lighter damping.  These errors are nearly the same for a
twin and a recording estimated from the same input with the same segments, which is why
:func:`compare_transfer` insists on equal resolutions.

Segment length rule (default ``nperseg``)
-----------------------------------------
The largest power of two not above ``N / 8`` (``N`` samples), at least 32: with 50 % overlap this gives
15 to 31 segments (``n_d`` 14 to 29, a gain error of 6 to 4 % at ``gamma^2 = 0.9``), and a resolution
``df = 2 pi / T_seg`` of 8 to 16 times ``2 pi / T_record``.  A 3-h full-scale trial at any sample rate
gets segments of 675 to 1350 s (``df`` <= 0.0093 rad/s; see the bias figures above).  Fewer than 4
segments is refused (with one the coherence is 1 by construction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal, stats

from vtwin.signals.decay import DecayAnalysis, DecayAnalysisError, analyse_decay
from vtwin.base.errors import VtwinError
from vtwin.signals.statistics import count_amplitudes, rayleigh_exceedance

__all__ = [
    "AmplitudeTrend",
    "BandMismatch",
    "BandNRMSE",
    "DecayComparison",
    "LagEstimate",
    "SysIdError",
    "TailTest",
    "TransferEstimate",
    "TransferUncertainty",
    "amplitude_dependence",
    "band_nrmse",
    "compare_transfer",
    "decay_comparison",
    "default_nperseg",
    "nrmse",
    "rayleigh_tail",
    "time_lag",
    "transfer_function",
    "transfer_functions",
]

_UNIFORM_RTOL = 0.01  # a time step may differ from the median step by 1 %: phase error < 0.01 pi at Nyquist
_MIN_NPERSEG = 32  # below this a segment resolves nothing a ship responds to
_MIN_SEGMENTS = 4  # coherence from fewer averages is meaningless (1 for a single segment)
_MIN_AMPLITUDES = 30  # a distribution test on fewer counted amplitudes has no power
_MIN_QUANTILE_TAIL = 3  # a quantile needs at least this many amplitudes above it


class SysIdError(VtwinError):
    """A record cannot give the asked-for system-identification metric (too short, NaNs, bad sampling)."""


# --------------------------------------------------------------------------- input checks

def _finite_1d(name: str, v, n: int | None = None, t: np.ndarray | None = None) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.ndim != 1:
        raise SysIdError(f"{name} must be a 1-D array, got shape {a.shape}")
    if n is not None and a.size != n:
        raise SysIdError(f"{name} has {a.size} samples but t_s has {n}: give one value per time stamp")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        where = f" (t = {t[bad[0]]:.6g} s)" if t is not None else ""
        raise SysIdError(f"{name} has {bad.size} NaN/inf values, the first at index {bad[0]}{where}: "
                         "interpolate short gaps or split the record at them")
    return a


def _uniform_time(t_s) -> tuple[np.ndarray, float]:
    t = _finite_1d("t_s", t_s)
    if t.size < 3:
        raise SysIdError(f"the record has {t.size} samples: far too short for any metric")
    steps = np.diff(t)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0])
        raise SysIdError(f"t_s is not strictly increasing at index {i + 1} (t = {t[i]:.6g} then {t[i + 1]:.6g} s): "
                         "sort the record and drop duplicate time stamps")
    dt = float(np.median(steps))
    dev = np.abs(steps - dt)
    i = int(np.argmax(dev))
    if dev[i] > _UNIFORM_RTOL * dt:
        raise SysIdError(f"t_s is not uniformly sampled: a step of {steps[i]:.6g} s between t = {t[i]:.6g} and "
                         f"{t[i + 1]:.6g} s (index {i}) against a median step of {dt:.6g} s: resample onto a "
                         "uniform grid, or split the record at the gap")
    return t, dt


def _uniform_record(t_s, **channels) -> tuple[np.ndarray, list[np.ndarray], float]:
    t, dt = _uniform_time(t_s)
    return t, [_finite_1d(k, v, t.size, t) for k, v in channels.items()], dt


def _wrap(phi):
    return (np.asarray(phi) + np.pi) % (2.0 * np.pi) - np.pi


def _positive(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise SysIdError(f"{name} = {v!r}: it must be a number") from None
    if not (math.isfinite(f) and f > 0):
        raise SysIdError(f"{name} = {v!r}: it must be a positive finite number")
    return f


# --------------------------------------------------------------------------- transfer function

@dataclass(frozen=True)
class TransferUncertainty:
    """Random error of an H1 estimate per frequency bin (module docstring).

    Attributes
    ----------
    gain_rel_std : numpy.ndarray
        Normalised random error of ``|H|`` (standard deviation / value), -; 0 where the coherence is 1,
        inf where it is 0.
    phase_std_rad : numpy.ndarray
        Standard deviation of ``arg H``, rad (the same number, small-error formula).
    n_effective : float
        Effective number of independent averages ``n_d`` used in the formula.
    """

    gain_rel_std: np.ndarray
    phase_std_rad: np.ndarray
    n_effective: float


@dataclass(frozen=True)
class TransferEstimate:
    """H1 estimate of the transfer function of ``y`` per ``x`` (:func:`transfer_function`).

    Attributes
    ----------
    omega_rad_s : numpy.ndarray
        Bin frequencies, rad/s (the zero-frequency bin is dropped).
    H : numpy.ndarray of complex
        ``S_xy / S_xx`` in the project's convention (positive phase = y lags x), unit of y per unit of x.
    coherence : numpy.ndarray
        Ordinary coherence ``|S_xy|^2 / (S_xx S_yy)``, 0..1.
    n_segments : int
        Number of (overlapping) Welch segments K.
    nperseg : int
        Samples per segment.
    df_rad_s : float
        Bin spacing ``2 pi / (nperseg dt)``, rad/s.
    uncertainty : TransferUncertainty
        Random errors per bin.
    sxx, syy : numpy.ndarray
        One-sided auto-spectra of x and y, U_x^2 s/rad and U_y^2 s/rad.
    dt_s : float
        Sample interval, s.
    bin_correlation : tuple of float
        Squared correlation of spectral estimates 1, 2, ... bins apart (window property).
    """

    omega_rad_s: np.ndarray
    H: np.ndarray
    coherence: np.ndarray
    n_segments: int
    nperseg: int
    df_rad_s: float
    uncertainty: TransferUncertainty
    sxx: np.ndarray
    syy: np.ndarray
    dt_s: float
    bin_correlation: tuple

    @property
    def gain(self) -> np.ndarray:
        """``|H|``, U_y / U_x."""
        return np.abs(self.H)

    @property
    def phase_rad(self) -> np.ndarray:
        """``arg H`` in (-pi, pi], rad (positive = y lags x)."""
        return np.angle(self.H)


def default_nperseg(n_samples: int) -> int:
    """Default Welch segment length: the largest power of two <= ``n_samples / 8``, at least 32.

    Parameters
    ----------
    n_samples : int
        Record length in samples.

    Returns
    -------
    int
        Samples per segment (module docstring: 15 to 30 segments at 50 % overlap).
    """
    n = int(n_samples)
    return max(_MIN_NPERSEG, 1 << max(0, int(math.floor(math.log2(max(n / 8.0, 1.0))))))


def _window_properties(win: np.ndarray, step: int, k: int) -> tuple[float, tuple]:
    """Effective number of averages of K segments ``step`` apart, and squared bin correlations."""
    w2 = float(np.sum(win * win))
    s = 0.0
    for j in range(1, k):
        shift = j * step
        if shift >= win.size:
            break
        rho = float(np.sum(win[:-shift] * win[shift:])) / w2
        s += (1.0 - j / k) * rho * rho
    c = np.abs(np.fft.fft(win * win)) / w2
    corr = []
    for d in range(1, win.size // 2):
        if c[d] ** 2 < 1e-3:
            break
        corr.append(float(c[d] ** 2))
    return k / (1.0 + 2.0 * s), tuple(corr)


def transfer_function(t_s, x, y, *, nperseg: int | None = None, overlap: float = 0.5, window="hann",
                      omega_max: float | None = None) -> TransferEstimate:
    """H1 transfer function ``y`` per ``x`` with coherence and random errors (Welch averaging);
    :func:`transfer_functions` with one response."""
    return transfer_functions(t_s, x, [y], nperseg=nperseg, overlap=overlap, window=window, omega_max=omega_max)[0]


def _segment_spectra(v: np.ndarray, win: np.ndarray, step: int, k: int) -> np.ndarray:
    """(k, nperseg // 2 + 1) windowed spectra of ``v``'s k segments (mean removed), as Welch's."""
    idx = np.arange(k)[:, None] * step + np.arange(win.size)[None, :]
    seg = v[idx]
    seg = seg - seg.mean(axis=1, keepdims=True)
    return np.fft.rfft(seg * win, axis=1)


def transfer_functions(t_s, x, ys, *, nperseg: int | None = None, overlap: float = 0.5, window="hann",
                       omega_max: float | None = None) -> list:
    """H1 transfer functions of every response in ``ys`` per the one input ``x``, with coherence and
    random errors (Welch averaging: the estimates of ``scipy.signal.csd`` / ``welch`` with constant
    detrending and density scaling, to rounding; the input's segments are transformed once).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Uniformly sampled times, s (steps may differ from the median by 1 %).
    x : array_like, shape (n,)
        Input, U_x (e.g. wave elevation at the hydro-frame origin, m).
    ys : sequence of array_like, shape (n,) each
        Responses, U_y (e.g. roll, rad).
    nperseg : int, optional
        Samples per segment; default :func:`default_nperseg` (module docstring).
    overlap : float
        Fraction of a segment shared with the next, 0 <= overlap < 1.
    window : str or tuple
        Any window :func:`scipy.signal.get_window` knows (default Hann).
    omega_max : float, optional
        Keep bins up to this frequency, rad/s.

    Returns
    -------
    list of TransferEstimate, one per response
        ``H = conj(S_xy) / S_xx`` (scipy's ``S_xy = conj(X) Y`` conjugated into the ``e^{-i w t}``
        convention: positive phase = y lags x); NaN where ``S_xx = 0``.

    Raises
    ------
    SysIdError
        Shapes differ, NaN/inf, non-uniform or non-increasing time stamps, a constant input, or a
        record too short for 4 segments.
    """
    ys = list(ys)
    if not ys:
        raise SysIdError("no response given")
    recs = [_uniform_record(t_s, x=x, y=y) for y in ys]
    t, (x, _), dt = recs[0]
    ys = [r[1][1] for r in recs]
    n = t.size
    if nperseg is None:
        nperseg = default_nperseg(n)
    elif int(nperseg) != nperseg or nperseg < _MIN_NPERSEG:
        raise SysIdError(f"nperseg = {nperseg!r}: it must be an integer >= {_MIN_NPERSEG}")
    nperseg = int(nperseg)
    if not 0.0 <= overlap < 1.0:
        raise SysIdError(f"overlap = {overlap!r}: it must be in [0, 1)")
    noverlap = min(int(round(overlap * nperseg)), nperseg - 1)
    step = nperseg - noverlap
    k = (n - nperseg) // step + 1 if n >= nperseg else 0
    if k < _MIN_SEGMENTS:
        need = nperseg + (_MIN_SEGMENTS - 1) * step
        raise SysIdError(f"the record has {n} samples ({n * dt:.4g} s): {k} segment(s) of {nperseg} samples at "
                         f"{overlap:.0%} overlap; a transfer function needs >= {_MIN_SEGMENTS} segments: give at "
                         f"least {need} samples ({need * dt:.4g} s) or a smaller nperseg")
    if float(np.ptp(x)) == 0.0:
        raise SysIdError("the input x is constant: there is nothing to estimate a transfer function from")
    try:
        win = np.asarray(signal.get_window(window, nperseg), float)
    except (ValueError, TypeError) as e:
        raise SysIdError(f"window = {window!r}: {e}") from None
    # one-sided power spectral density, scipy's scaling: 1 / (fs sum w^2), doubled but at 0 and Nyquist
    f = np.fft.rfftfreq(nperseg, dt)
    one_sided = np.full(f.size, 2.0)
    one_sided[0] = 1.0
    if nperseg % 2 == 0:
        one_sided[-1] = 1.0
    scale = one_sided * dt / float(np.sum(win ** 2))
    X = _segment_spectra(x, win, step, k)
    pxx_all = scale * np.mean(np.abs(X) ** 2, axis=0)
    omega = 2.0 * np.pi * f
    keep = omega > 0
    if omega_max is not None:
        omega_max = _positive("omega_max", omega_max)
        keep &= omega <= omega_max
        if not keep.any():
            raise SysIdError(f"omega_max = {omega_max:g} rad/s is below the first bin ({omega[1]:.4g} rad/s): "
                             "raise it or use longer segments")
    n_eff, bin_corr = _window_properties(win, step, k)
    out = []
    for y in ys:
        Y = _segment_spectra(y, win, step, k)
        pxy = scale * np.mean(np.conj(X) * Y, axis=0)
        pyy = scale * np.mean(np.abs(Y) ** 2, axis=0)
        om, pxy, pxx, pyy = omega[keep], pxy[keep], pxx_all[keep], pyy[keep]
        with np.errstate(divide="ignore", invalid="ignore"):
            h = np.where(pxx > 0, np.conj(pxy) / pxx, np.nan + 0j)
            coh = np.where((pxx > 0) & (pyy > 0), np.abs(pxy) ** 2 / (pxx * pyy), 0.0)
        coh = np.clip(coh, 0.0, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            eps = np.where(coh > 0, np.sqrt(1.0 - coh) / (np.sqrt(coh) * math.sqrt(2.0 * n_eff)), np.inf)
        unc = TransferUncertainty(gain_rel_std=eps, phase_std_rad=eps.copy(), n_effective=float(n_eff))
        out.append(TransferEstimate(omega_rad_s=om, H=h, coherence=coh, n_segments=int(k), nperseg=nperseg,
                                    df_rad_s=float(2.0 * np.pi / (nperseg * dt)), uncertainty=unc,
                                    sxx=pxx / (2.0 * np.pi), syy=pyy / (2.0 * np.pi), dt_s=dt,
                                    bin_correlation=bin_corr))
    return out


# --------------------------------------------------------------------------- compare transfer functions

@dataclass(frozen=True)
class BandMismatch:
    """Gain and phase of transfer function a against b over one frequency band.

    Attributes
    ----------
    band_rad_s : tuple of float
        ``(low, high)``, rad/s.
    gain_ratio : float
        ``|H_a| / |H_b|`` (weighted geometric mean over the coherent bins), -; NaN without any.
    gain_ratio_uncertainty : float
        Standard deviation of ``gain_ratio`` (bin correlation included), -.
    phase_diff_rad : float
        ``arg H_a - arg H_b`` (weighted circular mean), rad; positive = a lags b.
    phase_diff_uncertainty_rad : float
        Its standard deviation, rad.
    coherence_min : float
        Smallest coherence among the bins used (of a, and of b when b is an estimate).
    n_bins : int
        Bins in the band with adequate coherence (0: nothing could be compared there).
    significant : bool
        ``|ln gain_ratio|`` exceeds ``n_sigma`` standard deviations.
    phase_significant : bool
        ``|phase_diff_rad|`` exceeds ``n_sigma`` standard deviations.
    """

    band_rad_s: tuple
    gain_ratio: float
    gain_ratio_uncertainty: float
    phase_diff_rad: float
    phase_diff_uncertainty_rad: float
    coherence_min: float
    n_bins: int
    significant: bool
    phase_significant: bool


def _interp_transfer(omega_src, h_src, omega):
    """Complex H on a new grid by interpolating log gain and unwrapped phase (NaN outside)."""
    ok = np.isfinite(h_src) & (np.abs(h_src) > 0)
    if ok.sum() < 2:
        return np.full(omega.size, np.nan + 0j)
    ws, hs = omega_src[ok], h_src[ok]
    lg = np.interp(omega, ws, np.log(np.abs(hs)), left=np.nan, right=np.nan)
    ph = np.interp(omega, ws, np.unwrap(np.angle(hs)), left=np.nan, right=np.nan)
    return np.exp(lg + 1j * ph)


def _band_variance(idx, w, sig_a, corr_a, sig_b, corr_b):
    """Variance of sum(w x)/sum(w) for bin errors sig with squared correlations corr[d-1] d bins apart."""
    d = np.abs(idx[:, None] - idx[None, :])

    def rho(corr):
        r = np.zeros(d.shape)
        r[d == 0] = 1.0
        for lag, c in enumerate(corr, start=1):
            r[d == lag] = c
        return r

    cov = np.outer(sig_a, sig_a) * rho(corr_a)
    if sig_b is not None:
        cov = cov + np.outer(sig_b, sig_b) * rho(corr_b)
    return float(w @ cov @ w) / float(np.sum(w)) ** 2


def _peak_bands(omega, gains, ok, df):
    """Half-power bands around the prominent peaks of each gain curve (coherent bins only), merged."""
    spans = []
    for g in gains:
        gm = np.where(ok & np.isfinite(g), g, 0.0)
        if not np.any(gm > 0):
            continue
        peaks, _ = signal.find_peaks(gm, prominence=0.1 * float(np.max(gm)), distance=3)
        for p in peaks:
            half = gm[p] / math.sqrt(2.0)
            lo = p
            while lo - 1 >= 0 and gm[lo - 1] > half:
                lo -= 1
            hi = p
            while hi + 1 < gm.size and gm[hi + 1] > half:
                hi += 1
            spans.append([max(0, min(lo, p - 1)), min(gm.size - 1, max(hi, p + 1))])  # >= 3 bins
    spans.sort()
    merged = []
    for s in spans:
        if merged and s[0] <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], s[1])
        else:
            merged.append(s)
    return [(float(omega[a] - 0.5 * df), float(omega[b] + 0.5 * df)) for a, b in merged]


def compare_transfer(est_a: TransferEstimate, est_b, *, bands_rad_s=None, min_coherence: float = 0.6,
                     n_sigma: float = 2.0) -> list[BandMismatch]:
    """Band by band gain ratio and phase difference of two transfer functions, with their errors.

    Parameters
    ----------
    est_a : TransferEstimate
        The reference, normally estimated from the recording.
    est_b : TransferEstimate or tuple (omega_rad_s, H)
        The other, normally the twin's: an estimate from the twin's simulated record (same segment
        length, so that resolution and input-noise biases cancel), or a model transfer function
        (complex, project convention, no random error), interpolated in log gain and unwrapped phase.
    bands_rad_s : sequence of (low, high), optional
        Bands in rad/s.  Default: the half-power band (at least the 3 bins) around every prominent
        peak (prominence >= 10 % of the largest coherent gain) of ``|H_a|`` or ``|H_b|``, overlapping
        bands merged; the whole coherent range when neither has a peak.
    min_coherence : float
        Bins where the coherence of a (and of b if an estimate) is below this are left out.
    n_sigma : float
        Threshold of ``significant`` / ``phase_significant``, standard deviations.

    Returns
    -------
    list of BandMismatch
        One per band, in the order given (default bands in increasing frequency); a band without a
        coherent bin has ``n_bins = 0``, NaN values and is not significant.

    Raises
    ------
    SysIdError
        Estimates of different resolution, a malformed model or band.

    Notes
    -----
    Per bin, ``ln(|H_a| / |H_b|)`` and the phase difference have the variance
    ``eps_a^2 + eps_b^2``; the band value is the inverse-variance weighted mean, and its variance
    accounts for the correlation of neighbouring bins of each estimate (module docstring).
    """
    if not isinstance(est_a, TransferEstimate):
        raise SysIdError("est_a must be a TransferEstimate (from transfer_function)")
    if not 0.0 <= min_coherence < 1.0:
        raise SysIdError(f"min_coherence = {min_coherence!r}: it must be in [0, 1)")
    omega = est_a.omega_rad_s
    ha, eps_a, coh_a = est_a.H, est_a.uncertainty.gain_rel_std, est_a.coherence
    if isinstance(est_b, TransferEstimate):
        if not math.isclose(est_b.df_rad_s, est_a.df_rad_s, rel_tol=1e-3):
            raise SysIdError(f"the estimates have resolutions {est_a.df_rad_s:.5g} and {est_b.df_rad_s:.5g} rad/s: "
                             "estimate both with segments of the same duration (nperseg * dt) so their "
                             "window biases cancel")
        same = est_b.omega_rad_s.size >= omega.size and np.allclose(est_b.omega_rad_s[:omega.size], omega)
        if same:
            hb = est_b.H[:omega.size]
            eps_b = est_b.uncertainty.gain_rel_std[:omega.size]
            coh_b = est_b.coherence[:omega.size]
        else:
            hb = _interp_transfer(est_b.omega_rad_s, est_b.H, omega)
            eps_b = np.interp(omega, est_b.omega_rad_s, est_b.uncertainty.gain_rel_std, left=np.inf, right=np.inf)
            coh_b = np.interp(omega, est_b.omega_rad_s, est_b.coherence, left=0.0, right=0.0)
        corr_b = est_b.bin_correlation
    else:
        try:
            w_m, h_m = est_b
            w_m = np.asarray(w_m, dtype=float)
            h_m = np.asarray(h_m, dtype=complex)
        except (TypeError, ValueError):
            raise SysIdError("est_b must be a TransferEstimate or a tuple (omega_rad_s, H) of arrays") from None
        if w_m.ndim != 1 or h_m.shape != w_m.shape or w_m.size < 2 or np.any(np.diff(w_m) <= 0):
            raise SysIdError("the model (omega_rad_s, H) needs two 1-D arrays of equal length >= 2 with "
                             "strictly increasing omega_rad_s")
        hb = _interp_transfer(w_m, h_m, omega)
        eps_b, coh_b, corr_b = None, None, ()
    ok = (coh_a >= min_coherence) & np.isfinite(ha) & (np.abs(ha) > 0) & np.isfinite(hb) & (np.abs(hb) > 0)
    if coh_b is not None:
        ok &= coh_b >= min_coherence
    if bands_rad_s is None:
        bands = _peak_bands(omega, [np.abs(ha), np.abs(hb)], ok, est_a.df_rad_s)
        if not bands and ok.any():
            i = np.flatnonzero(ok)
            bands = [(float(omega[i[0]] - 0.5 * est_a.df_rad_s), float(omega[i[-1]] + 0.5 * est_a.df_rad_s))]
    else:
        bands = []
        for b in bands_rad_s:
            try:
                lo, hi = (float(v) for v in b)
            except (TypeError, ValueError):
                raise SysIdError(f"band {b!r}: give (low, high) in rad/s") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
                raise SysIdError(f"band ({lo:g}, {hi:g}) rad/s: it needs 0 <= low < high")
            bands.append((lo, hi))
    out = []
    for lo, hi in bands:
        sel = ok & (omega >= lo) & (omega <= hi)
        idx = np.flatnonzero(sel)
        if idx.size == 0:
            out.append(BandMismatch((lo, hi), math.nan, math.nan, math.nan, math.nan, math.nan, 0, False, False))
            continue
        sa = np.maximum(eps_a[idx], 1e-12)
        sb = None if eps_b is None else np.maximum(eps_b[idx], 1e-12)
        var_bin = sa**2 + (0.0 if sb is None else sb**2)
        w = 1.0 / var_bin
        lr = np.log(np.abs(ha[idx]) / np.abs(hb[idx]))
        mean_lr = float(np.sum(w * lr) / np.sum(w))
        dphi = _wrap(np.angle(ha[idx]) - np.angle(hb[idx]))
        phase = float(np.angle(np.sum(w * np.exp(1j * dphi))))
        sd = math.sqrt(_band_variance(idx, w, sa, est_a.bin_correlation, sb, corr_b))
        ratio = math.exp(mean_lr)
        cmin = float(np.min(coh_a[idx])) if coh_b is None else float(min(np.min(coh_a[idx]), np.min(coh_b[idx])))
        out.append(BandMismatch(band_rad_s=(lo, hi), gain_ratio=ratio, gain_ratio_uncertainty=ratio * sd,
                                phase_diff_rad=phase, phase_diff_uncertainty_rad=sd, coherence_min=cmin,
                                n_bins=int(idx.size), significant=bool(abs(mean_lr) > n_sigma * sd),
                                phase_significant=bool(abs(phase) > n_sigma * sd)))
    return out


# --------------------------------------------------------------------------- time lag

@dataclass(frozen=True)
class LagEstimate:
    """Lag of ``b`` behind ``a`` (:func:`time_lag`).

    Attributes
    ----------
    lag_s : float
        ``b(t) ~ a(t - lag_s)``: positive when b lags a, s (parabola through the correlation peak).
    correlation : float
        Correlation coefficient at the (interpolated) peak, -1..1.
    resolution_s : float
        Sample interval of the correlation, s; the interpolated peak is far finer (a few % of it
        with a noise-free band-limited signal), the statistical error is ``phase_lag_std_s``.
    phase_lag_s : float
        Cross-check: group delay from a weighted straight line through the phase of ``H_ab`` over
        the bins with coherence >= ``min_coherence``, s (NaN when fewer than 3 such bins or the record
        is too short for a spectral estimate).
    phase_lag_std_s : float
        Its standard deviation (bin correlation and misfit included), s.
    n_coherent_bins : int
        Bins used for the phase slope.
    consistent : bool
        ``|lag_s - phase_lag_s| <= 2 phase_lag_std_s + resolution_s / 10`` (True when no cross-check).
    """

    lag_s: float
    correlation: float
    resolution_s: float
    phase_lag_s: float
    phase_lag_std_s: float
    n_coherent_bins: int
    consistent: bool


def time_lag(t_s, a, b, *, max_lag_s: float, min_coherence: float = 0.8) -> LagEstimate:
    """Lag of ``b`` behind ``a`` from the peak of their cross-correlation, sub-sample interpolated.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Uniformly sampled times, s.
    a, b : array_like, shape (n,)
        The two channels (any units; means removed).
    max_lag_s : float
        Lags searched in ``[-max_lag_s, max_lag_s]``, s; at most half the record.
    min_coherence : float
        Coherence threshold of the bins used for the phase-slope cross-check.

    Returns
    -------
    LagEstimate

    Raises
    ------
    SysIdError
        Bad input, ``max_lag_s`` below one sample or above half the record, a constant channel, or a
        correlation peak on the edge of the search window (the lag is larger than ``max_lag_s``).

    Notes
    -----
    The correlation at lag ``k`` samples is ``sum a[n] b[n + k] / ((N - |k|) s_a s_b)`` (unbiased:
    the shrinking overlap does not pull the peak towards 0).  The peak sample and its neighbours give
    the vertex of a parabola.  The phase slope uses the lag found to unwrap: ``arg H - w lag`` is
    wrapped into (-pi, pi] before the straight line ``c0 + c1 w`` is fitted.
    """
    t, (a, b), dt = _uniform_record(t_s, a=a, b=b)
    n = t.size
    max_lag_s = _positive("max_lag_s", max_lag_s)
    kmax = int(math.floor(max_lag_s / dt + 1e-9))
    if kmax < 2:
        raise SysIdError(f"max_lag_s = {max_lag_s:g} s is less than 2 samples ({2 * dt:.4g} s): search wider")
    if kmax > n // 2:
        raise SysIdError(f"max_lag_s = {max_lag_s:g} s exceeds half the record ({(n // 2) * dt:.4g} s): the "
                         "correlation would rest on too little overlap; use a longer record or a smaller max_lag_s")
    a0, b0 = a - a.mean(), b - b.mean()
    sa, sb = float(a0.std()), float(b0.std())
    if sa == 0.0 or sb == 0.0:
        raise SysIdError(f"channel {'a' if sa == 0.0 else 'b'} is constant: there is no lag to find")
    full = signal.correlate(b0, a0, mode="full", method="fft")
    lags = signal.correlation_lags(n, n, mode="full")
    sel = np.abs(lags) <= kmax
    r = full[sel] / ((n - np.abs(lags[sel])) * sa * sb)
    lg = lags[sel]
    i = int(np.argmax(r))
    if i == 0 or i == r.size - 1:
        raise SysIdError(f"the correlation peak is at the edge of the search window ({lg[i] * dt:+.4g} s): the lag "
                         "exceeds max_lag_s, or the channels are unrelated; search wider")
    rm, r0, rp = r[i - 1], r[i], r[i + 1]
    den = rm - 2.0 * r0 + rp
    delta = 0.5 * (rm - rp) / den if den < 0 else 0.0
    lag = (lg[i] + delta) * dt
    peak = float(r0 - 0.25 * (rm - rp) * delta)

    phase_lag, phase_std, n_bins = math.nan, math.nan, 0
    try:
        est = transfer_function(t, a, b)
    except SysIdError:
        est = None
    if est is not None:
        m = (est.coherence >= min_coherence) & np.isfinite(est.H)
        n_bins = int(m.sum())
        if n_bins >= 3:
            w_ = est.omega_rad_s[m]
            psi = _wrap(np.angle(est.H[m]) - w_ * lag)
            sig = np.maximum(est.uncertainty.phase_std_rad[m], 1e-9)
            wt = 1.0 / sig**2
            X = np.column_stack([np.ones_like(w_), w_])
            cov = np.linalg.inv(X.T @ (X * wt[:, None]))
            coef = cov @ (X.T @ (wt * psi))
            chi2 = float(np.sum(wt * (psi - X @ coef) ** 2)) / (n_bins - 2) if n_bins > 2 else 1.0
            inflate = 1.0 + 2.0 * sum(est.bin_correlation)
            phase_lag = lag + float(coef[1])
            phase_std = math.sqrt(cov[1, 1] * inflate * max(1.0, chi2))
    consistent = True if not math.isfinite(phase_lag) else bool(
        abs(lag - phase_lag) <= 2.0 * phase_std + 0.1 * dt)
    return LagEstimate(lag_s=float(lag), correlation=peak, resolution_s=dt, phase_lag_s=phase_lag,
                       phase_lag_std_s=phase_std, n_coherent_bins=n_bins, consistent=consistent)


# --------------------------------------------------------------------------- amplitude dependence

@dataclass(frozen=True)
class AmplitudeTrend:
    """Power law ``gain ~ level^slope`` across trials (:func:`amplitude_dependence`).

    Attributes
    ----------
    slope : float
        d ln(gain) / d ln(level), -.
    slope_uncertainty : float
        Standard error of ``slope``, -.
    relative_change_per_doubling : float
        ``2^slope - 1``: fractional change of the gain when the input level doubles, -.
    trend : str
        "grows", "falls" or "flat" (``|slope|`` not above the threshold).
    threshold : float
        The ``|slope|`` / ``slope_uncertainty`` a trend had to exceed (``n_sigma``, or the Student-t
        quantile of the same confidence when the uncertainty comes from the scatter of few trials).
    n_trials : int
        Trials fitted.
    intercept : float
        ln(gain) at level 1 (in the level's unit).
    """

    slope: float
    slope_uncertainty: float
    relative_change_per_doubling: float
    trend: str
    threshold: float
    n_trials: int
    intercept: float


def amplitude_dependence(trials, *, n_sigma: float = 2.0) -> AmplitudeTrend:
    """Does the response per unit input change with the input level?  Weighted least squares on log-log.

    Parameters
    ----------
    trials : sequence of (level, gain) or (level, gain, gain_std)
        One entry per trial: the input level (e.g. wave rms, m, or the significant height; any
        positive measure proportional to the amplitude), the response transfer gain in a band (e.g.
        ``|H|`` at the roll resonance, or ``BandMismatch.gain_ratio``), and optionally the gain's
        standard deviation in the gain's unit.  Give the standard deviation for all or for none.
    n_sigma : float
        A trend is reported when ``|slope|`` exceeds this many standard errors.

    Returns
    -------
    AmplitudeTrend

    Raises
    ------
    SysIdError
        Fewer than two trials or two distinct levels, non-positive values, mixed entries, or two trials
        without standard deviations (no error estimate possible).

    Notes
    -----
    ``ln g = c + s ln L``.  With standard deviations the weights are ``(g / g_std)^2`` and the slope
    error is the weighted one, multiplied by ``sqrt(chi^2 / dof)`` when the trials scatter more than
    their errors (never reduced).  Without them the fit is unweighted with the error from the
    residuals, and the threshold is the Student-t quantile (dof = n - 2) of the ``n_sigma`` normal
    confidence.
    """
    rows = []
    for tr in trials:
        try:
            vals = tuple(float(v) for v in tr)
        except (TypeError, ValueError):
            raise SysIdError(f"trial {tr!r}: give (level, gain) or (level, gain, gain_std)") from None
        if len(vals) not in (2, 3):
            raise SysIdError(f"trial {tr!r}: give (level, gain) or (level, gain, gain_std)")
        rows.append(vals)
    if len(rows) < 2:
        raise SysIdError(f"{len(rows)} trial(s): an amplitude trend needs at least two input levels")
    if len({len(r) for r in rows}) != 1:
        raise SysIdError("give gain_std for every trial or for none")
    arr = np.array(rows)
    if not np.all(np.isfinite(arr)) or np.any(arr[:, :2] <= 0) or (arr.shape[1] == 3 and np.any(arr[:, 2] <= 0)):
        raise SysIdError("levels, gains and gain standard deviations must be positive finite numbers")
    lx, ly = np.log(arr[:, 0]), np.log(arr[:, 1])
    n = arr.shape[0]
    if np.ptp(lx) == 0:
        raise SysIdError("all trials have the same input level: an amplitude trend needs different levels")
    given = arr.shape[1] == 3
    if not given and n < 3:
        raise SysIdError("two trials without gain standard deviations: the slope error cannot be estimated; "
                         "give gain_std or a third trial")
    w = (arr[:, 1] / arr[:, 2]) ** 2 if given else np.ones(n)
    X = np.column_stack([np.ones(n), lx])
    cov = np.linalg.inv(X.T @ (X * w[:, None]))
    coef = cov @ (X.T @ (w * ly))
    dof = n - 2
    resid = ly - X @ coef
    if given:
        scale = max(1.0, float(np.sum(w * resid**2)) / dof) if dof > 0 else 1.0
        threshold = n_sigma if scale == 1.0 else float(stats.t.ppf(stats.norm.cdf(n_sigma), dof))
    else:
        scale = float(np.sum(resid**2)) / dof
        threshold = float(stats.t.ppf(stats.norm.cdf(n_sigma), dof))
    slope, se = float(coef[1]), math.sqrt(cov[1, 1] * scale)
    if abs(slope) > threshold * se:
        trend = "grows" if slope > 0 else "falls"
    else:
        trend = "flat"
    return AmplitudeTrend(slope=slope, slope_uncertainty=se, relative_change_per_doubling=2.0**slope - 1.0,
                          trend=trend, threshold=threshold, n_trials=n, intercept=float(coef[0]))


# --------------------------------------------------------------------------- Rayleigh tail

@dataclass(frozen=True)
class TailTest:
    """Counted amplitudes against the Rayleigh law of the same sigma (:func:`rayleigh_tail`).

    Attributes
    ----------
    quantiles : tuple of float
        Probabilities of non-exceedance asked for.
    ratios : tuple of float
        Observed amplitude quantile / Rayleigh quantile ``sigma sqrt(-2 ln(1 - q))``; NaN when fewer
        than 3 amplitudes lie above the quantile.
    ratio_expected, ratio_std : tuple of float
        Mean and standard deviation of the same ratios over the Gaussian surrogates (linear processes
        with this record's spectrum): what "Rayleigh" looks like at this bandwidth and length.
    tail_shape : float
        ``ln(ratio at the highest finite quantile / ratio at the lowest)``: > 0 when the tail is
        stretched relative to the body of the distribution (scale-free: sigma and bandwidth cancel).
    p_value : float
        Two-sided surrogate p-value of ``tail_shape`` (of ``ks_statistic`` when fewer than two finite
        quantile ratios), ``(1 + count) / (1 + n_surrogates)``.
    significant : bool
        ``p_value < alpha``.
    verdict : str
        "rayleigh", or when significant "heavier" / "lighter" (tail stretched / compressed).
    ks_statistic, ks_p_value : float
        Kolmogorov-Smirnov distance to Rayleigh(sigma) and its surrogate p-value (weak in the tail).
    excess_kurtosis, kurtosis_p_value : float
        Excess kurtosis of the record (0 for a Gaussian process) and its two-sided surrogate p-value:
        supporting evidence, more powerful than the amplitude tail on short records.
    sigma : float
        Standard deviation of the record, U.
    n_amplitudes : int
        Counted zero-up-crossing amplitudes.
    """

    quantiles: tuple
    ratios: tuple
    ratio_expected: tuple
    ratio_std: tuple
    tail_shape: float
    p_value: float
    significant: bool
    verdict: str
    ks_statistic: float
    ks_p_value: float
    excess_kurtosis: float
    kurtosis_p_value: float
    sigma: float
    n_amplitudes: int


def _tail_stats(t, x, quantiles):
    """Counted amplitudes, sigma, KS distance, quantile ratios, tail shape, excess kurtosis."""
    amps = count_amplitudes(t, x)
    sigma = float(np.std(x))
    d = float(stats.kstest(amps, lambda a: 1.0 - rayleigh_exceedance(a, sigma)).statistic) if amps.size else math.nan
    ratios = np.full(len(quantiles), np.nan)
    for i, q in enumerate(quantiles):
        if amps.size * (1.0 - q) >= _MIN_QUANTILE_TAIL:
            ratios[i] = float(np.quantile(amps, q)) / (sigma * math.sqrt(-2.0 * math.log1p(-q)))
    fin = [i for i in np.argsort(quantiles) if np.isfinite(ratios[i])]
    shape = math.log(ratios[fin[-1]] / ratios[fin[0]]) if len(fin) >= 2 else math.nan
    return amps, sigma, d, ratios, shape, float(stats.kurtosis(x))


def _two_sided_p(obs, sur):
    dev = np.abs(sur - np.mean(sur))
    return (1.0 + float(np.sum(dev >= abs(obs - np.mean(sur))))) / (1.0 + sur.size)


def _fast_length_at_most(n: int) -> int:
    """The largest m <= n whose prime factors are all 2, 3 or 5 (a fast FFT length; n itself if it is one)."""
    m = n
    while m > 1:
        r = m
        for p in (2, 3, 5):
            while r % p == 0:
                r //= p
        if r == 1:
            return m
        m -= 1
    return n


def rayleigh_tail(t_s, x, *, quantiles=(0.5, 0.9, 0.99), alpha: float = 0.05, n_surrogates: int = 99,
                  seed: int = 0) -> TailTest:
    """Are the counted amplitudes Rayleigh, or heavier / lighter tailed (a nonlinear response)?

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Uniformly sampled times, s (a stationary record, e.g. one irregular-wave trial).
    x : array_like, shape (n,)
        The response, U.
    quantiles : sequence of float
        Non-exceedance probabilities of the quantile ratios, each in (0, 1); the lowest and the
        highest finite one define ``tail_shape``.
    alpha : float
        Significance level.
    n_surrogates : int
        Phase-randomised surrogates for the null distributions (>= 19).
    seed : int
        Seed of the surrogates' random phases (the result is reproducible).

    Returns
    -------
    TailTest

    Raises
    ------
    SysIdError
        Bad input, or fewer than 30 counted amplitudes.

    Notes
    -----
    Amplitudes are counted by :func:`vtwin.signals.statistics.count_amplitudes` (zero-up-crossing crests
    above the mean) and compared with :func:`vtwin.signals.statistics.rayleigh_exceedance` of the record's
    sigma.  Textbook p-values do not hold: successive amplitudes of a narrow-band process are strongly
    correlated (lag-one correlation 0.5 to 0.9 for a roll response) and a finite bandwidth lowers the
    counted crests by a few per cent.  The null distributions therefore come from surrogates
    (Theiler et al. 1992): the record's Fourier amplitudes with random phases, i.e. Gaussian linear
    processes with the same spectrum, sigma and length, counted the same way.  The verdict uses the
    tail shape (a stretched tail raises the high quantiles and, sigma being inflated by it, lowers the
    median ratio), which detects a cubic distortion ``x + c x^3 / sigma^2`` several times more often
    than the KS distance.  Measured on 3-h roll-like records (~1000 amplitudes, 10 seeds each): a
    Gaussian record was never flagged; ``c = +0.02, +0.03, +0.05`` were called "heavier" 5, 7 and 10
    times, ``c = -0.02`` and below "lighter" 10 times (the KS distance with a correlation-corrected
    textbook p-value: 0, 9 and 3 times for ``c = +0.02, +0.05, -0.02``).
    """
    t, (x,), _ = _uniform_record(t_s, x=x)
    q = tuple(float(v) for v in quantiles)
    if not q or any(not 0.0 < v < 1.0 for v in q):
        raise SysIdError(f"quantiles = {quantiles!r}: each must be in (0, 1)")
    if not 0.0 < alpha < 1.0:
        raise SysIdError(f"alpha = {alpha!r}: it must be in (0, 1)")
    if int(n_surrogates) != n_surrogates or n_surrogates < 19:
        raise SysIdError(f"n_surrogates = {n_surrogates!r}: give an integer >= 19 (p-values down to 0.05)")
    if float(np.ptp(x)) == 0.0:
        raise SysIdError("x is constant: there are no amplitudes to count")
    amps, sigma, d_obs, ratios, shape, kurt = _tail_stats(t, x, q)
    if amps.size < _MIN_AMPLITUDES:
        raise SysIdError(f"only {amps.size} amplitudes counted (zero-up crossings): a distribution test needs "
                         f">= {_MIN_AMPLITUDES}; give a longer record")
    rng = np.random.default_rng(seed)
    # the surrogates on the longest FFT-friendly length within the record (at most a few dozen samples
    # fewer): a 3-h record of 216,001 samples (61 x 3541) transforms 26 times slower than 216,000
    m = _fast_length_at_most(x.size)
    xs, ts = x[:m], t[:m]
    mag = np.abs(np.fft.rfft(xs - xs.mean()))
    d_s, r_s, sh_s, k_s = [], [], [], []
    for _ in range(int(n_surrogates)):
        ph = rng.uniform(0.0, 2.0 * np.pi, mag.size)
        ph[0] = 0.0
        if m % 2 == 0:
            ph[-1] = 0.0  # the Nyquist coefficient of a real signal is real
        _, _, d, r, sh, k = _tail_stats(ts, np.fft.irfft(mag * np.exp(1j * ph), m), q)
        d_s.append(d)
        r_s.append(r)
        sh_s.append(sh)
        k_s.append(k)
    d_s, r_s, sh_s, k_s = np.array(d_s), np.array(r_s), np.array(sh_s), np.array(k_s)
    ks_p = (1.0 + float(np.sum(d_s >= d_obs))) / (1.0 + d_s.size)
    fin = np.isfinite(r_s)
    r_mean = np.array([float(np.mean(r_s[fin[:, i], i])) if fin[:, i].any() else math.nan for i in range(len(q))])
    r_std = np.array([float(np.std(r_s[fin[:, i], i])) if fin[:, i].any() else math.nan for i in range(len(q))])
    if math.isfinite(shape) and np.all(np.isfinite(sh_s)):
        p = _two_sided_p(shape, sh_s)
        direction = shape > float(np.mean(sh_s))
    else:
        p = ks_p
        i_top = int(np.argmax(q))
        direction = (ratios[i_top] > r_mean[i_top]) if math.isfinite(ratios[i_top]) else kurt > 0.0
    significant = p < alpha
    verdict = ("heavier" if direction else "lighter") if significant else "rayleigh"
    return TailTest(quantiles=q, ratios=tuple(float(v) for v in ratios),
                    ratio_expected=tuple(float(v) for v in r_mean), ratio_std=tuple(float(v) for v in r_std),
                    tail_shape=float(shape), p_value=float(p), significant=bool(significant), verdict=verdict,
                    ks_statistic=d_obs, ks_p_value=float(ks_p), excess_kurtosis=kurt,
                    kurtosis_p_value=float(_two_sided_p(kurt, k_s)), sigma=sigma, n_amplitudes=int(amps.size))


# --------------------------------------------------------------------------- decays

@dataclass(frozen=True)
class DecayComparison:
    """A recorded free decay against the twin's (:func:`decay_comparison`).

    Attributes
    ----------
    recorded, twin : DecayAnalysis
        :func:`vtwin.signals.decay.analyse_decay` of each record.
    period_ratio, period_ratio_uncertainty : float
        Natural period recorded / twin and its standard deviation, -.
    period_significant : bool
        ``|period_ratio - 1|`` exceeds ``n_sigma`` standard deviations.
    damping_recorded, damping_recorded_uncertainty, damping_twin, damping_twin_uncertainty : float
        Damping ratio (fraction of critical) from the slope of ``ln a_n`` against the half-cycle index
        and its standard error, -.
    damping_difference, damping_difference_uncertainty : float
        Recorded minus twin, -.
    damping_significant : bool
        ``|damping_difference|`` exceeds ``n_sigma`` standard deviations.
    amplitude_slope_recorded, amplitude_slope_recorded_uncertainty, amplitude_slope_twin,
    amplitude_slope_twin_uncertainty : float
        ``p2`` of ``zeta(a) = p1 + p2 a`` (:class:`vtwin.signals.decay.QuadraticDampingFit`), 1/U.
    amplitude_dependent_recorded, amplitude_dependent_twin : bool
        ``p2 > n_sigma p2_se`` and ``p2`` changes the damping by more than ``min_relative_change``
        of the mean damping over the decay's amplitude range.
    amplitude_dependence_missing : bool
        The recording's damping depends on amplitude and the twin's does not.
    """

    recorded: DecayAnalysis
    twin: DecayAnalysis
    period_ratio: float
    period_ratio_uncertainty: float
    period_significant: bool
    damping_recorded: float
    damping_recorded_uncertainty: float
    damping_twin: float
    damping_twin_uncertainty: float
    damping_difference: float
    damping_difference_uncertainty: float
    damping_significant: bool
    amplitude_slope_recorded: float
    amplitude_slope_recorded_uncertainty: float
    amplitude_slope_twin: float
    amplitude_slope_twin_uncertainty: float
    amplitude_dependent_recorded: bool
    amplitude_dependent_twin: bool
    amplitude_dependence_missing: bool


def _line(x, y, w):
    """Weighted least-squares line y = c0 + c1 x: slope and its standard error scaled by the residual
    variance (NaN with 2 points)."""
    X = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(X.T @ (X * w[:, None]))
    coef = cov @ (X.T @ (w * y))
    dof = x.size - 2
    if dof <= 0:
        return float(coef[1]), math.nan
    s2 = float(np.sum(w * (y - X @ coef) ** 2)) / dof
    return float(coef[1]), math.sqrt(s2 * float(cov[1, 1]))


def _decay_figures(d: DecayAnalysis):
    """Natural period (s) and its relative error; damping ratio and its error, from the peak scatter.

    Noise of standard deviation s moves an extreme of amplitude a by about s / (a w^2) in time and
    its log amplitude by s / a: both lines are weighted by a^2 (the small late extremes would
    otherwise dominate the slopes through their leverage and make the errors optimistic)."""
    amp = d.amplitudes
    k = np.arange(amp.size, dtype=float)
    w = (amp / amp[0]) ** 2
    half, half_se = _line(k, d.peak_times_s, w)
    mu, mu_se = _line(k, np.log(amp), w)
    mu, mu_se = -mu / math.pi, mu_se / math.pi
    zeta = mu / math.sqrt(1.0 + mu * mu)
    zeta_se = mu_se / (1.0 + mu * mu) ** 1.5
    t_nat = 2.0 * half * math.sqrt(1.0 - zeta * zeta)
    return t_nat, half_se / half, zeta, zeta_se


def _amplitude_dependent(d: DecayAnalysis, n_sigma, min_rel):
    qf = d.quadratic_fit
    a = np.asarray(d.half_cycle_amplitudes)
    change = qf.p2 * float(np.ptp(a)) if a.size else 0.0
    return bool(math.isfinite(qf.p2_se) and qf.p2 > n_sigma * qf.p2_se
                and change > min_rel * abs(float(np.mean(d.zeta_n))))


def decay_comparison(t_s, x_rec, x_twin, *, t_twin_s=None, n_sigma: float = 2.0,
                     min_relative_change: float = 0.1, **decay_options) -> DecayComparison:
    """Natural period, damping and amplitude dependence of a recorded decay against the twin's.

    Parameters
    ----------
    t_s : array_like
        Times of the recorded decay, s (strictly increasing; uniform sampling not required).
    x_rec : array_like
        Recorded decaying DOF, U (rad for roll and pitch, m for heave).
    x_twin : array_like
        The twin's decay from the same initial condition, U.
    t_twin_s : array_like, optional
        Times of ``x_twin`` if they differ from ``t_s``, s.
    n_sigma : float
        Threshold of the ``*_significant`` and ``amplitude_dependent_*`` flags, standard deviations.
    min_relative_change : float
        Amplitude dependence must also change the damping by this fraction of the mean damping over
        the decay's amplitude range (a noise-free twin has tiny errors).
    **decay_options
        Passed to :func:`vtwin.signals.decay.analyse_decay` for both records (``mean``,
        ``min_amplitude_fraction``, ``skip_first``, ``noise_floor``, ...).

    Returns
    -------
    DecayComparison

    Raises
    ------
    SysIdError
        Either record cannot be analysed (the message says which and why).

    Notes
    -----
    The uncertainties come from the scatter of the extremes about straight lines: the extreme times
    against their index (slope = half the damped period) and ``ln a_n`` against the index (slope =
    ``-pi mu``), both weighted by ``a_n^2`` (the noise moves small extremes more).  Amplitude-dependent
    damping curves the second line, which inflates its error instead of biasing a single decrement; the
    quadratic part itself is ``p2`` of :func:`vtwin.signals.decay.analyse_decay` (its errors are slightly
    optimistic, see there).  Measured on 40 noisy linear decays (1 mrad noise on 0.2 rad) against a
    noise-free twin: the z-scores of period ratio and damping difference have a standard deviation of
    1.2, so a 2-sigma flag fires about 10 % of the time on a perfect twin; use ``n_sigma = 3`` for a
    campaign's worth of decays.
    """
    t_twin_s = t_s if t_twin_s is None else t_twin_s
    res = {}
    for name, tt, xx in (("recorded", t_s, x_rec), ("twin", t_twin_s, x_twin)):
        try:
            res[name] = analyse_decay(tt, xx, **decay_options)
        except DecayAnalysisError as e:
            raise SysIdError(f"{name} decay: {e}") from e
        except TypeError as e:
            raise SysIdError(f"decay option: {e}") from None
    rec, twin = res["recorded"], res["twin"]
    tr, tr_rel, zr, zr_se = _decay_figures(rec)
    tw, tw_rel, zw, zw_se = _decay_figures(twin)
    ratio = tr / tw
    ratio_se = ratio * math.sqrt(np.nansum([tr_rel**2, tw_rel**2]))
    dz = zr - zw
    dz_se = math.sqrt(np.nansum([zr_se**2, zw_se**2]))
    dep_r = _amplitude_dependent(rec, n_sigma, min_relative_change)
    dep_t = _amplitude_dependent(twin, n_sigma, min_relative_change)
    return DecayComparison(
        recorded=rec, twin=twin, period_ratio=float(ratio), period_ratio_uncertainty=float(ratio_se),
        period_significant=bool(abs(ratio - 1.0) > n_sigma * ratio_se),
        damping_recorded=float(zr), damping_recorded_uncertainty=float(zr_se),
        damping_twin=float(zw), damping_twin_uncertainty=float(zw_se),
        damping_difference=float(dz), damping_difference_uncertainty=float(dz_se),
        damping_significant=bool(abs(dz) > n_sigma * dz_se),
        amplitude_slope_recorded=float(rec.quadratic_fit.p2),
        amplitude_slope_recorded_uncertainty=float(rec.quadratic_fit.p2_se),
        amplitude_slope_twin=float(twin.quadratic_fit.p2),
        amplitude_slope_twin_uncertainty=float(twin.quadratic_fit.p2_se),
        amplitude_dependent_recorded=dep_r, amplitude_dependent_twin=dep_t,
        amplitude_dependence_missing=bool(dep_r and not dep_t))


# --------------------------------------------------------------------------- time-domain error

def nrmse(a, b, *, normalise: str = "std") -> float:
    """Normalised root-mean-square difference of ``b`` from the reference ``a``.

    Parameters
    ----------
    a : array_like
        Reference (the recording), U.
    b : array_like
        Prediction (the twin) on the same samples, U.
    normalise : {"std", "rms", "range"}
        Divide ``rms(b - a)`` by the standard deviation of ``a`` (default: 0 is perfect, 1 is no
        better than predicting the mean; a mean offset counts as error), by ``rms(a)``, or by
        ``max(a) - min(a)``.

    Returns
    -------
    float
        The normalised error, -.

    Raises
    ------
    SysIdError
        Shapes differ, NaN/inf, or a zero normaliser.
    """
    a = _finite_1d("a", a)
    b = _finite_1d("b", b, a.size)
    if a.size == 0:
        raise SysIdError("a is empty")
    funcs = {"std": np.std, "rms": lambda v: math.sqrt(float(np.mean(v * v))), "range": np.ptp}
    if normalise not in funcs:
        raise SysIdError(f"normalise = {normalise!r}: use 'std', 'rms' or 'range'")
    den = float(funcs[normalise](a))
    if den == 0.0:
        raise SysIdError(f"the reference's {normalise} is 0: nrmse is undefined; use another normalise")
    return math.sqrt(float(np.mean((b - a) ** 2))) / den


@dataclass(frozen=True)
class BandNRMSE:
    """Band-passed error of a prediction (:func:`band_nrmse`).

    Attributes
    ----------
    band_rad_s : tuple of float
        ``(low, high)``, rad/s.
    nrmse : float
        ``error_rms / reference_rms``, -; NaN when the reference has no energy in the band (its rms
        below 1e-12 of the whole reference's).
    reference_rms : float
        rms of the band-passed reference, U.
    error_rms : float
        rms of the band-passed difference ``b - a``, U.
    """

    band_rad_s: tuple
    nrmse: float
    reference_rms: float
    error_rms: float


def band_nrmse(t_s, a, b, bands) -> list[BandNRMSE]:
    """Error of ``b`` against ``a`` per frequency band (ideal FFT band-pass of the whole record).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Uniformly sampled times, s.
    a, b : array_like, shape (n,)
        Reference and prediction, U.
    bands : sequence of (low, high)
        Bands in rad/s; FFT bins with ``low <= w <= high`` are kept.

    Returns
    -------
    list of BandNRMSE

    Notes
    -----
    The band-pass keeps whole-record FFT bins (spacing ``2 pi / (N dt)``): bands that tile the axis
    split the error energy exactly (Parseval), and a band containing 0 keeps the mean offset.
    """
    t, (a, b), dt = _uniform_record(t_s, a=a, b=b)
    n = t.size
    omega = 2.0 * np.pi * np.fft.rfftfreq(n, dt)
    fa, fe = np.fft.rfft(a), np.fft.rfft(b - a)
    scale = math.sqrt(float(np.mean(a * a)))  # below 1e-12 of it a band's reference is round-off
    out = []
    for band in bands:
        try:
            lo, hi = (float(v) for v in band)
        except (TypeError, ValueError):
            raise SysIdError(f"band {band!r}: give (low, high) in rad/s") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
            raise SysIdError(f"band ({lo:g}, {hi:g}) rad/s: it needs 0 <= low < high")
        m = (omega >= lo) & (omega <= hi)
        ra = np.fft.irfft(np.where(m, fa, 0.0), n)
        re = np.fft.irfft(np.where(m, fe, 0.0), n)
        ref = math.sqrt(float(np.mean(ra * ra)))
        err = math.sqrt(float(np.mean(re * re)))
        out.append(BandNRMSE(band_rad_s=(lo, hi), nrmse=err / ref if ref > 1e-12 * scale else math.nan,
                             reference_rms=ref, error_rms=err))
    return out
