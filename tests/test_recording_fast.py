"""The compiled per-topic MCAP path (vtwin_recording.mcap_fast) reads exactly what iterating rosbags reads.

Each recording is read twice, once through the fast path and once with it switched off (the rosbags
message iterator, the reader's only path before), and every field of the two ``Recording`` objects
must be identical: samples bit for bit (NaNs included), defects, notes, metadata.  The recordings are
the kinds users bring: ours (several MCAP chunks; zstd chunks), another writer's (truthgen's), a
foreign bag with stamps going back and frame ids of another size (per-message decoding), log times
written out of order, and an interrupted recording.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from test_recording import FS, POINTS, PROBES, TRIAL, VESSEL, _pose_msg, _raw_bag, _signals, _string, _write
from vtwin_recording import mcap_fast
from vtwin_recording import recording as R
from vtwin_recording import topics as T


def _same(x, y) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        x, y = np.asarray(x), np.asarray(y)
        return x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
    if isinstance(x, (tuple, list)):
        return type(x) is type(y) and len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    return x == y


def _read_both(path, monkeypatch):
    with warnings.catch_warnings(record=True) as w_fast:
        warnings.simplefilter("always")
        fast = R.read_recording(path)
    with monkeypatch.context() as m:
        m.setattr(R, "messages_by_topic", lambda *a, **k: None)
        with warnings.catch_warnings(record=True) as w_slow:
            warnings.simplefilter("always")
            slow = R.read_recording(path)
    return fast, slow, [str(w.message) for w in w_fast], [str(w.message) for w in w_slow]


def _check(path, monkeypatch, *, fast_path_taken=True):
    _, reader = R.open_reader(path)
    try:
        got = mcap_fast.messages_by_topic(reader, [T.POSE, T.TRIAL])
    finally:
        reader.close()
    assert (got is not None) == fast_path_taken
    fast, slow, wf, ws = _read_both(path, monkeypatch)
    for f in dataclasses.fields(fast):
        assert _same(getattr(fast, f.name), getattr(slow, f.name)), f.name
    assert wf == ws
    return fast


def test_our_recording_several_chunks(tmp_path, monkeypatch):
    t, pose, *_ = _write(tmp_path / "ours", chunks=(7, 3000, 1, 2500))
    rec = _check(tmp_path / "ours", monkeypatch)
    np.testing.assert_array_equal(rec.pose[1][:, :3], pose[:, :3])
    _, reader = R.open_reader(tmp_path / "ours")
    try:
        assert len(reader.storage.storages[0].chunks) >= 3  # the case the per-chunk merge is for
    finally:
        reader.close()


def test_zstd_chunks_and_a_bare_mcap_file(tmp_path, monkeypatch):
    _write(tmp_path / "z", compress=True, chunks=(4000,))
    _check(tmp_path / "z", monkeypatch)
    mcap = next((tmp_path / "z").glob("*.mcap"))
    _check(mcap, monkeypatch)


def test_another_writers_recording(tmp_path, monkeypatch):
    from truthgen import bag

    n = 400
    t = np.arange(n) / FS
    rng = np.random.default_rng(3)
    bag.write(tmp_path / "tg", vessel_yaml=VESSEL, trial=TRIAL, pose=(t, rng.normal(size=(n, 3)),
                                                                          0.1 * rng.normal(size=(n, 3))),
              imu={"bow": (t, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))},
              probes={"wp1": (t, (25.0, 0.0), rng.normal(size=n))})
    _check(tmp_path / "tg", monkeypatch)


def test_foreign_stamps_back_frames_of_another_size_and_log_times_out_of_order(tmp_path, monkeypatch):
    stamps = [0, 100, 200, 150, 300, 300, 250, 400]
    log = [5, 1, 2, 2, 3, 9, 7, 8]  # log times not in write order: rosbags sorts by them, ties kept
    msgs = [(T.TRIAL, 0, _string('{"kind": "live"}'))]
    for k, s in enumerate(stamps):
        frame = "map" if k == 2 else "world"  # another message size: per-message decoding
        msgs.append((T.POSE, 10**9 + log[k], _pose_msg(1_718_000_000 * 10**9 + s * 10**6, float(k), frame)))
    msgs.append((T.TRIAL, 3, _string('{"kind": "second"}')))  # a second /trial: the first is used
    _raw_bag(tmp_path / "f", msgs)
    rec = _check(tmp_path / "f", monkeypatch)
    assert rec.pose[1][:, 0].tolist() == [1.0, 2.0, 3.0, 4.0, 0.0, 6.0, 7.0, 5.0]  # the log-time order
    assert rec.defects[T.POSE]["unexpected_frame_id"] == 1


def test_interrupted_recording(tmp_path, monkeypatch):
    t = np.arange(10) / FS
    pose, twist, imu, probes = _signals(t, np.random.default_rng(4))
    with pytest.raises(KeyboardInterrupt):
        with R.RecordingWriter(tmp_path / "crash", vessel_yaml=VESSEL, trial=TRIAL, points=POINTS,
                               probes=PROBES) as w:
            w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes=probes)
            raise KeyboardInterrupt
    _check(tmp_path / "crash", monkeypatch)


def test_a_damaged_chunk_is_an_error_on_both_paths(tmp_path, monkeypatch):
    """A record length that runs past its chunk (a damaged file): one clear error, not a crash; rosbags
    skips the rest of such a chunk silently, so there /trial goes missing and that is the error."""
    _write(tmp_path / "c", chunks=(3000,))
    _, reader = R.open_reader(tmp_path / "c")
    try:
        x = reader.storage.storages[0].chunks[0]
    finally:
        reader.close()
    first_record = x.chunk_start_offset + 9 + 40 + len(x.compression)
    mcap = next((tmp_path / "c").glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    data[first_record + 1:first_record + 9] = (10**9).to_bytes(8, "little")
    mcap.write_bytes(bytes(data))
    with pytest.raises(R.RecordingError, match="malformed record in the chunk at offset"):
        R.read_recording(tmp_path / "c")
    with monkeypatch.context() as m:
        m.setattr(R, "messages_by_topic", lambda *a, **k: None)
        with pytest.raises(R.RecordingError, match="/trial has no readable message"):
            R.read_recording(tmp_path / "c")


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_the_recorder_nodes_own_writer(tmp_path, monkeypatch, compression):
    """vtwin_recording.bag.BagWriter (what the recorder node writes: its own chunking, message indexes and
    summary, a topic appearing mid-recording), each chunk compression it offers."""
    from test_bag import _write_schema_bag

    _write_schema_bag(tmp_path / "b", n=5000, compression=compression, chunk_size_bytes=64 * 1024)
    _check(tmp_path / "b", monkeypatch)


def test_a_split_recording_takes_the_rosbags_path(tmp_path, monkeypatch):
    """Several storage files: the fast path declines (rosbags chains the files) and the result is the same."""
    from test_bag import _write_schema_bag

    _write_schema_bag(tmp_path / "s", n=5000, max_file_duration_s=60.0)
    assert len(list((tmp_path / "s").glob("*.mcap"))) >= 2
    _check(tmp_path / "s", monkeypatch, fast_path_taken=False)
