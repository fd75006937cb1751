"""The leave-one-trial-out jackknife that sets a diagnosis parameter's sd where trials disagree."""

from __future__ import annotations

import numpy as np

from vtwin.diagnosis.workspace import trial_jackknife_std


def _campaign(rng, theta, n_trials, n_samples, trial_sd, noise_sd):
    """A slope measured in trials that each carry their own model error (a slope change per trial)."""
    J, r, groups = [], [], []
    for i in range(n_trials):
        x = rng.normal(size=n_samples)
        y = (theta + rng.normal(scale=trial_sd)) * x + rng.normal(scale=noise_sd, size=n_samples)
        J.append(x)
        r.append(y)
        groups.append(np.full(n_samples, i))
    return np.concatenate(J)[:, None], np.concatenate(r), np.concatenate(groups)


def test_jackknife_covers_the_truth_where_sample_errors_do_not():
    # trial-level errors (sd 0.1 per trial) dominate the sample noise (0.05 over 2000 samples): the
    # samples' own least-squares sd is ~0.0005, the real spread of the estimate ~0.1 / sqrt(6)
    rng = np.random.default_rng(7)
    hits_jk = hits_ls = 0
    n_rep = 300
    for _ in range(n_rep):
        x, y, g = _campaign(rng, 1.0, 6, 2000, 0.1, 0.05)
        est = float(np.linalg.lstsq(x, y, rcond=None)[0][0])
        res = y - est * x[:, 0]
        sd_ls = float(np.sqrt(res @ res / (y.size - 1) / float(x[:, 0] @ x[:, 0])))
        sd_jk = float(trial_jackknife_std(-x, res, g)[0])
        hits_jk += abs(est - 1.0) < sd_jk
        hits_ls += abs(est - 1.0) < sd_ls
    # 1 sd of a jackknife over 6 trials covers like a Student t with 5 degrees of freedom (0.64); the
    # band 0.52-0.78 is +-3 binomial sd of 300 replications around it
    assert 0.52 < hits_jk / n_rep < 0.78, hits_jk / n_rep
    assert hits_ls / n_rep < 0.1, hits_ls / n_rep


def test_jackknife_agrees_with_least_squares_on_white_noise():
    # no trial effect: the jackknife estimates the same sd as the samples' least squares (within 40 %:
    # a jackknife over 6 trials has about 30 % relative scatter)
    rng = np.random.default_rng(3)
    x, y, g = _campaign(rng, 2.0, 6, 500, 0.0, 0.3)
    est = float(np.linalg.lstsq(x, y, rcond=None)[0][0])
    res = y - est * x[:, 0]
    sd_ls = float(np.sqrt(res @ res / (y.size - 1) / float(x[:, 0] @ x[:, 0])))
    sd_jk = float(trial_jackknife_std(-x, res, g)[0])
    assert 0.6 < sd_jk / sd_ls < 1.4, (sd_jk, sd_ls)


def test_jackknife_needs_two_trials_that_can_be_left_out():
    # a parameter only one trial informs cannot be left out with that trial: no jackknife (NaN), and the
    # caller keeps its least-squares sd
    x = np.concatenate([np.linspace(-1, 1, 50), np.zeros(50)])[:, None]
    r = np.random.default_rng(1).normal(size=100)
    g = np.repeat([0, 1], 50)
    assert np.isnan(trial_jackknife_std(-x, r, g)[0])


def test_replay_cache_drops_the_least_recently_used_variants_first():
    # a Workspace whose replays would outgrow memory keeps the base's and the newest variants' runs
    from types import SimpleNamespace

    from vtwin.diagnosis.diagnose import DiagnoseOptions, Workspace

    ws = object.__new__(Workspace)
    ws.opts = DiagnoseOptions(max_replay_cache_bytes=3 * 8e6)
    ws.base = SimpleNamespace(text="base")
    ws._runs, ws._dyn = {}, {}
    from collections import OrderedDict
    ws._used = OrderedDict()
    for text in ("base", "v1", "v2", "v3", "v4"):
        ws._used[text] = None
        run = SimpleNamespace(sim_x=np.zeros(1_000_000), _kin={})  # 8 MB each
        ws._runs[(text, "trial")] = run
        ws._dyn[(text + "-dyn", "trial")] = run
    ws._evict("v4")
    assert set(k[0] for k in ws._runs) == {"base", "v3", "v4"}  # 3 x 8 MB within the budget
    assert all(k[0][:-4] in ("base", "v3", "v4") for k in ws._dyn)


def test_a_hypothesis_that_does_not_improve_every_fold_is_not_kept():
    # the selection rule's fold condition: a total score above min_score is not enough when one fold
    # gains less than min_score / 2 (the bilge80 control that kept a mooring factor: +52 % and -7 %)
    from types import SimpleNamespace

    from vtwin.diagnosis.diagnose import DiagnoseOptions, _reasons

    opts = DiagnoseOptions()
    held = {"score": 0.4, "fold_scores": [0.52, -0.07], "all_channels_excess_before": 1.0,
            "all_channels_excess_after": 0.8, "mean_nrmse_before": 0.5, "mean_noise_floor": 0.01}
    fit = SimpleNamespace(null_sigma=5.0)
    reasons = _reasons(held, [fit, fit], opts)
    assert len(reasons) == 1 and "every held-out fold" in reasons[0], reasons
    held["fold_scores"] = [0.52, 0.197]  # the weakest fold of a true effect on the truthgen page
    assert _reasons(held, [fit, fit], opts) == []


def test_a_hypothesis_without_a_fitted_parameter_needs_its_folds_no_worse_only():
    # the mesh's own nonlinear restoring has nothing to overfit: dual_draft seed 1 scored +5.2 % and
    # +95.2 % on its folds (its concealed effect); a fold made worse still rejects it
    from types import SimpleNamespace

    from vtwin.diagnosis.diagnose import DiagnoseOptions, _fold_floor, _reasons
    from vtwin.diagnosis.effects.gm_error import GMError as _GM
    from vtwin.diagnosis.effects.nonlinear_restoring import GZKnuckle as _Knuckle, MeshRestoring as _Nonlinear

    opts = DiagnoseOptions()
    fitted, free = _Knuckle, _Nonlinear
    assert _fold_floor(fitted, opts) == _fold_floor(_GM, opts) == 0.5 * opts.min_score
    assert _fold_floor(free, opts) == 0.0
    held = {"score": 0.52, "fold_scores": [0.052, 0.952], "all_channels_excess_before": 1.0,
            "all_channels_excess_after": 0.5, "mean_nrmse_before": 0.75, "mean_noise_floor": 0.01}
    fit = SimpleNamespace(null_sigma=float("nan"))
    assert _reasons(held, [fit, fit], opts, _fold_floor(free, opts)) == []
    assert "every held-out fold" in _reasons(held, [fit, fit], opts, _fold_floor(fitted, opts))[0]
    held["fold_scores"] = [-0.01, 0.952]
    assert "makes a held-out fold worse" in _reasons(held, [fit, fit], opts, 0.0)[0]


def test_a_parameter_not_resolved_to_10_percent_is_reported_with_the_source_of_its_sd():
    # box100's KG on the truthgen page: 0.668 +- 0.072 m where 0.6 was concealed, the sd set by the
    # twin's own added-mass uncertainty; the report must say so rather than state a value it cannot hold
    from vtwin.diagnosis.diagnose import RESOLVE_FRACTION, Candidate, _explanation

    c = Candidate("gm_error", 0.98, ["decays"], {"kg_offset_m": 0.668, "gm_m": 5.83},
                  {"kg_offset_m": 0.0725, "gm_m": 0.0725}, label="gm_error", eligible=True,
                  held_out={"fold_parameters": [{"kg_offset_m": 0.66}, {"kg_offset_m": 0.67}]},
                  sd_sources={"kg_offset_m": {"decay periods": 0.002, "added mass": 0.0725, "folds": 0.005}})
    r = c.resolution()["kg_offset_m"]
    assert not r["resolved"] and r["dominant_source"] == "added mass"
    assert abs(r["relative_sd"] - 0.0725 / 0.668) < 1e-12 and r["relative_sd"] > RESOLVE_FRACTION
    text = _explanation([c], [], [c], [])
    assert "Not resolved: kg_offset_m is resolved to +-11 % (1 sd) only" in text and "added-mass" in text
    assert "gm_m" not in c.resolution()  # derived parameters carry no sources: one statement per effect
    # resolved: no statement; the fold scatter named when it set the sd, with the two folds' values
    c.uncertainty["kg_offset_m"] = 0.03
    assert c.resolution()["kg_offset_m"]["resolved"] and "Not resolved" not in _explanation([c], [], [c], [])
    c.held_out["fold_parameters"] = [{"kg_offset_m": 0.5}, {"kg_offset_m": 0.7}]
    c.uncertainty["kg_offset_m"] = 0.1
    c.sd_sources["kg_offset_m"]["folds"] = 0.1  # half the folds' difference (_with_fold_scatter)
    r = c.resolution()["kg_offset_m"]
    assert r["dominant_source"] == "folds" and "give 0.5 and 0.7" in r["why"]


def test_a_strong_trade_off_is_named_with_what_separates_the_two():
    # box100's quadratic roll damping on the truthgen page: +-23 %, its correlation with the linear
    # damping fitted beside it -0.90 (decays from 3 and 6 deg only)
    from vtwin.diagnosis.diagnose import Candidate

    c = Candidate("viscous_roll_damping", 0.8, [], {"roll_quadratic_N_m_s2_rad2": 1.99e9},
                  {"roll_quadratic_N_m_s2_rad2": 4.49e8}, eligible=True,
                  sd_sources={"roll_quadratic_N_m_s2_rad2": {"noise": 4.49e8, "trials": 1.0e8,
                                                             "correlation with roll_linear_fraction_change": -0.90}})
    why = c.resolution()["roll_quadratic_N_m_s2_rad2"]["why"]
    assert "trades off against roll_linear_fraction_change (correlation -0.90)" in why
    assert "wider range of heels" in why
    c.sd_sources["roll_quadratic_N_m_s2_rad2"]["correlation with roll_linear_fraction_change"] = -0.5
    assert "trades off" not in c.resolution()["roll_quadratic_N_m_s2_rad2"]["why"]


def test_a_lever_arm_poorly_resolved_along_one_axis_says_which_motion_would_resolve_it():
    # wtiv's P3 on the own-generator page: [0.645, 1.18, -0.786] +- [0.282, 0.0078, 0.006] m in beam seas
    from vtwin.diagnosis.diagnose import Candidate

    c = Candidate("sensor_lever_arm", 0.5, [], {"point": "P3", "offset_m": [0.645, 1.18, -0.786]},
                  {"offset_m": [0.282, 0.0078, 0.006]}, eligible=True, sd_sources={"offset_m": {"axes": 0.0}})
    r = c.resolution()["offset_m"]
    assert not r["resolved"] and abs(r["relative_sd"] - 0.282 / 1.56) < 0.01
    assert "mostly along x" in r["why"] and "pitch or yaw" in r["why"]
    c.uncertainty["offset_m"] = [0.01, 0.0078, 0.006]
    assert c.resolution()["offset_m"]["resolved"]
    c.uncertainty["offset_m"] = [float("inf"), 0.0078, 0.006]  # x left as the file has it
    r = c.resolution()["offset_m"]
    assert not r["resolved"] and "x not resolved" in r["why"]
