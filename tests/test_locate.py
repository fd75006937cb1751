"""vtwin.diagnosis.locate on quick concealed-effect campaigns (vtwin_recording.campaign): control, GM error, time offset."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
from vtwin_recording.campaign import default_cases, generate_case  # noqa: E402
from vtwin_recording.recording import read_recording  # noqa: E402

from vtwin.diagnosis.locate import locate, trial_from_recording  # noqa: E402
from vtwin.hydro.model import build_model, load_database  # noqa: E402


@pytest.fixture(scope="module")
def twin():
    m = build_model("wtiv")
    return m, load_database(m, build=False)


def _case(tmp_path_factory, case_id, trials):
    out = tmp_path_factory.mktemp(case_id)
    res = generate_case(default_cases()[case_id], out, quick=True, trials=trials)
    recs = [trial_from_recording(read_recording(p)) for p in res.recordings]
    return recs, json.loads(Path(res.truth_path).read_text())


DECAYS = ["decay_roll_3deg", "decay_roll_5deg", "decay_roll_7deg"]


def test_control_has_no_significant_period_or_gain_mismatch(twin, tmp_path_factory):
    trials, _ = _case(tmp_path_factory, "wtiv_control", DECAYS + ["irregular_hs3"])
    r = locate(*twin, trials)
    pr = r.select(metric="period_ratio")
    assert len(pr) == 3
    assert not any(m.significant for m in pr)
    # twin = truth: only sensor noise separates them (measured |ratio - 1| <= 1e-4)
    assert all(abs(m.value - 1.0) < 2e-3 for m in pr)
    gains = r.select(metric="gain_ratio")
    assert gains, "no transfer-function comparison was made"
    assert not any(m.significant for m in gains)
    assert all(m.regime == "decay_roll_5deg" for m in r.select(metric="period_ratio", channel="roll")[1:2])


def test_gm_error_shows_as_longer_recorded_roll_period(twin, tmp_path_factory):
    trials, truth = _case(tmp_path_factory, "wtiv_gm_error", DECAYS)
    r = locate(*twin, trials)
    pr = r.select(metric="period_ratio", channel="roll")
    assert len(pr) == 3
    d = truth["derived"]
    expected = d["truth_linear"]["roll_natural_period_s"] / d["twin"]["roll_natural_period_s"]
    for m in pr:
        assert m.significant and m.value > 1.0  # recorded / twin: the real vessel (lower GM) rolls slower
        assert abs(m.value - expected) < 0.25 * (expected - 1.0)  # within a quarter of the shift (coupling, noise)


def test_time_offset_shows_as_lag_on_helideck_channels_only(twin, tmp_path_factory):
    trials, truth = _case(tmp_path_factory, "wtiv_sensor_time_offset", DECAYS)
    delay = truth["channel_delays_s"]["imu/P5_helideck"]
    r = locate(*twin, trials)
    lags = r.select(metric="lag_s")
    p5 = [m for m in lags if m.channel.startswith("P5_helideck/")]
    other = [m for m in lags if not m.channel.startswith("P5_helideck/")]
    assert p5 and other
    # a clock offset is relative: the twin's own phase error (its start state in short decays) shifts every
    # sensor alike, so the helideck's lags are compared with the lag common to the other sensors
    common = float(np.median([m.value for m in other]))
    rel = np.array([m.value for m in p5]) - common
    # single channels of these 5-period decays scatter by +-0.1-0.2 s (the weakly excited axes); their median
    # carries the delay to within one 20 Hz sample
    assert abs(float(np.median(rel)) - delay) < 0.05, rel
    groups = {}
    for m in other:
        groups.setdefault(m.channel.rpartition("/")[0] or "pose", []).append(m.value - common)
    per_sensor = {g: float(np.median(v)) for g, v in groups.items()}
    assert len(per_sensor) >= 3 and all(abs(v) < 0.05 for v in per_sensor.values()), per_sensor  # none is late
    assert math.isfinite(r.select(metric="period_ratio")[0].value)


def test_probe_positions_come_from_trial_when_the_message_has_none_and_the_upwave_probe_drives():
    from vtwin.diagnosis.locate import choose_probe, probes_with_positions

    t = np.arange(10.0)
    msg = {"wp_down": (t, (0.0, 0.0), t), "wp_up": (t, (0.0, 0.0), t), "wp_fixed": (t, (5.0, 1.0), t)}
    trial = {"probe_positions_m": {"wp_down": [0.0, 40.0], "wp_up": [0.0, -40.0], "wp_fixed": [9.0, 9.0]}}
    pr = probes_with_positions(msg, trial)
    assert tuple(pr["wp_down"][1]) == (0.0, 40.0) and tuple(pr["wp_up"][1]) == (0.0, -40.0)
    assert tuple(pr["wp_fixed"][1]) == (5.0, 1.0)  # the message's own position wins
    del pr["wp_fixed"]
    # waves travelling towards port (+y, from starboard): the starboard probe is upwave
    assert choose_probe(pr, math.pi / 2) == "wp_up"
    assert choose_probe(pr, 3 * math.pi / 2) == "wp_down"
    # a probe abeam (along the hull, at the side of the wave direction) counts as undisturbed
    pr["wp_abeam"] = (t, np.array([30.0, 0.0]), t)
    assert choose_probe(pr, math.pi / 2) == "wp_abeam"
    # every probe downwave: the nearest, as before
    assert choose_probe({"a": (t, np.array([0.0, 50.0]), t), "b": (t, np.array([0.0, 20.0]), t)}, math.pi / 2) == "b"
