"""End-to-end ROS 2 pipeline benchmark: publish -> motion monitor -> /diagnostics.

1. Latency: this script publishes /vessel/pose and six point IMUs at 50 Hz with wall-clock stamps;
   the monitor (a separate process, ``publish_period_s`` 0.1 s, 60 s window, default criteria)
   evaluates and publishes /diagnostics. Latency of a status = its reception time here minus the
   publication time of the newest sample it includes (= status stamp - its smallest ``age_s``).
   Baseline in the same run: a relay process that republishes each pose at once (the transport
   round trip through one other process).
2. Highest sustained input rate: the same topics at increasing rates, each on a fresh monitor process
   (1 s at the rate, then 10 s measured); a rate is sustained when the monitor accepted >= 99 % of the
   samples by 2 s after the burst and its newest-sample age stayed under 1 s. Baseline: the relay at
   the same rates. A fresh monitor per rate: a stream changes rate rarely, and after a change the
   W_f-weighted rms of a window holding both rates is computed from the window's transform until the
   window has passed (vtwin.ops.running), which a sweep on one monitor would charge to the next rates.

The harness publishes serialized messages (a template per topic, stamp and values written into its
bytes) so that the publisher is not what limits the rates, and takes /diagnostics raw, timing each
array when it arrives and decoding it afterwards (a 140-status array takes milliseconds to decode).

Writes benchmarks/results/ros_pipeline.{json,txt}. Loopback DDS, private domain id.
Run: source scripts/env.sh && python benchmarks/ros_pipeline.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from rosproc import NodeProcess, apply_env, ros_env  # noqa: E402

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

RELAY = r"""
import rclpy, sys
from rclpy.node import Node
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String
from vessel_sim.ros_common import DATA
rclpy.init()
n = Node("relay")
out = n.create_publisher(PoseStamped, "/bench/relay", DATA)
cnt = [0]
def cb(m):
    cnt[0] += 1
    out.publish(m)
n.create_subscription(PoseStamped, "/vessel/pose", cb, DATA)
print("ready:", flush=True)
try:
    rclpy.spin(n)
except BaseException:
    pass
"""

POINTS = ("P1_main_crane_rest", "P2_aux_crane_rest", "P3_fwd_jacking_guide", "P4_aft_jacking_guide",
          "P5_helideck", "cog")


class Harness:
    def __init__(self):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from rclpy.node import Node
        from sensor_msgs.msg import Imu
        from std_msgs.msg import String
        from vessel_sim.ros_common import DATA, LATCHED
        from vtwin.hydro.vessel import load_vessel

        rclpy.init()
        self.rclpy = rclpy
        self.node = Node("bench_harness")
        self.Pose, self.Imu = PoseStamped, Imu
        self.desc = self.node.create_publisher(String, "/vessel/description", LATCHED)
        self.desc.publish(String(data=load_vessel("wtiv").text))
        self.pose = self.node.create_publisher(PoseStamped, "/vessel/pose", DATA)
        self.imu = {p: self.node.create_publisher(Imu, f"/vessel/points/{p}/imu", DATA) for p in POINTS}
        self.diag_lat = []
        self.raw_diag = []
        self.relay_lat = []
        self.samples_pose = 0
        self.max_age = 0.0
        self.Diag = DiagnosticArray
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100, raw=True)
        self.node.create_subscription(PoseStamped, "/bench/relay", self._on_relay, DATA)
        self.rng = np.random.default_rng(1)
        self._templates()

    def _templates(self):
        """Serialized pose and IMU messages with the byte offsets of their stamp and varying values."""
        from rclpy.serialization import serialize_message

        def offsets(buf, sentinels):
            return [bytes(buf).index(struct.pack("<d", x)) for x in sentinels]

        p = self.Pose()
        p.header.frame_id = "world"
        p.pose.position.z, p.pose.orientation.x, p.pose.orientation.w = 1111.5, 2222.5, 3333.5
        self.pose_tpl = serialize_message(p)
        self.pose_off = offsets(self.pose_tpl, (1111.5, 2222.5, 3333.5))
        self.imu_tpl = {}
        for name in POINTS:
            m = self.Imu()
            m.header.frame_id = name
            m.linear_acceleration.y, m.linear_acceleration.z = 4444.5, 5555.5
            b = serialize_message(m)
            self.imu_tpl[name] = (b, offsets(b, (4444.5, 5555.5)))

    def _on_diag(self, raw):
        self.raw_diag.append((time.time(), raw))  # decoded later, outside the timed loop (decode())

    def decode(self, *, latency=True, age=True):
        """Decode the arrays received so far: latencies, the newest-sample age, the pose samples accepted."""
        from rclpy.serialization import deserialize_message

        got, self.raw_diag = self.raw_diag, []
        for now, raw in got:
            m = deserialize_message(raw, self.Diag)
            stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            ages = []
            for st in m.status:
                v = {kv.key: kv.value for kv in st.values}
                if st.name == "motion_monitor/input":
                    self.samples_pose = int(v.get("samples_pose", 0))
                    continue
                a = float(v.get("age_s", "nan"))
                if math.isfinite(a):
                    ages.append(a)
            if ages:
                if latency:
                    self.diag_lat.append(now - (stamp - min(ages)))
                if age:
                    self.max_age = max(self.max_age, min(ages))

    def _on_relay(self, m):
        self.relay_lat.append(time.time() - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))

    def spin(self, dt):
        t_end = time.monotonic() + dt
        while time.monotonic() < t_end:
            self.rclpy.spin_once(self.node, timeout_sec=max(0.0, min(0.005, t_end - time.monotonic())))

    def publish_sample(self, k, rate):
        t = time.time()
        sec, nsec = int(t), int((t % 1) * 1e9)
        phase = 2 * math.pi * k / (8.0 * rate)
        roll = 0.02 * math.sin(phase)
        b = bytearray(self.pose_tpl)
        struct.pack_into("<iI", b, 4, sec, nsec)  # after the 4-byte CDR encapsulation header
        for off, x in zip(self.pose_off, (0.5 * math.sin(phase), math.sin(roll / 2), math.cos(roll / 2))):
            struct.pack_into("<d", b, off, x)
        self.pose.publish(bytes(b))
        for name, pub in self.imu.items():
            tpl, off = self.imu_tpl[name]
            b = bytearray(tpl)
            struct.pack_into("<iI", b, 4, sec, nsec)
            struct.pack_into("<d", b, off[0], 9.81 * roll)
            struct.pack_into("<d", b, off[1], 9.81 + 0.3 * math.sin(phase))
            pub.publish(bytes(b))

    def run(self, rate, duration_s):
        n = int(rate * duration_s)
        t0 = time.monotonic()
        for k in range(n):
            due = t0 + k / rate
            while True:
                left = due - time.monotonic()
                if left <= 0:
                    break
                self.rclpy.spin_once(self.node, timeout_sec=min(left, 0.002))
            self.publish_sample(k, rate)
        return n


def pct(a, q):
    return float(np.percentile(a, q)) if len(a) else float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    tmp = ROOT / ".cache" / "bench_ros"
    tmp.mkdir(parents=True, exist_ok=True)
    env = ros_env(tmp, domain_id=random.randint(120, 220))
    apply_env(env)
    def monitor(k=0):
        return NodeProcess("motion_monitor.monitor_node", {"window_s": 60.0, "publish_period_s": 0.1,
                                                          "operability": False, "stale_wall_s": 30.0}, env,
                           tmp / f"monitor{k}.log")

    mon = monitor()
    relay = subprocess.Popen([sys.executable, "-c", RELAY], env=env, stdout=subprocess.PIPE, text=True)
    res = {"machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M"), "points": len(POINTS)}
    try:
        assert mon.wait_for("ready:", 60), mon.text()
        relay.stdout.readline()
        h = Harness()
        h.spin(3.0)
        dur = 15.0 if args.quick else 40.0
        h.run(50.0, 5.0)  # warm-up (discovery, first evaluations, imports)
        h.raw_diag.clear()  # the warm-up's arrays, not decoded: no pause before measuring
        h.relay_lat.clear()
        n = h.run(50.0, dur)
        h.spin(1.0)
        h.decode()
        res["latency"] = {
            "rate_hz": 50.0, "duration_s": dur, "samples": n, "monitor_publish_period_s": 0.1,
            "monitor_status_p50_ms": 1e3 * pct(h.diag_lat, 50), "monitor_status_p99_ms": 1e3 * pct(h.diag_lat, 99),
            "relay_baseline_p50_ms": 1e3 * pct(h.relay_lat, 50), "relay_baseline_p99_ms": 1e3 * pct(h.relay_lat, 99),
            "n_status": len(h.diag_lat), "n_relay": len(h.relay_lat)}
        res["latency"]["ratio_p50"] = res["latency"]["monitor_status_p50_ms"] / res["latency"]["relay_baseline_p50_ms"]
        res["latency"]["ratio_p99"] = res["latency"]["monitor_status_p99_ms"] / res["latency"]["relay_baseline_p99_ms"]
        rates = [50, 200, 1000] if args.quick else [50, 100, 200, 400, 800, 1000, 1200]
        sweep = []
        for k, r in enumerate(rates):
            mon.stop()
            mon = monitor(k + 1)
            assert mon.wait_for("ready:", 60), mon.text()
            h.spin(1.0)
            h.raw_diag.clear()
            h.samples_pose = 0
            total = h.run(float(r), 1.0)  # 1 s at the rate before measuring
            h.decode(latency=False, age=False)
            h.max_age = 0.0
            h.relay_lat.clear()
            t_wall = time.monotonic()
            n = h.run(float(r), 10.0)
            total += n
            achieved = n / (time.monotonic() - t_wall)
            h.decode(latency=False)
            max_age = h.max_age  # during the burst only (ages grow while nothing is published)
            h.spin(2.0)
            h.decode(latency=False, age=False)
            got = h.samples_pose
            sweep.append({"rate_hz": r, "published": n, "achieved_publish_rate_hz": achieved,
                          "monitor_accepted_of_all_published": [got, total],
                          "monitor_max_age_s": max_age, "relay_received": len(h.relay_lat),
                          "monitor_keeps_up": got >= 0.99 * total and max_age < 1.0,
                          "relay_keeps_up": len(h.relay_lat) >= 0.99 * n})
            print(sweep[-1], flush=True)
        res["rate_sweep"] = sweep
        ok = [s["rate_hz"] for s in sweep if s["monitor_keeps_up"]]
        res["highest_sustained_rate_hz"] = max(ok) if ok else None
        okr = [s["rate_hz"] for s in sweep if s["relay_keeps_up"]]
        res["relay_highest_sustained_rate_hz"] = max(okr) if okr else None
    finally:
        relay.terminate()
        mon.stop()
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "ros_pipeline.json").write_text(json.dumps(res, indent=1))
    L = res["latency"]
    lines = [f"ROS 2 pipeline benchmark ({res['machine']}, {res['date']}), loopback DDS, {len(POINTS)} IMUs + pose",
             f"latency publish -> monitor status at 50 Hz (boundaries every 0.1 s of data time): p50 "
             f"{L['monitor_status_p50_ms']:.1f} ms, p99 {L['monitor_status_p99_ms']:.1f} ms; relay baseline p50 "
             f"{L['relay_baseline_p50_ms']:.2f} ms, p99 {L['relay_baseline_p99_ms']:.2f} ms (ratios p50 "
             f"{L['ratio_p50']:.1f}x, p99 {L['ratio_p99']:.1f}x)",
             f"highest input rate the monitor sustains: {res['highest_sustained_rate_hz']} Hz per topic "
             f"(7 topics; relay baseline: {res['relay_highest_sustained_rate_hz']} Hz)"]
    for s in res["rate_sweep"]:
        lines.append(f"  {s['rate_hz']:5d} Hz: published {s['published']} (at {s['achieved_publish_rate_hz']:.0f} Hz), "
                     f"monitor accepted {s['monitor_accepted_of_all_published'][0]} of "
                     f"{s['monitor_accepted_of_all_published'][1]}, max age {s['monitor_max_age_s']:.2f} s, relay "
                     f"{s['relay_received']}")
    (out / "ros_pipeline.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
