"""Benchmark of ``vtwin diagnose`` on a campaign of 3-hour full-scale trials (issue 5: within 2 minutes).

Setup: the concealed ``wtiv_gm_error`` case (KG 0.5 m higher than the file) with its wave trials
lengthened to 3 h (10,800 s recorded, 20 Hz, pose + twist + 6 IMUs + probe): three roll decays, a
white-noise test and irregular seas at three Hs.  Generated once into a temporary directory.

Timed, in the same process:
  1. the diagnosis (``vtwin.diagnosis.diagnose.diagnose``: locate, all hypotheses, cross-validation, fits,
     before/after) on the trials already in memory;
  2. reading the recordings (``vtwin_recording.recording.read_recording``) and preparing them;
  3. the baseline: one replay of the twin on every trial (``vtwin.diagnosis.locate.replay_twin``), the least any
     sample-by-sample comparison must do.  Reported as the ratio diagnosis / baseline.
The report.json, plots and .rrd of the CLI are not included (the .rrd of 3 h trials alone is
~0.5 GB; ``vtwin_viewer.diagnose_rrd`` measured ~5 s for 3 h x 40 channels x 3 series).

Usage: python benchmarks/diagnose.py [--hours H] [--save]   (--save writes results/diagnose.json/.txt)
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import yaml

from vtwin.diagnosis.diagnose import DiagnoseOptions, diagnose
from vtwin.diagnosis.diagnose_report import prepare_trials
from vtwin.diagnosis.locate import replay_twin, trial_from_recording
from vtwin.hydro.model import build_model, load_database
from vtwin.hydro.vessel import load_vessel

from vtwin_recording.campaign import CAMPAIGNS, default_cases, generate_case
from vtwin_recording.recording import read_recording

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

OUT = Path(__file__).resolve().parent / "results"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hours", type=float, default=3.0)
    ap.add_argument("--save", action="store_true")
    ap.add_argument("--progress", action="store_true", help="print the diagnosis' steps as they end")
    ap.add_argument("--jobs", type=int, default=1, help="DiagnoseOptions.jobs (default 1, the CLI's)")
    a = ap.parse_args(argv)
    case = default_cases()["wtiv_gm_error"]
    case = replace(case, campaign=replace(CAMPAIGNS["wtiv"], wave_duration_s=3600.0 * a.hours))
    with tempfile.TemporaryDirectory(prefix="vt_bench_diag_") as tmp:
        t0 = time.perf_counter()
        res = generate_case(case, tmp)
        t_gen = time.perf_counter() - t0
        t0 = time.perf_counter()
        trials = [trial_from_recording(read_recording(p)) for p in res.recordings]
        trials, _, _ = prepare_trials(trials)
        t_read = time.perf_counter() - t0
    v = load_vessel("wtiv")
    m = build_model(v)
    ds = load_database(m, build=False)
    replay_twin(m, ds, trials[0])  # the radiation fit, cached per process: not part of either timing
    t0 = time.perf_counter()
    for tr in trials:
        replay_twin(m, ds, tr)
    t_base = time.perf_counter() - t0
    t0 = time.perf_counter()
    d = diagnose(yaml.safe_load(v.text), trials, base_dir=v.path.parent, options=DiagnoseOptions(jobs=a.jobs),
                 progress=(lambda line: print(f"  {time.perf_counter() - t0:6.1f} s  {line}", flush=True)) if a.progress else None)
    t_diag = time.perf_counter() - t0
    out = {"machine": machine(), "jobs": a.jobs, "hours_per_wave_trial": a.hours, "trials": [t.name for t in trials],
           "samples": int(sum(t.t_s.size for t in trials)), "generate_s": t_gen, "read_and_prepare_s": t_read,
           "baseline_one_replay_of_every_trial_s": t_base, "diagnose_s": t_diag, "ratio_diagnose_to_baseline":
           t_diag / t_base, "read_plus_diagnose_s": t_read + t_diag, "selected": d.selected_effects,
           "replays": d.timings.get("replays"), "target_s": 120.0}
    text = "\n".join([
        f"vtwin diagnose on a campaign of {len(trials)} trials (wave trials {a.hours:g} h at 20 Hz; "
        f"{out['samples']} pose samples), case wtiv_gm_error",
        f"machine: {out['machine']}",
        f"read + prepare recordings: {t_read:.1f} s",
        f"baseline (one twin replay of every trial): {t_base:.1f} s",
        f"diagnosis ({a.jobs} worker{'s' * (a.jobs != 1)}): {t_diag:.1f} s = {t_diag / t_base:.1f} x baseline "
        f"({d.timings.get('replays')} replays); "
        f"selected {d.selected_effects}",
        f"read + diagnosis: {t_read + t_diag:.1f} s (target 120 s)",
    ])
    print(text)
    if a.save:
        OUT.mkdir(exist_ok=True)
        (OUT / "diagnose.json").write_text(json.dumps(out, indent=1, default=str))
        (OUT / "diagnose.txt").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
