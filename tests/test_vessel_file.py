"""Vessel-file validation: every defect is one clear error naming the key path."""

import math

import pytest

from vtwin.base.errors import VesselFileError
from vtwin.hydro.vessel import builtin_vessels, load_vessel


def test_reference_vessels_load():
    names = builtin_vessels()
    assert {"wtiv", "dual_draft", "dual_draft_heavy_lift"} <= set(names)
    for n in names:
        v = load_vessel(n)
        assert v.points and v.loading.draft_aft > 0


def test_box_loads(box_doc, write_vessel):
    v = load_vessel(write_vessel(box_doc))
    assert v.environment.water_depth == math.inf
    assert v.lpp == 100.0 and v.depth == 10.0


@pytest.mark.parametrize("mutate, path, words", [
    (lambda d: d["loading"].pop("cog_m"), "loading.cog_m", "required"),
    (lambda d: d["loading"].update(draft_m=12.0), "loading.draft_m", "out of range"),
    (lambda d: d["environment"].update(water_density_kg_m3=10), "environment.water_density_kg_m3", "kg/m^3"),
    (lambda d: d["environment"].update(water_depth_m=-5), "environment.water_depth_m", "out of range"),
    (lambda d: d["loading"].update(free_dofs=["heave", "rol"]), "loading.free_dofs[1]", "unknown DOF"),
    (lambda d: d["hull"].update(offsets={}), "hull", "exactly one"),
    (lambda d: d["loading"].update(radii_of_gyration_m=[1, 2]), "loading.radii_of_gyration_m", "3 numbers"),
    (lambda d: d.update(schema="vessel/0"), "schema", "vessel/1"),
    (lambda d: d["loading"].update(colour="red"), "loading.colour", "unknown key"),
    (lambda d: d.update(points={"bad name": [0, 0, 0]}), "points.bad name", "letters"),
    (lambda d: d.update(wells=[{"center_m": [1, 2], "size_m": [3, 0], "open_bottom": True}]),
     "wells[0].size_m", "> 0"),
    (lambda d: d["hull"].update(box={"length_m": 1, "breadth_m": 1, "depth_m": 1}), "hull.box.bilge_radius_m",
     "required"),
])
def test_bad_files_name_the_key(box_doc, write_vessel, mutate, path, words):
    mutate(box_doc)
    with pytest.raises(VesselFileError) as e:
        load_vessel(write_vessel(box_doc))
    assert e.value.path == path and words in str(e.value)


def test_offsets_shape_error(box_doc, write_vessel):
    box_doc["hull"] = {"offsets": {"stations_x_m": [0, 50, 100], "waterlines_z_m": [0, 10],
                                   "half_breadths_m": [[10, 10], [10, 10]]}}
    with pytest.raises(VesselFileError, match=r"shape \(2, 2\) does not match"):
        load_vessel(write_vessel(box_doc))


def test_invalid_yaml_reports_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("schema: vessel/1\nname: [unclosed\n")
    with pytest.raises(VesselFileError, match="line"):
        load_vessel(p)


def test_unknown_builtin_name():
    with pytest.raises(VesselFileError, match="not a built-in vessel"):
        load_vessel("no_such_vessel")


def test_cli_error_is_one_line(box_doc, write_vessel, capsys):
    from vtwin.cli import main
    box_doc["loading"]["draft_m"] = "deep"
    rc = main(["hydrostatics", str(write_vessel(box_doc))])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "loading.draft_m" in err and "Traceback" not in err
