"""Database frames: a database solved in another frame, about another point, transforms into ours."""

import numpy as np
import pytest
import yaml

from vtwin.hydro import bem, hydrodb
from vtwin.hydro.model import bem_arguments, build_model, checked_database, load_database

from conftest import BOX


def test_wavenumber_dispersion():
    w = np.array([0.2, 0.5, 1.5])
    np.testing.assert_allclose(hydrodb.wavenumber(w, 9.81, np.inf), w ** 2 / 9.81)
    k = hydrodb.wavenumber(w, 9.81, 20.0)
    np.testing.assert_allclose(9.81 * k * np.tanh(20.0 * k), w ** 2, rtol=1e-12)


@pytest.fixture(scope="module")
def two_frames(tmp_path_factory):
    """The box solved (a) in the hydro frame about its CoG and (b) in a frame whose origin sits at
    the aft perpendicular on the waterline, about that origin."""
    doc = dict(BOX)
    doc["hydrodynamics"] = {"omega_rad_s": [0.3, 0.6, 0.9, 1.2], "wave_directions_deg": [0, 45, 90, 135, 180],
                            "panel_size_m": 4.0}
    p = tmp_path_factory.mktemp("frames") / "box.yaml"
    p.write_text(yaml.safe_dump(doc))
    model = build_model(p)
    a = bem_arguments(model)
    ds_a = bem.solve(progress=False, **a)
    origin_body = np.array([0.0, 0.0, 5.0])  # AP, centreline, waterline (draft 5 m)
    s = model.to_hydro(origin_body)  # that origin in the hydro frame
    b = dict(a, mesh=a["mesh"].transformed(np.eye(3), -s), rotation_center=np.zeros(3))
    ds_b = bem.solve(progress=False, **b)
    return model, ds_a, ds_b, s, p, origin_body


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_transform_matches_capytaine_in_the_other_frame(two_frames):
    model, ds_a, ds_b, s, _, _ = two_frames
    ds_t = hydrodb.transformed(ds_b, origin_shift=s, rotation_center=model.cog_hydro)
    for name in ("added_mass", "radiation_damping"):
        a, t = ds_a[name].values, ds_t[name].values
        scale = np.sqrt(np.abs(np.einsum("wii->wi", a))[:, :, None] * np.abs(np.einsum("wii->wi", a))[:, None, :])
        # both are the same BEM problem on the same panels: only round-off differs
        assert np.max(np.abs(t - a) / np.maximum(scale, 1e-9)) < 1e-6, name
    xa, xt = ds_a.excitation_force.values, ds_t.excitation_force.values
    assert np.max(np.abs(xt - xa)) / np.max(np.abs(xa)) < 1e-6


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_vessel_file_database_with_origin(two_frames, tmp_path):
    """A database named in the vessel file, with its frame origin given, loads about our CoG."""
    model, ds_a, ds_b, s, p, origin_body = two_frames
    db = tmp_path / "other.nc"
    hydrodb.save(ds_b, db)
    doc = yaml.safe_load(p.read_text())
    doc["hydrodynamics"]["database"] = str(db)
    doc["hydrodynamics"]["database_origin_m"] = origin_body.tolist()
    q = tmp_path / "box_db.yaml"
    q.write_text(yaml.safe_dump(doc))
    m = build_model(q)
    ds = load_database(m, build=False)
    np.testing.assert_allclose(ds.excitation_force.values, ds_a.excitation_force.values,
                               atol=1e-6 * np.max(np.abs(ds_a.excitation_force.values)))
    np.testing.assert_allclose(np.asarray(ds.attrs["rotation_center"]), m.cog_hydro)


def test_wamit_files_end_to_end(two_frames, tmp_path, capsys):
    """A design office's WAMIT run (here: written from the other-frame solve) imported with
    `vtwin import-wamit` and named in the vessel file gives the twin's own RAOs."""
    from vtwin.cli import main
    from vtwin.dynamics.response import compute_rao
    from vtwin.hydro.wamit import write_wamit

    model, ds_a, ds_b, s, p, origin_body = two_frames
    write_wamit(ds_b, tmp_path / "office")
    nc = tmp_path / "office.nc"
    assert main(["import-wamit", str(tmp_path / "office"), "--out", str(nc), "--rho", "1025",
                 "--g", "9.81", "--rotation-center-m", "0", "0", "0"]) == 0
    printed = capsys.readouterr().out
    # an import is checked as it is read: this 4-frequency, 4 m-panel database fails (its A_inf cannot be
    # judged from 0.3-1.2 rad/s, its damping matrix is indefinite at 0.9 rad/s), and says so
    assert "checks: FAILED" in printed and "a_inf" in printed and "damping_psd" in printed, printed
    doc = yaml.safe_load(p.read_text())
    doc["hydrodynamics"].update(database=str(nc), database_origin_m=origin_body.tolist())
    q = tmp_path / "office.yaml"
    q.write_text(yaml.safe_dump(doc))
    m = build_model(q)
    ds = load_database(m, build=False)
    heading = [np.radians(135.0)]
    xi_office = compute_rao(m, ds, headings=heading).xi
    xi_twin = compute_rao(model, checked_database(model, ds_a, "twin"), headings=heading).xi  # the same repair
    # WAMIT text files carry 10 significant digits
    np.testing.assert_allclose(xi_office, xi_twin, rtol=1e-6, atol=1e-8 * np.max(np.abs(xi_twin)))
