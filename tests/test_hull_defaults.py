"""Default BEM settings from the hull (vtwin.hydro.bem_settings), database checks (vtwin.hydro.hydrocheck),
and the refusals of impossible settings before any memory is spent."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vtwin.hydro import bem_settings as bs
from vtwin.hydro import hydrocheck, hydrodb
from vtwin.base.errors import VesselFileError
from vtwin.hydro.model import SHIPPED_DIR, build_model, hydro_command, load_database
from vtwin.hydro.vessel import parse_vessel

ROOT = Path(__file__).resolve().parents[1]

BARGE = {
    "schema": "vessel/1", "name": "barge_120", "description": "box barge 120 x 36 x 16 m", "source": "test",
    "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": 9.81, "water_depth_m": float("inf")},
    "hull": {"box": {"length_m": 120.0, "breadth_m": 36.0, "depth_m": 16.0, "bilge_radius_m": 0.0}},
    "loading": {"draft_m": 7.0, "cog_m": [60.0, 0.0, 14.9], "radii_of_gyration_m": [12.6, 33.0, 34.0],
                "free_dofs": ["sway", "heave", "roll"]},
    "mooring": {"horizontal_stiffness": {"surge_N_m": 0.0, "sway_N_m": 2.0e5, "yaw_N_m_rad": 0.0}},
    "points": {"bow": [120.0, 0.0, 16.0]},
}


def scaled(doc: dict, s: float, depth: float = float("inf")) -> dict:
    """The barge at scale 1:s (Froude: lengths / s), in water ``depth`` m deep."""
    d = copy.deepcopy(doc)
    d["name"] = f"{doc['name']}_1_{s:g}"
    d["environment"]["water_depth_m"] = depth
    d["hull"]["box"] = {k: v / s for k, v in doc["hull"]["box"].items()}
    d["loading"]["draft_m"] = doc["loading"]["draft_m"] / s
    d["loading"]["cog_m"] = [c / s for c in doc["loading"]["cog_m"]]
    d["loading"]["radii_of_gyration_m"] = [c / s for c in doc["loading"]["radii_of_gyration_m"]]
    d["mooring"]["horizontal_stiffness"]["sway_N_m"] = doc["mooring"]["horizontal_stiffness"]["sway_N_m"] / s ** 2
    d["points"] = {k: [c / s for c in v] for k, v in doc["points"].items()}
    return d


# ----------------------------------------------------------------------------- settings
def test_default_grid_scales_with_froude():
    """A 1:50 model gets the same grid in wavenumber, so frequencies sqrt(50) = 7.07x higher, and panels 50x smaller."""
    full = parse_vessel(BARGE)
    model = parse_vessel(scaled(BARGE, 50.0))
    assert set(full.hydro.auto) == {"omega", "panel_size"}
    np.testing.assert_allclose(model.hydro.omega / full.hydro.omega, math.sqrt(50.0), rtol=1e-12)
    assert model.hydro.panel_size == pytest.approx(full.hydro.panel_size / 50.0, rel=1e-12)
    # the full-scale barge: 0.10-1.87 rad/s, close to the hand-made 0.1-2.0 rad/s of the reference vessels
    assert 0.08 < full.hydro.omega[0] < 0.13 and 1.6 < full.hydro.omega[-1] < 2.2


def test_panel_size_respects_capytaine_wavelength_rule():
    """The largest hull panel (p x p/2, radius 0.56 p) stays below lambda/8 at the highest frequency."""
    for doc in (BARGE, scaled(BARGE, 30.0, depth=1.0)):
        v = parse_vessel(doc)
        k = hydrodb.wavenumber(v.hydro.omega[-1], 9.81, v.environment.water_depth)
        lam = 2 * math.pi / float(k)
        assert 0.5 * math.hypot(v.hydro.panel_size, v.hydro.panel_size / 2) <= lam / 8 * 1.0001


def test_finite_depth_grid_respects_green_function_limit():
    """capytaine fails for k h < 0.1 in finite depth: the default grid starts at k h = 0.15."""
    v = parse_vessel(scaled(BARGE, 40.0, depth=1.0))
    k = hydrodb.wavenumber(v.hydro.omega, 9.81, 1.0)
    assert k.min() * 1.0 == pytest.approx(bs.KH_MIN, rel=1e-6)
    assert any("finite-depth" in n for n in v.hydro.notes)


def test_explicit_settings_are_kept():
    doc = copy.deepcopy(BARGE)
    doc["hydrodynamics"] = {"omega_rad_s": {"min": 0.2, "max": 1.5, "n": 12}, "panel_size_m": 5.0}
    v = parse_vessel(doc)
    assert v.hydro.auto == () and v.hydro.panel_size == 5.0 and v.hydro.omega.size == 12


@pytest.mark.parametrize("hydro, what", [
    ({"panel_size_m": 1.0e-6}, "panel_size_m"),
    ({"panel_size_m": 0.2}, "panel_size_m"),
    ({"omega_rad_s": {"min": 0.1, "max": 2.0, "n": 1000000}}, "omega_rad_s.n"),
    ({"omega_rad_s": list(np.linspace(0.1, 2.0, 5000))}, "omega_rad_s"),
    ({"omega_rad_s": {"min": 0.1, "max": 2.0, "n": 20, "refine": [0.3, 0.5, 1e6]}}, "refine"),
])
def test_impossible_settings_are_refused_before_memory_is_spent(hydro, what, monkeypatch):
    """Refused while the file is read, before any mesh exists (the 1e-6 m panel used to grow to 11.8 GB)."""
    import vtwin.hydro.hull

    def no_mesh(*args, **kwargs):
        raise AssertionError("a mesh was built for settings that should have been refused")

    monkeypatch.setattr(vtwin.hydro.hull, "offsets_mesh", no_mesh)
    monkeypatch.setattr(vtwin.hydro.hull, "box_mesh", no_mesh)
    doc = copy.deepcopy(BARGE)
    doc["hydrodynamics"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in hydro.items()}
    with pytest.raises(VesselFileError) as e:
        build_model(parse_vessel(doc))
    assert what in str(e.value)


def test_impossible_panel_size_on_the_command_line(write_vessel):
    doc = copy.deepcopy(BARGE)
    doc["hydrodynamics"] = {"panel_size_m": 1.0e-6}
    path = write_vessel(doc)
    res = subprocess.run([sys.executable, "-m", "vtwin.cli", "hydro", str(path)], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert res.returncode == 2
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "panel_size_m" in lines[0] and "limit" in lines[0], res.stderr


def test_hint_is_a_command_that_runs(write_vessel, tmp_path, monkeypatch):
    """The error of a missing database names the vessel file, not its name."""
    monkeypatch.setenv("VTWIN_CACHE_DIR", str(tmp_path / "cache"))
    path = write_vessel(BARGE)
    m = build_model(path)
    assert hydro_command(m) == f"vtwin hydro {path}"
    assert hydro_command(build_model("wtiv")) == "vtwin hydro wtiv"
    with pytest.raises(Exception) as e:
        load_database(m, build=False)
    assert f"vtwin hydro {path}" in str(e.value)


# ----------------------------------------------------------------------------- checks
def _shipped():
    return sorted(p for p in SHIPPED_DIR.glob("*.nc") if not p.name.endswith("-fs.nc"))


def test_shipped_databases_pass_the_checks():
    assert len(_shipped()) == 3
    for p in _shipped():
        rep = hydrocheck.check(hydrodb.load(p))
        assert rep["ok"], (p.name, rep["bad_frequencies"], {k: c.get("ok") for k, c in rep["checks"].items()})
        # Haskind's relation holds to a few per cent in the median on these hulls (measured 0.96-1.06)
        for dof, h in rep["checks"]["haskind"]["per_dof"].items():
            assert abs(h["median_ratio"] - 1) < 0.08, (p.name, dof, h)


def _with(ds, **changes):
    out = ds.copy(deep=True)
    for var, (k, i, value) in changes.items():
        out[var].values[k, i, i] = value
    return out


def test_negative_damping_and_spikes_are_found_and_dropped():
    ds = hydrodb.load(_shipped()[-1])  # wtiv
    om = ds.omega.values
    k = int(np.argmin(np.abs(om - 1.2)))
    b33 = float(ds.radiation_damping.values[k, 2, 2])
    bad = _with(ds, radiation_damping=(k, 2, -0.3 * b33))
    rep = hydrocheck.check(bad)
    assert not rep["ok"] and not rep["checks"]["damping_diagonal"]["ok"]
    assert [b["omega_rad_s"] for b in rep["bad_frequencies"]] == [pytest.approx(om[k])]
    fixed = hydrocheck.repaired(bad, source="wtiv")
    assert fixed.sizes["omega"] == om.size - 1 and float(om[k]) not in fixed.omega.values
    notes = hydrocheck.notes_of(fixed)
    assert any("dropped" in n and "heave" in n and f"{om[k]:.4g}" in n for n in notes), notes
    assert json.loads(fixed.attrs["quality"])["after_repair"]["ok"]
    # a narrow spike of added mass (an irregular frequency) is found; a smooth database has none
    a44 = float(ds.added_mass.values[k, 3, 3])
    spiky = _with(ds, added_mass=(k, 3, 1.6 * a44))
    found = hydrocheck.check(spiky)["checks"]["spikes"]["found"]
    assert [f["series"] for f in found] == ["A_roll"] and found[0]["omega_rad_s"] == pytest.approx(om[k])


def test_haskind_relation_detects_a_wrong_excitation_scale():
    ds = hydrodb.load(_shipped()[-1])
    wrong = ds.copy(deep=True)
    wrong["excitation_force"] = wrong["excitation_force"] * 1.5  # e.g. a WAMIT import with the wrong ULEN
    rep = hydrocheck.check(wrong)
    assert rep["checks"]["haskind"]["ok"] is False and not rep["ok"]
    assert rep["checks"]["haskind"]["per_dof"]["heave"]["median_ratio"] == pytest.approx(2.25, rel=0.08)


def test_haskind_skipped_with_one_direction():
    ds = hydrodb.load(_shipped()[-1])
    one = ds.isel(wave_direction=[int(np.argmin(np.abs(ds.wave_direction.values - np.pi / 2)))])
    rep = hydrocheck.check(one)
    assert rep["checks"]["haskind"]["ok"] is None and "directions" in rep["checks"]["haskind"]["skipped"]


def test_kramers_kronig_of_an_analytic_damping():
    """B(w) = b w^2 / ((w^2 - 1)^2 + w^2): A(w) - A_inf from the relation against its closed form.

    That B is the damping of the rational K(s) = b s / (s^2 + s + 1), whose added mass is
    A(w) - A_inf = Im K(i w) / w = b (1 - w^2) / ((1 - w^2)^2 + w^2).  The grid ends at 6 rad/s, where B
    continues as w^-2, not the w^-3 the tail assumes: that costs about 1 % of the peak.
    """
    w = np.linspace(0.05, 6.0, 200)
    b = w ** 2 / ((w ** 2 - 1) ** 2 + w ** 2)
    exact = (1 - w ** 2) / ((1 - w ** 2) ** 2 + w ** 2)
    kk = hydrocheck.kramers_kronig_a(w, b)
    assert np.max(np.abs(kk - exact)) < 0.03 * np.max(np.abs(exact))


def test_one_direction_database_gives_finite_excitation():
    """A database solved for beam seas only (2-D basin tests, many WAMIT runs): no division by zero."""
    from vtwin.dynamics.response import excitation_at

    ds = hydrodb.load(_shipped()[-1])
    one = ds.isel(wave_direction=[int(np.argmin(np.abs(ds.wave_direction.values - np.pi / 2)))])
    x = excitation_at(one, np.pi / 2)
    assert np.all(np.isfinite(x)) and np.allclose(x, one.excitation_force.values[:, 0])
    xm = excitation_at(one, 3 * np.pi / 2)  # the mirror image (waves from port)
    assert np.allclose(np.abs(xm), np.abs(x))
    with pytest.raises(ValueError, match="outside"):
        excitation_at(one, np.pi)
