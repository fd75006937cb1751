"""Scatter diagrams (scatter/1), Tz -> Tp conversion and long-term operability (vtwin.signals.scatter)."""

import math

import numpy as np
import pytest
import yaml

from vtwin.base.errors import VtwinError
from vtwin.signals.scatter import (PM_TP_OVER_TZ, ScatterError, builtin_scatters, load_scatter, make_scatter,
                           operability_pct, per_heading_operability, plot_operability, tp_over_tz)
from vtwin.signals.spectra import jonswap, spectral_moment

SHIPPED = "north_atlantic_iacs34"


# ----------------------------------------------------------------------------- shipped table
def test_shipped_table_loads_and_matches_source_totals():
    s = load_scatter(SHIPPED)
    assert SHIPPED in builtin_scatters()
    assert s.occurrences.shape == (17, 18) and s.probability.shape == (17, 18)
    # Normalisation: float rounding of a 306-term sum only.
    assert s.probability.sum() == pytest.approx(1.0, abs=1e-12)
    # The source prints a total of 100000 occurrences; the 0.1-rounded cells sum to it (float sum of
    # one-decimal numbers: 1e-6 covers the binary rounding).
    assert s.occurrences.sum() == pytest.approx(100000.0, abs=1e-6)
    assert s.period_kind_original == "tz" and s.gamma == 1.0
    np.testing.assert_allclose(s.tz_s, np.arange(1.5, 18.6, 1.0))
    np.testing.assert_allclose(s.hs_m, np.arange(0.5, 16.6, 1.0))
    np.testing.assert_allclose(s.hs_edges_m, np.arange(0.0, 17.1, 1.0))
    # Tp = (5 pi / 4)^(1/4) Tz for the Pierson-Moskowitz sea states the source prescribes
    # (rtol: quadrature accuracy of tp_over_tz, ~1e-10).
    np.testing.assert_allclose(s.tp_s, s.tz_s * PM_TP_OVER_TZ, rtol=1e-9)
    # Row Hs = 0.5 m: the source's cells sum to 3050.4 (printed SUM 3050).
    assert s.occurrences[0].sum() == pytest.approx(3050.4, abs=1e-9)
    assert "Table 3" in s.source and "IACS" in s.source


def test_shipped_stated_sums_catch_a_mistyped_cell(tmp_path):
    from vtwin.signals.scatter import _scatter_root

    data = yaml.safe_load((_scatter_root() / f"{SHIPPED}.yaml").read_text())
    data["occurrences"][3][7] += 10.0  # one transcription error of 10 occurrences
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ScatterError, match="stated_row_sums\\[3\\]"):
        load_scatter(p)


# ----------------------------------------------------------------------------- bad input
def _base():
    return {"schema": "scatter/1", "description": "test", "source": "hand-made", "period_kind": "tp",
            "hs_m": [1.0, 3.0], "tp_s": [5.0, 10.0], "occurrences": [[1, 2], [3, 4]]}


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(hs_m=[3.0, 1.0]), "hs_m must be strictly increasing"),
    (lambda d: d.update(tp_s=[5.0, 5.0]), "tp_s must be strictly increasing"),
    (lambda d: d.update(occurrences=[[1, -2], [3, 4]]), "is negative"),
    (lambda d: d.update(occurrences=[[1, 2, 3], [3, 4, 5]]), "shape \\(2, 3\\) but must be \\(2, 2\\)"),
    (lambda d: d.update(occurrences=[[1, 2], [3]]), "2 columns per row"),
    (lambda d: d.update(occurrences=[[0, 0], [0, 0]]), "all zero"),
    (lambda d: d.update(colour="blue"), "unknown key\\(s\\) colour"),
    (lambda d: d.pop("schema"), "missing 'schema'"),
    (lambda d: d.update(schema="scatter/0"), "this reader understands"),
    (lambda d: d.pop("source"), "missing key\\(s\\) source"),
    (lambda d: d.update(period_kind="tz"), "'tz_s' .* is missing"),
    (lambda d: d.update(tz_s=[3.0, 7.0]), "also has 'tz_s'"),
    (lambda d: d.update(period_kind="te"), "period_kind must be"),
    (lambda d: d.update(gamma=0), "gamma must be a finite number > 0"),
    (lambda d: d.update(hs_m=[-1.0, 3.0]), "hs_m must be > 0"),
    (lambda d: d.update(hs_edges_m=[0, 4, 5]), "hs_m\\[1\\] = 3 m is not inside"),
])
def test_bad_files_raise_clear_errors(tmp_path, edit, match):
    d = _base()
    edit(d)
    p = tmp_path / "t.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    with pytest.raises(ScatterError, match=match) as exc:
        load_scatter(p)
    assert isinstance(exc.value, VtwinError)
    assert str(p) in str(exc.value)  # every message names the file


def test_unknown_name_and_missing_file():
    with pytest.raises(ScatterError, match="north_atlantic_iacs34"):  # lists the built-ins
        load_scatter("no_such_table")
    with pytest.raises(ScatterError, match="no such file"):
        load_scatter("/nonexistent/x.yaml")


def test_csv_variant_equals_yaml(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("# a comment\n# description: test\n# source: hand-made\n# gamma: 2\n"
                 "hs_m/tz_s, 5, 10\n1, 1, 2\n3, 3, 4\n")
    s = load_scatter(p)
    np.testing.assert_allclose(s.probability, [[0.1, 0.2], [0.3, 0.4]], rtol=1e-15)
    assert s.gamma == 2.0 and s.period_kind_original == "tz"
    np.testing.assert_allclose(s.tp_s, np.array([5.0, 10.0]) * tp_over_tz(2.0), rtol=1e-15)
    p.write_text("# description: test\n# source: x\nhs/tp, 5, 10\n1, 1, 2\n")
    with pytest.raises(ScatterError, match="'hs_m/tp_s' or 'hs_m/tz_s'"):
        load_scatter(p)
    p.write_text("# description: test\n# source: x\nhs_m/tp_s, 5, 10\n1, 1\n")
    with pytest.raises(ScatterError, match="row 2 has 1 occurrences"):
        load_scatter(p)


# ----------------------------------------------------------------------------- Tz -> Tp
def test_tp_over_tz_pierson_moskowitz_closed_form():
    # PM: m_n = B^((n-4)/4) Gamma((4-n)/4) / 4, B = 5/4 wp^4  =>  Tp/Tz = (5 pi/4)^(1/4).
    closed = (5.0 * math.pi / 4.0) ** 0.25
    assert closed == pytest.approx(1.4077, abs=5e-5)  # the commonly quoted 1.408
    assert tp_over_tz(1.0) == pytest.approx(closed, rel=1e-9)  # quadrature epsrel 1e-12 per piece


def test_tp_over_tz_jonswap_against_grid_moments():
    # Independent check on a fine trapezoid grid with spectra.spectral_moment (Tp = 10 s).
    w = np.concatenate([np.linspace(0.1, 3.0, 60001)[:-1], np.geomspace(3.0, 300.0, 20001)])
    for gamma in (2.0, 3.3, 6.0):
        s = jonswap(w, 2.0, 10.0, gamma)
        tz = 2 * math.pi * math.sqrt(spectral_moment(w, s, 0) / spectral_moment(w, s, 2))
        # rtol 2e-5: the grid omits the m2 tail above 300 rad/s (~1e-5 relative) and has O(dw^2) error.
        assert tp_over_tz(gamma) == pytest.approx(10.0 / tz, rel=2e-5)
    r = [tp_over_tz(g) for g in (1.0, 2.0, 3.3, 5.0, 7.0)]
    assert all(a > b for a, b in zip(r, r[1:]))  # narrower peak: Tz closer to Tp
    assert 1.25 < tp_over_tz(3.3) < 1.32  # the usual ~1.29 for gamma 3.3 (loose: a sanity bound)


# ----------------------------------------------------------------------------- operability
def _two_by_two(kind="tp"):
    return make_scatter([1.0, 3.0], [5.0, 10.0], [[1, 2], [3, 4]], period_kind=kind, gamma=1.0,
                        description="2x2", source="hand-made")


def test_infinite_limit_gives_100_and_zero_limit_gives_0():
    s = load_scatter(SHIPPED)
    for lim in (lambda tp: None, lambda tp: math.inf, ([2.0, 30.0], [np.inf, np.inf])):
        r = operability_pct(s, lim)
        assert r.operability_pct == pytest.approx(100.0, abs=1e-10)  # sum of probabilities = 1
        assert r.operable.all()
    # Below the smallest class (edge 0 m): nothing operable, with either cell rule.
    for rule in ("uniform", "centre"):
        assert operability_pct(s, lambda tp: 0.0, cell_rule=rule).operability_pct == 0.0
    assert operability_pct(s, lambda tp: 0.4, cell_rule="centre").operability_pct == 0.0  # centre 0.5 > 0.4


def test_operability_monotonic_in_the_limit():
    s = load_scatter(SHIPPED)
    limits = np.linspace(0.0, 18.0, 73)
    ops = [operability_pct(s, lambda tp, h=h: h).operability_pct for h in limits]
    assert np.all(np.diff(ops) >= -1e-12)  # non-decreasing (float round-off only)
    assert ops[0] == 0.0 and ops[-1] == pytest.approx(100.0, abs=1e-10)
    # Uniform rule, limit on a class edge: exactly the cumulative Hs marginal.
    r = operability_pct(s, lambda tp: 3.0)
    assert r.operability_pct == pytest.approx(100 * s.marginal_hs[:3].sum(), rel=1e-12)
    assert r.operability_pct == pytest.approx((3050.4 + 22575.4 + 23810.4) / 1000.0, rel=1e-12)


def test_two_by_two_exact_values():
    s = _two_by_two()
    np.testing.assert_allclose(s.hs_edges_m, [0.0, 2.0, 4.0])
    lim = ([5.0, 10.0], [1.0, 3.0])
    r = operability_pct(s, lim)
    # uniform: Tp 5 (limit 1): Hs class [0,2] half, [2,4] none; Tp 10 (limit 3): [0,2] all, [2,4] half
    np.testing.assert_allclose(r.fraction, [[0.5, 1.0], [0.0, 0.5]], atol=1e-15)
    assert r.operability_pct == pytest.approx(100 * (0.1 * 0.5 + 0.2 + 0.4 * 0.5), rel=1e-14)  # 45 %
    c = operability_pct(s, lim, cell_rule="centre")  # centres 1 <= 1, 3 <= 3 count fully
    assert c.operability_pct == pytest.approx(70.0, rel=1e-14)
    assert not r.notes


def test_interpolation_in_tp_and_end_values_held():
    s = _two_by_two()
    r = operability_pct(s, ([4.0, 8.0], [0.0, 4.0]))
    # Tp 5 -> limit 1 (linear); Tp 10 -> beyond the grid, end value 4 held (note).
    np.testing.assert_allclose(r.hs_limit_m, [1.0, 4.0], rtol=1e-15)
    assert r.operability_pct == pytest.approx(100 * (0.1 * 0.5 + 0.2 + 0.4), rel=1e-14)  # 65 %
    assert len(r.notes) == 1 and "end values of the limit are held" in r.notes[0]
    # A segment next to an inf node is inf inside; a finite node is exact.
    r = operability_pct(s, ([5.0, 6.0, 12.0], [1.0, np.inf, np.inf]))
    np.testing.assert_array_equal(r.hs_limit_m, [1.0, np.inf])
    # The callable sees the Tp centres (converted from Tz when the table is in Tz).
    seen = []
    operability_pct(_two_by_two("tz"), lambda tp: seen.append(tp) or 2.0)
    np.testing.assert_allclose(seen, np.array([5.0, 10.0]) * PM_TP_OVER_TZ, rtol=1e-9)


def test_bad_limits_raise():
    s = _two_by_two()
    with pytest.raises(ScatterError, match="NaN"):
        operability_pct(s, ([5.0, 10.0], [1.0, np.nan]))
    with pytest.raises(ScatterError, match="negative"):
        operability_pct(s, lambda tp: -1.0)
    with pytest.raises(ScatterError, match="returned 'x'"):
        operability_pct(s, lambda tp: "x")
    with pytest.raises(ScatterError, match="one limit per grid period"):
        operability_pct(s, ([5.0, 10.0], [1.0]))
    with pytest.raises(ScatterError, match="cell_rule"):
        operability_pct(s, lambda tp: 1.0, cell_rule="mean")


def test_per_heading_operability():
    s = _two_by_two()
    grid = [5.0, 10.0]
    lims = np.array([[1.0, 3.0], [0.0, 0.0], [np.inf, np.inf]])
    ops = per_heading_operability(s, grid, lims)
    np.testing.assert_allclose(ops, [45.0, 0.0, 100.0], rtol=1e-14)
    with pytest.raises(ScatterError, match="\\(n_heading, 2\\)"):
        per_heading_operability(s, grid, np.ones((3, 3)))


def test_plot_operability(tmp_path):
    h = np.arange(0.0, 360.0, 30.0)
    modes = {"crane": 50 + 40 * np.cos(np.radians(h - 180)), "transit": np.full(h.size, 95.0)}
    for kind in ("polar", "bar"):
        p = plot_operability(tmp_path / f"op_{kind}.png", h, modes, title="test", kind=kind)
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000
    with pytest.raises(ScatterError, match="shape"):
        plot_operability(tmp_path / "x.png", h, {"a": [1.0, 2.0]})
