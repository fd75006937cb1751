"""Exceedance statistics against Rayleigh (vtwin.signals.exceedance; van Kessel & van der Velde Figs. 11-13)."""

import json
import math

import numpy as np
import pytest

from vtwin.signals.exceedance import (ExceedanceError, exceedance_analysis, fit_weibull_tail, plot_exceedance_analysis,
                              weibull_exceedance, weibull_most_probable_max)
from vtwin.signals.statistics import count_amplitudes

DT = 0.5
DURATION = 3 * 3600.0


def narrow_band(seed=4, *, duration=DURATION, dt=DT, w0=0.5, sw=0.04):
    """Gaussian process, unit std: random-phase cosines (deterministic amplitudes sqrt(2 S dw)) on the FFT grid
    dw = 2 pi / duration, Gaussian-shaped spectrum centred on w0 rad/s with std sw rad/s (a roll-like response)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / dt))
    t = np.arange(n) * dt
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    dw = w[1]
    s = np.exp(-0.5 * ((w - w0) / sw) ** 2)
    c = np.sqrt(2 * s * dw) * np.exp(1j * rng.uniform(0, 2 * np.pi, w.size))
    x = np.fft.irfft(c * n / 2, n)  # sum_k a_k cos(w_k t + phi_k)
    return t, x / x.std()


@pytest.fixture(scope="module")
def gauss():
    # seed 4: a typical realisation (|z| <= 0.5 below, k = 2.03); over seeds 1-7 the largest |z| is 3.0
    # (seed 1 at P = 0.02) and k spans 1.83-2.12, all with verdict "rayleigh"
    t, x = narrow_band()
    return t, x, exceedance_analysis(t, x)


# ----------------------------------------------------------------------------------------- (a) linear
def test_gaussian_exceedance_matches_rayleigh_within_sampling_error(gauss):
    t, x, r = gauss
    sigma = float(np.std(x))
    assert r.sigma == pytest.approx(sigma, rel=1e-12)
    for m in ("zero_up", "peaks"):
        a = r.methods[m].amplitude
        n = a.size
        assert 800 < n < 950  # 3 h / Tz = 12.6 s: about 860 cycles (measured 860-880)
        for p in (0.5, 0.2, 0.1, 0.05, 0.02):
            level = sigma * math.sqrt(2 * math.log(1 / p))  # Rayleigh: P(A > level) = p
            emp = np.mean(a > level)
            se = math.sqrt(p * (1 - p) / n)  # binomial standard error for n independent amplitudes
            # 4 binomial SE: the amplitudes come in wave groups, which inflates the scatter by ~1.3
            # (measured over 30 seeds), so 4 SE is ~3 true SE; measured |z| <= 0.6 for this seed
            assert abs(emp - p) <= 4 * se, (m, p, emp)
        # the same check against a 15 % too large sigma fails at P = 0.2 and 0.1 (expected emp = P^1.32:
        # 0.12 and 0.048): the test can fail
        for p in (0.2, 0.1):
            wrong = np.mean(a > 1.15 * sigma * math.sqrt(2 * math.log(1 / p)))
            assert abs(wrong - p) > 4 * math.sqrt(p * (1 - p) / n)


def test_gaussian_weibull_tail_is_rayleigh(gauss):
    _, _, r = gauss
    for m in ("zero_up", "peaks"):
        res = r.methods[m]
        w = res.weibull
        # k_std from the block bootstrap (measured ~0.1 here); the verdict rule is 3 standard errors
        assert 0.05 < w.k_std < 0.2
        assert w.k_std == pytest.approx(w.inv_k_std * w.shape_k**2)
        assert abs(w.shape_k - 2.0) <= 3 * w.k_std, w
        assert res.verdict == "rayleigh"
        # scale a_c = sigma sqrt 2 for Rayleigh; 5 %: the scale of a tail fit over ~430 amplitudes
        # scatters by ~2 % (30 seeds), measured 0.01-0.4 % off here
        assert w.scale == pytest.approx(r.sigma * math.sqrt(2), rel=0.05)
        assert w.n_tail == res.n_amplitudes // 2
        # P = 0.01 quantile and mean of the highest tenth within 15 % of Rayleigh: 3 x their seed scatter
        # (0.05, 30 seeds; the P = 0.01 quantile rests on ~9 amplitudes); measured 0.99 and 1.00 here
        assert abs(res.quantile_ratio_p01 - 1) < 0.15 and abs(res.one_10_ratio - 1) < 0.15
        # KS: below the (iid) 5 % critical value for this seed (measured D = 0.025-0.030 vs 0.046)
        assert res.ks_statistic < res.ks_critical_5pct
        # density: a histogram integrating to 1 that follows the Rayleigh density
        widths = np.diff(res.bin_edges)
        assert np.sum(res.density * widths) == pytest.approx(1.0, rel=1e-12)
        peak = res.rayleigh_density.max()
        # 25 % of the peak density: ~20 bins of ~40 amplitudes each scatter by ~16 % (Poisson); measured 12 %
        assert np.max(np.abs(res.density - res.rayleigh_density)) < 0.25 * peak


def test_empirical_exceedance_uses_weibull_plotting_position(gauss):
    _, _, r = gauss
    res = r.methods["zero_up"]
    n = res.n_amplitudes
    assert np.all(np.diff(res.amplitude) >= 0)
    assert res.probability[-1] == pytest.approx(1 / (n + 1)) and res.probability[0] == pytest.approx(n / (n + 1))
    assert res.observed_max == res.amplitude[-1]
    np.testing.assert_allclose(res.rayleigh_probability, np.exp(-res.amplitude**2 / (2 * r.sigma**2)))


# ----------------------------------------------------------------------------------------- (b) nonlinear
@pytest.mark.parametrize("kind", ["clipped", "saturating"])
def test_stiffening_or_clipped_response_has_a_lighter_tail(gauss, kind):
    t, x, _ = gauss
    y = np.clip(x, -1.5, 1.5) if kind == "clipped" else 2.0 * np.tanh(x / 2.0)
    r = exceedance_analysis(t, y)
    sigma = float(np.std(y))
    for m in ("zero_up", "peaks"):
        res = r.methods[m]
        assert res.verdict == "lighter_than_rayleigh", res.weibull
        # measured k = 3.4 +- 0.2 (tanh), 10 +- 2.9 (clipped); the verdict tests 1/k against 1/2
        assert 1 / res.weibull.shape_k < 0.5 - 3 * res.weibull.inv_k_std
        # at high amplitude the empirical exceedance lies below Rayleigh: the level Rayleigh exceeds with
        # P = 0.02 is exceeded by under a quarter of that (measured 0 for both)
        level = sigma * math.sqrt(2 * math.log(50))
        assert np.mean(res.amplitude > level) < 0.005
        assert res.quantile_ratio_p01 < 0.8 and res.weibull_mpm < 0.8 * res.rayleigh_mpm
        assert res.ks_statistic > res.ks_critical_5pct


def test_softening_response_has_a_heavier_tail(gauss):
    t, x, _ = gauss
    y = x + 0.3 * x**3  # x has unit sigma: x + 0.3 x^3 / sigma^2
    r = exceedance_analysis(t, y)
    for m in ("zero_up", "peaks"):
        res = r.methods[m]
        assert res.verdict == "heavier_than_rayleigh", res.weibull
        assert res.weibull.shape_k < 2.0 - 3 * res.weibull.k_std  # measured k = 1.01 +- 0.06
        assert 1 / res.weibull.shape_k > 0.5 + 3 * res.weibull.inv_k_std
        assert res.quantile_ratio_p01 > 1.2 and res.weibull_mpm > 1.2 * res.rayleigh_mpm
        # the amplitude Rayleigh exceeds with P = 0.02 is exceeded more often (measured 0.081)
        level = r.sigma * math.sqrt(2 * math.log(50))
        assert np.mean(res.amplitude > level) > 0.04


# ----------------------------------------------------------------------------------------- (c) MPM and fit
def test_most_probable_max_by_hand():
    # Rayleigh sigma = 1 (a_c = sqrt 2, k = 2), N = 1000: sqrt(2 ln 1000) = sqrt(13.815511) = 3.716922
    assert weibull_most_probable_max(1000, math.sqrt(2), 2.0) == pytest.approx(3.716922, abs=1e-6)
    # a_c = 2, k = 1.5, N = 500: 2 (ln 500)^(2/3) = 2 exp(ln(6.214608) * 2/3) = 2 exp(1.826906 * 2/3)
    #   = 2 exp(1.217937) = 2 * 3.380201 = 6.760402
    assert weibull_most_probable_max(500, 2.0, 1.5) == pytest.approx(6.760402, abs=1e-5)
    # exact mode of N F^(N-1) f against a brute-force argmax on a fine grid
    for n, ac, k in ((860, math.sqrt(2), 2.0), (300, 1.0, 1.2), (2000, 3.0, 4.0)):
        a = np.linspace(0.01, 3 * ac * math.log(n) ** (1 / k), 400001)
        z = (a / ac) ** k
        logg = (n - 1) * np.log1p(-np.exp(-z)) + np.log(k / a) + np.log(z) - z
        exact = weibull_most_probable_max(n, ac, k, exact=True)
        assert exact == pytest.approx(a[np.argmax(logg)], abs=2 * (a[1] - a[0]))
        # and the documented expansion z = ln N + (k - 1) / (k ln N) (to 1e-3 relative in a)
        approx = ac * (math.log(n) + (k - 1) / (k * math.log(n))) ** (1 / k)
        assert exact == pytest.approx(approx, rel=1e-3)
    # exact mode over sigma sqrt(2 ln N) for Rayleigh at N = 860 (docstring): sqrt(1 + 1/(2 ln^2 N))
    #   = 1 + 1/(4 * 6.756932^2) = 1.00548
    r = weibull_most_probable_max(860, math.sqrt(2), 2.0, exact=True) / math.sqrt(2 * math.log(860))
    assert r == pytest.approx(1.00548, abs=3e-4)  # the next term of the expansion: ~1e-4 (measured 1.00560)


def test_analysis_mpm_formulas(gauss):
    t, x, r = gauss
    # Tz from the interpolated zero-up-crossings, by hand
    x0 = x - x.mean()
    up = np.flatnonzero((x0[:-1] < 0) & (x0[1:] >= 0))
    tc = t[up] - x0[up] * DT / (x0[up + 1] - x0[up])
    tz = (tc[-1] - tc[0]) / (up.size - 1)
    assert r.tz_s == pytest.approx(tz, rel=1e-12)
    assert 11.5 < tz < 13.5  # 2 pi / 0.5 rad/s = 12.6 s
    n = DURATION / tz
    assert r.rayleigh_mpm == pytest.approx(r.sigma * math.sqrt(2 * math.log(n)), rel=1e-12)
    zu = r.methods["zero_up"]
    assert zu.n_exposure == pytest.approx(n, rel=1e-12)
    w = zu.weibull
    assert zu.weibull_mpm == pytest.approx(w.scale * math.log(n) ** (1 / w.shape_k), rel=1e-12)
    pk = r.methods["peaks"]  # peaks: N from the peak rate of the record
    assert pk.n_exposure == pytest.approx(DURATION * pk.n_amplitudes / r.duration_s, rel=1e-12)
    # a longer exposure raises both MPMs
    r24 = exceedance_analysis(t, x, methods=("zero_up",), exposure_s=24 * 3600.0)
    assert r24.rayleigh_mpm > r.rayleigh_mpm and r24.methods["zero_up"].weibull_mpm > zu.weibull_mpm


def test_weibull_tail_fit_recovers_exact_quantiles():
    # amplitudes placed exactly at the Weibull quantiles of the plotting positions: the fit is exact
    n, ac, k = 400, 2.0, 1.3
    p = np.arange(1, n + 1) / (n + 1)
    a = ac * (-np.log(p)) ** (1 / k)
    fit = fit_weibull_tail(np.random.default_rng(3).permutation(a), n_boot=50)
    assert fit.shape_k == pytest.approx(k, rel=1e-10) and fit.scale == pytest.approx(ac, rel=1e-10)
    assert fit.n_tail == 200 and fit.threshold == pytest.approx(np.sort(a)[::-1][199])
    np.testing.assert_allclose(weibull_exceedance(a, ac, k), p, rtol=1e-12)


def test_to_json_is_strict_json_and_thins_the_curve(gauss):
    _, _, r = gauss
    d = json.loads(json.dumps(r.to_json(scale=2.0, max_points=200), allow_nan=False))
    zu = d["methods"]["zero_up"]
    assert 100 < len(zu["exceedance"]["amplitude"]) <= 200
    res = r.methods["zero_up"]
    # the top of the curve is kept point by point, scaled
    assert zu["exceedance"]["amplitude"][-1] == pytest.approx(2.0 * res.amplitude[-1])
    assert zu["exceedance"]["probability"][-1] == pytest.approx(res.probability[-1])
    assert zu["exceedance"]["amplitude"][-2] == pytest.approx(2.0 * res.amplitude[-2])
    assert np.all(np.diff(zu["exceedance"]["amplitude"]) >= 0)
    assert d["sigma"] == pytest.approx(2.0 * r.sigma) and zu["weibull"]["scale"] == pytest.approx(2 * res.weibull.scale)
    assert zu["weibull"]["shape_k"] == pytest.approx(res.weibull.shape_k)  # dimensionless: not scaled
    assert zu["verdict"] == "rayleigh"


# ----------------------------------------------------------------------------------------- (d) errors
def test_short_record_is_refused_with_the_count():
    t, x = narrow_band(duration=13 * 12.57, w0=0.5, sw=0.005)
    n = count_amplitudes(t, x).size
    assert n < 20
    with pytest.raises(ValueError, match=rf"record has {n} zero-up-crossing cycles; .* need >= 20: give a longer"):
        exceedance_analysis(t, x)


def test_bad_inputs_raise_value_errors(gauss):
    t, x, _ = gauss
    y = x.copy()
    y[100] = np.nan
    with pytest.raises(ValueError, match="1 NaN/inf samples"):
        exceedance_analysis(t, y)
    t2 = t.copy()
    t2[50] = t2[49]
    with pytest.raises(ValueError, match="not strictly increasing"):
        exceedance_analysis(t2, x)
    with pytest.raises(ValueError, match="constant"):
        exceedance_analysis(t, np.full_like(t, 0.3))
    with pytest.raises(ExceedanceError, match="tail_fraction"):
        exceedance_analysis(t, x, tail_fraction=0.0)
    with pytest.raises(ExceedanceError, match="methods"):
        exceedance_analysis(t, x, methods=("troughs",))
    with pytest.raises(ExceedanceError, match="exposure_s"):
        exceedance_analysis(t, x, exposure_s=-1.0)
    with pytest.raises(ExceedanceError, match="equal length"):
        exceedance_analysis(t, x[:-1])


# ----------------------------------------------------------------------------------------- plot
def test_plot_writes_png(tmp_path):
    t, x = narrow_band(seed=2, duration=3600.0)
    r = exceedance_analysis(np.asarray(t), 0.05 * x, n_boot=50)
    p = plot_exceedance_analysis(r, tmp_path / "sub" / "exc.png", title="roll", unit_label="deg",
                                 scale=180 / math.pi)
    data = p.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
