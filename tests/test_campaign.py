"""Concealed-effect campaigns (vtwin_recording.campaign): recordings, truth files, and that each effect is there.

Every case is generated once in quick mode (60 s wave trials, 5-period decays, 20 Hz) into a
temporary directory and read back; the effect tests compare the recordings with runs of the twin.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
import yaml
from vtwin_recording import topics as T
from vtwin_recording.campaign import (
    EFFECTS,
    PROBE,
    TRUTH_SUFFIX,
    Case,
    CampaignError,
    default_cases,
    generate_campaign,
    generate_case,
    simulate_trial,
    truth_database,
    truth_setup,
)
from vtwin_recording.recording import read_recording
from vtwin.signals.decay import analyse_decay
from vtwin.hydro.model import build_model
from vtwin.dynamics.timedomain import point_kinematics
from vtwin.hydro.vessel import load_vessel, parse_vessel

# slow: campaign generation / fuzzing budgets (tens of s); CI runs them, the fast tier does not
pytestmark = pytest.mark.slow

CASES = default_cases()
ROLL = 3


def _test_trials(cid, all_trials):
    """Trials generated here: all of the control's; of the others the decays, the white noise and the
    highest sea state (every kind; what the effect tests use), to keep the file under 40 s."""
    if cid == "wtiv_control":
        return None
    irr = [t.name for t in all_trials if t.kind == "irregular"]
    return [t.name for t in all_trials if t.kind != "irregular"] + irr[-1:]


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    """get(case id) -> (CaseResult, TruthSetup, {trial name: Trial}); each case is generated once."""
    root = tmp_path_factory.mktemp("concealed")
    cache = {}

    def get(cid):
        if cid not in cache:
            case = CASES[cid]
            setup = truth_setup(case)
            every = case.spec().trials(setup.roll_period_s, quick=True)
            pick = _test_trials(cid, every)
            res = generate_case(case, root, quick=True, setup=setup, trials=pick)
            trials = {t.name: t for t in every if pick is None or t.name in pick}
            cache[cid] = (res, setup, trials, every)
        return cache[cid][:3]

    get.campaign = lambda cid: cache[cid][3]
    return get


def _read(res, name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean recording raises no RecordingWarning
        return read_recording(res.case_dir / name)


def _decay(t, x, mean=None):
    return analyse_decay(t, x, mean=mean)


def _twin_decay(setup, trial):
    res, _, _ = simulate_trial(setup, trial, truth=False)
    return res, _decay(res.t, res.x[:, ROLL], mean=0.0)


# ----------------------------------------------------------------------------- every case
def test_default_cases_cover_the_issue():
    want = {"viscous_roll_damping", "nonlinear_restoring", "trapped_fluid", "gm_error", "sensor_lever_arm",
            "sensor_time_offset", "none"}
    assert {c.effect for c in CASES.values()} == want
    assert want <= set(EFFECTS)
    assert CASES["dual_draft_nonlinear_restoring"].vessel == "dual_draft"


@pytest.mark.slow  # 2-8 s per case: every concealed campaign generated
@pytest.mark.parametrize("cid", list(CASES))
def test_case_recordings_truth_and_description(gen, cid):
    res, setup, trials = gen(cid)
    case = CASES[cid]
    twin_text = load_vessel(case.vessel).text
    kinds = []
    for name, tr in trials.items():
        rec = _read(res, name)
        kinds.append(rec.trial["kind"])
        assert rec.trial["kind"] == tr.kind
        # the description is the twin's vessel file, byte for byte: never the truth's
        assert rec.vessel_yaml == twin_text
        # nothing in /trial names the case, the effect or the truth
        txt = json.dumps(rec.trial).lower()
        for word in (cid.lower(), case.effect, "truth", "nonlinear", "wells"):
            assert word not in txt, word
        topics = set(rec.metadata["topics"])
        want = {T.DESCRIPTION, T.TRIAL, T.CLOCK, T.POSE, T.TWIST} | {T.point_imu(p) for p in setup.twin.points}
        if tr.has_waves:
            want.add(T.wave_probe(PROBE))
            assert set(rec.probes) == {PROBE} and np.allclose(rec.probes[PROBE][1], 0.0)
        assert topics == want
        t = rec.pose[0]
        assert t[0] == 0.0 and t[-1] == pytest.approx(tr.duration_s, abs=1e-6)
        assert np.allclose(np.diff(t), 1 / case.sensor.rate_hz, atol=1e-9)  # one uniform sample rate
        if tr.kind == "decay":
            # released from the stated heel (pose noise 0.01 deg, bias 0.02 deg sigma: 0.1 deg is > 4 sigma)
            assert math.degrees(rec.pose[1][0, ROLL]) == pytest.approx(tr.initial_roll_deg, abs=0.1)
    assert sorted(set(kinds)) == ["decay", "irregular", "white_noise"]
    every = [t.kind for t in gen.campaign(cid)]  # the campaign (quick or full): as both papers test
    assert every.count("decay") >= 2 and every.count("irregular") >= 2 and every.count("white_noise") == 1
    # the truth file: apart from the recordings, holding the concealed parameters
    truth = json.loads(res.truth_path.read_text())
    assert res.truth_path.parent == res.case_dir.parent and res.truth_path.name == case.directory + TRUTH_SUFFIX
    # the directory does not give the effect away
    assert case.effect not in res.case_dir.name and res.case_dir.name == case.directory
    assert not any(p.suffix == ".json" for p in res.case_dir.rglob("*"))
    assert truth["effect"] == case.effect and truth["parameters"] == case.parameters
    assert [t["name"] for t in truth["trials"]] == list(trials)
    tv = parse_vessel(yaml.safe_load(truth["truth_vessel_yaml"]), source="truth")
    p = case.parameters
    if case.effect == "gm_error":
        assert tv.loading.cog[2] == pytest.approx(setup.twin.loading.cog[2] + p["kg_offset_m"], abs=1e-9)
    elif case.effect == "viscous_roll_damping":
        assert tv.damping.quadratic["roll"] == p["roll_quadratic_N_m_s2_rad2"]
        assert "roll" not in setup.twin.damping.quadratic
    elif case.effect == "trapped_fluid":
        assert truth["truth_simulation_options"] == {"wells": "dynamic"}
        assert all(w.opening_area_m2 == pytest.approx(0.05 * 49.0) for w in tv.wells)
        assert all(w.opening_area_m2 is None for w in setup.twin.wells)
    elif case.effect == "nonlinear_restoring":
        assert truth["truth_simulation_options"] == {"nonlinear": True}
        gz = truth["derived"]["gz_curve"]
        assert gz["gz_truth_m"][-1] > 1.5 * gz["gz_linear_twin_m"][-1]  # the top section at 12 deg heel
    elif case.effect == "sensor_lever_arm":
        d = np.asarray(tv.points[p["point"]]) - setup.twin.points[p["point"]]
        assert np.allclose(d, p["offset_m"]) and 1.0 <= np.linalg.norm(d) <= 2.0
    elif case.effect == "sensor_time_offset":
        assert truth["channel_delays_s"] == {f"imu/{p['sensor']}": p["offset_s"]}
    if case.effect in ("nonlinear_restoring", "sensor_time_offset", "none"):
        assert yaml.safe_load(truth["truth_vessel_yaml"]) == yaml.safe_load(twin_text)
    assert set(truth["sensor"]["biases"]["imu"]) == set(setup.twin.points)


def test_readme_states_the_rule(tmp_path):
    out = generate_campaign(tmp_path, cases=[], quick=True)
    assert out == []
    text = (tmp_path / "README.md").read_text()
    assert "must never read" in text and TRUTH_SUFFIX in text


# ----------------------------------------------------------------------------- the effects are present
def test_gm_error_shifts_the_decay_period(gen):
    res, setup, trials = gen("wtiv_gm_error")
    truth = json.loads(res.truth_path.read_text())
    d = truth["derived"]
    expect = d["truth_linear"]["roll_natural_period_s"] / d["twin"]["roll_natural_period_s"]
    for name in ("decay_roll_3deg", "decay_roll_7deg"):
        rec = _read(res, name)
        a = _decay(rec.pose[0], rec.pose[1][:, ROLL])
        _, b = _twin_decay(setup, trials[name])
        n = len(a.peaks) // 2
        se = a.period_std_s / math.sqrt(max(n - 1, 1))  # standard error of the mean period
        assert a.period_s - b.period_s > 10 * se  # far beyond what the noise allows (measured ~ 40 se)
        # the shift is the linear one of GM 19.05 -> 18.55 m (+1.25 %), amplitude-independent: within 0.2 %
        assert a.period_s / b.period_s == pytest.approx(expect, rel=2e-3)
        assert abs(a.damping_ratio - b.damping_ratio) < 2e-3  # the same fraction of critical (measured 5e-4)


def test_viscous_roll_damping_grows_with_amplitude(gen):
    res, setup, trials = gen("wtiv_viscous_roll_damping")
    dz = {}
    for name in ("decay_roll_3deg", "decay_roll_7deg"):
        rec = _read(res, name)
        a = _decay(rec.pose[0], rec.pose[1][:, ROLL])
        _, b = _twin_decay(setup, trials[name])
        dz[name] = a.damping_ratio - b.damping_ratio
        assert a.period_s == pytest.approx(b.period_s, rel=3e-3)  # damping, not restoring (measured 0.1 %)
    # measured 0.0057 and 0.0117: the twin's linear damping misses 1 % of critical at 7 deg ...
    assert dz["decay_roll_7deg"] > 0.008
    # ... and the missing part grows with amplitude (quadratic: ~7/3; linear would give 1)
    assert dz["decay_roll_7deg"] > 1.6 * dz["decay_roll_3deg"] > 0


def test_nonlinear_restoring_shortens_large_heel_decays(gen):
    res, setup, trials = gen("dual_draft_nonlinear_restoring")
    ratio = {}
    for name in ("decay_roll_3deg", "decay_roll_10deg"):
        rec = _read(res, name)
        a = _decay(rec.pose[0], rec.pose[1][:, ROLL])
        _, b = _twin_decay(setup, trials[name])
        ratio[name] = a.period_s / b.period_s
    assert ratio["decay_roll_3deg"] == pytest.approx(1.0, abs=5e-3)  # top section dry: linear (measured 0.04 %)
    assert ratio["decay_roll_10deg"] < 0.95  # top section in the water: stiffer (measured 0.87)


def test_trapped_fluid_changes_period_and_damping(gen):
    res, setup, trials = gen("wtiv_trapped_fluid")
    rec = _read(res, "decay_roll_5deg")
    a = _decay(rec.pose[0], rec.pose[1][:, ROLL])
    _, b = _twin_decay(setup, trials["decay_roll_5deg"])
    # anti-roll-tank-like: shorter period (measured -3.1 %), more damping (measured +19 %)
    assert a.period_s / b.period_s < 0.985
    assert a.damping_ratio / b.damping_ratio > 1.1


def _lag_s(x, y, dt, max_lag=20):
    """Delay of y behind x (s): argmax of the cross-correlation, parabola-refined."""
    x = x - x.mean()
    y = y - y.mean()
    lags = np.arange(-max_lag, max_lag + 1)
    c = np.array([np.dot(x[max(0, -k):len(x) - max(0, k)], y[max(0, k):len(y) - max(0, -k)]) for k in lags])
    i = int(np.argmax(c))
    i = min(max(i, 1), len(c) - 2)
    d = 0.5 * (c[i - 1] - c[i + 1]) / (c[i - 1] - 2 * c[i] + c[i + 1])
    return (lags[i] + d) * dt


def test_sensor_time_offset_lags_one_channel(gen):
    res, setup, _ = gen("wtiv_sensor_time_offset")
    delay = CASES["wtiv_sensor_time_offset"].parameters["offset_s"]
    dt = 1 / CASES["wtiv_sensor_time_offset"].sensor.rate_hz
    for name in ("irregular_hs4.5", "decay_roll_5deg"):
        rec = _read(res, name)
        ref = rec.imu["cog"][2][:, 0]  # roll rate, the same at every point of a rigid hull
        # sample-exact delay (6 samples at 20 Hz): within a tenth of a sample
        assert _lag_s(ref, rec.imu["P5_helideck"][2][:, 0], dt) == pytest.approx(delay, abs=0.1 * dt)
        assert _lag_s(ref, rec.imu["P1_main_crane_rest"][2][:, 0], dt) == pytest.approx(0.0, abs=0.1 * dt)
        assert _lag_s(ref, rec.twist[1][:, 3], dt) == pytest.approx(0.0, abs=0.1 * dt)


def _smooth(r, n=20):
    """1 s moving average (20 samples): white noise / sqrt(20), the roll-period signal kept."""
    k = np.ones(n) / n
    return np.column_stack([np.convolve(r[:, j], k, mode="valid") for j in range(r.shape[1])])


def test_sensor_lever_arm_moves_one_imu(gen):
    res, setup, trials = gen("wtiv_sensor_lever_arm")
    p = CASES["wtiv_sensor_lever_arm"].parameters["point"]
    rec = _read(res, "decay_roll_7deg")
    run, _, _ = simulate_trial(setup, trials["decay_roll_7deg"], truth=False)
    rms = {}
    for label, name, r_body in (("file", p, setup.twin.points[p]), ("true", p, setup.truth.points[p]),
                                ("other", "P1_main_crane_rest", setup.twin.points["P1_main_crane_rest"])):
        k = point_kinematics(setup.twin_model, r_body, run.x, run.v, run.a)
        resid = rec.imu[name][1] - k["specific_force"]
        resid -= resid.mean(axis=0)  # the accelerometer's constant bias
        rms[label] = float(np.max(np.sqrt(np.mean(_smooth(resid) ** 2, axis=0))))  # worst axis
    # at the true position only noise is left (0.01 / sqrt(20) = 0.0022 m/s^2 per axis, measured 0.0023);
    # at the file's position the rigid-body lever shows: 1.2 m to port x roll acceleration in the vertical
    # (measured 0.011, 4.8x); another IMU is at noise level
    assert rms["true"] < 0.0035
    assert rms["other"] < 0.0035
    assert rms["file"] > 3 * rms["true"]


def test_control_matches_the_twin_within_the_noise(gen):
    res, setup, trials = gen("wtiv_control")
    case = CASES["wtiv_control"]
    s = case.sensor
    truth = json.loads(res.truth_path.read_text())
    bias = truth["sensor"]["biases"]
    for name in ("decay_roll_5deg", "irregular_hs4.5", "white_noise_hs2.1"):
        tr = trials[name]
        rec = _read(res, name)
        run, waves, opts = simulate_trial(setup, tr, truth=False)
        sel = run.t >= tr.settle_s - 1e-9
        n = int(sel.sum())
        assert n == rec.pose[0].size
        r = rec.pose[1][:, ROLL] - run.x[sel, ROLL]
        # residual = white noise (std within 12 %: ~6 standard errors of a std from 1201 samples) + the bias
        assert np.std(r) == pytest.approx(s.pose_angle_noise_rad, rel=0.12)
        assert np.mean(r) == pytest.approx(bias["pose_angle_rad"][0], abs=5 * s.pose_angle_noise_rad / math.sqrt(n))
        k = point_kinematics(setup.twin_model, setup.twin.points["P1_main_crane_rest"], run.x[sel], run.v[sel],
                             run.a[sel])
        rf = rec.imu["P1_main_crane_rest"][1] - k["specific_force"]
        assert np.std(rf, axis=0) == pytest.approx([s.accel_noise_m_s2] * 3, rel=0.12)
        if tr.has_waves:
            from vtwin.dynamics.timedomain import wave_ramp

            t = run.t[sel]
            eta = waves.elevation(t) * wave_ramp(t, opts.ramp_s)
            re = rec.probes[PROBE][2] - eta
            assert np.std(re) == pytest.approx(s.probe_noise_m, rel=0.12)
            assert np.std(eta) > 20 * s.probe_noise_m  # the waves are there, not only noise


# ----------------------------------------------------------------------------- determinism and bad input
def test_generation_is_deterministic(tmp_path):
    case = CASES["wtiv_control"]
    pick = ["white_noise_hs2.1"]
    a = generate_case(case, tmp_path / "a", quick=True, trials=pick)
    b = generate_case(case, tmp_path / "b", quick=True, trials=pick)
    c = generate_case(case, tmp_path / "c", quick=True, trials=pick, seed=1)
    files = sorted(p.relative_to(a.case_dir) for p in a.case_dir.rglob("*") if p.is_file())
    assert len(files) == 2  # metadata.yaml + .mcap
    for f in files:
        assert (a.case_dir / f).read_bytes() == (b.case_dir / f).read_bytes(), f
    assert a.truth_path.read_bytes() == b.truth_path.read_bytes()
    mc = [f for f in files if f.suffix == ".mcap"]
    assert all((a.case_dir / f).read_bytes() != (c.case_dir / f).read_bytes() for f in mc)  # another noise seed
    with pytest.raises(CampaignError, match="exists already"):
        generate_case(case, tmp_path / "a", quick=True, trials=pick)
    with pytest.raises(CampaignError, match="unknown trials"):
        generate_case(case, tmp_path / "d", quick=True, trials=["decay_roll_99deg"])


def test_bad_cases_say_what_is_wrong():
    with pytest.raises(CampaignError, match="unknown effect"):
        truth_setup(Case("x", "wtiv", "free_surface_ghosts", "?"))
    with pytest.raises(CampaignError, match="needs parameters"):
        truth_setup(Case("x", "wtiv", "gm_error", "?"))
    with pytest.raises(CampaignError, match="not a channel"):
        truth_setup(Case("x", "wtiv", "sensor_time_offset", "?", {"sensor": "nowhere", "offset_s": 0.1}))
    with pytest.raises(CampaignError, match="not in the vessel file"):
        truth_setup(Case("x", "wtiv", "sensor_lever_arm", "?", {"point": "nowhere", "offset_m": [1, 0, 0]}))


def test_truth_database_reuses_or_moves_the_twins():
    from vtwin.hydro.model import load_database

    twin = load_vessel("wtiv")
    tm = build_model(twin)
    ds = load_database(tm, build=False)
    doc = yaml.safe_load(twin.text)
    # radii of gyration and mooring do not enter the database key: the twin's database itself
    for case in (Case("r", "wtiv", "roll_inertia_error", "?", {"kxx_factor": 1.05}),
                 Case("m", "wtiv", "mooring_stiffness", "?", {"stiffness_factor": 2.0})):
        v = parse_vessel(case.truth_document(doc), source="t", text="t")
        assert truth_database(tm, ds, build_model(v)) is ds
    # KG: the database moved to the new CoG (roll added mass about a point 0.5 m higher changes)
    v = parse_vessel(CASES["wtiv_gm_error"].truth_document(doc), source="t", text="t")
    moved = truth_database(tm, ds, build_model(v))
    assert moved.attrs["rotation_center"][2] == pytest.approx(tm.cog_hydro[2] + 0.5)
    assert not np.allclose(moved.added_mass.values[:, ROLL, ROLL], ds.added_mass.values[:, ROLL, ROLL])
    # a different draft is a different mesh: no shipped database applies, said plainly
    doc2 = yaml.safe_load(twin.text)
    doc2["loading"]["draft_m"] = 6.0
    del doc2["loading"]["displacement_t"]
    with pytest.raises(CampaignError, match="moves more than the CoG"):
        truth_database(tm, ds, build_model(parse_vessel(doc2, source="t", text="t")))
