"""Write and read ``recording/1`` recordings: rosbag2 directories (metadata.yaml + .mcap, CDR).

The topic schema is the public contract of every recording the twin writes or reads
(names in :mod:`vtwin_recording.topics`, frames and signs in ``docs/conventions.md``):

=======================================  ==============================  ============================================
topic                                    type                            content
=======================================  ==============================  ============================================
/vessel/description                      std_msgs/msg/String             vessel file YAML (first message)
/trial                                   std_msgs/msg/String             JSON: kind, hs_m, tp_s, gamma, ...
/vessel/pose                             geometry_msgs/msg/PoseStamped   CoG displacement from the mean (world)
/vessel/twist                            geometry_msgs/msg/TwistStamped  CoG velocity (world), body rates
/vessel/points/<name>/imu                sensor_msgs/msg/Imu             specific force (body axes), body rates
/waves/<probe>/elevation                 geometry_msgs/msg/PointStamped  x, y = probe position, z = elevation
/vessel/watch/<name>/relative_elevation  geometry_msgs/msg/PointStamped  x, y = rest position, z = relative elevation
/clock                                   rosgraph_msgs/msg/Clock         simulation time
=======================================  ==============================  ============================================

Positions (probes, watch points) are horizontal, in the world frame relative to the mean CoG (the
hydro frame), m. The relative wave elevation at a watch point (``Vessel.watch_points``: the vessel
file's ``clearance_points`` and ``leg_<name>`` per leg) is the incident wave elevation at its rest
position minus its vertical displacement, m, positive when the water rises towards the point
(:func:`vtwin.dynamics.relative_motion.relative_elevation_series`).

``header.stamp`` is the sample time: simulation time from 0 s, or ``start_time_ns`` + t.
Orientation quaternions follow R = Rz(yaw) Ry(pitch) Rx(roll) (REP 103, body to world).
IMU messages follow REP 145: specific force including gravity (z = +9.81 m/s^2 at rest);
an axis that is not measured is NaN; an estimate that is unknown has element 0 of its
covariance set to -1 (sensor_msgs/Imu).

Messages are serialised by packing the fixed CDR layout of each message type with numpy
(one structured array per topic and chunk); the bytes are identical to
``Typestore.serialize_cdr`` (checked in ``tests/test_recording.py``) and about 30 times faster.
The MCAP container and metadata.yaml are written by the ``rosbags`` rosbag2 writer
(version 9, storage MCAP), the bags are readable by ``ros2 bag`` (Jazzy) and by ``mcap_ros2``.

This module lives in the ROS adapter package: the physics core (``vtwin``) never imports it.
"""

from __future__ import annotations

import json
import re
import shutil
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore
from vtwin.base.errors import RecordingError
from vtwin.hydro.waves import HEADING_CONVENTIONS

from vtwin_recording import topics as T
from vtwin_recording.mcap_fast import messages_by_topic

__all__ = [
    "SCHEMA", "TRIAL_KINDS", "HEADING_CONVENTIONS", "RecordingWarning", "RecordingWriter", "Recording",
    "read_recording", "recording_info", "quaternion_from_rpy", "rpy_from_quaternion",
]

SCHEMA = "recording/1"
TRIAL_KINDS = ("decay", "regular", "irregular", "white_noise", "live")

STRING = "std_msgs/msg/String"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
IMU = "sensor_msgs/msg/Imu"
POINT_STAMPED = "geometry_msgs/msg/PointStamped"
CLOCK = "rosgraph_msgs/msg/Clock"

WORLD = "world"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NS = 1_000_000_000
_BATCH = 65536  # messages decoded at once per topic while reading (bounds the raw-bytes buffer)
_EPOCH_2000_NS = 946_684_800 * _NS  # stamps before 2000-01-01 are taken as simulation time

# float64 payload after the header of each stamped type (CDR: fixed arrays carry no length)
_N_F64 = {POSE_STAMPED: 7, TWIST_STAMPED: 6, IMU: 37, POINT_STAMPED: 3}
_CDR_LE = b"\x00\x01\x00\x00"

_TYPESTORE = None


def typestore():
    """The ROS 2 Jazzy typestore of ``rosbags`` (created once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


class RecordingWarning(UserWarning):
    """A recording is readable but has defects (non-monotonic stamps, NaNs, odd frames)."""


# --------------------------------------------------------------------------------------------
# orientation


def quaternion_from_rpy(roll, pitch, yaw):
    """Unit quaternion of R = Rz(yaw) Ry(pitch) Rx(roll) (body to world, REP 103).

    Parameters
    ----------
    roll, pitch, yaw : array_like
        Euler angles (rad), broadcast together.

    Returns
    -------
    numpy.ndarray
        ``(..., 4)`` quaternions ordered x, y, z, w (geometry_msgs/Quaternion); NaN where an angle is NaN.
    """
    hr, hp, hy = (0.5 * np.asarray(a, dtype=float) for a in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = np.cos(hr), np.sin(hr), np.cos(hp), np.sin(hp), np.cos(hy), np.sin(hy)
    return np.stack([sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy], axis=-1)


def rpy_from_quaternion(q):
    """Roll, pitch, yaw (rad) of quaternions, the inverse of :func:`quaternion_from_rpy`.

    Parameters
    ----------
    q : array_like
        ``(..., 4)`` quaternions x, y, z, w; normalised here (they need not be unit).

    Returns
    -------
    numpy.ndarray
        ``(..., 3)`` roll, pitch, yaw in rad: roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].
        Pitch uses atan2(-R20, hypot(R00, R10)), well conditioned up to about |pitch| = 89.9 deg.
    """
    q = np.asarray(q, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    r10 = 2.0 * (x * y + w * z)
    r20 = 2.0 * (x * z - w * y)
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    return np.stack([np.arctan2(r21, r22), np.arctan2(-r20, np.hypot(r00, r10)), np.arctan2(r10, r00)], axis=-1)


def _unwrap_finite(a):
    """Unwrap an angle series along time, leaving NaN samples alone (np.unwrap would spread them)."""
    a = np.array(a, dtype=float)
    ok = np.isfinite(a)
    if ok.sum() > 1:
        a[ok] = np.unwrap(a[ok])
    return a


# --------------------------------------------------------------------------------------------
# CDR packing (writer) and unpacking (reader) of the fixed-layout messages


def _f64_offset(frame_len: int) -> int:
    """Byte offset (from the start of the serialised message) of the first float64 after a Header.

    Header = stamp (int32 sec, uint32 nanosec) + string (uint32 length incl. NUL, bytes, NUL);
    CDR aligns relative to the end of the 4-byte encapsulation header.
    """
    body = 12 + frame_len + 1
    return 4 + ((body + 7) // 8) * 8


def _stamped_dtype(frame_id: str, n_f64: int) -> np.dtype:
    fb = len(frame_id.encode())
    off = _f64_offset(fb)
    return np.dtype({"names": ["enc", "sec", "nsec", "slen", "frame", "f"],
                     "formats": ["V4", "<i4", "<u4", "<u4", f"S{fb + 1}", ("<f8", (n_f64,))],
                     "offsets": [0, 4, 8, 12, 16, off], "itemsize": off + 8 * n_f64})


def _pack_stamped(frame_id: str, sec, nsec, values) -> tuple[memoryview, int]:
    """Serialise n stamped messages of one topic; returns the buffer and the size of one message."""
    values = np.asarray(values, dtype="<f8")
    dt = _stamped_dtype(frame_id, values.shape[1])
    a = np.zeros(len(sec), dtype=dt)
    a["enc"] = np.void(_CDR_LE)
    a["sec"] = sec
    a["nsec"] = nsec
    a["slen"] = len(frame_id.encode()) + 1
    a["frame"] = frame_id.encode()
    a["f"] = values
    return memoryview(a.tobytes()), dt.itemsize


def pack_clock(sec, nsec) -> tuple[memoryview, int]:
    dt = np.dtype({"names": ["enc", "sec", "nsec"], "formats": ["V4", "<i4", "<u4"], "offsets": [0, 4, 8],
                   "itemsize": 12})
    a = np.zeros(len(sec), dtype=dt)
    a["enc"] = np.void(_CDR_LE)
    a["sec"] = sec
    a["nsec"] = nsec
    return memoryview(a.tobytes()), 12


def _pack_string(text: str) -> bytes:
    b = text.encode()
    return _CDR_LE + struct.pack("<I", len(b) + 1) + b + b"\x00"


def unpack_string(data: bytes, topic: str) -> str:
    order = _byte_order(data, topic)
    (n,) = struct.unpack_from(order + "I", data, 4)
    if n < 1 or 8 + n > len(data):
        raise RecordingError(f"{topic}: malformed std_msgs/String message (length {n}, size {len(data)})")
    return bytes(data[8:8 + n - 1]).decode("utf-8", errors="replace")


def _byte_order(data, topic: str) -> str:
    if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
        raise RecordingError(f"{topic}: message is not plain CDR (encapsulation {bytes(data[:4]).hex()}); "
                             "record it with the default rmw serialisation")
    return "<" if data[1] == 1 else ">"


def _decode_matrix(raw: np.ndarray, n_f64: int, topic: str):
    """The one-array-operation decoding of n messages of equal size as an ``(n, size)`` uint8 matrix:
    (stamps ns, frame id, float64 payload), or None unless every message has the same byte order
    (little-endian), encapsulation and frame id."""
    n, size = raw.shape
    if n == 0 or size < 16:
        return None
    first = raw[0].tobytes()
    if _byte_order(first, topic) != "<":
        return None
    slen = int(np.frombuffer(first[12:16], "<u4")[0])
    off = _f64_offset(max(slen - 1, 0))
    if not (slen >= 1 and off + 8 * n_f64 <= size and np.all(raw[:, :4] == raw[0, :4])
            and np.all(raw[:, 12:16 + slen] == raw[0, 12:16 + slen])):
        return None
    sec = raw[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = raw[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    vals = raw[:, off:off + 8 * n_f64].copy().view("<f8").astype(float)
    frame = first[16:16 + slen - 1].decode("utf-8", errors="replace")
    return sec * _NS + nsec, frame, vals


def _decode_stamped(datas, n_f64: int, topic: str):
    """Decode n stamped fixed-layout messages: stamps (ns), frame ids, float64 payload ``(n, n_f64)``.

    ``datas``: a list of messages, or an ``(n, size)`` uint8 matrix of messages of one size.  Fast path
    (one array operation): every message has the same size, frame id and byte order, as written by
    this module or by one ROS publisher. Otherwise each message is parsed alone.
    """
    if isinstance(datas, np.ndarray):
        got = _decode_matrix(datas, n_f64, topic)
        if got is not None:
            return got[0], [got[1]] * len(got[0]), got[2]
        datas = [r.tobytes() for r in datas]
    n = len(datas)
    if n == 0:
        return np.zeros(0, np.int64), [], np.zeros((0, n_f64))
    size = len(datas[0])
    if size >= 16 and all(len(d) == size for d in datas):
        got = _decode_matrix(np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(n, size), n_f64, topic)
        if got is not None:
            return got[0], [got[1]] * n, got[2]
    stamps = np.empty(n, np.int64)
    vals = np.empty((n, n_f64))
    frames = []
    for i, d in enumerate(datas):
        order = _byte_order(d, topic)
        if len(d) < 16:
            raise RecordingError(f"{topic}: truncated message {i} ({len(d)} bytes)")
        sec, nsec, slen = struct.unpack_from(order + "iII", d, 4)
        off = _f64_offset(max(slen - 1, 0))
        if slen < 1 or off + 8 * n_f64 > len(d):
            raise RecordingError(f"{topic}: truncated or malformed message {i} ({len(d)} bytes)")
        stamps[i] = sec * _NS + nsec
        frames.append(bytes(d[16:16 + slen - 1]).decode("utf-8", errors="replace"))
        vals[i] = struct.unpack_from(f"{order}{n_f64}d", d, off)
    return stamps, frames, vals


def encode_samples(stamps_ns, *, pose6, twist6=None, imu=None, probes=None, probe_xy=None, relative=None,
                   relative_xy=None, with_clock: bool = True) -> list[tuple[str, memoryview, int]]:
    """Serialise n samples of the schema's periodic topics (CDR, as ``Typestore.serialize_cdr``).

    Parameters
    ----------
    stamps_ns : array_like of int, shape (n,)
        Sample stamps, ns.
    pose6 : array (n, 6)
        CoG x, y, z (m), roll, pitch, yaw (rad); NaN angles mark the IMU orientation unknown.
    twist6 : array (n, 6), optional
        Velocities (m/s) and body rates (rad/s); None: no /vessel/twist.
    imu : dict of str to (f (n, 3), w (n, 3)), optional
        Specific force (m/s^2, gravity included) and body rates per point; NaN = not measured.
    probes : dict of str to array (n,), optional
        Wave elevations (m); ``probe_xy`` gives each probe's (x, y) (m).
    relative : dict of str to array (n,), optional
        Relative wave elevation at watch points (m); ``relative_xy`` gives each point's rest (x, y) (m).
    with_clock : bool
        Also /clock.

    Returns
    -------
    list of (topic, buffer, message size): message i of a topic is ``buffer[i*size:(i+1)*size]``.
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    n = len(stamps)
    sec, nsec = stamps // _NS, stamps % _NS
    pose6 = np.asarray(pose6, dtype=float)
    rpy = pose6[:, 3:]
    quat = quaternion_from_rpy(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    streams = []
    if with_clock:
        streams.append((T.CLOCK, *pack_clock(sec, nsec)))
    streams.append((T.POSE, *_pack_stamped(WORLD, sec, nsec, np.hstack([pose6[:, :3], quat]))))
    if twist6 is not None:
        streams.append((T.TWIST, *_pack_stamped(WORLD, sec, nsec, np.asarray(twist6, dtype=float))))
    if imu:
        o_unknown = ~np.all(np.isfinite(rpy), axis=1)
        o_cov = np.zeros((n, 9))
        o_cov[o_unknown, 0] = -1.0
        for p, fw in imu.items():
            try:
                f, w = fw
            except (TypeError, ValueError):
                raise RecordingError(f"imu[{p!r}] must be (specific_force (n, 3), body_rates (n, 3))") from None
            f = np.asarray(f, dtype=float)
            w = np.asarray(w, dtype=float)
            if f.shape != (n, 3) or w.shape != (n, 3):
                raise RecordingError(f"imu[{p!r}]: specific force and body rates must have shape {(n, 3)}, "
                                     f"got {f.shape} and {w.shape}")
            w_cov = np.zeros((n, 9))
            w_cov[np.all(np.isnan(w), axis=1), 0] = -1.0
            f_cov = np.zeros((n, 9))
            f_cov[np.all(np.isnan(f), axis=1), 0] = -1.0
            vals = np.hstack([quat, o_cov, w, w_cov, f, f_cov])
            streams.append((T.point_imu(p), *_pack_stamped(p, sec, nsec, vals)))
    # wave probes and watch points: the same PointStamped layout (x, y position, z the elevation)
    for what, series, positions, topic in (("probes", probes, probe_xy, T.wave_probe),
                                           ("relative", relative, relative_xy, T.relative_elevation)):
        for p, z in (series or {}).items():
            xy = positions[p]
            z = np.asarray(z, dtype=float)
            if z.shape != (n,):
                raise RecordingError(f"{what}[{p!r}] must have shape {(n,)}, got {z.shape}")
            vals = np.column_stack([np.full(n, xy[0]), np.full(n, xy[1]), z])
            streams.append((topic(p), *_pack_stamped(WORLD, sec, nsec, vals)))
    return streams


def trial_json(trial: dict) -> str:
    """The /trial JSON text of a trial dict (checked: kind, heading_convention)."""
    try:
        return json.dumps(_check_trial(trial), default=_json_default, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"trial cannot be written as JSON: {exc}") from None


def string_message(text: str) -> bytes:
    """CDR bytes of a std_msgs/msg/String."""
    return _pack_string(text)


def _cdr_strings(out: bytearray, pos: int, texts) -> int:
    """Append CDR strings (each 4-aligned: length incl. NUL, bytes, NUL) at body offset pos; the new pos."""
    pack = struct.pack
    for text in texts:
        b = text.encode()
        pad = -pos % 4
        out += b"\x00" * pad + pack("<I", len(b) + 1) + b + b"\x00"
        pos += pad + 5 + len(b)
    return pos


class KeyValues:
    """A fixed tail of a DiagnosticStatus's values, serialised once (:func:`diagnostic_array_message`):
    a monitor's statuses repeat their unit, statistic, channel and source at every evaluation."""

    __slots__ = ("n", "data")

    def __init__(self, pairs):
        pairs = [(str(k), str(v)) for k, v in pairs]
        out = bytearray()
        _cdr_strings(out, 0, [x for kv in pairs for x in kv])
        self.n, self.data = len(pairs), bytes(out)


def diagnostic_array_message(stamp_ns: int, statuses, frame_id: str = "") -> bytes:
    """CDR bytes of a diagnostic_msgs/msg/DiagnosticArray, byte for byte rosbags' serialisation, several
    times faster than building rclpy objects and serialising them (a monitor's 140-status array: about
    1 against 10 ms, less with :class:`KeyValues` tails).

    Parameters
    ----------
    stamp_ns : int
        Header stamp, ns (>= 0).
    statuses : iterable of (level, name, message, hardware_id, values[, tail])
        ``level`` an int 0-3 (OK, WARN, ERROR, STALE), ``values`` a sequence of (key, value) strings and
        ``tail`` a :class:`KeyValues` appended after them.
    frame_id : str
        Header frame id.
    """
    out = bytearray(_CDR_LE)
    pack = struct.pack
    sec, nsec = divmod(int(stamp_ns), _NS)
    out += pack("<iI", sec, nsec)
    pos = _cdr_strings(out, 8, (frame_id,))  # pos: offset from the end of the encapsulation header
    statuses = list(statuses)
    pad = -pos % 4
    out += b"\x00" * pad + pack("<I", len(statuses))
    pos += pad + 4
    for st in statuses:
        level, name, message, hardware_id, values = st[:5]
        tail = st[5] if len(st) > 5 else None
        out.append(int(level) & 0xFF)
        pos = _cdr_strings(out, pos + 1, (name, message, hardware_id))
        pad = -pos % 4
        out += b"\x00" * pad + pack("<I", len(values) + (tail.n if tail is not None else 0))
        pos += pad + 4
        pos = _cdr_strings(out, pos, [x for kv in values for x in kv])
        if tail is not None and tail.n:
            pad = -pos % 4  # the tail was serialised from an aligned offset: its padding holds here too
            out += b"\x00" * pad + tail.data
            pos += pad + len(tail.data)
    return bytes(out)


def decode_stamped(data, n_f64: int):
    """(stamp ns, frame id, n_f64 float64 values) of one serialised stamped fixed-layout message
    (PoseStamped 7, TwistStamped 6, Imu 37, PointStamped 3 values after the header); ValueError if
    it is not one. A few microseconds: what a node calls per message instead of rclpy's deserialiser."""
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f"not a plain CDR message ({len(data)} bytes)")
    order = "<" if data[1] == 1 else ">"
    sec, nsec, slen = struct.unpack_from(order + "iII", data, 4)
    off = _f64_offset(max(slen - 1, 0))
    if slen < 1 or off + 8 * n_f64 > len(data):
        raise ValueError(f"truncated or malformed message ({len(data)} bytes, frame length {slen})")
    frame = bytes(data[16:16 + slen - 1]).decode("utf-8", errors="replace")
    return sec * _NS + nsec, frame, struct.unpack_from(f"{order}{n_f64}d", data, off)


# --------------------------------------------------------------------------------------------
# writer


def qos_latched() -> list:
    """Reliable, transient-local, depth 1: late subscribers of ``ros2 bag play`` still get it."""
    zero = QosTime(0, 0)  # RMW_DURATION_UNSPECIFIED: the rmw default (infinite)
    return [Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, zero, zero,
                QosLiveliness.AUTOMATIC, zero, False)]


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def _check_name(kind: str, name) -> str:
    if not isinstance(name, str) or not _NAME.match(name) or "__" in name:
        raise RecordingError(f"{kind} name {name!r} cannot be a ROS topic token: use letters, digits and single "
                             "underscores, not starting with a digit")
    return name


def _check_trial(trial) -> dict:
    if not isinstance(trial, dict):
        raise RecordingError(f"trial must be a dict (the /trial JSON), got {type(trial).__name__}")
    kind = trial.get("kind")
    if kind not in TRIAL_KINDS:
        raise RecordingError(f"trial kind {kind!r} is not one of {', '.join(TRIAL_KINDS)}")
    hc = trial.get("heading_convention", "going_towards")
    if hc not in HEADING_CONVENTIONS:
        raise RecordingError(f"trial heading_convention {hc!r} is not one of {', '.join(HEADING_CONVENTIONS)}")
    return trial


def _remove_recording(path: Path) -> None:
    """Delete an existing recording for ``overwrite=True``; refuse anything that is not one."""
    if path.is_symlink() or path.is_file():
        path.unlink()
        return
    entries = list(path.iterdir())
    foreign = [e.name for e in entries
               if not (e.is_file() and (e.name == "metadata.yaml" or e.suffix in (".mcap", ".db3", ".zstd")))]
    if foreign:
        raise RecordingError(f"{path} exists and is not a recording (it holds {', '.join(sorted(foreign)[:3])}); "
                             "refusing to delete it with overwrite=True: choose another --out")
    shutil.rmtree(path)


class RecordingWriter:
    """Stream a simulation into a ``recording/1`` rosbag2 directory (``<path>/metadata.yaml``, ``<path>/<name>.mcap``).

    Memory stays flat with duration: each :meth:`write_chunk` serialises its arrays at once and
    hands the messages to the MCAP writer, which flushes a chunk every MiB.

    Parameters
    ----------
    path : str or Path
        Recording directory to create (a rosbag2 bag is a directory; no ``.mcap`` suffix).
    vessel_yaml : str
        Text of the vessel file, published on /vessel/description.
    trial : dict
        Trial description published as JSON on /trial; ``kind`` must be one of :data:`TRIAL_KINDS`,
        ``heading_convention`` (if given) one of :data:`HEADING_CONVENTIONS`. Any other keys are kept.
    points : list of str
        Names of the IMU points (topics /vessel/points/<name>/imu, frame <name>).
    probes : dict of str to (float, float)
        Wave probes: name -> (x, y) position relative to the mean CoG in the world frame (m).
    watch_points : dict of str to (float, float), optional
        Watch points of the relative wave elevation (topics /vessel/watch/<name>/relative_elevation):
        name -> rest (x, y) relative to the mean CoG in the world frame (m), as
        :func:`vtwin.dynamics.live.watch_point_xy`; default none.
    start_time_ns : int, optional
        Stamp of t = 0 (ns since the epoch); 0 keeps simulation time from 0 s.
    with_twist, with_clock : bool, optional
        Write /vessel/twist (then every chunk needs ``twist6``) and /clock.
    overwrite : bool, optional
        Replace an existing recording at ``path``.
    compress : bool, optional
        zstd-compress the MCAP chunks (about 3-30 times smaller, slower to write; ``ros2 bag``
        and ``mcap`` readers decompress transparently).

    Raises
    ------
    vtwin.base.errors.RecordingError
        The path exists (and ``overwrite`` is False), or an argument breaks the schema.
    """

    def __init__(self, path, *, vessel_yaml: str, trial: dict, points: list[str], probes: dict,
                 watch_points: dict | None = None, start_time_ns: int = 0, with_twist: bool = True,
                 with_clock: bool = True, overwrite: bool = False,
                 compress: bool = False):
        path = Path(path)
        if path.suffix == ".mcap":
            raise RecordingError(f"{path}: a recording is a rosbag2 directory; give a directory name without .mcap "
                                 f"(e.g. {path.with_suffix('')}), the .mcap file goes inside it")
        if not isinstance(vessel_yaml, str) or not vessel_yaml.strip():
            raise RecordingError("vessel_yaml must be the (non-empty) text of the vessel file")
        self.trial = _check_trial(trial)
        self.points = [_check_name("point", p) for p in points]
        if len(set(self.points)) != len(self.points):
            raise RecordingError(f"duplicate point names in {self.points}")
        self.probes = {}
        for name, xy in dict(probes).items():
            xy = np.asarray(xy, dtype=float)
            if xy.shape != (2,) or not np.all(np.isfinite(xy)):
                raise RecordingError(f"probe {name!r}: position must be two finite numbers (x, y) in m, got {xy!r}")
            self.probes[_check_name("probe", name)] = xy
        self.watch_points = {}
        for name, xy in dict(watch_points or {}).items():
            xy = np.asarray(xy, dtype=float)
            if xy.shape != (2,) or not np.all(np.isfinite(xy)):
                raise RecordingError(f"watch point {name!r}: position must be two finite numbers (x, y) in m, "
                                     f"got {xy!r}")
            self.watch_points[_check_name("watch point", name)] = xy
        if int(start_time_ns) != start_time_ns or start_time_ns < 0:
            raise RecordingError(f"start_time_ns must be a non-negative integer (ns since the epoch), "
                                 f"got {start_time_ns!r}")
        self.start_time_ns = int(start_time_ns)
        self.with_twist = bool(with_twist)
        self.with_clock = bool(with_clock)
        try:
            trial_json = json.dumps(self.trial, default=_json_default, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise RecordingError(f"trial cannot be written as JSON: {exc}") from None

        if path.exists() or path.is_symlink():
            if not overwrite:
                raise RecordingError(f"{path} exists already: pass overwrite=True (CLI --overwrite) or choose "
                                     "another --out")
            _remove_recording(path)
        self.path = path
        self.n_samples = 0
        self._last_ns = -1
        self._bag = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._bag.set_custom_data("schema", SCHEMA)
        self._bag.set_custom_data("start_time_ns", str(self.start_time_ns))
        self._bag.set_custom_data("complete", "false")
        if compress:
            self._bag.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._bag.open()
        ts = typestore()
        add = self._bag.add_connection
        latched = qos_latched()
        c_desc = add(T.DESCRIPTION, STRING, typestore=ts, offered_qos_profiles=latched)
        c_trial = add(T.TRIAL, STRING, typestore=ts, offered_qos_profiles=latched)
        self._c_clock = add(T.CLOCK, CLOCK, typestore=ts) if self.with_clock else None
        self._c_pose = add(T.POSE, POSE_STAMPED, typestore=ts)
        self._c_twist = add(T.TWIST, TWIST_STAMPED, typestore=ts) if self.with_twist else None
        self._c_imu = {p: add(T.point_imu(p), IMU, typestore=ts) for p in self.points}
        self._c_probe = {p: add(T.wave_probe(p), POINT_STAMPED, typestore=ts) for p in self.probes}
        self._c_watch = {p: add(T.relative_elevation(p), POINT_STAMPED, typestore=ts) for p in self.watch_points}
        self._bag.write(c_desc, self.start_time_ns, _pack_string(vessel_yaml))
        self._bag.write(c_trial, self.start_time_ns, _pack_string(trial_json))
        self._closed = False

    # ---------------------------------------------------------------------------------------
    def _array(self, name, a, shape):
        a = np.asarray(a, dtype=float)
        if a.shape != shape:
            raise RecordingError(f"write_chunk: {name} must have shape {shape}, got {a.shape}")
        return a

    def write_chunk(self, t_s, *, pose6, twist6=None, imu=None, probes=None, relative=None) -> None:
        """Append n samples.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Sample times (s from ``start_time_ns``), strictly increasing across all chunks.
        pose6 : array_like, shape (n, 6)
            CoG displacement x, y, z (m) and roll, pitch, yaw (rad); NaN angles mark the IMU
            orientation of that sample unknown (covariance[0] = -1).
        twist6 : array_like, shape (n, 6), optional
            xdot, ydot, zdot (m/s, world) and body rates p, q, r (rad/s); required if ``with_twist``,
            ignored otherwise.
        imu : dict of str to (array (n, 3), array (n, 3)), optional
            For every declared point: specific force in body axes (m/s^2, gravity included) and body
            rates (rad/s); NaN for axes not measured (all three NaN: covariance[0] = -1).
        probes : dict of str to array (n,), optional
            For every declared probe: wave elevation (m).
        relative : dict of str to array (n,), optional
            For every declared watch point: relative wave elevation (m).

        Raises
        ------
        vtwin.base.errors.RecordingError
            Wrong shapes, undeclared or missing points/probes/watch points, non-increasing or negative
            times.
        """
        if self._closed:
            raise RecordingError(f"{self.path}: write_chunk after close()")
        t = np.asarray(t_s, dtype=float)
        if t.ndim != 1:
            raise RecordingError(f"write_chunk: t_s must be 1-D, got shape {t.shape}")
        n = len(t)
        if n == 0:
            return
        if not np.all(np.isfinite(t)):
            raise RecordingError("write_chunk: t_s holds NaN or inf")
        pose6 = self._array("pose6", pose6, (n, 6))
        if self.with_twist:
            if twist6 is None:
                raise RecordingError("write_chunk: twist6 is required (the writer was made with with_twist=True)")
            twist6 = self._array("twist6", twist6, (n, 6))
        imu = dict(imu or {})
        if set(imu) != set(self.points):
            raise RecordingError(f"write_chunk: imu must hold exactly the declared points {sorted(self.points)}, "
                                 f"got {sorted(imu)}")
        probes = dict(probes or {})
        if set(probes) != set(self.probes):
            raise RecordingError(f"write_chunk: probes must hold exactly the declared probes {sorted(self.probes)}, "
                                 f"got {sorted(probes)}")
        relative = dict(relative or {})
        if set(relative) != set(self.watch_points):
            raise RecordingError(f"write_chunk: relative must hold exactly the declared watch points "
                                 f"{sorted(self.watch_points)}, got {sorted(relative)}")

        stamps = self.start_time_ns + np.rint(t * 1e9).astype(np.int64)
        if np.any(np.diff(stamps) <= 0) or stamps[0] <= self._last_ns:
            raise RecordingError("write_chunk: sample times must increase strictly (by at least 1 ns) within and "
                                 "across chunks")
        if stamps[0] < 0:
            raise RecordingError(f"write_chunk: stamp {stamps[0]} ns is before the epoch (negative t_s with "
                                 "start_time_ns = 0?)")
        if stamps[-1] // _NS >= 2**31:
            raise RecordingError("write_chunk: stamps beyond 2038 do not fit builtin_interfaces/Time (int32 sec)")
        topic_streams = encode_samples(stamps, pose6=pose6, twist6=twist6 if self.with_twist else None,
                                       imu={p: imu[p] for p in self.points}, probes=probes,
                                       probe_xy=self.probes, relative=relative, relative_xy=self.watch_points,
                                       with_clock=self.with_clock)
        conn = {T.CLOCK: self._c_clock, T.POSE: self._c_pose, T.TWIST: self._c_twist,
                **{T.point_imu(p): c for p, c in self._c_imu.items()},
                **{T.wave_probe(p): c for p, c in self._c_probe.items()},
                **{T.relative_elevation(p): c for p, c in self._c_watch.items()}}
        streams = [(conn[topic], buf, size) for topic, buf, size in topic_streams]
        write = self._bag.write
        sliced = [(c, [buf[j:j + size] for j in range(0, n * size, size)]) for c, buf, size in streams]
        for i, ts in enumerate(stamps.tolist()):
            for c, msgs in sliced:
                write(c, ts, msgs[i])
        self._last_ns = int(stamps[-1])
        self.n_samples += n

    def close(self, *, complete: bool = True) -> None:
        """Finish the MCAP file and write metadata.yaml (idempotent).

        ``complete=False`` (used when an exception leaves the ``with`` block) marks the recording
        as interrupted in its metadata; what was written stays readable.
        """
        if self._closed:
            return
        self._closed = True
        self._bag.set_custom_data("complete", "true" if complete else "false")
        self._bag.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(complete=exc_type is None)
        return False


# --------------------------------------------------------------------------------------------
# reader


@dataclass
class Recording:
    """A ``recording/1`` recording read back into arrays.

    Attributes
    ----------
    vessel_yaml : str or None
        /vessel/description text (None if the recording has none).
    trial : dict
        /trial JSON.
    heading_convention : str
        ``trial['heading_convention']`` or the default ``'going_towards'``; headings are NOT converted.
    pose : (t_s (n,), pose6 (n, 6)) or None
        x, y, z (m), roll, pitch, yaw (rad; roll and yaw unwrapped along time).
    twist : (t_s (n,), twist6 (n, 6)) or None
        xdot, ydot, zdot (m/s), p, q, r (rad/s).
    imu : dict of str to (t_s (n,), f (n, 3), w (n, 3))
        Specific force (m/s^2) and body rates (rad/s) per point; NaN where not measured or where
        the message marks the estimate unknown (covariance[0] = -1).
    imu_rpy : dict of str to array (n, 3)
        Orientation reported by each IMU (rad); NaN where orientation_covariance[0] = -1.
    probes : dict of str to (t_s (n,), xy (2,), eta (n,))
        Probe position relative to the mean CoG (m, first message) and elevation (m).
    relative : dict of str to (t_s (n,), rel (n,))
        Relative wave elevation at each watch point (m), from /vessel/watch/<name>/relative_elevation;
        empty for a recording without these topics.
    relative_xy : dict of str to array (2,)
        Rest position of each watch point relative to the mean CoG (m, first message).
    start_time_ns : int
        Stamp of t = 0: the writer's ``start_time_ns``; else 0 for simulation-time stamps (before
        2000), else the earliest stamp. ``t_s = (stamp - start_time_ns) * 1e-9``.
    metadata : dict
        :func:`recording_info` of the recording.
    defects : dict of str to dict of str to int
        Per topic: ``nan_values``, ``nan_messages``, ``non_monotonic_stamps`` (steps back in time),
        ``repeated_stamps``, ``unexpected_frame_id``, ``position_varies`` (probes, watch points); only
        non-zero entries.
    """

    vessel_yaml: str | None
    trial: dict
    heading_convention: str
    pose: tuple | None
    twist: tuple | None
    imu: dict = field(default_factory=dict)
    imu_rpy: dict = field(default_factory=dict)
    probes: dict = field(default_factory=dict)
    start_time_ns: int = 0
    metadata: dict = field(default_factory=dict)
    defects: dict = field(default_factory=dict)
    relative: dict = field(default_factory=dict)
    relative_xy: dict = field(default_factory=dict)


def _open_reader(path) -> tuple[Path, Reader]:
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such recording (expected a rosbag2 directory or an .mcap file)")
    if path.is_dir():
        if not (path / "metadata.yaml").exists():
            mcaps = sorted(path.glob("*.mcap"))
            if len(mcaps) != 1:
                raise RecordingError(f"{path}: not a recording (a rosbag2 directory has metadata.yaml; "
                                     f"found {len(mcaps)} .mcap files and no metadata)")
            warnings.warn(f"{path}: metadata.yaml is missing; reading {mcaps[0].name} alone", RecordingWarning,
                          stacklevel=3)
            path = mcaps[0]
    elif path.suffix != ".mcap":
        raise RecordingError(f"{path}: not a recording (expected a rosbag2 directory or an .mcap file)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises ReaderError, KeyError, OSError ... for broken bags
        hint = path if path.is_dir() else path.parent
        raise RecordingError(f"{path}: not a readable recording: {exc}; if a crash cut it off, `vtwin bag repair "
                             f"{hint}` writes a readable copy") from None
    return path, reader


def open_reader(path) -> tuple[Path, Reader]:
    """(resolved path, opened ``rosbags.rosbag2.Reader``) of a rosbag2 directory or .mcap file.

    Raises :class:`vtwin.base.errors.RecordingError` with what is wrong if it is not a readable recording.
    """
    return _open_reader(path)


def _custom_data(path: Path, reader: Reader) -> dict:
    """custom_data of metadata.yaml, or of the ``rosbag2`` metadata record of a bare .mcap file."""
    custom = reader.storage.metadata.custom
    if custom is not None or path.is_dir():
        return dict(custom or {})
    try:
        import yaml
        from mcap.reader import make_reader

        with path.open("rb") as f:
            for rec in make_reader(f).iter_metadata():
                if rec.name == "rosbag2":
                    info = yaml.safe_load(rec.metadata.get("serialized_metadata", "")) or {}
                    return dict(info.get("custom_data") or {})
    except Exception:  # a foreign .mcap without (or with unusual) rosbag2 metadata: no custom data
        return {}
    return {}


def _info(path: Path, reader: Reader) -> dict:
    tops = {}
    for c in reader.connections:
        d = tops.setdefault(c.topic, {"type": c.msgtype, "count": 0})
        d["count"] += c.msgcount
        if d["type"] != c.msgtype:
            d["type"] = f"{d['type']}|{c.msgtype}"
    n = reader.message_count
    start = reader.start_time if n else None
    end = reader.end_time - 1 if n else None  # rosbags reports end as last + 1 ns
    storage = "sqlite3" if path.is_dir() and any(path.glob("*.db3")) else "mcap"
    return {"path": str(path), "storage": storage,
            "ros_distro": reader.ros_distro, "message_count": n, "start_time_ns": start, "end_time_ns": end,
            "duration_s": (end - start) / _NS if n else 0.0,
            "topics": dict(sorted(tops.items())), "custom_data": _custom_data(path, reader)}


def recording_info(path) -> dict:
    """Summary of a recording, like ``ros2 bag info``.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory or bare ``.mcap`` file.

    Returns
    -------
    dict
        ``path``, ``storage``, ``ros_distro``, ``message_count``, ``start_time_ns``, ``end_time_ns``
        (receive/log times), ``duration_s``, ``topics`` (name -> {type, count}), ``custom_data``.

    Raises
    ------
    vtwin.base.errors.RecordingError
        The path is not a readable recording.
    """
    path, reader = _open_reader(path)
    try:
        return _info(path, reader)
    finally:
        reader.close()


def _expected_type(topic: str) -> str | None:
    """The message type the schema (:data:`vtwin_recording.topics.SCHEMA`) gives a recorded topic; None outside it."""
    c = T.classify(topic)
    return c[0].msg_type if c is not None and c[0].recorded else None


class _Stream:
    """Raw messages of one topic, decoded in batches of :data:`_BATCH`."""

    def __init__(self, topic, msgtype):
        self.topic, self.n_f64 = topic, _N_F64[msgtype]
        self.raw, self.stamps, self.frames, self.vals = [], [], {}, []

    def add(self, data):
        self.raw.append(data)
        if len(self.raw) >= _BATCH:
            self.flush()

    def add_all(self, datas):
        """Every message of the topic at once (a list, or an ``(n, size)`` uint8 matrix)."""
        self.flush()
        self.raw = datas
        self.flush()

    def flush(self):
        if len(self.raw):
            s, fr, v = _decode_stamped(self.raw, self.n_f64, self.topic)
            self.raw = []
            self.stamps.append(s)
            self.vals.append(v)
            for f in set(fr):
                self.frames[f] = self.frames.get(f, 0) + fr.count(f)

    def result(self):
        self.flush()
        if not self.stamps:
            return np.zeros(0, np.int64), np.zeros((0, self.n_f64))
        return np.concatenate(self.stamps), np.concatenate(self.vals)


def read_recording(path, *, topics=None) -> Recording:
    """Read a ``recording/1`` recording.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory (metadata.yaml + .mcap) or a bare ``.mcap`` file.
    topics : iterable of str, optional
        Time-series topics to decode (default: all of the schema); /vessel/description and /trial
        are always read. Topics outside the schema are listed in ``metadata`` but not decoded.

    Returns
    -------
    Recording
        Samples in recorded order. Defects do not drop data: non-monotonic stamps, NaNs and odd
        frame ids are counted in ``defects`` and reported with a :class:`RecordingWarning`.

    Raises
    ------
    vtwin.base.errors.RecordingError
        Not a recording; /trial missing or not JSON; neither /vessel/pose nor an IMU topic;
        a schema topic with the wrong message type; a requested topic that is not recorded;
        malformed messages.
    """
    path, reader = _open_reader(path)
    try:
        info = _info(path, reader)
        present = info["topics"]
        for topic, d in present.items():
            want = _expected_type(topic)
            if want is not None and d["type"] != want:
                raise RecordingError(f"{path}: topic {topic} has type {d['type']}, the recording/1 schema needs "
                                     f"{want}")
        if T.TRIAL not in present or present[T.TRIAL]["count"] == 0:
            raise RecordingError(f"{path}: not a recording/1 recording: /trial is missing (topics: "
                                 f"{', '.join(present) or 'none'})")
        if T.POSE not in present and not any(T.BY_KEY["imu"].match(t) is not None for t in present):
            raise RecordingError(f"{path}: neither /vessel/pose nor any /vessel/points/<name>/imu topic: nothing to "
                                 "analyse")
        series = [t for t in present if _expected_type(t) in _N_F64]
        if topics is not None:
            topics = [topics] if isinstance(topics, str) else list(topics)
            missing = [t for t in topics if t not in present]
            if missing:
                raise RecordingError(f"{path}: topics not recorded: {', '.join(missing)} (recorded: "
                                     f"{', '.join(present)})")
            series = [t for t in series if t in topics]
        wanted = set(series) | {T.DESCRIPTION, T.TRIAL}
        conns = [c for c in reader.connections if c.topic in wanted]
        streams = {t: _Stream(t, present[t]["type"]) for t in series}
        strings = {T.DESCRIPTION: None, T.TRIAL: None}
        extra_strings = {T.DESCRIPTION: 0, T.TRIAL: 0}
        try:
            fast = messages_by_topic(reader, sorted(wanted))
            if fast is not None:  # the same messages in the same order, gathered per topic at once
                for topic, datas in fast.items():
                    if topic in streams:
                        streams[topic].add_all(datas)
                    elif len(datas):
                        first = datas[0].tobytes() if isinstance(datas, np.ndarray) else datas[0]
                        strings[topic] = unpack_string(first, topic)
                        extra_strings[topic] += len(datas) - 1
            else:
                for conn, _, data in reader.messages(connections=conns):
                    s = streams.get(conn.topic)
                    if s is not None:
                        s.add(data)
                    elif strings[conn.topic] is None:
                        strings[conn.topic] = unpack_string(data, conn.topic)
                    else:
                        extra_strings[conn.topic] += 1
            decoded = {t: s.result() for t, s in streams.items()}
        except RecordingError:
            raise
        except Exception as exc:  # truncated chunks, checksum errors ...
            raise RecordingError(f"{path}: cannot read messages: {exc}") from None
    finally:
        reader.close()

    custom = info["custom_data"]
    notes = []
    if custom.get("complete") == "false":
        notes.append("the recording was interrupted (custom_data complete: false); it ends early")
    if strings[T.TRIAL] is None:
        raise RecordingError(f"{path}: /trial has no readable message (its chunk is damaged or empty); "
                             "the recording cannot be interpreted without it")
    try:
        trial = json.loads(strings[T.TRIAL])
    except ValueError as exc:
        raise RecordingError(f"{path}: /trial is not JSON ({exc}); it must be a JSON object") from None
    if not isinstance(trial, dict):
        raise RecordingError(f"{path}: /trial must be a JSON object, got {type(trial).__name__}")
    hc = trial.get("heading_convention", "going_towards")
    if hc not in HEADING_CONVENTIONS:
        raise RecordingError(f"{path}: /trial heading_convention {hc!r} is not one of "
                             f"{', '.join(HEADING_CONVENTIONS)}")
    if trial.get("kind") not in TRIAL_KINDS:
        notes.append(f"/trial kind {trial.get('kind')!r} is not one of {', '.join(TRIAL_KINDS)}")
    for t, k in extra_strings.items():
        if k:
            notes.append(f"{t} has {k + 1} messages; the first is used")

    if "start_time_ns" in custom:
        t0 = int(custom["start_time_ns"])
    else:
        firsts = [int(s[0].min()) for s, _ in decoded.values() if len(s)]
        t0 = 0 if not firsts or min(firsts) < _EPOCH_2000_NS else min(firsts)

    defects: dict = {}

    def note(topic, key, count):
        if count:
            defects.setdefault(topic, {})[key] = int(count)

    def times(topic, stamps, frames_ok):
        d = np.diff(stamps)
        note(topic, "non_monotonic_stamps", np.count_nonzero(d < 0))
        note(topic, "repeated_stamps", np.count_nonzero(d == 0))
        s = streams[topic]
        note(topic, "unexpected_frame_id", sum(k for f, k in s.frames.items() if f != frames_ok))
        return (stamps - t0) * 1e-9

    def nans(topic, arr):
        bad = np.isnan(arr)
        note(topic, "nan_values", bad.sum())
        note(topic, "nan_messages", (bad if bad.ndim == 1 else bad.any(axis=1)).sum())

    rec = Recording(vessel_yaml=strings[T.DESCRIPTION], trial=trial, heading_convention=hc, pose=None, twist=None,
                    start_time_ns=t0, metadata=info, defects=defects)
    for topic, (stamps, v) in decoded.items():
        kind, name = T.classify(topic) or (None, "")
        key = kind.key if kind is not None else None
        if key == "pose":
            rpy = rpy_from_quaternion(v[:, 3:7])
            pose6 = np.column_stack([v[:, :3], _unwrap_finite(rpy[:, 0]), rpy[:, 1], _unwrap_finite(rpy[:, 2])])
            nans(topic, v[:, :7])
            rec.pose = (times(topic, stamps, WORLD), pose6)
        elif key == "twist":
            nans(topic, v)
            rec.twist = (times(topic, stamps, WORLD), v.copy())
        elif key == "imu":
            q, o_cov, w, w_cov, f, f_cov = v[:, 0:4], v[:, 4], v[:, 13:16], v[:, 16], v[:, 25:28], v[:, 29]
            nans(topic, np.hstack([f, w]))
            w, f = w.copy(), f.copy()
            w[w_cov == -1.0] = np.nan
            f[f_cov == -1.0] = np.nan
            rpy = rpy_from_quaternion(q)
            rpy[o_cov == -1.0] = np.nan
            rec.imu[name] = (times(topic, stamps, name), f, w)
            rec.imu_rpy[name] = rpy
        elif key in ("probe", "relative"):
            # probes and watch points share the PointStamped layout: x, y position (constant), z elevation
            xy = v[0, :2].copy() if len(v) else np.full(2, np.nan)
            note(topic, "position_varies", np.count_nonzero(np.any(v[:, :2] != xy, axis=1)))
            nans(topic, v[:, 2])
            t_s = times(topic, stamps, WORLD)
            if key == "probe":
                rec.probes[name] = (t_s, xy, v[:, 2].copy())
            else:
                rec.relative[name] = (t_s, v[:, 2].copy())
                rec.relative_xy[name] = xy
    loud = {t: {k: n for k, n in d.items() if not k.startswith("nan_")} for t, d in sorted(defects.items())}
    loud = {t: d for t, d in loud.items() if d}
    if loud:  # NaN counts stay in `defects` only: unmeasured IMU axes are NaN by design
        notes.append("defects (samples kept, none dropped): " + "; ".join(
            f"{t}: " + ", ".join(f"{k} {n}" for k, n in d.items()) for t, d in loud.items()))
    if notes:
        warnings.warn(f"{path}: " + " | ".join(notes), RecordingWarning, stacklevel=2)
    return rec
