"""The ``vtwin`` command line with the ROS 2 commands (the adapter layer).

ROS commands: ``up`` (simulator + monitor + recorder [+ viewer]), ``replay``, ``view`` (live viewer),
``to-rerun`` (recording -> .rrd), ``sim``/``monitor``/``record`` (one node alone), ``bag info|repair``,
``monitor-offline`` (the monitor core over a recording, no ROS), ``diagnose`` (find the physics the
twin left out, from recordings; reads them, so it lives here), ``exceedance`` (amplitude statistics of a
recorded channel against Rayleigh). Every other command is the core's
(:mod:`vtwin.cli`: vessels, rao, response, simulate, decay, operability, validate, ...).
With no arguments: the live demo (``DEMO``), see the README.
"""

from __future__ import annotations

import argparse
import json
import sys

# the README's main command: a few minutes of simulated time on the default vessel, recorded, summarised
DEMO = ["up", "--vessel", "wtiv", "--duration-s", "360", "--real-time-factor", "10", "--window-s", "300",
        "--record", "wtiv_demo", "--overwrite"]

ROS_COMMANDS = ("up", "replay", "view", "to-rerun", "sim", "monitor", "record", "bag", "monitor-offline", "diagnose",
                "exceedance")


def _to_rerun(argv) -> int:
    p = argparse.ArgumentParser(prog="vtwin to-rerun", description="write a recording as a Rerun .rrd file")
    p.add_argument("recording", help="rosbag2 directory or .mcap file")
    p.add_argument("-o", "--out", required=True, help="output .rrd file")
    p.add_argument("--max-rate-hz", type=float, default=20.0, help="downsample denser recordings to this rate")
    a = p.parse_args(argv)
    from vessel_sim.viewer import to_rerun

    info = to_rerun(a.recording, a.out, max_rate_hz=a.max_rate_hz)
    print(f"wrote {a.out}" + (f" ({info})" if info else ""))
    return 0


def _bag(argv) -> int:
    p = argparse.ArgumentParser(prog="vtwin bag", description="inspect or repair a recording")
    sub = p.add_subparsers(dest="what", required=True)
    i = sub.add_parser("info", help="topics, counts, duration (like ros2 bag info)")
    i.add_argument("recording")
    i.add_argument("--json", action="store_true")
    r = sub.add_parser("repair", help="make a recording cut off by a crash readable again")
    r.add_argument("recording")
    a = p.parse_args(argv)
    if a.what == "info":
        from vessel_sim.recording import recording_info

        info = recording_info(a.recording)
        if a.json:
            print(json.dumps(info, indent=1, default=str))
        else:
            print(f"{info['path']}: {info['message_count']} messages, {info['duration_s']:.2f} s")
            for t, d in info["topics"].items():
                print(f"  {t:48s} {d['type']:36s} {d['count']}")
        return 0
    from vessel_sim.bag import repair

    print(repair(a.recording))
    return 0


def _monitor_offline(argv) -> int:
    p = argparse.ArgumentParser(prog="vtwin monitor-offline",
                                description="run the motion monitor over a recording without ROS (final window)")
    p.add_argument("recording")
    p.add_argument("--window-s", type=float, default=1200.0)
    p.add_argument("--criteria", default=None)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    from vtwin.criteria import load_criteria
    from vtwin.monitor import MonitorConfig, monitor_recording

    from vessel_sim.recording import read_recording

    rec = read_recording(a.recording)
    reps = monitor_recording(rec, load_criteria(a.criteria), MonitorConfig(window_s=a.window_s), every_s=None)
    rep = reps[-1]
    rows = [{"name": r.name, "level": r.level, "value": r.value, "limit": r.limit, "utilisation": r.utilisation}
            for r in rep.results]
    if a.json:
        print(json.dumps({"t_s": rep.t_s, "filled_s": rep.filled_s, "warming_up": rep.warming_up, "results": rows},
                         indent=1, default=str))
    else:
        for r in rows:
            u = r["utilisation"]
            print(f"{r['name']:70s} {r['level']:6s} {'-' if u is None else f'{u:.3f}'}")
    return 0


def _recording_sink(*args, **kwargs):
    """``vtwin simulate --out``'s writer (rosbag2 MCAP), imported only when a recording is asked for."""
    from vessel_sim.twin_recording import recording_sink

    return recording_sink(*args, **kwargs)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        argv = list(DEMO)
    cmd, rest = argv[0], argv[1:]
    if cmd not in ROS_COMMANDS:
        from vtwin.cli import main as core_main

        return core_main(argv, recording_sink=_recording_sink)
    from vtwin.errors import VtwinError

    try:
        if cmd == "up":
            from .launcher import main as up

            return up(rest)
        if cmd == "replay":
            from vessel_sim.replay import main as replay

            return replay(rest)
        if cmd == "to-rerun":
            return _to_rerun(rest)
        if cmd == "bag":
            return _bag(rest)
        if cmd == "monitor-offline":
            return _monitor_offline(rest)
        if cmd == "diagnose":
            from vessel_sim.diagnose_cli import main as diagnose_main

            return diagnose_main(rest)
        if cmd == "exceedance":
            from vessel_sim.exceedance_cli import main as exceedance_main

            return exceedance_main(rest)
        if cmd == "view":
            from vessel_sim.viewer_node import main as view

            return view(["vtwin_view", *rest])
        node_args = ["--ros-args", *rest] if rest and rest[0] != "--ros-args" else rest
        if cmd == "sim":
            from vessel_sim.sim_node import main as node_main
        elif cmd == "record":
            from vessel_sim.recorder_node import main as node_main
        else:
            from motion_monitor.monitor_node import main as node_main
        return node_main([cmd, *node_args])
    except VtwinError as exc:
        print(f"vtwin: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
