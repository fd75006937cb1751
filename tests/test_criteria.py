"""Tests of vtwin.ops.criteria: formulas (MSI, W_f, MSDV, MII), the criteria file, evaluation."""

import math
from dataclasses import replace

import numpy as np
import pytest
import yaml
from scipy import signal

from vtwin.ops import criteria as cr
from vtwin.ops.criteria import ChannelStatistics, CriteriaError, load_criteria, parse_criteria
from vtwin.base.errors import VtwinError
from vtwin.hydro.vessel import load_vessel

G = cr.STANDARD_GRAVITY


# ----------------------------------------------------------------------------- ISO 2631-1 weightings
# ISO 2631-1:1997 Table 3, principal weighting W_k (vertical, seated), factors x 1000:
# 1 Hz 482, 1.25 Hz 484, 1.6 Hz 494, 2 Hz 531, 2.5 Hz 631, 3.15 Hz 804, 4 Hz 967, 5 Hz 1039,
# 6.3 Hz 1054, 8 Hz 1036, 10 Hz 988, 12.5 Hz 902, 16 Hz 768, 20 Hz 636.  Annex A parameters of
# W_k: f1 0.4, f2 100, f3 = f4 12.5 (Q4 0.63), f5 2.37 (Q5 0.91), f6 3.35 (Q6 0.91).
WK_TABLE3 = [(1.0, 0.482), (1.25, 0.484), (1.6, 0.494), (2.0, 0.531), (2.5, 0.631), (3.15, 0.804),
             (4.0, 0.967), (5.0, 1.039), (6.3, 1.054), (8.0, 1.036), (10.0, 0.988), (12.5, 0.902),
             (16.0, 0.768), (20.0, 0.636)]
WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91)


def test_annex_a_transfer_functions_reproduce_iso_table_wk():
    # the same Annex A code computes W_f: W_k's published table checks the band-limiting,
    # a-v transition and upward-step forms (the step is (f5/f6)^2 at low frequency, 1 at high)
    for f, factor in WK_TABLE3:
        # the table gives 3 decimals at the nominal band frequencies (16 Hz: 0.7687 tabulated
        # as 0.768, so not always rounded to nearest): 1e-3
        assert abs(cr._iso2631_weighting(f, **WK)) == pytest.approx(factor, abs=1e-3), f


def test_wf_gain_near_one_in_the_sensitive_band_and_asymptotes():
    f = np.array([0.16, 0.18, 0.2])
    # ISO 2631-1 W_f has K = 1 and a plateau about 0.125-0.25 Hz; 2 % covers the ripple of the shape
    np.testing.assert_allclose(np.abs(cr.iso2631_wf(f)), 1.0, atol=0.02)
    grid = np.linspace(0.05, 0.6, 5501)
    peak = grid[np.argmax(np.abs(cr.iso2631_wf(grid)))]
    assert 0.15 < peak < 0.19
    # f -> 0: |W| -> (f/f1)^2 (f5/f6)^2 (high pass times the step's low-frequency gain)
    f_lo = 1e-4
    assert abs(cr.iso2631_wf(f_lo)) == pytest.approx((f_lo / 0.08) ** 2 * (0.0625 / 0.1) ** 2, rel=1e-2)
    # f -> inf: |W| -> (f2 f4)^2 / f^4 (two second-order low passes, f3 infinite: no zero)
    f_hi = 200.0
    assert abs(cr.iso2631_wf(f_hi)) == pytest.approx((0.63 * 0.25) ** 2 / f_hi**4, rel=1e-2)
    assert cr.iso2631_wf(0.0) == 0
    # with a finite f3 = f4 (the brief's guess) the gain at 0.16 Hz would be 1.19, not ~1
    w_alt = abs(cr._iso2631_weighting(0.16, **{**cr._WF, "f3": 0.25}))
    assert w_alt > 1.15 and abs(cr.iso2631_wf(0.16)) < 1.02


def test_wf_digital_filter_matches_the_analog_weighting():
    fs = 20.0
    sos = cr.iso2631_wf_sos(fs)
    t = np.arange(0.0, 3000.0, 1 / fs)
    for f0 in (0.1, 0.2, 0.5):
        y = signal.sosfilt(sos, np.sin(2 * np.pi * f0 * t))
        steady = y[t > 1500.0]                       # transients of the 0.06 Hz poles died out
        amp = np.sqrt(2.0) * steady.std()
        # the bilinear transform maps f to the analog frequency (fs/pi) tan(pi f/fs): exact there
        # (0.1 %: the std of a finite record of whole and part cycles) ...
        f_analog = fs / np.pi * np.tan(np.pi * f0 / fs)
        assert amp == pytest.approx(abs(cr.iso2631_wf(f_analog)), rel=1e-3), f0
        # ... and within 0.7 % of W_f(f0) (0.2 % frequency warp on the f^-3 slope at 0.5 Hz)
        assert amp == pytest.approx(abs(cr.iso2631_wf(f0)), rel=7e-3), f0
    with pytest.raises(ValueError, match="fs_hz"):
        cr.iso2631_wf_sos(1.0)


def test_wf_weighted_rms_of_a_spectrum():
    w = np.linspace(0.05, 6.0, 6000)
    w0, sw, m0 = 1.0, 0.02, 0.04                       # narrow spectrum at 0.159 Hz, rms 0.2 m/s^2
    s = m0 / (np.sqrt(2 * np.pi) * sw) * np.exp(-((w - w0) ** 2) / (2 * sw**2))
    expected = np.sqrt(m0) * abs(cr.iso2631_wf(w0 / (2 * np.pi)))
    # the gain varies by < 0.5 % across the +-3 sw band
    assert cr.iso2631_wf_weighted_rms(w, s) == pytest.approx(expected, rel=5e-3)


def test_msdv_and_iso_msi():
    # ISO 2631-1 Annex D: MSDV_z = (int a_w^2 dt)^1/2 = a_w,rms sqrt(T); MSI = K_m MSDV, K_m = 1/3
    assert cr.msdv(0.5, 7200.0) == pytest.approx(0.5 * math.sqrt(7200.0), rel=1e-12)
    assert cr.msi_iso2631(0.5, 7200.0) == pytest.approx(0.5 * math.sqrt(7200.0) / 3.0, rel=1e-12)
    # MSDV = 30 m/s^1.5 -> 10 % (the weighted rms that gives 10 % in 2 h is 0.354 m/s^2)
    assert cr.msi_iso2631(30.0 / math.sqrt(7200.0), 7200.0) == pytest.approx(10.0, rel=1e-12)
    assert cr.msi_iso2631(0.5, 7200.0, k_m=0.5) == pytest.approx(0.5 * 0.5 * math.sqrt(7200.0))
    assert cr.msi_iso2631(10.0, 7200.0) == 100.0                # capped
    # a W_f-weighted record of a 0.2 Hz sinusoid: MSDV from the time integral equals rms sqrt(T)
    fs = 10.0
    t = np.arange(0.0, 3600.0, 1 / fs)
    aw = signal.sosfilt(cr.iso2631_wf_sos(fs), 1.0 * np.sin(2 * np.pi * 0.2 * t))
    dose = math.sqrt(np.trapezoid(aw**2, t))
    assert dose == pytest.approx(cr.msdv(np.sqrt(np.mean(aw**2)), t[-1]), rel=1e-3)  # trapezoid vs mean


# ----------------------------------------------------------------------------- O'Hanlon & McCauley
def _rms_for_ohanlon_2h(z, omega):
    """RMS acceleration whose mean |a| sits z standard deviations from the 2-h fit's mu."""
    mu = -0.819 + 2.32 * np.log10(omega) ** 2
    mean_abs = G * 10 ** (mu + 0.4 * z)
    return mean_abs, mean_abs / math.sqrt(2 / math.pi)


def test_ohanlon_2h_fit_is_50_percent_at_its_mu():
    # O'Hanlon & McCauley (1974) via Lloyd (1989): MSI(2 h) = 50 % where log10(|a|/g) = mu(omega)
    for omega in (0.5, 1.0, 2.0):
        mean_abs, _ = _rms_for_ohanlon_2h(0.0, omega)
        assert cr.msi_ohanlon_2h(mean_abs, omega) == pytest.approx(50.0, abs=1e-9)
        mean_abs, _ = _rms_for_ohanlon_2h(1.0, omega)            # one sigma (0.4 in log10) above
        assert cr.msi_ohanlon_2h(mean_abs, omega) == pytest.approx(84.134, abs=1e-3)
    # most provocative frequency 1 rad/s: 50 % at mean |a| = 10^-0.819 g = 0.152 g
    assert cr.msi_ohanlon_2h(10**-0.819 * G, 1.0) == pytest.approx(50.0, abs=1e-9)


def test_mccauley_exposure_fit_agrees_with_the_2h_fit_at_two_hours():
    # Two separate fits (1974: 2-h incidence; 1976: more subjects, exposure term).  At t = 2 h
    # the 1976 model must reproduce the 1974 curve: measured differences are <= 2.3 points at
    # 0.7-1.4 rad/s and <= 4.2 points at 0.5-2 rad/s (the 1976 fit is slightly more curved in
    # log f: 2.73 vs 2.32).  A wrong constant (or rms used instead of mean |a|: 0.1 in log10)
    # shifts the curves by 10 points or more.
    for omega, tol in [(0.7, 2.5), (1.0, 2.5), (1.4, 2.5), (0.5, 4.5), (2.0, 4.5)]:
        for z in (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0):
            mean_abs, rms = _rms_for_ohanlon_2h(z, omega)
            a = cr.msi_ohanlon_2h(mean_abs, omega)
            b = cr.msi_ohanlon_mccauley(rms, 2 * np.pi / omega, 7200.0)
            assert abs(a - b) < tol, (omega, z, a, b)


def test_mccauley_most_provocative_frequency_is_0159_hz():
    # d z_a / d log10 f = 0 at log10 f = -9.277 / (2 * 5.809): f = 0.1590 Hz = 0.999 rad/s, the
    # minimum of the 2-h fit's mu(omega) at 1 rad/s: an independent check of 9.277 and 5.809
    f = np.linspace(0.08, 0.7, 6201)
    msi = cr.msi_ohanlon_mccauley(1.0, 1.0 / f, 3600.0)
    assert f[np.argmax(msi)] == pytest.approx(0.1590, abs=2e-4)      # grid step 1e-4 Hz


def test_mccauley_monotonic_bounded_and_long_exposure_limit():
    tz = 1 / 0.159
    acc = np.linspace(0.05, 5.0, 200)
    msi = cr.msi_ohanlon_mccauley(acc, tz, 7200.0)
    assert np.all(np.diff(msi) > 0) and np.all((msi > 0) & (msi < 100))
    t = np.linspace(60.0, 6 * 3600.0, 200)
    msi_t = cr.msi_ohanlon_mccauley(1.0, tz, t)
    assert np.all(np.diff(msi_t) > 0)
    # t -> infinity: MSI -> 100 Phi(z_a); z_a = 0 at mean |a| = 10^((1.851 + 9.277 lf + 5.809 lf^2)/2.128) g
    lf = math.log10(1 / tz)
    mean_abs_g = 10 ** ((1.851 + 9.277 * lf + 5.809 * lf**2) / 2.128)
    rms = mean_abs_g * G / math.sqrt(2 / math.pi)
    assert cr.msi_ohanlon_mccauley(rms, tz, 1e12) == pytest.approx(50.0, abs=1e-6)
    # the 2-h value at the same acceleration is Phi(z_t) = Phi(1.989 log10(120) - 2.904) of it
    assert cr.msi_ohanlon_mccauley(rms, tz, 7200.0) == pytest.approx(
        50.0 * float(cr._phi(1.989 * math.log10(120.0) - 2.904)), rel=1e-9)
    assert cr.msi_ohanlon_mccauley(0.0, tz, 7200.0) == 0.0
    assert cr.msi_ohanlon_mccauley(1.0, tz, 0.0) == 0.0
    assert math.isnan(cr.msi_ohanlon_mccauley(1.0, math.nan, 7200.0))
    assert math.isnan(cr.msi_ohanlon_mccauley(1.0, -5.0, 7200.0))


# ----------------------------------------------------------------------------- MII (Graham 1990)
def test_mii_rate_against_counted_crossings_of_a_gaussian_record():
    rng = np.random.default_rng(4154)
    dt, n = 0.25, 2**19                                       # 36 h of 4 Hz samples
    freqs = np.fft.rfftfreq(n, dt) * 2 * np.pi
    w0, sw = 0.8, 0.12
    s = np.exp(-((freqs - w0) ** 2) / (2 * sw**2))
    amp = np.sqrt(2 * s * (freqs[1] - freqs[0]))
    x = np.fft.irfft(amp * np.exp(2j * np.pi * rng.random(freqs.size)) * n / 2, n)
    ratio = 0.25
    x *= 0.6 * ratio * G / x.std()                            # sigma = 0.6 (l/h) g: ~0.25 of cycles tip
    m0 = np.trapezoid(s, freqs)
    m2 = np.trapezoid(freqs**2 * s, freqs)
    tz = 2 * np.pi * math.sqrt(m0 / m2)
    level = ratio * G
    counted = np.count_nonzero((x[:-1] < level) & (x[1:] >= level)) / (n * dt / 60.0)
    predicted = cr.mii_rate_per_min(x.std(), tz, ratio)
    # ~4200 crossings; over 8 seeds the counted/predicted ratio scattered by 1.5 % with a -0.6 %
    # bias (4 Hz sampling misses some crossings): 3 %
    assert counted == pytest.approx(predicted, rel=0.03)
    assert predicted == pytest.approx(60 / tz * math.exp(-1 / (2 * 0.36)), rel=1e-3)  # x.std() rounding


def test_mii_rate_options():
    r, tz = 0.25, 8.0
    assert cr.mii_rate_per_min(r * G, tz, r) == pytest.approx(60 / tz * math.exp(-0.5), rel=1e-12)
    assert cr.mii_rate_per_min(r * G, tz, r, sides=2) == pytest.approx(2 * 60 / tz * math.exp(-0.5))
    # include vertical: variance sigma^2 + (l/h)^2 sigma_z^2
    sig = math.sqrt(0.5**2 + (r * 1.2) ** 2)
    assert cr.mii_rate_per_min(0.5, tz, r, 1.2) == pytest.approx(60 / tz * math.exp(-(r * G) ** 2 / (2 * sig**2)))
    assert cr.mii_rate_per_min(0.0, tz, r) == 0.0
    assert math.isnan(cr.mii_rate_per_min(1.0, math.nan, r))
    rates = cr.mii_rate_per_min(np.array([0.3, 0.6, 1.2]), tz, r)
    assert np.all(np.diff(rates) > 0)
    with pytest.raises(ValueError, match="sides"):
        cr.mii_rate_per_min(1.0, tz, r, sides=3)


# ----------------------------------------------------------------------------- the criteria file
def test_default_file_loads_in_si():
    cs = load_criteria()
    assert cs.path.endswith("default.yaml")
    ids = set(cs.modes)
    for mode in ("nordforsk_light_manual_work", "nordforsk_heavy_manual_work", "nordforsk_intellectual_work",
                 "nordforsk_transit_passengers", "nordforsk_cruise_liner", "ocean_transit", "coastal_transit",
                 "dp_installation", "dp_jack_down", "helideck", "deck_work_mii", "passenger_msi", "crane_rest"):
        assert mode in ids
    light = {c.id: c for c in cs.modes["nordforsk_light_manual_work"].criteria}
    assert light["vertical_acc_rms"].limit == pytest.approx(0.20 * 9.80665, rel=1e-12)
    assert light["vertical_acc_rms"].limit_display == pytest.approx(0.20)
    assert light["vertical_acc_rms"].si_unit == "m/s^2"
    assert light["roll_rms"].limit == pytest.approx(math.radians(6.0), rel=1e-12)
    assert light["roll_rms"].si_unit == "rad"
    msi = {c.id: c for c in cs.modes["passenger_msi"].criteria}
    assert msi["msi_ohanlon"].parameters["exposure_s"] == 7200.0
    assert msi["msi_iso"].parameters["k_m"] == pytest.approx(1 / 3, rel=1e-9)
    assert msi["msi_iso"].si_unit == "percent"
    heli = {c.id: c for c in cs.modes["helideck"].criteria}
    assert heli["heave_rate_significant"].limit == 1.3 and heli["heave_rate_significant"].channel == "vel_z"
    for c in cs.criteria():
        assert c.source and c.limit > 0 and 0 < c.warn_fraction <= 1
    assert load_criteria("default").criteria() == cs.criteria()     # built-in name resolves


def _doc():
    return {
        "schema": "criteria/1",
        "modes": {
            "test_mode": {
                "description": "test",
                "criteria": [
                    {"id": "acc", "location": "*", "channel": "acc_z", "statistic": "rms",
                     "limit": {"value": 1.0, "unit": "m/s2", "source": "test"}},
                    {"id": "roll", "location": "vessel", "channel": "roll", "statistic": "max_abs",
                     "limit": {"value": 2.0, "unit": "deg", "source": "test"}},
                ],
            }
        },
    }


def _fails(doc, path_fragment, message_fragment):
    with pytest.raises(CriteriaError) as info:
        parse_criteria(doc, source="t.yaml")
    text = str(info.value)
    assert "\n" not in text
    assert path_fragment in text and message_fragment in text, text
    assert isinstance(info.value, VtwinError)
    return text


def test_loader_errors_name_the_key_path():
    d = _doc()
    d["modes"]["test_mode"]["criteria"][0]["limit"]["unit"] = "ft"
    _fails(d, "modes.test_mode.criteria[0].limit.unit", "unknown unit 'ft'")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][1]["limit"]["unit"] = "g"          # g for an angle
    _fails(d, "modes.test_mode.criteria[1].limit.unit", "deg, rad")
    d = _doc()
    del d["modes"]["test_mode"]["criteria"][0]["limit"]["source"]
    _fails(d, "modes.test_mode.criteria[0].limit.source", "is required")
    d = _doc()
    del d["modes"]["test_mode"]["criteria"][1]["limit"]
    _fails(d, "modes.test_mode.criteria[1].limit", "is required")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][1]["id"] = "acc"
    _fails(d, "modes.test_mode.criteria[1].id", "duplicate criterion id 'acc'")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][0]["colour"] = "red"
    _fails(d, "modes.test_mode.criteria[0].colour", "unknown key")
    d = _doc()
    d["schema"] = "criteria/2"
    _fails(d, "schema", "must be 'criteria/1'")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][0]["statistic"] = "msi_ohanlon"
    d["modes"]["test_mode"]["criteria"][0]["limit"]["unit"] = "percent"
    _fails(d, "modes.test_mode.criteria[0].parameters.exposure", "is required")
    d["modes"]["test_mode"]["criteria"][0]["parameters"] = {"exposure": {"value": 2, "unit": "h"}}
    _fails(d, "modes.test_mode.criteria[0].parameters.exposure.source", "is required")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][1]["channel"] = "acc_z"            # not a vessel channel
    _fails(d, "modes.test_mode.criteria[1].channel", "for location 'vessel'")
    d = _doc()
    d["modes"]["test_mode"]["criteria"][0]["limit"]["value"] = -1.0
    _fails(d, "modes.test_mode.criteria[0].limit.value", "> 0")
    d = _doc()
    d["modes"]["Bad-Mode"] = d["modes"].pop("test_mode")
    _fails(d, "modes.Bad-Mode", "snake_case")


def test_loader_rejects_duplicate_mode_ids_in_the_file(tmp_path):
    text = yaml.safe_dump(_doc(), sort_keys=False)
    mode_block = text[text.index("  test_mode:"):]
    p = tmp_path / "dup.yaml"
    p.write_text(text + mode_block)                        # the same mode id twice
    with pytest.raises(CriteriaError, match=r"modes\.test_mode: duplicate key"):
        load_criteria(p)
    p.write_text("schema: criteria/1\nmodes: [unclosed\n")
    with pytest.raises(CriteriaError, match="not valid YAML"):
        load_criteria(p)
    with pytest.raises(CriteriaError, match="no such file"):
        load_criteria(tmp_path / "missing.yaml")
    with pytest.raises(CriteriaError, match="not a built-in criteria set"):
        load_criteria("no_such_set")
    good = tmp_path / "good.yaml"
    good.write_text(text)
    assert [c.id for c in load_criteria(good).criteria()] == ["acc", "roll"]


# ----------------------------------------------------------------------------- glob expansion
def test_for_vessel_expands_globs_against_the_wtiv_points():
    v = load_vessel("wtiv")
    ex, notes = load_criteria().for_vessel(v)
    assert notes == []
    locs = lambda mode, cid: [c.location for c in ex.modes[mode].criteria if c.id == cid]  # noqa: E731
    assert locs("crane_rest", "vertical_acc_significant") == ["P1_main_crane_rest", "P2_aux_crane_rest"]
    assert locs("dp_jack_down", "spudcan_heave_significant") == ["P3_fwd_jacking_guide", "P4_aft_jacking_guide"]
    assert locs("helideck", "heave_rate_significant") == ["P5_helideck"]
    assert locs("helideck", "roll_max") == ["vessel"]
    assert locs("nordforsk_light_manual_work", "vertical_acc_rms") == list(v.points)   # "*": every point, in order
    assert not any(c.is_pattern for c in ex.criteria())
    # a vessel without those points: the pattern criteria are dropped and said so
    ex2, notes2 = load_criteria().for_vessel(["cog", "bridge"])
    assert ex2.modes["crane_rest"].criteria == ()
    assert any("crane_rest: no criterion applies" in n for n in notes2)
    assert any("'*helideck*' matches no point" in n for n in notes2)


def test_for_vessel_literal_point_names():
    d = _doc()
    d["modes"]["test_mode"]["criteria"][0]["location"] = "bow"
    cs = parse_criteria(d, source="t")
    ex, notes = cs.for_vessel({"bow": None, "stern": None})
    assert [c.location for c in ex.criteria()] == ["bow", "vessel"] and notes == []
    ex, notes = cs.for_vessel(["stern"])
    assert [c.location for c in ex.criteria()] == ["vessel"]
    assert notes == ["test_mode/acc: the vessel has no point 'bow'; criterion dropped"]


# ----------------------------------------------------------------------------- evaluation
def _stats(rms, *, tz=8.0, max_abs=None, weighted=None):
    return ChannelStatistics(rms=rms, mean=0.0, max_abs=3 * rms if max_abs is None else max_abs, tz_s=tz,
                             n=100, duration_s=1200.0, weighted_rms=weighted)


def test_channel_statistics_significant_defaults_to_two_rms():
    assert _stats(0.3).significant == pytest.approx(0.6)
    assert ChannelStatistics(0.3, 0.0, 1.0, 8.0, 10, 60.0, significant=0.5).significant == 0.5


def test_evaluate_levels_at_the_boundaries():
    cs, _ = parse_criteria(_doc(), source="t").for_vessel(["p"])
    acc = cs.modes["test_mode"].criteria[0]               # rms acc_z at p < 1.0 m/s^2, warn at 0.8
    for rms, level in [(0.5, "OK"), (0.7999, "OK"), (0.8, "WARN"), (0.9999, "WARN"), (1.0, "ERROR"), (2.0, "ERROR")]:
        res = cr.evaluate_criterion(acc, lambda loc, ch, r=rms: _stats(r))
        assert res.level == level, (rms, res)
        assert res.value == rms and res.utilisation == pytest.approx(rms) and res.location == "p"
    res = cr.evaluate_criterion(acc, lambda loc, ch: None)
    assert res.level == "NO_DATA" and res.value is None and res.utilisation is None and "no data" in res.detail
    res = cr.evaluate_criterion(acc, lambda loc, ch: _stats(math.nan))
    assert res.level == "NO_DATA"
    roll = cs.modes["test_mode"].criteria[1]              # max |roll| < 2 deg
    res = cr.evaluate_criterion(roll, lambda loc, ch: _stats(0.01, max_abs=math.radians(1.7)))
    assert res.level == "WARN" and res.utilisation == pytest.approx(0.85)
    assert "1.7 deg" in res.detail and "limit 2 deg" in res.detail
    # an unexpanded pattern is reported, not looked up
    raw = parse_criteria(_doc(), source="t").modes["test_mode"].criteria[0]
    res = cr.evaluate_criterion(raw, lambda loc, ch: pytest.fail("looked up a pattern"))
    assert res.level == "NO_DATA" and "for_vessel" in res.detail


def test_evaluate_derived_statistics_and_missing_inputs():
    ex, _ = load_criteria().for_vessel(load_vessel("wtiv"))
    by = {(c.mode, c.id, c.location): c for c in ex.criteria()}
    ohanlon = by[("passenger_msi", "msi_ohanlon", "cog")]
    iso = by[("passenger_msi", "msi_iso", "cog")]
    mii = by[("deck_work_mii", "mii_lateral", "cog")]
    s = _stats(0.5, tz=6.0, weighted=0.3)
    r = cr.evaluate_criterion(ohanlon, lambda loc, ch: s)
    assert r.value == pytest.approx(cr.msi_ohanlon_mccauley(0.5, 6.0, 7200.0)) and r.limit == 10.0
    r = cr.evaluate_criterion(iso, lambda loc, ch: s)
    assert r.value == pytest.approx(0.3 * math.sqrt(7200.0) / 3.0)
    assert r.level == "WARN" and r.utilisation == pytest.approx(0.3 * math.sqrt(7200) / 3 / 10)   # 8.5 %
    r = cr.evaluate_criterion(mii, lambda loc, ch: s)
    assert r.value == pytest.approx(cr.mii_rate_per_min(0.5, 6.0, 0.25))
    assert cr.evaluate_criterion(iso, lambda loc, ch: _stats(0.5)).level == "NO_DATA"          # no weighted rms
    assert cr.evaluate_criterion(ohanlon, lambda loc, ch: _stats(0.5, tz=math.nan)).level == "NO_DATA"
    with_vert = replace(mii, parameters={"tipping_ratio": 0.25, "include_vertical": True})
    assert with_vert.channels() == (("cog", "acc_y"), ("cog", "acc_z"))
    lookup = {("cog", "acc_y"): _stats(1.0), ("cog", "acc_z"): _stats(2.0)}
    r = cr.evaluate_criterion(with_vert, lambda loc, ch: lookup.get((loc, ch)))
    assert r.value == pytest.approx(cr.mii_rate_per_min(1.0, 8.0, 0.25, 2.0))
    r = cr.evaluate_criterion(with_vert, lambda loc, ch: lookup.get((loc, ch)) if ch == "acc_y" else None)
    assert r.level == "NO_DATA" and "acc_z" in r.detail


def test_evaluate_whole_default_set_looks_each_channel_up_once():
    ex, _ = load_criteria().for_vessel(load_vessel("wtiv"))
    calls = []

    def lookup(loc, ch):
        calls.append((loc, ch))
        if ch == "air_gap":                               # calm: 3.8 m freeboard, 1e-4 m motion
            return replace(_stats(1e-4, tz=7.0), mean=3.8)
        return _stats(1e-4, tz=7.0, weighted=1e-4)        # calm: every criterion OK

    results = cr.evaluate(ex, lookup)
    # 125 before issue 6, + 2 leg impact (vessel) + 2 deck wetness x 4 deck-edge watch points + 2 crane lifting
    # x 2 crane points
    assert len(results) == len(ex.criteria()) == 139
    assert {r.level for r in results} == {"OK"}
    assert len(calls) == len(set(calls))
    # 5 m/s^2, 5 rad, 5 m, 5 m/s exceed every limit; 5e9 N every impact limit; an air gap of mean 0
    # is immersed with probability 1
    rough = cr.evaluate(ex, lambda loc, ch: _stats(5e9 if ch.startswith("impact") else 5.0, tz=7.0, weighted=5.0))
    assert {r.level for r in rough} == {"ERROR"}
    assert all(r.level in cr.LEVELS for r in rough)
