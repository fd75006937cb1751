"""Viscous roll damping: eddy-making and bilge-keel vortex damping growing with the roll amplitude,
absent from potential flow and from a linear damping fraction.

Vessel file: ``damping.roll_quadratic_N_m_s2_rad2`` (added to what the file has).  Fit: the quadratic
coefficient B2 from the decays' damping slope, refined on replays, with the linear fraction fitted beside it
where two heels separate them.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, Parameter
from vtwin.diagnosis.workspace import ROLL, Fit, Hypothesis, decay_figures, gn_parts, gn_std, roll_decays
from vtwin.diagnosis import evidence as ev


def _add_quadratic_roll(doc, p):
    d = doc.get("damping") or {}
    doc["damping"] = d
    d["roll_quadratic_N_m_s2_rad2"] = float(d.get("roll_quadratic_N_m_s2_rad2", 0.0)) + float(
        p["roll_quadratic_N_m_s2_rad2"])
    return doc


class ViscousRollDamping(Hypothesis):
    effect = "viscous_roll_damping"
    recipe = staticmethod(_add_quadratic_roll)

    def fit(self, names):
        ws, m = self.ws, self.base.model
        from vtwin.dynamics.response import natural_frequency

        wn = natural_frequency(m, self.base.ds, ROLL)
        inertia = m.mass_matrix[ROLL, ROLL] + float(np.interp(wn, self.base.ds.omega.values,
                                                               self.base.ds.added_mass.values[:, ROLL, ROLL]))
        figs = decay_figures(ws, self.base, names)
        b2_0 = None
        if figs:  # zeta(a) = p1 + p2 a with p2 = 4 B2 / (3 pi I) (vtwin.signals.decay): the recording's extra p2
            dp2 = [dc.amplitude_slope_recorded - dc.amplitude_slope_twin for _, dc in figs]
            b2_0 = max(0.75 * math.pi * inertia * float(np.median(dp2)), 0.0)
        scale = 0.75 * math.pi * inertia * 0.5  # B2 for a p2 of 0.5 /rad: 1 % more damping per 1.15 deg
        fit_names = roll_decays(ws, names) or names
        zeta0 = float((self.base.doc.get("damping") or {}).get("roll_linear_fraction_critical", 0.0) or 0.0)

        def make(x):
            # x = [B2 / scale, change of the linear roll damping fraction]: the linear part is fitted beside
            # the quadratic one, so that a twin whose potential or linear damping differs from the vessel's
            # (another BEM code, another b_cr) does not push its difference into B2
            x = np.atleast_1d(np.asarray(x, float))
            doc = self._doc({"roll_quadratic_N_m_s2_rad2": float(max(x[0], 0.0)) * scale})
            if x.size > 1 and x[1] != 0.0:
                doc.setdefault("damping", {})["roll_linear_fraction_critical"] = max(zeta0 + float(x[1]), 0.0)
            return doc
        x0 = None if b2_0 is None else b2_0 / scale
        hi = max(20.0, 4 * (x0 or 0.0))
        x = self._minimise_E(lambda v: make([v, 0.0]), fit_names, 0.0, hi, x0, xatol=0.01)
        d = 0.0
        if len(fit_names) >= 2:  # two heels separate the linear from the quadratic part
            for _ in range(2):
                d = self._minimise_E(lambda v: make([x, v]), fit_names, -min(zeta0, 0.02) - 1e-4, 0.02, d,
                                     xatol=2e-5)
                x = self._minimise_E(lambda v: make([v, d]), fit_names, 0.0, hi, x, xatol=0.01)
            parts = {}
            sd_all = gn_std(ws, make, [max(x, 0.05), d], [0.05, 2e-4], fit_names, self.channels, parts)
            sd, d_sd = float(sd_all[0]), float(sd_all[1])
        else:
            parts = {}
            sd = float(gn_std(ws, make, [max(x, 0.05)], [0.05], fit_names, self.channels, parts)[0])
            d_sd = math.nan
        b2, b2_sd = x * scale, sd * scale
        b2_parts = {k: v * scale for k, v in gn_parts(parts, 0).items()}
        corr = parts.get("correlation")
        if corr is not None and corr.shape == (2, 2) and math.isfinite(float(corr[0, 1])):
            b2_parts["correlation with roll_linear_fraction_change"] = float(corr[0, 1])
        notes = [] if b2_0 is None else [f"decay estimate before the fit: B2 = {b2_0:.3g} N m s^2/rad^2"]
        if len(fit_names) >= 2:
            notes.append(f"linear roll damping fitted beside it: fraction of critical {zeta0:.4f} -> {zeta0 + d:.4f}")
        return Fit({"roll_quadratic_N_m_s2_rad2": b2, "roll_linear_fraction_change": d},
                    {"roll_quadratic_N_m_s2_rad2": b2_sd, "roll_linear_fraction_change": d_sd}, make([x, d]),
                    b2 / b2_sd if b2_sd > 0 else math.nan, notes,
                    sd_parts={"roll_quadratic_N_m_s2_rad2": b2_parts})


def _facts(twin, truth, truth_ds, p, decay_heels_deg) -> dict:
    from vtwin.dynamics.response import critical_damping, natural_frequency

    wn = natural_frequency(truth, truth_ds, ROLL)
    bcr = critical_damping(truth, truth_ds, ROLL)
    b2 = float(p["roll_quadratic_N_m_s2_rad2"])
    return {"equivalent_extra_damping_ratio_at_decay_amplitude": {
        f"{h:g}": 8 / (3 * math.pi) * wn * math.radians(h) * b2 / bcr for h in decay_heels_deg},
        "roll_critical_damping_N_m_s_rad": bcr}


EFFECT = Effect(
    "viscous_roll_damping", 10,
    "viscous (eddy-making, bilge-keel vortex) roll damping growing with amplitude, absent from potential flow "
    "and from a linear damping fraction",
    "decay damping grows with amplitude; the roll response per unit wave near resonance falls as the sea "
    "state grows; the natural period is unchanged",
    parameters=(Parameter("roll_quadratic_N_m_s2_rad2", "N m s^2/rad^2", "quadratic roll damping B2 added",
                          (0.0, None)),
                Parameter("roll_linear_fraction_change", "1", "change of the linear roll damping fraction of "
                          "critical, fitted beside B2 (reported)", required=False)),
    recipe=_add_quadratic_roll,
    hypotheses=lambda ws, base: [ViscousRollDamping(ws, base)],
    evidence=lambda lr, fit: (ev.roll_damping_difference(lr) + ev.decay_damping_trend(lr) + ev.gain_trend(lr)),
    separates={
        "trapped_fluid":
            "decays at more initial heels separate them: quadratic damping leaves the natural period unchanged "
            "and grows linearly with amplitude, well fluid moves the period",
        "nonlinear_restoring":
            "irregular seas at two or more Hs separate them: the resonant roll per unit wave falls with the sea "
            "state under viscous damping and grows under stiffening restoring",
    },
    trade_offs={frozenset({"roll_quadratic_N_m_s2_rad2", "roll_linear_fraction_change"}):
                "decays from a wider range of heels separate them (linear damping is the same at every amplitude, "
                "quadratic grows with it)"},
    conceal=Concealment(required=("roll_quadratic_N_m_s2_rad2",), facts=_facts),
)
