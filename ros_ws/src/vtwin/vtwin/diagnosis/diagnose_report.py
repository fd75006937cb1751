"""Input checks, the SINDy baseline and the written outputs of ``vtwin diagnose`` (core, no ROS).

* :func:`prepare_trials`: what each recording can support, with a clear line for what is missing
  (clock jumps, steps back in time, too short for a spectrum, no waves, no pose), before the
  diagnosis runs; defects are repaired where that loses no information (sorting, duplicate stamps)
  and otherwise cut to the longest clean part, never silently.
* :func:`sindy_comparison`: the generic-discovery baseline (PySINDy on the roll channel,
  :mod:`vtwin.diagnosis.sindy_baseline`) on the same trials, fitted on one fold and tested on the other, beside
  the physics-guided result.
* :func:`write_outputs`: ``report.json`` (``schema: diagnosis/1``), the improved vessel file, the
  before/after plots (:mod:`vtwin.diagnosis.diagnose_plots`).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from vtwin import DOF_NAMES
from vtwin.base.errors import VtwinError
from vtwin.signals.clocks import correct_clock_slips
from vtwin.base.jsonsafe import json_safe
from vtwin.diagnosis.locate import TrialData

__all__ = ["prepare_trials", "trim_at_release", "froude_to_full_scale", "sindy_comparison", "write_outputs",
           "MIN_DECAY_CYCLES", "MIN_WAVE_RECORD_S"]

ROLL = DOF_NAMES.index("roll")
MIN_DECAY_CYCLES = 3  # extremes needed for a period and a decrement
MIN_WAVE_RECORD_S = 300.0  # shorter wave records give too few Welch segments for a transfer function


def _clean_series(t, arrays, what: str, notes: list):
    """Sort by time, drop repeated stamps; cut to the longest unbroken part at clock jumps."""
    t = np.asarray(t, float)
    if t.size == 0:
        return t, arrays
    order = np.argsort(t, kind="stable")
    if np.any(order != np.arange(t.size)):
        back = int(np.sum(np.diff(t) < 0))
        notes.append(f"{what}: {back} steps back in time: samples sorted by stamp")
        t = t[order]
        arrays = [a[order] for a in arrays]
    keep = np.concatenate([[True], np.diff(t) > 0])
    if not keep.all():
        notes.append(f"{what}: {int((~keep).sum())} repeated stamps: the first sample of each kept")
        t = t[keep]
        arrays = [a[keep] for a in arrays]
    if t.size < 3:
        return t, arrays
    dt = np.diff(t)
    med = float(np.median(dt))
    jumps = np.flatnonzero(dt > 1.5 * med)
    if jumps.size:
        edges = np.concatenate([[0], jumps + 1, [t.size]])
        k = int(np.argmax(np.diff(edges)))
        lo, hi = edges[k], edges[k + 1]
        lost = float(t[-1] - t[0]) - float(t[hi - 1] - t[lo])
        notes.append(f"{what}: {jumps.size} clock jumps or gaps (largest {float(dt.max()):.3g} s against a "
                     f"{med:.3g} s step): kept the longest unbroken part, t = {t[lo]:.2f}..{t[hi - 1]:.2f} s "
                     f"({lost:.1f} s of record left out)")
        t = t[lo:hi]
        arrays = [a[lo:hi] for a in arrays]
    return t, arrays


def _scale_ratio(meta: dict) -> float | None:
    """Froude scale ratio (lambda = full / model) of a model-scale trial, None for full scale.

    ``/trial`` says ``scale: full`` (default), or ``scale: model`` with ``scale_ratio: 35``, or
    ``scale: "1:35"``."""
    sc = meta.get("scale", "full")
    if sc in (None, "full", "full_scale"):
        return None
    if isinstance(sc, str) and ":" in sc:
        a, _, b = sc.partition(":")
        try:
            lam = float(b) / float(a)
        except ValueError:
            lam = math.nan
    elif sc in ("model", "model_scale"):
        lam = float(meta.get("scale_ratio", math.nan))
    else:
        raise VtwinError(f"trial {meta.get('trial', '?')}: /trial scale {sc!r} is not 'full', 'model' (with "
                         "scale_ratio) or '1:N'")
    if not (math.isfinite(lam) and lam > 0):
        raise VtwinError(f"trial {meta.get('trial', '?')}: a model-scale trial needs /trial scale_ratio "
                         "(full / model, e.g. 35) or scale '1:35'")
    return lam


def froude_to_full_scale(tr: TrialData, lam: float) -> TrialData:
    """A model-scale trial at full scale by Froude similarity: lengths x lam, times x sqrt(lam), angles
    and accelerations unchanged, angular rates / sqrt(lam)."""
    ts = math.sqrt(lam)
    pose = None
    if tr.pose6 is not None:
        pose = np.asarray(tr.pose6, float).copy()
        pose[:, :3] *= lam
    imu = {p: (np.asarray(t, float) * ts, np.asarray(f, float), np.asarray(w, float) / ts)
           for p, (t, f, w) in tr.imu.items()}
    probes = {p: (np.asarray(t, float) * ts, np.asarray(xy, float) * lam, np.asarray(e, float) * lam)
              for p, (t, xy, e) in tr.probes.items()}
    meta = dict(tr.meta, scale="full", froude_scaled_from=f"1:{lam:g}")
    for k in ("hs_m", "wave_amplitude_m", "wave_height_m"):
        if meta.get(k) is not None:
            meta[k] = float(meta[k]) * lam
    for k in ("tp_s", "duration_s", "wave_period_s"):
        if meta.get(k) is not None:
            meta[k] = float(meta[k]) * ts
    return replace(tr, t_s=np.asarray(tr.t_s, float) * ts, pose6=pose, imu=imu, probes=probes, meta=meta)


def _decay_dof(tr) -> int:
    """The DOF a decay trial excites: ``/trial dof`` when it names one, else roll."""
    name = str(tr.meta.get("dof", "roll")).lower()
    return DOF_NAMES.index(name) if name in DOF_NAMES else ROLL


def trim_at_release(tr: TrialData, notes: list) -> TrialData:
    """A decay trial cut at its release (:func:`vtwin.signals.release.find_release` on its decaying DOF), with a note.

    Every channel is cut at the same instant, :attr:`vtwin.signals.release.Release.start_s`; the release found is
    kept in ``meta["release"]`` (JSON).  A record that begins in free motion is returned unchanged (its
    ``meta["release"]`` says so); one where no free motion is found is returned unchanged with a note."""
    from vtwin.signals.release import ReleaseError, find_release

    dof = _decay_dof(tr)
    try:
        rel = find_release(tr.t_s, tr.pose6[:, dof])
    except ReleaseError as exc:
        notes.append(f"{tr.name}: release not found in its {DOF_NAMES[dof]} ({exc}); compared from its first sample")
        return tr
    meta = {**tr.meta, "release": {**rel.to_json(), "dof": DOF_NAMES[dof]}}
    if rel.in_motion:
        return replace(tr, meta=meta)
    t0 = rel.start_s
    keep = tr.t_s >= t0
    imu = {p: (ti[ti >= t0], f[ti >= t0], w[ti >= t0]) for p, (ti, f, w) in tr.imu.items()}
    probes = {p: (ti[ti >= t0], xy, e[ti >= t0]) for p, (ti, xy, e) in tr.probes.items()}
    unit, k = ("deg", 180.0 / math.pi) if dof >= 3 else ("m", 1.0)
    notes.append(f"{tr.name}: held {rel.held_s:.2f} s at {rel.value * k:.3g} {unit} {DOF_NAMES[dof]}, released at "
                 f"t = {rel.t_s:.2f} +- {rel.sd_s:.2f} s (rate {rel.rate * k:.3g} {unit}/s); compared from "
                 f"t = {t0:.2f} s, the twin released there from the measured state")
    return replace(tr, t_s=tr.t_s[keep], pose6=tr.pose6[keep], imu=imu, probes=probes, meta=meta)


def prepare_trials(trials: list) -> tuple[list, list, list]:
    """Check and tidy the trials; returns (usable trials, notes, weak-conclusion lines).

    Model-scale trials (``/trial scale``) are Froude-scaled to full scale first.  A stream whose clock
    slipped in one trial is shifted back (:func:`vtwin.signals.clocks.correct_clock_slips`); decays are cut at
    their release (:func:`trim_at_release`).

    A trial is dropped (with a note saying what it lacks and what it could still serve for) when it
    has no motion channel, or a decay shorter than three extremes would need.  Wave trials without a
    probe or heading are kept out of the forced-response comparison (the twin cannot be driven).
    """
    out, notes, weak = [], [], []
    for tr in trials:
        lam = _scale_ratio(tr.meta)
        if lam is not None:
            tr = froude_to_full_scale(tr, lam)
            notes.append(f"{tr.name}: model scale 1:{lam:g}, Froude-scaled to full scale (the twin's)")
        n0 = len(notes)
        t, pose = tr.t_s, tr.pose6
        if pose is not None:
            t, (pose,) = _clean_series(tr.t_s, [np.asarray(pose, float)], f"{tr.name} pose", notes)
        else:
            t = np.asarray(tr.t_s, float)
        imu = {}
        for p, (ti, f, w) in tr.imu.items():
            ti, (f, w) = _clean_series(ti, [np.asarray(f, float), np.asarray(w, float)], f"{tr.name} imu {p}", notes)
            imu[p] = (ti, f, w)
        probes = {}
        for p, (ti, xy, e) in tr.probes.items():
            ti, (e,) = _clean_series(ti, [np.asarray(e, float)], f"{tr.name} probe {p}", notes)
            probes[p] = (ti, xy, e)
        if pose is None and imu:
            t = next(iter(imu.values()))[0]
        tr2 = replace(tr, t_s=t, pose6=pose, imu=imu, probes=probes)
        dur = float(t[-1] - t[0]) if t.size > 1 else 0.0
        if pose is None and not imu:
            notes.append(f"{tr.name}: no pose and no IMU: nothing to compare (a probe-only record can still "
                         "give the sea state: vtwin operability)")
            continue
        if tr.kind == "decay":
            if pose is None and tr.initial_roll_rad is None:
                notes.append(f"{tr.name}: a decay without pose and without initial_roll_deg in /trial: the twin's "
                             "release state is unknown; left out (record /vessel/pose or state the initial heel)")
                continue
        else:
            if not probes or tr.heading_rad is None:
                what = "no wave probe" if not probes else "no wave heading in /trial"
                notes.append(f"{tr.name}: {what}: the twin cannot be driven by this trial's waves; left out of the "
                             "sample-by-sample comparison (its statistics can still be compared: vtwin monitor-offline)")
                weak.append(f"{tr.name} has {what}: its forced response was not compared")
                continue
            if dur < MIN_WAVE_RECORD_S:
                weak.append(f"{tr.name} lasts {dur:.0f} s (< {MIN_WAVE_RECORD_S:.0f} s): its transfer functions "
                            "rest on few spectral averages")
        if len(notes) > n0:
            weak.append(f"{tr.name}: defects repaired or cut (see notes)")
        out.append(tr2)
    # a clock that slipped in one run (data alone: the streams' lags against each other), then decays cut at
    # their release (a release is not a defect: no weak-conclusion line)
    out = correct_clock_slips(out, notes)
    out = [trim_at_release(tr, notes) if tr.kind == "decay" and tr.pose6 is not None else tr for tr in out]
    return out, notes, weak


def sindy_comparison(diag, trials: list, folds: list | None = None) -> dict:
    """PySINDy on the roll channel of the same trials, fitted on one fold, tested on the other.

    The physics-guided figure beside it is the improved twin's roll nrmse on the same test trials.
    Returns a JSON-able dict (``implied_effect``, ``equation``, ``nrmse_test``, ...); on failure a dict
    with ``error``.
    """
    from vtwin.diagnosis.sindy_baseline import RollSeries, sindy_roll_baseline

    by = {t.name: t for t in trials}
    series = {}
    for n, tr in by.items():
        if tr.pose6 is None or n not in diag.runs_before:
            continue
        run = diag.runs_before[n]
        forcing = None if tr.kind == "decay" else run.eta_origin
        series[n] = RollSeries(n, np.asarray(tr.t_s, float), tr.pose6[:, ROLL] - np.median(tr.pose6[:, ROLL]),
                               None if forcing is None else np.asarray(forcing, float),
                               "decay" if tr.kind == "decay" else "wave")
    if len(series) < 2:
        return {"error": "fewer than two trials with a recorded roll: no baseline"}
    names = sorted(series)
    if folds:
        train = [n for n in folds[0][0] if n in series]
        test = [n for n in folds[0][1] if n in series]
    else:
        train, test = names[::2], names[1::2]
    if not train or not test:
        train, test = names[::2], names[1::2]
    from vtwin.dynamics.response import natural_frequency

    run0 = next(iter(diag.runs_before.values()))
    wn = natural_frequency(run0.model, diag.database, ROLL) if diag.database is not None else None
    wn = wn if wn and math.isfinite(wn) else None
    try:
        res = sindy_roll_baseline([series[n] for n in train], [series[n] for n in test],
                                  twin_period_s=2 * math.pi / wn if wn else None)
    except VtwinError as e:
        return {"error": str(e), "train": train, "test": test}
    physics = {n: diag.fit_detail.get("per_trial_after", {}).get(f"{n}/roll") for n in test}
    return {"method": "PySINDy (STLSQ) on [phi, phidot] with polynomial terms to degree 3, |phidot| phidot and "
                      "the wave elevation as input; simulated from each test trial's start",
            "train": train, "test": test, "equation": res.equation,
            "coefficients": {k: float(v) for k, v in res.coefficients.items()},
            "implied_effect": res.implied_effect, "nrmse_train": res.nrmse_train, "nrmse_test": res.nrmse_test,
            "physics_guided_nrmse_test": physics, "physics_guided_effects": diag.selected_effects,
            "notes": list(res.notes), "fit_time_s": res.fit_time_s}


def _plots(diag, trials: list, out: Path) -> list:
    from vtwin.diagnosis import diagnose_plots as dp
    from vtwin.diagnosis.locate import recorded_channels
    from vtwin.signals.sysid import transfer_functions

    files = []
    files.append(dp.plot_error_bars(out / "error_per_channel.png", diag.fit_before, diag.fit_after,
                                    title="nrmse per channel (rms over trials): twin before and after"))
    by = {t.name: t for t in trials}
    trend = []
    for n, tr in by.items():
        rb, ra = diag.runs_before.get(n), diag.runs_after.get(n)
        if rb is None or ra is None:
            continue
        chans = recorded_channels(tr)
        ch = "roll" if "roll" in chans else next((c for c in chans if c.endswith("gyro_x")), None)
        if ch is None:
            continue
        t, y = chans[ch]
        yb, ya = rb.channel(ch, t), ra.channel(ch, t)
        safe = n.replace("/", "_").replace(" ", "_")
        scale = 180 / math.pi
        if tr.kind == "decay":
            files.append(dp.plot_decay(out / f"decay_{safe}.png", t, y, yb, ya, title=f"{n}: {ch}",
                                       ylabel=f"{ch} [deg{'/s' if 'gyro' in ch else ''}]", scale=scale))
            continue
        files.append(dp.plot_overlay(out / f"overlay_{safe}.png", t, y * scale, yb * scale, ya * scale,
                                     title=f"{n}: {ch} (last 300 s)", ylabel=f"{ch} [deg]", window_s=300.0))
        files.append(dp.plot_exceedance(out / f"exceedance_{safe}.png",
                                        {"recorded": y, "before": yb, "after": ya},
                                        title=f"{n}: {ch} amplitudes against Rayleigh"))
        eta = rb.eta_origin
        if eta is not None and t.size == eta.size and t.size >= 512:
            try:
                er, eb, ea = transfer_functions(t, eta, [y, yb, ya])
            except VtwinError:
                continue
            files.append(dp.plot_transfer(out / f"transfer_{safe}.png", er.omega_rad_s, er.H, eb.H, ea.H,
                                          coherence=er.coherence, title=f"{n}: {ch} per wave elevation",
                                          ylabel=f"{ch} [rad/m]"))
            hs = tr.meta.get("hs_m") or 4 * float(np.std(eta))
            k = int(np.argmax(np.abs(er.H) * (er.coherence > 0.6)))
            trend.append((float(hs), abs(er.H[k]), abs(np.interp(er.omega_rad_s[k], eb.omega_rad_s, np.abs(eb.H))),
                          abs(np.interp(er.omega_rad_s[k], ea.omega_rad_s, np.abs(ea.H)))))
    if len(trend) >= 2:
        trend.sort()
        x, r, b, a = (np.array(v) for v in zip(*trend))
        files.append(dp.plot_amplitude_trend(out / "roll_gain_vs_hs.png", x, r, b, a, xlabel="Hs [m]",
                                             ylabel="peak roll gain [rad/m]",
                                             title="resonant roll per unit wave against the sea state"))
    return files


def write_outputs(diag, trials: list, out_dir, *, twin_label: str, sindy: dict | None = None,
                  plots: bool = True, extra_notes: list | None = None) -> dict:
    """Write report.json, the improved vessel file and the plots into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    twin_path = None
    if diag.selected:
        if twin_label.endswith((".yaml", ".yml")):
            name = Path(twin_label).stem
        else:  # a label ("vessel file carried by the recordings"): the file's own name, no spaces
            name = str(diag.updated_doc.get("name") or "twin").replace(" ", "_").replace("/", "_")
            if twin_label.replace("_", "").isalnum():
                name = twin_label
        twin_path = out / f"{name}_diagnosed.yaml"
        doc = json.loads(json.dumps(diag.updated_doc))
        header = (f"# written by vtwin diagnose: {twin_label} with {', '.join(diag.selected_effects)} added\n"
                  f"# ({'; '.join(c.label + ': ' + json.dumps(json_safe(c.parameters)) for c in diag.selected)})\n")
        twin_path.write_text(header + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    report = diag.to_report(updated_twin=str(twin_path) if twin_path else None)
    report["twin"] = twin_label
    report["trials"] = [t.name for t in trials]
    if sindy is not None:
        report["baseline_sindy"] = json_safe(sindy)
    if extra_notes:
        report["notes"] = list(extra_notes) + report["notes"]
    files = []
    if plots:
        try:
            files = _plots(diag, trials, out / "plots")
        except VtwinError as e:
            report["notes"].append(f"plots: {e}")
    report["plots"] = [str(p) for p in files]
    path = out / "report.json"
    path.write_text(json.dumps(json_safe(report), indent=1), encoding="utf-8")
    return {"report": path, "updated_twin": twin_path, "plots": files}
