"""Messages of an MCAP recording gathered per topic as byte matrices, in the order ``rosbags`` gives.

``rosbags`` yields one Python tuple per message through a heap merge of the chunks (about 4 us a
message: 40 s for a campaign of 3-hour trials at 20 Hz with 6 IMUs, 7.9 million messages).  The
series of a recording are fixed-layout CDR messages, so this module walks each chunk's records in a
compiled loop and copies the payloads of one topic into an ``(n, size)`` uint8 matrix, which
:mod:`vtwin_recording.recording` decodes in one array operation.

The result is the same as iterating ``reader.messages(connections)``: the same chunks (those of the
summary that hold a wanted channel), the same checksum test and decompression (``rosbags``' own), the
same filter on the chunk's time range, and the same order (log time, then chunk offset, then order in
the chunk; ``tests/test_recording_fast.py`` compares the two on our own, truthgen's and damaged
recordings).  Anything else (several storage files, sqlite3, whole-file compression, a storage
plugin this module does not know) returns ``None`` and the caller iterates ``rosbags`` as before.

This module lives in the ROS adapter package: the physics core never imports it.
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency of the project; then no fast path
    njit = None

_MESSAGE = 0x05
_MSG_HEADER = 22  # channel_id u16, sequence u32, log_time u64, publish_time u64


def _kernels():
    @njit(cache=True)
    def scan(buf):
        """Message records of a chunk's record bytes: (channel ids, log times, data starts, data sizes);
        size -1 flags a record that runs past the buffer."""
        n = buf.size
        cap = n // (9 + _MSG_HEADER) + 1
        ch = np.empty(cap, np.int64)
        lt = np.empty(cap, np.uint64)
        st = np.empty(cap, np.int64)
        sz = np.empty(cap, np.int64)
        pos = 0
        k = 0
        while pos < n:
            if pos + 9 > n:
                sz[0] = -1
                return ch[:1], lt[:1], st[:1], sz[:1], -1
            op = buf[pos]
            ln = np.int64(0)
            for b in range(8):
                ln |= np.int64(buf[pos + 1 + b]) << (8 * b)
            body = pos + 9
            if ln < 0 or body + ln > n:
                return ch[:1], lt[:1], st[:1], sz[:1], -1
            if op == _MESSAGE and ln >= _MSG_HEADER:
                ch[k] = np.int64(buf[body]) | (np.int64(buf[body + 1]) << 8)
                t = np.uint64(0)
                for b in range(8):
                    t |= np.uint64(buf[body + 6 + b]) << np.uint64(8 * b)
                lt[k] = t
                st[k] = body + _MSG_HEADER
                sz[k] = ln - _MSG_HEADER
                k += 1
            pos = body + ln
        return ch[:k], lt[:k], st[:k], sz[:k], k

    @njit(cache=True)
    def gather(buf, starts, size):
        out = np.empty((starts.size, size), np.uint8)
        for i in range(starts.size):
            s = starts[i]
            for j in range(size):
                out[i, j] = buf[s + j]
        return out

    return scan, gather


_K = None


def _kern():
    global _K
    if _K is None:
        _K = _kernels()
    return _K


def _storage(reader):
    """The one ``McapReader`` of a rosbags ``Reader`` (directory or bare file), else None."""
    try:
        from rosbags.rosbag2.storage_mcap import McapReader
    except ImportError:  # pragma: no cover
        return None
    s = reader.storage
    if isinstance(s, McapReader):
        return s
    storages = getattr(s, "storages", None)
    if storages is not None and len(storages) == 1 and isinstance(storages[0], McapReader):
        if str(getattr(s.metadata, "compression_mode", "") or "").lower() not in ("", "none", "storage"):
            return None  # file or per-message compression: rosbags undoes it around the storage
        return storages[0]
    return None


def messages_by_topic(reader, topics) -> dict | None:
    """topic -> list of message payloads (``bytes``-like) or an ``(n, size)`` uint8 matrix when every
    message of the topic has the same size; in ``reader.messages`` order per topic.  ``None`` when this
    recording is not one the fast path reads (then iterate ``reader.messages``).

    Raises what ``rosbags`` raises for a bad chunk (checksum, size, compression)."""
    if njit is None:
        return None
    st = _storage(reader)
    if st is None or getattr(st, "chunks", None) is None or getattr(st, "channels", None) is None:
        return None
    from rosbags.rosbag2.storage_mcap import decompress

    wanted = {cid: c.topic for cid, c in st.channels.items() if c.topic in set(topics)}
    scan, gather = _kern()
    parts = {t: [] for t in topics}  # topic -> [(log times, chunk offset, payloads)] per chunk
    ids = {t: np.array(sorted(c for c, tt in wanted.items() if tt == t), np.int64) for t in topics}
    with open(st.path, "rb") as f:
        for x in st.chunks:
            if not any(x.channel_count.get(cid, 0) for cid in wanted):
                continue
            head = x.chunk_start_offset + 9
            f.seek(head + 24)
            crc = int.from_bytes(f.read(4), "little")
            f.seek(head + 40 + len(x.compression))
            data = f.read(x.compressed_size)
            if len(data) != x.compressed_size:
                raise ValueError(f"the chunk at offset {x.chunk_start_offset} is cut short")
            buf = np.frombuffer(decompress(data, x.compression, x.uncompressed_size, crc), np.uint8)
            ch, lt, sta, sz, k = scan(buf)
            if k < 0:
                raise ValueError(f"malformed record in the chunk at offset {x.chunk_start_offset}")
            keep = (lt >= np.uint64(x.message_start_time)) & (lt < np.uint64(x.message_end_time + 1))
            for topic, tid in ids.items():
                if tid.size == 0:
                    continue
                sel = keep & np.isin(ch, tid)
                if not sel.any():
                    continue
                i = np.flatnonzero(sel)
                i = i[np.argsort(lt[i], kind="stable")]  # rosbags sorts each chunk by log time
                sizes = sz[i]
                if sizes.min() == sizes.max():
                    payload = gather(buf, sta[i], int(sizes[0]))
                else:
                    payload = [bytes(buf[s:s + n]) for s, n in zip(sta[i], sizes)]
                parts[topic].append((lt[i], x.chunk_start_offset, payload))
    out = {}
    for topic, ps in parts.items():
        if not ps:
            out[topic] = []
            continue
        times = np.concatenate([p[0] for p in ps])
        offs = np.concatenate([np.full(p[0].size, p[1], np.int64) for p in ps])
        order = np.lexsort((offs, times))  # stable: the merge of the chunks by (log time, chunk offset)
        mats = [p[2] for p in ps]
        if all(isinstance(m, np.ndarray) for m in mats) and len({m.shape[1] for m in mats}) == 1:
            out[topic] = np.concatenate(mats)[order]
        else:
            flat = [row for m in mats for row in (m if isinstance(m, list) else [bytes(r) for r in m])]
            out[topic] = [flat[j] for j in order]
    return out
