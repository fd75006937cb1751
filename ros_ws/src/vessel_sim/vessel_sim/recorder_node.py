"""``vtwin_recorder`` node: writes the ``recording/1`` topics to a rosbag2 MCAP directory.

A lifecycle node (it owns a file): ``on_configure`` opens the :class:`vtwin_recording.bag.BagWriter`,
``on_activate`` subscribes, ``on_deactivate`` unsubscribes, ``on_cleanup``/``on_shutdown`` close the
bag. Started alone it configures and activates itself. Topics are found by polling the graph
(``topics`` regular expressions, by default the whole schema) and recorded raw: the CDR bytes as they
arrived, log time = the node clock at reception (simulation time under ``use_sim_time``), as
``ros2 bag record`` does. The bag is chunked, compressed and split by size or duration; a crash or
SIGKILL loses at most the chunk being filled (``vtwin_recording.bag``).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from vtwin_recording import topics as T
from vessel_sim.ros_common import (DATA, LATCHED, LATCHED_TOPICS, READY, float_param, int_param, msg_class, run, steady_clock,
                         text_param)

SCHEMA_TOPICS = tuple(t.regex for t in T.SCHEMA)  # every topic of recording/1, the monitor's outputs too


class RecorderNode(LifecycleNode):
    def __init__(self):
        super().__init__("vtwin_recorder")
        p = self.declare_parameter
        p("output", "bags/recording", text_param("recording directory (rosbag2; created, must not exist)",
                                                 read_only=True))
        p("overwrite", False, text_param("replace an existing recording at output", read_only=True))
        p("compression", "zstd", text_param("chunk compression: zstd, lz4 or none", read_only=True))
        p("chunk_size_bytes", 1 << 20, int_param("MCAP chunk size, bytes (what a crash can lose)", 4096, 1 << 28,
                                                 read_only=True))
        p("max_file_size_mb", 0.0, float_param("split the bag at this size, MB (0: never)", 0.0, 1.0e6, read_only=True))
        p("max_file_duration_s", 0.0, float_param("split the bag after this duration, s (0: never)", 0.0, 1.0e7,
                                                  read_only=True))
        p("topics", list(SCHEMA_TOPICS), text_param("regular expressions of the topics to record", read_only=True))
        p("discovery_period_s", 0.25, float_param("graph polling period, s", 0.05, 10.0, read_only=True))
        p("flush_period_s", 1.0, float_param("write the chunk in progress at least this often (wall clock), s: "
                                             "bounds what a crash loses", 0.1, 600.0, read_only=True))
        p("description_wait_s", 5.0, float_param("hold data until /vessel/description arrived (it is written "
                                                 "first), at most this many wall-clock s", 0.0, 600.0, read_only=True))
        self.writer = None
        self.pending = []  # (topic, data, log_time_ns) held until the description is written first
        self.described = False
        self.hold_until = None
        self.subs = {}
        self.counts = {}
        self.timer = None
        self.done = False

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state) -> TransitionCallbackReturn:
        from vtwin_recording.bag import BagWriter

        gp = self.get_parameter
        mb = float(gp("max_file_size_mb").value)
        dur = float(gp("max_file_duration_s").value)
        try:
            self.writer = BagWriter(Path(gp("output").value), chunk_size_bytes=int(gp("chunk_size_bytes").value),
                                    compression=str(gp("compression").value),
                                    max_file_size_bytes=int(mb * 1e6) if mb > 0 else None,
                                    max_file_duration_s=dur if dur > 0 else None, overwrite=bool(gp("overwrite").value))
        except Exception as exc:  # noqa: BLE001 -- reported as a failed transition with the reason
            self.get_logger().error(f"cannot open the recording: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.patterns = [re.compile(x) for x in gp("topics").value]
        self.described = not any(p.search(T.DESCRIPTION) for p in self.patterns)
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        self.hold_until = None  # set by the first message held back (a slow simulator start is not a missing
        # description: the wait counts from the first data, not from the recorder's start)
        self._discover()
        self.timer = self.create_timer(float(self.get_parameter("discovery_period_s").value), self._discover,
                                       clock=steady_clock())
        self.flush_timer = self.create_timer(float(self.get_parameter("flush_period_s").value), self._flush,
                                             clock=steady_clock())
        self.get_logger().info(f"{READY} recording to {self.writer.directory}")
        return super().on_activate(state)

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        for name in ("timer", "flush_timer"):
            t = getattr(self, name, None)
            if t is not None:
                self.destroy_timer(t)
                setattr(self, name, None)
        for s in self.subs.values():
            self.destroy_subscription(s)
        self.subs.clear()
        return super().on_deactivate(state)

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self.close()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self.close()
        return TransitionCallbackReturn.SUCCESS

    # ------------------------------------------------------------------ recording
    def _discover(self):
        if self.writer is None:
            return
        for name, types in self.get_topic_names_and_types():
            if name in self.subs or not any(p.search(name) for p in self.patterns):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"{name} has {len(types)} types {types}: not recorded")
                self.subs[name] = None
                continue
            try:
                cls = msg_class(types[0])
            except ValueError as exc:
                self.get_logger().warning(f"{name}: {exc}; not recorded")
                self.subs[name] = None
                continue
            latched = name in LATCHED_TOPICS
            self.writer.add_topic(name, types[0], latched=latched)
            self.counts[name] = 0
            self.subs[name] = self.create_subscription(cls, name, lambda data, n=name: self._on_message(n, data),
                                                       LATCHED if latched else DATA, raw=True)

    def _on_message(self, topic, data: bytes):
        if self.writer is None:
            return
        t = self.get_clock().now().nanoseconds
        if not self.described:
            if topic != T.DESCRIPTION:
                if self.hold_until is None:
                    self.hold_until = time.monotonic() + float(self.get_parameter("description_wait_s").value)
                self.pending.append((topic, bytes(data), t))
                return
            # the description goes first, stamped no later than anything held back
            t = min([t] + [x[2] for x in self.pending])
            self.described = True
            self._write(topic, data, t)
            self._release()
            return
        self._write(topic, data, t)

    def _write(self, topic, data, t):
        self.writer.write(topic, data, t)
        self.counts[topic] += 1

    def _release(self):
        pending, self.pending = self.pending, []
        for topic, data, t in pending:
            self._write(topic, data, t)

    def _flush(self):
        if self.writer is None:
            return
        if not self.described and self.hold_until is not None and time.monotonic() > self.hold_until:
            self.get_logger().warning("no /vessel/description within description_wait_s: recording without it first")
            self.described = True
            self._release()
        self.writer.flush()

    def close(self):
        if self.writer is not None:
            if self.pending:
                self._release()
            w, self.writer = self.writer, None
            w.close()
            total = sum(self.counts.values())
            self.get_logger().info(f"recording closed: {total} messages on {len(self.counts)} topics in {w.directory}")


def main(argv=None) -> int:
    def factory():
        node = RecorderNode()
        node.trigger_configure()
        if node.writer is None:
            raise ValueError("the recorder could not open its recording (see the log above)")
        node.trigger_activate()
        return node

    return run(factory, argv)


if __name__ == "__main__":
    sys.exit(main())
