"""Free-decay analysis (vtwin.signals.decay): log decrement (001_... Eq. 1), period, linear + quadratic damping."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vtwin.signals.decay import DecayAnalysisError, analyse_decay
from vtwin.base.errors import VtwinError

T_N = 10.0  # undamped natural period of the synthetic records, s (a roll-like period)
W_N = 2.0 * math.pi / T_N
A0 = 0.2  # initial displacement, rad (11.5 deg)
INERTIA = 2.0e9  # I = M + A, kg m^2 (roll of a large vessel)
STIFFNESS = INERTIA * W_N**2  # C, N m/rad


def linear_record(zeta, fs, *, t_n=T_N, amp=A0, duration=None, t_start=0.0):
    """Closed-form decay of I xdd + B xd + C x = 0 released from rest at x = amp at t = t_start."""
    wn = 2.0 * math.pi / t_n
    wd = wn * math.sqrt(1.0 - zeta**2)
    if duration is None:
        duration = min(300.0, math.log(200.0) / (zeta * wn))  # down to 0.5 % of amp
    t = t_start + np.arange(0.0, duration, 1.0 / fs)
    s = t - t_start
    x = amp * np.exp(-zeta * wn * s) * (np.cos(wd * s) + zeta * wn / wd * np.sin(wd * s))
    return t, x, 2.0 * math.pi / wd


def quadratic_record(zeta1, b2_over_i, fs, *, amp=0.25, duration=300.0):
    """xdd + 2 zeta1 wn xd + (B2/I) xd|xd| + wn^2 x = 0 from rest at amp, tight tolerances."""
    def rhs(_t, s):
        return [s[1], -2.0 * zeta1 * W_N * s[1] - b2_over_i * s[1] * abs(s[1]) - W_N**2 * s[0]]
    t = np.arange(0.0, duration, 1.0 / fs)
    sol = solve_ivp(rhs, (0.0, duration), [amp, 0.0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13)
    return t, sol.y[0]


# --------------------------------------------------------------------------- linear oscillator

@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.15])
def test_linear_oscillator_zeta_and_damped_period(zeta):
    t, x, t_d = linear_record(zeta, 10.0)
    res = analyse_decay(t, x)
    # brief's acceptance tolerances (2 % on zeta, 0.2 % on the damped period); measured ~1e-4 and ~1e-6
    assert res.damping_ratio == pytest.approx(zeta, rel=0.02)
    assert res.period_s == pytest.approx(t_d, rel=0.002)
    # the undamped estimate recovers T_n as well (same error budget as the period)
    assert res.natural_period_s == pytest.approx(T_N, rel=0.002)
    # for a linear oscillator the linear + quadratic fit has p1 = zeta and no amplitude dependence:
    # p2 a over the record stays below 1 % of zeta (measured ~1e-4)
    q = res.quadratic_fit
    assert q.p1 == pytest.approx(zeta, rel=0.02)
    assert abs(q.p2) * A0 < 0.01 * zeta


def test_log_decrement_is_eq1_on_successive_extremes():
    """mu_n = (1/pi) ln(a_n / a_{n+1}) on alternating extremes; zeta = mu / sqrt(1 + mu^2)."""
    t, x, t_d = linear_record(0.05, 10.0)
    res = analyse_decay(t, x)
    a = res.amplitudes
    signs = np.sign([p.value - res.mean for p in res.peaks])
    assert np.all(signs[1:] == -signs[:-1])  # peak, trough, peak, ...
    np.testing.assert_allclose(res.mu_n, np.log(a[:-1] / a[1:]) / math.pi, rtol=1e-12)  # same arithmetic
    assert res.log_decrement_mu == pytest.approx(np.mean(res.mu_n), rel=1e-12)
    mu = res.log_decrement_mu
    assert res.damping_ratio == pytest.approx(mu / math.sqrt(1.0 + mu * mu), rel=1e-12)
    # extremes half a damped period apart (parabola refinement: measured ~1e-5 s)
    np.testing.assert_allclose(np.diff(res.peak_times_s), t_d / 2.0, atol=1e-3)
    # release at t = 0 is on the record's first sample: its window is cut, so it is not an extreme;
    # the first one is the trough at T_d / 2 (the damping skews the parabola: the vertex is late by
    # ~1e-3 T_d, the same for every extreme, so the intervals above are unaffected)
    assert res.peaks[0].t_s == pytest.approx(t_d / 2.0, abs=2e-3 * t_d)
    assert res.peaks[0].value < 0


def test_table6_decay_coefficient_and_period():
    """001_... Table 6 (full scale, experiment): mu = 0.0504, roll period 16.98 s."""
    mu, period = 0.0504, 16.98
    zeta = mu / math.sqrt(1.0 + mu * mu)
    t_n = period * math.sqrt(1.0 - zeta * zeta)
    t, x, t_d = linear_record(zeta, 10.0, t_n=t_n, amp=math.radians(10.0))
    assert t_d == pytest.approx(period, rel=1e-12)
    res = analyse_decay(t, x)
    # 0.5 % on mu (well below the paper's 3 % repeatability); 0.1 % on the period (measured ~1e-6)
    assert res.log_decrement_mu == pytest.approx(mu, rel=0.005)
    assert res.period_s == pytest.approx(period, rel=0.001)


# --------------------------------------------------------------------------- linear + quadratic damping

ZETA1, B2_OVER_I = 0.03, 0.471  # quadratic part (4/(3 pi)) (B2/I) a = 0.04 at a = 0.2 rad


@pytest.fixture(scope="module")
def quad_record_10hz():
    return quadratic_record(ZETA1, B2_OVER_I, 10.0)


ZETA1_LIGHT, B2_OVER_I_LIGHT = 0.01, 0.3  # lightly damped: the decay to 2 % spans the whole 300 s


@pytest.fixture(scope="module")
def quad_record_20hz():
    return quadratic_record(ZETA1_LIGHT, B2_OVER_I_LIGHT, 20.0)


def test_amplitude_fit_recovers_linear_and_quadratic_damping(quad_record_10hz):
    t, x = quad_record_10hz
    res = analyse_decay(t, x, inertia=INERTIA, stiffness=STIFFNESS)
    q = res.quadratic_fit
    b1_true = 2.0 * ZETA1 * math.sqrt(INERTIA * STIFFNESS)
    b2_true = B2_OVER_I * INERTIA
    # brief's 5 %: the equivalent linearisation is first order in the decrement (measured 0.2 % / 0.4 %)
    assert q.p1 == pytest.approx(ZETA1, rel=0.05)
    assert q.b1 == pytest.approx(b1_true, rel=0.05)
    assert q.b2 == pytest.approx(b2_true, rel=0.05)
    assert q.p2 == pytest.approx(4.0 * B2_OVER_I / (3.0 * math.pi), rel=0.05)  # p2 = 4 B2 / (3 pi I)
    # the standard errors are those of a real fit: positive, and the truth within 4 of them
    assert 0 < q.b2_se and abs(q.b2 - b2_true) < 4 * q.b2_se
    assert q.inertia_source == "given" and q.stiffness_source == "given"
    # damping grows with amplitude: the per-half-cycle zeta falls along the decay
    assert res.zeta_n[0] > res.zeta_n[-1] + 0.02


def test_amplitude_fit_with_inertia_only_takes_c_from_the_period(quad_record_10hz):
    t, x = quad_record_10hz
    both = analyse_decay(t, x, inertia=INERTIA, stiffness=STIFFNESS).quadratic_fit
    one = analyse_decay(t, x, inertia=INERTIA).quadratic_fit
    assert one.stiffness_source == "period"
    # C = I w_n^2 from the measured period: the period is good to ~1e-4 with this damping
    assert one.stiffness == pytest.approx(STIFFNESS, rel=2e-3)
    assert one.b2 == pytest.approx(both.b2, rel=1e-12)  # B2 = (3 pi / 4) I p2 does not involve C
    assert one.b1 == pytest.approx(both.b1, rel=2e-3)  # B1 ~ sqrt(C)


def test_ode_fit_recovers_parameters(quad_record_20hz):
    """300 s at 20 Hz: the time-domain fit recovers zeta1 and B2 within 2 %."""
    t, x = quad_record_20hz
    assert t[-1] > 299.0 and t.size == 6000
    res = analyse_decay(t, x, inertia=INERTIA, fit_ode=True)
    o = res.ode_fit
    # brief's 2 %; the model is the generating ODE, so the fit is exact to the integrator (~1e-8)
    assert o.zeta1 == pytest.approx(ZETA1_LIGHT, rel=0.02)
    assert o.b2 == pytest.approx(B2_OVER_I_LIGHT * INERTIA, rel=0.02)
    assert o.omega_n_rad_s == pytest.approx(W_N, rel=1e-4)  # same reason, tighter: w_n is the best-determined
    assert o.rms_residual < 1e-6 * 0.25
    assert o.t_end_s - o.t0_s > 280.0  # the whole record (decay down to 2 % of the first amplitude) was fitted
    assert o.std_errors["b2_over_inertia"] > 0 and o.zeta1_se > 0  # uncertainties from the Jacobian


def test_ode_fit_with_inertia_and_stiffness_fixes_the_frequency(quad_record_10hz):
    t, x = quad_record_10hz
    o = analyse_decay(t, x, inertia=INERTIA, stiffness=STIFFNESS, fit_ode=True).ode_fit
    assert o.omega_n_rad_s == math.sqrt(STIFFNESS / INERTIA) and o.std_errors["omega_n_rad_s"] == 0.0
    assert o.zeta1 == pytest.approx(ZETA1, rel=0.02)  # brief's 2 %
    assert o.b1 == pytest.approx(2.0 * ZETA1 * math.sqrt(INERTIA * STIFFNESS), rel=0.02)


# --------------------------------------------------------------------------- robustness

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_robustness(seed):
    zeta = 0.05
    t, x, t_d = linear_record(zeta, 10.0)
    sigma = 0.01 * A0  # 1 % white noise
    xn = x + sigma * np.random.default_rng(seed).standard_normal(x.size)
    res = analyse_decay(t, xn)
    # brief's 5 % (measured rms 1 % over 30 seeds, worst 2.3 %)
    assert res.damping_ratio == pytest.approx(zeta, rel=0.05)
    assert res.period_s == pytest.approx(t_d, rel=0.01)  # ~0.3 % measured
    # the noise is estimated from the samples around the extremes (measured within 3 %)
    assert res.noise_std == pytest.approx(sigma, rel=0.2)
    # ... and drives the cut: the analysis stops at 20 sigma instead of 2 % of the first amplitude
    assert res.amplitude_threshold == pytest.approx(20.0 * res.noise_std)
    assert res.amplitudes.min() >= res.amplitude_threshold


def test_noise_floor_matters():
    """Without the noise floor, extremes buried in the noise bias zeta (the check above can fail)."""
    t, x, _ = linear_record(0.05, 10.0)
    errs = []
    for seed in range(3):
        xn = x + 0.01 * A0 * np.random.default_rng(seed).standard_normal(x.size)
        errs.append(abs(analyse_decay(t, xn, noise_floor=0.0).damping_ratio / 0.05 - 1.0))
    assert max(errs) > 0.05


def test_sample_rate_independence():
    zeta = 0.05
    slow = analyse_decay(*linear_record(zeta, 5.0, t_start=0.037)[:2])
    fast = analyse_decay(*linear_record(zeta, 50.0, t_start=0.037)[:2])
    # brief's 0.1 % on the period (measured 1e-5); same extremes found at both rates
    assert slow.period_s == pytest.approx(fast.period_s, rel=0.001)
    assert len(slow.peaks) == len(fast.peaks)
    # the parabola refinement also makes the amplitudes rate-independent (measured 6e-5)
    assert slow.damping_ratio == pytest.approx(fast.damping_ratio, rel=0.001)
    np.testing.assert_allclose(slow.amplitudes, fast.amplitudes, rtol=1e-3)


def test_mean_is_estimated_on_an_unsettled_offset_record():
    """Offset 0.3 rad, only 4.5 cycles: the tail mean is off by 3.5 % of the amplitude, the estimate is not."""
    zeta, offset = 0.05, 0.3
    t, x, _ = linear_record(zeta, 10.0, duration=45.0)
    res = analyse_decay(t, x + offset)
    assert res.mean_source == "estimated"
    assert res.mean == pytest.approx(offset, abs=1e-4 * A0)  # measured 1e-5 A0
    assert res.damping_ratio == pytest.approx(zeta, rel=0.02)  # same tolerance as the clean linear case
    naive = np.mean(x[t >= 0.75 * t[-1]]) + offset
    bad = analyse_decay(t, x + offset, mean=naive)  # what the last-quarter mean alone would give
    assert abs(bad.damping_ratio / zeta - 1.0) > 0.05


def test_skip_first_drops_leading_extremes():
    t, x, t_d = linear_record(0.05, 10.0)
    full = analyse_decay(t, x)
    skipped = analyse_decay(t, x, skip_first=2)
    assert skipped.n_skipped == 2
    assert skipped.peaks[0].t_s == pytest.approx(full.peaks[2].t_s)
    assert skipped.damping_ratio == pytest.approx(full.damping_ratio, rel=1e-3)  # linear: zeta is uniform


def test_as_dict_is_json():
    t, x = quadratic_record(ZETA1, B2_OVER_I, 10.0, duration=60.0)
    res = analyse_decay(t, x, inertia=INERTIA, stiffness=STIFFNESS, fit_ode=True)
    d = json.loads(json.dumps(res.as_dict(), allow_nan=False))
    assert set(d["peaks"][0]) == {"t_s", "value", "amplitude"}
    assert len(d["peaks"]) == len(res.peaks) and len(d["mu_n"]) == len(res.peaks) - 1
    assert d["period_s"] == res.period_s and d["damping_ratio"] == res.damping_ratio
    assert d["quadratic_fit"]["b2"] == res.quadratic_fit.b2
    assert d["ode_fit"]["std_errors"]["b1_over_inertia"] > 0
    # three extremes: one period interval, two half cycles -> the standard deviations are NaN -> null
    t3, x3, _ = linear_record(0.05, 10.0, duration=18.0)
    d3 = json.loads(json.dumps(analyse_decay(t3, x3).as_dict(), allow_nan=False))
    assert len(d3["peaks"]) == 3 and d3["period_std_s"] is None and d3["quadratic_fit"]["p1_se"] is None


# --------------------------------------------------------------------------- errors

def _msg(excinfo):
    return str(excinfo.value)


def test_error_class_is_a_vtwin_error():
    assert issubclass(DecayAnalysisError, VtwinError)


def test_error_fewer_than_three_extremes():
    t, x, _ = linear_record(0.05, 10.0, duration=12.0)  # release + 2 extremes
    with pytest.raises(DecayAnalysisError, match="at least 3"):
        analyse_decay(t, x)


def test_error_nan():
    t, x, _ = linear_record(0.05, 10.0)
    x[100] = np.nan
    with pytest.raises(DecayAnalysisError, match=r"x has 1 NaN/inf values \(first at index 100\)"):
        analyse_decay(t, x)
    t[5] = np.nan
    with pytest.raises(DecayAnalysisError, match="t has 1 NaN"):
        analyse_decay(t, x)


def test_error_non_increasing_time():
    t, x, _ = linear_record(0.05, 10.0)
    t[50] = t[49]
    with pytest.raises(DecayAnalysisError, match="not strictly increasing at index 50"):
        analyse_decay(t, x)


def test_error_growing_record():
    t, x, _ = linear_record(0.05, 10.0, duration=60.0)
    with pytest.raises(DecayAnalysisError, match="the record grows: not a free decay, or the sign convention"):
        analyse_decay(t, x[::-1].copy())  # time-reversed decay: amplitudes grow


def test_error_mean_outside_the_oscillation():
    t, x, _ = linear_record(0.05, 10.0)
    with pytest.raises(DecayAnalysisError, match="outside the record.s range"):
        analyse_decay(t, x, mean=1.0)  # above every sample


def test_error_coarse_sampling():
    t, x, _ = linear_record(0.02, 0.5, duration=300.0)  # 5 samples per period
    with pytest.raises(DecayAnalysisError, match="samples per period"):
        analyse_decay(t, x)


@pytest.mark.parametrize("kwargs, match", [
    ({"min_amplitude_fraction": 0.0}, "min_amplitude_fraction"),
    ({"skip_first": -1}, "skip_first"),
    ({"inertia": -1.0}, "inertia"),
    ({"stiffness": float("nan")}, "stiffness"),
    ({"noise_floor": -1.0}, "noise_floor"),
])
def test_error_bad_arguments(kwargs, match):
    t, x, _ = linear_record(0.05, 10.0)
    with pytest.raises(DecayAnalysisError, match=match):
        analyse_decay(t, x, **kwargs)


def test_error_shapes_and_constant_record():
    with pytest.raises(DecayAnalysisError, match="same length"):
        analyse_decay(np.arange(10.0), np.zeros(9))
    with pytest.raises(DecayAnalysisError, match="constant"):
        analyse_decay(np.arange(100.0), np.full(100, 0.1))
