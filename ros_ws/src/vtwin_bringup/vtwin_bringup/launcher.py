"""``vtwin up``: start simulator, monitor and recorder (and the viewer) as separate processes.

The PyPI ROS 2 wheels have no ``ros2 launch``; this is its small replacement (``launch/*.launch.py``
does the same for a full ROS 2 install). Order: recorder, monitor (and viewer) first; the simulator
last, told to wait until every consumer subscribes to its data topics, so that no sample is lost.
Shutdown (end of ``--duration-s`` or Ctrl-C/SIGTERM): simulator, a short linger for the monitor's
last evaluation, then monitor and viewer, the recorder last (it closes the bag). Each child gets
SIGINT, then SIGTERM after a grace period, then SIGKILL.

A child that dies during the run (issue 16, item 3: ``kill -9``) is started again, at most
``--max-restarts`` times each, as ``ros2 launch``'s ``respawn`` would: a monitor or viewer resumes from the
live topics (the description and the trial are latched; the window fills again, its statuses say
"warming up"); a recorder goes on in a new directory ``NAME.2``, ``NAME.3``, ... (the killed one keeps
what reached its disk; ``vtwin bag repair NAME`` writes a checked copy). The simulator is the source of
the data: when it dies the run ends (the others stop in order, the recording is closed). A run with a
restart exits 1 and lists them (``restarts`` in ``--json``).

Middleware traffic stays on this host (``scripts/env.sh``: loopback-only Fast DDS profile,
``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT`` so that the profile alone decides) unless ``--network subnet`` is given for a ship's
network. Every UDP socket of the children is checked to be bound to 127.0.0.1 while they run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[4]  # repository root (ros_ws/src/vtwin_bringup/vtwin_bringup/...)

from vtwin_recording import topics as T
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA

from vessel_sim.ros_common import READY  # nodes log a line starting with this once their subscriptions exist


@dataclass
class Child:
    name: str
    cmd: list
    proc: subprocess.Popen | None = None
    log: Path | None = None
    ready: threading.Event = field(default_factory=threading.Event)
    lines: list = field(default_factory=list)


def _ros_args(params: dict) -> list:
    out = ["--ros-args"]
    for k, v in params.items():
        if v == "":  # an empty value does not parse as a ROS argument: the node's default (empty) applies
            continue
        if isinstance(v, bool):
            v = "true" if v else "false"
        out += ["-p", f"{k}:={v}"]
    return out


def _reader(child: Child, echo):
    with child.log.open("w") as f:
        for raw in child.proc.stdout:
            line = raw.rstrip("\n")
            f.write(line + "\n")
            f.flush()
            child.lines.append(line)
            if READY in line:
                child.ready.set()
            echo(child.name, line)


def udp_sockets(pids) -> list[tuple[int, str]]:
    """(pid, local address) of every UDP socket of the given processes (``ss -uapn``; without iproute2,
    the same from /proc: the processes' socket inodes looked up in /proc/net/udp and udp6)."""
    pids = set(pids)
    try:
        out = subprocess.run(["ss", "-uapn"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.TimeoutExpired):
        return _udp_sockets_proc(pids)
    res = []
    for line in out.splitlines()[1:]:
        for pid in re.findall(r"pid=(\d+)", line):
            if int(pid) in pids:
                cols = line.split()
                res.append((int(pid), cols[3] if len(cols) > 3 else line))
    return res


def _udp_sockets_proc(pids) -> list[tuple[int, str]]:
    inode_pid = {}
    for pid in pids:
        try:
            for fd in Path(f"/proc/{pid}/fd").iterdir():
                m = re.fullmatch(r"socket:\[(\d+)\]", os.readlink(fd))
                if m:
                    inode_pid[m.group(1)] = pid
        except OSError:
            continue
    res = []
    for table, v6 in (("/proc/net/udp", False), ("/proc/net/udp6", True)):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            cols = line.split()
            if len(cols) > 9 and cols[9] in inode_pid:
                hexaddr, hexport = cols[1].split(":")
                if v6:
                    addr = "[" + ":".join(hexaddr[i:i + 4] for i in range(0, 32, 4)) + "]"
                else:  # little-endian IPv4
                    addr = ".".join(str(int(hexaddr[i:i + 2], 16)) for i in (6, 4, 2, 0))
                res.append((inode_pid[cols[9]], f"{addr}:{int(hexport, 16)}"))
    return res


def non_loopback(sockets) -> list:
    return [(p, a) for p, a in sockets if not (a.startswith("127.0.0.1:") or a.startswith("[::ffff:127.0.0.1]"))]


class Launcher:
    """Starts, watches and stops the node processes of one run."""

    def __init__(self, children: list[Child], *, env: dict, log_dir: Path, verbose: bool = False):
        self.children = children
        self.env = env
        self.log_dir = log_dir
        self.verbose = verbose
        self.stopping = False
        self.socket_report: list = []

    def _echo(self, name, line):
        if self.verbose or any(w in line for w in ("WARN", "ERROR", "error:", "Traceback", READY, "complete")):
            print(f"[{name}] {line}", flush=True)

    def start(self, child: Child, *, wait_ready_s: float | None = 60.0, log_name: str | None = None):
        child.log = self.log_dir / (log_name or f"{child.name}.log")
        child.ready.clear()
        child.proc = subprocess.Popen(child.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                      env=self.env, start_new_session=True, bufsize=1)
        threading.Thread(target=_reader, args=(child, self._echo), daemon=True).start()
        if wait_ready_s:
            t_end = time.monotonic() + wait_ready_s
            while not child.ready.wait(0.1):
                if child.proc.poll() is not None:
                    raise RuntimeError(f"{child.name} exited with code {child.proc.returncode} before it was ready; "
                                       f"log: {child.log}")
                if time.monotonic() > t_end:
                    raise RuntimeError(f"{child.name} not ready after {wait_ready_s:g} s; log: {child.log}")

    def check_sockets(self):
        pids = {c.proc.pid for c in self.children if c.proc is not None and c.proc.poll() is None}
        socks = udp_sockets(pids)
        self.socket_report = socks
        return non_loopback(socks)

    def stop(self, child: Child, *, grace_s: float = 15.0) -> int | None:
        p = child.proc
        if p is None:
            return None
        for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if p.poll() is not None:
                break
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                break
            try:
                p.wait(wait)
            except subprocess.TimeoutExpired:
                print(f"[up] {child.name} did not stop on {signal.Signals(sig).name} within {wait:g} s", flush=True)
        return p.poll()


def node_env(*, domain_id: int | None, network: str) -> dict:
    env = dict(os.environ)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    if network == "loopback":
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # the profile alone: LOCALHOST opens 0.0.0.0 sockets
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "ros_ws/src/vessel_sim/config/fastdds_localhost.xml")
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
        env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    return env


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vtwin up", description="run simulator + monitor + recorder (+ viewer)")
    p.add_argument("--vessel", default="wtiv", help="built-in vessel name or vessel file (default wtiv)")
    d = DEFAULT_SEA  # the simulator node's own defaults (vtwin.base.sea_state): vtwin up and the node alone agree
    p.add_argument("--hs-m", type=float, default=d.hs_m)
    p.add_argument("--tp-s", type=float, default=d.tp_s)
    p.add_argument("--gamma", type=float, default=d.gamma)
    p.add_argument("--heading-deg", type=float, default=d.heading_deg,
                   help="wave heading, deg (going towards, from the bow towards port; 180 head seas)")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--duration-s", type=float, default=0.0, help="simulated duration, s (0: until Ctrl-C)")
    p.add_argument("--real-time-factor", type=float, default=None,
                   help="simulated s per wall s (default 1 when live, 10 with --duration-s)")
    p.add_argument("--rate-hz", type=float, default=20.0)
    p.add_argument("--nonlinear", action="store_true")
    p.add_argument("--window-s", type=float, default=1200.0, help="monitor window, s (default 20 min)")
    p.add_argument("--criteria", default="", help="criteria file (default: the shipped criteria)")
    p.add_argument("--record", metavar="NAME", help="record to bags/NAME (a rosbag2 MCAP directory)")
    p.add_argument("--bags-dir", default=str(ROOT / "bags"))
    p.add_argument("--overwrite", action="store_true", help="replace an existing recording of that name")
    p.add_argument("--rrd", metavar="FILE", help="also write the recording as a Rerun .rrd (default <bag>.rrd)")
    p.add_argument("--no-rrd", action="store_true")
    p.add_argument("--view", action="store_true", help="also start the live viewer (web viewer on 127.0.0.1)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: the environment's)")
    p.add_argument("--network", choices=("loopback", "subnet"), default="loopback",
                   help="loopback (default): nothing leaves this host; subnet: discover on the ship's network")
    p.add_argument("--max-restarts", type=int, default=5,
                   help="times a monitor, viewer or recorder that dies is started again (default 5)")
    p.add_argument("--verbose", action="store_true", help="echo every node's log lines")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    from vtwin.cli import guard_numbers

    guard_numbers(p, command="up")
    return p


def summary_from_bag(bag: Path) -> dict:
    """Last /operability and /diagnostics of a recording (for the closing summary)."""
    from vtwin_recording.recording import open_reader, unpack_string, typestore

    _, reader = open_reader(bag)
    ts = typestore()
    last_op, last_diag, counts = None, None, {}
    try:
        for conn, _t, data in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == T.OPERABILITY:
                last_op = unpack_string(data, conn.topic)
            elif conn.topic == T.DIAGNOSTICS:
                last_diag = data
    finally:
        reader.close()
    out = {"message_counts": counts, "operability": json.loads(last_op) if last_op else None, "levels": {}}
    if last_diag is not None:
        msg = ts.deserialize_cdr(last_diag, "diagnostic_msgs/msg/DiagnosticArray")
        names = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
        for st in msg.status:
            lvl = names.get(int(st.level), str(st.level))
            out["levels"][lvl] = out["levels"].get(lvl, 0) + 1
    return out


def _u(v, fmt=".2f") -> str:
    return "-" if v is None else format(float(v), fmt)


def format_summary(summary: dict) -> str:
    op = summary.get("operability")
    lines = []
    if not op:
        return "no /operability message was recorded (the monitor published none)"
    ss = op.get("sea_state") or {}
    lines.append(f"operability of {op.get('vessel')} at t = {op.get('stamp_ns', 0) / 1e9:.1f} s, sea state "
                 f"Hs {ss.get('hs_m')} m Tp {ss.get('tp_s')} s heading {ss.get('heading_deg')} deg "
                 f"(from {ss.get('source')}); window {op.get('window_s')} s"
                 f"{' (warming up)' if op.get('warming_up') else ''}")
    lines.append(f"  {'mode':30s} {'go':>5s} {'measured':>8s} {'predicted':>9s}  {'governing (measured)':50s} "
                 f"{'best hdg':>8s} {'at best':>7s}")
    for mode, m in sorted((op.get("modes") or {}).items()):
        go = {True: "GO", False: "NO-GO", None: "-"}[m.get("go")]
        g = m.get("governing") or {}
        pr = m.get("predicted") or {}
        gov = f"{g.get('criterion')} @ {g.get('location')}" if g else "-"
        lines.append(f"  {mode:30s} {go:>5s} {_u(m.get('utilisation')):>8s} {_u(pr.get('utilisation_at_current')):>9s}  "
                     f"{gov:50s} {_u(pr.get('best_heading_deg'), '.0f'):>8s} {_u(pr.get('utilisation_at_best')):>7s}")
    lines.append("  (utilisation = value / limit of the governing criterion: measured over the window, predicted by "
                 "the frequency-domain model at the current heading and at the best one)")
    lv = summary.get("levels") or {}
    if lv:
        lines.append("  last /diagnostics: " + ", ".join(f"{k} {v}" for k, v in sorted(lv.items())))
    return "\n".join(lines)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from vtwin.base.errors import VtwinError

    rtf = args.real_time_factor if args.real_time_factor is not None else (10.0 if args.duration_s > 0 else 1.0)
    stamp = time.strftime("%Y%m%d_%H%M%S")
    log_dir = Path(os.environ.get("ROS_LOG_DIR", ROOT / ".ros/log")) / f"up_{stamp}_{os.getpid()}"
    log_dir.mkdir(parents=True, exist_ok=True)
    env = node_env(domain_id=args.domain_id, network=args.network)
    if args.network != "loopback":
        print("[up] warning: --network subnet: DDS discovery and data go to the ship's network", flush=True)
    py = sys.executable
    bag = None
    children = []
    consumers = 0
    sim_time = True
    if args.record:
        if "/" in args.record or args.record in (".", ".."):
            print(f"error: --record {args.record!r}: give a name, the recording goes to {args.bags_dir}/NAME",
                  file=sys.stderr)
            return 2
        bag = Path(args.bags_dir) / args.record
        if bag.exists() and not args.overwrite:
            print(f"error: {bag} exists: pass --overwrite or choose another --record name", file=sys.stderr)
            return 2
        children.append(Child("recorder", [py, "-m", "vessel_sim.recorder_node"] + _ros_args(
            {"output": str(bag), "overwrite": bool(args.overwrite), "use_sim_time": sim_time})))
        consumers += 1
    children.append(Child("monitor", [py, "-m", "motion_monitor.monitor_node"] + _ros_args(
        {"window_s": args.window_s, "criteria_file": args.criteria, "use_sim_time": sim_time})))
    consumers += 1
    if args.view:
        children.append(Child("viewer", [py, "-m", "vtwin_viewer.viewer_node"] + _ros_args({"use_sim_time": sim_time})))
        consumers += 1
    sim = Child("sim", [py, "-m", "vessel_sim.sim_node"] + _ros_args(
        {"vessel": args.vessel, "hs_m": args.hs_m, "tp_s": args.tp_s, "gamma": args.gamma,
         "heading_deg": args.heading_deg % 360.0, "seed": args.seed, "duration_s": args.duration_s,
         "real_time_factor": rtf, "rate_hz": args.rate_hz, "nonlinear": bool(args.nonlinear),
         "wait_for_subscribers": consumers, "use_sim_clock": sim_time}))
    launcher = Launcher(children + [sim], env=env, log_dir=log_dir, verbose=args.verbose)
    interrupted = {"flag": False}

    def on_signal(signum, frame):
        interrupted["flag"] = True

    old_int = signal.signal(signal.SIGINT, on_signal)
    old_term = signal.signal(signal.SIGTERM, on_signal)
    codes = {}
    restarts: dict = {}  # child name -> exit codes of the processes that died
    bags = [bag] if bag is not None else []
    t_wall = time.monotonic()
    try:
        for c in children:
            launcher.start(c)
        launcher.start(sim, wait_ready_s=None)
        checked = False
        while sim.proc.poll() is None and not interrupted["flag"]:
            time.sleep(0.2)
            if not checked and sim.ready.is_set() and time.monotonic() - t_wall > 3:
                bad = launcher.check_sockets()
                checked = True
                if bad and args.network == "loopback":
                    print(f"[up] warning: sockets not on loopback: {bad}", flush=True)
            for c in children:
                if c.proc.poll() is None or interrupted["flag"]:
                    continue
                died = restarts.setdefault(c.name, [])
                died.append(c.proc.returncode)
                if len(died) > args.max_restarts:
                    raise RuntimeError(f"{c.name} exited with code {c.proc.returncode} "
                                       f"{len(died)} times; log: {c.log}")
                if c.name == "recorder":  # a new directory: the killed recorder's stays as it left it
                    bags.append(bag.with_name(f"{bag.name}.{len(died) + 1}"))
                    c.cmd = [a if not a.startswith("output:=") else f"output:={bags[-1]}" for a in c.cmd]
                print(f"[up] {c.name} exited with code {c.proc.returncode}"
                      f"{' (killed)' if c.proc.returncode == -signal.SIGKILL else ''}; started again "
                      f"({len(died)} of {args.max_restarts})" + (f", recording to {bags[-1]}" if c.name == "recorder"
                                                                  else ""), flush=True)
                launcher.start(c, log_name=f"{c.name}.{len(died) + 1}.log")  # the dead one's log stays
        if sim.proc.poll() not in (None, 0) and not interrupted["flag"]:
            print(f"error: sim exited with code {sim.proc.returncode}"
                  f"{' (killed)' if sim.proc.returncode == -signal.SIGKILL else ''}: the run ends (the others "
                  f"stop in order, the recording is closed); log: {sim.log}", file=sys.stderr)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        codes["launcher"] = 1
    finally:
        codes["sim"] = launcher.stop(sim)
        time.sleep(2.0 if not interrupted["flag"] else 0.5)  # the monitor's last evaluation reaches the recorder
        for c in reversed(children):  # viewer, monitor, then the recorder closes the bag
            codes[c.name] = launcher.stop(c)
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
    wall = time.monotonic() - t_wall
    out = {"vessel": args.vessel, "duration_s": args.duration_s, "real_time_factor": rtf, "wall_s": wall,
           "log_dir": str(log_dir), "exit_codes": codes, "recording": str(bags[-1]) if bags else None,
           "recordings": [str(b) for b in bags], "restarts": restarts,
           "sockets": [a for _, a in launcher.socket_report],
           "non_loopback_sockets": [a for _, a in non_loopback(launcher.socket_report)]}
    failed = [k for k, v in codes.items() if v not in (0, None)] + list(restarts)
    bag = bags[-1] if bags else None  # the summary and the .rrd: the recording that was closed
    if bag is not None and bag.exists():
        try:
            summary = summary_from_bag(bag)
            out["summary"] = summary
            if not args.no_rrd:
                from vtwin_viewer.viewer import to_rerun

                rrd = Path(args.rrd) if args.rrd else bag.with_suffix(".rrd")
                to_rerun(bag, rrd)
                out["rrd"] = str(rrd)
        except (VtwinError, OSError, ImportError) as exc:
            out["summary_error"] = str(exc)
    if args.json:
        print(json.dumps(out, indent=1, default=str))
    else:
        if "summary" in out:
            print(format_summary(out["summary"]))
        if out.get("summary_error"):
            print(f"summary: {out['summary_error']}")
        for name, died in restarts.items():
            print(f"{name} died {len(died)} time(s) (exit codes {died}); at most {args.max_restarts} restarts")
        for b in bags[:-1]:
            print(f"recording {b} was interrupted when its recorder died: `vtwin bag repair {b}` writes a "
                  "checked copy")
        print(f"run: {wall:.1f} s wall, logs in {log_dir}")
        if bag is not None:
            print(f"recording: {bag}" + (f"\nRerun file: {out['rrd']} (open with: rerun {out['rrd']})"
                                         if out.get("rrd") else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
