"""Limiting significant wave heights (vtwin.pages.validation_ops) and the operability validation page."""

from __future__ import annotations

import json
import math

import pytest

from vtwin.cli import main
from vtwin.ops.criteria import CriteriaSet, Criterion, OperationMode, load_criteria
from vtwin.hydro.model import build_model, load_database
from vtwin.ops.operability import predict
from vtwin.ops.limits import limiting_hs, limiting_sea_state

TP, GAMMA = 8.2, 1.0  # the paper's Table 3 sea state
HEADINGS = tuple(range(0, 360, 30))  # a coarser grid than the page's: these tests are about the solver
TOL = 0.01
DEG = math.pi / 180


@pytest.fixture(scope="module")
def wtiv():
    m = build_model("wtiv")
    return m, load_database(m, build=False)


@pytest.fixture(scope="module")
def default():
    return load_criteria()


def _mode_u(model, ds, criteria, mode, hs, heading):
    cur = heading if isinstance(heading, float) else None
    m = predict(model, ds, criteria, hs_m=hs, tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS,
                current_heading_deg=cur).modes[mode]
    if heading == "best":
        return m.best_utilisation
    if heading == "worst":
        return float(max(m.utilisation))
    return m.current_utilisation


@pytest.mark.parametrize("mode,heading", [("dp_jack_down", "best"), ("dp_jack_down", "worst"),
                                          ("dp_installation", "best"), ("passenger_msi", 100.0)])
def test_limiting_hs_is_where_utilisation_reaches_one(wtiv, default, mode, heading):
    """Linear (significant) and nonlinear (MSI) modes, best / worst / an off-grid heading: predict's
    utilisation at the returned Hs is 1 within tol, and below 1 at 0.99 Hs."""
    hs = limiting_hs(*wtiv, default, mode, tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS, heading=heading, tol=TOL)
    assert hs is not None and 0 < hs < 15
    u = _mode_u(*wtiv, default, mode, hs, heading)
    assert abs(u - 1) <= TOL  # the documented guarantee of limiting_hs
    assert _mode_u(*wtiv, default, mode, 0.99 * hs, heading) < 1.0  # monotonic u: the root is not below


def test_limiting_sea_state_reports_the_governing_criterion(wtiv, default):
    lim = limiting_sea_state(*wtiv, default, "dp_jack_down", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS,
                             heading="worst")
    p = predict(*wtiv, default, hs_m=lim.hs_m, tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS)
    m = p.modes["dp_jack_down"]
    i = list(p.headings_deg).index(lim.heading_deg)
    assert float(m.utilisation[i]) == pytest.approx(max(m.utilisation), rel=1e-12)  # exact recomputation
    assert (lim.criterion, lim.location) == m.governing[i]
    assert lim.per_criterion[f"{lim.criterion}@{lim.location}"] == pytest.approx(lim.utilisation, rel=1e-12)
    # the shipped criteria give dp_jack_down's worst heading to the leg impact (a design maximum)
    assert (lim.criterion, lim.statistic) == ("leg_impact_lateral", "max_abs")


def _roll_rms_set(limit_deg):
    c = Criterion("roll_rms", "roll", "vessel", "roll", "rms", limit_deg * DEG, "deg")
    return CriteriaSet(modes={"roll": OperationMode("roll", "roll rms only", (c,))}, path="(test)")


def _msi_set(limit_percent):
    c = Criterion("msi", "msi", "P5_helideck", "acc_z", "msi_ohanlon", limit_percent, "percent",
                  parameters={"exposure_s": 7200.0})
    return CriteriaSet(modes={"msi": OperationMode("msi", "msi only", (c,))}, path="(test)")


def test_rms_limit_doubled_doubles_limiting_hs(wtiv):
    """Linear damping and an rms criterion: the limiting Hs is proportional to the limit (1/response)."""
    model, ds = wtiv
    assert not any(v > 0 for v in model.vessel.damping.quadratic.values())  # premise: linear damping
    tol = 1e-4  # tighter than the default so that a 1 % departure from proportionality would fail
    h1 = limiting_hs(model, ds, _roll_rms_set(0.5), "roll", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS,
                     heading="worst", tol=tol)
    h2 = limiting_hs(model, ds, _roll_rms_set(1.0), "roll", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS,
                     heading="worst", tol=tol)
    # each Hs is within a relative tol of its root (u linear), so the ratio is within 2 tol / (1 - tol) of 2
    assert h2 / h1 == pytest.approx(2.0, rel=2.01 * tol)


def test_msi_limit_doubled_does_not_double_limiting_hs(wtiv):
    """MSI is not proportional to Hs: scaling a limit would be wrong, the solver must not assume it."""
    h1 = limiting_hs(*wtiv, _msi_set(5.0), "msi", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS, heading="worst")
    h2 = limiting_hs(*wtiv, _msi_set(10.0), "msi", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS, heading="worst")
    assert h2 / h1 < 1.8  # MSI grows faster than Hs near 10 %: doubling it takes far less than twice the Hs
    assert abs(_mode_u(*wtiv, _msi_set(10.0), "msi", h2, "worst") - 1) <= TOL


def test_none_when_the_limit_is_not_reached(wtiv, default):
    lim = limiting_sea_state(*wtiv, default, "dp_jack_down", tp_s=TP, gamma=GAMMA, headings_deg=HEADINGS,
                             heading="best", hs_max=0.5)
    assert lim.hs_m is None and lim.utilisation < 1 and lim.n_evaluations == 1


def test_bad_arguments(wtiv, default):
    with pytest.raises(ValueError, match="no operation mode 'nope'.*dp_jack_down"):
        limiting_hs(*wtiv, default, "nope", tp_s=TP, gamma=GAMMA)
    with pytest.raises(ValueError, match="heading must be 'best', 'worst'"):
        limiting_hs(*wtiv, default, "dp_jack_down", tp_s=TP, gamma=GAMMA, heading="median")
    with pytest.raises(ValueError, match="tol"):
        limiting_hs(*wtiv, default, "dp_jack_down", tp_s=TP, gamma=GAMMA, tol=0.0)


# ----------------------------------------------------------------------------- the page
@pytest.fixture(scope="module")
def page(tmp_path_factory):
    d = tmp_path_factory.mktemp("ops")
    md = d / "validation_operability.md"
    assert main(["validate", "--part", "operability", "--quick", "--out", str(md)]) == 0  # the CLI dispatch
    return md.read_text(), json.loads((d / "validation" / "validation_operability.json").read_text()), d


def _rows(text, header_start):
    """Cells of the rows of every table whose header line starts with ``header_start``."""
    out, inside = [], False
    for line in text.splitlines():
        if line.startswith(header_start):
            inside = True
            continue
        if inside and line.startswith("|---"):
            continue
        if inside and line.startswith("|"):
            out.append([c.strip() for c in line.strip("|").split("|")])
        else:
            inside = False
    return out


def _hs_cell(v, hs_max):
    return f"> {hs_max:g}" if v is None else f"{v:.2f}"


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_page_sections_and_figure(page):
    text, js, d = page
    for s in ("# Operability validation", "## Limiting Hs per operation mode",
              "## Comparison with the paper's operating limits (section 4.2.3)", "Likely causes",
              "## Polar diagram at Hs 2.5 m, Tp 8.2 s", "![polar](validation/ops_polar_hs2.5.png)"):
        assert s in text
    for mode in js["limits"]:
        assert f"### `{mode}`" in text
    png = d / "validation" / "ops_polar_hs2.5.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert js["quick"] is True and js["sea_states"] == [{"tp_s": TP, "gamma": GAMMA}]


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_page_numbers_equal_the_json(page):
    text, js, _ = page
    rows = _rows(text, "| Tp (s) | gamma | Hs best (m)")
    modes = list(js["limits"])
    assert len(rows) == len(modes) * len(js["sea_states"])
    for mode, row in zip(modes, rows):  # quick: one sea state, so one row per mode, in mode order
        b, w = js["limits"][mode]["best"][0], js["limits"][mode]["worst"][0]
        assert (float(row[0]), float(row[1])) == (b["tp_s"], b["gamma"])
        assert row[2].rstrip(" †") == _hs_cell(b["hs_m"], js["hs_max_m"])
        assert row[5].rstrip(" †") == _hs_cell(w["hs_m"], js["hs_max_m"])
        assert float(row[3]) == b["heading_deg"] and float(row[6]) == w["heading_deg"]
        assert row[4] == f"{b['criterion']}@{b['location']}"
    comp = _rows(text, "| paper operation | paper Hs (m) | twin mode | twin Hs")
    assert len(comp) == len(js["comparison"]) >= 4
    for row, c in zip(comp, js["comparison"]):
        assert row[2] == f"`{c['mode']}`" and float(row[1]) == c["paper_hs_m"]
        assert row[3].rstrip(" †") == _hs_cell(c["twin_hs_best_m"], js["hs_max_m"])
        assert row[4].rstrip(" †") == _hs_cell(c["twin_hs_worst_m"], js["hs_max_m"])
        if c["difference_m"] is not None:
            assert row[5] == f"{c['difference_m']:+.2f}"
            assert c["difference_m"] == pytest.approx(c["twin_hs_m"] - c["paper_hs_m"], abs=1e-12)
        assert c["cause"] in text
    assert {c["paper_hs_m"] for c in js["comparison"]} == set(js["paper_hs_limits_m"].values())
    polar = _rows(text, "| mode | best heading (deg) | utilisation at best")
    for row in polar:
        p = js["polar"]["modes"][row[0].strip("`")]
        assert row[2] == f"{p['utilisation_at_best']:.3f}" and row[4] == f"{p['utilisation_at_worst']:.3f}"


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_page_cause_numbers_follow_from_the_limits(page):
    """The generated cause text quotes the limit's own numbers, not typed ones."""
    text, js, _ = page
    for c in js["comparison"]:
        if c["twin_hs_m"] is None:
            continue
        rel = round(100 * (c["twin_hs_m"] / c["paper_hs_m"] - 1))
        assert f"({rel:+d} %)" in c["cause"], c["cause"]
