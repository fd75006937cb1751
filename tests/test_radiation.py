"""Radiation memory: retardation kernel, state-space fit (vtwin.hydro.radiation) and the convolution reference."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr
from scipy.linalg import expm

from vtwin import DOF_NAMES
from vtwin.base.errors import RadiationFitError
from vtwin.hydro.model import build_model, load_database
from vtwin.hydro.radiation import (ConvolutionRadiation, fit_radiation, radiation_data,
                             retardation_kernel)

DB_DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


# ----------------------------------------------------------------------------- analytic system
def _khat(s, sections):
    """Khat(s) = sum c s / (s^2 + a s + b): passive (Re >= 0 on the axis), Khat(0) = 0."""
    return sum(c * s / (s * s + a * s + b) for c, a, b in sections)


def _kernel(t, sections):
    """Its impulse response (inverse Laplace transform), underdamped sections."""
    out = np.zeros_like(t)
    for c, a, b in sections:
        sig, wd = a / 2, np.sqrt(b - a * a / 4)
        out += c * np.exp(-sig * t) * (np.cos(wd * t) - sig / wd * np.sin(wd * t))
    return out


SYSTEMS = {  # DOF index -> sections (c, a, b): 2nd order for four DOFs, 4th order for heave and pitch
    0: [(2e6, 0.9, 0.6)], 1: [(4e6, 0.7, 0.8)], 2: [(3e7, 0.8, 0.5), (1e7, 1.5, 2.0)],
    3: [(8e8, 0.3, 0.4)], 4: [(2e10, 0.6, 0.8), (5e9, 1.8, 1.7)], 5: [(1e9, 1.1, 0.9)],
}
A_INF = np.diag([1e6, 2e6, 3e7, 5e9, 6e10, 7e9])


def _analytic_db(omega):
    A = np.zeros((omega.size, 6, 6))
    B = np.zeros((omega.size, 6, 6))
    for i, secs in SYSTEMS.items():
        H = _khat(1j * omega, secs)
        B[:, i, i] = H.real
        A[:, i, i] = A_INF[i, i] + H.imag / omega
    dims = ("omega", "radiating_dof", "influenced_dof")
    return xr.Dataset({"added_mass": (dims, A), "radiation_damping": (dims, B),
                       "added_mass_inf": (dims[1:], A_INF)},
                      coords={"omega": omega, "radiating_dof": DB_DOFS, "influenced_dof": DB_DOFS})


GRID = np.r_[0.1, 0.2, 0.25, np.arange(0.3, 0.61, 0.05), np.arange(0.7, 2.01, 0.1)]  # like wtiv: 24 points


def test_kernel_integral_and_sign_of_khat():
    """(2/pi) int B cos = the analytic K, and int K e^{-iwt} dt = B + i w (A - A_inf): the sign."""
    secs = SYSTEMS[2]
    w = np.geomspace(0.01, 300.0, 500)  # wide grid: the tail (B ~ w^-2) is resolved, not extrapolated
    t = np.arange(0.0, 60.0, 0.02)
    K = retardation_kernel(w, _khat(1j * w, secs).real, t)
    Ka = _kernel(t, secs)
    # 3e-3 of the peak (measured 1e-3, at t = 0): B beyond 300 rad/s, ~c a / w^2, is replaced by
    # the w^-3 extension; (2/pi) sum(c a) / 300 is 2e-3 of K(0)
    assert np.max(np.abs(K - Ka)) < 3e-3 * np.max(np.abs(Ka))
    wk = np.array([0.3, 0.7, 1.0, 1.5])
    trap = np.full(t.size, t[1] - t[0])
    trap[[0, -1]] *= 0.5
    Khat_num = (np.exp(-1j * np.outer(wk, t)) * trap) @ K
    H = _khat(1j * wk, secs)  # = B + i w (A - A_inf) by construction of A
    # 2e-3 (measured 3e-4): the kernel error above plus the trapezoidal rule of the transform
    assert np.max(np.abs(Khat_num - H)) < 2e-3 * np.max(np.abs(H))
    assert np.max(np.abs(Khat_num - np.conj(H))) > 0.5 * np.max(np.abs(H))  # the other sign is far off


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_kramers_kronig_of_shipped_database():
    """K from the database's B alone gives back w (A_inf - A) = int K sin(w t) dt (the sign again)."""
    ds = load_database(build_model("wtiv"), build=False)
    omega, A, B, A_inf = radiation_data(ds)
    t = np.arange(0.0, 200.0, 0.02)
    K = retardation_kernel(omega, B[:, [1, 2, 4], [1, 2, 4]], t)
    trap = np.full(t.size, 0.02)
    trap[[0, -1]] *= 0.5
    sine = (np.sin(np.outer(omega, t)) * trap) @ K
    low = omega <= 1.0
    for k, i in enumerate((1, 2, 4)):  # sway, heave, pitch
        ref = omega * (A_inf[i, i] - A[:, i, i])
        err = np.max(np.abs(sine[low, k] - ref[low])) / np.max(B[:, i, i])
        # 3 % of the peak damping below 1 rad/s (measured 0.4-1.1 %): the B above 2 rad/s is
        # extrapolated (w^-3) and contributes ~w to the sine transform; the opposite sign gives > 50 %
        assert err < 0.03, (DOF_NAMES[i], err)
        assert np.max(np.abs(sine[low, k] + ref[low])) / np.max(B[:, i, i]) > 0.5


def test_analytic_system_is_recovered():
    m = fit_radiation(_analytic_db(GRID), tol=1e-3)
    orders = {(p["dof_i"], p["dof_j"]): p["order"] for p in m.pairs}
    assert set(orders) == {(d, d) for d in DOF_NAMES}  # no coupling in the data, no coupled pairs
    for p in m.pairs:
        assert p["fit_error"] < 1e-3 and p["stable"] and p["passive"]
        assert p["order"] == 2 * len(SYSTEMS[DOF_NAMES.index(p["dof_i"])])  # the true order, no more
    t = np.linspace(0.0, 60.0, 601)
    K = m.kernel(t)
    for i, secs in SYSTEMS.items():
        Ka = _kernel(t, secs)
        # 1e-6 of the peak: the data are exact, the fit reaches round-off (measured ~1e-14)
        assert np.max(np.abs(K[:, i, i] - Ka)) < 1e-6 * np.max(np.abs(Ka))
    np.testing.assert_allclose(np.diag(m.a_inf), np.diag(A_INF), rtol=1e-9)  # exact data: no correction
    assert not m.warnings


# ----------------------------------------------------------------------------- shipped databases
@pytest.fixture(scope="module", params=["wtiv", "dual_draft"])
def shipped(request):
    model = build_model(request.param)
    ds = load_database(model, build=False)
    return request.param, model, ds, fit_radiation(ds)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_fit_of_shipped_database(shipped):
    name, _, ds, m = shipped
    assert m.n_states > 0 and m.Ar.shape == (m.n_states, m.n_states)
    assert np.max(np.linalg.eigvals(m.Ar).real) < 0
    diag = [p for p in m.pairs if p["dof_i"] == p["dof_j"]]
    assert len(diag) == 6
    assert all(p["fit_error"] < m.tol for p in diag)  # < 0.02
    assert all(p["stable"] and p["passive"] for p in m.pairs)
    ratio, _ = m.passivity()
    assert ratio >= -1e-3  # the criterion of fit_radiation (measured -2e-4 wtiv, -4e-6 dual_draft)
    assert not [w for w in m.warnings if "passive" in w]
    rep = json.loads(json.dumps(m.report()))
    assert rep["n_states"] == m.n_states and len(rep["pairs"]) == len(m.pairs)
    # the model (memory + corrected A_inf) reproduces the database within tol on the grid:
    # |Khat_fit + i w (a_inf - A_inf_db) - Khat_db| / |Khat_db|, the fit error of fit_radiation
    omega, A, B, A_inf = radiation_data(ds)
    H = m.frequency_response(omega)
    for i in range(6):
        data = B[:, i, i] + 1j * omega * (A[:, i, i] - A_inf[i, i])
        model = H[:, i, i] + 1j * omega * (m.a_inf[i, i] - A_inf[i, i])
        assert np.linalg.norm(model - data) / np.linalg.norm(data) < m.tol


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_fit_kernel_matches_retardation_kernel(shipped):
    _, _, ds, m = shipped
    omega, _, B, _ = radiation_data(ds)
    t = np.linspace(0.0, 60.0, 1201)
    Kn = retardation_kernel(omega, B, t)
    Kf = m.kernel(t)
    for i in range(6):
        err = np.linalg.norm(Kf[:, i, i] - Kn[:, i, i]) / np.linalg.norm(Kn[:, i, i])
        # 6 %: both agree with the data on the grid (fit error < 2 %), but above w_max
        # retardation_kernel continues B as w^-3 while the fit is only pulled towards that tail
        # and part of the high-frequency content goes into the A_inf correction; K at small t
        # depends on it.  Measured 1.0-3.3 % (wtiv), 1.0-5.1 % (dual_draft roll, B still at its
        # peak at w_max).
        assert err < 0.06, (DOF_NAMES[i], err)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_realisation_formulas(shipped):
    """The block-wise frequency response and impulse response equal the dense matrix formulas."""
    _, _, _, m = shipped
    n = m.n_states
    for w in (0.05, 0.7, 3.0):
        dense = m.Cr @ np.linalg.solve(1j * w * np.eye(n) - m.Ar, m.Br)
        np.testing.assert_allclose(m.frequency_response([w])[0], dense, rtol=1e-9, atol=1e-9 * np.abs(dense).max())
    for t in (0.0, 1.3, 25.0):
        dense = m.Cr @ expm(m.Ar * t) @ m.Br
        np.testing.assert_allclose(m.kernel([t])[0], dense, rtol=1e-8, atol=1e-8 * np.abs(m.kernel([0.0])).max())


# ----------------------------------------------------------------------------- time domain
def test_heave_oscillator_state_space_vs_convolution():
    """Free heave decay (z(0) = 0, v(0) = 1 m/s) with both radiation models, dt = 0.05 s, 100 s."""
    model = build_model("wtiv")
    ds = load_database(model, build=False)
    heave = np.array([False, False, True, False, False, False])
    m = fit_radiation(ds, free=heave)
    assert [(p["dof_i"], p["dof_j"]) for p in m.pairs] == [("heave", "heave")]
    M = model.mass_matrix[2, 2] + m.a_inf[2, 2]
    C = model.stiffness[2, 2]
    dt, n = 0.05, 2001
    # state space: exact discretisation of y = [z, v, xr]
    nx = m.n_states
    Aa = np.zeros((2 + nx, 2 + nx))
    Aa[0, 1] = 1.0
    Aa[1, 0] = -C / M
    Aa[1, 2:] = -m.Cr[2] / M
    Aa[2:, 1] = m.Br[:, 2]
    Aa[2:, 2:] = m.Ar
    Phi = expm(Aa * dt)
    y = np.zeros(2 + nx)
    y[1] = 1.0
    z_ss = np.empty(n)
    for k in range(n):
        z_ss[k] = y[0]
        y = Phi @ y
    # convolution: trapezoidal rule (average acceleration), implicit in the newest velocity
    conv = ConvolutionRadiation(ds, dt, free=heave)
    z, v = 0.0, 1.0
    conv.push(np.array([0, 0, v, 0, 0, 0.0]))
    mu = conv.force()[2]
    z_cv = np.empty(n)
    z_cv[0] = z
    for k in range(1, n):
        mu_h, G = conv.predict()
        # M (v1 - v) / dt = -(C (z + z1) + mu + mu1) / 2, z1 = z + dt (v + v1) / 2, mu1 = mu_h + G v1
        v1 = ((M * v / dt - 0.5 * (C * (2 * z + 0.5 * dt * v) + mu + mu_h[2]))
              / (M / dt + 0.25 * C * dt + 0.5 * G[2, 2]))
        z += 0.5 * dt * (v + v1)
        v = v1
        conv.push(np.array([0, 0, v, 0, 0, 0.0]))
        mu = conv.force()[2]
        z_cv[k] = z
    # 1 % of the peak heave (measured 0.4 %): kernel difference (fit vs tabulated, ~1 %) and the
    # O(dt^2) error of the trapezoidal rule over 100 s (~15 heave periods)
    assert np.max(np.abs(z_cv - z_ss)) < 0.01 * np.max(np.abs(z_ss))
    # and the memory damps the motion: the peak in the last 20 s is well below the first
    assert np.max(np.abs(z_ss[-400:])) < 0.5 * np.max(np.abs(z_ss[:200]))


def test_convolution_step_api():
    ds = load_database(build_model("dual_draft"), build=False)
    conv = ConvolutionRadiation(ds, 0.1)
    K = conv.kernel
    assert conv.t_max <= 120.0 and K.shape == (conv.n_lag, 6, 6)
    # default t_max: beyond it every |K_ij| < 1e-3 sqrt(max|K_ii| max|K_jj|)
    longer = ConvolutionRadiation(ds, 0.1, t_max=120.0).kernel
    kmax = np.max(np.abs(longer), axis=0)
    tail = np.abs(longer[conv.n_lag:]) / np.sqrt(np.outer(np.diag(kmax), np.diag(kmax)))
    assert tail.size == 0 or tail.max() < 1e-3
    # a constant velocity gives the running trapezoidal integral of K
    v = np.zeros((conv.n_lag + 50, 6))
    v[:, 4] = 0.01
    mu = conv.run(v)
    ref = np.concatenate([[0.0], np.cumsum(0.5 * 0.1 * (K[1:, :, 4] + K[:-1, :, 4]), axis=0)[:, 2]]) * 0.01
    np.testing.assert_allclose(mu[:conv.n_lag, 2], ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    assert abs(mu[-1, 2] - ref[-1]) < 1e-10 * abs(ref).max()  # truncated: stays at the full integral
    # predict(): the force after push(v) is affine in v
    rng = np.random.default_rng(0)
    conv.reset()
    for _ in range(30):
        vk = rng.normal(size=6)
        mu_h, G = conv.predict()
        conv.push(vk)
        f = conv.force()
        np.testing.assert_allclose(f, mu_h + G @ vk, rtol=1e-10, atol=1e-10 * np.abs(f).max())
    # held DOFs neither feel nor feed the memory
    held = ConvolutionRadiation(ds, 0.1, free=np.array([True, True, False, True, True, True]), t_max=10.0)
    for _ in range(5):
        held.push(np.ones(6))
    f = held.force()
    assert f[2] == 0.0 and np.all(held.kernel[:, :, 2] == 0.0)


# ----------------------------------------------------------------------------- bad input and options
def test_nan_in_database_raises():
    ds = load_database(build_model("dual_draft"), build=False).copy(deep=True)
    ds["radiation_damping"][5, 2, 2] = np.nan
    with pytest.raises(RadiationFitError, match="NaN.*heave"):
        fit_radiation(ds)
    with pytest.raises(RadiationFitError, match="NaN"):
        ConvolutionRadiation(ds, 0.1)


def test_unstable_realisation_raises():
    m = fit_radiation(_analytic_db(GRID), free=np.array([False, False, True, False, False, False]), tol=1e-3)
    Ar = m.Ar.copy()
    Ar[1, 1] = -Ar[1, 1]  # the damping term of the first block: poles into the right half plane
    with pytest.raises(RadiationFitError, match="heave-heave is unstable.*max_order"):
        dataclasses.replace(m, Ar=Ar)


def test_inaccurate_fit_raises_or_warns():
    ds = load_database(build_model("wtiv"), build=False)
    roll = np.array([False, False, False, True, False, False])
    with pytest.raises(RadiationFitError, match="roll-roll has error .* max_order 3"):
        fit_radiation(ds, free=roll, max_order=3)
    m = fit_radiation(ds, free=roll, max_order=3, allow_inaccurate=True)
    assert m.pairs[0]["fit_error"] > m.tol and m.n_states == 3
    assert any("roll-roll has error" in w for w in m.warnings)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_free_mask_and_pair_selection():
    ds = load_database(build_model("wtiv"), build=False)
    free = np.array([True, False, True, False, True, False])  # surge, heave, pitch
    m = fit_radiation(ds, free=free)
    names = {(p["dof_i"], p["dof_j"]) for p in m.pairs}
    assert {(a, b) for a, b in names if a == b} == {("surge", "surge"), ("heave", "heave"), ("pitch", "pitch")}
    assert ("surge", "pitch") in names and ("heave", "pitch") in names  # strong couplings kept
    assert not np.any(m.Br[:, ~free]) and not np.any(m.Cr[~free])
    # symmetric pairs: two copies, the kernel matrix is symmetric
    K = m.kernel(np.array([0.0, 3.0, 10.0]))
    np.testing.assert_allclose(K, K.transpose(0, 2, 1), rtol=1e-12, atol=1e-12 * np.abs(K).max())
    # a threshold above every coupling leaves the diagonal only
    m1 = fit_radiation(ds, free=free, pair_threshold=2.0)
    assert all(p["dof_i"] == p["dof_j"] for p in m1.pairs)
    with pytest.raises(RadiationFitError, match="free must be a"):
        fit_radiation(ds, free=[1, 0, 1])


# ----------------------------------------------------------------------------- a database moved to a new CoG
def test_moved_fit_is_the_parent_fit_transformed(shipped):
    # a KG change moves the database (vtwin.hydro.hydrodb.transformed); its memory is T^T K T exactly, so the
    # parent's realisation moved by T must reproduce the moved database as well as the parent's fit does
    # the parent (both within the fit's tolerance of the moved coefficients)
    from vtwin.hydro.hydrodb import derivation, transformed
    from vtwin.hydro.radiation import moved

    name, model, ds, m = shipped
    new_rc = np.asarray(ds.attrs["rotation_center"], float) + np.array([1.5, 0.0, 0.8])
    ds2 = transformed(ds, origin_shift=np.zeros(3), rotation_center=new_rc)
    parent, T = derivation(ds2)
    m2 = moved(m, T)
    assert m2 is not None  # every DOF free: nothing the moved velocities reach is missing
    for w in (0.3, 0.8, 1.5):
        np.testing.assert_allclose(m2.frequency_response([w])[0], T.T @ m.frequency_response([w])[0] @ T,
                                   rtol=1e-9, atol=1e-9 * np.abs(m2.frequency_response([w])[0]).max())
    omega, A, B, A_inf = radiation_data(ds2)
    H = m2.frequency_response(omega)
    for i in range(6):
        data = B[:, i, i] + 1j * omega * (A[:, i, i] - A_inf[i, i])
        mod = H[:, i, i] + 1j * omega * (m2.a_inf[i, i] - A_inf[i, i])
        assert np.linalg.norm(mod - data) / np.linalg.norm(data) < 1.5 * m.tol, (DOF_NAMES[i],)
    # the record is only trusted while the coefficients are those of the transform
    ds3 = ds2.copy(deep=True)
    ds3.radiation_damping.values[0] *= 1.01
    assert derivation(ds3) is None


def test_moved_fit_refuses_a_held_dof_it_would_need():
    # roll free about a new centre 1 m lower moves sway about the old one: a fit without sway lacks
    # that memory, so it is not moved (the twin fits the moved database itself)
    from vtwin.hydro.hydrodb import _shift_matrix
    from vtwin.hydro.radiation import moved

    omega = GRID
    ds = _analytic_db(omega)
    free = np.array([False, False, True, True, False, False])
    m = fit_radiation(ds, free=free)
    T = _shift_matrix(np.array([0.0, 0.0, 1.0]))
    assert moved(m, T) is None
    assert moved(m, _shift_matrix(np.array([0.0, 0.0, 0.0]))) is not None


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_twin_on_a_moved_database_reuses_the_parent_fit(monkeypatch):
    # the diagnosis's KG variants: no new fit, and the decay of the moved twin matches that of a twin
    # fitted on the moved database directly: two fits of the same data, each within its 2 % tolerance;
    # measured on wtiv with KG + 0.5 m: roll period 14.51975 s vs 14.51989 s (1e-5), damping ratio 0.04860
    # vs 0.04863 (6e-4); tolerances 0.1 % and 1 %, well above that and well below a KG effect (0.5 m
    # moves the period by several per cent)
    from vtwin.hydro import radiation as rad
    from vtwin.hydro.model import derived_database
    from vtwin.dynamics.timedomain import _FIT_CACHE, TimeDomainTwin, decay_test
    from vtwin.hydro.vessel import load_vessel

    # a fit of this very variant left in the process cache by an earlier test (a wtiv KG + 0.5 m diagnosis)
    # would be taken instead of the moved one: start from an empty cache
    _FIT_CACHE.clear()
    base = build_model("wtiv")
    ds = load_database(base, build=False)
    TimeDomainTwin(base, ds).radiation  # the parent's fit, cached
    doc = load_vessel("wtiv")
    import yaml
    d = yaml.safe_load(doc.text)
    d["loading"]["cog_m"][2] += 0.5
    from vtwin.hydro.vessel import parse_vessel
    m2 = build_model(parse_vessel(d, source="kg variant", base=doc.path.parent))
    ds2 = derived_database(m2, base, ds)
    calls = []
    real = rad.robust_fit
    monkeypatch.setattr(rad, "robust_fit", lambda *a, **k: calls.append(1) or real(*a, **k))
    tw = TimeDomainTwin(m2, ds2)
    assert tw.radiation is not None and not calls
    assert all(p.get("moved") for p in tw.radiation.pairs)
    _, ana = decay_test(tw, "roll", 0.05, dt_s=0.1, duration_s=200.0)
    _FIT_CACHE.clear()
    tw_direct = TimeDomainTwin(m2, ds2.assign_attrs(derived_from=""))
    _, ana_d = decay_test(tw_direct, "roll", 0.05, dt_s=0.1, duration_s=200.0)
    assert calls  # the direct twin did fit
    assert ana.as_dict()["period_s"] == pytest.approx(ana_d.as_dict()["period_s"], rel=1e-3)
    assert ana.as_dict()["damping_ratio"] == pytest.approx(ana_d.as_dict()["damping_ratio"], rel=0.01)
