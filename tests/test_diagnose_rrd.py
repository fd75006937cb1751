"""Diagnosis .rrd (vtwin_viewer.diagnose_rrd): written, read back with rr.chunk.RrdReader, checked."""

from __future__ import annotations

import time

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from vtwin_viewer import diagnose_rrd as D  # noqa: E402
from vtwin.base.errors import VtwinError  # noqa: E402

CHANNELS = ("P3_fwd_jacking_guide/acc_z", "roll", "P1 main crane/acc_x")


def rrd_chunks(path) -> dict:
    """entity path -> list of (is_static, record batch) (as in tests/test_viewer.py)."""
    out: dict = {}
    for c in rr.chunk.RrdReader(path).stream().to_chunks():
        out.setdefault(c.entity_path, []).append((c.is_static, c.to_record_batch()))
    return out


def temporal(chunks, entity, column):
    ts, vs = [], []
    for static, rb in chunks.get(entity, []):
        if static or column not in rb.schema.names:
            continue
        ts += [x.value * 1e-9 for x in rb.column(D.TIMELINE)]
        vs += [row[0] if row else None for row in rb.column(column).to_pylist()]
    order = np.argsort(ts, kind="stable")
    return np.asarray(ts)[order], np.asarray([vs[i] for i in order], dtype=float)


def static_value(chunks, entity, column):
    for static, rb in chunks.get(entity, []):
        if static and column in rb.schema.names:
            return rb.column(column).to_pylist()[0]
    return None


def make_runs():
    """Two trials; the twins sampled differently from the recording; trial B has no 'after'."""
    t_rec = np.arange(0.0, 30.0, 0.05)  # 600 samples at 20 Hz
    t_twin = np.arange(0.0, 30.0, 0.1)  # 300 samples at 10 Hz
    runs = {}
    for trial, series in (("trial_A", ("recorded", "before", "after")), ("trial B", ("recorded", "before"))):
        runs[trial] = {}
        for s in series:
            t = t_rec if s == "recorded" else t_twin
            runs[trial][s] = {c: (t, (k + 1) * np.sin(0.5 * t) + (0.1 if s == "before" else 0.0))
                              for k, c in enumerate(CHANNELS)}
    return runs


def test_write_and_read_back(tmp_path):
    runs = make_runs()
    out = D.write_diagnosis_rrd(tmp_path / "sub" / "diag.rrd", runs,
                                summary={"effect": "quadratic roll damping", "nrmse": {"roll": {"before": 0.41,
                                                                                                 "after": 0.12}}})
    assert out == tmp_path / "sub" / "diag.rrd" and out.is_file()
    reader = rr.chunk.RrdReader(out)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    ch = rrd_chunks(out)

    expected = {D.entity_path(tr, c, s) for tr, bys in runs.items() for s, cs in bys.items() for c in cs}
    assert len(expected) == 3 * 3 + 2 * 3
    data_entities = {e for e in ch if e.startswith("/trial")}
    assert data_entities == expected
    # channel names with '/' become sub-paths; other characters are escaped, not split
    assert "/trial_A/P3_fwd_jacking_guide/acc_z/recorded" in ch
    assert r"/trial\ B/P1\ main\ crane/acc_x/before" in ch
    assert not any(e.endswith("/after") and e.startswith("/trial\\ B") for e in ch)

    for trial, bys in runs.items():
        for s, cs in bys.items():
            for c, (t, v) in cs.items():
                e = D.entity_path(trial, c, s)
                ts, vs = temporal(ch, e, "Scalars:scalars")
                assert len(ts) == len(t)  # every sample, none dropped or doubled
                np.testing.assert_allclose(ts, t, atol=1e-9)  # the timeline is integer ns
                np.testing.assert_allclose(vs, v, rtol=0, atol=0)  # float64 scalars: stored exactly
                name, rgb = D.SERIES[s]
                assert static_value(ch, e, "SeriesLines:names") == [name]
                color = static_value(ch, e, "SeriesLines:colors")[0]
                assert color == (rgb[0] << 24) | (rgb[1] << 16) | (rgb[2] << 8) | 0xFF  # packed RGBA

    text = static_value(ch, "/summary", "TextDocument:text")
    assert text is not None and "quadratic roll damping" in text[0] and "| roll | 0.41 | 0.12 |" in text[0]
    assert static_value(ch, "/summary", "TextDocument:media_type") == ["text/markdown"]


def test_no_summary_no_blueprint(tmp_path):
    out = D.write_diagnosis_rrd(tmp_path / "d.rrd", {"t": {"recorded": {"x": ([0.0, 1.0], [1.0, 2.0])}}},
                                blueprint=False)
    assert len(rr.chunk.RrdReader(out).blueprints()) == 0
    ch = rrd_chunks(out)
    assert "/summary" not in ch and "/t/x/recorded" in ch


def test_many_channels_fast(tmp_path):
    """40 channels x 3 series x 20 min at 20 Hz (2.9 M samples): columns, not one log call per sample."""
    t = np.arange(0.0, 1200.0, 0.05)
    y = np.sin(0.6 * t)
    runs = {"trial": {s: {f"P{i}/acc_z": (t, y + i) for i in range(40)} for s in D.SERIES}}
    w0 = time.perf_counter()
    out = D.write_diagnosis_rrd(tmp_path / "big.rrd", runs)
    wall = time.perf_counter() - w0
    # 10 s: ~0.6 s measured on 2 shared cores (the 3 h case, 18x more, took 5.3 s); one rr.log per sample
    # would take minutes
    assert wall < 10.0, f"{wall:.1f} s"
    assert out.stat().st_size > 2.9e6 * 8  # at least the float64 values are in the file


@pytest.mark.parametrize("runs, match", [
    ({}, "runs is empty"),
    ({"t": {"twin": {"x": ([0.0], [1.0])}}}, "series 'twin'"),
    ({"t": {"recorded": {"x": ([0.0, 1.0], [1.0])}}}, "2 times but 1 values"),
    ({"t": {"recorded": {"x": ([0.0, np.nan], [1.0, 2.0])}}}, "NaN"),
    ({"t": {"recorded": {"x": "abc"}}}, "not a pair"),
    ({"t": {"recorded": {"/": ([0.0], [1.0])}}}, "empty channel name"),
])
def test_bad_runs(tmp_path, runs, match):
    with pytest.raises(D.DiagnoseRrdError, match=match) as exc:
        D.write_diagnosis_rrd(tmp_path / "bad.rrd", runs)
    assert isinstance(exc.value, VtwinError) and isinstance(exc.value, ValueError)
    assert not (tmp_path / "bad.rrd").exists()  # checked before the file is opened
