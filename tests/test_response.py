"""Frequency-domain response: static limits, resonance, damping, held DOFs, point kinematics."""

import math

import numpy as np
import pytest
import yaml

from vtwin.hydro import bem
from vtwin.hydro.model import bem_arguments, build_model
from vtwin.dynamics.response import RAO, WaveSpectrum, compute_rao, critical_damping, excitation_at, natural_frequency
from vtwin.dynamics.seakeeping import sea_state_response
from vtwin.signals.spectra import jonswap

from conftest import BOX


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """Box barge 100 x 20 x 10 m at 5 m draft and its BEM database (coarse: 4 m panels)."""
    doc = dict(BOX)
    doc["hydrodynamics"] = {"omega_rad_s": [0.05, 0.2, 0.4, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8, 1.0, 1.3],
                            "wave_directions_deg": [0, 45, 90, 135, 180], "panel_size_m": 4.0}
    doc["mooring"] = {"horizontal_stiffness": {"surge_N_m": 2e4, "sway_N_m": 2e4, "yaw_N_m_rad": 2e7}}
    p = tmp_path_factory.mktemp("box") / "box.yaml"
    p.write_text(yaml.safe_dump(doc))
    model = build_model(p)
    ds = bem.solve(progress=False, **bem_arguments(model))
    return p, model, ds


def _model_with(path, tmp_path, **changes):
    doc = yaml.safe_load(path.read_text())
    for k, v in changes.items():
        doc[k] = v
    q = tmp_path / "v.yaml"
    q.write_text(yaml.safe_dump(doc))
    return build_model(q)


def test_heave_rao_tends_to_static(box):
    """omega -> 0: the wave is a slow rise of the water level, heave follows it, |RAO| -> 1."""
    _, model, ds = box
    rao = compute_rao(model, ds, headings=[math.pi / 2], omega=[0.05])
    # at 0.05 rad/s: dynamic amplification 1 / (1 - (w/wn)^2) with wn ~ 0.9 rad/s (+0.3 %)
    # and a wave 24.6 km long over a 20 m beam (diffraction ~ kB = 1e-4): 1 % covers both
    assert abs(rao.dof("heave")[0]) == pytest.approx(1.0, abs=0.01)


def test_froude_krylov_roll_moment_is_static_heel_moment(box):
    """omega -> 0 in beam seas: the incident-wave pressure is that of a water plane tilted by the
    wave slope s = k a, whose moment about G is C44 s (rho g s (I_wp + V (z_B - z_G))).

    capytaine integrates the pressure with one point per panel: on the bottom's panels of width
    dy (10 m / 3 here) the midpoint rule misses A_wp dy^2 / 12 of int y^2 dA, a predictable
    6 % here, which the test accounts for. What remains (e^{kz} over the 5 m draft: 1e-3) is
    covered by 0.3 %."""
    _, model, ds = box
    w = 0.05
    k = w * w / 9.81
    fk = complex(ds.Froude_Krylov_force.sel(omega=w, wave_direction=math.pi / 2, influenced_dof="Roll"))
    hs = model.hydrostatics
    dy = 10.0 / 3  # offsets_mesh: ceil(half-breadth / panel size) = 3 bottom panels per side
    deficit = 1025.0 * 9.81 * hs.waterplane_area_m2 * dy ** 2 / 12 / model.stiffness[3, 3]
    assert abs(fk) / (model.stiffness[3, 3] * k) == pytest.approx(1.0 - deficit, abs=0.003)


def test_undamped_roll_peaks_at_natural_frequency(box, tmp_path):
    path, model, ds = box
    doc = yaml.safe_load(path.read_text())
    doc["loading"]["free_dofs"] = ["roll"]
    q = tmp_path / "roll.yaml"
    q.write_text(yaml.safe_dump(doc))
    m = build_model(q)
    wn = natural_frequency(m, ds, 3)
    om = np.linspace(0.3, 1.0, 2801)
    rao = compute_rao(m, ds, headings=[math.pi / 2], omega=om)
    peak = om[np.argmax(np.abs(rao.dof("roll")))]
    # radiation roll damping of the box is a few % of critical: the damped peak lies within
    # 1 % of wn (a damped oscillator's amplitude peak is at wn sqrt(1 - 2 zeta^2))
    assert peak == pytest.approx(wn, rel=0.01)
    assert np.all(rao.xi[:, :, [0, 1, 2, 4, 5]] == 0)  # held DOFs do not move
    T = 2 * math.pi / wn
    a44 = float(np.interp(wn, ds.omega.values, ds.added_mass.values[:, 3, 3]))
    assert T == pytest.approx(2 * math.pi * math.sqrt((m.mass_matrix[3, 3] + a44) / m.stiffness[3, 3]), rel=1e-9)


def test_linear_viscous_damping_fraction(box, tmp_path):
    path, model, ds = box
    m = _model_with(path, tmp_path, damping={"roll_linear_fraction_critical": 0.05})
    r0 = compute_rao(model, ds, headings=[math.pi / 2])
    r1 = compute_rao(m, ds, headings=[math.pi / 2])
    bcr = critical_damping(m, ds, 3)
    assert r1.viscous_damping[0, 3, 3] == pytest.approx(0.05 * bcr)
    assert np.max(np.abs(r1.dof("roll"))) < 0.7 * np.max(np.abs(r0.dof("roll")))


def test_quadratic_damping_rao_falls_with_sea_state(box, tmp_path):
    """Signature of viscous roll damping: resonant roll per unit wave falls as Hs grows."""
    path, model, ds = box
    m = _model_with(path, tmp_path, damping={"roll_quadratic_N_m_s2_rad2": 5e9})
    om = np.linspace(0.2, 1.3, 300)
    peaks = []
    for hs in (1.0, 4.0):
        sea = WaveSpectrum(om, jonswap(om, hs, 2 * math.pi / 0.6, 3.3), math.pi / 2)
        r = compute_rao(m, ds, headings=[math.pi / 2], omega=om, sea_state=sea)
        assert r.iterations >= 1 and not r.notes
        peaks.append(np.max(np.abs(r.dof("roll"))))
    assert peaks[1] < 0.8 * peaks[0]


def test_mirror_heading(box):
    _, model, ds = box
    x90 = excitation_at(ds, math.radians(90))
    x270 = excitation_at(ds, math.radians(270))
    np.testing.assert_allclose(x270[:, [0, 2, 4]], x90[:, [0, 2, 4]])
    np.testing.assert_allclose(x270[:, [1, 3, 5]], -x90[:, [1, 3, 5]])


def test_mooring_spring_matrix(box_doc, write_vessel):
    """One spring along y at the bow: sway k, yaw k l^2, coupling k l (l = lever from the CoG)."""
    k = 1e5
    box_doc["mooring"] = {"springs": [{"attach_m": [100.0, 0.0, 6.0], "direction": [0, 1, 0],
                                       "stiffness_N_m": k}]}
    m = build_model(write_vessel(box_doc))
    K = m.mooring
    l = 50.0  # bow at x = 100 m, CoG at 50 m, spring at CoG height
    assert K[1, 1] == pytest.approx(k)
    assert K[5, 5] == pytest.approx(k * l * l)
    assert K[1, 5] == pytest.approx(k * l)
    assert np.count_nonzero(np.abs(K) > 1e-9) == 4


def test_point_kinematics_against_finite_differences(box):
    """Point displacement / acceleration RAOs against finite differences of the exact rigid-body
    motion r_P(t) = x_G(t) + R(t) r, and the ship-fixed acceleration against the exact specific
    force in body axes minus static gravity, at a small amplitude (errors ~ amplitude^2)."""
    _, model, ds = box
    rng = np.random.default_rng(3)
    w = 0.7
    xi = (rng.normal(size=6) + 1j * rng.normal(size=6)) * np.array([1, 1, 1, 0.01, 0.01, 0.01])
    eps = 1e-4  # wave amplitude, m: rotations ~1e-6 rad
    rao = RAO(omega=np.array([w]), directions=np.array([0.0]), xi=xi[None, None, :],
              viscous_damping=np.zeros((1, 6, 6)), model=model)
    r_body = np.array([90.0, 7.0, 9.0])
    pr = rao.point(r_body)
    r = model.point_offset(r_body)
    g = model.vessel.environment.gravity

    def rot(phi, th, psi):
        cx, sx, cy, sy, cz, sz = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
        Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return Rz @ Ry @ Rx

    def q(t):
        return np.real(eps * xi * np.exp(-1j * w * t))

    def pos(t):
        x = q(t)
        return model.cog_hydro + x[:3] + rot(*x[3:]) @ r

    T = 2 * np.pi / w
    ts = np.linspace(0, T, 9)[:-1]
    h = 1e-2
    for t in ts:
        disp = pos(t) - (model.cog_hydro + r)
        acc = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h ** 2
        expect_disp = np.real(eps * pr["displacement"][0] * np.exp(-1j * w * t))
        expect_acc = np.real(eps * pr["acceleration"][0] * np.exp(-1j * w * t))
        scale_d = eps * np.max(np.abs(pr["displacement"][0]))
        scale_a = eps * np.max(np.abs(pr["acceleration"][0]))
        np.testing.assert_allclose(disp, expect_disp, atol=1e-6 * scale_d + 1e-12)
        # central difference: truncation (w h)^2 / 12 = 4e-6 relative
        np.testing.assert_allclose(acc, expect_acc, atol=1e-4 * scale_a)
        R = rot(*q(t)[3:])
        f_body = R.T @ (acc + np.array([0, 0, g])) - np.array([0, 0, g])
        expect_ship = np.real(eps * pr["acc_ship"][0] * np.exp(-1j * w * t))
        np.testing.assert_allclose(f_body[:2], expect_ship[:2], atol=1e-4 * (scale_a + g * eps * 0.03))


def test_sea_state_statistics_consistent(box):
    _, model, ds = box
    om = np.linspace(0.05, 3.0, 600)
    sea = WaveSpectrum(om, jonswap(om, 2.0, 9.0, 3.3), math.radians(135))
    r = sea_state_response(model, ds, sea, duration_s=3 * 3600)
    heave = r.motions["heave_m"]
    assert heave["one_1000"] > heave["one_100"] > heave["significant"] > 0
    assert r.energy_fraction < 1.0 and any("inside the database" in n for n in r.notes)
    cog_acc = r.points["bow"]["vertical_acc_m_s2"]["significant"]
    assert cog_acc > 0
