"""``vessel_sim`` node: publishes the ``recording/1`` topic schema from the time-domain twin.

Parameters (declared with descriptors and ranges; defaults in ``config/vessel_sim.yaml``):
vessel, sea state (kind, hs_m, tp_s, gamma, heading_deg, seed, amplitude_m, period_s), rate_hz,
real_time_factor (0: as fast as the twin computes), nonlinear, duration_s (0: unlimited),
use_sim_clock (publish /clock and stamp in simulation time from 0 s; False: wall-clock stamps, live).
Sea state, heading and real-time factor may be changed while it runs (``ros2 param set``); the
new waves start from the last published sample (:class:`vtwin.dynamics.live.LiveTwin`).

The node is an adapter: messages are packed by :func:`vtwin_recording.recording.encode_samples` (the same
bytes a recording holds) and published raw.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from vtwin.dynamics.live import LiveTwin
from vtwin.base.sea_state import RANGES, SeaStateSetting

from vtwin_recording import topics as T
from vtwin_recording.recording import encode_samples, string_message, trial_json
from vessel_sim.ros_common import DATA, LATCHED, READY, float_param, int_param, msg_class, run, steady_clock, text_param

SEA_PARAMS = ("kind", *RANGES)  # the sea-state parameters: kind, then every ranged value of SeaStateSetting
_NS = 1_000_000_000


class VesselSimNode(Node):
    """The simulator as a ROS 2 node (one LiveTwin, paced against the steady clock)."""

    def __init__(self):
        super().__init__("vessel_sim")
        d = SeaStateSetting()
        p = self.declare_parameter
        p("vessel", "wtiv", text_param("built-in vessel name or vessel file path", read_only=True))
        p("kind", d.kind, text_param("sea state kind: irregular (JONSWAP), regular or calm"))
        for name in SEA_PARAMS[1:]:  # ranges and descriptions: vtwin.base.sea_state.RANGES (one table)
            lo, hi, what = RANGES[name]
            default = getattr(d, name)
            p(name, default, int_param(what, lo, hi) if isinstance(default, int) else float_param(what, lo, hi))
        p("rate_hz", 20.0, float_param("publication rate of every topic, Hz", 1.0, 200.0, read_only=True))
        p("real_time_factor", 1.0, float_param("simulated s per wall s (0: as fast as possible)", 0.0, 1000.0))
        p("nonlinear", False, text_param("nonlinear hydrostatics and Froude-Krylov (slower); false: as the vessel "
                                         "file's simulation.nonlinear", read_only=True))
        p("duration_s", 0.0, float_param("simulated duration, s (0: unlimited)", 0.0, 1.0e7, read_only=True))
        p("ramp_s", 20.0, float_param("ramp-in of the first sea state, s", 0.0, 600.0, read_only=True))
        p("use_sim_clock", True, text_param("publish /clock and stamp in simulation time (False: wall-clock "
                                            "stamps, needs real_time_factor 1)", read_only=True))
        p("wait_for_subscribers", 0, int_param("before the first sample, wait until every data topic has this many "
                                               "subscribers (the launcher's consumers)", 0, 100, read_only=True))
        p("wait_timeout_s", 60.0, float_param("give up waiting for subscribers after this many s", 0.0, 3600.0,
                                              read_only=True))
        p("settle_s", 1.0, float_param("after the subscribers matched, wait this long (wall clock) before the first "
                                       "sample: consumers finish their own set-up", 0.0, 60.0, read_only=True))
        p("exit_when_done", True, text_param("stop the node when duration_s is reached", read_only=True))
        self.add_on_set_parameters_callback(self._on_set)

        from vtwin.hydro.model import build_model, load_database

        gp = self.get_parameter
        self.model = build_model(gp("vessel").value)
        self.ds = load_database(self.model, build=True)
        self.sim_clock = bool(gp("use_sim_clock").value)
        self.rtf = float(gp("real_time_factor").value)
        if not self.sim_clock and self.rtf != 1.0:
            raise ValueError("use_sim_clock false (wall-clock stamps) needs real_time_factor 1")
        dur = float(gp("duration_s").value)
        self.sea = self._sea_from_params({})
        self.twin = LiveTwin(self.model, self.ds, self.sea, rate_hz=float(gp("rate_hz").value),
                             nonlinear=True if bool(gp("nonlinear").value) else None, ramp_s=float(gp("ramp_s").value),
                             duration_s=dur if dur > 0 else None)
        self.exit_when_done = bool(gp("exit_when_done").value)
        self._notes_logged = False
        self.points = list(self.model.vessel.points)
        cls = {k: msg_class(v) for k, v in {"s": "std_msgs/msg/String", "pose": "geometry_msgs/msg/PoseStamped",
                                            "twist": "geometry_msgs/msg/TwistStamped", "imu": "sensor_msgs/msg/Imu",
                                            "pt": "geometry_msgs/msg/PointStamped",
                                            "clock": "rosgraph_msgs/msg/Clock"}.items()}
        self.pub = {T.DESCRIPTION: self.create_publisher(cls["s"], T.DESCRIPTION, LATCHED),
                    T.TRIAL: self.create_publisher(cls["s"], T.TRIAL, LATCHED),
                    T.POSE: self.create_publisher(cls["pose"], T.POSE, DATA),
                    T.TWIST: self.create_publisher(cls["twist"], T.TWIST, DATA)}
        for n in self.points:
            self.pub[T.point_imu(n)] = self.create_publisher(cls["imu"], T.point_imu(n), DATA)
        for n in self.twin.probes:
            self.pub[T.wave_probe(n)] = self.create_publisher(cls["pt"], T.wave_probe(n), DATA)
        for n in self.twin.watch_xy:
            self.pub[T.relative_elevation(n)] = self.create_publisher(cls["pt"], T.relative_elevation(n), DATA)
        if self.sim_clock:
            self.pub[T.CLOCK] = self.create_publisher(cls["clock"], T.CLOCK, DATA)
        self.pub[T.DESCRIPTION].publish(string_message(self.model.vessel.text))
        self._publish_trial()
        self.start_ns = 0 if self.sim_clock else time.time_ns()
        self.wait_for = int(gp("wait_for_subscribers").value)
        self.wait_until = time.monotonic() + float(gp("wait_timeout_s").value)
        self.waiting = self.wait_for > 0
        self.settle_until = None if self.waiting else time.monotonic()
        self._anchor()
        self.published = 0
        self.done = False
        self.timer = self.create_timer(1.0 / min(float(gp("rate_hz").value), 50.0), self._tick, clock=steady_clock())
        self.get_logger().info(
            f"{self.model.vessel.name}: {len(self.points)} points, {len(self.twin.probes)} probes, "
            f"{len(self.twin.watch_xy)} watch points, "
            f"{self.twin.rate_hz:g} Hz (dt {self.twin.dt_s:g} s), real-time factor {self.rtf:g}, "
            f"{self.sea.kind} Hs {self.sea.hs_m:g} m Tp {self.sea.tp_s:g} s heading {self.sea.heading_deg:g} deg")

    # ------------------------------------------------------------------------------------------
    def _sea_from_params(self, changed: dict) -> SeaStateSetting:
        vals = {k: changed.get(k, self.get_parameter(k).value) for k in SEA_PARAMS}
        vals["heading_deg"] = float(vals["heading_deg"]) % 360.0
        return SeaStateSetting(kind=str(vals["kind"]), hs_m=float(vals["hs_m"]), tp_s=float(vals["tp_s"]),
                               gamma=float(vals["gamma"]), heading_deg=vals["heading_deg"], seed=int(vals["seed"]),
                               amplitude_m=float(vals["amplitude_m"]), period_s=float(vals["period_s"]),
                               n_components=int(vals["n_components"]))

    def _on_set(self, params) -> SetParametersResult:
        changed = {p.name: p.value for p in params}
        sea_change = {k: v for k, v in changed.items() if k in SEA_PARAMS}
        try:
            if sea_change:
                new = self._sea_from_params(sea_change).validate()
            if "real_time_factor" in changed and not self.sim_clock and changed["real_time_factor"] != 1.0:
                raise ValueError("wall-clock stamps (use_sim_clock false) need real_time_factor 1")
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if not hasattr(self, "twin"):  # during __init__
            return SetParametersResult(successful=True)
        if sea_change and new != self.sea:
            self.sea = new
            self.twin.set_sea_state(new)
            self._publish_trial()
            self.get_logger().info(f"sea state now {new.kind} Hs {new.hs_m:g} m Tp {new.tp_s:g} s gamma "
                                   f"{new.gamma:g} heading {new.heading_deg:g} deg from t = {self.twin.t_s:.2f} s")
        if "real_time_factor" in changed:
            self.rtf = float(changed["real_time_factor"])
            self._anchor()
        return SetParametersResult(successful=True)

    def _publish_trial(self):
        trial = dict(self.sea.trial(), kind="live" if not self.sim_clock else self.sea.trial()["kind"],
                     source="vessel_sim node", nonlinear=self.twin.nonlinear, rate_hz=self.twin.rate_hz)
        self.pub[T.TRIAL].publish(string_message(trial_json(trial)))

    def _anchor(self):
        self._wall0 = time.monotonic()
        self._sim0 = max(self.twin.t_s, 0.0) if math.isfinite(self.twin.t_s) else 0.0

    # ------------------------------------------------------------------------------------------
    def _subscribers_ready(self) -> bool:
        data = [p for k, p in self.pub.items() if k not in (T.DESCRIPTION, T.TRIAL, T.CLOCK)]
        short = [p.topic_name for p in data if p.get_subscription_count() < self.wait_for]
        if not short:
            return True
        if time.monotonic() > self.wait_until:
            self.get_logger().warning(f"starting without {self.wait_for} subscriber(s) on {', '.join(short)}")
            return True
        return False

    def _tick(self):
        if self.done:
            return
        if self.waiting:
            if not self._subscribers_ready():
                return
            self.waiting = False
            self.settle_until = time.monotonic() + float(self.get_parameter("settle_s").value)
        if self.settle_until is not None:
            if time.monotonic() < self.settle_until:
                return
            self.settle_until = None
            # the first chunk (radiation fit included: seconds on a slow host) before the wall clock starts, so
            # that "ready: publishing" means samples follow at the real-time factor from now
            self.twin.prepare()
            self._anchor()
            self.get_logger().info(f"{READY} publishing")
        if self.rtf > 0:
            target = self._sim0 + (time.monotonic() - self._wall0) * self.rtf
            limit = None
        else:  # as fast as possible: bounded batches keep the executor responsive
            target = math.inf
            limit = 2000
        s = self.twin.samples_until(target, max_samples=limit)
        if not self._notes_logged:  # after the first chunk (the radiation fit is made for it): what the
            from vtwin.hydro.hydrocheck import notes_of  # database checks and the fit repaired or fell back to

            for note in notes_of(self.ds) + self.twin.twin.radiation_notes:
                self.get_logger().warning(note)
            self._notes_logged = True
        if s is not None:
            self._publish(s)
        if self.twin.finished:
            self.get_logger().info(f"run complete at t = {self.twin.t_s:.2f} s ({self.published} samples)")
            if self.exit_when_done:
                self._wait_acked(10.0)
                self.done = True

    def _wait_acked(self, timeout_s: float):
        """Reliable delivery is asynchronous: before the process exits, wait until every subscriber has
        acknowledged what was published (else a slow subscriber loses the samples still in flight)."""
        from rclpy.duration import Duration

        t_end = time.monotonic() + timeout_s
        for topic, pub in self.pub.items():
            left = t_end - time.monotonic()
            if left <= 0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                self.get_logger().warning(f"{topic}: not every subscriber acknowledged the last samples "
                                          f"within {timeout_s:g} s")

    def _publish(self, s):
        stamps = self.start_ns + np.rint(s.t_s * 1e9).astype(np.int64)
        streams = encode_samples(stamps, pose6=s.pose6, twist6=s.twist6, imu=s.imu, probes=s.probes,
                                 probe_xy=self.twin.probes, relative=s.relative, relative_xy=self.twin.watch_xy,
                                 with_clock=self.sim_clock)
        pubs = [(self.pub[topic], buf, size) for topic, buf, size in streams]
        for i in range(len(stamps)):
            for pub, buf, size in pubs:
                pub.publish(bytes(buf[i * size:(i + 1) * size]))
        self.published += len(stamps)


def main(argv=None) -> int:
    return run(VesselSimNode, argv)


if __name__ == "__main__":
    sys.exit(main())
