"""recording/1 rosbag2 recordings: writer, reader, CDR packing, schema errors (vtwin_recording.recording)."""

from __future__ import annotations

import json
import time
import warnings

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from vtwin_recording import recording as R
from vtwin_recording import topics as T
from vtwin.base.errors import RecordingError

with warnings.catch_warnings():  # mcap_ros2 0.6 warns about its own deprecated ROS 1 import
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

TS = R.typestore()
M = TS.types
POINTS = ["P1_main_crane_rest", "bow"]
PROBES = {"wp_fwd": (50.0, 0.0), "wp_port": (-3.5, 20.25)}
VESSEL = "schema: vessel/1\nname: box\n"
TRIAL = {"kind": "irregular", "hs_m": 2.5, "tp_s": 9.0, "gamma": 3.3, "heading_deg": -30.0, "seed": 7}
FS = 20.0


def _rot(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _rot_q(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _signals(t, rng):
    """Motions with negative angles, one excursion of pitch to -80 deg, NaN axes and unknown orientation."""
    n = len(t)
    pose = np.column_stack([np.sin(t), -2 * np.cos(t), 0.3 * np.sin(2 * t), -0.4 * np.sin(0.7 * t),
                            np.deg2rad(-80.0) * np.sin(0.35 * t) ** 2, 0.9 * np.cos(0.3 * t) - 0.2])
    pose[n // 3, 3:] = np.nan  # orientation unknown for one sample: IMU orientation_covariance[0] = -1
    twist = rng.normal(size=(n, 6))
    imu = {}
    for k, p in enumerate(POINTS):
        f = rng.normal(size=(n, 3)) + [0.0, 0.0, 9.81]
        w = rng.normal(scale=0.1, size=(n, 3))
        if k == 1:
            f[:, 0] = np.nan  # surge axis of the bow IMU not measured
            w[:] = np.nan  # no gyro at the bow: angular_velocity_covariance[0] = -1
        imu[p] = (f, w)
    probes = {name: rng.normal(size=n) for name in PROBES}
    return pose, twist, imu, probes


def _write(path, *, chunks=(7, 120, 1, 52), start_time_ns=0, trial=TRIAL, seed=0, **kw):
    """Write chunks of consecutive samples; returns the concatenated inputs."""
    rng = np.random.default_rng(seed)
    parts = []
    with R.RecordingWriter(path, vessel_yaml=VESSEL, trial=trial, points=POINTS, probes=PROBES,
                           start_time_ns=start_time_ns, **kw) as w:
        k = 0
        for m in chunks:
            t = np.arange(k, k + m) / FS
            pose, twist, imu, probes = _signals(t, rng)
            w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes=probes)
            parts.append((t, pose, twist, imu, probes))
            k += m
    cat = np.concatenate
    return (cat([p[0] for p in parts]), cat([p[1] for p in parts]), cat([p[2] for p in parts]),
            {q: (cat([p[3][q][0] for p in parts]), cat([p[3][q][1] for p in parts])) for q in POINTS},
            {q: cat([p[4][q] for p in parts]) for q in PROBES})


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "run1"
    return path, _write(path)


def _raw_bag(path, msgs):
    """A bag written directly with rosbags (foreign recordings): msgs = [(topic, stamp_ns, message)]."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, stamp, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msg.__msgtype__, typestore=TS)
            w.write(conns[topic], stamp, TS.serialize_cdr(msg, msg.__msgtype__))


def _string(text):
    return M["std_msgs/msg/String"](data=text)


def _pose_msg(stamp_ns, x, frame="world", q=(0.0, 0.0, 0.0, 1.0)):
    h = M["std_msgs/msg/Header"](stamp=M["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                                         nanosec=stamp_ns % 10**9), frame_id=frame)
    pose = M["geometry_msgs/msg/Pose"](position=M["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
                                       orientation=M["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))
    return M["geometry_msgs/msg/PoseStamped"](header=h, pose=pose)


# ---------------------------------------------------------------------------------------------


def test_quaternion_matches_rz_ry_rx_and_inverts():
    rng = np.random.default_rng(1)
    rpy = np.column_stack([rng.uniform(-np.pi, np.pi, 400), rng.uniform(-1.4, 1.4, 400),
                           rng.uniform(-np.pi, np.pi, 400)])
    rpy[:6] = [[-0.3, np.deg2rad(80.0), -2.0], [0.2, np.deg2rad(-80.0), 3.0], [-1e-9, np.deg2rad(-89.0), -1e-9],
               [0.0, 0.0, 0.0], [-0.1, -0.2, -0.3], [0.4, np.deg2rad(79.9), -0.5]]
    q = R.quaternion_from_rpy(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-15)  # unit to rounding
    for a, qa in zip(rpy[:40], q[:40]):
        # 1e-15: products of a few rounded trig values
        np.testing.assert_allclose(_rot_q(qa), _rot(*a), rtol=0, atol=1e-15)
    # yaw 90 deg about +z (bow to port, REP 103): q = (0, 0, sin 45, cos 45)
    np.testing.assert_allclose(R.quaternion_from_rpy(0.0, 0.0, np.pi / 2), [0, 0, np.sqrt(0.5), np.sqrt(0.5)],
                               atol=1e-16)
    back = R.rpy_from_quaternion(q)
    err = np.abs(back - rpy)
    # 1e-14 rad: a few ulps of trig, amplified by 1/cos(pitch) <= 57 at 89 deg (measured <= 2e-15 up to 80 deg)
    assert err[:, 1].max() < 1e-14 and err[np.abs(rpy[:, 1]) < np.deg2rad(80.01)].max() < 1e-14
    assert err[2, [0, 2]].max() < 1e-12  # 89 deg pitch: roll/yaw conditioning 1/cos(89) = 57
    # q and -q are the same rotation; a non-unit quaternion is normalised
    np.testing.assert_allclose(R.rpy_from_quaternion(-3.0 * q[:6]), rpy[:6], atol=1e-12)


@pytest.mark.parametrize("frame", ["", "w", "world", "P1_main_crane_rest", "abcdefgh", "abcdefghi"])
def test_packing_is_byte_identical_to_serialize_cdr(frame):
    rng = np.random.default_rng(2)
    stamps = np.array([0, 1, 999_999_999, 1_700_000_000_123_456_789], dtype=np.int64)
    sec, nsec = stamps // 10**9, stamps % 10**9
    Tm, H = M["builtin_interfaces/msg/Time"], M["std_msgs/msg/Header"]
    V3, Q, P = M["geometry_msgs/msg/Vector3"], M["geometry_msgs/msg/Quaternion"], M["geometry_msgs/msg/Point"]

    def h(i):
        return H(stamp=Tm(sec=int(sec[i]), nanosec=int(nsec[i])), frame_id=frame)

    def ref(i, t, r):
        if t == R.POSE_STAMPED:
            return M[t](header=h(i), pose=M["geometry_msgs/msg/Pose"](position=P(x=r[0], y=r[1], z=r[2]),
                                                                      orientation=Q(x=r[3], y=r[4], z=r[5], w=r[6])))
        if t == R.TWIST_STAMPED:
            return M[t](header=h(i), twist=M["geometry_msgs/msg/Twist"](linear=V3(x=r[0], y=r[1], z=r[2]),
                                                                        angular=V3(x=r[3], y=r[4], z=r[5])))
        if t == R.POINT_STAMPED:
            return M[t](header=h(i), point=P(x=r[0], y=r[1], z=r[2]))
        return M[t](header=h(i), orientation=Q(x=r[0], y=r[1], z=r[2], w=r[3]), orientation_covariance=r[4:13],
                    angular_velocity=V3(x=r[13], y=r[14], z=r[15]), angular_velocity_covariance=r[16:25],
                    linear_acceleration=V3(x=r[25], y=r[26], z=r[27]), linear_acceleration_covariance=r[28:37])

    for t, k in R._N_F64.items():
        v = rng.normal(size=(len(stamps), k))
        v[1, ::3] = np.nan
        buf, size = R._pack_stamped(frame, sec, nsec, v)
        for i in range(len(stamps)):
            assert bytes(buf[i * size:(i + 1) * size]) == bytes(TS.serialize_cdr(ref(i, t, v[i]), t)), (t, i)
        # ... and the reader's fast and per-message paths decode them back exactly
        datas = [bytes(buf[i * size:(i + 1) * size]) for i in range(len(stamps))]
        s, fr, back = R._decode_stamped(datas, k, "/x")
        np.testing.assert_array_equal(s, stamps)
        np.testing.assert_array_equal(back, v)
        assert fr == [frame] * len(stamps)
        s2, _, back2 = R._decode_stamped(datas + [datas[0] + b"\x00\x00"], k, "/x")  # sizes differ: slow path
        np.testing.assert_array_equal(back2[:-1], v)
        np.testing.assert_array_equal(s2[:-1], stamps)
    cbuf, csize = R.pack_clock(sec, nsec)
    for i in range(len(stamps)):
        ref_clock = M[R.CLOCK](clock=Tm(sec=int(sec[i]), nanosec=int(nsec[i])))
        assert bytes(cbuf[i * csize:(i + 1) * csize]) == bytes(TS.serialize_cdr(ref_clock, R.CLOCK))
    for text in ["", "a", "name: box\nµ", VESSEL]:
        assert R._pack_string(text) == bytes(TS.serialize_cdr(_string(text), R.STRING))


def test_diagnostic_array_bytes_are_those_of_the_reference_serialiser():
    """The monitor publishes /diagnostics as bytes it packs itself (issue 16, latency): byte for byte the
    CDR of rosbags' serialiser (which zeroes the padding), for odd string lengths, non-ASCII text,
    empty values and every level."""
    Tm = M["builtin_interfaces/msg/Time"]
    Hd = M["std_msgs/msg/Header"]
    St, KV = M["diagnostic_msgs/msg/DiagnosticStatus"], M["diagnostic_msgs/msg/KeyValue"]
    statuses = [(i % 4, f"motion_monitor/mode/crit/P{i}" + "\u00b5" * (i % 3), "warming up; " * (i % 4),
                 "wtiv" if i % 2 else "", [(f"k{j}" * (j + i % 2), str(0.5 * j)) for j in range(i % 5)],
                 [(f"static{j}", "s" * (i + j)) for j in range(i % 3)]) for i in range(23)]
    for stamp_ns, frame in ((0, ""), (1_234_567_890_123, "w"), (17 * 10**9 + 1, "world")):
        ref = M["diagnostic_msgs/msg/DiagnosticArray"](
            header=Hd(stamp=Tm(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame),
            status=[St(level=lv, name=n, message=m, hardware_id=h,
                       values=[KV(key=k, value=v) for k, v in [*vals, *tail]])
                    for lv, n, m, h, vals, tail in statuses])
        want = bytes(TS.serialize_cdr(ref, "diagnostic_msgs/msg/DiagnosticArray"))
        # the same values given whole, or with a tail serialised beforehand (KeyValues)
        assert R.diagnostic_array_message(stamp_ns, [(lv, n, m, h, [*v, *tl]) for lv, n, m, h, v, tl in statuses],
                                          frame) == want
        assert R.diagnostic_array_message(stamp_ns, [(lv, n, m, h, v, R.KeyValues(tl))
                                                     for lv, n, m, h, v, tl in statuses], frame) == want
    assert R.diagnostic_array_message(5, [], "") == bytes(TS.serialize_cdr(
        M["diagnostic_msgs/msg/DiagnosticArray"](header=Hd(stamp=Tm(sec=0, nanosec=5), frame_id=""), status=[]),
        "diagnostic_msgs/msg/DiagnosticArray"))


def test_round_trip_every_field(written):
    path, (t, pose, twist, imu, probes) = written
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean recording reads without any warning
        rec = R.read_recording(path)
    assert rec.vessel_yaml == VESSEL and rec.trial == TRIAL and rec.heading_convention == "going_towards"
    assert rec.start_time_ns == 0
    tp, p6 = rec.pose
    # stamps are integer ns: t comes back within the 0.5 ns quantisation of header.stamp
    np.testing.assert_allclose(tp, t, rtol=0, atol=0.5e-9)
    np.testing.assert_array_equal(p6[:, :3], pose[:, :3])  # positions: float64 bit-exact
    # angles via the quaternion: a few ulps of trig amplified by 1/cos(80 deg) = 5.8
    np.testing.assert_allclose(p6[:, 3:], pose[:, 3:], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(np.isnan(p6[:, 3:]), np.isnan(pose[:, 3:]))  # unknown orientation stays NaN
    assert np.nanmax(np.abs(pose[:, 4])) > np.deg2rad(79.9)  # the pitch excursion really reached ~80 deg
    np.testing.assert_array_equal(rec.twist[1], twist)
    np.testing.assert_array_equal(rec.twist[0], tp)
    assert set(rec.imu) == set(POINTS) and set(rec.probes) == set(PROBES)
    for p in POINTS:
        ti, f, w = rec.imu[p]
        np.testing.assert_array_equal(ti, tp)
        np.testing.assert_array_equal(f, imu[p][0])  # NaN axes preserved (assert_array_equal: NaN == NaN)
        np.testing.assert_array_equal(w, imu[p][1])
        # orientation in the IMU = the pose orientation; NaN where the message says unknown
        np.testing.assert_allclose(rec.imu_rpy[p], pose[:, 3:], rtol=0, atol=1e-14)
    assert np.isnan(rec.imu["bow"][2]).all() and np.isnan(rec.imu["bow"][1][:, 0]).all()
    for name, xy in PROBES.items():
        tw, pxy, eta = rec.probes[name]
        np.testing.assert_array_equal(tw, tp)
        np.testing.assert_array_equal(pxy, xy)
        np.testing.assert_array_equal(eta, probes[name])
    # NaN counts per topic: the NaN orientation rows, the unmeasured bow axes, nothing else
    n_unknown = int(np.isnan(pose[:, 3]).sum())
    assert n_unknown == 4  # one per chunk
    n = len(t)
    assert rec.defects == {T.POSE: {"nan_values": 4 * n_unknown, "nan_messages": n_unknown},
                           T.point_imu("bow"): {"nan_values": 4 * n, "nan_messages": n}}


def test_epoch_start_and_heading_convention(tmp_path):
    t0 = 1_718_000_000_123_456_789
    trial = {"kind": "regular", "amplitude_m": 1.0, "period_s": 8.0, "heading_deg": 150.0,
             "heading_convention": "coming_from"}
    path = tmp_path / "epoch"
    t, pose, *_ = _write(path, chunks=(30,), start_time_ns=t0, trial=trial, with_twist=False, with_clock=False)
    rec = R.read_recording(path)
    assert rec.heading_convention == "coming_from" and rec.trial["heading_deg"] == 150.0  # reported, not converted
    assert rec.start_time_ns == t0 and rec.twist is None
    np.testing.assert_allclose(rec.pose[0], t, rtol=0, atol=0.5e-9)  # ns quantisation, no epoch round-off
    info = R.recording_info(path)
    assert T.TWIST not in info["topics"] and T.CLOCK not in info["topics"]
    assert info["start_time_ns"] == t0 and info["custom_data"]["start_time_ns"] == str(t0)
    # the bare .mcap file (no metadata.yaml) reads the same, start time from the MCAP metadata record
    bare = R.read_recording(path / "epoch.mcap")
    assert bare.start_time_ns == t0
    np.testing.assert_array_equal(bare.pose[1], rec.pose[1])


def test_metadata_yaml_lists_topics(written):
    path, (t, *_) = written
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["run1.mcap"] and (path / "run1.mcap").is_file()
    n = len(t)
    want = {T.DESCRIPTION: (R.STRING, 1), T.TRIAL: (R.STRING, 1), T.CLOCK: (R.CLOCK, n),
            T.POSE: (R.POSE_STAMPED, n), T.TWIST: (R.TWIST_STAMPED, n)}
    want |= {T.point_imu(p): (R.IMU, n) for p in POINTS} | {T.wave_probe(p): (R.POINT_STAMPED, n) for p in PROBES}
    got = {x["topic_metadata"]["name"]: (x["topic_metadata"]["type"], x["message_count"])
           for x in meta["topics_with_message_count"]}
    assert got == want
    assert meta["message_count"] == sum(c for _, c in want.values())
    assert meta["duration"]["nanoseconds"] == round((n - 1) / FS * 1e9)
    assert meta["custom_data"]["schema"] == "recording/1" and meta["custom_data"]["complete"] == "true"
    desc = next(x for x in meta["topics_with_message_count"] if x["topic_metadata"]["name"] == T.TRIAL)
    assert desc["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    info = R.recording_info(path)
    assert {k: (v["type"], v["count"]) for k, v in info["topics"].items()} == want
    assert info["duration_s"] == pytest.approx((n - 1) / FS, abs=1e-9)  # ns stamps
    assert info["message_count"] == meta["message_count"] and info["storage"] == "mcap"


def test_independent_reader_mcap_ros2(written):
    """The .mcap decodes with mcap + mcap_ros2 (schemas from the file, no rosbags involved)."""
    path, (t, pose, twist, imu, probes) = written
    msgs = list(read_ros2_messages(str(path / "run1.mcap")))
    assert msgs[0].channel.topic == T.DESCRIPTION and msgs[0].ros_msg.data == VESSEL  # first message
    assert json.loads(next(m for m in msgs if m.channel.topic == T.TRIAL).ros_msg.data) == TRIAL
    by = {}
    for m in msgs:
        by.setdefault(m.channel.topic, []).append(m.ros_msg)
    poses = by[T.POSE]
    assert len(poses) == len(t) and poses[5].header.frame_id == "world"
    got = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in poses])
    np.testing.assert_array_equal(got, pose[:, :3])
    q = np.array([[m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w]
                  for m in poses])
    ok = np.isfinite(pose[:, 3])
    for qi, a in zip(q[ok][::17], pose[ok][::17, 3:]):
        np.testing.assert_allclose(_rot_q(qi), _rot(*a), atol=1e-15)  # rounding of a few products
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in poses])
    np.testing.assert_array_equal(stamps, np.rint(t * 1e9).astype(np.int64))
    clock = by[T.CLOCK]
    assert [c.clock.sec * 10**9 + c.clock.nanosec for c in clock] == stamps.tolist()
    np.testing.assert_array_equal([[m.twist.angular.x, m.twist.angular.y, m.twist.angular.z] for m in by[T.TWIST]],
                                  twist[:, 3:])
    bow = by[T.point_imu("bow")]
    assert bow[0].header.frame_id == "bow"
    f = np.array([[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in bow])
    np.testing.assert_array_equal(f, imu["bow"][0])  # NaN surge axis preserved
    assert all(m.angular_velocity_covariance[0] == -1.0 for m in bow)  # no gyro
    assert all(np.isnan(m.angular_velocity.x) for m in bow)
    o_cov = np.array([m.orientation_covariance[0] for m in by[T.point_imu(POINTS[0])]])
    np.testing.assert_array_equal(o_cov == -1.0, ~ok)  # unknown orientation <=> covariance[0] = -1
    pts = by[T.wave_probe("wp_port")]
    assert pts[3].header.frame_id == "world" and (pts[3].point.x, pts[3].point.y) == PROBES["wp_port"]
    np.testing.assert_array_equal([m.point.z for m in pts], probes["wp_port"])


def test_topics_filter_and_compression(tmp_path):
    path = tmp_path / "z"
    t, pose, _, _, probes = _write(path, chunks=(40,), compress=True)
    rec = R.read_recording(path, topics=[T.wave_probe("wp_fwd")])
    assert rec.pose is None and rec.imu == {} and list(rec.probes) == ["wp_fwd"]
    np.testing.assert_array_equal(rec.probes["wp_fwd"][2], probes["wp_fwd"])
    assert rec.trial == TRIAL  # /trial and /vessel/description are always read
    assert len(list(read_ros2_messages(str(path / "z.mcap"), topics=[T.POSE]))) == 40  # zstd chunks decode
    with pytest.raises(RecordingError, match="not recorded: /waves/nope/elevation"):
        R.read_recording(path, topics=[T.wave_probe("nope")])


def test_writer_errors(tmp_path, written):
    path, _ = written
    kw = dict(vessel_yaml=VESSEL, trial=TRIAL, points=POINTS, probes=PROBES)
    with pytest.raises(RecordingError, match="exists already.*overwrite=True.*--out"):
        R.RecordingWriter(path, **kw)
    with pytest.raises(RecordingError, match="directory name without .mcap"):
        R.RecordingWriter(tmp_path / "x.mcap", **kw)
    with pytest.raises(RecordingError, match="kind 'wavy'"):
        R.RecordingWriter(tmp_path / "a", **(kw | {"trial": {"kind": "wavy"}}))
    with pytest.raises(RecordingError, match="heading_convention 'from'"):
        R.RecordingWriter(tmp_path / "a", **(kw | {"trial": {"kind": "live", "heading_convention": "from"}}))
    with pytest.raises(RecordingError, match="point name 'crane 1'"):
        R.RecordingWriter(tmp_path / "a", **(kw | {"points": ["crane 1"]}))
    with pytest.raises(RecordingError, match="probe 'wp'.*two finite"):
        R.RecordingWriter(tmp_path / "a", **(kw | {"probes": {"wp": (1.0,)}}))
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("precious")
    with pytest.raises(RecordingError, match="not a recording.*refusing"):
        R.RecordingWriter(foreign, overwrite=True, **kw)
    assert (foreign / "keep.txt").exists()

    out = tmp_path / "w"
    rng = np.random.default_rng(3)
    t = np.arange(5) / FS
    pose, twist, imu, probes = _signals(t, rng)
    with R.RecordingWriter(out, **kw) as w:
        with pytest.raises(RecordingError, match=r"pose6 must have shape \(5, 6\)"):
            w.write_chunk(t, pose6=pose[:, :5], twist6=twist, imu=imu, probes=probes)
        with pytest.raises(RecordingError, match="twist6 is required"):
            w.write_chunk(t, pose6=pose, imu=imu, probes=probes)
        with pytest.raises(RecordingError, match="exactly the declared points"):
            w.write_chunk(t, pose6=pose, twist6=twist, imu={"bow": imu["bow"]}, probes=probes)
        with pytest.raises(RecordingError, match="exactly the declared probes"):
            w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes={})
        w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes=probes)
        with pytest.raises(RecordingError, match="increase strictly"):  # overlaps the previous chunk
            w.write_chunk(t + 0.1, pose6=pose, twist6=twist, imu=imu, probes=probes)
        with pytest.raises(RecordingError, match="increase strictly"):
            w.write_chunk(t[::-1] + 1.0, pose6=pose, twist6=twist, imu=imu, probes=probes)
    assert len(R.read_recording(out).pose[0]) == 5  # rejected chunks wrote nothing
    R.RecordingWriter(out, overwrite=True, **kw).close()  # overwrite replaces the recording
    assert R.recording_info(out)["topics"][T.POSE]["count"] == 0
    empty = R.read_recording(out)  # a recording without samples still reads (empty arrays)
    assert empty.pose[1].shape == (0, 6) and empty.imu["bow"][1].shape == (0, 3) and empty.defects == {}


def test_interrupted_recording_stays_readable(tmp_path):
    out = tmp_path / "crash"
    t = np.arange(10) / FS
    pose, twist, imu, probes = _signals(t, np.random.default_rng(4))
    with pytest.raises(KeyboardInterrupt):
        with R.RecordingWriter(out, vessel_yaml=VESSEL, trial=TRIAL, points=POINTS, probes=PROBES) as w:
            w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes=probes)
            raise KeyboardInterrupt
    with pytest.warns(R.RecordingWarning, match="interrupted"):
        rec = R.read_recording(out)
    np.testing.assert_array_equal(rec.pose[1][:, :3], pose[:, :3])


def test_reader_errors(tmp_path, written):
    with pytest.raises(RecordingError, match="no such recording"):
        R.read_recording(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RecordingError, match="not a recording.*metadata.yaml"):
        R.read_recording(tmp_path / "empty")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(RecordingError, match="not a recording"):
        R.recording_info(tmp_path / "x.txt")
    (tmp_path / "junk.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
    with pytest.raises(RecordingError, match="not a readable recording"):
        R.read_recording(tmp_path / "junk.mcap")

    pose_msgs = [(T.POSE, k * 50_000_000, _pose_msg(k * 50_000_000, float(k))) for k in range(3)]
    _raw_bag(tmp_path / "no_trial", [(T.DESCRIPTION, 0, _string(VESSEL))] + pose_msgs)
    with pytest.raises(RecordingError, match="/trial is missing"):
        R.read_recording(tmp_path / "no_trial")
    _raw_bag(tmp_path / "no_motion", [(T.TRIAL, 0, _string('{"kind": "live"}')),
                                      (T.CLOCK, 0, M[R.CLOCK](clock=M["builtin_interfaces/msg/Time"](sec=0,
                                                                                                    nanosec=0)))])
    with pytest.raises(RecordingError, match="neither /vessel/pose nor any"):
        R.read_recording(tmp_path / "no_motion")
    wrong = M["geometry_msgs/msg/PointStamped"](header=pose_msgs[0][2].header,
                                                point=M["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0))
    _raw_bag(tmp_path / "wrong_type", [(T.TRIAL, 0, _string('{"kind": "live"}')), (T.POSE, 0, wrong)])
    with pytest.raises(RecordingError, match="/vessel/pose has type geometry_msgs/msg/PointStamped.*PoseStamped"):
        R.read_recording(tmp_path / "wrong_type")
    _raw_bag(tmp_path / "bad_json", [(T.TRIAL, 0, _string("kind: live")), pose_msgs[0]])
    with pytest.raises(RecordingError, match="/trial is not JSON"):
        R.read_recording(tmp_path / "bad_json")
    _raw_bag(tmp_path / "bad_hc", [(T.TRIAL, 0, _string('{"kind": "live", "heading_convention": "to"}')),
                                   pose_msgs[0]])
    with pytest.raises(RecordingError, match="heading_convention 'to'"):
        R.read_recording(tmp_path / "bad_hc")


def test_foreign_recording_non_monotonic_stamps_are_kept(tmp_path):
    """Header stamps going back (log time still ordered), odd frames, no description: read, count, warn."""
    stamps = [0, 100, 200, 150, 300, 300, 250, 400]  # ms: 2 steps back, 1 repeat
    msgs = [(T.TRIAL, 0, _string('{"kind": "live", "vessel": "real"}'))]
    for k, s in enumerate(stamps):
        frame = "map" if k == 2 else "world"  # sizes differ: the per-message decoder is used
        q = (0.0, 0.0, np.sin(0.1 * k), np.cos(0.1 * k))
        msgs.append((T.POSE, 10**9 + k, _pose_msg(1_718_000_000 * 10**9 + s * 10**6, float(k), frame, q)))
    _raw_bag(tmp_path / "live", msgs)
    with pytest.warns(R.RecordingWarning, match="non_monotonic_stamps 2.*repeated_stamps 1.*unexpected_frame_id 1"):
        rec = R.read_recording(tmp_path / "live")
    assert rec.vessel_yaml is None and rec.trial["vessel"] == "real" and rec.imu == {}
    t, p6 = rec.pose
    assert rec.start_time_ns == 1_718_000_000 * 10**9  # earliest stamp: no writer start time recorded
    np.testing.assert_allclose(t, np.array(stamps) / 1e3, rtol=0, atol=0.5e-9)  # recorded order, nothing dropped
    np.testing.assert_array_equal(p6[:, 0], np.arange(len(stamps)))
    np.testing.assert_allclose(p6[:, 5], 0.2 * np.arange(len(stamps)), atol=1e-15)  # yaw = 2 * half angle
    assert rec.defects == {T.POSE: {"non_monotonic_stamps": 2, "repeated_stamps": 1, "unexpected_frame_id": 1}}


def test_foreign_imu_only_recording_honours_unknown_covariance(tmp_path):
    """A real IMU driver: no pose, zeros with covariance[0] = -1 for orientation and gyro -> NaN."""
    Tm, H = M["builtin_interfaces/msg/Time"], M["std_msgs/msg/Header"]
    V3, Q = M["geometry_msgs/msg/Vector3"], M["geometry_msgs/msg/Quaternion"]
    unknown = np.zeros(9)
    unknown[0] = -1.0
    msgs = [(T.TRIAL, 0, _string('{"kind": "live"}'))]
    for k in range(4):
        m = M[R.IMU](header=H(stamp=Tm(sec=k, nanosec=0), frame_id="mru"), orientation=Q(x=0.0, y=0.0, z=0.0, w=0.0),
                     orientation_covariance=unknown, angular_velocity=V3(x=0.0, y=0.0, z=0.0),
                     angular_velocity_covariance=unknown, linear_acceleration=V3(x=0.1 * k, y=-0.2, z=9.81),
                     linear_acceleration_covariance=np.zeros(9))
        msgs.append((T.point_imu("mru"), k * 10**9, m))
    _raw_bag(tmp_path / "mru", msgs)
    rec = R.read_recording(tmp_path / "mru")
    assert rec.pose is None and list(rec.imu) == ["mru"] and rec.start_time_ns == 0  # sim-era stamps
    t, f, w = rec.imu["mru"]
    np.testing.assert_array_equal(t, [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(f, [[0.1 * k, -0.2, 9.81] for k in range(4)])
    assert np.isnan(w).all() and np.isnan(rec.imu_rpy["mru"]).all()  # estimates marked unknown are not data


def test_write_speed_floor(tmp_path):
    """60 s at 20 Hz, 6 IMUs and 2 probes (13 200 messages) in well under 2 s (measured ~0.1 s)."""
    pts = [f"P{i}" for i in range(6)]
    n = 1200
    t = np.arange(n) / FS
    pose = np.column_stack([np.sin(t)] * 6) * 0.1
    imu = {p: (pose[:, :3] + [0.0, 0.0, 9.81], pose[:, 3:]) for p in pts}
    t0 = time.perf_counter()
    with R.RecordingWriter(tmp_path / "speed", vessel_yaml=VESSEL, trial=TRIAL, points=pts,
                           probes={"a": (0.0, 0.0), "b": (1.0, 1.0)}) as w:
        for k in range(0, n, 200):
            s = slice(k, k + 200)
            w.write_chunk(t[s], pose6=pose[s], twist6=pose[s], imu={p: (f[s], g[s]) for p, (f, g) in imu.items()},
                          probes={"a": t[s], "b": t[s]})
    dt = time.perf_counter() - t0
    # floor 2 s = 6600 msg/s, 20x below the measured rate; a per-message serialize_cdr path is ~0.25 s here
    assert dt < 2.0, f"{n * 11 / dt:.0f} messages/s"


def test_trial_heading_conventions():
    """/trial headings to the project convention: coming_from + 180 deg = going_towards (docs/conventions.md)."""
    import pytest as _pytest
    from vtwin.hydro.waves import trial_heading_deg

    assert trial_heading_deg({"heading_deg": 135.0}) == 135.0  # default going_towards
    assert trial_heading_deg({"heading_deg": 315.0, "heading_convention": "coming_from"}) == 135.0
    assert trial_heading_deg({"heading_deg": 270.0, "heading_convention": "going_towards"}) == 270.0
    assert trial_heading_deg({"kind": "decay"}) is None
    with _pytest.raises(ValueError, match="heading_convention"):
        trial_heading_deg({"heading_deg": 0.0, "heading_convention": "from_north"})


WATCH = {"deck_edge_bow": (62.5, 0.0), "leg_aft_port": (-40.0, 12.15)}


def test_relative_elevation_round_trip(tmp_path, written):
    """/vessel/watch/<name>/relative_elevation: PointStamped (frame world, x, y = rest position, z = relative
    elevation) written per chunk, read back exactly; a recording without them reads with empty dicts."""
    old_path, _ = written
    old = R.read_recording(old_path)
    assert old.relative == {} and old.relative_xy == {}  # recordings without watch topics: as before
    assert not any(k.startswith("/vessel/watch/") for k in old.metadata["topics"])

    path = tmp_path / "watch"
    rng = np.random.default_rng(5)
    chunks, k = [], 0
    with R.RecordingWriter(path, vessel_yaml=VESSEL, trial=TRIAL, points=POINTS, probes=PROBES,
                           watch_points=WATCH) as w:
        for m in (13, 40):
            t = np.arange(k, k + m) / FS
            pose, twist, imu, probes = _signals(t, rng)
            rel = {n: rng.normal(size=m) for n in WATCH}
            rel["leg_aft_port"][2] = np.nan  # a NaN sample is kept and counted
            w.write_chunk(t, pose6=pose, twist6=twist, imu=imu, probes=probes, relative=rel)
            chunks.append((t, rel))
            k += m
        with pytest.raises(RecordingError, match="exactly the declared watch points"):
            t = np.arange(k, k + 3) / FS
            w.write_chunk(t, pose6=_signals(t, rng)[0], twist6=np.zeros((3, 6)), imu=_signals(t, rng)[2],
                          probes={p: np.zeros(3) for p in PROBES}, relative={"deck_edge_bow": np.zeros(3)})
    t_all = np.concatenate([c[0] for c in chunks])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # NaN counts are defects, not warnings
        rec = R.read_recording(path)
    assert set(rec.relative) == set(WATCH) == set(rec.relative_xy)
    for n, xy in WATCH.items():
        tr, r = rec.relative[n]
        np.testing.assert_allclose(tr, t_all, rtol=0, atol=0.5e-9)  # ns stamps
        np.testing.assert_array_equal(r, np.concatenate([c[1][n] for c in chunks]))  # float64 bit-exact, NaN kept
        np.testing.assert_array_equal(rec.relative_xy[n], xy)
    topic = T.relative_elevation("leg_aft_port")
    assert topic == "/vessel/watch/leg_aft_port/relative_elevation"
    assert rec.metadata["topics"][topic] == {"type": R.POINT_STAMPED, "count": len(t_all)}
    assert rec.defects == {T.point_imu("bow"): {"nan_values": 4 * len(t_all), "nan_messages": len(t_all)},
                           T.POSE: {"nan_values": 8, "nan_messages": 2},
                           topic: {"nan_values": 2, "nan_messages": 2}}
    # an independent reader sees the layout: frame world, x, y = position, z = relative elevation
    msgs = [m.ros_msg for m in read_ros2_messages(str(path / "watch.mcap"),
                                                  topics=[T.relative_elevation("deck_edge_bow")])]
    assert len(msgs) == len(t_all) and msgs[0].header.frame_id == "world"
    assert {(m.point.x, m.point.y) for m in msgs} == {WATCH["deck_edge_bow"]}
    np.testing.assert_array_equal([m.point.z for m in msgs], rec.relative["deck_edge_bow"][1])
    # the topic filter selects them like any other series
    only = R.read_recording(path, topics=[topic])
    assert list(only.relative) == ["leg_aft_port"] and only.pose is None and only.probes == {}
    # a foreign recording whose watch topic has another type is refused, as for the other schema topics
    bad = tmp_path / "bad_watch"
    _raw_bag(bad, [(T.TRIAL, 0, _string('{"kind": "live"}')), (T.POSE, 0, _pose_msg(0, 0.0)),
                   (topic, 0, _pose_msg(0, 0.0))])
    with pytest.raises(RecordingError, match="relative_elevation has type geometry_msgs/msg/PoseStamped"):
        R.read_recording(bad)
    with pytest.raises(RecordingError, match="watch point 'x'.*two finite"):
        R.RecordingWriter(tmp_path / "b", vessel_yaml=VESSEL, trial=TRIAL, points=POINTS, probes=PROBES,
                          watch_points={"x": (np.nan, 0.0)})
