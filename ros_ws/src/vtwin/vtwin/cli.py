"""``vtwin``: the one command line of the product.

Every sub-command prints a human-readable summary, or with ``--json`` one JSON
document on stdout (keys with units in their names).  User errors (bad vessel
file, missing database, out-of-range input) print one line ``vtwin: error: ...``
on stderr and exit with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path

import numpy as np

from vtwin import DOF_NAMES
from vtwin.base.errors import VtwinError
from vtwin.base.sea_state import DEFAULT as DEFAULT_SEA, RANGES

LOG = logging.getLogger("vtwin")


def _emit(args, payload: dict, text: str):
    if getattr(args, "json", False):
        from vtwin.base.jsonsafe import json_safe

        json.dump(json_safe(payload), sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(text)


# ----------------------------------------------------------------------------- commands
def cmd_vessels(args):
    from vtwin.hydro.vessel import builtin_vessels

    names = builtin_vessels()
    _emit(args, {"vessels": names}, "\n".join(names))


def cmd_hydrostatics(args):
    from vtwin.hydro.hydrostatics import HydrostaticModel, check_displacement
    from vtwin.hydro.vessel import load_vessel

    v = load_vessel(args.vessel)
    hm = HydrostaticModel(v)
    hs = hm.at_rest()
    check_displacement(v, hs)
    heel = np.arange(0.0, args.heel_max_deg + 1e-9, args.heel_step_deg)
    h, gz, sink, trim = hm.gz_curve(heel, free_trim=args.free_trim)
    out = hs.as_dict()
    out.update(vessel=v.name, gz_curve={"heel_deg": h, "gz_m": gz, "sinkage_m": sink, "trim_deg": trim,
                                        "free_trim": args.free_trim})
    if args.plot:
        from vtwin.pages.report import plot_gz
        plot_gz(args.plot, {v.name: (h, gz)}, gm={v.name: hs.gm_t_m})
    text = (f"{v.name}: displacement {out['displacement_t']:.0f} t, KB {hs.kb_m:.2f} m, "
            f"BM_T {hs.bm_t_m:.2f} m, GM_T {hs.gm_t_m:.2f} m, GM_L {hs.gm_l_m:.1f} m, "
            f"Awp {hs.waterplane_area_m2:.0f} m^2, LCB-LCG {hs.trim_moment_lever_m:+.2f} m\n"
            + "\n".join(f"  heel {a:5.1f} deg  GZ {b:6.3f} m" for a, b in zip(h, gz)))
    _emit(args, out, text)


def cmd_hydro(args):
    from vtwin.hydro import bem, hydrocheck, hydrodb
    from vtwin.hydro.model import SHIPPED_DIR, bem_arguments, build_model, cache_dir, checked_database, database_key

    model = build_model(args.vessel)
    if args.free_surface:
        return _hydro_free_surface(args, model)
    v = model.vessel
    key = database_key(model)
    if v.hydro.database is not None:
        from vtwin.hydro.model import load_database

        target, status = Path(v.hydro.database), "file"
        ds = load_database(model)
    else:
        shipped = SHIPPED_DIR / f"{v.name}-{key}.nc"
        target = shipped if args.ship or (shipped.exists() and not args.force) else (cache_dir() / f"{key}.nc")
        if target.exists() and not args.force:
            ds = checked_database(model, hydrodb.load(target), target.name)
            status = "exists"
        else:
            ds = bem.solve_checked(progress=not args.quiet, name=v.name, free=model.free,
                                   panel_size=v.hydro.panel_size, **bem_arguments(model))
            ds.attrs["key"] = key
            hydrodb.save(ds, target)
            status = "built"
    quality = json.loads(ds.attrs["quality"])["after_repair"]
    notes = hydrocheck.notes_of(ds)
    om = v.hydro.omega
    out = {"vessel": v.name, "key": key, "path": str(target), "status": status,
           "n_omega": int(ds.sizes["omega"]), "n_directions": int(ds.sizes["wave_direction"]),
           "source": ds.attrs.get("source", ""),
           "settings": {"omega_rad_s": [float(om[0]), float(om[-1]), int(om.size)],
                        "panel_size_m": float(v.hydro.panel_size), "automatic": list(v.hydro.auto),
                        "notes": list(v.hydro.notes)},
           "quality": {"ok": bool(quality["ok"]), "sound": bool(int(ds.attrs.get("quality_sound", 1))),
                       "notes": notes}}
    if args.check:
        out["quality"]["checks"] = quality["checks"]
        out["quality"]["bad_frequencies"] = quality["bad_frequencies"]
    lines = [f"{v.name}: database {status}: {target}",
             f"  grid {om[0]:.4g}-{om[-1]:.4g} rad/s x {om.size}, panel size {v.hydro.panel_size:.3g} m"
             + (f" ({', '.join(v.hydro.auto)} from the hull)" if v.hydro.auto else "")]
    lines += [f"  setting: {n}" for n in v.hydro.notes]
    lines.append(f"  checks: {'passed' if quality['ok'] else 'FAILED'}"
                 + ("" if out["quality"]["sound"] else " (cannot be made sound: see the notes)"))
    if args.check:
        lines += [f"    {name:17s} {_check_line(name, c)}" for name, c in quality["checks"].items()]
    lines += [f"  note: {n}" for n in notes]
    _emit(args, out, "\n".join(lines))


def _check_line(name: str, c: dict) -> str:
    """One line of ``vtwin hydro --check`` for one check of :func:`vtwin.hydro.hydrocheck.check`."""
    if c.get("ok") is None:
        return f"skipped: {c.get('skipped', '')}"
    head = "ok  " if c["ok"] else "FAIL"
    if name == "damping_diagonal":
        return (f"{head} lowest B_ii / peak {c['worst_relative']:.3g}"
                + (f" ({c['dof']} at {c['at_omega_rad_s']:.4g} rad/s)" if "dof" in c else "")
                + f", threshold {c['threshold']:g}")
    if name == "damping_psd":
        return f"{head} lowest eigenvalue of scaled B {c['min_eigenvalue']:.3g} at {c['at_omega_rad_s']:.4g} rad/s"
    if name == "symmetry":
        return (f"{head} |A_ij - A_ji| {c['A']['worst']:.3g} ({c['A']['pair']}), |B_ij - B_ji| {c['B']['worst']:.3g} "
                f"({c['B']['pair']}) of the diagonal scale, threshold {c['threshold']:g}")
    if name == "a_inf":
        return f"{head} A_inf vs Kramers-Kronig {c['worst_relative']:.3g} of max A_ii, threshold {c['threshold']:g}"
    if name == "haskind":
        per = ", ".join(f"{k} {d['median_ratio']:.3f}" for k, d in c["per_dof"].items())
        return f"{head} median B_Haskind / B: {per}; threshold {c['threshold']:g}"
    return f"{head} {c['n']} spike(s)" + "".join(f"; {x['series']} at {x['omega_rad_s']:.4g} rad/s" for x in c["found"][:3])


def _hydro_free_surface(args, model):
    """``vtwin hydro VESSEL --free-surface``: diffracted / radiated elevation at the watch points."""
    import json as _json

    from vtwin.hydro.model import free_surface_database, free_surface_points

    pts = free_surface_points(model)
    existing = None if args.force else free_surface_database(model)
    ds = existing if existing is not None else free_surface_database(model, build=True, progress=not args.quiet,
                                                                     ship=args.ship)
    if ds is None:
        raise ValueError(f"vessel {model.vessel.name!r} has no watch point on the water (clearance_points, legs): "
                         "nothing to solve")
    out = {"vessel": model.vessel.name, "key": ds.attrs.get("key"), "status": "exists" if existing is not None else
           "built", "points": {n: p["why"] for n, p in pts.items()}, "source": ds.attrs.get("source", ""),
           "where": _json.loads(ds.attrs.get("where", "{}"))}
    _emit(args, out, f"{model.vessel.name}: free-surface database {out['status']} ({ds.sizes['point']} of "
                     f"{len(pts)} watch points on the water)")


def _model_and_db(vessel):
    from vtwin.hydro.model import build_model, load_database

    model = build_model(vessel)
    return model, load_database(model)


def _db_notes(ds) -> list:
    """What the database checks repaired or found (``vtwin.hydro.hydrocheck``), for the ``notes`` of a JSON output."""
    from vtwin.hydro.hydrocheck import notes_of

    return notes_of(ds)


def cmd_rao(args):
    from vtwin.dynamics.response import compute_rao, natural_periods

    model, ds = _model_and_db(args.vessel)
    beta = math.radians(args.heading_deg)
    rao = compute_rao(model, ds, headings=[beta])
    dofs = {}
    for i, name in enumerate(DOF_NAMES):
        x = rao.xi[0, :, i]
        scale = 180 / math.pi if i >= 3 else 1.0
        dofs[name] = {"amplitude": np.abs(x) * scale, "phase_deg": np.degrees(np.angle(x)),
                      "unit": "deg/m" if i >= 3 else "m/m"}
    from vtwin.dynamics.relative_motion import elevation_model, relative_elevation_rao, static_clearance

    rel = {}
    for name, r in model.vessel.watch_points.items():
        h = relative_elevation_rao(model, rao, r)
        rel[name] = {"amplitude": np.abs(h), "phase_deg": np.degrees(np.angle(h)), "unit": "m/m",
                     "clearance_m": static_clearance(model, r)}
    nat = natural_periods(model, ds)
    out = {"vessel": model.vessel.name, "heading_deg": args.heading_deg, "omega_rad_s": rao.omega,
           "dofs": dofs, "relative_elevation": rel, "relative_elevation_model": elevation_model(model),
           "natural_periods_s": nat, "notes": list(rao.notes) + _db_notes(ds)}
    if args.plot:
        from vtwin.pages.report import plot_raos
        plot_raos(args.plot, {f"{args.heading_deg:g} deg": rao}, title=model.vessel.name)
    text = (f"{model.vessel.name}, heading {args.heading_deg:g} deg: natural periods "
            + ", ".join(f"{k} {v:.2f} s" for k, v in nat.items())
            + "\n" + "\n".join(f"  {n:5s} peak {np.max(d['amplitude']):.3f} {d['unit']} at "
                               f"{rao.omega[np.argmax(d['amplitude'])]:.3f} rad/s" for n, d in dofs.items())
            + "".join(f"\n  relative elevation at {n}: peak {np.max(d['amplitude']):.3f} m/m at "
                      f"{rao.omega[np.argmax(d['amplitude'])]:.3f} rad/s" for n, d in rel.items()))
    _emit(args, out, text)


def sea_state_from_args(args, heading_deg):
    from vtwin.dynamics.response import WaveSpectrum

    return WaveSpectrum.jonswap(args.hs_m, args.tp_s, args.gamma, heading_deg, spreading_s=args.spreading_s,
                            n_directions=args.n_directions)


def _pick(st: dict) -> dict:
    return {k: st[k] for k in ("significant", "one_3", "one_10", "one_100", "one_1000", "mpm", "sigma", "tz")}


def cmd_response(args):
    from vtwin.dynamics.seakeeping import sea_state_response

    model, ds = _model_and_db(args.vessel)
    sea = sea_state_from_args(args, args.heading_deg)
    r = sea_state_response(model, ds, sea, duration_s=args.duration_h * 3600, viscous_model=args.viscous_model)
    out = {"vessel": model.vessel.name, "hs_m": args.hs_m, "tp_s": args.tp_s, "gamma": args.gamma,
           "heading_deg": args.heading_deg, "duration_h": args.duration_h,
           "motions": {k: _pick(v) for k, v in r.motions.items()},
           "points": {p: {c: _pick(s) for c, s in ch.items()} for p, ch in r.points.items()},
           "wave_energy_fraction_in_database": r.energy_fraction, "notes": list(r.notes) + _db_notes(ds),
           "watch_points": {p: st.to_json() for p, st in r.watch_points.items()}, "leg_impact": r.leg_impact}
    lines = [f"{model.vessel.name}: {sea.label}, heading {args.heading_deg:g} deg, {args.duration_h:g} h"]
    for k in ("heave_m", "roll_deg", "pitch_deg"):
        s = r.motions[k]
        lines.append(f"  {k:10s} significant {s['significant']:.3f}  1/100 {s['one_100']:.3f}  "
                     f"1/1000 {s['one_1000']:.3f}  mpm {s['mpm']:.3f}")
    for p, ch in r.points.items():
        s = ch["vertical_acc_m_s2"]
        lines.append(f"  {p:24s} vertical acc significant {s['significant']:.3f} m/s^2, "
                     f"lateral {ch['lateral_acc_m_s2']['significant']:.3f} m/s^2")
    for p, st in r.watch_points.items():
        lines.append(f"  {p:24s} relative elevation significant {st.significant_m:.3f} m, clearance "
                     f"{st.clearance_m:.2f} m, P(immersion in 1 h) {st.p_immersion_per_hour:.3g}")
    if r.leg_impact is not None:
        li = r.leg_impact
        lines.append(f"  leg impact (DP jack-down, design in {args.duration_h:g} h): P_H {li['P_H_N'] / 1e6:.2f} MN "
                     f"(roll), P_V {li['P_V_N'] / 1e6:.2f} MN (pitch)")
    lines += [f"  note: {n}" for n in r.notes]
    _emit(args, out, "\n".join(lines))


def cmd_report(args):
    from vtwin.pages.report import frequency_domain_report

    out_dir = Path(args.out) / Path(args.vessel).stem
    summary = frequency_domain_report(args.vessel, out_dir, hs_m=args.hs_m, tp_s=args.tp_s, gamma=args.gamma,
                                      headings_deg=args.headings_deg, duration_h=args.duration_h)
    _emit(args, summary, f"report written to {out_dir / 'report.md'}")


def cmd_validate(args):
    if args.part == "time":
        from vtwin.pages.validation_td import write_timedomain_validation

        out = args.out or "docs/validation_timedomain.md"
        res = write_timedomain_validation(out, quick=args.quick)
    elif args.part == "operations":
        from vtwin.pages.validation_operations import write_operations_validation

        out = args.out or "docs/validation_operations.md"
        res = write_operations_validation(out, quick=args.quick)
    elif args.part == "hulls":
        from vtwin.pages.validation_hulls import write_page

        out = args.out or "docs/validation_hulls.md"
        res = write_page(out)
    elif args.part == "operability":
        from vtwin.pages.validation_ops import write_operability_validation

        out = args.out or "docs/validation_operability.md"
        res = write_operability_validation(out, quick=args.quick)
    else:
        from vtwin.pages.validation import write_validation

        out = args.out or "docs/validation.md"
        res = write_validation(out)
    _emit(args, res, f"validation report written to {out}")


def cmd_import_wamit(args):
    from vtwin.hydro import hydrodb
    from vtwin.hydro.wamit import read_wamit

    ds = read_wamit(args.prefix, rho=args.rho, g=args.g, ulen=args.ulen, water_depth=args.water_depth_m,
                    rotation_center=tuple(args.rotation_center_m))
    hydrodb.save(ds, args.out)
    from vtwin.hydro.hydrocheck import check

    rep = check(ds)  # the file holds the import as read; failing frequencies are dropped where it is used
    lines = [f"database written to {args.out}",
             f"  checks: {'passed' if rep['ok'] else 'FAILED'}"
             + (f" ({len(rep['bad_frequencies'])} frequencies fail: they are dropped, with a note, wherever the "
                "database is used)" if rep["bad_frequencies"] else "")]
    lines += [f"    {name:17s} {_check_line(name, c)}" for name, c in rep["checks"].items()]
    _emit(args, {"path": args.out, "n_omega": int(ds.sizes["omega"]),
                 "quality": {"ok": bool(rep["ok"]), "checks": rep["checks"], "bad_frequencies": rep["bad_frequencies"]}},
          "\n".join(lines))


def _waves_from_args(args, model, ds):
    from vtwin.dynamics.live import waves_for
    from vtwin.base.sea_state import SeaStateSetting

    if args.regular_amplitude_m is not None:
        if args.regular_period_s is None:
            raise ValueError("--regular-amplitude-m needs --regular-period-s")
        sea = SeaStateSetting(kind="regular", amplitude_m=args.regular_amplitude_m, period_s=args.regular_period_s,
                              heading_deg=args.heading_deg)
        return waves_for(model, ds, sea), "regular"
    if args.hs_m <= 0:
        raise ValueError("--hs-m must be > 0 (a vessel at rest in calm water does not move): give a sea "
                         "state, regular waves (--regular-amplitude-m/--regular-period-s), or use vtwin decay")
    sea = SeaStateSetting(kind="irregular", hs_m=args.hs_m, tp_s=args.tp_s, gamma=args.gamma,
                          heading_deg=args.heading_deg, seed=args.seed, n_components=args.components)
    method = args.components_method or ("jittered" if args.nonlinear else "fft")
    return waves_for(model, ds, sea, method=method, duration_s=args.duration_s), "irregular"


def _watch_statistics(model, waves, res, keep, ramp_s) -> dict:
    """Relative wave elevation at the watch points over a run (samples ``keep``): significant (2 std),
    the largest, the smallest air gap and the immersions counted (down-crossings of a zero air gap)."""
    from vtwin.dynamics.relative_motion import relative_elevation_series

    out = {}
    for p, r in model.vessel.watch_points.items():
        rel, gap = relative_elevation_series(model, waves, r, res.t, res.x, ramp_s=ramp_s)
        rel, gap = rel[keep], gap[keep]
        if rel.size < 2:
            continue
        out[p] = {"significant_m": float(2 * rel.std()), "max_m": float(rel.max()), "min_air_gap_m": float(gap.min()),
                  "immersions": int(np.count_nonzero((gap[:-1] >= 0) & (gap[1:] < 0))),
                  "immersed_fraction": float(np.mean(gap < 0))}
    return out


def cmd_simulate(args):
    from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin

    model, ds = _model_and_db(args.vessel)
    twin = TimeDomainTwin(model, ds, strict_radiation=args.strict_radiation)
    waves, kind = _waves_from_args(args, model, ds)
    if args.dt_s is None:
        args.dt_s = twin.default_dt(args.radiation, waves)
    opts = SimulationOptions(duration_s=args.duration_s, dt_s=args.dt_s, nonlinear=args.nonlinear,
                             radiation=args.radiation, wells=args.wells, ramp_s=args.ramp_s,
                             viscous_model=args.viscous_model)
    trial = {"kind": kind, "hs_m": args.hs_m if kind == "irregular" else 0.0, "tp_s": args.tp_s,
             "gamma": args.gamma, "heading_deg": args.heading_deg, "heading_convention": "going_towards",
             "seed": args.seed, "nonlinear": args.nonlinear, "source": "vtwin simulate"}
    if kind == "regular":
        trial.update(amplitude_m=args.regular_amplitude_m, period_s=args.regular_period_s)
    # checked once the other arguments are (waves, step), before anything is written or run
    if not (math.isfinite(args.skip_s) and args.skip_s >= 0):
        raise VtwinError(f"--skip-s {args.skip_s} must be a finite number of seconds >= 0")
    if math.isfinite(args.duration_s) and args.duration_s <= args.skip_s:
        raise VtwinError(f"--duration-s {args.duration_s:g} s is not longer than --skip-s {args.skip_s:g} s (the "
                         "start-up left out of the statistics): nothing would be left; run longer or lower --skip-s")
    writer = None
    if args.out:
        if getattr(args, "recording_sink", None) is None:  # the core imports no adapter package
            raise VtwinError("simulate --out writes a rosbag2 recording, which the ROS adapter does: run it as "
                             "./vtwin simulate ... (vtwin_bringup.cli), or drop --out and keep --result")
        writer, sink = args.recording_sink(args.out, model, waves, trial, overwrite=args.overwrite,
                                           ramp_s=args.ramp_s)
    else:
        sink = None
    try:
        res = twin.simulate(waves, opts, sink=sink)
    finally:
        if writer is not None:
            writer.close()
    if args.result:
        res.save(args.result)
    stats = res.statistics(skip_s=args.skip_s)
    out = {"vessel": model.vessel.name, "trial": trial, "result": args.result, "real_time_factor": res.info["real_time_factor"],
           "steps": res.info["steps"], "wall_s": res.info["wall_s"], "dt_s": args.dt_s,
           "duration_s": res.info["duration_s"], "skip_s": args.skip_s,
           "motions": {k: _pick_ts(v) for k, v in stats["motions"].items()},
           "points": {p: {c: _pick_ts(s) for c, s in ch.items()} for p, ch in stats["points"].items()},
           "info": {k: v for k, v in res.info.items() if k not in ("viscous_linear_N_s_m",)},
           "out": args.out, "notes": list(res.info["notes"])}
    keep = res.t >= args.skip_s
    out["watch_points"] = _watch_statistics(model, waves, res, keep, args.ramp_s)
    out["leg_impact"] = None
    if model.vessel.legs is not None and np.count_nonzero(keep) > 10:
        from vtwin.dynamics.leg_impact import LegImpactError, impact_coefficients, record_impact

        try:
            out["leg_impact"] = record_impact(res.t[keep], res.x[keep, 3], res.x[keep, 4],
                                              impact_coefficients(model, ds)).to_json()
        except LegImpactError as exc:  # too short a run for two cycles
            out["leg_impact"] = {"error": str(exc)}
    lines = [f"{model.vessel.name}: {kind} {args.duration_s:g} s at dt {args.dt_s:g} s, "
             f"{res.info['steps']} steps in {res.info['wall_s']:.2f} s (real-time factor "
             f"{res.info['real_time_factor']:.0f})"]
    for k, s in out["motions"].items():
        lines.append(f"  {k:10s} significant {s['significant']:.3f}  1/10 {s['one_10']:.3f}  max {s['max_observed']:.3f}")
    for p, st in out["watch_points"].items():
        lines.append(f"  {p:24s} relative elevation significant {st['significant_m']:.3f} m, min air gap "
                     f"{st['min_air_gap_m']:.3f} m, {st['immersions']} immersions")
    li = out["leg_impact"]
    if li and "forces_N" in li:
        lines.append(f"  leg impact (DP jack-down, largest per-cycle theta/T of the run): P_H "
                     f"{li['forces_N']['P_H'][0] / 1e6:.2f} MN, P_V {li['forces_N']['P_V'][0] / 1e6:.2f} MN")
    lines += [f"  note: {n}" for n in res.info["notes"]]
    if args.out:
        lines.append(f"  recording written to {args.out}")
    _emit(args, out, "\n".join(lines))


def _pick_ts(st: dict) -> dict:
    return {k: st[k] for k in ("significant", "one_3", "one_10", "one_100", "max_observed", "sigma", "tz",
                               "most_probable_max", "n_amplitudes")}


def cmd_decay(args):
    from vtwin.dynamics.timedomain import TimeDomainTwin, decay_test

    model, ds = _model_and_db(args.vessel)
    twin = TimeDomainTwin(model, ds, strict_radiation=args.strict_radiation)
    if (args.initial_deg is None) == (args.initial_m is None):
        raise ValueError("give exactly one of --initial-deg (roll, pitch) or --initial-m (heave)")
    if args.dof == "heave" and args.initial_m is None:
        raise ValueError("heave decay needs --initial-m")
    if args.dof != "heave" and args.initial_deg is None:
        raise ValueError(f"{args.dof} decay needs --initial-deg")
    x0 = args.initial_m if args.dof == "heave" else math.radians(args.initial_deg)
    if args.dt_s is None:
        args.dt_s = twin.default_dt(args.radiation)
    res, ana = decay_test(twin, args.dof, x0, nonlinear=args.nonlinear, wells=args.wells, dt_s=args.dt_s,
                          duration_s=args.duration_s, radiation=args.radiation)
    d = ana.as_dict()
    scale = 1.0 if args.dof == "heave" else 180 / math.pi
    out = {"vessel": model.vessel.name, "dof": args.dof, "initial": args.initial_m if args.dof == "heave"
           else args.initial_deg, "unit": "m" if args.dof == "heave" else "deg", "nonlinear": args.nonlinear,
           "wells": args.wells, "period_s": d["period_s"], "damping_ratio": d["damping_ratio"],
           "log_decrement_mu": d["log_decrement_mu"],
           "peaks": [{"t_s": p["t_s"], "value": p["value"] * scale} for p in d["peaks"]],
           "analysis": d, "real_time_factor": res.info["real_time_factor"], "notes": res.info["notes"]}
    _emit(args, out, f"{model.vessel.name} {args.dof} decay: period {d['period_s']:.3f} s, "
                     f"mu {d['log_decrement_mu']:.4f}, zeta {d['damping_ratio']:.4f} "
                     f"({len(d['peaks'])} extremes)")


def _cmd_limits(args, model, ds, crit):
    """``vtwin operability VESSEL --mode MODE [--scatter FILE]``: limiting Hs per Tp and heading."""
    from vtwin.ops.limits import DEFAULT_TP_GRID_S, limiting_hs_table, plot_limits, scatter_operability

    if args.mode not in crit.modes:
        raise ValueError(f"no operation mode {args.mode!r} in {crit.path}; choose one of: {', '.join(crit.modes)}")
    sc = None
    if args.scatter:
        from vtwin.signals.scatter import load_scatter

        sc = load_scatter(args.scatter)
    gamma = args.gamma if args.gamma is not None else (float(sc.gamma) if sc is not None else DEFAULT_SEA.gamma)
    if args.tp_grid_s:
        tps = args.tp_grid_s
    elif sc is not None:  # the table's columns that hold sea states
        tps = [float(t) for t, col in zip(sc.tp_s, sc.probability.T) if col.sum() > 0]
    else:
        tps = list(DEFAULT_TP_GRID_S)
    if not 0 < args.heading_step_deg <= 360:
        raise ValueError(f"--heading-step-deg must be in (0, 360] deg (got {args.heading_step_deg:g})")
    heads = [float(h) for h in np.arange(0.0, 360.0 - 1e-9, args.heading_step_deg)]
    table = limiting_hs_table(model, ds, crit, args.mode, tp_grid_s=sorted(tps), headings_deg=heads, gamma=gamma,
                              hs_max=args.hs_max_m, exposure_s=args.duration_h * 3600.0)
    out = table.to_json()
    out["criteria"] = crit.path
    ops = None
    if sc is not None:
        ops = scatter_operability(table, sc)
        out["scatter"] = {"path": sc.path, "description": sc.description, "source": sc.source, "gamma": sc.gamma}
        out["operability_pct"] = {"per_heading": [float(v) for v in ops["per_heading_pct"]],
                                  "headings_deg": heads, "best_heading": ops["best_heading_pct"],
                                  "worst_heading": ops["worst_heading_pct"], "notes": ops["notes"]}
    if args.png:
        plot_limits(args.png, table, operability=ops)
        out["png"] = str(args.png)
    best, best_h = table.best()
    worst, worst_h = table.worst()
    lines = [f"{model.vessel.name} / {args.mode}: limiting Hs (m) per Tp, JONSWAP gamma {gamma:g}; criteria "
             f"{crit.path}; headings every {args.heading_step_deg:g} deg (180 head seas, 90 waves from starboard)",
             f"{'Tp s':>6s} {'best Hs':>8s} {'at deg':>7s} {'worst Hs':>9s} {'at deg':>7s}  governing at worst"]
    jw = np.argmin(table.hs_m, axis=1)
    for i, tp in enumerate(table.tp_s):
        def f(x):
            return f"{x:.2f}" if math.isfinite(x) else f">{table.hs_max_m:g}"
        lines.append(f"{tp:6.2f} {f(best[i]):>8s} {best_h[i]:7g} {f(worst[i]):>9s} {worst_h[i]:7g}  "
                     f"{table.governing[i][jw[i]]}")
    if ops is not None:
        lines.append(f"operability against {sc.path}: best heading {ops['best_heading_pct']:.1f} %, worst "
                     f"{ops['worst_heading_pct']:.1f} %; per heading: "
                     + ", ".join(f"{h:g}: {v:.1f}" for h, v in zip(heads, ops["per_heading_pct"])))
        lines += [f"  note: {n}" for n in ops["notes"]]
    lines += [f"  note: {n}" for n in table.notes]
    if args.png:
        lines.append(f"  plot written to {args.png}")
    _emit(args, out, "\n".join(lines))


def cmd_operability(args):
    from vtwin.ops.criteria import load_criteria
    from vtwin.ops.operability import polar_plot, predict

    model, ds = _model_and_db(args.vessel)
    crit = load_criteria(args.criteria)
    if args.mode is not None:
        if args.hs_m is not None:
            raise ValueError("--hs-m is for the utilisation of one sea state; with --mode the limiting Hs is "
                             "computed over Tp (--tp-grid-s) and headings: drop --hs-m")
        return _cmd_limits(args, model, ds, crit)
    if args.hs_m is None or args.tp_s is None:
        raise ValueError("give --hs-m and --tp-s (utilisation in one sea state) or --mode MODE (limiting Hs "
                         "per Tp and heading, with --scatter for the operability)")
    if args.gamma is None:
        args.gamma = DEFAULT_SEA.gamma
    pred = predict(model, ds, crit, hs_m=args.hs_m, tp_s=args.tp_s, gamma=args.gamma,
                   spreading_s=args.spreading_s, exposure_s=args.duration_h * 3600.0,
                   current_heading_deg=args.heading_deg)
    out = pred.to_json()
    out.update(criteria=crit.path, png=str(args.png) if args.png else None)
    if args.png:
        polar_plot(pred, args.png)
    lines = [f"{model.vessel.name}: JONSWAP Hs {args.hs_m:g} m, Tp {args.tp_s:g} s, gamma {args.gamma:g}"
             + (f", spreading s {args.spreading_s:g}" if args.spreading_s else "")
             + f"; criteria {crit.path}; headings 0-345 deg (180 head seas, 90 waves from starboard)",
             pred.table()]
    lines += [f"  note: {n}" for n in pred.notes]
    if args.png:
        lines.append(f"  polar diagram written to {args.png}")
    _emit(args, out, "\n".join(lines))


# ----------------------------------------------------------------------------- numeric arguments
_INF = math.inf
# option -> (lowest, highest, what, lowest excluded): every number a command line takes is checked here
# before anything is computed (issue 16: --hs-m 1e6 gave 203,195 deg of roll, --n-directions 1e7 took 4.8 GB,
# --duration-s nan "cannot convert float NaN to integer").  "<command> <option>" overrides "<option>".  Sea
# state values: vtwin.base.sea_state.RANGES, the simulator node's.  An option not listed must be finite.
NUMBER_BOUNDS = {
    "--hs-m": (*RANGES["hs_m"][:2], RANGES["hs_m"][2], False),
    "response --hs-m": (0.0, RANGES["hs_m"][1], "significant wave height, m (0 has no response)", True),
    "operability --hs-m": (0.0, RANGES["hs_m"][1], "significant wave height, m", True),
    "--tp-s": (*RANGES["tp_s"][:2], RANGES["tp_s"][2], False),
    "--tp-grid-s": (*RANGES["tp_s"][:2], RANGES["tp_s"][2], False),
    "--gamma": (*RANGES["gamma"][:2], RANGES["gamma"][2], False),
    "--heading-deg": (*RANGES["heading_deg"][:2], "wave heading, deg", False),
    "--headings-deg": (*RANGES["heading_deg"][:2], "wave heading, deg", False),
    "--seed": (*RANGES["seed"][:2], RANGES["seed"][2], False),
    "--components": (*RANGES["n_components"][:2], RANGES["n_components"][2], False),
    "--regular-amplitude-m": (*RANGES["amplitude_m"][:2], RANGES["amplitude_m"][2], True),
    "--regular-period-s": (*RANGES["period_s"][:2], RANGES["period_s"][2], False),
    "--duration-h": (0.0, 1000.0, "exposure, h", True),
    "--exposure-h": (0.0, 1000.0, "exposure, h", True),
    "--spreading-s": (0.0, 200.0, "cos-2s spreading exponent", False),
    "--n-directions": (1, 721, "wave directions of the spread sea", False),
    "--heel-max-deg": (0.0, 90.0, "largest heel, deg", True),
    "--heel-step-deg": (0.0, 45.0, "heel step, deg", True),
    "--heading-step-deg": (0.0, 180.0, "heading step, deg", True),
    "--hs-max-m": (0.0, RANGES["hs_m"][1], "upper end of the Hs search, m", True),
    "--duration-s": (0.0, 86400.0, "simulated duration, s (at most a day per run)", True),
    "up --duration-s": (0.0, 1e7, "simulated duration, s (0: until Ctrl-C)", False),
    "--dt-s": (0.0, 60.0, "time step, s (the twin checks it against the natural periods)", True),
    "--ramp-s": (0.0, 3600.0, "wave ramp-in, s", False),
    "--skip-s": (0.0, 1e6, "start-up left out, s", False),
    "--initial-deg": (-60.0, 60.0, "initial angle, deg", False),
    "--initial-m": (-50.0, 50.0, "initial heave, m", False),
    "--rho": (0.0, 1e4, "water density, kg/m^3", True),
    "--g": (0.0, 100.0, "gravity, m/s^2", True),
    "--ulen": (0.0, 1e6, "WAMIT length scale, m", True),
    "--water-depth-m": (0.0, _INF, "water depth, m (inf: deep water)", True),
    "--rotation-center-m": (-1e5, 1e5, "rotation centre, m", False),
    "--window-s": (10.0, 86400.0, "monitor window, s", False),
    "--every-s": (0.0, 3600.0, "evaluation step, s", True),
    "--max-rate-hz": (0.0, 1e4, "rate, Hz", True),
    "--rrd-rate-hz": (0.0, 1e4, "rate, Hz", True),
    "--rate-hz": (0.0, 1000.0, "rate, Hz", True),
    "--real-time-factor": (0.0, 1000.0, "real-time factor", True),
    "--max-effects": (1, 8, "effects added", False),
    "--jobs": (0, 64, "worker processes (0: one per core)", False),
    "--min-score": (0.0, 1.0, "held-out score", False),
    "--tail-fraction": (0.0, 1.0, "fraction of the largest amplitudes", True),
    "--domain-id": (0, 232, "ROS_DOMAIN_ID", False),
    "--max-restarts": (0, 1000, "restarts of a node that dies", False),
}


def _checked_number(conv, bounds):
    """An argparse ``type`` that converts with ``conv`` (float or int) and checks finiteness and bounds."""
    def check(text):
        try:
            v = conv(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{text!r} is not a{' whole' if conv is int else ''} number") from None
        if bounds is None:
            if conv is float and not math.isfinite(v):
                raise argparse.ArgumentTypeError(f"{text} is not a finite number")
            return v
        lo, hi, what, lo_open = bounds
        if (conv is float and math.isnan(v)) or v < lo or v > hi or (lo_open and v == lo) or (
                conv is float and math.isinf(v) and not math.isinf(hi)):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"{text} is outside {rng} ({what})")
        return v
    check.__name__ = conv.__name__
    return check


def guard_numbers(parser: argparse.ArgumentParser, bounds: dict = NUMBER_BOUNDS, command: str = "") -> None:
    """Give every float or int option of ``parser`` and its subcommands the checks of ``bounds``."""
    for action in parser._actions:  # noqa: SLF001 -- argparse has no public walk of its actions
        if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
            for name, sub in action.choices.items():
                guard_numbers(sub, bounds, name)
        elif action.type in (float, int) and action.option_strings:
            opt = max(action.option_strings, key=len)
            action.type = _checked_number(action.type, bounds.get(f"{command} {opt}", bounds.get(opt)))


# ----------------------------------------------------------------------------- parser
def _sea_args(p, *, hs=DEFAULT_SEA.hs_m, tp=DEFAULT_SEA.tp_s, gamma=DEFAULT_SEA.gamma):
    p.add_argument("--hs-m", type=float, default=hs, help=f"significant wave height, m (default {hs})")
    p.add_argument("--tp-s", type=float, default=tp, help=f"peak period, s (default {tp})")
    p.add_argument("--gamma", type=float, default=gamma, help=f"JONSWAP peak enhancement (default {gamma})")
    p.add_argument("--duration-h", type=float, default=3.0, help="exposure for maxima, h (default 3)")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="vtwin", description="Vessel motion digital twin.")
    ap.add_argument("-v", "--verbose", action="store_true")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("vessels", help="list the built-in vessels")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_vessels)

    p = sub.add_parser("hydrostatics", help="hydrostatic particulars and GZ curve")
    p.add_argument("vessel", help="built-in vessel name or vessel file")
    p.add_argument("--json", action="store_true")
    p.add_argument("--heel-max-deg", type=float, default=30.0)
    p.add_argument("--heel-step-deg", type=float, default=2.0)
    p.add_argument("--free-trim", action="store_true", help="trim freely at each heel")
    p.add_argument("--plot", help="write the GZ curve to this PNG")
    p.set_defaults(func=cmd_hydrostatics)

    p = sub.add_parser("hydro", help="(re)build the hydrodynamic database by BEM (capytaine)")
    p.add_argument("vessel")
    p.add_argument("--force", action="store_true", help="solve even if the database exists")
    p.add_argument("--ship", action="store_true", help="store it with the package (reference vessels)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--free-surface", action="store_true",
                   help="instead: the diffracted and radiated free-surface elevation at the watch points "
                        "(relative wave elevation beyond the incident wave)")
    p.add_argument("--check", action="store_true",
                   help="print every quality check of the database (damping, symmetry, A_inf, Haskind, spikes)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_hydro)

    p = sub.add_parser("rao", help="motion RAOs at the CoG for one wave heading")
    p.add_argument("vessel")
    p.add_argument("--heading-deg", type=float, required=True,
                   help="wave heading, deg: 180 head, 90 beam (waves going towards port), 0 following")
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", help="write the RAOs to this PNG")
    p.set_defaults(func=cmd_rao)

    p = sub.add_parser("response", help="short-term statistics in a JONSWAP sea state")
    p.add_argument("vessel")
    _sea_args(p)
    p.add_argument("--heading-deg", type=float, required=True)
    p.add_argument("--spreading-s", type=float, default=0.0, help="cos-2s spreading exponent (0: long-crested)")
    p.add_argument("--n-directions", type=int, default=15)
    p.add_argument("--viscous-model", choices=("constant", "eq7"), default="constant")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_response)

    p = sub.add_parser("report", help="frequency-domain response report with plots (the main job)")
    p.add_argument("vessel", nargs="?", default="wtiv")
    _sea_args(p)
    p.add_argument("--headings-deg", type=float, nargs="+", default=[90.0, 135.0, 180.0])
    p.add_argument("--out", default="out/report")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("validate", help="validation report against the reference papers")
    p.add_argument("--part", choices=("frequency", "time", "operability", "operations", "hulls"), default="frequency",
                   help="frequency domain (docs/validation.md), time domain (docs/validation_timedomain.md), "
                        "operability limits (docs/validation_operability.md) or operations: leg impact, relative "
                        "elevation, limits per heading, scatter operability, exceedance "
                        "(docs/validation_operations.md)")
    p.add_argument("--quick", action="store_true",
                   help="time part: 30 min records instead of 3 h; operability part: Table 3 sea state only")
    p.add_argument("--out", help="markdown file to write (default per part)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("import-wamit", help="convert a WAMIT database (.1/.3/.hst) to the project's netCDF")
    p.add_argument("prefix", help="path prefix of the WAMIT files (without extension)")
    p.add_argument("--out", required=True)
    p.add_argument("--rho", type=float, default=1025.0)
    p.add_argument("--g", type=float, default=9.81)
    p.add_argument("--ulen", type=float, default=1.0, help="WAMIT length scale ULEN, m")
    p.add_argument("--water-depth-m", type=float, default=math.inf)
    p.add_argument("--rotation-center-m", type=float, nargs=3, default=[0.0, 0.0, 0.0])
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_import_wamit)

    p = sub.add_parser("simulate", help="time-domain run (Cummins; optional nonlinear hydrostatics/Froude-Krylov)")
    p.add_argument("vessel")
    d = DEFAULT_SEA
    p.add_argument("--hs-m", type=float, default=d.hs_m, help=f"JONSWAP Hs, m (0: calm water; default {d.hs_m:g})")
    p.add_argument("--tp-s", type=float, default=d.tp_s, help=f"peak period, s (default {d.tp_s:g})")
    p.add_argument("--gamma", type=float, default=d.gamma, help=f"JONSWAP peak enhancement (default {d.gamma:g})")
    p.add_argument("--heading-deg", type=float, default=d.heading_deg,
                   help=f"wave heading, deg (going towards; default {d.heading_deg:g})")
    p.add_argument("--regular-amplitude-m", type=float, help="regular waves of this amplitude instead of JONSWAP")
    p.add_argument("--regular-period-s", type=float)
    p.add_argument("--duration-s", type=float, default=1200.0)
    p.add_argument("--dt-s", type=float, default=None,
                   help="time step, s (default: 0.1 s, smaller for small or fast hulls: TimeDomainTwin.default_dt)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--components", type=int, default=200, help="wave components (jittered method)")
    p.add_argument("--components-method", choices=("fft", "jittered"),
                   help="fft: uniform grid over the run length (linear default); jittered: --components bins "
                        "(nonlinear default)")
    p.add_argument("--nonlinear", action="store_true", help="nonlinear hydrostatics + Froude-Krylov")
    p.add_argument("--radiation", choices=("state_space", "convolution"), default="state_space")
    p.add_argument("--wells", choices=("static", "dynamic"), default="static")
    p.add_argument("--viscous-model", choices=("constant", "eq7"), default="constant")
    p.add_argument("--ramp-s", type=float, default=20.0, help="wave ramp-in, s (default 20)")
    p.add_argument("--skip-s", type=float, default=60.0, help="start-up left out of the statistics, s")
    p.add_argument("--out", help="write the run as a recording/1 rosbag2 (MCAP) directory")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out directory")
    p.add_argument("--result", help="also write every time series (CoG, wells, point kinematics, IMU) to this "
                                    "netCDF file")
    p.add_argument("--json", action="store_true")
    p.add_argument("--strict-radiation", action="store_true",
                   help="stop with an error when the state-space radiation fit misses its tolerance or is not passive (default: the most accurate passive fit, or the direct convolution, with a note)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("decay", help="free-decay test in calm water (period, damping)")
    p.add_argument("vessel")
    p.add_argument("--dof", choices=("roll", "heave", "pitch"), required=True)
    p.add_argument("--initial-deg", type=float, help="initial roll/pitch, deg")
    p.add_argument("--initial-m", type=float, help="initial heave, m")
    p.add_argument("--nonlinear", action="store_true")
    p.add_argument("--wells", choices=("static", "dynamic"), default="static")
    p.add_argument("--radiation", choices=("state_space", "convolution"), default="state_space")
    p.add_argument("--dt-s", type=float, default=None,
                   help="time step, s (default: 0.1 s, smaller for small or fast hulls: TimeDomainTwin.default_dt)")
    p.add_argument("--duration-s", type=float, help="default: 12 natural periods")
    p.add_argument("--json", action="store_true")
    p.add_argument("--strict-radiation", action="store_true",
                   help="stop with an error when the state-space radiation fit misses its tolerance or is not passive (default: the most accurate passive fit, or the direct convolution, with a note)")
    p.set_defaults(func=cmd_decay)

    p = sub.add_parser("operability", help="criteria utilisation per wave heading in one sea state (--hs-m, --tp-s), "
                                           "or limiting Hs per Tp and heading and scatter operability (--mode)")
    p.add_argument("vessel")
    p.add_argument("--hs-m", type=float, help="JONSWAP significant wave height, m (utilisation in one sea state)")
    p.add_argument("--tp-s", type=float, help="peak period, s (utilisation in one sea state)")
    p.add_argument("--gamma", type=float, default=None,
                   help=f"JONSWAP peak enhancement (default {DEFAULT_SEA.gamma:g}; with --scatter the table's)")
    p.add_argument("--mode", help="operation mode: limiting Hs per Tp and heading, governing criterion")
    p.add_argument("--scatter", help="with --mode: wave scatter diagram (scatter/1 YAML or CSV, or a built-in name "
                                     "such as north_atlantic_iacs34) for the operability in %% of time")
    p.add_argument("--tp-grid-s", type=float, nargs="+",
                   help="with --mode: peak periods, s (default: the scatter's columns, else 5-16 s)")
    p.add_argument("--heading-step-deg", type=float, default=15.0, help="with --mode: heading step (default 15)")
    p.add_argument("--hs-max-m", type=float, default=15.0, help="with --mode: upper end of the Hs search (default 15)")
    p.add_argument("--spreading-s", type=float, default=0.0, help="cos-2s spreading exponent (0: long-crested)")
    p.add_argument("--duration-h", type=float, default=3.0, help="exposure for most probable maxima, h (default 3)")
    p.add_argument("--criteria", help="criteria file (YAML) or built-in set name (default: the shipped one)")
    p.add_argument("--heading-deg", type=float,
                   help="current wave heading, deg (going towards; 180 head seas): utilisation there too")
    p.add_argument("--png", help="write the polar operability diagram (with --mode: limits and operability) to this PNG")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_operability)
    guard_numbers(ap)
    return ap


def main(argv=None, *, recording_sink=None) -> int:
    """The core's commands.  ``recording_sink``: the adapter's recording writer for ``simulate --out``
    (``vtwin_recording.twin_recording.recording_sink``), given by the command line at the top
    (:mod:`vtwin_bringup.cli`): the core imports no adapter package."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # a usage error (2, printed by argparse) or --help (0): a code, as for every error
        return int(e.code or 0) if isinstance(e.code, (int, type(None))) else 2
    args.recording_sink = recording_sink
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="vtwin: %(levelname)s: %(message)s")
    try:
        args.func(args)
    except VtwinError as exc:
        print(f"vtwin: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # out-of-range numbers from the core
        print(f"vtwin: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head & co.: not an error of ours
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
