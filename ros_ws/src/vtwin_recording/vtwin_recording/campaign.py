"""Concealed-effect test campaigns written as recordings: the adapter of :mod:`vtwin.diagnosis.campaign`.

The physics (the truth vessel of a case, its trials, what the instruments log) is the core's
:mod:`vtwin.diagnosis.campaign`; this module writes each trial as a ``recording/1`` rosbag2 recording
(:class:`vtwin_recording.recording.RecordingWriter`) under ``<out>/<dir>/<trial>/``, with the **twin's** vessel
file on ``/vessel/description``, and the truth of each case to ``<out>/<dir>.truth.json``, outside the
case's directory, with a README saying that the diagnosis must never read it.  Generation is
deterministic: the same case, seed and mode give byte-identical recordings.
"""

from __future__ import annotations

import json
import logging
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from vtwin.diagnosis.campaign import (
    CAMPAIGNS, EFFECTS, PROBE, TRUTH_SCHEMA, TRUTH_SUFFIX, CampaignError, CampaignSpec, Case, SensorModel, Trial,
    TruthSetup, default_cases, measure_trial, simulate_trial, trial_seed, truth_database, truth_facts, truth_setup
)

from vtwin_recording.recording import RecordingWriter

__all__ = [
    "EFFECTS", "CampaignError", "SensorModel", "CampaignSpec", "Trial", "Case", "TruthSetup", "CaseResult",
    "default_cases", "truth_setup", "truth_database", "simulate_trial", "generate_case", "generate_campaign",
    "write_readme", "TRUTH_SUFFIX", "PROBE", "CAMPAIGNS",
]

LOG = logging.getLogger(__name__)
_CHUNK = 8192  # samples per write_chunk


def _write_trial(path: Path, setup: TruthSetup, trial: Trial, sensor: SensorModel, biases: dict,
                 rng: np.random.Generator, *, compress: bool, overwrite: bool) -> dict:
    m = measure_trial(setup, trial, sensor, biases, rng)
    with RecordingWriter(path, vessel_yaml=setup.twin.text, trial=trial.message(sensor.rate_hz), points=m.points,
                         probes=m.probe_xy, overwrite=overwrite, compress=compress) as w:
        for s in range(0, m.t_s.size, _CHUNK):
            sl = slice(s, min(m.t_s.size, s + _CHUNK))
            w.write_chunk(m.t_s[sl], pose6=m.pose6[sl], twist6=m.twist6[sl],
                          imu={p: (f[sl], g[sl]) for p, (f, g) in m.imu.items()},
                          probes={p: e[sl] for p, e in m.probes.items()})
    return m.info


@dataclass
class CaseResult:
    """What :func:`generate_case` wrote."""

    case: str
    case_dir: Path
    truth_path: Path
    recordings: list  # of Path, in trial order
    wall_s: float


def _clear_case_dir(path: Path, overwrite: bool):
    if not path.exists():
        return
    if not overwrite:
        raise CampaignError(f"{path} exists already: pass overwrite=True (--overwrite) to regenerate it")
    foreign = [e.name for e in path.iterdir() if not (e.is_dir() and (e / "metadata.yaml").exists())]
    if foreign:
        raise CampaignError(f"{path} holds more than recordings ({', '.join(sorted(foreign)[:3])}): "
                            "refusing to delete it; choose another output directory")
    shutil.rmtree(path)


def generate_case(case: Case, out_dir, *, quick: bool = False, seed: int = 0, trials: list[str] | None = None,
                  overwrite: bool = False, compress: bool | None = None, setup: TruthSetup | None = None,
                  log: Callable[[str], None] | None = None) -> CaseResult:
    """Write the recordings of one case and its truth file.

    Parameters
    ----------
    case : the case
    out_dir : campaign directory; writes ``out_dir/<case.id>/<trial>/`` and ``out_dir/<case.id>.truth.json``
    quick : short trials (seconds of wall time; for tests)
    seed : campaign seed of the sensor noise and biases (the waves' seeds are fixed per trial, the same
        for every case of a vessel, so cases differ only by their effect and their sensors' draws)
    trials : names of the trials to write (default all)
    overwrite : replace an existing case directory (only if it holds nothing but recordings)
    compress : zstd-compress the MCAP chunks (default: in full mode)
    setup : a prepared :func:`truth_setup` of the case
    """
    t_start = time.perf_counter()
    setup = setup or truth_setup(case)
    sensor = case.sensor
    all_trials = case.spec().trials(setup.roll_period_s, quick=quick)
    if trials is not None:
        names = [t.name for t in all_trials]
        unknown = [n for n in trials if n not in names]
        if unknown:
            raise CampaignError(f"case {case.id}: unknown trials {unknown}; the campaign has {', '.join(names)}")
        all_trials = [t for t in all_trials if t.name in trials]
    out_dir = Path(out_dir)
    case_dir = out_dir / case.directory
    _clear_case_dir(case_dir, overwrite)
    case_dir.mkdir(parents=True)
    compress = (not quick) if compress is None else bool(compress)
    points = list(setup.twin.points)
    biases = sensor.draw_biases(np.random.default_rng(trial_seed(seed, case.id, 0)), points, [PROBE])
    paths, runs = [], {}
    index = {t.name: k for k, t in enumerate(case.spec().trials(setup.roll_period_s, quick=quick))}
    for tr in all_trials:
        t0 = time.perf_counter()
        rng = np.random.default_rng(trial_seed(seed, case.id, 1, index[tr.name]))
        runs[tr.name] = _write_trial(case_dir / tr.name, setup, tr, sensor, biases, rng, compress=compress,
                                     overwrite=False)
        paths.append(case_dir / tr.name)
        if log:
            log(f"  {case.id}/{tr.name}: {tr.duration_s:g} s in {time.perf_counter() - t0:.1f} s")
    truth = {
        "schema": TRUTH_SCHEMA,
        "warning": "THE ANSWER. The diagnosis tool must never read this file (bags/concealed/README.md).",
        "case": case.id, "vessel": setup.twin.name, "effect": case.effect, "summary": case.summary,
        "parameters": case.parameters, "truth_simulation_options": setup.options, "channel_delays_s": setup.delays,
        "derived": truth_facts(setup, all_trials),
        "sensor": {"model": asdict(sensor), "biases": biases,
                   "noise_seed": trial_seed(seed, case.id, 1), "bias_seed": trial_seed(seed, case.id, 0)},
        "generator": {"module": "vtwin_recording.campaign", "seed": int(seed), "quick": bool(quick),
                      "twin_database_key": setup.twin_database_key,
                      "truth_database": ("twin's" if setup.truth_ds is setup.twin_ds else
                                         "twin's moved to the truth CoG (vtwin.hydro.hydrodb.transformed)")},
        "trials": [{"name": t.name, "recording": f"{case.directory}/{t.name}", **t.message(sensor.rate_hz),
                    "truth_run": runs[t.name]} for t in all_trials],
        "truth_vessel_yaml": setup.truth.text,
    }
    truth_path = out_dir / f"{case.directory}{TRUTH_SUFFIX}"
    truth_path.write_text(json.dumps(truth, indent=1, default=_json_default, allow_nan=False) + "\n")
    return CaseResult(case.id, case_dir, truth_path, paths, time.perf_counter() - t_start)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


README = """\
# bags/concealed/ -- concealed-effect campaigns (issue 5, "Proof on concealed-effect data")

Generated by `python scripts/make_concealed_bags.py` (`vtwin_recording.campaign`); deterministic: the same
seed and mode give byte-identical recordings. Regenerate with `--overwrite`; `--quick` writes short trials.

## THE RULE
`<dir>.truth.json` holds the answer: the concealed effect, its parameters, the sensor biases and the
truth's vessel file. **The diagnosis tool (`vtwin diagnose`) must never read a `*.truth.json` file, nor
anything outside the recording directories it is given, nor infer anything from directory names.**
Case directories are named `<vessel>_<crc32 of the case id>` so that they do not name the effect.
Give it `--twin <reference vessel> --recorded <dir>/<trial> ...` only; tests compare its report with the
truth file afterwards.

## Layout
- `<dir>/<trial>/`: one `recording/1` rosbag2 directory per trial (metadata.yaml + .mcap):
  `decay_roll_<a>deg` (calm water, t = 0 at the release from the held heel), `white_noise_hs<Hs>`
  (trapezoid spectrum, `001_...` section 2.4 at full scale), `irregular_hs<Hs>` (JONSWAP); beam seas.
  `/vessel/description` is the twin's (reference) vessel file, unchanged; the wave probe `origin` is at
  the hydro-frame origin (above the mean CoG). Wave trials start after the waves have settled.
- `<dir>.truth.json`: the truth (see THE RULE), with the case id and effect.

## What a recording holds
The truth vessel's motions (vtwin time-domain twin with the concealed effect) as instruments would log
them: full scale, every topic at one sample rate, white noise on every channel (IMU accelerometer
0.01 m/s^2, gyro 1e-4 rad/s, pose angles 0.01 deg, pose position 0.01 m, probe 5 mm, 1-sigma) and a
constant bias per sensor axis for the whole campaign. The exact figures are in the truth files.
"""


def write_readme(out_dir) -> Path:
    """Write the campaign directory's README (the rule: never read the truth files)."""
    p = Path(out_dir) / "README.md"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(README)
    return p


def generate_campaign(out_dir, *, cases: list[str] | None = None, quick: bool = False, seed: int = 0,
                      overwrite: bool = False, log: Callable[[str], None] | None = None) -> list[CaseResult]:
    """Write the README and every case of :func:`default_cases` (or those named) under ``out_dir``."""
    known = default_cases()
    names = list(known) if cases is None else list(cases)
    unknown = [n for n in names if n not in known]
    if unknown:
        raise CampaignError(f"unknown cases {unknown}; known: {', '.join(known)}")
    write_readme(out_dir)
    out = []
    for n in names:
        r = generate_case(known[n], out_dir, quick=quick, seed=seed, overwrite=overwrite, log=log)
        if log:
            log(f"{n}: {len(r.recordings)} recordings in {r.wall_s:.1f} s")
        out.append(r)
    return out
