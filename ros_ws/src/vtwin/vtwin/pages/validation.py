"""Validation against the reference papers, generated from the code (``vtwin validate``).

Writes ``docs/validation.md`` and its figures.  Paper values are quoted with
their table numbers; every project value is computed in this run.  Where the
two differ the report says by how much and the likely cause.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from vtwin.hydro.hydrostatics import HydrostaticModel
from vtwin.hydro.model import build_model, load_database
from vtwin.base.jsonsafe import json_safe
from vtwin.pages.report import agg_pyplot, plot_gz
from vtwin.dynamics.response import (WaveSpectrum, compute_rao, critical_damping, natural_frequency, natural_periods,
                       roll_damping_fractions)
from vtwin.dynamics.seakeeping import sea_state_response
from vtwin.hydro.vessel import Well, load_vessel

# ----------------------------------------------------------------------------- paper values
# 001_d0cec220d5bc6832.txt (WTIV)
WTIV_TABLE6_ROLL_PERIOD_S = 16.98  # Table 6, model test, full scale
WTIV_TABLE6_DAMPING = 0.0504  # Table 6, mu from the decay test
WTIV_RAO_PERIODS_S = {"roll": 17.8, "pitch": 11.5, "heave": (10.0, 10.5)}  # section 4.2.1
WTIV_ADDED_IXX_T_M2 = 1.57e7  # Eq. 15: the paper's "additional moment of inertia"
WTIV_TABLE8 = {  # heading: motion: (significant, 1/100, 1/1000), experiment column
    180: {"heave_m": (0.28, 0.41, 0.43), "pitch_deg": (0.72, 1.15, 1.19)},
    135: {"heave_m": (0.26, 0.41, 0.44), "pitch_deg": (0.81, 1.49, 1.72), "roll_deg": (0.42, 0.73, 0.80)},
    90: {"heave_m": (0.48, 0.78, 0.89), "roll_deg": (0.43, 0.73, 0.86)},
}
WTIV_TABLE9 = {  # point: (significant, 1/100, 1/1000, heading of the maximum), vertical acc m/s^2
    "cog": (0.074, 0.128, 0.138, 90),
    "P1_main_crane_rest": (0.361, 0.623, 0.676, 135),
    "P2_aux_crane_rest": (0.285, 0.467, 0.515, 90),
    "P3_fwd_jacking_guide": (0.357, 0.596, 0.654, 135),
    "P4_aft_jacking_guide": (0.344, 0.573, 0.631, 90),
    "P5_helideck": (0.181, 0.308, 0.348, 135),
}
WTIV_SEA = {"hs_m": 1.8, "tp_s": 8.2, "gamma": 1.0}  # Table 3
# 000_023dd304f0fff64a.txt (Dual Draft)
DD_TABLE1 = {"dual_draft": {"gm_t_m": 4.20, "roll_period_s": 19.30},
             "dual_draft_heavy_lift": {"gm_t_m": 11.70, "roll_period_s": 12.06}}
DD_SEA = {"hs_m": 4.5, "tp_s": 8.5, "gamma": 3.3, "heading_deg": 90.0}  # Fig. 4-7
DD_FIG4_ADDED_FRACTION = 0.018  # Fig. 4 intersection
DD_TABLE2 = [(0.35, 1.55e5, 0.0180), (0.5, 1.54e4, 0.0018), (0.95, 2.80e3, 0.0003)]  # omega, t m^2/s, b_cr


def _widening_level(v) -> float:
    """Height (m) above the baseline where the largest half-breadth of the offsets steps up most."""
    hb = v.hull.half_breadths.max(axis=0)
    z = v.hull.waterlines_z
    j = int(np.argmax(np.diff(hb)))
    return float(z[j])


def _well_inertia(v) -> float:
    """Roll inertia (kg m^2) about the CoG of the water in the wells up to the mean draft."""
    rho, t, zg = v.environment.water_density, v.mean_draft, v.loading.cog[2]
    total = 0.0
    for w in v.wells:
        lx, ly = w.size
        m = rho * lx * ly * t
        total += m * (w.center[1] ** 2 + (t / 2 - zg) ** 2) + m * (ly ** 2 + t ** 2) / 12
    return total


def _pct(a, b):
    return 100.0 * (a / b - 1.0)


def _sea(hs_m, tp_s, gamma, heading_deg):
    return WaveSpectrum.jonswap(hs_m, tp_s, gamma, heading_deg)


def with_damping(model, fraction):
    v = model.vessel
    lin = dict(v.damping.linear_fraction_critical)
    lin["roll"] = fraction
    return replace(model, vessel=v.with_changes(damping=replace(v.damping, linear_fraction_critical=lin)))


# ----------------------------------------------------------------------------- WTIV
def validate_wtiv(out: Path) -> tuple[list, dict]:
    model = build_model("wtiv")
    ds = load_database(model)
    hs = model.hydrostatics
    v = model.vessel
    res = {}
    L = ["## WTIV (`wtiv`, Xiahou et al. 2025)", ""]
    periods = natural_periods(model, ds)
    rd = roll_damping_fractions(model, ds)
    w, bcr = rd["natural_frequency_rad_s"], rd["critical_N_m_s_rad"]
    b_rad = rd["radiation_fraction_critical"] * bcr
    zeta_total = rd["total_fraction_critical"]
    a44 = float(np.interp(w, ds.omega.values, ds.added_mass.values[:, 3, 3]))
    delta_t = hs.displacement_kg / 1000
    ixx_rigid = delta_t * v.loading.radii_of_gyration[0] ** 2
    # GM implied by the paper's own Eq. 14-15: T = 2 pi sqrt(I_total / (Delta g GM))
    i_total_paper = ixx_rigid + WTIV_ADDED_IXX_T_M2
    gm_implied = i_total_paper * 1000 * (2 * math.pi / WTIV_TABLE6_ROLL_PERIOD_S) ** 2 / (hs.displacement_kg * 9.81)
    res.update(periods_s=periods, gm_t_m=hs.gm_t_m, gm_implied_by_paper_m=gm_implied,
               roll_damping_total=zeta_total, roll_radiation_fraction=b_rad / bcr,
               added_ixx_t_m2=a44 / 1000)
    L += ["### Natural periods and roll damping", "",
          "| quantity | paper | twin | difference |", "|---|---|---|---|",
          f"| roll period (decay, Table 6) | {WTIV_TABLE6_ROLL_PERIOD_S:.2f} s | {periods['roll']:.2f} s | {_pct(periods['roll'], WTIV_TABLE6_ROLL_PERIOD_S):+.1f} % |",
          f"| roll period (RAO peak, 4.2.1) | {WTIV_RAO_PERIODS_S['roll']:.1f} s | {periods['roll']:.2f} s | {_pct(periods['roll'], WTIV_RAO_PERIODS_S['roll']):+.1f} % |",
          f"| pitch period (4.2.1) | {WTIV_RAO_PERIODS_S['pitch']:.1f} s | {periods['pitch']:.2f} s | {_pct(periods['pitch'], WTIV_RAO_PERIODS_S['pitch']):+.1f} % |",
          f"| heave period (4.2.1) | 10.0-10.5 s | {periods['heave']:.2f} s | {_pct(periods['heave'], 10.25):+.1f} % (to 10.25 s) |",
          f"| roll damping, fraction of critical (Table 6) | {WTIV_TABLE6_DAMPING:.4f} | {zeta_total:.4f} (radiation {b_rad / bcr:.4f} + viscous {v.damping.linear_fraction_critical.get('roll', 0):.4f}) | {_pct(zeta_total, WTIV_TABLE6_DAMPING):+.1f} % |",
          f"| GM_T | not given; {gm_implied:.2f} m implied by Eq. 14-15 with T = 16.98 s | {hs.gm_t_m:.2f} m | {_pct(hs.gm_t_m, gm_implied):+.1f} % |",
          f"| added roll inertia | {WTIV_ADDED_IXX_T_M2:.3g} t m^2 (Eq. 15, attributed to the wells) | {a44 / 1000:.3g} t m^2 (BEM A44 at the roll frequency) | |",
          "",
          f"The twin's roll period follows from its GM_T {hs.gm_t_m:.2f} m (hull lines fitted to Table 1's "
          f"displacement and LCG; the paper gives no GM) and BEM added inertia "
          f"({100 * a44 / (ixx_rigid * 1000):.0f} % of the rigid-body Ixx). The paper's Eq. 14-15 put "
          f"{WTIV_ADDED_IXX_T_M2:.3g} t m^2 ({100 * WTIV_ADDED_IXX_T_M2 / ixx_rigid:.0f} % of Ixx) on the "
          f"well water alone, while the water columns of the {len(v.wells)} wells up to the draft have "
          f"sum m (y^2 + (z - zG)^2) + I_own = {_well_inertia(v) / 1000:.3g} t m^2; "
          "either the paper's total inertia includes all hydrodynamic added inertia, or the well "
          "columns are far larger than the jacking guides suggest. A shorter period with more inertia "
          "is also not self-consistent (the paper's own explanation of Table 7); the time-domain issue "
          "models the well water as an internal DOF to test it.", ""]
    # well-size sensitivity (hydrostatics only: the wells are not in the BEM mesh)
    L += ["### Sensitivity to the well size (our assumption)", "",
          "| well size | GM_T | roll period |", "|---|---|---|"]
    sens = []
    for size in (5.0, 7.0, 9.0):
        wells = tuple(Well(w_.name, w_.center, np.array([size, size]), w_.open_bottom) for w_ in v.wells)
        vm = build_model(v.with_changes(wells=wells), check=False)
        t = 2 * math.pi / natural_frequency(vm, ds, 3)
        sens.append((size, vm.hydrostatics.gm_t_m, t))
        L.append(f"| {size:.0f} m x {size:.0f} m | {vm.hydrostatics.gm_t_m:.2f} m | {t:.2f} s |")
    res["well_sensitivity"] = sens
    # Table 8 and 9
    L += ["", f"### Irregular waves: JONSWAP Hs {WTIV_SEA['hs_m']} m, Tp {WTIV_SEA['tp_s']} s, gamma {WTIV_SEA['gamma']} (Table 3), 3 h",
          "", "Single amplitudes. Paper: experiment column of Table 8.", "",
          "| heading | motion | paper sig / 1/100 / 1/1000 | twin sig / 1/100 / 1/1000 | difference of sig |",
          "|---|---|---|---|---|"]
    responses = {}
    for h, motions in WTIV_TABLE8.items():
        r = sea_state_response(model, ds, _sea(heading_deg=h, **WTIV_SEA))
        responses[h] = r
        for m, (p_sig, p100, p1000) in motions.items():
            s = r.motions[m]
            L.append(f"| {h} | {m} | {p_sig:.2f} / {p100:.2f} / {p1000:.2f} | {s['significant']:.2f} / "
                     f"{s['one_100']:.2f} / {s['one_1000']:.2f} | {_pct(s['significant'], p_sig):+.0f} % |")
    res["table8"] = {h: {m: {k: r.motions[m][k] for k in ("significant", "one_100", "one_1000")}
                         for m in WTIV_TABLE8[h]} for h, r in responses.items()}
    L += ["", "Vertical acceleration at the points of Table 2 (Table 9 gives the value of the heading "
          "with the largest response; the twin's largest heading is in brackets):", "",
          "| point | paper sig / 1/100 / 1/1000 (heading) | twin sig / 1/100 / 1/1000 (heading) | difference of sig |",
          "|---|---|---|---|"]
    t9 = {}
    for p, (s_, a100, a1000, hp) in WTIV_TABLE9.items():
        best = max(responses, key=lambda h: responses[h].points[p]["vertical_acc_m_s2"]["significant"])
        st = responses[best].points[p]["vertical_acc_m_s2"]
        t9[p] = {"heading": best, **{k: st[k] for k in ("significant", "one_100", "one_1000")}}
        L.append(f"| {p} | {s_:.3f} / {a100:.3f} / {a1000:.3f} ({hp}) | {st['significant']:.3f} / "
                 f"{st['one_100']:.3f} / {st['one_1000']:.3f} ({best}) | {_pct(st['significant'], s_):+.0f} % |")
    res["table9"] = t9
    # internal consistency of Table 9's CoG value with Table 8's heave at 90 deg: the vertical
    # acceleration of the CoG is the heave acceleration, at least heave * (2 pi / Tz)^2 at the
    # heave's own zero-crossing period
    heave90 = responses[90].motions["heave_m"]
    implied = WTIV_TABLE8[90]["heave_m"][0] * (2 * math.pi / heave90["tz"]) ** 2
    res["cog_acc_implied_by_table8"] = implied
    L += ["", f"Table 9's CoG value ({WTIV_TABLE9['cog'][0]:.3f} m/s^2 significant at 90 deg) is hard to "
          f"reconcile with Table 8's heave at 90 deg ({WTIV_TABLE8[90]['heave_m'][0]:.2f} m significant): "
          f"at the twin's heave zero-crossing period ({heave90['tz']:.1f} s) that heave alone means "
          f"{implied:.3f} m/s^2 of vertical acceleration at the CoG. The twin's CoG value follows its heave."]
    r135 = responses[135].motions["roll_deg"]["significant"] / responses[90].motions["roll_deg"]["significant"]
    p135 = WTIV_TABLE8[135]["roll_deg"][0] / WTIV_TABLE8[90]["roll_deg"][0]
    r225 = sea_state_response(model, ds, _sea(heading_deg=225, **WTIV_SEA)).motions["roll_deg"]["significant"]
    d225 = abs(r225 / responses[135].motions["roll_deg"]["significant"] - 1)
    res["roll_ratio_135_90"] = {"paper": p135, "twin": r135, "twin_225_vs_135": d225}
    L += ["", f"Roll in bow-quartering seas: the paper measures about the same roll at 135 deg as at 90 deg "
          f"(ratio {p135:.2f}) and calls it contrary to traditional theory; the linear twin gives "
          f"{r135:.2f}. With a {v.lpp:.0f} m hull in "
          f"{v.environment.gravity * WTIV_SEA['tp_s'] ** 2 / (2 * math.pi):.0f} m waves "
          f"(Tp {WTIV_SEA['tp_s']} s) the oblique wave's roll moment "
          "partly cancels along the length in potential flow; what raises the measured roll at 135 deg "
          "(viscous or nonlinear coupling, or a heading-convention difference: the paper's sign of 135 deg "
          f"is ambiguous, and the twin's roll at 135 and 225 deg differs by {100 * d225:.1f} %) is left for the mismatch "
          "diagnosis issue.",
          "", "Likely causes of differences: the twin is linear potential flow with a constant "
          f"{100 * v.damping.linear_fraction_critical.get('roll', 0):.1f} % "
          "viscous roll damping from the decay test, while the paper's CFD and model tests carry "
          "amplitude-dependent viscous damping; our hull lines are fitted to Table 1 but not the "
          "real lines; the 1/100 and 1/1000 values of a 3 h record (about 1,000 cycles) are "
          "estimates from a few waves in the paper and the Rayleigh expectation in the twin.", ""]
    rao = {h: compute_rao(model, ds, headings=[math.radians(h)]) for h in (90, 135, 180)}
    from vtwin.pages.report import plot_raos
    plot_raos(out / "wtiv_rao.png", {f"{h} deg": r for h, r in rao.items()}, title="wtiv RAOs at the CoG")
    L += ["![wtiv RAOs](validation/wtiv_rao.png)", ""]
    return L, res


# ----------------------------------------------------------------------------- Dual Draft
def validate_dual_draft(out: Path) -> tuple[list, dict]:
    L = ["## Dual Draft (`dual_draft`, `dual_draft_heavy_lift`, van Kessel & van der Velde)", "",
         "| condition | GM_T paper (Table 1) | GM_T twin | roll period paper | roll period twin | roll damping radiation + viscous |",
         "|---|---|---|---|---|---|"]
    res = {}
    for name, ref in DD_TABLE1.items():
        model = build_model(name)
        ds = load_database(model)
        t = natural_periods(model, ds)["roll"]
        rd = roll_damping_fractions(model, ds)
        bcr = rd["critical_N_m_s_rad"]
        b_rad = rd["radiation_fraction_critical"] * bcr
        res[name] = {"gm_t_m": model.hydrostatics.gm_t_m, "roll_period_s": t, "radiation_fraction": b_rad / bcr}
        L.append(f"| {name} | {ref['gm_t_m']:.2f} m | {model.hydrostatics.gm_t_m:.2f} m | {ref['roll_period_s']:.2f} s | "
                 f"{t:.2f} s ({_pct(t, ref['roll_period_s']):+.1f} %) | {100 * b_rad / bcr:.2f} % + "
                 f"{100 * model.vessel.damping.linear_fraction_critical.get('roll', 0):.2f} % |")
    L += ["", "The roll period follows from Table 1's GM_T and Kxx with the BEM added inertia; the model "
          "tests' transverse weight distribution was adjusted until the roll period matched the "
          "*calculated* one, so Table 1's period is itself an AQWA result.", ""]

    model = build_model("dual_draft")
    ds = load_database(model)
    sea = _sea(**DD_SEA)
    fractions = np.linspace(0.0, 0.05, 11)
    sig = []
    for f in fractions:
        r = sea_state_response(with_damping(model, float(f)), ds, sea)
        sig.append(r.motions["roll_deg"]["significant"])
    sig = np.array(sig)
    at18 = float(np.interp(DD_FIG4_ADDED_FRACTION, fractions, sig))
    res["fig4"] = {"added_fraction": fractions, "significant_roll_deg": sig, "at_1_8_pct": at18}
    plt = agg_pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(100 * fractions, sig, marker="o", label="twin: significant roll vs added damping")
    ax.axvline(100 * DD_FIG4_ADDED_FRACTION, ls="--", color="k", lw=1, label="paper: 1.8 % (Fig. 4)")
    ax.set_xlabel("added viscous roll damping [% of critical]")
    ax.set_ylabel("significant roll amplitude [deg]")
    ax.set_title("dual_draft, JONSWAP Hs 4.5 m Tp 8.5 s gamma 3.3, beam seas")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "dual_draft_fig4.png", dpi=110)
    plt.close(fig)
    L += ["### Added viscous roll damping (Fig. 4, Eq. 5)", "",
          f"Significant roll amplitude in JONSWAP Hs 4.5 m, Tp 8.5 s, gamma 3.3, beam seas as a function of "
          f"the added damping (the solid line of Fig. 4): {sig[0]:.2f} deg without, {at18:.2f} deg at the "
          f"paper's 1.8 %. The paper's other line (viscous damping against significant roll, from decay "
          "tests) is not published, so the intersection cannot be reproduced; the curve is the half "
          "of Fig. 4 the twin can compute.", "", "![Fig. 4](validation/dual_draft_fig4.png)", ""]
    # Table 2: Eq. 7
    base = with_damping(model, DD_FIG4_ADDED_FRACTION)
    wn = natural_frequency(base, ds, 3)
    bcr = critical_damping(base, ds, 3)
    rao = compute_rao(base, ds, headings=[math.pi / 2])
    amp = np.abs(rao.dof("roll"))
    L += ["### Frequency-dependent viscous damping (Eq. 7, Table 2)", "",
          f"B44,added(w) = B44,added(w_n) RAO(w) / RAO(w_n) with w_n = {wn:.3f} rad/s and "
          f"B44,added(w_n) = 1.8 % of b_cr = {DD_FIG4_ADDED_FRACTION * bcr / 1000:.3g} t m^2/s:", "",
          "| omega | paper [t m^2/s] | paper [% b_cr] | twin [t m^2/s] | twin [% b_cr] |", "|---|---|---|---|---|"]
    t2 = []
    for w, b_paper, f_paper in DD_TABLE2:
        ratio = float(np.interp(w, rao.omega, amp) / np.interp(wn, rao.omega, amp))
        b = DD_FIG4_ADDED_FRACTION * bcr * ratio
        t2.append((w, b / 1000, b / bcr))
        L.append(f"| {w} | {b_paper:.3g} | {100 * f_paper:.2f} % | {b / 1000:.3g} | {100 * b / bcr:.3f} % |")
    res["table2"] = t2
    L += ["", f"The paper's b_cr implied by its own table is {DD_TABLE2[0][1] / DD_TABLE2[0][2]:.3g} t m^2/s; "
          f"the twin's is {bcr / 1000:.3g} t m^2/s. Table 2's ratios 1 : 0.10 : 0.018 are those of the roll "
          "RAO, so differences there are differences of RAO shape away from resonance.", ""]
    # GZ knuckle and widening-level sensitivity
    curves, gms = {}, {}
    v = load_vessel("dual_draft")
    for dt in (-0.5, 0.0, 0.5):
        vv = v.with_changes(loading=replace(v.loading, draft_aft=v.loading.draft_aft + dt,
                                            draft_fwd=v.loading.draft_fwd + dt))
        hm = HydrostaticModel(vv)
        heel, gz, _, _ = hm.gz_curve(np.arange(0, 31, 1.0))
        label = f"draft {vv.mean_draft:.2f} m (widening level {_widening_level(v) - vv.mean_draft:.2f} m above water)"
        curves[label] = (heel, gz)
        gms[label] = hm.at_rest().gm_t_m
    plot_gz(out / "dual_draft_gz.png", curves, gm=gms, title="dual_draft GZ: the knuckle")
    L += ["### GZ curve and the widening level", "",
          "The GZ slope rises once the wide top section immerses; the freeboard to the widening level "
          "(our choice, fitted to the heavy-lift displacement and KM) sets the heel at which it does. "
          "Shifting the draft by +-0.5 m shows that sensitivity:", "", "![GZ](validation/dual_draft_gz.png)", ""]
    return L, res


def write_validation(doc_path: str | Path = "docs/validation.md") -> dict:
    doc = Path(doc_path)
    figs = doc.parent / "validation"
    figs.mkdir(parents=True, exist_ok=True)
    head = ["# Validation against the reference papers", "",
            "Generated by `./vtwin validate` (`vtwin.pages.validation`); do not edit by hand. Paper values "
            "carry their table numbers; twin values are computed in the run that wrote this page.", ""]
    lw, rw = validate_wtiv(figs)
    ld, rd = validate_dual_draft(figs)
    doc.write_text("\n".join(head + lw + ld) + "\n")
    results = {"wtiv": rw, "dual_draft": rd}
    (figs / "validation.json").write_text(json.dumps(json_safe(results), indent=1, allow_nan=False))
    return results
