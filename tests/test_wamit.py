"""Tests of vtwin.hydro.wamit: WAMIT numeric output import / export."""

import numpy as np
import pytest
import xarray as xr
from scipy import optimize

from vtwin.hydro import hydrodb
from vtwin.base.errors import HydroDatabaseError
from vtwin.hydro.wamit import read_wamit, write_wamit

RHO, G = 1025.0, 9.81


def _database(seed=0):
    """A database with asymmetric matrices and non-trivial phases (catches transposes / conjugation)."""
    rng = np.random.default_rng(seed)
    omega = np.array([0.3, 0.5, 0.8, 1.2])
    beta = np.radians([0.0, 90.0, 180.0])
    dofs = list(hydrodb.DOF_COORDS)
    mag = np.array([1e6, 1e6, 1e6, 1e9, 1e10, 1e10])
    scale = np.sqrt(np.outer(mag, mag))
    fk = (rng.normal(size=(4, 3, 6)) + 1j * rng.normal(size=(4, 3, 6))) * mag * 1e-3
    dif = (rng.normal(size=(4, 3, 6)) + 1j * rng.normal(size=(4, 3, 6))) * mag * 1e-3
    ds = xr.Dataset(
        {
            "added_mass": (("omega", "radiating_dof", "influenced_dof"), rng.normal(size=(4, 6, 6)) * scale),
            "radiation_damping": (("omega", "radiating_dof", "influenced_dof"),
                                  np.abs(rng.normal(size=(4, 6, 6))) * scale),
            "added_mass_inf": (("radiating_dof", "influenced_dof"), rng.normal(size=(6, 6)) * scale),
            "excitation_force": (("omega", "wave_direction", "influenced_dof"), fk + dif),
            "Froude_Krylov_force": (("omega", "wave_direction", "influenced_dof"), fk),
            "diffraction_force": (("omega", "wave_direction", "influenced_dof"), dif),
            "hydrostatic_stiffness": (("radiating_dof", "influenced_dof"), rng.normal(size=(6, 6)) * scale),
        },
        coords={"omega": omega, "wave_direction": beta, "radiating_dof": dofs, "influenced_dof": dofs},
        attrs={"rho": RHO, "g": G, "water_depth": np.inf, "rotation_center": np.zeros(3), "source": "test"},
    )
    return hydrodb.validate(ds)


@pytest.mark.parametrize("ulen", [1.0, 7.5])
def test_write_read_round_trip(tmp_path, ulen):
    ds = _database()
    files = write_wamit(ds, tmp_path / "body", ulen=ulen)
    assert set(files) == {"1", "3", "3fk", "3sc", "hst"}
    back = read_wamit(tmp_path / "body", rho=RHO, g=G, ulen=ulen, rotation_center=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(back.omega, ds.omega, rtol=1e-9)
    np.testing.assert_allclose(back.wave_direction, ds.wave_direction, rtol=1e-9, atol=1e-12)
    for name in ds.data_vars:
        np.testing.assert_allclose(back[name].values, ds[name].transpose(*back[name].dims).values,
                                   rtol=1e-8, atol=1e-8 * float(np.abs(ds[name]).max()), err_msg=name)
    np.testing.assert_array_equal(back.attrs["rotation_center"], [1.0, 2.0, 3.0])


def test_round_trip_through_netcdf(tmp_path):
    write_wamit(_database(), tmp_path / "b")
    ds = read_wamit(tmp_path / "b.1", rho=RHO, g=G)          # a file of the set works as prefix
    back = hydrodb.load(hydrodb.save(ds, tmp_path / "db.nc"))
    np.testing.assert_allclose(back.excitation_force, ds.excitation_force)


def test_ulen_changes_the_nondimensional_numbers_by_the_right_powers(tmp_path):
    ds = _database()
    write_wamit(ds, tmp_path / "a", ulen=1.0)
    write_wamit(ds, tmp_path / "b", ulen=2.0)
    r1 = np.loadtxt(tmp_path / "a.1", skiprows=36)              # skip the 4-column PER = 0 rows
    r2 = np.loadtxt(tmp_path / "b.1", skiprows=36)
    i, j = r1[:, 1].astype(int), r1[:, 2].astype(int)
    k = 3 + (i >= 4) + (j >= 4)
    np.testing.assert_allclose(r1[:, 3], r2[:, 3] * 2.0**k, rtol=1e-9)     # A: L^(3,4,5)
    np.testing.assert_allclose(r1[:, 4], r2[:, 4] * 2.0**k, rtol=1e-9)     # B: L^(3,4,5)
    h1, h2 = np.loadtxt(tmp_path / "a.hst"), np.loadtxt(tmp_path / "b.hst")
    np.testing.assert_allclose(h1[:, 2], h2[:, 2] * 2.0 ** (2 + (h1[:, 0] >= 4) + (h1[:, 1] >= 4)),
                               rtol=1e-9)                                  # C: L^(2,3,4)
    x1, x2 = np.loadtxt(tmp_path / "a.3"), np.loadtxt(tmp_path / "b.3")
    np.testing.assert_allclose(x1[:, 5], x2[:, 5] * 2.0 ** (2 + (x1[:, 2] >= 4)), rtol=1e-9)  # X: L^(2,3)


# --------------------------------------------------------------------------- hand-made files

ONE = """\
  -1.0  1  1  9.0
   0.0  1  1  0.5
   0.0  4  4  0.25
   0.0  1  5  0.125
  10.0  1  1  0.5   0.25
  10.0  4  4  0.25  0.5
  10.0  1  5  0.125 0.0625
   5.0  1  1  0.6   0.3
"""
THREE = """\
  10.0  180.0  3  2.0  30.0   1.7320508  1.0
  10.0  180.0  4  1.0 -90.0   0.0       -1.0
   5.0  180.0  3  1.0   0.0   1.0        0.0
   5.0   90.0  2  1.0  90.0   0.0        1.0
  10.0   90.0  2  1.0  90.0   0.0        1.0
"""
HST = """\
  3  3  1.5
  4  4  2.0
  3  5  -0.5
"""


def _write(tmp_path, one=ONE, three=THREE, hst=HST, name="tiny"):
    (tmp_path / f"{name}.1").write_text(one)
    (tmp_path / f"{name}.3").write_text(three)
    if hst is not None:
        (tmp_path / f"{name}.hst").write_text(hst)
    return tmp_path / name


def test_hand_made_files_dimensions_placement_and_conjugation(tmp_path):
    rho, g, L = 1000.0, 10.0, 2.0
    ds = read_wamit(_write(tmp_path), rho=rho, g=g, ulen=L)
    w10, w5 = 2 * np.pi / 10.0, 2 * np.pi / 5.0
    np.testing.assert_allclose(ds.omega, [w10, w5])            # sorted increasing
    am = ds.added_mass.sel(omega=w10)
    assert float(am.sel(radiating_dof="Surge", influenced_dof="Surge")) == pytest.approx(0.5 * rho * L**3)
    assert float(am.sel(radiating_dof="Roll", influenced_dof="Roll")) == pytest.approx(0.25 * rho * L**5)
    # A(I=1, J=5): force in surge due to pitch motion -> influenced Surge, radiating Pitch
    assert float(am.sel(radiating_dof="Pitch", influenced_dof="Surge")) == pytest.approx(0.125 * rho * L**4)
    assert float(am.sel(radiating_dof="Surge", influenced_dof="Pitch")) == 0.0     # missing -> 0
    b = ds.radiation_damping.sel(omega=w10)
    assert float(b.sel(radiating_dof="Surge", influenced_dof="Surge")) == pytest.approx(0.25 * rho * w10 * L**3)
    assert float(b.sel(radiating_dof="Pitch", influenced_dof="Surge")) == pytest.approx(0.0625 * rho * w10 * L**4)
    # PER = 0 is the infinite frequency; PER = -1 (zero frequency, 9.0) is skipped
    ainf = ds.added_mass_inf
    assert float(ainf.sel(radiating_dof="Surge", influenced_dof="Surge")) == pytest.approx(0.5 * rho * L**3)
    assert float(ainf.sel(radiating_dof="Roll", influenced_dof="Roll")) == pytest.approx(0.25 * rho * L**5)
    assert float(ainf.sel(radiating_dof="Pitch", influenced_dof="Surge")) == pytest.approx(0.125 * rho * L**4)
    # excitation: WAMIT 2.0 at +30 deg (e^{+iwt}) is 2.0 at -30 deg for us (e^{-iwt})
    np.testing.assert_allclose(ds.wave_direction, np.radians([90.0, 180.0]))
    x = ds.excitation_force.sel(omega=w10, wave_direction=np.pi)
    heave = complex(x.sel(influenced_dof="Heave"))
    assert abs(heave) == pytest.approx(2.0 * rho * g * L**2, rel=1e-7)
    assert np.degrees(np.angle(heave)) == pytest.approx(-30.0, abs=1e-5)
    roll = complex(x.sel(influenced_dof="Roll"))                # moment: L^3, WAMIT -90 deg -> +90 deg
    assert roll == pytest.approx(1j * rho * g * L**3, rel=1e-7)
    assert complex(x.sel(influenced_dof="Surge")) == 0          # missing -> 0
    sway90 = complex(ds.excitation_force.sel(omega=w5, wave_direction=np.pi / 2, influenced_dof="Sway"))
    assert sway90 == pytest.approx(-1j * rho * g * L**2)
    c = ds.hydrostatic_stiffness
    assert float(c.sel(radiating_dof="Heave", influenced_dof="Heave")) == pytest.approx(1.5 * rho * g * L**2)
    assert float(c.sel(radiating_dof="Roll", influenced_dof="Roll")) == pytest.approx(2.0 * rho * g * L**4)
    assert float(c.sel(radiating_dof="Pitch", influenced_dof="Heave")) == pytest.approx(-0.5 * rho * g * L**3)
    assert "zero-frequency rows skipped" in ds.attrs["source"]


def test_swapped_limit_convention(tmp_path):
    # capytaine's export_wamit_1 writes -1 for omega = inf; the swapped convention reads it so
    ds = read_wamit(_write(tmp_path), rho=1000.0, g=10.0, limit_convention="swapped")
    assert float(ds.added_mass_inf.sel(radiating_dof="Surge", influenced_dof="Surge")) == pytest.approx(9000.0)
    assert float(ds.added_mass_inf.sel(radiating_dof="Roll", influenced_dof="Roll")) == 0.0


def test_missing_infinite_frequency(tmp_path):
    one = "\n".join(line for line in ONE.splitlines() if not line.split()[0].startswith("0.0")) + "\n"
    prefix = _write(tmp_path, one=one)
    with pytest.raises(HydroDatabaseError) as err:
        read_wamit(prefix)
    msg = str(err.value)
    assert "infinite-frequency" in msg and "PER = 0" in msg and "added_mass_inf" in msg
    assert "limit_convention='swapped'" in msg                 # the file has PER = -1 rows
    ainf = np.eye(6) * 5.0
    ds = read_wamit(prefix, added_mass_inf=ainf)
    np.testing.assert_array_equal(ds.added_mass_inf, ainf)
    with pytest.raises(HydroDatabaseError, match="do not also pass"):
        read_wamit(_write(tmp_path, name="full"), added_mass_inf=ainf)


@pytest.mark.parametrize("per_kind", ["period", "omega", "deep_wavenumber", "finite_wavenumber"])
def test_per_kinds(tmp_path, per_kind):
    # the PER column as WAMIT's IPEROUT = 1..4 would write it for omega = 0.5, 0.9 rad/s
    omega, g, L, h = np.array([0.5, 0.9]), 9.81, 3.0, 20.0
    if per_kind == "period":
        per = 2 * np.pi / omega
    elif per_kind == "omega":
        per = omega
    elif per_kind == "deep_wavenumber":
        per = omega**2 * L / g
    else:
        nu = [optimize.brentq(lambda k: g * k * np.tanh(k * h) - w**2, 1e-6, 10.0) for w in omega]
        per = np.array(nu) * L
    one = "0.0 1 1 1.0\n" + "".join(f"{p:.12e} 1 1 1.0 1.0\n" for p in per)
    three = "".join(f"{p:.12e} 0.0 1 1.0 0.0 1.0 0.0\n" for p in per)
    ds = read_wamit(_write(tmp_path, one=one, three=three, hst=None), per_kind=per_kind, g=g, ulen=L,
                    water_depth=h)
    np.testing.assert_allclose(ds.omega, omega, rtol=1e-10)
    assert "hydrostatic_stiffness" not in ds


@pytest.mark.parametrize("which, text, line, fragment", [
    ("1", ONE.replace("  10.0  4  4  0.25  0.5", "  10.0  4  4  0.25  x.5"), 6, "cannot read"),
    ("1", ONE.replace("  10.0  4  4  0.25  0.5", "  10.0  4  4  0.25"), 6, "5 numbers"),
    ("1", ONE.replace("  10.0  4  4  0.25  0.5", "  10.0  7  4  0.25  0.5"), 6, "not 1-6"),
    ("1", ONE + "  10.0  1  1  0.5   0.25\n", 9, "duplicate"),
    ("3", THREE.replace("2.0  30.0", "2.5  30.0"), 1, "Mod"),
    ("3", THREE.replace("180.0  4  1.0", "180.0  4"), 2, "7 numbers"),
])
def test_malformed_line_error_names_file_and_line(tmp_path, which, text, line, fragment):
    prefix = _write(tmp_path, **({"one": text} if which == "1" else {"three": text}))
    with pytest.raises(HydroDatabaseError) as err:
        read_wamit(prefix)
    assert f"tiny.{which}:{line}:" in str(err.value)
    assert fragment in str(err.value)


def test_header_line_is_skipped_and_frequency_mismatch_is_an_error(tmp_path):
    ds = read_wamit(_write(tmp_path, three="PER BETA I Mod Pha Re Im\n" + THREE))
    assert ds.excitation_force.shape == (2, 2, 6)
    bad = THREE.replace("   5.0  180.0  3", "   6.0  180.0  3")
    with pytest.raises(HydroDatabaseError, match="not in .*tiny.1"):
        read_wamit(_write(tmp_path, three=bad))
    (tmp_path / "haskind.1").write_text(ONE)                  # .2 (Haskind) stands in for a missing .3
    (tmp_path / "haskind.2").write_text(THREE)
    assert "excitation from .2" in read_wamit(tmp_path / "haskind").attrs["source"]
    with pytest.raises(HydroDatabaseError, match="no WAMIT .3"):
        (tmp_path / "lonely.1").write_text(ONE)
        read_wamit(tmp_path / "lonely")
