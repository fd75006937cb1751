"""``vtwin diagnose``: find the physics the twin left out, from recordings (the adapter).

Reads ``recording/1`` rosbag2 recordings (directories or bare .mcap files, or directories that hold
several), turns them into :class:`vtwin.diagnosis.locate.TrialData`, runs :func:`vtwin.diagnosis.diagnose.diagnose`,
the PySINDy baseline, and writes ``OUTDIR/report.json``, the improved vessel file, plots and
``OUTDIR/diagnosis.rrd`` (recording, twin before and twin after on one timeline).

The twin is ``--twin`` (a built-in vessel name or a vessel file); without it, the vessel file the
recordings carry on ``/vessel/description`` (all must carry the same one).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from vtwin.base.errors import VtwinError

from vtwin_recording.recording import RecordingError, read_recording
from vtwin.cli import guard_numbers

__all__ = ["main", "find_recordings", "load_trials"]


class DiagnoseInputError(VtwinError):
    """The command line or its inputs cannot be used."""


def _is_recording(p: Path) -> bool:
    return (p.is_dir() and (p / "metadata.yaml").exists()) or (p.is_file() and p.suffix == ".mcap")


def find_recordings(paths) -> list[Path]:
    """Recordings named by the arguments: a recording itself, or a directory holding recordings."""
    out = []
    for a in paths:
        p = Path(a)
        if not p.exists():
            raise DiagnoseInputError(f"{p}: no such file or directory")
        if _is_recording(p):
            out.append(p)
            continue
        subs = sorted(q for q in p.iterdir() if _is_recording(q)) if p.is_dir() else []
        if not subs:
            raise DiagnoseInputError(f"{p}: neither a recording (rosbag2 directory with metadata.yaml, or an .mcap "
                                     "file) nor a directory holding recordings")
        out += subs
    return out


def load_trials(paths) -> tuple[list, list, str | None]:
    """(trials, notes, vessel YAML the recordings carry or None)."""
    from vtwin.diagnosis.locate import trial_from_recording

    trials, notes, texts = [], [], set()
    names = set()
    for p in find_recordings(paths):
        try:
            rec = read_recording(p)
        except RecordingError as e:
            notes.append(f"{p}: not read: {e}")
            continue
        for topic, d in (rec.defects or {}).items():
            notes.append(f"{p.name} {topic}: recording defects {d}")
        name = str((rec.trial or {}).get("trial") or p.stem)
        if name in names:
            name = f"{p.parent.name}/{name}"
        names.add(name)
        try:
            trials.append(trial_from_recording(rec, name=name))
        except VtwinError as e:
            notes.append(f"{p}: left out: {e}")
            continue
        if rec.vessel_yaml:
            texts.add(rec.vessel_yaml)
    return trials, notes, (texts.pop() if len(texts) == 1 else None)


def _twin_doc(twin: str | None, carried: str | None):
    from vtwin.hydro.vessel import load_vessel

    if twin:
        v = load_vessel(twin)
        return yaml.safe_load(v.text), (v.path.parent if v.path else None), twin
    if carried is None:
        raise DiagnoseInputError("no --twin given and the recordings do not all carry the same /vessel/description: "
                                 "pass --twin VESSEL_OR_FILE")
    return yaml.safe_load(carried), None, "vessel file carried by the recordings"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="vtwin diagnose",
        description="locate where recordings and the twin differ, name the physics the twin left out, fit it and "
                    "show the fit improve (docs/diagnose.md)")
    p.add_argument("--twin", help="built-in vessel name or vessel file (default: the one the recordings carry)")
    p.add_argument("--recorded", nargs="+", required=True, metavar="DIR",
                   help="recordings (rosbag2 directories or .mcap files), or directories holding them")
    p.add_argument("--out", required=True, help="output directory (report.json, improved vessel file, plots, .rrd)")
    p.add_argument("--effects", default=None,
                   help="comma-separated effect ids to consider (default: the whole library)")
    p.add_argument("--max-effects", type=int, default=2, help="at most this many effects added (default 2)")
    p.add_argument("--jobs", type=int, default=1,
                   help="trials and hypotheses evaluated side by side in this many processes (0: one per core; "
                        "default 1)")
    p.add_argument("--min-score", type=float, default=0.2,
                   help="share of the held-out misfit an effect must remove to be kept (default 0.2)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-rrd", action="store_true", help="skip the .rrd file")
    p.add_argument("--rrd-rate-hz", type=float, default=5.0,
                   help="samples per second kept in the .rrd (default 5: wave-frequency motions stay resolved; "
                        "a 30 min campaign at 20 Hz is ~400 MB, at 5 Hz ~100 MB)")
    p.add_argument("--no-baseline", action="store_true", help="skip the PySINDy baseline")
    p.add_argument("--quiet", action="store_true")
    guard_numbers(p, command="diagnose")
    a = p.parse_args(argv)
    say = (lambda s: None) if a.quiet else (lambda s: print(f"vtwin diagnose: {s}", flush=True))
    try:
        return _run(a, say)
    except VtwinError as e:
        print(f"vtwin diagnose: error: {e}", file=sys.stderr)
        return 2


def _run(a, say) -> int:
    from vtwin.diagnosis.diagnose import DiagnoseOptions, diagnose
    from vtwin.diagnosis.diagnose_report import prepare_trials, sindy_comparison, write_outputs
    from vtwin.diagnosis.effects import EFFECT_IDS

    t0 = time.perf_counter()
    trials, notes, carried = load_trials(a.recorded)
    if not trials:
        raise DiagnoseInputError("no usable recording: " + "; ".join(notes[:5]))
    doc, base_dir, label = _twin_doc(a.twin, carried)
    trials, pnotes, weak = prepare_trials(trials)
    notes += pnotes
    if not trials:
        raise DiagnoseInputError("no trial the twin can be compared with: " + "; ".join(pnotes[:5]))
    say(f"{len(trials)} trials read ({time.perf_counter() - t0:.1f} s): {', '.join(t.name for t in trials)}")
    effects = tuple(e for e in EFFECT_IDS if e != "none")
    if a.effects:
        effects = tuple(e.strip() for e in a.effects.split(",") if e.strip())
        bad = [e for e in effects if e not in EFFECT_IDS]
        if bad:
            raise DiagnoseInputError(f"--effects: unknown {bad}; use {', '.join(EFFECT_IDS)}")
    if a.jobs < 0:
        raise DiagnoseInputError(f"--jobs must be 0 (one per core) or more, got {a.jobs}")
    opts = DiagnoseOptions(max_effects=a.max_effects, min_score=a.min_score, effects=effects, jobs=a.jobs)
    diag = diagnose(doc, trials, base_dir=base_dir, options=opts, progress=say)
    diag.weak[:0] = weak
    sindy = None
    if not a.no_baseline:
        say("PySINDy baseline on the roll channel")
        sindy = sindy_comparison(diag, trials, diag.folds)
    paths = write_outputs(diag, trials, a.out, twin_label=label, sindy=sindy, plots=not a.no_plots,
                          extra_notes=notes)
    if not a.no_rrd:
        from vtwin_viewer.diagnose_rrd import write_diagnosis_rrd
        from vtwin.diagnosis.locate import recorded_channels

        runs = {}
        for tr in trials:
            if tr.name not in diag.runs_before:
                continue
            rb, ra = diag.runs_before[tr.name], diag.runs_after[tr.name]
            series = {"recorded": {}, "before": {}, "after": {}}
            for c, (t, y) in recorded_channels(tr).items():
                t, y = np.asarray(t, float), np.asarray(y, float)
                if t.size > 1 and a.rrd_rate_hz > 0:
                    k = max(1, int(round(1.0 / (a.rrd_rate_hz * float(np.median(np.diff(t)))))))
                    t, y = t[::k], y[::k]
                try:
                    series["before"][c] = (t, rb.channel(c, t))
                    series["after"][c] = (t, ra.channel(c, t))
                except VtwinError:
                    continue
                series["recorded"][c] = (t, y)
            runs[tr.name] = series
        rrd = write_diagnosis_rrd(Path(a.out) / "diagnosis.rrd", runs, summary=diag.explanation)
        paths["rrd"] = rrd
    rep = json.loads(Path(paths["report"]).read_text())
    print(f"selected effects: {', '.join(rep['selected_effects']) or 'none (nothing missing)'}")
    print(rep["explanation"])
    fb, fa = rep["fit"]["before"], rep["fit"]["after"]
    if rep["selected_effects"]:
        worst = sorted(fb, key=lambda c: -(fb[c] or 0))[:8]
        print("nrmse before -> after (worst channels before):")
        for c in worst:
            print(f"  {c:44s} {fb[c]:.4f} -> {fa.get(c, float('nan')):.4f}")
    if sindy and "implied_effect" in sindy:
        print(f"PySINDy baseline: implies {sindy['implied_effect']}; test nrmse "
              + ", ".join(f"{k} {v:.3f}" if v is not None else f"{k} -" for k, v in sindy["nrmse_test"].items()))
    print(f"wrote {paths['report']}" + (f", {paths['updated_twin']}" if paths.get("updated_twin") else "")
          + (f", {paths['rrd']}" if paths.get("rrd") else "") + f" ({time.perf_counter() - t0:.0f} s)")
    return 0
