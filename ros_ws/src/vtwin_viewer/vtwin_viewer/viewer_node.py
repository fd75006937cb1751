"""``vessel_viewer`` node: the live Rerun viewer of the twin (thin adapter over :mod:`vtwin_viewer.viewer`).

Subscribes to /vessel/description (transient local), /vessel/pose, /vessel/points/<name>/imu (the
points of the description in force), /diagnostics and /operability, and feeds a
:class:`vtwin_viewer.viewer.RerunLogger`. The Rerun stream goes, by the ``viewer`` parameter, to

- ``serve`` (default): the web viewer, ``rerun --serve-web`` bound to ``bind`` (127.0.0.1); the node
  logs the URL;
- ``spawn``: the native viewer (needs a display), its gRPC server bound to ``bind``;
- ``save``: an .rrd file (``save_path``), e.g. for tests and headless runs;
- ``connect``: an already running viewer at ``connect_url`` (``rerun+http://127.0.0.1:9876/proxy``).

Time: the ``sim_time`` timeline = header stamp (s) for simulation-time stamps (before 2000), else the
stamp minus the first stamp received, as :func:`vtwin_recording.recording.read_recording` does for recordings.
Pose and IMU samples beyond ``max_rate_hz`` per topic are skipped (the viewer does not need 50 Hz).
"""

from __future__ import annotations

import json
import uuid

import numpy as np
import rerun as rr
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu
from std_msgs.msg import String
from vtwin.base.errors import VtwinError

from vtwin_recording import topics as T
from vtwin_recording.recording import rpy_from_quaternion
from vessel_sim.ros_common import DATA, LATCHED, READY, float_param, int_param, run, stamp_ns, text_param
from vtwin_viewer.viewer import RerunLogger, blueprint, serve_web, spawn_viewer
from vtwin.hydro.vessel import vessel_from_text

_EPOCH_2000_NS = 946_684_800 * 1_000_000_000  # stamps before 2000-01-01 are simulation time
SINKS = ("serve", "spawn", "save", "connect")


class ViewerNode(Node):
    """rclpy adapter: schema topics -> :class:`RerunLogger`.

    Parameters
    ----------
    stream : rerun.RecordingStream, optional
        Stream to log into (tests); default a new stream sent to the sink of the ``viewer`` parameter.
    **kwargs
        Passed to :class:`rclpy.node.Node` (e.g. ``parameter_overrides``).
    """

    def __init__(self, *, stream: rr.RecordingStream | None = None, node_name: str = "vessel_viewer", **kwargs):
        super().__init__(node_name, **kwargs)
        p = self.declare_parameter
        p("viewer", "serve", text_param(f"where the Rerun stream goes: {', '.join(SINKS)}", read_only=True))
        p("bind", "127.0.0.1", text_param("address the viewer's servers listen on", read_only=True))
        p("web_port", 0, int_param("web viewer HTTP port (0: a free port)", 0, 65535, read_only=True))
        p("grpc_port", 0, int_param("viewer gRPC port (0: a free port)", 0, 65535, read_only=True))
        p("save_path", "", text_param("the .rrd file written with viewer:=save", read_only=True))
        p("connect_url", "rerun+http://127.0.0.1:9876/proxy", text_param("viewer to connect to with viewer:=connect",
                                                                          read_only=True))
        p("max_rate_hz", 20.0, float_param("highest pose/IMU rate logged per topic, Hz", 0.1, 1000.0))
        gp = self.get_parameter
        self.sink = gp("viewer").value
        if self.sink not in SINKS:
            raise ValueError(f"parameter viewer = {self.sink!r}: must be one of {', '.join(SINKS)}")
        self.viewer = None  # WebViewer handle (serve/spawn)
        self.stream = stream or rr.RecordingStream("vtwin", recording_id=str(uuid.uuid4()))
        self.logger = RerunLogger(self.stream)
        if stream is None:
            self._open_sink()
        self.t0_ns: int | None = None
        self.last_t: dict[str, float] = {}
        self.points: set[str] = set()
        self.counts = {"pose": 0, "imu": 0, "relative": 0, "diagnostics": 0, "operability": 0, "skipped": 0}
        self.done = False
        self.subs = {
            T.DESCRIPTION: self.create_subscription(String, T.DESCRIPTION, self._on_description, LATCHED),
            T.POSE: self.create_subscription(PoseStamped, T.POSE, self._on_pose, DATA),
            T.DIAGNOSTICS: self.create_subscription(DiagnosticArray, T.DIAGNOSTICS, self._on_diagnostics, 10),
            T.OPERABILITY: self.create_subscription(String, T.OPERABILITY, self._on_operability, 10),
        }
        self.get_logger().info(f"{READY} viewer ({self.sink}{': ' + self.url if self.url else ''})")

    # ------------------------------------------------------------------------------ sink
    @property
    def url(self) -> str:
        """Web viewer URL (``viewer:=serve``) or gRPC URL (``spawn``), else ''."""
        return self.viewer.url if self.viewer is not None else ""

    def _open_sink(self) -> None:
        gp = self.get_parameter
        bind = gp("bind").value
        if self.sink == "serve":
            self.viewer = serve_web(self.stream, bind=bind, web_port=gp("web_port").value or None,
                                    grpc_port=gp("grpc_port").value or None)
        elif self.sink == "spawn":
            self.viewer = spawn_viewer(self.stream, bind=bind, grpc_port=gp("grpc_port").value or None)
        elif self.sink == "save":
            path = gp("save_path").value
            if not path:
                raise ValueError("viewer:=save needs save_path:=FILE.rrd")
            self.stream.save(path, default_blueprint=blueprint())
        else:
            self.stream.connect_grpc(gp("connect_url").value, default_blueprint=blueprint())

    def close(self) -> None:
        """Flush the stream and stop a served or spawned viewer (called once by :func:`run`)."""
        try:
            self.stream.flush()
            self.stream.disconnect()
        finally:
            if self.viewer is not None:
                self.viewer.stop()
                self.viewer = None

    # ------------------------------------------------------------------------------ time
    def _t(self, ns: int) -> float:
        if self.t0_ns is None:
            self.t0_ns = 0 if ns < _EPOCH_2000_NS else ns
        return (ns - self.t0_ns) * 1e-9

    def _due(self, key: str, t: float) -> bool:
        """Rate limit per topic: False (skip) if the last logged sample is closer than 1 / max_rate_hz."""
        last = self.last_t.get(key)
        if last is not None and t - last < (1.0 - 1e-6) / self.get_parameter("max_rate_hz").value and t >= last:
            self.counts["skipped"] += 1
            return False
        self.last_t[key] = t
        return True

    # ------------------------------------------------------------------------------ callbacks
    def _on_description(self, msg: String) -> None:
        try:
            vessel = vessel_from_text(msg.data)
        except VtwinError as exc:
            self.get_logger().error(f"/vessel/description is not a usable vessel file: {exc}")
            return
        try:
            self.logger.log_vessel(vessel)
        except VtwinError as exc:  # e.g. a mesh file that cannot be resolved from a message
            self.get_logger().warning(f"hull mesh not drawn: {exc}")
            self.logger.log_vessel(vessel, False)
        for name in vessel.points:
            if name not in self.points:
                self.points.add(name)
                topic = T.point_imu(name)
                self.subs[topic] = self.create_subscription(Imu, topic, lambda m, n=name: self._on_imu(n, m), DATA)
        for name in vessel.watch_points:
            topic = T.relative_elevation(name)
            if topic not in self.subs:
                self.subs[topic] = self.create_subscription(PointStamped, topic,
                                                            lambda m, n=name: self._on_relative(n, m), DATA)
        self.get_logger().info(f"vessel {vessel.name}: {len(vessel.points)} points, "
                               f"{len(vessel.watch_points)} watch points")

    def _on_pose(self, msg: PoseStamped) -> None:
        t = self._t(stamp_ns(msg.header.stamp))
        if not self._due(T.POSE, t):
            return
        q = msg.pose.orientation
        p = msg.pose.position
        pose6 = np.r_[p.x, p.y, p.z, rpy_from_quaternion([q.x, q.y, q.z, q.w])]
        self.logger.log_pose(t, pose6)
        self.logger.log_motions(t, pose6)
        self.counts["pose"] += 1

    def _on_imu(self, name: str, msg: Imu) -> None:
        t = self._t(stamp_ns(msg.header.stamp))
        if not self._due(name, t):
            return
        a = msg.linear_acceleration
        f = np.array([a.x, a.y, a.z], dtype=float)
        if msg.linear_acceleration_covariance[0] == -1.0:
            f[:] = np.nan
        self.logger.log_imu(name, t, f)
        self.counts["imu"] += 1

    def _on_relative(self, name: str, msg: PointStamped) -> None:
        t = self._t(stamp_ns(msg.header.stamp))
        if not self._due(f"relative/{name}", t):
            return
        self.logger.log_relative(name, t, float(msg.point.z))
        self.counts["relative"] += 1

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.logger.log_diagnostics(self._t(stamp_ns(msg.header.stamp)), msg.status)
        self.counts["diagnostics"] += 1

    def _on_operability(self, msg: String) -> None:
        try:
            data = json.loads(msg.data)
        except ValueError as exc:
            self.get_logger().warning(f"/operability is not JSON ({exc}); message skipped")
            return
        ns = data.get("stamp_ns")
        t = self._t(int(ns)) if isinstance(ns, (int, float)) else (
            (self.last_t.get(T.POSE) or 0.0))  # no stamp: at the newest pose
        self.logger.log_operability(t, data)
        self.counts["operability"] += 1


def main(argv=None) -> int:
    """``ros2 run vtwin_viewer viewer`` / ``vtwin view``: spin the viewer node until Ctrl-C."""
    return run(ViewerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
