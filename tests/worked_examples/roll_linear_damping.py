"""Worked example (tests/test_effects.py): a new effect of the diagnosis library is this one file.

Dropped into ``vtwin/diagnosis/effects/`` (the test does it in a copy of the core), it is tried by the
diagnosis, written into the improved vessel file, quoted in the explanation and concealable by a
campaign, with nothing else changed.  Not in the library itself: a linear roll damping error is fitted
beside the quadratic term by ``viscous_roll_damping`` already.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, Parameter
from vtwin.diagnosis.workspace import Fit, Hypothesis, gn_std, roll_decays


def _change_linear_roll_damping(doc, p):
    d = doc.get("damping") or {}
    doc["damping"] = d
    d["roll_linear_fraction_critical"] = float(d.get("roll_linear_fraction_critical", 0.0) or 0.0) + float(
        p["roll_linear_fraction_change"])
    return doc


class RollLinearDamping(Hypothesis):
    effect = "roll_linear_damping"
    recipe = staticmethod(_change_linear_roll_damping)

    def fit(self, names):
        names = roll_decays(self.ws, names) or names
        zeta0 = float((self.base.doc.get("damping") or {}).get("roll_linear_fraction_critical", 0.0) or 0.0)

        def make(x):
            return self._doc({"roll_linear_fraction_change": max(float(np.atleast_1d(x)[0]), -zeta0)})
        x = self._minimise_E(make, names, -zeta0, 0.05, None, xatol=2e-5)
        sd = float(gn_std(self.ws, make, [x], [2e-4], names, self.channels)[0])
        return Fit({"roll_linear_fraction_change": x}, {"roll_linear_fraction_change": sd}, make(x),
                   abs(x) / sd if sd > 0 else math.nan)


EFFECT = Effect(
    "roll_linear_damping", 15,
    "a linear roll damping (fraction of critical) other than the vessel file's",
    "decay damping differs from the twin's by the same fraction at every amplitude; the period is unchanged",
    parameters=(Parameter("roll_linear_fraction_change", "1", "added to the linear roll damping fraction",
                          (-1.0, 1.0)),),
    recipe=_change_linear_roll_damping,
    hypotheses=lambda ws, base: [RollLinearDamping(ws, base)],
    separates={"viscous_roll_damping": "decays from several heels: a linear term is the same at every amplitude"},
    conceal=Concealment(required=("roll_linear_fraction_change",)),
)
