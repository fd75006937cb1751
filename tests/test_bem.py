"""Tests of vtwin.hydro.bem, the capytaine adapter.

Tiers (shared/STYLE.md section 5): reference data with provenance (Hulme's
floating hemisphere), analytical limits (infinite-frequency heave of the
hemisphere, long-wave Froude-Krylov heave of a box, finite-depth dispersion),
invariants (symmetry on/off, reciprocity, positive damping, phase of a
translated hull), a round trip through the cache, and the user-facing errors.

Each solve is kept small (at most 400 hull panels) so the file runs in well
under a minute on 2 cores.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from vtwin.hydro import bem, hydrodb
from vtwin.base.errors import HydroDatabaseError
from vtwin.hydro.mesh import PanelMesh
from vtwin.pages.validation_hulls import HULME_HEAVE

RHO = 1025.0
G = 9.81


def panel_mesh(cmesh) -> PanelMesh:
    """PanelMesh of a capytaine mesh (triangles repeat their last vertex)."""
    faces = [f if len(f) == 4 else [*f, f[-1]] for f in np.asarray(cmesh.faces).tolist()]
    return PanelMesh(np.asarray(cmesh.vertices), np.asarray(faces), name=str(cmesh.name))


def box(length=20.0, beam=8.0, draft=3.0, height=6.0, resolution=(20, 8, 6), shift=(0.0, 0.0)):
    """Closed box hull, floating at ``draft``, centred on (shift[0], shift[1])."""
    cpt = bem.import_capytaine()
    m = cpt.mesh_parallelepiped(size=(length, beam, height), resolution=resolution,
                                center=(shift[0], shift[1], height / 2 - draft), name="box")
    return panel_mesh(m)


def hemisphere_hull(radius=1.0, resolution=(20, 40)):
    """Closed sphere centred on the free surface: its immersed part is the floating hemisphere."""
    cpt = bem.import_capytaine()
    return panel_mesh(cpt.mesh_sphere(radius=radius, center=(0.0, 0.0, 0.0), resolution=resolution,
                                      name="sphere"))


def diag(ds, var, dof):
    return ds[var].sel(radiating_dof=dof, influenced_dof=dof).values


# ---------------------------------------------------------------------------------------------
# Floating hemisphere, Hulme (1982)
# ---------------------------------------------------------------------------------------------

# Hulme, A. (1982), heave of the floating hemisphere: the table and its provenance are in
# vtwin.pages.validation_hulls (the hull-family page compares the buoy's default database with it too).
# Tolerance: mesh convergence.  With this 20 x 40 sphere (400 immersed panels, lid on) capytaine
# is 0.4-1.8 % above Hulme at every K R (A 1.4-1.7 %, B 0.4-1.8 %); 900 panels give about
# 0.6-1.3 %, 1600 panels 0.5-1.0 % (measured while writing this test): the bias of flat
# constant-strength panels shrinks with the panel size.  3 % keeps a margin without hiding a wrong
# normalisation or a missing factor.
HULME_RTOL = 0.03


@pytest.fixture(scope="module")
def hemisphere():
    radius = 1.0
    kr = np.array([row[0] for row in HULME_HEAVE])
    omega = np.sqrt(kr * G / radius)
    ds = bem.solve(hemisphere_hull(radius), rotation_center=(0.0, 0.0, 0.0), omega=omega,
                   wave_directions=[0.0], rho=RHO, g=G, progress=False, name="hemisphere")
    return ds, radius


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_hemisphere_heave_matches_hulme(hemisphere):
    ds, radius = hemisphere
    volume = 2.0 / 3.0 * np.pi * radius**3
    a33 = diag(ds, "added_mass", "Heave") / (RHO * volume)
    b33 = diag(ds, "radiation_damping", "Heave") / (RHO * volume * ds.omega.values)
    ref_a = np.array([row[1] for row in HULME_HEAVE])
    ref_b = np.array([row[2] for row in HULME_HEAVE])
    np.testing.assert_allclose(a33, ref_a, rtol=HULME_RTOL)
    np.testing.assert_allclose(b33, ref_b, rtol=HULME_RTOL)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_hemisphere_infinite_frequency_heave_is_half_displaced_mass(hemisphere):
    # K -> inf: phi = 0 on z = 0, so the potential is the odd extension, that of a whole sphere
    # translating in unbounded fluid (added mass rho 2/3 pi R^3); the hemisphere carries half of it,
    # i.e. A33(inf) / (rho 2/3 pi R^3) = 1/2.  Same mesh-convergence tolerance as above.
    ds, radius = hemisphere
    volume = 2.0 / 3.0 * np.pi * radius**3
    a_inf = float(ds.added_mass_inf.sel(radiating_dof="Heave", influenced_dof="Heave")) / (RHO * volume)
    assert a_inf == pytest.approx(0.5, rel=HULME_RTOL)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_database_layout(hemisphere):
    ds, _ = hemisphere
    assert hydrodb.validate(ds) is ds
    assert ds.added_mass.dims == ("omega", "radiating_dof", "influenced_dof")
    assert ds.added_mass_inf.dims == ("radiating_dof", "influenced_dof")
    assert ds.excitation_force.dims == ("omega", "wave_direction", "influenced_dof")
    assert list(ds.radiating_dof.values) == list(hydrodb.DOF_COORDS)
    np.testing.assert_allclose(ds.excitation_force, ds.Froude_Krylov_force + ds.diffraction_force)
    assert ds.attrs["rho"] == RHO and ds.attrs["g"] == G and np.isinf(ds.attrs["water_depth"])
    np.testing.assert_array_equal(ds.attrs["rotation_center"], [0.0, 0.0, 0.0])
    assert "capytaine 3." in ds.attrs["source"]
    assert ds.attrs["symmetry"] == "xOz" and ds.attrs["lid"] == 1
    assert ds.attrs["hull_panels"] == 400 and ds.attrs["lid_panels"] > 0


# ---------------------------------------------------------------------------------------------
# Box barge: symmetry, reciprocity, conventions
# ---------------------------------------------------------------------------------------------

BARGE_OMEGA = np.array([0.3, 1.0, 1.6, 2.0, 2.4])
BARGE_BETA = np.array([0.0, np.pi / 4, np.pi / 2, np.pi])
BARGE_RC = (0.0, 0.0, -1.0)


def solve_barge(**kwargs):
    args = dict(rotation_center=BARGE_RC, omega=BARGE_OMEGA, wave_directions=BARGE_BETA, rho=RHO, g=G,
                progress=False, name="barge")
    args.update(kwargs)
    mesh = args.pop("mesh", None) or box()
    return bem.solve(mesh, **args)


@pytest.fixture(scope="module")
def barge():
    return solve_barge()


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_symmetry_on_off_agree(barge):
    # The xOz symmetry only re-arranges the same linear algebra (the lid is generated on the whole
    # waterplane and halved, so both solves see the same panels): agreement to rounding, 1e-9.
    plain = solve_barge(symmetric=False)
    assert barge.attrs["symmetry"] == "xOz" and plain.attrs["symmetry"] == "none"
    assert barge.attrs["hull_panels"] == plain.attrs["hull_panels"]
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "excitation_force"):
        a, b = barge[var].values, plain[var].values
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), var


def reciprocity_error(m):
    """max over i != j of |M_ij - M_ji| / sqrt(|M_ii M_jj|), the asymmetry relative to the diagonal."""
    d = np.sqrt(np.abs(np.outer(np.diag(m), np.diag(m))))
    off = ~np.eye(6, dtype=bool) & (d > 0)
    return float(np.max(np.abs(m - m.T)[off] / d[off]))


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_added_mass_symmetric_and_damping_positive(barge):
    # Reciprocity: A_ij = A_ji, B_ij = B_ji hold for the exact solution; the constant-panel
    # indirect method meets them only to discretisation error.  Measured on this 1 m mesh for
    # omega <= 1.6 rad/s (wavelength >= 24 panels): A <= 1.1 %, B <= 8.4 % (sway-roll, a small
    # coupling), growing with frequency (B 25 % at 2.4 rad/s; the direct method gives 9 %, and a
    # mesh 2x finer 14 % / 1.7 %).  Tolerances 2 % and 10 % on omega <= 1.6 rad/s.
    # Energy: the radiated power is >= 0, so sym(B) is positive semi-definite at every omega.
    coarse_ok = barge.omega.values <= 1.6
    for a in barge.added_mass.values[coarse_ok]:
        assert reciprocity_error(a) <= 0.02
    assert reciprocity_error(barge.added_mass_inf.values) <= 0.02
    for b in barge.radiation_damping.values[coarse_ok]:
        assert reciprocity_error(b) <= 0.10
    scale = np.max(np.abs(barge.radiation_damping.values))
    for b in barge.radiation_damping.values:
        assert np.linalg.eigvalsh(0.5 * (b + b.T)).min() >= -1e-4 * scale


def box_bottom_froude_krylov(k, beta, *, length=20.0, beam=8.0, draft=3.0, depth=np.inf):
    """Exact Froude-Krylov heave force on a box centred on the origin, N per m of wave amplitude.

    Only the flat bottom carries vertical pressure: rho g f(z = -T) times the integral of
    e^{i k (x cos b + y sin b)} over it, with f = e^{kz} (deep) or cosh k(z + h) / cosh kh.
    """
    f = np.exp(-k * draft) if not np.isfinite(depth) else np.cosh(k * (depth - draft)) / np.cosh(k * depth)
    sinc = lambda u: np.sinc(u / np.pi)   # sin(u) / u
    return RHO * G * f * length * beam * sinc(k * length * np.cos(beta) / 2) * sinc(k * beam * np.sin(beta) / 2)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_froude_krylov_heave_is_the_bottom_pressure_integral(barge):
    # Closed form on the flat bottom, in phase with the elevation at the origin (the box is centred
    # there, so the integral is real).  capytaine evaluates the pressure at panel centres: the
    # midpoint rule on 1 m panels errs by (k dx)^2 / 24 = 2.8e-3 at k = 0.26 rad/m; tolerance 5e-3.
    for i, k in enumerate(barge.wavenumber.values[:3]):
        fk = barge.Froude_Krylov_force.sel(influenced_dof="Heave").isel(omega=i).values
        expected = box_bottom_froude_krylov(k, BARGE_BETA)
        np.testing.assert_allclose(fk.real, expected, rtol=5e-3)
        np.testing.assert_allclose(fk.imag, 0.0, atol=2e-3 * np.abs(expected).max())


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_phase_is_relative_to_the_origin_and_asymmetric_mesh_falls_back(caplog):
    # The same box moved to (x0, y0): the incident wave reaches it with phase k (x0 cos b + y0 sin b),
    # so X(moved) = X(centred) e^{i k (x0 cos b + y0 sin b)} for the translations (capytaine's
    # e^{-i omega t} convention).  Moved off the centreline it is no longer port/starboard
    # symmetric: symmetric=True must fall back to a plain solve with a warning.
    x0, y0 = 5.0, 1.5
    omega = np.array([0.6, 1.2])
    common = dict(omega=omega, lid=False, wave_directions=BARGE_BETA)
    centred = solve_barge(rotation_center=(0.0, 0.0, -1.0), **common)
    with caplog.at_level(logging.WARNING, logger="vtwin.hydro.bem"):
        moved = solve_barge(mesh=box(shift=(x0, y0)), rotation_center=(x0, y0, -1.0), **common)
    assert moved.attrs["symmetry"] == "none"
    assert any("not port/starboard symmetric" in r.getMessage() for r in caplog.records)
    k = centred.wavenumber.values[:, None]
    shift = np.exp(1j * k * (x0 * np.cos(BARGE_BETA) + y0 * np.sin(BARGE_BETA)))
    for dof in ("Surge", "Sway", "Heave"):
        a = moved.excitation_force.sel(influenced_dof=dof).values
        b = centred.excitation_force.sel(influenced_dof=dof).values * shift
        assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(b)), dof
    np.testing.assert_allclose(moved.added_mass.values, centred.added_mass.values,
                               atol=1e-6 * np.abs(centred.added_mass.values).max())


# ---------------------------------------------------------------------------------------------
# Lid, finite depth
# ---------------------------------------------------------------------------------------------

@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_lid_removes_irregular_frequency_spike(barge):
    # First irregular frequency of the 20 x 8 x 3 m box: omega^2 = pi g p / tanh(pi p T),
    # p = sqrt(1/L^2 + 1/B^2): 2.21 rad/s.  Without a lid the heave damping there is off by far
    # more than the mesh error (it even turns negative on this mesh); with the lid it stays on the
    # smooth curve.  Away from it (1.6 rad/s) the two agree to the discretisation error (< 3 %;
    # at 2.0 rad/s the no-lid result already drifts by 3.3 %).
    p = np.hypot(1 / 20.0, 1 / 8.0)
    omega_irr = np.sqrt(np.pi * G * p / np.tanh(np.pi * p * 3.0))
    assert omega_irr == pytest.approx(2.21, abs=0.01)
    omega = np.array([1.6, 2.0, 2.2])
    lid = solve_barge(omega=omega, wave_directions=[np.pi])
    no_lid = solve_barge(omega=omega, wave_directions=[np.pi], lid=False)
    assert lid.attrs["lid"] == 1 and no_lid.attrs["lid"] == 0
    b_lid = diag(lid, "radiation_damping", "Heave")
    b_no = diag(no_lid, "radiation_damping", "Heave")
    assert np.all(b_lid > 0) and np.all(np.diff(b_lid) < 0)   # smooth, decreasing past resonance
    np.testing.assert_allclose(b_no[0], b_lid[0], rtol=0.03)
    assert abs(b_no[2] - b_lid[2]) > 0.5 * b_lid[2]
    # The lid database's 2.0 rad/s value is the one of the main barge fixture (same lid depth
    # rule, different omega_max only moves the lid): consistency to 3 %.
    np.testing.assert_allclose(b_lid[1], diag(barge, "radiation_damping", "Heave")[3], rtol=0.03)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_finite_depth_runs_and_differs_from_deep_water_at_small_kh():
    depth = 6.0  # keel clearance 3 m
    omega = np.array([0.4, 0.8])
    shallow = solve_barge(omega=omega, water_depth=depth, wave_directions=[np.pi])
    deep = solve_barge(omega=omega, wave_directions=[np.pi])
    hydrodb.validate(shallow)
    assert shallow.attrs["water_depth"] == depth
    k = shallow.wavenumber.values
    np.testing.assert_allclose(omega**2, G * k * np.tanh(k * depth), rtol=1e-6)
    assert np.all(k * depth < 1.0)   # shallow-water regime
    # Heave added mass grows strongly when the keel approaches the bottom; the Froude-Krylov heave
    # follows the finite-depth pressure profile cosh k(z + h) / cosh kh.
    a_shallow, a_deep = diag(shallow, "added_mass", "Heave"), diag(deep, "added_mass", "Heave")
    assert a_shallow[0] > 1.3 * a_deep[0] and a_shallow[1] > 1.1 * a_deep[1]   # measured 1.39, 1.16
    fk = shallow.Froude_Krylov_force.sel(influenced_dof="Heave").isel(wave_direction=0).values
    np.testing.assert_allclose(fk.real, box_bottom_froude_krylov(k, np.pi, depth=depth), rtol=2e-3)


# ---------------------------------------------------------------------------------------------
# Cache
# ---------------------------------------------------------------------------------------------

@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_cache_round_trip(tmp_path, monkeypatch):
    mesh = box(resolution=(10, 4, 4))
    args = dict(rotation_center=(0.0, 0.0, 0.0), omega=[0.8, 1.6], wave_directions=[np.pi, np.pi / 2],
                rho=RHO, g=G, water_depth=np.inf, symmetric=True, lid=True)
    calls = []
    real_solve = bem.solve

    def counting_solve(*a, **kw):
        calls.append(1)
        return real_solve(*a, **kw)

    monkeypatch.setattr(bem, "solve", counting_solve)
    first = bem.cached_solve(tmp_path, mesh, progress=False, **args)
    key = bem.database_key(mesh, **args)
    assert first.attrs["key"] == key and (tmp_path / f"{key}.nc").is_file()
    second = bem.cached_solve(tmp_path, mesh, progress=False, **args)
    assert len(calls) == 1   # the second call loaded the file
    assert second.attrs["key"] == key
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "excitation_force",
                "Froude_Krylov_force", "diffraction_force"):
        np.testing.assert_array_equal(second[var].values, first[var].values)
    np.testing.assert_array_equal(second.omega.values, first.omega.values)
    # A different environment is a different database.
    bem.cached_solve(tmp_path, mesh, progress=False, **{**args, "rho": 1000.0})
    assert len(calls) == 2 and len(list(tmp_path.glob("*.nc"))) == 2
    # capytaine's nested-symmetry matrix cache is left empty after a solve.
    from capytaine.tools.block_circulant_matrices import NestedBlockCirculantMatrix
    assert NestedBlockCirculantMatrix.to_BlockCirculantMatrix.cache_info().currsize == 0


def test_database_key():
    mesh = box(resolution=(4, 2, 2))
    args = dict(rotation_center=(0.0, 0.0, 0.0), omega=[0.5, 1.0], wave_directions=[np.pi],
                rho=RHO, g=G, water_depth=np.inf, symmetric=True, lid=True)
    key = bem.database_key(mesh, **args)
    assert len(key) == 16 and int(key, 16) >= 0
    jittered = PanelMesh(mesh.vertices + 1e-9, mesh.faces)
    assert bem.database_key(jittered, **args) == key          # rounding to 1e-6 m
    moved = PanelMesh(mesh.vertices + [0.0, 0.0, 0.01], mesh.faces)
    changes = [
        bem.database_key(moved, **args),
        bem.database_key(mesh, **{**args, "omega": [0.5, 1.1]}),
        bem.database_key(mesh, **{**args, "wave_directions": [0.0]}),
        bem.database_key(mesh, **{**args, "water_depth": 50.0}),
        bem.database_key(mesh, **{**args, "g": 9.80665}),
        bem.database_key(mesh, **{**args, "lid": False}),
        bem.database_key(mesh, **{**args, "symmetric": False}),
        bem.database_key(mesh, **{**args, "rotation_center": (1.0, 0.0, 0.0)}),
        bem.database_key(mesh, **args, method="direct"),
    ]
    assert len({key, *changes}) == len(changes) + 1


# ---------------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    (dict(omega=[0.0, 1.0]), "omega must be finite and > 0"),
    (dict(omega=[-1.0, 1.0]), "omega must be finite and > 0"),
    (dict(omega=[1.0, np.inf]), "omega must be finite and > 0"),
    (dict(omega=[1.0, 0.5]), "strictly increasing"),
    (dict(omega=[1.0]), "at least 2"),
    (dict(wave_directions=[180.0]), "look like degrees"),
    (dict(wave_directions=[0.0, 0.0]), "duplicates"),
    (dict(rho=-1.0), "rho"),
    (dict(water_depth=0.0), "water_depth"),
    (dict(water_depth=2.0), "sea bottom"),
    (dict(rotation_center=(0.0, 0.0)), "rotation_center"),
    (dict(method="galerkin"), "method"),
])
def test_bad_arguments_raise(kwargs, match):
    args = dict(rotation_center=(0.0, 0.0, 0.0), omega=[0.5, 1.0], wave_directions=[np.pi], progress=False)
    args.update(kwargs)
    with pytest.raises(HydroDatabaseError, match=match):
        bem.solve(box(resolution=(4, 2, 2)), **args)


def test_mesh_without_immersed_part_raises():
    above = box(draft=-1.0, resolution=(4, 2, 2))   # keel 1 m above the water
    with pytest.raises(HydroDatabaseError, match="no immersed part"):
        bem.solve(above, rotation_center=(0.0, 0.0, 0.0), omega=[0.5, 1.0], wave_directions=[np.pi],
                  progress=False)
    with pytest.raises(HydroDatabaseError, match="PanelMesh"):
        bem.solve("hull.stl", rotation_center=(0.0, 0.0, 0.0), omega=[0.5, 1.0], wave_directions=[np.pi])
