"""Operational sea-state limits per operation mode: limiting Hs per Tp and heading, scatter operability.

``001_...`` section 4.2.3 turns motions into operating limits (9.0 m ocean transit, 6.0 m coastal
transit and DP jack-up, 2.5 m DP jack-down).  Here, for one operation mode of a criteria file:

* :func:`limiting_hs_table` -- for every peak period Tp and relative wave heading, the significant wave
  height at which the mode's largest utilisation (every criterion of the mode: accelerations at each
  point, roll, pitch, MSI, leg impact, relative elevation) reaches 1, and the criterion that governs
  there (the root finding of :func:`limiting_sea_state`, one heading at a time, long-crested JONSWAP
  seas);
* :func:`limiting_sea_state` / :func:`limiting_hs` -- the significant wave height at which an operation
  mode's utilisation (:func:`vtwin.ops.operability.predict`) reaches 1 for a given peak period, at the best
  heading, the worst heading or a given heading, with the governing criterion;
* :func:`scatter_operability` -- with a wave scatter diagram (:mod:`vtwin.signals.scatter`), the percentage of
  time the operation is possible per heading (the limit interpolated in Tp between the table's
  columns), at the best heading of each sea state (the vessel turned to the weather) and at the
  worst;
* :func:`plot_limits` -- limiting Hs against Tp per heading and the operability per heading (PNG).

For a linear mode (rms / significant / max_abs criteria of a linearly damped vessel) the utilisation
is proportional to Hs, so the limiting Hs scales exactly with the criterion's limit; MSI, MII and the
immersion probabilities are not proportional and are solved as they are.

Root finding.  The utilisation of a mode is a monotonic, continuous function u(Hs) with u(0) = 0 (every
statistic of a linear response, and the MSI and MII derived from them, vanishes in calm water).  For
rms / significant / max_abs criteria and linear damping u is exactly proportional to Hs; MSI and MII are
not.  :func:`limiting_sea_state` therefore brackets the root of u(Hs) - 1 in [0, hs_max] and shrinks the
bracket (regula falsi with the Illinois modification, and a bisection step whenever a step did not halve
the bracket), never assuming proportionality: proportional modes converge in one step, the others in a
few.

Headings: the project's relative wave direction (waves travel towards it, from the bow towards port;
180 deg head seas, 90 deg waves from starboard; ``docs/conventions.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtwin.ops.criteria import STANDARD_GRAVITY, CriteriaSet
from vtwin.ops.operability import predict
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA

__all__ = ["HsLimit", "limiting_sea_state", "limiting_hs", "LimitTable", "limiting_hs_table", "scatter_operability",
           "plot_limits", "DEFAULT_TP_GRID_S", "DEFAULT_HEADINGS_DEG"]

DEFAULT_TP_GRID_S = (5.0, 6.0, 7.0, 8.2, 9.0, 10.0, 11.0, 12.0, 14.0, 16.0)
DEFAULT_HEADINGS_DEG = tuple(float(h) for h in range(0, 360, 15))
HS_MAX_M = 15.0  # upper end of the limiting-Hs search, m
TOL = 0.01  # tolerance on the utilisation at the limit


# ----------------------------------------------------------------------------- limiting Hs
@dataclass
class HsLimit:
    """Result of :func:`limiting_sea_state`.

    Attributes
    ----------
    mode : operation mode id
    tp_s, gamma : JONSWAP peak period (s) and peak enhancement
    heading : "best", "worst" or the heading (deg) asked for
    hs_m : limiting significant wave height, m (None: utilisation below 1 up to ``hs_max_m``)
    utilisation : the mode's utilisation at ``hs_m`` (within ``tol`` of 1), or at ``hs_max_m`` when None
    heading_deg : the heading giving that utilisation (best / worst heading of the grid, or the one asked)
    criterion, location : the governing criterion at ``hs_m`` (at ``hs_max_m`` when ``hs_m`` is None)
    statistic : its statistic (``rms``, ``msi_ohanlon``, ...)
    hs_max_m, tol : search range (m) and utilisation tolerance
    n_evaluations : calls of :func:`vtwin.ops.operability.predict`
    per_criterion : "id@location" -> utilisation of each of the mode's criteria at ``hs_m`` and ``heading_deg``
    notes : the prediction's notes at the limit (e.g. wave energy outside the database)
    """

    mode: str
    tp_s: float
    gamma: float
    heading: object
    hs_m: float | None
    utilisation: float
    heading_deg: float
    criterion: str | None
    location: str | None
    statistic: str | None
    hs_max_m: float
    tol: float
    n_evaluations: int
    per_criterion: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"hs_m": self.hs_m, "utilisation": self.utilisation, "heading_deg": self.heading_deg,
                "criterion": self.criterion, "location": self.location, "statistic": self.statistic,
                "n_evaluations": self.n_evaluations, "per_criterion": dict(self.per_criterion),
                "steepness": steepness(self.hs_m, self.tp_s) if self.hs_m is not None else None}


def steepness(hs_m: float, tp_s: float) -> float:
    """Significant steepness ``Hs / (g Tp^2 / 2 pi)`` (deep-water wave length at the peak period)."""
    return 2 * math.pi * hs_m / (STANDARD_GRAVITY * tp_s ** 2)


def _check_heading(heading):
    if isinstance(heading, str):
        if heading not in ("best", "worst"):
            raise ValueError(f"heading must be 'best', 'worst' or a heading in deg (got {heading!r})")
        return heading
    try:
        h = float(heading)
    except (TypeError, ValueError):
        raise ValueError(f"heading must be 'best', 'worst' or a heading in deg (got {heading!r})") from None
    if not math.isfinite(h):
        raise ValueError(f"heading must be a finite angle in deg (got {heading!r})")
    return h


def limiting_sea_state(model, ds, criteria: CriteriaSet, mode: str, *, tp_s: float, gamma: float,
                       headings_deg=DEFAULT_HEADINGS_DEG, heading="best", hs_max: float = HS_MAX_M, tol: float = TOL,
                       exposure_s: float | None = None) -> HsLimit:
    """The significant wave height at which ``mode``'s utilisation reaches 1, with its governing criterion.

    Parameters
    ----------
    model, ds : :class:`vtwin.hydro.model.VesselModel` and its hydrodynamic database
    criteria : criteria set holding ``mode`` (only that mode is evaluated)
    mode : operation mode id
    tp_s, gamma : JONSWAP peak period (s) and peak enhancement factor (long-crested)
    headings_deg : relative wave headings, deg (going-towards, 180 head seas) of the best / worst search
    heading : ``"best"`` (the smallest utilisation over ``headings_deg``: the heading an operator would
        choose), ``"worst"`` (the largest) or a heading in deg (evaluated exactly, also off the grid)
    hs_max : upper end of the search, m
    tol : tolerance on the utilisation: the returned Hs has ``|u - 1| <= tol``
    exposure_s : exposure for most probable maxima, s (default: :func:`vtwin.ops.operability.predict`'s 3 h)

    Returns
    -------
    HsLimit
        ``hs_m`` None when the utilisation stays below 1 up to ``hs_max``.

    Raises
    ------
    ValueError
        Unknown mode, a mode without criteria for the vessel or without data, bad heading, tp_s, hs_max or tol.
    """
    heading = _check_heading(heading)
    if mode not in criteria.modes:
        raise ValueError(f"no operation mode {mode!r} in {criteria.path}; choose one of: "
                         + ", ".join(criteria.modes))
    if not hs_max > 0:
        raise ValueError(f"hs_max must be > 0 m (got {hs_max})")
    if not 0 < tol < 0.5:
        raise ValueError(f"tol is a tolerance on the utilisation, 0 < tol < 0.5 (got {tol})")
    one = CriteriaSet(modes={mode: criteria.modes[mode]}, path=criteria.path)
    statistic = {c.id: c.statistic for c in criteria.modes[mode].criteria}
    n_eval = 0

    def evaluate(hs):
        nonlocal n_eval
        n_eval += 1
        p = predict(model, ds, one, hs_m=hs, tp_s=tp_s, gamma=gamma, headings_deg=headings_deg,
                    exposure_s=exposure_s, current_heading_deg=heading if isinstance(heading, float) else None)
        if mode not in p.modes:
            raise ValueError(f"mode {mode!r} has no criterion applicable to vessel {p.vessel!r}: "
                             + "; ".join(p.notes))
        m = p.modes[mode]
        if heading == "best":
            u, h = m.best_utilisation, m.best_heading_deg
            i = int(np.argmin(np.abs(np.asarray(p.headings_deg) - h))) if math.isfinite(h) else None
        elif heading == "worst":
            uu = np.asarray(m.utilisation, float)
            i = int(np.nanargmax(uu)) if np.any(np.isfinite(uu)) else None
            u, h = (float(uu[i]), float(p.headings_deg[i])) if i is not None else (math.nan, math.nan)
        else:
            u, h, i = m.current_utilisation, heading, None
        if u is None or not math.isfinite(u):
            raise ValueError(f"mode {mode!r}: no criterion could be evaluated at Hs {hs:g} m, Tp {tp_s:g} s "
                             f"(notes: {'; '.join(p.notes) or 'none'})")
        if i is not None:
            g = m.governing[i]
            per = {f"{k[0]}@{k[1]}": float(v[i]) for k, v in m.per_criterion.items()}
        else:
            g = m.current_governing
            per = {f"{r.criterion.id}@{r.location}": (float(r.utilisation) if r.utilisation is not None
                                                      else math.nan)
                   for r in p.current_results if r.criterion.mode == mode}
        return float(u), float(h), g, per, list(p.notes)

    def result(hs, ev):
        u, h, g, per, notes = ev
        return HsLimit(mode=mode, tp_s=float(tp_s), gamma=float(gamma), heading=heading,
                       hs_m=None if hs is None else float(hs), utilisation=u, heading_deg=h,
                       criterion=g[0] if g else None, location=g[1] if g else None,
                       statistic=statistic.get(g[0]) if g else None, hs_max_m=float(hs_max), tol=float(tol),
                       n_evaluations=n_eval, per_criterion=per, notes=notes)

    ev_b = evaluate(float(hs_max))
    fb = ev_b[0] - 1.0
    if abs(fb) <= tol:
        return result(hs_max, ev_b)
    if fb < 0:
        return result(None, ev_b)
    a, fa, b = 0.0, -1.0, float(hs_max)  # u(0) = 0: calm water
    side = 0  # which end the last step replaced (Illinois: halve the stale end's value after two in a row)
    bisect = False
    for _ in range(100):
        width = b - a
        x = 0.5 * (a + b) if bisect else b - fb * (b - a) / (fb - fa)
        if not a < x < b:
            x = 0.5 * (a + b)
        ev = evaluate(x)
        fx = ev[0] - 1.0
        if abs(fx) <= tol:
            return result(x, ev)
        if fx < 0:
            a, fa = x, fx
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = x, fx
            if side == 1:
                fa *= 0.5
            side = 1
        bisect = (b - a) > 0.5 * width
        if b - a <= 1e-9 * hs_max:  # a jump across 1 (not expected for continuous statistics)
            break
    return result(b, evaluate(b))  # the smallest Hs found with u >= 1


def limiting_hs(model, ds, criteria: CriteriaSet, mode: str, *, tp_s: float, gamma: float,
                headings_deg=DEFAULT_HEADINGS_DEG, heading="best", hs_max: float = HS_MAX_M,
                tol: float = TOL) -> float | None:
    """Significant wave height (m) at which ``mode``'s largest utilisation reaches 1 for a given Tp.

    ``heading``: ``"best"`` (the best heading's utilisation), ``"worst"`` (the largest over
    ``headings_deg``) or a heading in deg.  The returned Hs has ``|u - 1| <= tol``; None when u < 1 up to
    ``hs_max`` (m).  Bracketed root finding on Hs with :func:`vtwin.ops.operability.predict` (module
    docstring); :func:`limiting_sea_state` has the arguments' details and also returns the governing
    criterion.
    """
    return limiting_sea_state(model, ds, criteria, mode, tp_s=tp_s, gamma=gamma, headings_deg=headings_deg,
                              heading=heading, hs_max=hs_max, tol=tol).hs_m


@dataclass
class LimitTable:
    """Limiting Hs of one operation mode over Tp x heading.

    Attributes
    ----------
    vessel, mode : names
    tp_s : (n_tp,) peak periods, s
    headings_deg : (n_h,) relative wave headings, deg (going-towards, 180 head seas)
    gamma : JONSWAP peak enhancement
    hs_m : (n_tp, n_h) limiting significant wave height, m; ``inf`` where the utilisation stays below 1
        up to ``hs_max_m``
    governing : (n_tp, n_h) "criterion@location" governing at the limit (at ``hs_max_m`` for inf)
    statistic : criterion id -> its statistic
    hs_max_m, tol : search range (m) and utilisation tolerance
    notes : what the predictions left out
    """

    vessel: str
    mode: str
    tp_s: np.ndarray
    headings_deg: np.ndarray
    gamma: float
    hs_m: np.ndarray
    governing: list
    statistic: dict
    hs_max_m: float
    tol: float
    notes: list = field(default_factory=list)

    def best(self) -> tuple[np.ndarray, list]:
        """Per Tp: the largest limiting Hs over the headings (m) and its heading (deg)."""
        j = np.argmax(self.hs_m, axis=1)
        return self.hs_m[np.arange(self.tp_s.size), j], [float(self.headings_deg[k]) for k in j]

    def worst(self) -> tuple[np.ndarray, list]:
        """Per Tp: the smallest limiting Hs over the headings (m) and its heading (deg)."""
        j = np.argmin(self.hs_m, axis=1)
        return self.hs_m[np.arange(self.tp_s.size), j], [float(self.headings_deg[k]) for k in j]

    def governing_counts(self) -> dict:
        """How many (Tp, heading) cells each "criterion@location" governs."""
        out: dict = {}
        for row in self.governing:
            for g in row:
                out[g] = out.get(g, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: -kv[1]))

    def to_json(self) -> dict:
        def hs(x):
            return float(x) if math.isfinite(x) else None
        best, best_h = self.best()
        worst, worst_h = self.worst()
        return {"vessel": self.vessel, "mode": self.mode, "gamma": self.gamma,
                "heading_convention": "going_towards_from_bow_to_port_180_head_seas",
                "tp_s": [float(t) for t in self.tp_s], "headings_deg": [float(h) for h in self.headings_deg],
                "limiting_hs_m": [[hs(x) for x in row] for row in self.hs_m],
                "limiting_hs_note": f"null: no limit up to {self.hs_max_m:g} m",
                "governing_criterion": [list(row) for row in self.governing],
                "best_heading": {"hs_m": [hs(x) for x in best], "heading_deg": best_h},
                "worst_heading": {"hs_m": [hs(x) for x in worst], "heading_deg": worst_h},
                "governing_counts": self.governing_counts(), "statistic": dict(self.statistic),
                "hs_max_m": self.hs_max_m, "tol": self.tol, "notes": list(self.notes)}


def limiting_hs_table(model, ds, criteria: CriteriaSet, mode: str, *, tp_grid_s=DEFAULT_TP_GRID_S,
                      headings_deg=DEFAULT_HEADINGS_DEG, gamma: float = DEFAULT_SEA.gamma, hs_max: float = 15.0,
                      tol: float = 0.01, exposure_s: float | None = None) -> LimitTable:
    """Limiting Hs of ``mode`` for every Tp of ``tp_grid_s`` and heading of ``headings_deg``.

    Parameters
    ----------
    model, ds : :class:`vtwin.hydro.model.VesselModel` and its hydrodynamic database
    criteria : criteria set holding ``mode``
    tp_grid_s : peak periods, s (> 0)
    headings_deg : relative wave headings, deg
    gamma : JONSWAP peak enhancement (1: Pierson-Moskowitz)
    hs_max, tol : search range, m, and tolerance on the utilisation (:func:`limiting_sea_state`)
    exposure_s : exposure of the most probable maxima, s (default 3 h)

    Raises
    ------
    ValueError
        Unknown mode (the message lists the modes), a mode with no criterion for this vessel, bad grids.
    """
    tps = np.asarray([float(t) for t in tp_grid_s], float)
    heads = np.asarray([float(h) for h in headings_deg], float)
    if tps.size == 0 or np.any(~(tps > 0)):
        raise ValueError(f"tp_grid_s must hold peak periods > 0 s (got {list(tp_grid_s)})")
    if heads.size == 0 or not np.all(np.isfinite(heads)):
        raise ValueError(f"headings_deg must hold finite headings in deg (got {list(headings_deg)})")
    hs = np.full((tps.size, heads.size), np.inf)
    gov = [[None] * heads.size for _ in range(tps.size)]
    notes: list = []
    statistic = {}
    for i, tp in enumerate(tps):
        for j, h in enumerate(heads):
            lim = limiting_sea_state(model, ds, criteria, mode, tp_s=float(tp), gamma=gamma, headings_deg=[h],
                                     heading="best", hs_max=hs_max, tol=tol, exposure_s=exposure_s)
            if lim.hs_m is not None:
                hs[i, j] = lim.hs_m
            gov[i][j] = f"{lim.criterion}@{lim.location}" if lim.criterion else None
            if lim.criterion:
                statistic[lim.criterion] = lim.statistic
            for n in lim.notes:
                if n not in notes:
                    notes.append(n)
    return LimitTable(vessel=model.vessel.name, mode=mode, tp_s=tps, headings_deg=heads, gamma=float(gamma),
                      hs_m=hs, governing=gov, statistic=statistic, hs_max_m=float(hs_max), tol=float(tol),
                      notes=notes)


def scatter_operability(table: LimitTable, scatter) -> dict:
    """Operability (%) of the table's mode against a scatter diagram.

    Returns
    -------
    dict
        ``per_heading_pct`` (n_h,) at a fixed relative heading; ``best_heading_pct`` with the vessel
        turned, in every sea state, to the heading of the largest limit (the envelope over headings);
        ``worst_heading_pct`` (the smallest limit: transit on a course the route imposes);
        ``notes`` (interpolation in Tp, Tz converted, gamma differing from the table's).
    """
    from vtwin.signals.scatter import operability_pct

    notes = []
    if abs(float(scatter.gamma) - table.gamma) > 1e-9:
        notes.append(f"limits computed with gamma {table.gamma:g}, the scatter table's sea states have gamma "
                     f"{scatter.gamma:g}")
    per = []
    for j in range(table.headings_deg.size):
        r = operability_pct(scatter, (table.tp_s, table.hs_m[:, j]))
        per.append(r.operability_pct)
        notes += [n for n in r.notes if n not in notes]
    best = operability_pct(scatter, (table.tp_s, np.max(table.hs_m, axis=1)))
    worst = operability_pct(scatter, (table.tp_s, np.min(table.hs_m, axis=1)))
    return {"per_heading_pct": np.asarray(per), "best_heading_pct": best.operability_pct,
            "worst_heading_pct": worst.operability_pct, "notes": notes}


def plot_limits(path, table: LimitTable, *, operability=None, title: str | None = None) -> Path:
    """Limiting Hs vs Tp (one line per heading 0-180 deg; the headings beyond, the mirror ones, dotted in
    the colour of their mirror) and, if given, the operability per heading (``scatter_operability`` result)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ncol = 2 if operability is not None else 1
    fig = plt.figure(figsize=(6.5 * ncol, 4.8))
    ax = fig.add_subplot(1, ncol, 1)
    cmap = plt.get_cmap("viridis")
    for j, h in enumerate(table.headings_deg):
        y = np.where(np.isfinite(table.hs_m[:, j]), table.hs_m[:, j], np.nan)
        ls = "-" if h <= 180 else ":"
        hm = h % 360
        ax.plot(table.tp_s, y, ls, color=cmap(min(hm, 360 - hm) / 180.0), label=f"{h:g} deg" if h <= 180 else None)
    ax.set_xlabel("peak period Tp [s]")
    ax.set_ylabel("limiting Hs [m]")
    ax.set_title(title or f"{table.vessel}: {table.mode}, JONSWAP gamma {table.gamma:g}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2, title="heading (180 head)")
    if operability is not None:
        ax2 = fig.add_subplot(1, 2, 2, projection="polar")
        th = np.radians(table.headings_deg)
        v = np.asarray(operability["per_heading_pct"], float)
        ax2.plot(np.append(th, th[0]), np.append(v, v[0]), "o-")
        ax2.set_theta_zero_location("S")  # 0 deg (following seas) at the bottom, 180 (head) on top
        ax2.set_theta_direction(1)
        ax2.set_ylim(0, 100)
        ax2.set_title(f"operability per heading [%]\nbest {operability['best_heading_pct']:.1f} %, "
                      f"worst {operability['worst_heading_pct']:.1f} %", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
