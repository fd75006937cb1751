"""Nonlinear hydrostatics + Froude-Krylov on the instantaneous wetted hull (vtwin.hydro.nonlinear).

Checks: calm-water buoyancy and linear stiffness against the hydrostatics, GZ at heel, the
small-wave limit against the BEM database's Froude-Krylov force, the fast path against the plain
numpy reference (random poses, JONSWAP sea, finite depth, wells), the DEEP closed form against
the per-triangle sum, the fallback when the DEEP set would surface, the grid/mode errors, timing.
"""

import math
import time

import numpy as np
import pytest

from vtwin.hydro.model import build_model, load_database
from vtwin.hydro.nonlinear import NonlinearHydro, nl_force_kernel, rotation_matrix
from vtwin.signals.spectra import jonswap
from vtwin.hydro.waves import WaveField


@pytest.fixture(scope="module")
def dual():
    return build_model("dual_draft")


@pytest.fixture(scope="module")
def wtiv():
    return build_model("wtiv")


def _calm(model, **kw):
    return NonlinearHydro(model, omega=np.array([0.5]), amplitude=np.zeros(1, complex), heading=0.0, **kw)


def _sea(model, heading, hs=4.5, tp=10.0, seed=3):
    env = model.vessel.environment
    return WaveField.from_spectrum(lambda w: jonswap(w, hs, tp, 3.3), heading, seed=seed, omega_min=0.1,
                                   omega_max=2.0, n_components=200, g=env.gravity, water_depth=env.water_depth)


def _random_pose(rng):
    return np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2), math.radians(rng.uniform(-15, 15)),
                     math.radians(rng.uniform(-3, 3)), math.radians(rng.uniform(-5, 5))])


def _scaled(f, lref):
    """Forces and moments / lref (N): one norm for both (a moment error counts as an end force)."""
    return np.concatenate([f[:3], f[3:] / lref])


# ----------------------------------------------------------------------------- timing (first: quiet BLAS)
@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_timing_force_dual_draft_200_components(dual):
    """force() on the 3 m mesh (5958 quads), 200 components: the njit caller's kernel gives force()'s result;
    the timings are printed (benchmarks/timedomain.py measures the run's real-time factor)."""
    wf = _sea(dual, math.pi)
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    Z = np.array([wf.phasors(t) for t in np.linspace(0.0, 600.0, 32)])
    x6 = np.array([0.2, 0.1, 0.3, 0.03, 0.005, 0.01])
    for zz in Z[:4]:
        nl.force(x6, zz)  # compile / warm up
    best_py = np.inf
    for _ in range(20):
        t0 = time.perf_counter()
        for zz in Z:
            nl.force(x6, zz)
        best_py = min(best_py, (time.perf_counter() - t0) / len(Z))

    from numba import njit

    @njit
    def loop(n, x6, Z, out, counters, args):  # how a caller's njit integrator calls the kernel
        for r in range(n):
            nl_force_kernel(x6, Z[r % Z.shape[0]], out, counters, *args)

    out = np.zeros(6)
    cnt = np.zeros(4, np.int64)
    loop(2, x6, Z, out, cnt, nl.kernel_args)
    best_nj = np.inf
    for _ in range(20):
        t0 = time.perf_counter()
        loop(32, x6, Z, out, cnt, nl.kernel_args)
        best_nj = min(best_nj, (time.perf_counter() - t0) / 32)
    assert np.allclose(out, nl.force(x6, Z[31 % 32]), rtol=1e-12, atol=1e-6)  # same kernel, same result
    print(f"\nNonlinearHydro dual_draft Hs 4.5 m head seas, {nl.nb_triangles} triangles ({nl.nb_band} band, "
          f"{nl.nb_deep} deep), 200 components, {nl.nb_grid_points} grid points, {nl.nb_modes} depth modes: "
          f"force() {best_py * 1e6:.0f} us, kernel from njit {best_nj * 1e6:.0f} us; "
          f"{cnt[3] / cnt[2]:.0f} waterline triangles per call")
    assert nl.fallback_count == 0 and nl.exact_point_count == 0


# ----------------------------------------------------------------------------- calm water
@pytest.mark.parametrize("name", ["dual_draft", "wtiv"])
def test_calm_water_at_rest(name, dual, wtiv):
    model = dual if name == "dual_draft" else wtiv
    nl = _calm(model)
    rg = model.vessel.environment.water_density * model.vessel.environment.gravity
    f = nl.force(np.zeros(6), np.zeros(1, complex))
    fz0 = rg * model.hydrostatics.volume_m3
    # the hydrostatics mesh is twice as fine (panel/2): the offsets' bilinear patches are triangulated
    # differently and the round bilge is a finer polygon; the volumes differ by ~0.01-0.1 %
    assert f[2] == pytest.approx(fz0, rel=5e-3)
    L = float(np.ptp(nl._tri_rest[..., 0]))
    assert abs(f[0]) < 1e-9 * fz0 and abs(f[1]) < 1e-9 * fz0 and abs(f[5]) < 1e-9 * fz0 * L  # symmetry: round-off
    assert abs(f[3]) < 1e-9 * fz0 * L
    # pitch: the stated drafts are in equilibrium to the hydrostatics' LCB - LCG (and mesh difference)
    lever = model.hydrostatics.trim_moment_lever_m
    assert f[4] == pytest.approx(-fz0 * lever, abs=2e-4 * fz0 * L)
    # hydrostatics are exact in both paths (linear pressure): fast == reference to round-off
    assert np.allclose(f, nl.force_reference(np.zeros(6), np.zeros(1, complex)), rtol=0, atol=1e-9 * fz0 * L)


@pytest.mark.parametrize("name", ["dual_draft", "wtiv"])
def test_linear_stiffness_by_finite_differences(name, dual, wtiv):
    model = dual if name == "dual_draft" else wtiv
    nl = _calm(model)
    z0 = np.zeros(1, complex)
    for dof, step in ((2, 1e-3), (3, 1e-4), (4, 1e-4)):
        e = np.zeros(6)
        e[dof] = step
        k = -(nl.force(e, z0)[dof] - nl.force(-e, z0)[dof]) / (2 * step)
        # the 1 %: the meshes differ (3 m vs 1.5 m panels): waterplane and volume to ~0.1 %;
        # C44 = rho g V GM amplifies them by KG/GM ~ 2
        assert k == pytest.approx(model.stiffness[dof, dof], rel=1e-2), (name, dof)
    assert nl.fallback_count == 0


def test_static_heel_righting_lever(dual):
    """Heel 5/10/20 deg sunk to constant displacement: roll moment / (m g) = -GZ."""
    heel = np.array([5.0, 10.0, 20.0])
    _, gz, sink, _ = dual.hydrostatic_model.gz_curve(heel)
    nl = _calm(dual)
    g = dual.vessel.environment.gravity
    for h, gz_h, dz in zip(heel, gz, sink):
        x6 = np.array([0.0, 0.0, -dz, math.radians(h), 0.0, 0.0])
        f = nl.force(x6, np.zeros(1, complex))
        # 2 %: the GZ curve is on the 1.5 m hydrostatics mesh; at 20 deg the upper hull (knuckle at
        # +2.2 m) immerses and the coarser 3 m mesh's waterline shape differs by ~1 %
        assert f[3] / (dual.mass * g) == pytest.approx(-gz_h, rel=2e-2), h
        assert f[2] == pytest.approx(dual.mass * g, rel=5e-3)  # constant displacement (mesh difference)


# ----------------------------------------------------------------------------- small regular wave
@pytest.mark.parametrize("name", ["dual_draft", "wtiv"])
def test_small_wave_matches_database_froude_krylov(name, dual, wtiv):
    model = dual if name == "dual_draft" else wtiv
    ds = load_database(model, build=False)
    w, a = 0.5, 0.01
    for deg in (0, 45, 90, 135, 180):
        beta = math.radians(deg)
        # the BEM mesh has no wells: compare like with like (wells=False)
        nl = NonlinearHydro(model, omega=np.array([w]), amplitude=np.array([a + 0j]), heading=beta, wells=False)
        f0 = nl.force(np.zeros(6), np.zeros(1, complex))
        fr = nl.force(np.zeros(6), np.array([a + 0j])) - f0  # Re(a X)
        fi = nl.force(np.zeros(6), np.array([1j * a])) - f0  # Re(i a X) = -a Im X
        X = (fr - 1j * fi) / a
        Xdb = ds.Froude_Krylov_force.sel(omega=w, wave_direction=beta, method="nearest").values
        for grp in (slice(0, 3), slice(3, 6)):
            scale = np.abs(Xdb[grp]).max()
            # 3 % (the issue's): the database is capytaine's one-point panel quadrature on the same mesh
            # clipped at z = 0 (here 3 points, P1).  Components below a quarter of their group's largest
            # come from cancellation (sway at head seas, yaw at beam seas: port/starboard or fore/aft
            # asymmetry, 1e-3-1e-2 of the largest) and are compared on the group's scale
            err = np.abs(X[grp] - Xdb[grp])
            assert np.all(err <= 0.03 * np.maximum(np.abs(Xdb[grp]), 0.25 * scale)), (name, deg, X[grp], Xdb[grp])
        assert nl.fallback_count == 0


# ----------------------------------------------------------------------------- fast vs reference
@pytest.mark.parametrize("name,depth,heading_deg,n_pose", [("dual_draft", None, 180, 5), ("dual_draft", None, 120, 2),
                                                           ("wtiv", None, 225, 2), ("dual_draft", 30.0, 150, 2)])
def test_fast_matches_reference(name, depth, heading_deg, n_pose, dual, wtiv):
    model = dual if name == "dual_draft" else wtiv
    if depth is not None:
        import dataclasses

        env = dataclasses.replace(model.vessel.environment, water_depth=depth)
        model = dataclasses.replace(model, vessel=dataclasses.replace(model.vessel, environment=env))
    wf = _sea(model, math.radians(heading_deg))
    nl = NonlinearHydro(model, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    lref = 0.5 * float(np.ptp(nl._tri_rest[..., 0]))
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(n_pose):
        x6 = _random_pose(rng)
        z = wf.phasors(rng.uniform(0.0, 3600.0))
        f = _scaled(nl.force(x6, z), lref)
        fr = _scaled(nl.force_reference(x6, z), lref)
        err = np.abs(f - fr).max() / np.linalg.norm(fr)
        worst = max(worst, err)
        # 0.5 % of the norm (buoyancy-dominated): the fast path's pressure is linear between vertices
        # (the reference's is exact at edge midpoints: O((k l)^2) of the dynamic pressure), the grid and
        # depth modes are ~1e-3 of it and the DEEP part is first order in the rotation; seen: ~1e-4
        assert err < 5e-3, (x6, f, fr)
    print(f"\n{name} depth {depth} heading {heading_deg}: worst |fast - ref| / |ref| = {worst:.1e}, "
          f"fallbacks {nl.fallback_count} of {n_pose}, exact points {nl.exact_point_count}")
    if name == "dual_draft" and depth is None and heading_deg == 180:
        assert nl.nb_deep > 0 and nl.fallback_count < n_pose  # the DEEP closed form + linearised FK was used


def test_deep_closed_form_equals_triangle_sum(dual):
    """rho g (G_z S1 + S2 a), rho g (G_z T1 + T2 a) vs the per-triangle midpoint sum of -p n, -p (r - G) x n."""
    nl = _calm(dual, band_depth_m=3.0)
    assert nl.nb_deep > 1000
    tri = nl._tri_rest[nl._deep_mask]
    w = nl._tri_w[nl._deep_mask]
    rg = nl.rho * nl.g
    for x6 in (np.zeros(6), np.array([1.0, -2.0, 0.7, 0.2, -0.05, 0.4])):
        R = rotation_matrix(*x6[3:])
        G = nl.G0 + x6[:3]
        t = G + (tri - nl.G0) @ R.T
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        nA = 0.5 * np.cross(b - a, c - a) * w[:, None]
        mids = np.stack([(a + b) / 2, (b + c) / 2, (c + a) / 2], axis=1)
        p = -rg * mids[..., 2]  # hydrostatic pressure (no clipping: the closed form integrates it everywhere)
        F = -np.einsum("kq,kj->j", p / 3.0, nA)
        M = -np.einsum("kq,kqj->j", p / 3.0, np.cross(mids - G, nA[:, None, :]))
        ref = np.concatenate([F, M])
        assert np.allclose(nl.deep_hydrostatic_force(x6), ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_fallback_when_deep_set_would_surface(dual):
    wf = _sea(dual, math.radians(90), hs=2.0, tp=8.0)
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    assert nl.nb_deep > 0
    z = wf.phasors(100.0)
    nl.force(np.array([0.0, 0.0, 0.2, 0.02, 0.0, 0.0]), z)
    assert nl.fallback_count == 0
    x6 = np.array([0.0, 0.0, 0.0, math.radians(40.0), 0.0, 0.0])  # the bilge and bottom come out of the water
    f = nl.force(x6, z)
    assert nl.fallback_count == 1
    fr = nl.force_reference(x6, z)
    lref = 0.5 * float(np.ptp(nl._tri_rest[..., 0]))
    # as in test_fast_matches_reference (the whole hull now goes through the band path)
    assert np.abs(_scaled(f - fr, lref)).max() < 5e-3 * np.linalg.norm(_scaled(fr, lref))


def test_points_outside_the_tables_are_exact(dual):
    """A tight s-grid margin and a shallow depth table: the points beyond them use the exact sums."""
    wf = _sea(dual, math.radians(150), hs=2.0, tp=8.0)
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading, s_margin_m=1.0,
                        z_bottom_m=-6.0, band_depth_m=3.0)
    x6 = np.array([0.5, -1.0, -0.8, math.radians(6.0), math.radians(1.0), math.radians(12.0)])
    z = wf.phasors(50.0)
    f = nl.force(x6, z)
    assert nl.exact_point_count > 20  # band vertices below -6 m (heel, heave), the yawed ends off the grid
    fr = nl.force_reference(x6, z)
    lref = 0.5 * float(np.ptp(nl._tri_rest[..., 0]))
    # as in test_fast_matches_reference
    assert np.abs(_scaled(f - fr, lref)).max() < 5e-3 * np.linalg.norm(_scaled(fr, lref))


def test_grid_and_depth_mode_errors(dual):
    """Elevation and pressure from the fast path's tables vs the exact sums at random points."""
    wf = _sea(dual, math.radians(160))
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    rng = np.random.default_rng(3)
    x6 = np.array([5.0, -3.0, 0.5, 0.05, 0.01, 0.03])
    z = wf.phasors(1234.5)
    G = nl.G0 + x6[:3]
    n = 4000
    pts = np.column_stack([G[0] + rng.uniform(-90, 90, n), G[1] + rng.uniform(-25, 25, n),
                           rng.uniform(nl.z_bottom_m, 3.0, n)])
    eta_f, p_f = nl.field_fast(x6, z, pts)
    eta_r, p_r = nl.field_reference(z, pts)
    sigma = math.sqrt(0.5 * np.sum(np.abs(wf.amplitude) ** 2))
    e_eta = np.abs(eta_f - eta_r)
    # linear interpolation at lambda_min / 12: bound sum |A_i| (k_i h)^2 / 8; in a JONSWAP sea the short
    # components are small, so ~1e-3 sigma
    bound = float(np.sum(np.abs(wf.amplitude) * (nl.k * nl.grid_spacing_m) ** 2 / 8))
    assert e_eta.max() <= bound + 1e-5
    assert np.sqrt(np.mean(e_eta ** 2)) < 3e-3 * sigma
    rg = nl.rho * nl.g
    dyn = (p_r + rg * np.minimum(pts[:, 2], 0.0)) / rg  # dynamic head, m (above z = 0: eta - z)
    e_p = np.abs(p_f - p_r) / rg
    # depth modes: RMS 2e-3 of the amplitude-weighted dynamic pressure (BASIS_TOL) + the s-interpolation
    assert np.sqrt(np.mean(e_p ** 2)) < 5e-3 * np.sqrt(np.mean(dyn ** 2))
    print(f"\neta error max {e_eta.max() * 1e3:.2f} mm (bound {bound * 1e3:.1f} mm), "
          f"RMS {np.sqrt(np.mean(e_eta ** 2)) * 1e3:.2f} mm, sigma_eta {sigma:.2f} m; pressure head error "
          f"RMS {np.sqrt(np.mean(e_p ** 2)) * 1e3:.2f} mm, max {e_p.max() * 1e3:.2f} mm")


def test_bad_arguments(dual):
    with pytest.raises(ValueError, match="one complex amplitude per frequency"):
        NonlinearHydro(dual, omega=np.array([0.5, 0.6]), amplitude=np.zeros(1, complex), heading=0.0)
    nl = _calm(dual)
    with pytest.raises(ValueError, match="components"):
        nl.force(np.zeros(6), np.zeros(3, complex))
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        nl.force(np.zeros(5), np.zeros(1, complex))


# ----------------------------------------------------------------------------- issue 17: the fast path's parts
def test_partial_grid_gives_the_full_grid_force(dual):
    """The s-grid is computed only where the hull spans at the pose: the force is that of the full grid
    (the same columns, the same arithmetic; the bounds taken from the partial grid are only tighter)."""
    from vtwin.hydro.nonlinear import _IP_FULL_GRID

    for heading_deg in (90, 160):
        wf = _sea(dual, math.radians(heading_deg))
        nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
        ip = nl._arg("ip")
        rng = np.random.default_rng(heading_deg)
        for _ in range(6):
            x6 = _random_pose(rng)
            z = wf.phasors(rng.uniform(0.0, 3600.0))
            f = nl.force(x6, z)
            ip[_IP_FULL_GRID] = 1
            try:
                f_full = nl.force(x6, z)
            finally:
                ip[_IP_FULL_GRID] = 0
            assert np.allclose(f, f_full, rtol=0, atol=1e-9 * np.linalg.norm(f_full)), (heading_deg, x6)


def test_band_buckets_partition_the_band_vertices(dual):
    """8 buckets (hull side x length quarter), each sorted by rest z, then the DEEP-only vertices."""
    wf = _sea(dual, math.radians(120))
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    BS, BB, VT, ip = nl._arg("BS"), nl._arg("BB"), nl._arg("VT"), nl._arg("ip")
    assert BS[0] == 0 and BS[-2] == ip[0] and BS[-1] == ip[1] and np.all(np.diff(BS) >= 0)
    for b in range(len(BS) - 1):
        seg = VT[:, BS[b]:BS[b + 1]]
        if seg.shape[1]:
            assert np.all(np.diff(seg[2]) >= 0)  # rest z ascending: the dry part is one tail
            assert np.all(seg.min(axis=1) >= BB[b, 0::2] - 1e-12) and np.all(seg.max(axis=1) <= BB[b, 1::2] + 1e-12)
    assert np.count_nonzero(np.diff(BS[:-1])) >= 6  # the band really is split (both sides, several quarters)


def test_profile_stop_and_counts(dual):
    from vtwin.hydro.nonlinear import PROFILE_STAGES

    wf = _sea(dual, math.radians(90), hs=3.0)
    nl = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    x6 = np.array([0.1, 0.2, 0.1, 0.04, 0.01, 0.0])
    z = wf.phasors(77.0)
    full = nl.force(x6, z)
    assert nl.profile_counts[0] > 0 and nl.profile_counts[1] > 0
    nl.set_profile_stop(1)
    out = np.full(6, np.nan)
    nl_force_kernel(x6, z, out, np.zeros(4, np.int64), *nl.kernel_args)
    assert np.all(np.isnan(out))  # stopped after the wave field: nothing written
    nl.set_profile_stop(0)
    assert np.array_equal(nl.force(x6, z), full)
    with pytest.raises(ValueError, match="stage must be"):
        nl.set_profile_stop(len(PROFILE_STAGES) + 1)


def test_prismatic_mesh_is_the_same_surface(dual, wtiv):
    """Longer panels along x only where the hull is a prism between two stations: the same surface
    (volume, and the hydrostatic force at poses, to rounding), fewer triangles in beam seas, the BEM
    mesh in head seas and with prismatic_step_m=None."""
    from vtwin.hydro.hull import hull_mesh

    for model in (dual, wtiv):
        v = model.vessel
        ps = v.hydro.panel_size
        bem, long_ = hull_mesh(v), hull_mesh(v, prismatic_step=3 * ps)
        assert len(long_.faces) < 0.85 * len(bem.faces)
        assert long_.enclosed_volume() == pytest.approx(bem.enclosed_volume(), rel=1e-12)
        same = hull_mesh(v, prismatic_step=ps)  # a step no longer than the panel: the BEM mesh itself
        assert np.array_equal(same.vertices, bem.vertices) and np.array_equal(same.faces, bem.faces)
        calm = dict(omega=np.array([0.5]), amplitude=np.zeros(1, complex))
        beam = NonlinearHydro(model, heading=math.radians(90), **calm)
        ref = NonlinearHydro(model, heading=math.radians(90), prismatic_step_m=None, **calm)
        head = NonlinearHydro(model, heading=math.pi, **calm)
        assert beam.prismatic_step_m == pytest.approx(3 * ps) and beam.nb_triangles < ref.nb_triangles
        assert head.nb_triangles == ref.nb_triangles and head.prismatic_step_m == pytest.approx(ps)
        for x6 in (np.zeros(6), np.array([0.3, -0.2, 0.4, math.radians(8), math.radians(1.5), math.radians(3)])):
            a = ref.force_reference(x6, np.zeros(1, complex))
            b = beam.force_reference(x6, np.zeros(1, complex))
            assert np.allclose(a, b, rtol=0, atol=1e-9 * abs(a[2]) * 100)  # forces, and moments up to 100 m


def test_prismatic_mesh_fast_path_against_the_bem_mesh_reference(dual):
    """Beam seas: the fast path on the longer midbody panels against the reference on the BEM mesh
    is as accurate as the fast path on the BEM mesh (within 1.5x, or 1e-4 of the norm)."""
    wf = _sea(dual, math.radians(90))
    ref = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading, prismatic_step_m=None)
    fast = NonlinearHydro(dual, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    assert fast.nb_triangles < ref.nb_triangles
    lref = 0.5 * float(np.ptp(ref._tri_rest[..., 0]))
    rng = np.random.default_rng(17)
    for _ in range(3):
        x6 = _random_pose(rng)
        z = wf.phasors(rng.uniform(0.0, 3600.0))
        fr = _scaled(ref.force_reference(x6, z), lref)
        e_bem = np.abs(_scaled(ref.force(x6, z), lref) - fr).max() / np.linalg.norm(fr)
        e_long = np.abs(_scaled(fast.force(x6, z), lref) - fr).max() / np.linalg.norm(fr)
        assert e_long <= max(1.5 * e_bem, 1e-4), (x6, e_long, e_bem)
