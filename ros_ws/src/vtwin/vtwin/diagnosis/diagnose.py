"""Find the physics the twin left out (issue 5): locate, explain, model and fit, show.

The reasoning a naval architect follows, made explicit and repeatable:

1. **Locate** (:func:`vtwin.diagnosis.locate.locate`): replay the twin on every trial (decays from their
   release state, wave trials driven by their own measured waves) and build the mismatch map.
2. **Explain**: every effect of the library (:mod:`vtwin.diagnosis.effects`) that applies to the vessel is
   tried as a hypothesis.  Its parameters are estimated from the trials (:class:`_Fitter`
   strategies below), and the hypothesis is scored by how much of the twin's misfit it removes on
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
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np
import yaml

from vtwin import DOF_NAMES
from vtwin.base.jsonsafe import json_safe
from vtwin.diagnosis.effects import EFFECT_IDS, LIBRARY, EffectError, apply_effect
from vtwin.base.errors import VtwinError
from vtwin.diagnosis.locate import (
    LocateResult, TrialData, probe_wave_band, trial_wave_probe, locate, recorded_channels, replay_twin
)
from vtwin.hydro.model import build_model, derived_database
from vtwin.base.parallel import fork_map, resolve_jobs
from vtwin.dynamics.timedomain import TimeDomainTwin
from vtwin.hydro.vessel import parse_vessel

__all__ = ["SCHEMA", "DiagnoseError", "DiagnoseOptions", "Candidate", "Diagnosis", "Workspace", "diagnose",
           "split_trial", "channel_group"]

SCHEMA = "diagnosis/1"
ROLL = DOF_NAMES.index("roll")


class DiagnoseError(VtwinError):
    """The diagnosis cannot run on the input given (no usable trial, a twin that does not load)."""


@dataclass(frozen=True)
class DiagnoseOptions:
    """Thresholds of the selection rule (module docstring) and run settings."""

    min_score: float = 0.2
    min_excess: float = 0.1  # the twin's mean nrmse on the channels must exceed the noise floor by 10 %
    n_sigma: float = 2.0
    tie_margin: float = 0.05
    informative_floor: float = 0.2
    max_effects: int = 2
    skip_s: float | None = None
    effects: tuple = tuple(e for e in EFFECT_IDS if e != "none")
    max_residual_samples: int = 4000  # per channel, for the parameter covariance (subsampled)
    min_round1_score: float = 0.02  # later rounds retry only hypotheses that explained this much in round 1
    min_band_share: float = 0.02  # a wave-trial band counts when it holds this share of the channel's power
    search_max_s: float = 1200.0  # wave trials longer than this (after skip_s) are searched on their start only
    # the twin's own roll added-mass uncertainty (BEM discretisation, code to code), a fraction of A44: a
    # KG, radius-of-gyration or restoring change smaller than what it moves is not told from it.  Measured:
    # the twin against truthgen's capytaine-direct solve of box100 at 0.55 rad/s, 3.2 %; truthgen's own
    # panel convergence 2.5 -> 1.25 m, 5 %.
    added_mass_uncertainty: float = 0.03
    # replays kept in memory: the least recently used variants' runs are dropped above this (they are
    # replayed again if asked for).  Unbounded, a 7-trial campaign of 30-min trials at 20 Hz grew by
    # ~350 MB per KG variant (runs with their point kinematics) and two diagnoses in parallel were killed
    # for memory at 12 GB each on a 24 GB machine
    max_replay_cache_bytes: float = 2.5e9
    # trials of locate and hypotheses of a round evaluated side by side in this many forked processes (0:
    # one per core; 1: in this process).  Each worker keeps its own replay cache of at most
    # max_replay_cache_bytes.  Default 1: on this project's 2-vCPU machine two workers gave no gain for
    # twice the memory (compare ``benchmarks/diagnose.py --jobs 1`` and ``--jobs 2``)
    jobs: int = 1
    # a hypothesis whose first held-out fold scores below min_score / 2 is not fitted on the others: the
    # selection rule needs every fold at that level, so they cannot change the verdict (its score is then
    # that fold's).  It halves the cost of the hypotheses that fail (``benchmarks/diagnose.py``)
    stop_at_failing_fold: bool = True


def channel_group(channel: str) -> str:
    """The sensor a channel comes from: "pose" for a DOF, the point name for an IMU channel."""
    return channel.rpartition("/")[0] if "/" in channel else "pose"


def slice_trial(trial: TrialData, lo: float, hi: float, name: str, *, keep_initial: bool = True) -> TrialData:
    """The part of a trial with lo <= t <= hi (s, the recording's clock), as a trial named ``name``."""
    def cut(tt):
        tt = np.asarray(tt, float)
        return (tt >= lo) & (tt <= hi)
    m = cut(trial.t_s)
    imu = {p: (np.asarray(tt)[cut(tt)], np.asarray(f)[cut(tt)], np.asarray(w)[cut(tt)])
           for p, (tt, f, w) in trial.imu.items()}
    probes = {p: (np.asarray(tt)[cut(tt)], xy, np.asarray(e)[cut(tt)]) for p, (tt, xy, e) in trial.probes.items()}
    return replace(trial, t_s=np.asarray(trial.t_s)[m], pose6=None if trial.pose6 is None else trial.pose6[m],
                   imu=imu, probes=probes, name=name, initial_roll_rad=trial.initial_roll_rad if keep_initial else None)


def split_trial(trial: TrialData) -> list[TrialData]:
    """The two halves of a trial (for cross-validation when there is only one trial)."""
    t = np.asarray(trial.t_s, float)
    mid = t[0] + 0.5 * (t[-1] - t[0])
    return [slice_trial(trial, t[0], mid, f"{trial.name}[first half]"),
            slice_trial(trial, mid, t[-1], f"{trial.name}[second half]", keep_initial=False)]


# ----------------------------------------------------------------------------- twin variants
def _with_resolved_hydro(doc: dict, base_dir) -> dict:
    """The document with the BEM grid and panel size the twin was built with written out.

    A file that leaves them to the defaults (``vtwin.hydro.bem_settings``) would otherwise get them again for
    every variant, and a variant whose natural frequencies move (GM, inertia) could get a wider grid: a
    different database for what is the same hull.  Written out, every variant shares the twin's database
    (moved to its CoG by ``vtwin.hydro.model.derived_database``).
    """
    h = dict(doc.get("hydrodynamics") or {})
    if "omega_rad_s" in h and "panel_size_m" in h:
        return doc
    model = build_model(parse_vessel(doc, source="twin", base=base_dir))
    hs = model.vessel.hydro
    h.setdefault("omega_rad_s", [float(w) for w in hs.omega])
    h.setdefault("panel_size_m", float(hs.panel_size))
    return {**doc, "hydrodynamics": h}


@dataclass
class _Variant:
    doc: dict
    text: str
    model: object
    ds: object
    td: TimeDomainTwin


class Workspace:
    """The twin, its variants and their replays, cached (a variant is a vessel-file document).

    Parameters
    ----------
    doc : dict
        The twin's vessel-file YAML document.
    trials : list of TrialData
    base_dir : pathlib.Path, optional
        Directory that relative paths of the vessel file (mesh, database) refer to.
    options : DiagnoseOptions
    """

    def __init__(self, doc: dict, trials: list, *, base_dir=None, options: DiagnoseOptions | None = None):
        self.opts = options or DiagnoseOptions()
        self.base_dir = base_dir
        self.trials = {t.name: t for t in trials}
        self._variants: dict = {}
        self._runs: dict = {}
        self._errs: dict = {}
        self._lags: dict = {}
        self._stream_lags: dict = {}
        self._dyn: dict = {}
        self._used: OrderedDict = OrderedDict()  # variant texts, least recently used first
        self.notes: list = []
        self.replays = 0
        self.base = self.variant(_with_resolved_hydro(doc, base_dir))
        self.chan = {tr.name: self._channels(tr) for tr in trials}

    # -- variants and runs
    def variant(self, doc: dict) -> _Variant:
        text = yaml.safe_dump(doc, sort_keys=False)
        v = self._variants.get(text)
        if v is None:
            vessel = parse_vessel(doc, source="twin variant", base=self.base_dir, text=text)
            model = build_model(vessel)
            if not self._variants:
                from vtwin.hydro.model import load_database
                ds = load_database(model)  # built, checked and cached on first use
            else:
                ds = derived_database(model, self.base.model, self.base.ds)
            td = TimeDomainTwin(model, ds)  # the radiation fit is cached per database (vtwin.dynamics.timedomain)
            v = self._variants[text] = _Variant(doc, text, model, ds, td)
        return v

    @staticmethod
    def _run_bytes(r) -> int:
        n = 0
        for x in vars(r).values():
            if isinstance(x, np.ndarray):
                n += x.nbytes
            elif isinstance(x, dict):
                for y in x.values():
                    if isinstance(y, np.ndarray):
                        n += y.nbytes
                    elif isinstance(y, dict):
                        n += sum(z.nbytes for z in y.values() if isinstance(z, np.ndarray))
        return n

    def _evict(self, keep_text: str) -> None:
        """Drop the runs of the least recently used variants (never the base's, nor ``keep_text``'s) while
        the cached runs exceed ``max_replay_cache_bytes``."""
        runs = {id(r): r for r in list(self._runs.values()) + list(self._dyn.values())}
        total = sum(self._run_bytes(r) for r in runs.values())
        for text in list(self._used):
            if total <= self.opts.max_replay_cache_bytes:
                break
            if text in (self.base.text, keep_text):
                continue
            gone = [k for k in self._runs if k[0] == text]
            dropped = {id(self._runs[k]) for k in gone}
            for k in gone:
                del self._runs[k]
            for k in [k for k, r in self._dyn.items() if id(r) in dropped]:
                del self._dyn[k]
            still = {id(r) for r in list(self._runs.values()) + list(self._dyn.values())}
            total -= sum(self._run_bytes(runs[i]) for i in dropped if i not in still)
            del self._used[text]

    def run(self, v: _Variant, name: str):
        key = (v.text, name)
        self._used[v.text] = None
        self._used.move_to_end(v.text)
        r = self._runs.get(key)
        if r is None:
            self._evict(v.text)
        if r is None:  # a variant that changes only the sensors (positions, clocks) shares the motions
            dyn = {k: x for k, x in v.doc.items() if k not in ("points", "sensors")}
            dkey = (yaml.safe_dump(dyn, sort_keys=True), name)
            shared = self._dyn.get(dkey)
            if shared is not None:
                r = self._runs[key] = shared.with_model(v.model)
                return r
            # the recordings' pose is the motion of the point the twin's original file calls the CoG
            r = self._runs[key] = replay_twin(v.model, v.ds, self.trials[name], twin=v.td,
                                              pose_point_m=self.base.model.vessel.loading.cog)
            self._dyn[dkey] = r
            self.replays += 1
        return r

    # -- channels and errors
    def _channels(self, tr: TrialData) -> dict:
        out = {}
        band = None
        if tr.kind != "decay" and tr.probes:
            try:
                _, (tp, _, eta) = trial_wave_probe(tr)
                band = probe_wave_band(np.asarray(tp, float), np.asarray(eta, float), float(self.base.ds.omega.min()),
                                  float(self.base.ds.omega.max()), 1e-3)
            except VtwinError:
                band = None
        for c, (t, y) in recorded_channels(tr).items():
            t, y = np.asarray(t, float), np.asarray(y, float)
            if y.size < 16 or not np.isfinite(y).all():
                continue
            m = np.ones(t.size, bool)
            if tr.kind != "decay":
                s = self.opts.skip_s if self.opts.skip_s is not None else min(0.2 * (t[-1] - t[0]), 120.0)
                m = t >= t[0] + s
            yr = y[m] - y[m].mean()
            sd = float(np.std(yr))
            if sd == 0.0:
                continue
            floor = float(np.std(np.diff(yr, 2)) / math.sqrt(6.0)) / sd
            ch = {"t": t[m], "y": yr, "sd": sd, "floor": floor, "informative": floor < self.opts.informative_floor,
                  "bands": []}
            if band is not None and yr.size >= 256:
                self._band_setup(ch, band)
            out[c] = ch
        return out

    def _band_setup(self, ch, wave_band):
        """Wave trials: misfits in the frequency domain, inside the band of the measured waves (outside
        it neither the recording nor the twin is wave-driven: what is there are start transients, slow
        drift the twin leaves out and noise), in total and per band below, around and above the twin's
        roll resonance, each normalised by the recording's own power there (so that the quasi-static
        and the inertia-governed parts of the response weigh as much as the resonance)."""
        from vtwin.dynamics.response import natural_frequency

        if not hasattr(self, "_wn"):
            self._wn = natural_frequency(self.base.model, self.base.ds, ROLL)
        w_lo, w_hi = wave_band
        wn = self._wn if math.isfinite(self._wn) else 0.5
        dt = float(np.median(np.diff(ch["t"])))
        n = ch["y"].size
        w = 2 * math.pi * np.fft.rfftfreq(n, dt)
        Y = np.fft.rfft(ch["y"])
        noise_var = (ch["floor"] * ch["sd"]) ** 2

        def band(lo, hi):
            sel = (w >= max(lo, w_lo)) & (w <= min(hi, w_hi))
            p = float(np.sum(np.abs(Y[sel]) ** 2))
            if sel.sum() < 4 or p <= 0:
                return None
            # white noise of variance s^2 puts E|Y_k|^2 = n s^2 into every rfft bin
            return sel, p, math.sqrt(noise_var * n * sel.sum() / p)
        full = band(0.0, math.inf)
        if full is None:
            ch["informative"] = False
            return
        ch["full"] = full
        ch["floor"] = full[2]
        ch["informative"] = full[2] < self.opts.informative_floor
        for name, lo, hi in (("below_roll_resonance", 0.0, 0.75 * wn), ("roll_resonance", 0.75 * wn, 1.33 * wn),
                             ("above_roll_resonance", 1.33 * wn, math.inf)):
            b = band(lo, hi)
            # a band counts when it carries signal and a share of the channel's power worth modelling: in a
            # nearly empty band the normalised error is the leakage of the record's ends, not the physics
            if b is not None and b[2] < self.opts.informative_floor and b[1] >= self.opts.min_band_share * full[1]:
                ch["bands"].append((name, *b))

    def errors(self, v: _Variant, names, *, bands: bool = False) -> dict:
        """(trial, channel) -> (nrmse, noise floor) over the informative channels of the trials; with
        ``bands``, wave trials give (trial, channel@band) entries per frequency band instead."""
        out = {}
        for n in names:
            key = (v.text, n)
            e = self._errs.get(key)
            if e is None:
                run = self.run(v, n)
                e = {}
                for c, ch in self.chan[n].items():
                    if not ch["informative"]:
                        continue
                    try:
                        yt = run.channel(c, ch["t"])
                    except VtwinError:
                        continue
                    r = ch["y"] - (yt - yt.mean())
                    if "full" not in ch:
                        e[c] = (float(np.sqrt(np.mean(r**2)) / ch["sd"]), ch["floor"])
                        continue
                    R = np.fft.rfft(r)
                    sel, p, fl = ch["full"]
                    e[c] = (float(np.sqrt(np.sum(np.abs(R[sel]) ** 2) / p)), fl)
                    if ch["bands"]:
                        for bname, sel, p, fl in ch["bands"]:
                            e[f"{c}@{bname}"] = (float(np.sqrt(np.sum(np.abs(R[sel]) ** 2) / p)), fl)
                self._errs[key] = e
            for c, val in e.items():
                is_band = "@" in c
                if bands:
                    if is_band or not self.chan[n][c]["bands"]:
                        out[(n, c)] = val
                elif not is_band:
                    out[(n, c)] = val
        return out

    def stream_lags(self, name: str) -> dict:
        """:func:`vtwin.signals.clocks.stream_lags` of a trial, computed once (the data do not change with the variant:
        every time-offset hypothesis, fold and round reads the same cross-correlations)."""
        out = self._stream_lags.get(name)
        if out is None:
            from vtwin.signals.clocks import stream_lags

            out = self._stream_lags[name] = stream_lags(self.trials[name])
        return out

    def lags(self, v: _Variant, name: str) -> dict:
        """channel -> (lag of the recording behind the twin s, its standard deviation s, trial) for the
        informative channels that correlate with the twin at least 0.7 (:func:`vtwin.signals.sysid.time_lag`)."""
        from vtwin.signals.sysid import time_lag

        key = (v.text, name)
        out = self._lags.get(key)
        if out is None:
            out = {}
            run = self.run(v, name)
            for c, ch in self.chan[name].items():
                if not ch["informative"]:
                    continue
                try:
                    yt = run.channel(c, ch["t"])
                    lg = time_lag(ch["t"], yt - yt.mean(), ch["y"],
                                  max_lag_s=min(2.0, 0.45 * (ch["t"][-1] - ch["t"][0])))
                except VtwinError:
                    continue
                if lg.correlation < 0.7:
                    continue
                unc = lg.phase_lag_std_s if math.isfinite(lg.phase_lag_std_s) else lg.resolution_s
                out[c] = (lg.lag_s, max(unc, 0.05 * lg.resolution_s), name)
            self._lags[key] = out
        return out

    def residuals(self, v: _Variant, names, channels=None) -> tuple[np.ndarray, float, np.ndarray]:
        """Normalised residual samples (subsampled to ``max_residual_samples`` per channel), N / N_eff (the
        mean over channels of the AR(1) factor (1 + r1) / (1 - r1), >= 1) and each sample's trial index
        (the position of its trial in ``names``)."""
        res, ratios, groups = [], [], []
        for i, n in enumerate(names):
            run = self.run(v, n)
            for c, ch in self.chan[n].items():
                if not ch["informative"] or (channels is not None and not channels(c)):
                    continue
                try:
                    yt = run.channel(c, ch["t"])
                except VtwinError:
                    continue
                r = (ch["y"] - (yt - yt.mean())) / ch["sd"]
                rs = r[::max(1, r.size // self.opts.max_residual_samples)]
                res.append(rs)
                groups.append(np.full(rs.size, i))
                d0 = rs - rs.mean()
                d = float(np.dot(d0, d0))
                r1 = min(max(float(np.dot(d0[:-1], d0[1:]) / d) if d > 0 else 0.0, 0.0), 0.999)
                ratios.append((1 + r1) / (1 - r1))
        if not res:
            return np.zeros(0), 1.0, np.zeros(0, int)
        return np.concatenate(res), float(np.mean(ratios)), np.concatenate(groups)


def _excess(errs: dict, channels=None) -> tuple[float, float, float, int]:
    """(sum of excess misfits, mean nrmse, mean floor, channel count) over the selected channels."""
    ex, es, fs, n = 0.0, 0.0, 0.0, 0
    for (_, c), (e, f) in errs.items():
        if channels is not None and not channels(c.partition("@")[0]):
            continue
        ex += max(min(e, 2.0) ** 2 - f * f, 0.0)  # capped: a diverging channel must not dominate
        es += e
        fs += f
        n += 1
    return ex, (es / n if n else math.nan), (fs / n if n else math.nan), n


# ----------------------------------------------------------------------------- fitting helpers
def _gn_std(ws: Workspace, make, theta, steps, names, channels=None, parts: dict | None = None) -> np.ndarray:
    """Standard deviations of parameters theta: the larger of the Gauss-Newton value (central
    differences of the residuals, inflated by the residuals' AR(1) factor) and the leave-one-trial-out
    jackknife (:func:`_trial_jackknife_std`), which holds the model error a trial shares across its
    samples and the disagreement between trials.  ``parts`` (a dict) receives both (``noise``,
    ``trials``, arrays) and the parameters' correlation matrix (``correlation``)."""
    theta = np.atleast_1d(np.asarray(theta, float))
    v0 = ws.variant(make(theta))
    r0, n_factor, groups = ws.residuals(v0, names, channels)
    if r0.size <= theta.size:
        return np.full(theta.size, math.nan)
    J = np.zeros((r0.size, theta.size))
    for k, h in enumerate(steps):
        tp, tm = theta.copy(), theta.copy()
        tp[k] += h
        tm[k] -= h
        rp, _, _ = ws.residuals(ws.variant(make(tp)), names, channels)
        rm, _, _ = ws.residuals(ws.variant(make(tm)), names, channels)
        if rp.size != r0.size or rm.size != r0.size:
            return np.full(theta.size, math.nan)
        J[:, k] = (rp - rm) / (2 * h)
    s2 = float(r0 @ r0) / (r0.size - theta.size)
    try:
        cov = s2 * np.linalg.inv(J.T @ J) * n_factor
    except np.linalg.LinAlgError:
        return np.full(theta.size, math.nan)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    jk = _trial_jackknife_std(J, r0, groups)
    if parts is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            parts.update(noise=sd, trials=jk, correlation=cov / np.outer(sd, sd))
    return np.where(np.isfinite(jk), np.fmax(sd, jk), sd)


def _trial_jackknife_std(J: np.ndarray, r: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Leave-one-trial-out jackknife sd of a least-squares fit, linearised: without trial i the
    Gauss-Newton step from theta is -H_i^-1 g_i (H_i, g_i the normal matrix and gradient of the other
    trials), and var = (G - 1) / G sum_i (step_i - mean)^2 over the G trials whose omission leaves the
    parameters determined.  NaN with fewer than two such trials (a single decay cannot be left out)."""
    steps = []
    ids = np.unique(groups)
    for i in ids:
        keep = groups != i
        Jk, rk = J[keep], r[keep]
        H = Jk.T @ Jk
        if Jk.shape[0] <= J.shape[1] or np.linalg.cond(H) > 1e12:
            continue
        steps.append(-np.linalg.solve(H, Jk.T @ rk))
    if len(steps) < 2:
        return np.full(J.shape[1], math.nan)
    st = np.array(steps)
    g = st.shape[0]
    return np.sqrt((g - 1) / g * ((st - st.mean(axis=0)) ** 2).sum(axis=0))


def _minimise_scalar(fun, lo, hi, *, x0=None, xatol, maxiter=16):
    """Bounded scalar minimisation (Brent), started around x0 when given."""
    from scipy.optimize import minimize_scalar

    if x0 is not None and lo < x0 < hi:
        span = 0.5 * (hi - lo)
        lo2, hi2 = max(lo, x0 - 0.5 * span), min(hi, x0 + 0.5 * span)
        r = minimize_scalar(fun, bounds=(lo2, hi2), method="bounded", options={"xatol": xatol, "maxiter": maxiter})
        if not (abs(r.x - lo2) < 2 * xatol and lo2 > lo) and not (abs(r.x - hi2) < 2 * xatol and hi2 < hi):
            return float(r.x)
    r = minimize_scalar(fun, bounds=(lo, hi), method="bounded", options={"xatol": xatol, "maxiter": maxiter})
    return float(r.x)


def _model_period_fraction(model, ds, opts) -> float:
    """dT/T of the roll natural period that the twin's added-mass uncertainty allows (0.5 sigma_A A44 /
    (I44 + A44) at the roll natural frequency)."""
    from vtwin.dynamics.response import natural_frequency

    wn = natural_frequency(model, ds, ROLL)
    if not np.isfinite(wn):
        return 0.0
    a44 = float(np.interp(wn, ds.omega.values, ds.added_mass.values[:, ROLL, ROLL]))
    return 0.5 * opts.added_mass_uncertainty * a44 / (model.mass_matrix[ROLL, ROLL] + a44)


def _roll_decays(ws: Workspace, names) -> list:
    return [n for n in names if ws.trials[n].kind == "decay" and str(ws.trials[n].meta.get("dof", "roll")) == "roll"
            and ws.trials[n].pose6 is not None]


def _decay_figures(ws: Workspace, v: _Variant, names) -> list:
    """Per roll decay: (amplitude rad, DecayComparison) of the recording against variant v."""
    from vtwin.signals.sysid import decay_comparison

    out = []
    for n in _roll_decays(ws, names):
        tr = ws.trials[n]
        run = ws.run(v, n)
        try:
            dc = decay_comparison(tr.t_s, tr.pose6[:, ROLL], run.pose6[:, ROLL], n_sigma=ws.opts.n_sigma)
        except VtwinError as e:
            ws.notes.append(f"{n}: no decay analysis: {e}")
            continue
        out.append((abs(float(tr.pose6[0, ROLL] - np.median(tr.pose6[:, ROLL]))), dc))
    return out


def _mean_ratio(figs) -> tuple[float, float]:
    """Inverse-variance mean period ratio over decays and its standard error (scatter-inflated)."""
    r = np.array([dc.period_ratio for _, dc in figs])
    s = np.array([max(dc.period_ratio_uncertainty, 1e-5) for _, dc in figs])
    w = 1 / s**2
    m = float(np.sum(w * r) / np.sum(w))
    se = math.sqrt(1 / np.sum(w))
    if r.size > 1:
        chi2 = float(np.sum(w * (r - m) ** 2)) / (r.size - 1)
        se *= math.sqrt(max(chi2, 1.0))
    return m, se


# ----------------------------------------------------------------------------- hypotheses
@dataclass
class _Fit:
    params: dict
    uncertainty: dict
    doc: dict
    null_sigma: float = math.nan  # |theta - null| / sigma of the main parameter (NaN: no parameter)
    notes: list = field(default_factory=list)
    # what each parameter's sd is made of: {parameter: {source: sd}} (the sources of _SOURCE_TEXT, and
    # "correlation with <other>"), so that a report can say why a parameter is not resolved
    sd_parts: dict = field(default_factory=dict)


def _gn_parts(parts: dict, k: int) -> dict:
    """{source: sd} of parameter k from :func:`_gn_std`'s ``parts``."""
    out = {}
    for src in ("noise", "trials"):
        v = parts.get(src)
        if v is not None and math.isfinite(float(v[k])):
            out[src] = float(v[k])
    return out


class _Hypothesis:
    """An effect with its fitting strategy.  ``channels(c)``: the channels it can change."""

    effect = "none"

    def __init__(self, ws: Workspace, base: _Variant):
        self.ws, self.base = ws, base

    def applicable(self) -> str | None:
        """None when the effect can apply to this vessel and data, else why not."""
        return None

    def channels(self, c):
        return True

    def fit(self, names) -> _Fit | None:
        raise NotImplementedError

    def _doc(self, params):
        return apply_effect(self.base.doc, self.effect, params)

    def _minimise_E(self, make, names, lo, hi, x0, xatol):
        ws = self.ws

        def E(x):
            return _excess(ws.errors(ws.variant(make(x)), names, bands=True), self.channels)[0]
        return _minimise_scalar(E, lo, hi, x0=x0, xatol=xatol)


class _Viscous(_Hypothesis):
    effect = "viscous_roll_damping"

    def fit(self, names):
        ws, m = self.ws, self.base.model
        from vtwin.dynamics.response import natural_frequency

        wn = natural_frequency(m, self.base.ds, ROLL)
        inertia = m.mass_matrix[ROLL, ROLL] + float(np.interp(wn, self.base.ds.omega.values,
                                                               self.base.ds.added_mass.values[:, ROLL, ROLL]))
        figs = _decay_figures(ws, self.base, names)
        b2_0 = None
        if figs:  # zeta(a) = p1 + p2 a with p2 = 4 B2 / (3 pi I) (vtwin.signals.decay): the recording's extra p2
            dp2 = [dc.amplitude_slope_recorded - dc.amplitude_slope_twin for _, dc in figs]
            b2_0 = max(0.75 * math.pi * inertia * float(np.median(dp2)), 0.0)
        scale = 0.75 * math.pi * inertia * 0.5  # B2 for a p2 of 0.5 /rad: 1 % more damping per 1.15 deg
        fit_names = _roll_decays(ws, names) or names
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
            sd_all = _gn_std(ws, make, [max(x, 0.05), d], [0.05, 2e-4], fit_names, self.channels, parts)
            sd, d_sd = float(sd_all[0]), float(sd_all[1])
        else:
            parts = {}
            sd = float(_gn_std(ws, make, [max(x, 0.05)], [0.05], fit_names, self.channels, parts)[0])
            d_sd = math.nan
        b2, b2_sd = x * scale, sd * scale
        b2_parts = {k: v * scale for k, v in _gn_parts(parts, 0).items()}
        corr = parts.get("correlation")
        if corr is not None and corr.shape == (2, 2) and math.isfinite(float(corr[0, 1])):
            b2_parts["correlation with roll_linear_fraction_change"] = float(corr[0, 1])
        notes = [] if b2_0 is None else [f"decay estimate before the fit: B2 = {b2_0:.3g} N m s^2/rad^2"]
        if len(fit_names) >= 2:
            notes.append(f"linear roll damping fitted beside it: fraction of critical {zeta0:.4f} -> {zeta0 + d:.4f}")
        return _Fit({"roll_quadratic_N_m_s2_rad2": b2, "roll_linear_fraction_change": d},
                    {"roll_quadratic_N_m_s2_rad2": b2_sd, "roll_linear_fraction_change": d_sd}, make([x, d]),
                    b2 / b2_sd if b2_sd > 0 else math.nan, notes,
                    sd_parts={"roll_quadratic_N_m_s2_rad2": b2_parts})


class _GM(_Hypothesis):
    effect = "gm_error"

    def _gm(self, v):
        m = v.model
        return float(m.stiffness[ROLL, ROLL] / (m.mass * m.vessel.environment.gravity))

    def fit(self, names):
        ws = self.ws
        gm0 = self._gm(self.base)

        def make(x):
            return self._doc({"kg_offset_m": float(np.atleast_1d(x)[0])})
        decays = _roll_decays(ws, names)
        notes = []
        if decays:  # T ~ 1/sqrt(GM): GM_true = GM_twin / r^2, refined on the replayed decays
            d = 0.0
            r, r_se = _mean_ratio(_decay_figures(ws, self.base, decays))
            for k in range(3):
                gm = gm0 - d
                step = gm * (1.0 - 1.0 / r**2)
                if k and abs(step) < max(1e-4 * gm0, 0.25 * 2.0 * gm0 * r_se):
                    break  # below a quarter of the standard deviation: another replay would not change it
                d = float(np.clip(d + step, -0.5 * gm0, 0.9 * gm0))
                figs = _decay_figures(ws, ws.variant(make(d)), decays)
                if not figs:
                    break
                r, _ = _mean_ratio(figs)
            sd = 2.0 * (gm0 - d) * r_se  # dGM/dr = -2 GM / r^3, r ~ 1
            sd_parts = {"decay periods": sd}
            notes.append(f"from {len(decays)} roll decays: period ratio {r:.4f} after the fit")
        else:
            d = self._minimise_E(make, names, -0.3 * gm0, 0.3 * gm0, None, xatol=0.005 * gm0)
            parts = {}
            sd = float(_gn_std(ws, make, [d], [0.01 * gm0], names, self.channels, parts)[0])
            sd_parts = _gn_parts(parts, 0)
        # the twin's own added-mass uncertainty moves the period by dT/T: GM by 2 dT/T (T ~ GM^-1/2)
        sd_model = 2.0 * gm0 * _model_period_fraction(self.base.model, self.base.ds, ws.opts)
        sd_parts["added mass"] = sd_model
        sd = math.hypot(sd, sd_model)
        notes.append(f"includes the twin's added-mass uncertainty ({100 * ws.opts.added_mass_uncertainty:.0f} % of "
                     f"A44): {sd_model:.3g} m of KG")
        return _Fit({"kg_offset_m": d, "gm_m": gm0 - d}, {"kg_offset_m": sd, "gm_m": sd}, make(d),
                    abs(d) / sd if sd > 0 else math.nan, notes, sd_parts={"kg_offset_m": sd_parts})


class _Inertia(_Hypothesis):
    effect = "roll_inertia_error"

    def fit(self, names):
        ws, m = self.ws, self.base.model
        from vtwin.dynamics.response import natural_frequency

        wn = natural_frequency(m, self.base.ds, ROLL)
        a44 = float(np.interp(wn, self.base.ds.omega.values, self.base.ds.added_mass.values[:, ROLL, ROLL]))
        i44 = m.mass_matrix[ROLL, ROLL]

        def make(x):
            return self._doc({"kxx_factor": float(np.atleast_1d(x)[0])})
        decays = _roll_decays(ws, names)
        if decays:  # T^2 ~ (I44 f^2 + A44): f^2 = (r^2 (I44 f^2 + A44) - A44) / I44, refined on the replays
            f = 1.0
            r, r_se = _mean_ratio(_decay_figures(ws, self.base, decays))
            for _ in range(3):
                f = math.sqrt(max((r**2 * (i44 * f * f + a44) - a44) / i44, 0.04))
                figs = _decay_figures(ws, ws.variant(make(f)), decays)
                if not figs:
                    break
                r, _ = _mean_ratio(figs)
                if abs(r - 1.0) < 0.2 * r_se:
                    break
            sd = (i44 * f * f + a44) / (i44 * f) * r_se  # df/dr at r ~ 1
            sd_parts = {"decay periods": sd}
        else:
            f = self._minimise_E(make, names, 0.5, 2.0, None, xatol=1e-4)
            parts = {}
            sd = float(_gn_std(ws, make, [f], [0.005], names, self.channels, parts)[0])
            sd_parts = _gn_parts(parts, 0)
        sd_model = 0.5 * ws.opts.added_mass_uncertainty * a44 / i44  # the A44 uncertainty as a kxx factor
        sd_parts["added mass"] = sd_model
        sd = math.hypot(sd, sd_model)
        return _Fit({"kxx_factor": f, "kxx_m": f * float(m.vessel.loading.radii_of_gyration[0])},
                    {"kxx_factor": sd, "kxx_m": sd * float(m.vessel.loading.radii_of_gyration[0])}, make(f),
                    abs(f - 1.0) / sd if sd > 0 else math.nan,
                    [f"includes the twin's added-mass uncertainty ({100 * ws.opts.added_mass_uncertainty:.0f} % of "
                     f"A44): {sd_model:.3g} of the factor"], sd_parts={"kxx_factor": sd_parts})


class _Wells(_Hypothesis):
    effect = "trapped_fluid"

    def applicable(self):
        if not any(w.open_bottom for w in self.base.model.vessel.wells):
            return "the vessel file has no open-bottom wells or tanks"
        return None

    def fit(self, names):
        ws = self.ws
        fit_names = _roll_decays(ws, names) or names

        def make(x):
            return self._doc({"opening_fraction_of_well_area": float(10 ** np.atleast_1d(x)[0])})
        x = self._minimise_E(make, fit_names, -3.0, 0.0, None, xatol=0.01)
        sd = float(_gn_std(ws, make, [min(x, -0.02)], [0.02], fit_names, self.channels)[0])
        frac = 10**x
        cd = next((w.discharge_coefficient for w in self.base.model.vessel.wells if w.open_bottom), 0.6)
        return _Fit({"opening_fraction_of_well_area": frac, "discharge_coefficient": cd,
                     "effective_opening_fraction": cd * frac},
                    {"opening_fraction_of_well_area": frac * math.log(10) * sd,
                     "effective_opening_fraction": cd * frac * math.log(10) * sd},
                    make(x), abs(x) / sd if sd > 0 else math.nan,
                    [f"fitted with the discharge coefficient {cd:g} of the vessel file: only Cd x opening "
                     "(effective opening) is identifiable from motions"])


class _Nonlinear(_Hypothesis):
    effect = "nonlinear_restoring"
    fitted = False  # no free parameter (the selection rule's fold floor: _fold_floor)

    def fit(self, names):
        figs = _decay_figures(self.ws, self.base, names)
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
        return _Fit(params, unc, self._doc({}), math.nan, notes)


# the accuracy of a twin's restoring above a heel from approximate hull lines (the reference hulls are fitted,
# not drawn), a fraction of C44; set on truthgen's box100 campaigns without a knuckle, whose fitted
# stiffening was -0.024 to -0.032 (three seeds), against 0.6 concealed
KNUCKLE_STIFFENING_SD = 0.05
KNUCKLE_EVIDENCE_SIGMA = 2.0  # the fit runs only when the decays' period ratio changes with heel by this many sd
KNUCKLE_EVIDENCE_MIN = 0.002  # ... and by 0.2 % at least (truthgen controls: 1.0062 at 3 and at 6 deg)


class _Knuckle(_Hypothesis):
    """A GZ change above a heel that the hull mesh does not hold (deck cargo, bulwarks, a knuckle): the roll
    restoring grows (or falls) by ``roll_stiffening_above_knuckle`` x C44 per radian of heel beyond
    ``roll_knuckle_deg``.  Separate from the mesh's own nonlinearity (:class:`_Nonlinear`).

    Fit: the knuckle on a grid inside the heels the trials reach (the data cannot place it outside), the
    stiffening by a bounded scalar search at each, the best pair refined; Gauss-Newton uncertainties of
    both.  Fitted on every trial with a roll: the decays' period against amplitude and the wave trials'
    largest rolls."""

    effect = "nonlinear_restoring"
    # of the largest heel: a knuckle lower than a quarter of it is a change of GM (gm_error's)
    KNUCKLE_FRACTIONS = (0.3, 0.55, 0.8)

    def applicable(self):
        decays = _roll_decays(self.ws, list(self.ws.trials))
        if not decays:
            return "no roll decay with a pose: a GZ change above a heel shows in the period against amplitude"
        # evidence first (the fit replays every trial dozens of times): the recorded-to-twin period ratio
        # must change with the decay amplitude by more than KNUCKLE_EVIDENCE_SIGMA combined sd
        figs = _decay_figures(self.ws, self.base, decays)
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
            return _excess(ws.errors(ws.variant(make([k, g])), fit_names, bands=True), self.channels)[0]
        best = None
        for f in self.KNUCKLE_FRACTIONS:
            k = f * amp_deg
            g = _minimise_scalar(lambda g_: E(k, g_), -0.8, 3.0, xatol=0.02, maxiter=8)
            e = E(k, g)
            if best is None or e < best[0]:
                best = (e, k, g)
        _, k, g = best
        step = self.KNUCKLE_FRACTIONS[1] - self.KNUCKLE_FRACTIONS[0]
        k = _minimise_scalar(lambda k_: E(k_, g), max(0.25 * amp_deg, k - step * amp_deg),
                             min(amp_deg, k + step * amp_deg), xatol=0.03 * amp_deg, maxiter=6)
        g = _minimise_scalar(lambda g_: E(k, g_), -0.8, 3.0, x0=g, xatol=0.01, maxiter=6)
        parts = {}
        sd = _gn_std(ws, make, [k, g], [0.02 * amp_deg, 0.02], fit_names, self.channels, parts)
        # a stiffening is a C44 change above the knuckle: the twin's added-mass uncertainty allows 2 dT/T of it
        sd_am = 2.0 * _model_period_fraction(self.base.model, self.base.ds, ws.opts)
        g_parts = {**_gn_parts(parts, 1), "added mass": sd_am, "hull lines": KNUCKLE_STIFFENING_SD}
        corr = parts.get("correlation")
        if corr is not None and math.isfinite(float(corr[0, 1])):
            g_parts["correlation with roll_knuckle_deg"] = float(corr[0, 1])
        sd[1] = math.hypot(sd[1], sd_am, KNUCKLE_STIFFENING_SD)
        return _Fit({"roll_knuckle_deg": k, "roll_stiffening_above_knuckle": g},
                    {"roll_knuckle_deg": float(sd[0]), "roll_stiffening_above_knuckle": float(sd[1])}, make([k, g]),
                    abs(g) / float(sd[1]) if sd[1] > 0 else math.nan,
                    [f"the largest heel in these trials is {amp_deg:.2f} deg: a knuckle above it cannot be seen"],
                    sd_parts={"roll_stiffening_above_knuckle": g_parts, "roll_knuckle_deg": _gn_parts(parts, 0)})

    @property
    def label(self):
        return f"{self.effect}:gz_knuckle"


MIN_MOORING_PERIODS = 3.0


class _Mooring(_Hypothesis):
    effect = "mooring_stiffness"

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
        sd = float(_gn_std(self.ws, make, [x], [0.01], waves, self.channels, parts)[0])
        return _Fit({"stiffness_factor": 10**x}, {"stiffness_factor": 10**x * math.log(10) * sd}, make(x),
                    abs(x) / sd if sd > 0 else math.nan,
                    sd_parts={"stiffness_factor": {k: 10**x * math.log(10) * v
                                                   for k, v in _gn_parts(parts, 0).items()}})


class _LeverArm(_Hypothesis):
    """One IMU's position.  With other IMUs in the trials, from the data alone
    (:func:`vtwin.signals.imu_geometry.relative_position_rows`: the specific-force difference to every other IMU is
    the relative acceleration of the positions, from the gyros), so that the twin's own motion errors do not
    leak in; with one IMU only, against the twin: the specific force is affine in the position,
    f_rec - f_twin(r) = A(t) dr, A's columns from the twin at r + e_k.  Linear least squares either way."""

    effect = "sensor_lever_arm"

    def __init__(self, ws, base, point):
        super().__init__(ws, base)
        self.point = point

    def channels(self, c):
        return c.startswith(self.point + "/acc_")

    def _data_rows(self, names):
        from vtwin.signals.imu_geometry import relative_position_rows

        rows, rhs, groups = [], [], []
        for i_trial, n in enumerate(names):
            got = relative_position_rows(self.ws.trials[n], self.point, self.base.model.vessel.points,
                                         max_samples=self.ws.opts.max_residual_samples)
            if got is not None:
                rows.append(got[0])
                rhs.append(got[1])
                groups.append(np.full(got[1].size, i_trial))
        return rows, rhs, groups

    def _twin_rows(self, names):
        from vtwin.dynamics.timedomain import point_kinematics

        ws, v = self.ws, self.base
        r0 = np.asarray(v.model.vessel.points[self.point], float)
        rows, rhs, groups = [], [], []
        for i_trial, n in enumerate(names):
            run = ws.run(v, n)
            for ax in range(3):
                c = f"{self.point}/acc_{'xyz'[ax]}"
                ch = ws.chan[n].get(c)
                if ch is None or not ch["informative"]:
                    continue
                step = max(1, ch["t"].size // ws.opts.max_residual_samples)
                tt = ch["t"][::step]
                base_f = run.channel(c, tt)
                cols = []
                for k in range(3):
                    e = np.zeros(3)
                    e[k] = 1.0
                    kin = point_kinematics(v.model, r0 + e, run.sim_x, run.sim_v, run.sim_a)
                    cols.append(np.interp(tt, run.sim_t_s, kin["specific_force"][:, ax]) - base_f)
                A = np.column_stack(cols)
                A -= A.mean(axis=0)
                y = ch["y"][::step] - (base_f - base_f.mean())
                rows.append(A / ch["sd"])
                rhs.append(y / ch["sd"])
                groups.append(np.full(y.size, i_trial))
        return rows, rhs, groups

    def fit(self, names):
        rows, rhs, groups = self._data_rows(names)
        source = "the specific-force differences to the other IMUs (data only)"
        if not rows:
            rows, rhs, groups = self._twin_rows(names)
            source = "the twin's specific force (no other IMU to compare with)"
        if not rows:
            return None
        A, y, groups = np.vstack(rows), np.concatenate(rhs), np.concatenate(groups)
        n_sigma = self.ws.opts.n_sigma

        def solve(cols):
            dr = np.zeros(3)
            if not cols:
                return dr, np.zeros((3, 3)), 1.0
            Ak = A[:, cols]
            sol, *_ = np.linalg.lstsq(Ak, y, rcond=None)
            dr[cols] = sol
            res = y - A @ dr
            s2 = float(res @ res) / max(y.size - len(cols), 1)
            r1 = float(np.dot(res[:-1], res[1:]) / max(float(res @ res), 1e-300))
            r1 = min(max(r1, 0.0), 0.999)
            cov = np.zeros((3, 3))
            cov[np.ix_(cols, cols)] = s2 * np.linalg.inv(Ak.T @ Ak) * (1 + r1) / (1 - r1)
            # no smaller than the spread of the leave-one-trial-out estimates (residual y - A dr: J = -A)
            jk = _trial_jackknife_std(-Ak, res, groups)
            for j, k in enumerate(cols):
                if math.isfinite(jk[j]) and jk[j] ** 2 > cov[k, k]:
                    scale = jk[j] / math.sqrt(cov[k, k]) if cov[k, k] > 0 else 1.0
                    cov[k, :] *= scale
                    cov[:, k] *= scale
            return dr, cov, r1
        try:
            # an axis the motions do not excite (moving the point along it changes no reading: x in a
            # beam sea of a sway-heave-roll twin) is not resolved at all: left out before the inversion.
            # Measured rates make such a column gyro noise, not zero (x under pure roll: 2.7 % of the
            # strongest column with 1.5e-4 rad/s gyro noise at 10 Hz, tests/test_imu_geometry.py; with a
            # pitch motion 72 %): below 10 % of the strongest it is taken as unexcited
            norms = np.linalg.norm(A, axis=0)
            cols = [k for k in range(3) if norms[k] > 0.1 * max(float(norms.max()), 1e-300)]
            dr, cov, _ = solve(cols)
            sd_full = np.sqrt(np.clip(np.diag(cov), 0, None))
            sd_full[[k for k in range(3) if k not in cols]] = math.inf
            # an axis the trials do not resolve (|dr| < n_sigma sd) is left as the file has it: moving it by
            # an estimate that is mostly noise would worsen held-out data
            resolved = [k for k in cols if abs(dr[k]) >= n_sigma * sd_full[k]]
            if resolved != cols:
                cols = resolved
                dr, cov, _ = solve(cols)
        except np.linalg.LinAlgError:
            return None
        sd = np.where(np.isin(np.arange(3), cols), np.sqrt(np.clip(np.diag(cov), 0, None)), sd_full)
        z = float(np.sqrt(dr[cols] @ np.linalg.solve(cov[np.ix_(cols, cols)], dr[cols]))) if cols else 0.0
        p = {"point": self.point, "offset_m": [float(x) for x in dr], "distance_m": float(np.linalg.norm(dr)),
             "axes_fitted": ["xyz"[k] for k in cols]}
        notes = [f"from {source}",
                 f"rates of {self.point} are unaffected by its position (rigid body): they check the CoG motion"]
        unres = [("xyz"[k], float(sd_full[k])) for k in range(3) if k not in cols]
        if unres:
            notes.append("not resolved by these trials, left as the vessel file has it: "
                         + ", ".join(f"{ax} (sd {v:.2g} m)" for ax, v in unres))
        return _Fit(p, {"offset_m": [float(x) for x in sd]}, self._doc({"point": self.point, "offset_m": dr.tolist()}),
                    z if math.isfinite(z) else math.nan, notes, sd_parts={"offset_m": {}})

    @property
    def label(self):
        return f"{self.effect}:{self.point}"


class _TimeOffset(_Hypothesis):
    """One sensor's clock.  Where the stream measures the roll rate (an IMU's gyro, the pose's roll), its
    lag behind the median IMU from the data alone (:func:`vtwin.signals.clocks.stream_lags`, per trial; the spread
    over trials sets the uncertainty); otherwise its channels' lags behind the twin, less the lag common to
    all sensors (a common lag is the twin's phase, not a clock)."""

    effect = "sensor_time_offset"

    def __init__(self, ws, base, sensor):
        super().__init__(ws, base)
        self.sensor = sensor

    def channels(self, c):
        return channel_group(c) == self.sensor

    def _data_lags(self, names):
        """This stream's lag behind the median IMU in each trial, from the data alone (vtwin.signals.clocks: the
        roll rate every IMU and the pose measure), corrected for the lag the twin already carries."""
        prior = float(self.base.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
        out = []
        for n in names:
            lag = self.ws.stream_lags(n).get(self.sensor)
            if lag is not None:
                out.append((lag[0] - prior, lag[1], n))
        return out

    def fit(self, names):
        ws, v = self.ws, self.base
        data = self._data_lags(names)
        if data:  # measured between the streams, the twin's own phase errors do not enter
            lags = np.array([d[0] for d in data])
            off = float(np.median(lags))
            sd = max(float(np.std(lags, ddof=1) / math.sqrt(lags.size)) if lags.size > 1 else 0.0,
                     float(np.median([d[1] for d in data])))
            prior = float(v.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
            doc = self._doc({"sensor": self.sensor, "offset_s": off})
            return _Fit({"sensor": self.sensor, "offset_s": off, "total_offset_s": prior + off},
                        {"offset_s": sd}, doc, abs(off) / sd if sd > 0 else math.nan,
                        [f"lag behind the median IMU from the data alone (roll rate of each stream) in "
                         f"{len(data)} trial(s): {', '.join(f'{d[0]:+.3f} s' for d in data)}"])
        own, common = [], []
        for n in names:
            for c, item in ws.lags(v, n).items():
                (own if channel_group(c) == self.sensor else common).append(item)
        if not own or not common:
            return None

        def wmean(items):
            x = np.array([i[0] for i in items])
            w = 1 / np.array([i[1] for i in items]) ** 2
            m = float(np.sum(w * x) / np.sum(w))
            # trial-to-trial scatter, not the optimistic per-channel errors, sets the uncertainty
            by_trial = {}
            for lag, _, n in items:
                by_trial.setdefault(n, []).append(lag)
            tm = np.array([np.median(v) for v in by_trial.values()])
            se = float(np.std(tm, ddof=1) / math.sqrt(tm.size)) if tm.size > 1 else math.sqrt(1 / np.sum(w))
            return m, max(se, math.sqrt(1 / np.sum(w)))
        mo, so = wmean(own)
        mc_med = float(np.median([i[0] for i in common]))
        _, sc = wmean(common)
        off = mo - mc_med
        sd = math.hypot(so, sc)
        prior = float(v.model.vessel.sensor_time_offsets.get(self.sensor, 0.0))
        doc = self._doc({"sensor": self.sensor, "offset_s": off})
        return _Fit({"sensor": self.sensor, "offset_s": off, "total_offset_s": prior + off,
                     "common_lag_s": mc_med}, {"offset_s": sd}, doc, abs(off) / sd if sd > 0 else math.nan,
                    [f"lag common to the other sensors {mc_med:+.3f} s (the twin's own phase; not a clock)"])

    @property
    def label(self):
        return f"{self.effect}:{self.sensor}"


def _hypotheses(ws: Workspace, base: _Variant, effects) -> list:
    out = []
    simple = {"viscous_roll_damping": _Viscous, "gm_error": _GM, "roll_inertia_error": _Inertia,
              "trapped_fluid": _Wells, "nonlinear_restoring": _Nonlinear, "mooring_stiffness": _Mooring}
    for e in effects:
        if e in simple:
            if e == "nonlinear_restoring":
                out.append(_Knuckle(ws, base))
                if base.model.vessel.simulation.get("nonlinear"):
                    continue
            out.append(simple[e](ws, base))
        elif e == "sensor_lever_arm":
            pts = {c.rpartition("/")[0] for ch in ws.chan.values() for c in ch if "/acc_" in c}
            out += [_LeverArm(ws, base, p) for p in sorted(pts) if p in base.model.vessel.points]
        elif e == "sensor_time_offset":
            groups = {channel_group(c) for ch in ws.chan.values() for c in ch}
            out += [_TimeOffset(ws, base, g) for g in sorted(groups)]
    return out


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
    sd_sources: dict = field(default_factory=dict)  # {parameter: {source: sd}} (_Fit.sd_parts)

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
def _signature_evidence(effect: str, lr: LocateResult, fit: _Fit | None, label: str) -> list:
    """Plain-words evidence from the mismatch map for an effect's documented signature."""
    ev = []
    sig = [m for m in lr.mismatches if m.significant]

    def fmt(ms, n=3):
        return "; ".join(f"{m.trial or 'all trials'} {m.channel} {m.metric} {m.value:.4g} (+-{m.uncertainty:.2g})"
                         for m in ms[:n])
    pr = [m for m in lr.select(metric="period_ratio", channel="roll")]
    dd = [m for m in lr.select(metric="damping_diff", channel="roll")]
    at = [m for m in lr.select(metric="amplitude_trend", channel="roll")]
    gain_trend = [m for m in at if m.regime == "all"]
    decay_trend = [m for m in at if m.regime != "all"]
    tails = [m for m in lr.select(metric="tail", channel="roll")]
    if effect in ("gm_error", "roll_inertia_error", "nonlinear_restoring", "trapped_fluid") and pr:
        vals = [m.value for m in pr]
        ev.append(f"roll decay period ratio recorded/twin {', '.join(f'{v:.4f}' for v in vals)} over "
                  f"{', '.join(m.regime for m in pr)} ({sum(m.significant for m in pr)} of {len(pr)} significant)")
    if effect in ("viscous_roll_damping", "trapped_fluid") and dd:
        ev.append("roll damping ratio recorded minus twin " + ", ".join(f"{m.value:+.4f} ({m.regime})" for m in dd))
    if effect in ("viscous_roll_damping", "nonlinear_restoring") and decay_trend:
        s = [m for m in decay_trend if m.significant]
        ev.append(f"recorded decay damping grows with amplitude in {len(s)} of {len(decay_trend)} decays"
                  + (f" ({fmt(s)})" if s else ""))
    if effect in ("viscous_roll_damping", "nonlinear_restoring") and gain_trend:
        g = gain_trend[0]
        word = "falls" if g.value < 0 else "grows"
        ev.append(f"roll gain ratio recorded/twin {word} with the wave level: power-law slope {g.value:+.3f} "
                  f"(+-{g.uncertainty:.2g}){'' if g.significant else ', not significant'}")
    if effect == "nonlinear_restoring" and tails:
        s = [m for m in tails if m.significant]
        ev.append(f"roll amplitudes non-Rayleigh (twin Rayleigh) in {len(s)} of {len(tails)} wave trials")
    if effect == "sensor_lever_arm" and fit is not None:
        pt = fit.params.get("point")
        own = [m for m in sig if m.channel.startswith(f"{pt}/acc_") and m.metric in ("nrmse", "gain_ratio")]
        gyro = [m for m in sig if m.channel.startswith(f"{pt}/gyro_")]
        ev.append(f"{len(own)} significant acceleration mismatches at {pt}, {len(gyro)} on its rates")
    if effect == "sensor_time_offset" and fit is not None:
        g = fit.params.get("sensor")
        lags = [m for m in lr.select(metric="lag_s") if channel_group(m.channel) == g]
        if lags:
            ev.append(f"lag of {g}'s channels behind the twin: median {np.median([m.value for m in lags]):+.3f} s "
                      f"over {len(lags)} channel-trials (common lag {fit.params.get('common_lag_s', 0):+.3f} s)")
    if fit is not None:
        ev += fit.notes
    return ev


_SEPARATE = {
    frozenset({"gm_error", "roll_inertia_error"}):
        "decays alone cannot separate a KG error from a radius-of-gyration error (both only move the roll period); "
        "an inclining test (static heel under a known moment) measures GM directly, and a white-noise or "
        "irregular-wave trial separates them through the roll gain below resonance (which scales with 1/GM and "
        "does not depend on the inertia)",
    frozenset({"viscous_roll_damping", "trapped_fluid"}):
        "decays at more initial heels separate them: quadratic damping leaves the natural period unchanged and "
        "grows linearly with amplitude, well fluid moves the period",
    frozenset({"viscous_roll_damping", "nonlinear_restoring"}):
        "irregular seas at two or more Hs separate them: the resonant roll per unit wave falls with the sea state "
        "under viscous damping and grows under stiffening restoring",
}


def _separating_test(a: str, b: str) -> str:
    return _SEPARATE.get(frozenset({a, b}), "a trial that excites the two effects differently (another amplitude "
                                            "or frequency range) would separate them")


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


def _evaluate(ws: Workspace, hyp, folds, base: _Variant, *, stop_below: float | None = None) -> tuple[list, dict, list]:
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
        b, a = _excess(eb, hyp.channels)[0], _excess(ea, hyp.channels)[0]
        before_h += b
        after_h += a
        before_all_h += _excess(eb)[0]
        after_all_h += _excess(ea)[0]
        fold_scores.append(1 - a / b if b > 0 else 0.0)
        fits.append(f)
    score = 1 - after_h / before_h if before_h > 0 else 0.0
    _, mean_e, mean_f, n = _excess(ws.errors(base, [n for _, t in folds for n in t], bands=True), hyp.channels)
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
            stop = floor if opts.stop_at_failing_fold and not h.effect.startswith("sensor_") else None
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
    detail = {"excess_before": _excess(ws.errors(base, names, bands=True))[0],
              "excess_after": _excess(ws.errors(current, names, bands=True))[0], "channels": len(fit_before),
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
    heavy = [i for i, (h, _) in enumerate(items) if not h.effect.startswith("sensor_")]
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
    for kind in ("sensor_lever_arm", "sensor_time_offset"):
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


_TRADE_OFF = {  # what separates two parameters fitted side by side
    frozenset({"roll_quadratic_N_m_s2_rad2", "roll_linear_fraction_change"}):
        "decays from a wider range of heels separate them (linear damping is the same at every amplitude, "
        "quadratic grows with it)",
    frozenset({"roll_stiffening_above_knuckle", "roll_knuckle_deg"}):
        "decays from heels well above the knuckle separate them",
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
                             + _TRADE_OFF.get(frozenset({k, other}), "trials that excite them differently separate "
                                                                     "them"))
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
                  f"{_separating_test(selected[0].effect, t.effect)}.")
    if selected and residual is not None and not residual["explained"]:
        s += " Still unexplained after the correction: " + _unexplained_text(residual) + "."
    if weak:
        s += " Weak for lack of data: " + "; ".join(weak) + "."
    return s
