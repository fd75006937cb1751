"""Operability advice from the monitor's reports: the ``/operability`` document (``operability/1``).

Per operation mode: go / no-go, the worst level and the governing criterion of the window, the trend of
the utilisation and the time to the limit, and the frequency-domain prediction for every heading in the
sea state the twin is told of (the trial's) or estimates (the wave probes').  The motion monitor node
publishes what :class:`OperabilityAdvisor` builds; ``vtwin monitor-offline --json`` prints the same
document from a recording.

Go / no-go of a mode: no-go (False) when a criterion is exceeded in the window (ERROR), even if another
input is stale; unknown (None) with no input, a late evaluation, a stale or missing channel of the mode
or a window still filling; go (True) otherwise.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from vtwin.ops.operability import time_to_limit
from vtwin.hydro.waves import trial_heading_deg

__all__ = ["SCHEMA", "RANK", "mode_states", "sea_state_source", "OperabilityAdvisor", "replay_documents",
           "MIN_TREND_POINTS"]

SCHEMA = "operability/1"
RANK = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 3, "NO_DATA": 3}  # worst first: the mode's level
MIN_TREND_POINTS = 5  # evaluations in the trend window before a time to limit is fitted


def mode_states(results, *, stale: bool) -> dict:
    """Per mode of a monitor report's ``results``: ``level`` (the worst; STALE for every criterion when
    ``stale``: no input or a late evaluation), ``u`` and ``gov`` (the largest utilisation and its
    criterion), ``stale`` (a channel STALE or NO_DATA), ``error`` (an exceedance in the window)."""
    worst: dict = {}
    for r in results:
        level = "STALE" if stale else r.level
        m = worst.setdefault(r.mode, {"level": "OK", "u": None, "gov": None, "stale": False, "error": False})
        if RANK[level] > RANK[m["level"]]:
            m["level"] = level
        if level in ("STALE", "NO_DATA"):
            m["stale"] = True
        if r.level == "ERROR":  # an exceedance in the window is a no-go even if another input is stale
            m["error"] = True
        u = r.utilisation
        if u is not None and math.isfinite(u) and (m["u"] is None or u > m["u"]):
            m["u"], m["gov"] = u, {"criterion": r.criterion.id, "location": r.location, "utilisation": u}
    return worst


def sea_state_source(trial: dict, report, *, default_gamma: float) -> dict | None:
    """The sea state to predict in: the trial's when it states an irregular sea, else the one the monitor
    estimated from the wave probes (``report.sea_state``), with ``default_gamma`` where none is known;
    None in calm water or without either."""
    heading = trial_heading_deg(trial)
    if trial.get("kind") not in (None, "live", "decay") and float(trial.get("hs_m") or 0) > 0 and trial.get("tp_s"):
        return {"hs_m": float(trial["hs_m"]), "tp_s": float(trial["tp_s"]),
                "gamma": float(trial.get("gamma") or default_gamma), "heading_deg": heading, "source": "trial"}
    est = getattr(report, "sea_state", None)
    if est and est.get("hs_m", 0) > 0:
        return {"hs_m": float(est["hs_m"]), "tp_s": float(est["tp_s"]), "gamma": float(default_gamma),
                "heading_deg": heading, "source": "probes"}
    return None


class OperabilityAdvisor:
    """Builds the ``operability/1`` document of each evaluation, keeping each mode's utilisation history
    over ``trend_window_s`` for the trend and time to limit."""

    def __init__(self, vessel_name: str, *, trend_window_s: float = 1800.0):
        self.vessel_name = vessel_name
        self.trend_window_s = float(trend_window_s)
        self.history: dict = {}

    def document(self, report, now: float, *, stale: bool, sea: dict | None = None,
                 prediction: dict | None = None, note: str = "") -> dict:
        """The document of the evaluation at ``now`` (data clock, s) of monitor report ``report``.
        ``stale``: no input or a late evaluation (no advice from old data); ``prediction``: the
        ``to_json()`` of :func:`vtwin.ops.operability.predict` in ``sea``, or None."""
        modes = {}
        for mode, m in mode_states(report.results, stale=stale).items():
            h = self.history.setdefault(mode, deque())
            if m["u"] is not None and not stale:
                h.append((now, m["u"]))
            while h and h[0][0] < now - self.trend_window_s:
                h.popleft()
            ttl = {"time_to_limit_s": None, "trend_per_h": None}
            if len(h) >= MIN_TREND_POINTS:
                tt = np.array([x[0] for x in h])
                uu = np.array([x[1] for x in h])
                if tt[-1] - tt[0] > 0:
                    ttl = time_to_limit(tt, uu)
            if stale:
                go = None
            elif m["error"]:
                go = False
            elif m["stale"] or report.warming_up:
                go = None
            else:
                go = True
            entry = {"go": go, "level": "STALE" if stale else m["level"], "governing": m["gov"],
                     "utilisation": m["u"], "time_to_limit_s": ttl.get("time_to_limit_s"),
                     "trend_per_h": ttl.get("trend_per_h")}
            if prediction is not None and mode in prediction.get("modes", {}):
                entry["predicted"] = prediction["modes"][mode]
            modes[mode] = entry
        out = {"schema": SCHEMA, "stamp_ns": int(round(now * 1e9)), "vessel": self.vessel_name,
               "sea_state": sea, "window_s": report.window_s, "filled_s": report.filled_s,
               "warming_up": report.warming_up, "modes": modes}
        if note:
            out["note"] = note
        if prediction is not None:
            out["headings_deg"] = prediction.get("headings_deg")
        return out


def replay_documents(reports, trial: dict, vessel_name: str, *, default_gamma: float,
                     trend_window_s: float = 1800.0, predictor=None) -> list:
    """The documents a live node would publish for ``reports`` (the evaluations of
    :func:`vtwin.ops.monitor.monitor_recording`, in time order) of a recording whose ``/trial`` is ``trial``.

    ``predictor(sea) -> prediction.to_json()`` (or None) is called once per distinct sea state, as the
    node's prediction thread is; without it the documents carry no ``predicted`` entries.  A recording
    has no wall clock: no evaluation is stale for want of input or late."""
    adv = OperabilityAdvisor(vessel_name, trend_window_s=trend_window_s)
    docs, cache = [], {}
    for rep in reports:
        sea = sea_state_source(trial, rep, default_gamma=default_gamma)
        pred, note = None, ""
        if sea is not None and predictor is not None:
            key = (round(sea["hs_m"], 2), round(sea["tp_s"], 2), round(sea["gamma"], 2),
                   None if sea["heading_deg"] is None else round(sea["heading_deg"], 1))
            if key not in cache:
                try:
                    cache[key] = (predictor(sea), "")
                except Exception as exc:  # noqa: BLE001 -- as the node: no prediction is a reported state
                    cache[key] = (None, f"prediction unavailable: {exc}")
            pred, note = cache[key]
        docs.append(adv.document(rep, rep.t_s, stale=False, sea=sea, prediction=pred, note=note))
    return docs
