"""Operability advice: spectral prediction per heading, sea state from a probe, trend, polar, CLI."""

from __future__ import annotations

import json
import math
import struct
from importlib import resources

import numpy as np
import pytest
import yaml

from vtwin.ops.criteria import CriteriaSet, Criterion, OperationMode, load_criteria
from vtwin.base.errors import WaveRecordError
from vtwin.hydro.model import build_model, load_database
from vtwin.ops.operability import estimate_sea_state, polar_plot, predict, time_to_limit
from vtwin.dynamics.response import WaveSpectrum, compute_rao
from vtwin.dynamics.seakeeping import sea_state_response
from vtwin.signals.spectra import jonswap
from vtwin.hydro.waves import WaveField

HS, TP, GAMMA = 2.0, 9.0, 3.3
DEG = math.pi / 180


def _c(cid, mode, location, channel, statistic, limit, unit="SI", **kw):
    return Criterion(id=cid, mode=mode, location=location, channel=channel, statistic=statistic, limit=limit,
                     unit=unit, **kw)


def hand_criteria() -> CriteriaSet:
    """A small set touching every kind of channel: vessel DOF, inclination, point acc/vel, MSI."""
    crane = (_c("vertical_acc_rms", "crane", "*crane_rest*", "acc_z", "rms", 0.2, "m/s2"),
             _c("roll_rms", "crane", "vessel", "roll", "rms", 1.0 * DEG, "deg"))
    heli = (_c("inclination_max", "heli", "vessel", "inclination", "max_abs", 3.0 * DEG, "deg"),
            _c("heave_rate_max", "heli", "*helideck*", "vel_z", "max_abs", 1.3, "m/s"),
            _c("msi_iso", "heli", "*helideck*", "acc_z", "msi_iso", 10.0, "percent",
               parameters={"exposure_s": 7200.0}))
    roll = (_c("roll_sig", "roll_only", "vessel", "roll", "significant", 2.0 * DEG, "deg"),)
    modes = {"crane": OperationMode("crane", "crane lift", crane), "heli": OperationMode("heli", "helideck", heli),
             "roll_only": OperationMode("roll_only", "roll only", roll)}
    return CriteriaSet(modes=modes, path="(test)")


@pytest.fixture(scope="module")
def wtiv():
    m = build_model("wtiv")
    return m, load_database(m, build=False)


@pytest.fixture(scope="module")
def pred(wtiv):
    return predict(*wtiv, hand_criteria(), hs_m=HS, tp_s=TP, gamma=GAMMA, current_heading_deg=100.0)


def _u(p, mode, cid, loc, heading):
    return float(p.modes[mode].per_criterion[(cid, loc)][list(p.headings_deg).index(heading)])


# ----------------------------------------------------------------------------- predict: physics
def test_consistent_with_sea_state_response(wtiv, pred):
    """The predicted statistics are the existing frequency-domain ones for the same sea state: vertical
    acc rms at a crane rest, roll rms and the helideck heave-rate most probable maximum in 3 h."""
    m, ds = wtiv
    for h in (90.0, 135.0):
        r = sea_state_response(m, ds, WaveSpectrum.jonswap(HS, TP, GAMMA, h))
        acc = r.points["P1_main_crane_rest"]["vertical_acc_m_s2"]["sigma"]
        roll = r.motions["roll_deg"]["sigma"] * DEG
        vz = r.points["P5_helideck"]["vertical_vel_m_s"]["mpm"]
        # same frequency grid, the same linear solve and trapezoidal moments: only summation order differs
        assert _u(pred, "crane", "vertical_acc_rms", "P1_main_crane_rest", h) * 0.2 == pytest.approx(acc, rel=1e-9)
        assert _u(pred, "crane", "roll_rms", "vessel", h) * 1.0 * DEG == pytest.approx(roll, rel=1e-9)
        assert _u(pred, "heli", "heave_rate_max", "P5_helideck", h) * 1.3 == pytest.approx(vz, rel=1e-9)


def test_head_seas_roll_less_than_beam(pred):
    """A symmetric hull hardly rolls in head seas: roll utilisation at 180 deg is a small fraction
    of the beam-sea (90 deg) one."""
    u90 = _u(pred, "crane", "roll_rms", "vessel", 90.0)
    u180 = _u(pred, "crane", "roll_rms", "vessel", 180.0)
    assert u90 > 0.05  # the beam-sea roll is not negligible in Hs 2 m (else the check is empty)
    assert u180 < 0.05 * u90  # only BEM round-off and yaw/sway coupling asymmetry remain at 180 deg


def test_doubling_hs_doubles_linear_statistics(wtiv, pred):
    """Linear damping (wtiv): rms, significant and most probable maxima scale with Hs exactly
    (Tz does not change), and so does the ISO MSI (below its cap)."""
    p2 = predict(*wtiv, hand_criteria(), hs_m=2 * HS, tp_s=TP, gamma=GAMMA)
    for mid, mode in pred.modes.items():
        for key, u in mode.per_criterion.items():
            u2 = p2.modes[mid].per_criterion[key]
            # same RAOs, spectrum scaled by 4: exact up to floating-point rounding (MSI ISO is
            # k_m a_w sqrt(T), linear too while below its 100 % cap)
            np.testing.assert_allclose(u2 / u, 2.0, rtol=1e-9, err_msg=str(key))


def test_inclination_is_roll_and_pitch_combined(wtiv, pred):
    """Inclination is one narrow-band process with spectrum S_roll + S_pitch: its most probable 3 h
    maximum follows from the roll and pitch moments of sea_state_response."""
    m, ds = wtiv
    h = 135.0
    r = sea_state_response(m, ds, WaveSpectrum.jonswap(HS, TP, GAMMA, h)).motions
    m0 = m2 = 0.0
    for k in ("roll_deg", "pitch_deg"):
        s0 = (r[k]["sigma"] * DEG) ** 2
        m0 += s0
        m2 += s0 * (2 * math.pi / r[k]["tz"]) ** 2
    tz = 2 * math.pi * math.sqrt(m0 / m2)
    mpm = math.sqrt(m0) * math.sqrt(2 * math.log(3 * 3600 / tz))
    got = _u(pred, "heli", "inclination_max", "vessel", h) * 3.0 * DEG
    assert got == pytest.approx(mpm, rel=1e-9)  # same moments, recombined: rounding only
    assert got > r["roll_deg"]["mpm"] * DEG and got > r["pitch_deg"]["mpm"] * DEG  # tilt >= each


def test_best_heading_is_the_minimum(pred):
    """The best heading minimises the mode's utilisation, whose value is the governing criterion's."""
    for mid, m in pred.modes.items():
        assert m.best_utilisation == pytest.approx(np.nanmin(m.utilisation), rel=1e-12)
        i = list(pred.headings_deg).index(m.best_heading_deg)
        assert m.utilisation[i] == m.best_utilisation
        for j, gov in enumerate(m.governing):
            assert m.per_criterion[gov][j] == m.utilisation[j]
            assert m.utilisation[j] == max(u[j] for u in m.per_criterion.values())


def test_best_heading_ties_go_to_the_current_heading():
    """Equal utilisations (a perfectly symmetric hull at 90 / 270 deg): the one closest to the current
    heading, measured round the circle, else the first."""
    from vtwin.ops.operability import _best_index

    h = np.arange(0.0, 360.0, 15.0)
    u = 1.0 + 0.5 * np.cos(np.radians(h)) ** 2  # minima 1.0 at 90 and 270 deg
    assert h[_best_index(h, u)] == 90.0
    assert h[_best_index(h, u, 260.0)] == 270.0
    assert h[_best_index(h, u, 80.0)] == 90.0
    assert h[_best_index(h, u, 355.0 - 360.0 + 300.0)] == 270.0  # 295 deg: 25 from 270, 155 from 90
    u2 = u.copy()
    u2[h == 270.0] += 1e-3  # no longer a tie: the true minimum wins whatever the current heading
    assert h[_best_index(h, u2, 260.0)] == 90.0
    assert _best_index(h, np.full(h.size, np.nan)) is None


def test_current_heading_off_grid_is_computed(wtiv, pred):
    """The current heading (100 deg, not on the 15 deg grid) is predicted exactly, not interpolated."""
    one = predict(*wtiv, hand_criteria(), hs_m=HS, tp_s=TP, gamma=GAMMA, headings_deg=[100.0])
    for mid, m in pred.modes.items():
        assert m.current_utilisation == pytest.approx(float(one.modes[mid].utilisation[0]), rel=1e-12)


def test_exposure_sets_max_abs(wtiv):
    """max_abs is the most probable maximum in the exposure: sigma sqrt(2 ln(T / Tz))."""
    crit = CriteriaSet(modes={"heli": hand_criteria().modes["heli"]}, path="(test)")
    p3 = predict(*wtiv, crit, hs_m=HS, tp_s=TP, headings_deg=[135.0])
    p1 = predict(*wtiv, crit, hs_m=HS, tp_s=TP, headings_deg=[135.0], exposure_s=600.0)
    r3 = next(r for r in p3.results[0] if r.criterion.id == "heave_rate_max")
    r1 = next(r for r in p1.results[0] if r.criterion.id == "heave_rate_max")
    msi3 = next(r for r in p3.results[0] if r.criterion.id == "msi_iso").value
    msi1 = next(r for r in p1.results[0] if r.criterion.id == "msi_iso").value
    # Tz of the heave rate recovered from the two maxima; it must be a wave-like period
    ratio2 = (r3.value / r1.value) ** 2  # = ln(10800/Tz) / ln(600/Tz)
    tz = math.exp((math.log(10800) - ratio2 * math.log(600)) / (1 - ratio2))
    assert 4.0 < tz < 12.0
    assert msi1 == pytest.approx(msi3, rel=1e-12)  # MSI uses its own exposure parameter (2 h)


def test_quadratic_damping_linearised_per_heading(wtiv, write_vessel):
    """With quadratic roll damping the equivalent linear damping depends on the heading: the
    prediction equals sea_state_response heading by heading, differs from one linearisation reused
    for all headings, and roll grows less than linearly with Hs."""
    doc = yaml.safe_load((resources.files("vtwin") / "data" / "vessels" / "wtiv.yaml").read_text())
    doc["damping"]["roll_quadratic_N_m_s2_rad2"] = 5.0e11
    m = build_model(write_vessel(doc, "wtiv_quad.yaml"))
    ds = load_database(m, build=False)  # same hull, grid and environment: the shipped database
    crit = CriteriaSet(modes={"roll_only": hand_criteria().modes["roll_only"]}, path="(test)")
    heads = [60.0, 90.0]
    p = predict(m, ds, crit, hs_m=HS, tp_s=TP, gamma=GAMMA, headings_deg=heads)
    roll = p.modes["roll_only"].utilisation * 2.0 * DEG / 2  # significant limit 2 deg -> rms
    for i, h in enumerate(heads):
        ref = sea_state_response(m, ds, WaveSpectrum.jonswap(HS, TP, GAMMA, h)).motions["roll_deg"]["sigma"] * DEG
        assert roll[i] == pytest.approx(ref, rel=1e-9)  # the same iteration, heading by heading
    # the naive shortcut: iterate once at 90 deg and reuse the damping at 60 deg
    sea90 = WaveSpectrum.jonswap(HS, TP, GAMMA, 90.0)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    keep = (sea90.omega >= lo) & (sea90.omega <= hi)
    sea90 = WaveSpectrum(sea90.omega[keep], sea90.spectrum[keep], sea90.heading)
    naive = compute_rao(m, ds, headings=[60 * DEG, 90 * DEG], omega=sea90.omega, sea_state=sea90)
    s60 = math.sqrt(np.trapezoid(np.abs(naive.xi[0, :, 3]) ** 2 * sea90.spectrum, sea90.omega))
    assert abs(s60 / roll[0] - 1) > 0.02  # the heading-dependent linearisation matters (> 2 %)
    p2 = predict(m, ds, crit, hs_m=2 * HS, tp_s=TP, gamma=GAMMA, headings_deg=[90.0])
    assert p2.modes["roll_only"].utilisation[0] / p.modes["roll_only"].utilisation[1] < 1.9  # damping grows


# ----------------------------------------------------------------------------- predict: contract
def test_to_json_predicted_block(pred):
    d = pred.to_json()
    json.dumps(d, allow_nan=False)  # strict JSON: no NaN
    blk = d["modes"]["crane"]
    assert {"current_heading_deg", "utilisation_at_current", "best_heading_deg", "utilisation_at_best",
            "polar"} <= set(blk)
    assert blk["current_heading_deg"] == 100.0
    assert len(blk["polar"]["headings_deg"]) == len(blk["polar"]["utilisation"]) == 24
    assert blk["utilisation_at_best"] == min(blk["polar"]["utilisation"])
    assert blk["governing_at_best"]["criterion"] in ("vertical_acc_rms", "roll_rms")


def test_default_criteria_every_mode_predicted(wtiv):
    """The shipped criteria on wtiv, 24 headings: every mode gets a finite prediction."""
    crit = load_criteria()
    p = predict(*wtiv, crit, hs_m=HS, tp_s=TP, gamma=GAMMA)
    assert set(p.modes) == set(crit.modes)  # every shipped mode has a location on wtiv
    assert p.modes and all(np.isfinite(m.best_utilisation) for m in p.modes.values())


def test_bad_sea_state(wtiv):
    with pytest.raises(ValueError, match="hs_m > 0"):
        predict(*wtiv, hand_criteria(), hs_m=0.0, tp_s=TP)


# ----------------------------------------------------------------------------- sea state from a probe
def _record(duration, dt, seed, hs=2.5, tp=9.0, gamma=3.3):
    # band 0.05-6 rad/s: below the 2 Hz sampling's Nyquist (6.28 rad/s), so the record is made by FFT
    wf = WaveField.from_spectrum(lambda w: jonswap(w, hs, tp, gamma), 0.0, seed=seed, omega_min=0.05,
                                 omega_max=6.0, method="fft", duration_s=duration, random_amplitudes=True)
    t = np.arange(0.0, duration, dt)
    return t, wf.elevation(t)


def test_estimate_sea_state_jonswap():
    """Hs, Tp, Tz of a synthetic 3 h JONSWAP record (Rayleigh amplitudes: a true Gaussian sample)."""
    T, dt, hs, tp = 3 * 3600.0, 0.5, 2.5, 9.0
    t, eta = _record(T, dt, seed=7)
    r = estimate_sea_state(t, eta)
    w = np.linspace(0.05, 6.0, 20000)  # the band of the record
    S = jonswap(w, hs, tp, 3.3)
    m0, m2 = np.trapezoid(S, w), np.trapezoid(w ** 2 * S, w)
    # sampling (co)variance of the moment estimates of a T-long Gaussian record (each FFT component's
    # a^2 is exponential): cov(m_i, m_j) = 2 pi int w^(i+j) S^2 dw / T
    cov = {n: 2 * math.pi * np.trapezoid(w ** n * S ** 2, w) / T for n in (0, 2, 4)}
    var0, var2, c02 = cov[0] / m0 ** 2, cov[4] / m2 ** 2, cov[2] / (m0 * m2)
    sd_hs = 0.5 * math.sqrt(var0)
    sd_tz = 0.5 * math.sqrt(var0 + var2 - 2 * c02)  # Tz ~ (m0/m2)^(1/2)
    assert r["hs_m"] == pytest.approx(4 * math.sqrt(m0), rel=4 * sd_hs)  # 4 sigma (1.8 % here)
    assert r["hs_rel_std"] == pytest.approx(sd_hs, rel=0.3)  # its own statement, from the Welch spectrum
    # Tz: 4 sigma plus 1 % for the Welch moments (Hann leakage and the 1 Hz cut of m2)
    assert r["tz_s"] == pytest.approx(2 * math.pi * math.sqrt(m0 / m2), rel=4 * sd_tz + 0.01)
    # Welch peak: it can only move to where the true S exceeds S_peak (1 - 3e)/(1 + 3e), e the bins'
    # relative standard error (3 sigma up outside, 3 sigma down at the peak), plus one bin
    f = np.linspace(0.02, 1.0, 100000)
    sf = jonswap(2 * math.pi * f, hs, tp, 3.3)
    e = r["bin_rel_std"]
    region = f[sf >= sf.max() * (1 - 3 * e) / (1 + 3 * e)]
    assert region.min() - r["df_hz"] < 1 / r["tp_s"] < region.max() + r["df_hz"]
    # tighter, measured: 20 seeds of 3 h records scattered Tp by 1.1 % (std), here 4 std
    assert r["tp_s"] == pytest.approx(tp, rel=0.045)
    assert r["nperseg"] == 512 and r["n_segments"] == 83 and r["duration_s"] == pytest.approx(T)  # 256 s


def test_estimate_sea_state_errors():
    t, eta = _record(1200.0, 0.5, seed=1)
    with pytest.raises(WaveRecordError, match="at least 600 s"):
        estimate_sea_state(t[:600], eta[:600])
    bad = eta.copy()
    bad[10] = np.nan
    with pytest.raises(WaveRecordError, match="NaN"):
        estimate_sea_state(t, bad)
    tj = t.copy()
    tj[100:] += 0.2  # a 0.2 s jump: not uniform
    with pytest.raises(WaveRecordError, match="not uniformly sampled"):
        estimate_sea_state(tj, eta)
    tr = t.copy()
    tr[5] = tr[4]
    with pytest.raises(WaveRecordError, match="not strictly increasing"):
        estimate_sea_state(tr, eta)
    with pytest.raises(WaveRecordError, match="samples"):
        estimate_sea_state(t[:10], eta[:10])
    r = estimate_sea_state(t, eta)  # the same record is fine as it is
    assert r["hs_m"] > 0


# ----------------------------------------------------------------------------- trend
def test_time_to_limit_rising_ramp():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 1800.0, 10.0)
    u = 0.5 + 0.4 * t / 3600 + rng.normal(0, 0.01, t.size)  # +0.4 per hour, 0.70 at the end
    r = time_to_limit(t, u)
    # slope standard error = sigma / sqrt(sum (t - tbar)^2) -> about 0.005 per hour here: 4 sigma
    assert r["trend_per_h"] == pytest.approx(0.4, abs=0.02)
    u_end = 0.5 + 0.4 * t[-1] / 3600
    assert r["time_to_limit_s"] == pytest.approx((1 - u_end) / 0.4 * 3600, rel=0.08)  # 0.02/0.4 + u_now error
    assert r["r2"] > 0.95


def test_time_to_limit_falling_flat_above_and_horizon():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 1200.0, 5.0)
    assert time_to_limit(t, 0.8 - 0.3 * t / 3600 + rng.normal(0, 0.01, t.size))["time_to_limit_s"] is None
    flat = time_to_limit(t, np.full(t.size, 0.6))
    assert flat["time_to_limit_s"] is None and flat["trend_per_h"] == 0.0 and flat["r2"] is None
    above = time_to_limit(t, 1.1 + 0.1 * t / 3600)
    assert above["time_to_limit_s"] == 0.0
    slow = time_to_limit(t, 0.3 + 0.05 * t / 3600)  # needs 13 h to reach 1: beyond the 1 h horizon
    assert slow["time_to_limit_s"] is None and slow["trend_per_h"] == pytest.approx(0.05, rel=1e-9)
    assert time_to_limit(t, 0.3 + 0.05 * t / 3600, horizon_s=24 * 3600)["time_to_limit_s"] > 12 * 3600
    few = time_to_limit([0.0, 1.0], [0.5, 0.6])
    assert few["time_to_limit_s"] is None and few["trend_per_h"] is None
    with_gaps = time_to_limit([0, 10, 20, 30], [0.5, None, np.nan, 0.53])
    assert with_gaps["n"] == 2 and with_gaps["trend_per_h"] is None


# ----------------------------------------------------------------------------- polar plot
def test_polar_plot_png(pred, tmp_path):
    out = polar_plot(pred, tmp_path / "polar.png", current_heading_deg=100.0)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])  # IHDR width, height
    assert 500 < w < 2000 and 500 < h < 2000
    assert 20_000 < len(data) < 1_000_000  # a drawn figure, not an empty canvas


# ----------------------------------------------------------------------------- CLI
def test_cli_operability(capsys, tmp_path):
    from vtwin.cli import main

    png = tmp_path / "op.png"
    assert main(["operability", "wtiv", "--hs-m", "2", "--tp-s", "9", "--heading-deg", "100",
                 "--png", str(png), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert png.exists() and d["png"] == str(png)
    blk = next(iter(d["modes"].values()))
    assert blk["current_heading_deg"] == 100.0 and len(blk["polar"]["utilisation"]) == 24
    crit = {"schema": "criteria/1", "modes": {"roll_only": {"description": "roll", "criteria": [
        {"id": "roll_rms", "location": "vessel", "channel": "roll", "statistic": "rms",
         "limit": {"value": 1.0, "unit": "deg", "source": "test"}}]}}}
    f = tmp_path / "crit.yaml"
    f.write_text(yaml.safe_dump(crit))
    assert main(["operability", "wtiv", "--hs-m", "2", "--tp-s", "9", "--criteria", str(f)]) == 0
    text = capsys.readouterr().out
    assert "roll_only" in text and "roll_rms@vessel" in text
    assert main(["operability", "wtiv", "--hs-m", "-1", "--tp-s", "9"]) == 2
    assert "argument --hs-m: -1 is outside (0, 20]" in capsys.readouterr().err
