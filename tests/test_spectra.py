"""Analytical tests of vtwin.signals.spectra (wave spectra, spreading, random-phase components)."""

import numpy as np
import pytest
from scipy import integrate, optimize

from vtwin.signals import spectra as sp

HS, TP = 2.5, 9.0
WP = 2 * np.pi / TP


def _grid(n=40001, top=40.0):
    # 0 .. 40 omega_p: the PM tail above 40 omega_p holds 1 - exp(-1.25 / 40^4) = 4.9e-7 of m0;
    # trapezoid error on this grid (h = 1e-3 omega_p) is < 1e-7 of m0.
    return np.linspace(0.0, top * WP, n)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_jonswap_exact_integral_is_hs2_over_16(gamma):
    w = _grid()
    m0 = np.trapezoid(sp.jonswap(w, HS, TP, gamma), w)
    # tolerance: tail 4.9e-7 + trapezoid < 1e-7 of m0 (see _grid)
    assert m0 == pytest.approx(HS**2 / 16, rel=1e-6)


def test_jonswap_exact_integral_by_quadrature():
    # grid-free check of the normalising constant: adaptive quadrature, split at the peak
    f = lambda w: float(sp.jonswap(np.array([w]), HS, TP, 3.3)[0])
    m0 = integrate.quad(f, 0.2 * WP, WP, epsrel=1e-12)[0] + integrate.quad(f, WP, np.inf, epsrel=1e-12)[0]
    assert m0 == pytest.approx(HS**2 / 16, rel=1e-10)


@pytest.mark.parametrize("gamma, expected", [(1.0, -6.351e-4), (3.3, -2.6247e-3)])
def test_goda_alpha_error_as_documented(gamma, expected):
    ratio = sp.goda_alpha(gamma) / sp.jonswap_alpha(gamma)
    assert ratio - 1 == pytest.approx(expected, abs=2e-7)
    w = _grid()
    m0 = np.trapezoid(sp.jonswap(w, HS, TP, gamma, normalise="goda"), w)
    assert m0 / (HS**2 / 16) == pytest.approx(ratio, rel=1e-6)


def test_pierson_moskowitz_is_jonswap_gamma_1_and_integrates_exactly():
    w = _grid()
    np.testing.assert_allclose(sp.pierson_moskowitz(w, HS, TP), sp.jonswap(w, HS, TP, 1.0), rtol=1e-12, atol=0)
    # closed form of the partial integral: int_0^W S = Hs^2/16 exp(-1.25 (wp/W)^4)
    top = 3.0 * WP
    ww = np.linspace(0, top, 200001)
    part = np.trapezoid(sp.pierson_moskowitz(ww, HS, TP), ww)
    assert part == pytest.approx(HS**2 / 16 * np.exp(-1.25 / 3.0**4), rel=1e-8)


@pytest.mark.parametrize("gamma", [1.0, 3.3])
def test_peak_at_two_pi_over_tp(gamma):
    res = optimize.minimize_scalar(lambda w: -sp.jonswap(np.array([w]), HS, TP, gamma)[0],
                                   bracket=(0.8 * WP, WP * 1.01, 1.3 * WP), tol=1e-12)
    assert res.x == pytest.approx(WP, rel=1e-6)
    w = _grid()
    assert abs(w[np.argmax(sp.pierson_moskowitz(w, HS, TP))] - WP) <= w[1] - w[0]


def test_spectrum_zero_at_zero_frequency_and_rejects_bad_input():
    assert sp.jonswap(np.array([0.0]), HS, TP)[0] == 0.0
    with pytest.raises(ValueError):
        sp.jonswap([-1.0], HS, TP)
    with pytest.raises(ValueError):
        sp.jonswap([1.0], HS, TP, normalise="nope")
    with pytest.raises(ValueError):
        sp.pierson_moskowitz([1.0], -1.0, TP)


def test_white_noise_paper_level_full_scale():
    """Xiahou et al. §2.4: Hs 2.1 m full scale (6 cm model), 1:35, corners 1.4/1.8/8/10 rad/s model."""
    corners_full = sp.froude_scale_frequency(sp.PAPER_WHITE_NOISE_CORNERS, scale=sp.PAPER_SCALE)
    s0_full = sp.trapezoid_level(2.1, omega_corners=corners_full)
    assert s0_full == pytest.approx(0.22, abs=0.005)          # the paper quotes 2 digits
    assert s0_full == pytest.approx(0.22035, abs=1e-5)
    # same level via model scale + Froude scaling of the spectrum (S * lambda^2.5)
    w_model = np.linspace(0, 12, 1201)
    s_model = sp.trapezoid_white_noise(w_model, 2.1 / 35)
    w_full, s_full = sp.froude_scale_spectrum(w_model, s_model, scale=35)
    assert s_full.max() == pytest.approx(s0_full, rel=1e-12)
    # the trapezoid integrates exactly to Hs^2/16 on a grid containing its corners
    assert np.trapezoid(s_model, w_model) == pytest.approx((2.1 / 35) ** 2 / 16, rel=1e-12)
    assert np.trapezoid(s_full, w_full) == pytest.approx(2.1**2 / 16, rel=1e-12)
    w = np.linspace(0, 2, 2001)
    s = sp.trapezoid_white_noise(w, 2.1, omega_corners=corners_full)
    assert s[w < corners_full[0]].max() == 0 and s[w > corners_full[3]].max() == 0
    inside = (w >= corners_full[1]) & (w <= corners_full[2])
    np.testing.assert_allclose(s[inside], s0_full, rtol=1e-12)


def test_froude_scaling_round_trip_and_m0():
    w = np.linspace(0.01, 3, 3000)
    s = sp.jonswap(w, HS, TP)
    w2, s2 = sp.froude_scale_spectrum(w, s, scale=1 / 35)
    assert np.trapezoid(s2, w2) == pytest.approx(np.trapezoid(s, w) / 35**2, rel=1e-12)
    w3, s3 = sp.froude_scale_spectrum(w2, s2, scale=35)
    np.testing.assert_allclose(w3, w, rtol=1e-13)
    np.testing.assert_allclose(s3, s, rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize("s_exp", [1.0, 4.0, 15.0])
def test_spreading_weights_sum_to_one_and_symmetric(s_exp):
    mean = np.pi * 0.75
    th = sp.direction_grid(mean, n=25)
    w = sp.spreading_cos2s(th, mean, s_exp)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(w, w[::-1], rtol=1e-12)
    assert np.argmax(w) == 12
    assert np.all(w >= 0)


def test_cos2s_density_normalised_and_discrete_matches_continuous():
    for s_exp in (0.5, 2.0, 10.0):
        total = integrate.quad(lambda t: sp.cos2s_density(t, 0.3, s_exp), 0.3 - np.pi, 0.3 + np.pi)[0]
        assert total == pytest.approx(1.0, rel=1e-10)
    th = sp.direction_grid(0.3, n=721)
    d = th[1] - th[0]
    np.testing.assert_allclose(sp.spreading_cos2s(th, 0.3, 4.0) / d, sp.cos2s_density(th, 0.3, 4.0),
                               rtol=1e-5, atol=1e-8)


def test_spectral_moment():
    w = np.linspace(0, 40 * WP, 40001)
    s = sp.pierson_moskowitz(w, HS, TP)
    assert sp.spectral_moment(w, s, 0) == pytest.approx(HS**2 / 16, rel=1e-6)
    # m1 of PM up to W in closed form: Hs^2/16 wp 1.25^(1/4) Gamma(3/4) Q(3/4, 1.25 (wp/W)^4)
    # (Q the regularised upper incomplete gamma); the untruncated m1 would differ by 2e-5 here.
    from scipy.special import gamma as G, gammaincc
    m1 = HS**2 / 16 * WP * 1.25**0.25 * G(0.75) * gammaincc(0.75, 1.25 / 40.0**4)
    assert sp.spectral_moment(w, s, 1) == pytest.approx(m1, rel=1e-7)


def test_wave_components_reproducible_and_phase_convention():
    w = np.linspace(0.2, 2.0, 50)
    a = sp.wave_components(lambda x: sp.jonswap(x, HS, TP), w, seed=7)
    b = sp.wave_components(sp.jonswap(w, HS, TP), w, seed=7)
    c = sp.wave_components(sp.jonswap(w, HS, TP), w, seed=8)
    r = sp.wave_components(sp.jonswap(w, HS, TP), w, seed=7, random_amplitudes=True)
    np.testing.assert_array_equal(a.phase, b.phase)
    np.testing.assert_array_equal(a.amplitude, b.amplitude)
    np.testing.assert_array_equal(a.phase, r.phase)            # phases drawn first
    assert not np.allclose(a.phase, c.phase)
    assert not np.allclose(a.amplitude, r.amplitude)
    t = np.array([0.0, 1.3, 7.7])
    expected = np.real(np.exp(-1j * np.outer(t, a.omega)) @ a.complex_amplitude)
    np.testing.assert_allclose(a.elevation(t), expected, atol=1e-12)


def test_realised_variance_deterministic_amplitudes_equals_m0():
    # Uniform grid omega_i = i d_omega: over one common period 2 pi / d_omega the cross
    # terms a_i a_j cos(...) average to zero exactly (discrete orthogonality with more than
    # 2 omega_max / d_omega samples), so the realised variance is sum a_i^2 / 2 to round-off.
    dw = 0.01
    w = dw * np.arange(1, 401)                      # up to 4 rad/s = 5.7 omega_p
    comps = sp.wave_components(lambda x: sp.jonswap(x, HS, TP), w, seed=3)
    period = 2 * np.pi / dw
    t = np.arange(2048) * (period / 2048)
    eta = comps.elevation(t)
    assert np.mean(eta) == pytest.approx(0.0, abs=1e-12)
    assert np.mean(eta**2) == pytest.approx(comps.variance, rel=1e-10)
    # sum S d_omega = m0 up to the tail above 4 rad/s (1 - exp(-1.25 (wp/4)^4) = 1.8e-3 for PM)
    # and the midpoint-rule error: tolerance 2e-3 relative
    assert comps.variance == pytest.approx(HS**2 / 16, rel=2e-3)
    # A 3 h record is not a common period: each cross term leaves its time average
    # a_i a_j cos(...) sinc(dw_ij T / 2); over random phases the standard deviation of the
    # realised variance is sqrt(sum_{i<j} (a_i a_j)^2 sinc^2 / 2) (0.32 % here); allow 4 of them.
    T = 3 * 3600.0
    t3 = np.arange(0, T, 0.75)
    x = (w[:, None] - w[None, :]) * T / 2
    sinc = np.sinc(x / np.pi)
    cross = np.outer(comps.amplitude, comps.amplitude) ** 2 * sinc**2 / 2
    np.fill_diagonal(cross, 0)
    sd = np.sqrt(cross.sum() / 2)
    assert abs(np.var(comps.elevation(t3)) - comps.variance) < 4 * sd


def test_random_amplitudes_variance_monte_carlo():
    # E[sum a^2/2] = sum S dw, Var = sum (S dw)^2 (a^2/2 is exponential); 3 standard errors.
    w = np.linspace(0.2, 3.0, 300)
    s = sp.jonswap(w, HS, TP)
    comps = [sp.wave_components(s, w, seed=k, random_amplitudes=True) for k in range(200)]
    dw = comps[0].d_omega
    mean_target = np.sum(s * dw)
    se = np.sqrt(np.sum((s * dw) ** 2) / len(comps))
    realised = np.mean([c.variance for c in comps])
    assert abs(realised - mean_target) < 3 * se
