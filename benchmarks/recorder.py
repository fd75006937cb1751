"""Benchmark of the bag recorder (issue 4): write rate of vtwin_recording.bag.BagWriter against the raw MCAP writer.

1. Write rate, in one process on the same messages: 200,000 sensor_msgs/Imu CDR messages (332 bytes, six
   IMU topics interleaved as the simulator publishes them, 20 Hz stamps) written by
   - the raw ``mcap.writer.Writer`` (mcap-python, chunked, same chunk size and compression, no fsync, no
     metadata.yaml: the baseline the issue names),
   - ``BagWriter`` as the recorder runs it (fsync after every chunk, metadata.yaml every second),
   - ``BagWriter(fsync=False)``, to show what the fsyncs cost.
   Each is run ``--repeat`` times alternately; the median wall time is reported (messages/s, MB/s of CDR
   payload, file size) with the ratio BagWriter / raw writer.
2. Crash safety: ``--kills`` child processes write Imu messages with the default BagWriter settings (1 MiB
   chunks, zstd) and get SIGKILL at a random moment; the parent reads the bag as left (rosbags), repairs it,
   and compares with the number of messages the child had handed to ``write()`` (a counter in a shared page,
   set before each call; it survives the kill): messages lost, whether the bag opened without repair.
Writes benchmarks/results/recorder.json and .txt.  Usage: python benchmarks/recorder.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer
from rosbags.rosbag2 import Reader
from vtwin_recording import bag as B
from vtwin_recording import recording as R
from vtwin_recording import topics as T

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

OUT = Path(__file__).resolve().parent / "results"
POINTS = ["P1_main_crane_rest", "P2_aux_crane_rest", "bow", "stern", "helideck", "bridge"]


def imu_messages(n: int, *, seed: int = 0) -> tuple[list, list, list]:
    """n (topic, log time ns, CDR bytes) of six interleaved IMU topics at 20 Hz each."""
    rng = np.random.default_rng(seed)
    k = len(POINTS)
    per = -(-n // k)
    t = 1_700_000_000 * 10**9 + np.arange(per, dtype=np.int64) * 50_000_000
    cols = []
    for p in POINTS:
        vals = np.zeros((per, 37))
        vals[:, 3] = 1.0
        vals[:, 13:16] = rng.normal(scale=0.05, size=(per, 3))
        vals[:, 25:28] = rng.normal(scale=0.3, size=(per, 3)) + [0.0, 0.0, 9.81]
        buf, size = R._pack_stamped(p, t // 10**9, t % 10**9, vals)
        cols.append([bytes(buf[i * size:(i + 1) * size]) for i in range(per)])
    topics, stamps, datas = [], [], []
    for i in range(per):
        for j, p in enumerate(POINTS):
            if len(datas) < n:
                topics.append(T.point_imu(p))
                stamps.append(int(t[i]) + j)  # distinct receive times, in order
                datas.append(cols[j][i])
    return topics, stamps, datas


def run_raw(path: Path, msgs, compression: str, chunk: int) -> float:
    topics, stamps, datas = msgs
    _, msgdef = B.message_definition(R.IMU)
    ctype = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
    t0 = time.perf_counter()
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk, compression=ctype)
        w.start("ros2", "mcap-python")
        sid = w.register_schema(R.IMU, "ros2msg", msgdef.encode())
        meta = {"offered_qos_profiles": B._qos_yaml(B.default_qos()), "topic_type_hash": B.type_hash(R.IMU)}
        cids = {t: w.register_channel(t, "cdr", sid, meta) for t in dict.fromkeys(topics)}
        add = w.add_message
        for topic, s, d in zip(topics, stamps, datas):
            add(cids[topic], s, d, s)
        w.finish()
    return time.perf_counter() - t0


def run_bag(path: Path, msgs, compression: str, chunk: int, fsync: bool) -> float:
    topics, stamps, datas = msgs
    t0 = time.perf_counter()
    with B.BagWriter(path, compression=compression, chunk_size_bytes=chunk, fsync=fsync) as w:
        for topic in dict.fromkeys(topics):
            w.add_topic(topic, R.IMU)
        write = w.write
        for topic, s, d in zip(topics, stamps, datas):
            write(topic, d, s)
    return time.perf_counter() - t0


def size_of(path: Path) -> int:
    return path.stat().st_size if path.is_file() else sum(p.stat().st_size for p in path.iterdir())


_CHILD = textwrap.dedent("""
    import mmap, struct, sys
    import numpy as np
    from vtwin_recording.bag import BagWriter
    from vtwin_recording.recording import _pack_stamped
    d, counter = sys.argv[1], sys.argv[2]
    with open(counter, "wb") as f:
        f.write(bytes(8))
    with open(counter, "r+b") as f:
        accepted = mmap.mmap(f.fileno(), 8)  # in the page cache: readable after the kill
    n = 4096
    t = np.arange(n, dtype=np.int64) * 50_000_000
    rng = np.random.default_rng(0)
    vals = np.zeros((n, 37))  # as imu_messages(): unit quaternion, zero covariances, noisy force and rates
    vals[:, 3] = 1.0
    vals[:, 13:16] = rng.normal(scale=0.05, size=(n, 3))
    vals[:, 25:28] = rng.normal(scale=0.3, size=(n, 3)) + [0.0, 0.0, 9.81]
    buf, size = _pack_stamped("bow", t // 10**9, t % 10**9, vals)
    msgs = [bytes(buf[i * size:(i + 1) * size]) for i in range(n)]
    w = BagWriter(d)  # the defaults: 1 MiB chunks, zstd, fsync, metadata.yaml every 1 s
    w.add_topic("/vessel/points/bow/imu", "sensor_msgs/msg/Imu")
    i = 0
    while True:
        struct.pack_into("<Q", accepted, 0, i + 1)  # messages handed to write(), this one included
        w.write("/vessel/points/bow/imu", msgs[i % n], 1_000_000 + 1000 * i)
        i += 1
        if i == 3 * 3100:  # about three chunks written
            sys.stdout.write("ready\\n")
            sys.stdout.flush()
""")


def kill_trials(k: int, tmp: Path, *, seed: int = 1) -> dict:
    rnd = random.Random(seed)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if "ros_ws" in p))
    rows = []
    for trial in range(k):
        d, counter = tmp / f"killed{trial}", tmp / f"accepted{trial}.bin"
        child = subprocess.Popen([sys.executable, "-c", _CHILD, str(d), str(counter)], env=env,
                                 stdout=subprocess.PIPE)
        assert child.stdout.readline().strip() == b"ready", "the child did not start"
        time.sleep(rnd.uniform(0.0, 0.05))
        child.send_signal(signal.SIGKILL)
        child.wait()
        accepted = int.from_bytes(counter.read_bytes()[:8], "little")
        chk = B.check_bag(d)
        as_left = None
        if chk.readable:
            reader = Reader(d)
            reader.open()
            as_left = sum(1 for _ in reader.messages())
            reader.close()
        t0 = time.perf_counter()
        rep = B.repair(d)
        t_rep = time.perf_counter() - t0
        reader = Reader(rep.output or d)
        reader.open()
        stamps = [t for _, t, _ in reader.messages()]
        reader.close()
        kept = len(stamps)
        gap_free = stamps == [1_000_000 + 1000 * i for i in range(kept)]
        rows.append({"accepted": accepted, "kept": kept, "lost": accepted - kept, "gap_free_prefix": gap_free,
                     "status": [f.status for f in chk.files], "readable_as_left": chk.readable,
                     "read_as_left": as_left, "salvaged": rep.messages_salvaged, "repair_s": t_rep})
        shutil.rmtree(d)
        if rep.output:
            shutil.rmtree(rep.output)
    size = R._pack_stamped("bow", np.zeros(1), np.zeros(1), np.zeros((1, 37)))[1]  # the child's Imu messages
    per_chunk = -(-(1 << 20) // (31 + size))  # message records (31-byte header) that fill a 1 MiB chunk
    lost = [r["lost"] for r in rows]
    return {"trials": rows, "messages_per_chunk": per_chunk,
            "readable_without_repair": sum(r["readable_as_left"] for r in rows),
            "truncated_inside_a_chunk": sum("truncated" in r["status"] for r in rows),
            "all_gap_free": all(r["gap_free_prefix"] for r in rows),
            "lost_min": min(lost), "lost_median": statistics.median(lost), "lost_max": max(lost),
            "max_lost_over_chunk": max(lost) / per_chunk,
            "repair_s_median": statistics.median(r["repair_s"] for r in rows)}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="20,000 messages, 1 repeat, 4 kills (smoke test)")
    ap.add_argument("--messages", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--kills", type=int, default=20)
    args = ap.parse_args(argv)
    n, repeat, kills = (20_000, 1, 4) if args.quick else (args.messages, args.repeat, args.kills)
    chunk = 1 << 20
    msgs = imu_messages(n)
    payload = sum(len(d) for d in msgs[2])
    results = {"machine": machine(), "load_average_before": os.getloadavg(), "messages": n,
               "topics": len(POINTS), "message_bytes": len(msgs[2][0]), "payload_bytes": payload,
               "chunk_size_bytes": chunk,
               "versions": {p: version(p) for p in ("mcap", "rosbags", "zstandard", "lz4")}, "write": {}}
    lines = [f"recorder benchmark: {n} sensor_msgs/Imu CDR messages ({len(msgs[2][0])} B, {len(POINTS)} topics, "
             f"{payload / 1e6:.1f} MB), 1 MiB chunks, median of {repeat}; {results['machine']}; "
             f"load average {results['load_average_before'][0]:.2f}"]
    with tempfile.TemporaryDirectory(prefix="vtwin_recorder_bench_") as tmpd:
        tmp = Path(tmpd)
        for comp in ("zstd", "lz4", "none"):
            walls = {"raw_mcap_writer": [], "bagwriter": [], "bagwriter_no_fsync": []}
            sizes = {}
            for r in range(repeat):
                for name in walls:
                    out = tmp / f"{name}_{comp}_{r}" if name != "raw_mcap_writer" else tmp / f"raw_{comp}_{r}.mcap"
                    if name == "raw_mcap_writer":
                        walls[name].append(run_raw(out, msgs, comp, chunk))
                    else:
                        walls[name].append(run_bag(out, msgs, comp, chunk, fsync=(name == "bagwriter")))
                    sizes[name] = size_of(out)
                    shutil.rmtree(out) if out.is_dir() else out.unlink()
            res = {}
            for name, w in walls.items():
                med = statistics.median(w)
                res[name] = {"wall_s": med, "walls_s": w, "messages_per_s": n / med,
                             "payload_mb_per_s": payload / med / 1e6, "file_bytes": sizes[name]}
            raw = res["raw_mcap_writer"]
            res["ratio_bagwriter_over_raw"] = res["bagwriter"]["messages_per_s"] / raw["messages_per_s"]
            res["fsync_cost_fraction"] = 1 - res["bagwriter_no_fsync"]["wall_s"] / res["bagwriter"]["wall_s"]
            results["write"][comp] = res
            lines.append(f"{comp:>4}: raw mcap Writer {res['raw_mcap_writer']['messages_per_s']:,.0f} msg/s "
                         f"({res['raw_mcap_writer']['payload_mb_per_s']:.0f} MB/s); BagWriter "
                         f"{res['bagwriter']['messages_per_s']:,.0f} msg/s ({res['bagwriter']['payload_mb_per_s']:.0f} "
                         f"MB/s) = {res['ratio_bagwriter_over_raw']:.2f}x the raw writer; without fsync "
                         f"{res['bagwriter_no_fsync']['messages_per_s']:,.0f} msg/s (fsync "
                         f"{100 * res['fsync_cost_fraction']:.0f} % of the wall time); files "
                         f"{raw['file_bytes'] / 1e6:.1f} / {res['bagwriter']['file_bytes'] / 1e6:.1f} MB")
        if kills:
            kr = kill_trials(kills, tmp)
            results["kill"] = kr
            lines.append(
                f"kill -9 at random moments ({kills} trials, 1 MiB zstd chunks = {kr['messages_per_chunk']} Imu "
                f"messages): readable without repair {kr['readable_without_repair']}/{kills}, cut inside a chunk "
                f"{kr['truncated_inside_a_chunk']}/{kills}; lost (accepted by write() minus kept after repair) "
                f"min {kr['lost_min']}, median {kr['lost_median']:.0f}, max {kr['lost_max']} messages = "
                f"{kr['max_lost_over_chunk']:.2f} chunk; kept messages a gap-free prefix: {kr['all_gap_free']}; "
                f"repair {1e3 * kr['repair_s_median']:.0f} ms (median)")
    results["load_average_after"] = os.getloadavg()
    OUT.mkdir(exist_ok=True)
    (OUT / "recorder.json").write_text(json.dumps(results, indent=1))
    (OUT / "recorder.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
