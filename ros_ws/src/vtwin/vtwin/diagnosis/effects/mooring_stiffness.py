"""A mooring stiffness error: the horizontal restoring of the mooring or DP is not the vessel file's.

Vessel file: every mooring stiffness (times the factor).  Fit: the factor (log-scale bounded search) on trials
lasting MIN_MOORING_PERIODS of the slowest moored mode.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.workspace import Fit, Hypothesis, gn_parts, gn_std


def _scale_mooring(doc, p):
    m = doc.get("mooring") or {}
    f = float(p["stiffness_factor"])
    if not (m.get("springs") or m.get("horizontal_stiffness")):
        raise EffectError("mooring_stiffness: the vessel file has no mooring to scale")
    for s in m.get("springs", []) or []:
        s["stiffness_N_m"] = float(s["stiffness_N_m"]) * f
    hs = m.get("horizontal_stiffness") or {}
    for k in list(hs):
        hs[k] = float(hs[k]) * f
    return doc


MIN_MOORING_PERIODS = 3.0


class MooringStiffness(Hypothesis):
    effect = "mooring_stiffness"
    recipe = staticmethod(_scale_mooring)

    def _periods(self) -> float:
        from vtwin.diagnosis.locate import longest_natural_period

        return longest_natural_period(self.base.model, self.base.ds)

    def _long_enough(self, names) -> list:
        """Trials lasting MIN_MOORING_PERIODS of the slowest mode: over less, a stiffness change is
        confounded with the twin's sway-roll coupling (truthgen's 240 s decays of a 120 s sway mooring
        gave a factor 0.87 +- 0.007 where the truth was 1)."""
        t = self._periods()
        return [n for n in names if float(self.ws.trials[n].t_s[-1] - self.ws.trials[n].t_s[0])
                >= MIN_MOORING_PERIODS * t]

    def applicable(self):
        mo = self.base.model.vessel.mooring
        if not (mo.springs or mo.surge or mo.sway or mo.yaw):
            return "the vessel file has no mooring (a free-floating twin); add mooring to the file to test this"
        if not self._long_enough(list(self.ws.trials)):
            return (f"no trial lasts {MIN_MOORING_PERIODS:g} periods of the slowest moored mode "
                    f"({self._periods():.0f} s): record a longer decay of surge, sway or yaw")
        return None

    def channels(self, c):
        return c in ("surge", "sway", "yaw") or c.endswith("/gyro_z")

    def fit(self, names):
        def make(x):
            return self._doc({"stiffness_factor": float(10 ** np.atleast_1d(x)[0])})
        # decays carry the horizontal transients (natural periods of surge, sway, yaw on the mooring)
        names = self._long_enough(names)
        if not names:
            return None
        waves = [n for n in names if self.ws.trials[n].kind == "decay"] or names
        x = self._minimise_E(make, waves, -1.0, 1.0, None, xatol=0.01)
        parts = {}
        sd = float(gn_std(self.ws, make, [x], [0.01], waves, self.channels, parts)[0])
        return Fit({"stiffness_factor": 10**x}, {"stiffness_factor": 10**x * math.log(10) * sd}, make(x),
                    abs(x) / sd if sd > 0 else math.nan,
                    sd_parts={"stiffness_factor": {k: 10**x * math.log(10) * v
                                                   for k, v in gn_parts(parts, 0).items()}})


EFFECT = Effect(
    "mooring_stiffness", 60,
    "the horizontal restoring of the mooring or DP is not the vessel file's",
    "low-frequency surge, sway and yaw differ (their natural periods), wave-frequency motions agree",
    parameters=(Parameter("stiffness_factor", "1", "true over file mooring stiffness", (0.0, None)),),
    recipe=_scale_mooring,
    hypotheses=lambda ws, base: [MooringStiffness(ws, base)],
    conceal=Concealment(required=("stiffness_factor",)),
)
