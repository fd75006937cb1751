"""Operability validation: limiting significant wave heights against the WTIV paper (``vtwin validate --part
operability``).

* :func:`write_operability_validation` -- ``docs/validation_operability.md``: limiting Hs per mode of the
  shipped criteria over a Tp grid, the comparison with the operating limits of Xiahou et al. (2025)
  section 4.2.3 (``001_...`` line 219), a polar diagram at Hs 2.5 m, Tp 8.2 s
  (``docs/validation/ops_polar_hs2.5.png``) and the numbers in
  ``docs/validation/validation_operability.json``.  Every twin number is computed in the run that writes
  the page; paper values carry their section or table.

The limiting Hs is the root finding of :func:`vtwin.ops.limits.limiting_sea_state`.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from vtwin.ops.criteria import CriteriaSet, Criterion, OperationMode, load_criteria
from vtwin.hydro.model import build_model, load_database
from vtwin.ops.operability import DEFAULT_EXPOSURE_S, polar_plot, predict
from vtwin.base.jsonsafe import json_safe
from vtwin.ops.limits import HS_MAX_M, TOL, HsLimit, limiting_sea_state, steepness
from vtwin.pages.validation import WTIV_SEA, WTIV_TABLE8, WTIV_TABLE9

__all__ = ["write_operability_validation", "PAPER_HS_LIMITS", "TP_GRID_S", "GAMMAS"]

# ----------------------------------------------------------------------------- paper values and grids
# 001_d0cec220d5bc6832.txt section 4.2.3 (line 219): operating limits, maximum significant wave height
PAPER_HS_LIMITS = {
    "coastal_transit_dp_jack_up": {
        "hs_m": 6.0,
        "text": "coastal transit and DP jack-up operations (crew and construction personnel on board, deck "
                "fully loaded): comfort and safety of the loaded voyage"},
    "dp_jack_down": {
        "hs_m": 2.5,
        "text": "DP and jack-down phase: DP capability and the seabed impact load on the spudcans"},
    "ocean_transit": {
        "hs_m": 9.0,
        "text": "ocean transit (little deck cargo): crew comfort and the structural strength of the legs"},
}
TP_GRID_S = (6.0, 7.0, WTIV_SEA["tp_s"], 10.0, 12.0)  # around Table 3's Tp 8.2 s
GAMMAS = (WTIV_SEA["gamma"], 3.3)  # Table 3: gamma 1.0 (Pierson-Moskowitz); 3.3 the JONSWAP mean
QUICK_SEA_STATES = ((WTIV_SEA["tp_s"], WTIV_SEA["gamma"]),)  # quick: Table 3's sea state only
HEADINGS_DEG = tuple(float(h) for h in range(0, 360, 15))
POLAR_SEA = {"hs_m": 2.5, "tp_s": WTIV_SEA["tp_s"], "gamma": WTIV_SEA["gamma"]}  # the paper's jack-down limit
# API RP 2MET (2014) as quoted by the IADC lexicon ("wave steepness"): the significant steepness
# Hs / (g Tp^2 / 2 pi) of severe sea states is typically 1/16 to 1/20; limits in steeper seas are flagged
STEEP_SP = 1.0 / 16.0
# the paper's limits are round numbers ("generally controlled within 6.0 m"): within 10 % counts as agreement
AGREE_REL = 0.10
_LINEAR_STATS = ("rms", "significant", "max_abs")

# paper operation -> twin modes, the heading basis of the headline number, and why
_TRANSIT = "judgement: in transit the route sets the course, so the worst heading bounds the limit"
MAPPING = [
    {"paper": "coastal_transit_dp_jack_up", "mode": "coastal_transit", "basis": "worst", "basis_why": _TRANSIT,
     "why": "Table 10's 'coastal transit' column (light manual work, 0.2 g; pitch 1.5 deg) is the criterion set "
            "the paper names for the loaded coastal voyage"},
    {"paper": "coastal_transit_dp_jack_up", "mode": "dp_installation", "basis": "best",
     "basis_why": "judgement: on DP the vessel sets its heading to the weather, so the best heading applies",
     "why": "Table 10's 'DP and installation' column (heavy manual work 0.15 g, MSI 10 %) is the paper's "
            "criterion set for DP jack-up work with construction personnel on board"},
    {"paper": "coastal_transit_dp_jack_up", "mode": "crane_rest", "basis": "worst",
     "basis_why": "the limit was scaled from Table 9's heading of the maximum",
     "why": "project limit derived from the paper's own 6.0 m (Table 9 P1 acceleration scaled to 6.0 m): "
            "a consistency check of the twin's crane-rest acceleration, not an independent criterion"},
    {"paper": "dp_jack_down", "mode": "dp_jack_down", "basis": "worst",
     "basis_why": "the limits were scaled from Table 8's worst heading; on DP the best heading would be "
                  "chosen, so the best-heading column is the operational value",
     "why": "project limits derived from the paper's own 2.5 m (Table 8 roll and pitch scaled to 2.5 m, "
            "spudcan heave from lever arms): a consistency check of the twin's motions"},
    {"paper": "ocean_transit", "mode": "ocean_transit", "basis": "worst", "basis_why": _TRANSIT,
     "why": "Table 10's 'ocean transit' column (navy crew, 0.275 g; pitch 1.5 deg)"},
]
# Table 10 criteria whose column is a reconstruction (docs/criteria.md)
RECONSTRUCTED = {"pitch_rms": "the pitch row of Table 10 lost its columns in the extraction; its 1.5 deg is "
                              "assigned to ocean and coastal transit (docs/criteria.md)"}
# what the paper's number covers that the criteria do not model (judgement, from the paper's text)
NOT_MODELLED = {
    "coastal_transit_dp_jack_up": "safety of the deck cargo and its sea fastening",
    "dp_jack_down": "the DP capability (station keeping against wind, current and drift forces) and the "
                    "spudcan impact load itself",
    "ocean_transit": "the structural strength of the legs",
}


# ----------------------------------------------------------------------------- the page
def _fmt_hs(lim: HsLimit) -> str:
    if lim.hs_m is None:
        return f"> {lim.hs_max_m:g}"
    return f"{lim.hs_m:.2f}" + (" †" if steepness(lim.hs_m, lim.tp_s) > STEEP_SP else "")


def _gov(lim: HsLimit) -> str:
    return f"{lim.criterion}@{lim.location}" if lim.criterion else "-"


def _reference_response(model, ds, headings) -> dict:
    """Twin's significant (2 rms) roll and pitch (deg) and vertical acceleration (m/s^2) per point and
    heading in Table 3's sea state, from :func:`predict` with unit-limit rms criteria."""
    crit = [Criterion("roll", "ref", "vessel", "roll", "rms", 1.0, "rad"),
            Criterion("pitch", "ref", "vessel", "pitch", "rms", 1.0, "rad")]
    crit += [Criterion("acc_z", "ref", p, "acc_z", "rms", 1.0, "m/s2") for p in model.vessel.points]
    cs = CriteriaSet(modes={"ref": OperationMode("ref", "reference channels", tuple(crit))}, path="(reference)")
    p = predict(model, ds, cs, hs_m=WTIV_SEA["hs_m"], tp_s=WTIV_SEA["tp_s"], gamma=WTIV_SEA["gamma"],
                headings_deg=headings)
    pc = p.modes["ref"].per_criterion
    hl = [float(h) for h in p.headings_deg]
    out = {}
    for (cid, loc), u in pc.items():
        scale = 2 * (180 / math.pi if cid in ("roll", "pitch") else 1.0)
        key = cid if loc == "vessel" else f"acc_z@{loc}"
        out[key] = {f"{h:g}": float(v) * scale for h, v in zip(hl, u)}
    return out


def _paper_response(criterion_channel, location):
    """(paper significant value, heading, table, unit) for the governing channel, or None."""
    if location == "vessel" and criterion_channel in ("roll", "pitch"):
        key = f"{criterion_channel}_deg"
        rows = [(m[key][0], h) for h, m in WTIV_TABLE8.items() if key in m]
        v, h = max(rows)
        return v, float(h), "Table 8, experiment, largest over its headings", "deg", criterion_channel
    if criterion_channel == "acc_z" and location in WTIV_TABLE9:
        v, _, _, h = WTIV_TABLE9[location]
        return v, float(h), "Table 9, heading of the maximum", "m/s^2", f"acc_z@{location}"
    return None


def _without(criteria: CriteriaSet, mode: str, cid: str) -> CriteriaSet | None:
    """``criteria`` with ``mode`` stripped of criterion ``cid`` (all its locations); None if nothing is left."""
    m = criteria.modes[mode]
    rest = tuple(c for c in m.criteria if c.id != cid)
    if not rest:
        return None
    return CriteriaSet(modes={mode: OperationMode(m.id, m.description, rest, m.source)}, path=criteria.path)


def _cause(item, lim, other, lims_all, mode_criteria, ref, paper_hs, without, linear) -> str:
    """Text of the likely cause of a difference, generated from the numbers' relations.

    lim : the headline :class:`HsLimit` (item's heading basis); other : the other basis's limit;
    lims_all : the basis's limits over the sea states; without : the limit with the governing criterion
    removed (None if it is the mode's only criterion); linear : the vessel's damping is linear."""
    mode = item["mode"]
    if lim.hs_m is None:
        return (f"No criterion of `{mode}` reaches its limit below {lim.hs_max_m:g} m at this Tp: the twin's "
                f"criteria do not limit this operation (utilisation {lim.utilisation:.2f} at "
                f"{lim.hs_max_m:g} m); the paper's limit must come from what the criteria leave out "
                f"(judgement: {NOT_MODELLED[item['paper']]}).")
    rel = lim.hs_m / paper_hs - 1.0
    crit_by_id = {c.id: c for c in mode_criteria}
    c = crit_by_id[lim.criterion]
    parts = [f"Governed by `{lim.criterion}` ({c.statistic} of {c.channel}) at {lim.location}, heading "
             f"{lim.heading_deg:g} deg."]
    if abs(rel) <= AGREE_REL:
        parts.append(f"The twin's limit is within {100 * AGREE_REL:.0f} % of the paper's ({100 * rel:+.0f} %).")
    elif rel > 0:
        parts.append(f"The twin allows more than the paper ({100 * rel:+.0f} %): the paper's number also covers "
                     f"what the criteria do not model (judgement: {NOT_MODELLED[item['paper']]}).")
    else:
        parts.append(f"The twin is more restrictive than the paper ({100 * rel:+.0f} %).")
    if other.hs_m is not None:
        lo_, hi_ = sorted((lim.hs_m, other.hs_m))
        if lo_ <= paper_hs <= hi_:
            parts.append(f"The paper's value lies between the twin's worst- and best-heading limits "
                         f"({lo_:.2f}-{hi_:.2f} m): the comparison turns on the heading basis.")
    elif paper_hs >= lim.hs_m:
        parts.append(f"At the other heading basis no criterion is reached below {other.hs_max_m:g} m.")
    rest = sorted(((u, k) for k, u in lim.per_criterion.items()
                   if math.isfinite(u) and k.split("@")[0] != lim.criterion), reverse=True)
    seen, nxt = set(), []
    for u, k in rest:
        if k.split("@")[0] not in seen:
            seen.add(k.split("@")[0])
            nxt.append(f"`{k}` {u:.2f}")
    if nxt:
        parts.append("Utilisation of the mode's other criteria at the limit: " + ", ".join(nxt[:3]) + ".")
    pr = _paper_response(c.channel, lim.location)
    if pr is not None:
        pv, ph, table, unit, key = pr
        tv = ref[key][f"{ph:g}"]
        ratio = tv / pv
        parts.append(f"At Table 3's sea state (Hs {WTIV_SEA['hs_m']} m, Tp {WTIV_SEA['tp_s']} s, gamma "
                     f"{WTIV_SEA['gamma']}) the twin's significant {key} at heading {ph:g} deg is {tv:.3g} {unit} "
                     f"against the paper's {pv:.3g} {unit} ({table}): ratio {ratio:.2f}.")
        if c.statistic in _LINEAR_STATS and linear:
            parts.append(f"The criterion is linear in Hs, so on the paper's measured response it would give "
                         f"about {lim.hs_m * ratio:.2f} m (the twin's limit times the ratio; judgement: if the "
                         f"ratio holds at the governing heading and period).")
        if round(lim.heading_deg, 6) not in {float(h) for h in WTIV_TABLE8}:
            parts.append(f"The governing heading {lim.heading_deg:g} deg is not among those the paper tested "
                         f"({', '.join(f'{h:g}' for h in WTIV_TABLE8)} deg).")
    elif c.channel == "disp_z":
        parts.append("The paper gives no vertical motion at this point (Table 8 has the CoG heave only): the "
                     "criterion's limit is a project estimate with lever arms, so this difference is not a "
                     "response difference the paper can check.")
    if without is not None and abs(rel) > AGREE_REL:
        w = f"{without.hs_m:.2f} m, governed by `{_gov(without)}`" if without.hs_m is not None else \
            f"above {without.hs_max_m:g} m"
        parts.append(f"Without `{lim.criterion}` the mode's limit would be {w}.")
    if lim.criterion in RECONSTRUCTED and item["paper"] != "dp_jack_down":
        parts.append(f"Judgement: {RECONSTRUCTED[lim.criterion]}.")
    if (rel < -AGREE_REL and item["paper"] != "dp_jack_down"
            and linear and all(x.statistic == "rms" for x in mode_criteria)):
        parts.append(f"Table 10 does not say which statistic its values are; they are read as RMS "
                     f"(docs/criteria.md). Read as significant amplitudes (2 rms), every limit of this mode "
                     f"doubles, and so does its limiting Hs: {2 * lim.hs_m:.2f} m.")
    grid = [x for x in lims_all if x.hs_m is not None]
    if len(grid) > 1:
        lo = min(grid, key=lambda x: x.hs_m)
        hi = max(grid, key=lambda x: x.hs_m)
        parts.append(f"Over the sea-state grid the limit ranges {lo.hs_m:.2f}-{hi.hs_m:.2f} m (lowest at Tp "
                     f"{lo.tp_s:g} s, gamma {lo.gamma:g}); the paper gives one number without a period.")
    if steepness(lim.hs_m, lim.tp_s) > STEEP_SP:
        parts.append(f"At Tp {lim.tp_s:g} s this Hs is steeper than 1/16 (steepness "
                     f"{steepness(lim.hs_m, lim.tp_s):.3f}), beyond the severe sea states of API RP 2MET: rare "
                     "at this period.")
    return " ".join(parts)


def start_page(doc_path):
    """Common start of the wtiv validation pages: (start time, page path, its ``validation/`` figure folder
    (created), wtiv model, its shipped database, the shipped criteria)."""
    t0 = time.perf_counter()
    doc = Path(doc_path)
    figs = doc.parent / "validation"
    figs.mkdir(parents=True, exist_ok=True)
    model = build_model("wtiv")
    return t0, doc, figs, model, load_database(model, build=False), load_criteria()


def write_operability_validation(doc_path: str | Path = "docs/validation_operability.md", *,
                                 quick: bool = False) -> dict:
    """Write the operability validation page, its polar figure and its JSON.

    Parameters
    ----------
    doc_path : markdown file; the figure and ``validation_operability.json`` go to ``validation/`` beside it
    quick : Table 3's sea state only (Tp 8.2 s, gamma 1.0; for tests) instead of the Tp x gamma grid

    Returns
    -------
    dict
        The numbers written to the JSON.
    """
    t0, doc, figs, model, ds, criteria = start_page(doc_path)
    crit_v, crit_notes = criteria.for_vessel(list(model.vessel.points))
    headings = HEADINGS_DEG
    sea_states = list(QUICK_SEA_STATES) if quick else [(tp, g) for g in GAMMAS for tp in TP_GRID_S]
    linear = not any(b2 > 0 for b2 in model.vessel.damping.quadratic.values())
    limits = {}  # mode -> option -> list of HsLimit in sea_states order
    notes = set()
    for mid in crit_v.modes:
        if not crit_v.modes[mid].criteria:
            continue
        limits[mid] = {}
        for opt in ("best", "worst"):
            limits[mid][opt] = []
            for tp, g in sea_states:
                lim = limiting_sea_state(model, ds, crit_v, mid, tp_s=tp, gamma=g, headings_deg=headings,
                                         heading=opt)
                limits[mid][opt].append(lim)
                notes.update(f"Tp {tp:g} s, gamma {g:g}: {n}" for n in lim.notes)
    ref = _reference_response(model, ds, headings)
    L = ["# Operability validation: limiting significant wave heights", "",
         "Generated by `./vtwin validate --part operability` (`vtwin.pages.validation_ops`); do not edit by hand. "
         "Paper values carry their section or table; twin values are computed in the run that wrote this page.",
         "",
         f"Vessel `{model.vessel.name}`, criteria `{Path(criteria.path).name}` (docs/criteria.md). Limiting Hs = the "
         f"significant wave height at which the mode's utilisation (value / limit, the largest over its "
         f"criteria; `vtwin.ops.operability.predict`: linear frequency domain, long-crested JONSWAP, most probable "
         f"maxima over {DEFAULT_EXPOSURE_S / 3600:g} h) reaches 1, to within {TOL:g} in utilisation; searched up "
         f"to {HS_MAX_M:g} m by bracketed root finding (`limiting_hs`). Best heading = the heading of the "
         f"smallest utilisation over {len(headings)} headings {headings[0]:g}-{headings[-1]:g} deg "
         f"(step {headings[1] - headings[0]:g} deg; 180 head seas, 90 waves from starboard), worst = the "
         f"largest. Table 3 of the paper uses gamma {WTIV_SEA['gamma']:g} at Tp {WTIV_SEA['tp_s']:g} s; gamma "
         f"{GAMMAS[1]:g} is the JONSWAP mean shape. Where the limit is above {HS_MAX_M:g} m (\"> {HS_MAX_M:g}\") "
         f"the heading and governing criterion shown are those at {HS_MAX_M:g} m. † marks a limiting sea state "
         f"steeper than Hs / (g Tp^2 / 2 pi) = 1/16 (API RP 2MET: severe seas are typically 1/16-1/20), so rare "
         "at that Tp.",
         "", "## Limiting Hs per operation mode", ""]
    for mid, opts in limits.items():
        L += [f"### `{mid}`", "", crit_v.modes[mid].description.strip(), "",
              "| Tp (s) | gamma | Hs best (m) | best heading (deg) | governing at best | Hs worst (m) | "
              "worst heading (deg) | governing at worst |", "|---|---|---|---|---|---|---|---|"]
        for lb, lw in zip(opts["best"], opts["worst"]):
            L.append(f"| {lb.tp_s:g} | {lb.gamma:g} | {_fmt_hs(lb)} | {lb.heading_deg:g} | {_gov(lb)} | "
                     f"{_fmt_hs(lw)} | {lw.heading_deg:g} | {_gov(lw)} |")
        L.append("")
    # ---- comparison with the paper
    i_ref = sea_states.index((WTIV_SEA["tp_s"], WTIV_SEA["gamma"]))
    L += ["## Comparison with the paper's operating limits (section 4.2.3)", "",
          "The paper (001_... line 219) gives maximum significant wave heights without a period or heading. "
          "Mapping of its operations to the twin's modes:", "",
          "| paper operation | paper Hs (m) | twin mode | why | heading basis |", "|---|---|---|---|---|"]
    for it in MAPPING:
        p = PAPER_HS_LIMITS[it["paper"]]
        L.append(f"| {p['text']} | {p['hs_m']:g} | `{it['mode']}` | {it['why']} | {it['basis']} ({it['basis_why']}) |")
    L += ["", f"Twin limits at Table 3's sea state (Tp {WTIV_SEA['tp_s']:g} s, gamma {WTIV_SEA['gamma']:g}); "
          "the difference is of the heading basis's value:", "",
          "| paper operation | paper Hs (m) | twin mode | twin Hs, best heading (m) | twin Hs, worst heading (m) | "
          "difference (m) | governing | lowest over the sea states (m) |", "|---|---|---|---|---|---|---|---|"]
    comparison = []
    causes = []
    for it in MAPPING:
        mid = it["mode"]
        if mid not in limits:
            continue
        pv = PAPER_HS_LIMITS[it["paper"]]["hs_m"]
        lb, lw = limits[mid]["best"][i_ref], limits[mid]["worst"][i_ref]
        head = lb if it["basis"] == "best" else lw
        diff = head.hs_m - pv if head.hs_m is not None else None
        allb = limits[mid][it["basis"]]
        fin = [x for x in allb if x.hs_m is not None]
        low = min(fin, key=lambda x: x.hs_m) if fin else None
        oth = lw if it["basis"] == "best" else lb
        wo = None
        if head.criterion is not None:
            cs_wo = _without(crit_v, mid, head.criterion)
            if cs_wo is not None:
                wo = limiting_sea_state(model, ds, cs_wo, mid, tp_s=head.tp_s, gamma=head.gamma,
                                        headings_deg=headings, heading=it["basis"])
        cause = _cause(it, head, oth, allb, crit_v.modes[mid].criteria, ref, pv, wo, linear)
        comparison.append({"paper_operation": it["paper"], "paper_hs_m": pv, "mode": mid, "basis": it["basis"],
                           "twin_hs_best_m": lb.hs_m, "twin_hs_worst_m": lw.hs_m, "twin_hs_m": head.hs_m,
                           "difference_m": diff, "governing": _gov(head), "heading_deg": head.heading_deg,
                           "lowest": {"hs_m": low.hs_m, "tp_s": low.tp_s, "gamma": low.gamma} if low else None,
                           "without_governing": ({"hs_m": wo.hs_m, "governing": _gov(wo)} if wo is not None
                                                 else None),
                           "cause": cause})
        lows = f"{low.hs_m:.2f} (Tp {low.tp_s:g} s, gamma {low.gamma:g})" if low else f"> {HS_MAX_M:g}"
        L.append(f"| {it['paper']} | {pv:g} | `{mid}` | {_fmt_hs(lb)} | {_fmt_hs(lw)} | "
                 f"{f'{diff:+.2f}' if diff is not None else '-'} | {_gov(head)} | {lows} |")
        causes.append(f"* `{mid}` against {pv:g} m ({it['basis']} heading): {cause}")
    L += ["", "Likely causes (generated from the numbers; judgements are marked as such):", ""] + causes + [
        "", "The project limits of `dp_jack_down` and `crane_rest` were set by scaling the paper's measured "
        "responses at Hs 1.8 m to its 2.5 m and 6.0 m: were the twin's response equal to the paper's, their "
        "limiting Hs would be the paper's to the rounding of the limits, so their differences measure the "
        "twin's response against the paper's.", ""]
    # ---- polar at Hs 2.5 m
    pol = predict(model, ds, criteria, hs_m=POLAR_SEA["hs_m"], tp_s=POLAR_SEA["tp_s"], gamma=POLAR_SEA["gamma"],
                  headings_deg=headings)
    png = polar_plot(pol, figs / f"ops_polar_hs{POLAR_SEA['hs_m']:g}.png")
    over = [mid for mid, m in pol.modes.items() if m.best_utilisation >= 1]
    over_w = [mid for mid, m in pol.modes.items() if np.nanmax(np.asarray(m.utilisation, float)) >= 1]
    L += [f"## Polar diagram at Hs {POLAR_SEA['hs_m']:g} m, Tp {POLAR_SEA['tp_s']:g} s, gamma "
          f"{POLAR_SEA['gamma']:g} (the paper's jack-down limit in Table 3's spectrum)", "",
          f"![polar](validation/{png.name})", "",
          "| mode | best heading (deg) | utilisation at best | worst heading (deg) | utilisation at worst |",
          "|---|---|---|---|---|"]
    polar = {}
    for mid, m in pol.modes.items():
        uu = np.asarray(m.utilisation, float)
        iw = int(np.nanargmax(uu))
        polar[mid] = {"best_heading_deg": m.best_heading_deg, "utilisation_at_best": m.best_utilisation,
                      "worst_heading_deg": float(pol.headings_deg[iw]), "utilisation_at_worst": float(uu[iw])}
        L.append(f"| `{mid}` | {m.best_heading_deg:g} | {m.best_utilisation:.3f} | {pol.headings_deg[iw]:g} | "
                 f"{uu[iw]:.3f} |")
    L += ["", (("Modes over their limit even at the best heading: " + ", ".join(f"`{m}`" for m in over) + ".")
               if over else "No mode is over its limit at its best heading.") + " "
          + (("Over their limit at the worst heading: " + ", ".join(f"`{m}`" for m in over_w) + ".")
             if over_w else "No mode is over its limit at any heading."), ""]
    notes.update(f"polar, Hs {POLAR_SEA['hs_m']:g} m, Tp {POLAR_SEA['tp_s']:g} s, gamma {POLAR_SEA['gamma']:g}: {n}"
                 for n in pol.notes)
    all_notes = sorted(notes | set(crit_notes))
    if all_notes:
        L += ["## Notes of the predictions", ""] + [f"* {n}" for n in all_notes] + [""]
    runtime = time.perf_counter() - t0
    L += [f"Run time {runtime:.1f} s ({sum(x.n_evaluations for o in limits.values() for v in o.values() for x in v)} "
          "predictions).", ""]
    doc.write_text("\n".join(L) + "\n")
    results = {"vessel": model.vessel.name, "criteria": Path(criteria.path).name, "headings_deg": list(headings),
               "sea_states": [{"tp_s": tp, "gamma": g} for tp, g in sea_states], "hs_max_m": HS_MAX_M, "tol": TOL,
               "exposure_s": DEFAULT_EXPOSURE_S, "steepness_flag": STEEP_SP,
               "limits": {mid: {opt: [x.to_json() | {"tp_s": x.tp_s, "gamma": x.gamma} for x in v]
                                for opt, v in opts.items()} for mid, opts in limits.items()},
               "paper_hs_limits_m": {k: v["hs_m"] for k, v in PAPER_HS_LIMITS.items()},
               "comparison": comparison, "reference_response_table3": ref,
               "polar": {**POLAR_SEA, "path": str(png), "modes": polar}, "notes": all_notes,
               "quick": quick, "runtime_s": runtime}
    (figs / "validation_operability.json").write_text(json.dumps(json_safe(results), indent=1, allow_nan=False))
    return results
