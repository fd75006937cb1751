"""Benchmark of the time-domain twin (issue 3): real-time factors and ratios, in one process.

A 3-hour full-scale JONSWAP sea, 6 DOF, dt = 0.1 s (108,000 steps):
  1. linear, state-space radiation, FFT wave forcing;
  2. the same with direct-convolution radiation (the reference; run for a shorter record and
     reported as a real-time factor, which does not depend on the record length);
  3. nonlinear hydrostatics + Froude-Krylov on the dual_draft reference mesh (3 m panels);
  4. memory: peak traced allocation of a 1 h and a 3 h linear run streaming to a sink (keep=False)
     -- flat means the 3 h peak is not 3x the 1 h one.
Numba compilation is excluded (a warm-up run first).  Writes benchmarks/results/timedomain.json
and .txt.  Usage: python benchmarks/timedomain.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import time
import tracemalloc
from pathlib import Path


from vtwin.hydro.model import build_model, load_database
from vtwin.signals.spectra import jonswap
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin
from vtwin.hydro.waves import WaveField

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory

OUT = Path(__file__).resolve().parent / "results"


def sea(twin, hs, tp, heading_deg, *, duration, method, n=200, seed=1):
    ds = twin.ds
    return WaveField.from_spectrum(lambda w: jonswap(w, hs, tp, 3.3), math.radians(heading_deg), seed=seed,
                                   omega_min=float(ds.omega.min()), omega_max=float(ds.omega.max()),
                                   method=method, n_components=n, duration_s=duration)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="30 min instead of 3 h (smoke test)")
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
    OUT.mkdir(exist_ok=True)
    (OUT / "timedomain.json").write_text(json.dumps(results, indent=1))
    (OUT / "timedomain.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
