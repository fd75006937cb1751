"""The independent truth generator (truthgen): independent of the twin, and right on its own terms.

The diagnosis is validated on truthgen's recordings (docs/validation_diagnose.md); that only means
something if truthgen shares no code with the twin and is itself correct: its integrator against a
closed form, its time-domain response against its own frequency-domain solution, its recordings read
by the project's reader with the stated conventions."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_truthgen_imports_nothing_of_the_twin():
    for f in sorted((ROOT / "truthgen").glob("*.py")):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            for n in names:
                assert n.split(".")[0] not in ("vtwin", "vessel_sim", "motion_monitor"), (f.name, n)


def test_newmark_convolution_integrator_matches_a_closed_form_decay():
    from truthgen.sim import Truth, integrate

    wn, zeta, dt = 2 * math.pi / 10.0, 0.05, 0.05
    tr = Truth(M=np.eye(3), A_inf=np.zeros((3, 3)), C=np.diag([1.0, 4.0, wn * wn]), K=np.zeros((4, 3, 3)), dt=dt,
               b1_roll=2 * zeta * wn)
    n, hold = 4000, 100
    x, v, a = integrate(tr, np.zeros((n, 3)), x0=(0.0, 0.0, 0.1), hold_steps=hold)
    t = np.arange(n) * dt
    h = np.clip(t - hold * dt, 0.0, None)
    wd = wn * math.sqrt(1 - zeta ** 2)
    exact = 0.1 * np.exp(-zeta * wn * h) * (np.cos(wd * h) + zeta * wn / wd * np.sin(wd * h))
    # Newmark's period error (w dt)^2 / 12 = 8e-5 over 20 periods: a phase error of 0.6 deg
    assert np.max(np.abs(x[:, 2] - exact)) < 2e-4
    assert np.all(x[:hold + 1, 2] == 0.1)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_time_domain_response_equals_its_own_frequency_domain_solution():
    """Regular beam waves through the Cummins convolution reproduce the 3-DOF RAO solved directly from
    A(w), B(w), X(w): checks the kernel, A_inf and the excitation sum together."""
    from truthgen import hydro
    from truthgen.hull import Hull
    from truthgen.sim import Sea, Truth, integrate

    hull = Hull(length=40.0, breadth=12.0, depth=6.0, draft=3.0, bilge_radius=0.0, kg=4.0, kxx=4.4)
    omega = np.linspace(0.1, 2.8, 28)
    coef = hydro.coefficients(hull, panel_m=2.0, omega=omega)
    assert np.all(np.diagonal(coef.B, axis1=1, axis2=2) > -1e-3 * np.abs(coef.B).max())
    dt = 0.05
    K, A_inf = hydro.retardation(coef, dt=dt, t_max=40.0)
    M, C = hull.mass_matrix(), hull.restoring()
    C[0, 0] += 1e4
    tr = Truth(M=M, A_inf=A_inf, C=C, K=K, dt=dt)
    for w in (0.6, 1.0):
        sea = Sea(np.array([w]), np.array([0.5 + 0j]), math.pi / 2)
        n = int(round(600.0 / dt))
        t = np.arange(n) * dt
        ramp = 0.5 - 0.5 * np.cos(math.pi * np.clip(t / 200.0, 0, 1))
        x, _, _ = integrate(tr, sea.force(t, coef.omega, coef.X) * ramp[:, None])
        i = np.argmin(np.abs(coef.omega - w))
        Z = -w * w * (M + coef.A[i]) - 1j * w * coef.B[i] + C
        H = np.linalg.solve(Z, coef.X[i]) * 0.5
        last = t >= 400.0
        for d in (1, 2):  # heave, roll (sway rides on its soft spring's slow transient)
            fit = np.linalg.lstsq(np.column_stack([np.cos(w * t[last]), np.sin(w * t[last])]), x[last, d], rcond=None)[0]
            got = fit[0] + 1j * fit[1]  # x = Re(H e^{-iwt}) = Hr cos(wt) + Hi sin(wt)
            assert abs(got - H[d]) < 0.03 * abs(H[d]), (w, d, got, H[d])


@pytest.mark.slow
def test_a_truthgen_recording_reads_back_with_the_stated_conventions(tmp_path):
    from truthgen.campaign import CampaignSpec, make_campaign
    from vtwin_recording.recording import read_recording

    truth = make_campaign(CampaignSpec(hull="box100", effect="none", rate_hz=20.0, wave_duration_s=300.0,
                                       hs_m=(2.0,), decay_heels_deg=(5.0,), decay_s=120.0), tmp_path / "c")
    rec = read_recording(tmp_path / "c" / "decay_5deg")
    t, pose = rec.pose
    assert np.median(np.diff(t)) == pytest.approx(0.05, rel=1e-6)
    held = t < truth["trials"]["decay_5deg"]["release_t_s"] - 0.5
    heel = np.median(pose[held, 3])
    assert heel == pytest.approx(math.radians(truth["trials"]["decay_5deg"]["heel_deg"]), abs=2e-3)
    for name, (ti, f, w) in rec.imu.items():  # at rest, heeled to starboard: gravity along +y body
        assert np.median(f[ti < t[held][-1], 1]) == pytest.approx(9.81 * math.sin(heel), abs=0.03), name
    wave = read_recording(tmp_path / "c" / "irregular_hs2")
    assert wave.trial["heading_convention"] == "coming_from" and wave.trial["heading_deg"] == 270.0
    assert 4 * np.std(wave.probes["wp_up"][2]) == pytest.approx(2.0, rel=0.15)


def test_basin_records_at_model_scale_come_back_to_full_scale():
    # truthgen's model-scale records (its own Froude conversion) read by the twin's conversion
    # (vtwin.diagnosis.diagnose_report.froude_to_full_scale) give the full-scale values back: two independent
    # implementations of the same similarity, so a wrong exponent in either fails here
    from truthgen.campaign import _to_model_scale
    from vtwin.diagnosis.diagnose_report import froude_to_full_scale
    from vtwin.diagnosis.locate import TrialData

    rng = np.random.default_rng(0)
    t = np.arange(0.0, 60.0, 0.1)
    pos, rpy = rng.normal(size=(t.size, 3)), rng.normal(size=(t.size, 3)) * 0.05
    imu = {"imu": (t, rng.normal(size=(t.size, 3)), rng.normal(size=(t.size, 3)) * 0.02)}
    probes = {"wp": (t, (0.0, -60.0), rng.normal(size=t.size))}
    meta = {"kind": "regular", "trial": "r", "wave_amplitude_m": 0.2, "wave_period_s": 10.0,
            "probe_positions_m": {"wp": [0.0, -60.0]}}
    m_meta, (mt, mpos, mrpy), mimu, mprobes = _to_model_scale(40.0, meta, (t, pos, rpy), imu, probes)
    assert m_meta["scale"] == "1:40" and m_meta["wave_period_s"] == pytest.approx(10.0 / math.sqrt(40.0))
    pose6 = np.column_stack([mpos, mrpy])
    tr = TrialData(kind="regular", t_s=mt, pose6=pose6, imu=mimu, probes=mprobes, heading_rad=None,
                   initial_roll_rad=None, meta=m_meta)
    full = froude_to_full_scale(tr, 40.0)
    np.testing.assert_allclose(full.t_s, t, atol=1e-9)
    np.testing.assert_allclose(full.pose6[:, :3], pos, atol=1e-12)
    np.testing.assert_allclose(full.pose6[:, 3:], rpy, atol=1e-12)
    np.testing.assert_allclose(full.imu["imu"][1], imu["imu"][1], atol=1e-12)  # specific force: unscaled
    np.testing.assert_allclose(full.imu["imu"][2], imu["imu"][2], atol=1e-12)  # rates back to full scale
    np.testing.assert_allclose(full.probes["wp"][2], probes["wp"][2], atol=1e-12)
    np.testing.assert_allclose(full.probes["wp"][1], [0.0, -60.0], atol=1e-12)
    assert full.meta["wave_period_s"] == pytest.approx(10.0) and full.meta["wave_amplitude_m"] == pytest.approx(0.2)
