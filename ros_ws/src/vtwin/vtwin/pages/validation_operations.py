"""Operations validation page (``vtwin validate --part operations`` -> ``docs/validation_operations.md``).

Generated from the code in one run; paper values carry their section or table:

1. operating limits of the WTIV (``001_...`` section 4.2.3: ocean transit 9.0 m, coastal transit and DP
   jack-up 6.0 m, DP jack-down 2.5 m): limiting Hs per mode at Table 3's Tp 8.2 s over the headings, the
   governing criterion, whether the paper's order is reproduced and why the numbers differ;
2. leg-seabed impact of DP jack-down (section 4.2.2, Eq. 17-18): coefficients, design max(theta/T) and
   forces per heading from the spectrum, checked against a time-domain run of the twin, and against the
   paper's own motions;
3. relative wave elevation: at the WTIV legs (where the paper measured it, section 2.2, no values
   published) and deck edges; for the Dual Draft vessel the sea state in which the sponson underside
   starts to enter the water, against the paper's finding that its wide top section acts at Hs 4.5 m
   and not at 1.5 m (``000_...`` Figs. 12-13);
4. operability against the IACS Rec. 34 North Atlantic scatter diagram per mode and heading;
5. exceedance statistics (:mod:`vtwin.signals.exceedance`) of twin records: the linear twin is Rayleigh.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from vtwin.dynamics.leg_impact import impact_coefficients, record_impact, spectral_impact
from vtwin.ops.limits import limiting_hs_table, plot_limits, scatter_operability
from vtwin.hydro.model import build_model, load_database
from vtwin.dynamics.relative_motion import clearance_statistics, relative_elevation_rao, static_clearance
from vtwin.base.jsonsafe import json_safe
from vtwin.dynamics.response import WaveSpectrum, compute_rao
from vtwin.pages.validation_ops import PAPER_HS_LIMITS, start_page

__all__ = ["write_operations_validation"]

DEG = math.pi / 180.0
TP_PAPER = 8.2  # Table 3
GAMMA_PAPER = 1.0  # Table 3 (Pierson-Moskowitz)
# Table 8 (001_... lines 348-357): 1/1000th values at Hs 1.8 m (experiment) per (heading deg, motion), deg
PAPER_TABLE8_1000 = {(90.0, "roll"): 0.86, (135.0, "roll"): 0.80, (135.0, "pitch"): 1.72, (180.0, "pitch"): 1.19}
PAPER_HS_TABLE8 = 1.8
PAPER_ROLL_PERIOD_S = 17.63  # Table 6, CFD full scale
PAPER_MODES = (("ocean_transit", "ocean_transit", "worst"), ("coastal_transit", "coastal_transit_dp_jack_up", "worst"),
               ("dp_installation", "coastal_transit_dp_jack_up", "best"), ("dp_jack_down", "dp_jack_down", "best"))
ONSET_PER_CYCLE = 0.05
OPS_MODES = ("ocean_transit", "coastal_transit", "dp_installation", "dp_jack_down", "crane_lifting", "helideck",
             "deck_wetness")


def _f(x, nd=2):
    return f"{x:.{nd}f}" if x is not None and math.isfinite(x) else "-"


def _limits_section(model, ds, crit, heads, L, res):
    step = 1 if len(heads) <= 8 else 2
    tables = {mode: limiting_hs_table(model, ds, crit, mode, tp_grid_s=[TP_PAPER], headings_deg=heads, gamma=GAMMA_PAPER)
              for mode in OPS_MODES}
    L += ["## 1. Operating limits against the paper (section 4.2.3)", "",
          f"Limiting Hs at Table 3's spectrum (Tp {TP_PAPER:g} s, gamma {GAMMA_PAPER:g}, long-crested), per heading "
          "(180 head seas, 90 waves from starboard); `>15` = no limit up to 15 m.", "",
          "Columns: every heading of the grid up to 8, else every other one; best and worst are over all "
          f"{len(heads)} headings.", "",
          "| mode | " + " | ".join(f"{h:g}" for h in heads[::step]) + " | best | worst | governing at worst |",
          "|---|" + "---|" * (len(heads[::step]) + 3)]
    out = {}
    for mode, t in tables.items():
        row = t.hs_m[0]
        b, bh = t.best()
        w, wh = t.worst()
        jw = int(np.argmin(row))
        L.append(f"| `{mode}` | " + " | ".join(_f(x) if math.isfinite(x) else ">15" for x in row[::step])
                 + f" | {_f(b[0]) if math.isfinite(b[0]) else '>15'} ({bh[0]:g}) | {_f(w[0])} ({wh[0]:g}) | "
                 f"{t.governing[0][jw]} |")
        out[mode] = t.to_json()
    L.append("")
    for mode, t in tables.items():
        free = [float(h) for h, x in zip(t.headings_deg, t.hs_m[0]) if not math.isfinite(x)]
        if free:
            L.append(f"* `{mode}`: no criterion reaches its limit up to {t.hs_max_m:g} m at "
                     f"{', '.join(f'{h:g}' for h in free)} deg; the mode's criteria are "
                     + ", ".join(sorted({f"{c.id} ({c.channel})" for c in crit.modes[mode].criteria})))
    L.append("")
    # the order of the paper's limits
    L += ["Paper against twin (heading basis: transit = worst heading, the route sets the course; DP = best "
          "heading, the vessel weathervanes):", "",
          "| paper operation | paper Hs (m) | twin mode | basis | twin Hs (m) | governing |", "|---|---|---|---|---|---|"]
    comp = []
    for mode, paper, basis in PAPER_MODES:
        t = tables[mode]
        hs, hh = (t.best() if basis == "best" else t.worst())
        j = list(t.headings_deg).index(hh[0])
        comp.append({"mode": mode, "paper": paper, "paper_hs_m": PAPER_HS_LIMITS[paper]["hs_m"], "basis": basis,
                     "twin_hs_m": float(hs[0]), "heading_deg": hh[0], "governing": t.governing[0][j]})
        L.append(f"| {paper} | {PAPER_HS_LIMITS[paper]['hs_m']:g} | `{mode}` | {basis} ({hh[0]:g} deg) | "
                 f"{_f(hs[0]) if math.isfinite(hs[0]) else '>15'} | {t.governing[0][j]} |")
    twin = {c["mode"]: c["twin_hs_m"] for c in comp}
    paper_order = ["ocean_transit", "coastal_transit", "dp_jack_down"]
    strict = twin["ocean_transit"] > twin["coastal_transit"] > twin["dp_jack_down"]
    weak = twin["ocean_transit"] >= twin["coastal_transit"] >= twin["dp_jack_down"]
    ph = [PAPER_HS_LIMITS[k]["hs_m"] for k in ("ocean_transit", "coastal_transit_dp_jack_up", "dp_jack_down")]
    L += ["", f"Paper order {ph[0]:g} > {ph[1]:g} > {ph[2]:g} m (ocean transit > coastal transit > DP jack-down). "
          "Twin: " + ", ".join(f"{m} {_f(twin[m])} m" for m in paper_order)
          + (": the order is reproduced strictly." if strict else
             ": the order is reproduced, with ocean and coastal transit equal." if weak else
             ": the order is NOT reproduced."), ""]
    why = []
    if abs(twin["ocean_transit"] - twin["coastal_transit"]) < 1e-6:
        why.append("ocean and coastal transit are governed by the same criterion, pitch RMS 1.5 deg, which the "
                   "extracted Table 10 gives to both columns (docs/criteria.md); the paper's 9.0 / 6.0 m "
                   "split comes from what the criteria do not hold: the deck cargo's safety on the loaded coastal "
                   "voyage and the legs' structural strength in ocean transit (its text, line 219)")
    for c in comp:
        d = c["twin_hs_m"] - c["paper_hs_m"]
        why.append(f"`{c['mode']}`: twin {_f(c['twin_hs_m'])} m vs {c['paper_hs_m']:g} m ({d:+.2f} m), governed by "
                   f"{c['governing']} at {c['heading_deg']:g} deg")
    L += [f"* {w}" for w in why] + [""]
    res["limits_tp8.2"] = out
    res["paper_comparison"] = comp
    res["order"] = {"strict": strict, "weak": weak}


def _impact_section(model, ds, crit, heads, L, res, *, duration_s):
    from vtwin.signals.spectra import jonswap
    from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin
    from vtwin.hydro.waves import WaveField

    c = impact_coefficients(model, ds)
    L += ["## 2. Leg-seabed impact during DP jack-down (section 4.2.2, Eq. 17-18)", "",
          "Derivation and assumptions: docs/operations.md. Coefficients of the wtiv file's legs "
          f"(k_H {c.k_h_N_m:.3g} N/m, k_V {c.k_v_N_m:.3g} N/m, h {c.h_m:.2f} m from G to the seabed):", "",
          "| pairing | coefficient (MN per rad/s) | governing leg | I_m (kg m^2) | of which added |", "|---|---|---|---|---|"]
    for name, rot in (("lateral_roll", "roll"), ("vertical_pitch", "pitch"), ("lateral_pitch", "pitch"),
                      ("vertical_roll", "roll")):
        L.append(f"| {name} | {getattr(c, name) / 1e6:.1f} | {c.governing_leg[name]} | {c.inertia_kg_m2[rot]:.3e} | "
                 f"{c.added_inertia_kg_m2[rot]:.3e} |")
    rows = {}
    for hs in (PAPER_HS_TABLE8, 2.5):
        e = spectral_impact(model, ds, hs_m=hs, tp_s=TP_PAPER, gamma=GAMMA_PAPER, headings_deg=heads)
        rows[hs] = e
    L += ["", f"Design values (most probable maxima in 3 h) per heading, Tp {TP_PAPER:g} s, gamma {GAMMA_PAPER:g}:", "",
          "| Hs (m) | heading (deg) | max(theta/T) roll (1/s) | max(theta/T) pitch (1/s) | P_H (MN) | P_V (MN) |",
          "|---|---|---|---|---|---|"]
    for hs, e in rows.items():
        for j, h in enumerate(e.headings_deg):
            if h > 180:
                continue
            L.append(f"| {hs:g} | {h:g} | {e.theta_over_t['roll'][j]:.2e} | {e.theta_over_t['pitch'][j]:.2e} | "
                     f"{e.forces_N['P_H'][j] / 1e6:.2f} | {e.forces_N['P_V'][j] / 1e6:.2f} |")
    # the paper's motions in the same formulas: Table 8's 1/1000th values per heading
    s = 2.5 / PAPER_HS_TABLE8
    e18 = rows[PAPER_HS_TABLE8]
    hl = list(e18.headings_deg)
    L += ["", "Against the paper's own motions: Table 8's 1/1000th values (experiment, Hs 1.8 m) over the roll "
          f"period {PAPER_ROLL_PERIOD_S:g} s of Table 6 and, for pitch, Table 3's Tp {TP_PAPER:g} s (no pitch period "
          "is published). The 1/1000th amplitude of a 3 h record is close to its most probable maximum, the "
          "twin's value here:", "",
          "| heading (deg) | quantity | paper 1/1000th (deg) | paper-derived max(theta/T) (1/s) | twin (1/s) | "
          "twin / paper |", "|---|---|---|---|---|---|"]
    cmp_rows = []
    for (h, q), deg in PAPER_TABLE8_1000.items():
        period = PAPER_ROLL_PERIOD_S if q == "roll" else TP_PAPER
        paper = deg * DEG / period
        twin_v = float(e18.theta_over_t[q][hl.index(h)])
        cmp_rows.append({"heading_deg": h, "quantity": q, "paper_1000_deg": deg, "paper_theta_over_t": paper,
                         "twin_theta_over_t": twin_v})
        L.append(f"| {h:g} | {q} | {deg:g} | {paper:.2e} | {twin_v:.2e} | {twin_v / paper:.2f} |")
    # the dp_jack_down limits: the paper's largest Table 8 motions at its 2.5 m limit through Eq. 17-18
    big = {q: max(((h, d) for (h, qq), d in PAPER_TABLE8_1000.items() if qq == q), key=lambda x: x[1])
           for q in ("roll", "pitch")}
    derived = {"P_H": c.lateral_roll * 2 * math.pi * big["roll"][1] * s * DEG / PAPER_ROLL_PERIOD_S,
               "P_V": c.vertical_pitch * 2 * math.pi * big["pitch"][1] * s * DEG / TP_PAPER}
    limits = {cr.channel: cr.limit for cr in crit.modes["dp_jack_down"].criteria if cr.channel in ("impact_h", "impact_v")}
    roll135 = PAPER_TABLE8_1000.get((135.0, "roll"))
    L += ["", f"At the paper's 2.5 m limit both sides scale by {s:.3f}. The pitch ratios also carry the assumed "
          f"period. The paper's text puts its largest roll at 135 deg, but its Table 8 gives {big['roll'][1]:g} deg "
          f"at {big['roll'][0]:g} deg against {roll135:g} deg at 135 deg. The table's largest roll and pitch at Hs "
          f"2.5 m give P_H = {derived['P_H'] / 1e6:.1f} MN and P_V = {derived['P_V'] / 1e6:.1f} MN through Eq. 17-18 "
          f"with these coefficients; the `dp_jack_down` limits are {limits.get('impact_h', math.nan) / 1e6:g} and "
          f"{limits.get('impact_v', math.nan) / 1e6:g} MN (docs/criteria.md: these forces, rounded down).", ""]
    # time domain check at 135 and 90 deg
    twin = TimeDomainTwin(model, ds)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    td = []
    L += [f"Time-domain check: linear twin, Hs 2.5 m, {duration_s / 60:g}-min records (after a 120 s start-up), the "
          "paper's per-cycle max(theta/T) against the spectral MPM for the same duration:", "",
          "| heading (deg) | cycles roll / pitch | record max(theta/T) roll / pitch (1/s) | spectral MPM roll / pitch "
          "(1/s) | record P_H / P_V (MN) |", "|---|---|---|---|---|"]
    for h in (90.0, 135.0):
        wf = WaveField.from_spectrum(lambda w: jonswap(w, 2.5, TP_PAPER, GAMMA_PAPER), h * DEG, seed=6, method="fft",
                                     omega_min=lo, omega_max=hi, duration_s=duration_s + 120.0,
                                     g=model.vessel.environment.gravity)
        r = twin.simulate(wf, SimulationOptions(duration_s=duration_s + 120.0, dt_s=0.2, ramp_s=20.0))
        keep = r.t >= 120.0
        rec = record_impact(r.t[keep], r.x[keep, 3], r.x[keep, 4], c)
        sp = spectral_impact(model, ds, hs_m=2.5, tp_s=TP_PAPER, gamma=GAMMA_PAPER, headings_deg=[h],
                             exposure_s=duration_s)
        td.append({"heading_deg": h, "record": rec.to_json(), "spectral": sp.to_json()})
        cy = rec.extra["cycles"]
        L.append(f"| {h:g} | {cy['roll']['cycles']} / {cy['pitch']['cycles']} | {rec.theta_over_t['roll'][0]:.2e} / "
                 f"{rec.theta_over_t['pitch'][0]:.2e} | {sp.theta_over_t['roll'][0]:.2e} / "
                 f"{sp.theta_over_t['pitch'][0]:.2e} | {rec.forces_N['P_H'][0] / 1e6:.2f} / "
                 f"{rec.forces_N['P_V'][0] / 1e6:.2f} |")
    # one record's maximum of N Rayleigh cycles scatters about the MPM with a standard deviation of about
    # (pi / sqrt 6) sigma / sqrt(2 ln N) (Gumbel), i.e. pi / (sqrt 6 * 2 ln N) of the MPM
    spreads = []
    for d in td:
        for q in ("roll", "pitch"):
            n_cyc = d["record"]["cycles"][q]["cycles"]
            rel_sd = math.pi / (math.sqrt(6.0) * 2.0 * math.log(n_cyc))
            dev = d["record"]["theta_over_t_per_s"][q][0] / d["spectral"]["theta_over_t_per_s"][q][0] - 1.0
            spreads.append((d["heading_deg"], q, dev, rel_sd))
    L += ["", "One record's maximum of N cycles scatters about the most probable maximum with a standard deviation "
          "of about pi / (sqrt(6) 2 ln N) of it (Gumbel). Record against spectral: "
          + "; ".join(f"{h:g} deg {q} {100 * dev:+.1f} % (sd {100 * sd:.1f} %)" for h, q, dev, sd in spreads)
          + ".", ""]
    res["impact"] = {"coefficients": c.to_json(), "spectral": {str(k): v.to_json() for k, v in rows.items()},
                     "paper_comparison": cmp_rows, "time_domain": td, "paper_derived_limits_N": derived,
                     "record_vs_spectral": [{"heading_deg": h, "quantity": q, "deviation": dev, "sd": sd}
                                            for h, q, dev, sd in spreads]}


def _relative_section(heads, L, res):
    from vtwin.dynamics.relative_motion import elevation_model

    m = build_model("wtiv")
    ds = load_database(m, build=False)
    L += ["## 3. Relative wave elevation", "",
          "Incident wave, plus the diffracted and radiated waves where the vessel has a free-surface database, "
          "minus the point's vertical motion (docs/operations.md). WTIV: " + elevation_model(m) + ". Hs 1.8 m "
          "(Table 3), significant relative elevation (2 sigma, m) per heading, with the scattered waves / "
          "incident wave only; the paper measured it at the leg centres (section 2.2) but publishes no "
          "values.", ""]
    wp = m.vessel.watch_points
    sea_kw = dict(hs_m=1.8, tp_s=TP_PAPER, gamma=GAMMA_PAPER)
    hh = [h for h in heads if h <= 180]
    L += ["| point | clearance (m) | " + " | ".join(f"{h:g}" for h in hh) + " |", "|---|---|" + "---|" * len(hh)]
    out = {}
    spec = {}
    for h in hh:
        sea = WaveSpectrum.jonswap(sea_kw["hs_m"], sea_kw["tp_s"], sea_kw["gamma"], h)
        keep = (sea.omega >= float(ds.omega.min())) & (sea.omega <= float(ds.omega.max()))
        rao = compute_rao(m, ds, headings=[h * DEG], omega=sea.omega[keep])
        spec[h] = (sea.omega[keep], sea.spectrum[keep], rao)
    for name, r in wp.items():
        c = static_clearance(m, r)
        vals, inc = [], []
        for h in hh:
            om, s, rao = spec[h]
            vals.append(clearance_statistics(name, c, om, np.abs(relative_elevation_rao(m, rao, r)) ** 2 * s))
            inc.append(clearance_statistics(name, c, om, np.abs(relative_elevation_rao(m, rao, r, fs=False)) ** 2 * s))
        out[name] = {"with_scattered": [v.to_json() for v in vals], "incident_only": [v.to_json() for v in inc]}
        L.append(f"| {name} | {c:.2f} | " + " | ".join(f"{v.significant_m:.2f} / {w.significant_m:.2f}"
                                                     for v, w in zip(vals, inc)) + " |")
    res["relative_wtiv_hs1.8"] = out
    # dual draft: sponson immersion onset in beam seas, Hs 1.5 .. 6 m, Tp 8.5 s gamma 3.3 (Figs. 11-13's sea)
    md = build_model("dual_draft")
    dsd = load_database(md, build=False)
    names = [n for n in md.vessel.watch_points if n.startswith("sponson")]
    sea = WaveSpectrum.jonswap(1.0, 8.5, 3.3, 90.0)
    keep = (sea.omega >= float(dsd.omega.min())) & (sea.omega <= float(dsd.omega.max()))
    om, s1 = sea.omega[keep], sea.spectrum[keep]
    hs_list = (1.5, 2.0, 2.5, 3.0, 3.5, 4.5, 6.0)
    L += ["", "Dual Draft vessel (pipelay draught 7.51 m), beam seas (90 and 270 deg), JONSWAP Tp 8.5 s, gamma 3.3 "
          "(the paper's Figs. 11-13 sea state): the sponson underside (widening level 9.19 m, 1.68 m above the "
          "water) enters the water when the relative elevation there exceeds its clearance. " + elevation_model(md)
          + ". Linear twin with the 1.8 % added roll damping of the vessel file; immersions per hour from Rice's "
          "formula, P(per cycle) the Rayleigh exceedance; weather-side points (the waves come from starboard at "
          "90 deg); values with the scattered waves / incident wave only.", "",
          "| Hs (m) | point | heading (deg) | sigma_r (m) | immersions per hour | P(at least one in 1 h) | "
          "P(per cycle) |", "|---|---|---|---|---|---|---|"]
    dd = []
    onset = {True: None, False: None}  # first Hs at which ONSET_PER_CYCLE of the oscillations reach a sponson
    onset_hour = {True: None, False: None}  # first Hs with at least one immersion per hour on average
    for hs in hs_list:
        worst = {True: 0.0, False: 0.0}
        worst_pc = {True: 0.0, False: 0.0}
        for h in (90.0, 270.0):
            seah = WaveSpectrum(om, s1 * hs ** 2, h * DEG, np.array([h * DEG]), np.array([1.0]), "")
            rao = compute_rao(md, dsd, headings=[h * DEG], omega=om, sea_state=seah)
            for n in names:
                r = md.vessel.watch_points[n]
                row = {}
                for full in (True, False):
                    hr = relative_elevation_rao(md, rao, r, fs="auto" if full else False)
                    st = clearance_statistics(n, static_clearance(md, r), om, np.abs(hr) ** 2 * s1 * hs ** 2)
                    pc = math.exp(-st.clearance_m ** 2 / (2 * st.sigma_m ** 2)) if st.sigma_m > 0 else 0.0
                    dd.append({"hs_m": hs, "heading_deg": h, "scattered": full, **st.to_json(), "p_per_cycle": pc})
                    worst[full] = max(worst[full], st.immersions_per_hour)
                    worst_pc[full] = max(worst_pc[full], pc)
                    row[full] = (st, pc)
                if n.endswith("_mid") and ((h == 90.0 and "stbd" in n) or (h == 270.0 and "port" in n)):
                    (a, pa), (b, pb) = row[True], row[False]
                    L.append(f"| {hs:g} | {n} | {h:g} | {a.sigma_m:.2f} / {b.sigma_m:.2f} | "
                             f"{a.immersions_per_hour:.3g} / {b.immersions_per_hour:.3g} | {a.p_immersion_per_hour:.3f} / "
                             f"{b.p_immersion_per_hour:.3f} | {pa:.2e} / {pb:.2e} |")
        for full in (True, False):
            if onset_hour[full] is None and worst[full] >= 1.0:
                onset_hour[full] = hs
            if onset[full] is None and worst_pc[full] >= ONSET_PER_CYCLE:
                onset[full] = hs
    pc = {(r["hs_m"], r["scattered"]): r["p_per_cycle"] for r in dd
          if r["heading_deg"] == 90.0 and r["point"].endswith("stbd_mid")}
    o = onset[True]
    L += ["", f"With the scattered waves the sponson underside is reached by at least {100 * ONSET_PER_CYCLE:g} % of "
          "the oscillations (NORDFORSK's deck-wetness level, our measure of when the wide section starts to shape "
          f"the roll) from Hs {_f(o, 1) if o is not None else '-'} m on (incident wave only: "
          f"{_f(onset[False], 1) if onset[False] is not None else '-'} m), and at least once per hour on average "
          f"from {_f(onset_hour[True], 1) if onset_hour[True] is not None else '-'} m "
          f"({_f(onset_hour[False], 1) if onset_hour[False] is not None else '-'} m). Per oscillation "
          f"{100 * pc[(1.5, True)]:.2g} % at Hs 1.5 m and {100 * pc[(4.5, True)]:.0f} % at 4.5 m "
          f"(incident only {100 * pc[(1.5, False)]:.2g} % and {100 * pc[(4.5, False)]:.0f} %). The paper finds "
          "the wide top section without effect at Hs 1.5 m (Fig. 13: Rayleigh roll) and acting at 4.5 m (Figs. "
          "11-12): "
          + ("the twin's onset lies between, consistent with it." if o is not None and 1.5 < o <= 4.5
             else "the twin's onset is NOT between 1.5 and 4.5 m."), ""]
    res["dual_draft_sponson"] = {"rows": dd, "onset_per_cycle": ONSET_PER_CYCLE,
                                 "onset_hs_m": {"with_scattered": onset[True], "incident_only": onset[False]},
                                 "onset_once_per_hour_hs_m": {"with_scattered": onset_hour[True],
                                                              "incident_only": onset_hour[False]},
                                 "model": elevation_model(md)}


def _scatter_section(model, ds, crit, L, res, figs, *, quick):
    from vtwin.signals.scatter import load_scatter, plot_operability, tp_over_tz

    sc = load_scatter("north_atlantic_iacs34")
    tps = [float(t) for t, col in zip(sc.tp_s, sc.probability.T) if col.sum() > 0]
    if quick:
        tps = tps[::3]
    heads = [float(h) for h in range(0, 360, 30)]
    L += ["## 4. Operability against a scatter diagram", "",
          f"IACS Rec. 34 North Atlantic (Hs-Tz, GWS areas 8, 9, 15, 16; `north_atlantic_iacs34`, Tp = "
          f"{tp_over_tz(sc.gamma):.4f} Tz, gamma {sc.gamma:g}) — more severe than the North Sea, so the percentages "
          "are lower than a North Sea site would give. Limits at the table's Tp columns "
          f"({len(tps)} of {sc.tp_s.size} hold sea states), headings every 30 deg.", "",
          "| mode | best heading (%) | worst heading (%) | " + " | ".join(f"{h:g}" for h in heads) + " |",
          "|---|---|---|" + "---|" * len(heads)]
    per_mode = {}
    out = {}
    for mode in OPS_MODES:
        t = limiting_hs_table(model, ds, crit, mode, tp_grid_s=tps, headings_deg=heads, gamma=float(sc.gamma))
        ops = scatter_operability(t, sc)
        per_mode[mode] = ops["per_heading_pct"]
        out[mode] = {"best_pct": ops["best_heading_pct"], "worst_pct": ops["worst_heading_pct"],
                     "per_heading_pct": [float(v) for v in ops["per_heading_pct"]], "headings_deg": heads,
                     "governing_counts": t.governing_counts()}
        L.append(f"| `{mode}` | {ops['best_heading_pct']:.1f} | {ops['worst_heading_pct']:.1f} | "
                 + " | ".join(f"{v:.1f}" for v in ops["per_heading_pct"]) + " |")
        if mode == "dp_jack_down":
            plot_limits(figs / "ops_limits_dp_jack_down.png", t, operability=ops)
    png = plot_operability(figs / "ops_scatter_operability.png", heads, per_mode,
                           title="wtiv operability, IACS North Atlantic scatter")
    L += ["", f"![operability](validation/{png.name})", "",
          "![dp jack-down limits](validation/ops_limits_dp_jack_down.png)", ""]
    res["scatter_operability"] = out


def _exceedance_section(model, ds, L, res, figs, *, duration_s):
    from vtwin.signals.exceedance import exceedance_analysis, plot_exceedance_analysis
    from vtwin.signals.spectra import jonswap
    from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin
    from vtwin.hydro.waves import WaveField

    twin = TimeDomainTwin(model, ds)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    wf = WaveField.from_spectrum(lambda w: jonswap(w, 1.8, TP_PAPER, GAMMA_PAPER), 90.0 * DEG, seed=11, method="fft",
                                 omega_min=lo, omega_max=hi, duration_s=duration_s + 120.0,
                                 g=model.vessel.environment.gravity, random_amplitudes=True)
    r = twin.simulate(wf, SimulationOptions(duration_s=duration_s + 120.0, dt_s=0.2, ramp_s=20.0))
    keep = r.t >= 120.0
    ex = exceedance_analysis(r.t[keep], r.x[keep, 3])
    plot_exceedance_analysis(ex, figs / "ops_exceedance_wtiv_roll.png", title="wtiv roll, Hs 1.8 m, beam seas",
                             unit_label="deg", scale=180 / math.pi)
    L += ["## 5. Exceedance statistics of a twin record", "",
          f"`vtwin exceedance` on a linear-twin record (wtiv, Hs 1.8 m, Tp {TP_PAPER:g} s, beam seas, "
          f"{duration_s / 60:g} min, Rayleigh-distributed component amplitudes so the record is a Gaussian "
          "process): a linear system in Gaussian seas must come out Rayleigh.", "",
          "| method | amplitudes | Weibull k (+- sd) | KS / 5 % critical | verdict | max / Rayleigh MPM (deg) |",
          "|---|---|---|---|---|---|"]
    out = {}
    for name, mth in ex.methods.items():
        w = mth.weibull
        L.append(f"| {name} | {mth.n_amplitudes} | {w.shape_k:.2f} +- {w.k_std:.2f} | {mth.ks_statistic:.3f} / "
                 f"{mth.ks_critical_5pct:.3f} | {mth.verdict} | {mth.observed_max * 180 / math.pi:.2f} / "
                 f"{ex.rayleigh_mpm * 180 / math.pi:.2f} |")
        out[name] = {"n": mth.n_amplitudes, "k": w.shape_k, "k_std": w.k_std, "verdict": mth.verdict}
    L += ["", "![exceedance](validation/ops_exceedance_wtiv_roll.png)", "",
          "The nonlinear Dual Draft records against Rayleigh (the paper's Figs. 11-13) are on "
          "docs/validation_timedomain.md.", ""]
    res["exceedance_wtiv_linear"] = out


def write_operations_validation(doc_path: str | Path = "docs/validation_operations.md", *, quick: bool = False) -> dict:
    """Write the operations validation page, its figures (``validation/ops_*.png``) and
    ``validation/validation_operations.json``.  ``quick``: 20-min time-domain records and a thinned scatter
    grid (tests)."""
    t0, doc, figs, model, ds, crit = start_page(doc_path)
    heads = [float(h) for h in range(0, 360, 45 if quick else 15)]
    duration = 1200.0 if quick else 3 * 3600.0
    res: dict = {"quick": quick}
    L = ["# Operations validation: limits, leg impact, relative elevation, scatter operability, exceedance", "",
         "Generated by `./vtwin validate --part operations` (`vtwin.pages.validation_operations`); do not edit by hand. "
         "Paper values carry their section or table; twin values are computed in the run that wrote this page. "
         "Vessel `wtiv` unless stated; criteria `default.yaml` (docs/criteria.md); method: docs/operations.md.", ""]
    _limits_section(model, ds, crit, heads, L, res)
    _impact_section(model, ds, crit, heads, L, res, duration_s=duration)
    _relative_section(heads, L, res)
    _scatter_section(model, ds, crit, L, res, figs, quick=quick)
    _exceedance_section(model, ds, L, res, figs, duration_s=duration)
    res["runtime_s"] = time.perf_counter() - t0
    L += [f"Run time {res['runtime_s']:.0f} s.", ""]
    doc.write_text("\n".join(L) + "\n")
    (figs / "validation_operations.json").write_text(json.dumps(json_safe(res), indent=1, allow_nan=False))
    return res
