"""ROS 2 integration: real rclpy nodes in separate processes over DDS on loopback.

sim -> monitor -> /diagnostics levels follow the sea state; recorder -> bag -> read back with an
independent reader (rosbags) with every topic and message count; replay -> monitor equals live;
kill -9 of the recorder leaves a readable bag; malformed and NaN messages do not crash the monitor;
``vtwin up`` runs end to end and every UDP socket of its nodes is bound to 127.0.0.1.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosproc import ROOT, NodeProcess, apply_env, ros_env, spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # 10-45 s each: processes, DDS discovery

RATE_HZ = 20.0
WTIV_WATCH = ("deck_edge_port_mid", "deck_edge_stbd_mid", "deck_edge_bow", "deck_edge_stern", "leg_fwd_port",
              "leg_fwd_stbd", "leg_aft_port", "leg_aft_stbd")  # wtiv's watch points (relative elevation topics)
RTF_KILL = 5.0  # the recorder keeps up with 5x (900 messages/s) next to the simulator on 2 cores


@pytest.fixture
def env(tmp_path):
    e = ros_env(tmp_path)
    apply_env(e)
    return e


@pytest.fixture
def probe(env):
    """A node in the test process collecting /diagnostics and /operability."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    from std_msgs.msg import String

    rclpy.init()
    node = Node("test_probe")
    node.diag = []
    node.op = []
    node.create_subscription(DiagnosticArray, "/diagnostics", node.diag.append, 100)
    node.create_subscription(String, "/operability", lambda m: node.op.append(json.loads(m.data)), 100)
    yield node
    node.destroy_node()
    rclpy.shutdown()


def _levels(arr) -> dict:
    return {s.name: int.from_bytes(s.level, "little") if isinstance(s.level, bytes) else int(s.level)
            for s in arr.status}


def _values(st) -> dict:
    return {kv.key: kv.value for kv in st.values}


def _set_param(node, target: str, name: str, value: float) -> bool:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    cli = node.create_client(SetParameters, f"/{target}/set_parameters")
    assert cli.wait_for_service(timeout_sec=20.0), f"/{target}/set_parameters not available"
    req = SetParameters.Request()
    req.parameters = [Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                double_value=float(value)))]
    fut = cli.call_async(req)
    assert spin_until(node, fut.done, 20.0), "set_parameters timed out"
    return bool(fut.result().results[0].successful)


def test_sim_monitor_levels_follow_sea_state(env, probe, tmp_path):
    """Low sea: the cruise-liner vertical acceleration at the helideck is OK; Hs raised to 7 m while
    running: it turns ERROR (limit 0.02 g rms, NORDFORSK; linear response ~0.12 m/s^2 rms per m of Hs
    in these beam seas, so 0.3 m is well below it and 7 m far above)."""
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 20.0, "min_fill": 0.5, "use_sim_time": True,
                                                     "operability": False}, env, tmp_path / "monitor.log")
    sim = NodeProcess("vessel_sim.sim_node", {"hs_m": 0.3, "tp_s": 9.0, "heading_deg": 90.0, "real_time_factor": 5.0,
                                              "wait_for_subscribers": 1, "ramp_s": 5.0}, env, tmp_path / "sim.log")
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        assert sim.wait_for("ready:", 90), sim.text()
        name = "motion_monitor/nordforsk_cruise_liner/vertical_acc_rms/P5_helideck"

        def level_is(lv):
            return lambda: bool(probe.diag) and _levels(probe.diag[-1]).get(name) == lv

        assert spin_until(probe, level_is(0), 60), (
            [(_levels(d).get(name)) for d in probe.diag[-5:]], mon.text()[-2000:])
        u_calm = float(_values(next(s for s in probe.diag[-1].status if s.name == name))["utilisation"])
        assert _set_param(probe, "vessel_sim", "hs_m", 7.0)
        assert spin_until(probe, level_is(2), 90), ([(_levels(d).get(name)) for d in probe.diag[-5:]], sim.text()[-2000:])
        u_storm = float(_values(next(s for s in probe.diag[-1].status if s.name == name))["utilisation"])
        # linear response: roll rms scales with Hs (7 / 0.3 = 23); > 5x leaves room for the window mixing both seas
        assert u_storm > 5 * u_calm
        assert sim.proc.poll() is None and mon.proc.poll() is None
    finally:
        sim.stop()
        mon.stop()


def _read_bag(path):
    from rosbags.rosbag2 import Reader

    counts, stamps, order = {}, {}, []
    with Reader(path) as r:
        for c in r.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        for c, t, _ in r.messages():
            stamps.setdefault(c.topic, []).append(t)
            order.append(c.topic)
    return counts, stamps, order


def _run_recorded(env, tmp_path, bag, *, duration_s=20.0, rtf=10.0, monitor=False, window_s=20.0):
    rec = NodeProcess("vessel_sim.recorder_node", {"output": str(bag), "use_sim_time": True}, env,
                      tmp_path / "recorder.log")
    procs = [rec]
    consumers = 1
    if monitor:
        procs.append(NodeProcess("motion_monitor.monitor_node", {"window_s": window_s, "use_sim_time": True,
                                                                 "operability": False},
                                 env, tmp_path / "monitor.log"))
        consumers += 1
    try:
        for p in procs:
            assert p.wait_for("ready:", 60), p.text()
        sim = NodeProcess("vessel_sim.sim_node", {"hs_m": 2.5, "tp_s": 8.0, "heading_deg": 120.0,
                                                  "real_time_factor": rtf, "duration_s": duration_s,
                                                  "wait_for_subscribers": consumers}, env, tmp_path / "sim.log")
        sim.proc.wait(120)
        assert sim.proc.returncode == 0, sim.text()
        time.sleep(2.0)  # the monitor's last evaluation reaches the recorder
    finally:
        for p in reversed(procs):
            assert p.stop() == 0, p.text()[-3000:]
    return sim


def test_recorder_bag_read_back_with_rosbags(env, tmp_path):
    from vtwin.hydro.vessel import load_vessel

    bag = tmp_path / "run"
    _run_recorded(env, tmp_path, bag, duration_s=15.0, rtf=10.0)
    counts, stamps, order = _read_bag(bag)
    n = int(round(15.0 * RATE_HZ)) + 1  # samples at t = 0, 0.05, ..., 15.0
    vessel = load_vessel("wtiv")
    points, watch = list(vessel.points), list(vessel.watch_points)
    assert len(watch) == 8  # four deck edges and four legs
    assert counts["/vessel/description"] >= 1 and counts["/trial"] >= 1
    for topic in ["/vessel/pose", "/vessel/twist", "/clock", "/waves/origin/elevation",
                  *[f"/vessel/points/{p}/imu" for p in points],
                  *[f"/vessel/watch/{w}/relative_elevation" for w in watch]]:
        assert counts.get(topic) == n, (topic, counts.get(topic), n)
    # the description is the first message of the recording (the recorder holds data back until it came)
    assert order[0] == "/vessel/description", order[:5]
    assert min(min(t) for t in stamps.values()) == stamps["/vessel/description"][0]
    from vtwin_recording.recording import read_recording

    rec = read_recording(bag)
    assert rec.pose[0].shape == (n,) and np.allclose(np.diff(rec.pose[0]), 1 / RATE_HZ, atol=1e-6)
    assert set(rec.imu) == set(points)
    # relative wave elevation at every watch point: finite, time-aligned with the pose, and moving (Hs 2.5 m)
    assert set(rec.relative) == set(watch)
    for w in watch:
        t_r, r = rec.relative[w]
        np.testing.assert_array_equal(t_r, rec.pose[0])
        assert np.all(np.isfinite(r)) and np.std(r) > 0.05, (w, np.std(r))


def test_recorder_survives_sigkill(env, tmp_path, figures):
    """kill -9 of the recorder mid-run leaves a bag that opens and holds the data up to the last chunk."""
    from vtwin_recording.bag import repair
    from vtwin_recording.recording import read_recording

    bag = tmp_path / "killed"
    rec = NodeProcess("vessel_sim.recorder_node", {"output": str(bag), "use_sim_time": True,
                                                   "chunk_size_bytes": 65536}, env, tmp_path / "recorder.log")
    assert rec.wait_for("ready:", 60), rec.text()
    sim = NodeProcess("vessel_sim.sim_node", {"hs_m": 2.0, "real_time_factor": RTF_KILL, "duration_s": 600.0,
                                              "wait_for_subscribers": 1}, env, tmp_path / "sim.log")
    try:
        assert sim.wait_for("ready:", 90), sim.text()
        t_ready = time.monotonic()
        time.sleep(8.0)  # about 40 s of simulated data, several 64 kB chunks
        rec.proc.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        rec.proc.wait(10)
    finally:
        sim.stop()
        rec.stop()
    report = repair(bag)
    r = read_recording(report.output)
    t = r.pose[0]
    assert np.all(np.diff(t) > 0) and np.allclose(np.diff(t), 1 / RATE_HZ, atol=1e-6)  # a gap-free prefix
    published = (t_kill - t_ready) * RTF_KILL * RATE_HZ  # samples the simulator had published at the kill
    # what a kill may lose: the recorder's flush period (1 s wall) plus a chunk being compressed and the
    # DDS delivery delay: 2.5 s of samples; the 0.1 s polling of wait_for shifts `published` by 10 samples
    assert t.size >= published - 2.5 * RTF_KILL * RATE_HZ - 10, (t.size, published, str(report))
    assert t.size <= published + 10
    assert r.vessel_yaml and "wtiv" in r.vessel_yaml
    figures.update(probe="kill -9 of the recorder node mid-run, then bag repair", published_samples=round(published),
                   kept_samples=int(t.size), lost_s=round(max(published - t.size, 0) / RATE_HZ, 2),
                   gap_free=True, bound_s=2.5 * RTF_KILL)


def test_monitor_holds_samples_that_arrive_before_the_description(env):
    """A replay publishes /vessel/description together with the first samples, and the executor may run a
    data callback first: those samples are held and fed once the vessel is known, not dropped (a dropped
    first sample made the replayed 1 s window differ from the live one)."""
    import rclpy
    from motion_monitor.monitor_node import MotionMonitorNode
    from std_msgs.msg import String
    from vtwin_recording.recording import encode_samples
    from vtwin.hydro.vessel import load_vessel

    v = load_vessel("wtiv")
    point = next(iter(v.points))
    n = 3
    stamps = np.arange(n, dtype=np.int64) * 50_000_000
    f = np.tile([0.0, 0.0, 9.81], (n, 1))
    streams = {t: (buf, size) for t, buf, size in
               encode_samples(stamps, pose6=np.zeros((n, 6)), imu={point: (f, np.zeros((n, 3)))}, with_clock=False)}
    buf, size = streams[f"/vessel/points/{point}/imu"]
    rclpy.init()
    try:
        node = MotionMonitorNode()
        try:
            for i in range(n):
                node._on_imu(point, bytes(buf[i * size:(i + 1) * size]))
            assert node.monitor is None and f"imu/{point}" not in node.latest
            node._on_description(String(data=v.text))
            assert node.latest[f"imu/{point}"][0] == pytest.approx(stamps[-1] * 1e-9)
            assert not node.rejected, node.rejected
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown()


def rec_live_name(rec) -> str:
    from vtwin.hydro.vessel import vessel_from_text

    return vessel_from_text(rec.vessel_yaml).name


def test_replay_equals_live(env, tmp_path):
    """The monitor computes the same window statistics from a replay as it did live."""
    from rosbags.rosbag2 import Reader
    from vtwin_recording.recording import typestore

    bag = tmp_path / "live"
    _run_recorded(env, tmp_path, bag, duration_s=40.0, rtf=10.0, monitor=True, window_s=20.0)
    ts = typestore()

    def diags(path):
        out = {}
        with Reader(path) as r:
            cons = [c for c in r.connections if c.topic == "/diagnostics"]
            for c, t, data in r.messages(connections=cons):
                m = ts.deserialize_cdr(data, "diagnostic_msgs/msg/DiagnosticArray")
                stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                out[stamp] = {s.name: (s.level, dict((kv.key, kv.value) for kv in s.values)) for s in m.status}
        return out

    live = diags(bag)
    assert len(live) >= 30, len(live)  # evaluations at each 1 s of the 40 s data clock
    # replay the recording (without its /diagnostics) into a fresh monitor, recording what it says
    bag2 = tmp_path / "replayed"
    rec = NodeProcess("vessel_sim.recorder_node", {"output": str(bag2), "use_sim_time": True,
                                                   "topics": ["^/diagnostics$", "^/operability$"]}, env,
                      tmp_path / "recorder2.log")
    # late_after_s: this test compares values, not timeliness. At 10x a slow machine falls more than 10 s of
    # data clock behind and the node then (rightly) publishes STALE, which is not comparable (CI, stop 21:
    # 14 of 33 documents fresh).
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 20.0, "use_sim_time": True, "operability": False,
                                                      "late_after_s": 3600.0},
                      env, tmp_path / "monitor2.log")
    try:
        assert rec.wait_for("ready:", 60) and mon.wait_for("ready:", 60)
        rp = subprocess.run([sys.executable, "-m", "vtwin_bringup.cli", "replay", str(bag), "--rate", "10",
                             "--wait-for-subscribers", "1", "--topics", "/vessel/pose", "/vessel/twist", "/clock",
                             *[f"/vessel/points/{p}/imu" for p in ("P1_main_crane_rest", "P2_aux_crane_rest",
                                                                    "P3_fwd_jacking_guide", "P4_aft_jacking_guide",
                                                                    "P5_helideck", "cog")],
                             "/waves/origin/elevation",
                             *[f"/vessel/watch/{w}/relative_elevation" for w in WTIV_WATCH]],
                            env=env, capture_output=True, text=True, timeout=120)
        assert rp.returncode == 0, rp.stdout + rp.stderr
        time.sleep(2.0)
    finally:
        mon.stop()
        rec.stop()
    replayed = diags(bag2)
    common = sorted(set(live) & set(replayed))
    assert len(common) >= 25, (sorted(live)[-5:], sorted(replayed)[-5:])  # both evaluate on the 1 s grid
    # every common evaluation but the first (before data) and the last two (repeated after the input
    # stopped, for wall-clock liveness)
    compared = 0
    for t in common[1:-2]:
        for name, (lvl, vals) in live[t].items():
            if name == "motion_monitor/input":
                continue
            lvl2, vals2 = replayed[t][name]
            v1, v2 = float(vals["value"]), float(vals2["value"])
            if math.isnan(v1):
                assert math.isnan(v2), (t, name)
                continue
            # the evaluations wait for every stream (data clock), so both see the same samples: equal to the
            # 6 significant digits of the message
            assert v2 == pytest.approx(v1, rel=2e-6, abs=1e-12), (t, name, v1, v2, live[t].get("motion_monitor/input"),
                                                                   replayed[t].get("motion_monitor/input"))
            # levels too, unless one run was late (a busy node publishes its statuses STALE: "late: ...")
            if lvl != 3 and lvl2 != 3:
                assert lvl2 == lvl, (t, name)
            compared += 1
    assert compared >= 20 * len(common[1:-2])
    # /operability: the replayed node's documents are the core's (vtwin.ops.advisor.replay_documents, as
    # `vtwin monitor-offline --json` prints them) over the same recording on the node's 1 s grid
    from vtwin.ops.advisor import replay_documents
    from vtwin.ops.criteria import load_criteria
    from vtwin.ops.monitor import MonitorConfig, monitor_recording
    from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA
    from vtwin_recording.recording import read_recording

    node_docs = {}
    with Reader(bag2) as r:
        for c, t, data in r.messages(connections=[c for c in r.connections if c.topic == "/operability"]):
            d = json.loads(ts.deserialize_cdr(data, "std_msgs/msg/String").data)
            node_docs.setdefault(d["stamp_ns"], d)  # the first of an instant (later: liveness repeats)
    rec_live = read_recording(bag)
    first = min(float(rec_live.pose[0][0]), *(float(v[0][0]) for v in rec_live.imu.values()))
    reps = monitor_recording(rec_live, load_criteria(), MonitorConfig(window_s=20.0), every_s=1.0,
                             t_start_s=math.floor(first) + 1.0, at_samples=True)
    core = {d["stamp_ns"]: d for d in replay_documents(reps, rec_live.trial, rec_live_name(rec_live),
                                                       default_gamma=DEFAULT_SEA.gamma)}
    same = sorted(set(node_docs) & set(core))[1:-2]
    assert len(same) >= 20, (sorted(node_docs)[:3], sorted(core)[:3])
    fresh = [t for t in same if not any(m["level"] == "STALE" for m in node_docs[t]["modes"].values())]
    # STALE now only from a dead input (no message for stale_wall_s of wall time), at the very end
    assert len(fresh) >= max(15, len(same) - 2), (len(fresh), len(same))
    for t in fresh:
        a, b = node_docs[t], core[t]
        assert a["modes"].keys() == b["modes"].keys() and a["sea_state"] == b["sea_state"], t
        for mode in a["modes"]:
            ma, mb = a["modes"][mode], b["modes"][mode]
            assert (ma["go"], ma["level"], ma["governing"] is None) == (mb["go"], mb["level"], mb["governing"] is None)
            if ma["utilisation"] is not None:
                # the node adds samples a message at a time, the core in batches: equal to rounding
                assert mb["utilisation"] == pytest.approx(ma["utilisation"], rel=1e-6), (t, mode)


def test_monitor_survives_malformed_messages(env, probe, tmp_path):
    """NaN, wrong frame, non-monotonic stamps, unknown points: counted, reported, node keeps running."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Imu
    from std_msgs.msg import String
    from vessel_sim.ros_common import DATA, LATCHED
    from vtwin.hydro.vessel import load_vessel

    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 30.0}, env, tmp_path / "monitor.log")
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        desc = probe.create_publisher(String, "/vessel/description", LATCHED)
        pose = probe.create_publisher(PoseStamped, "/vessel/pose", DATA)
        imu = probe.create_publisher(Imu, "/vessel/points/P1_main_crane_rest/imu", DATA)
        ghost = probe.create_publisher(Imu, "/vessel/points/not_a_point/imu", DATA)
        desc.publish(String(data=load_vessel("wtiv").text))
        assert spin_until(probe, lambda: pose.get_subscription_count() > 0 and imu.get_subscription_count() > 0, 20)
        spin_until(probe, lambda: False, 1.0)
        t0 = time.time()

        def stamp(msg, t):
            msg.header.stamp.sec = int(t)
            msg.header.stamp.nanosec = int((t % 1) * 1e9)

        for i in range(40):
            m = PoseStamped()
            m.header.frame_id = "world"
            stamp(m, t0 + 0.05 * i)
            m.pose.orientation.w = 1.0
            if i == 10:
                m.pose.position.z = float("nan")
            if i == 20:
                m.header.frame_id = "map"
            if i == 30:
                stamp(m, t0)  # back in time
            pose.publish(m)
            k = Imu()
            k.header.frame_id = "P1_main_crane_rest" if i != 5 else "base_link"
            stamp(k, t0 + 0.05 * i)
            k.linear_acceleration.z = 9.81 if i != 7 else float("nan")
            k.linear_acceleration.x = 0.0 if i != 7 else float("nan")
            k.linear_acceleration.y = 0.0 if i != 7 else float("nan")
            imu.publish(k)
            g = Imu()
            g.header.frame_id = "not_a_point"
            stamp(g, t0 + 0.05 * i)
            ghost.publish(g)
            spin_until(probe, lambda: False, 0.02)

        def input_status():
            for d in reversed(probe.diag):
                for s in d.status:
                    if s.name == "motion_monitor/input":
                        v = _values(s)
                        if any(k.startswith("malformed_pose") for k in v):
                            return v
            return None

        assert spin_until(probe, lambda: (input_status() or {}).get("samples_pose") is not None and
                          sum(int(v) for k, v in input_status().items() if k.startswith("malformed_")) >= 5, 30), (
            input_status(), mon.text()[-2000:])
        v = input_status()
        bad = {k: int(x) for k, x in v.items() if k.startswith("malformed_")}
        assert any("pose" in k for k in bad) and any("P1_main_crane_rest" in k for k in bad), bad
        assert any("not_a_point" in k for k in bad), bad
        assert mon.proc.poll() is None, mon.text()
    finally:
        assert mon.stop() == 0, mon.text()[-3000:]


class _Feed:
    """Publishes the wtiv description, /vessel/pose and P1's Imu from the test's probe node (the live tests of
    issue 16), stamped with the time it is told; ``evaluations()`` lists the monitor's arrays received."""

    def __init__(self, probe):
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import Imu
        from std_msgs.msg import String
        from vessel_sim.ros_common import DATA, LATCHED
        from vtwin.hydro.vessel import load_vessel

        self.probe, self.Pose, self.Imu = probe, PoseStamped, Imu
        self.desc = probe.create_publisher(String, "/vessel/description", LATCHED)
        self.pose = probe.create_publisher(PoseStamped, "/vessel/pose", DATA)
        self.imu = probe.create_publisher(Imu, "/vessel/points/P1_main_crane_rest/imu", DATA)
        self.desc.publish(String(data=load_vessel("wtiv").text))
        assert spin_until(probe, lambda: self.pose.get_subscription_count() > 0
                          and self.imu.get_subscription_count() > 0, 20)
        spin_until(probe, lambda: False, 1.0)
        self.t0 = float(int(time.time()))
        self.sent = 0

    @staticmethod
    def _stamp(msg, t):
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int(round((t % 1) * 1e9))

    def publish(self, t, imu_t=None, spin_s=0.05):
        """One pose and one Imu at data time t (the Imu stamped imu_t if given), then spin spin_s."""
        m = self.Pose()
        m.header.frame_id = "world"
        self._stamp(m, t)
        m.pose.orientation.w = 1.0
        m.pose.position.z = 0.2 * math.sin(t)
        self.pose.publish(m)
        k = self.Imu()
        k.header.frame_id = "P1_main_crane_rest"
        self._stamp(k, t if imu_t is None else imu_t)
        k.linear_acceleration.z = 9.81 + 0.05 * math.sin(t)
        self.imu.publish(k)
        self.sent += 1
        if spin_s:
            spin_until(self.probe, lambda: False, spin_s)

    def evaluations(self, first: int = 0):
        """(data time - t0, {status name: status}) of every array since index ``first``."""
        out = []
        for d in self.probe.diag[first:]:
            st = {x.name: x for x in d.status}
            if "motion_monitor/input" in st:
                out.append((d.header.stamp.sec + 1e-9 * d.header.stamp.nanosec - self.t0, st))
        return out


def _p1_fresh(ev):
    """Every P1 status of each evaluation is not STALE (asserts, with the first offenders)."""
    for t, st in ev:
        p1 = [x for name, x in st.items() if name.endswith("/P1_main_crane_rest")]
        assert p1 and all(x.level != 3 for x in p1), (t, [(x.name, x.level, x.message) for x in p1][:3])



def test_one_future_stamped_sample_does_not_blind_the_monitor(env, probe, tmp_path, figures):
    """The issue-16 probe: one Imu on P1 stamped 100 s ahead. The node used to move its data clock there,
    turn every status STALE for the rest of the run and refuse P1's good samples as non-monotonic. Now the
    sample is dropped as future_stamp and the evaluations carry on with every stream."""
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 10.0, "operability": False}, env,
                      tmp_path / "monitor.log")
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        feed = _Feed(probe)
        n, glitch_at = 360, 60  # 18 s at 20 Hz; the glitch at 3 s
        for i in range(n):
            t = feed.t0 + 0.05 * i
            feed.publish(t, imu_t=t + 100.0 if i == glitch_at else None)
        spin_until(probe, lambda: False, 1.0)
        ev = [(t, st) for t, st in feed.evaluations() if 4.0 < t <= 0.05 * (n - 1)]
        assert len(ev) >= 5, [round(t, 2) for t, _ in feed.evaluations()][-20:]
        _p1_fresh(ev)  # after the glitch: P1 and the pose are evaluated on the data clock, fresh
        inp = _values(ev[-1][1]["motion_monitor/input"])
        assert int(inp.get("malformed_imu/P1_main_crane_rest_future_stamp", 0)) == 1, inp
        assert not any("non_monotonic" in k for k in inp), inp
        assert max(t for t, _ in feed.evaluations()) < 0.05 * n + 5.0  # the clock never jumped 100 s ahead
        figures.update(probe="one Imu stamped 100 s ahead, live node", evaluations_after=len(ev),
                       stale_p1_statuses=0, rejected_as="future_stamp (1)", good_samples_refused=0)
    finally:
        assert mon.stop() == 0, mon.text()[-3000:]


def test_a_replay_started_again_is_followed(env, probe, tmp_path, figures):
    """Fault injection (issue 16, item 3): the stamps of every stream go back to the start (a replay loop, a
    logger restarted). The core follows each stream's restart (clock_restart) and the node evaluates from the
    new time; before, every later sample was refused as non-monotonic and the statuses stayed STALE."""
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 10.0, "operability": False}, env,
                      tmp_path / "monitor.log")
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        feed = _Feed(probe)
        for i in range(200):  # 10 s
            feed.publish(feed.t0 + 0.05 * i)
        first = len(probe.diag)
        for i in range(240):  # the same clock again, 12 s
            feed.publish(feed.t0 + 0.05 * i)
        spin_until(probe, lambda: False, 1.0)
        again = [(t, st) for t, st in feed.evaluations(first) if 5.0 < t <= 11.9]
        assert len(again) >= 4, [round(t, 1) for t, _ in feed.evaluations(first)][-20:]
        _p1_fresh(again)  # the second run is evaluated on its own (restarted) clock, fresh
        inp = _values(again[-1][1]["motion_monitor/input"])
        assert int(inp.get("malformed_imu/P1_main_crane_rest_clock_restart", 0)) == 1, inp
        assert int(inp.get("malformed_pose_clock_restart", 0)) == 1, inp
        figures.update(probe="every stream's clock back to the start (replay loop), live node",
                       evaluations_in_second_run=len(again), stale_p1_statuses=0,
                       restarts_followed="pose, imu/P1 (clock_restart 1 each)")
    finally:
        assert mon.stop() == 0, mon.text()[-3000:]


def test_a_burst_of_ten_times_the_rate_is_taken_whole(env, probe, tmp_path, figures):
    """Fault injection (issue 16, item 3): 20 Hz, then 200 Hz for 3 s of data, then 20 Hz again. Every sample is
    accepted, none refused, the evaluations keep one per second of data time and the statuses stay fresh."""
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 10.0, "operability": False}, env,
                      tmp_path / "monitor.log")
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        feed = _Feed(probe)
        t = feed.t0
        for rate, dur in ((20.0, 8.0), (200.0, 3.0), (20.0, 5.0)):
            for i in range(int(rate * dur)):
                t += 1.0 / rate
                feed.publish(t, spin_s=1.0 / rate)
        spin_until(probe, lambda: False, 1.5)
        ev = feed.evaluations()
        # the first array of each instant (a node whose input is slower than the wall clock repeats its last
        # instant once a wall second for liveness: the Python publisher here is, at 200 Hz)
        late = list({round(t, 6): (t, st) for t, st in reversed(ev) if 6.5 < t <= 15.5}.values())[::-1]
        assert len(late) >= 8, [round(t, 2) for t, _ in ev][-20:]
        stamps = [t for t, _ in late]
        # one evaluation per second of data (at the first sample after each second): 10x the samples make no
        # extra ones and skip none
        assert all(0.9 < b - a < 1.1 for a, b in zip(stamps, stamps[1:])), stamps
        _p1_fresh(late)
        inp = _values(ev[-1][1]["motion_monitor/input"])
        assert int(inp["samples_pose"]) == feed.sent and int(inp["samples_imu/P1_main_crane_rest"]) == feed.sent, inp
        assert not any(k.startswith(("malformed_", "rejected_")) for k in inp), inp
        figures.update(probe="a burst of 10x the rate (20 -> 200 -> 20 Hz for 3 s), live node", samples_sent=feed.sent,
                       samples_accepted=int(inp["samples_pose"]), evaluations_during_and_after=len(late),
                       stale_p1_statuses=0)
    finally:
        assert mon.stop() == 0, mon.text()[-3000:]


def test_monitor_goes_stale_when_input_stops(env, probe, tmp_path, figures):
    """Data, then silence: statuses become STALE instead of a stale OK."""
    mon = NodeProcess("motion_monitor.monitor_node", {"window_s": 20.0, "use_sim_time": True, "stale_wall_s": 2.0,
                                                     "operability": False}, env, tmp_path / "monitor.log")
    sim = NodeProcess("vessel_sim.sim_node", {"hs_m": 1.0, "real_time_factor": 5.0, "duration_s": 30.0,
                                              "wait_for_subscribers": 1}, env, tmp_path / "sim.log")
    try:
        assert mon.wait_for("ready:", 60) and sim.wait_for("ready:", 90)
        name = "motion_monitor/nordforsk_heavy_manual_work/roll_rms/vessel"
        assert spin_until(probe, lambda: bool(probe.diag) and _levels(probe.diag[-1]).get(name) in (0, 1, 2), 60)
        sim.proc.wait(60)
        assert spin_until(probe, lambda: _levels(probe.diag[-1]).get(name) == 3, 20), _levels(probe.diag[-1])
        assert all(v == 3 for k, v in _levels(probe.diag[-1]).items() if k != "motion_monitor/input")
        figures.update(probe="the simulator stops (a stream that stops), live node",
                       statuses_stale_after=len(_levels(probe.diag[-1])) - 1, stale_ok=0)
    finally:
        sim.stop()
        mon.stop()


def test_vtwin_up_end_to_end_on_loopback(env, tmp_path):
    """The launcher runs sim + monitor + recorder, shuts down cleanly, summarises; sockets stay on 127.0.0.1."""
    out = subprocess.run([str(ROOT / "vtwin"), "up", "--duration-s", "60", "--real-time-factor", "15",
                          "--window-s", "30", "--record", "up_test", "--bags-dir", str(tmp_path), "--json"],
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    res = json.loads(out.stdout[out.stdout.index("{"):])
    assert all(v == 0 for v in res["exit_codes"].values()), res["exit_codes"]
    assert res["sockets"], "no UDP sockets seen: the check did not run"
    assert res["non_loopback_sockets"] == [], res["non_loopback_sockets"]
    summ = res["summary"]
    op = summ["operability"]
    assert op["schema"] == "operability/1" and op["sea_state"]["source"] == "trial"
    assert op["sea_state"]["hs_m"] == 1.8 and op["sea_state"]["heading_deg"] == 135.0  # the launcher's defaults
    assert not op["warming_up"]  # 60 s of data in a 30 s window
    from vtwin.ops.criteria import load_criteria

    assert set(op["modes"]) == set(load_criteria().modes)
    for mode, m in op["modes"].items():
        assert m["go"] is (m["level"] != "ERROR") or m["go"] is None, (mode, m["go"], m["level"])
        pr = m["predicted"]
        assert pr["polar"]["headings_deg"] == [15.0 * k for k in range(24)]
        us = [u for u in pr["polar"]["utilisation"] if u is not None]
        # ties (within 1e-6 relative + 1e-12) go to the heading closest to the current one (vtwin.ops.operability)
        assert pr["utilisation_at_best"] <= min(us) * (1 + 1e-6) + 1e-12 and pr["current_heading_deg"] == 135.0
    assert summ["message_counts"]["/vessel/pose"] == 60 * 20 + 1
    assert summ["message_counts"].get("/diagnostics", 0) >= 20
    assert (tmp_path / "up_test" / "metadata.yaml").exists()
    assert res.get("rrd") and (tmp_path / "up_test.rrd").stat().st_size > 10000


def _node_pid(module: str, env) -> int | None:
    """PID of the node process running ``module`` in this test's ROS domain (the launcher's child)."""
    import os

    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
            envs = (d / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if module.encode() in cmd and f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}".encode() in envs \
                and int(d.name) != os.getpid():
            return int(d.name)
    return None


def _count_on_disk(bag: Path, topic: str) -> int:
    """Messages of a topic the recorder's metadata.yaml says are on disk (it rewrites it every second)."""
    import yaml

    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return sum(t["message_count"] for t in info["topics_with_message_count"] if t["topic_metadata"]["name"] == topic)
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return 0


def _wait(cond, timeout_s: float) -> bool:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if cond():
            return True
        time.sleep(0.3)
    return False


def test_vtwin_up_starts_a_killed_monitor_and_recorder_again(env, tmp_path, figures):
    """kill -9 of the monitor, then of the recorder, under a live `vtwin up` (issue 16, item 3): each is started
    again; the monitor's statuses resume (fresh, warming up: never a stale OK), the recording goes on in NAME.2,
    the killed recorder's bag is repaired into a checked copy, and the run exits 1 listing the restarts."""
    import os
    import threading

    from vtwin_recording.bag import check_bag
    from vtwin_recording.recording import read_recording, typestore

    p = subprocess.Popen([str(ROOT / "vtwin"), "up", "--real-time-factor", "5", "--window-s", "30", "--record",
                          "live", "--bags-dir", str(tmp_path), "--no-rrd", "--json"], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines: list = []
    reader = threading.Thread(target=lambda: lines.extend(iter(p.stdout.readline, "")), daemon=True)
    reader.start()
    first, second = tmp_path / "live", tmp_path / "live.2"
    try:
        assert _wait(lambda: _count_on_disk(first, "/diagnostics") >= 10, 150), lines[-20:]
        mon = _node_pid("motion_monitor.monitor_node", env)
        assert mon is not None
        os.kill(mon, signal.SIGKILL)
        t_kill_mon = time.monotonic()
        assert _wait(lambda: any("monitor exited with code -9 (killed); started again" in x for x in lines), 30), lines
        n0 = _count_on_disk(first, "/diagnostics")
        assert _wait(lambda: _count_on_disk(first, "/diagnostics") >= n0 + 10, 90), lines[-20:]  # statuses resume
        mon_back_s = time.monotonic() - t_kill_mon
        rec = _node_pid("vessel_sim.recorder_node", env)
        os.kill(rec, signal.SIGKILL)
        t_kill_rec = time.monotonic()
        assert _wait(lambda: _count_on_disk(second, "/vessel/pose") >= 100, 90), lines[-20:]
        rec_back_s = time.monotonic() - t_kill_rec
        os.killpg(p.pid, signal.SIGINT)
        p.wait(120)
        reader.join(10)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    out = "".join(lines)
    assert p.returncode == 1, out[-3000:] + p.stderr.read()[-2000:]  # a run with a restart says so
    res = json.loads(out[out.index("{"):])
    assert res["restarts"] == {"monitor": [-9], "recorder": [-9]}, res["restarts"]
    assert res["recordings"] == [str(first), str(second)] and res["recording"] == str(second)
    assert all(v == 0 for v in res["exit_codes"].values()), res["exit_codes"]
    # the killed recorder's bag: interrupted, and its repaired copy holds what reached the disk
    chk = check_bag(first)
    assert chk.needs_repair or chk.complete == "false", chk
    rp = subprocess.run([str(ROOT / "vtwin"), "bag", "repair", str(first)], env=env, capture_output=True, text=True,
                        timeout=300)
    assert rp.returncode == 0, rp.stdout + rp.stderr
    kept = read_recording(first.with_name("live.repaired"))
    t1 = kept.pose[0]
    assert t1.size >= 100 and np.all(np.diff(t1) > 0)
    # the second bag was closed by the launcher; it goes on in sim time from about where the first stopped
    r2 = read_recording(second)
    t2 = r2.pose[0]
    assert t2[0] > t1[-1] and np.all(np.diff(t2) > 0)
    lost_s = float(t2[0] - t1[-1])
    assert lost_s < 60.0, lost_s  # the recorder's restart: seconds of wall time at 5x
    # never a stale OK: every OK status of the recording has a fresh newest sample
    from rosbags.rosbag2 import Reader

    ts = typestore()
    n_ok = 0
    for bag in (first.with_name("live.repaired"), second):
        with Reader(bag) as r:
            for c, _t, data in r.messages(connections=[c for c in r.connections if c.topic == "/diagnostics"]):
                m = ts.deserialize_cdr(data, "diagnostic_msgs/msg/DiagnosticArray")
                for st in m.status:
                    if int(st.level) == 0 and st.name != "motion_monitor/input":
                        age = float(_values(st)["age_s"])
                        assert age <= 2.0, (bag.name, st.name, age)
                        n_ok += 1
    assert n_ok > 100
    figures.update(probe="kill -9 of the monitor, then of the recorder, under a live vtwin up (5x real time)",
                   monitor_statuses_back_after_s=round(mon_back_s, 1), recorder_back_after_s=round(rec_back_s, 1),
                   first_bag_kept_samples=int(t1.size), sim_time_between_bags_s=round(lost_s, 2),
                   ok_statuses_checked_fresh=n_ok, exit_code=p.returncode)


def test_vtwin_up_ends_in_order_when_the_simulator_is_killed(env, tmp_path, figures):
    """kill -9 of the simulator (the data source) under `vtwin up`: the run ends with one line and exit 1, the
    monitor and recorder stop in order, and the recording is closed complete with the data up to the kill."""
    import os

    from vtwin_recording.bag import check_bag
    from vtwin_recording.recording import read_recording

    bag = tmp_path / "simkill"
    p = subprocess.Popen([str(ROOT / "vtwin"), "up", "--real-time-factor", "5", "--window-s", "30", "--record",
                          "simkill", "--bags-dir", str(tmp_path), "--no-rrd", "--json"], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert _wait(lambda: _count_on_disk(bag, "/vessel/pose") >= 300, 150)
        os.kill(_node_pid("vessel_sim.sim_node", env), signal.SIGKILL)
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 1, out[-2000:] + err[-2000:]
    assert "error: sim exited with code -9 (killed): the run ends" in err, err[-2000:]
    res = json.loads(out[out.index("{"):])
    assert res["exit_codes"]["sim"] == -9 and res["exit_codes"]["monitor"] == 0 and res["exit_codes"]["recorder"] == 0
    chk = check_bag(bag)
    assert not chk.needs_repair and chk.complete == "true", chk
    r = read_recording(bag)
    t = r.pose[0]
    assert t.size >= 300 and np.allclose(np.diff(t), 1 / RATE_HZ, atol=1e-6)  # gap-free up to the kill
    assert res["summary"]["message_counts"]["/diagnostics"] >= 10
    figures.update(probe="kill -9 of the simulator under vtwin up", exit_code=1, recording_complete=True,
                   kept_samples=int(t.size), kept_sim_s=round(float(t[-1] - t[0]), 2))


def test_vtwin_up_stops_cleanly_on_ctrl_c(env, tmp_path):
    """Live `vtwin up` (no duration) stopped by SIGINT: every node exits 0 and the bag is closed complete."""
    import os

    from vtwin_recording.bag import check_bag

    p = subprocess.Popen([str(ROOT / "vtwin"), "up", "--real-time-factor", "5", "--window-s", "30", "--record", "live",
                          "--bags-dir", str(tmp_path), "--no-rrd", "--json"], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        import yaml

        def poses_on_disk():  # the recorder rewrites metadata.yaml every second with what is on disk
            try:
                info = yaml.safe_load((tmp_path / "live" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
                return sum(t["message_count"] for t in info["topics_with_message_count"]
                           if t["topic_metadata"]["name"] == "/vessel/pose")
            except (OSError, TypeError, KeyError, yaml.YAMLError):
                return 0

        t_end = time.monotonic() + 120
        while time.monotonic() < t_end and poses_on_disk() < 200:
            time.sleep(0.5)
        os.killpg(p.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends to the foreground group
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    res = json.loads(out[out.index("{"):])
    assert all(v == 0 for v in res["exit_codes"].values()), res["exit_codes"]
    chk = check_bag(tmp_path / "live")
    assert chk.readable and not chk.needs_repair and chk.complete == "true", chk.message
    assert res["summary"]["message_counts"]["/vessel/pose"] >= 200
