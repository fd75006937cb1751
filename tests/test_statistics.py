"""Tests of vtwin.signals.statistics: Rayleigh law, spectral statistics, amplitude counting."""

import numpy as np
import pytest
from scipy import integrate

from vtwin.signals import spectra as sp
from vtwin.signals import statistics as st


def test_rayleigh_mean_highest_exact_values():
    # E[A | A > a_n], a_n = sigma sqrt(2 ln n), against direct quadrature of n * int a f(a) da
    sigma = 1.7
    for n, factor in [(3, 2.002151), (10, 2.545469), (100, 3.336467), (1000, 3.969671)]:
        a_n = sigma * np.sqrt(2 * np.log(n))
        direct = n * integrate.quad(lambda a: a * st.rayleigh_pdf(a, sigma), a_n, np.inf, epsrel=1e-12)[0]
        value = st.rayleigh_mean_highest(n, sigma)
        assert value == pytest.approx(direct, rel=1e-9)
        assert value / sigma == pytest.approx(factor, abs=1e-6)
    assert st.rayleigh_mean_highest(1, sigma) == pytest.approx(sigma * np.sqrt(np.pi / 2), rel=1e-12)


def test_rayleigh_pdf_and_exceedance_consistent():
    sigma = 0.8
    a = np.linspace(0, 6, 601)
    assert integrate.quad(lambda x: st.rayleigh_pdf(x, sigma), 0, np.inf)[0] == pytest.approx(1.0, rel=1e-10)
    # -dP/da = f (van Kessel & van der Velde Eq. 9-10)
    np.testing.assert_allclose(-np.gradient(st.rayleigh_exceedance(a, sigma), a)[1:-1],
                               st.rayleigh_pdf(a, sigma)[1:-1], atol=2e-4)
    assert st.rayleigh_exceedance(-1.0, sigma) == 1.0 and st.rayleigh_pdf(-1.0, sigma) == 0.0
    assert st.rayleigh_exceedance(sigma * np.sqrt(2 * np.log(3)), sigma) == pytest.approx(1 / 3)


def test_rayleigh_against_monte_carlo():
    sigma, n_samples = 1.3, 200_000
    a = np.random.default_rng(2024).rayleigh(sigma, size=n_samples)
    for level in (0.5, 1.0, 2.0, 3.0):
        p = float(st.rayleigh_exceedance(level * sigma, sigma))
        se = np.sqrt(p * (1 - p) / n_samples)             # binomial standard error
        assert abs(np.mean(a > level * sigma) - p) < 3 * se
    a_desc = np.sort(a)[::-1]
    for n in (3, 10, 100, 1000):
        k = n_samples // n
        q = sigma * np.sqrt(2 * np.log(n))
        mu = float(st.rayleigh_mean_highest(n, sigma))
        # upper-tail-mean estimator: Var = [Var(A | A > q) + (1 - 1/n)(mu - q)^2] / k,
        # E[A^2 | A > q] = q^2 + 2 sigma^2 (A^2 / 2 sigma^2 is exponential)
        se = np.sqrt((q**2 + 2 * sigma**2 - mu**2 + (1 - 1 / n) * (mu - q) ** 2) / k)
        assert abs(a_desc[:k].mean() - mu) < 3 * se


def _narrow_spectrum(w, *, w0=1.0, sw=0.1, m0=0.25):
    return m0 / (np.sqrt(2 * np.pi) * sw) * np.exp(-((w - w0) ** 2) / (2 * sw**2))


def test_spectral_statistics_definitions():
    w = np.linspace(0.3, 1.7, 1401)
    s = _narrow_spectrum(w)
    res = st.spectral_statistics(w, s, duration_s=3600.0)
    sigma = np.sqrt(res.m0)
    assert res.m0 == pytest.approx(0.25, rel=1e-9)
    assert res.sigma == pytest.approx(sigma)
    assert res.significant == pytest.approx(2 * sigma)
    assert res.one_3 == pytest.approx(2.002151 * sigma, rel=1e-6)
    assert res.one_1000 == pytest.approx(3.969671 * sigma, rel=1e-6)
    # m2 = m0 (w0^2 + sw^2) for the Gaussian shape
    assert res.tz == pytest.approx(2 * np.pi / np.sqrt(1.0 + 0.01), rel=1e-8)
    assert res.n_cycles == pytest.approx(3600.0 / res.tz)
    assert res.most_probable_max == pytest.approx(sigma * np.sqrt(2 * np.log(3600.0 / res.tz)))
    assert res.tp == pytest.approx(2 * np.pi, rel=1e-9)
    assert 0 < res.epsilon < 0.3
    assert res.expected_max > res.most_probable_max


def test_count_amplitudes_pure_sine():
    dt, w0, amp = 0.01, 2.0, 1.5
    t = np.arange(0, 100 * np.pi, dt)                     # 100 periods
    x = 0.3 + amp * np.sin(w0 * t - 1.0)                  # 100 up-crossings, 100 crests inside
    for method, count in (("zero_up", 99), ("peaks", 100)):
        a = st.count_amplitudes(t, x, method=method)
        assert a.size == count
        # sampled crests are low by at most (w0 dt)^2 / 8 = 5e-5 relative
        np.testing.assert_allclose(a, amp, rtol=(w0 * dt) ** 2 / 8 + 1e-9)


def test_count_amplitudes_methods_differ_on_riding_waves():
    t = np.arange(0, 200, 0.01)
    # riding crests: slope 0.73 < 1 keeps one up-crossing per wave but adds local maxima
    x = np.sin(t - 0.5) + 0.1 * np.sin(7.3 * t)
    n_up = st.count_amplitudes(t, x, method="zero_up").size
    n_pk = st.count_amplitudes(t, x, method="peaks").size
    assert n_up == 31                                      # 32 up-crossings in 200 s
    assert n_pk > 2 * n_up
    with pytest.raises(ValueError):
        st.count_amplitudes(t, x, method="nope")


def test_time_series_statistics_fields():
    t = np.arange(0, 60 * np.pi, 0.01)
    x = np.cos(t)
    r = st.time_series_statistics(t, x)
    assert r.n_amplitudes in (29, 30)
    assert r.tz == pytest.approx(2 * np.pi, rel=1e-6)
    assert r.sigma == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert r.significant == pytest.approx(2 * r.sigma)
    assert r.one_3 == pytest.approx(1.0, rel=1e-4) and r.max_observed == pytest.approx(1.0, rel=1e-4)
    assert np.isnan(r.one_100) and np.isnan(r.one_1000)   # fewer than 100 amplitudes
    r2 = st.time_series_statistics(t, x, duration_s=3 * 3600)
    assert r2.n_cycles == pytest.approx(3 * 3600 / r.tz)


def test_narrow_band_time_series_matches_spectral_statistics():
    """A Gaussian record synthesised from a narrow-band spectrum (Rayleigh amplitudes):
    counted statistics agree with the spectral ones within sampling error.

    Sampling error: the record variance has N_eff = T sw / sqrt(pi) (= T / int |rho_env|^2
    dtau for a Gaussian-shaped spectrum of width sw) effectively independent values, 7 400
    here.  For the amplitude means, taken relative to the record's own sigma, the ~20 900
    counted amplitudes are treated as independent (over 6 seeds the scatter of one_3 / sigma
    was 0.003, below the resulting standard error of 0.0073).  Tolerances: 3 standard errors.
    The time step keeps the sampled-crest bias, (omega dt)^2 / 24 on average = 0.07 %, small
    against them (at dt = 0.5 s it would be 1 %, as large as the tolerance).
    """
    w0, sw, m0 = 1.0, 0.1, 0.25
    n, dt = 2**20, 0.125
    T = n * dt                                     # 131072 s, one repeat period of the grid below
    dw = 2 * np.pi / T
    k = np.arange(int((w0 - 5 * sw) / dw), int((w0 + 5 * sw) / dw) + 1)
    w = k * dw
    s = _narrow_spectrum(w, w0=w0, sw=sw, m0=m0)
    comps = sp.wave_components(s, w, seed=11, random_amplitudes=True)
    # sum_k a_k cos(w_k t_n - phi_k) on t_n = n dt is the real part of one FFT (w_k dt n = 2 pi k n / N)
    c = np.zeros(n, dtype=complex)
    c[k] = comps.complex_amplitude
    x = np.fft.fft(c).real
    t = np.arange(n) * dt
    np.testing.assert_allclose(x[[0, 1234, 99999]], comps.elevation(t[[0, 1234, 99999]]), atol=1e-9)

    spec = st.spectral_statistics(w, s, duration_s=T)
    ts = st.time_series_statistics(t, x, duration_s=T)
    n_eff = T * sw / np.sqrt(np.pi)
    # variance: relative SE of a sample variance = sqrt(2 / N_eff) (random amplitudes also scatter m0)
    assert abs(ts.sigma**2 / spec.m0 - 1) < 3 * np.sqrt(2 / n_eff)
    # zero-crossing period: counted vs 2 pi sqrt(m0/m2) (20 000 crossings; 0.5 % tolerance)
    assert ts.tz == pytest.approx(spec.tz, rel=5e-3)
    # shape of the amplitude distribution, relative to the record's own sigma (removes the
    # variance scatter): one_3 / sigma = 2.0022, one_10 / sigma = 2.5455 for Rayleigh
    for frac, counted in ((3, ts.one_3), (10, ts.one_10)):
        q = np.sqrt(2 * np.log(frac))
        mu = float(st.rayleigh_mean_highest(frac, 1.0))
        se = np.sqrt((q**2 + 2 - mu**2 + (1 - 1 / frac) * (mu - q) ** 2) / (ts.n_amplitudes / frac))
        assert abs(counted / ts.sigma - mu) < 3 * se, (frac, counted / ts.sigma, mu, se)
    assert ts.significant == pytest.approx(2 * ts.sigma)
    # the largest amplitude: Gumbel around sigma sqrt(2 ln N), standard deviation
    # sigma pi / (sqrt 6 sqrt(2 ln N)); 3 of them around the expected maximum
    root = np.sqrt(2 * np.log(spec.n_cycles))
    assert abs(ts.max_observed - spec.expected_max) < 3 * spec.sigma * np.pi / (np.sqrt(6) * root)
    assert ts.most_probable_max == pytest.approx(spec.most_probable_max, rel=0.02)
