"""Locate metrics of vtwin.signals.sysid against synthetic records with known answers.

Conventions checked: Re(X e^{-i w t}) time dependence, positive transfer phase = response lags
(docs/conventions.md); lag of b behind a positive when b(t) = a(t - lag).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from vtwin.signals import sysid as si
from vtwin.base.errors import VtwinError
from vtwin.signals.sysid import SysIdError

WN = 0.6  # roll-like natural frequency, rad/s (T_n = 10.5 s)


# --------------------------------------------------------------------------- synthetic records

def sines(t, tau=0.0, *, seed=0, w_lo=0.2, w_hi=2.5, m=300):
    """Sum of m unit cosines at random frequencies and phases: (a(t), a(t - tau)), exact for any tau."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(w_lo, w_hi, m)
    ph = rng.uniform(0.0, 2.0 * np.pi, m)
    a = np.cos(np.outer(t, w) + ph).sum(axis=1) / math.sqrt(m / 2.0)
    b = np.cos(np.outer(t - tau, w) + ph).sum(axis=1) / math.sqrt(m / 2.0)
    return a, b


def oscillator(x, t, zeta, wn=WN):
    """Response of y'' + 2 zeta wn y' + wn^2 y = wn^2 x integrated in the time domain (convention-free)."""
    _, y, _ = signal.lsim(signal.lti([wn**2], [1.0, 2.0 * zeta * wn, wn**2]), x, t)
    return y


def h_oscillator(w, zeta, wn=WN):
    """Its transfer function in the project's e^{-i w t} convention: d/dt -> -i w."""
    return wn**2 / (wn**2 - w**2 - 2j * zeta * wn * w)


def gaussian_roll(seed, *, duration=3 * 3600.0, dt=0.5, zeta=0.05):
    """Gaussian narrow-band roll-like process: JONSWAP-like wave spectrum (Tp 10 s) through the oscillator,
    complex-Gaussian Fourier coefficients; unit variance."""
    rng = np.random.default_rng(seed)
    n = int(duration / dt)
    w = 2.0 * np.pi * np.fft.rfftfreq(n, dt)
    s = np.zeros_like(w)
    m = w > 0
    wp = 2.0 * np.pi / 10.0
    s[m] = w[m] ** -5 * np.exp(-1.25 * (wp / w[m]) ** 4) * np.abs(h_oscillator(w[m], zeta)) ** 2
    c = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) * np.sqrt(s)
    x = np.fft.irfft(c, n)
    return np.arange(n) * dt, x / x.std()


# --------------------------------------------------------------------------- transfer_function

def test_transfer_phase_convention_delayed_and_scaled_signal():
    dt, tau, gain = 0.1, 0.8, 2.5
    t = np.arange(0.0, 1200.0, dt)
    x, xd = sines(t, tau)
    est = si.transfer_function(t, x, gain * xd, omega_max=3.0)
    band = (est.omega_rad_s > 0.3) & (est.omega_rad_s < 2.4)  # inside the input's 0.2..2.5 rad/s
    assert est.coherence[band].min() > 0.99  # a noise-free linear relation
    # |H| = 2.5: the only error is window leakage of the lines, < 1 % at coherence 0.99
    np.testing.assert_allclose(est.gain[band], gain, rtol=0.01)
    # y = 2.5 x(t - 0.8): H = 2.5 e^{+i w tau} in the e^{-i w t} convention, a positive phase (lag)
    err = si._wrap(est.phase_rad[band] - est.omega_rad_s[band] * tau)
    assert np.max(np.abs(err)) < 0.02  # leakage, rad
    # scipy's own ratio has the opposite sign: the conjugation must happen
    assert np.median(est.phase_rad[band & (est.omega_rad_s < 1.0)]) > 0

    # one harmonic, the definition itself: y = 0.5 cos(w t - 0.6) lags x = cos(w t) by 0.6 rad
    nper = 1024
    w0 = 2.0 * np.pi * 40 / (nper * dt)  # on a bin: no leakage
    t2 = np.arange(8 * nper) * dt
    e2 = si.transfer_function(t2, np.cos(w0 * t2), 0.5 * np.cos(w0 * t2 - 0.6), nperseg=nper)
    i = int(np.argmin(np.abs(e2.omega_rad_s - w0)))
    assert abs(e2.gain[i] - 0.5) < 1e-9 and abs(e2.phase_rad[i] - 0.6) < 1e-9


def test_transfer_oscillator_phase_and_error_calibration():
    """Roll oscillator driven by white noise, output noise: H1 against theory, random error against
    Bendat & Piersol's formula (scatter / predicted error ~ 1)."""
    dt = 0.2
    t = np.arange(0.0, 7200.0, dt)
    z_gain, z_phase = [], []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        x = rng.standard_normal(t.size)
        y = oscillator(x, t, 0.05) + 0.5 * rng.standard_normal(t.size)
        est = si.transfer_function(t, x, y, omega_max=2.0)
        assert est.nperseg == 4096 and est.n_segments == 16  # default rule: 2^12 <= 36000/8
        assert est.uncertainty.n_effective == pytest.approx(16 / (1 + 2 * (15 / 16) / 36), rel=1e-9)  # Hann rho=1/6
        h = h_oscillator(est.omega_rad_s, 0.05)
        m = (est.coherence > 0.7) & (est.omega_rad_s > 0.2)
        z_gain.append(np.log(est.gain[m] / np.abs(h[m])) / est.uncertainty.gain_rel_std[m])
        z_phase.append(si._wrap(est.phase_rad[m] - np.angle(h[m])) / est.uncertainty.phase_std_rad[m])
        i = int(np.argmin(np.abs(est.omega_rad_s - WN)))
        # at resonance the response lags the input by a quarter period: +pi/2 (3 sigma + the bin offset)
        assert abs(est.phase_rad[i] - np.angle(h[i])) < 3 * est.uncertainty.phase_std_rad[i] + 1e-3
        assert np.angle(h_oscillator(WN, 0.05)) == pytest.approx(np.pi / 2) and 1.2 < est.phase_rad[i] < 1.9
    zg, zp = np.concatenate(z_gain), np.concatenate(z_phase)
    # ~290 bins, about half of them independent: the std of a unit normal sample is known to ~6 %;
    # the first-order formula and the upward bias of estimated coherence add up to ~15 % (measured 1.0-1.2)
    assert 0.8 < np.std(zg) < 1.3 and 0.8 < np.std(zp) < 1.3
    assert abs(np.mean(zg)) < 0.3 and abs(np.mean(zp)) < 0.3  # no bias beyond 1/3 sigma


def test_transfer_bad_input_messages():
    t = np.arange(0.0, 100.0, 0.1)
    x = np.sin(t)
    with pytest.raises(SysIdError, match="segments"):
        si.transfer_function(t[:70], x[:70], x[:70])  # 70 samples: 3 segments of the minimum 32
    y = x.copy()
    y[17] = np.nan
    with pytest.raises(SysIdError, match="index 17"):
        si.transfer_function(t, x, y)
    tg = t.copy()
    tg[500:] += 0.35  # a clock jump
    with pytest.raises(SysIdError, match=r"not uniformly sampled.*index 499"):
        si.transfer_function(tg, x, x)
    with pytest.raises(SysIdError, match="not strictly increasing"):
        si.transfer_function(t[::-1], x, x)
    with pytest.raises(SysIdError, match="constant"):
        si.transfer_function(t, np.ones_like(t), x)
    with pytest.raises(SysIdError, match="samples but t_s"):
        si.transfer_function(t, x[:-1], x)
    with pytest.raises(SysIdError, match="nperseg"):
        si.transfer_function(t, x, x, nperseg=8)
    with pytest.raises(SysIdError, match="omega_max"):
        si.transfer_function(t, x, x, omega_max=1e-3)
    assert issubclass(SysIdError, VtwinError)
    # time-stamp jitter (0.1 % of the step per stamp) within the 1 % tolerance is accepted
    tj = t + 1e-4 * np.random.default_rng(0).standard_normal(t.size)  # steps vary by <= 0.6 % of dt
    si.transfer_function(np.sort(tj), x, x)


# --------------------------------------------------------------------------- compare_transfer

@pytest.fixture(scope="module")
def roll_trials():
    """One white-noise input, responses of zeta = 0.05 (recording), 0.08 (twin) and 0.05 (twin, other noise)."""
    dt = 0.2
    t = np.arange(0.0, 7200.0, dt)
    rng = np.random.default_rng(7)
    x = rng.standard_normal(t.size)
    y05, y08 = oscillator(x, t, 0.05), oscillator(x, t, 0.08)
    noise = 0.3 * y05.std()
    rec = si.transfer_function(t, x, y05 + noise * rng.standard_normal(t.size), omega_max=2.5)
    twin_bad = si.transfer_function(t, x, y08 + noise * rng.standard_normal(t.size), omega_max=2.5)
    twin_ok = si.transfer_function(t, x, y05 + noise * rng.standard_normal(t.size), omega_max=2.5)
    return rec, twin_bad, twin_ok


def test_compare_transfer_finds_missing_damping(roll_trials):
    rec, twin_bad, _ = roll_trials
    out = si.compare_transfer(rec, twin_bad)
    assert len(out) == 1  # one resonance -> one default band
    b = out[0]
    assert b.band_rad_s[0] < WN < b.band_rad_s[1]
    assert b.significant and b.n_bins >= 3
    # expected: the true ratio (1.6 at the peak, ~1.2 at the band edges) averaged in log with the
    # same inverse-variance weights over the band's bins
    w = rec.omega_rad_s
    sel = (w >= b.band_rad_s[0]) & (w <= b.band_rad_s[1])
    wt = 1.0 / (rec.uncertainty.gain_rel_std[sel] ** 2 + twin_bad.uncertainty.gain_rel_std[sel] ** 2)
    lr = np.log(np.abs(h_oscillator(w[sel], 0.05) / h_oscillator(w[sel], 0.08)))
    truth = math.exp(np.sum(wt * lr) / np.sum(wt))
    # 3 sigma plus 1 % for the different resolution bias of the two peaks (measured: 0.1 sigma off)
    assert abs(b.gain_ratio - truth) < 3 * b.gain_ratio_uncertainty + 0.01 * truth
    assert b.gain_ratio > 1.25 and b.gain_ratio_uncertainty < 0.03  # 1.33 +- 0.012 measured
    # a band above resonance where both damping values give the same gain within 0.5 %
    hi = si.compare_transfer(rec, twin_bad, bands_rad_s=[(1.3, 2.0)])[0]
    assert not hi.significant and abs(hi.gain_ratio - 1) < 3 * hi.gain_ratio_uncertainty + 0.005


def test_compare_transfer_control_and_model(roll_trials):
    rec, _, twin_ok = roll_trials
    bands = [(0.2 + 0.2 * k, 0.4 + 0.2 * k) for k in range(7)]  # 0.2..1.6 rad/s, coherent throughout
    out = si.compare_transfer(rec, twin_ok, bands_rad_s=bands)
    z = np.array([math.log(b.gain_ratio) / (b.gain_ratio_uncertainty / b.gain_ratio) for b in out])
    zp = np.array([b.phase_diff_rad / b.phase_diff_uncertainty_rad for b in out])
    # same system, independent noise: 14 z-scores of a well-calibrated error are below 3 in magnitude
    # (P(any above) = 4 %), at most 2 above 2 (expected 0.6)
    assert np.all(np.abs(z) < 3) and np.all(np.abs(zp) < 3)
    assert sum(b.significant for b in out) + sum(b.phase_significant for b in out) <= 2
    # against the exact model on a coarse grid (log-gain / phase interpolation), no error on the model side
    wm = np.linspace(0.05, 3.0, 150)
    outm = si.compare_transfer(rec, (wm, h_oscillator(wm, 0.05)), bands_rad_s=bands)
    assert sum(b.significant for b in outm) <= 2
    # a band where no bin is coherent (beyond omega_max): reported, empty, not significant
    empty = si.compare_transfer(rec, twin_ok, bands_rad_s=[(2.6, 3.0)])[0]
    assert empty.n_bins == 0 and not empty.significant and math.isnan(empty.gain_ratio)


def test_compare_transfer_band_error_calibration():
    """Band z-scores of one system against itself (independent noise) over 6 records: std ~ 1 only if
    the correlation of neighbouring Hann bins (0.44 squared) is in the band variance (without: 1.25)."""
    dt = 0.2
    t = np.arange(0.0, 7200.0, dt)
    bands = [(0.2 + 0.2 * k, 0.4 + 0.2 * k) for k in range(7)]
    z = []
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        x = rng.standard_normal(t.size)
        y = oscillator(x, t, 0.05)
        noise = 0.3 * y.std()
        a = si.transfer_function(t, x, y + noise * rng.standard_normal(t.size), omega_max=2.5)
        b = si.transfer_function(t, x, y + noise * rng.standard_normal(t.size), omega_max=2.5)
        for bm in si.compare_transfer(a, b, bands_rad_s=bands):
            if bm.n_bins:
                z += [math.log(bm.gain_ratio) / (bm.gain_ratio_uncertainty / bm.gain_ratio),
                      bm.phase_diff_rad / bm.phase_diff_uncertainty_rad]
    z = np.array(z)
    assert z.size >= 70  # a band may lose its coherent bins in one record
    # ~80 z-scores: their std is known to +-8 %; measured 0.98 (0.75..1.2 is +-3 of that)
    assert 0.75 < np.std(z) < 1.2 and abs(np.mean(z)) < 0.35


def test_compare_transfer_default_bands_two_peaks_and_errors():
    dt = 0.25
    t = np.arange(0.0, 7200.0, dt)
    rng = np.random.default_rng(3)
    x = rng.standard_normal(t.size)
    y = oscillator(x, t, 0.04, wn=0.5) + 0.5 * oscillator(x, t, 0.04, wn=1.1)
    est = si.transfer_function(t, x, y + 0.05 * rng.standard_normal(t.size), omega_max=2.0)
    bands = si.compare_transfer(est, est)
    assert len(bands) == 2
    (lo0, hi0), (lo1, hi1) = bands[0].band_rad_s, bands[1].band_rad_s
    assert lo0 < 0.5 < hi0 and lo1 < 1.1 < hi1
    assert all(b.gain_ratio == pytest.approx(1.0) and not b.significant for b in bands)
    coarse = si.transfer_function(t, x, y, nperseg=1024)
    with pytest.raises(SysIdError, match="resolutions"):
        si.compare_transfer(est, coarse)
    with pytest.raises(SysIdError, match="low < high"):
        si.compare_transfer(est, est, bands_rad_s=[(1.0, 0.5)])
    with pytest.raises(SysIdError, match="tuple"):
        si.compare_transfer(est, "twin")


# --------------------------------------------------------------------------- time_lag

@pytest.mark.parametrize("tau", [0.37, -1.234])
def test_time_lag_subsample_with_noise(tau):
    dt = 0.1
    t = np.arange(0.0, 1800.0, dt)
    a, b = sines(t, tau, seed=1, w_lo=0.3, w_hi=1.5, m=200)
    rng = np.random.default_rng(2)
    a = a + 0.1 * rng.standard_normal(t.size)  # 10 % noise on each channel
    b = b + 0.1 * rng.standard_normal(t.size)
    lag = si.time_lag(t, a, b, max_lag_s=5.0)
    # parabola vertex: measured errors <= 0.002 s over 5 seeds; 0.01 s = dt/10 fails without the
    # interpolation (0.37 s would come out as 0.4 s)
    assert abs(lag.lag_s - tau) < 0.01
    assert lag.resolution_s == pytest.approx(dt) and lag.correlation > 0.98  # 1/(1 + 0.01) for 10 % noise
    # phase-slope cross-check over the coherent band: within 3 of its sigma (a few ms)
    assert abs(lag.phase_lag_s - tau) < 3 * lag.phase_lag_std_s and lag.phase_lag_std_s < 0.01
    assert lag.consistent and lag.n_coherent_bins > 20


def test_time_lag_errors():
    dt = 0.1
    t = np.arange(0.0, 600.0, dt)
    a, b = sines(t, 3.0, seed=4, w_lo=0.3, w_hi=1.5, m=100)
    with pytest.raises(SysIdError, match="edge of the search window"):
        si.time_lag(t, a, b, max_lag_s=1.0)  # the true lag (3 s) is outside
    assert si.time_lag(t, a, b, max_lag_s=5.0).lag_s == pytest.approx(3.0, abs=0.01)
    with pytest.raises(SysIdError, match="half the record"):
        si.time_lag(t, a, b, max_lag_s=400.0)
    with pytest.raises(SysIdError, match="2 samples"):
        si.time_lag(t, a, b, max_lag_s=0.1)
    with pytest.raises(SysIdError, match="constant"):
        si.time_lag(t, a, np.zeros_like(a), max_lag_s=5.0)
    bn = b.copy()
    bn[-1] = np.inf
    with pytest.raises(SysIdError, match="NaN/inf"):
        si.time_lag(t, a, bn, max_lag_s=5.0)


# --------------------------------------------------------------------------- amplitude_dependence

def test_amplitude_dependence_trends():
    levels = np.array([0.5, 1.0, 1.5, 2.0])  # wave rms, m
    rng = np.random.default_rng(5)
    noise = 0.03  # 3 % gain error per trial
    # viscous roll damping: resonant gain ~ level^-0.3
    falls = [(L, 2.0 * L**-0.3 * (1 + noise * rng.standard_normal()), 2.0 * L**-0.3 * noise) for L in levels]
    tr = si.amplitude_dependence(falls)
    assert tr.trend == "falls"
    assert abs(tr.slope + 0.3) < 3 * tr.slope_uncertainty  # sigma = 0.03 / sqrt(sum (ln L - mean)^2) = 0.03
    assert tr.relative_change_per_doubling == pytest.approx(2.0**tr.slope - 1.0)
    assert tr.slope_uncertainty == pytest.approx(0.03 / np.std(np.log(levels)) / 2, rel=0.5)
    grows = [(L, 1.0 * L**0.25 * (1 + noise * rng.standard_normal())) for L in levels]
    assert si.amplitude_dependence(grows).trend == "grows"
    flat = [(L, 1.0 + noise * rng.standard_normal(), noise) for L in levels]
    tf = si.amplitude_dependence(flat)
    assert tf.trend == "flat" and abs(tf.slope) < tf.threshold * tf.slope_uncertainty
    # three trials without errors: Student-t threshold (dof 1) far above 2
    # (slope 0.14 +- 0.02: "grows" at a normal 2 sigma, not with one degree of freedom)
    t3 = si.amplitude_dependence([(1.0, 1.0), (2.0, 1.12), (3.0, 1.16)])
    assert t3.threshold > 10 and t3.trend == "flat" and abs(t3.slope) > 2 * t3.slope_uncertainty


def test_amplitude_dependence_errors():
    with pytest.raises(SysIdError, match="third trial"):
        si.amplitude_dependence([(1.0, 1.0), (2.0, 0.9)])
    with pytest.raises(SysIdError, match="same input level"):
        si.amplitude_dependence([(1.0, 1.0, 0.1), (1.0, 0.9, 0.1)])
    with pytest.raises(SysIdError, match="positive"):
        si.amplitude_dependence([(1.0, -1.0), (2.0, 0.9), (3.0, 0.8)])
    with pytest.raises(SysIdError, match="every trial or for none"):
        si.amplitude_dependence([(1.0, 1.0, 0.1), (2.0, 0.9), (3.0, 0.8)])
    with pytest.raises(SysIdError, match="at least two"):
        si.amplitude_dependence([(1.0, 1.0, 0.1)])


# --------------------------------------------------------------------------- rayleigh_tail

def test_rayleigh_tail_gaussian_is_rayleigh():
    verdicts = []
    for seed in range(8):
        t, x = gaussian_roll(seed)
        res = si.rayleigh_tail(t, x, n_surrogates=49)
        verdicts.append(res.verdict)
    # a 5 % test: 8 Gaussian records give >= 3 false alarms with probability 0.6 %
    assert verdicts.count("rayleigh") >= 6, verdicts
    assert res.n_amplitudes > 900  # 3 h of a ~10 s process
    # the observed ratios fall within 3 surrogate standard deviations of what a Gaussian gives
    assert np.all(np.abs(np.subtract(res.ratios, res.ratio_expected)) < 3 * np.array(res.ratio_std))
    # finite bandwidth: counted crests are a few % below Rayleigh(sigma) at the 0.99 quantile, not more
    assert 0.95 < res.ratio_expected[2] < 1.01


@pytest.mark.parametrize("c, verdict, seed", [(0.05, "heavier", 11), (-0.03, "lighter", 11), (-0.02, "lighter", 21)])
def test_rayleigh_tail_cubic_distortion(c, verdict, seed):
    """x + c x^3 (sigma 1): c > 0 stretches the tail (softening-like), c < 0 compresses it (hardening-like);
    monotonic up to 3.3 sigma for c = -0.03."""
    t, x = gaussian_roll(seed)
    res = si.rayleigh_tail(t, x + c * x**3)
    if c == -0.02:
        # the weak case: the tail shape finds it (10 records of 10, measured), the KS distance does not here
        assert res.ks_p_value > 0.05
    assert res.verdict == verdict and res.significant and res.p_value < 0.05
    assert (res.ratios[2] > res.ratio_expected[2]) == (c > 0)  # the 0.99 quantile moves with the tail
    assert (res.excess_kurtosis > 0) == (c > 0) and res.kurtosis_p_value < 0.05


def test_rayleigh_tail_errors():
    t, x = gaussian_roll(0, duration=200.0)
    with pytest.raises(SysIdError, match="amplitudes counted"):
        si.rayleigh_tail(t, x)  # ~20 crests in 200 s
    t, x = gaussian_roll(0, duration=1200.0)
    x[5] = np.nan
    with pytest.raises(SysIdError, match="NaN"):
        si.rayleigh_tail(t, x)
    with pytest.raises(SysIdError, match="quantiles"):
        si.rayleigh_tail(t, np.nan_to_num(x), quantiles=(0.5, 1.0))


# --------------------------------------------------------------------------- decay_comparison

def _decay(zeta, t_n, *, b2=0.0, amp=0.2, fs=10.0, duration=200.0, noise=0.0, seed=0):
    """y'' + 2 zeta wn y' + b2 y'|y'| + wn^2 y = 0 from rest at amp (b2 in 1/rad)."""
    wn = 2.0 * math.pi / t_n
    t = np.arange(0.0, duration, 1.0 / fs)
    sol = solve_ivp(lambda _t, s: [s[1], -2 * zeta * wn * s[1] - b2 * s[1] * abs(s[1]) - wn**2 * s[0]],
                    (0.0, duration), [amp, 0.0], t_eval=t, method="DOP853", rtol=1e-10, atol=1e-12)
    return t, sol.y[0] + noise * np.random.default_rng(seed).standard_normal(t.size)


def test_decay_comparison_period_and_quadratic_damping():
    t, twin = _decay(0.03, 10.0)
    # recording: 4 % longer period and quadratic damping (viscous roll damping), 1 mrad noise
    _, rec = _decay(0.03, 10.4, b2=1.5, noise=1e-3, seed=1)
    c = si.decay_comparison(t, rec, twin)
    assert c.period_significant
    assert c.period_ratio == pytest.approx(1.04, abs=3 * c.period_ratio_uncertainty + 0.002)  # + damping's share
    assert c.damping_significant and c.damping_difference > 0
    assert c.amplitude_dependent_recorded and not c.amplitude_dependent_twin and c.amplitude_dependence_missing
    # zeta_eq(a) = zeta1 + (4 / (3 pi)) b2 a (decay module docstring): p2 = 0.637 /rad at b2 = 1.5 /rad
    p2 = 4.0 / (3.0 * math.pi) * 1.5
    assert c.amplitude_slope_recorded == pytest.approx(p2, rel=0.1)  # measured 4 %: noise, second order


def test_decay_comparison_control_and_errors():
    t, twin = _decay(0.03, 10.0)
    _, rec = _decay(0.03, 10.0, noise=1e-3, seed=2)
    # at 3 sigma: z-scores over 40 noisy decays had a std of 1.2 (measured), a 2-sigma flag fires ~10 %
    c = si.decay_comparison(t, rec, twin, n_sigma=3.0)
    assert not c.period_significant and not c.damping_significant and not c.amplitude_dependence_missing
    assert abs(c.period_ratio - 1) < 1e-3 and abs(c.damping_difference) < 2e-3  # 1 mrad on 0.2 rad
    assert c.damping_twin == pytest.approx(0.03, rel=1e-3)  # the noise-free twin's regression is exact
    with pytest.raises(SysIdError, match="recorded decay"):
        si.decay_comparison(t, np.full_like(rec, 0.1), twin)
    bad = twin.copy()
    bad[3] = np.nan
    with pytest.raises(SysIdError, match="twin decay.*NaN"):
        si.decay_comparison(t, rec, bad)


# --------------------------------------------------------------------------- nrmse

def test_nrmse_and_band_nrmse():
    n, dt = 4000, 0.1
    t = np.arange(n) * dt
    w1, w2 = 2 * np.pi * 20 / (n * dt), 2 * np.pi * 200 / (n * dt)  # on FFT bins: 0.314 and 3.14 rad/s
    a = np.sin(w1 * t) + np.sin(w2 * t)
    b = np.sin(w1 * t) + 1.1 * np.sin(w2 * t)
    # rms(b - a) = 0.1 / sqrt(2); std(a) = 1
    assert si.nrmse(a, b) == pytest.approx(0.1 / math.sqrt(2), rel=1e-9)
    assert si.nrmse(a, a + 0.5, normalise="rms") == pytest.approx(0.5, rel=1e-9)
    assert si.nrmse(a, a + 0.5, normalise="range") == pytest.approx(0.5 / np.ptp(a), rel=1e-9)
    lo, hi = si.band_nrmse(t, a, b, [(0.1, 1.0), (2.0, 4.0)])
    assert lo.nrmse == pytest.approx(0.0, abs=1e-12) and hi.nrmse == pytest.approx(0.1, rel=1e-9)
    assert hi.reference_rms == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    empty = si.band_nrmse(t, a, b, [(5.0, 6.0)])[0]
    assert math.isnan(empty.nrmse)
    with pytest.raises(SysIdError, match="undefined"):
        si.nrmse(np.ones(5), np.zeros(5))
    with pytest.raises(SysIdError, match="samples"):
        si.nrmse(a, b[:-1])
    with pytest.raises(SysIdError, match="uniformly"):
        si.band_nrmse(np.r_[t[:10], t[10:] + 1.0], a, b, [(0.1, 1.0)])


def test_transfer_functions_are_scipys_welch_estimates_with_the_input_transformed_once():
    # the Welch estimate of sysid (segments transformed once per record) against scipy.signal.csd / welch,
    # on an awkward record length (216,001 samples: a 3-h trial at 20 Hz): equal to rounding
    from vtwin.signals.sysid import default_nperseg, transfer_functions

    rng = np.random.default_rng(3)
    n = 216001
    t = np.arange(n) * 0.05
    x = rng.standard_normal(n)
    ys = [np.convolve(x, rng.standard_normal(40), "same") + 0.2 * rng.standard_normal(n) for _ in range(2)]
    est = transfer_functions(t, x, ys)
    nps = default_nperseg(n)
    kw = dict(fs=20.0, window=signal.get_window("hann", nps), nperseg=nps, noverlap=nps // 2, detrend="constant")
    _, pxx = signal.welch(x, **kw)
    for e, y in zip(est, ys):
        f, pxy = signal.csd(x, y, **kw)
        _, pyy = signal.welch(y, **kw)
        k = f > 0
        np.testing.assert_allclose(e.H, np.conj(pxy[k]) / pxx[k], rtol=1e-9)
        np.testing.assert_allclose(e.coherence, np.clip(np.abs(pxy[k]) ** 2 / (pxx[k] * pyy[k]), 0, 1), rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(e.syy * 2 * np.pi, pyy[k], rtol=1e-9)
