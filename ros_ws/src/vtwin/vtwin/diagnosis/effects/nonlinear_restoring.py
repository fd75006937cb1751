"""Nonlinear restoring: the change of the roll restoring moment with heel (flare, knuckle, sponson or the
Dual Draft vessel's top section entering the water) that a linear (GM) twin leaves out.

Two hypotheses: the hull mesh's own (:class:`MeshRestoring`: ``simulation.nonlinear: true``, no free
parameter) and a fitted GZ change above a heel the mesh does not hold (:class:`GZKnuckle`: ``restoring:``
``roll_knuckle_deg``, ``roll_stiffening_above_knuckle``).
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.workspace import (
    ROLL, Fit, Hypothesis, decay_figures, excess, gn_parts, gn_std, minimise_scalar, model_period_fraction,
    roll_decays
)
from vtwin.diagnosis import evidence as ev


def _nonlinear(doc, p):
    """Without parameters: the mesh's own nonlinear hydrostatics (``simulation.nonlinear``).  With
    ``roll_knuckle_deg`` and ``roll_stiffening_above_knuckle``: a fitted GZ change above a heel that the
    hull geometry does not hold (``restoring:``; added to any the file has: a later knuckle replaces it)."""
    if "roll_knuckle_deg" in p or "roll_stiffening_above_knuckle" in p:
        k, g = float(p["roll_knuckle_deg"]), float(p["roll_stiffening_above_knuckle"])
        if not (0.0 <= k <= 60.0 and -0.9 <= g <= 10.0):
            raise EffectError(f"nonlinear_restoring: knuckle {k} deg must be in [0, 60] and stiffening {g} in "
                              "[-0.9, 10]")
        doc["restoring"] = {"roll_knuckle_deg": round(k, 6), "roll_stiffening_above_knuckle": round(g, 6)}
        return doc
    doc.setdefault("simulation", {})["nonlinear"] = True
    return doc


def _facts(twin, truth, truth_ds, p, decay_heels_deg) -> dict:
    heels = np.arange(0.0, 12.1, 3.0)
    _, gz, _, _ = truth.hydrostatic_model.gz_curve(heels)
    return {"gz_curve": {"heel_deg": heels.tolist(), "gz_truth_m": [float(g) for g in gz],
                         "gz_linear_twin_m": [float(twin.hydrostatics.gm_t_m * math.sin(math.radians(h)))
                                              for h in heels]}}


class MeshRestoring(Hypothesis):
    effect = "nonlinear_restoring"
    recipe = staticmethod(_nonlinear)
    fitted = False  # no free parameter (the selection rule's fold floor: _fold_floor)

    def fit(self, names):
        figs = decay_figures(self.ws, self.base, names)
        params, unc, notes = {}, {}, []
        if len(figs) >= 2:  # evidence: the recorded natural period against decay amplitude
            a = np.array([np.degrees(x) for x, _ in figs])
            tn = np.array([dc.recorded.natural_period_s for _, dc in figs])
            if np.ptp(a) > 0:
                c = np.polyfit(a, tn, 1)
                params["recorded_period_change_s_per_deg"] = float(c[0])
                res = tn - np.polyval(c, a)
                unc["recorded_period_change_s_per_deg"] = (float(np.sqrt(np.sum(res**2) / max(a.size - 2, 1))
                                                               / np.sqrt(np.sum((a - a.mean()) ** 2)))
                                                           if a.size > 2 else math.nan)
        notes.append("no free parameter: the hull geometry of the vessel file gives the restoring at every heel "
                     "(hydrostatics and Froude-Krylov on the instantaneous wetted surface)")
        return Fit(params, unc, self._doc({}), math.nan, notes)


# the accuracy of a twin's restoring above a heel from approximate hull lines (the reference hulls are fitted,
# not drawn), a fraction of C44; set on truthgen's box100 campaigns without a knuckle, whose fitted
# stiffening was -0.024 to -0.032 (three seeds), against 0.6 concealed
KNUCKLE_STIFFENING_SD = 0.05
KNUCKLE_EVIDENCE_SIGMA = 2.0  # the fit runs only when the decays' period ratio changes with heel by this many sd
KNUCKLE_EVIDENCE_MIN = 0.002  # ... and by 0.2 % at least (truthgen controls: 1.0062 at 3 and at 6 deg)


class GZKnuckle(Hypothesis):
    """A GZ change above a heel that the hull mesh does not hold (deck cargo, bulwarks, a knuckle): the roll
    restoring grows (or falls) by ``roll_stiffening_above_knuckle`` x C44 per radian of heel beyond
    ``roll_knuckle_deg``.  Separate from the mesh's own nonlinearity (:class:`MeshRestoring`).

    Fit: the knuckle on a grid inside the heels the trials reach (the data cannot place it outside), the
    stiffening by a bounded scalar search at each, the best pair refined; Gauss-Newton uncertainties of
    both.  Fitted on every trial with a roll: the decays' period against amplitude and the wave trials'
    largest rolls."""

    effect = "nonlinear_restoring"
    recipe = staticmethod(_nonlinear)
    # of the largest heel: a knuckle lower than a quarter of it is a change of GM (gm_error's)
    KNUCKLE_FRACTIONS = (0.3, 0.55, 0.8)

    def applicable(self):
        decays = roll_decays(self.ws, list(self.ws.trials))
        if not decays:
            return "no roll decay with a pose: a GZ change above a heel shows in the period against amplitude"
        # evidence first (the fit replays every trial dozens of times): the recorded-to-twin period ratio
        # must change with the decay amplitude by more than KNUCKLE_EVIDENCE_SIGMA combined sd
        figs = decay_figures(self.ws, self.base, decays)
        if len(figs) >= 2:
            figs = sorted(figs, key=lambda f: f[0])
            lo, hi = figs[0][1], figs[-1][1]
            d = abs(hi.period_ratio - lo.period_ratio)  # the twin's own (common) period error cancels here
            sd = math.hypot(hi.period_ratio_uncertainty, lo.period_ratio_uncertainty)
            if d < max(KNUCKLE_EVIDENCE_SIGMA * sd, KNUCKLE_EVIDENCE_MIN):
                return (f"the recorded-to-twin roll period ratio does not change with the decay heel "
                        f"({lo.period_ratio:.4f} at {math.degrees(figs[0][0]):.1f} deg, {hi.period_ratio:.4f} at "
                        f"{math.degrees(figs[-1][0]):.1f} deg: a change of {d:.4f}, below "
                        f"max({KNUCKLE_EVIDENCE_SIGMA:g} sd, {KNUCKLE_EVIDENCE_MIN:g}))")
        return None

    def fit(self, names):
        ws = self.ws
        # every trial with a roll: a fold may hold only the smaller decay, and a wave trial's largest rolls
        # reach above a knuckle that decay does not
        fit_names = [n for n in names if ws.trials[n].pose6 is not None] or names
        amp = max((float(np.max(np.abs(ws.trials[n].pose6[:, ROLL] - np.median(ws.trials[n].pose6[:, ROLL]))))
                   for n in fit_names if ws.trials[n].pose6 is not None), default=0.0)
        if amp <= math.radians(0.5):
            return None
        amp_deg = math.degrees(amp)

        def make(x):
            x = np.atleast_1d(x)
            return self._doc({"roll_knuckle_deg": float(np.clip(x[0], 0.0, 60.0)),
                              "roll_stiffening_above_knuckle": float(np.clip(x[1], -0.9, 10.0))})

        def E(k, g):
            return excess(ws.errors(ws.variant(make([k, g])), fit_names, bands=True), self.channels)[0]
        best = None
        for f in self.KNUCKLE_FRACTIONS:
            k = f * amp_deg
            g = minimise_scalar(lambda g_: E(k, g_), -0.8, 3.0, xatol=0.02, maxiter=8)
            e = E(k, g)
            if best is None or e < best[0]:
                best = (e, k, g)
        _, k, g = best
        step = self.KNUCKLE_FRACTIONS[1] - self.KNUCKLE_FRACTIONS[0]
        k = minimise_scalar(lambda k_: E(k_, g), max(0.25 * amp_deg, k - step * amp_deg),
                             min(amp_deg, k + step * amp_deg), xatol=0.03 * amp_deg, maxiter=6)
        g = minimise_scalar(lambda g_: E(k, g_), -0.8, 3.0, x0=g, xatol=0.01, maxiter=6)
        parts = {}
        sd = gn_std(ws, make, [k, g], [0.02 * amp_deg, 0.02], fit_names, self.channels, parts)
        # a stiffening is a C44 change above the knuckle: the twin's added-mass uncertainty allows 2 dT/T of it
        sd_am = 2.0 * model_period_fraction(self.base.model, self.base.ds, ws.opts)
        g_parts = {**gn_parts(parts, 1), "added mass": sd_am, "hull lines": KNUCKLE_STIFFENING_SD}
        corr = parts.get("correlation")
        if corr is not None and math.isfinite(float(corr[0, 1])):
            g_parts["correlation with roll_knuckle_deg"] = float(corr[0, 1])
        sd[1] = math.hypot(sd[1], sd_am, KNUCKLE_STIFFENING_SD)
        return Fit({"roll_knuckle_deg": k, "roll_stiffening_above_knuckle": g},
                    {"roll_knuckle_deg": float(sd[0]), "roll_stiffening_above_knuckle": float(sd[1])}, make([k, g]),
                    abs(g) / float(sd[1]) if sd[1] > 0 else math.nan,
                    [f"the largest heel in these trials is {amp_deg:.2f} deg: a knuckle above it cannot be seen"],
                    sd_parts={"roll_stiffening_above_knuckle": g_parts, "roll_knuckle_deg": gn_parts(parts, 0)})

    @property
    def label(self):
        return f"{self.effect}:gz_knuckle"


def _hypotheses(ws, base) -> list:
    """The fitted knuckle always; the mesh's own nonlinearity unless the twin already runs it."""
    out = [GZKnuckle(ws, base)]
    if not base.model.vessel.simulation.get("nonlinear"):
        out.append(MeshRestoring(ws, base))
    return out


EFFECT = Effect(
    "nonlinear_restoring", 20,
    "the change of the restoring moment with heel (flare, knuckle, sponson or a dual-draft top section "
    "entering the water): the twin's hydrostatics are linear (GM)",
    "the roll period changes with decay amplitude; the roll response per unit wave grows with the sea state; "
    "the roll amplitudes depart from Rayleigh",
    parameters=(Parameter("roll_knuckle_deg", "deg", "heel above which the restoring changes (GZKnuckle)",
                          (0.0, 60.0), required=False),
                Parameter("roll_stiffening_above_knuckle", "1", "restoring change above the knuckle, a fraction "
                          "of C44 per radian of heel beyond it (GZKnuckle)", (-0.9, 10.0), required=False)),
    recipe=_nonlinear,
    hypotheses=_hypotheses,
    evidence=lambda lr, fit: (ev.roll_period_ratio(lr) + ev.decay_damping_trend(lr) + ev.gain_trend(lr)
                              + ev.non_rayleigh_tails(lr)),
    trade_offs={frozenset({"roll_stiffening_above_knuckle", "roll_knuckle_deg"}):
                "decays from heels well above the knuckle separate them"},
    conceal=Concealment(vessel_file=False, options=lambda p: {"nonlinear": True}, facts=_facts),
)
