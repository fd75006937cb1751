"""A GM error: the vertical centre of gravity (KG) is not the vessel file's.

Vessel file: ``loading.cog_m[2]`` (the offset added to KG).  Fit: from the decays' period ratio
(T ~ GM^-1/2), refined on replays; without decays, a bounded search on the misfit.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, Parameter
from vtwin.diagnosis.workspace import (
    ROLL, Fit, Hypothesis, decay_figures, gn_parts, gn_std, mean_ratio, model_period_fraction, roll_decays
)
from vtwin.diagnosis import evidence as ev


def _raise_kg(doc, p):
    doc["loading"]["cog_m"][2] = float(doc["loading"]["cog_m"][2]) + float(p["kg_offset_m"])
    return doc


class GMError(Hypothesis):
    effect = "gm_error"
    recipe = staticmethod(_raise_kg)

    def _gm(self, v):
        m = v.model
        return float(m.stiffness[ROLL, ROLL] / (m.mass * m.vessel.environment.gravity))

    def fit(self, names):
        ws = self.ws
        gm0 = self._gm(self.base)

        def make(x):
            return self._doc({"kg_offset_m": float(np.atleast_1d(x)[0])})
        decays = roll_decays(ws, names)
        notes = []
        if decays:  # T ~ 1/sqrt(GM): GM_true = GM_twin / r^2, refined on the replayed decays
            d = 0.0
            r, r_se = mean_ratio(decay_figures(ws, self.base, decays))
            for k in range(3):
                gm = gm0 - d
                step = gm * (1.0 - 1.0 / r**2)
                if k and abs(step) < max(1e-4 * gm0, 0.25 * 2.0 * gm0 * r_se):
                    break  # below a quarter of the standard deviation: another replay would not change it
                d = float(np.clip(d + step, -0.5 * gm0, 0.9 * gm0))
                figs = decay_figures(ws, ws.variant(make(d)), decays)
                if not figs:
                    break
                r, _ = mean_ratio(figs)
            sd = 2.0 * (gm0 - d) * r_se  # dGM/dr = -2 GM / r^3, r ~ 1
            sd_parts = {"decay periods": sd}
            notes.append(f"from {len(decays)} roll decays: period ratio {r:.4f} after the fit")
        else:
            d = self._minimise_E(make, names, -0.3 * gm0, 0.3 * gm0, None, xatol=0.005 * gm0)
            parts = {}
            sd = float(gn_std(ws, make, [d], [0.01 * gm0], names, self.channels, parts)[0])
            sd_parts = gn_parts(parts, 0)
        # the twin's own added-mass uncertainty moves the period by dT/T: GM by 2 dT/T (T ~ GM^-1/2)
        sd_model = 2.0 * gm0 * model_period_fraction(self.base.model, self.base.ds, ws.opts)
        sd_parts["added mass"] = sd_model
        sd = math.hypot(sd, sd_model)
        notes.append(f"includes the twin's added-mass uncertainty ({100 * ws.opts.added_mass_uncertainty:.0f} % of "
                     f"A44): {sd_model:.3g} m of KG")
        return Fit({"kg_offset_m": d, "gm_m": gm0 - d}, {"kg_offset_m": sd, "gm_m": sd}, make(d),
                    abs(d) / sd if sd > 0 else math.nan, notes, sd_parts={"kg_offset_m": sd_parts})


EFFECT = Effect(
    "gm_error", 40,
    "the vertical centre of gravity (KG, hence GM) is not the vessel file's",
    "the roll period differs by the same ratio at every amplitude; the quasi-static roll response below "
    "resonance scales with 1/GM; a static heel",
    parameters=(Parameter("kg_offset_m", "m", "added to KG (true minus file)", (None, None)),
                Parameter("gm_m", "m", "the GM that follows (reported)", required=False)),
    recipe=_raise_kg,
    hypotheses=lambda ws, base: [GMError(ws, base)],
    evidence=lambda lr, fit: ev.roll_period_ratio(lr),
    separates={"roll_inertia_error":
               "decays alone cannot separate a KG error from a radius-of-gyration error (both only move the roll "
               "period); an inclining test (static heel under a known moment) measures GM directly, and a "
               "white-noise or irregular-wave trial separates them through the roll gain below resonance (which "
               "scales with 1/GM and does not depend on the inertia)"},
    conceal=Concealment(required=("kg_offset_m",)),
)
