"""A roll inertia error: the roll radius of gyration is not the vessel file's.

Vessel file: ``loading.radii_of_gyration_m[0]`` (times the factor).  Fit: from the decays' period ratio
(T^2 ~ I44 + A44), refined on replays; without decays, a bounded search on the misfit.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.workspace import ROLL, Fit, Hypothesis, decay_figures, gn_parts, gn_std, mean_ratio, roll_decays
from vtwin.diagnosis import evidence as ev


def _scale_roll_inertia(doc, p):
    f = float(p["kxx_factor"])
    if not f > 0:
        raise EffectError(f"roll_inertia_error: kxx_factor must be > 0, got {f}")
    doc["loading"]["radii_of_gyration_m"][0] = float(doc["loading"]["radii_of_gyration_m"][0]) * f
    return doc


def _facts(twin, truth, truth_ds, p, decay_heels_deg) -> dict:
    return {"kxx_twin_m": float(twin.vessel.loading.radii_of_gyration[0]),
            "kxx_truth_m": float(truth.vessel.loading.radii_of_gyration[0])}


class RollInertiaError(Hypothesis):
    effect = "roll_inertia_error"
    recipe = staticmethod(_scale_roll_inertia)

    def fit(self, names):
        ws, m = self.ws, self.base.model
        from vtwin.dynamics.response import natural_frequency

        wn = natural_frequency(m, self.base.ds, ROLL)
        a44 = float(np.interp(wn, self.base.ds.omega.values, self.base.ds.added_mass.values[:, ROLL, ROLL]))
        i44 = m.mass_matrix[ROLL, ROLL]

        def make(x):
            return self._doc({"kxx_factor": float(np.atleast_1d(x)[0])})
        decays = roll_decays(ws, names)
        if decays:  # T^2 ~ (I44 f^2 + A44): f^2 = (r^2 (I44 f^2 + A44) - A44) / I44, refined on the replays
            f = 1.0
            r, r_se = mean_ratio(decay_figures(ws, self.base, decays))
            for _ in range(3):
                f = math.sqrt(max((r**2 * (i44 * f * f + a44) - a44) / i44, 0.04))
                figs = decay_figures(ws, ws.variant(make(f)), decays)
                if not figs:
                    break
                r, _ = mean_ratio(figs)
                if abs(r - 1.0) < 0.2 * r_se:
                    break
            sd = (i44 * f * f + a44) / (i44 * f) * r_se  # df/dr at r ~ 1
            sd_parts = {"decay periods": sd}
        else:
            f = self._minimise_E(make, names, 0.5, 2.0, None, xatol=1e-4)
            parts = {}
            sd = float(gn_std(ws, make, [f], [0.005], names, self.channels, parts)[0])
            sd_parts = gn_parts(parts, 0)
        sd_model = 0.5 * ws.opts.added_mass_uncertainty * a44 / i44  # the A44 uncertainty as a kxx factor
        sd_parts["added mass"] = sd_model
        sd = math.hypot(sd, sd_model)
        return Fit({"kxx_factor": f, "kxx_m": f * float(m.vessel.loading.radii_of_gyration[0])},
                    {"kxx_factor": sd, "kxx_m": sd * float(m.vessel.loading.radii_of_gyration[0])}, make(f),
                    abs(f - 1.0) / sd if sd > 0 else math.nan,
                    [f"includes the twin's added-mass uncertainty ({100 * ws.opts.added_mass_uncertainty:.0f} % of "
                     f"A44): {sd_model:.3g} of the factor"], sd_parts={"kxx_factor": sd_parts})


EFFECT = Effect(
    "roll_inertia_error", 50,
    "the roll radius of gyration is not the vessel file's",
    "the roll period differs by the same ratio at every amplitude, while the response below resonance "
    "(stiffness-governed) is unchanged",
    parameters=(Parameter("kxx_factor", "1", "true over file roll radius of gyration", (0.0, None)),
                Parameter("kxx_m", "m", "the radius that follows (reported)", required=False)),
    recipe=_scale_roll_inertia,
    hypotheses=lambda ws, base: [RollInertiaError(ws, base)],
    evidence=lambda lr, fit: ev.roll_period_ratio(lr),
    conceal=Concealment(required=("kxx_factor",), facts=_facts),
)
