"""Release detection in decay records (vtwin.signals.release) on records the code is not told the hold of.

The records are closed-form damped oscillations (not the twin), with a hold before the release, a
drift during it, a push at release, noise and quantisation, at full and model scale."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtwin.diagnosis.diagnose_report import prepare_trials
from vtwin.diagnosis.locate import TrialData
from vtwin.signals.release import ReleaseError, find_release


def _decay(t, t_rel, x0, period_s, zeta, v0=0.0):
    wn = 2 * math.pi / period_s
    wd = wn * math.sqrt(1 - zeta ** 2)
    h = np.clip(t - t_rel, 0.0, None)
    return np.exp(-zeta * wn * h) * (x0 * np.cos(wd * h) + (v0 + zeta * wn * x0) / wd * np.sin(wd * h))


def _record(period_s, fs, hold_s, x0, *, push=0.0, drift=0.0, noise=2e-4, quantum=0.0, zeta=0.04, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, max(hold_s, 0.0) + 10 * period_s, 1.0 / fs)
    y = np.where(t < hold_s, x0 + drift * (t - hold_s), _decay(t, hold_s, x0, period_s, zeta, push))
    y = y + noise * rng.standard_normal(t.size)
    if quantum:
        y = np.round(y / quantum) * quantum
    return t, y


# (period s, rate Hz, hold s, heel rad, push rad/s, drift rad/s, noise rad, quantum rad)
CASES = [
    (12.0, 10, 12.3, 0.087, 0.0, 0.0, 2e-4, 0.0),       # full scale, held at 5 deg
    (12.0, 10, 7.1, 0.05, 0.02, 0.0, 2e-4, 0.0),        # released with a push
    (16.0, 20, 30.0, 0.07, 0.0, 5e-4, 1e-4, 1.7e-4),    # a drift during a long hold, quantised
    (1.2, 50, 3.3, 0.1, 0.0, 0.0, 5e-4, 0.0),           # model scale
    (12.0, 10, 25.0, 0.02, 0.0, 0.0, 3e-4, 0.0),        # a small heel near the noise
    (7.0, 50, 5.55, 0.06, 0.05, 0.0, 2e-4, 1e-4),
]


@pytest.mark.parametrize("case", CASES)
def test_release_found_without_being_told_the_hold(case):
    T, fs, hold, x0, push, drift, noise, q = case
    for seed in range(3):
        t, y = _record(T, fs, hold, x0, push=push, drift=drift, noise=noise, quantum=q, seed=seed)
        r = find_release(t, y)
        assert not r.in_motion
        # within 2 % of a period (7 deg of phase) and within 3 of its own sd plus a sample
        assert abs(r.t_s - hold) < 0.02 * T, (seed, r)
        assert abs(r.t_s - hold) < 3 * r.sd_s + 1.0 / fs, (seed, r)
        # the comparison starts after the release: a twin started before it would be released while held
        assert r.start_s >= hold - 1.0 / fs
        assert r.period_s == pytest.approx(T, rel=0.03)
        assert r.value == pytest.approx(x0, abs=5 * noise + q)
        # the rate just after the release: the push (or rest), within 10 % of the push, 2 % of the free
        # motion's peak rate (a start-rate error of 2 % of it shifts the phase by about 1 deg) and what the
        # release time's own uncertainty moves it by (the acceleration there times 3 sd)
        wn = 2 * math.pi / T
        tol = 0.1 * abs(push) + 0.02 * wn * x0 + 3 * wn * wn * x0 * r.sd_s + drift
        assert r.rate == pytest.approx(push, abs=tol)


@pytest.mark.parametrize("start_after_s", [0.0, 3.7, 20.0, 31.3])
def test_a_record_that_begins_in_free_motion_is_not_trimmed(start_after_s):
    t = np.arange(0.0, 100.0, 0.1)
    y = _decay(t + start_after_s, 0.0, 0.09, 9.0, 0.04) + 2e-4 * np.random.default_rng(1).standard_normal(t.size)
    r = find_release(t, y)
    assert r.in_motion and r.t_s == t[0] and r.start_s == t[0]


def test_no_motion_and_too_short_records_are_refused():
    t = np.arange(0.0, 60.0, 0.1)
    flat = 0.05 + 1e-4 * np.random.default_rng(2).standard_normal(t.size)
    with pytest.raises(ReleaseError):
        find_release(t, flat + 1e-6 * np.sin(0.5 * t))
    with pytest.raises(ReleaseError, match="at least 32"):
        find_release(t[:20], flat[:20])


def test_prepare_trials_cuts_a_held_decay_at_its_release_and_says_so():
    t, roll = _record(11.0, 10, 14.2, 0.07, noise=1e-4, seed=4)
    pose = np.zeros((t.size, 6))
    pose[:, 3] = roll
    f = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    tr = TrialData(kind="decay", t_s=t, pose6=pose, imu={"P1": (t, f, np.zeros_like(f))}, probes={},
                   heading_rad=None, initial_roll_rad=0.07, meta={"trial": "decay_4deg", "dof": "roll"})
    out, notes, weak = prepare_trials([tr])
    (cut,) = out
    rel = cut.meta["release"]
    assert not rel["in_motion"] and abs(rel["t_s"] - 14.2) < 0.2
    assert cut.t_s[0] >= 14.2 - 0.1 and cut.t_s[0] == pytest.approx(rel["start_s"], abs=0.1)
    assert cut.imu["P1"][0][0] == cut.t_s[0] and cut.pose6.shape[0] == cut.t_s.size
    assert any("held" in n and "released at" in n for n in notes), notes
    assert not weak  # a release is not a defect
    # the same decay without its hold is left as it is
    keep = t >= 14.2
    tr0 = TrialData(kind="decay", t_s=t[keep], pose6=pose[keep], imu={}, probes={}, heading_rad=None,
                    initial_roll_rad=0.07, meta={"trial": "decay_4deg"})
    (same,), notes0, _ = prepare_trials([tr0])
    assert same.t_s.size == keep.sum() and same.meta["release"]["in_motion"] and not notes0


@pytest.mark.parametrize("dof,x0,period_s,zeta,unit_noise", [
    ("heave", 0.8, 8.0, 0.15, 2e-3),    # heave: heavily damped, in metres
    ("pitch", 0.03, 6.5, 0.08, 1e-4),   # pitch, in radians
])
def test_heave_and_pitch_decays_are_cut_on_their_own_dof(dof, x0, period_s, zeta, unit_noise):
    # /trial dof names the decaying DOF; the release is found on it (roll is at rest), and the pose,
    # which starts 4 s after the IMUs (a tracker that locks on late), sets the cut for every stream
    from vtwin import DOF_NAMES

    fs, hold = 20, 9.4
    t, y = _record(period_s, fs, hold, x0, noise=unit_noise, zeta=zeta, seed=2)
    k = DOF_NAMES.index(dof)
    late = t >= 4.0
    pose = np.zeros((late.sum(), 6))
    pose[:, k] = y[late]
    pose[:, 3] = 1e-4 * np.random.default_rng(5).standard_normal(late.sum())
    f = np.tile([0.0, 0.0, 9.81], (t.size, 1))
    tr = TrialData(kind="decay", t_s=t[late], pose6=pose, imu={"P1": (t, f, np.zeros_like(f))}, probes={},
                   heading_rad=None, initial_roll_rad=None, meta={"trial": f"{dof}_decay", "dof": dof})
    (cut,), notes, _ = prepare_trials([tr])
    rel = cut.meta["release"]
    assert rel["dof"] == dof and not rel["in_motion"]
    assert abs(rel["t_s"] - hold) < 0.02 * period_s, rel
    assert cut.t_s[0] >= hold - 1.0 / fs and cut.imu["P1"][0][0] >= cut.t_s[0] - 1.0 / fs
    assert any(f"{dof}, released at" in n for n in notes), notes
