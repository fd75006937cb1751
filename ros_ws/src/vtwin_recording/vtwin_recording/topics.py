"""The ``recording/1`` topic schema: every topic's name, message type, role and durability, in one table.

The simulator, recorder, replay, reader, monitor node and viewer all name and recognise topics through
:data:`SCHEMA` (frames and signs: ``docs/conventions.md``; what each carries: ``docs/ros.md``).  Adding a
topic is one :class:`Topic` entry here (plus its payload's codec in :mod:`vtwin_recording.recording` when it is
a new message layout).  No rclpy here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Topic", "SCHEMA", "BY_KEY", "classify", "DESCRIPTION", "TRIAL", "POSE", "TWIST", "DIAGNOSTICS",
           "OPERABILITY", "CLOCK", "LATCHED_TOPICS", "point_imu", "wave_probe", "relative_elevation"]


@dataclass(frozen=True)
class Topic:
    """One topic of the schema.

    key : the stream's short name (``pose``, ``imu``, ...); a named topic's stream is ``key/<name>``
    pattern : the topic name, with ``{name}`` for one topic per point, probe or watch point
    msg_type : ROS 2 message type
    latched : transient-local durability (published once, kept for late joiners)
    recorded : part of a recording (the outputs of the monitor are recorded too, but not read back)
    what : what it carries
    """

    key: str
    pattern: str
    msg_type: str
    latched: bool = False
    recorded: bool = True
    what: str = ""

    @property
    def named(self) -> bool:
        return "{name}" in self.pattern

    def topic(self, name: str | None = None) -> str:
        """The topic name (of point, probe or watch point ``name`` for a named topic)."""
        if self.named:
            if not name:
                raise ValueError(f"topic {self.pattern} needs a name")
            return self.pattern.format(name=name)
        return self.pattern

    def match(self, topic: str) -> str | None:
        """The name in ``topic`` ("" for an unnamed topic) if it is this schema entry's, else None."""
        if not self.named:
            return "" if topic == self.pattern else None
        m = _regex(self.pattern).match(topic)
        return m.group(1) if m else None

    @property
    def regex(self) -> str:
        """A regular expression of the topic names of this entry (a recorder's topic filter)."""
        return _regex(self.pattern).pattern.replace("([^/]+)", "[^/]+") if self.named else "^" + re.escape(
            self.pattern) + "$"

    def stream(self, name: str = "") -> str:
        """The stream key of the monitor and reader: ``key`` or ``key/name``."""
        return f"{self.key}/{name}" if name else self.key


def _regex(pattern: str):
    head, tail = pattern.split("{name}")
    return re.compile("^" + re.escape(head) + r"([^/]+)" + re.escape(tail) + "$")


SCHEMA = (
    Topic("description", "/vessel/description", "std_msgs/msg/String", latched=True,
          what="the vessel file's YAML text (first message)"),
    Topic("trial", "/trial", "std_msgs/msg/String", latched=True,
          what="JSON: kind, hs_m, tp_s, gamma, heading_deg, heading_convention, ..."),
    Topic("clock", "/clock", "rosgraph_msgs/msg/Clock", what="simulation time"),
    Topic("pose", "/vessel/pose", "geometry_msgs/msg/PoseStamped", what="CoG displacement from the mean (world)"),
    Topic("twist", "/vessel/twist", "geometry_msgs/msg/TwistStamped", what="CoG velocity (world), body rates"),
    Topic("imu", "/vessel/points/{name}/imu", "sensor_msgs/msg/Imu",
          what="specific force (body axes) and body rates at a named point (REP 145)"),
    Topic("probe", "/waves/{name}/elevation", "geometry_msgs/msg/PointStamped",
          what="x, y = probe position, z = wave elevation"),
    Topic("relative", "/vessel/watch/{name}/relative_elevation", "geometry_msgs/msg/PointStamped",
          what="x, y = rest position, z = relative wave elevation at a watch point"),
    Topic("diagnostics", "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", recorded=False,
          what="the monitor's criteria statuses"),
    Topic("operability", "/operability", "std_msgs/msg/String", recorded=False,
          what="the monitor's advice, JSON operability/1 (vtwin.ops.advisor)"),
)
BY_KEY = {t.key: t for t in SCHEMA}


def classify(topic: str) -> tuple[Topic, str] | None:
    """(schema entry, name) of a topic name, or None for a topic outside the schema."""
    for t in SCHEMA:
        name = t.match(topic)
        if name is not None:
            return t, name
    return None


DESCRIPTION = BY_KEY["description"].topic()
TRIAL = BY_KEY["trial"].topic()
POSE = BY_KEY["pose"].topic()
TWIST = BY_KEY["twist"].topic()
DIAGNOSTICS = BY_KEY["diagnostics"].topic()
OPERABILITY = BY_KEY["operability"].topic()
CLOCK = BY_KEY["clock"].topic()
LATCHED_TOPICS = tuple(t.topic() for t in SCHEMA if t.latched)


def point_imu(name: str) -> str:
    """IMU topic of a named point, e.g. ``/vessel/points/P1_main_crane_rest/imu``."""
    return BY_KEY["imu"].topic(name)


def wave_probe(name: str) -> str:
    """Wave elevation topic of a probe."""
    return BY_KEY["probe"].topic(name)


def relative_elevation(name: str) -> str:
    """Relative wave elevation topic of a watch point (``Vessel.watch_points``: clearance points, legs),
    e.g. ``/vessel/watch/deck_edge_bow/relative_elevation``."""
    return BY_KEY["relative"].topic(name)
