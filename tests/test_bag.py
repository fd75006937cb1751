"""Crash-safe rosbag2/MCAP bag writer, checks and repair (vtwin_recording.bag).

Read back with two independent readers: ``rosbags`` (rosbag2 directories) and ``mcap`` + ``mcap_ros2``
(decoding through the message definitions stored in the files). Kill safety is tested with a real
``kill -9`` of a writing child process and, deterministically, with copies of a bag taken while it is being
written (the exact on-disk state a kill leaves) cut inside a chunk.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from vtwin_recording import bag as B
from vtwin_recording import recording as R
from vtwin_recording import topics as T
from vtwin.base.errors import RecordingError

with warnings.catch_warnings():  # mcap_ros2 0.6 warns about its own deprecated ROS 1 import
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

IMU_TOPIC = T.point_imu("bow")
DATA = "/data"
NS = 1_000_000_000


def _imu(n, *, t0_ns=0, dt_ns=50_000_000, seed=0, frame="bow"):
    """n Imu messages (CDR bytes) and their stamps: random specific force and rates, NaN-free."""
    rng = np.random.default_rng(seed)
    t = t0_ns + np.arange(n, dtype=np.int64) * dt_ns
    vals = np.zeros((n, 37))
    vals[:, 3] = 1.0
    vals[:, 13:16] = rng.normal(scale=0.1, size=(n, 3))
    vals[:, 25:28] = rng.normal(size=(n, 3)) + [0.0, 0.0, 9.81]
    buf, size = R._pack_stamped(frame, t // NS, t % NS, vals)
    return [bytes(buf[i * size:(i + 1) * size]) for i in range(n)], t.tolist(), vals


def _write_schema_bag(path, n=3000, **kw):
    """A bag with the latched schema topics and one IMU; returns {topic: [(log_ns, bytes)]} written."""
    msgs, stamps, vals = _imu(n)
    desc, trial = R._pack_string("schema: vessel/1\nname: box\n"), R._pack_string('{"kind": "live"}')
    pose = [R._pack_stamped("world", np.array([s // NS]), np.array([s % NS]), np.zeros((1, 7)))[0].tobytes()
            for s in stamps[::10]]
    written = {T.DESCRIPTION: [(0, desc)], T.TRIAL: [(0, trial)], IMU_TOPIC: [], T.POSE: []}
    with B.BagWriter(path, custom_data={"schema": "recording/1"}, **kw) as w:
        w.add_topic(T.DESCRIPTION, R.STRING, latched=True)
        w.add_topic(T.TRIAL, R.STRING, latched=True)
        w.add_topic(IMU_TOPIC, R.IMU)
        w.write(T.DESCRIPTION, desc, 0)
        w.write(T.TRIAL, trial, 0)
        for i, (m, s) in enumerate(zip(msgs, stamps)):
            if i == n // 2:
                w.add_topic(T.POSE, R.POSE_STAMPED)  # a topic appearing mid-recording
            if i >= n // 2 and i % 10 == 0:
                w.write(T.POSE, pose[i // 10], s)
                written[T.POSE].append((s, pose[i // 10]))
            w.write(IMU_TOPIC, m, s)
            written[IMU_TOPIC].append((s, m))
    return written, vals, w.stats


def _read_rosbags(path):
    """{topic: [(log_ns, bytes)]} in the reader's order, and {topic: msgcount from the connections}."""
    out, counts = {}, {}
    reader = Reader(path)
    reader.open()
    try:
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        for conn, t, data in reader.messages():
            out.setdefault(conn.topic, []).append((t, bytes(data)))
    finally:
        reader.close()
    return out, counts


def _meta(path):
    return yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def _records(path):
    """(opcode, offset, length) of the top-level records of an MCAP file."""
    data = path.read_bytes()
    out, pos = [], 8
    while pos + 9 <= len(data):
        op, ln = data[pos], int.from_bytes(data[pos + 1:pos + 9], "little")
        out.append((op, pos, ln))
        pos += 9 + ln
    return out


def _digests(directory):
    """{file name: sha256} of every file of a directory (to show a command left it as it was)."""
    import hashlib

    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(Path(directory).iterdir())}


def _snapshot(src, dst):
    """Copy a bag that is being written: the on-disk state a kill -9 would leave."""
    shutil.copytree(src, dst)
    return dst


# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_round_trip_rosbags_and_mcap_ros2(tmp_path, compression):
    path = tmp_path / "bag"
    written, vals, stats = _write_schema_bag(path, compression=compression, chunk_size_bytes=128 * 1024)
    got, counts = _read_rosbags(path)
    assert set(got) == set(written) == set(counts)
    for topic, msgs in written.items():
        assert counts[topic] == len(msgs), topic  # metadata.yaml counts
        assert got[topic] == msgs, topic  # same log times and bytes, in order
    assert stats.messages_on_disk == stats.messages_written == sum(len(m) for m in written.values())
    assert not stats.backwards and stats.out_of_order == 0

    # independent decoder: mcap + mcap_ros2 through the stored ros2msg definitions
    (f,) = sorted(path.glob("*.mcap"))
    assert f.name == "bag_0.mcap"
    dec = {}
    for m in read_ros2_messages(str(f)):
        dec.setdefault(m.channel.topic, []).append(m)
    assert {k: len(v) for k, v in dec.items()} == {k: len(v) for k, v in written.items()}
    imu = dec[IMU_TOPIC]
    assert imu[0].ros_msg.header.frame_id == "bow"
    acc = np.array([[m.ros_msg.linear_acceleration.x, m.ros_msg.linear_acceleration.y,
                     m.ros_msg.linear_acceleration.z] for m in imu])
    np.testing.assert_array_equal(acc, vals[:, 25:28])  # bit-exact: the CDR bytes are copied, not re-encoded
    assert dec[T.DESCRIPTION][0].ros_msg.data.startswith("schema: vessel/1")
    assert [m.log_time_ns for m in imu] == [t for t, _ in written[IMU_TOPIC]]

    with open(f, "rb") as fh:
        r = make_reader(fh)
        summary = r.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {"" if compression == "none" else compression}
        assert len(summary.chunk_indexes) > 3  # several chunks at 128 KiB
        schema = next(s for s in summary.schemas.values() if s.name == R.IMU)
        assert schema.encoding == "ros2msg"
        assert schema.data.decode() == B.message_definition(R.IMU)[1]
        chan = next(c for c in summary.channels.values() if c.topic == T.DESCRIPTION)
        assert chan.message_encoding == "cdr"
        assert "transient_local" in chan.metadata["offered_qos_profiles"]
        assert chan.metadata["topic_type_hash"] == R.typestore().hash_rihs01(R.STRING)
        assert r.get_header().profile == "ros2"
        md = [m for m in r.iter_metadata() if m.name == "rosbag2"]
        assert md and md[0].metadata["ROS_DISTRO"] == "jazzy"
        assert "custom_data" in md[0].metadata["serialized_metadata"]


def test_compression_shrinks_files(tmp_path):
    sizes = {}
    for comp in B.COMPRESSIONS:
        _write_schema_bag(tmp_path / comp, n=2000, compression=comp)
        sizes[comp] = sum(p.stat().st_size for p in (tmp_path / comp).glob("*.mcap"))
    # random float64 payloads still compress (zeros, covariances, constant headers): measured ~6x (zstd)
    assert sizes["zstd"] < sizes["lz4"] < sizes["none"] / 2


def test_message_definition_is_rosbag2_ros2msg():
    enc, text = B.message_definition(R.IMU)
    assert enc == "ros2msg"
    share = Path(os.environ.get("VIRTUAL_ENV", sys.prefix)) / "share"
    imu_msg = (share / "sensor_msgs" / "msg" / "Imu.msg").read_text()
    assert text.startswith(imu_msg)  # the .msg file itself first, comments included
    delims = [line for line in text.splitlines() if line.startswith("MSG: ")]
    # dependencies depth first, sorted per level, each once, named as written in the fields
    assert delims == ["MSG: geometry_msgs/Quaternion", "MSG: geometry_msgs/Vector3", "MSG: std_msgs/Header",
                      "MSG: builtin_interfaces/Time"]
    assert all(text.count("=" * 80 + "\n" + d + "\n") == 1 for d in delims)
    assert B.type_hash(R.IMU) == R.typestore().hash_rihs01(R.IMU)  # rosidl's .json agrees with rosbags
    with pytest.raises(RecordingError, match="no message definition"):
        B.message_definition("nosuch_msgs/msg/Nothing")


def test_metadata_yaml_is_rosbag2_v9(tmp_path):
    path = tmp_path / "bag"
    written, _, _ = _write_schema_bag(path, n=1500, max_file_size_bytes=20_000, chunk_size_bytes=16 * 1024)
    m = _meta(path)
    assert m["version"] == 9 and m["storage_identifier"] == "mcap" and m["ros_distro"] == "jazzy"
    assert m["compression_format"] == "" and m["compression_mode"] == ""  # chunk compression is inside MCAP
    files = sorted(path.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert m["relative_file_paths"] == [p.name for p in files] == [f"bag_{i}.mcap" for i in range(len(files))]
    assert len(files) >= 3
    t_all = []
    for entry, p in zip(m["files"], files):
        reader = Reader(p)  # each split alone
        reader.open()
        ts = [t for _, t, _ in reader.messages()]
        reader.close()
        assert entry["path"] == p.name and entry["message_count"] == len(ts)
        assert entry["starting_time"]["nanoseconds_since_epoch"] == min(ts)
        assert entry["duration"]["nanoseconds"] == max(ts) - min(ts)
        t_all += ts
    assert m["message_count"] == len(t_all)
    assert m["starting_time"]["nanoseconds_since_epoch"] == min(t_all)
    assert m["duration"]["nanoseconds"] == max(t_all) - min(t_all)
    topics = {t["topic_metadata"]["name"]: t for t in m["topics_with_message_count"]}
    n_files = len(files)
    assert topics[IMU_TOPIC]["message_count"] == len(written[IMU_TOPIC])
    assert topics[T.DESCRIPTION]["message_count"] == n_files  # the original + one repeat per split
    tm = topics[T.DESCRIPTION]["topic_metadata"]
    assert tm["type"] == R.STRING and tm["serialization_format"] == "cdr"
    assert tm["type_description_hash"].startswith("RIHS01_")
    qos = tm["offered_qos_profiles"]  # v9: a list of mappings with enum names (not a YAML string)
    assert isinstance(qos, list) and qos[0]["durability"] == "transient_local" and qos[0]["depth"] == 1
    assert m["custom_data"] == {"schema": "recording/1", "complete": "true"}
    assert not (path / "metadata.yaml.tmp").exists()
    assert B.check_bag(path).message == f"{path}: OK ({n_files} indexed)"


def test_split_by_size_each_split_self_contained(tmp_path):
    path = tmp_path / "bag"
    chunk, limit = 16 * 1024, 30_000
    written, _, stats = _write_schema_bag(path, n=3000, max_file_size_bytes=limit, chunk_size_bytes=chunk)
    files = [path / f for f in _meta(path)["relative_file_paths"]]
    assert len(files) >= 4 and stats.latched_repeats == 2 * (len(files) - 1)
    imu_seen, pose_seen = [], []
    for k, p in enumerate(files):
        assert p.stat().st_size <= limit + chunk  # a split exceeds the limit by less than one (compressed) chunk
        with open(p, "rb") as fh:
            msgs = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(fh).iter_messages(log_time_order=False)]
        head = msgs[:2]
        # latched topics first in every split, bytes of the last message, re-stamped at the split's first time
        assert [h[0] for h in head] == [T.DESCRIPTION, T.TRIAL]
        assert head[0][2] == written[T.DESCRIPTION][0][1] and head[1][2] == written[T.TRIAL][0][1]
        if k:
            assert head[0][1] == head[1][1] == msgs[2][1]
        imu_seen += [(t, d) for topic, t, d in msgs if topic == IMU_TOPIC]
        pose_seen += [(t, d) for topic, t, d in msgs if topic == T.POSE]
        with open(p, "rb") as fh:  # the pose topic (added mid-run) is declared in every later split
            chans = {c.topic for c in make_reader(fh).get_summary().channels.values()}
        assert IMU_TOPIC in chans and (T.POSE in chans or k < len(files) // 2)
    assert imu_seen == written[IMU_TOPIC] and pose_seen == written[T.POSE]  # nothing lost or doubled at splits
    got, counts = _read_rosbags(path)
    assert got[IMU_TOPIC] == written[IMU_TOPIC] and counts[T.TRIAL] == len(files)


def test_split_by_duration(tmp_path):
    path = tmp_path / "bag"
    msgs, stamps, _ = _imu(1000)  # 20 Hz for 50 s
    with B.BagWriter(path, max_file_duration_s=10.0, chunk_size_bytes=1 << 20) as w:
        w.add_topic(T.DESCRIPTION, R.STRING, latched=True)
        w.add_topic(IMU_TOPIC, R.IMU)
        w.write(T.DESCRIPTION, R._pack_string("v"), stamps[0])
        for m, s in zip(msgs, stamps):
            w.write(IMU_TOPIC, m, s)
    m = _meta(path)
    assert len(m["files"]) == 5  # 0-10 s, 10.05-20.05 s, ... (a message 10 s after the first stays)
    starts = []
    for f in m["files"]:
        assert f["duration"]["nanoseconds"] <= 10 * NS
        starts.append(f["starting_time"]["nanoseconds_since_epoch"])
        with open(path / f["path"], "rb") as fh:
            first = next(make_reader(fh).iter_messages(log_time_order=False))
        assert first[1].topic == T.DESCRIPTION and first[2].log_time == starts[-1]
    assert np.all(np.diff(starts) > 10 * NS)
    got, _ = _read_rosbags(path)
    assert [t for t, _ in got[IMU_TOPIC]] == stamps


_CHILD = textwrap.dedent("""
    import mmap, struct, sys
    from vtwin_recording.bag import BagWriter
    from vtwin_recording.recording import _pack_string
    d, side, counter = sys.argv[1], sys.argv[2], sys.argv[3]
    chunk = int(sys.argv[4]) if len(sys.argv) > 4 else 16384
    with open(counter, "wb") as f:
        f.write(bytes(8))
    with open(counter, "r+b") as f:
        accepted = mmap.mmap(f.fileno(), 8)  # in the page cache: it survives the kill
    w = BagWriter(d, chunk_size_bytes=chunk, max_file_size_bytes=4 * chunk, metadata_every_s=0.02)
    w.add_topic("/vessel/description", "std_msgs/msg/String", latched=True)
    w.add_topic("/data", "std_msgs/msg/String")
    w.write("/vessel/description", _pack_string("description"), 0)
    log = open(side, "w")
    chunks, i = 0, 0
    while True:
        w.write("/data", _pack_string(f"message {i:09d}"), 1_000_000 + 1000 * i)
        i += 1
        struct.pack_into("<Q", accepted, 0, i)  # messages accepted by write()
        if w.chunks_on_disk != chunks:  # a chunk was written and fsync'ed: log how many /data are on disk
            chunks = w.chunks_on_disk
            log.write(f"{i} {w.stats.on_disk['/data']}\\n")
            log.flush()
""")
_CHILD_RECORD = 31 + len(R._pack_string("message 000000000"))  # MCAP message record of one /data message


def _data_expected(k):
    return [(1_000_000 + 1000 * i, R._pack_string(f"message {i:09d}")) for i in range(k)]


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_sigkill_loses_at_most_the_unwritten_chunk(tmp_path, figures):
    path, side, counter = tmp_path / "killed", tmp_path / "flushed.txt", tmp_path / "accepted.bin"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if "ros_ws" in p))
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path), str(side), str(counter)], env=env,
                             stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 8.0
        while time.monotonic() < deadline:  # wait for a few chunks and one split
            if side.exists() and len(side.read_text().splitlines()) >= 12:
                break
            assert child.poll() is None, child.stderr.read().decode()
            time.sleep(0.01)
        else:
            pytest.fail("the child wrote no chunks in 8 s")
        time.sleep(0.013)  # keep writing: the kill lands at an arbitrary point of the loop
        child.send_signal(signal.SIGKILL)
        child.wait(5)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(5)
        child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    logged = [tuple(map(int, line.split())) for line in side.read_text().splitlines() if line.count(" ") == 1]
    n_flushed = logged[-1][1]
    accepted = int.from_bytes(counter.read_bytes()[:8], "little")
    chk = B.check_bag(path)
    # the last split is normally unindexed; a kill between two splits leaves all files indexed (and
    # metadata.yaml possibly behind them)
    assert not chk.recording and chk.complete == "false"
    assert chk.needs_repair or all(f.status == "indexed" for f in chk.files)
    if chk.readable:  # the kill fell between chunk writes: readable as it is, by both readers
        got, _ = _read_rosbags(path)
        for p in sorted(path.glob("*.mcap")):
            with open(p, "rb") as fh:
                sum(1 for _ in make_reader(fh).iter_messages())
        assert got[DATA][:n_flushed] == _data_expected(n_flushed)
    before = _digests(path)
    rep = B.repair(path)
    assert _digests(path) == before  # the original is never changed
    if all(f.status == "indexed" for f in chk.files):  # then only a lagging metadata.yaml needs repair
        assert rep.metadata_rewritten == chk.needs_repair
    out = Path(rep.output) if rep.output else path
    got, counts = _read_rosbags(out)
    k = len(got[DATA])
    assert k >= n_flushed  # everything logged as flushed is there ...
    assert got[DATA] == _data_expected(k)  # ... as a gap-free prefix of what was written, bytes equal
    assert counts[DATA] == k == rep.messages_kept - counts[T.DESCRIPTION]
    # the kill lost at most the chunk being filled: 16 KiB of records (the message being written when the kill
    # came may be on disk without having been counted as accepted)
    assert accepted - 16384 // _CHILD_RECORD - 1 <= k <= accepted + 1
    figures.update(probe="kill -9 of a bag writer at an arbitrary point", accepted=accepted, kept=k,
                   lost=max(accepted - k, 0), bound="the chunk being filled (16 KiB of records)",
                   note="kept can exceed accepted by the message being written when the kill came")
    m = _meta(out)
    # metadata.yaml is regenerated unless it already matched the files (kill right after a metadata write)
    assert m["custom_data"] == ({"complete": "false", "repaired": "true"} if rep.metadata_rewritten
                                else {"complete": "false"})
    assert m["message_count"] == sum(counts.values())
    assert B.check_bag(out).message.endswith("indexed)") and not B.check_bag(out).needs_repair
    for p in sorted(out.glob("*.mcap")):  # every split with messages starts with the description
        with open(p, "rb") as fh:
            first = next(make_reader(fh).iter_messages(log_time_order=False), None)
        assert first is None or first[1].topic == T.DESCRIPTION


def _live_bag(path, n, **kw):
    """Write n /data messages into a bag left open; returns the writer (caller closes it)."""
    w = B.BagWriter(path, **kw)
    w.add_topic(T.DESCRIPTION, R.STRING, latched=True)
    w.add_topic(DATA, R.STRING)
    w.write(T.DESCRIPTION, R._pack_string("description"), 0)
    for t, data in _data_expected(n):
        w.write(DATA, data, t)
    return w


def test_unclosed_bag_opens_without_repair(tmp_path):
    w = _live_bag(tmp_path / "live", 2500, chunk_size_bytes=8192, max_file_size_bytes=30_000, compression="none",
                  metadata_every_s=0)
    try:
        on_disk = w.stats.on_disk[DATA]
        assert 0 < on_disk < 2500
        snap = _snapshot(w.path, tmp_path / "snap")
        live = B.check_bag(w.path)
        assert live.recording and live.readable  # the writer's lock is seen
        with pytest.raises(RecordingError, match="being recorded"):
            B.repair(w.path)
        with pytest.raises(RecordingError, match="another writer"):
            B.BagWriter(w.path, overwrite=True)
    finally:
        w.close()
    chk = B.check_bag(snap)
    assert chk.readable and chk.needs_repair and [f.status for f in chk.files][-1] == "unindexed"
    assert all(f.status == "indexed" for f in chk.files[:-1]) and len(chk.files) >= 3
    got, counts = _read_rosbags(snap)  # rosbags scans the unindexed last split
    assert got[DATA] == _data_expected(on_disk) and counts[DATA] == on_disk  # metadata_every_s=0: up to date
    n_mcap = 0
    for p in sorted(snap.glob("*.mcap")):
        with open(p, "rb") as fh:
            n_mcap += sum(1 for _, c, _ in make_reader(fh).iter_messages() if c.topic == DATA)
    assert n_mcap == on_disk
    with pytest.warns(R.RecordingWarning, match="vtwin bag repair"):
        B.open_bag(snap).close()
    rep = B.repair(snap)
    assert [f.action for f in rep.files][-1] == "rewritten" and rep.messages_lost_estimate == 0
    assert {f.action for f in rep.files[:-1]} == {"copied"}  # closed splits, every chunk verified
    assert _read_rosbags(rep.output)[0][DATA] == _data_expected(on_disk)
    again = B.repair(rep.output)  # a repaired bag is complete: nothing more to do, nothing written
    assert again.output is None and "nothing to repair" in str(again)


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_file_cut_inside_a_chunk_needs_repair(tmp_path, compression):
    chunk = 16384
    w = _live_bag(tmp_path / "live", 1500, chunk_size_bytes=chunk, compression=compression, metadata_every_s=0)
    try:
        before = w.stats.on_disk[DATA]
        for t, data in _data_expected(3000)[1500:]:  # fill and write one more chunk, then cut into it
            w.write(DATA, data, t)
            if w.stats.on_disk[DATA] > before:
                break
        after = w.stats.on_disk[DATA]
        snap = _snapshot(w.path, tmp_path / "snap")
    finally:
        w.close()
    f = snap / "live_0.mcap"  # a copy keeps the file names
    recs = _records(f)
    assert [op for op, _, _ in recs[-2:]] == [0x0F, 0x02]  # unindexed: DataEnd, Footer
    start, length = max((pos, ln) for op, pos, ln in recs if op == 0x06)  # the last chunk record
    cut = start + int(0.7 * (9 + length))  # 70 % of the last chunk record written
    os.truncate(f, cut)
    chk = B.check_bag(snap)
    assert not chk.readable and chk.files[0].status == "truncated" and "vtwin bag repair" in chk.message
    with pytest.raises(ReaderError, match="magic"):  # rosbags refuses a file without its end
        Reader(snap).open()
    with pytest.raises(Exception):  # so does mcap (no footer: the bytes at the end are not a footer)  # noqa: B017
        with open(f, "rb") as fh:
            list(make_reader(fh).iter_messages())
    with pytest.raises(RecordingError, match="vtwin bag repair"):
        B.open_bag(snap)
    rep = B.repair(snap)
    (fr,) = rep.files
    got, counts = _read_rosbags(rep.output)
    k = len(got[DATA])
    assert got[DATA] == _data_expected(k) and counts[DATA] == k  # a gap-free prefix, bytes equal
    assert before <= k < after  # every complete chunk kept; the cut chunk partly or not at all
    assert fr.messages_salvaged == k - before
    if compression == "none":  # 70 % of an uncompressed chunk holds about 70 % of its messages
        assert fr.messages_salvaged > 0.5 * (after - before)
        # the estimate of what was lost is within a few messages of the truth (record sizes are equal)
        assert abs(fr.messages_lost_estimate - (after - k)) <= 2
    assert fr.messages_salvaged + fr.messages_lost_estimate > 0
    assert "salvaged" in str(rep) and not B.check_bag(rep.output).needs_repair
    assert B.check_bag(snap).needs_repair and f.stat().st_size == cut  # the original as it was


def test_time_going_backwards_is_counted_and_read(tmp_path):
    path = tmp_path / "bag"
    stamps = [10, 20, 15, 30, 5, 40, 40, 35]
    w = B.BagWriter(path, chunk_size_bytes=64, metadata_every_s=0)
    w.add_topic("/a", R.STRING)
    w.add_topic("/b", R.STRING)
    for i, t in enumerate(stamps):
        w.write("/a" if i % 2 == 0 else "/b", R._pack_string(str(i)), t)
    w.write("/b", R._pack_string("x"), 1)
    w.flush()
    s = w.stats
    snap = _snapshot(path, tmp_path / "snap")
    w.close()
    # /a: 10, 15, 5, 40 -> one step back; /b: 20, 30, 40, 35, 1 -> two; any topic: 15, 5, 35, 1 are late
    assert s.backwards == {"/a": 1, "/b": 2} and s.out_of_order == 4
    got, counts = _read_rosbags(path)  # indexed: rosbags orders by log time
    assert counts == {"/a": 4, "/b": 5}
    assert [t for topic in ("/a", "/b") for t, _ in got[topic]] == [5, 10, 15, 40, 1, 20, 30, 35, 40]
    with pytest.raises(ReaderError, match="not in timestamp order"):  # rosbags needs an index for that ...
        _read_rosbags(snap)
    with open(snap / "bag_0.mcap", "rb") as fh:  # ... mcap does not
        assert len(list(make_reader(fh).iter_messages())) == 9
    rep = B.repair(snap)
    assert _read_rosbags(rep.output)[1] == {"/a": 4, "/b": 5}


def test_flush_writes_the_chunk_in_progress(tmp_path):
    w = _live_bag(tmp_path / "live", 10, metadata_every_s=3600)  # default 1 MiB chunks: nothing written yet
    try:
        assert w.stats.on_disk[DATA] == 0 and w.stats.messages_written == 11
        w.flush()
        snap = _snapshot(w.path, tmp_path / "snap")
    finally:
        w.close()
    got, counts = _read_rosbags(snap)
    # the first chunk brings the topics: metadata.yaml is rewritten at once despite metadata_every_s
    assert got[DATA] == _data_expected(10) and counts[DATA] == 10


def test_errors_are_clear(tmp_path):
    path = tmp_path / "bag"
    with B.BagWriter(path) as w:
        assert w.directory == w.path == path
        w.add_topic("/a", R.STRING)
        good = R._pack_string("x")
        cases = [
            (lambda: w.write("/nope", good, 0), "not declared; call add_topic"),
            (lambda: w.write("/a", "text", 0), "must be the serialised message as bytes"),
            (lambda: w.write("/a", np.zeros(8, np.uint8), 0), "must be the serialised message as bytes"),
            (lambda: w.write("/a", b"\x01\x02\x03\x04", 0), "not a CDR message"),
            (lambda: w.write("/a", b"", 0), "not a CDR message"),
            (lambda: w.write("/a", good, 1.5), "integer number of nanoseconds"),
            (lambda: w.write("/a", good, -1), "outside 0"),
            (lambda: w.write("/a", good, 2**63), "outside 0"),
            (lambda: w.write("/a", good, 0, publish_time_ns="now"), "integer number of nanoseconds"),
            (lambda: w.add_topic("/a", R.STRING), "declared already"),
            (lambda: w.add_topic("relative", R.STRING), "absolute ROS topic name"),
            (lambda: w.add_topic("/x//y", R.STRING), "absolute ROS topic name"),
            (lambda: w.add_topic("/x", "std_msgs/String"), "pkg/msg/Type"),
            (lambda: w.add_topic("/x", "nosuch_msgs/msg/X"), "no message definition"),
            (lambda: w.add_topic("/x", R.STRING, qos_profiles="reliable"), "qos_profiles must be a list"),
            (lambda: w.add_topic("/x", R.STRING, qos_profiles=[{"depth": 1}]), "incomplete"),
            (lambda: w.set_custom_data("complete", "true"), "kept by the writer"),
        ]
        for fn, msg in cases:
            with pytest.raises(RecordingError, match=msg):
                fn()
        w.write("/a", bytearray(good), np.int64(5))  # bytearray and numpy integers are fine
        w.add_topic("/x", R.STRING, qos_profiles=B.default_qos(), msgdef="string data\n")
        assert w.stats.messages_written == 1
    with pytest.raises(RecordingError, match="closed"):
        w.write("/a", good, 0)
    with pytest.raises(RecordingError, match="not empty: pass overwrite=True"):
        B.BagWriter(path)
    with pytest.raises(RecordingError, match="without .mcap"):
        B.BagWriter(tmp_path / "x.mcap")
    with pytest.raises(RecordingError, match="compression"):
        B.BagWriter(tmp_path / "y", compression="gzip")
    with pytest.raises(RecordingError, match="chunk_size_bytes"):
        B.BagWriter(tmp_path / "y", chunk_size_bytes=0)
    with pytest.raises(RecordingError, match="max_file_duration_s"):
        B.BagWriter(tmp_path / "y", max_file_duration_s=float("nan"))
    (tmp_path / "notabag").mkdir()
    (tmp_path / "notabag" / "thesis.tex").write_text("x")
    with pytest.raises(RecordingError, match="not a bag"):
        B.BagWriter(tmp_path / "notabag", overwrite=True)
    assert (tmp_path / "notabag" / "thesis.tex").exists()
    with B.BagWriter(path, overwrite=True) as w2:  # replacing a bag is fine
        w2.add_topic("/b", R.STRING)
    assert _read_rosbags(path)[1] == {"/b": 0}
    with pytest.raises(RecordingError, match="not a bag directory"):
        B.repair(tmp_path / "missing")


def test_repair_of_a_rosbags_written_recording(tmp_path):
    """Foreign layout (rosbags: schemas and channels inside the first chunk), cut inside a later chunk."""
    path = tmp_path / "run"
    n = 3000
    t = np.arange(n) / 20.0
    rng = np.random.default_rng(3)
    with R.RecordingWriter(path, vessel_yaml="schema: vessel/1\nname: box\n", trial={"kind": "live"},
                           points=["bow"], probes={"wp": (1.0, 2.0)}) as w:
        w.write_chunk(t, pose6=rng.normal(size=(n, 6)) * 0.1, twist6=rng.normal(size=(n, 6)),
                      imu={"bow": (rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))},
                      probes={"wp": rng.normal(size=n)})
    (f,) = path.glob("*.mcap")
    chunks = [(pos, ln) for op, pos, ln in _records(f) if op == 0x06]
    assert len(chunks) >= 2
    os.truncate(f, chunks[-1][0] + (9 + chunks[-1][1]) // 2)  # half of the last (uncompressed) chunk
    with pytest.raises(RecordingError, match="not a readable recording"):
        R.read_recording(path)
    rep = B.repair(path)
    assert rep.files[0].action == "rewritten" and rep.files[0].messages_salvaged > 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", R.RecordingWarning)
        rec = R.read_recording(rep.output)
    k = len(rec.pose[0])
    # a prefix of the samples, nothing reordered (1e-9 s: stamps are whole nanoseconds)
    np.testing.assert_allclose(rec.pose[0], t[:k], rtol=0, atol=1e-9)
    assert 0.5 * n < k < n and rec.vessel_yaml.startswith("schema: vessel/1") and rec.trial == {"kind": "live"}
    assert len(rec.imu["bow"][0]) >= k - 1 and len(rec.probes["wp"][0]) >= k - 1  # written per sample, interleaved


# --------------------------------------------------------------------------------------------- damaged bags
# issue 16, items 1, 4, 5: a repair never deletes or changes the original, recovers what is recoverable and
# verifies what it kept by reading every message back


def _closed_bag(path, n=3000, compression="zstd"):
    w = B.BagWriter(path, chunk_size_bytes=8192, compression=compression, metadata_every_s=0)
    w.add_topic(T.DESCRIPTION, R.STRING, latched=True)
    w.add_topic(DATA, R.STRING)
    w.write(T.DESCRIPTION, R._pack_string("description"), 0)
    for t, data in _data_expected(n):
        w.write(DATA, data, t)
    w.close()
    (f,) = path.glob("*.mcap")
    return f


def test_repair_recovers_a_bag_whose_first_bytes_are_damaged(tmp_path, figures):
    """The issue's probe: four 0xff bytes over the MCAP magic. It used to delete the file and report
    "0 messages kept, about 0 lost"; every message is recoverable."""
    f = _closed_bag(tmp_path / "rec")
    with open(f, "r+b") as fh:
        fh.write(b"\xff\xff\xff\xff")
    before = _digests(f.parent)
    chk = B.check_bag(f.parent)
    assert chk.needs_repair and chk.files[0].status == "invalid"
    rep = B.repair(f.parent)
    assert _digests(f.parent) == before  # nothing deleted, nothing rewritten
    got, counts = _read_rosbags(rep.output)
    assert got[DATA] == _data_expected(3000) and counts[T.DESCRIPTION] == 1
    assert rep.messages_kept == rep.verified_messages == 3001 and rep.messages_lost_estimate == 0
    assert "damaged MCAP magic" in str(rep) and "the original is unchanged" in str(rep)
    figures.update(probe="bag repair: 4 bytes 0xff over the MCAP magic", written=3001, kept=rep.messages_kept,
                   lost_estimate=rep.messages_lost_estimate, original_changed=False)


@pytest.mark.parametrize("where", ["middle", "header"])
def test_repair_verifies_what_it_keeps_after_flipped_bytes(tmp_path, where, figures):
    """200 flipped bytes in the middle of a closed bag, or one flipped byte of its header record: the
    repair used to say "kept, 0 lost" and every reader then failed. The copy is read back message by message;
    what was lost is counted, the rest is a verified subset of what was written."""
    f = _closed_bag(tmp_path / "rec", compression="none")
    data = bytearray(f.read_bytes())
    at = len(data) // 2 if where == "middle" else 12  # inside the header record's length field
    span = 200 if where == "middle" else 1
    for k in range(at, at + span):
        data[k] ^= 0xFF
    f.write_bytes(bytes(data))
    before = _digests(f.parent)
    rep = B.repair(f.parent)
    assert _digests(f.parent) == before
    got, counts = _read_rosbags(rep.output)  # readable: every message decodes
    want = dict(_data_expected(3000))
    assert all(want.get(t) == d for t, d in got[DATA])  # nothing kept that was not written
    assert rep.verified_messages == rep.messages_kept == len(got[DATA]) + counts.get(T.DESCRIPTION, 0)
    figures.update(probe=f"bag repair: {span} flipped byte(s) in the {where}", written=3001,
                   kept=rep.messages_kept, lost=3001 - rep.messages_kept, lost_estimate=rep.messages_lost_estimate,
                   read_back=rep.verified_messages, original_changed=False)
    if where == "middle":  # one or two 8 KiB chunks fail their CRC: dropped, counted, the rest kept
        assert 3000 - 400 < len(got[DATA]) < 3000 and rep.messages_lost_estimate > 0
        assert "failing its size/CRC check" in str(rep) or "damaged" in str(rep)
    else:  # the header record is rewritten; the data are intact
        assert len(got[DATA]) == 3000


def test_repair_never_overwrites_an_existing_output_and_reads_garbage_metadata(tmp_path):
    f = _closed_bag(tmp_path / "rec")
    os.truncate(f, f.stat().st_size - 100)  # cut in the summary: needs repair
    (f.parent / "metadata.yaml").write_bytes(b"\xff\xfe garbage \x00\x01")  # not even UTF-8 (was a traceback)
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "keep.txt").write_text("mine")
    with pytest.raises(RecordingError, match="taken exists"):
        B.repair(f.parent, taken)
    assert (taken / "keep.txt").read_text() == "mine"
    before = _digests(f.parent)
    rep = B.repair(f.parent)
    assert _digests(f.parent) == before and rep.metadata_rewritten
    assert Path(rep.output).name == "rec.repaired" and _read_rosbags(rep.output)[1][DATA] == 3000
    assert Path(B.repair(f.parent).output).name == "rec.repaired-2"  # a second repair: a new directory


def test_bag_repair_cli_says_where_the_copy_is_and_exits_2_on_bad_input(tmp_path, capsys):
    from vtwin_bringup.cli import main

    f = _closed_bag(tmp_path / "rec")
    os.truncate(f, f.stat().st_size - 100)
    assert main(["bag", "repair", str(f.parent), "--out", str(tmp_path / "fixed")]) == 0
    out = capsys.readouterr().out
    assert f"repaired copy written to {tmp_path / 'fixed'}" in out and "read back" in out
    assert main(["bag", "repair", str(f.parent), "--out", str(tmp_path / "fixed")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists" in err[0]
