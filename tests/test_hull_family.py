"""Hulls the project was not tuned on, at default settings (issue: any vessel).

The same runs as ``docs/validation_hulls.md`` (``vtwin.validation_hulls``) for three hulls of the family
(the others are on the page): a flat 120 m barge in deep water, a 0.45 m basin section in 1 m of water and
a spherical buoy given as a mesh file, whose heave coefficients are checked against Hulme (1982).  No argument beyond the vessel document: grid, panels, checks and the radiation model are the
defaults.  Tolerances and their reasons are given with each assertion.
"""

from __future__ import annotations

import pytest

from vtwin.validation_hulls import hull_family, run_hull


@pytest.fixture(scope="module", params=["barge_120x36", "model_section", "buoy_sphere"])
def hull(request, tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("VTWIN_CACHE_DIR", str(tmp_path_factory.mktemp("hydrodb")))
    try:
        yield run_hull(hull_family(tmp_path_factory.mktemp("meshes"))[request.param])
    finally:
        mp.undo()


@pytest.mark.slow
def test_database_passes_the_checks(hull):
    assert hull["quality_ok"], (hull["name"], hull["checks"], hull["quality_notes"])
    assert all(v is not False for v in hull["checks"].values())


@pytest.mark.slow
def test_decay_periods_match_the_frequency_domain(hull):
    # a free decay is a transient: the more it is damped, the wider the band of frequencies it spans and
    # the more A(w) varies across it, so it does not oscillate exactly at the frequency of A(w_n).
    # Tolerance 2 % + zeta / 2: lightly damped roll within 2 % (measured -0.9 % barge), heave of the barge
    # (zeta 0.15) within 9.7 % (measured -5.5 %), roll of the buoy (zeta 0.10, A44 about G = A22 arm^2
    # steep in w) within 7.1 % (measured +4.7 %)
    for dof, d in hull["decays"].items():
        assert abs(d["period_error"]) < 0.02 + 0.5 * d["zeta_fd"], (hull["name"], dof, d)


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
    # RAO within 7 %.  The fit's own error is 2-4 %; on the barge the sway-roll memory is scaled by 0.85
    # to make the fit passive (its damping matrix is nearly singular: roll about G radiates the same wave
    # as sway), which moves its roll by -5.0 % (measured); heave and the other hulls are within 2.1 %
    for dof, d in hull["regular"].items():
        assert abs(d["error"]) < 0.07, (hull["name"], dof, d)


@pytest.mark.slow
def test_buoy_heave_matches_hulme(hull):
    # the buoy's database at default settings (its mesh file: 400 immersed panels, as test_bem's hemisphere)
    # against Hulme's floating hemisphere; 3 %: the mesh-convergence bias of that mesh is 0.4-1.8 %
    # (test_bem.HULME_RTOL), and linear interpolation of the 45-frequency grid to his K R adds < 0.5 %
    if "hulme" not in hull:
        pytest.skip("only the buoy has published coefficients")
    rows = hull["hulme"]["rows"]
    assert len(rows) >= 6, rows  # K R 0.1-2.5 lie inside the default grid
    for r in rows:
        assert abs(r["a_error"]) < 0.03 and abs(r["b_error"]) < 0.03, r
