"""Diagnosis plots (vtwin.diagnosis.diagnose_plots): PNGs of the expected size, the crest-amplitude counter, bad input."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from vtwin.diagnosis import diagnose_plots as P
from vtwin.base.errors import VtwinError

DPI = P.DPI


def png_size(path) -> tuple[int, int]:
    """(width, height) in pixels from the PNG header (IHDR is the first chunk)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", "not a PNG"
    return struct.unpack(">II", data[16:24])


def check_png(path, figsize_in):
    assert path.is_file() and path.stat().st_size > 5000, "a PNG with axes, lines and text is > 5 kB"
    w, h = png_size(path)
    # +-1 px: matplotlib rounds figsize * dpi to whole pixels
    assert abs(w - figsize_in[0] * DPI) <= 1 and abs(h - figsize_in[1] * DPI) <= 1, (w, h)


def narrow_band(seed, *, n=2**20, dt=0.2, w0=1.0, bw=0.02):
    """Stationary Gaussian noise with a Gaussian spectrum at w0 (rad/s), half-width bw (rad/s); dt in s."""
    rng = np.random.default_rng(seed)
    x = np.fft.rfft(rng.standard_normal(n))
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    return np.fft.irfft(x * np.exp(-0.5 * ((w - w0) / bw) ** 2), n)


# ----------------------------------------------------------------------------------------- crest amplitudes
def test_crest_amplitudes_two_sines_with_offset():
    """y = 5 + sin t + 0.3 sin 2t = 5 + sin t (1 + 0.6 cos t): zero up-crossings of the zero-mean part
    are those of sin t (1 + 0.6 cos t > 0), and y - 5 is odd, so crest = -trough = max of
    sin t (1 + 0.6 cos t), where y' = cos t + 0.6 cos 2t = 1.2 c^2 + c - 0.6 = 0 (c = cos t)."""
    t = (np.arange(10 * 4000) + 0.5) * (2 * np.pi / 4000)  # 10 periods; half-sample offset: no sample at 0
    y = 5.0 + np.sin(t) + 0.3 * np.sin(2 * t)
    c = (-1 + math.sqrt(1 + 4 * 1.2 * 0.6)) / 2.4
    crest = math.sqrt(1 - c**2) * (1 + 0.6 * c)
    a = P.crest_amplitudes(y)
    # the first and last partial waves are dropped: crossings at 2 pi k, k = 1..9 -> 8 complete waves
    assert a.shape == (8,)
    # 1e-5: the sampled maximum misses the true one by at most (dt/2)^2 / 2 * |y''| ~ 1e-6 relative;
    # the removed mean of 10 whole periods is exact to ~1e-12
    np.testing.assert_allclose(a, crest, rtol=1e-5)


def test_crest_amplitudes_takes_larger_of_crest_and_trough():
    """Cycles of a positive half-sine of height c and a negative one of depth d: amplitude = max(c, d).
    The pairs are chosen so that sum(c) = sum(d): the signal mean is 0 and removing it changes nothing."""
    pairs = [(1.0, 2.0), (2.0, 1.0), (3.0, 0.5), (0.5, 3.0), (1.5, 1.5)]
    m = 2000
    ph = (np.arange(m) + 0.5) * (np.pi / m)  # half-sample offset: samples never land on a zero
    halves = [np.concatenate([c * np.sin(ph), -d * np.sin(ph)]) for c, d in pairs]
    # a last small wave closes the final one (symmetric: the mean stays 0); it is itself incomplete
    y = np.concatenate(halves + [0.1 * np.sin(ph), -0.1 * np.sin(ph)])
    assert abs(y.mean()) < 1e-12
    a = P.crest_amplitudes(y)
    # the first wave starts at sample 0 (no up-crossing before it): waves 2..5 are complete
    # 1e-6: the sampled peak sin(pi/2 +- pi/(2m)) is at most 1 - cos(pi / 2m) ~ 3e-7 below the true one
    np.testing.assert_allclose(a, [max(c, d) for c, d in pairs[1:]], rtol=1e-6)
    assert P.crest_amplitudes(np.sin(np.linspace(0, 1.5 * np.pi, 50))).size == 0  # no complete wave


def test_crest_amplitudes_rayleigh_on_narrow_band_noise():
    """Narrow-band Gaussian noise: amplitudes are Rayleigh, P(A > 2 sigma) = exp(-2) = 0.135."""
    y = narrow_band(1)
    a = P.crest_amplitudes(y)
    assert 30000 < a.size < 36000  # ~ duration / (2 pi / w0) = 209715 s / 6.28 s = 33400 waves
    p = float(np.mean(a > 2.0 * y.std()))
    blocks = [float(np.mean(b)) for b in np.array_split(a > 2.0 * y.std(), 20)]
    se = float(np.std(blocks)) / math.sqrt(20)  # batch means: successive waves share the slow envelope
    assert se < 0.01, f"sampling error {se:.4f} larger than planned: the test is not conclusive"
    # 0.02: ~3 standard errors (batch-means SE ~0.006 over seeds 0-2), plus the small upward bias of
    # max(|crest|, |trough|) over the envelope at 2 % bandwidth (+0.004 measured over seeds 0-2)
    assert p == pytest.approx(math.exp(-2.0), abs=0.02)
    # the counter must see waves, not samples: the fraction of samples above 2 sigma is ~0.023, far off
    assert np.mean(np.abs(y - y.mean()) > 2 * y.std()) < 0.06


# ----------------------------------------------------------------------------------------- plots
def test_plot_error_bars(tmp_path):
    before = {f"P{i}/acc_z": 0.1 * i for i in range(5)}
    after = {f"P{i}/acc_z": 0.05 * i for i in range(5)}
    after["extra"] = 0.3  # only in 'after': drawn without a 'before' bar
    p = P.plot_error_bars(tmp_path / "sub" / "err.png", before, after, title="NRMSE")
    assert p == tmp_path / "sub" / "err.png"
    check_png(p, (8.0, max(3.0, 0.32 * 6 + 1.6)))  # 6 channels: minimum height 3 in
    many = {f"ch{i:02d}/roll": float(i) for i in range(60)}
    p = P.plot_error_bars(tmp_path / "err60.png", many, {k: v / 2 for k, v in many.items()}, title="NRMSE")
    check_png(p, (8.0, 0.32 * 40 + 1.6))  # 60 channels, only the worst 40 drawn
    p = P.plot_error_bars(tmp_path / "err60b.png", many, {}, title="NRMSE", max_channels=10)
    check_png(p, (8.0, 0.32 * 10 + 1.6))


def test_plot_transfer(tmp_path):
    w = np.linspace(0.2, 1.6, 80)
    wn, z = 0.6, 0.05

    def h(zeta):
        return wn**2 / (wn**2 - w**2 - 2j * zeta * wn * w)

    p = P.plot_transfer(tmp_path / "tf.png", w, h(0.08), h(0.02), h(0.07), coherence=np.full(w.size, 0.9),
                        title="roll per wave slope", ylabel="[deg/deg]")
    check_png(p, (8.0, 6.0))
    p = P.plot_transfer(tmp_path / "tf2.png", w, h(z), h(0.02), title="no after, no coherence")
    check_png(p, (8.0, 6.0))


def test_plot_decay_overlay_trend(tmp_path):
    t = np.arange(0, 200, 0.05)

    def decay(zeta):
        return np.radians(5.0) * np.exp(-zeta * 0.5 * t) * np.cos(0.5 * t)

    check_png(P.plot_decay(tmp_path / "decay.png", t, decay(0.05), decay(0.01), decay(0.045), title="roll decay"),
              (8.0, 4.5))
    y = np.sin(0.6 * t)
    p = P.plot_overlay(tmp_path / "ov.png", t, y, 1.3 * y, 1.02 * y, title="roll", ylabel="roll [rad]",
                       window_s=60.0)
    check_png(p, (10.0, 4.0))
    check_png(P.plot_overlay(tmp_path / "ov_all.png", t, y, 1.3 * y, title="roll", ylabel="roll [rad]"), (10.0, 4.0))
    hs = np.array([0.8, 1.2, 1.6, 2.0, 2.4])
    p = P.plot_amplitude_trend(tmp_path / "trend.png", hs, 2.0 / (1 + 0.3 * hs), np.full(5, 2.0), 2.0 / (1 + 0.28 * hs),
                               xlabel="Hs [m]", ylabel="roll std / wave slope std [-]", title="roll gain vs Hs")
    check_png(p, (7.0, 4.5))


def test_plot_exceedance(tmp_path):
    y = narrow_band(2, n=2**16)
    p = P.plot_exceedance(tmp_path / "exc.png", {"recorded": 0.05 * y, "before": 0.08 * y, "after": 0.052 * y,
                                                  "other model": 0.06 * y}, title="roll amplitudes")
    check_png(p, (7.0, 4.8))


# ----------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call", [
    lambda d: P.plot_decay(d / "x.png", np.arange(10.0), np.zeros(10), np.zeros(9), title="t"),
    lambda d: P.plot_overlay(d / "x.png", [], [], [], title="t", ylabel="y"),
    lambda d: P.plot_overlay(d / "x.png", np.arange(5.0), np.zeros(5), np.zeros(5), title="t", ylabel="y",
                             window_s=0.0),
    lambda d: P.plot_transfer(d / "x.png", np.arange(4.0), np.ones(4), np.ones(4), coherence=np.ones(3), title="t"),
    lambda d: P.plot_amplitude_trend(d / "x.png", [1, 2], [1, 2], [[1, 2]], xlabel="x", ylabel="y", title="t"),
    lambda d: P.plot_error_bars(d / "x.png", {}, {}, title="t"),
    lambda d: P.plot_error_bars(d / "x.png", {"a": "big"}, {}, title="t"),
    lambda d: P.plot_exceedance(d / "x.png", {}, title="t"),
    lambda d: P.plot_exceedance(d / "x.png", {"recorded": np.linspace(0, 1, 50)}, title="t"),  # no wave
    lambda d: P.crest_amplitudes([1.0, np.nan, 2.0]),
    lambda d: P.crest_amplitudes([1.0]),
], ids=["length", "empty", "window", "coherence", "2d", "no-channels", "not-number", "no-series", "no-wave",
        "nan", "one-sample"])
def test_bad_input_raises(call, tmp_path):
    with pytest.raises(P.PlotError) as exc:
        call(tmp_path)
    assert isinstance(exc.value, VtwinError) and isinstance(exc.value, ValueError)
    assert "\n" not in str(exc.value) and len(str(exc.value)) > 15  # one-line message for the CLI
    assert not (tmp_path / "x.png").exists()
