"""CLI contract of the time-domain commands: vtwin simulate / vtwin decay (issue 3)."""

import json
import numpy as np
import pytest

from vtwin_bringup.cli import main  # the top: simulate --out writes through the ROS adapter


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_simulate_json_and_recording(capsys, tmp_path):
    from vtwin_recording.recording import read_recording

    out = tmp_path / "run"
    nc = tmp_path / "run.nc"
    d = _json(capsys, ["simulate", "wtiv", "--hs-m", "2", "--tp-s", "8.5", "--heading-deg", "135",
                       "--duration-s", "200", "--dt-s", "0.1", "--seed", "3", "--skip-s", "40",
                       "--out", str(out), "--result", str(nc), "--json"])
    assert d["steps"] == 2000 and d["real_time_factor"] > 0
    for k in ("heave_m", "roll_deg", "pitch_deg"):
        assert d["motions"][k]["significant"] > 0
    assert "vertical_acc_m_s2" in d["points"]["P5_helideck"]
    rec = read_recording(out)
    assert rec.trial["kind"] == "irregular" and rec.trial["heading_deg"] == 135.0
    t, pose = rec.pose
    assert t.size == 2001 and abs(t[-1] - 200.0) < 1e-6
    # the recorded roll has the statistics the command reported
    sel = t >= 40
    assert abs(2 * np.std(np.degrees(pose[sel, 3])) / d["motions"]["roll_deg"]["significant"] - 1) < 1e-6
    assert set(rec.imu) == set(d["points"])  # one IMU per named point of the vessel file
    tt, f, w = rec.imu["cog"]
    assert abs(np.mean(f[:, 2]) - 9.81) < 0.05  # specific force at the CoG: gravity plus a zero-mean heave acc
    assert "origin" in rec.probes
    # the result file holds the same motions and the IMU the recording carries
    import xarray as xr

    with xr.open_dataset(nc, engine="netcdf4") as ds:
        assert np.allclose(ds.displacement.values, pose)
        f_file = ds.specific_force.sel(point="cog").values
        assert set(ds.point.values) == set(rec.imu)
    assert np.allclose(f_file, f, atol=1e-9)
    # re-running into the same directory is refused unless --overwrite
    assert main(["simulate", "wtiv", "--duration-s", "80", "--out", str(out)]) == 2
    assert "overwrite" in capsys.readouterr().err


def test_decay_json(capsys):
    d = _json(capsys, ["decay", "wtiv", "--dof", "roll", "--initial-deg", "5", "--json"])
    for k in ("period_s", "damping_ratio", "log_decrement_mu", "peaks"):
        assert k in d
    assert 10 < d["period_s"] < 20 and 0 < d["damping_ratio"] < 0.2
    assert abs(d["peaks"][0]["value"]) <= 5.0 + 1e-6


@pytest.mark.parametrize("argv, msg", [
    (["simulate", "wtiv", "--duration-s", "80", "--dt-s", "2.0"], "dt_s"),
    (["simulate", "wtiv", "--duration-s", "50", "--hs-m", "0"], "vtwin decay"),
    (["decay", "wtiv", "--dof", "heave", "--initial-deg", "3"], "--initial-m"),
    (["decay", "wtiv", "--dof", "roll", "--initial-deg", "5", "--wells", "dynamic"], "opening_area_m2"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, msg):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1


def test_the_core_cli_alone_refuses_to_write_a_recording(tmp_path, capsys):
    # the core imports no adapter package: simulate --out needs the writer the top command line gives it
    from vtwin.cli import main as core_main

    assert core_main(["simulate", "wtiv", "--duration-s", "80", "--out", str(tmp_path / "rec")]) == 2
    assert "ROS adapter" in capsys.readouterr().err and not (tmp_path / "rec").exists()


def test_a_run_no_longer_than_its_skipped_start_is_refused_before_it_runs(capsys):
    # `vtwin simulate wtiv --duration-s 20` used to run, then fail in the statistics with numpy's "zero-size
    # array to reduction operation maximum" (the default --skip-s is 60 s)
    from vtwin.cli import main as core_main

    assert core_main(["simulate", "wtiv", "--duration-s", "20"]) == 2
    err = capsys.readouterr().err
    assert "--duration-s 20 s is not longer than --skip-s 60 s" in err and "zero-size" not in err
    assert core_main(["simulate", "wtiv", "--duration-s", "20", "--skip-s", "nan"]) == 2
