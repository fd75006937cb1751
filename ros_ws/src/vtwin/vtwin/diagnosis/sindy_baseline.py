"""A generic-discovery baseline for ``vtwin diagnose``: PySINDy on the measured roll.

Issue 5 asks that the physics-guided diagnosis be measured against a generic method run on the same
roll data.  This module fits a SINDy model (Brunton, Proctor & Kutz 2016, PNAS 113(15)) of the roll
equation with PySINDy and turns the identified terms into one of the effect ids of ``vtwin diagnose``
by the fixed rule below, so that both methods answer the same question on the same trials.

PySINDy (and scikit-learn) are imported only inside this module's functions: the rest of the core
does not need them.

Model
-----
State ``x = [phi, phidot]`` (rad, rad/s), control ``u`` = wave elevation at the hull (m) when a trial
has one.  ``phi``, ``phidot`` and ``phiddot`` are Savitzky-Golay estimates (polynomial order 5, window
``T_ref / 6`` rounded to an odd number of samples, at least 7) of the measured roll; half a window is
dropped at each end of every trial.  (Order 3 with ``T_ref / 8`` biased the identified period by
+0.6 % on a 14.3 s decay at 20 Hz; order 5 with ``T_ref / 6`` by less than 0.01 %, with the noise of
1.7e-4 rad still well filtered.)  ``T_ref`` is ``twin_period_s`` or, without it, the peak of the
train roll spectrum.  The library for ``phiddot`` is::

    1, phi, phidot, phi^2, phi phidot, phidot^2, phi^3, phi^2 phidot, phi phidot^2, phidot^3,
    |phidot| phidot, u            (u only when a train trial has forcing; decays then get u = 0)

The regression is done on nondimensional data (``p = phi / a``, ``tau = w_ref t``, ``a`` = largest
``|phi|`` of the train set, ``w_ref = 2 pi / T_ref``), so that the STLSQ threshold compares every
coefficient with the linear restoring term (1 in these units; ``2 zeta`` for the linear damping; a
cubic term of 0.14 shortens the period by about 5 % at ``a``).  ``coefficients`` are returned in SI
units (``phiddot = sum c_k term_k``).

Threshold (when ``threshold`` is None)
--------------------------------------
Candidates ``THRESHOLDS`` (nondimensional).  Blocked cross-validation on the train set: every train
trial is cut into ``CV_FOLDS`` (3) contiguous blocks; fold ``i`` holds out block ``i`` of every trial
and fits on the rest (leaving whole trials out instead fails when the trials differ in kind: a fit on
decays alone cannot see the forcing term).  The score is the mean squared error of the predicted
nondimensional ``phiddot`` on the held-out blocks.  The *largest* threshold
whose score is within ``CV_TOLERANCE`` (10 %) of the best is taken (parsimony: smaller thresholds keep
noise terms that barely lower the score).

Rule for ``implied_effect`` (in this order)
-------------------------------------------
A term is *significant* if STLSQ kept it and its contribution to ``phiddot`` over the train samples
has an rms of at least ``SIGNIFICANT_SHARE`` (2 %) of the rms of ``phiddot``.

1. ``phi^3`` significant -> ``nonlinear_restoring``;
2. any of ``|phidot| phidot``, ``phi^2 phidot``, ``phidot^3`` significant -> ``viscous_roll_damping``;
   if both 1 and 2 hold, the group with the larger share wins and the other is named in ``notes``;
3. otherwise the linear model ``phiddot = -w^2 phi - 2 zeta w phidot``: a natural period
   ``2 pi / w`` differing from ``twin_period_s`` by more than ``PERIOD_TOLERANCE`` (1 %) ->
   ``gm_error`` (SINDy identifies only ``C44 / (I44 + A44)``: ``roll_inertia_error`` or a
   ``mooring_stiffness`` in roll fit the same equation; ``notes`` says so);
4. a linear damping ratio differing from ``twin_damping_ratio`` by more than ``DAMPING_TOLERANCE``
   (25 % relative, and at least 0.005 absolute) -> ``viscous_roll_damping`` (linearised);
5. otherwise ``none``.

Other significant terms (bias, even-order terms) are listed in ``notes`` without an effect.  A 2-state
SINDy cannot represent an extra fluid degree of freedom (``trapped_fluid``, a tank or moonpool in
resonance): it shows up as an effective period / damping change; a memoryless ``u`` term cannot
represent the frequency-dependent gain and phase of the wave moment, and ``sensor_time_offset`` /
``sensor_lever_arm`` are not roll-equation terms at all.  ``notes`` says this (the ``u`` remark only with forcing).

Fit quality
-----------
``nrmse_train`` / ``nrmse_test``: the identified ODE is integrated (``solve_ivp``, RK45) from each
trial's smoothed initial state with its forcing, and ``rms(sim - measured) / std(measured)`` is
reported per trial.  A blow-up (``|phi|`` above ``BLOWUP_FACTOR`` times the trial's largest ``|phi|``
or above pi, or an integrator failure) gives ``inf`` and a note.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate, signal

from vtwin.base.errors import VtwinError

THRESHOLDS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1)
CV_TOLERANCE = 0.10
CV_FOLDS = 3
SIGNIFICANT_SHARE = 0.02
PERIOD_TOLERANCE = 0.01
DAMPING_TOLERANCE = 0.25
DAMPING_ABS_TOLERANCE = 0.005
BLOWUP_FACTOR = 10.0
MIN_CYCLES = 1.0            # each trial must span at least this many reference periods
SG_ORDER = 5
WINDOW_PER_PERIOD = 6

TERMS = ("1", "phi", "phidot", "phi^2", "phi phidot", "phidot^2", "phi^3", "phi^2 phidot",
         "phi phidot^2", "phidot^3", "|phidot|phidot", "u")
# powers (i, j) of phi^i phidot^j for the polynomial terms; |phidot|phidot behaves as j = 2
_POWERS = {"1": (0, 0), "phi": (1, 0), "phidot": (0, 1), "phi^2": (2, 0), "phi phidot": (1, 1),
           "phidot^2": (0, 2), "phi^3": (3, 0), "phi^2 phidot": (2, 1), "phi phidot^2": (1, 2),
           "phidot^3": (0, 3), "|phidot|phidot": (0, 2)}
_RESTORING = ("phi^3",)
_DAMPING = ("|phidot|phidot", "phi^2 phidot", "phidot^3")
_LINEAR = ("phi", "phidot", "u")


class SindyBaselineError(VtwinError):
    """The SINDy baseline cannot be run on the given trials (too short, bad sampling, no train set)."""


@dataclass
class RollSeries:
    """One measured roll trial.

    Parameters
    ----------
    name : str
        Trial name (key of the nrmse dicts).
    t_s : ndarray
        Uniformly sampled time (s).
    roll_rad : ndarray
        Measured roll (rad) on ``t_s``.
    forcing : ndarray or None
        Wave elevation at the hull (m) on ``t_s`` for a wave trial; None for a free decay.
    kind : str
        ``"decay"`` or ``"wave"``.
    """

    name: str
    t_s: np.ndarray
    roll_rad: np.ndarray
    forcing: np.ndarray | None = None
    kind: str = "decay"


@dataclass
class SindyBaseline:
    """Result of :func:`sindy_roll_baseline`.

    Attributes
    ----------
    equation : str
        Identified ``phiddot`` equation in SI units (rad/s^2).
    coefficients : dict
        Term -> coefficient in SI units (zeros for pruned terms); see ``TERMS``.
    implied_effect : str
        Effect id from the rule in the module docstring.
    nrmse_train, nrmse_test : dict
        Trial name -> ``rms(simulated - measured) / std(measured)`` of the integrated model (inf on blow-up).
    notes : list of str
        Reasons and limitations.
    fit_time_s : float
        Wall time of the smoothing, threshold selection and final fit (s), not of the simulations.
    threshold : float
        STLSQ threshold used (nondimensional, see module docstring).
    natural_period_s, damping_ratio : float
        Of the linear part (nan if the linear stiffness is not positive).
    shares : dict
        Term -> rms contribution to ``phiddot`` / rms ``phiddot`` over the train samples.
    cv_scores : dict
        Threshold -> cross-validation score (empty when ``threshold`` was given).
    """

    equation: str
    coefficients: dict
    implied_effect: str
    nrmse_train: dict
    nrmse_test: dict
    notes: list = field(default_factory=list)
    fit_time_s: float = 0.0
    threshold: float = math.nan
    natural_period_s: float = math.nan
    damping_ratio: float = math.nan
    shares: dict = field(default_factory=dict)
    cv_scores: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- data preparation

def _check_series(s: RollSeries, role: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, float]:
    if not isinstance(s, RollSeries):
        raise SindyBaselineError(f"{role} entries must be RollSeries, got {type(s).__name__}")
    t = np.asarray(s.t_s, dtype=float).ravel()
    x = np.asarray(s.roll_rad, dtype=float).ravel()
    if t.size != x.size:
        raise SindyBaselineError(f"trial {s.name!r}: t_s has {t.size} samples but roll_rad {x.size}")
    if t.size < 3 * 7:
        raise SindyBaselineError(f"trial {s.name!r}: {t.size} samples is too few for SINDy; give at least "
                                 "a few roll periods of data")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise SindyBaselineError(f"trial {s.name!r}: t_s/roll_rad contain NaN or inf; cut or fill the gaps")
    dt = np.diff(t)
    h = float(np.median(dt))
    if h <= 0 or np.max(np.abs(dt - h)) > 1e-6 * max(h, 1e-12) + 1e-9:
        raise SindyBaselineError(f"trial {s.name!r}: t_s is not uniformly sampled; resample it first")
    u = None
    if s.forcing is not None:
        u = np.asarray(s.forcing, dtype=float).ravel()
        if u.size != t.size or not np.all(np.isfinite(u)):
            raise SindyBaselineError(f"trial {s.name!r}: forcing must be finite and have the {t.size} "
                                     "samples of t_s")
    if s.kind not in ("decay", "wave"):
        raise SindyBaselineError(f"trial {s.name!r}: kind must be 'decay' or 'wave', got {s.kind!r}")
    return t, x, u, h


def _peak_period(series) -> float:
    best = (0.0, math.nan)
    for t, x, _, h in series:
        n = 1 << int(math.ceil(math.log2(8 * x.size)))
        spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size), n))
        f = np.fft.rfftfreq(n, h)
        spec[0] = 0.0
        k = int(np.argmax(spec))
        if spec[k] > best[0] and f[k] > 0:
            best = (float(spec[k]), 1.0 / f[k])
    return best[1]


@dataclass
class _Prepared:
    name: str
    t: np.ndarray          # full time (s)
    x: np.ndarray          # measured roll (rad)
    u: np.ndarray | None
    phi: np.ndarray        # smoothed, trimmed
    dphi: np.ndarray
    ddphi: np.ndarray
    u_trim: np.ndarray | None
    phi0: float
    dphi0: float


def _prepare(s: RollSeries, checked, window: int) -> _Prepared:
    t, x, u, h = checked
    if x.size < 3 * window:
        raise SindyBaselineError(f"trial {s.name!r}: {x.size} samples is shorter than three smoothing windows "
                                 f"({3 * window}); give a longer record")
    sm = signal.savgol_filter(x, window, SG_ORDER, deriv=0, mode="interp")
    d1 = signal.savgol_filter(x, window, SG_ORDER, deriv=1, delta=h, mode="interp")
    d2 = signal.savgol_filter(x, window, SG_ORDER, deriv=2, delta=h, mode="interp")
    k = window // 2
    sl = slice(k, x.size - k)
    return _Prepared(s.name, t, x, u, sm[sl], d1[sl], d2[sl], None if u is None else u[sl],
                     float(sm[0]), float(d1[0]))


# --------------------------------------------------------------------------- SINDy fit

def _library(with_u: bool):
    import pysindy as ps

    poly = ps.PolynomialLibrary(degree=3, include_bias=True)
    absl = ps.CustomLibrary([lambda z: np.abs(z) * z], [lambda z: f"|{z}|{z}"])
    libs, inputs = [poly, absl], [[0, 1], [1]]
    if with_u:
        libs.append(ps.IdentityLibrary())
        inputs.append([2])
    return ps.GeneralizedLibrary(libs, inputs_per_library=inputs)


def _fit(data, with_u: bool, thr: float):
    """Fit on nondimensional trials ``data`` = list of (X, Xdot, U); return coefficient row of p''."""
    import pysindy as ps

    model = ps.SINDy(optimizer=ps.STLSQ(threshold=thr, alpha=1e-8, max_iter=30),
                     feature_library=_library(with_u))
    xs = [d[0] for d in data]
    ts = [np.arange(d[0].shape[0], dtype=float) for d in data]   # unused: x_dot is given
    xd = [d[1] for d in data]
    us = [d[2] for d in data] if with_u else None
    names = ["phi", "phidot", "u"] if with_u else ["phi", "phidot"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(xs, t=ts, x_dot=xd, u=us, feature_names=names)
    got = model.get_feature_names()
    row = model.coefficients()[1]
    coef = dict.fromkeys(TERMS, 0.0)
    for n, c in zip(got, row):
        if n not in coef:
            raise SindyBaselineError(f"unexpected PySINDy feature name {n!r}; pysindy version mismatch?")
        coef[n] = float(c)
    return coef


def _features(phi, dphi, u):
    f = {"1": np.ones_like(phi), "phi": phi, "phidot": dphi, "phi^2": phi ** 2, "phi phidot": phi * dphi,
         "phidot^2": dphi ** 2, "phi^3": phi ** 3, "phi^2 phidot": phi ** 2 * dphi,
         "phi phidot^2": phi * dphi ** 2, "phidot^3": dphi ** 3, "|phidot|phidot": np.abs(dphi) * dphi,
         "u": np.zeros_like(phi) if u is None else u}
    return f


def _predict(coef, phi, dphi, u):
    f = _features(phi, dphi, u)
    return sum(c * f[k] for k, c in coef.items() if c != 0.0) + 0.0 * phi


def _block(d, a, b):
    X, Xd, U = d
    return X[a:b], Xd[a:b], None if U is None else U[a:b]


def _cv(data, with_u: bool, thresholds):
    folds = []
    for i in range(CV_FOLDS):
        tr, te = [], []
        for d in data:
            e = np.linspace(0, d[0].shape[0], CV_FOLDS + 1).astype(int)
            te.append(_block(d, e[i], e[i + 1]))
            tr += [_block(d, 0, e[i]), _block(d, e[i + 1], e[-1])]
        folds.append(([b for b in tr if b[0].shape[0] > 0], te))
    scores = {}
    for thr in thresholds:
        err, n = 0.0, 0
        for tr, te in folds:
            coef = _fit(tr, with_u, thr)
            for X, Xd, U in te:
                pred = _predict(coef, X[:, 0], X[:, 1], None if U is None else U[:, 0])
                err += float(np.sum((pred - Xd[:, 1]) ** 2))
                n += X.shape[0]
        scores[thr] = err / n
    return scores


# --------------------------------------------------------------------------- simulation

def _simulate(coef_si, p: _Prepared):
    t, x = p.t, p.x
    lim = min(BLOWUP_FACTOR * float(np.max(np.abs(x))), math.pi)
    uu = p.u
    c = {k: v for k, v in coef_si.items() if v != 0.0}

    def rhs(tt, y):
        ui = 0.0 if uu is None else float(np.interp(tt, t, uu))
        f = _features(np.array([y[0]]), np.array([y[1]]), np.array([ui]))
        acc = sum(v * float(f[k][0]) for k, v in c.items())
        return [y[1], acc]

    def blow(tt, y):
        return lim - abs(y[0])
    blow.terminal = True

    h = t[1] - t[0]
    try:
        sol = integrate.solve_ivp(rhs, (t[0], t[-1]), [p.phi0, p.dphi0], t_eval=t, method="RK45",
                                  rtol=1e-7, atol=1e-10, max_step=4 * h, events=blow)
    except (ValueError, OverflowError, FloatingPointError) as exc:
        return math.inf, f"simulation of {p.name!r} failed ({exc})"
    if sol.status != 0 or sol.y.shape[1] != t.size or not np.all(np.isfinite(sol.y[0])):
        return math.inf, (f"simulation of {p.name!r} blew up or stopped at t = {sol.t[-1] if sol.t.size else t[0]:.1f} s"
                          f" (|phi| > {lim:.3g} rad): nrmse = inf")
    sd = float(np.std(x))
    if sd == 0.0:
        return math.inf, f"trial {p.name!r} has constant roll: nrmse undefined (inf)"
    return float(np.sqrt(np.mean((sol.y[0] - x) ** 2)) / sd), None


# --------------------------------------------------------------------------- public API

def _fmt_equation(coef):
    parts = [f"{v:+.4g}*{k}" if k != "1" else f"{v:+.4g}" for k, v in coef.items() if v != 0.0]
    return "phiddot = " + (" ".join(parts) if parts else "0")


def sindy_roll_baseline(train, test, *, twin_period_s: float | None = None,
                        twin_damping_ratio: float | None = None,
                        threshold: float | None = None) -> SindyBaseline:
    """Identify the roll equation with PySINDy and state which effect it implies.

    Parameters
    ----------
    train, test : list of RollSeries
        Trials to fit on and to check the fit on (``test`` may be empty).  Roll in rad, forcing
        (wave elevation at the hull) in m, uniformly sampled time in s.
    twin_period_s : float, optional
        The twin's linear natural roll period (s); without it rule 3 is skipped.
    twin_damping_ratio : float, optional
        The twin's linear roll damping ratio (-); without it rule 4 is skipped.
    threshold : float, optional
        STLSQ threshold (nondimensional, module docstring); chosen by cross-validation when None.

    Returns
    -------
    SindyBaseline

    Raises
    ------
    SindyBaselineError
        No train trial, too few samples, non-uniform sampling or NaNs.
    """
    t_start = time.perf_counter()
    train, test = list(train), list(test)
    if not train:
        raise SindyBaselineError("sindy_roll_baseline needs at least one train trial")
    names = [s.name for s in train + test]
    if len(set(names)) != len(names):
        raise SindyBaselineError("trial names must be unique across train and test (they key the nrmse dicts)")
    chk_train = [_check_series(s, "train") for s in train]
    chk_test = [_check_series(s, "test") for s in test]
    notes = []
    if twin_period_s is not None:
        if not (twin_period_s > 0 and math.isfinite(twin_period_s)):
            raise SindyBaselineError(f"twin_period_s must be a positive period in s, got {twin_period_s}")
        t_ref = float(twin_period_s)
    else:
        t_ref = _peak_period(chk_train)
        if not math.isfinite(t_ref):
            raise SindyBaselineError("cannot find a roll period in the train data; pass twin_period_s")
        notes.append(f"reference period {t_ref:.3g} s from the train roll spectrum (no twin_period_s): "
                     "period rule skipped")

    def window(c):   # samples per smoothing window of a checked trial, odd, >= 7
        return max(7, int(round(t_ref / WINDOW_PER_PERIOD / c[3])) | 1)

    for s, (t, _, _, _) in zip(train + test, chk_train + chk_test):
        if t[-1] - t[0] < MIN_CYCLES * t_ref:
            raise SindyBaselineError(f"trial {s.name!r} lasts {t[-1] - t[0]:.3g} s, less than one roll period "
                                     f"({t_ref:.3g} s); give a longer record")
    prep_train = [_prepare(s, c, window(c)) for s, c in zip(train, chk_train)]
    prep_test = [_prepare(s, c, window(c)) for s, c in zip(test, chk_test)]
    with_u = any(p.u is not None for p in prep_train)
    if any(p.u is not None for p in prep_test) and not with_u:
        notes.append("test trials have forcing but no train trial has: the model has no u term")

    # nondimensional data
    a = max(float(np.max(np.abs(p.phi))) for p in prep_train)
    if a == 0.0:
        raise SindyBaselineError("train roll is identically zero; nothing to identify")
    w = 2 * math.pi / t_ref
    u_ref = 1.0
    if with_u:
        u_ref = max(float(np.max(np.abs(p.u_trim))) for p in prep_train if p.u_trim is not None) or 1.0
    data = []
    for p in prep_train:
        X = np.c_[p.phi / a, p.dphi / (a * w)]
        Xd = np.c_[p.dphi / (a * w), p.ddphi / (a * w * w)]
        U = None
        if with_u:
            uu = p.u_trim if p.u_trim is not None else np.zeros_like(p.phi)
            U = (uu / u_ref)[:, None]
        data.append((X, Xd, U))
    n_total = sum(d[0].shape[0] for d in data)
    n_feat = len(TERMS) if with_u else len(TERMS) - 1
    if n_total < 10 * n_feat:
        raise SindyBaselineError(f"{n_total} usable train samples for {n_feat} library terms; give longer records")

    cv_scores = {}
    if threshold is None:
        cv_scores = _cv(data, with_u, THRESHOLDS)
        best = min(cv_scores.values())
        thr = max(t_ for t_, s_ in cv_scores.items() if s_ <= best * (1 + CV_TOLERANCE))
    else:
        if not threshold >= 0:
            raise SindyBaselineError(f"threshold must be >= 0, got {threshold}")
        thr = float(threshold)
    cnd = _fit(data, with_u, thr)

    # back to SI: phiddot = a w^2 p'', term phi^i phidot^j = a^(i+j) w^j p^i p'^j
    coef = {}
    for k, c in cnd.items():
        if k == "u":
            coef[k] = c * a * w * w / u_ref
        else:
            i, j = _POWERS[k]
            coef[k] = c * w ** (2 - j) / a ** (i + j - 1)
    fit_time = time.perf_counter() - t_start

    # significance shares on the train samples (SI)
    phi_all = np.concatenate([p.phi for p in prep_train])
    dphi_all = np.concatenate([p.dphi for p in prep_train])
    dd_all = np.concatenate([p.ddphi for p in prep_train])
    u_all = (np.concatenate([p.u_trim if p.u_trim is not None else np.zeros_like(p.phi) for p in prep_train])
             if with_u else None)
    feats = _features(phi_all, dphi_all, u_all)
    rms_dd = float(np.sqrt(np.mean(dd_all ** 2)))
    shares = {k: float(np.sqrt(np.mean((coef[k] * feats[k]) ** 2)) / rms_dd) for k in TERMS}
    sig = {k for k in TERMS if coef[k] != 0.0 and shares[k] >= SIGNIFICANT_SHARE}

    k_lin = -coef["phi"]
    period = 2 * math.pi / math.sqrt(k_lin) if k_lin > 0 else math.nan
    zeta = -coef["phidot"] / (2 * math.sqrt(k_lin)) if k_lin > 0 else math.nan

    # rule
    restoring = [k for k in _RESTORING if k in sig]
    damping = [k for k in _DAMPING if k in sig]
    effect = "none"
    if restoring or damping:
        sh_r = sum(shares[k] for k in restoring)
        sh_d = sum(shares[k] for k in damping)
        effect = "nonlinear_restoring" if sh_r >= sh_d else "viscous_roll_damping"
        if restoring:
            notes.append(f"significant nonlinear restoring term(s) {restoring} (share {sh_r:.3f})")
        if damping:
            notes.append(f"significant nonlinear damping term(s) {damping} (share {sh_d:.3f})")
        if restoring and damping:
            notes.append(f"both nonlinear restoring and damping found; {effect} has the larger share")
    else:
        if not math.isfinite(period):
            notes.append("linear restoring coefficient is not positive: no natural period")
        if twin_period_s is not None and math.isfinite(period):
            dev = period / twin_period_s - 1.0
            if abs(dev) > PERIOD_TOLERANCE:
                effect = "gm_error"
                notes.append(f"identified natural period {period:.4g} s differs from the twin's "
                             f"{twin_period_s:.4g} s by {100 * dev:+.2f} % (> {100 * PERIOD_TOLERANCE:.0f} %). "
                             "SINDy identifies only C44/(I44+A44): a GM error, a roll inertia error "
                             "(roll_inertia_error) or a roll mooring stiffness fit the same equation; "
                             "gm_error is reported by convention")
        if effect == "none" and twin_damping_ratio is not None and math.isfinite(zeta):
            dz = zeta - twin_damping_ratio
            if abs(dz) > max(DAMPING_TOLERANCE * abs(twin_damping_ratio), DAMPING_ABS_TOLERANCE):
                effect = "viscous_roll_damping"
                notes.append(f"identified linear damping ratio {zeta:.4g} differs from the twin's "
                             f"{twin_damping_ratio:.4g} (linearised viscous damping)")
    other = sorted(sig - set(_RESTORING) - set(_DAMPING) - set(_LINEAR))
    if other:
        notes.append(f"other significant terms without an effect id: {other}")
    notes.append("a 2-state SINDy model cannot represent an extra fluid DOF (trapped_fluid): it would appear "
                 "as an effective period/damping change")
    if with_u:
        notes.append("the u term is memoryless: it cannot represent the frequency-dependent gain and phase "
                     "of the wave roll moment")
    notes.append("sensor_time_offset and sensor_lever_arm are not roll-equation terms: SINDy cannot imply them")

    nr_train, nr_test = {}, {}
    for p, out in [(p, nr_train) for p in prep_train] + [(p, nr_test) for p in prep_test]:
        val, msg = _simulate(coef if (with_u or p.u is None) else {**coef, "u": 0.0}, p)
        out[p.name] = val
        if msg:
            notes.append(msg)

    return SindyBaseline(equation=_fmt_equation(coef), coefficients=coef, implied_effect=effect,
                         nrmse_train=nr_train, nrmse_test=nr_test, notes=notes, fit_time_s=fit_time,
                         threshold=thr, natural_period_s=period, damping_ratio=zeta, shares=shares,
                         cv_scores=cv_scores)
