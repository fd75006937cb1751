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
import math
import sys
from vtwin.cli import guard_numbers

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
    guard_numbers(p, command=p.prog.split()[-1])
    a = p.parse_args(argv)
    from vtwin_viewer.viewer import to_rerun

    info = to_rerun(a.recording, a.out, max_rate_hz=a.max_rate_hz)
    print(f"wrote {a.out}" + (f" ({info})" if info else ""))
    return 0


def _bag(argv) -> int:
    p = argparse.ArgumentParser(prog="vtwin bag", description="inspect or repair a recording")
    sub = p.add_subparsers(dest="what", required=True)
    i = sub.add_parser("info", help="topics, counts, duration (like ros2 bag info)")
    i.add_argument("recording")
    i.add_argument("--json", action="store_true")
    r = sub.add_parser("repair", help="write a readable, verified copy of a damaged recording (the original "
                                      "is never changed)")
    r.add_argument("recording")
    r.add_argument("--out", default=None, help="directory of the repaired copy (must not exist); default "
                                               "RECORDING.repaired beside it")
    guard_numbers(p, command=p.prog.split()[-1])
    a = p.parse_args(argv)
    if a.what == "info":
        from vtwin_recording.recording import recording_info

        info = recording_info(a.recording)
        note = _interrupted_note(a.recording, info)
        if note:
            info["interrupted"] = True
            info["note"] = note
        if a.json:
            print(json.dumps(info, indent=1, default=str))
        else:
            print(f"{info['path']}: {info['message_count']} messages, {info['duration_s']:.2f} s")
            if note:
                print(f"  note: {note}")
            for t, d in info["topics"].items():
                print(f"  {t:48s} {d['type']:36s} {d['count']}")
        return 0
    from vtwin_recording.bag import repair

    print(repair(a.recording, a.out))
    return 0


def _streams(rec):
    """(t, ...) of every stream of a recording that has samples."""
    out = [x for x in (rec.pose, getattr(rec, "twist", None)) if x is not None]
    out += list((rec.imu or {}).values()) + list((rec.probes or {}).values())
    return [x for x in out if len(x[0])]


def _predictor(vessel, criteria, exposure_s):
    """``sea -> predict(...).to_json()`` for the node's headings (every 15 deg), the model built on first use."""
    cache = {}

    def predictor(sea):
        from vtwin.hydro.model import build_model, load_database
        from vtwin.ops.operability import predict

        if not cache:
            cache["m"] = build_model(vessel)
            cache["ds"] = load_database(cache["m"], build=False)
        return predict(cache["m"], cache["ds"], criteria, hs_m=sea["hs_m"], tp_s=sea["tp_s"], gamma=sea["gamma"],
                       headings_deg=[15.0 * k for k in range(24)], current_heading_deg=sea["heading_deg"],
                       exposure_s=exposure_s).to_json()
    return predictor


def _interrupted_note(path, info) -> str:
    """What ``vtwin bag info`` must say of a recording its recorder did not close (issue 16: stale counts were
    shown with no note)."""
    from pathlib import Path

    from vtwin_recording.bag import check_bag

    complete = str((info.get("custom_data") or {}).get("complete", "")).lower()
    d = Path(path)
    chk = check_bag(d) if d.is_dir() else None
    if complete != "false" and (chk is None or not chk.needs_repair):
        return ""
    why = "its recorder did not close it (interrupted)" if complete == "false" else chk.message
    return (f"{why}: the counts are those of metadata.yaml, which may lag the files; `vtwin bag repair {path}` "
            "writes a checked copy with exact counts")


def _monitor_offline(argv) -> int:
    p = argparse.ArgumentParser(prog="vtwin monitor-offline",
                                description="run the motion monitor over a recording without ROS: the final window's "
                                            "criteria and the /operability document the live node publishes")
    p.add_argument("recording")
    p.add_argument("--window-s", type=float, default=1200.0)
    p.add_argument("--criteria", default=None)
    p.add_argument("--every-s", type=float, default=1.0,
                   help="evaluation period, s of data (the node's publish_period_s; the trend needs the history)")
    p.add_argument("--no-prediction", action="store_true",
                   help="skip the frequency-domain prediction per heading (the node's operability:=false)")
    p.add_argument("--json", action="store_true")
    guard_numbers(p, command=p.prog.split()[-1])
    a = p.parse_args(argv)
    from vtwin.ops.advisor import replay_documents
    from vtwin.ops.criteria import load_criteria
    from vtwin.ops.monitor import MonitorConfig, monitor_recording
    from vtwin.hydro.vessel import vessel_from_text
    from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA

    from vtwin_recording.recording import read_recording

    rec = read_recording(a.recording)
    crit = load_criteria(a.criteria)
    cfg = MonitorConfig(window_s=a.window_s)
    trend_s = 1800.0  # the node's trend_window_s: evaluations before it cannot change the last document
    t_end = max(float(s[0][-1]) for s in _streams(rec))
    t0 = min(float(s[0][0]) for s in _streams(rec))
    # the node's instants: boundaries on multiples of the period, each at the first sample after it (at_samples)
    start = math.ceil(max(t0 + a.every_s, t_end - trend_s) / a.every_s) * a.every_s
    reps = monitor_recording(rec, crit, cfg, every_s=a.every_s, t_start_s=min(start, t_end), at_samples=True)
    rep = reps[-1]
    vessel = vessel_from_text(rec.vessel_yaml) if rec.vessel_yaml else None
    predictor = None if a.no_prediction or vessel is None else _predictor(vessel, crit, cfg.window_s)
    docs = replay_documents(reps, rec.trial or {}, vessel.name if vessel else "", default_gamma=DEFAULT_SEA.gamma,
                            trend_window_s=trend_s, predictor=predictor)
    rows = [{"name": r.name, "level": r.level, "value": r.value, "limit": r.limit, "utilisation": r.utilisation}
            for r in rep.results]
    if a.json:
        from vtwin.base.jsonsafe import json_safe

        print(json.dumps(json_safe({"t_s": rep.t_s, "filled_s": rep.filled_s, "warming_up": rep.warming_up,
                                    "results": rows, "operability": docs[-1],
                                    # samples the monitor refused (NaN, inf, out of order, ...) and the
                                    # recording's own defects: never dropped silently (issue 16)
                                    "rejected_samples": rep.malformed, "gaps": rep.gaps,
                                    "recording_defects": rec.defects}), indent=1, allow_nan=False))
    else:
        for r in rows:
            u = r["utilisation"]
            print(f"{r['name']:70s} {r['level']:6s} {'-' if u is None else f'{u:.3f}'}")
        if rep.malformed:
            print("rejected samples: " + "; ".join(f"{k} {', '.join(f'{why} {n}' for why, n in d.items())}"
                                                   for k, d in sorted(rep.malformed.items())))
        if rec.defects:
            print(f"recording defects: {json.dumps(rec.defects, default=str)}")
        for mode, m in docs[-1]["modes"].items():
            go = {True: "GO", False: "NO-GO", None: "unknown"}[m["go"]]
            print(f"operability {mode:30s} {go:8s} governing {(m['governing'] or {}).get('criterion', '-')}")
    return 0


def _recording_sink(*args, **kwargs):
    """``vtwin simulate --out``'s writer (rosbag2 MCAP), imported only when a recording is asked for."""
    from vtwin_recording.twin_recording import recording_sink

    return recording_sink(*args, **kwargs)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        argv = list(DEMO)
    cmd, rest = argv[0], argv[1:]
    if cmd not in ROS_COMMANDS:
        from vtwin.cli import main as core_main

        return core_main(argv, recording_sink=_recording_sink)
    from vtwin.base.errors import VtwinError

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
            from vtwin_bringup.diagnose_cli import main as diagnose_main

            return diagnose_main(rest)
        if cmd == "exceedance":
            from vtwin_bringup.exceedance_cli import main as exceedance_main

            return exceedance_main(rest)
        if cmd == "view":
            from vtwin_viewer.viewer_node import main as view

            return view(["vtwin_view", *rest])
        node_args = ["--ros-args", *rest] if rest and rest[0] not in ("--ros-args", "-h", "--help") else rest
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
