"""Time-domain validation against the reference papers (``vtwin validate --part time``).

Writes ``docs/validation_timedomain.md`` with figures in ``docs/validation/td_*.png`` and the
numbers in ``docs/validation/validation_timedomain.json``.  Every twin number is computed in the
run that writes the page; paper values carry their figure/table numbers.

* Dual Draft (``000_...``): roll RAOs from irregular beam seas of growing Hs with nonlinear
  hydrostatics + Froude-Krylov (Fig. 10: they *grow* with sea state), and roll amplitude
  exceedance against Rayleigh at Hs 4.5 m and 1.5 m (Figs. 12-13); decays at growing heel.
* WTIV (``001_...``): roll decays with the leg-spudcan wells open (legs lowered) and with their
  water columns as DOFs behind a restricted opening (legs retracted), Tables 6-7.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from vtwin.hydro.model import build_model, load_database
from vtwin.base.jsonsafe import json_safe
from vtwin.pages.report import agg_pyplot
from vtwin.pages.validation import WTIV_TABLE6_DAMPING, WTIV_TABLE6_ROLL_PERIOD_S, with_damping
from vtwin.dynamics.response import compute_rao, natural_frequency, natural_periods, roll_damping_fractions
from vtwin.signals.spectra import jonswap
from vtwin.signals.statistics import count_amplitudes, rayleigh_exceedance
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin, decay_test
from vtwin.hydro.waves import WaveField

# 000_023dd304f0fff64a.txt
DD_TP_S, DD_GAMMA, DD_HEADING_DEG = 8.5, 3.3, 90.0  # Figs. 5-13: JONSWAP Tp 8.5 s, gamma 3.3, beam seas
DD_HS_FIG10 = (1.5, 3.0, 4.5)  # sea states of Figs. 8-10 (1.5 and 4.5 m named in Figs. 11-13)
DD_FIG10_SEEDS = (10, 11, 12)  # the first draws the figure; the table gives the median and range
DD_FIG10_ADDED = 0.0018  # "the amount of added damping in Fig. 8-10 is 0.18 %" of critical
DD_FIG12_ADDED = 0.018  # extremes of the time-domain runs: 1.8 % (Fig. 11-13 text)


def dd_sea(hs: float, seed: int, omega_min: float, omega_max: float) -> WaveField:
    """The page's Dual Draft sea: JONSWAP Tp 8.5 s, gamma 3.3, beam, 200 components (also benchmarks/)."""
    return WaveField.from_spectrum(lambda w: jonswap(w, hs, DD_TP_S, DD_GAMMA), math.radians(DD_HEADING_DEG),
                                   seed=seed, omega_min=omega_min, omega_max=omega_max, n_components=200)
# 001_d0cec220d5bc6832.txt, Table 7 (CFD, full scale)
WTIV_TABLE7 = {"Case_0": {"legs": "retracted", "vcg_m": 20.1, "mu": 0.049, "period_s": 17.630},
               "Case_5": {"legs": "lowered 5 m", "vcg_m": 19.2, "mu": 0.033, "period_s": 18.789}}


def _spectrum(x, dt, nper=4096):
    from scipy.signal import welch

    f, p = welch(x, fs=1 / dt, nperseg=min(nper, x.size), detrend="constant")
    return 2 * math.pi * f, p / (2 * math.pi)  # one-sided per rad/s


def _fixed_body_remainder(model, ds, beta, lo, hi, *, hs=1.5, duration_s=3600.0, dt=0.5) -> dict:
    """RMS of the nonlinear remainder with the hull held at rest, over the RMS of the linear excitation."""
    from vtwin.hydro.nonlinear import NonlinearHydro
    from vtwin.dynamics.timedomain import excitation_coefficients
    from vtwin.hydro.waves import harmonic_series

    wf = WaveField.from_spectrum(lambda w: jonswap(w, hs, DD_TP_S, DD_GAMMA), beta, seed=10, omega_min=lo,
                                 omega_max=hi, n_components=200)
    nl = NonlinearHydro(model, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    F0 = nl.force(np.zeros(6), np.zeros(wf.n, complex))
    t = np.arange(0.0, duration_s, dt)
    fk = harmonic_series(excitation_coefficients(ds, wf, "Froude_Krylov_force"), wf.omega, t)
    x = harmonic_series(excitation_coefficients(ds, wf), wf.omega, t)
    r = np.array([nl.force(np.zeros(6), wf.phasors(tt)) for tt in t]) - F0 - fk
    ratio = np.std(r, axis=0) / np.std(x, axis=0)
    return {"sway": float(ratio[1]), "heave": float(ratio[2]), "roll": float(ratio[3]),
            "lever_m": float(model.cog_hydro[2])}  # CoG height above the still waterline


def _dual_draft(figs: Path, *, duration_s: float, quick: bool) -> tuple[list, dict]:
    base = build_model("dual_draft")
    ds = load_database(base)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    beta = math.radians(DD_HEADING_DEG)
    res = {"fig10": {}, "fig12_13": {}, "decay": {}}
    plt = agg_pyplot()
    # ---- Fig. 10: RAO from spectra, nonlinear, 0.18 % added damping
    m10 = with_damping(base, DD_FIG10_ADDED)
    tw10 = TimeDomainTwin(m10, ds)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    band = (0.5, 1.2)  # the wave band (the paper plots 0.5-1.1 rad/s, Fig. 7); below it S_wave -> 0
    rao_lin = compute_rao(m10, ds, headings=[beta], omega=np.linspace(band[0], band[1], 200))
    ax.plot(rao_lin.omega, np.degrees(np.abs(rao_lin.xi[0, :, 3])), "k--", label="linear, frequency domain")
    skip = 200.0
    table = []

    def one_run(hs, seed, scale=1.0):
        wf = dd_sea(hs, seed, lo, hi)
        if scale != 1.0:
            wf = replace(wf, amplitude=wf.amplitude * scale)
        r = tw10.simulate(wf, SimulationOptions(duration_s=duration_s, dt_s=0.1, nonlinear=True, ramp_s=60))
        sel = r.t > skip
        dt = float(r.t[1] - r.t[0])
        om, s_roll = _spectrum(r.x[sel, 3], dt)
        _, s_eta = _spectrum(r.wave_elevation()[sel], dt)
        ok = (om >= band[0]) & (om <= band[1])
        H = np.degrees(np.sqrt(s_roll[ok] / np.maximum(s_eta[ok], 1e-12)))
        pick = {f"{w:g}": float(np.interp(w, om[ok], H)) for w in (0.5, 0.75, 1.0)}
        lf = om < 0.45  # below the wave band: the roll resonance (0.34 rad/s) driven at difference frequencies
        wb = (om >= 0.45) & (om <= 2.0)
        dwo = om[1] - om[0]
        return (om[ok], H, pick, float(np.degrees(math.sqrt(np.sum(s_roll[wb]) * dwo))),
                float(np.degrees(math.sqrt(np.sum(s_roll[lf]) * dwo))), r.info)

    for hs in DD_HS_FIG10:
        runs = {seed: one_run(hs, seed) for seed in DD_FIG10_SEEDS}
        # the same sea with its amplitudes changed by 1e-10: how far one run's numbers are from a converged value
        nudged = one_run(hs, DD_FIG10_SEEDS[0], 1.0 + 1e-10)
        om_k, H, pick, sig_wb, sig_lf, info = runs[DD_FIG10_SEEDS[0]]
        ax.plot(om_k, H, label=f"nonlinear time domain, Hs {hs:g} m (seed {DD_FIG10_SEEDS[0]})")
        keys = list(pick)
        per_seed = {f"{sd}": {"rao_deg_m": r[2], "roll_sigma_wave_band_deg": r[3], "roll_sigma_below_band_deg": r[4],
                              "fallbacks": r[5].get("nonlinear_fallbacks")} for sd, r in runs.items()}
        med = {k: float(np.median([r[2][k] for r in runs.values()])) for k in keys}
        rng = {k: (float(min(r[2][k] for r in runs.values())), float(max(r[2][k] for r in runs.values())))
               for k in keys}
        swb = [r[3] for r in runs.values()]
        slf = [r[4] for r in runs.values()]
        res["fig10"][f"{hs:g}"] = {"rao_deg_m": med, "rao_deg_m_range": rng, "seeds": per_seed,
                                   "roll_sigma_wave_band_deg": float(np.median(swb)),
                                   "roll_sigma_below_band_deg": float(np.median(slf)),
                                   "nudged_1e-10": {"rao_deg_m": nudged[2], "roll_sigma_wave_band_deg": nudged[3]},
                                   "real_time_factor": info["real_time_factor"]}
        table.append((hs, med, rng, (float(np.median(swb)), min(swb), max(swb)),
                      (float(np.median(slf)), min(slf), max(slf)), pick, nudged[2]))
    ax.set_yscale("log")
    ax.set(xlabel="omega (rad/s)", ylabel="roll RAO sqrt(S_roll / S_wave) (deg/m)",
           title="dual_draft, beam seas, JONSWAP Tp 8.5 s (cf. 000_... Fig. 10)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(figs / "td_dual_draft_roll_rao_vs_hs.png", dpi=120)
    plt.close(fig)
    lin_pick = {f"{w:g}": float(np.interp(w, rao_lin.omega, np.degrees(np.abs(rao_lin.xi[0, :, 3]))))
                for w in (0.5, 0.75, 1.0)}
    res["fig10"]["linear"] = lin_pick
    L = ["## Dual Draft: roll grows with sea state (000_... Figs. 10, 12, 13)", "",
         f"Nonlinear hydrostatics + Froude-Krylov on the instantaneous wetted surface, JONSWAP Tp "
         f"{DD_TP_S} s, gamma {DD_GAMMA}, beam seas, {duration_s / 3600:g} h per sea state at dt 0.1 s, "
         f"200 jittered components, seeds {', '.join(str(sd) for sd in DD_FIG10_SEEDS)}, "
         f"{DD_FIG10_ADDED * 100:.2f} % added roll damping as in Figs. 8-10. RAO = sqrt(S_roll / S_wave) (the "
         "paper's Eq. 8) from Welch spectra: the median over the seeds, their range in brackets.", "",
         "| Hs (m) | RAO at 0.5 rad/s (deg/m) | at 0.75 | at 1.0 | roll sigma, wave band 0.45-2 rad/s (deg) | roll sigma below 0.45 rad/s (deg) |",
         "|---|---|---|---|---|---|"]
    L.append(f"| linear (FD) | {lin_pick['0.5']:.3f} | {lin_pick['0.75']:.3f} | {lin_pick['1']:.3f} | | |")

    def cell(v, lo_hi):
        return f"{v:.3f} [{lo_hi[0]:.3f}-{lo_hi[1]:.3f}]"

    for hs, med, rng, swb, slf, _, _ in table:
        L.append(f"| {hs:g} | {cell(med['0.5'], rng['0.5'])} | {cell(med['0.75'], rng['0.75'])} | "
                 f"{cell(med['1'], rng['1'])} | {cell(swb[0], swb[1:])} | {cell(slf[0], slf[1:])} |")
    s0 = DD_FIG10_SEEDS[0]
    nudge = "; ".join(f"Hs {hs:g} m: {one['0.5']:.2f} and {nud['0.5']:.2f} at 0.5 rad/s, {one['1']:.3f} and "
                      f"{nud['1']:.3f} at 1.0" for hs, _, _, _, _, one, nud in table)
    L += ["", f"Sensitivity: seed {s0} again with its wave amplitudes changed by 1e-10 gives ({nudge}). Where the "
          "two differ as much as the seeds do, the lightly damped roll resonance makes the run chaotic: any change "
          "of the forcing at the level of rounding (a faster kernel, another machine) moves one run's number across "
          "the seeds' range, and only the spread over seeds is a result."]
    fixed = _fixed_body_remainder(base, ds, beta, lo, hi)
    w_roll = natural_frequency(base, ds, 3)
    res["fig10"]["fixed_body_remainder_rms_over_linear_excitation"] = fixed
    g = {k: table[-1][1][k] / table[0][1][k] for k in table[0][1]}
    res["fig10"]["sigma_below_band_over_wave_band_4.5"] = table[-1][4][0] / table[-1][3][0]
    res["fig10"]["growth_4.5_over_1.5"] = g
    L += ["", f"RAO at Hs 4.5 m over Hs 1.5 m (medians): {g['0.5']:.2f} at 0.5 rad/s, {g['0.75']:.2f} at 0.75, "
          f"{g['1']:.2f} at 1.0 rad/s. The paper's Fig. 10 shows the model-test RAOs growing with Hs; "
          "the figure is not digitised here, so the comparison is of the trend only.", "",
          "Where the twin departs from the paper: the nonlinear Froude-Krylov force has difference-frequency "
          f"parts that drive the roll resonance ({w_roll:.2f} rad/s, below the wave band), which the constant linear "
          "damping barely limits (the last column), and which leak into the RAO estimate near 0.5 rad/s. "
          f"With the hull held at rest (Hs 1.5 m, 1 h) the nonlinear remainder R = F_p - F_p(calm) - F_FK "
          f"has an RMS of {fixed['roll']:.0%} of the linear roll excitation's in roll, {fixed['sway']:.1%} in "
          f"sway and {fixed['heave']:.2%} in heave: a second-order sway force at the waterline, acting "
          f"{fixed['lever_m']:.1f} m below the CoG, against a first-order roll moment that is itself a small "
          "difference of Froude-Krylov and diffraction. At Hs 3-4.5 m the sponsons' rectified uplift (only "
          "crests reach them) adds to it. Likely causes of the excess over the model tests: second-order "
          "diffraction (lee-side shadowing) is absent, the incident wave acting on both sides unreduced, and "
          "the twin's damping is a constant fraction of critical while real viscous roll damping grows with "
          "amplitude (000_... Fig. 4, not digitised).", "",
          "![roll RAO vs Hs](validation/td_dual_draft_roll_rao_vs_hs.png)", ""]
    # ---- Figs. 12-13: exceedance, 1.8 % added damping
    m12 = with_damping(base, DD_FIG12_ADDED)
    tw12 = TimeDomainTwin(m12, ds)
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    L += ["### Roll amplitude exceedance against Rayleigh", "",
          f"{duration_s / 3600:g} h nonlinear runs with {DD_FIG12_ADDED * 100:.1f} % added damping (as for the "
          "paper's time-domain extremes); amplitudes by zero-up-crossing counting, Rayleigh from the same "
          "record's variance.", "",
          "| Hs (m) | amplitudes | sigma (deg) | P(a > 2 sigma) counted / Rayleigh | P(a > 3 sigma) counted / Rayleigh | max counted / Rayleigh mpm |",
          "|---|---|---|---|---|---|"]
    for ax, hs in zip(axs, (4.5, 1.5)):
        wf = dd_sea(hs, 12, lo, hi)
        out = {}
        runs = {}
        for label, nonlin in (("nonlinear", True), ("linear", False)):
            runs[label] = tw12.simulate(wf, SimulationOptions(duration_s=duration_s, dt_s=0.1, nonlinear=nonlin,
                                                               ramp_s=60))
        for label, key, band_only in (("nonlinear", "nonlinear", False), ("nonlinear, wave band only", "nonlinear", True),
                                      ("linear", "linear", False)):
            r = runs[key]
            sel = r.t > skip
            x = np.degrees(r.x[sel, 3])
            if band_only:  # zero-phase FFT band-pass 0.45-2 rad/s: the wave-frequency roll alone
                X = np.fft.rfft(x - x.mean())
                wgrid = 2 * math.pi * np.fft.rfftfreq(x.size, d=float(r.t[1] - r.t[0]))
                X[(wgrid < 0.45) | (wgrid > 2.0)] = 0.0
                x = np.fft.irfft(X, n=x.size)
            amps = np.sort(count_amplitudes(r.t[sel], x))
            sig = float(np.std(x))
            pe = 1.0 - np.arange(amps.size) / amps.size
            ax.semilogy(amps, pe, ".", ms=3, label=f"time domain, {label}")
            n = amps.size
            p2 = float(np.mean(amps > 2 * sig))
            p3 = float(np.mean(amps > 3 * sig))
            mpm = sig * math.sqrt(2 * math.log(n))
            out[label] = {"n": int(n), "sigma_deg": sig, "p_gt_2sigma": p2, "p_gt_3sigma": p3,
                          "rayleigh_2sigma": float(rayleigh_exceedance(2 * sig, sig)),
                          "rayleigh_3sigma": float(rayleigh_exceedance(3 * sig, sig)),
                          "max_deg": float(amps[-1]), "rayleigh_mpm_deg": mpm}
            if label == "nonlinear":
                a = np.linspace(0, amps[-1] * 1.1, 100)
                ax.semilogy(a, rayleigh_exceedance(a, sig), "k-", label="Rayleigh (same variance)")
            o = out[label]
            L.append(f"| {hs:g} ({label}) | {n} | {sig:.3f} | {o['p_gt_2sigma']:.4f} / {o['rayleigh_2sigma']:.4f} | "
                     f"{o['p_gt_3sigma']:.5f} / {o['rayleigh_3sigma']:.5f} | {o['max_deg']:.2f} / {mpm:.2f} |")
        ax.set(xlabel="roll amplitude (deg)", ylabel="probability of exceedance",
               title=f"Hs {hs:g} m (cf. Fig. {12 if hs > 3 else 13})", ylim=(1.0 / max(out['nonlinear']['n'], 10), 1.2))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        res["fig12_13"][f"{hs:g}"] = out
        # the nonlinear run again with the amplitudes changed by 1e-10 (the sensitivity of the section above)
        rn = tw12.simulate(replace(wf, amplitude=wf.amplitude * (1.0 + 1e-10)),
                           SimulationOptions(duration_s=duration_s, dt_s=0.1, nonlinear=True, ramp_s=60))
        xn = np.degrees(rn.x[rn.t > skip, 3])
        an = count_amplitudes(rn.t[rn.t > skip], xn)
        sn = float(np.std(xn))
        res["fig12_13"][f"{hs:g}"]["nonlinear_nudged_1e-10"] = {
            "sigma_deg": sn, "p_gt_2sigma": float(np.mean(an > 2 * sn)), "p_gt_3sigma": float(np.mean(an > 3 * sn)),
            "max_deg": float(an.max())}
    fig.tight_layout()
    fig.savefig(figs / "td_dual_draft_roll_exceedance.png", dpi=120)
    plt.close(fig)
    L += ["", f"A Rayleigh process has P(a > 2 sigma) = {float(rayleigh_exceedance(2.0, 1.0)):.3f} and P(a > 3 sigma) = "
          f"{float(rayleigh_exceedance(3.0, 1.0)):.3f}; departures at Hs "
          "4.5 m and agreement at 1.5 m are the paper's Figs. 12-13 finding. The twin's full roll departs at "
          "both sea states, because of the resonant roll below the wave band (previous section); its "
          "wave-frequency roll alone (the 'wave band only' rows: the same record band-passed to 0.45-2 rad/s) "
          "is the part to compare with the paper's finding.", "",
          "Sensitivity (as in the previous section): the nonlinear runs again with the wave amplitudes changed by "
          "1e-10 give " + "; ".join(
              f"Hs {h} m: sigma {res['fig12_13'][h]['nonlinear_nudged_1e-10']['sigma_deg']:.3f} deg, P(a > 2 sigma) "
              f"{res['fig12_13'][h]['nonlinear_nudged_1e-10']['p_gt_2sigma']:.4f}, P(a > 3 sigma) "
              f"{res['fig12_13'][h]['nonlinear_nudged_1e-10']['p_gt_3sigma']:.5f}, max "
              f"{res['fig12_13'][h]['nonlinear_nudged_1e-10']['max_deg']:.2f} deg" for h in ("4.5", "1.5"))
          + ": where they differ from the rows above, one seed's figures are not converged.", "",
          "![exceedance](validation/td_dual_draft_roll_exceedance.png)", ""]
    # ---- decays at growing heel: the knuckle makes the period amplitude-dependent
    tw = TimeDomainTwin(base, ds)
    L += ["### Roll decays at growing initial heel (nonlinear)", "",
          "| initial heel (deg) | period (s) | mu | zeta |", "|---|---|---|---|"]
    heels = (2.0, 6.0, 12.0) if not quick else (2.0, 8.0)
    for h in heels:
        _, a = decay_test(tw, "roll", math.radians(h), nonlinear=True, n_periods=6)
        res["decay"][f"{h:g}"] = {"period_s": a.period_s, "mu": a.log_decrement_mu, "zeta": a.damping_ratio}
        L.append(f"| {h:g} | {a.period_s:.2f} | {a.log_decrement_mu:.4f} | {a.damping_ratio:.4f} |")
    nat = natural_periods(base, ds)
    L += ["", f"Linear natural roll period (frequency domain): {nat['roll']:.2f} s (Table 1: 19.30 s).", ""]
    return L, res


def _wtiv_wells(figs: Path, *, quick: bool) -> tuple[list, dict]:
    base = build_model("wtiv")
    ds = load_database(base)
    plt = agg_pyplot()
    fr = roll_damping_fractions(base, ds)
    # legs lowered (Case_5): wells open; its viscous damping = Table 7's Case_5 mu less the radiation part
    zeta5 = WTIV_TABLE7["Case_5"]["mu"] / math.sqrt(1 + WTIV_TABLE7["Case_5"]["mu"] ** 2)
    visc5 = max(zeta5 - fr["radiation_fraction_critical"], 0.0)
    m5 = with_damping(base, visc5)
    phi0 = math.radians(5.0)
    _, open_ = decay_test(TimeDomainTwin(m5, ds), "roll", phi0, n_periods=8)
    rows = [("open (legs lowered)", None, open_)]
    fracs = (0.02, 0.05, 0.1, 0.2, 0.4) if not quick else (0.05, 0.2)
    for f in fracs:
        wells = tuple(replace(w, opening_area_m2=f * w.size[0] * w.size[1]) for w in m5.vessel.wells)
        mf = replace(m5, vessel=m5.vessel.with_changes(wells=wells))
        _, a = decay_test(TimeDomainTwin(mf, ds), "roll", phi0, n_periods=8, wells="dynamic", dt_s=0.05)
        rows.append((f"restricted, opening {100 * f:g} % of the well area", f, a))
    res = {"viscous_fraction_case5": visc5, "radiation_fraction": fr["radiation_fraction_critical"], "rows": []}
    L = ["## WTIV: water in the leg-spudcan wells (001_... Tables 6-7, section 4.1.2)", "",
         "Roll decays from 5 deg. Legs lowered = open wells (the open-well hydrostatics). Legs retracted = "
         "each well's water column a DOF behind a restricted opening (orifice loss, `vtwin.dynamics.timedomain`). "
         f"Viscous roll damping {100 * visc5:.2f} % of critical: Table 7's Case_5 mu = 0.033 less the BEM "
         f"radiation part {100 * fr['radiation_fraction_critical']:.2f} %, so the open case reproduces Case_5 "
         "by construction and the well model alone must produce the Case_0 difference. The opening area is "
         "not published: it is swept.", "",
         "| wells | period (s) | mu | mu / open | period / open |", "|---|---|---|---|---|"]
    for label, f, a in rows:
        L.append(f"| {label} | {a.period_s:.2f} | {a.log_decrement_mu:.4f} | "
                 f"{a.log_decrement_mu / open_.log_decrement_mu:.2f} | {a.period_s / open_.period_s:.3f} |")
        res["rows"].append({"wells": label, "opening_fraction": f, "period_s": a.period_s,
                            "mu": a.log_decrement_mu})
    c0, c5 = WTIV_TABLE7["Case_0"], WTIV_TABLE7["Case_5"]
    L += ["", f"Paper, Table 7 (CFD): Case_0 (legs retracted) mu {c0['mu']}, T {c0['period_s']} s; Case_5 (legs "
          f"lowered 5 m) mu {c5['mu']}, T {c5['period_s']} s: mu x{c0['mu'] / c5['mu']:.2f}, period "
          f"x{c0['period_s'] / c5['period_s']:.3f}, although Case_0's VCG is "
          f"{c0['vcg_m'] - c5['vcg_m']:.1f} m higher.", "",
          "What the model says: a restricted opening makes the column lag the sea; the orifice dissipates "
          "energy (damping peaks at an intermediate opening) and the column, partly carried by the hull, "
          "adds its waterplane stiffness rho g A_w y_w^2 to roll, which *shortens* the period. Added inertia "
          "alone (the paper's Eq. 14-16 explanation) would *lengthen* it: T = 2 pi sqrt(I / (Delta GM)) grows "
          "with I. The paper's shorter period with a higher VCG is consistent with a stiffness gain, not with "
          "an inertia gain.", ""]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    fx = [r[1] for r in rows[1:]]
    ax[0].semilogx(fx, [r[2].log_decrement_mu for r in rows[1:]], "o-", label="restricted (model)")
    ax[0].axhline(open_.log_decrement_mu, color="k", ls="--", label="open (model)")
    ax[0].axhline(c0["mu"], color="r", ls=":", label="Case_0 (paper)")
    ax[0].set(xlabel="opening / well area", ylabel="mu", title="roll damping")
    ax[1].semilogx(fx, [r[2].period_s for r in rows[1:]], "o-")
    ax[1].axhline(open_.period_s, color="k", ls="--")
    ax[1].set(xlabel="opening / well area", ylabel="period (s)", title="roll period")
    ax[0].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figs / "td_wtiv_wells.png", dpi=120)
    plt.close(fig)
    L += ["![wells](validation/td_wtiv_wells.png)", ""]
    # Table 6 form: decays of the vessel as filed
    tw = TimeDomainTwin(base, ds)
    L += ["### Decay tests of the vessel as filed (Table 6 form)", "", "| DOF | initial | period (s) | mu |",
          "|---|---|---|---|"]
    res["table6"] = {}
    for dof, x0, unit in (("roll", math.radians(5.0), "5 deg"), ("pitch", math.radians(1.0), "1 deg"),
                          ("heave", 0.5, "0.5 m")):
        _, a = decay_test(tw, dof, x0, n_periods=8)
        res["table6"][dof] = {"period_s": a.period_s, "mu": a.log_decrement_mu}
        L.append(f"| {dof} | {unit} | {a.period_s:.2f} | {a.log_decrement_mu:.4f} |")
    t6 = res["table6"]["roll"]
    L += ["", f"Table 6 (model test, full scale): roll period {WTIV_TABLE6_ROLL_PERIOD_S} s, mu {WTIV_TABLE6_DAMPING}. "
          f"The twin's roll period differs by {100 * (t6['period_s'] / WTIV_TABLE6_ROLL_PERIOD_S - 1):+.1f} %: the "
          "hull/GM difference of the frequency-domain validation (docs/validation.md).", ""]
    return L, res


def write_timedomain_validation(doc_path: str | Path = "docs/validation_timedomain.md", *,
                                quick: bool = False) -> dict:
    doc = Path(doc_path)
    figs = doc.parent / "validation"
    figs.mkdir(parents=True, exist_ok=True)
    duration = 1800.0 if quick else 3 * 3600.0
    head = ["# Time-domain validation against the reference papers", "",
            "Generated by `./vtwin validate --part time` (`vtwin.pages.validation_td`); do not edit by hand.", ""]
    ld, rd = _dual_draft(figs, duration_s=duration, quick=quick)
    lw, rw = _wtiv_wells(figs, quick=quick)
    doc.write_text("\n".join(head + ld + lw) + "\n")
    results = {"dual_draft": rd, "wtiv": rw, "duration_s": duration}
    (figs / "validation_timedomain.json").write_text(json.dumps(json_safe(results), indent=1, allow_nan=False))
    return results
