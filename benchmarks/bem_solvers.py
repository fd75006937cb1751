#!/usr/bin/env python3
"""Benchmark of the radiation-diffraction solvers: capytaine (through vtwin.hydro.bem) and pyHAMS.

For a box barge (and, with ``--mesh``, a vessel mesh) it solves the same
problem with

* capytaine without / with the port-starboard symmetry, without / with a lid,
* pyHAMS (HAMS, Liu 2019) on the full mesh, on the half mesh with its y
  symmetry, and with its waterplane-lid irregular-frequency removal,

each in a subprocess of its own, and reports the wall time, the peak resident
memory (``ru_maxrss`` of that process: native allocations included, unlike
tracemalloc), and the agreement of A, B and X with capytaine without
symmetry (same lid setting) at each omega.  It also checks the memory of
capytaine's nested-symmetry matrix cache with and without vtwin's cache
clearing.

Usage::

    PYTHONPATH=ros_ws/src/vtwin python benchmarks/bem_solvers.py            # box barge, ~6-8 min
    PYTHONPATH=ros_ws/src/vtwin python benchmarks/bem_solvers.py --quick    # coarse, ~1 min
    PYTHONPATH=ros_ws/src/vtwin python benchmarks/bem_solvers.py \\
        --mesh hull.stl --dz -6.5 --rotation-center 50 0 0                  # and a vessel
    PYTHONPATH=ros_ws/src/vtwin python benchmarks/bem_solvers.py \
        --vessel wtiv --no-box --quick --repeat 1 --out benchmarks/results/bem_wtiv.json

Writes ``benchmarks/results/bem_solvers.json`` and prints a table.  This is a
benchmark, not a test: numbers depend on the machine and on its load (the load
average is recorded before and after).

Relative differences (``rel_A``, ``rel_B`` at each omega): max over i, j of
``|M_ij - M0_ij| / sqrt(s_i s_j)`` with ``s_i = max_omega |M0_ii|`` (each
term against the scale of its DOFs, so couplings and rotations count fairly);
``rel_X``: max over directions and DOFs of ``|X - X0| / max_(omega, beta) |X0_i|``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO / "ros_ws" / "src" / "vtwin"))
sys.path.insert(0, str(HERE))
from _worker import launch_worker  # noqa: E402 -- benchmarks/ is the script's directory

RHO = 1025.0
G_HAMS = 9.80665   # HAMS hard-codes g = 9.80665 m/s^2 and rho = 1025 kg/m^3 (WavDynMods.f90)
DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
WORKER_TIMEOUT_S = 1200


# ---------------------------------------------------------------------------------------------
# Meshes
# ---------------------------------------------------------------------------------------------

def box_barge(quick: bool):
    """Closed box 60 x 16 x 10 m at 5 m draft, 1.5 x 1.33 x 1.25 m panels (quick: 30 x 8 x 6 m at 3 m).

    An even number of panels across the beam, so that no panel straddles the centreline and
    the symmetric solve uses exactly the same panels as the plain one.
    """
    from vtwin.hydro import bem
    from vtwin.hydro.mesh import PanelMesh
    cpt = bem.import_capytaine()
    if quick:
        size, draft, res = (30.0, 8.0, 6.0), 3.0, (15, 4, 4)
    else:
        size, draft, res = (60.0, 16.0, 10.0), 5.0, (40, 12, 8)
    m = cpt.mesh_parallelepiped(size=size, resolution=res, center=(0.0, 0.0, size[2] / 2 - draft))
    faces = [f if len(f) == 4 else [*f, f[-1]] for f in np.asarray(m.faces).tolist()]
    return PanelMesh(np.asarray(m.vertices), np.asarray(faces), name="box_barge")


def file_mesh(path: str, dz: float):
    """A mesh file read by capytaine (format from the extension), moved up by dz, PanelMesh."""
    from vtwin.hydro import bem
    from vtwin.hydro.mesh import PanelMesh
    cpt = bem.import_capytaine()
    m = cpt.load_mesh(path).merged()
    faces = [f if len(f) == 4 else [*f, f[-1]] for f in np.asarray(m.faces).tolist()]
    v = np.asarray(m.vertices) + np.array([0.0, 0.0, dz])
    return PanelMesh(v, np.asarray(faces), name=Path(path).stem)


def vessel_mesh(name: str):
    """A reference (or any) vessel's whole-hull mesh in the hydro frame, as the twin solves it."""
    from vtwin.hydro.model import build_model
    return build_model(name).hull_mesh_hydro()


def load_case_mesh(case):
    if case["mesh"] == "box":
        return box_barge(case["quick"])
    if case["mesh"].startswith("vessel:"):
        return vessel_mesh(case["mesh"][len("vessel:"):])
    return file_mesh(case["mesh"], case["dz"])


# ---------------------------------------------------------------------------------------------
# Workers (run in a subprocess each)
# ---------------------------------------------------------------------------------------------

def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def cpu_s() -> float:
    """User + system CPU time of this process (all its threads), s."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # kB on Linux


def worker_capytaine(case, cfg):
    from vtwin.hydro import bem
    mesh = load_case_mesh(case)
    omega, beta = np.asarray(case["omega"]), np.asarray(case["beta"])
    bem.import_capytaine()
    before = rss_mb()
    c0 = cpu_s()
    t0 = time.perf_counter()
    ds = bem.solve(mesh, rotation_center=case["rotation_center"], omega=omega, wave_directions=beta,
                   rho=RHO, g=G_HAMS, water_depth=np.inf, symmetric=cfg["symmetric"], lid=cfg["lid"],
                   progress=False, name=mesh.name, method=cfg.get("method", "indirect"))
    solve_s = time.perf_counter() - t0
    out = dict(
        A=ds.added_mass.values, B=ds.radiation_damping.values, A_inf=ds.added_mass_inf.values,
        X=ds.excitation_force.values)
    info = dict(solve_s=solve_s, cpu_s=cpu_s() - c0, rss_before_mb=before, peak_rss_mb=peak_rss_mb(),
                hull_panels=int(ds.attrs["hull_panels"]), lid_panels=int(ds.attrs["lid_panels"]),
                symmetry=ds.attrs["symmetry"], lid_z=float(ds.attrs["lid_z"]))
    return out, info


def _write_pnl(path, vertices, faces, title, *, y_symmetry=0, flip=False):
    """HAMS panel file: 1-based nodes, 3 or 4 vertices per panel, normals out of the body."""
    lines = [f"    --------------{title}---------------", "",
             "    # Number of Panels, Nodes, X-Symmetry and Y-Symmetry",
             f"    {len(faces):8d}    {len(vertices):8d}    {0:8d}    {y_symmetry:8d}", "",
             "    #Start Definition of Node Coordinates     ! node_number   x   y   z"]
    lines += [f"{i + 1:8d}{v[0]:18.8f}{v[1]:18.8f}{v[2]:18.8f}" for i, v in enumerate(vertices)]
    lines += ["   #End Definition of Node Coordinates", "",
              "   #Start Definition of Node Relations   ! panel_number  number_of_vertices   "
              "Vertex1_ID   Vertex2_ID   Vertex3_ID   (Vertex4_ID)"]
    for i, face in enumerate(faces):
        u = list(dict.fromkeys(face))            # capytaine repeats the last vertex of a triangle
        if flip:
            u = u[::-1]
        lines.append(f"{i + 1:8d}{len(u):5d}" + "".join(f"{x + 1:10d}" for x in u))
    lines += ["   #End Definition of Node Relations", "", "    --------------End Mesh File---------------", ""]
    Path(path).write_text("\n".join(lines))


def worker_hams(case, cfg):
    import pyhams.pyhams as ph
    from vtwin.hydro import bem
    mesh = load_case_mesh(case)
    full = bem._to_capytaine_mesh(mesh, mesh.name)
    hull = full.immersed_part()
    omega, beta = np.asarray(case["omega"]), np.asarray(case["beta"])
    work = Path(tempfile.mkdtemp(prefix="hams_"))
    ph.create_hams_dirs(str(work))
    if cfg["symmetric"]:
        if not bem.is_xoz_symmetric(hull):
            raise RuntimeError("mesh is not y-symmetric: no HAMS symmetric run")
        half = hull.clipped(origin=(0.0, 0.0, 0.0), normal=(0.0, -1.0, 0.0))
        _write_pnl(work / "Input" / "HullMesh.pnl", half.vertices, np.asarray(half.faces).tolist(),
                   "Hull Mesh File", y_symmetry=1)
        panels = 2 * half.nb_faces
    else:
        _write_pnl(work / "Input" / "HullMesh.pnl", hull.vertices, np.asarray(hull.faces).tolist(),
                   "Hull Mesh File")
        panels = hull.nb_faces
    lid_panels = 0
    if cfg["lid"]:
        # HAMS removes irregular frequencies with a mesh of the interior waterplane at z = 0 exactly,
        # normals up (as in pyHAMS' test case); capytaine's lid has them down, hence flip.
        lid = hull.generate_lid(z=0.0)
        if cfg["symmetric"]:
            lid = lid.clipped(origin=(0.0, 0.0, 0.0), normal=(0.0, -1.0, 0.0))
        v = np.array(lid.vertices)
        v[:, 2] = 0.0
        _write_pnl(work / "Input" / "WaterplaneMesh.pnl", v, np.asarray(lid.faces).tolist(),
                   "Waterplane Mesh File", y_symmetry=int(cfg["symmetric"]), flip=True)
        lid_panels = lid.nb_faces * (2 if cfg["symmetric"] else 1)
    ph.write_hydrostatic_file(projectDir=str(work))
    # pyHAMS writes "Waterdepth -{waterDepth}": HAMS reads H < 0 as deep water, so waterDepth=1 means inf.
    ph.write_control_file(projectDir=str(work), waterDepth=1.0, incFLim=1, iFType=3, oFType=3,
                          numFreqs=len(omega), freqList=list(omega), numHeadings=len(beta),
                          headingList=list(np.degrees(beta)), refBodyCenter=[0.0, 0.0, 0.0],
                          refBodyLen=1.0, irr=int(cfg["lid"]), numThreads=os.cpu_count() or 1)
    # pyHAMS formats the reference point with free spacing; HAMS reads it as (26x, 3f12.3).
    ctrl = work / "Input" / "ControlFile.in"
    rc = case["rotation_center"]
    text = "\n".join(("    Reference_body_center " + "".join(f"{x:12.3f}" for x in rc))
                     if line.strip().startswith("Reference_body_center") else line
                     for line in ctrl.read_text().splitlines())
    ctrl.write_text(text + "\n")
    before = rss_mb()
    c0 = cpu_s()
    t0 = time.perf_counter()
    log = open(work / "hams_stdout.txt", "w")
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(log.fileno(), 1)                 # HAMS prints a lot from Fortran
    try:
        ph.run_hams(str(work))
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        log.close()
    solve_s = time.perf_counter() - t0
    a, b, w1 = ph.read_wamit1(str(work / "Output" / "Wamit_format" / "Buoy.1"))
    _mod, _ph, re, im, w3, heads = ph.read_wamit3(str(work / "Output" / "Wamit_format" / "Buoy.3"))
    # .1: A_ij / rho and B_ij / (rho omega), i = force, j = motion; rows at omega = -1 (inf) and 0.
    idx = [int(np.argmin(np.abs(w1 - w))) for w in omega]
    if not np.allclose(w1[idx], omega, rtol=1e-5):
        raise RuntimeError(f"HAMS frequencies {w1[idx]} differ from {omega}")
    A = np.moveaxis(a[:, :, idx], 2, 0).transpose(0, 2, 1) * RHO       # (omega, radiating, influenced)
    B = np.moveaxis(b[:, :, idx], 2, 0).transpose(0, 2, 1) * RHO * omega[:, None, None]
    A_inf = a[:, :, int(np.argmin(np.abs(w1 + 1.0)))].T * RHO
    # .3: X / (rho g), WAMIT's e^{+i omega t}: capytaine's X is the complex conjugate.
    idx3 = [int(np.argmin(np.abs(w3 - w))) for w in omega]
    ih = [int(np.argmin(np.abs(heads - np.degrees(b_)))) for b_ in beta]
    X = np.conj(re + 1j * im)[ih][:, :, idx3] * RHO * G_HAMS       # (beta, dof, omega)
    X = np.transpose(X, (2, 0, 1))
    info = dict(solve_s=solve_s, cpu_s=cpu_s() - c0, rss_before_mb=before, peak_rss_mb=peak_rss_mb(),
                hull_panels=int(panels),
                lid_panels=int(lid_panels), symmetry="y" if cfg["symmetric"] else "none", lid_z=0.0 if cfg["lid"] else None,
                workdir=str(work))
    return dict(A=A, B=B, A_inf=A_inf, X=X), info


def worker_leak(case, cfg):
    """RSS after each frequency of raw capytaine with two reflection symmetries (nested matrices)."""
    from vtwin.hydro import bem
    cpt = bem.import_capytaine()
    mesh = load_case_mesh(case)
    hull = bem._to_capytaine_mesh(mesh, mesh.name).immersed_part()
    quarter = hull.clipped(origin=(0, 0, 0), normal=(0, -1, 0)).clipped(origin=(0, 0, 0), normal=(-1, 0, 0))
    nested = cpt.ReflectionSymmetricMesh(half=cpt.ReflectionSymmetricMesh(half=quarter, plane="yOz"), plane="xOz")
    body = cpt.FloatingBody(mesh=nested, dofs=cpt.rigid_body_dofs(rotation_center=case["rotation_center"]))
    solver = cpt.BEMSolver(green_function=cpt.Delhommeau(tabulation_cache_dir=str(bem.capytaine_cache_dir())))
    trace = [rss_mb()]
    t0 = time.perf_counter()
    for w in case["omega"]:
        pbs = [cpt.RadiationProblem(body=body, omega=w, radiating_dof=d, rho=RHO) for d in DOFS]
        pbs.append(cpt.DiffractionProblem(body=body, omega=w, wave_direction=np.pi, rho=RHO))
        solver.solve_all(pbs, keep_details=False, progress_bar=False, _check_wavelength=False)
        if cfg["clear"]:
            bem._clear_capytaine_caches(solver)
        trace.append(rss_mb())
    info = dict(solve_s=time.perf_counter() - t0, peak_rss_mb=peak_rss_mb(), rss_trace_mb=trace,
                hull_panels=int(nested.nb_faces), growth_mb_per_freq=float(np.polyfit(
                    np.arange(len(trace) - 1), np.asarray(trace[1:]), 1)[0]))
    return {}, info


def worker_memory(case, cfg):
    """Peak RSS of vtwin.hydro.bem.solve on a larger barge (100 x 20 x 6 m draft, 1.5 m panels) for a grid
    of cfg["n_omega"] frequencies: flat in the number of frequencies if nothing accumulates."""
    from vtwin.hydro import bem
    from vtwin.hydro.mesh import PanelMesh
    cpt = bem.import_capytaine()
    m = cpt.mesh_parallelepiped(size=(100.0, 20.0, 12.0), resolution=(66, 13, 8), center=(0.0, 0.0, 0.0))
    faces = [f if len(f) == 4 else [*f, f[-1]] for f in np.asarray(m.faces).tolist()]
    mesh = PanelMesh(np.asarray(m.vertices), np.asarray(faces), name="big_barge")
    omega = np.linspace(0.3, 1.2, cfg["n_omega"])
    before = rss_mb()
    t0 = time.perf_counter()
    ds = bem.solve(mesh, rotation_center=(0.0, 0.0, 0.0), omega=omega, wave_directions=[np.pi],
                   rho=RHO, symmetric=cfg["symmetric"], lid=True, progress=False, name="big_barge")
    return {}, dict(solve_s=time.perf_counter() - t0, rss_before_mb=before, peak_rss_mb=peak_rss_mb(),
                    n_omega=int(cfg["n_omega"]), hull_panels=int(ds.attrs["hull_panels"]),
                    lid_panels=int(ds.attrs["lid_panels"]), symmetry=ds.attrs["symmetry"])


WORKERS = {"capytaine": worker_capytaine, "hams": worker_hams, "leak": worker_leak, "memory": worker_memory}


def run_worker(spec_path: str):
    spec = json.loads(Path(spec_path).read_text())
    out, info = WORKERS[spec["cfg"]["solver"]](spec["case"], spec["cfg"])
    np.savez(spec["result"], **out)
    Path(spec["result"] + ".json").write_text(json.dumps(info))


# ---------------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------------

def machine():
    cpu = "unknown"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mem = None
    with contextlib.suppress(OSError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = round(int(line.split()[1]) / 1024**2, 1)
    versions = {}
    for pkg in ("capytaine", "pyhams", "numpy", "scipy"):
        try:
            from importlib import metadata
            versions[pkg] = metadata.version(pkg)
        except Exception:  # noqa: BLE001 - report what is there
            versions[pkg] = None
    return dict(cpu=cpu, logical_cores=os.cpu_count(), memory_gib=mem, python=platform.python_version(),
                platform=platform.platform(), versions=versions)


def launch(case, cfg, tmp):
    """Run one configuration in a fresh interpreter; return (arrays, info) or (None, error info)."""
    result = str(Path(tmp) / f"{case['name']}_{cfg['name']}")
    spec = Path(result + ".spec.json")
    spec.write_text(json.dumps({"case": case, "cfg": cfg, "result": result}))
    return launch_worker(__file__, spec, result, WORKER_TIMEOUT_S)


def rel_matrix(m, m0):
    """Per omega: max_ij |m - m0| / sqrt(s_i s_j), s_i = max_omega |m0_ii|."""
    s = np.max(np.abs(np.diagonal(m0, axis1=-2, axis2=-1)), axis=0) if m0.ndim == 3 else np.abs(np.diag(m0))
    scale = np.sqrt(np.outer(s, s))
    scale[scale == 0] = np.inf
    return np.max(np.abs(m - m0) / scale, axis=(-2, -1))


def rel_excitation(x, x0):
    """Per omega: max over beta, dof of |x - x0| / max_(omega, beta) |x0_dof|."""
    s = np.max(np.abs(x0), axis=(0, 1))
    s[s == 0] = np.inf
    return np.max(np.abs(x - x0) / s, axis=(1, 2))


def rel_diag_by_dof(m, m0):
    """Per DOF: max_omega |m_ii - m0_ii| / max_omega |m0_ii|."""
    d, d0 = np.diagonal(m, axis1=-2, axis2=-1), np.diagonal(m0, axis1=-2, axis2=-1)
    s = np.max(np.abs(d0), axis=0)
    s[s == 0] = np.inf
    return dict(zip(DOFS, (np.max(np.abs(d - d0), axis=0) / s).tolist()))


def rel_excitation_by_dof(x, x0):
    s = np.max(np.abs(x0), axis=(0, 1))
    s[s == 0] = np.inf
    return dict(zip(DOFS, (np.max(np.abs(x - x0), axis=(0, 1)) / s).tolist()))


def compare(arrays, ref):
    return dict(
        diag_A_by_dof=rel_diag_by_dof(arrays["A"], ref["A"]),
        diag_B_by_dof=rel_diag_by_dof(arrays["B"], ref["B"]),
        X_by_dof=rel_excitation_by_dof(arrays["X"], ref["X"]),
        rel_A=rel_matrix(arrays["A"], ref["A"]).tolist(),
        rel_B=rel_matrix(arrays["B"], ref["B"]).tolist(),
        rel_X=rel_excitation(arrays["X"], ref["X"]).tolist(),
        rel_A_inf=float(rel_matrix(arrays["A_inf"], ref["A_inf"])),
    )


def configurations(include_hams: bool, hams_lid: bool = True):
    cfgs = [
        dict(name="cpt_nosym_nolid", solver="capytaine", symmetric=False, lid=False),
        dict(name="cpt_sym_nolid", solver="capytaine", symmetric=True, lid=False),
        dict(name="cpt_nosym_lid", solver="capytaine", symmetric=False, lid=True),
        dict(name="cpt_sym_lid", solver="capytaine", symmetric=True, lid=True),
        dict(name="cpt_sym_lid_direct", solver="capytaine", symmetric=True, lid=True, method="direct"),
    ]
    if include_hams:
        cfgs += [
            dict(name="hams_nosym_nolid", solver="hams", symmetric=False, lid=False),
            dict(name="hams_sym_nolid", solver="hams", symmetric=True, lid=False),
        ]
        if hams_lid:
            cfgs.append(dict(name="hams_nosym_lid", solver="hams", symmetric=False, lid=True))
    return cfgs


def hams_available():
    try:
        import pyhams.pyhams  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - any import failure is reported
        return f"pyHAMS cannot be imported: {type(exc).__name__}: {exc}"
    return None


def fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", help="a vessel mesh file (any format capytaine reads), solved too")
    ap.add_argument("--dz", type=float, default=0.0, help="vertical shift putting --mesh in the earth frame, m")
    ap.add_argument("--rotation-center", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                    help="rotation centre for --mesh, m (default: origin)")
    ap.add_argument("--vessel", action="append", default=[],
                    help="a vessel (built-in name or file) solved on its own mesh about its CoG; repeatable")
    ap.add_argument("--quick", action="store_true", help="coarse box and grid (about a minute)")
    ap.add_argument("--no-hams", action="store_true", help="skip pyHAMS")
    ap.add_argument("--no-box", action="store_true", help="only --mesh / --vessel")
    ap.add_argument("--no-hams-lid", action="store_true",
                    help="skip pyHAMS with its lid (about 4x its plain solve; over 10 min on a 2,400-panel hull)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="runs of each configuration; the fastest is reported (default 2: the machine may be shared)")
    ap.add_argument("--out", default=str(HERE / "results" / "bem_solvers.json"))
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return run_worker(args.worker)

    omega = np.linspace(0.25, 2.0, 6 if args.quick else 15)
    beta = np.radians([0.0, 45.0, 90.0, 135.0, 180.0])
    cases = []
    if not args.no_box:
        cases.append(dict(name="box_barge", mesh="box", dz=0.0, quick=args.quick, rotation_center=[0.0, 0.0, 0.0],
                          omega=omega.tolist(), beta=beta.tolist()))
    if args.mesh:
        cases.append(dict(name=Path(args.mesh).stem, mesh=str(Path(args.mesh).resolve()), dz=args.dz,
                          quick=args.quick, rotation_center=list(args.rotation_center or (0.0, 0.0, 0.0)),
                          omega=omega.tolist(), beta=beta.tolist()))
    for name in args.vessel:
        from vtwin.hydro.model import build_model
        rc = build_model(name).cog_hydro
        cases.append(dict(name=Path(name).stem, mesh=f"vessel:{name}", dz=0.0, quick=args.quick,
                          rotation_center=[float(x) for x in rc], omega=omega.tolist(), beta=beta.tolist()))
    hams_problem = None if not args.no_hams else "skipped (--no-hams)"
    if hams_problem is None:
        hams_problem = hams_available()
    report = dict(machine=machine(), load_average_start=os.getloadavg(), repeat=args.repeat, started=time.strftime("%Y-%m-%d %H:%M:%S"),
                  grid=dict(omega_rad_s=omega.tolist(), wave_direction_deg=np.degrees(beta).tolist()),
                  metrics=__doc__.split("Relative differences", 1)[1].strip(),
                  hams_status=hams_problem or "ok", cases=[])
    print(f"machine: {report['machine']['cpu']}, {report['machine']['logical_cores']} logical cores, "
          f"{report['machine']['memory_gib']} GiB; load average {report['load_average_start'][0]:.2f}")
    if hams_problem:
        print(f"pyHAMS: {hams_problem}")
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bem_bench_") as tmp:
        for case in cases:
            results = {}
            rows = []
            for cfg in configurations(include_hams=hams_problem is None, hams_lid=not args.no_hams_lid):
                print(f"  {case['name']}: {cfg['name']} ...", end="", flush=True)
                runs = []
                for _ in range(args.repeat):
                    arrays, info = launch(case, cfg, tmp)
                    print(f" {fmt(info.get('wall_s'), '.1f')} s" + (f"  ERROR {info['error']}" if "error" in info else ""),
                          end="", flush=True)
                    runs.append((arrays, info))
                    if "error" in info:
                        break
                print()
                arrays, info = runs[-1]
                if "error" not in info:   # fastest run; its own peak RSS (they agree to a few MB)
                    arrays, info = min(runs, key=lambda r: r[1]["solve_s"])
                    info = dict(info, solve_s_runs=[r[1]["solve_s"] for r in runs])
                results[cfg["name"]] = (arrays, info)
            for cfg in configurations(include_hams=hams_problem is None, hams_lid=not args.no_hams_lid):
                arrays, info = results[cfg["name"]]
                ref_name = "cpt_nosym_lid" if cfg["lid"] else "cpt_nosym_nolid"
                ref_arrays, ref_info = results[ref_name]
                row = dict(config=cfg, reference=ref_name, **info)
                if arrays is not None and ref_arrays is not None and arrays:
                    row["agreement"] = compare(arrays, ref_arrays)
                    row["time_ratio"] = info["solve_s"] / ref_info["solve_s"]
                    row["peak_rss_ratio"] = info["peak_rss_mb"] / ref_info["peak_rss_mb"]
                rows.append(row)
            leak = {}
            for clear in ((False, True) if case["mesh"] == "box" else ()):   # needs x and y symmetry
                c = dict(case, omega=case["omega"][:8])
                _, info = launch(c, dict(name=f"leak_{'clear' if clear else 'keep'}", solver="leak", clear=clear), tmp)
                leak["cleared" if clear else "not_cleared"] = info
            report["cases"].append(dict(name=case["name"], configs=rows, nested_symmetry_cache=leak))
            print_table(case["name"], rows, leak, omega)
        if not args.quick:
            mem = []
            for n in (2, 8):
                cfg = dict(name=f"memory_sym_{n}", solver="memory", symmetric=True, n_omega=n)
                print(f"  memory scaling: bem.solve, big barge, {n} frequencies ...", end="", flush=True)
                _, info = launch(dict(name="big_barge"), cfg, tmp)
                print(f" {fmt(info.get('wall_s'), '.1f')} s" + (f"  ERROR {info['error']}" if "error" in info else ""))
                mem.append(info)
            report["memory_scaling"] = mem
            for info in mem:
                if "error" not in info:
                    print(f"bem.solve on {info['hull_panels']}+{info['lid_panels']} panels (symmetry "
                          f"{info['symmetry']}), {info['n_omega']} frequencies + inf: peak RSS "
                          f"{info['peak_rss_mb']:.0f} MB ({info['rss_before_mb']:.0f} MB before), "
                          f"{info['solve_s']:.0f} s")
    report["load_average_end"] = os.getloadavg()
    report["total_wall_s"] = time.perf_counter() - t_start
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    print(f"\nwrote {out} ({report['total_wall_s']:.0f} s; load average at end "
          f"{report['load_average_end'][0]:.2f})")


def print_table(name, rows, leak, omega):
    print(f"\n{name}: solve time and peak RSS of each solver process (+MB: peak minus RSS before the "
          "solve, after imports; cpu s: user + system time of the solve, all threads); x ref: ratio to "
          "capytaine without symmetry, same lid setting; rel: "
          "agreement with it (max over omega)")
    head = (f"{'config':22s} {'panels':>11s} {'solve s':>8s} {'x ref':>6s} {'cpu s':>6s} {'peak MB':>8s} {'+MB':>6s} {'x ref':>6s} "
            f"{'rel A':>8s} {'rel B':>8s} {'rel X':>8s} {'rel Ainf':>8s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        if "error" in r:
            print(f"{r['config']['name']:22s} ERROR: {r['error']}")
            continue
        ag = r.get("agreement", {})
        panels = f"{r['hull_panels']}+{r['lid_panels']}"
        print(f"{r['config']['name']:22s} {panels:>11s} {r['solve_s']:8.1f} {fmt(r.get('time_ratio'), '6.2f')} "
              f"{fmt(r.get('cpu_s'), '6.1f')} "
              f"{r['peak_rss_mb']:8.0f} {r['peak_rss_mb'] - r['rss_before_mb']:6.0f} "
              f"{fmt(r.get('peak_rss_ratio'), '6.2f')} "
              f"{fmt(max(ag['rel_A']) if ag else None, '8.1e')} {fmt(max(ag['rel_B']) if ag else None, '8.1e')} "
              f"{fmt(max(ag['rel_X']) if ag else None, '8.1e')} {fmt(ag.get('rel_A_inf'), '8.1e')}")
    print("\nper omega (rad/s):        " + " ".join(f"{w:6.3f}" for w in omega))
    for r in rows:
        ag = r.get("agreement")
        if not ag or r["config"]["name"] in ("cpt_nosym_lid", "cpt_nosym_nolid"):
            continue
        for key in ("rel_A", "rel_B", "rel_X"):
            print(f"{r['config']['name'][:18]:18s} {key:6s} " + " ".join(f"{x:6.3f}" for x in ag[key]))
    print("\nper DOF, max over omega of |M_ii - M0_ii| / max |M0_ii| (A, B) and of |X - X0| / max |X0| (X):")
    print(f"{'config':22s} {'':3s} " + " ".join(f"{d:>7s}" for d in DOFS))
    for r in rows:
        ag = r.get("agreement")
        if not ag or r["config"]["name"] in ("cpt_nosym_lid", "cpt_nosym_nolid"):
            continue
        for key, lab in (("diag_A_by_dof", "A"), ("diag_B_by_dof", "B"), ("X_by_dof", "X")):
            print(f"{r['config']['name']:22s} {lab:3s} " + " ".join(f"{ag[key][d]:7.4f}" for d in DOFS))
    for k, info in leak.items():
        if "error" in info:
            print(f"nested-symmetry cache, {k}: ERROR {info['error']}")
            continue
        tr = info["rss_trace_mb"]
        print(f"nested-symmetry cache ({info['hull_panels']} panels), {k:11s}: RSS {tr[0]:.0f} -> "
              f"{tr[-1]:.0f} MB over {len(tr) - 1} frequencies ({info['growth_mb_per_freq']:+.1f} MB/frequency), "
              f"peak {info['peak_rss_mb']:.0f} MB")


if __name__ == "__main__":
    sys.exit(main())
