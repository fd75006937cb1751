"""``vtwin exceedance`` adapter (vtwin_bringup.exceedance_cli) on a small written recording."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("rosbags")
from vtwin_bringup import exceedance_cli  # noqa: E402
from vtwin_recording.recording import RecordingWriter  # noqa: E402

DT = 0.5
DURATION = 3600.0  # 1 h: ~290 roll cycles, enough for the statistics, quick to write and read
ROLL_SIGMA = math.radians(3.0)


def _narrow(rng, n, w0, sw):
    w = 2 * np.pi * np.fft.rfftfreq(n, DT)
    c = np.sqrt(2 * np.exp(-0.5 * ((w - w0) / sw) ** 2) * w[1]) * np.exp(1j * rng.uniform(0, 2 * np.pi, w.size))
    x = np.fft.irfft(c * n / 2, n)
    return x / x.std()


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    rng = np.random.default_rng(5)
    n = int(DURATION / DT)
    t = np.arange(n) * DT
    roll = ROLL_SIGMA * _narrow(rng, n, 0.5, 0.04)
    pose = np.column_stack([0.1 * _narrow(rng, n, 0.6, 0.1), 0.2 * _narrow(rng, n, 0.6, 0.1),
                            0.3 * _narrow(rng, n, 0.6, 0.1), roll, 0.01 * _narrow(rng, n, 0.7, 0.1),
                            0.005 * _narrow(rng, n, 0.3, 0.05)])
    acc = np.column_stack([rng.normal(size=n) * 0.1, rng.normal(size=n) * 0.1, 9.81 + 0.2 * _narrow(rng, n, 0.6, 0.1)])
    gyro = np.column_stack([np.gradient(roll, DT), np.zeros(n), np.zeros(n)])
    eta = 1.0 * _narrow(rng, n, 0.55, 0.12)
    path = tmp_path_factory.mktemp("exc") / "beam_sea"
    with RecordingWriter(path, vessel_yaml="schema: vessel/1\nname: box\n", trial={"kind": "irregular"},
                         points=["crane"], probes={"wp": (10.0, 0.0)}, with_twist=False, with_clock=False) as w:
        w.write_chunk(t, pose6=pose, imu={"crane": (acc, gyro)}, probes={"wp": eta})
    return path, t, pose, acc, eta


def _run(capsys, *argv):
    rc = exceedance_cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_roll_json_in_degrees(recording, capsys):
    path, t, pose, _, _ = recording
    rc, out, err = _run(capsys, path, "--channel", "roll", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["channel"] == "roll" and d["unit"] == "deg"
    assert d["n_samples"] == t.size and d["duration_s"] == pytest.approx(t[-1] - t[0])
    # sigma is the std of the written roll, in deg; 1e-9: the pose passes a quaternion round trip (~1e-16 rad)
    assert d["sigma"] == pytest.approx(np.degrees(np.std(pose[:, 3])), rel=1e-9)
    tz = d["tz_s"]
    assert 11.0 < tz < 14.0  # 2 pi / 0.5 rad/s = 12.6 s
    assert d["rayleigh_mpm"] == pytest.approx(d["sigma"] * math.sqrt(2 * math.log(3 * 3600 / tz)), rel=1e-12)
    for m in ("zero_up", "peaks"):
        r = d["methods"][m]
        assert 250 < r["n_amplitudes"] < 330
        assert r["verdict"] == "rayleigh", r["weibull"]  # a linear (Gaussian) roll
        exc = r["exceedance"]
        assert len(exc["amplitude"]) <= 200 and len(exc["amplitude"]) == len(exc["probability"])
        assert exc["probability"][-1] == pytest.approx(1 / (r["n_amplitudes"] + 1))
        # amplitudes in deg: the largest is a few sigma of 3 deg, not a few 0.05 rad
        assert 2 * d["sigma"] < r["observed_max"] == exc["amplitude"][-1] < 5 * d["sigma"]
        assert set(r["weibull"]) >= {"shape_k", "scale", "k_std"}
        assert r["ks_statistic"] > 0 and r["ks_critical_5pct"] > 0 and r["weibull_mpm"] > 0


def test_probe_and_acceleration_channels_in_si(recording, capsys):
    path, _, _, acc, eta = recording
    rc, out, err = _run(capsys, path, "--channel", "probe/wp", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["unit"] == "m" and d["sigma"] == pytest.approx(np.std(eta), rel=1e-12)  # probe z: float64, exact
    rc, out, err = _run(capsys, path, "--channel", "crane/acc_z", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["unit"] == "m/s^2" and d["sigma"] == pytest.approx(np.std(acc[:, 2]), rel=1e-12)
    assert d["mean"] == pytest.approx(9.81, abs=0.01)  # gravity kept in the mean, amplitudes above it


def test_exposure_skip_and_plot(recording, capsys, tmp_path):
    path, t, _, _, _ = recording
    png = tmp_path / "roll.png"
    rc, out, err = _run(capsys, path, "--json", "--plot", png, "--exposure-h", "1", "--skip-s", "600")
    assert rc == 0, err
    d = json.loads(out)
    assert d["channel"] == "roll"  # the default channel
    assert d["n_samples"] == np.count_nonzero(t >= 600.0)
    assert d["exposure_s"] == 3600.0
    assert d["rayleigh_mpm"] == pytest.approx(d["sigma"] * math.sqrt(2 * math.log(3600.0 / d["tz_s"])), rel=1e-12)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000 and d["plot"] == str(png)


def test_text_summary(recording, capsys):
    rc, out, err = _run(capsys, recording[0], "--channel", "roll")
    assert rc == 0, err
    assert "Rayleigh most probable max in 3 h" in out and "zero_up" in out and "-> rayleigh" in out


def test_unknown_channel_lists_the_available_ones(recording, capsys):
    rc, out, err = _run(capsys, recording[0], "--channel", "rol", "--json")
    assert rc == 2 and out == ""
    assert err.startswith("vtwin: error: channel 'rol' is not in the recording; available: ")
    for c in ("roll", "heave", "crane/acc_z", "crane/gyro_x", "probe/wp"):
        assert c in err


def test_bad_inputs_exit_2(recording, capsys, tmp_path):
    rc, _, err = _run(capsys, recording[0], "--skip-s", "3590", "--json")  # 20 samples, < 20 cycles
    assert rc == 2 and err.startswith("vtwin: error: record has ") and "zero-up-crossing cycles" in err
    rc, _, err = _run(capsys, tmp_path / "nothing", "--json")
    assert rc == 2 and err.startswith("vtwin: error:") and "no such recording" in err
    rc, _, err = _run(capsys, recording[0], "--exposure-h", "0")
    assert rc == 2 and "--exposure-h" in err
    assert _run(capsys, "--no-such-flag")[0] == 2  # argparse usage error
