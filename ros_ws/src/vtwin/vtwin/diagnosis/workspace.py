"""The diagnosis's workspace: the recording's trials, the twin's variants and their replays, and the
helpers every hypothesis fits with (misfit, Gauss-Newton and jackknife standard deviations, bounded
scalar searches, decay figures).

Below the effect library (:mod:`vtwin.diagnosis.effects`, whose hypotheses subclass :class:`Hypothesis`)
and the procedure (:mod:`vtwin.diagnosis.diagnose`), which import it; it imports neither.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np
import yaml

from vtwin import DOF_NAMES
from vtwin.base.errors import VtwinError
from vtwin.diagnosis.effect import copied
from vtwin.diagnosis.locate import TrialData, probe_wave_band, trial_wave_probe, recorded_channels, replay_twin
from vtwin.dynamics.timedomain import TimeDomainTwin
from vtwin.hydro.model import build_model, derived_database
from vtwin.hydro.vessel import parse_vessel

__all__ = ["DiagnoseError", "DiagnoseOptions", "Workspace", "Variant", "Fit", "Hypothesis", "channel_group",
           "slice_trial", "split_trial", "excess", "gn_std", "gn_parts", "trial_jackknife_std", "minimise_scalar",
           "model_period_fraction", "roll_decays", "decay_figures", "mean_ratio", "ROLL"]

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
    effects: tuple | None = None  # effect ids to try; None: every effect of the library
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
def with_resolved_hydro(doc: dict, base_dir) -> dict:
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
class Variant:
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
        self.base = self.variant(with_resolved_hydro(doc, base_dir))
        self.chan = {tr.name: self._channels(tr) for tr in trials}

    # -- variants and runs
    def variant(self, doc: dict) -> Variant:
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
            v = self._variants[text] = Variant(doc, text, model, ds, td)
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

    def run(self, v: Variant, name: str):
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

    def errors(self, v: Variant, names, *, bands: bool = False) -> dict:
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

    def lags(self, v: Variant, name: str) -> dict:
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

    def residuals(self, v: Variant, names, channels=None) -> tuple[np.ndarray, float, np.ndarray]:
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


def excess(errs: dict, channels=None) -> tuple[float, float, float, int]:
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
def gn_std(ws: Workspace, make, theta, steps, names, channels=None, parts: dict | None = None) -> np.ndarray:
    """Standard deviations of parameters theta: the larger of the Gauss-Newton value (central
    differences of the residuals, inflated by the residuals' AR(1) factor) and the leave-one-trial-out
    jackknife (:func:`trial_jackknife_std`), which holds the model error a trial shares across its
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
    jk = trial_jackknife_std(J, r0, groups)
    if parts is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            parts.update(noise=sd, trials=jk, correlation=cov / np.outer(sd, sd))
    return np.where(np.isfinite(jk), np.fmax(sd, jk), sd)


def trial_jackknife_std(J: np.ndarray, r: np.ndarray, groups: np.ndarray) -> np.ndarray:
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


def minimise_scalar(fun, lo, hi, *, x0=None, xatol, maxiter=16):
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


def model_period_fraction(model, ds, opts) -> float:
    """dT/T of the roll natural period that the twin's added-mass uncertainty allows (0.5 sigma_A A44 /
    (I44 + A44) at the roll natural frequency)."""
    from vtwin.dynamics.response import natural_frequency

    wn = natural_frequency(model, ds, ROLL)
    if not np.isfinite(wn):
        return 0.0
    a44 = float(np.interp(wn, ds.omega.values, ds.added_mass.values[:, ROLL, ROLL]))
    return 0.5 * opts.added_mass_uncertainty * a44 / (model.mass_matrix[ROLL, ROLL] + a44)


def roll_decays(ws: Workspace, names) -> list:
    return [n for n in names if ws.trials[n].kind == "decay" and str(ws.trials[n].meta.get("dof", "roll")) == "roll"
            and ws.trials[n].pose6 is not None]


def decay_figures(ws: Workspace, v: Variant, names) -> list:
    """Per roll decay: (amplitude rad, DecayComparison) of the recording against variant v."""
    from vtwin.signals.sysid import decay_comparison

    out = []
    for n in roll_decays(ws, names):
        tr = ws.trials[n]
        run = ws.run(v, n)
        try:
            dc = decay_comparison(tr.t_s, tr.pose6[:, ROLL], run.pose6[:, ROLL], n_sigma=ws.opts.n_sigma)
        except VtwinError as e:
            ws.notes.append(f"{n}: no decay analysis: {e}")
            continue
        out.append((abs(float(tr.pose6[0, ROLL] - np.median(tr.pose6[:, ROLL]))), dc))
    return out


def mean_ratio(figs) -> tuple[float, float]:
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
class Fit:
    params: dict
    uncertainty: dict
    doc: dict
    null_sigma: float = math.nan  # |theta - null| / sigma of the main parameter (NaN: no parameter)
    notes: list = field(default_factory=list)
    # what each parameter's sd is made of: {parameter: {source: sd}} (the sources of _SOURCE_TEXT, and
    # "correlation with <other>"), so that a report can say why a parameter is not resolved
    sd_parts: dict = field(default_factory=dict)


def gn_parts(parts: dict, k: int) -> dict:
    """{source: sd} of parameter k from :func:`gn_std`'s ``parts``."""
    out = {}
    for src in ("noise", "trials"):
        v = parts.get(src)
        if v is not None and math.isfinite(float(v[k])):
            out[src] = float(v[k])
    return out


class Hypothesis:
    """An effect with its fitting strategy.  ``channels(c)``: the channels it can change."""

    effect = "none"
    recipe = None  # staticmethod: the effect's recipe, (vessel YAML document, parameters) -> changed document
    fitted = True  # it fits a parameter (the selection rule's fold floor: vtwin.diagnosis.diagnose._fold_floor)

    def __init__(self, ws: Workspace, base: Variant):
        self.ws, self.base = ws, base

    def applicable(self) -> str | None:
        """None when the effect can apply to this vessel and data, else why not."""
        return None

    def channels(self, c):
        return True

    def fit(self, names) -> Fit | None:
        raise NotImplementedError

    def _doc(self, params):
        return copied(self.base.doc) if self.recipe is None else self.recipe(copied(self.base.doc), params)

    def _minimise_E(self, make, names, lo, hi, x0, xatol):
        ws = self.ws

        def E(x):
            return excess(ws.errors(ws.variant(make(x)), names, bands=True), self.channels)[0]
        return minimise_scalar(E, lo, hi, x0=x0, xatol=xatol)
