"""Find the physics the twin left out (issue 5): locate, explain, model and fit, show.

The reasoning a naval architect follows, made explicit and repeatable:

1. **Locate** (:func:`vtwin.diagnosis.locate.locate`): replay the twin on every trial (decays from their
   release state, wave trials driven by their own measured waves) and build the mismatch map.
2. **Explain**: every effect of the library (:mod:`vtwin.diagnosis.effects`) that applies to the vessel is
   tried as a hypothesis.  Its parameters are estimated from the trials (each effect's hypotheses,
   :mod:`vtwin.diagnosis.effects`), and the hypothesis is scored by how much of the twin's misfit it removes on
   trials *it was not fitted to* (two-fold cross-validation across trials; one trial: its two
   halves).  The documented signature of each effect (decay period/damping against amplitude, gain
   trend with the sea state, Rayleigh tail, per-sensor lags) is checked against the mismatch map
   and reported as the evidence, in plain words.
3. **Model and fit**: the best hypothesis is kept only if it earns its keep (selection rule
   below); its parameters are then fitted on all trials, with standard deviations, and written
   into the improved vessel file.  The search repeats on top of the kept effect (at most
   ``max_effects``).
4. **Show**: per-channel error before and after; :func:`write_outputs` writes ``report.json``
   (``schema: diagnosis/1``), the improved vessel file, plots and a .rrd (through the adapter).

Misfit measure.  For a trial and a channel whose recording carries signal (its white-noise floor
from second differences is below ``informative_floor`` of its std), the normalised rms error of
the mean-removed twin against the recording, ``e = rms(y - y_twin) / std(y)``, on the comparison
window (wave trials skip their first ``skip_s``: the twin's start state there is the periodic
reconstruction's, not the true one).  The *excess* misfit ``max(e^2 - f^2, 0)`` (``f``: the noise
floor) is what a model can remove; an effect's misfit ``E`` is the sum of excess misfits over the
channels it can affect (a physical effect: all channels; a sensor effect: that sensor's).

Selection rule (a hypothesis is kept when all hold):

* cross-validated score ``s = 1 - E_after(held out) / E_before(held out) >= min_score`` (default
  0.2: it removes at least a fifth of the held-out excess misfit of its channels), and each held-out
  fold's own score is at least ``min_score / 2`` (at least 0 for a hypothesis without a fitted
  parameter, which cannot overfit: ``_fold_floor``);
* its parameter differs from "no change" by more than ``n_sigma`` standard deviations (where it
  has one);
* the held-out misfit over *all* channels does not grow;
* the twin's misfit on those channels was not at noise level: mean ``e`` at least ``1 + min_excess``
  times the mean floor (default 1.1);
* a sensor effect singles out its sensor: the same correction at any other sensor removes less than
  half as much (else the cause is common to the sensors: physics, not a sensor).

Two hypotheses whose scores differ by less than ``tie_margin`` both stay in the explanation, with
the test that would separate them.

Parameter uncertainties are the larger of the leave-one-trial-out jackknife (linearised) and the
Gauss-Newton standard deviations from the residuals of the fit
(``sigma^2 (J^T J)^-1``), inflated for the residuals' autocorrelation by the AR(1) effective
sample count ``n (1 - r1) / (1 + r1)`` per channel; the estimates from the two folds are reported
beside them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import yaml

from vtwin.base.jsonsafe import json_safe
from vtwin.diagnosis.effects import EFFECT_IDS, LIBRARY, EffectError, separating_test, trade_off
from vtwin.diagnosis.workspace import (
    DiagnoseError, DiagnoseOptions, Fit, Variant, Workspace, channel_group, excess, slice_trial, split_trial
)
from vtwin.base.errors import VtwinError
from vtwin.diagnosis.locate import LocateResult, locate
from vtwin.base.parallel import fork_map, resolve_jobs

__all__ = ["SCHEMA", "DiagnoseError", "DiagnoseOptions", "Candidate", "Diagnosis", "Workspace", "diagnose",
           "split_trial", "channel_group"]

SCHEMA = "diagnosis/1"


# ----------------------------------------------------------------------------- hypotheses
def _hypotheses(ws: Workspace, base: Variant, effects) -> list:
    """The hypothesis objects of the effects asked for (every effect of the library when None)."""
    ids = [e for e in EFFECT_IDS if e != "none"] if effects is None else list(effects)
    return [h for e in ids if LIBRARY[e].hypotheses is not None for h in LIBRARY[e].hypotheses(ws, base)]


# ----------------------------------------------------------------------------- results
@dataclass
class Candidate:
    """One ranked hypothesis of the report (``candidates``)."""

    effect: str
    score: float
    evidence: list
    parameters: dict
    uncertainty: dict
    label: str = ""
    held_out: dict = field(default_factory=dict)  # before/after excess misfit, fold scores
    eligible: bool = False
    reasons: list = field(default_factory=list)  # why not kept
    doc: dict | None = field(default=None, repr=False)
    round: int = 1
    sd_sources: dict = field(default_factory=dict)  # {parameter: {source: sd}} (Fit.sd_parts)

    def resolution(self) -> dict:
        """{parameter: how well it is resolved} (:func:`_resolution`)."""
        return _resolution(self)

    def to_json(self) -> dict:
        out = {"effect": self.effect, "label": self.label or self.effect, "score": self.score,
               "evidence": self.evidence, "parameters": self.parameters, "uncertainty": self.uncertainty,
               "held_out": self.held_out, "kept": self.eligible, "not_kept_because": self.reasons,
               "round": self.round}
        if self.sd_sources:
            out["uncertainty_sources"] = self.sd_sources
            out["resolution"] = self.resolution()
        return json_safe(out)


@dataclass
class Diagnosis:
    """What :func:`diagnose` found (the report of :func:`to_report`)."""

    mismatches: list
    candidates: list
    selected: list  # Candidate
    explanation: str
    fit_before: dict  # channel -> nrmse (rms over trials)
    fit_after: dict
    fit_detail: dict
    updated_doc: dict
    locate_result: LocateResult
    runs_before: dict
    runs_after: dict
    notes: list
    weak: list
    timings: dict
    database: object = field(default=None, repr=False)  # the twin's hydrodynamic database
    folds: list = field(default_factory=list)  # [(train names, test names), ...]

    @property
    def selected_effects(self) -> list:
        return [c.effect for c in self.selected]

    def to_report(self, *, updated_twin: str | None) -> dict:
        return json_safe({
            "schema": SCHEMA,
            "mismatches": [m.to_json() for m in self.mismatches],
            "candidates": [c.to_json() for c in self.candidates],
            "selected_effects": self.selected_effects,
            "explanation": self.explanation,
            "fit": {"before": self.fit_before, "after": self.fit_after, **self.fit_detail},
            "updated_twin": updated_twin,
            "weak_conclusions": self.weak,
            "notes": self.notes,
            "timings_s": self.timings,
        })


def _per_channel(errs: dict) -> dict:
    acc = {}
    for (_, c), (e, _) in errs.items():
        acc.setdefault(c, []).append(e * e)
    return {c: float(math.sqrt(np.mean(v))) for c, v in sorted(acc.items())}


# ----------------------------------------------------------------------------- signatures (evidence)
def _signature_evidence(effect: str, lr: LocateResult, fit: Fit | None, label: str) -> list:
    """Plain-words evidence from the mismatch map for an effect's documented signature (the effect's own
    ``evidence``), then the fit's notes."""
    e = LIBRARY[effect]
    ev = list(e.evidence(lr, fit)) if e.evidence is not None else []
    if fit is not None:
        ev += fit.notes
    return ev


# ----------------------------------------------------------------------------- the procedure
def _folds(trials: list) -> list[tuple[list, list]]:
    """Two-fold split across trials, alternating within each kind from the largest amplitude/sea state
    down, the largest decay to one fold and the largest sea to the other: each fold then holds a
    large-amplitude trial, so that an effect that appears only at large heels (a knuckle, viscous damping)
    can be fitted on either fold."""
    by_kind = {}
    for tr in trials:
        key = "decay" if tr.kind == "decay" else "wave"
        by_kind.setdefault(key, []).append(tr)
    a, b = [], []
    for j, lst in enumerate(by_kind[k] for k in ("decay", "wave") if k in by_kind):
        # largest first: the largest decay to one fold, the largest sea to the other
        lst = sorted(lst, key=lambda t: (-float(t.meta.get("initial_roll_deg") or t.meta.get("hs_m") or 0.0), t.name))
        for i, tr in enumerate(lst):
            (a if (i + j) % 2 == 0 else b).append(tr.name)
    if not a or not b:
        return []
    return [(a, b), (b, a)]


def _evaluate(ws: Workspace, hyp, folds, base: Variant, *, stop_below: float | None = None) -> tuple[list, dict, list]:
    """Cross-validated score of a hypothesis: fitted on one fold, scored on the other.  With
    ``stop_below``, a fold scoring below it ends the evaluation (the selection rule needs every fold
    at min_score / 2 or more, so the other folds cannot change the verdict); ``held["folds_scored"]``
    then counts the folds scored and the score is theirs."""
    notes, fits = [], []
    before_h = after_h = after_all_h = before_all_h = 0.0
    fold_scores = []
    for train, test in folds:
        if stop_below is not None and fold_scores and fold_scores[-1] < stop_below:
            break
        try:
            f = hyp.fit(train)
        except (VtwinError, EffectError) as e:
            notes.append(f"fit on {', '.join(train)} failed: {e}")
            f = None
        if f is None:
            return [], {}, notes + [f"no usable data for it in {', '.join(train)}"]
        vb, va = base, ws.variant(f.doc)
        eb, ea = ws.errors(vb, test, bands=True), ws.errors(va, test, bands=True)
        b, a = excess(eb, hyp.channels)[0], excess(ea, hyp.channels)[0]
        before_h += b
        after_h += a
        before_all_h += excess(eb)[0]
        after_all_h += excess(ea)[0]
        fold_scores.append(1 - a / b if b > 0 else 0.0)
        fits.append(f)
    score = 1 - after_h / before_h if before_h > 0 else 0.0
    _, mean_e, mean_f, n = excess(ws.errors(base, [n for _, t in folds for n in t], bands=True), hyp.channels)
    held = {"score": score, "fold_scores": fold_scores, "folds_scored": len(fold_scores), "folds": len(folds),
            "fold_parameters": [f.params for f in fits],
            "excess_before": before_h, "excess_after": after_h, "all_channels_excess_before": before_all_h,
            "all_channels_excess_after": after_all_h, "channels": n, "mean_nrmse_before": mean_e,
            "mean_noise_floor": mean_f}
    return fits, held, notes


def _with_fold_scatter(unc: dict, fold_params: list) -> dict:
    """Uncertainties no smaller than the scatter of the two folds' estimates (half their difference:
    the standard deviation of the mean of two), which also holds what the residual-based errors miss
    (model error common to neighbouring samples, start states)."""
    out = dict(unc)
    if len(fold_params) != 2:
        return out
    a, b = fold_params
    for k, u in unc.items():
        va, vb = a.get(k), b.get(k)
        if isinstance(u, (int, float)) and isinstance(va, (int, float)) and isinstance(vb, (int, float)):
            out[k] = max(float(u), 0.5 * abs(float(va) - float(vb)))
        elif isinstance(u, list) and isinstance(va, list) and isinstance(vb, list):
            out[k] = [max(float(x), 0.5 * abs(float(p) - float(q))) for x, p, q in zip(u, va, vb)]
    return out


def _fold_floor(hyp, opts: DiagnoseOptions) -> float:
    """The score every held-out fold must reach.  A fitted hypothesis: min_score / 2 (a fit that leaves a
    fold as it was holds something particular to the trials it was fitted on).  One without a fitted
    parameter (the mesh's own nonlinear restoring) cannot overfit: a fold of small-amplitude trials that
    barely excite it is no evidence against it, so it need only not make a fold worse (0).  Set on: that
    hypothesis's first fold scored -0.11 to -573 on all 52 truthgen reports and the 12 wtiv ones, +0.235
    and +0.052 on dual_draft's two seeds (the concealed effect; second folds +0.95)."""
    return 0.5 * opts.min_score if getattr(hyp, "fitted", True) else 0.0


def _reasons(held: dict, fits: list, opts: DiagnoseOptions, fold_floor: float | None = None) -> list:
    """Why a hypothesis does not earn its keep (empty: it does), by the selection rule."""
    reasons = []
    floor = 0.5 * opts.min_score if fold_floor is None else fold_floor
    if held["score"] < opts.min_score:
        reasons.append(f"removes {100 * held['score']:.1f} % of the held-out misfit of its channels "
                       f"(< {100 * opts.min_score:.0f} %)")
    fs = held.get("fold_scores") or []
    if fs and min(fs) < floor:
        # cross-validation: an effect the data hold improves every held-out fold; one that leaves a fold as
        # it was fits something particular to the trials it was fitted on.  Set on truthgen: false effects
        # kept with fold scores (+0.52, -0.07) (a bilge80 control, mooring factor 0.24) and (+0.005, +0.35)
        # (a mooring factor second to the concealed viscous damping, bilge80 basin); the true effects kept
        # on either generator had every fold at +0.197 or more
        rest = held.get("folds", len(fs)) - len(fs)
        reasons.append((f"it does not improve every held-out fold by {100 * floor:.0f} %" if floor > 0 else
                        "it makes a held-out fold worse") + " (fold scores "
                       + ", ".join(f"{100 * x:+.1f} %" for x in fs)
                       + (f"; {rest} more fold{'s' * (rest > 1)} not fitted: one failing fold decides" if rest > 0
                          else "") + ")")
    z = [f.null_sigma for f in fits if math.isfinite(f.null_sigma)]
    if z and min(z) < opts.n_sigma:
        reasons.append(f"its parameter is {min(z):.1f} standard deviations from no change in a fold (< {opts.n_sigma:g})")
    if held["all_channels_excess_after"] > held["all_channels_excess_before"] * 1.001:
        reasons.append("the held-out misfit over all channels grows")
    if not (held["mean_nrmse_before"] >= (1.0 + opts.min_excess) * held["mean_noise_floor"]):
        reasons.append(f"the twin's misfit on its channels is at noise level (mean nrmse "
                       f"{held['mean_nrmse_before']:.3f}, noise floor {held['mean_noise_floor']:.3f})")
    return reasons


def diagnose(doc: dict, trials: list, *, base_dir=None, options: DiagnoseOptions | None = None,
             progress=None) -> Diagnosis:
    """Locate, explain, model and fit (module docstring).

    Parameters
    ----------
    doc : dict
        The twin's vessel-file YAML document.
    trials : list of TrialData
        The recordings (any mix of decays and wave trials; any subset of channels).
    base_dir : pathlib.Path, optional
        Directory relative paths in the vessel file refer to.
    options : DiagnoseOptions
    progress : callable(str), optional
        Called with a line per step.

    Returns
    -------
    Diagnosis

    Raises
    ------
    DiagnoseError
        No trial could be replayed.
    """
    opts = options or DiagnoseOptions()
    say = progress or (lambda s: None)
    t0 = time.perf_counter()
    notes, weak = [], []
    if not trials:
        raise DiagnoseError("no recordings given: pass one or more recording directories")
    ws = Workspace(doc, trials, base_dir=base_dir, options=opts)
    base = ws.base
    # 1. locate
    lr = locate(base.model, base.ds, trials, n_sigma=opts.n_sigma, skip_s=opts.skip_s, jobs=opts.jobs)
    usable = [tr for tr in trials if tr.name in lr.runs]
    for tr in usable:
        ws._runs[(base.text, tr.name)] = lr.runs[tr.name]
        dyn = {k: x for k, x in base.doc.items() if k not in ("points", "sensors")}
        ws._dyn[(yaml.safe_dump(dyn, sort_keys=True), tr.name)] = lr.runs[tr.name]
    notes += lr.notes
    if not usable:
        raise DiagnoseError("no trial could be replayed by the twin: " + "; ".join(lr.notes[:5]))
    ws.trials = {t.name: t for t in usable}
    ws.chan = {k: v for k, v in ws.chan.items() if k in ws.trials}
    names = [t.name for t in usable]
    # the search (fits and cross-validation) runs on at most search_max_s of each wave trial; the
    # before/after figures on the whole records
    search = {}
    for tr in usable:
        t = np.asarray(tr.t_s, float)
        skip = opts.skip_s if opts.skip_s is not None else min(0.2 * (t[-1] - t[0]), 120.0)
        if tr.kind != "decay" and t[-1] - t[0] > skip + opts.search_max_s * 1.05:
            short = slice_trial(tr, t[0], t[0] + skip + opts.search_max_s, f"{tr.name}[search]")
            ws.trials[short.name] = short
            ws.chan[short.name] = ws._channels(short)
            search[tr.name] = short
    t_locate = time.perf_counter() - t0
    say(f"located: {len(lr.mismatches)} comparisons, {sum(m.significant for m in lr.mismatches)} significant "
        f"({t_locate:.1f} s)")
    search_names = [search[n].name if n in search else n for n in names]
    folds = _folds([search.get(tr.name, tr) for tr in usable])
    if search:
        notes.append(f"searched on the first {opts.search_max_s:g} s of {', '.join(search)} (after the first "
                     "skip_s); the before/after figures use the whole records")
    if not folds:  # one trial (or one kind with one trial): its two halves
        halves = [h for tr in usable for h in split_trial(tr)]
        ws.trials.update({h.name: h for h in halves})
        for h in halves:
            ws.chan[h.name] = ws._channels(h)
        folds = [([halves[0].name], [halves[1].name]), ([halves[1].name], [halves[0].name])]
        weak.append("one trial only: cross-validated on its two halves; the conclusions rest on one record")
    if not any(t.kind == "decay" for t in usable):
        weak.append("no decay test: natural period and damping come from the wave trials only; gm_error and "
                    "roll_inertia_error, and damping against amplitude, are weakly separated")
    if not any(t.kind != "decay" for t in usable):
        weak.append("no wave trial: forced response (gain against frequency and sea state, Rayleigh tails) was "
                    "not compared; gm_error and roll_inertia_error cannot be separated from decays")
    if sum(t.kind != "decay" for t in usable) < 2:
        weak.append("fewer than two wave trials: the trend of the response with the sea state is unknown")
    if not any(t.pose6 is not None for t in usable):
        weak.append("no pose recorded: decays are analysed through the IMUs only; decay periods were not compared")
    # 2.-3. explain, model, fit (greedy rounds)
    candidates, selected = [], []
    current = base
    excluded = set()
    round1 = {}
    for rnd in range(1, opts.max_effects + 1):
        hyps = _hypotheses(ws, current, opts.effects)
        round_c, todo = [], []
        for h in hyps:
            label = getattr(h, "label", h.effect)
            if label in excluded:
                continue
            why = h.applicable()
            if why:
                if rnd == 1:
                    round_c.append(Candidate(h.effect, 0.0, [f"not applicable: {why}"], {}, {}, label=label,
                                             reasons=[why], round=rnd))
                continue
            if rnd > 1 and round1.get(label, 0.0) < opts.min_round1_score:
                continue  # explained nothing before the first effect was added: not tried again
            todo.append((h, label))

        def one(item, rnd=rnd, current=current):
            h, label = item
            ts = time.perf_counter()
            # a failing fold decides (sensor hypotheses excepted: _exclusive compares their full scores)
            floor = _fold_floor(h, opts)
            stop = floor if opts.stop_at_failing_fold and LIBRARY[h.effect].kind != "sensor" else None
            fits, held, fnotes = _evaluate(ws, h, folds, current, stop_below=stop)
            fnotes = [f"{label}: {n}" for n in fnotes]
            if not fits:
                return None, fnotes, None
            reasons = _reasons(held, fits, opts, floor)
            fit = fits[0]
            if not reasons:  # kept: final parameters from all trials
                try:
                    fit = h.fit(search_names) or fit
                except (VtwinError, EffectError) as e:
                    reasons.append(f"fit on all trials failed: {e}")
                fit.uncertainty = _with_fold_scatter(fit.uncertainty, [f.params for f in fits])
                if len(fits) == 2:
                    for k in fit.sd_parts:
                        va, vb = fits[0].params.get(k), fits[1].params.get(k)
                        if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
                            fit.sd_parts[k]["folds"] = 0.5 * abs(float(va) - float(vb))
            else:
                fit.notes = fit.notes + [f"parameters from the fit on {', '.join(folds[0][0])} only (not kept)"]
            c = Candidate(h.effect, float(held["score"]), _signature_evidence(h.effect, lr, fit, label),
                          fit.params, fit.uncertainty, label=label, held_out=held, doc=fit.doc, round=rnd,
                          eligible=not reasons, reasons=reasons, sd_sources=fit.sd_parts)
            return c, fnotes, (f"round {rnd}: {label}: score {c.score:+.3f}{'' if c.eligible else ' (not kept)'} "
                               f"({time.perf_counter() - ts:.1f} s)")

        for c, fnotes, line in _map_hypotheses(one, todo, ws, opts.jobs):
            notes += fnotes
            if c is None:
                continue
            if rnd == 1:
                round1[c.label] = c.score
            round_c.append(c)
            say(line)
        _exclusive(round_c)
        round_c.sort(key=lambda c: (c.eligible, c.score), reverse=True)
        candidates += round_c
        best = next((c for c in round_c if c.eligible), None)
        if best is None:
            break
        selected.append(best)
        excluded.add(best.label)
        current = ws.variant(best.doc)
        if rnd == opts.max_effects:
            break
    candidates.sort(key=lambda c: (c.round, -int(c.eligible), -c.score))
    # ties in the first round
    first = [c for c in candidates if c.round == 1 and c.eligible]
    ties = [c for c in first[1:] if first and first[0].score - c.score < opts.tie_margin]
    # 4. before/after
    eb, ea = ws.errors(base, names), ws.errors(current, names)
    fit_before, fit_after = _per_channel(eb), _per_channel(ea)
    detail = {"excess_before": excess(ws.errors(base, names, bands=True))[0],
              "excess_after": excess(ws.errors(current, names, bands=True))[0], "channels": len(fit_before),
              "per_trial_before": {f"{n}/{c}": e for (n, c), (e, _) in eb.items()},
              "per_trial_after": {f"{n}/{c}": e for (n, c), (e, _) in ea.items()},
              "held_out": {c.label: {"before": c.held_out.get("excess_before"), "after": c.held_out.get("excess_after"),
                                     "score": c.score} for c in selected}}
    runs_after = {n: ws.run(current, n) for n in names}
    runs_before = {n: ws.run(base, n) for n in names}
    residual = residual_misfit(ea, opts)
    detail["residual"] = residual
    expl = _explanation(selected, ties, candidates, weak, residual)
    timings = {"locate": t_locate, "total": time.perf_counter() - t0, "replays": ws.replays}
    notes += ws.notes
    return Diagnosis(lr.mismatches, candidates, selected, expl, fit_before, fit_after, detail, current.doc, lr,
                     runs_before, runs_after, notes, weak, timings, database=base.ds, folds=folds)


def _map_hypotheses(fn, items: list, ws, jobs: int) -> list:
    """``[fn(item) for item in items]``, in order, in ``jobs`` forked workers (:func:`vtwin.base.parallel.fork_map`)
    that inherit the workspace with its replays so far; each hypothesis is fitted and scored on its own,
    so the results are those of the serial loop.  The workers' replay counts and workspace notes are
    added to the parent's.  The hypotheses that replay the dynamics go first (the sensor ones only
    re-read the motions), so that the workers end together."""
    def one(item):
        r0, n0 = ws.replays, len(ws.notes)
        out = fn(item)
        return out, ws.replays - r0, ws.notes[n0:]
    heavy = [i for i, (h, _) in enumerate(items) if LIBRARY[h.effect].kind != "sensor"]
    res = fork_map(one, items, jobs, first=heavy)
    if resolve_jobs(jobs, len(items)) <= 1:
        return [r for r, _, _ in res]  # already counted in this process
    out = []
    for r, replays, ws_notes in res:
        ws.replays += replays
        ws.notes += [x for x in ws_notes if x not in ws.notes]
        out.append(r)
    return out


def _exclusive(cands: list) -> None:
    """A sensor effect must single out its sensor: one IMU off (or late) while the others agree.  When the
    same correction at another sensor removes at least half as much misfit, the cause is common to the
    sensors (the physics), and no sensor candidate of that kind is kept."""
    for kind in (e for e, spec in LIBRARY.items() if spec.kind == "sensor"):
        group = sorted((c for c in cands if c.effect == kind and c.held_out), key=lambda c: -c.score)
        if len(group) < 2:
            continue
        top, second = group[0], group[1]
        if second.score >= 0.5 * top.score and top.score > 0:
            for c in group:
                if c.eligible or c.score >= 0.5 * top.score:
                    c.reasons.append(f"not specific to one sensor: the same correction at {second.label if c is top else top.label} "
                                     f"removes {100 * (second.score if c is top else top.score):.0f} % (the cause is "
                                     "common to the sensors)")
                    c.eligible = False


# a kept parameter whose sd exceeds this fraction of its value is reported as not resolved, with the source
# that dominates its sd: the acceptance asks every fitted parameter within 10 % of the truth or a
# stated reason why it cannot be
RESOLVE_FRACTION = 0.10
_SOURCE_TEXT = {
    "noise": "the records' noise and the twin's remaining misfit (Gauss-Newton, AR(1)-corrected): longer or "
             "more trials narrow it",
    "trials": "the trials disagree (leave-one-trial-out spread): the twin's other errors differ between trials",
    "folds": "the two halves of the campaign give {a} and {b}",
    "decay periods": "the scatter of the decays' period ratios: more decays narrow it",
    "added mass": "the twin's own roll added-mass uncertainty (DiagnoseOptions.added_mass_uncertainty of A44), "
                  "from which a change this small cannot be told: a measured GM (inclining test) or roll "
                  "inertia resolves it",
    "hull lines": "the accuracy of a restoring change above a heel from approximate hull lines "
                  "(KNUCKLE_STIFFENING_SD of C44)",
}


# the rotations whose accelerations show a lever arm along each axis (alpha x dr): x in pitch and yaw,
# y in roll and yaw, z in roll and pitch
_LEVER_ROTATIONS = {"x": "pitch or yaw", "y": "roll or yaw", "z": "roll or pitch"}


def _vector_resolution(k: str, v: list, u: list) -> dict:
    """Resolution of a fitted position offset: the length of its sd (fitted axes) against the offset's."""
    fitted = [(ax, float(x)) for ax, x in zip("xyz", u) if x is not None and math.isfinite(float(x))]
    length = math.hypot(*[float(x) for x in v])
    sd = math.hypot(*[x for _, x in fitted]) if fitted else math.inf
    rel = sd / length if length > 0 else math.inf
    left = [ax for ax, x in zip("xyz", u) if x is None or not math.isfinite(float(x))]
    entry = {"relative_sd": rel, "resolved": rel <= RESOLVE_FRACTION and not left,
             "dominant_source": "axes" if fitted else None}
    if not entry["resolved"]:
        bits = []
        if fitted and rel > RESOLVE_FRACTION:
            ax, worst = max(fitted, key=lambda a: a[1])
            bits.append(f"{k} is resolved to +-{sd:.2g} m (1 sd, {100 * rel:.0f} % of its {length:.2g} m) only, "
                        f"mostly along {ax} (+-{worst:.2g} m): trials with more {_LEVER_ROTATIONS[ax]} motion "
                        "resolve it")
        if left:
            bits.append(f"{', '.join(left)} not resolved by these trials (left as the vessel file has it): "
                        + "; ".join(f"{ax} needs {_LEVER_ROTATIONS[ax]} motion" for ax in left))
        entry["why"] = "; ".join(bits)
    return entry


def _resolution(c: Candidate) -> dict:
    """Per parameter with recorded sd sources: its relative sd, whether it is resolved to
    RESOLVE_FRACTION, the dominant source and, when not resolved, why (a sentence)."""
    out = {}
    folds = (c.held_out or {}).get("fold_parameters") or []
    for k, parts in c.sd_sources.items():
        v, u = c.parameters.get(k), c.uncertainty.get(k)
        if isinstance(v, list) and isinstance(u, list):  # a position: its sd against the offset's length
            out[k] = _vector_resolution(k, v, u)
            continue
        if not (isinstance(v, (int, float)) and isinstance(u, (int, float)) and math.isfinite(u) and v != 0):
            continue
        rel = abs(u) / abs(v)
        srcs = {s: x for s, x in parts.items() if s in _SOURCE_TEXT and math.isfinite(x)}
        if "folds" in srcs and u > 0 and srcs["folds"] >= u * (1 - 1e-9):
            dom = "folds"  # the fold scatter set the sd (_with_fold_scatter)
        else:
            dom = max(srcs, key=srcs.get) if srcs else None
        entry = {"relative_sd": rel, "resolved": rel <= RESOLVE_FRACTION, "dominant_source": dom}
        if not entry["resolved"]:
            why = _SOURCE_TEXT.get(dom, "")
            if dom == "folds" and len(folds) == 2:
                why = why.format(a=f"{folds[0].get(k, math.nan):.4g}", b=f"{folds[1].get(k, math.nan):.4g}")
            text = (f"{k} is resolved to +-{100 * rel:.0f} % (1 sd) only, not {100 * RESOLVE_FRACTION:.0f} %"
                    + (f": {why}" if why else ""))
            for name, r in parts.items():
                if name.startswith("correlation with ") and math.isfinite(r) and abs(r) >= 0.8:
                    other = name[len("correlation with "):]
                    text += (f"; it trades off against {other} (correlation {r:+.2f}): "
                             + (trade_off(k, other) or "trials that excite them differently separate them"))
            entry["why"] = text
        out[k] = entry
    return out


def _fmt_params(c: Candidate) -> str:
    out = []
    for k, v in c.parameters.items():
        u = c.uncertainty.get(k)
        if isinstance(v, (int, float)) and isinstance(u, (int, float)) and math.isfinite(u):
            out.append(f"{k} = {v:.4g} +- {u:.2g}")
        elif isinstance(v, list) and isinstance(u, list):
            out.append(f"{k} = [{', '.join(f'{a:.3f}' for a in v)}] +- [{', '.join(f'{b:.2g}' for b in u)}]")
        else:
            out.append(f"{k} = {v if not isinstance(v, float) else f'{v:.4g}'}")
    return "; ".join(out)


EXPLAINED_SLACK = 0.02  # nrmse allowed above (1 + min_excess) x the noise floor: 2 % of the channel's std


def residual_misfit(errs: dict, opts) -> dict:
    """Whether the twin's remaining misfit is at the recordings' noise floor, by a stated test.

    A (trial, channel) is *explained* when its nrmse is at most ``(1 + opts.min_excess) * floor +``
    :data:`EXPLAINED_SLACK` (the 10 % of the selection rule, plus 2 % of the channel's standard deviation
    for the noise floor's own estimation error); the twin explains the recordings only when every
    informative (trial, channel) is.  Returns ``explained``, the counts, and the unexplained entries worst
    first (``trial``, ``channel``, ``nrmse``, ``noise_floor``, ``ratio``)."""
    bad = []
    for (trial, ch), (e, fl) in errs.items():
        if e > (1.0 + opts.min_excess) * fl + EXPLAINED_SLACK:
            bad.append({"trial": trial, "channel": ch, "nrmse": float(e), "noise_floor": float(fl),
                        "ratio": float(e / fl) if fl > 0 else math.inf})
    bad.sort(key=lambda b: -b["nrmse"])
    nr = [e for e, _ in errs.values()]
    fl = [f for _, f in errs.values()]
    return {"explained": not bad and bool(errs), "test": f"nrmse <= {1 + opts.min_excess:g} x noise floor + "
            f"{EXPLAINED_SLACK:g} on every informative trial and channel", "entries": len(errs),
            "unexplained_entries": len(bad), "mean_nrmse": float(np.mean(nr)) if nr else None,
            "mean_noise_floor": float(np.mean(fl)) if fl else None, "unexplained": bad}


_NEEDS = (  # a reason a candidate was not kept -> what data would have helped
    ("standard deviations from no change", "its parameter is not resolved from no change (within the data's and, "
                                           "for KG, kxx and restoring, the twin's own added-mass uncertainty): "
                                           "longer trials, a decay at another heel or a converged BEM mesh would "
                                           "tighten it"),
    ("of the held-out misfit of its channels", "it explains too little of what remains: the cause is likely outside "
                                               "the library"),
    ("held-out misfit over all channels grows", "it improves its own channels at the expense of others: a "
                                                 "different cause"),
    ("not specific to one sensor", "the cause is common to the sensors"),
)


def _unexplained_text(residual: dict, limit: int = 4) -> str:
    bad = residual["unexplained"]
    worst = ", ".join(f"{b['channel']} in {b['trial']} (nrmse {b['nrmse']:.3g} against a noise floor of "
                      f"{b['noise_floor']:.2g})" for b in bad[:limit])
    chans = sorted({b["channel"].split("@")[0] for b in bad})
    trials = sorted({b["trial"] for b in bad})
    return (f"{residual['unexplained_entries']} of {residual['entries']} trial channels remain above their noise "
            f"floor ({residual['test']}), on {len(chans)} channel(s) of {len(trials)} trial(s): worst {worst}; "
            f"mean nrmse {residual['mean_nrmse']:.3g} against a mean noise floor of {residual['mean_noise_floor']:.2g}")


def _explanation(selected, ties, candidates, weak, residual=None) -> str:
    if not selected:
        best = next((c for c in candidates if c.round == 1 and c.parameters), None)
        if residual is None or residual["explained"]:
            s = ("Nothing is missing: the twin explains the recordings within their noise"
                 + (f" ({residual['test']})" if residual else "") + ". No effect of the library "
                 "removed enough of the held-out misfit to earn its keep")
        else:
            s = ("No effect of the library removed enough of the held-out misfit to be kept, but the twin does not "
                 "reproduce the recordings to their noise: " + _unexplained_text(residual))
        if best is not None:
            s += f" (best: {best.label}, {100 * best.score:.1f} %: {'; '.join(best.reasons)}"
            needs = [n for key, n in _NEEDS if any(key in r for r in best.reasons)]
            if needs and residual is not None and not residual["explained"]:
                s += "; " + "; ".join(needs)
            s += ")"
        s += "."
    else:
        parts = []
        for c in selected:
            e = LIBRARY[c.effect]
            parts.append(f"The twin left out {e.left_out} [{c.label}]. Fitted: {_fmt_params(c)}. On trials it was "
                         f"not fitted to it removes {100 * c.score:.0f} % of the twin's excess misfit on the channels "
                         f"it affects. Evidence: {'; '.join(c.evidence)}.")
            unresolved = [r["why"] for r in c.resolution().values() if not r["resolved"]]
            if unresolved:
                parts.append("Not resolved: " + "; ".join(unresolved) + ".")
        s = " ".join(parts)
        for t in ties:
            s += (f" {t.label} explains the held-out data nearly as well ({100 * t.score:.0f} % against "
                  f"{100 * selected[0].score:.0f} %): the data do not separate it from {selected[0].label}; "
                  f"{separating_test(selected[0].effect, t.effect)}.")
    if selected and residual is not None and not residual["explained"]:
        s += " Still unexplained after the correction: " + _unexplained_text(residual) + "."
    if weak:
        s += " Weak for lack of data: " + "; ".join(weak) + "."
    return s
