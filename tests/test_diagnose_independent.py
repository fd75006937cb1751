"""The diagnosis on recordings of the independent truth generator (truthgen): the CI sample.

The full matrix (effects x hulls x seeds x rates) is the generated page
docs/validation_diagnose_independent.md (scripts/validate_diagnose_independent.py); CI keeps these
short campaigns: decays from two heels held 5-20 s before release, one 600 s beam-sea trial, 10 Hz."""

from __future__ import annotations

from dataclasses import replace

import pytest
import yaml

pytestmark = pytest.mark.slow


def _campaign(tmp_path, effect, seed=3):
    from truthgen.campaign import CampaignSpec, make_campaign

    out = tmp_path / effect
    truth = make_campaign(CampaignSpec(hull="box100", effect=effect, rate_hz=10.0, seed=seed, wave_duration_s=600.0,
                                       hs_m=(2.5,), decay_s=180.0), out)
    return out, truth


def _diagnose(trials, doc):
    from vtwin.diagnosis.diagnose import DiagnoseOptions, diagnose
    from vtwin.diagnosis.diagnose_report import prepare_trials

    trials, notes, _ = prepare_trials(trials)
    d = diagnose(doc, trials, options=DiagnoseOptions(max_effects=1))
    return d, notes


def _load(case):
    from vtwin_bringup.diagnose_cli import load_trials

    trials, _, carried = load_trials([case])
    return trials, yaml.safe_load((case / "vessel.yaml").read_text())


def test_control_selects_nothing_and_says_what_remains(tmp_path):
    case, _ = _campaign(tmp_path, "none")
    trials, doc = _load(case)
    d, notes = _diagnose(trials, doc)
    assert d.selected_effects == []
    res = d.fit_detail["residual"]
    # the twin's own BEM differs from truthgen's: the honest report says the misfit is above the noise floor
    if not res["explained"]:
        assert "does not reproduce the recordings to their noise" in d.explanation and "noise floor" in d.explanation
        assert "Nothing is missing" not in d.explanation
    else:
        assert d.explanation.startswith("Nothing is missing")
    assert sum("held" in n and "released at" in n for n in notes) == 2


def test_held_then_released_decays_diagnose_as_when_trimmed_at_release(tmp_path):
    case, truth = _campaign(tmp_path, "gm_error")
    trials, doc = _load(case)
    d_held, _ = _diagnose(trials, doc)
    trimmed = []
    for tr in trials:
        if tr.kind == "decay":
            t_rel = truth["trials"][tr.name]["release_t_s"]
            keep = tr.t_s >= t_rel
            tr = replace(tr, t_s=tr.t_s[keep], pose6=tr.pose6[keep],
                         imu={p: (t[t >= t_rel], f[t >= t_rel], w[t >= t_rel]) for p, (t, f, w) in tr.imu.items()})
        trimmed.append(tr)
    d_cut, _ = _diagnose(trimmed, doc)
    assert d_held.selected_effects == d_cut.selected_effects == ["gm_error"]
    cands = [next(c for c in d.candidates if c.label == "gm_error") for d in (d_held, d_cut)]
    kg = [c.parameters["kg_offset_m"] for c in cands]
    # the same KG, within 2 % of the concealed 0.6 m (measured: 0.66209 and 0.66208 m)
    assert abs(kg[0] - kg[1]) < 0.012, kg
    # each within 10 % of the concealed value or within its stated sd, which carries the twin's own
    # added-mass uncertainty: the two BEM codes differ by 0.6 % in roll period, 0.075 m of KG (measured: 0.662
    # +- 0.072 m)
    for c, k in zip(cands, kg):
        assert abs(k - 0.6) < max(0.06, c.uncertainty["kg_offset_m"]), (k, c.uncertainty)


def test_hypotheses_in_forked_workers_give_the_serial_result(tmp_path):
    """DiagnoseOptions.jobs: the trials of locate and the hypotheses of a round evaluated in two forked
    processes give the serial loop's diagnosis: every mismatch, candidate (score, parameters,
    uncertainty, held-out detail) and note alike."""
    import json
    import multiprocessing

    from vtwin.diagnosis.diagnose import DiagnoseOptions, diagnose
    from vtwin.diagnosis.diagnose_report import prepare_trials

    case, _ = _campaign(tmp_path, "roll_inertia_error", seed=4)
    trials, doc = _load(case)
    trials, _, _ = prepare_trials(trials)
    assert "fork" in multiprocessing.get_all_start_methods()  # else jobs=2 runs the serial loop too
    d = {j: diagnose(doc, trials, options=DiagnoseOptions(max_effects=2, jobs=j)) for j in (1, 2)}

    def cands(x):
        return [json.dumps(c.to_json(), sort_keys=True, default=str) for c in x.candidates]
    assert len(d[1].candidates) >= 8  # every hypothesis of the library was tried
    assert cands(d[1]) == cands(d[2])
    assert d[1].selected_effects == d[2].selected_effects and d[1].explanation == d[2].explanation
    assert d[1].notes == d[2].notes and d[1].fit_after == d[2].fit_after
    assert repr(d[1].mismatches) == repr(d[2].mismatches)  # locate's trials compared in workers too (repr: NaN)

    # a failing fold decides: the other fold's fit is skipped, the verdict is the full evaluation's
    full = diagnose(doc, trials, options=DiagnoseOptions(max_effects=2, stop_at_failing_fold=False))
    assert full.selected_effects == d[1].selected_effects
    kept = {c.label: c.parameters for c in full.candidates if c.eligible}
    assert kept == {c.label: c.parameters for c in d[1].candidates if c.eligible}
    stopped = [c for c in d[1].candidates if c.held_out.get("folds_scored", 2) < c.held_out.get("folds", 2)]
    assert stopped  # the case this is for occurs here (measured: nonlinear_restoring, and two in round 2)
    for c in stopped:
        assert not c.eligible and c.held_out["fold_scores"][0] < 0.5 * DiagnoseOptions().min_score
        assert not c.effect.startswith("sensor_") and "not fitted: one failing fold decides" in " ".join(c.reasons)
