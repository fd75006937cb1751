"""An IMU's position from the other IMUs' data (vtwin.signals.imu_geometry), on closed-form rigid-body motion."""

from __future__ import annotations

import numpy as np
import pytest

from vtwin.signals.imu_geometry import relative_position_rows, skew
from vtwin.diagnosis.locate import TrialData


def _trial(offset, *, fs=10.0, duration_s=900.0, seed=0, pitch=False):
    """Roll (and optionally pitch) as a sum of sines with sway and heave; IMUs read the exact specific
    force at their true positions in body axes (small angles), plus noise and a bias."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / fs)
    comps = [(0.035, 0.55, 0.3), (0.02, 0.75, 1.1), (0.012, 0.42, 2.0)]
    phi = sum(a * np.sin(w * t + p) for a, w, p in comps)
    dphi = sum(a * w * np.cos(w * t + p) for a, w, p in comps)
    ddphi = sum(-a * w * w * np.sin(w * t + p) for a, w, p in comps)
    th = dth = ddth = np.zeros_like(t)
    if pitch:
        th = 0.02 * np.sin(0.9 * t + 0.4)
        dth, ddth = 0.018 * np.cos(0.9 * t + 0.4), -0.0162 * np.sin(0.9 * t + 0.4)
    acc_cog = np.column_stack([np.zeros_like(t), -0.3 * np.sin(0.6 * t), -0.5 * np.sin(0.7 * t + 1.0)])
    w = np.column_stack([dphi, dth, np.zeros_like(t)])
    alpha = np.column_stack([ddphi, ddth, np.zeros_like(t)])
    g_body = np.column_stack([-9.81 * th, 9.81 * phi, 9.81 * np.ones_like(t)])  # -g in body axes, small angles
    stated = {"imu_bow": [95.0, 0.0, 10.0], "imu_port": [50.0, 13.5, 10.0], "imu_stbd": [10.0, -13.5, 10.0]}
    cog = np.array([50.0, 0.0, 11.0])
    imu = {}
    for name, r in stated.items():
        rt = np.asarray(r, float) + (offset if name == "imu_port" else 0.0) - cog
        f = acc_cog + skew(alpha) @ rt + np.einsum("nij,nj->ni", skew(w), skew(w) @ rt) + g_body
        f = f + rng.uniform(-0.01, 0.01, 3) + 0.004 * rng.standard_normal(f.shape)
        gy = w + 1.5e-4 * rng.standard_normal(w.shape)
        imu[name] = (t, f, gy)
    tr = TrialData(kind="irregular", t_s=t, pose6=None, imu=imu, probes={}, heading_rad=None, initial_roll_rad=None,
                   meta={"trial": f"sea{seed}"})
    return tr, stated


@pytest.mark.parametrize("pitch", [False, True])
def test_offset_recovered_from_the_other_imus(pitch):
    off = np.array([0.0, 0.5, -3.0])
    A, y = [], []
    for seed in range(2):
        tr, stated = _trial(off, seed=seed, pitch=pitch)
        a, b = relative_position_rows(tr, "imu_port", stated)
        A.append(a)
        y.append(b)
    A, y = np.vstack(A), np.concatenate(y)
    norms = np.linalg.norm(A, axis=0)
    cols = [k for k in range(3) if norms[k] > 0.1 * norms.max()]  # as the diagnosis: 10 % of the strongest
    dr = np.zeros(3)
    dr[cols] = np.linalg.lstsq(A[:, cols], y, rcond=None)[0]
    # y and z are excited by roll; x only by pitch (alpha x r has an x part only with a pitch rate)
    assert cols == ([0, 1, 2] if pitch else [1, 2])
    # within 3 cm: noise 0.004 m/s^2 over 18,000 samples against a relative acceleration of ~0.01 m/s^2
    # per metre; the Savitzky-Golay derivative of the gyro biases alpha by < 0.3 % at these periods
    np.testing.assert_allclose(dr[cols], off[cols], atol=0.03)


def test_no_other_imu_gives_no_rows():
    tr, stated = _trial(np.zeros(3))
    tr.imu = {"imu_port": tr.imu["imu_port"]}
    assert relative_position_rows(tr, "imu_port", stated) is None
