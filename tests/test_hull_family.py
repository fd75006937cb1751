"""Hulls the project was not tuned on, at default settings (issue: any vessel).

The same runs as ``docs/validation_hulls.md`` (``vtwin.validation_hulls``) for two hulls of the family
(the other two are on the page): a flat 120 m barge in deep water and a 0.45 m basin section in 1 m of
water.  No argument beyond the vessel document: grid, panels, checks and the radiation model are the
defaults.  Tolerances and their reasons are given with each assertion.
"""

from __future__ import annotations

import pytest

from vtwin.validation_hulls import hull_family, run_hull


@pytest.fixture(scope="module", params=["barge_120x36", "model_section"])
def hull(request, tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("VTWIN_CACHE_DIR", str(tmp_path_factory.mktemp("hydrodb")))
    try:
        yield run_hull(hull_family()[request.param])
    finally:
        mp.undo()


@pytest.mark.slow
def test_database_passes_the_checks(hull):
    assert hull["quality_ok"], (hull["name"], hull["checks"], hull["quality_notes"])
    assert all(v is not False for v in hull["checks"].values())


@pytest.mark.slow
def test_decay_periods_match_the_frequency_domain(hull):
    # roll: light damping, A44 nearly constant near w_n: the free decay oscillates at the damped natural
    # frequency within 2 % (measured -0.9 % barge); heave: zeta 0.1-0.2 and A33(w) steep, so the transient
    # does not oscillate exactly at the frequency of A(w_n): 8 % (measured -5.5 % barge)
    tol = {"roll": 0.02, "heave": 0.08}
    for dof, d in hull["decays"].items():
        assert abs(d["period_error"]) < tol[dof], (hull["name"], dof, d)


@pytest.mark.slow
def test_decay_damping_matches_the_frequency_domain(hull):
    # the uncoupled B(w_n) / b_cr against the logarithmic decrement of the coupled twin: within 30 % of the
    # frequency-domain value plus 0.5 % of critical (roll of the barge is 6e-5 in both: potential flow hardly
    # damps a barge's roll about its CoG)
    for dof, d in hull["decays"].items():
        assert abs(d["zeta_td"] - d["zeta_fd"]) < 0.3 * d["zeta_fd"] + 0.005, (hull["name"], dof, d)


@pytest.mark.slow
def test_regular_wave_response_matches_the_rao(hull):
    # linear twin, wave amplitude 1 % of the draft: the steady amplitude at the wave frequency equals the
    # RAO within 5 % (the state-space fit's error is below 2 %, the passivity scaling of a coupling and the
    # least-squares separation from the free oscillation take the rest)
    for dof, d in hull["regular"].items():
        assert abs(d["error"]) < 0.05, (hull["name"], dof, d)
