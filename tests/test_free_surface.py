"""Diffracted and radiated free-surface elevation at points (vtwin.hydro.bem.free_surface_elevation) and its use
in the relative wave elevation (vtwin.dynamics.relative_motion)."""

import math

import numpy as np
import pytest

from test_bem import box
from vtwin.hydro import bem

G = 9.81
RHO = 1025.0


@pytest.fixture(scope="module")
def wall_box():
    """A long deep box in beam seas: a near-vertical wall 40 m long, 8 m deep (kT = 3.3 at 2 rad/s)."""
    return box(length=40.0, beam=10.0, draft=8.0, height=12.0, resolution=(20, 5, 4))


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_short_waves_stand_in_front_of_a_wall_and_leave_a_shadow_behind(wall_box):
    """Beam seas travelling to +y: at the weather side (y = -5.3 m, mid-length) incident + diffracted
    approaches the standing wave 2 cos(k d) of a perfect reflection (k d = 0.12: 1.99); in the lee
    (y = +5.3 m) the shadow. 15 % margin: 3-D ends and partial transmission under an 8 m draft."""
    om = np.array([1.5, 2.0])
    fs = bem.free_surface_elevation(wall_box, rotation_center=(0.0, 0.0, -2.0), omega=om,
                                    wave_directions=[math.pi / 2], points_xy=[[0.0, -5.3], [0.0, 5.3]],
                                    point_names=["weather", "lee"], progress=False)
    k = om ** 2 / G
    inc_w, inc_l = np.exp(-1j * k * 5.3), np.exp(1j * k * 5.3)
    tot_w = inc_w + fs.eta_diffraction.sel(point="weather").values[:, 0]
    tot_l = inc_l + fs.eta_diffraction.sel(point="lee").values[:, 0]
    assert np.abs(tot_w[1]) == pytest.approx(2.0, rel=0.15)
    assert np.all(np.abs(tot_w) > 1.6)
    assert np.all(np.abs(tot_l) < 0.6)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_radiated_wave_carries_the_radiation_damping_power(wall_box):
    """Energy: the radiated wave's flux through a circle of 400 m (kr = 26-41), (rho g / 2) c_g
    integral |eta|^2 r dtheta, equals the power (1/2) B w^2 of a unit motion amplitude.  15 %: the
    circle is not yet in the far field (measured 0.94-1.11 over the six DOF at 0.8 and 1 rad/s). A
    per-unit-velocity elevation would be off by w^2 = 0.64 at 0.8 rad/s."""
    om = np.array([0.8, 1.0])
    ds = bem.solve(wall_box, rotation_center=(0.0, 0.0, -2.0), omega=om, wave_directions=[math.pi / 2],
                   symmetric=False, progress=False)
    r = 400.0
    th = np.linspace(0.0, 2 * math.pi, 121)[:-1]
    fs = bem.free_surface_elevation(wall_box, rotation_center=(0.0, 0.0, -2.0), omega=om,
                                    wave_directions=[math.pi / 2], points_xy=np.c_[r * np.cos(th), r * np.sin(th)],
                                    progress=False)
    for i, w in enumerate(om):
        for j in range(6):
            b = float(ds.radiation_damping.values[i, j, j])
            if b <= 0.0:
                continue
            eta = fs.eta_radiation.values[i, j]
            flux = RHO * G / 2 * (G / (2 * w)) * np.sum(np.abs(eta) ** 2) * r * (2 * math.pi / th.size)
            assert flux / (0.5 * b * w ** 2) == pytest.approx(1.0, abs=0.15), (w, j)


def test_free_surface_points_of_the_reference_vessels():
    from vtwin.hydro.model import build_model, free_surface_points

    p = free_surface_points(build_model("wtiv"))
    assert all(p[f"leg_{n}"]["xy"] is None for n in ("fwd_port", "fwd_stbd", "aft_port", "aft_stbd"))  # in wells
    # deck edge over the wall side at y = 25 m: evaluated 0.3 m out on the water
    assert p["deck_edge_port_mid"]["xy"] == pytest.approx([0.0, 25.3], abs=1e-9)
    d = free_surface_points(build_model("dual_draft"))
    # the sponson underside lies 5.3 m outboard of the 18.2 m half-breadth waterline: on the water as it is
    assert d["sponson_underside_port_mid"]["why"] == "on the water"


def test_scattered_rao_interpolates_the_database_exactly_at_its_nodes():
    """At a database frequency and direction, scattered_elevation_rao returns eta_diffraction +
    sum_j eta_radiation_j xi_j of that node (the interpolation is exact there); between directions it
    stays between the neighbours' smooth parts."""
    import xarray as xr

    from vtwin.hydro.model import build_model
    from vtwin.dynamics.relative_motion import scattered_elevation_rao
    from vtwin.dynamics.response import RAO

    m = build_model("wtiv")
    om = np.array([0.5, 1.0])
    betas = np.radians([0.0, 90.0, 180.0, 270.0])
    rng = np.random.default_rng(2)
    diff = rng.normal(size=(2, 4, 1)) + 1j * rng.normal(size=(2, 4, 1))
    rad = rng.normal(size=(2, 6, 1)) + 1j * rng.normal(size=(2, 6, 1))
    xy = m.to_hydro(m.vessel.watch_points["deck_edge_bow"])[:2]
    fs = xr.Dataset({"eta_diffraction": (("omega", "wave_direction", "point"), diff),
                     "eta_radiation": (("omega", "radiating_dof", "point"), rad)},
                    coords={"omega": om, "wave_direction": betas, "point": ["deck_edge_bow"],
                            "point_x": ("point", [xy[0] + 0.3]), "point_y": ("point", [xy[1]]),
                            "rest_x": ("point", [xy[0]]), "rest_y": ("point", [xy[1]])})
    xi = rng.normal(size=(1, 2, 6)) + 1j * rng.normal(size=(1, 2, 6))
    rao = RAO(omega=om, directions=np.array([math.pi / 2]), xi=xi, viscous_damping=np.zeros((2, 6, 6)), model=m)
    got = scattered_elevation_rao(m, fs, rao, xy)
    expected = diff[:, 1, 0] + np.einsum("wd,wd->w", rad[:, :, 0], xi[0])
    assert got == pytest.approx(expected, abs=1e-12)
    assert scattered_elevation_rao(m, fs, rao, xy + 1.0) is None  # not a point of the database


def test_shipped_dual_draft_free_surface_raises_the_weather_side():
    """The shipped free-surface database of the Dual Draft vessel, beam seas from starboard (90 deg). The
    sponson underside lies d = 5.3 m outboard of the 18.2 m half-breadth waterline, so the weather side
    sees the standing wave of a wall, 2 |cos(k d)|: an antinode for k d < 0.8 (0.8-1.3 rad/s), where the
    relative elevation must rise above the undisturbed one, and a node at k d = pi/2 (1.7 rad/s). The lee
    side is in the shadow for waves shorter than the beam (1.0-2.0 rad/s, wavelength 15-62 m)."""
    from vtwin.hydro.model import build_model, free_surface_database, load_database
    from vtwin.dynamics.relative_motion import elevation_model, relative_elevation_rao
    from vtwin.dynamics.response import compute_rao

    m = build_model("dual_draft")
    fs = free_surface_database(m)
    assert fs is not None, "the shipped free-surface database of dual_draft is missing (vtwin hydro --free-surface)"
    assert "5 of 5" in elevation_model(m)
    ds = load_database(m, build=False)
    wp = m.vessel.watch_points

    def rel(name, om, fs):
        rao = compute_rao(m, ds, headings=[math.pi / 2], omega=om)
        return np.abs(relative_elevation_rao(m, rao, wp[name], fs=fs))

    anti, short = np.linspace(0.8, 1.3, 6), np.linspace(1.0, 2.0, 11)
    # measured 1.4-1.8x on the antinode band; 1.2 leaves room for the coarse 20-frequency database
    assert np.all(rel("sponson_underside_stbd_mid", anti, "auto") > 1.2 * rel("sponson_underside_stbd_mid", anti, False))
    # measured 0.02-0.5 of the undisturbed value in the shadow
    assert np.all(rel("sponson_underside_port_mid", short, "auto") < 0.6 * rel("sponson_underside_port_mid", short, False))
    node = rel("sponson_underside_stbd_mid", np.array([1.7, 1.8]), "auto")
    assert np.all(node < 0.6)  # the standing wave's node near k d = pi / 2
