"""vtwin diagnose: the building blocks (effects, vessel-file blocks, input checks) and the proof on
concealed-effect campaigns (vtwin_recording.campaign): for each case the right effect is ranked first, its
parameters are recovered, the fit improves on held-out trials, and the control finds nothing.

The campaigns are generated here from the case definitions (wave trials shortened to 900 s to keep the
run short; decays as the full campaign).  The diagnosis is given the recording directories and the
twin's name only; the truth files are read by the test, never by the tool.
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from vtwin.diagnosis.effects import EFFECT_IDS, EffectError, apply_effect
from vtwin.base.errors import VesselFileError
from vtwin.diagnosis.locate import TrialData
from vtwin.hydro.vessel import load_vessel, parse_vessel


def _doc(name="wtiv"):
    return yaml.safe_load(load_vessel(name).text)


# ----------------------------------------------------------------------------- building blocks
def test_every_effect_recipe_changes_what_it_says():
    d = _doc()
    kg = d["loading"]["cog_m"][2]
    assert apply_effect(d, "gm_error", {"kg_offset_m": 0.5})["loading"]["cog_m"][2] == pytest.approx(kg + 0.5)
    out = apply_effect(d, "viscous_roll_damping", {"roll_quadratic_N_m_s2_rad2": 1e9})
    assert out["damping"]["roll_quadratic_N_m_s2_rad2"] == pytest.approx(
        (d.get("damping") or {}).get("roll_quadratic_N_m_s2_rad2", 0.0) + 1e9)
    w = apply_effect(d, "trapped_fluid", {"opening_fraction_of_well_area": 0.1})
    assert w["simulation"]["wells"] == "dynamic"
    assert all("opening_area_m2" in x for x in w["wells"] if x.get("open_bottom"))
    assert apply_effect(d, "nonlinear_restoring", {})["simulation"]["nonlinear"] is True
    t = apply_effect(d, "sensor_time_offset", {"sensor": "P5_helideck", "offset_s": 0.3})
    assert t["sensors"]["time_offsets_s"]["P5_helideck"] == pytest.approx(0.3)
    p = apply_effect(d, "sensor_lever_arm", {"point": "P3_fwd_jacking_guide", "offset_m": [1, 0, 0]})
    assert p["points"]["P3_fwd_jacking_guide"][0] == pytest.approx(d["points"]["P3_fwd_jacking_guide"][0] + 1)
    assert apply_effect(d, "none", {}) == d
    assert d["loading"]["cog_m"][2] == kg  # the input document is never changed
    for bad, params, match in (("gm_error", {}, "needs parameters"), ("bogus", {}, "unknown effect"),
                               ("sensor_lever_arm", {"point": "nowhere", "offset_m": [0, 0, 0]}, "not in the vessel"),
                               ("trapped_fluid", {"opening_fraction_of_well_area": 2.0}, "must be in")):
        with pytest.raises(EffectError, match=match):
            apply_effect(d, bad, params)
    assert set(EFFECT_IDS) >= {"viscous_roll_damping", "nonlinear_restoring", "trapped_fluid", "gm_error",
                               "roll_inertia_error", "mooring_stiffness", "sensor_lever_arm", "sensor_time_offset",
                               "none"}


def test_vessel_file_simulation_and_sensor_blocks_parse_and_reject_bad_values():
    d = _doc()
    d["simulation"] = {"nonlinear": True, "wells": "dynamic"}
    d["sensors"] = {"time_offsets_s": {"P5_helideck": 0.3, "pose": -0.1}}
    v = parse_vessel(d)
    assert v.simulation == {"nonlinear": True, "wells": "dynamic"}
    assert v.sensor_time_offsets == {"P5_helideck": 0.3, "pose": -0.1}
    for block, val, match in (("simulation", {"wells": "sloshing"}, "static' or 'dynamic"),
                              ("simulation", {"nonlinear": "yes"}, "true or false"),
                              ("sensors", {"time_offsets_s": {"P9": 0.1}}, "not a point"),
                              ("sensors", {"time_offsets_s": {"pose": 100}}, "sensors.time_offsets_s.pose")):
        dd = _doc()
        dd[block] = val
        with pytest.raises(VesselFileError, match=match):
            parse_vessel(dd)


def test_twin_channel_honours_a_sensor_time_offset():
    from vtwin.diagnosis.locate import replay_twin
    from vtwin.hydro.model import build_model, load_database

    d = _doc()
    base = build_model(parse_vessel(d))
    ds = load_database(base, build=False)
    late = build_model(parse_vessel(apply_effect(d, "sensor_time_offset", {"sensor": "P5_helideck", "offset_s": 0.5})))
    t = np.arange(0.0, 60.0, 0.05)
    tr = TrialData("decay", t, None, {}, {}, None, math.radians(3.0), {"dof": "roll"}, "d")
    r0, r1 = replay_twin(base, ds, tr), replay_twin(late, ds, tr)
    a, b = r0.channel("P5_helideck/gyro_x", t), r1.channel("P5_helideck/gyro_x", t)
    # the late sensor shows at t what happened at t - 0.5 s (10 samples at 20 Hz): exact, same run
    np.testing.assert_allclose(b[10:], a[:-10], atol=1e-12)
    np.testing.assert_allclose(r1.channel("cog/gyro_x", t), r0.channel("cog/gyro_x", t), atol=0)


def test_prepare_trials_repairs_what_it_can_and_says_what_is_missing():
    from vtwin.diagnosis.diagnose_report import prepare_trials

    t = np.arange(0.0, 100.0, 0.05)
    pose = np.zeros((t.size, 6))
    pose[:, 3] = 0.05 * np.cos(0.44 * t)
    tj = t.copy()
    tj[1000:] += 30.0  # a clock jump of 30 s
    jumped = TrialData("decay", tj, pose, {}, {}, None, None, {"dof": "roll"}, "jumped")
    back = TrialData("decay", np.concatenate([t[:500], t[499:]]), np.vstack([pose[:500], pose[499:]]), {}, {}, None,
                     None, {"dof": "roll"}, "repeated")
    nowave = TrialData("irregular", t, pose, {}, {}, None, None, {"hs_m": 2.0}, "no_probe")
    blind = TrialData("decay", t, None, {}, {}, None, None, {"dof": "roll"}, "blind")
    out, notes, weak = prepare_trials([jumped, back, nowave, blind])
    names = [o.name for o in out]
    assert names == ["jumped", "repeated"]
    j = out[0]
    assert j.t_s.size == 1000 and np.all(np.diff(j.t_s) > 0)  # the longest unbroken part (the first 50 s)
    assert any("clock jumps" in n and "jumped" in n for n in notes)
    assert out[1].t_s.size == t.size and any("repeated stamps" in n for n in notes)
    assert any("no_probe" in n and "cannot be driven" in n for n in notes)
    assert any("blind" in n and "nothing to compare" in n for n in notes)
    assert any("no_probe" in w for w in weak)


def test_model_scale_trial_is_froude_scaled_to_full_scale():
    from vtwin.diagnosis.diagnose_report import prepare_trials

    lam = 35.0
    t = np.arange(0.0, 400.0, 0.05)
    pose = np.zeros((t.size, 6))
    pose[:, 1] = 0.7 * np.sin(0.5 * t)
    pose[:, 3] = 0.05 * np.sin(0.44 * t)
    f = np.column_stack([0.1 * np.cos(0.5 * t), np.zeros_like(t), 9.81 + 0 * t])
    w = np.column_stack([0.022 * np.cos(0.44 * t), 0 * t, 0 * t])
    eta = 1.2 * np.cos(0.6 * t)
    full = TrialData("irregular", t, pose, {"P1": (t, f, w)}, {"wp": (t, np.array([10.0, 0.0]), eta)}, 1.5,
                     None, {"hs_m": 3.0}, "wave")
    ts = math.sqrt(lam)
    mpose = pose.copy()
    mpose[:, :3] /= lam
    model = TrialData("irregular", t / ts, mpose, {"P1": (t / ts, f, w * ts)},
                      {"wp": (t / ts, np.array([10.0, 0.0]) / lam, eta / lam)}, 1.5, None,
                      {"hs_m": 3.0 / lam, "scale": "1:35"}, "wave")
    (back,), notes, _ = prepare_trials([model])
    np.testing.assert_allclose(back.t_s, full.t_s, rtol=1e-12)
    np.testing.assert_allclose(back.pose6, full.pose6, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(back.imu["P1"][2], w, rtol=1e-12)
    np.testing.assert_allclose(back.probes["wp"][2], eta, rtol=1e-12)
    assert back.meta["hs_m"] == pytest.approx(3.0) and any("Froude" in n for n in notes)
    bad = replace(model, meta={"scale": "model"})
    with pytest.raises(Exception, match="scale_ratio"):
        prepare_trials([bad])


# ----------------------------------------------------------------------------- concealed-effect campaigns
pytest.importorskip("rosbags")

from vtwin_recording.campaign import CAMPAIGNS, default_cases, generate_case  # noqa: E402
from vtwin_bringup.diagnose_cli import main as diagnose_main  # noqa: E402

WAVE_S = 900.0  # wave trials in these tests (the shipped campaign records 1800 s)


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("concealed")


def _run_case(campaign_dir, case_id):
    case = default_cases()[case_id]
    case = replace(case, campaign=replace(CAMPAIGNS[case.vessel], wave_duration_s=WAVE_S))
    res = generate_case(case, campaign_dir)
    rec_dir = Path(res.recordings[0]).parent
    out = campaign_dir / f"{case_id}_out"
    rc = diagnose_main(["--twin", case.vessel, "--recorded", str(rec_dir), "--out", str(out), "--quiet",
                        "--no-rrd", *(["--no-plots"] if case_id != "wtiv_gm_error" else [])])
    assert rc == 0
    report = json.loads((out / "report.json").read_text())
    truth = json.loads(Path(res.truth_path).read_text())
    return report, truth, out


def _first(report):
    kept = [c for c in report["candidates"] if c["kept"] and c["round"] == 1]
    return kept[0] if kept else None


def _check_contract(report):
    assert report["schema"] == "diagnosis/1"
    for k in ("mismatches", "candidates", "selected_effects", "explanation", "fit", "updated_twin"):
        assert k in report
    m = report["mismatches"][0]
    assert {"channel", "band_rad_s", "regime", "metric", "value"} <= set(m)
    c = report["candidates"][0]
    assert {"effect", "score", "evidence", "parameters", "uncertainty"} <= set(c)
    assert set(report["fit"]) >= {"before", "after"}


def _improves_on_held_out(first, factor):
    h = first["held_out"]
    assert h["excess_after"] <= factor * h["excess_before"], h


@pytest.mark.slow
def test_control_finds_nothing(campaign_dir):
    report, _, out = _run_case(campaign_dir, "wtiv_control")
    _check_contract(report)
    assert report["selected_effects"] == []
    assert report["updated_twin"] is None
    # the claim "explains the recordings within their noise" only where the residual test says so
    # (the twin replays its own recordings from a noisy probe record: some channels stay above the floor)
    residual = report["fit"]["residual"]
    if residual["explained"]:
        assert report["explanation"].startswith("Nothing is missing"), report["explanation"]
    else:
        assert "does not reproduce the recordings to their noise" in report["explanation"]
        assert "Nothing is missing" not in report["explanation"]


@pytest.mark.slow
def test_gm_error_is_found_and_kg_recovered(campaign_dir):
    report, truth, out = _run_case(campaign_dir, "wtiv_gm_error")
    _check_contract(report)
    first = _first(report)
    assert report["selected_effects"][:1] == ["gm_error"] and first["effect"] == "gm_error"
    kg, sd = first["parameters"]["kg_offset_m"], first["uncertainty"]["kg_offset_m"]
    # 0.5 m concealed; tolerance 0.05 m: 10 % of the offset (the decay period ratio is measured to ~1e-4,
    # i.e. ~2 mm of KG; the margin covers the coupling of roll with sway and heave that the period rule ignores)
    assert abs(kg - truth["parameters"]["kg_offset_m"]) < 0.05
    assert sd > 0 and math.isfinite(sd)
    _improves_on_held_out(first, 0.6)
    # the improved vessel file loads and carries the change
    v = load_vessel(report["updated_twin"])
    assert v.loading.cog[2] == pytest.approx(load_vessel("wtiv").loading.cog[2] + kg, abs=1e-6)
    assert (out / "plots" / "error_per_channel.png").stat().st_size > 5000
    sb = report["baseline_sindy"]
    assert sb.get("implied_effect") in EFFECT_IDS  # the baseline ran and named an effect


@pytest.mark.slow
def test_viscous_roll_damping_is_found_and_b2_recovered(campaign_dir):
    report, truth, _ = _run_case(campaign_dir, "wtiv_viscous_roll_damping")
    first = _first(report)
    assert report["selected_effects"][:1] == ["viscous_roll_damping"] and first["effect"] == "viscous_roll_damping"
    b2 = first["parameters"]["roll_quadratic_N_m_s2_rad2"]
    # 2e10 concealed; tolerance 15 %: the decays' amplitude range (3-7 deg) and the linear damping of the file
    # trade off against B2 (measured 4 % low on the full campaign)
    assert abs(b2 / truth["parameters"]["roll_quadratic_N_m_s2_rad2"] - 1) < 0.15
    _improves_on_held_out(first, 0.5)


@pytest.mark.slow
def test_trapped_fluid_is_found(campaign_dir):
    report, truth, _ = _run_case(campaign_dir, "wtiv_trapped_fluid")
    first = _first(report)
    assert report["selected_effects"][:1] == ["trapped_fluid"] and first["effect"] == "trapped_fluid"
    frac = first["parameters"]["opening_fraction_of_well_area"]
    # 5 % concealed (Cd 0.6 as the file); tolerance a factor 1.5: the orifice loss is quadratic and the column
    # response depends on Cd x opening only weakly near the optimum
    assert 1 / 1.5 < frac / truth["parameters"]["opening_fraction_of_well_area"] < 1.5
    _improves_on_held_out(first, 0.5)


@pytest.mark.slow
def test_nonlinear_restoring_is_found_on_the_dual_draft(campaign_dir):
    report, _, _ = _run_case(campaign_dir, "dual_draft_nonlinear_restoring")
    first = _first(report)
    assert report["selected_effects"][:1] == ["nonlinear_restoring"] and first["effect"] == "nonlinear_restoring"
    _improves_on_held_out(first, 0.6)
    assert report["fit"]["after"]["roll"] < 0.6 * report["fit"]["before"]["roll"]


@pytest.mark.slow
def test_sensor_lever_arm_is_found_on_the_right_imu(campaign_dir):
    report, truth, _ = _run_case(campaign_dir, "wtiv_sensor_lever_arm")
    first = _first(report)
    assert report["selected_effects"][:1] == ["sensor_lever_arm"] and first["effect"] == "sensor_lever_arm"
    assert first["parameters"]["point"] == truth["parameters"]["point"]
    err = np.subtract(first["parameters"]["offset_m"], truth["parameters"]["offset_m"])
    sd = np.asarray(first["uncertainty"]["offset_m"])
    # 1.76 m concealed.  y and z: 0.15 m (about 10 % of the offset; roll drives them strongly).  x (along
    # the roll axis) is seen only through pitch and yaw accelerations, which beam seas barely excite: its
    # standard deviation is ~1 m (measured), so it is either left unfitted (0, as the file) or must agree
    # within 3 of its standard deviations
    assert np.all(np.abs(err[1:]) < 0.15), err
    assert abs(err[0]) < 3 * sd[0], (err, sd)
    assert {"y", "z"} <= set(first["parameters"]["axes_fitted"])
    # margin 20 % (the selection rule's): the IMU's channels keep a misfit common to every IMU (acc_x in the
    # wave trials, measured 0.14 nrmse at all points) that no lever arm removes; measured 26-53 %
    _improves_on_held_out(first, 0.8)


@pytest.mark.slow
def test_sensor_time_offset_is_found_on_the_right_imu(campaign_dir):
    report, truth, _ = _run_case(campaign_dir, "wtiv_sensor_time_offset")
    first = _first(report)
    assert report["selected_effects"][:1] == ["sensor_time_offset"] and first["effect"] == "sensor_time_offset"
    assert first["parameters"]["sensor"] == truth["parameters"]["sensor"]
    # 0.3 s concealed; 0.02 s: 0.4 of a 20 Hz sample (sub-sample correlation peak)
    assert abs(first["parameters"]["offset_s"] - truth["parameters"]["offset_s"]) < 0.02
    _improves_on_held_out(first, 0.5)
