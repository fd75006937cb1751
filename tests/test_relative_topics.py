"""Relative wave elevation at watch points through the ROS adapters (issue 6): vtwin.dynamics.live samples,
the recording/1 topics /vessel/watch/<name>/relative_elevation, and the monitor fed from a recording."""

from __future__ import annotations

import math

import numpy as np
import pytest
from vtwin.dynamics.live import LiveTwin, Samples, schema_samples, watch_point_xy
from vtwin.base.sea_state import SeaStateSetting
from vtwin.hydro.model import build_model, load_database
from vtwin.hydro.waves import WaveField

WTIV_WATCH = {"deck_edge_port_mid", "deck_edge_stbd_mid", "deck_edge_bow", "deck_edge_stern",
              "leg_fwd_port", "leg_fwd_stbd", "leg_aft_port", "leg_aft_stbd"}


@pytest.fixture(scope="module")
def wtiv():
    return build_model("wtiv")


def _chunk(t, x):
    n = len(t)
    return {"t": t, "y": np.hstack([x, np.zeros((n, 6))]), "a": np.zeros((n, 6))}


def test_watch_point_xy_is_rest_position_from_the_mean_cog(wtiv):
    xy = watch_point_xy(wtiv)
    assert set(xy) == WTIV_WATCH
    R, _ = wtiv.body_to_hydro
    assert np.allclose(R, np.eye(3), atol=1e-12)  # wtiv floats on even keel: hydro x, y = body x, y - CoG x, y
    cog = wtiv.vessel.loading.cog
    for n, r in wtiv.vessel.watch_points.items():
        np.testing.assert_allclose(xy[n], np.asarray(r)[:2] - cog[:2], rtol=0, atol=1e-12)  # rounding only
    assert xy["deck_edge_bow"] == pytest.approx((62.5, 0.0)) and xy["leg_aft_port"][1] > 0  # port is +y


def test_calm_water_relative_elevation_is_minus_point_heave(wtiv):
    """No waves, imposed heave, roll, pitch (and yaw, which must not matter): r = -(z + (R r)_z - r_z),
    the third row of R = Rz Ry Rx being (-sin p, cos p sin r, cos p cos r)."""
    t = np.linspace(0.0, 10.0, 51)
    x = np.zeros((len(t), 6))
    x[:, 2] = 0.7 * np.sin(0.8 * t)
    x[:, 3] = np.deg2rad(3.0) * np.sin(0.5 * t)
    x[:, 4] = np.deg2rad(-1.5) * np.cos(0.6 * t)
    x[:, 5] = np.deg2rad(20.0)
    s = schema_samples(wtiv, _chunk(t, x), None, {}, ramp_s=5.0)
    assert set(s.relative) == WTIV_WATCH
    cog_h = wtiv.to_hydro(wtiv.vessel.loading.cog)
    for n, r_body in wtiv.vessel.watch_points.items():
        r = wtiv.to_hydro(r_body) - cog_h  # offset from the CoG, hydro axes
        roll, pitch = x[:, 3], x[:, 4]
        rz = -np.sin(pitch) * r[0] + np.cos(pitch) * np.sin(roll) * r[1] + np.cos(pitch) * np.cos(roll) * r[2]
        want = -(x[:, 2] + rz - r[2])
        # 1e-12 m: rounding of the rotation of a ~60 m lever arm
        np.testing.assert_allclose(s.relative[n], want, rtol=0, atol=1e-12, err_msg=n)
    # roll to port (positive) lifts the port deck edge: the water falls away from it
    i = int(np.argmax(x[:, 3]))  # largest roll to port
    assert s.relative["deck_edge_port_mid"][i] + x[i, 2] < 0 < s.relative["deck_edge_stbd_mid"][i] + x[i, 2]


def test_waves_and_zero_state_give_the_ramped_incident_elevation(wtiv):
    """Vessel at rest: r = incident eta at the point's rest (x, y) times the ramp,
    eta = A cos(k (x cos b + y sin b) - w t) in deep water (k = w^2 / g), ramp 0.5 - 0.5 cos(pi t / T_r)."""
    a, period, beta, ramp = 1.3, 9.0, math.radians(135.0), 12.0
    waves = WaveField.regular(a, period, beta, g=9.81)
    t = np.linspace(0.0, 30.0, 301)
    s = schema_samples(wtiv, _chunk(t, np.zeros((len(t), 6))), waves, {"origin": (0.0, 0.0)}, ramp_s=ramp)
    w = 2 * math.pi / period
    k = w * w / 9.81
    fac = np.where(t < ramp, 0.5 - 0.5 * np.cos(np.pi * np.clip(t / ramp, 0, 1)), 1.0)
    for n, (px, py) in watch_point_xy(wtiv).items():
        want = a * np.cos(k * (px * math.cos(beta) + py * math.sin(beta)) - w * t) * fac
        # 1e-9 m: phases of a 62 m lever arm times k = 0.05 /m in double precision
        np.testing.assert_allclose(s.relative[n], want, rtol=0, atol=1e-9, err_msg=n)
    # same ramp as the probe: at the origin both are the same wave
    np.testing.assert_allclose(s.probes["origin"], a * np.cos(w * t) * fac, rtol=0, atol=1e-9)
    # the bow and the stern see the wave at different phases (the test is not trivially symmetric)
    assert np.max(np.abs(s.relative["deck_edge_bow"] - s.relative["deck_edge_stern"])) > 0.5


def test_samples_take_and_concat_keep_relative(wtiv):
    t = np.arange(10) * 0.1
    x = np.zeros((10, 6))
    x[:, 2] = np.arange(10)
    s = schema_samples(wtiv, _chunk(t, x), None, {})
    a, b = s.take(slice(0, 4)), s.take(slice(4, None))
    assert len(a.relative["leg_fwd_port"]) == 4
    back = Samples.concat([a, b])
    for n in WTIV_WATCH:
        np.testing.assert_array_equal(back.relative[n], s.relative[n])
        np.testing.assert_array_equal(s.relative[n], -np.arange(10.0))  # pure heave: minus the heave


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_live_twin_to_recording_and_monitor(wtiv, tmp_path):
    """LiveTwin samples -> RecordingWriter (as the simulator node and the recorder write them) ->
    read_recording -> monitor_recording: the deck_wetness criteria get air_gap data."""
    from vtwin_recording.recording import RecordingWriter, read_recording
    from vtwin.ops.criteria import load_criteria
    from vtwin.ops.monitor import MonitorConfig, monitor_recording

    ds = load_database(wtiv, build=False)
    sea = SeaStateSetting(kind="regular", amplitude_m=1.5, period_s=8.0, heading_deg=90.0)
    live = LiveTwin(wtiv, ds, sea, rate_hz=10.0, ramp_s=5.0, duration_s=20.0)
    assert live.watch_xy == watch_point_xy(wtiv)
    s = live.samples_until(20.0)
    assert len(s) == 201 and set(s.relative) == WTIV_WATCH
    for n, r in s.relative.items():
        assert np.all(np.isfinite(r)) and np.std(r[s.t_s > 10]) > 0.1, n  # a 1.5 m wave reaches every point
    path = tmp_path / "live"
    with RecordingWriter(path, vessel_yaml=wtiv.vessel.text, trial=sea.trial(), points=list(wtiv.vessel.points),
                         probes=live.probes, watch_points=live.watch_xy) as w:
        w.write_chunk(s.t_s, pose6=s.pose6, twist6=s.twist6, imu=s.imu, probes=s.probes, relative=s.relative)
    rec = read_recording(path)
    for n in WTIV_WATCH:
        np.testing.assert_array_equal(rec.relative[n][1], s.relative[n])
        np.testing.assert_array_equal(rec.relative_xy[n], live.watch_xy[n])
    rep = monitor_recording(rec, load_criteria(), MonitorConfig(window_s=15.0, min_fill=0.5))[-1]
    got = {r.location: r for r in rep.results if r.criterion.channel == "air_gap"}
    assert {"deck_edge_port_mid", "deck_edge_bow"} <= set(got)
    assert all(r.level not in ("NO_DATA", "STALE") for r in got.values()), {k: r.level for k, r in got.items()}
    # the .rrd of the recording carries them as scalars under /relative_elevation/<point>
    import rerun as rr
    from vtwin_viewer import viewer as V

    res = V.to_rerun(path, tmp_path / "live.rrd", max_rate_hz=20.0, monitor=False)
    assert sorted(res.watch_points) == sorted(WTIV_WATCH)
    rows = []
    for c in rr.chunk.RrdReader(tmp_path / "live.rrd").stream().to_chunks():
        if c.entity_path == "/relative_elevation/deck_edge_bow" and not c.is_static:
            rb = c.to_record_batch()
            rows += [row[0] for row in rb.column("Scalars:scalars").to_pylist()]
    np.testing.assert_allclose(rows, s.relative["deck_edge_bow"], rtol=0, atol=1e-12)  # float64 scalars, 10 Hz kept
