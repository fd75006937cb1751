"""Crash-safe rosbag2 (MCAP storage) writer for already-serialised CDR messages, and repair of damaged bags.

A bag is a directory ``<dir>/`` holding ``metadata.yaml`` (rosbag2 version 9, as ROS 2 Jazzy writes it)
and one MCAP file per split, ``<dir>/<dir>_<i>.mcap`` (profile ``ros2``, schemas in rosbag2's ``ros2msg``
format, channel metadata ``offered_qos_profiles`` and ``topic_type_hash``, messages in chunks).
``rosbags.rosbag2.Reader``, ``mcap`` / ``mcap_ros2`` readers, ``ros2 bag`` and Foxglove open it.

Crash safety (what a SIGKILL loses)
-----------------------------------
Messages are gathered in memory into a chunk (``chunk_size_bytes`` uncompressed). A full chunk is written
with its message index records *and a provisional end of file* (DataEnd + a Footer without summary + the
closing magic) in one ``pwritev`` at the end of the data written so far, then ``os.fsync``. The next chunk
overwrites that provisional end. Between chunks every file on disk is therefore a complete, unindexed MCAP
file that ``rosbags`` and ``mcap`` read by scanning; ``metadata.yaml`` is rewritten atomically (temporary
file, ``fsync``, ``os.replace``) at most every ``metadata_every_s``, and always when a chunk brings a new
topic, at every split and at close; its counts and durations describe what is on disk, never more.
:meth:`BagWriter.close` replaces the provisional end by the summary (chunk indexes, statistics) and footer.

A kill therefore loses the messages of the chunk not yet on disk: the one being filled, or being compressed
when the kill came (at most ``chunk_size_bytes`` of records; call :meth:`BagWriter.flush` on a timer to
bound it in time). metadata.yaml may then lag the files by up to ``metadata_every_s`` (readers still see
every message on disk; counts shown by ``rosbags`` come from metadata.yaml). A new split is created as
``<name>.mcap.part`` and renamed once its header and channels are on disk, so a ``.mcap`` file never lacks
them; a kill between two splits can leave the new split empty and not yet listed in metadata.yaml.
If the kill lands *inside* the write of a chunk (a window of one system call), the file ends in a partial
chunk: ``rosbags`` ("File end magic is invalid") and ``mcap`` (no footer) then refuse it, and :func:`repair`
is needed. :func:`repair` (CLI ``vtwin bag repair DIR``) never changes the bag: it writes a repaired copy
beside it that keeps every complete chunk (CRC-checked), the complete messages at the start of a partial
chunk and what follows damaged bytes, with message indexes, summary, footer and a ``metadata.yaml``
generated from the files, and reads every message of the copy back before it reports success. An unindexed file whose log times go backwards is readable by ``mcap``
but not by ``rosbags`` ("Unindexed MCAP messages are not in timestamp order") until repaired.
:func:`check_bag` tells which case a directory is in; :func:`open_bag` checks, repairs on request, and opens.

A running writer holds an exclusive ``flock`` on the bag directory: a second writer, or :func:`repair`, on a
bag that is still being recorded is refused (the lock disappears with the process, also on SIGKILL).

Splitting: a new file starts at the first message after the file on disk has grown beyond
``max_file_size_bytes`` (so a split exceeds it by less than one chunk), or at the first message whose log
time is more than ``max_file_duration_s`` after the file's first message (the chunk in progress is written
to the old file first). Every split declares all schemas and channels, and starts with the last message of
every topic added with ``latched=True`` (``/vessel/description``, ``/trial``), re-stamped with the log time
of the message that opened the split (publish time kept), so that each split is self-contained.

This module is part of the format package (``vtwin_recording``); it needs no rclpy.
"""

from __future__ import annotations

import array
import fcntl
import json
import math
import mmap
import operator
import os
import re
import struct
import sys
import time
import warnings
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from vtwin.base.errors import RecordingError

from vtwin_recording.recording import RecordingWarning, qos_latched, typestore

__all__ = [
    "BagWriter", "BagStats", "FileCheck", "BagCheck", "FileRepair", "RepairReport",
    "check_bag", "repair", "open_bag", "message_definition", "type_hash", "default_qos",
]

ROS_DISTRO = "jazzy"
LIBRARY = "vessel_sim.bag/1"  # the writer named in every file's MCAP header: kept across the package split (issue 15)
COMPRESSIONS = ("zstd", "lz4", "none")
_MAGIC = b"\x89MCAP0\r\n"
_U64_MAX = 2**64 - 1
_T_MAX = 2**63  # rosbag2 stamps are int64 nanoseconds

(_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_MESSAGE_INDEX, _OP_CHUNK_INDEX,
 _OP_ATTACHMENT, _OP_ATTACHMENT_INDEX, _OP_STATISTICS, _OP_METADATA, _OP_METADATA_INDEX, _OP_SUMMARY_OFFSET,
 _OP_DATA_END) = range(1, 16)

_REC = struct.Struct("<BQ")            # opcode, record length
_MSG = struct.Struct("<BQHIQQ")        # message record header: opcode, length, channel, sequence, log, publish
_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, uncompressed crc
_MIDX_HEAD = struct.Struct("<BQHI")    # opcode, length, channel, byte length of the (time, offset) pairs
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_HQ = struct.Struct("<HQ")
_FOOTER_LEN = 1 + 8 + 20 + 8          # footer record + closing magic
_TAIL = (_REC.pack(_OP_DATA_END, 4) + _U32.pack(0) + _REC.pack(_OP_FOOTER, 20) + struct.pack("<QQI", 0, 0, 0)
         + _MAGIC)                    # provisional end of an unfinished file: DataEnd, Footer (no summary), magic
_TMP_METADATA = "metadata.yaml.tmp"
_REPAIR_SUFFIX = ".repair"
_PART_SUFFIX = ".part"  # a split being created: renamed to .mcap once its header and channels are on disk


# --------------------------------------------------------------------------------------------
# message definitions, type hashes, QoS


_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                         "int32", "uint32", "int64", "uint64", "string", "wstring"))
_MSGTYPE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$")
_TOPIC = re.compile(r"^(?:/[A-Za-z_][A-Za-z0-9_]*)+$")
_DEFS: dict[str, tuple[str, str]] = {}
_HASHES: dict[str, str] = {}


def _share_dirs() -> list[Path]:
    """``share`` directories searched for interface files: $AMENT_PREFIX_PATH, $VIRTUAL_ENV, sys.prefix."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [os.environ.get("VIRTUAL_ENV", ""), sys.prefix]
    out = []
    for p in prefixes:
        d = Path(p) / "share"
        if p and d not in out and d.is_dir():
            out.append(d)
    return out


def _interface_file(pkg: str, name: str, ext: str) -> Path | None:
    for share in _share_dirs():
        f = share / pkg / "msg" / f"{name}{ext}"
        if f.is_file():
            return f
    return None


def message_definition(msgtype: str) -> tuple[str, str]:
    """Complete message definition of a type, as rosbag2 stores it in a bag.

    The ``.msg`` file of the type from the ``share`` directory of its package ($AMENT_PREFIX_PATH,
    $VIRTUAL_ENV, ``sys.prefix``), followed by the definitions of all field types, each after a line of
    80 ``=`` and a line ``MSG: <type as written in the field>`` (rosbag2's ``ros2msg`` encoding and
    dependency order: depth first, each type once, sorted per level). When the package is not installed
    the definition generated by the ``rosbags`` Jazzy typestore is used (same format, comments stripped).

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``.

    Returns
    -------
    (str, str)
        Encoding (``"ros2msg"``) and text.

    Raises
    ------
    vtwin.base.errors.RecordingError
        The type is found neither in a share directory nor in the typestore.
    """
    hit = _DEFS.get(msgtype)
    if hit is not None:
        return hit
    m = _MSGTYPE.match(msgtype)
    if not m:
        raise RecordingError(f"message type {msgtype!r} is not of the form pkg/msg/Type")
    seen: set[str] = set()

    def load(ident: str, depth: int) -> str:
        if depth <= 0:
            raise RecordingError(f"message definition of {msgtype}: nesting deeper than 50 levels")
        mm = _MSGTYPE.match(ident)
        if not mm:
            raise RecordingError(f"message definition of {msgtype}: field type {ident!r} not understood")
        pkg, name = mm.group(1), mm.group(3)
        f = _interface_file(pkg, name, ".msg")
        if f is None:
            raise FileNotFoundError(ident)
        text = f.read_text()
        deps = set()
        for t in _FIELD_TYPE.findall(text):
            if t in _PRIMITIVES:
                continue
            deps.add(t if "/" in t else f"{pkg}/{t}")
        for dep in sorted(deps):
            if dep not in seen:
                seen.add(dep)
                text += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + load(dep, depth - 1)
        return text

    try:
        out = ("ros2msg", load(msgtype, 50))
    except FileNotFoundError:
        try:
            text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
        except Exception:  # rosbags raises TypesysError (unknown type) or KeyError
            raise RecordingError(f"no message definition for {msgtype}: it is neither in a share directory "
                                 f"({', '.join(map(str, _share_dirs())) or 'none found'}) nor in the rosbags "
                                 "Jazzy typestore; pass msgdef= (the .msg text with its dependencies)") from None
        out = ("ros2msg", text)
    _DEFS[msgtype] = out
    return out


def type_hash(msgtype: str) -> str:
    """RIHS01 type description hash (``RIHS01_<sha256>``) of a type; ``""`` when unknown.

    Read from the ``<Type>.json`` type description rosidl installs next to the ``.msg`` file, else
    computed by the ``rosbags`` typestore.
    """
    hit = _HASHES.get(msgtype)
    if hit is not None:
        return hit
    out = ""
    m = _MSGTYPE.match(msgtype)
    f = _interface_file(m.group(1), m.group(3), ".json") if m else None
    if f is not None:
        try:
            for h in json.loads(f.read_text()).get("type_hashes", []):
                if h.get("type_name") == msgtype:
                    out = str(h.get("hash_string", ""))
                    break
        except (OSError, ValueError, AttributeError):
            out = ""
    if not out:
        try:
            out = typestore().hash_rihs01(msgtype)
        except Exception:  # type unknown to the typestore: rosbag2 then stores an empty hash as well
            out = ""
    _HASHES[msgtype] = out
    return out


def default_qos(*, latched: bool = False) -> list[Qos]:
    """Offered QoS recorded for a topic when none is given.

    ``latched``: reliable, transient local, keep last 1 (so ``ros2 bag play`` re-publishes it latched);
    otherwise the rclpy publisher default: reliable, volatile, keep last 10. Durations are
    RMW_DURATION_UNSPECIFIED (0 s), i.e. the middleware default.
    """
    if latched:
        return qos_latched()
    zero = QosTime(0, 0)
    return [Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE, zero, zero,
                QosLiveliness.AUTOMATIC, zero, False)]


def _qos_list(topic: str, qos_profiles) -> list[Qos]:
    if isinstance(qos_profiles, (str, bytes, Mapping)) or not isinstance(qos_profiles, Sequence):
        raise RecordingError(f"add_topic {topic}: qos_profiles must be a list of rosbags Qos or of dicts in the "
                             f"rosbag2 v9 metadata form, got {type(qos_profiles).__name__}")
    out = []
    for q in qos_profiles:
        if isinstance(q, Qos):
            out.append(q)
        elif isinstance(q, Mapping):
            try:
                out += parse_qos([dict(q)])
            except (KeyError, TypeError, ValueError) as exc:
                raise RecordingError(f"add_topic {topic}: QoS profile {dict(q)!r} is incomplete ({exc}); it needs "
                                     "history, depth, reliability, durability, deadline, lifespan, liveliness, "
                                     "liveliness_lease_duration, avoid_ros_namespace_conventions") from None
        else:
            raise RecordingError(f"add_topic {topic}: a QoS profile must be a rosbags Qos or a dict, got "
                                 f"{type(q).__name__}")
    return out


# --------------------------------------------------------------------------------------------
# MCAP records


def _s(text: str) -> bytes:
    b = text.encode()
    return _U32.pack(len(b)) + b


def _b(data: bytes) -> bytes:
    return _U32.pack(len(data)) + data


def _map(d: Mapping[str, str]) -> bytes:
    body = b"".join(_s(k) + _s(v) for k, v in d.items())
    return _U32.pack(len(body)) + body


def _record(op: int, body: bytes) -> bytes:
    return _REC.pack(op, len(body)) + body


def _schema_record(sid: int, name: str, encoding: str, data: bytes) -> bytes:
    return _record(_OP_SCHEMA, struct.pack("<H", sid) + _s(name) + _s(encoding) + _b(data))


def _channel_record(cid: int, sid: int, topic: str, encoding: str, metadata: Mapping[str, str]) -> bytes:
    return _record(_OP_CHANNEL, struct.pack("<HH", cid, sid) + _s(topic) + _s(encoding) + _map(metadata))


def _pairs_bytes(a: array.array) -> bytes:
    if sys.byteorder != "little":  # pragma: no cover - MCAP is little-endian
        a = array.array("Q", a)
        a.byteswap()
    return a.tobytes()


def _compressor(compression: str):
    """(MCAP compression name, function bytes-like -> bytes-like)."""
    if compression == "zstd":
        import zstandard

        c = zstandard.ZstdCompressor(level=3)  # zstandard's default level, as mcap's own Python writer
        return "zstd", c.compress
    if compression == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress
    return "", (lambda b: b)


def _decompress_prefix(compression: str, data: bytes, size: int) -> bytes:
    """Decompress a chunk, or as much of a truncated one as its bytes allow."""
    if compression == "":
        return bytes(data[:size])
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompressobj().decompress(data)[:size]
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.LZ4FrameDecompressor().decompress(data)[:size]
    raise RecordingError(f"unsupported MCAP chunk compression {compression!r}")


def _pwrite_all(fd: int, bufs: list, offset: int) -> int:
    total = sum(len(b) for b in bufs)
    n = os.pwritev(fd, bufs, offset)
    if n < total:  # partial write (signal, quota): write the rest from a joined copy
        rest = memoryview(b"".join(bytes(b) for b in bufs))[n:]
        while rest:
            k = os.pwrite(fd, rest, offset + n)
            n += k
            rest = rest[k:]
    return total


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class _McapFile:
    """One MCAP file written chunk by chunk, always ending in a valid (provisional or final) end."""

    def __init__(self, path: Path, *, compression: str, fsync: bool, library: str = LIBRARY,
                 profile: str = "ros2", declarations: Sequence = (), atomic: bool = False):
        self.path = path
        part = path.with_name(path.name + _PART_SUFFIX) if atomic else path
        self.fd = os.open(part, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self.compression, self._compress = _compressor(compression)
        self.fsync = fsync
        self.schemas: dict[int, bytes] = {}
        self.channels: dict[int, bytes] = {}
        self.chunk_indexes = bytearray()
        self.chunks = 0
        self.messages = 0
        self.t_min: int | None = None
        self.t_max: int | None = None
        self.channel_counts: dict[int, int] = {}
        self.end = 0
        self.closed = False
        header = _MAGIC + _record(_OP_HEADER, _s(profile) + _s(library))
        head = b"".join(self.declare(*d) for d in declarations)  # schemas and channels with the header: one write
        try:
            self.write([header, head], sync=True)
            if atomic:  # the .mcap name appears only for a file with a valid structure
                os.rename(part, path)
        except BaseException:
            self.abandon()
            raise

    @property
    def size(self) -> int:
        return self.end + (0 if self.closed else len(_TAIL))

    def declare(self, sid: int, schema_rec: bytes | None, cid: int, channel_rec: bytes) -> bytes:
        """Register a schema (if new) and a channel; returns the records to write before the next chunk."""
        out = b""
        if schema_rec is not None and sid not in self.schemas:
            self.schemas[sid] = schema_rec
            out += schema_rec
        if cid not in self.channels:
            self.channels[cid] = channel_rec
            self.channel_counts.setdefault(cid, 0)
            out += channel_rec
        return out

    def write(self, bufs: list, *, sync: bool) -> None:
        """Append records at the end of the data written so far, followed by the provisional end."""
        n = _pwrite_all(self.fd, [*bufs, _TAIL], self.end)
        self.end += n - len(_TAIL)
        if sync and self.fsync:
            os.fsync(self.fd)

    def add_chunk(self, raw, index: Mapping[int, array.array], t0: int, t1: int, *, prefix: bytes = b"",
                  compressed=None, crc: int | None = None) -> None:
        """Write one chunk (``raw`` = its uncompressed records) with message indexes, then fsync.

        ``index``: channel id -> array of (log time, offset in ``raw``) pairs. ``compressed``/``crc`` let
        :func:`repair` copy a verified chunk without compressing it again.
        """
        usize = len(raw)
        if crc is None:
            crc = zlib.crc32(raw)
        data = self._compress(raw) if compressed is None else compressed
        comp = _s(self.compression)
        body_len = 8 + 8 + 8 + 4 + len(comp) + 8 + len(data)
        head = _CHUNK_HEAD.pack(_OP_CHUNK, body_len, t0, t1, usize, crc) + comp + _U64.pack(len(data))
        chunk_start = self.end + len(prefix)
        chunk_len = 9 + body_len
        pos = chunk_start + chunk_len
        recs, offsets = [], []
        for cid in sorted(index):
            pairs = index[cid]
            rec = _MIDX_HEAD.pack(_OP_MESSAGE_INDEX, 6 + 8 * len(pairs), cid, 8 * len(pairs)) + _pairs_bytes(pairs)
            recs.append(rec)
            offsets.append(_HQ.pack(cid, pos))
            pos += len(rec)
        midx_len = pos - chunk_start - chunk_len
        offs = b"".join(offsets)
        self.write([prefix, head, data, *recs], sync=True)
        # the counters describe what is on disk: updated once the chunk is written
        self.chunk_indexes += _record(_OP_CHUNK_INDEX, struct.pack("<QQQQ", t0, t1, chunk_start, chunk_len)
                                      + _U32.pack(len(offs)) + offs + _U64.pack(midx_len) + comp
                                      + struct.pack("<QQ", len(data), usize))
        counts = self.channel_counts
        for cid, pairs in index.items():
            counts[cid] = counts.get(cid, 0) + len(pairs) // 2
            self.messages += len(pairs) // 2
        self.chunks += 1
        self.t_min = t0 if self.t_min is None else min(self.t_min, t0)
        self.t_max = t1 if self.t_max is None else max(self.t_max, t1)

    def finish(self, metadata: Mapping[str, str] | None, *, prefix: bytes = b"") -> None:
        """Replace the provisional end by a metadata record, DataEnd, the summary and the footer."""
        if self.closed:
            return
        pos = self.end + len(prefix)
        parts = [prefix]
        meta_idx = b""
        if metadata is not None:
            rec = _record(_OP_METADATA, _s("rosbag2") + _map(metadata))
            meta_idx = _record(_OP_METADATA_INDEX, struct.pack("<QQ", pos, len(rec)) + _s("rosbag2"))
            parts.append(rec)
            pos += len(rec)
        parts.append(_REC.pack(_OP_DATA_END, 4) + _U32.pack(0))
        pos += 13
        summary_start = pos
        groups = [(_OP_SCHEMA, b"".join(self.schemas[k] for k in sorted(self.schemas))),
                  (_OP_CHANNEL, b"".join(self.channels[k] for k in sorted(self.channels))),
                  (_OP_CHUNK_INDEX, bytes(self.chunk_indexes))]
        counts = b"".join(_HQ.pack(c, n) for c, n in sorted(self.channel_counts.items()))
        stats = struct.pack("<QHIIIIQQ", self.messages, len(self.schemas), len(self.channels), 0,
                            1 if metadata is not None else 0, self.chunks, self.t_min or 0, self.t_max or 0)
        groups.append((_OP_STATISTICS, _record(_OP_STATISTICS, stats + _U32.pack(len(counts)) + counts)))
        groups.append((_OP_METADATA_INDEX, meta_idx))
        summary = bytearray()
        offsets = bytearray()
        for op, blob in groups:
            if blob:
                offsets += _record(_OP_SUMMARY_OFFSET, struct.pack("<BQQ", op, summary_start + len(summary),
                                                                    len(blob)))
                summary += blob
        summary_offset_start = summary_start + len(summary)
        summary += offsets
        footer_head = _REC.pack(_OP_FOOTER, 20) + struct.pack("<QQ", summary_start, summary_offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        parts += [bytes(summary), footer_head + _U32.pack(crc) + _MAGIC]
        n = _pwrite_all(self.fd, parts, self.end)
        self.end += n
        os.ftruncate(self.fd, self.end)
        if self.fsync:
            os.fsync(self.fd)
        os.close(self.fd)
        self.closed = True

    def abandon(self) -> None:
        """Close the descriptor, leaving the file as it is on disk (provisional end)."""
        if not self.closed:
            self.closed = True
            os.close(self.fd)


# --------------------------------------------------------------------------------------------
# metadata.yaml


class _IndentDumper(yaml.SafeDumper):
    """Block sequences indented under their key, as yaml-cpp (rosbag2) writes them."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


def _time(ns: int) -> dict:
    return {"nanoseconds_since_epoch": int(ns)}


def _metadata_info(files: list[dict], topics: list[dict], custom: Mapping[str, str] | None) -> dict:
    """``rosbag2_bagfile_information`` (version 9) for ``files`` [{path, t_min, t_max, count}] and ``topics``
    [{name, type, qos (list of v9 dicts), hash, count}]."""
    t0 = [f["t_min"] for f in files if f["count"]]
    t1 = [f["t_max"] for f in files if f["count"]]
    start, end = (min(t0), max(t1)) if t0 else (0, 0)
    info = {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": _time(start),
        "message_count": sum(f["count"] for f in files),
        "topics_with_message_count": [
            {"topic_metadata": {"name": t["name"], "type": t["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": t["qos"], "type_description_hash": t["hash"]},
             "message_count": t["count"]} for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f["path"] for f in files],
        "files": [{"path": f["path"], "starting_time": _time(f["t_min"] if f["count"] else 0),
                   "duration": {"nanoseconds": (f["t_max"] - f["t_min"]) if f["count"] else 0},
                   "message_count": f["count"]} for f in files],
        "custom_data": dict(custom) if custom else None,
        "ros_distro": ROS_DISTRO,
    }
    return info


def _metadata_text(files: list[dict], topics: list[dict], custom: Mapping[str, str] | None) -> str:
    """metadata.yaml text, laid out as rosbag2 (yaml-cpp) writes it."""
    return yaml.dump({"rosbag2_bagfile_information": _metadata_info(files, topics, custom)}, Dumper=_IndentDumper,
                     sort_keys=False, default_flow_style=False, width=4096, allow_unicode=True)


def _write_metadata(directory: Path, text: str, *, fsync: bool) -> None:
    tmp = directory / _TMP_METADATA
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        if fsync:
            os.fsync(f.fileno())
    os.replace(tmp, directory / "metadata.yaml")
    if fsync:
        _fsync_dir(directory)


def _qos_yaml(qos: list[Qos]) -> str:
    """offered_qos_profiles as the YAML string rosbag2 puts in MCAP channel metadata."""
    return yaml.safe_dump(dump_qos_v9(qos), sort_keys=False, default_flow_style=False).strip() if qos else ""


def _lock(directory: Path, *, exclusive: bool) -> int | None:
    """flock the bag directory; returns the descriptor, or None if another process holds the lock."""
    fd = os.open(directory, os.O_RDONLY)
    try:
        fcntl.flock(fd, (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def _unlock(fd: int | None) -> None:
    if fd is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)


def _is_bag_file(p: Path) -> bool:
    return p.is_file() and (p.name in ("metadata.yaml", _TMP_METADATA) or p.suffix in (".mcap", ".db3", ".zstd")
                            or p.name.endswith((".mcap" + _REPAIR_SUFFIX, ".mcap" + _PART_SUFFIX)))


# --------------------------------------------------------------------------------------------
# writer


@dataclass
class _Topic:
    id: int
    name: str
    msgtype: str
    schema_id: int
    qos: list
    hash: str
    latched: bool
    channel_rec: bytes
    on_disk: bool = False      # its channel record is in a file on disk
    written: int = 0           # messages accepted by write()
    disk: int = 0              # messages on disk (all files)
    last_t: int = -1
    backwards: int = 0
    last: tuple | None = None  # latched: (data, log_time, publish_time) of the last message


@dataclass(frozen=True)
class BagStats:
    """Counters of a :class:`BagWriter` (a snapshot).

    Attributes
    ----------
    messages_written : int
        Messages accepted by :meth:`BagWriter.write` (on disk or in the chunk being filled).
    messages_on_disk : int
        Messages in complete chunks on disk, including latched repeats at the start of splits.
    latched_repeats : int
        Copies of latched messages written at the start of splits.
    bytes_on_disk : int
        Size of all files.
    chunks_on_disk : int
    files : list of str
        File names, in order.
    topics : dict of str to int
        Messages accepted per topic.
    on_disk : dict of str to int
        Messages on disk per topic (latched repeats included).
    backwards : dict of str to int
        Per topic, messages whose log time is earlier than the previous message of that topic (allowed by
        MCAP; readers order by log time within indexed files). Only non-zero entries.
    out_of_order : int
        Messages whose log time is earlier than the latest log time written before them (any topic).
    """

    messages_written: int
    messages_on_disk: int
    latched_repeats: int
    bytes_on_disk: int
    chunks_on_disk: int
    files: list
    topics: dict
    on_disk: dict
    backwards: dict
    out_of_order: int


def _as_ns(name: str, value) -> int:
    if isinstance(value, bool) or isinstance(value, float):
        raise RecordingError(f"{name} must be an integer number of nanoseconds, got {value!r} "
                             "(convert seconds with int(round(t_s * 1e9)))")
    try:
        v = operator.index(value)
    except TypeError:
        raise RecordingError(f"{name} must be an integer number of nanoseconds, got {type(value).__name__}") from None
    if not 0 <= v < _T_MAX:
        raise RecordingError(f"{name} = {v} is outside 0 .. 2**63-1 ns (rosbag2 stores int64 nanoseconds)")
    return v


class BagWriter:
    """Write a rosbag2 bag (Jazzy, MCAP storage) from already-serialised CDR messages, crash-safely.

    See the module docstring for the file layout, what a kill loses and how splitting works.
    Not thread-safe: call it from one thread (e.g. a single-threaded executor).

    Parameters
    ----------
    directory : str or Path
        Bag directory to create (no ``.mcap`` suffix); its parents are created. An existing empty directory
        is used; a non-empty one needs ``overwrite=True`` (and must hold only bag files).
    chunk_size_bytes : int, optional
        Uncompressed size (bytes) at which a chunk is compressed, written and fsync'ed. This bounds what a
        kill loses. Default 1 MiB (rosbag2 + mcap: 768 KiB).
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression (zstd level 3). Readers decompress transparently.
    max_file_size_bytes : int, optional
        Start a new split when the file on disk exceeds this size (checked after each chunk).
    max_file_duration_s : float, optional
        Start a new split at the first message more than this many seconds (log time) after the first
        message of the current file.
    metadata_every_s : float, optional
        Minimum wall-clock interval (s) between rewrites of metadata.yaml after chunk writes (0: after every
        chunk). It is also rewritten at every split, at close and when a chunk brings a new topic.
    overwrite : bool, optional
        Replace an existing bag in ``directory``.
    custom_data : mapping of str to str, optional
        ``custom_data`` of metadata.yaml (e.g. ``{"schema": "recording/1"}``). The writer adds
        ``complete``: ``"false"`` while recording, ``"true"`` after a clean :meth:`close`.
    fsync : bool, optional
        ``os.fsync`` after each chunk and metadata rewrite (default). False only for benchmarks and tests: a
        process kill loses nothing more without it, a power loss may.

    Raises
    ------
    vtwin.base.errors.RecordingError
        Bad arguments, the directory exists (and ``overwrite`` is False) or holds other files, or another
        writer is recording into it.
    """

    def __init__(self, directory, *, chunk_size_bytes: int = 1 << 20, compression: str = "zstd",
                 max_file_size_bytes: int | None = None, max_file_duration_s: float | None = None,
                 metadata_every_s: float = 1.0, overwrite: bool = False,
                 custom_data: Mapping[str, str] | None = None, fsync: bool = True):
        path = Path(directory)
        if path.suffix == ".mcap":
            raise RecordingError(f"{path}: a bag is a directory; give its name without .mcap (e.g. "
                                 f"{path.with_suffix('')}), the .mcap files go inside it")
        if compression not in COMPRESSIONS:
            raise RecordingError(f"compression {compression!r} is not one of {', '.join(COMPRESSIONS)}")

        def positive_int(name, v):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise RecordingError(f"{name} must be a positive integer number of bytes, got {v!r}")
            return v

        self._chunk_size = positive_int("chunk_size_bytes", chunk_size_bytes)
        self._max_size = None if max_file_size_bytes is None else positive_int("max_file_size_bytes",
                                                                               max_file_size_bytes)
        if max_file_duration_s is not None:
            if not isinstance(max_file_duration_s, (int, float)) or not (0 < max_file_duration_s < math.inf):
                raise RecordingError(f"max_file_duration_s must be a positive finite number of seconds, got "
                                     f"{max_file_duration_s!r}")
            self._max_dur = int(round(max_file_duration_s * 1e9))
        else:
            self._max_dur = None
        if not isinstance(metadata_every_s, (int, float)) or not (0 <= metadata_every_s < math.inf):
            raise RecordingError(f"metadata_every_s must be a finite number of seconds >= 0, got {metadata_every_s!r}")
        self._meta_every = float(metadata_every_s)
        self._custom: dict[str, str] = {}
        for k, v in dict(custom_data or {}).items():
            self.set_custom_data(k, v)
        self._compression = compression
        self._fsync = bool(fsync)

        if path.exists() and not path.is_dir():
            raise RecordingError(f"{path} exists and is not a directory: choose another bag directory")
        path.mkdir(parents=True, exist_ok=True)
        lock = _lock(path, exclusive=True)
        if lock is None:
            raise RecordingError(f"{path} is being recorded by another writer (its lock is held); choose another "
                                 "directory or stop that recorder")
        try:
            entries = list(path.iterdir())
            if entries:
                if not overwrite:
                    raise RecordingError(f"{path} exists and is not empty: pass overwrite=True (CLI --overwrite) or "
                                         "choose another directory")
                foreign = sorted(e.name for e in entries if not _is_bag_file(e))
                if foreign:
                    raise RecordingError(f"{path} is not a bag (it holds {', '.join(foreign[:3])}); refusing to "
                                         "delete it with overwrite=True: choose another directory")
                for e in entries:
                    e.unlink()
        except BaseException:
            _unlock(lock)
            raise
        self.path = path
        self._lock = lock
        self._topics: dict[str, _Topic] = {}
        self._by_id: dict[int, _Topic] = {}
        self._schemas: dict[str, tuple[int, bytes]] = {}   # msgtype -> (schema id, record)
        self._files: list[dict] = []                       # finished files: {path, t_min, t_max, count}
        self._file: _McapFile | None = None
        self._pre = b""                                    # schema/channel records to write before the next chunk
        self._pre_topics: list[_Topic] = []
        self._new_buf()
        self._max_t = -1
        self._out_of_order = 0
        self._latched_repeats = 0
        self._written = 0
        self._split_due = False
        self._file_t0: int | None = None
        self._last_meta = -math.inf
        self._closed = False
        self._failed: str | None = None
        self._custom["complete"] = "false"
        try:
            self._open_file()
            self._write_metadata()
        except OSError as exc:
            _unlock(self._lock)
            self._lock = None
            self._closed = True
            self._fail(exc)

    # ---------------------------------------------------------------------------------------
    # public API

    def set_custom_data(self, key: str, value: str) -> None:
        """Set a ``custom_data`` entry of metadata.yaml (strings only; written with the next metadata)."""
        if not isinstance(key, str) or not isinstance(value, str):
            raise RecordingError(f"custom_data entries must be str: str, got {key!r}: {value!r}")
        if key == "complete":
            raise RecordingError("custom_data 'complete' is kept by the writer (false while recording, true after "
                                 "close())")
        self._custom[key] = value

    def add_topic(self, name: str, msgtype: str, *, qos_profiles=None, msgdef: str | None = None,
                  latched: bool = False) -> None:
        """Declare a topic (before writing its messages; topics may be added at any time).

        Parameters
        ----------
        name : str
            Absolute ROS topic name, e.g. ``/vessel/pose``.
        msgtype : str
            ``pkg/msg/Type``.
        qos_profiles : list of rosbags.interfaces.Qos or of dict, optional
            Offered QoS profiles recorded in metadata.yaml and the channel (dicts in the v9 metadata form);
            default :func:`default_qos`.
        msgdef : str, optional
            Complete message definition (``ros2msg``, or ``ros2idl`` if it starts with the IDL delimiter);
            default :func:`message_definition`.
        latched : bool, optional
            Keep the last message of this topic and repeat it at the start of every new split
            (``/vessel/description``, ``/trial``); the default QoS is then transient local.

        Raises
        ------
        vtwin.base.errors.RecordingError
            Bad name or type, topic already declared, no definition found, writer closed.
        """
        self._check_open()
        if not isinstance(name, str) or not _TOPIC.match(name):
            raise RecordingError(f"topic name {name!r} is not an absolute ROS topic name (e.g. /vessel/pose)")
        if name in self._topics:
            raise RecordingError(f"topic {name} is declared already (as {self._topics[name].msgtype})")
        if not isinstance(msgtype, str) or not (m := _MSGTYPE.match(msgtype)) or m.group(2) != "msg":
            raise RecordingError(f"{name}: message type {msgtype!r} must be of the form pkg/msg/Type")
        qos = default_qos(latched=bool(latched)) if qos_profiles is None else _qos_list(name, qos_profiles)
        if msgdef is None:
            encoding, text = message_definition(msgtype)
        elif isinstance(msgdef, str):
            text = msgdef
            encoding = "ros2idl" if msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
        else:
            raise RecordingError(f"{name}: msgdef must be the message definition text (str), got "
                                 f"{type(msgdef).__name__}")
        if msgtype in self._schemas:
            sid, srec = self._schemas[msgtype]
        else:
            sid = len(self._schemas) + 1
            srec = _schema_record(sid, msgtype, encoding, text.encode())
            self._schemas[msgtype] = (sid, srec)
        cid = len(self._topics) + 1
        h = type_hash(msgtype)
        crec = _channel_record(cid, sid, name, "cdr", {"offered_qos_profiles": _qos_yaml(qos), "topic_type_hash": h})
        tp = _Topic(cid, name, msgtype, sid, qos, h, bool(latched), crec)
        self._topics[name] = tp
        self._by_id[cid] = tp
        self._pre += self._file.declare(sid, srec, cid, crec)
        self._pre_topics.append(tp)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one serialised message.

        Parameters
        ----------
        topic : str
            A declared topic.
        data : bytes
            The CDR-serialised message (bytes, bytearray or memoryview; copied), starting with the 4-byte
            encapsulation header (first byte 0).
        log_time_ns : int
            Receive (log) time, ns since the epoch or simulation start; it may go backwards (counted in
            :attr:`stats`).
        publish_time_ns : int, optional
            Publish time (ns); default the log time.

        Raises
        ------
        vtwin.base.errors.RecordingError
            Unknown topic, data not bytes or not CDR, times not integers in 0 .. 2**63-1, writer closed or
            failed.
        """
        tp = self._topics.get(topic)
        if tp is None:
            self._check_open()
            raise RecordingError(f"write: topic {topic!r} is not declared; call add_topic({topic!r}, msgtype) first "
                                 f"(declared: {', '.join(self._topics) or 'none'})")
        if type(data) is not bytes:
            if isinstance(data, (bytearray, memoryview)):
                data = bytes(data)
            else:
                raise RecordingError(f"write {topic}: data must be the serialised message as bytes (CDR), got "
                                     f"{type(data).__name__}; serialise it first (rclpy.serialization."
                                     "serialize_message or Typestore.serialize_cdr)")
        if len(data) < 4 or data[0] != 0:
            raise RecordingError(f"write {topic}: data is not a CDR message (it must start with a 4-byte "
                                 f"encapsulation header 00 0x, got {data[:4].hex() or 'nothing'})")
        t = log_time_ns if type(log_time_ns) is int and 0 <= log_time_ns < _T_MAX else _as_ns("log_time_ns",
                                                                                                log_time_ns)
        p = t if publish_time_ns is None else (
            publish_time_ns if type(publish_time_ns) is int and 0 <= publish_time_ns < _T_MAX
            else _as_ns("publish_time_ns", publish_time_ns))
        if self._closed or self._failed:
            self._check_open()
        if self._split_due or (self._max_dur is not None and self._file_t0 is not None
                               and t - self._file_t0 > self._max_dur):
            self._split(t)
        if self._file_t0 is None:
            self._file_t0 = t
        if t < tp.last_t:
            tp.backwards += 1
        tp.last_t = t
        if t < self._max_t:
            self._out_of_order += 1
        else:
            self._max_t = t
        if tp.latched:
            tp.last = (data, t, p)
        self._append(tp.id, data, t, p)
        tp.written += 1
        self._written += 1
        if len(self._buf) >= self._chunk_size:
            self._flush_chunk()

    def flush(self) -> None:
        """Write the chunk in progress now (compressed, fsync'ed) and metadata.yaml if due.

        Call it on a timer to bound in time what a kill can lose (chunks are otherwise written when full).
        """
        self._check_open()
        self._flush_chunk()

    def close(self, *, complete: bool = True) -> None:
        """Write the last chunk, the summary and footer of the current file and the final metadata.yaml.

        Idempotent. ``complete=False`` (used when an exception leaves the ``with`` block) keeps
        ``custom_data complete: "false"``; everything written stays readable.
        """
        if self._closed:
            return
        try:
            if not self._failed:
                self._flush_chunk()
                self._finish_file()
                self._custom["complete"] = "true" if complete else "false"
                self._write_metadata()
        except OSError as exc:
            self._fail(exc)
        finally:
            self._closed = True
            if self._file is not None:
                self._file.abandon()
            _unlock(self._lock)
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(complete=exc_type is None)
        return False

    @property
    def directory(self) -> Path:
        """The bag directory (same as :attr:`path`)."""
        return self.path

    @property
    def messages_on_disk(self) -> int:
        """Messages in complete chunks on disk (cheap; see :attr:`stats`)."""
        f = self._file
        return sum(x["count"] for x in self._files) + (f.messages if f is not None and not f.closed else 0)

    @property
    def chunks_on_disk(self) -> int:
        f = self._file
        return sum(x["chunks"] for x in self._files) + (f.chunks if f is not None and not f.closed else 0)

    @property
    def files(self) -> list[Path]:
        """Paths of the files written so far (the last one is being written unless closed)."""
        names = [f["path"] for f in self._files]
        if self._file is not None and self._file.path.name not in names:
            names.append(self._file.path.name)
        return [self.path / n for n in names]

    @property
    def stats(self) -> BagStats:
        """:class:`BagStats` snapshot."""
        size = sum(f["size"] for f in self._files) + (self._file.size if self._file and not self._file.closed else 0)
        return BagStats(messages_written=self._written, messages_on_disk=self.messages_on_disk,
                        latched_repeats=self._latched_repeats, bytes_on_disk=size,
                        chunks_on_disk=self.chunks_on_disk, files=[p.name for p in self.files],
                        topics={t.name: t.written for t in self._topics.values()},
                        on_disk={t.name: t.disk for t in self._topics.values()},
                        backwards={t.name: t.backwards for t in self._topics.values() if t.backwards},
                        out_of_order=self._out_of_order)

    # ---------------------------------------------------------------------------------------
    # internals

    def _check_open(self) -> None:
        if self._failed:
            raise RecordingError(f"{self.path}: the writer failed ({self._failed}); what is on disk is readable "
                                 f"after `vtwin bag repair {self.path}`")
        if self._closed:
            raise RecordingError(f"{self.path}: the bag writer is closed")

    def _fail(self, exc: OSError):
        self._failed = f"{type(exc).__name__}: {exc}"
        raise RecordingError(f"{self.path}: writing the bag failed ({self._failed}); what is on disk up to the "
                             f"last complete chunk is kept (run `vtwin bag repair {self.path}`)") from exc

    def _new_buf(self) -> None:
        self._buf = bytearray()
        self._idx: dict[int, array.array] = {}
        self._t0 = _U64_MAX
        self._t1 = 0

    def _append(self, cid: int, data: bytes, t: int, p: int) -> None:
        buf = self._buf
        off = len(buf)
        buf += _MSG.pack(_OP_MESSAGE, 22 + len(data), cid, 0, t, p)
        buf += data
        idx = self._idx.get(cid)
        if idx is None:
            idx = self._idx[cid] = array.array("Q")
        idx.append(t)
        idx.append(off)
        if t < self._t0:
            self._t0 = t
        if t > self._t1:
            self._t1 = t

    def _flush_chunk(self) -> None:
        f = self._file
        if not self._idx:
            return
        try:
            f.add_chunk(self._buf, self._idx, self._t0, self._t1, prefix=self._pre)
        except OSError as exc:
            self._fail(exc)
        for cid, pairs in self._idx.items():
            self._by_id[cid].disk += len(pairs) // 2
        new_topics = bool(self._pre)
        self._pre = b""
        for tp in self._pre_topics:
            tp.on_disk = True
        self._pre_topics = []
        self._new_buf()
        if self._max_size is not None and f.size > self._max_size:
            self._split_due = True
        now = time.monotonic()
        if new_topics or now - self._last_meta >= self._meta_every:
            self._write_metadata()

    def _file_metadata(self) -> dict[str, str]:
        """The ``rosbag2`` metadata record of a finished file: ROS_DISTRO (rosbag2) and the file's own bag
        metadata (``serialized_metadata``, as the rosbags writer stores it)."""
        f = self._file
        fi = [{"path": f.path.name, "t_min": f.t_min, "t_max": f.t_max, "count": f.messages}]
        topics = [{"name": t.name, "type": t.msgtype, "qos": dump_qos_v9(t.qos), "hash": t.hash,
                   "count": f.channel_counts.get(t.id, 0)} for t in self._topics.values() if t.id in f.channels]
        info = _metadata_info(fi, topics, self._custom)
        return {"ROS_DISTRO": ROS_DISTRO, "serialized_metadata": yaml.safe_dump(info, sort_keys=False).strip()}

    def _open_file(self) -> None:
        i = len(self._files)
        path = self.path / f"{self.path.name}_{i}.mcap"
        decl = [(*self._schemas[tp.msgtype], tp.id, tp.channel_rec) for tp in self._topics.values()]
        f = _McapFile(path, compression=self._compression, fsync=self._fsync, declarations=decl,  # every topic
                      atomic=True)
        for tp in self._topics.values():
            tp.on_disk = True
        self._pre, self._pre_topics = b"", []
        self._file = f
        if self._fsync:
            _fsync_dir(self.path)

    def _finish_file(self) -> None:
        f = self._file
        meta = self._file_metadata()
        f.finish(meta, prefix=self._pre)
        for tp in self._pre_topics:
            tp.on_disk = True
        self._pre, self._pre_topics = b"", []
        self._files.append({"path": f.path.name, "t_min": f.t_min, "t_max": f.t_max, "count": f.messages,
                            "chunks": f.chunks, "size": f.size})

    def _split(self, edge: int) -> None:
        """Finish the current file and open the next one; latched messages re-stamped at ``edge``."""
        try:
            self._flush_chunk()
            self._finish_file()
            self._file = None
            self._write_metadata()
            self._open_file()
            self._write_metadata()
        except OSError as exc:
            self._fail(exc)
        self._split_due = False
        self._file_t0 = edge
        for tp in self._topics.values():
            if tp.latched and tp.last is not None:  # a repeat, not a new message: counted in latched_repeats
                data, _, p = tp.last
                self._append(tp.id, data, edge, p)
                self._latched_repeats += 1

    def _write_metadata(self) -> None:
        files = [dict(f) for f in self._files]
        f = self._file
        if f is not None and not f.closed:
            files.append({"path": f.path.name, "t_min": f.t_min, "t_max": f.t_max, "count": f.messages})
        topics = [{"name": t.name, "type": t.msgtype, "qos": dump_qos_v9(t.qos), "hash": t.hash, "count": t.disk}
                  for t in self._topics.values() if t.on_disk]
        try:
            _write_metadata(self.path, _metadata_text(files, topics, self._custom), fsync=self._fsync)
        except OSError as exc:
            self._fail(exc)
        self._last_meta = time.monotonic()


# --------------------------------------------------------------------------------------------
# reading the structure of a file (check, repair)


def _read_str(b, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(b, pos)
    end = pos + 4 + n
    if end > len(b):
        raise ValueError("string past the end of its record")
    return bytes(b[pos + 4:end]).decode("utf-8", errors="replace"), end


def _read_map(b, pos: int) -> tuple[dict, int]:
    (n,) = _U32.unpack_from(b, pos)
    end = pos + 4 + n
    pos += 4
    out = {}
    while pos < end:
        k, pos = _read_str(b, pos)
        v, pos = _read_str(b, pos)
        out[k] = v
    return out, end


def _parse_schema(body) -> tuple[int, str, str, bytes]:
    (sid,) = struct.unpack_from("<H", body, 0)
    name, pos = _read_str(body, 2)
    enc, pos = _read_str(body, pos)
    (n,) = _U32.unpack_from(body, pos)
    return sid, name, enc, bytes(body[pos + 4:pos + 4 + n])


def _parse_channel(body) -> tuple[int, int, str, str, dict]:
    cid, sid = struct.unpack_from("<HH", body, 0)
    topic, pos = _read_str(body, 4)
    enc, pos = _read_str(body, pos)
    meta, _ = _read_map(body, pos)
    return cid, sid, topic, enc, meta


def _footer(path: Path, size: int) -> tuple[int, int] | None:
    """(summary_start, summary_offset_start) of a file that ends in a footer and magic, else None."""
    if size < 8 + _FOOTER_LEN:
        return None
    with open(path, "rb") as f:
        f.seek(size - _FOOTER_LEN)
        tail = f.read(_FOOTER_LEN)
    if tail[-8:] != _MAGIC or tail[0] != _OP_FOOTER or _U64.unpack_from(tail, 1)[0] != 20:
        return None
    return struct.unpack_from("<QQ", tail, 9)


def _structure(path: Path) -> tuple[str, str]:
    """Classify a file without decompressing: ("indexed" | "unindexed" | "truncated" | "invalid", detail)."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        magic = f.read(8)
    if magic != _MAGIC:
        return "invalid", f"no MCAP magic ({size} bytes)"
    ft = _footer(path, size)
    if ft is not None and 8 < ft[0] < size - _FOOTER_LEN:
        return "indexed", "closed cleanly (summary and footer)"
    pos = 8
    with open(path, "rb") as f:
        while True:
            f.seek(pos)
            h = f.read(9)
            if len(h) < 9:
                return "truncated", f"ends inside a record header at byte {pos} of {size}"
            op, ln = _REC.unpack(h)
            if pos + 9 + ln > size or op == 0 or op > _OP_DATA_END:
                return "truncated", (f"ends inside a record (opcode 0x{op:02x}, {ln} bytes) at byte {pos} of {size}: "
                                     "the writer was killed while writing a chunk")
            pos += 9 + ln
            if op == _OP_DATA_END:
                if ft is not None and pos == size - _FOOTER_LEN:
                    return "unindexed", "not closed (writer killed or still recording): complete chunks, no index"
                return "truncated", f"unexpected bytes after the data section at byte {pos} of {size}"
            if op == _OP_FOOTER:
                return "truncated", f"footer in the middle of the file at byte {pos - 9 - ln}"


@dataclass(frozen=True)
class FileCheck:
    """State of one file of a bag: ``status`` is ``indexed`` (closed cleanly), ``unindexed`` (complete chunks,
    no summary: readable, repair adds the index), ``truncated`` (ends in a partial record: unreadable until
    repaired), ``invalid`` (no MCAP header), ``missing`` (listed in metadata.yaml, absent) or ``unlisted``
    (in the directory, not in metadata.yaml)."""

    path: str
    status: str
    detail: str


@dataclass(frozen=True)
class BagCheck:
    """Result of :func:`check_bag`.

    Attributes
    ----------
    readable : bool
        ``rosbags`` and ``mcap`` open every listed file as it is (an unindexed file whose log times go
        backwards is still refused by ``rosbags`` until repaired).
    needs_repair : bool
        A file is not ``indexed`` or metadata.yaml is missing, unreadable or incomplete.
    recording : bool
        A writer holds the bag's lock: it is being recorded now (do not repair it).
    complete : str or None
        ``custom_data complete`` of metadata.yaml (``"true"`` after a clean close).
    message : str
        One line for the user, with the command to run when a repair is needed.
    """

    directory: str
    files: list
    metadata_ok: bool
    readable: bool
    needs_repair: bool
    recording: bool
    complete: str | None
    message: str


def _split_index(p: Path, stem: str) -> tuple:
    m = re.fullmatch(re.escape(stem) + r"_(\d+)\.mcap", p.name)
    return (0, int(m.group(1)), p.name) if m else (1, 0, p.name)


def _load_metadata(directory: Path) -> dict | None:
    try:
        info = yaml.safe_load((directory / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        if not isinstance(info, dict) or not isinstance(info.get("relative_file_paths"), list):
            return None
        return info
    except (OSError, ValueError, yaml.YAMLError, TypeError, KeyError):  # ValueError: not UTF-8 text
        return None


def _bag_files(directory: Path, info: dict | None) -> tuple[list[Path], list[str]]:
    """(files in order, names listed in metadata.yaml)."""
    listed = [Path(str(x)).name for x in (info or {}).get("relative_file_paths", [])]
    present = {p.name: p for p in directory.glob("*.mcap") if p.is_file()}
    names = list(dict.fromkeys(listed + sorted(present, key=lambda n: _split_index(Path(n), directory.name))))
    return [directory / n for n in names], listed


def check_bag(directory) -> BagCheck:
    """Check a bag directory written by :class:`BagWriter` (or any rosbag2 MCAP bag) without modifying it.

    Reads each file's footer; files without a summary are walked record by record (no decompression).

    Raises
    ------
    vtwin.base.errors.RecordingError
        ``directory`` is not a directory.
    """
    d = Path(directory)
    if not d.is_dir():
        raise RecordingError(f"{d}: not a bag directory")
    lock = _lock(d, exclusive=False)
    recording = lock is None
    _unlock(lock)
    info = _load_metadata(d)
    paths, listed = _bag_files(d, info)
    files = []
    for p in paths:
        if not p.exists():
            files.append(FileCheck(p.name, "missing", "listed in metadata.yaml but absent"))
            continue
        st, det = _structure(p)
        if p.name not in listed and info is not None:
            st, det = ("unlisted", f"not in metadata.yaml ({st}: {det})") if st != "invalid" else (st, det)
        files.append(FileCheck(p.name, st, det))
    listed_ok = [f for f in files if f.path in listed]
    readable = info is not None and bool(listed_ok) and all(f.status in ("indexed", "unindexed") for f in listed_ok)
    needs = info is None or any(f.status != "indexed" for f in files)
    stale = False
    if not needs and not recording:  # all files closed: does metadata.yaml describe them? (summaries only)
        try:
            stale = _fresh_metadata([(p.name, _describe_indexed(p)) for p in paths], info)[3]
        except (RecordingError, OSError, struct.error, ValueError):
            stale = True
        needs = stale
    complete = None if info is None else str((info.get("custom_data") or {}).get("complete", "")) or None
    counts: dict[str, int] = {}
    for f in files:
        counts[f.status] = counts.get(f.status, 0) + 1
    summary = ", ".join(f"{n} {s}" for s, n in counts.items()) or "no .mcap files"
    if recording:
        msg = f"{d}: being recorded now ({summary}); readable as it is, do not repair it while it is recorded"
    elif not needs:
        msg = f"{d}: OK ({summary})"
    else:
        why = "metadata.yaml is missing or unreadable" if info is None else (
            "the recorder was killed inside a chunk write" if not readable else
            "metadata.yaml does not match the files (the recorder was killed between two writes)" if stale else
            "the recorder did not close it (killed?): files have no index and metadata.yaml may lag")
        msg = (f"{d}: {why} ({summary}); run `vtwin bag repair {d}` (keeps every complete message, rebuilds "
               "indexes and metadata.yaml)")
    return BagCheck(str(d), files, info is not None, readable, needs, recording, complete, msg)


@dataclass(frozen=True)
class FileRepair:
    """What :func:`repair` did with one file of the damaged bag (which it never changes).

    Attributes
    ----------
    status_before : str
        :class:`FileCheck` status of the original.
    action : str
        ``copied`` (closed cleanly, every chunk verified and its summary read back: copied byte for byte),
        ``rewritten`` (its recoverable records written to a new file), ``skipped`` (nothing recoverable, or
        a split opened just before the kill that holds no message), or ``checked`` (the bag needed no
        repair: nothing written).
    messages_kept : int
        Messages in the repaired copy of the file.
    messages_salvaged : int
        Of those, complete messages recovered from a partial chunk.
    messages_lost_estimate : int
        Messages of partial or damaged chunks that could not be recovered, estimated from their declared
        size and the mean message record size (the exact number was never written).
    bytes_dropped : int
        Bytes of records that were incomplete, failed their CRC or could not be parsed.
    detail : str
    defects : int
        Defects found (each one of the notes in ``detail``): 0 for a file whose every record checked.
    """

    path: str
    status_before: str
    action: str
    messages_kept: int
    messages_salvaged: int
    messages_lost_estimate: int
    bytes_dropped: int
    detail: str
    defects: int = 0


@dataclass(frozen=True)
class RepairReport:
    """Result of :func:`repair`: per file, totals, and where the verified copy is.

    ``output`` is None when the bag needed no repair (nothing was written); otherwise the directory of the
    repaired copy, every message of which was read back (``verified_messages``). The original is unchanged.
    """

    directory: str
    files: list
    messages_kept: int
    messages_salvaged: int
    messages_lost_estimate: int
    metadata_rewritten: bool
    output: str | None = None
    verified_messages: int = 0

    def __str__(self) -> str:
        if self.output is None:
            return f"{self.directory}: nothing to repair ({self.messages_kept} messages, every chunk verified)"
        lines = [f"{self.directory}: repaired copy written to {self.output} (the original is unchanged): "
                 f"{self.messages_kept} messages kept ({self.messages_salvaged} salvaged from partial chunks), "
                 f"about {self.messages_lost_estimate} lost in damaged or partial chunks; all "
                 f"{self.verified_messages} read back"
                 + ("; metadata.yaml regenerated" if self.metadata_rewritten else "")]
        for f in self.files:
            lines.append(f"  {f.path}: {f.status_before} -> {f.action}, {f.messages_kept} messages"
                         + (f", {f.messages_salvaged} salvaged, ~{f.messages_lost_estimate} lost, "
                            f"{f.bytes_dropped} bytes dropped" if f.action == "rewritten" else "")
                         + (f" ({f.detail})" if f.detail else ""))
        return "\n".join(lines)


def _parse_chunk_records(raw, on_schema, on_channel):
    """Index the complete records of (a prefix of) a chunk's uncompressed data.

    Returns ({channel id: array of (log time, offset) pairs}, t_min, t_max, messages, bytes of complete records).
    """
    idx: dict[int, array.array] = {}
    t0, t1, n = _U64_MAX, 0, 0
    pos, size = 0, len(raw)
    while pos + 9 <= size:
        op, ln = _REC.unpack_from(raw, pos)
        end = pos + 9 + ln
        if end > size or (op == _OP_MESSAGE and ln < 22) or op == 0 or op > _OP_DATA_END:
            break
        if op == _OP_MESSAGE:
            cid, _, t, _ = struct.unpack_from("<HIQQ", raw, pos + 9)
            a = idx.get(cid)
            if a is None:
                a = idx[cid] = array.array("Q")
            a.append(t)
            a.append(pos)
            t0, t1, n = min(t0, t), max(t1, t), n + 1
        elif op == _OP_SCHEMA:
            on_schema(raw[pos + 9:end])
        elif op == _OP_CHANNEL:
            on_channel(raw[pos + 9:end])
        pos = end
    return idx, t0, t1, n, pos


_MCAP_TO_OPTION = {"": "none", "zstd": "zstd", "lz4": "lz4"}
_MAX_CHUNK_USIZE = 1 << 31  # a chunk header declaring more is damaged (BagWriter writes 1 MiB by default)


def _chunk_at(data, pos: int, size: int):
    """The complete, verified chunk record at ``pos``, or None: (end, t0, t1, comp, compressed, raw, crc).

    Verified: its lengths fit the file, its compression is one MCAP names, its data decompress to the size it
    declares and match its CRC (when it has one)."""
    if pos + 9 + 32 > size or data[pos] != _OP_CHUNK:
        return None
    (ln,) = _U64.unpack_from(data, pos + 1)
    end = pos + 9 + ln
    if end > size or ln < 32:
        return None
    t0, t1, usize, crc = struct.unpack_from("<QQQI", data, pos + 9)
    (clen,) = _U32.unpack_from(data, pos + 9 + 28)
    if clen > 4 or usize > _MAX_CHUNK_USIZE:
        return None
    comp = bytes(data[pos + 9 + 32:pos + 9 + 32 + clen]).decode("ascii", "replace")
    if comp not in _MCAP_TO_OPTION:
        return None
    q = pos + 9 + 32 + clen
    (csize,) = _U64.unpack_from(data, q)
    if q + 8 + csize != end:
        return None
    cdata = data[q + 8:end]
    try:
        raw = _decompress_prefix(comp, cdata, usize)
    except Exception:  # corrupt compressed data
        return None
    if len(raw) != usize or (crc != 0 and zlib.crc32(raw) != crc):
        return None
    return end, t0, t1, comp, cdata, raw, crc


def _resync(data, pos: int, size: int) -> int | None:
    """The offset of the next verified chunk record after ``pos`` (damaged bytes in between), or None."""
    q = pos
    while True:
        q = data.find(bytes([_OP_CHUNK]), q + 1)
        if q < 0 or q + 9 + 32 > size:
            return None
        if _chunk_at(data, q, size) is not None:
            return q


def _resync_records(data, pos: int, size: int) -> int | None:
    """After a damaged header: the first offset from which schema, channel and message records lead, record
    by record, to a verified chunk (the head of the data section), or None."""
    q = pos
    while q + 9 <= size:
        cands = [x for x in (data.find(bytes([op]), q + 1) for op in (_OP_SCHEMA, _OP_CHANNEL, _OP_CHUNK)) if x >= 0]
        if not cands:
            return None
        q = min(cands)
        r = q
        for _ in range(100_000):
            if r + 9 > size:
                break
            op, ln = _REC.unpack_from(data, r)
            if op == _OP_CHUNK:
                if _chunk_at(data, r, size) is not None:
                    return q
                break
            if op not in (_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE) or r + 9 + ln > size:
                break
            r += 9 + ln
    return None


def _summary_declarations(data, size: int) -> list:
    """[(opcode, body)] of the schema and channel records in a file's summary (a closed file repeats them
    there), or [] when it has no readable footer."""
    if size < 8 + _FOOTER_LEN or data[size - 8:] != _MAGIC or data[size - _FOOTER_LEN] != _OP_FOOTER:
        return []
    ss, _ = struct.unpack_from("<QQ", data, size - _FOOTER_LEN + 9)
    out, pos = [], ss
    while 8 < pos and pos + 9 <= size - _FOOTER_LEN:
        op, ln = _REC.unpack_from(data, pos)
        if pos + 9 + ln > size - _FOOTER_LEN:
            break
        if op in (_OP_SCHEMA, _OP_CHANNEL):
            out.append((op, data[pos + 9:pos + 9 + ln]))
        pos += 9 + ln
    return out


def _rewrite_file(src: Path, dst: Path) -> tuple[FileRepair, dict | None]:
    """Write the recoverable records of one MCAP file to ``dst`` (a new file); ``src`` is only read.

    Complete chunks are copied as they are after their size and CRC check; the complete messages at the start
    of a partial chunk go to a new chunk; damaged bytes (a flipped header, a corrupt record) are skipped to
    the next verified chunk. Returns the report and the description of ``dst`` {t_min, t_max, count,
    channels: {cid: (topic, type, channel metadata, count)}}, or None when nothing was recoverable (no
    ``dst`` is then left).
    """
    status, det = _structure(src)
    size = src.stat().st_size
    notes: list[str] = []
    if size < 17:
        return FileRepair(src.name, status, "skipped", 0, 0, 0, size, "shorter than an MCAP header: no messages"), None
    with open(src, "rb") as fh:
        data = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
    try:
        profile, library, pos = "ros2", LIBRARY, None  # pos: the first record after the header
        if data[8] == _OP_HEADER:
            (hl,) = _U64.unpack_from(data, 9)
            if 17 + hl <= size:
                try:
                    profile, p = _read_str(data, 17)
                    library, _ = _read_str(data, p)
                    pos = 17 + hl
                except (struct.error, UnicodeDecodeError, IndexError):
                    profile, library = "ros2", LIBRARY
        if data[:8] != _MAGIC:
            notes.append("damaged MCAP magic (first 8 bytes) rewritten")
        header_damaged = pos is None
        if pos is None:  # the header record is damaged: start where records lead to a verified chunk
            pos = _resync_records(data, 8, size)
            notes.append("damaged MCAP header: " + (f"records from byte {pos} kept" if pos is not None
                                                    else "no verified chunk found"))
            if pos is None:
                return FileRepair(src.name, status, "skipped", 0, 0, 0, size, "; ".join(notes)), None
        dst.unlink(missing_ok=True)
        out = _McapFile(dst, compression="none", fsync=False, library=library, profile=profile)
        # bytes of a damaged magic or header count as dropped (rewritten): such a file is never copied as is
        damaged = (8 if data[:8] != _MAGIC else 0) + (pos - 8 if header_damaged else 0)
        return _copy_records(src, dst, data, pos, size, out, status, det, notes, damaged)
    finally:
        data.close()


def _decodable_messages(raw, types: dict, topics: dict, t_range: tuple | None = None):
    """The records of a chunk's data whose messages deserialise as their channel's type (rosbags typestore),
    re-indexed: (raw, index, t_min, t_max, messages, messages dropped).  For data no CRC protects: a chunk
    written without one, a partial chunk, messages outside chunks.  ``t_range``: the chunk header's (t0, t1);
    when most messages lie inside it, one outside has a damaged log time and is dropped too."""
    ts = typestore()
    if t_range is not None:
        times = []
        q = 0
        while q + 9 <= len(raw):
            op, ln = _REC.unpack_from(raw, q)
            if q + 9 + ln > len(raw):
                break
            if op == _OP_MESSAGE and ln >= 22:
                times.append(struct.unpack_from("<Q", raw, q + 9 + 6)[0])
            q += 9 + ln
        inside = sum(t_range[0] <= x <= t_range[1] for x in times)
        if not times or 2 * inside <= len(times):
            t_range = None  # the header's range is the damaged one (or there is nothing to judge by)
    out = bytearray()
    idx: dict[int, array.array] = {}
    t0, t1, n, bad = _U64_MAX, 0, 0, 0
    pos, size = 0, len(raw)
    while pos + 9 <= size:
        op, ln = _REC.unpack_from(raw, pos)
        end = pos + 9 + ln
        if end > size:
            break
        if op == _OP_MESSAGE and ln >= 22:
            cid, _, t, _ = struct.unpack_from("<HIQQ", raw, pos + 9)
            ch = topics.get(cid)
            msgtype = types.get(ch[1], "") if ch else ""
            try:
                if not ch:
                    raise ValueError("message on an undeclared channel")
                if t_range is not None and not t_range[0] <= t <= t_range[1]:
                    raise ValueError("log time outside its chunk's range")
                if msgtype in ts.fielddefs:
                    ts.deserialize_cdr(bytes(raw[pos + 9 + 22:end]), msgtype)
            except Exception:  # any failure to decode: the message is damaged
                bad += 1
                pos = end
                continue
            a = idx.setdefault(cid, array.array("Q"))
            a.append(t)
            a.append(len(out))
            t0, t1, n = min(t0, t), max(t1, t), n + 1
        out += raw[pos:end]
        pos = end
    return bytes(out), idx, t0, t1, n, bad


def _copy_records(src, dst, data, pos, size, out, status, det, notes, damaged=0):
    """The record loop of :func:`_rewrite_file` (``damaged``: bytes of its magic or header already dropped)."""
    types: dict[int, str] = {}
    topics: dict[int, tuple[str, int, dict]] = {}
    head = bytearray()  # schema/channel records met outside chunks, written before the next chunk
    stats = {"dropped": damaged, "salvaged": 0, "lost": 0, "bytes": 0, "msgs": 0}
    loose = [bytearray(), {}, _U64_MAX, 0]  # messages outside chunks (foreign unchunked files)
    last_comp = [""]

    def on_schema(body, *, outside=False):
        sid, name, _, _ = _parse_schema(body)
        if sid not in types:
            types[sid] = name
            rec = _record(_OP_SCHEMA, bytes(body))
            out.schemas[sid] = rec
            if outside:
                head.extend(rec)

    def on_channel(body, *, outside=False):
        cid, sid, topic, _, meta = _parse_channel(body)
        if cid not in topics:
            topics[cid] = (topic, sid, meta)
            rec = _record(_OP_CHANNEL, bytes(body))
            out.channels[cid] = rec
            out.channel_counts.setdefault(cid, 0)
            if outside:
                head.extend(rec)

    def flush_loose():
        """Messages met outside chunks (no CRC protects them): the decodable ones in a chunk of their own."""
        buf = bytes(loose[0])
        loose[:] = [bytearray(), {}, _U64_MAX, 0]
        raw, idx, l0, l1, n, bad = _decodable_messages(buf, types, topics)
        stats["lost"] += bad
        if bad:
            notes.append(f"{bad} messages outside chunks that do not decode dropped")
        if n:
            put_chunk(raw, idx, l0, l1, last_comp[0])

    def put_chunk(raw, idx, t0, t1, comp, *, compressed=None, crc=None):
        if loose[1]:  # keep file order: loose messages met before this chunk go first
            flush_loose()
        out.compression, out._compress = _compressor(_MCAP_TO_OPTION.get(comp, "zstd"))
        out.add_chunk(raw, idx, t0, t1, prefix=bytes(head), compressed=compressed, crc=crc)
        head.clear()
        last_comp[0] = comp

    def lost(nbytes):
        mean = stats["bytes"] / stats["msgs"] if stats["msgs"] else 0.0
        return (max(1, int(round(nbytes / mean))) if mean else 1) if nbytes > 0 else 0

    def skip_damaged(at, why):
        """Skip from ``at`` to the next verified chunk; returns the new position or None (end of file)."""
        nxt = _resync(data, at, size)
        gap = (size if nxt is None else nxt) - at
        stats["dropped"] += gap
        stats["lost"] += lost(gap) if nxt is not None else 0
        notes.append(f"{why} at byte {at}: " + (f"{gap} bytes skipped to the next verified chunk" if nxt is not None
                                                 else f"{gap} bytes to the end of the file dropped"))
        return nxt

    try:
        while pos is not None and pos + 9 <= size:
            op, ln = _REC.unpack_from(data, pos)
            end = pos + 9 + ln
            if op in (_OP_DATA_END, _OP_FOOTER) and end <= size:
                break
            if op == _OP_CHUNK:
                ch = _chunk_at(data, pos, size)
                if ch is not None:
                    end, t0, t1, comp, cdata, raw, crc = ch
                    idx, c0, c1, n, used = _parse_chunk_records(raw, on_schema, on_channel)
                    if crc != 0 and used == len(raw):  # verified by its CRC: copied as it is
                        # times from the records (the CRC does not cover the chunk header's own t0, t1)
                        if n and (c0, c1) != (t0, t1):
                            notes.append(f"chunk at byte {pos}: header times differ from its messages' (rewritten)")
                        put_chunk(raw, idx, c0 if n else 0, c1 if n else 0, comp, compressed=cdata, crc=crc)
                        stats["bytes"] += used
                        stats["msgs"] += n
                    else:  # no CRC: every message decoded, the damaged ones (and a damaged tail) dropped
                        raw2, idx2, c0, c1, n2, bad = _decodable_messages(raw[:used], types, topics, (t0, t1))
                        if n2:
                            put_chunk(raw2, idx2, c0, c1, comp)
                        stats["bytes"] += len(raw2)
                        stats["msgs"] += n2
                        gone = len(raw) - len(raw2)
                        if gone:
                            stats["dropped"] += gone
                            stats["lost"] += bad + (lost(len(raw) - used) if used < len(raw) else 0)
                            notes.append(f"chunk at byte {pos} (no CRC): {bad} messages that do not decode and "
                                         f"{len(raw) - used} bytes after its last complete record dropped")
                    pos = end
                    continue
                nxt = _resync(data, pos, size)
                if nxt is None and end > size and pos + 9 + 32 <= size:
                    # the last chunk, cut by a kill: keep the complete messages at its start
                    _, _, usize, _ = struct.unpack_from("<QQQI", data, pos + 9)
                    try:
                        comp, q = _read_str(data, pos + 9 + 28)
                        (csize,) = _U64.unpack_from(data, q)
                        raw = _decompress_prefix(comp, data[q + 8:min(q + 8 + csize, size)],
                                                 min(usize, _MAX_CHUNK_USIZE))
                    except Exception:  # header cut, or a compressed stream too short to yield anything
                        comp, raw = "", b""
                    idx, c0, c1, n, used = _parse_chunk_records(raw, on_schema, on_channel)
                    raw, idx, c0, c1, n, bad = _decodable_messages(raw[:used], types, topics)
                    used = len(raw)
                    if n:
                        put_chunk(raw, idx, c0, c1, comp)
                    stats["lost"] += bad
                    stats["salvaged"] += n
                    stats["bytes"] += used
                    stats["msgs"] += n
                    missing = max(usize - used, 0) if usize <= _MAX_CHUNK_USIZE else size - pos
                    stats["dropped"] += missing
                    stats["lost"] += lost(missing)
                    notes.append(f"partial chunk at byte {pos}: {n} complete messages kept, {missing} of its "
                                 f"{usize} bytes missing")
                    break
                pos = skip_damaged(pos, "chunk failing its size/CRC check")
                continue
            if end > size or op == 0 or op > _OP_DATA_END:
                pos = skip_damaged(pos, f"damaged or partial record (opcode 0x{op:02x})")
                continue
            body = data[pos + 9:end]
            try:
                if op == _OP_SCHEMA:
                    on_schema(body, outside=True)
                elif op == _OP_CHANNEL:
                    on_channel(body, outside=True)
                elif op == _OP_MESSAGE and ln >= 22:
                    cid, _, t, _ = struct.unpack_from("<HIQQ", body, 0)
                    buf, lidx = loose[0], loose[1]
                    a = lidx.setdefault(cid, array.array("Q"))
                    a.append(t)
                    a.append(len(buf))
                    buf += data[pos:end]
                    loose[2], loose[3] = min(loose[2], t), max(loose[3], t)
                elif op == _OP_ATTACHMENT:
                    notes.append(f"attachment at byte {pos} not kept")
            except (struct.error, UnicodeDecodeError, IndexError):
                pos = skip_damaged(pos, f"unparseable record (opcode 0x{op:02x})")
                continue
            # message indexes, metadata, chunk indexes, statistics are regenerated
            pos = end
        if loose[1]:
            flush_loose()
        # schemas and channels lost with damaged bytes: a closed file repeats them in its summary
        missing = []
        for op, body in _summary_declarations(data, size):
            try:
                known = (_parse_schema(body)[0] in types) if op == _OP_SCHEMA else (_parse_channel(body)[0] in topics)
                if not known:
                    (on_schema if op == _OP_SCHEMA else on_channel)(body, outside=True)
                    missing.append(op)
            except (struct.error, UnicodeDecodeError, IndexError):
                continue
        if missing:
            notes.append(f"{missing.count(_OP_SCHEMA)} schema and {missing.count(_OP_CHANNEL)} channel records "
                         "taken from the file's summary")
        if head:
            out.write([bytes(head)], sync=False)
        desc = {"t_min": out.t_min, "t_max": out.t_max, "count": out.messages,
                "channels": {cid: (topic, types.get(sid, ""), meta, out.channel_counts.get(cid, 0))
                             for cid, (topic, sid, meta) in topics.items()}}
        out.fsync = True
        out.finish({"ROS_DISTRO": ROS_DISTRO})
    except BaseException:
        out.abandon()
        dst.unlink(missing_ok=True)  # our own partial output, never the source
        raise
    return (FileRepair(src.name, status, "rewritten", desc["count"], stats["salvaged"], stats["lost"],
                       stats["dropped"], "; ".join(notes) or det, len(notes)), desc)


def _describe_indexed(path: Path) -> dict:
    """{t_min, t_max, count, channels} of a closed file, from its summary."""
    size = path.stat().st_size
    ss, _ = _footer(path, size)
    with open(path, "rb") as f:
        f.seek(ss)
        b = f.read(size - _FOOTER_LEN - ss)
    types, channels, stats = {}, {}, None
    pos = 0
    while pos + 9 <= len(b):
        op, ln = _REC.unpack_from(b, pos)
        body = b[pos + 9:pos + 9 + ln]
        if op == _OP_SCHEMA:
            sid, name, _, _ = _parse_schema(body)
            types[sid] = name
        elif op == _OP_CHANNEL:
            cid, sid, topic, _, meta = _parse_channel(body)
            channels[cid] = (sid, topic, meta)
        elif op == _OP_STATISTICS:
            n, _, _, _, _, _, t0, t1 = struct.unpack_from("<QHIIIIQQ", body, 0)
            (ml,) = _U32.unpack_from(body, 42)
            counts = dict(_HQ.unpack_from(body, 46 + 10 * k) for k in range(ml // 10))
            stats = (n, t0, t1, counts)
        pos += 9 + ln
    if stats is None or (not channels and stats[0]):
        raise RecordingError(f"{path}: its summary has no statistics or channels; cannot regenerate metadata.yaml "
                             "from it")
    n, t0, t1, counts = stats
    return {"t_min": t0, "t_max": t1, "count": n,
            "channels": {cid: (topic, types.get(sid, ""), meta, counts.get(cid, 0))
                         for cid, (sid, topic, meta) in channels.items()}}


def _fresh_metadata(descs: list, info: dict | None) -> tuple[list, list, dict, bool]:
    """metadata.yaml content from file descriptions [(name, desc)]: (files, topics, custom_data, stale).

    ``stale``: ``info`` (the metadata.yaml read) differs in files, times or counts per file or topic; after a
    kill it lags the files (it is written at most every ``metadata_every_s``).
    """
    topics: dict[str, dict] = {}
    for _, desc in descs:
        for topic, msgtype, meta, count in desc["channels"].values():
            t = topics.get(topic)
            if t is None:
                try:
                    qos = dump_qos_v9(parse_qos(meta.get("offered_qos_profiles", "")))
                except Exception:  # unparseable QoS metadata: record none (ros2 bag play uses defaults)
                    qos = []
                t = topics[topic] = {"name": topic, "type": msgtype, "qos": qos,
                                     "hash": meta.get("topic_type_hash", ""), "count": 0}
            t["count"] += count
    files = [{"path": n, "t_min": x["t_min"], "t_max": x["t_max"], "count": x["count"]} for n, x in descs]
    custom = {str(k): str(v) for k, v in dict((info or {}).get("custom_data") or {}).items()}
    fresh = _metadata_info(files, list(topics.values()), custom)
    keys = ("relative_file_paths", "files", "message_count", "starting_time", "duration")
    try:
        stale = info is None or any(info.get(k) != fresh[k] for k in keys) or (
            {t["topic_metadata"]["name"]: t["message_count"] for t in info.get("topics_with_message_count") or []}
            != {t["name"]: t["count"] for t in topics.values()})
    except (KeyError, TypeError, AttributeError):  # a malformed topic entry
        stale = True
    return files, list(topics.values()), custom, stale


def _read_back(directory: Path) -> tuple[int, dict]:
    """(messages, {topic: count}) of a bag, read with ``rosbags`` message by message (the verification of a
    repaired copy: every chunk decompressed, every record parsed)."""
    counts: dict[str, int] = {}
    n = 0
    with Reader(directory) as r:
        for c, _, data in r.messages():
            counts[c.topic] = counts.get(c.topic, 0) + 1
            n += 1 if data is not None else 0
    return n, counts


def default_repair_output(directory) -> Path:
    """Where :func:`repair` writes the repaired copy of ``directory`` by default: ``<dir>.repaired``
    beside it (``<dir>.repaired-2``, ... when that exists)."""
    d = Path(directory)
    out = d.with_name(d.name + ".repaired")
    k = 2
    while out.exists():
        out = d.with_name(f"{d.name}.repaired-{k}")
        k += 1
    return out


def repair(directory, out=None) -> RepairReport:
    """Make a damaged or killed bag readable: write a repaired, verified **copy**; the original is never changed.

    Every file is scanned record by record: a file closed cleanly whose every chunk passes its size and CRC
    check is copied byte for byte; any other is rewritten into the copy: complete chunks as they are (after
    their check), the complete messages at the start of a partial chunk in a new chunk, damaged bytes (a
    flipped header byte, a corrupt record in the middle) skipped to the next verified chunk, then message
    indexes, summary and footer. A file with nothing recoverable, or a split opened just before a kill that
    holds no message, is left out of the copy. The copy's metadata.yaml is generated from its files (topics,
    QoS and type hashes from the channel records; counts and times from the data), ``custom_data`` kept
    with ``repaired: "true"``. The copy is then read back message by message (``rosbags``) and its count
    checked against what was kept. When nothing needs repair (every chunk verified, metadata.yaml matches
    the files), nothing is written.

    Parameters
    ----------
    directory : str or Path
        The bag directory (only read).
    out : str or Path, optional
        Directory of the repaired copy (must not exist); default :func:`default_repair_output`.

    Returns
    -------
    RepairReport
        Messages kept, salvaged and (estimated) lost per file, the copy's directory; ``str()`` is the report.

    Raises
    ------
    vtwin.base.errors.RecordingError
        Not a directory, no .mcap file, a writer is still recording into it, ``out`` exists, nothing of the
        bag could be recovered, or the copy did not read back as written (it is left in ``out`` for
        inspection).
    """
    d = Path(directory)
    if not d.is_dir():
        raise RecordingError(f"{d}: not a bag directory")
    if out is not None and Path(out).exists():
        raise RecordingError(f"{out} exists: give a new directory for the repaired copy (nothing was written)")
    lock = _lock(d, exclusive=False)
    if lock is None:
        raise RecordingError(f"{d} is being recorded now (a writer holds its lock); stop the recorder first: a bag "
                             "is repaired after a crash, not while it is written")
    try:
        info = _load_metadata(d)
        paths, listed = _bag_files(d, info)
        paths = [p for p in paths if p.exists()]
        if not paths:
            raise RecordingError(f"{d}: no .mcap files to repair")
        dest = Path(out) if out is not None else default_repair_output(d)
        work = dest.with_name(dest.name + ".incomplete")
        if work.exists():
            raise RecordingError(f"{work} exists (an interrupted repair?): remove it or give another --out")
        work.mkdir(parents=True)
        try:
            reports, descs, clean_files = [], [], []
            for p in paths:
                rep, desc = _rewrite_file(p, work / p.name)
                if (rep.status_before == "indexed" and rep.defects == 0 and rep.bytes_dropped == 0
                        and rep.messages_salvaged == 0 and desc is not None and _summary_count(p) == desc["count"]):
                    clean_files.append(p)  # closed cleanly, every record checked (its summary: below)
                if desc is not None and desc["count"] == 0 and len(paths) > 1:  # an unfinished split never used
                    (work / p.name).unlink(missing_ok=True)
                    rep, desc = FileRepair(p.name, rep.status_before, "skipped", 0, 0, rep.messages_lost_estimate,
                                           rep.bytes_dropped, "no messages (a split opened just before the kill)"), None
                reports.append(rep)
                if desc is not None:
                    descs.append((p.name, desc))
            files, topics, custom, stale = _fresh_metadata(descs, info)
            kept = sum(r.messages_kept for r in reports)
            totals = (kept, sum(r.messages_salvaged for r in reports), sum(r.messages_lost_estimate for r in reports))
            want = {t["name"]: t["count"] for t in topics}
            if len(clean_files) == len(paths) == len(descs) and not stale and _reads_back(d, kept, want):
                # every record checked and the original reads back as it is (its summary and metadata.yaml
                # included): nothing to repair
                _rmtree_own(work)
                reports = [FileRepair(r.path, r.status_before, "checked", r.messages_kept, 0, 0, 0,
                                      "every chunk verified") for r in reports]
                return RepairReport(str(d), reports, *totals, False, None, 0)
            if _reads_back_files(clean_files):  # their summaries are sound: the original bytes are the copy
                for p in clean_files:
                    (work / p.name).unlink()
                    _copy_file(p, work / p.name)
                    i = next(k for k, r in enumerate(reports) if r.path == p.name)
                    reports[i] = FileRepair(p.name, reports[i].status_before, "copied", reports[i].messages_kept,
                                            0, 0, 0, "every chunk verified")
            if not descs:
                raise RecordingError(f"{d}: nothing recoverable (no verified chunk or message in "
                                     f"{', '.join(p.name for p in paths)}); the original is unchanged")
            custom["repaired"] = "true"
            _write_metadata(work, _metadata_text(files, topics, custom), fsync=True)
        except BaseException:
            _rmtree_own(work)
            raise
        os.rename(work, dest)
    finally:
        _unlock(lock)
    try:
        n, counts = _read_back(dest)
    except Exception as exc:  # rosbags raises ReaderError, KeyError, ... on a bad copy
        raise RecordingError(f"the repaired copy {dest} does not read back ({type(exc).__name__}: {exc}); "
                             f"the original {d} is unchanged") from None
    want = {t["name"]: t["count"] for t in topics}
    if n != kept or {k: v for k, v in counts.items() if v} != {k: v for k, v in want.items() if v}:
        raise RecordingError(f"the repaired copy {dest} reads back {n} messages where {kept} were written; "
                             f"the original {d} is unchanged")
    return RepairReport(str(d), reports, *totals, True, str(dest), n)


def _reads_back(directory: Path, n: int, counts: dict) -> bool:
    """``rosbags`` reads ``n`` messages, ``counts`` per topic, from the bag as it is."""
    try:
        got, per = _read_back(directory)
    except Exception:  # rosbags raises ReaderError, KeyError, ... on a damaged bag
        return False
    return got == n and {k: v for k, v in per.items() if v} == {k: v for k, v in counts.items() if v}


def _reads_back_files(paths: list) -> bool:
    """Every file of ``paths`` reads back through ``mcap``'s indexed reader as its summary says (a damaged
    summary or chunk index fails here)."""
    if not paths:
        return False
    try:
        from mcap.reader import make_reader

        for p in paths:
            with open(p, "rb") as fh:
                r = make_reader(fh)
                stats = r.get_summary().statistics
                n = sum(1 for _ in r.iter_messages(log_time_order=False))
                if stats is None or n != stats.message_count:
                    return False
    except Exception:  # a damaged summary: mcap raises its own errors
        return False
    return True


def _summary_count(path: Path) -> int | None:
    try:
        return _describe_indexed(path)["count"]
    except (RecordingError, OSError, struct.error, ValueError, TypeError):
        return None


def _copy_file(src: Path, dst: Path) -> None:
    import shutil

    shutil.copyfile(src, dst)
    fd = os.open(dst, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _rmtree_own(work: Path) -> None:
    """Remove a working directory this module created (the repaired copy in progress), never a user's."""
    import shutil

    if work.name.endswith(".incomplete"):
        shutil.rmtree(work, ignore_errors=True)


_repair = repair


def open_bag(directory, *, repair: bool = False) -> Reader:
    """Open a bag with ``rosbags`` after :func:`check_bag`; returns an *opened* ``rosbags.rosbag2.Reader``
    (close it, e.g. with ``contextlib.closing``).

    Parameters
    ----------
    directory : str or Path
        Bag directory.
    repair : bool, optional
        When the bag was not closed cleanly, write a repaired copy (:func:`repair`, beside it) and open
        that; the original is never changed.

    Raises
    ------
    vtwin.base.errors.RecordingError
        The bag is unreadable as it is (a file ends inside a chunk, metadata.yaml missing) and ``repair`` is
        False: the message says to run ``vtwin bag repair DIR``. A bag that is readable but unindexed (killed
        writer, or being recorded) is opened with a :class:`~vtwin_recording.recording.RecordingWarning`.
    """
    d = Path(directory)
    chk = check_bag(d)
    if chk.recording:
        warnings.warn(chk.message, RecordingWarning, stacklevel=2)
    elif chk.needs_repair:
        if repair:
            rep = _repair(d)
            if rep.output is not None:
                warnings.warn(f"{d}: opened its repaired copy {rep.output}", RecordingWarning, stacklevel=2)
                d = Path(rep.output)
        elif not chk.readable:
            raise RecordingError(chk.message)
        else:
            warnings.warn(chk.message, RecordingWarning, stacklevel=2)
    reader = Reader(d)
    try:
        reader.open()
    except Exception as exc:  # rosbags raises ReaderError, KeyError, ... for broken bags
        raise RecordingError(f"{d}: not readable ({exc}); run `vtwin bag repair {d}`") from None
    return reader
