"""Careless or hostile input (issue 16, items 5-7): every probe gives a result or one clear line and exit 2,
never a traceback, an unbounded allocation or a silently changed result."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from vtwin.hydro.vessel import load_vessel

G = 9.81


def _run(capsys, argv):
    """(exit code, stdout, stderr) of the `vtwin` command line, in this process."""
    from vtwin_bringup.cli import main

    try:
        code = main(argv)
    except SystemExit as e:  # argparse: a usage error (2) or --help (0)
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line_error(code, err, *needles):
    lines = [x for x in err.strip().splitlines() if not x.startswith("usage:") and x.strip()]
    assert code == 2 and "Traceback" not in err, err
    # argparse adds its usage lines before the error; the error itself is the last line
    last = lines[-1]
    assert all(n in last for n in needles), (needles, last)
    return last


@pytest.fixture
def wtiv_text():
    return load_vessel("wtiv").text


@pytest.mark.parametrize("what", ["directory", "deep", "binary", "duplicate"])
def test_unreadable_vessel_files_give_one_line(tmp_path, capsys, what, wtiv_text, figures):
    """A directory given as the vessel file (was IsADirectoryError), YAML nested 5000 deep (RecursionError),
    a binary file (a utf-8 error that did not name the file), a key given twice (the last silently won)."""
    f = tmp_path / "v.yaml"
    if what == "directory":
        f.mkdir()
    elif what == "deep":
        f.write_text("x: " + "[" * 5000 + "]" * 5000)
    elif what == "binary":
        f.write_bytes(b"\xff\xfe\x00\x01binary")
    else:
        f.write_text(wtiv_text.replace("name: wtiv", "name: wtiv\nname: other", 1))
    code, _, err = _run(capsys, ["rao", str(f), "--heading-deg", "90"])
    needle = {"directory": "is a directory", "deep": "nested too deeply", "binary": "not UTF-8",
              "duplicate": "duplicate key 'name'"}[what]
    figures.update(probe=f"vessel file: {what}", exit=code,
                   line=_one_line_error(code, err, str(f), needle).replace(str(tmp_path), "<dir>"))


@pytest.mark.parametrize("argv, option", [
    (["response", "wtiv", "--heading-deg", "90", "--hs-m", "1e6"], "--hs-m"),  # was 203,195 deg of roll
    (["response", "wtiv", "--heading-deg", "nan"], "--heading-deg"),  # was "spectrum has no energy"
    (["response", "wtiv", "--heading-deg", "90", "--tp-s", "0.1"], "--tp-s"),  # idem
    (["response", "wtiv", "--heading-deg", "90", "--n-directions", "10000000"], "--n-directions"),  # 4.8 GB
    (["simulate", "wtiv", "--duration-s", "nan"], "--duration-s"),  # "cannot convert float NaN to integer"
    (["simulate", "wtiv", "--dt-s", "-1"], "--dt-s"),
    (["rao", "wtiv", "--heading-deg", "inf"], "--heading-deg"),
    (["operability", "wtiv", "--hs-m", "2", "--tp-s", "1e9"], "--tp-s"),
    (["up", "--hs-m", "-1"], "--hs-m"),
    (["monitor-offline", "x", "--window-s", "1"], "--window-s"),
    (["exceedance", "x", "--tail-fraction", "2"], "--tail-fraction"),
])
def test_numeric_arguments_are_bounded_before_anything_runs(capsys, argv, option, figures):
    code, _, err = _run(capsys, argv)
    last = _one_line_error(code, err, option)
    assert "outside" in last or "not a" in last
    figures.update(probe="vtwin " + " ".join(argv), exit=code, line=last)


def test_every_numeric_option_of_every_command_is_checked():
    """No float or int option escapes the checks (a new option gets at least the finiteness check)."""
    import argparse

    from vtwin.cli import build_parser

    def walk(p):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    yield from walk(sub)
            elif a.option_strings:
                yield a
    acts = [a for a in walk(build_parser()) if a.type is not None and getattr(a.type, "__name__", "") in
            ("float", "int")]
    assert acts and all(a.type not in (float, int) for a in acts)  # wrapped, not the bare converters


def test_a_vessel_with_negative_gm_is_refused_for_dynamics_and_reported_by_hydrostatics(tmp_path, capsys,
                                                                                      wtiv_text, figures):
    """KG 500 m on a 10 m deep hull: hydrostatics used to fail with scipy's "f(a) and f(b) must have
    different signs"; it now gives the (negative) GM and GZ; a response is refused with the reason."""
    f = tmp_path / "high_kg.yaml"
    f.write_text(wtiv_text.replace("cog_m: [62.5, 0.0, 20.1]", "cog_m: [62.5, 0.0, 500]", 1))
    code, out, err = _run(capsys, ["hydrostatics", str(f), "--heel-max-deg", "30"])
    assert code == 0, err
    gm = float(out.split("GM_T ")[1].split()[0])
    gz30 = float(out.strip().splitlines()[-1].split("GZ")[1].split()[0])
    assert gm < -400 and gz30 < -200
    code, _, err = _run(capsys, ["rao", str(f), "--heading-deg", "90"])
    figures.update(probe="vessel file with KG 500 m on a 10 m deep hull: rao", exit=code,
                   line=_one_line_error(code, err, "loading.cog_m", "unstable in roll").replace(str(tmp_path), "<dir>"),
                   hydrostatics_gm_t_m=gm)


def _killed_recording(path, n=400):
    from vtwin_recording.recording import RecordingWriter

    t = np.arange(n) / 20.0
    w = RecordingWriter(path, vessel_yaml=load_vessel("wtiv").text, trial={"kind": "live"}, points=["cog"],
                        probes={})
    f = np.column_stack([np.zeros((n, 2)), G + 0.1 * np.sin(t)])
    f[100] = math.nan  # one NaN sample
    pose = np.zeros((n, 6))
    pose[:, 3] = 0.01 * np.sin(t)
    w.write_chunk(t, pose6=pose, twist6=np.zeros((n, 6)), imu={"cog": (f, np.zeros((n, 3)))})
    w.close(complete=False)  # as a recorder killed before its close would leave custom_data
    return path


def test_bag_info_says_a_recording_was_interrupted(tmp_path, capsys):
    rec = _killed_recording(tmp_path / "rec")
    code, out, _ = _run(capsys, ["bag", "info", str(rec)])
    assert code == 0 and "note: its recorder did not close it (interrupted)" in out and "bag repair" in out
    code, out, _ = _run(capsys, ["bag", "info", str(rec), "--json"])
    assert json.loads(out)["interrupted"] is True


def test_a_truncated_recording_points_to_bag_repair(tmp_path, capsys):
    import os

    rec = _killed_recording(tmp_path / "rec")
    (f,) = rec.glob("*.mcap")
    os.truncate(f, f.stat().st_size // 2)
    code, _, err = _run(capsys, ["exceedance", str(rec)])
    _one_line_error(code, err, "not a readable recording", f"vtwin bag repair {rec}")


def test_monitor_offline_counts_what_it_refuses(tmp_path, capsys):
    """NaN samples used to be dropped with no count in the text or --json output."""
    rec = _killed_recording(tmp_path / "rec", n=600)
    code, out, err = _run(capsys, ["monitor-offline", str(rec), "--window-s", "20", "--no-prediction", "--json"])
    assert code == 0, err
    d = json.loads(out[out.index("{"):])
    rejected = sum(n for k in d["rejected_samples"].values() for n in k.values())
    defects = json.dumps(d["recording_defects"])
    assert rejected >= 1 or "nan" in defects.lower(), (d["rejected_samples"], defects)
    code, out, _ = _run(capsys, ["monitor-offline", str(rec), "--window-s", "20", "--no-prediction"])
    assert code == 0 and ("rejected samples:" in out or "recording defects:" in out)
