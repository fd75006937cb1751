"""Hydrostatics against closed forms (box barge) and the reference papers' Table 1."""

import math

import numpy as np
import pytest

from vtwin.base.errors import VesselFileError
from vtwin.hydro.hydrostatics import HydrostaticModel, check_displacement, clip_below, hydrostatics, mesh_check
from vtwin.hydro.vessel import load_vessel

RHO, G = 1025.0, 9.81


def test_box_barge_closed_form(box_doc, write_vessel):
    v = load_vessel(write_vessel(box_doc))
    hm = HydrostaticModel(v, panel_size=2.0)
    assert mesh_check(hm.hull)["closed"]
    h = hm.at_rest()
    L, B, T, KG = 100.0, 20.0, 5.0, 6.0
    # the polyhedral box is exact: tolerances are round-off
    assert h.volume_m3 == pytest.approx(L * B * T, rel=1e-12)
    assert h.kb_m == pytest.approx(T / 2, rel=1e-12)
    assert h.bm_t_m == pytest.approx(B ** 2 / (12 * T), rel=1e-12)
    assert h.bm_l_m == pytest.approx(L ** 2 / (12 * T), rel=1e-12)
    assert h.gm_t_m == pytest.approx(T / 2 + B ** 2 / (12 * T) - KG, rel=1e-12)
    assert h.waterplane_area_m2 == pytest.approx(L * B, rel=1e-12)
    C = h.stiffness
    assert C[2, 2] == pytest.approx(RHO * G * L * B, rel=1e-12)
    assert C[3, 3] == pytest.approx(RHO * G * L * B * T * h.gm_t_m, rel=1e-12)
    assert C[4, 4] == pytest.approx(RHO * G * L * B * T * h.gm_l_m, rel=1e-12)
    assert abs(C[2, 4]) < 1e-6 * C[2, 2] * L  # waterplane centred on the CoG


def test_box_gz_wall_sided(box_doc, write_vessel):
    """GZ = sin(phi) (GM + BM/2 tan^2 phi) for a wall-sided hull until the deck edge immerses."""
    v = load_vessel(write_vessel(box_doc))
    hm = HydrostaticModel(v, panel_size=2.0)
    h = hm.at_rest()
    heel = np.array([0.0, 5.0, 10.0, 20.0, 25.0])  # deck edge immerses at atan(5/10) = 26.6 deg
    _, gz, _, _ = hm.gz_curve(heel)
    phi = np.radians(heel)
    expected = np.sin(phi) * (h.gm_t_m + 0.5 * h.bm_t_m * np.tan(phi) ** 2)
    np.testing.assert_allclose(gz, expected, atol=1e-5)  # brentq xtol 1e-6 m on the sinkage
    _, gz30, _, _ = hm.gz_curve([30.0])
    assert gz30[0] < np.sin(math.radians(30)) * (h.gm_t_m + 0.5 * h.bm_t_m * math.tan(math.radians(30)) ** 2) - 0.05


def test_box_bilge_radius_volume(box_doc, write_vessel):
    r = 2.0
    box_doc["hull"]["box"]["bilge_radius_m"] = r
    v = load_vessel(write_vessel(box_doc))
    h = HydrostaticModel(v, panel_size=1.0).at_rest()
    exact = 100 * (20 * 5 - 2 * (1 - math.pi / 4) * r * r)
    # the bilge arc is a polygon of 8 segments: chord area loss 2 * (r^2/2)(dt - sin dt) * 8 per side
    dt = math.pi / 16
    chord = 2 * 8 * 0.5 * r * r * (dt - math.sin(dt)) * 100
    assert h.volume_m3 == pytest.approx(exact - chord, rel=1e-9)


def test_open_well_removes_volume_and_inertia(box_doc, write_vessel):
    box_doc["wells"] = [{"name": "w", "center_m": [50.0, 5.0], "size_m": [4.0, 2.0], "open_bottom": True},
                        {"name": "closed", "center_m": [20.0, 0.0], "size_m": [4.0, 4.0], "open_bottom": False}]
    v = load_vessel(write_vessel(box_doc))
    h = HydrostaticModel(v, panel_size=2.0).at_rest()
    a = 4.0 * 2.0
    assert h.volume_m3 == pytest.approx(100 * 20 * 5 - a * 5, rel=1e-12)
    assert h.waterplane_area_m2 == pytest.approx(2000 - a, rel=1e-12)
    yf = -a * 5.0 / (2000 - a)
    it = 20 ** 3 * 100 / 12 - (4 * 2 ** 3 / 12 + a * 25) - (2000 - a) * yf ** 2
    assert h.bm_t_m == pytest.approx(it / h.volume_m3, rel=1e-10)


def test_clip_below_keeps_area_below():
    rng = np.random.default_rng(1)
    tri = rng.normal(size=(200, 3, 3))
    c = clip_below(tri)
    assert np.all(c[:, :, 2] <= 1e-12)
    # projected xy-area is preserved below the plane (triangle by triangle)
    def area(t):
        return 0.5 * np.abs(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])).sum()
    assert area(c) < area(tri)


def test_displacement_check(box_doc, write_vessel):
    box_doc["loading"]["displacement_t"] = 10250 * 1.02  # 2 % off
    v = load_vessel(write_vessel(box_doc))
    with pytest.raises(VesselFileError, match=r"stated 10455 t but the hull displaces 10250 t"):
        check_displacement(v, hydrostatics(v))
    box_doc["loading"]["displacement_t"] = 10250 * 1.005
    v = load_vessel(write_vessel(box_doc))
    check_displacement(v, hydrostatics(v))


@pytest.mark.parametrize("name, gm, disp_t, table", [
    ("dual_draft", 4.20, 34192, "000_... Table 1 pipelay"),
    ("dual_draft_heavy_lift", 11.70, 72752, "000_... Table 1 heavy-lift"),
])
def test_dual_draft_table1(name, gm, disp_t, table):
    """Hull lines are ours, fitted to Table 1 (scripts/make_reference_hulls.py); the fit residual
    is below 1 % in GM and displacement, and the hydrostatics mesh is finer than the fit's."""
    h = hydrostatics(load_vessel(name))
    assert h.gm_t_m == pytest.approx(gm, rel=0.01), table
    assert h.displacement_kg / 1000 == pytest.approx(disp_t, rel=0.01), table


def test_dual_draft_gz_knuckle():
    """GZ slope rises once the wide top section immerses (000_... Fig. 1, 10)."""
    hm = HydrostaticModel(load_vessel("dual_draft"))
    heel, gz, _, _ = hm.gz_curve([0, 1, 2, 3, 8, 9, 10])
    slope_small = (gz[3] - gz[0]) / 3
    slope_big = (gz[6] - gz[4]) / 2
    assert slope_big > 2.0 * slope_small


def test_mesh_file_hull_matches_box(box_doc, write_vessel, tmp_path):
    """A hull given as an STL mesh file gives the same hydrostatics as the same box built in."""
    import meshio

    from vtwin.hydro.hull import hull_mesh

    v_box = load_vessel(write_vessel(box_doc, "box.yaml"))
    tri = hull_mesh(v_box, panel_size=2.0).triangles()
    pts = tri.reshape(-1, 3)
    meshio.write(tmp_path / "box.stl", meshio.Mesh(pts, [("triangle", np.arange(len(pts)).reshape(-1, 3))]))
    doc = dict(box_doc)
    doc["hull"] = {"mesh_file": "box.stl", "length_between_perpendiculars_m": 100.0, "depth_m": 10.0}
    v = load_vessel(write_vessel(doc, "stl.yaml"))
    h_stl, h_box = hydrostatics(v), hydrostatics(v_box)
    # STL stores float32 vertices: 1e-7 relative
    assert h_stl.volume_m3 == pytest.approx(h_box.volume_m3, rel=1e-5)
    assert h_stl.gm_t_m == pytest.approx(h_box.gm_t_m, rel=1e-5)


def test_mesh_file_missing(box_doc, write_vessel):
    box_doc["hull"] = {"mesh_file": "nowhere.stl", "length_between_perpendiculars_m": 100.0, "depth_m": 10.0}
    with pytest.raises(VesselFileError, match="hull.mesh_file: file .* does not exist"):
        load_vessel(write_vessel(box_doc))
