"""``motion_monitor`` node: rolling-window seakeeping criteria and operability advice.

Subscribes to the ``recording/1`` schema (/vessel/description, /trial, /vessel/pose, /vessel/twist,
/vessel/points/<name>/imu, /waves/<probe>/elevation, /vessel/watch/<name>/relative_elevation: those
of the vessel described and any found in the graph), feeds :class:`vtwin.ops.monitor.MotionMonitor` and
publishes every ``publish_period_s``:

- /diagnostics: one DiagnosticStatus per (mode, criterion, location), name
  ``motion_monitor/<mode>/<criterion>/<location>``, level OK/WARN/ERROR/STALE, values ``value``,
  ``limit``, ``unit``, ``utilisation``, ``window_s``, ``filled_s``, ``warming_up``, ``age_s``, ...; plus
  ``motion_monitor/input`` with the counts of rejected (malformed) samples per topic and reason.
- /operability: JSON (``operability/1``) per mode: go/no-go, governing criterion, utilisation,
  time-to-limit trend, and the frequency-domain prediction for every heading with the best one.

Time: the stamps of the data and the node clock (``use_sim_time`` on replay and with the simulator's
/clock). A channel whose newest sample is older than ``stale_after_s`` on that clock is STALE, and so is
everything when no message has arrived for ``stale_wall_s`` of wall-clock time (a stopped clock cannot
hide a dead input). Bad messages are counted and reported, never fatal.

When it evaluates (issue 16, item 4): once per boundary ``k * publish_period_s`` of the data's time, at the
instant ``T_k`` = the latest, over the input streams, of each stream's first sample at or after the
boundary, as soon as every stream has delivered up to ``T_k``; the window ends at ``T_k`` and holds every
sample stamped at or before it. Streams that share their stamps (a simulator, one logger) are evaluated the
moment the last of them delivers the sample after the boundary: a status follows its newest sample by
the transport and the evaluation only, not by a timer or a sample period. The instants depend on the data
alone, so a replay evaluates the same windows as the live run
(:func:`vtwin.ops.monitor.monitor_recording` with ``at_samples=True`` gives the same instants offline).
Each data subscription is drained in its callback (every queued message taken at once), which bypasses
the executor's per-message overhead.
"""

from __future__ import annotations

import gc
import json
import math
import sys
import threading
import time
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu
from std_msgs.msg import String
from vtwin_recording import topics as T
from vtwin.ops.advisor import OperabilityAdvisor, sea_state_source
from vtwin.base.jsonsafe import json_safe
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA
from vtwin.base.sea_state import RANGES
from vtwin.hydro.waves import trial_heading_deg
from vtwin_recording.recording import KeyValues, decode_stamped, diagnostic_array_message, rpy_from_quaternion
from vessel_sim.ros_common import DATA, LATCHED, READY, float_param, run, steady_clock, text_param

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels
LEVELS = {"OK": OK, "WARN": WARN, "ERROR": ERROR, "STALE": STALE, "NO_DATA": STALE}
MAX_CATCH_UP = 20  # evaluation instants caught up at once after the node was busy
MAX_PENDING = 20000  # samples held before the vessel description (20 s of 50 streams at 20 Hz)
MAX_DRAIN = 500  # queued messages of one subscription taken in one callback (then the others get a turn)
MAX_CROSSINGS = 4096  # boundary crossings remembered per stream (a stream far ahead of the others)


def _num(v) -> str:
    if v is None:
        return "nan"
    return f"{float(v):.6g}"


class MotionMonitorNode(Node):
    """Adapter: messages -> MotionMonitor; timer -> /diagnostics and /operability."""

    def __init__(self):
        super().__init__("motion_monitor")
        p = self.declare_parameter
        p("criteria_file", "", text_param("criteria YAML (empty: the shipped vtwin/data/criteria/default.yaml)",
                                          read_only=True))
        p("window_s", 1200.0, float_param("rolling window, s", 10.0, 86400.0, read_only=True))
        p("stale_after_s", 2.0, float_param("a channel older than this (data clock) is STALE, s", 0.05, 3600.0,
                                            read_only=True))
        p("stale_wall_s", 5.0, float_param("no message for this many wall-clock s: everything STALE", 0.5, 3600.0))
        p("max_gap_s", 1.0, float_param("a step larger than this between two samples of a stream is a gap (the sample "
                                        "after it is held until the next confirms it); above the slowest stream's "
                                        "step, s", 0.01, 3600.0, read_only=True))
        p("max_lag_s", 30.0, float_param("a stream this far (data time) behind the median stream no longer holds the "
                                         "evaluations back (it turns STALE), s", 0.1, 3600.0))
        p("late_after_s", 10.0, float_param("evaluations this far behind the node clock (/clock or wall time) are "
                                            "published STALE: the monitor or its input is late, s", 0.1, 3600.0))
        p("min_fill", 0.9, float_param("warm-up until the window is this full", 0.01, 1.0, read_only=True))
        p("publish_period_s", 1.0, float_param("evaluation and publication period, s (data clock)", 0.05, 600.0))
        p("operability", True, text_param("predict utilisation for every heading (frequency domain)"))
        p("heading_step_deg", 15.0, float_param("heading step of the prediction, deg", 1.0, 90.0, read_only=True))
        p("trend_window_s", 1800.0, float_param("history used for the time-to-limit trend, s", 60.0, 86400.0))
        p("vessel", "", text_param("vessel (name or file) to use until /vessel/description arrives", read_only=True))
        p("default_gamma", DEFAULT_SEA.gamma, float_param("JONSWAP gamma where the trial states none or the sea state "
                                                          "is estimated from the probes", *RANGES["gamma"][:2]))
        gp = self.get_parameter
        import vtwin.ops.operability  # noqa: F401 -- imported now, not during the first evaluation (seconds of imports)
        from vtwin.ops.criteria import load_criteria
        from vtwin.ops.monitor import MonitorConfig

        path = gp("criteria_file").value or None
        self.criteria_all = load_criteria(path)
        self.config = MonitorConfig(window_s=float(gp("window_s").value), stale_after_s=float(gp("stale_after_s").value),
                                    min_fill=float(gp("min_fill").value), max_gap_s=float(gp("max_gap_s").value))
        self.monitor = None
        self.vessel = None
        self.vessel_text = None
        self.trial: dict = {}
        self.subs = {}
        self.latest: dict = {}  # stream key -> (newest accepted stamp s, wall time of its arrival, stamp ns)
        self.first_rx = None  # wall time of the first data message
        self.rejected: dict = {}  # messages refused before they reach the core (no vessel yet, bad trial JSON)
        # samples that arrive before /vessel/description (a replay publishes it together with the first samples,
        # and the executor may take a data callback first): held, then fed in order once the vessel is known
        self.pending: deque = deque()
        self.last_rx = None  # steady time of the last data message
        self.last_eval_t = -math.inf
        self.last_eval_wall = time.monotonic()
        # per stream: (k, stamp ns) of its first accepted sample at or after each boundary k * period it
        # passed (the evaluation instants, module docstring); the next boundary to evaluate, in ns
        self.crossings: dict = {}
        self.next_k = None
        self.period_ns = None
        self._gate_s = -math.inf  # no sample stamped before this can make an evaluation due
        self.advisor = None  # vtwin.ops.advisor.OperabilityAdvisor of the current vessel
        self.prediction = None
        self.prediction_key = None
        self.prediction_note = ""
        self._pred_lock = threading.Lock()
        self._pred_thread = None
        self.model = None
        self.ds = None
        self.evaluations = 0
        self._tails: dict = {}  # (status name, limit, window) -> KeyValues of its fixed values
        self.pub_diag = self.create_publisher(DiagnosticArray, T.DIAGNOSTICS, 10)
        self.pub_op = self.create_publisher(String, T.OPERABILITY, 10)
        self.subs[T.DESCRIPTION] = self.create_subscription(String, T.DESCRIPTION, self._on_description, LATCHED)
        self.subs[T.TRIAL] = self.create_subscription(String, T.TRIAL, self._on_trial, LATCHED)
        # data topics arrive raw and are decoded with struct (recording.decode_stamped), far cheaper than rclpy's
        self._subscribe_data(PoseStamped, T.POSE, self._on_pose)
        self._subscribe_data(TwistStamped, T.TWIST, self._on_twist)
        if gp("vessel").value:
            from vtwin.hydro.vessel import load_vessel

            v = load_vessel(gp("vessel").value)
            self._set_vessel(v.text or "", vessel=v)
        self.create_timer(1.0, self._discover, clock=steady_clock())
        self.create_timer(0.05, self._maybe_evaluate, clock=steady_clock())
        self.get_logger().info(f"{READY} window {self.config.window_s:g} s, criteria {self.criteria_all.path}")

    # ------------------------------------------------------------------ inputs
    def _count(self, key, reason):
        d = self.rejected.setdefault(key, {})
        d[reason] = d.get(reason, 0) + 1

    def _set_vessel(self, text: str, *, vessel=None):
        from vtwin.ops.monitor import MotionMonitor
        from vtwin.hydro.vessel import vessel_from_text

        v = vessel if vessel is not None else vessel_from_text(text)
        self.vessel, self.vessel_text = v, text
        self.monitor = MotionMonitor(v, self.criteria_all, self.config)
        self.advisor = None  # a new vessel: no trend from the old one's history
        self.latest.clear()
        self.crossings.clear()
        self.next_k, self._gate_s = None, -math.inf
        self.model = self.ds = None
        self.prediction = self.prediction_key = None
        held, self.pending = list(self.pending), deque()
        for handler, args in held:
            handler(*args)
        for n in v.points:
            topic = T.point_imu(n)
            if topic not in self.subs:
                self._subscribe_data(Imu, topic, lambda m, n=n: self._on_imu(n, m))
        watch = getattr(v, "watch_points", {}) or {}
        for n in watch:
            topic = T.relative_elevation(n)
            if topic not in self.subs:
                self._subscribe_data(PointStamped, topic, lambda m, n=n: self._on_relative(n, m))
        self.get_logger().info(f"vessel {v.name}: {len(v.points)} points, {len(watch)} watch points, "
                               f"{len(list(self.monitor.criteria.criteria()))} criteria checks")
        # the objects made so far (rclpy, the criteria, the vessel) live as long as the node: out of the
        # collector's sight, its full collections stop taking ~200 ms in the middle of an evaluation
        gc.collect()
        gc.freeze()

    def _on_description(self, msg):
        if msg.data == self.vessel_text:
            return
        try:
            self._set_vessel(msg.data)
        except Exception as exc:  # noqa: BLE001 -- a bad description is reported, the node keeps running
            self._count(T.DESCRIPTION, "invalid_vessel_file")
            self.get_logger().error(f"/vessel/description is not a usable vessel file: {exc}")

    def _on_trial(self, msg):
        try:
            trial = json.loads(msg.data)
            if not isinstance(trial, dict):
                raise ValueError("not a JSON object")
        except ValueError as exc:
            self._count(T.TRIAL, "invalid_json")
            self.get_logger().error(f"/trial is not a JSON object: {exc}")
            return
        try:
            trial_heading_deg(trial)
        except ValueError as exc:
            self._count(T.TRIAL, "unknown_heading_convention")
            self.get_logger().error(f"/trial {exc}; assuming going_towards")
            trial["heading_convention"] = "going_towards"
        self.trial = trial

    def _discover(self):
        for name, types in self.get_topic_names_and_types():
            if name in self.subs:
                continue
            c = T.classify(name)
            if c is None or not c[0].named or c[0].msg_type not in types:
                continue
            kind, item = c
            # also before the description arrives (a replay publishes it with the first samples)
            handler = {"imu": (Imu, self._on_imu), "probe": (PointStamped, self._on_probe),
                       "relative": (PointStamped, self._on_relative)}.get(kind.key)
            if handler is not None:
                cls, fn = handler
                self._subscribe_data(cls, name, lambda m, n=item, f=fn: f(n, m))

    def _ready(self, key, handler, *args) -> bool:
        """True when the sample can go to the core now; before the vessel description it is held (at most
        MAX_PENDING samples, the rest counted as rejected) and fed by :meth:`_set_vessel`."""
        self.last_rx = time.monotonic()
        if self.monitor is None:
            if len(self.pending) < MAX_PENDING:
                self.pending.append((handler, args))
            else:
                self._count(key, "before_vessel_description")
            return False
        return True

    def _subscribe_data(self, cls, topic, handler):
        """A raw data subscription whose callback takes every queued message (at most MAX_DRAIN) and then
        evaluates if a boundary became due (module docstring)."""
        holder = []

        def callback(data):
            handler(data)
            sub = holder[0]
            for _ in range(MAX_DRAIN):
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, True)
                if got is None:
                    break
                handler(got[0])
            if self._due_check:
                self._due_check = False
                self._maybe_evaluate(from_data=True)

        holder.append(self.create_subscription(cls, topic, callback, DATA, raw=True))
        self.subs[topic] = holder[0]
        return holder[0]

    _due_check = False

    def _seen(self, key, ns, accepted):
        if self.first_rx is None:
            self.first_rx = time.monotonic()
        if not accepted:
            return
        t = ns * 1e-9
        prev = self.latest.get(key)
        self.latest[key] = (t, time.monotonic(), ns)
        P = self.period_ns or self._period_ns()  # the timer picks up a changed publish_period_s
        k = ns // P
        cr = self.crossings.get(key)
        if cr is None:
            cr = self.crossings[key] = deque(maxlen=MAX_CROSSINGS)
        if prev is not None and t < prev[0]:
            cr.clear()  # the stream restarted its clock (the core accepted it: vtwin.ops.monitor)
        if not cr or cr[-1][0] < k:
            cr.append((k, ns))  # first sample at or after boundaries (previous, k] of this stream
        if t >= self._gate_s:
            self._due_check = True

    def _period_ns(self) -> int:
        P = max(int(round(float(self.get_parameter("publish_period_s").value) * 1e9)), 1)
        if P != self.period_ns:  # a new period: the boundaries change; start again from the data
            self.period_ns, self.next_k, self._gate_s = P, None, -math.inf
            for key, cr in self.crossings.items():
                last = self.latest.get(key)
                cr.clear()
                if last is not None:
                    cr.append((last[2] // P, last[2]))
        return P

    def participating(self) -> list | None:
        """The stream keys an evaluation waits for (None: no live stream, or start-up).

        Streams that are alive (a message within ``stale_wall_s`` of wall time), except one more than
        ``max_lag_s`` behind or ahead of the median stream: such a stream shows as STALE (or, ahead, is judged
        at the others' time) instead of holding the others back. (A single sample stamped far ahead never
        gets here: the core holds it until the next sample says whether it was an outlier,
        :mod:`vtwin.ops.monitor`.) Driven by the data, not by /clock, the evaluations see the same samples
        live and on replay however busy the node is (a DDS reader queues its samples, /clock keeps only
        the newest)."""
        wall = time.monotonic()
        stale_wall = float(self.get_parameter("stale_wall_s").value)
        alive = {k: t for k, (t, w, _) in self.latest.items() if wall - w <= stale_wall}
        if not alive:
            return None
        if self.first_rx is not None and wall - self.first_rx <= stale_wall and self._streams_missing():
            return None  # start-up: a published stream has not delivered yet (wait for it, at most stale_wall_s)
        # the reference is the (upper) median stream, not the newest: one stream whose clock jumped ahead
        # (issue 16) must not push the others out as lagging and the evaluations into its future
        ref = sorted(alive.values())[len(alive) // 2]
        max_lag = float(self.get_parameter("max_lag_s").value)
        return [k for k, t in alive.items() if abs(ref - t) <= max_lag]

    def _due_instants(self, keys) -> list:
        """The evaluation instants (s) that the participating streams ``keys`` have completed, in order."""
        P = self._period_ns()
        crs = [self.crossings.get(k) or () for k in keys]
        newest_ns = min(self.latest[k][2] for k in keys)
        if self.next_k is None:  # the first evaluation: the latest boundary every stream has passed
            firsts = [cr[0][0] for cr in crs if cr]
            if len(firsts) < len(crs):
                return []
            self.next_k = max(firsts)
        # after a pause the node catches up at most MAX_CATCH_UP boundaries
        self.next_k = max(self.next_k, newest_ns // P - MAX_CATCH_UP + 1)
        out = []
        while len(out) < MAX_CATCH_UP:
            k = self.next_k
            T = -1
            for cr in crs:
                first = next((ns for kk, ns in cr if kk >= k), None)
                if first is None:  # this stream has not reached the boundary yet
                    self._gate_s = k * P * 1e-9
                    return out
                T = max(T, first)
            if newest_ns < T:  # a stream has passed the boundary but not yet the instant
                self._gate_s = k * P * 1e-9
                return out
            out.append(T * 1e-9)
            self.next_k = T // P + 1
            for cr in crs:  # forget crossings before the next boundary
                while len(cr) > 1 and cr[1][0] <= self.next_k:
                    cr.popleft()
        self._gate_s = self.next_k * P * 1e-9
        return out

    def _streams_missing(self) -> bool:
        """A data topic we subscribe to has a publisher but no accepted sample yet."""
        keys = {}
        for topic in self.subs:
            c = T.classify(topic)
            if c is not None and c[0].key in ("pose", "twist", "imu", "probe", "relative"):
                keys[topic] = c[0].stream(c[1])
        return any(k not in self.latest and self.count_publishers(topic) > 0 for topic, k in keys.items())

    def _decode(self, key, data, n_f64):
        try:
            return decode_stamped(data, n_f64)
        except ValueError:
            self._count(key, "undecodable")
            return None

    def _on_pose(self, data):
        if not self._ready("pose", self._on_pose, data) or (d := self._decode("pose", data, 7)) is None:
            return
        ns, frame, v = d
        rpy = rpy_from_quaternion(np.array(v[3:7]))
        self._seen("pose", ns, self.monitor.add_pose(ns * 1e-9, (v[0], v[1], v[2], rpy[0], rpy[1], rpy[2]),
                                                     frame=frame))

    def _on_twist(self, data):
        if not self._ready("twist", self._on_twist, data) or (d := self._decode("twist", data, 6)) is None:
            return
        ns, frame, v = d
        self._seen("twist", ns, self.monitor.add_twist(ns * 1e-9, v, frame=frame))

    def _on_imu(self, point, data):
        key = f"imu/{point}"
        if not self._ready(key, self._on_imu, point, data) or (d := self._decode(key, data, 37)) is None:
            return
        ns, frame, v = d  # orientation 0:4, its covariance 4:13, rates 13:16, cov 16:25, specific force 25:28, cov 28:37
        f = v[25:28] if v[28] != -1 else (math.nan,) * 3
        w = v[13:16] if v[16] != -1 else (math.nan,) * 3
        self._seen(key, ns, self.monitor.add_imu(point, ns * 1e-9, f, w, frame=frame))

    def _on_probe(self, probe, data):
        key = f"probe/{probe}"
        if not self._ready(key, self._on_probe, probe, data) or (d := self._decode(key, data, 3)) is None:
            return
        ns, frame, v = d
        self._seen(key, ns, self.monitor.add_probe(probe, ns * 1e-9, (v[0], v[1]), v[2], frame=frame))

    def _on_relative(self, point, data):
        key = f"relative/{point}"
        if not self._ready(key, self._on_relative, point, data) or (d := self._decode(key, data, 3)) is None:
            return
        ns, frame, v = d  # point.x, point.y = rest position (world, m), point.z = relative elevation (m)
        self._seen(key, ns, self.monitor.add_relative(point, ns * 1e-9, v[2], frame=frame))

    # ------------------------------------------------------------------ evaluation
    def _maybe_evaluate(self, from_data: bool = False):
        """Evaluate at every instant the data have completed (module docstring), called after each batch of
        messages; and, from the timer, at least every max(period, 1 s) of wall time, so that a dead input
        still produces (STALE) statuses."""
        period = float(self.get_parameter("publish_period_s").value)
        wall = time.monotonic()
        due_wall = not from_data and wall - self.last_eval_wall >= max(period, 1.0)
        if self.monitor is None:
            if due_wall:
                self.last_eval_wall = wall
                self._publish_waiting()
            return
        keys = self.participating()
        times = []
        if keys:
            newest = min(self.latest[k][0] for k in keys)
            if math.isfinite(self.last_eval_t) and newest < self.last_eval_t - max(2.0 * period, 1.0):
                # the data clock went back (a replay started again, a logger restarted: the core follows each
                # stream's restart, vtwin.ops.monitor): evaluate from the new time instead of waiting until it
                # passes the old one
                self.get_logger().warning(f"data clock went back from {self.last_eval_t:.3f} s to {newest:.3f} s: "
                                          "evaluations restart")
                self.last_eval_t = -math.inf
                self.next_k, self._gate_s = None, -math.inf
                self._count("monitor", "clock_restart")
            times = self._due_instants(keys)
        if not times:
            if not due_wall:
                return
            if not math.isfinite(self.last_eval_t):  # no live input and nothing evaluated yet
                if not keys:
                    self.last_eval_wall = wall
                    self._publish_waiting("waiting for data")
                return
            times = [self.last_eval_t]  # re-evaluate the last instant for liveness (STALE if the input died)
        self.last_eval_wall = wall
        for t_eval in times:
            self.last_eval_t = t_eval
            try:
                self.evaluate_and_publish(t_eval)
            except Exception as exc:  # noqa: BLE001 -- a bug in one evaluation must not stop the monitor
                self._count("monitor", f"evaluation_error_{type(exc).__name__}")
                self.get_logger().error(f"evaluation at t = {t_eval:.3f} s failed: {type(exc).__name__}: {exc}")

    def _publish_waiting(self, why: str = "waiting for /vessel/description"):
        values = [(f"rejected_{k}_{r}", str(n)) for k, d in self.rejected.items() for r, n in d.items()]
        self.pub_diag.publish(diagnostic_array_message(self.get_clock().now().nanoseconds,
                                                       [(STALE, "motion_monitor/input", why, "", values)]))

    def evaluate_and_publish(self, now: float):
        rep = self.monitor.evaluate(now)
        self.evaluations += 1
        stale_wall = float(self.get_parameter("stale_wall_s").value)
        idle = None if self.last_rx is None else time.monotonic() - self.last_rx
        dead = idle is None or idle > stale_wall
        clock = self.get_clock().now().nanoseconds * 1e-9
        behind = clock - now if clock > 0 else 0.0
        late = behind > float(self.get_parameter("late_after_s").value)
        stamp_ns = max(int(round(now * 1e9)), 0)  # the time the window statistics refer to (data clock)
        hw = self.vessel.name
        statuses = []
        for r in rep.results:
            level = "STALE" if (dead or late) else r.level
            c = r.criterion
            msg = r.detail or ""
            if dead:
                msg = (f"no input for {idle:.1f} s of wall-clock time; " if idle is not None else "no input yet; ") + msg
            elif late:
                msg = f"late: this evaluation is {behind:.1f} s behind the clock; " + msg
            elif rep.warming_up:
                msg = f"warming up ({rep.filled_s:.0f} of {rep.window_s:.0f} s); " + msg
            key = (r.name, c.limit, rep.window_s)
            tail = self._tails.get(key)
            if tail is None:  # what a status repeats at every evaluation: serialised once
                if len(self._tails) > 4096:
                    self._tails.clear()
                tail = self._tails[key] = KeyValues((
                    ("limit", _num(r.limit)), ("unit", c.si_unit), ("window_s", _num(rep.window_s)),
                    ("statistic", c.statistic), ("channel", c.channel), ("display_unit", c.unit),
                    ("source", c.source[:300])))
            statuses.append((LEVELS.get(level, 3), f"motion_monitor/{r.name}", msg[:500], hw, (
                ("value", _num(r.value)), ("utilisation", _num(r.utilisation)), ("filled_s", _num(rep.filled_s)),
                ("warming_up", "true" if rep.warming_up else "false"), ("age_s", _num(r.age_s))), tail))
        inp_level = (STALE if dead else (WARN if (rep.malformed or self.rejected) else OK))
        inp_msg = ("no input" if dead else
                   f"{sum(sum(d.values()) for d in rep.malformed.values())} malformed samples rejected")
        inp_values = ([(f"malformed_{k}_{reason}", str(n))
                       for k, d in sorted(rep.malformed.items()) for reason, n in sorted(d.items())]
                      + [(f"rejected_{k}_{reason}", str(n))
                         for k, d in sorted(self.rejected.items()) for reason, n in sorted(d.items())]
                      + [(f"samples_{k}", str(n)) for k, n in sorted(rep.samples.items())]
                      + [(f"gaps_{k}", str(n)) for k, n in sorted(rep.gaps.items())])
        statuses.append((inp_level, "motion_monitor/input", inp_msg, hw, inp_values))
        # packed here (vtwin_recording.recording): building and serialising 140 rclpy statuses took 10 ms
        self.pub_diag.publish(diagnostic_array_message(stamp_ns, statuses))
        self.last_report = rep
        self.pub_op.publish(String(data=json.dumps(json_safe(self._operability(rep, now, dead or late)),
                                                   allow_nan=False)))

    # ------------------------------------------------------------------ operability
    def _start_prediction(self, sea):
        hd = sea["heading_deg"]
        key = (round(sea["hs_m"], 2), round(sea["tp_s"], 2), round(sea["gamma"], 2),
               None if hd is None else round(hd, 1))
        if key == self.prediction_key or (self._pred_thread is not None and self._pred_thread.is_alive()):
            return
        self.prediction_key = key
        step = float(self.get_parameter("heading_step_deg").value)
        headings = np.arange(0.0, 360.0 - 1e-9, step)

        def work():
            try:
                from vtwin.hydro.model import build_model, load_database
                from vtwin.ops.operability import predict

                if self.model is None:
                    self.model = build_model(self.vessel)
                    self.ds = load_database(self.model, build=False)
                pr = predict(self.model, self.ds, self.criteria_all, hs_m=key[0], tp_s=key[1], gamma=key[2],
                             headings_deg=headings, current_heading_deg=key[3],
                             exposure_s=self.config.window_s)  # maxima over the monitor's window
                with self._pred_lock:
                    self.prediction, self.prediction_note = pr, ""
            except Exception as exc:  # noqa: BLE001 -- no prediction is a reported state, not a crash
                with self._pred_lock:
                    self.prediction, self.prediction_note = None, f"prediction unavailable: {exc}"
                self.get_logger().warning(self.prediction_note)

        self._pred_thread = threading.Thread(target=work, daemon=True)
        self._pred_thread.start()

    def _operability(self, rep, now, stale) -> dict:
        """The core's advisor builds the document; the node only starts the prediction off the timer."""
        sea = sea_state_source(self.trial, rep, default_gamma=float(self.get_parameter("default_gamma").value))
        if sea is not None and bool(self.get_parameter("operability").value):
            self._start_prediction(sea)
        with self._pred_lock:
            pr, note = self.prediction, self.prediction_note
        if self.advisor is None or self.advisor.vessel_name != self.vessel.name:
            self.advisor = OperabilityAdvisor(self.vessel.name,
                                              trend_window_s=float(self.get_parameter("trend_window_s").value))
        self.advisor.trend_window_s = float(self.get_parameter("trend_window_s").value)
        return self.advisor.document(rep, now, stale=stale, sea=sea,
                                     prediction=pr.to_json() if pr is not None else None, note=note)


def main(argv=None) -> int:
    return run(MotionMonitorNode, argv)


if __name__ == "__main__":
    sys.exit(main())
