"""Issue 6: leg impact (Eq. 17-18), relative wave elevation, limiting Hs per Tp and heading."""

import math

import numpy as np
import pytest

from vtwin.ops.criteria import CriteriaSet, Criterion, OperationMode, load_criteria
from vtwin.dynamics.leg_impact import (LegImpactError, design_theta_over_t, impact_coefficients, impact_forces, record_impact,
                              theta_over_t_cycles)
from vtwin.ops.limits import limiting_hs_table, scatter_operability
from vtwin.ops.monitor import MonitorConfig, MotionMonitor
from vtwin.dynamics.relative_motion import (immersion_probability, immersion_probability_per_cycle, immersion_rate,
                                   relative_elevation_rao, relative_elevation_series, static_clearance)
from vtwin.dynamics.response import RAO, compute_rao
from vtwin.signals.scatter import make_scatter
from vtwin.hydro.vessel import load_vessel
from vtwin.hydro.waves import WaveField

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def wtiv():
    from vtwin.hydro.model import build_model, load_database

    m = build_model("wtiv")
    return m, load_database(m, build=False)


# ----------------------------------------------------------------------------- Eq. 17-18
def test_impact_forces_equal_the_hand_calculation_of_the_derivation():
    """The derivation's route by hand (docs/operations.md): I = 4e10 kg m^2, k_H = 1e8 N/m, k_V = 4e8 N/m,
    d = 20 m, h = 40 m, Omega = 0.01 rad/s.  k_H h^2 = k_V d^2 = 1.6e11 N m, so
    phi_max = 0.01 sqrt(4e10 / 3.2e11) = 3.5355e-3 rad, P_H = k_H h phi = 1.41421e7 N,
    P_V = k_V d phi = 2.82843e7 N; each spring stores 1e6 J of the 2e6 J kinetic energy."""
    ph, pv = impact_forces(0.01, inertia_kg_m2=4e10, k_h_N_m=1e8, k_v_N_m=4e8, d_m=20.0, h_m=40.0)
    assert float(ph) == pytest.approx(1.41421e7, rel=1e-5)  # hand values to 6 digits
    assert float(pv) == pytest.approx(2.82843e7, rel=1e-5)
    # energy balance: the springs' energy at the arrest equals the kinetic energy 1/2 I Omega^2
    e_springs = 0.5 * float(ph) ** 2 / 1e8 + 0.5 * float(pv) ** 2 / 4e8
    assert e_springs == pytest.approx(0.5 * 4e10 * 0.01 ** 2, rel=1e-12)


def test_impact_limits_and_errors():
    # no vertical spring (k_V -> 0): the whole energy goes into the lateral one, P_H = Omega sqrt(I k_H)
    ph, _ = impact_forces(1.0, inertia_kg_m2=1.0, k_h_N_m=4.0, k_v_N_m=1e-12, d_m=1.0, h_m=1.0)
    assert float(ph) == pytest.approx(2.0, rel=1e-9)  # k_V / k_H = 2.5e-13 leaves 1e-13 of the denominator
    ph, pv = impact_forces(np.array([0.0, -0.5, 0.5]), inertia_kg_m2=4e10, k_h_N_m=1e8, k_v_N_m=4e8, d_m=20, h_m=40)
    assert ph[0] == 0 and ph[1] == ph[2] and pv[1] == pv[2]  # linear in |Omega|
    with pytest.raises(ValueError, match="d_m"):
        impact_forces(0.01, inertia_kg_m2=4e10, k_h_N_m=1e8, k_v_N_m=4e8, d_m=0.0, h_m=40.0)


def test_impact_coefficients_of_the_wtiv(wtiv):
    m, ds = wtiv
    c = impact_coefficients(m, ds)
    v = m.vessel
    h = v.legs.site_water_depth_m + (v.loading.cog[2] - v.loading.draft_aft)  # even keel
    assert c.h_m == pytest.approx(h, abs=1e-6)
    # by hand for the governing legs (largest coefficient per pairing), with I including A(w_n)
    for name, rot, key in (("lateral_roll", "roll", 0), ("vertical_pitch", "pitch", 1)):
        best = 0.0
        for leg in v.legs.legs:
            d = c.arms_m[leg.name][rot]
            ph, pv = impact_forces(1.0, inertia_kg_m2=c.inertia_kg_m2[rot], k_h_N_m=v.legs.k_h_N_m,
                                   k_v_N_m=v.legs.k_v_N_m, d_m=d, h_m=c.h_m)
            best = max(best, float((ph, pv)[key]))
        assert getattr(c, name) == pytest.approx(best, rel=1e-12)
    assert c.added_inertia_kg_m2["roll"] > 0 and c.added_inertia_kg_m2["pitch"] > 0
    dry = impact_coefficients(m, None)
    ratio = math.sqrt(c.inertia_kg_m2["roll"] / dry.inertia_kg_m2["roll"])
    assert c.lateral_roll / dry.lateral_roll == pytest.approx(ratio, rel=1e-12)  # P ~ sqrt(I)
    with pytest.raises(LegImpactError, match="legs"):
        from vtwin.hydro.model import build_model

        impact_coefficients(build_model("dual_draft"), None)


def test_theta_over_t_of_a_harmonic_and_a_random_record():
    t = np.arange(0.0, 600.0, 0.05)
    th, T = 2.0 * DEG, 12.0
    roll = th * np.sin(2 * math.pi * t / T + 0.3)
    theta, per, ratio = theta_over_t_cycles(t, roll)
    assert per == pytest.approx(np.full(per.size, T), rel=1e-4)  # interpolated crossings of a pure sine
    # sampled crests miss the true crest by at most (w dt)^2 / 8 = 8.6e-5 of the amplitude
    assert ratio.max() == pytest.approx(th / T, rel=2e-4)
    assert design_theta_over_t(0.0, 8.0, 3600.0) == 0.0
    assert math.isnan(design_theta_over_t(1.0, 8.0, 4.0))  # exposure shorter than one cycle


def test_record_impact_matches_the_coefficients(wtiv):
    m, ds = wtiv
    c = impact_coefficients(m, ds)
    t = np.arange(0.0, 300.0, 0.1)
    roll, pitch = 1.0 * DEG * np.sin(2 * math.pi * t / 17.6), 0.5 * DEG * np.sin(2 * math.pi * t / 8.2)
    e = record_impact(t, roll, pitch, c)
    assert float(e.forces_N["P_H"][0]) == pytest.approx(c.lateral_roll * 2 * math.pi * 1.0 * DEG / 17.6, rel=1e-3)
    assert float(e.forces_N["P_V"][0]) == pytest.approx(c.vertical_pitch * 2 * math.pi * 0.5 * DEG / 8.2, rel=1e-3)
    with pytest.raises(LegImpactError, match="longer record"):
        record_impact(t[:100], roll[:100], pitch[:100], c)


def test_monitor_impact_channel_is_the_coefficient_times_the_rate(wtiv):
    m, ds = wtiv
    crit = load_criteria()
    c = impact_coefficients(m, ds)
    mon = MotionMonitor(m.vessel, crit, MonitorConfig(window_s=300.0), impact=c)
    t = np.arange(0.0, 300.0, 0.1)
    pose = np.zeros((t.size, 6))
    pose[:, 3] = 1.0 * DEG * np.sin(2 * math.pi * t / 17.6)
    mon.add_pose_batch(t, pose)
    st = mon.statistics("vessel", "impact_h", now_s=t[-1])
    # central differences of a 17.6 s sine sampled at 0.1 s: rate low by (w dt)^2 / 6 = 2e-5
    assert st.max_abs == pytest.approx(c.lateral_roll * 2 * math.pi * 1.0 * DEG / 17.6, rel=1e-3)
    rep = mon.evaluate(t[-1])
    lat = [r for r in rep.results if r.criterion.id == "leg_impact_lateral"]
    assert lat and lat[0].level != "NO_DATA"


# ----------------------------------------------------------------------------- relative elevation
def test_relative_elevation_of_a_fixed_body_is_the_incident_wave(wtiv):
    m, ds = wtiv
    om = np.linspace(0.3, 1.5, 7)
    beta = 135 * DEG
    fixed = RAO(omega=om, directions=np.array([beta]), xi=np.zeros((1, om.size, 6), complex),
                viscous_damping=np.zeros((om.size, 6, 6)), model=m)
    r = m.vessel.watch_points["leg_fwd_port"]
    h = relative_elevation_rao(m, fixed, r)
    xh = m.to_hydro(r)
    for w, hw in zip(om, h):
        wf = WaveField.regular(1.0, 2 * math.pi / w, beta, g=m.vessel.environment.gravity)
        assert hw == pytest.approx(complex(wf.at_point(xh[0], xh[1])[0]), abs=1e-12)
    # the time series of a fixed body: the incident elevation at the point
    wf = WaveField.regular(0.7, 9.0, beta, g=m.vessel.environment.gravity)
    t = np.arange(0.0, 60.0, 0.5)
    rel, gap = relative_elevation_series(m, wf, r, t, np.zeros((t.size, 6)))
    assert np.allclose(rel, wf.elevation(t, xh[0], xh[1]), atol=1e-12)
    assert np.allclose(gap, static_clearance(m, r) - rel, atol=1e-12)


def test_relative_elevation_series_agrees_with_its_rao(wtiv):
    """A small regular wave (1 mm: the exact kinematics are linear to 1e-6) and the motions of the RAO:
    the time-domain relative elevation equals Re(H_r A e^{-iwt}) -- the phase conventions agree."""
    m, ds = wtiv
    w, beta, a = 0.6, 120 * DEG, 1e-3
    rao = compute_rao(m, ds, headings=[beta], omega=[w])
    t = np.arange(0.0, 40.0, 0.25)
    x = np.real(rao.xi[0, 0][None, :] * a * np.exp(-1j * w * t)[:, None])
    wf = WaveField.regular(a, 2 * math.pi / w, beta, g=m.vessel.environment.gravity)
    for name, r in m.vessel.watch_points.items():
        rel, _ = relative_elevation_series(m, wf, r, t, x)
        h = relative_elevation_rao(m, rao, r, fs=False)[0]  # the time series is the undisturbed relative motion
        ref = np.real(h * a * np.exp(-1j * w * t))
        assert np.max(np.abs(rel - ref)) < 1e-3 * a, name  # second-order kinematics: (1 mm x 1e-3 rad)


def test_immersion_probability_matches_counted_upcrossings():
    """A narrow-band Gaussian record (10 h): up-crossings of c = 1.5 sigma counted against Rice's rate."""
    rng = np.random.default_rng(4)
    om = np.linspace(0.4, 0.8, 200)
    amp = np.sqrt(2 * np.exp(-((om - 0.6) / 0.08) ** 2) * (om[1] - om[0]))
    ph = rng.uniform(0, 2 * math.pi, om.size)
    t = np.arange(0.0, 36000.0, 0.5)
    x = np.zeros_like(t)
    for k in range(om.size):
        x += amp[k] * np.cos(om[k] * t + ph[k])
    sig = x.std()
    m0, m2 = np.sum(amp ** 2 / 2), np.sum(om ** 2 * amp ** 2 / 2)
    tz = 2 * math.pi * math.sqrt(m0 / m2)
    c = 1.5 * sig
    counted = np.count_nonzero((x[:-1] < c) & (x[1:] >= c))
    expected = float(immersion_rate(c, sig, tz)) * t[-1]
    # narrow band: crossings come in wave groups, so the count scatters more than Poisson's sqrt(n);
    # 4 sqrt(n) (about 70 of 300) is the margin
    assert abs(counted - expected) < 4 * math.sqrt(expected)
    assert float(immersion_probability(c, sig, tz)) == pytest.approx(-math.expm1(-expected / t[-1] * 3600.0))
    assert float(immersion_probability(-0.1, sig, tz)) == 1.0  # below the water line: immersed
    assert float(immersion_probability_per_cycle(2 * sig, sig)) == pytest.approx(math.exp(-2.0))


def test_watch_points_and_clearance(wtiv):
    m, _ = wtiv
    v = m.vessel
    assert {"leg_fwd_port", "deck_edge_bow"} <= set(v.watch_points)
    # deck edge at z = D = 10 m on a 6.2 m even-keel draught: 3.8 m above the water
    assert static_clearance(m, v.watch_points["deck_edge_port_mid"]) == pytest.approx(3.8, abs=1e-9)
    dd = load_vessel("dual_draft")
    assert dd.legs is None and "sponson_underside_port_mid" in dd.watch_points


def test_deck_wetness_probability_grows_with_hs(wtiv):
    from vtwin.ops.operability import predict

    m, ds = wtiv
    crit = load_criteria()
    u = []
    for hs in (1.0, 2.0, 4.0):
        p = predict(m, ds, crit, hs_m=hs, tp_s=8.2, gamma=1.0, headings_deg=[90.0, 180.0])
        u.append(p.modes["deck_wetness"].utilisation)
    u = np.asarray(u)
    assert np.all(np.diff(u, axis=0) > 0)  # more waves, more green water at both headings


# ----------------------------------------------------------------------------- limiting Hs
def _set(channel, stat, limit, unit, location="vessel"):
    c = Criterion(f"{channel}_{stat}", "m", location, channel, stat, limit, unit)
    return CriteriaSet(modes={"m": OperationMode("m", "one criterion", (c,))}, path="(test)")


@pytest.mark.parametrize("channel,stat,limit,unit", [("roll", "significant", 0.25 * DEG, "deg"),
                                                     ("impact_h", "max_abs", 5e6, "MN")])
def test_limiting_hs_of_a_linear_system_scales_with_the_criterion(wtiv, channel, stat, limit, unit):
    """wtiv damping is linear: u is proportional to Hs, so doubling the limit doubles the limiting Hs
    at every Tp and heading (root found to |u - 1| <= 1e-6)."""
    m, ds = wtiv
    kw = dict(tp_grid_s=[7.0, 10.0], headings_deg=[90.0, 135.0], gamma=1.0, hs_max=100.0, tol=1e-6)
    a = limiting_hs_table(m, ds, _set(channel, stat, limit, unit), "m", **kw)
    b = limiting_hs_table(m, ds, _set(channel, stat, 2 * limit, unit), "m", **kw)
    assert np.all(np.isfinite(a.hs_m))
    assert b.hs_m / a.hs_m == pytest.approx(np.full(a.hs_m.shape, 2.0), rel=3e-6)  # 2 x tol on each root
    assert all(g == f"{channel}_{stat}@vessel" for row in a.governing for g in row)


def test_limiting_table_governing_criterion_and_scatter(wtiv):
    m, ds = wtiv
    crit = load_criteria()
    tab = limiting_hs_table(m, ds, crit, "dp_jack_down", tp_grid_s=[6.0, 9.0], headings_deg=[90.0, 180.0], gamma=1.0)
    assert tab.hs_m.shape == (2, 2) and np.all(tab.hs_m > 0)
    assert tab.hs_m[1, 0] < tab.hs_m[1, 1]  # beam seas limit jack-down earlier than head seas at Tp 9 s
    assert sum(tab.governing_counts().values()) == 4
    # a one-column scatter at Tp 9 s: Hs classes 0-1-2-3-4 m; operable share = the Hs classes below the limit
    sc = make_scatter([0.5, 1.5, 2.5, 3.5], [9.0], [[1.0], [1.0], [1.0], [1.0]], period_kind="tp", gamma=1.0)
    ops = scatter_operability(tab, sc)
    for j in range(2):
        lim = tab.hs_m[1, j]
        expected = 100.0 * min(lim, 4.0) / 4.0  # uniform Hs within each 1 m class
        assert ops["per_heading_pct"][j] == pytest.approx(expected, rel=1e-9)
    assert ops["best_heading_pct"] == pytest.approx(max(ops["per_heading_pct"]), rel=1e-12)
    assert ops["worst_heading_pct"] == pytest.approx(min(ops["per_heading_pct"]), rel=1e-12)
    with pytest.raises(ValueError, match="choose one of"):
        limiting_hs_table(m, ds, crit, "no_such_mode", tp_grid_s=[8.0], headings_deg=[90.0])


def test_sea_state_response_carries_watch_points_and_leg_impact(wtiv):
    """Three routes to the same spectral numbers: sea_state_response (vtwin response), spectral_impact and
    the operability prediction's channels (linear damping: the same RAOs)."""
    from vtwin.dynamics.leg_impact import spectral_impact
    from vtwin.ops.operability import predict
    from vtwin.dynamics.response import WaveSpectrum
    from vtwin.dynamics.seakeeping import sea_state_response

    m, ds = wtiv
    r = sea_state_response(m, ds, WaveSpectrum.jonswap(2.5, 8.2, 1.0, 135.0))
    e = spectral_impact(m, ds, hs_m=2.5, tp_s=8.2, gamma=1.0, headings_deg=[135.0])
    assert r.leg_impact["P_H_N"] == pytest.approx(float(e.forces_N["P_H"][0]), rel=1e-9)
    assert r.leg_impact["P_V_N"] == pytest.approx(float(e.forces_N["P_V"][0]), rel=1e-9)
    crit = load_criteria()
    p = predict(m, ds, crit, hs_m=2.5, tp_s=8.2, gamma=1.0, headings_deg=[135.0])
    res = {(x.criterion.id, x.location): x for x in p.results[0]}
    assert res[("leg_impact_lateral", "vessel")].value == pytest.approx(r.leg_impact["P_H_N"], rel=1e-9)
    st = r.watch_points["deck_edge_bow"]
    assert res[("deck_wetness_per_hour", "deck_edge_bow")].value == pytest.approx(100 * st.p_immersion_per_hour,
                                                                                   rel=1e-9)


def test_monitor_relative_input_checks(wtiv):
    m, _ = wtiv
    mon = MotionMonitor(m.vessel, load_criteria(), MonitorConfig(window_s=60.0))
    assert mon.add_relative("deck_edge_bow", 1.0, 0.2)
    assert not mon.add_relative("deck_edge_bow", 2.0, 0.2, frame="base_link")  # not the world frame
    assert not mon.add_relative("no_such_point", 2.0, 0.2)
    assert not mon.add_relative(["bad"], 2.0, 0.2)
    assert not mon.add_relative("deck_edge_bow", 3.0, float("nan"))
    assert mon.malformed == {"relative/deck_edge_bow": {"wrong_frame": 1, "nan": 1},
                             "relative/no_such_point": {"unknown_point": 1}, "relative/<invalid>": {"unknown_point": 1}}
    t = np.arange(0.0, 60.0, 0.5)
    assert mon.add_relative_batch("leg_fwd_port", t, 0.5 * np.sin(t)) == t.size
    st = mon.statistics("leg_fwd_port", "air_gap", now_s=t[-1])
    assert st.mean == pytest.approx(mon.clearance["leg_fwd_port"] - np.mean(0.5 * np.sin(t)), rel=1e-12)


def test_cli_operability_mode_json(wtiv, capsys, tmp_path):
    import json

    from vtwin.cli import main

    sc = tmp_path / "one.yaml"
    sc.write_text("schema: scatter/1\ndescription: test\nsource: hand-made\nperiod_kind: tp\ngamma: 1.0\n"
                  "hs_m: [0.5, 1.5, 2.5, 3.5]\ntp_s: [8.2]\noccurrences: [[1], [1], [1], [1]]\n")
    rc = main(["operability", "wtiv", "--mode", "dp_jack_down", "--scatter", str(sc), "--heading-step-deg", "90",
               "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    m, ds = wtiv
    tab = limiting_hs_table(m, ds, load_criteria(), "dp_jack_down", tp_grid_s=[8.2], headings_deg=[0, 90, 180, 270],
                            gamma=1.0)
    assert out["headings_deg"] == [0.0, 90.0, 180.0, 270.0] and out["tp_s"] == [8.2]
    assert out["limiting_hs_m"][0] == pytest.approx(list(tab.hs_m[0]), rel=1e-12)
    assert out["governing_criterion"][0] == tab.governing[0]
    expected = [100.0 * min(h, 4.0) / 4.0 for h in tab.hs_m[0]]  # uniform Hs in 1 m classes up to 4 m
    assert out["operability_pct"]["per_heading"] == pytest.approx(expected, rel=1e-9)
    assert main(["operability", "wtiv", "--mode", "nosuch"]) == 2


def test_vessel_file_legs_and_clearance_points_errors():
    import yaml

    from vtwin.base.errors import VesselFileError
    from vtwin.hydro.vessel import parse_vessel, vessel_path

    base = yaml.safe_load(vessel_path("wtiv").read_text())

    def bad(change, match):
        d = yaml.safe_load(yaml.safe_dump(base))
        change(d)
        with pytest.raises(VesselFileError, match=match):
            parse_vessel(d)

    bad(lambda d: d["legs"].pop("k_h_N_m"), r"legs\.k_h_N_m")
    bad(lambda d: d["legs"].update(k_v_N_m=-1.0), r"legs\.k_v_N_m")
    bad(lambda d: d["legs"].update(length_m=20.0), r"legs\.length_m.*cannot reach the seabed")
    bad(lambda d: d["legs"].update(positions_m={}), r"legs\.positions_m.*at least one leg")
    bad(lambda d: d["legs"].update(spacing_m=3.0), r"spacing_m")
    bad(lambda d: d["clearance_points"].update(leg_fwd_port=[1.0, 2.0, 3.0]), r"clearance_points\.leg_fwd_port")
    bad(lambda d: d["clearance_points"].update(cog=[1.0, 2.0, 3.0]), r"clearance_points\.cog.*already used")
    bad(lambda d: d["clearance_points"].update({"bad-name": [1.0, 2.0, 3.0]}), r"letters, digits")
    d = yaml.safe_load(yaml.safe_dump(base))
    d.pop("legs")
    v = parse_vessel(d)
    assert v.legs is None and not any(n.startswith("leg_") for n in v.watch_points)
