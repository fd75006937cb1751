"""Per-trial clock slips found from the data alone (vtwin.signals.clocks), on closed-form roll records."""

from __future__ import annotations

import numpy as np
import pytest

from vtwin.signals.clocks import correct_clock_slips, stream_lags
from vtwin.diagnosis.locate import TrialData


def _trial(name, pose_lag_s, seed, fs=10.0, dur=600.0, imu_lag_s=None):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, dur, 1.0 / fs) + 1000.0
    w = np.linspace(0.3, 1.2, 40)
    a = rng.uniform(0.002, 0.01, w.size)
    ph = rng.uniform(0, 2 * np.pi, w.size)

    def roll(tt):
        return (a[None, :] * np.cos(np.outer(tt, w) + ph)).sum(axis=1)

    def rate(tt):
        return (-a[None, :] * w * np.sin(np.outer(tt, w) + ph)).sum(axis=1)

    pose = np.zeros((t.size, 6))
    pose[:, 3] = roll(t - pose_lag_s) + 5e-5 * rng.standard_normal(t.size)
    imu = {}
    for p in ("P1", "P2", "P3"):
        lag = (imu_lag_s or {}).get(p, 0.0)
        g = np.zeros((t.size, 3))
        g[:, 0] = rate(t - lag) + 2e-4 * rng.standard_normal(t.size)
        imu[p] = (t, np.tile([0.0, 0.0, 9.81], (t.size, 1)), g)
    return TrialData(kind="irregular", t_s=t, pose6=pose, imu=imu, probes={}, heading_rad=1.57, initial_roll_rad=None,
                     meta={"trial": name})


def test_stream_lags_measure_the_pose_against_the_imus():
    lags = stream_lags(_trial("a", 0.8, 1))
    assert lags["pose"][0] == pytest.approx(0.8, abs=0.02)
    assert abs(lags["P2"][0]) < 0.02


def test_a_clock_slip_in_one_trial_is_found_and_moved_back_and_a_campaign_offset_is_left_alone():
    trials = [_trial(f"t{i}", 0.8 + (2.0 if i == 2 else 0.0), i) for i in range(4)]
    notes = []
    out = correct_clock_slips(trials, notes)
    assert len(notes) == 1 and "t2" in notes[0] and "pose" in notes[0], notes
    assert out[2].t_s[0] == pytest.approx(trials[2].t_s[0] - 2.0, abs=0.03)
    for i in (0, 1, 3):  # the 0.8 s common to every trial is the vessel-level offset the diagnosis fits
        assert out[i] is trials[i]
    assert stream_lags(out[2])["pose"][0] == pytest.approx(0.8, abs=0.03)


def test_one_imu_slipping_is_found_too_and_two_trials_are_not_enough():
    trials = [_trial(f"t{i}", 0.0, 10 + i, imu_lag_s={"P3": 1.5} if i == 0 else None) for i in range(3)]
    notes = []
    out = correct_clock_slips(trials, notes)
    assert len(notes) == 1 and "P3" in notes[0] and "t0" in notes[0], notes
    assert out[0].imu["P3"][0][0] == pytest.approx(trials[0].imu["P3"][0][0] - 1.5, abs=0.03)
    notes2 = []
    assert correct_clock_slips(trials[:2], notes2) == trials[:2] and not notes2
