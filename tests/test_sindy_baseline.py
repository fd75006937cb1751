"""SINDy baseline of ``vtwin diagnose`` (vtwin.diagnosis.sindy_baseline) on synthetic roll from known ODEs.

Truth: ``phiddot = -w^2 phi - 2 zeta w phidot - c3 phi^3 - b2 |phidot| phidot + k u`` with
T = 14.3 s, zeta = 5 %, sampled at 20 Hz with white noise of 1.7e-4 rad (the recorded roll's noise).
"""

import math
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vtwin.base.errors import VtwinError
from vtwin.diagnosis.sindy_baseline import RollSeries, SindyBaselineError, sindy_roll_baseline

# slow: about 2 s per PySINDy fit, 12 s for the module; CI runs it, the fast tier does not
pytestmark = pytest.mark.slow

T = 14.3
W = 2 * math.pi / T
ZETA = 0.05
DT = 0.05            # 20 Hz
NOISE = 1.7e-4       # rad
A10 = math.radians(10.0)
# cubic strength giving ~5 % shorter period at 10 deg: w_eff^2 ~ w^2 + (3/4) c3 a^2 = (w / 0.95)^2
C3 = (1 / 0.95 ** 2 - 1) * W * W / (0.75 * A10 ** 2)
# quadratic damping: equivalent linear damping 8/(3 pi) b2 w a = 2 zeta w at 10 deg, i.e. doubles it
B2 = 2 * ZETA * 3 * math.pi / (8 * A10)


def _decay(name, phi0_deg, *, c3=0.0, b2=0.0, zeta=ZETA, dur=120.0, seed=0, forcing=None):
    t = np.arange(0.0, dur, DT)

    def rhs(tt, y):
        u = 0.0 if forcing is None else forcing[1] * forcing[0](tt)
        return [y[1], -W * W * y[0] - 2 * zeta * W * y[1] - c3 * y[0] ** 3 - b2 * abs(y[1]) * y[1] + u]

    sol = solve_ivp(rhs, (0.0, dur), [math.radians(phi0_deg), 0.0], t_eval=t, method="DOP853",
                    rtol=1e-10, atol=1e-12)
    rng = np.random.default_rng(seed)
    roll = sol.y[0] + NOISE * rng.standard_normal(t.size)
    if forcing is None:
        return RollSeries(name, t, roll, None, "decay")
    return RollSeries(name, t, roll, forcing[0](t), "wave")


def _sets(**kw):
    train = [_decay("d10", 10.0, seed=1, **kw), _decay("d6", 6.0, seed=2, **kw)]
    test = [_decay("d8", 8.0, seed=3, **kw)]
    return train, test


@pytest.fixture(scope="module")
def linear():
    return _sets()


def _run(train, test, **kw):
    t0 = time.perf_counter()
    res = sindy_roll_baseline(train, test, **kw)
    return res, time.perf_counter() - t0


def test_cubic_strength_gives_five_percent_period_change():
    """The test case (b) really is a ~5 % period change at 10 deg (checks the C3 formula above)."""
    d = _decay("c", 10.0, c3=C3, zeta=0.0, dur=3 * T)
    s = np.sign(d.roll_rad)
    down = np.nonzero((s[:-1] > 0) & (s[1:] <= 0))[0]
    period = float(np.mean(np.diff(d.t_s[down])))
    # 4.5..5.5 %: first-order (Lindstedt) formula, exact at 5 % to within ~0.3 % of the period
    assert 0.945 < period / T < 0.955, period / T


def test_linear_matched_twin_implies_none(linear):
    res, wall = _run(*linear, twin_period_s=T, twin_damping_ratio=ZETA)
    assert res.implied_effect == "none", (res.equation, res.shares, res.notes)
    # identified period and damping: smoothing bias measured < 0.01 %, noise scatter ~0.05 %
    assert res.natural_period_s == pytest.approx(T, rel=2e-3)
    assert res.damping_ratio == pytest.approx(ZETA, rel=0.05)
    assert set(k for k, v in res.coefficients.items() if v != 0.0) == {"phi", "phidot"}
    assert any("trapped_fluid" in n for n in res.notes)
    assert wall < 10.0


def test_linear_short_twin_period_implies_gm_error(linear):
    res, _ = _run(*linear, twin_period_s=0.95 * T, twin_damping_ratio=ZETA)
    assert res.implied_effect == "gm_error", (res.equation, res.notes)
    assert any("roll_inertia_error" in n for n in res.notes)   # SINDy cannot tell GM from inertia


def test_cubic_restoring_implies_nonlinear_restoring():
    train, test = _sets(c3=C3)
    res, _ = _run(train, test, twin_period_s=T, twin_damping_ratio=ZETA)
    assert res.implied_effect == "nonlinear_restoring", (res.equation, res.shares, res.notes)
    # phi^3 coefficient within 10 %: measured 2 % (smoothing + noise); coefficients are -c3
    assert -res.coefficients["phi^3"] == pytest.approx(C3, rel=0.10)


def test_quadratic_damping_implies_viscous_roll_damping():
    train, test = _sets(b2=B2)
    res, _ = _run(train, test, twin_period_s=T, twin_damping_ratio=ZETA)
    assert res.implied_effect == "viscous_roll_damping", (res.equation, res.shares, res.notes)
    damping_terms = {"|phidot|phidot", "phi^2 phidot", "phidot^3"}
    assert any(res.coefficients[k] != 0.0 for k in damping_terms)
    assert res.coefficients["phi^3"] == 0.0


@pytest.mark.parametrize("kw", [{}, {"c3": C3}, {"b2": B2}], ids=["linear", "cubic", "quadratic"])
def test_held_out_decay_nrmse_small(kw):
    """Simulated held-out decay matches: nrmse < 0.1.

    Why 0.1: the noise alone gives 1.7e-4 / std(roll) ~ 0.004; a relative period error d drifts the
    phase by 2 pi n d after n cycles, so 0.1 over the ~8 cycles of a 120 s decay allows d of about
    0.3 % and a damping error of a few %: a wrong model (e.g. without its damping) is far above it,
    as the second half of this test shows.  Measured: 0.014 to 0.016.
    """
    train, test = _sets(**kw)
    res, _ = _run(train, test, twin_period_s=T)
    assert set(res.nrmse_test) == {"d8"} and set(res.nrmse_train) == {"d10", "d6"}
    assert res.nrmse_test["d8"] < 0.1, res.nrmse_test
    # able to fail: a threshold of 0.2 prunes the linear damping (2 zeta = 0.1 nondimensional)
    bad, _ = _run(train, test, twin_period_s=T, threshold=0.2)
    assert bad.coefficients["phidot"] == 0.0
    assert bad.nrmse_test["d8"] > 0.3, bad.nrmse_test


def test_wave_forcing_identified():
    """A forced trial: the u term is kept with its gain, the linear part is still the truth."""
    k = 0.005   # rad/s^2 per m of wave elevation (memoryless, as the library assumes)
    ws = (0.35, 0.44, 0.52, 0.61)

    def eta(t):
        t = np.asarray(t, dtype=float)
        return sum(0.25 * np.cos(w * t + i) for i, w in enumerate(ws))
    train = [_decay("w1", 2.0, dur=300.0, seed=4, forcing=(eta, k)), _decay("d10", 10.0, seed=1)]
    test = [_decay("w2", 0.0, dur=200.0, seed=5, forcing=(lambda t: eta(np.asarray(t) + 40.0), k))]
    res, wall = _run(train, test, twin_period_s=T, twin_damping_ratio=ZETA)
    assert res.coefficients["u"] == pytest.approx(k, rel=0.05)      # measured ~1 %
    assert res.implied_effect == "none", (res.equation, res.notes)
    assert res.nrmse_test["w2"] < 0.1, res.nrmse_test
    assert wall < 10.0


def test_blow_up_gives_inf_and_note():
    """A model identified on a growing oscillation blows up on a long held-out record."""
    train = [_decay("g", 1.0, zeta=-0.05, dur=60.0, seed=6)]
    test = [_decay("long", 5.0, dur=200.0, seed=7)]
    res, _ = _run(train, test, twin_period_s=T)
    assert res.nrmse_test["long"] == math.inf
    assert any("blew up" in n for n in res.notes)


def test_bad_input_errors():
    assert issubclass(SindyBaselineError, VtwinError)
    short = RollSeries("short", np.arange(10) * DT, np.zeros(10))
    with pytest.raises(SindyBaselineError, match="too few"):
        sindy_roll_baseline([short], [], twin_period_s=T)
    d = _decay("d", 10.0, dur=10.0)
    with pytest.raises(SindyBaselineError, match="one roll period"):
        sindy_roll_baseline([d], [], twin_period_s=T)
    t = np.sort(np.random.default_rng(0).uniform(0, 100, 2000))
    with pytest.raises(SindyBaselineError, match="uniformly"):
        sindy_roll_baseline([RollSeries("nu", t, np.sin(t))], [], twin_period_s=T)
    with pytest.raises(SindyBaselineError, match="at least one train"):
        sindy_roll_baseline([], [d], twin_period_s=T)
