#!/usr/bin/env python3
"""Benchmark of the default BEM settings chosen from the hull (``vtwin.hydro.bem_settings``).

For each hull a vessel file without ``hydrodynamics.omega_rad_s`` / ``hydrodynamics.panel_size_m``
is written to a temporary directory and built with ``vtwin.hydro.model.build_model``, which picks the
default frequency grid (``N`` frequencies over ``[w_lo, w_hi]``, widened to the natural frequencies)
and panel size ``p``.  Then, each in a child process of its own (``ru_maxrss`` is that process's peak
resident memory, capytaine's Fortran allocations included, which tracemalloc does not see), the
database is solved by ``vtwin.hydro.bem.solve(**vtwin.hydro.model.bem_arguments(model), progress=False)``:

* ``default``: the file as written, the settings vtwin chose;
* ``converged``: the same file with explicit ``panel_size_m: 0.6 p`` and
  ``omega_rad_s: {min: w_lo, max: w_hi, n: 2 N - 1}`` (half the spacing, the default's frequencies
  included): the baseline the default is measured against, in the same run;
* ``coarse`` (unless ``--no-coarse``): ``panel_size_m: 1.4 p`` on the default grid, to see whether a
  cheaper default would do.

Wave directions are left at the file default (0-180 deg every 15 deg) in every run.

Errors (the wave band: the middle 80 % of the default grid, ``w_lo + 0.1 (w_hi - w_lo)`` to
``w_hi - 0.1 (w_hi - w_lo)``), per free DOF i, against the converged database linearly
interpolated in omega to the run's grid (exact here: the converged grid contains the default one):

* ``A``, ``B``: max over the band of ``|M_ii - M0_ii|`` / max over the band of ``|M0_ii|``;
* ``X90``, ``X180``: the same for ``|X_i|`` in beam (90 deg) and head (180 deg) seas; "-" where the
  force is null by symmetry (its converged maximum below 0.1 % of the largest force, or moment, of
  any DOF at either heading);
* ``intrp``: the default database linearly interpolated to the converged grid's in-between
  frequencies against the converged values there (max over A, B, X90, X180 of the same ratio): the
  panel error plus the error of interpolating the 30-point grid.

Each database is also checked by ``vtwin.hydro.hydrocheck.check`` (negative damping, non-PSD damping,
spikes); the frequencies it flags are listed, and the errors are given a second time with them
dropped from both databases (what ``hydrocheck.repaired`` does in ``vtwin.hydro.bem.solve_checked``, the
path ``vtwin.hydro.model.load_database`` takes; ``--checked`` solves with ``solve_checked`` itself).

Usage::

    source scripts/env.sh
    python benchmarks/bem_defaults.py            # 3 boxes, ~14 min (--wtiv adds wtiv: +20 min or more)
    python benchmarks/bem_defaults.py --quick    # the model-scale box only, ~3 min
    python benchmarks/bem_defaults.py --save     # also writes results/bem_defaults.json + .txt
    python benchmarks/bem_defaults.py --keep DIR # keep the solves; rerun with it to resume after a kill

This is a benchmark, not a test: times depend on the machine and its load (recorded before and after).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import json
import math
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO / "ros_ws" / "src" / "vtwin"))
sys.path.insert(0, str(HERE))

from _machine import machine  # noqa: E402 -- benchmarks/ is the script's directory
from _worker import launch_worker  # noqa: E402

OUT = HERE / "results"
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
CONVERGED_PANEL = 0.6
COARSE_PANEL = 1.4
BAND = 0.8               # middle fraction of the default grid where errors are taken
NULL_FORCE = 1e-3        # |X_i| at a heading below this fraction of the largest force (moment): null
WORKER_TIMEOUT_S = 1800
FLAG = 0.05              # errors above this are flagged in the table


# ---------------------------------------------------------------------------------------------
# Hulls
# ---------------------------------------------------------------------------------------------

def box_doc(name, *, L, B, D, T, KG, radii, bilge=0.0, rho=1025.0, depth=math.inf, description=""):
    """A minimal box vessel document (``docs/vessel_file.md``) without a hydrodynamics block."""
    return {"schema": "vessel/1", "name": name, "description": description or name,
            "source": "benchmarks/bem_defaults.py",
            "environment": {"water_density_kg_m3": rho, "gravity_m_s2": 9.81, "water_depth_m": depth},
            "hull": {"box": {"length_m": L, "breadth_m": B, "depth_m": D, "bilge_radius_m": bilge}},
            "loading": {"draft_m": T, "cog_m": [L / 2, 0.0, KG], "radii_of_gyration_m": list(radii)},
            "points": {"bow": [L, 0.0, D]}}


def wtiv_doc():
    path = REPO / "ros_ws" / "src" / "vtwin" / "vtwin" / "data" / "vessels" / "wtiv.yaml"
    d = yaml.safe_load(path.read_text())
    d.pop("hydrodynamics", None)
    d["name"] = "wtiv_default_bem"
    return d


HULLS = {
    "box120": lambda: box_doc(
        "box120", L=120.0, B=36.0, D=16.0, T=7.0, KG=14.9, radii=(12.6, 33.0, 34.0),
        description="box 120 x 36 x 16 m at 7 m draft, KG 14.9 m"),
    "box_lb6": lambda: box_doc(
        "box_lb6", L=120.0, B=20.0, D=10.0, T=5.0, KG=7.0, radii=(7.0, 30.0, 30.0), bilge=2.0,
        description="box L/B 6, B/T 4: 120 x 20 x 10 m at 5 m draft, bilge radius 2 m, KG 7 m"),
    "model_box": lambda: box_doc(
        "model_box", L=0.9, B=0.45, D=0.3, T=0.15, KG=0.15, radii=(0.16, 0.23, 0.23), rho=1000.0,
        depth=1.0, description="model-scale box 0.9 x 0.45 x 0.3 m at 0.15 m draft, 1.0 m water, rho 1000"),
    "wtiv": wtiv_doc,
}


def write_doc(doc, path: Path, *, panel_size=None, omega=None) -> Path:
    d = copy.deepcopy(doc)
    h = d.setdefault("hydrodynamics", {}) if (panel_size is not None or omega is not None) else None
    if panel_size is not None:
        h["panel_size_m"] = float(panel_size)
    if omega is not None:
        h["omega_rad_s"] = {"min": float(omega[0]), "max": float(omega[1]), "n": int(omega[2])}
    if not d.get("hydrodynamics"):
        d.pop("hydrodynamics", None)
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


# ---------------------------------------------------------------------------------------------
# Worker (one solve per child process)
# ---------------------------------------------------------------------------------------------

def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # kB on Linux


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run_worker(spec_path: str):
    spec = json.loads(Path(spec_path).read_text())
    started, load = time.strftime("%Y-%m-%d %H:%M:%S"), os.getloadavg()[0]
    from vtwin.hydro import bem
    from vtwin.hydro.model import bem_arguments, build_model
    model = build_model(spec["vessel_file"])
    args = bem_arguments(model)
    bem.import_capytaine()                      # import capytaine before the baseline RSS
    before = rss_mb()
    c0 = cpu_s()
    t0 = time.perf_counter()
    if spec.get("checked"):
        ds = bem.solve_checked(**args, free=model.free, panel_size=model.vessel.hydro.panel_size, progress=False)
    else:
        ds = bem.solve(**args, progress=False)
    solve_s = time.perf_counter() - t0
    from vtwin.hydro import hydrocheck
    rep = hydrocheck.check(ds, free=model.free)
    beta = np.asarray(ds.wave_direction.values)
    ib = [int(np.argmin(np.abs(beta - np.radians(b)))) for b in (90.0, 180.0)]
    X = np.asarray(ds.excitation_force.values)[:, ib, :]
    np.savez(spec["result"], omega=np.asarray(ds.omega.values),
             A=np.diagonal(ds.added_mass.values, axis1=1, axis2=2),
             B=np.diagonal(ds.radiation_damping.values, axis1=1, axis2=2),
             X90=np.abs(X[:, 0, :]), X180=np.abs(X[:, 1, :]),
             beta_deg=np.degrees(beta[ib]))
    h = model.vessel.hydro
    info = dict(started=started, load_average_start=load, solve_s=solve_s, cpu_s=cpu_s() - c0,
                rss_before_mb=before, peak_rss_mb=peak_rss_mb(),
                hull_panels=int(ds.attrs["hull_panels"]), lid_panels=int(ds.attrs["lid_panels"]),
                symmetry=str(ds.attrs["symmetry"]), lid_z=float(ds.attrs["lid_z"]), panel_size_m=float(h.panel_size),
                omega_min=float(h.omega[0]), omega_max=float(h.omega[-1]), n_omega=int(h.omega.size),
                n_directions=int(h.wave_directions.size), auto=list(h.auto), notes=list(h.notes),
                free_dofs=[d for d, f in zip(DOFS, model.free) if f],
                flagged=[hydrocheck.describe(b) for b in rep["bad_frequencies"]],
                flagged_omega=[b["omega_rad_s"] for b in rep["bad_frequencies"]],
                quality_notes=json.loads(ds.attrs.get("quality_notes", "[]")))
    Path(spec["result"] + ".json").write_text(json.dumps(info))


def launch(vessel_file: Path, tag: str, tmp: Path, *, checked: bool = False):
    """Solve one vessel file in a fresh interpreter; (arrays, info) or (None, info with 'error')."""
    result = str(tmp / tag)
    spec = Path(result + ".spec.json")
    text = json.dumps({"vessel_file": str(vessel_file), "vessel_text": Path(vessel_file).read_text(),
                       "result": result, "checked": checked})
    if (spec.exists() and spec.read_text() == text and Path(result + ".json").exists()
            and Path(result + ".npz").exists()):        # --keep DIR of an interrupted run: reuse the solve
        info = json.loads(Path(result + ".json").read_text())
        info["reused"] = True
        return dict(np.load(result + ".npz")), info
    for stale in (Path(result + ".json"), Path(result + ".npz")):
        stale.unlink(missing_ok=True)
    spec.write_text(text)
    arrays, info = launch_worker(__file__, spec, result, WORKER_TIMEOUT_S)
    if arrays is not None:
        Path(result + ".json").write_text(json.dumps(info))  # with wall_s, for a --keep rerun
    return arrays, info


# ---------------------------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------------------------

def null_scale(ref):
    """Per DOF, the excitation below which it counts as null by symmetry: NULL_FORCE times the largest
    |X| over both headings of the DOFs of its kind (forces surge-heave, moments roll-yaw)."""
    m = np.maximum(np.max(np.abs(ref["X90"]), axis=0), np.max(np.abs(ref["X180"]), axis=0))
    return NULL_FORCE * np.concatenate([np.full(3, m[:3].max()), np.full(3, m[3:].max())])


def dropped(arrays, omegas):
    """The arrays without the rows at the given frequencies (those hydrocheck flags)."""
    if not omegas:
        return arrays
    keep = ~np.isclose(arrays["omega"][:, None], np.asarray(omegas)[None, :], rtol=1e-12, atol=0).any(axis=1)
    return {k: (v[keep] if k != "beta_deg" else v) for k, v in arrays.items()}


def interp(w_to, w_from, y):
    """Linear interpolation in omega of y (omega, dof) from grid w_from to w_to."""
    return np.stack([np.interp(w_to, w_from, y[:, j]) for j in range(y.shape[1])], axis=1)


def errors(run, ref, band, free):
    """Per quantity and DOF: max_band |run - ref| / max_band |ref| (ref interpolated to run's grid)."""
    w = run["omega"]
    m = (w >= band[0] - 1e-12) & (w <= band[1] + 1e-12)
    out, where = {}, {}
    xscale = null_scale(ref)
    for q in ("A", "B", "X90", "X180"):
        r = interp(w, ref["omega"], ref[q])[m]
        d = np.abs(run[q][m] - r)
        s = np.max(np.abs(r), axis=0)
        out[q], where[q] = {}, {}
        for j, dof in enumerate(DOFS):
            if dof not in free:
                continue
            if q.startswith("X") and np.max(np.abs(ref[q][:, j])) < xscale[j]:
                out[q][dof], where[q][dof] = None, None
                continue
            out[q][dof] = float(np.max(d[:, j]) / s[j]) if s[j] > 0 else None
            where[q][dof] = float(w[m][int(np.argmax(d[:, j]))])
    return out, where


def interp_errors(run, ref, band, free):
    """The run interpolated to the reference's frequencies that are not on its own grid."""
    w = ref["omega"]
    off = ~np.isclose(w[:, None], run["omega"][None, :], rtol=1e-9, atol=0).any(axis=1)
    m = off & (w >= band[0]) & (w <= band[1])
    xscale = null_scale(ref)
    out = {}
    for j, dof in enumerate(DOFS):
        if dof not in free:
            continue
        e = []
        for q in ("A", "B", "X90", "X180"):
            r = ref[q][m, j]
            if q.startswith("X") and np.max(np.abs(ref[q][:, j])) < xscale[j]:
                continue
            s = np.max(np.abs(ref[q][(w >= band[0]) & (w <= band[1]), j]))
            y = np.interp(w[m], run["omega"], run[q][:, j])
            e.append(float(np.max(np.abs(y - r)) / s) if s > 0 else 0.0)
        out[dof] = max(e) if e else None
    return out


# ---------------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------------

def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def run_hull(name, tmp: Path, *, coarse: bool, checked: bool):
    from vtwin.hydro.model import build_model
    doc = HULLS[name]()
    hdir = tmp / name
    hdir.mkdir(exist_ok=True)
    f_def = write_doc(doc, hdir / "default.yaml")
    model = build_model(f_def)
    h = model.vessel.hydro
    p, w = float(h.panel_size), np.asarray(h.omega)
    n = int(w.size)
    runs = {"default": f_def,
            "converged": write_doc(doc, hdir / "converged.yaml", panel_size=CONVERGED_PANEL * p,
                                   omega=(w[0], w[-1], 2 * n - 1))}
    if coarse:
        runs["coarse"] = write_doc(doc, hdir / "coarse.yaml", panel_size=COARSE_PANEL * p, omega=(w[0], w[-1], n))
    span = w[-1] - w[0]
    band = (float(w[0] + 0.5 * (1 - BAND) * span), float(w[-1] - 0.5 * (1 - BAND) * span))
    hull = dict(name=name, description=doc["description"], default_panel_size_m=p,
                default_omega=dict(min=float(w[0]), max=float(w[-1]), n=n), notes=list(h.notes),
                band_rad_s=band, runs={})
    print(f"\n{name}: {doc['description']}")
    print(f"  default: panel {p:.4g} m, omega {w[0]:.4g}-{w[-1]:.4g} rad/s x {n}; "
          + "; ".join(h.notes))
    arrays = {}
    for tag, f in runs.items():
        print(f"  {tag} ...", end="", flush=True)
        a, info = launch(f, f"{name}_{tag}", tmp, checked=checked)
        print(f" {fmt(info.get('wall_s'), '.1f')} s" + (f"  ERROR {info['error']}" if "error" in info else
                                                       f" ({info['hull_panels']}+{info['lid_panels']} panels)")
              + (f" (reused from {info['started']})" if info.get("reused") else ""))
        hull["runs"][tag] = info
        arrays[tag] = a
    ref, ref_info = arrays.get("converged"), hull["runs"]["converged"]
    for tag in runs:
        info = hull["runs"][tag]
        if arrays[tag] is None or ref is None:
            continue
        info["time_ratio_to_converged"] = info["solve_s"] / ref_info["solve_s"]
        info["peak_rss_ratio_to_converged"] = info["peak_rss_mb"] / ref_info["peak_rss_mb"]
        if tag != "converged":
            free = info["free_dofs"]
            run_c, ref_c = dropped(arrays[tag], info["flagged_omega"]), dropped(ref, ref_info["flagged_omega"])
            for suffix, (x, x0) in (("", (arrays[tag], ref)), ("_checked", (run_c, ref_c))):
                e, at = errors(x, x0, band, free)
                info["errors" + suffix], info["errors_at_omega" + suffix] = e, at
                info["max_error" + suffix] = max((v for q in e.values() for v in q.values() if v is not None),
                                                 default=None)
                if tag == "default":
                    info["interp_errors" + suffix] = interp_errors(x, x0, band, free)
    return hull


def _err_rows(lines, hulls, key, interp_key):
    head = f"{'hull':10s} {'setting':9s} {'band rad/s':>13s} {'qty':5s} " + " ".join(f"{d:>7s}" for d in DOFS)
    lines += [head, "-" * len(head)]
    for hu in hulls:
        for tag, r in hu["runs"].items():
            if key not in r:
                continue
            band = f"{hu['band_rad_s'][0]:.3g}-{hu['band_rad_s'][1]:.3g}"
            rows = [(q, r[key][q]) for q in ("A", "B", "X90", "X180")]
            if interp_key in r:
                rows.append(("intrp", r[interp_key]))
            for q, e in rows:
                cells = []
                for d in DOFS:
                    v = e.get(d)
                    cells.append(f"{'-' if v is None else format(v, '.3f') + ('*' if v > FLAG else ' '):>7s}")
                lines.append(f"{hu['name']:10s} {tag:9s} {band:>13s} {q:5s} " + " ".join(cells))
                band = ""


def table(hulls, solver):
    lines = []
    head = (f"{'hull':10s} {'setting':9s} {'panel m':>8s} {'n_w':>4s} {'panels':>10s} {'lid z':>7s} {'solve s':>8s} "
            f"{'x conv':>7s} {'cpu s':>7s} {'load':>5s} {'peak MB':>8s} {'+MB':>6s} {'max err':>8s} {'checked':>8s} "
            f"{'flagged':>7s}")
    lines += [head, "-" * len(head)]
    for hu in hulls:
        for tag, r in hu["runs"].items():
            if "error" in r:
                lines.append(f"{hu['name']:10s} {tag:9s} ERROR: {r['error']}")
                continue
            lines.append(
                f"{hu['name']:10s} {tag:9s} {r['panel_size_m']:8.4g} {r['n_omega']:4d} "
                f"{str(r['hull_panels']) + '+' + str(r['lid_panels']):>10s} {r['lid_z']:7.3g} {r['solve_s']:8.1f} "
                f"{fmt(r.get('time_ratio_to_converged'), '7.2f')} {r['cpu_s']:7.1f} {r['load_average_start']:5.2f} "
                f"{r['peak_rss_mb']:8.0f} "
                f"{r['peak_rss_mb'] - r['rss_before_mb']:6.0f} {fmt(r.get('max_error')):>8s} "
                f"{fmt(r.get('max_error_checked')):>8s} {len(r['flagged_omega']):7d}"
                + (f"  (reused: solved {r['started']})" if r.get("reused") else ""))
    lines += ["", f"errors against converged in the wave band, per DOF (max over the band of |run - conv| / max over "
              f"the band of |conv|), databases as {solver} returns them; * > {FLAG:.0%}; - null by symmetry"]
    _err_rows(lines, hulls, "errors", "interp_errors")
    lines += ["", "the same with the frequencies vtwin.hydro.hydrocheck.check flags dropped from both databases (what "
              "hydrocheck.repaired does; solve_checked, the path of vtwin.hydro.model.load_database, first re-solves them "
              "with a lid half as deep); only the runs with a flagged frequency:"]
    changed = [dict(hu, runs={t: r for t, r in hu["runs"].items()
                              if "errors_checked" in r and (r["flagged_omega"] or
                                                            hu["runs"]["converged"].get("flagged_omega"))})
               for hu in hulls]
    _err_rows(lines, changed, "errors_checked", "interp_errors_checked")
    lines += ["", "frequencies hydrocheck flags (vtwin.hydro.hydrocheck.check on each database):"]
    for hu in hulls:
        for tag, r in hu["runs"].items():
            for f in r.get("flagged", []):
                lines.append(f"  {hu['name']} {tag}: {f}")
            for n in r.get("quality_notes", []):
                lines.append(f"  {hu['name']} {tag} (solve_checked): {n}")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the model-scale box only")
    ap.add_argument("--hull", action="append", choices=sorted(HULLS), help="hull(s) to run (repeatable)")
    ap.add_argument("--wtiv", action="store_true", help="also the wtiv vessel file without its hydrodynamics block")
    ap.add_argument("--no-coarse", action="store_true", help="skip the 1.4x panel run")
    ap.add_argument("--checked", action="store_true",
                    help="solve with vtwin.hydro.bem.solve_checked (re-solve and drop flagged frequencies) instead of solve")
    ap.add_argument("--save", action="store_true", help="write results/bem_defaults.json and .txt")
    ap.add_argument("--keep", metavar="DIR", help="keep the vessel files and solved arrays in DIR; solves already "
                    "there for the same vessel file are reused (resume an interrupted run; marked in the report)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        return run_worker(a.worker)
    names = a.hull or (["model_box"] if a.quick else ["box120", "model_box", "box_lb6"])
    if a.wtiv and "wtiv" not in names:
        names.append("wtiv")
    solver = "vtwin.hydro.bem.solve_checked" if a.checked else "vtwin.hydro.bem.solve"
    report = dict(machine=machine(), load_average_start=os.getloadavg(), started=time.strftime("%Y-%m-%d %H:%M:%S"),
                  method=__doc__.split("\n\n", 1)[1].split("Usage::", 1)[0].strip(), solver=solver,
                  converged_panel_factor=CONVERGED_PANEL, coarse_panel_factor=None if a.no_coarse else COARSE_PANEL,
                  band_fraction=BAND, hulls=[])
    print(f"default BEM settings against converged ones ({solver}); machine: {report['machine']}; "
          f"load average {report['load_average_start'][0]:.2f}")
    t_start = time.perf_counter()
    if a.keep:
        Path(a.keep).mkdir(parents=True, exist_ok=True)
    with (contextlib.nullcontext(a.keep) if a.keep else tempfile.TemporaryDirectory(prefix="bem_defaults_")) as tmp:
        for name in names:
            report["hulls"].append(run_hull(name, Path(tmp), coarse=not a.no_coarse, checked=a.checked))
    report["load_average_end"] = os.getloadavg()
    report["total_wall_s"] = time.perf_counter() - t_start
    lines = [f"default BEM settings (vtwin.hydro.bem_settings) against converged ones (panel {CONVERGED_PANEL:g}x, "
             f"2x denser grid) solved in the same run by {solver}",
             f"machine: {report['machine']}; load average {report['load_average_start'][0]:.2f} at start, "
             f"{report['load_average_end'][0]:.2f} at end (the machine is shared); total {report['total_wall_s']:.0f} s",
             "wave band = middle 80 % of each hull's default grid; panels = hull + lid (lid z, m); solve s = the "
             "solve in its own process; x conv = solve time / converged; cpu s = its user + system time (all "
             "threads); load = 1-min load average when it started; peak MB = ru_maxrss of that process, "
             "+MB = peak minus RSS before the solve (after imports); max err = max over A, B, X90, X180 and "
             "free DOFs; checked = the same without the frequencies hydrocheck flags; flagged = their number", ""]
    for hu in report["hulls"]:
        lines.append(f"{hu['name']}: {hu['description']}; default panel {hu['default_panel_size_m']:.4g} m, "
                     f"omega {hu['default_omega']['min']:.4g}-{hu['default_omega']['max']:.4g} rad/s x "
                     f"{hu['default_omega']['n']}" + ("; " + "; ".join(hu["notes"]) if hu["notes"] else ""))
    lines.append("")
    lines += table(report["hulls"], solver)
    lines.append("")
    lines.append("intrp: the default database linearly interpolated to the converged grid's in-between "
                 "frequencies (max over A, B, X90, X180): panel error + interpolation of the default grid")
    text = "\n".join(lines)
    print("\n" + text)
    if a.save:
        OUT.mkdir(exist_ok=True)
        (OUT / "bem_defaults.json").write_text(json.dumps(report, indent=1, default=float))
        (OUT / "bem_defaults.txt").write_text(text + "\n")
        print(f"\nwrote {OUT / 'bem_defaults.json'} and .txt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
