"""Rerun viewer (vtwin_viewer.viewer): recording -> .rrd read back with rr.chunk.RrdReader; the viewer node.

Two recordings: a dense one written by ``RecordingWriter`` (50 Hz, no monitor output: tests the
downsampling and the 3D/motion/acceleration entities) and one written independently with the
``rosbags`` writer and ``serialize_cdr`` as another tool would, carrying /diagnostics and /operability
(tests the utilisation, MSI, polar and go/no-go entities). ``write_monitor_recording`` is reused by
tests/test_viewer_web.py.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from scipy.spatial.transform import Rotation
from vtwin_recording import recording as R
from vtwin_recording import topics as T
from vtwin_viewer import viewer as V
from vtwin.hydro.hull import hull_mesh
from vtwin.hydro.vessel import load_vessel

ROOT = Path(__file__).resolve().parents[1]
WTIV = load_vessel("wtiv")
Z_COG = 20.1 - 6.2  # wtiv: VCG 20.1 m above the baseline, draft 6.2 m (vessel file, Table 1)
G = 9.81  # wtiv.yaml gravity_m_s2
START_NS = 1_767_225_600 * 1_000_000_000  # 2026-01-01T00:00:00Z: wall-clock stamps in the monitor recording

MODES = {"light_manual_work": 0.6, "dp_jack_down": 1.3}  # mode -> utilisation scale of the fixture
MSI_CRIT = ("msi_4h", "P5_helideck")  # an msi_ohanlon criterion of the fixture (criterion id, location)


def _motions(t):
    """Synthetic pose (n, 6): heave 0.5 m at 8 s, roll 2 deg at 10 s, pitch 1 deg at 7 s, small yaw."""
    w = 2 * np.pi
    return np.column_stack([0.2 * np.sin(w * t / 30), 0.1 * np.cos(w * t / 40), 0.5 * np.sin(w * t / 8),
                            np.deg2rad(2.0) * np.sin(w * t / 10), np.deg2rad(1.0) * np.sin(w * t / 7 + 1.0),
                            np.deg2rad(0.5) * np.sin(w * t / 60)])


def _forces(t, k):
    """Specific force (n, 3) of point number k: distinct per point so that mix-ups show."""
    return np.column_stack([0.05 * (k + 1) * np.sin(t), 0.02 * (k + 1) * np.cos(t), G + 0.1 * (k + 1) * np.sin(2 * t)])


# ----------------------------------------------------------------------------------------- recordings
@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    """RecordingWriter recording of wtiv: 20 s at 50 Hz, all six points, no /diagnostics."""
    path = tmp_path_factory.mktemp("viewer") / "dense"
    t = np.arange(1001) * 0.02
    pts = list(WTIV.points)
    with R.RecordingWriter(path, vessel_yaml=WTIV.text, trial={"kind": "irregular", "hs_m": 2.0, "tp_s": 8.0},
                           points=pts, probes={}) as w:
        imu = {p: (_forces(t, k), np.zeros((len(t), 3))) for k, p in enumerate(pts)}
        w.write_chunk(t, pose6=_motions(t), twist6=np.zeros((len(t), 6)), imu=imu)
    return path, t, pts


def write_monitor_recording(path, *, duration_s=20.0, rate_hz=10.0):
    """A recording written with the rosbags writer alone (wall-clock stamps from START_NS).

    Pose and all wtiv IMUs at ``rate_hz``; /diagnostics at 1 Hz with one status per
    (mode, criterion, location) named as the monitor names them (utilisation ramps with time, mode
    ``dp_jack_down`` crosses 1.0 at 10 s: WARN -> ERROR) plus ``motion_monitor/input``; /operability at
    1 Hz with a polar per mode. Returns (times of the diagnostics in s from the start, pose times).
    """
    ts = R.typestore()
    M = ts.types
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    pose = _motions(t)
    quat = R.quaternion_from_rpy(pose[:, 3], pose[:, 4], pose[:, 5])
    pts = list(WTIV.points)

    def header(ti, frame):
        ns = START_NS + int(round(ti * 1e9))
        return M["std_msgs/msg/Header"](stamp=M["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                        frame_id=frame), ns

    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    add = writer.add_connection
    c_desc = add(T.DESCRIPTION, R.STRING, typestore=ts)
    c_trial = add(T.TRIAL, R.STRING, typestore=ts)
    c_pose = add(T.POSE, R.POSE_STAMPED, typestore=ts)
    c_imu = {p: add(T.point_imu(p), R.IMU, typestore=ts) for p in pts}
    c_diag = add(T.DIAGNOSTICS, V.DIAGNOSTIC_ARRAY, typestore=ts)
    c_op = add(T.OPERABILITY, R.STRING, typestore=ts)
    ser = ts.serialize_cdr
    writer.write(c_desc, START_NS, ser(M[R.STRING](data=WTIV.text), R.STRING))
    trial = {"kind": "live", "hs_m": 2.5, "tp_s": 9.0, "gamma": 3.3, "heading_deg": 150.0}
    writer.write(c_trial, START_NS, ser(M[R.STRING](data=json.dumps(trial)), R.STRING))
    V3, Q = M["geometry_msgs/msg/Vector3"], M["geometry_msgs/msg/Quaternion"]
    for i, ti in enumerate(t.tolist()):
        h, ns = header(ti, "world")
        q = Q(x=quat[i, 0], y=quat[i, 1], z=quat[i, 2], w=quat[i, 3])
        msg = M[R.POSE_STAMPED](header=h, pose=M["geometry_msgs/msg/Pose"](
            position=M["geometry_msgs/msg/Point"](x=pose[i, 0], y=pose[i, 1], z=pose[i, 2]), orientation=q))
        writer.write(c_pose, ns, ser(msg, R.POSE_STAMPED))
        for k, p in enumerate(pts):
            f = _forces(t[i:i + 1], k)[0]
            hp, _ = header(ti, p)
            imu = M[R.IMU](header=hp, orientation=q, orientation_covariance=np.zeros(9),
                           angular_velocity=V3(x=0.0, y=0.0, z=0.0), angular_velocity_covariance=np.zeros(9),
                           linear_acceleration=V3(x=f[0], y=f[1], z=f[2]), linear_acceleration_covariance=np.zeros(9))
            writer.write(c_imu[p], ns, ser(imu, R.IMU))
    KV, ST = M["diagnostic_msgs/msg/KeyValue"], M["diagnostic_msgs/msg/DiagnosticStatus"]
    headings = list(range(0, 360, 15))
    diag_t = np.arange(1.0, duration_s + 0.5, 1.0)
    for ti in diag_t.tolist():
        h, ns = header(ti, "")
        statuses = []
        for mode, scale in MODES.items():
            for crit, loc, stat in (("roll_rms", "vessel", "rms"), ("vertical_acc_rms", "P1_main_crane_rest", "rms"),
                                    (*MSI_CRIT, "msi_ohanlon")):
                u = scale * ti / duration_s * (1.5 if stat == "msi_ohanlon" else 1.0)
                level = 0 if u < 0.8 else (1 if u < 1.0 else 2)
                value = 20.0 * u if stat == "msi_ohanlon" else 0.01 * u
                vals = {"value": f"{value:.6g}", "limit": "20" if stat == "msi_ohanlon" else "0.01",
                        "unit": "percent" if stat == "msi_ohanlon" else "rad", "utilisation": f"{u:.6g}",
                        "window_s": "1200", "filled_s": f"{ti:g}", "warming_up": "true", "age_s": "0.1",
                        "statistic": stat, "channel": "acc_z" if stat == "msi_ohanlon" else "roll", "source": "test"}
                statuses.append(ST(level=level, name=f"motion_monitor/{mode}/{crit}/{loc}", message=f"u {u:.2f}",
                                   hardware_id="wtiv", values=[KV(key=k, value=v) for k, v in vals.items()]))
        statuses.append(ST(level=0, name="motion_monitor/input", message="ok", hardware_id="wtiv",
                           values=[KV(key="samples_pose", value="10")]))
        writer.write(c_diag, ns, ser(M[V.DIAGNOSTIC_ARRAY](header=h, status=statuses), V.DIAGNOSTIC_ARRAY))
        modes = {}
        for j, (mode, scale) in enumerate(MODES.items()):
            u = [scale * (0.6 + 0.4 * abs(np.sin(np.deg2rad(hd)))) for hd in headings]
            modes[mode] = {"go": scale * ti / duration_s < 1.0, "level": "OK", "utilisation": scale * ti / duration_s,
                           "governing": {"criterion": "roll_rms", "location": "vessel", "utilisation": u[10]},
                           "time_to_limit_s": 600.0 if j else None, "trend_per_h": 0.1,
                           "predicted": {"current_heading_deg": 150.0, "utilisation_at_current": u[10],
                                         "best_heading_deg": 180.0, "utilisation_at_best": u[12],
                                         "polar": {"headings_deg": headings, "utilisation": u}}}
        op = {"schema": "operability/1", "stamp_ns": ns, "vessel": "wtiv", "window_s": 1200.0, "warming_up": True,
              "sea_state": {"hs_m": 2.5, "tp_s": 9.0, "gamma": 3.3, "heading_deg": 150.0, "source": "trial"},
              "modes": modes}
        writer.write(c_op, ns, ser(M[R.STRING](data=json.dumps(op)), R.STRING))
    writer.close()
    return diag_t, t


@pytest.fixture(scope="module")
def monitored(tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "monitored"
    diag_t, pose_t = write_monitor_recording(path)
    return path, diag_t, pose_t


# ----------------------------------------------------------------------------------------- reading back
def rrd_chunks(path) -> dict:
    """entity path -> list of (is_static, record batch) of an .rrd file."""
    out: dict = {}
    for c in rr.chunk.RrdReader(path).stream().to_chunks():
        out.setdefault(c.entity_path, []).append((c.is_static, c.to_record_batch()))
    return out


def temporal(chunks, entity, column):
    """(sim_time s, first instance of each row) of one component of an entity, over its temporal chunks."""
    ts, vs = [], []
    for static, rb in chunks.get(entity, []):
        if static or column not in rb.schema.names:
            continue
        ts += [x.value * 1e-9 for x in rb.column(V.TIMELINE)]
        vs += [row[0] if row else None for row in rb.column(column).to_pylist()]
    order = np.argsort(ts, kind="stable")
    return np.asarray(ts)[order], [vs[i] for i in order]


def static_value(chunks, entity, column):
    for static, rb in chunks.get(entity, []):
        if static and column in rb.schema.names:
            return rb.column(column).to_pylist()[0]
    return None


# ----------------------------------------------------------------------------------------- tests
def test_downsample_stride():
    t50 = np.arange(100) * 0.02
    assert V.downsample_stride(t50, 20.0) == 3  # 50 Hz -> every 3rd = 16.7 Hz <= 20 Hz
    assert V.downsample_stride(t50, 50.0) == 1  # exactly at the limit: kept whole
    assert V.downsample_stride(t50, 10.0) == 5
    assert V.downsample_stride(t50[:1], 10.0) == 1


def test_polar_orientation():
    """Bow up, port left in the 2D view (y down), drawn where the waves come from: 180 deg (head seas)
    up, 90 deg (from starboard) right, 0 deg (following) down, 270 deg (from port) left."""
    xy = V.polar_xy([0.0, 90.0, 180.0, 270.0], 2.0)
    np.testing.assert_allclose(xy, [[0, 2], [2, 0], [0, -2], [-2, 0]], atol=1e-12)  # exact trigonometry


def test_to_rerun_dense(dense, tmp_path):
    path, t, pts = dense
    out = tmp_path / "dense.rrd"
    res = V.to_rerun(path, out, max_rate_hz=20.0, monitor=False)
    assert res.pose_stride == 3 and res.pose_samples == len(range(0, 1001, 3)) == 334
    assert res.diagnostics_source == "none" and set(res.points) == set(pts)

    reader = rr.chunk.RrdReader(out)
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) == 1, "the blueprint built in code must be in the file"
    ch = rrd_chunks(out)

    # hull: every triangle of the body-frame mesh, three unshared vertices each
    verts = static_value(ch, "/world/vessel/body/hull", "Mesh3D:vertex_positions")
    assert verts is not None and len(verts) == 3 * len(hull_mesh(WTIV).triangles())
    v = np.asarray(verts)
    # the hull spans AP to FP (Lpp 125 m); 1e-3 m: float32 vertices of coordinates up to 125 m
    assert v[:, 0].min() == pytest.approx(0.0, abs=1e-3) and v[:, 0].max() == pytest.approx(125.0, abs=1e-3)
    # body frame -> ship axes about the CoG (no trim: R0 = I)
    tr = static_value(ch, "/world/vessel/body", "Transform3D:translation")
    assert tr == [pytest.approx([-62.5, 0.0, -20.1], abs=1e-5)]  # float32 in the file
    for p in pts:
        e = f"/world/vessel/body/points/{p}"
        assert static_value(ch, e, "Points3D:labels") == [p]
        np.testing.assert_allclose(static_value(ch, e, "Points3D:positions"), [WTIV.points[p]], atol=1e-5)  # float32
        assert f"/world/vessel/acc/{p}" in ch

    # pose transform: one row per kept sample, time range = the recording's (stride 3 drops the last 0.02 s)
    tt, trans = temporal(ch, "/world/vessel", "Transform3D:translation")
    assert len(tt) == 334
    np.testing.assert_allclose(tt, t[::3], atol=1e-9)  # ns timeline
    assert tt[0] == 0.0 and t[-1] - 3 * 0.02 < tt[-1] <= t[-1]
    assert (res.t_start_s, res.t_end_s) == (tt[0], pytest.approx(tt[-1], abs=1e-9))  # ns timeline
    pose = _motions(t[::3])
    np.testing.assert_allclose(np.asarray(trans)[:, 2], pose[:, 2] + Z_COG, atol=1e-5)  # float32 in the file
    _, quat = temporal(ch, "/world/vessel", "Transform3D:quaternion")
    ypr = Rotation.from_quat(np.asarray(quat)).as_euler("ZYX")  # intrinsic z-y-x = R = Rz Ry Rx
    np.testing.assert_allclose(ypr[:, ::-1], pose[:, 3:], atol=1e-6)  # float32 quaternions

    # time series
    for name, j, scale in (("heave_m", 2, 1.0), ("roll_deg", 3, 180 / np.pi), ("pitch_deg", 4, 180 / np.pi)):
        ts, vals = temporal(ch, f"/motions/{name}", "Scalars:scalars")
        assert len(ts) == 334
        np.testing.assert_allclose(np.ravel(vals), pose[:, j] * scale, atol=1e-9)  # float64 scalars, recomputed
    for k, p in enumerate(pts):
        ts, az = temporal(ch, f"/acceleration/{p}/z", "Scalars:scalars")
        assert len(ts) == 334
        np.testing.assert_allclose(np.ravel(az), _forces(t[::3], k)[:, 2] - G, atol=1e-9)  # acc_ship = f - g
        _, vec = temporal(ch, f"/world/vessel/acc/{p}", "Arrows3D:vectors")
        scale = 0.1 * 125.0  # default arrow scale: 0.1 Lpp per m/s^2
        np.testing.assert_allclose(np.asarray(vec)[:, 2], (_forces(t[::3], k)[:, 2] - G) * scale,
                                   atol=1e-4)  # float32 arrows of up to ~10 m


def test_to_rerun_diagnostics_and_operability(monitored, tmp_path):
    path, diag_t, pose_t = monitored
    out = tmp_path / "monitored.rrd"
    res = V.to_rerun(path, out)
    assert res.diagnostics_source == "recording"
    assert res.diagnostics_messages == len(diag_t) == 20 and res.operability_messages == 20
    assert res.pose_stride == 1 and res.pose_samples == len(pose_t)  # 10 Hz <= 20 Hz
    ch = rrd_chunks(out)
    tt, _ = temporal(ch, "/world/vessel", "Transform3D:translation")
    # wall-clock stamps minus the first one; 1e-9 s: the timeline is integer ns
    assert tt[0] == pytest.approx(0.0, abs=1e-9) and tt[-1] == pytest.approx(20.0, abs=1e-9)
    for mode, scale in MODES.items():
        for crit, loc in (("roll_rms", "vessel"), ("vertical_acc_rms", "P1_main_crane_rest"), MSI_CRIT):
            ts, u = temporal(ch, f"/diagnostics/utilisation/{mode}/{crit}/{loc}", "Scalars:scalars")
            np.testing.assert_allclose(ts, diag_t, atol=1e-9)  # same timeline as the pose
            f = 1.5 if crit == MSI_CRIT[0] else 1.0
            np.testing.assert_allclose(np.ravel(u), scale * f * diag_t / 20.0, rtol=1e-5)  # 6 digits in the strings
        ts, msi = temporal(ch, f"/diagnostics/msi/{mode}/{MSI_CRIT[0]}/{MSI_CRIT[1]}", "Scalars:scalars")
        np.testing.assert_allclose(np.ravel(msi), 20.0 * 1.5 * scale * diag_t / 20.0,
                                   rtol=1e-5)  # values written with 6 significant digits
        assert f"/diagnostics/msi/{mode}/roll_rms/vessel" not in ch  # only msi_* statistics are MSI
        ts, strips = temporal(ch, f"/operability/polar/modes/{mode}", "LineStrips2D:strips")
        assert len(ts) == 20
        xy = np.asarray(strips[-1])
        assert len(xy) == 25  # 24 headings, closed
        r = np.hypot(xy[:, 0], xy[:, 1])
        np.testing.assert_allclose(r[12], scale * 0.6, rtol=1e-6)  # 180 deg: u = 0.6 scale; float32 points
        assert xy[12, 1] < 0 and abs(xy[12, 0]) < 1e-6  # 180 deg (head seas) drawn at the top (y down)
    assert "/operability/polar/grid/rings" in ch
    rings = static_value(ch, "/operability/polar/grid/rings", "LineStrips2D:strips")
    assert any(np.allclose(np.hypot(*np.asarray(s).T), 1.0, atol=1e-6) for s in rings)  # limit circle; float32
    _, docs = temporal(ch, "/operability/summary", "TextDocument:text")
    assert "NO-GO" in docs[-1] and "GO" in docs[0] and "NO-GO" not in docs[0]  # dp_jack_down crosses 1.0
    _, logs = temporal(ch, "/diagnostics/log", "TextLog:text")
    assert any("dp_jack_down/roll_rms/vessel: ERROR" in s for s in logs)
    assert any("dp_jack_down/roll_rms/vessel: WARN" in s for s in logs)
    assert "/info" in ch


def test_to_rerun_offline_monitor(dense, tmp_path):
    """No /diagnostics in the recording: computed with vtwin.ops.monitor when it is there, else a note."""
    path, t, pts = dense
    res = V.to_rerun(path, tmp_path / "offline.rrd", max_rate_hz=5.0)
    try:
        import vtwin.ops.criteria  # noqa: F401
        import vtwin.ops.monitor  # noqa: F401
    except ImportError:
        assert res.diagnostics_source == "none" and any("offline monitor" in n for n in res.notes)
        pytest.skip("vtwin.ops.monitor / vtwin.ops.criteria not importable: the note path was checked")
    assert res.diagnostics_source == "computed", res.notes
    assert res.diagnostics_messages == 20  # every 1 s from t0 + 1 s to 20 s
    ch = rrd_chunks(tmp_path / "offline.rrd")
    assert any(e.startswith("/diagnostics/utilisation/") for e in ch)


def test_logger_live_form(tmp_path):
    """One-sample calls (the node's path) log at the given time; NaN poses are dropped, not drawn."""
    rec = rr.RecordingStream("test", recording_id="live")
    rec.save(tmp_path / "live.rrd")
    lg = V.RerunLogger(rec)
    lg.log_vessel(WTIV, False)
    lg.log_pose(1.5, [0, 0, 0.1, 0, 0, 0])
    lg.log_pose(1.6, [0, 0, np.nan, 0, 0, 0])
    lg.log_imu("cog", 1.5, [0.0, 0.0, G + 0.2])
    lg.log_diagnostics(2.0, [{"name": "motion_monitor/m/c/vessel", "level": b"\x01", "message": "",
                              "values": {"utilisation": "0.9", "statistic": "rms"}}])
    rec.flush()
    rec.disconnect()
    ch = rrd_chunks(tmp_path / "live.rrd")
    assert "/world/vessel/body/hull" not in ch  # mesh=False: points and frames only
    tt, trans = temporal(ch, "/world/vessel", "Transform3D:translation")
    np.testing.assert_allclose(tt, [1.5], atol=1e-9)  # ns timeline
    assert trans[0][2] == pytest.approx(Z_COG + 0.1, abs=1e-5)  # float32 translation
    _, az = temporal(ch, "/acceleration/cog/z", "Scalars:scalars")
    assert np.ravel(az) == pytest.approx([0.2], abs=1e-12)  # float64 scalars: (g + 0.2) - g rounding only
    ts, u = temporal(ch, "/diagnostics/utilisation/m/c/vessel", "Scalars:scalars")
    assert list(ts) == [2.0] and np.ravel(u) == pytest.approx([0.9], abs=1e-15)  # parsed from "0.9" exactly
    _, log = temporal(ch, "/diagnostics/log", "TextLog:text")
    assert log == ["motion_monitor/m/c/vessel: WARN"]


NODE_SCRIPT = textwrap.dedent("""
    import json, sys, time
    import rclpy
    import rclpy.executors
    from rclpy.node import Node
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PointStamped, PoseStamped
    from sensor_msgs.msg import Imu
    from std_msgs.msg import String
    from vessel_sim.ros_common import DATA, LATCHED
    from vtwin_viewer.viewer_node import ViewerNode
    from rclpy.parameter import Parameter
    from vtwin.hydro.vessel import load_vessel

    rclpy.init()
    text = load_vessel("wtiv").text
    pub = Node("viewer_test_pub")
    p_desc = pub.create_publisher(String, "/vessel/description", LATCHED)
    p_desc.publish(String(data=text))
    node = ViewerNode(parameter_overrides=[Parameter("viewer", value="save"), Parameter("save_path", value=sys.argv[1]),
                                           Parameter("max_rate_hz", value=20.0)])
    p_pose = pub.create_publisher(PoseStamped, "/vessel/pose", DATA)
    p_imu = pub.create_publisher(Imu, "/vessel/points/cog/imu", DATA)
    p_rel = pub.create_publisher(PointStamped, "/vessel/watch/deck_edge_bow/relative_elevation", DATA)
    p_diag = pub.create_publisher(DiagnosticArray, "/diagnostics", 10)
    ex = rclpy.executors.SingleThreadedExecutor()
    ex.add_node(node); ex.add_node(pub)
    deadline = time.monotonic() + 8.0
    while not node.points and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    k = 0
    while (node.counts["pose"] < 10 or node.counts["imu"] < 10 or node.counts["diagnostics"] < 1
           or node.counts["relative"] < 10) and time.monotonic() < deadline:
        m = PoseStamped(); m.header.frame_id = "world"
        m.header.stamp.sec, m.header.stamp.nanosec = k // 20, (k % 20) * 50_000_000  # 20 Hz sim time
        m.pose.position.z = 0.25; m.pose.orientation.w = 1.0
        p_pose.publish(m)
        i = Imu(); i.header = m.header; i.header.frame_id = "cog"; i.linear_acceleration.z = 9.91
        p_imu.publish(i)
        r = PointStamped(); r.header = m.header; r.header.frame_id = "world"; r.point.z = 0.3
        p_rel.publish(r)
        if k % 20 == 0:
            d = DiagnosticArray(); d.header = m.header
            d.status = [DiagnosticStatus(level=DiagnosticStatus.WARN, name="motion_monitor/m/c/vessel",
                                         values=[KeyValue(key="utilisation", value="0.85")])]
            p_diag.publish(d)
        k += 1
        for _ in range(3):
            ex.spin_once(timeout_sec=0.01)
    print(json.dumps({"counts": node.counts, "points": sorted(node.points)}))
    node.close(); node.destroy_node(); pub.destroy_node(); rclpy.shutdown()
""")


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_viewer_node_saves_live_topics(tmp_path):
    """ViewerNode in a subprocess (private ROS_DOMAIN_ID, loopback profile of scripts/env.sh) -> .rrd."""
    pytest.importorskip("rclpy")
    out = tmp_path / "live.rrd"
    env = dict(os.environ, ROS_DOMAIN_ID=str(150 + random.randrange(80)))
    r = subprocess.run([sys.executable, "-c", NODE_SCRIPT, str(out)], env=env, capture_output=True, text=True,
                       timeout=60, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["points"] == sorted(WTIV.points), "IMU subscriptions come from the description's points"
    assert info["counts"]["pose"] >= 10 and info["counts"]["imu"] >= 10 and info["counts"]["diagnostics"] >= 1, info
    assert info["counts"]["relative"] >= 10, "watch-point subscriptions come from the description's watch points"
    ch = rrd_chunks(out)
    assert "/world/vessel/body/hull" in ch
    tt, trans = temporal(ch, "/world/vessel", "Transform3D:translation")
    assert len(tt) == info["counts"]["pose"]
    assert np.all(np.diff(tt) >= 0.05 - 1e-9)  # 20 Hz sim-time stamps, none dropped or doubled at 20 Hz max
    assert trans[0][2] == pytest.approx(Z_COG + 0.25, abs=1e-5)  # float32 translation
    _, az = temporal(ch, "/acceleration/cog/z", "Scalars:scalars")
    assert np.ravel(az) == pytest.approx(0.1, abs=1e-12)  # 9.91 - g: float64 rounding only
    _, rel = temporal(ch, "/relative_elevation/deck_edge_bow", "Scalars:scalars")
    assert len(rel) == info["counts"]["relative"] and np.ravel(rel) == pytest.approx(0.3, abs=1e-12)
    assert "/diagnostics/utilisation/m/c/vessel" in ch
