"""Trapped fluid: water in wells or tanks moving relative to the hull through restricted openings (an
anti-roll-tank-like extra degree of freedom; the WTIV paper's leg wells with the spudcans up).

Vessel file: ``wells[i].opening_area_m2`` of every open-bottom well, ``simulation.wells: dynamic``.
Fit: the opening fraction (log-scale bounded search); only Cd x opening is identifiable from motions.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.workspace import Fit, Hypothesis, gn_std, roll_decays
from vtwin.diagnosis import evidence as ev


def _restrict_wells(doc, p):
    wells = [w for w in (doc.get("wells") or []) if w.get("open_bottom", False)]
    if not wells:
        raise EffectError("trapped_fluid needs open-bottom wells in the vessel file (it has none)")
    frac = float(p["opening_fraction_of_well_area"])
    if not 0.0 < frac <= 1.0:
        raise EffectError(f"trapped_fluid: opening_fraction_of_well_area must be in (0, 1], got {frac}")
    for w in wells:
        w["opening_area_m2"] = round(frac * float(w["size_m"][0]) * float(w["size_m"][1]), 6)
        if "discharge_coefficient" in p:
            w["discharge_coefficient"] = float(p["discharge_coefficient"])
    doc.setdefault("simulation", {})["wells"] = "dynamic"
    return doc


def _facts(twin, truth, truth_ds, p, decay_heels_deg) -> dict:
    return {"wells": [{"name": w.name, "area_m2": float(w.size[0] * w.size[1]), "opening_area_m2": w.opening_area_m2,
                       "discharge_coefficient": w.discharge_coefficient} for w in truth.vessel.wells]}


class TrappedFluid(Hypothesis):
    effect = "trapped_fluid"
    recipe = staticmethod(_restrict_wells)

    def applicable(self):
        if not any(w.open_bottom for w in self.base.model.vessel.wells):
            return "the vessel file has no open-bottom wells or tanks"
        return None

    def fit(self, names):
        ws = self.ws
        fit_names = roll_decays(ws, names) or names

        def make(x):
            return self._doc({"opening_fraction_of_well_area": float(10 ** np.atleast_1d(x)[0])})
        x = self._minimise_E(make, fit_names, -3.0, 0.0, None, xatol=0.01)
        sd = float(gn_std(ws, make, [min(x, -0.02)], [0.02], fit_names, self.channels)[0])
        frac = 10**x
        cd = next((w.discharge_coefficient for w in self.base.model.vessel.wells if w.open_bottom), 0.6)
        return Fit({"opening_fraction_of_well_area": frac, "discharge_coefficient": cd,
                     "effective_opening_fraction": cd * frac},
                    {"opening_fraction_of_well_area": frac * math.log(10) * sd,
                     "effective_opening_fraction": cd * frac * math.log(10) * sd},
                    make(x), abs(x) / sd if sd > 0 else math.nan,
                    [f"fitted with the discharge coefficient {cd:g} of the vessel file: only Cd x opening "
                     "(effective opening) is identifiable from motions"])


EFFECT = Effect(
    "trapped_fluid", 30,
    "water in wells or tanks moving relative to the hull through restricted openings (an anti-roll-tank-like "
    "extra degree of freedom)",
    "roll period and damping both differ from the twin's in decays, with a frequency-dependent gain and "
    "phase change around the roll resonance; needs open-bottom wells or tanks",
    parameters=(Parameter("opening_fraction_of_well_area", "1", "the open share of each well's bottom", (0.0, 1.0)),
                Parameter("discharge_coefficient", "1", "orifice discharge coefficient (default: the file's)",
                          (0.0, 1.0), required=False),
                Parameter("effective_opening_fraction", "1", "Cd x opening (reported)", required=False)),
    recipe=_restrict_wells,
    hypotheses=lambda ws, base: [TrappedFluid(ws, base)],
    evidence=lambda lr, fit: ev.roll_period_ratio(lr) + ev.roll_damping_difference(lr),
    conceal=Concealment(options=lambda p: {"wells": "dynamic"}, required=("opening_fraction_of_well_area",),
                        facts=_facts),
)
