"""Benchmark of the time-domain twin (issue 3): real-time factors and ratios, in one process.

A 3-hour full-scale JONSWAP sea, 6 DOF, dt = 0.1 s (108,000 steps):
  1. linear, state-space radiation, FFT wave forcing;
  2. the same with direct-convolution radiation (the reference; run for a shorter record and
     reported as a real-time factor, which does not depend on the record length);
  3. nonlinear hydrostatics + Froude-Krylov on the dual_draft reference mesh (3 m panels);
  4. memory: peak traced allocation of a 1 h and a 3 h linear run streaming to a sink (keep=False)
     -- flat means the 3 h peak is not 3x the 1 h one;
  5. issue 17: the nonlinear step's profile (stages of the kernel timed on the poses of a run, counts
     per call), its accuracy against the plain numpy reference at the validation page's sea states
     (beside the same figures for the kernel before the change, loaded from git), and the real-time
     factors of the command (median of 5; at 180 and 135 deg median of 3), a diagnose-style replay
     and the live simulator core, for this tree and for the tree before the change
     (``--baseline-rev``, extracted with ``git archive``) in the same run
     (benchmarks/_nonlinear_probe.py in a subprocess per tree).
Numba compilation is excluded (a warm-up run first).  Writes benchmarks/results/timedomain.json
and .txt.  Usage: python benchmarks/timedomain.py [--quick] [--baseline-rev REV | --no-baseline]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np


from vtwin.hydro.model import build_model, load_database
from vtwin.signals.spectra import jonswap
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin
from vtwin.hydro.waves import WaveField

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

OUT = Path(__file__).resolve().parent / "results"
ROOT = Path(__file__).resolve().parents[1]
BASELINE_REV = "c44bbb3"  # main before issue 17 (the nonlinear kernel and forcing as they were)


def sea(twin, hs, tp, heading_deg, *, duration, method, n=200, seed=1):
    ds = twin.ds
    return WaveField.from_spectrum(lambda w: jonswap(w, hs, tp, 3.3), math.radians(heading_deg), seed=seed,
                                   omega_min=float(ds.omega.min()), omega_max=float(ds.omega.max()),
                                   method=method, n_components=n, duration_s=duration)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="30 min instead of 3 h (smoke test)")
    ap.add_argument("--baseline-rev", default=BASELINE_REV, help="git revision of the tree before the change")
    ap.add_argument("--no-baseline", action="store_true", help="skip the baseline tree (no git checkout here)")
    ap.add_argument("--runs", type=int, default=5, help="command runs per tree (median)")
    args = ap.parse_args(argv)
    dur = 1800.0 if args.quick else 3 * 3600.0
    dt = 0.1
    results = {"machine": machine(), "duration_s": dur, "dt_s": dt, "steps": int(round(dur / dt))}
    lines = [f"time-domain benchmark: {dur:.0f} s at dt {dt} s ({results['steps']} steps); {results['machine']}"]

    # ---- 1, 2: linear on wtiv
    m = build_model("wtiv")
    tw = TimeDomainTwin(m, load_database(m, build=False))
    _ = tw.radiation  # fit outside the timing
    warm = sea(tw, 2.0, 8.5, 135, duration=60, method="fft")
    tw.simulate(warm, SimulationOptions(duration_s=60, dt_s=dt))
    tw.simulate(warm, SimulationOptions(duration_s=20, dt_s=dt, radiation="convolution"))
    waves = sea(tw, 2.0, 8.5, 135, duration=dur, method="fft")
    t0 = time.perf_counter()
    lin = tw.simulate(waves, SimulationOptions(duration_s=dur, dt_s=dt, ramp_s=60))
    w_lin = time.perf_counter() - t0
    conv_dur = min(dur, 1200.0)
    waves_c = sea(tw, 2.0, 8.5, 135, duration=conv_dur, method="fft")
    t0 = time.perf_counter()
    tw.simulate(waves_c, SimulationOptions(duration_s=conv_dur, dt_s=dt, radiation="convolution", ramp_s=60))
    w_conv = time.perf_counter() - t0
    rtf_lin, rtf_conv = dur / w_lin, conv_dur / w_conv
    results["linear_state_space"] = {"vessel": "wtiv", "wall_s": w_lin, "real_time_factor": rtf_lin,
                                     "radiation_states": lin.info["radiation_states"],
                                     "wave_components": lin.info["wave_components"]}
    results["linear_convolution"] = {"vessel": "wtiv", "record_s": conv_dur, "wall_s": w_conv,
                                     "real_time_factor": rtf_conv}
    results["ratio_state_space_over_convolution"] = rtf_lin / rtf_conv
    lines.append(f"linear, state space ({lin.info['radiation_states']} states, {lin.info['wave_components']} "
                 f"FFT components): {w_lin:.2f} s wall, real-time factor {rtf_lin:,.0f}")
    lines.append(f"linear, direct convolution ({conv_dur:.0f} s record): real-time factor {rtf_conv:,.0f} "
                 f"-> state space is {rtf_lin / rtf_conv:.0f}x faster")

    # ---- 3: nonlinear on dual_draft
    from vtwin.hydro.nonlinear import NonlinearHydro

    md = build_model("dual_draft")
    td = TimeDomainTwin(md, load_database(md, build=False))
    _ = td.radiation
    wn = sea(td, 4.5, 8.5, 90, duration=dur, method="jittered", n=200)
    nl = NonlinearHydro(md, omega=wn.omega, amplitude=wn.amplitude, heading=wn.heading)
    td.simulate(wn, SimulationOptions(duration_s=30, dt_s=dt, nonlinear=True), nonlinear_model=nl)
    t0 = time.perf_counter()
    res_nl = td.simulate(wn, SimulationOptions(duration_s=dur, dt_s=dt, nonlinear=True, ramp_s=60),
                         nonlinear_model=nl)
    w_nl = time.perf_counter() - t0
    # the same sea, linear, for the ratio
    t0 = time.perf_counter()
    td.simulate(wn, SimulationOptions(duration_s=dur, dt_s=dt, ramp_s=60))
    w_nl_lin = time.perf_counter() - t0
    results["nonlinear"] = {"vessel": "dual_draft", "triangles": int(nl.nb_triangles),
                            "band_triangles": int(nl.nb_band), "wave_components": wn.n, "wall_s": w_nl,
                            "real_time_factor": dur / w_nl, "fallbacks": res_nl.info.get("nonlinear_fallbacks"),
                            "linear_same_sea_wall_s": w_nl_lin, "ratio_nonlinear_over_linear_wall": w_nl / w_nl_lin,
                            "ratio_over_convolution_rtf": (dur / w_nl) / rtf_conv}
    lines.append(f"nonlinear (dual_draft, {nl.nb_triangles} triangles, {nl.nb_band} in the waterline band, "
                 f"{wn.n} components): {w_nl:.2f} s wall, real-time factor {dur / w_nl:,.0f} "
                 f"({w_nl / w_nl_lin:.1f}x the linear run of the same sea; {(dur / w_nl) / rtf_conv:.1f}x the "
                 "convolution reference's real-time factor)")

    # ---- 4: memory
    peaks = {}
    for hours in (1.0, 3.0) if not args.quick else (0.25, 0.5):
        d = hours * 3600
        wv = sea(tw, 2.0, 8.5, 135, duration=d, method="jittered", n=200)
        count = [0]

        def sink(chunk):
            count[0] += chunk["t"].size

        tracemalloc.start()
        tw.simulate(wv, SimulationOptions(duration_s=d, dt_s=dt), sink=sink, keep=False)
        peaks[hours] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    h = sorted(peaks)
    results["memory_peak_bytes"] = {f"{k:g}h": v for k, v in peaks.items()}
    results["memory_ratio_long_over_short"] = peaks[h[1]] / peaks[h[0]]
    lines.append(f"memory (streaming, keep=False): peak {peaks[h[0]] / 1e6:.1f} MB for {h[0]:g} h, "
                 f"{peaks[h[1]] / 1e6:.1f} MB for {h[1]:g} h (ratio {peaks[h[1]] / peaks[h[0]]:.2f} for "
                 f"{h[1] / h[0]:.0f}x the duration)")
    # ---- 5: issue 17
    base_dir = None
    if not args.no_baseline:
        base_dir = _baseline_tree(args.baseline_rev)
        if base_dir is None:
            lines.append(f"baseline {args.baseline_rev}: not available (no git history here): figures of this tree only")
    results["nonlinear_profile"] = prof = _profile(md)
    lines += _profile_lines(prof)
    results["nonlinear_accuracy"] = acc = _accuracy(md, base_dir)
    lines += _accuracy_lines(acc)
    trees = {"this tree": None}
    if base_dir is not None:
        trees = {f"before ({args.baseline_rev})": base_dir, "this tree": None}
    rtf = {}
    for label, d in trees.items():
        rtf[label] = _probe(d, args.runs)
    results["nonlinear_users_rtf"] = rtf
    lines += _rtf_lines(rtf)
    OUT.mkdir(exist_ok=True)
    (OUT / "timedomain.json").write_text(json.dumps(results, indent=1))
    (OUT / "timedomain.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


# ----------------------------------------------------------------------------- issue 17 helpers
def _baseline_tree(rev):
    """The vtwin package at ``rev`` in a temporary directory (git archive), or None without git history."""
    d = Path(tempfile.mkdtemp(prefix="vt_baseline_"))
    try:
        arch = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "ros_ws/src/vtwin"], capture_output=True,
                              check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(d)], input=arch, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return d / "ros_ws" / "src" / "vtwin"


def _validation_seas(md, ds):
    """The time-domain validation page's dual_draft seas (its first seed), by the page's own function."""
    from vtwin.pages.validation_td import DD_FIG10_SEEDS, DD_HS_FIG10, dd_sea

    return {hs: dd_sea(hs, DD_FIG10_SEEDS[0], float(ds.omega.min()), float(ds.omega.max())) for hs in DD_HS_FIG10}


def _run_poses(td, wf, nl, n, dur=900.0):
    """(x6, phasors) at n instants of a nonlinear run of this sea (after its 60 s ramp)."""
    from vtwin.dynamics.timedomain import wave_ramp

    res = td.simulate(wf, SimulationOptions(duration_s=dur, dt_s=0.1, nonlinear=True, ramp_s=60.0),
                      nonlinear_model=nl)
    idx = np.linspace(np.searchsorted(res.t, 120.0), res.t.size - 1, n).astype(int)
    ramp = wave_ramp(res.t[idx] - res.t[0], 60.0)
    Z = np.array([wf.phasors(t) for t in res.t[idx]]) * ramp[:, None]
    return np.ascontiguousarray(res.x[idx]), Z


def _profile(md):
    """Stages of nl_force_kernel timed (best of 3) on the poses of the command's run, and counts per call."""
    from numba import njit

    from vtwin.hydro import nonlinear as N
    from vtwin.dynamics.live import waves_for
    from vtwin.base.sea_state import SeaStateSetting

    ds = load_database(md, build=False)
    td = TimeDomainTwin(md, ds)
    sea = SeaStateSetting(kind="irregular", hs_m=4.5, tp_s=8.5, gamma=3.3, heading_deg=90, seed=1, n_components=200)
    wf, _ = waves_for(md, ds, sea, method="jittered", duration_s=3600.0).band_limited(
        float(ds.omega.min()), float(ds.omega.max()))
    nl = N.NonlinearHydro(md, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
    X, Z = _run_poses(td, wf, nl, 2000)
    Z = np.ascontiguousarray(Z, dtype=complex)

    @njit(_nrt=False)  # as the time-domain loop calls it (no reference counting of the kernel's arrays)
    def drive(X, Z, out, counters, args):
        for k in range(X.shape[0]):
            N.nl_force_kernel(X[k], Z[k], out, counters, *args)

    out = np.empty(6)
    cum = []
    for stage in list(range(1, len(N.PROFILE_STAGES) + 1)) + [0]:
        nl.set_profile_stop(stage)
        cnt = np.zeros(4, np.int64)
        drive(X[:2], Z[:2], out, cnt, nl.kernel_args)
        best = math.inf
        for _ in range(3):
            cnt[:] = 0
            nl.profile_counts[:] = 0
            t0 = time.perf_counter()
            drive(X, Z, out, cnt, nl.kernel_args)
            best = min(best, time.perf_counter() - t0)
        cum.append(best / len(X) * 1e6)
        if stage == 0:
            counts, pc = cnt.copy(), nl.profile_counts.copy()
    nl.set_profile_stop(0)
    stages = {name: cum[i] - (cum[i - 1] if i else 0.0) for i, name in enumerate(N.PROFILE_STAGES)}
    stages["rotation to hydro axes, call overhead"] = cum[-1] - cum[-2]
    calls = max(int(counts[2]), 1)
    return {"poses": len(X), "force_evaluations_per_step": 1, "us_per_call": cum[-1], "stages_us": stages,
            "triangles": int(nl.nb_triangles), "band_triangles": int(nl.nb_band), "deep_triangles": int(nl.nb_deep),
            "vertices": int(nl._arg("ip")[1]), "vertices_computed_per_call": pc[0] / calls,
            "waterline_candidates_per_call": pc[1] / calls, "waterline_triangles_per_call": counts[3] / calls,
            "fallback_fraction": counts[0] / calls, "grid_points": int(nl.nb_grid_points),
            "wave_components": int(wf.n), "depth_modes": int(nl.nb_modes),
            "ns_per_computed_vertex": 1e3 * stages[N.PROFILE_STAGES[2]] / max(pc[0] / calls, 1),
            "ns_per_waterline_triangle": 1e3 * stages[N.PROFILE_STAGES[4]] / max(counts[3] / calls, 1)}


def _profile_lines(p):
    out = [f"nonlinear step profile (dual_draft, Hs 4.5 m beam, the command's sea; {p['poses']} poses of its run): "
           f"{p['force_evaluations_per_step']} force evaluation per step, {p['us_per_call']:.1f} us per evaluation"]
    for name, us in p["stages_us"].items():
        out.append(f"  {name:42s} {us:6.1f} us ({100 * us / p['us_per_call']:4.1f} %)")
    out.append(f"  per call: {p['vertices_computed_per_call']:.0f} of {p['vertices']} vertices computed "
               f"({p['ns_per_computed_vertex']:.1f} ns each), {p['waterline_candidates_per_call']:.0f} waterline "
               f"candidates, {p['waterline_triangles_per_call']:.0f} waterline triangles clipped "
               f"({p['ns_per_waterline_triangle']:.1f} ns each); {p['triangles']} triangles ({p['band_triangles']} band, "
               f"{p['deep_triangles']} DEEP); {p['wave_components']} components on {p['grid_points']} grid points, "
               f"{p['depth_modes']} depth modes; whole-hull calls {100 * p['fallback_fraction']:.0f} %")
    return out


def _load_baseline_nonlinear(base_dir):
    """The kernel module of the baseline tree, imported under another name (its own numba functions)."""
    path = base_dir / "vtwin" / "hydro" / "nonlinear.py"
    spec = importlib.util.spec_from_file_location("vt_baseline_nonlinear", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _accuracy(md, base_dir, n_pose=12):
    """|fast - reference| at poses of a run, per validation sea: of the force norm (forces and moments /
    the half-length, as tests/test_nonlinear.py) and of the RMS over the poses of the dynamic part
    F - F(rest, calm) per component (the part the twin's remainder R is made of)."""
    from vtwin.hydro.nonlinear import NonlinearHydro

    ds = load_database(md, build=False)
    td = TimeDomainTwin(md, ds)
    old = _load_baseline_nonlinear(base_dir) if base_dir is not None else None
    out = {}
    for hs, wf in _validation_seas(md, ds).items():
        wf, _ = wf.band_limited(float(ds.omega.min()), float(ds.omega.max()))
        nl = NonlinearHydro(md, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
        # the reference on the BEM mesh (the surface of the longer prismatic panels is the same)
        bem = NonlinearHydro(md, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading, prismatic_step_m=None)
        lref = 0.5 * float(np.ptp(bem._tri_rest[..., 0]))
        X, Z = _run_poses(td, wf, nl, n_pose, dur=600.0)
        ref = np.array([bem.force_reference(x, z) for x, z in zip(X, Z)])
        rest = bem.force_reference(np.zeros(6), np.zeros(wf.n, complex))
        models = {"this tree": nl}
        if old is not None:
            models["before"] = old.NonlinearHydro(md, omega=wf.omega, amplitude=wf.amplitude, heading=wf.heading)
        row = {}
        sc = np.array([1, 1, 1, 1 / lref, 1 / lref, 1 / lref])
        dyn_rms = np.sqrt(np.mean(((ref - rest) * sc) ** 2, axis=0))
        for label, m in models.items():
            f = np.array([m.force(x, z) for x, z in zip(X, Z)])
            e = (f - ref) * sc
            of_norm = np.abs(e).max(axis=1) / np.linalg.norm(ref * sc, axis=1)
            of_dyn = np.sqrt(np.mean(e ** 2, axis=0)) / dyn_rms
            row[label] = {"poses": len(X), "max_of_force_norm": float(of_norm.max()), "rms_of_dynamic_rms": of_dyn.tolist(),
                          "fallbacks": int(m.fallback_count)}
        out[f"{hs:g}"] = row
    return out


def _accuracy_lines(acc):
    n = next(iter(next(iter(acc.values())).values()))["poses"]
    out = [f"nonlinear force against the plain numpy reference on the BEM mesh (validation seas, {n} poses of a run "
           "each): max |fast - ref| / |ref|, and RMS error / RMS of the dynamic part F - F(rest) in sway, heave, roll"]
    for hs, row in acc.items():
        parts = [f"{label} {r['max_of_force_norm']:.1e} (dynamic: sway {r['rms_of_dynamic_rms'][1]:.1e}, heave "
                 f"{r['rms_of_dynamic_rms'][2]:.1e}, roll {r['rms_of_dynamic_rms'][3]:.1e})" for label, r in row.items()]
        out.append(f"  Hs {hs} m: " + "; ".join(parts))
    return out


def _probe(tree, runs):
    """benchmarks/_nonlinear_probe.py with ``tree`` (a vtwin package root) or this tree on PYTHONPATH."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
        env["NUMBA_CACHE_DIR"] = str(Path(tree).parent / "numba_cache")
    r = subprocess.run([sys.executable, str(Path(__file__).with_name("_nonlinear_probe.py")), str(runs)], env=env,
                       capture_output=True, text=True, check=True)
    d = json.loads(r.stdout.strip().splitlines()[-1])
    for k in ("command", "command_head_seas", "command_quartering_seas"):
        d[f"{k}_median"] = statistics.median(d[k])
    return d


def _rtf_lines(rtf):
    out = ["real-time factors (median of the command's runs; replay and live: one run each after a warm-up):"]
    for label, d in rtf.items():
        out.append(f"  {label:20s} command {d['command_median']:,.0f} (runs: "
                   + ", ".join(f"{x:,.0f}" for x in d["command"]) + f"); diagnose-style replay {d['replay']:,.0f}; "
                   f"live simulator core {d['live']:,.0f}; the command in head seas {d['command_head_seas_median']:,.0f}, "
                   f"at 135 deg {d['command_quartering_seas_median']:,.0f} (median of 3)")
    if len(rtf) == 2:
        (lb, b), (ln, n) = rtf.items()
        out.append(f"  ratio this tree / before: command {n['command_median'] / b['command_median']:.2f}x, replay "
                   f"{n['replay'] / b['replay']:.2f}x, live {n['live'] / b['live']:.2f}x, head seas "
                   f"{n['command_head_seas_median'] / b['command_head_seas_median']:.2f}x, 135 deg "
                   f"{n['command_quartering_seas_median'] / b['command_quartering_seas_median']:.2f}x")
    return out


if __name__ == "__main__":
    main()
