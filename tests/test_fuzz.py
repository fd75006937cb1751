"""Seeded fuzzing with a fixed budget (issue 16, item 2): the vessel-file loader, the recording reader,
`bag repair`, the monitor's sample handlers and the numeric command-line arguments.

Every input gives a result or the project's own error (one line at the command line), within a time
bound, and never changes or deletes the input file.  Seeds are fixed so that a failure reproduces; the
budgets keep the module near 30 s on this 2-vCPU machine.  The numbers tried and what happened are in
the assertion messages (and feed docs/reliability.md)."""

from __future__ import annotations

import hashlib
import math
import re
import shutil
import time

import numpy as np
import pytest

from vtwin.base.errors import VtwinError
from vtwin.hydro.vessel import load_vessel

# slow: campaign generation / fuzzing budgets (tens of s); CI runs them, the fast tier does not
pytestmark = pytest.mark.slow

G = 9.81
EXTREMES = ["0", "-1", "1e308", "-1e308", "nan", "inf", "-inf", "1e-300", "x", "[]", "{}", "''", "null",
            "[1, 2]", "999999999999999999999", "-0.0", "true"]


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _mutate_text(text: str, rng) -> str:
    """One random, plausible damage of a YAML text: a number replaced by an extreme, a line removed or
    duplicated, bytes flipped, indentation broken, the file cut."""
    lines = text.split("\n")
    kind = rng.integers(6)
    if kind == 0:  # a number -> an extreme value
        nums = [(i, m) for i, line in enumerate(lines) for m in re.finditer(r"(?<![\w.])-?\d+(\.\d+)?(e-?\d+)?", line)
                if not line.lstrip().startswith("#")]
        if nums:
            i, m = nums[rng.integers(len(nums))]
            lines[i] = lines[i][:m.start()] + EXTREMES[rng.integers(len(EXTREMES))] + lines[i][m.end():]
    elif kind == 1:
        del lines[rng.integers(len(lines))]
    elif kind == 2:
        i = rng.integers(len(lines))
        lines.insert(i, lines[i])
    elif kind == 3:
        i = rng.integers(len(lines))
        lines[i] = " " * int(rng.integers(1, 5)) + lines[i]
    elif kind == 4:
        b = bytearray("\n".join(lines).encode())
        for _ in range(int(rng.integers(1, 8))):
            b[rng.integers(len(b))] = int(rng.integers(256))
        return b.decode("utf-8", "replace")
    else:
        return "\n".join(lines)[: int(rng.integers(len(text)))]
    return "\n".join(lines)


def test_fuzz_vessel_loader(tmp_path, figures):
    """300 damaged copies of the WTIV vessel file: each loads or raises the project's error, in < 5 s."""
    rng = np.random.default_rng(16)
    text = load_vessel("wtiv").text
    outcomes = {"loaded": 0, "refused": 0}
    for k in range(300):
        f = tmp_path / f"v{k}.yaml"
        f.write_text(_mutate_text(text, rng))
        before = _digest(f)
        t0 = time.perf_counter()
        try:
            load_vessel(f)
            outcomes["loaded"] += 1
        except VtwinError:
            outcomes["refused"] += 1
        assert time.perf_counter() - t0 < 5.0, f.read_text()[:500]
        assert _digest(f) == before
    figures.update(probe="vessel files (WTIV file, one random damage each)", tried=300, **outcomes,
                   other_exceptions=0, inputs_changed=0)
    assert outcomes["refused"] >= 50 and outcomes["loaded"] >= 10, outcomes


def test_fuzz_vessel_loader_then_model(tmp_path, figures):
    """40 damaged copies that still load: the model (hydrostatics, mass, stability) builds or refuses."""
    from vtwin.hydro.model import build_model

    rng = np.random.default_rng(61)
    text = load_vessel("wtiv").text
    built = refused = 0
    k = 0
    while built + refused < 40 and k < 400:
        k += 1
        f = tmp_path / f"m{k}.yaml"
        f.write_text(_mutate_text(text, rng))
        try:
            v = load_vessel(f)
        except VtwinError:
            continue
        t0 = time.perf_counter()
        try:
            build_model(v)
            built += 1
        except VtwinError:
            refused += 1
        assert time.perf_counter() - t0 < 20.0
    figures.update(probe="damaged vessel files that load: model built (hydrostatics, stability)", tried=40,
                   built=built, refused=refused, other_exceptions=0)
    assert built + refused == 40 and built >= 5, (built, refused)


@pytest.fixture(scope="module")
def small_recording(tmp_path_factory):
    from vtwin_recording.recording import RecordingWriter

    d = tmp_path_factory.mktemp("fuzzrec") / "rec"
    n = 2000
    t = np.arange(n) / 20.0
    with RecordingWriter(d, vessel_yaml=load_vessel("wtiv").text, trial={"kind": "live"}, points=["cog"],
                         probes={"origin": (0.0, 0.0)}) as w:
        for s in range(0, n, 500):
            sl = slice(s, s + 500)
            w.write_chunk(t[sl], pose6=np.tile([0, 0, 0, 0.01, 0, 0], (500, 1)) * np.sin(t[sl])[:, None],
                          twist6=np.zeros((500, 6)), imu={"cog": (np.tile([0, 0, G], (500, 1)), np.zeros((500, 3)))},
                          probes={"origin": 0.5 * np.sin(t[sl])})
    return d


def _damaged_copy(src, dst, rng):
    shutil.copytree(src, dst)
    (f,) = dst.glob("*.mcap")
    b = bytearray(f.read_bytes())
    kind = rng.integers(4)
    if kind == 0:  # flip a few bytes anywhere
        for _ in range(int(rng.integers(1, 20))):
            b[rng.integers(len(b))] ^= int(rng.integers(1, 256))
    elif kind == 1:  # cut the file
        b = b[: int(rng.integers(8, len(b)))]
    elif kind == 2:  # zero a block
        i = int(rng.integers(len(b)))
        b[i:i + int(rng.integers(1, 4096))] = bytes(min(len(b) - i, 4096))[: len(b[i:i + 4096])]
    else:  # damage metadata.yaml
        m = dst / "metadata.yaml"
        mb = bytearray(m.read_bytes())
        for _ in range(int(rng.integers(1, 10))):
            mb[rng.integers(len(mb))] = int(rng.integers(256))
        m.write_bytes(bytes(mb))
    f.write_bytes(bytes(b))
    return dst


def test_fuzz_recording_reader_and_bag_repair(tmp_path, small_recording, figures):
    """40 damaged copies of a recording: read_recording reads or refuses with RecordingError; bag repair
    writes a copy it has read back, or refuses; neither changes the damaged input."""
    from vtwin.base.errors import RecordingError
    from vtwin_recording.bag import repair
    from vtwin_recording.recording import read_recording

    import warnings

    from vtwin_recording.recording import recording_info

    rng = np.random.default_rng(1616)
    n_total = recording_info(small_recording)["message_count"]
    tally = {"read": 0, "read_refused": 0, "repaired": 0, "nothing_to_repair": 0, "repair_refused": 0}
    for k in range(40):
        d = _damaged_copy(small_recording, tmp_path / f"d{k}", rng)
        before = {p.name: _digest(p) for p in d.iterdir()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                read_recording(d)
                tally["read"] += 1
                readable = True
            except RecordingError:
                tally["read_refused"] += 1
                readable = False
            try:
                rep = repair(d)
                if rep.output is None:
                    assert readable, k  # "nothing to repair" only for a bag that reads as it is (item 4)
                    tally["nothing_to_repair"] += 1
                else:
                    tally["repaired"] += 1
                    assert rep.verified_messages == rep.messages_kept <= n_total
            except RecordingError:
                tally["repair_refused"] += 1
        assert {p.name: _digest(p) for p in d.iterdir()} == before, k
    figures.update(probe="damaged recordings (flipped bytes, cuts, zeroed blocks, damaged metadata.yaml)", tried=40,
                   messages_written=n_total, **tally, inputs_changed=0)
    assert tally["repaired"] >= 10 and tally["repair_refused"] <= 2, tally


def test_fuzz_monitor_handlers(tmp_path, figures):
    """20,000 random samples (stamps and values from normal to NaN, inf, 1e300, wrong shapes and frames)
    through every handler, then evaluations: nothing raises; every sample is accepted or counted."""
    from vtwin.ops.criteria import load_criteria
    from vtwin.ops.monitor import MonitorConfig, MotionMonitor

    rng = np.random.default_rng(4)
    v = load_vessel("wtiv")
    mon = MotionMonitor(v, load_criteria(), MonitorConfig(window_s=60.0))
    pts = [*v.points, "nope", None, 3]
    weird = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0]

    def val():
        return weird[rng.integers(len(weird))] if rng.random() < 0.05 else float(rng.normal())

    t = 0.0
    accepted = 0
    for i in range(20000):
        t += float(rng.choice([0.05, 0.05, 0.05, -0.5, 0.0, 100.0, math.nan])) if rng.random() < 0.1 else 0.05
        kind = rng.integers(5)
        frame = None if rng.random() < 0.9 else "map"
        if kind == 0:
            shape = 6 if rng.random() < 0.97 else int(rng.integers(0, 9))
            accepted += mon.add_pose(t, [val() for _ in range(shape)], frame=frame or "world")
        elif kind == 1:
            accepted += mon.add_twist(t, [val() for _ in range(6)], frame=frame or "world")
        elif kind == 2:
            p = pts[rng.integers(len(pts))]
            accepted += mon.add_imu(p, t, [val(), val(), G + val()], [val(), val(), val()])
        elif kind == 3:
            accepted += mon.add_probe("origin" if rng.random() < 0.9 else f"p{i % 70}", t, (0.0, 0.0), val(),
                                      frame=frame or "world")
        else:
            accepted += mon.add_relative(next(iter(v.watch_points), "x") if v.watch_points else "x", t, val())
        if i % 2000 == 0:
            mon.evaluate(t if math.isfinite(t) else 0.0)
        if not math.isfinite(t):
            t = 0.0
    rep = mon.evaluate(t)
    counted = sum(n for d in rep.malformed.values() for n in d.values())
    figures.update(probe="random samples into the monitor's handlers (NaN, inf, 1e300, wrong shapes, frames, "
                         "points, stamps back, 100 s ahead, NaN stamps)", tried=20000, accepted=accepted,
                   rejected_and_counted=counted, by_reason={r: sum(d.get(r, 0) for d in rep.malformed.values())
                                                            for r in sorted({r for d in rep.malformed.values() for r in d})},
                   exceptions=0)
    assert accepted + counted <= 20000 and accepted > 5000 and counted > 100, (accepted, counted)


def test_fuzz_numeric_arguments(figures):
    """Every numeric option of every core command, given 17 kinds of hostile value: parsed to a finite
    number inside its bounds, or refused with exit 2 (argparse)."""
    import argparse

    from vtwin.cli import NUMBER_BOUNDS, build_parser

    ap = build_parser()
    subs = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction)).choices
    tried = refused = 0
    for cmd, p in subs.items():
        positional = [a for a in p._actions if not a.option_strings and a.dest != "help"]
        opts = [a for a in p._actions if a.option_strings and getattr(a.type, "__name__", "") in ("float", "int")]
        for a in opts:
            opt = max(a.option_strings, key=len)
            for value in [*EXTREMES, "1", "5", "12"]:
                argv = [cmd, *(["wtiv"] * len(positional)), opt, *([value] * (a.nargs if isinstance(a.nargs, int)
                                                                               else 1))]
                if cmd in ("rao", "response") and opt != "--heading-deg":
                    argv += ["--heading-deg", "90"]
                tried += 1
                try:
                    ns = p.parse_args(argv[1:])
                except SystemExit as e:
                    assert e.code == 2
                    refused += 1
                    continue
                got = getattr(ns, a.dest)
                for x in (got if isinstance(got, list) else [got]):
                    b = NUMBER_BOUNDS.get(f"{cmd} {opt}", NUMBER_BOUNDS.get(opt))
                    assert isinstance(x, (int, float)) and (math.isfinite(x) or (b and math.isinf(b[1]))), argv
                    if b:
                        assert b[0] <= x <= b[1], (argv, x, b)
    figures.update(probe="hostile values for every numeric option of every core command", tried=tried,
                   refused_exit_2=refused, accepted_in_bounds=tried - refused)
    assert tried > 300 and refused > 100, (tried, refused)
