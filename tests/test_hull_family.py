"""Hulls the project was not tuned on, at default settings (issue: any vessel).

The same runs as ``docs/validation_hulls.md`` (``vtwin.pages.validation_hulls``) for three hulls of the family
(the others are on the page): a flat 120 m barge in deep water, a 0.45 m basin section in 1 m of water and
a spherical buoy given as a mesh file, whose heave coefficients are checked against Hulme (1982), and a
truncated vertical cylinder in finite depth given as offsets, checked against the eigenfunction matching of
Yeung (1981).  No argument beyond the vessel document: grid, panels, checks and the radiation model are the
defaults.  Tolerances and their reasons are given with each assertion.
"""

from __future__ import annotations

import pytest

from vtwin.pages.validation_hulls import hull_family, run_hull


@pytest.fixture(scope="module", params=["barge_120x36", "model_section", "buoy_sphere",
                                                "cylinder_r5"])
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
    # RAO within 7 %.  The fit's own error is 2-4 %; on the barge the sway-roll memory is scaled by
    # 0.85-0.89 to make the fit passive (its damping matrix is nearly singular: roll about G radiates the
    # same wave as sway), which moved its roll by -5.0 % (grid from 0.104 rad/s) and -2.6 % (grid widened
    # to 0.009 rad/s for the sway mooring), measured; heave and the other hulls are within 2.5 %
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


@pytest.mark.slow
def test_cylinder_heave_matches_the_eigenfunction_solution(hull):
    # the truncated cylinder's default database (1624 hull panels of 0.625 m) against
    # vtwin.hydro.cylinder_reference (truncation change < 1e-3, see its test).  A33 within 3 % (measured
    # -0.1..-0.9 %).  B33 within 5 % of the largest B33 of the rows (measured -0.9..-3.5 %): constant
    # panels converge to first order in their size, and on this cylinder B33 is low by 3.1 % at 2808
    # panels and 4.3 % at 1248 (capytaine at k0 a 0.6, measured while choosing the case), so the
    # default's 2-4 % is that bias; above k0 a = 1 B33 falls as exp(-2 k T), which makes a fraction of
    # the local value meaningless there (-9 % of a value 6x below the peak at k0 a = 1.5)
    if "cylinder" not in hull:
        pytest.skip("only the cylinder has the eigenfunction reference")
    rows = hull["cylinder"]["rows"]
    assert len(rows) >= 6, rows  # k0 a 0.1-2 lie inside the default grid
    for r in rows:
        assert abs(r["a_error"]) < 0.03 and abs(r["b_error_of_peak"]) < 0.05, r
        if r["k0a"] <= 1.0:
            assert abs(r["b_error"]) < 0.07, r
