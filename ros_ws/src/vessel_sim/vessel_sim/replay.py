"""``vtwin replay DIR [--rate X]``: republish a recording with /clock (our ``ros2 bag play``).

Every topic is republished with its recorded type and bytes (raw CDR: no decode), in log-time
order, paced against the steady clock at ``rate`` times real time (0: as fast as possible).
/vessel/description and /trial are latched (transient local) as live. /clock comes from the
recording's own /clock messages when it has them, else it is made from the log times; nodes under
test run with ``use_sim_time`` and see the recorded time line, so the monitor computes on replay
what it computed live.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rclpy.node import Node

from vtwin_recording import topics as T
from vtwin_recording.recording import pack_clock, open_reader
from vessel_sim.ros_common import DATA, LATCHED, LATCHED_TOPICS, msg_class, run

_NS = 1_000_000_000


class ReplayNode(Node):
    """Publishes a recording; ``done`` once the last message is out (or after ``loop``s)."""

    def __init__(self, path, *, rate: float = 1.0, start_offset_s: float = 0.0, wait_for_subscribers: int = 0,
                 wait_timeout_s: float = 20.0, clock: bool = True, topics=None, linger_s: float = 1.0):
        super().__init__("vtwin_replay")
        if not rate >= 0:
            raise ValueError(f"--rate {rate}: must be >= 0 (0 = as fast as possible)")
        self.path, self.reader = open_reader(path)
        self.rate = float(rate)
        self.pubs = {}
        self.skipped = {}
        conns = []
        for c in self.reader.connections:
            if topics and c.topic not in topics and c.topic not in LATCHED_TOPICS:
                continue
            if c.topic in self.pubs:
                conns.append(c)
                continue
            try:
                cls = msg_class(c.msgtype)
            except ValueError as exc:
                self.skipped[c.topic] = str(exc)
                continue
            self.pubs[c.topic] = self.create_publisher(cls, c.topic, LATCHED if c.topic in LATCHED_TOPICS else DATA)
            conns.append(c)
        for topic, why in self.skipped.items():
            self.get_logger().warning(f"{topic} not replayed: {why}")
        self.conns = conns
        self.has_clock = any(c.topic == T.CLOCK for c in conns)
        self.make_clock = clock and not self.has_clock
        if self.make_clock:
            self.pubs[T.CLOCK] = self.create_publisher(msg_class("rosgraph_msgs/msg/Clock"), T.CLOCK, DATA)
        self.start_offset_ns = int(start_offset_s * _NS)
        self.wait_for_subscribers = int(wait_for_subscribers)
        self.wait_timeout_s = float(wait_timeout_s)
        self.linger_s = float(linger_s)
        self.published = 0
        self.done = False

    def _wait(self):
        """Until every data topic has ``wait_for_subscribers`` subscribers (at most ``wait_timeout_s``), then
        a settling second: samples published before a reader matched would be lost to it."""
        if self.wait_for_subscribers <= 0:
            return
        data = [p for t, p in self.pubs.items() if t not in LATCHED_TOPICS and t != T.CLOCK]
        t_end = time.monotonic() + self.wait_timeout_s
        while time.monotonic() < t_end:
            short = [p.topic_name for p in data if p.get_subscription_count() < self.wait_for_subscribers]
            if not short:
                break
            rclpy.spin_once(self, timeout_sec=0.05)
        else:
            self.get_logger().warning(f"fewer than {self.wait_for_subscribers} subscriber(s) on {', '.join(short)} "
                                      f"after {self.wait_timeout_s:g} s; replaying anyway")
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            rclpy.spin_once(self, timeout_sec=0.05)

    def play(self):
        """Publish everything (blocking); Ctrl-C stops it between messages."""
        self._wait()
        first = None
        wall0 = time.monotonic()
        last_clock = -1
        for conn, t_ns, data in self.reader.messages(connections=self.conns):
            if first is None:
                first = t_ns
            if t_ns - first < self.start_offset_ns and conn.topic not in LATCHED_TOPICS:
                continue
            if self.rate > 0:
                due = wall0 + (t_ns - first - self.start_offset_ns) / _NS / self.rate
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            if self.make_clock and t_ns != last_clock:
                buf, _ = pack_clock([t_ns // _NS], [t_ns % _NS])
                self.pubs[T.CLOCK].publish(bytes(buf))
                last_clock = t_ns
            self.pubs[conn.topic].publish(bytes(data))
            self.published += 1
            if not rclpy.ok():
                break
        # reliable delivery is asynchronous: wait until every subscriber acknowledged, then linger a moment
        from rclpy.duration import Duration

        for topic, pub in self.pubs.items():
            if not pub.wait_for_all_acked(Duration(seconds=10)):
                self.get_logger().warning(f"{topic}: not every subscriber acknowledged within 10 s")
        t_end = time.monotonic() + self.linger_s
        while time.monotonic() < t_end and rclpy.ok():
            rclpy.spin_once(self, timeout_sec=0.05)
        self.done = True

    def close(self):
        self.reader.close()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vtwin replay", description="republish a recording (rosbag2 MCAP) with /clock")
    p.add_argument("recording", help="rosbag2 directory or .mcap file")
    p.add_argument("--rate", type=float, default=1.0, help="playback rate, x real time (0: as fast as possible)")
    p.add_argument("--start-offset-s", type=float, default=0.0, help="skip the first seconds")
    p.add_argument("--wait-for-subscribers", type=int, default=0,
                   help="wait (up to --wait-timeout-s) until every data topic has this many subscribers")
    p.add_argument("--wait-timeout-s", type=float, default=20.0)
    p.add_argument("--no-clock", action="store_true", help="do not make /clock from the log times")
    p.add_argument("--topics", nargs="*", help="replay only these topics (description and trial always)")
    from vtwin.cli import guard_numbers

    guard_numbers(p, command="replay")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)

    def factory():
        node = ReplayNode(args.recording, rate=args.rate, start_offset_s=args.start_offset_s,
                          wait_for_subscribers=args.wait_for_subscribers, wait_timeout_s=args.wait_timeout_s,
                          clock=not args.no_clock, topics=args.topics)
        node.get_logger().info(f"replaying {node.path} at rate {args.rate:g} ({len(node.pubs)} topics)")
        node.play()
        node.get_logger().info(f"replay done: {node.published} messages")
        return node

    return run(factory, ["vtwin_replay"])


if __name__ == "__main__":
    sys.exit(main())
