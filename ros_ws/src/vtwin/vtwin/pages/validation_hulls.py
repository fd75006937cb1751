"""Hulls the project was not tuned on, at default settings (``vtwin validate --part hulls``).

Each hull is a vessel file with no ``hydrodynamics`` block: the BEM grid and panels come from
:mod:`vtwin.hydro.bem_settings`, the database is built, checked and repaired (:mod:`vtwin.hydro.hydrocheck`), and
the time-domain twin runs with the default radiation model (:func:`vtwin.hydro.radiation.robust_fit`).  Per
hull the page shows

* the database checks after repair (and what was repaired);
* heave and roll free decays of the time-domain twin against the frequency domain: the damped period
  against T_n / sqrt(1 - zeta^2) with T_n from w_n = sqrt(C / (M + A(w_n))), and the damping ratio
  against B(w_n) / (2 sqrt((M + A(w_n)) C)) (uncoupled, of the DOF's own term);
* for the spherical buoy (a ``hull.mesh_file`` hull), heave added mass and damping against Hulme's
  published coefficients of the floating hemisphere;
* for the truncated vertical cylinder (a ``hull.offsets`` hull in finite depth), heave added mass and
  damping against the eigenfunction matching of Yeung (1981) (:mod:`vtwin.hydro.cylinder_reference`);
* the amplitude of heave and roll in regular beam waves of small amplitude at 0.8 w_n (least squares
  at the wave frequency over periods 10-30, with the free oscillation at w_n and a drift fitted beside
  it) against the RAO at that frequency.

:func:`hull_family` is the family; :func:`run_hull` the measurements of one (the tests call it with the
tolerances in ``tests/test_hull_family.py``); :func:`write_page` the page ``docs/validation_hulls.md``.
"""

from __future__ import annotations

import copy
import json
import math
import time
from pathlib import Path

import numpy as np

from vtwin import DOF_NAMES
from vtwin.hydro.cylinder_reference import heave_coefficients
from vtwin.hydro.hydrocheck import notes_of
from vtwin.hydro.model import build_model, load_database
from vtwin.dynamics.response import compute_rao, critical_damping, natural_frequency
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin, decay_test
from vtwin.hydro.vessel import parse_vessel
from vtwin.hydro.waves import WaveField


def _box(name, L, B, D, T, kg, r, *, bilge=0.0, depth=float("inf"), rho=1025.0, free=("sway", "heave", "roll"),
         description=""):
    """A box vessel document: radii ``r`` = [kxx, kyy, kzz]; soft sway spring (natural period ~ 10 x roll)."""
    m = rho * L * B * T
    return {
        "schema": "vessel/1", "name": name, "description": description or f"box {L:g} x {B:g} x {D:g} m, T {T:g} m",
        "source": "vtwin.pages.validation_hulls: proportions chosen to span L/B 2-8 and B/T 2-6, not tuned",
        "environment": {"water_density_kg_m3": rho, "gravity_m_s2": 9.81, "water_depth_m": depth},
        "hull": {"box": {"length_m": L, "breadth_m": B, "depth_m": D, "bilge_radius_m": bilge}},
        "loading": {"draft_m": T, "cog_m": [L / 2, 0.0, kg], "radii_of_gyration_m": list(r), "free_dofs": list(free)},
        "mooring": {"horizontal_stiffness": {"surge_N_m": 0.0, "sway_N_m": 1e-3 * m * 9.81 / B, "yaw_N_m_rad": 0.0}},
        "points": {"deck_centre": [L / 2, 0.0, D], "deck_edge": [L / 2, B / 2, D]},
    }


# Hulme, A. (1982) "The wave forces acting on a floating hemisphere undergoing forced periodic
# oscillations", J. Fluid Mech. 121, 443-463: heave added mass A33 / (rho 2/3 pi R^3) and damping
# B33 / (rho 2/3 pi R^3 omega) against K R = omega^2 R / g (deep water).  Values from the table of
# heave coefficients as transcribed in LHEEA/Hulme_Heaving_Sphere, file comparison/HulmeResult.dat
# (a verification code of Ecole Centrale de Nantes; the transcription does not number the table;
# another transcription labels the surge coefficients "table 2", so heave is presumably table 1).
#            K R     A33     B33
HULME_HEAVE = [
    (0.1, 0.8627, 0.1816),
    (0.3, 0.7157, 0.3254),
    (0.5, 0.5861, 0.3391),
    (0.8, 0.4698, 0.2899),
    (1.0, 0.4284, 0.2484),
    (1.6, 0.3871, 0.1469),
    (2.0, 0.3884, 0.1031),
    (2.5, 0.3988, 0.0674),
    (3.0, 0.4111, 0.0452),
]


def write_gdf(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "vtwin") -> Path:
    """A WAMIT .gdf panel file (ULEN 1, no symmetry; triangles repeat their last vertex)."""
    lines = [title, "1.0 9.81", "0 0", str(len(faces))]
    for f in faces:
        idx = list(f) if len(f) == 4 else [f[0], f[1], f[2], f[2]]
        lines += [" ".join(f"{c:.9g}" for c in vertices[i]) for i in idx]
    path.write_text("\n".join(lines) + "\n")
    return path


def _buoy(workdir: Path) -> dict:
    """A spherical buoy of radius 5 m floating at its centre, from a mesh file (``hull.mesh_file``)."""
    from vtwin.hydro.bem import import_capytaine

    R = 5.0
    m = import_capytaine().mesh_sphere(radius=R, center=(0.0, 0.0, R), resolution=(20, 40), name="buoy")
    path = write_gdf(Path(workdir) / "buoy_sphere_r5.gdf", np.asarray(m.vertices), np.asarray(m.faces),
                     "sphere of radius 5 m, centre 5 m above the baseline")
    return {
        "schema": "vessel/1", "name": "buoy_sphere", "description": "spherical buoy R 5 m at half immersion (mesh file)",
        "source": "vtwin.pages.validation_hulls; heave coefficients against Hulme (1982)",
        "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": 9.81, "water_depth_m": float("inf")},
        "hull": {"mesh_file": str(path), "length_between_perpendiculars_m": 2 * R, "depth_m": 2 * R},
        "loading": {"draft_m": R, "cog_m": [0.0, 0.0, 0.6 * R], "radii_of_gyration_m": [0.5 * R, 0.5 * R, 0.5 * R],
                    "free_dofs": ["heave", "roll"]},
        "points": {"top": [0.0, 0.0, 2 * R]},
    }


def _wigley(name="wigley_80x12", L=80.0, B=12.0, T=5.0, D=8.0) -> dict:
    """A ship-like ``hull.offsets`` hull: Wigley's parabolic form y = B/2 (1 - (2 xi)^2)(1 - (1 - z/T)^2)
    below the waterline (xi = x / L - 1/2), wall-sided above it."""
    xs = np.linspace(0.0, L, 21)
    zs = np.unique(np.concatenate([np.linspace(0.0, T, 11), [D]]))
    xi = xs / L - 0.5
    zz = np.minimum(zs, T)
    hb = 0.5 * B * np.outer(1 - (2 * xi) ** 2, 1 - (1 - zz / T) ** 2)
    hb = np.maximum(hb, 0.0)
    cb = 4.0 / 9.0  # block coefficient of the Wigley form: (2/3) x (2/3)
    return {
        "schema": "vessel/1", "name": name, "description": f"Wigley hull {L:g} x {B:g} m, T {T:g} m (offsets)",
        "source": "vtwin.pages.validation_hulls: Wigley's analytic hull form, not tuned",
        "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": 9.81, "water_depth_m": float("inf")},
        "hull": {"offsets": {"stations_x_m": xs.tolist(), "waterlines_z_m": zs.tolist(),
                             "half_breadths_m": hb.round(6).tolist()}},
        "loading": {"draft_m": T, "cog_m": [L / 2, 0.0, 0.8 * T], "radii_of_gyration_m": [0.35 * B, 0.25 * L, 0.25 * L],
                    "free_dofs": ["sway", "heave", "roll", "pitch"]},
        "mooring": {"horizontal_stiffness": {"surge_N_m": 0.0, "sway_N_m": 1e-3 * 1025 * cb * L * B * T * 9.81 / B,
                                             "yaw_N_m_rad": 0.0}},
        "points": {"bow": [L, 0.0, D]},
    }


def _cylinder(name="cylinder_r5", R=5.0, T=5.0, D=9.0, depth=20.0) -> dict:
    """A truncated vertical cylinder (a buoy) as a ``hull.offsets`` hull: circular stations, cosine-spaced
    towards the ends, wall-sided; finite depth (h / T = 4)."""
    th = np.linspace(0.0, math.pi, 25)
    xs = R * (1.0 - np.cos(th))
    zs = np.unique(np.concatenate([np.linspace(0.0, T, 6), [D]]))
    hb = np.sqrt(np.maximum(R * R - (xs - R) ** 2, 0.0))
    kg = 0.5 * T  # ballasted: KB = T / 2, BM = R^2 / (4 T) = 1.25 m, so GM = BM
    return {
        "schema": "vessel/1", "name": name,
        "description": f"truncated vertical cylinder R {R:g} m, T {T:g} m in {depth:g} m of water (offsets)",
        "source": "vtwin.pages.validation_hulls; heave coefficients against the eigenfunction matching of Yeung (1981)",
        "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": 9.81, "water_depth_m": depth},
        "hull": {"offsets": {"stations_x_m": xs.round(6).tolist(), "waterlines_z_m": zs.tolist(),
                             "half_breadths_m": np.repeat(hb[:, None], zs.size, axis=1).round(6).tolist()}},
        "loading": {"draft_m": T, "cog_m": [R, 0.0, kg], "radii_of_gyration_m": [0.45 * D, 0.45 * D, 0.7 * R],
                    "free_dofs": ["heave", "roll"]},
        "points": {"top": [R, 0.0, D]},
    }


def hull_family(workdir: str | Path | None = None) -> dict:
    """name -> vessel document.  Proportions span L/B 2-8 and B/T 2-6, full and model scale, deep and
    finite water, sharp and round bilges, box, offsets and mesh-file hulls; KG and radii are typical of
    each type, not fitted.  ``workdir`` receives the mesh file of the buoy (left out without it)."""
    fam = {
        "barge_120x36": _box("barge_120x36", 120.0, 36.0, 16.0, 7.0, 14.9, (12.6, 33.0, 34.0),
                             description="flat barge, L/B 3.3, B/T 5.1"),
        "pontoon_48x24": _box("pontoon_48x24", 48.0, 24.0, 12.0, 4.0, 7.0, (8.4, 14.0, 15.0), bilge=1.5,
                              description="square pontoon with bilge radius, L/B 2, B/T 6"),
        "slender_96x12": _box("slender_96x12", 96.0, 12.0, 9.0, 6.0, 4.6, (4.5, 26.0, 26.0), bilge=2.0,
                              description="slender hull, L/B 8, B/T 2, bilge radius 2 m"),
        "model_section": _box("model_section", 0.90, 0.45, 0.30, 0.15, 0.17, (0.16, 0.27, 0.28), bilge=0.03,
                              depth=1.0, rho=1000.0,
                              description="basin model section 0.9 x 0.45 m in 1.0 m of water, B/T 3"),
        "wigley_80x12": _wigley(),
        "cylinder_r5": _cylinder(),
    }
    if workdir is not None:
        fam["buoy_sphere"] = _buoy(Path(workdir))
    return fam


def hulme_comparison(model, ds) -> dict | None:
    """Heave A33 and B33 of a hemisphere (the buoy) against Hulme's table at his K R inside the grid."""
    R = model.vessel.loading.draft_aft
    rho, g = model.vessel.environment.water_density, model.vessel.environment.gravity
    vol = 2.0 / 3.0 * math.pi * R ** 3
    om = ds.omega.values
    rows = []
    for kr, a_ref, b_ref in HULME_HEAVE:
        w = math.sqrt(kr * g / R)
        if not om[0] <= w <= om[-1]:
            continue
        a = float(np.interp(w, om, ds.added_mass.values[:, 2, 2])) / (rho * vol)
        b = float(np.interp(w, om, ds.radiation_damping.values[:, 2, 2])) / (rho * vol * w)
        rows.append({"kR": kr, "a33": a, "a33_hulme": a_ref, "b33": b, "b33_hulme": b_ref,
                     "a_error": a / a_ref - 1, "b_error": b / b_ref - 1})
    return {"rows": rows, "max_error": max((max(abs(r["a_error"]), abs(r["b_error"])) for r in rows), default=None)}


CYLINDER_KA = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0)
"""k_0 a of the cylinder comparison (those inside the default grid are used)."""


def cylinder_comparison(model, ds, radius: float) -> dict:
    """Heave A33 and B33 of the truncated cylinder against :func:`vtwin.hydro.cylinder_reference.heave_coefficients`
    at the k_0 a of :data:`CYLINDER_KA` inside the grid; errors of B33 also relative to the largest
    reference B33 of the rows (the scale of the damping in the band)."""
    env = model.vessel.environment
    rho, g, h, T = env.water_density, env.gravity, env.water_depth, model.vessel.loading.draft_aft
    norm = rho * math.pi * radius ** 2 * T
    om = ds.omega.values
    rows = []
    for ka in CYLINDER_KA:
        k = ka / radius
        w = math.sqrt(g * k * math.tanh(k * h))
        if not om[0] <= w <= om[-1]:
            continue
        ref = heave_coefficients(w, radius, T, h, rho=rho, g=g)
        a = float(np.interp(w, om, ds.added_mass.values[:, 2, 2]))
        b = float(np.interp(w, om, ds.radiation_damping.values[:, 2, 2]))
        rows.append({"k0a": ka, "omega_rad_s": w, "a33": a / norm, "a33_ref": ref["a33"] / norm,
                     "b33": b / (norm * w), "b33_ref": ref["b33"] / (norm * w),
                     "a_error": a / ref["a33"] - 1, "b_error": b / ref["b33"] - 1,
                     "b_error_of_peak": 0.0, "ref_truncation_change": ref["truncation_change"],
                     "ref_energy_flux_error": ref["b33_energy_flux"] / ref["b33"] - 1})
    if rows:
        peak = max(r["b33_ref"] * r["omega_rad_s"] for r in rows)
        for r in rows:
            r["b_error_of_peak"] = (r["b33"] - r["b33_ref"]) * r["omega_rad_s"] / peak
    return {"rows": rows, "radius_m": radius, "normalisation": "A33 / (rho pi a^2 T), B33 / (rho pi a^2 T omega)"}


def harmonic_amplitude(t, x, w, *, others=(), t0=0.0) -> float:
    """Amplitude of x at frequency w over t >= t0, by least squares on cos/sin of w and of ``others``
    (the free oscillation at a natural frequency, which a lightly damped DOF keeps from the start) plus a
    constant and a trend (a soft mooring's slow drift)."""
    k = t >= t0
    tt = t[k] - t[k][0]
    cols = [np.ones_like(tt), tt]
    for f in (w, *others):
        cols += [np.cos(f * tt), np.sin(f * tt)]
    c, *_ = np.linalg.lstsq(np.stack(cols, axis=1), x[k], rcond=None)
    return float(math.hypot(c[2], c[3]))


def run_hull(doc: dict, *, regular: bool = True) -> dict:
    """The measurements of one hull (JSON-able; see the module docstring)."""
    t0 = time.perf_counter()
    vessel = parse_vessel(copy.deepcopy(doc), source=doc["name"], base=Path.cwd())
    model = build_model(vessel)
    ds = load_database(model, progress=False)
    quality = json.loads(ds.attrs["quality"])["after_repair"]
    t_db = time.perf_counter() - t0
    twin = TimeDomainTwin(model, ds)
    h = model.vessel.hydro
    out = {"name": doc["name"], "description": doc["description"],
           "grid_rad_s": [float(h.omega[0]), float(h.omega[-1]), int(h.omega.size)],
           "panel_size_m": float(h.panel_size), "hull_panels": int(ds.attrs.get("hull_panels", 0)),
           "database_s": t_db, "quality_ok": bool(quality["ok"]), "quality_notes": notes_of(ds),
           "checks": {k: c.get("ok") for k, c in quality["checks"].items()}, "decays": {}, "regular": {}}
    if "mesh_file" in doc["hull"] and doc["name"].startswith("buoy_sphere"):
        out["hulme"] = hulme_comparison(model, ds)
    if doc["name"].startswith("cylinder"):
        out["cylinder"] = cylinder_comparison(model, ds, radius=0.5 * max(doc["hull"]["offsets"]["stations_x_m"]))
    g = model.vessel.environment.gravity
    scale = model.vessel.loading.draft_aft
    for dof, x0 in (("heave", 0.1 * scale), ("roll", math.radians(3.0))):
        i = DOF_NAMES.index(dof)
        wn = natural_frequency(model, ds, i)
        bc = critical_damping(model, ds, i)
        zeta_fd = float(np.interp(wn, ds.omega.values, ds.radiation_damping.values[:, i, i]) / bc)
        tn = 2 * math.pi / wn
        dt = min(tn / 80.0, twin.default_dt())
        res, ana = decay_test(twin, dof, x0, dt_s=dt, duration_s=12 * tn)
        d = ana.as_dict()
        td_expect = tn / math.sqrt(max(1 - zeta_fd ** 2, 1e-6))
        out["decays"][dof] = {"natural_period_fd_s": tn, "damped_period_fd_s": td_expect,
                              "period_td_s": d["period_s"], "period_error": d["period_s"] / td_expect - 1,
                              "zeta_fd": zeta_fd, "zeta_td": d["damping_ratio"],
                              "radiation": res.info["radiation"], "notes": list(res.info["notes"])}
    if regular:
        beta = math.pi / 2
        for dof in ("heave", "roll"):
            i = DOF_NAMES.index(dof)
            wn = natural_frequency(model, ds, i)
            w = 0.8 * wn  # off resonance: a steady state within 30 periods whatever the damping
            amp = 0.01 * scale
            rao = compute_rao(model, ds, headings=[beta], omega=np.array([w]))
            expect = float(abs(rao.xi[0, 0, i])) * amp
            T = 2 * math.pi / w
            wf = WaveField.regular(amp, T, beta, g=g, water_depth=model.vessel.environment.water_depth)
            opts = SimulationOptions(duration_s=30 * T, dt_s=min(T / 60.0, twin.default_dt(waves=wf)), ramp_s=4 * T)
            res = twin.simulate(wf, opts)
            got = harmonic_amplitude(res.t, res.x[:, i], w, others=(wn,), t0=10 * T)
            out["regular"][dof] = {"omega_rad_s": w, "wave_amplitude_m": amp, "rao_amplitude": expect,
                                   "td_amplitude": got, "error": got / expect - 1 if expect > 0 else float("nan")}
    out["total_s"] = time.perf_counter() - t0
    return out


def write_page(path: str | Path = "docs/validation_hulls.md", *, names=None) -> dict:
    """Run the family and write the page; returns the numbers (also ``docs/validation/validation_hulls.json``)."""
    from vtwin.base.jsonsafe import json_safe

    import tempfile

    with tempfile.TemporaryDirectory(prefix="vtwin-hulls-") as work:
        fam = hull_family(work)
        names = list(fam) if names is None else list(names)
        results = [run_hull(fam[n]) for n in names]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    (path.parent / "validation").mkdir(exist_ok=True)
    (path.parent / "validation" / "validation_hulls.json").write_text(json.dumps(json_safe(results), indent=1))
    L = ["# Validation: hulls the project was not tuned on, at default settings", "",
         "Generated by `./vtwin validate --part hulls` (`vtwin.pages.validation_hulls`); every number below is computed in "
         "the run that wrote this page. Each vessel file has no `hydrodynamics` block: grid and panels come from "
         "the hull (`docs/vessel_file.md`, *Default BEM settings*), the database is checked and repaired, the "
         "twin runs with its default radiation model. Tolerances are those of `tests/test_hull_family.py`.", "",
         "| hull | grid rad/s | panel m | hull panels | database s (load time when cached) | checks | repaired / noted |",
         "|---|---|---|---|---|---|---|"]
    for r in results:
        g = r["grid_rad_s"]
        L.append(f"| {r['name']}: {r['description']} | {g[0]:.3g}-{g[1]:.3g} x {g[2]} | {r['panel_size_m']:.3g} | "
                 f"{r['hull_panels']} | {r['database_s']:.0f} | {'passed' if r['quality_ok'] else 'FAILED'} | "
                 f"{'; '.join(r['quality_notes']) or 'nothing'} |")
    L += ["", "## Free decays: time domain against frequency domain", "",
          "Damped period expected T_n / sqrt(1 - zeta^2), T_n from w_n = sqrt(C / (M + A(w_n))); damping ratio "
          "expected B(w_n) / b_cr of the DOF's own term (the decay also feels the coupled DOFs and the whole "
          "B(w) curve, so zeta agrees only roughly).", "",
          "| hull | DOF | T_n FD s | T_d expected s | T_d twin s | error | zeta FD | zeta twin | radiation |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        for dof, d in r["decays"].items():
            L.append(f"| {r['name']} | {dof} | {d['natural_period_fd_s']:.4g} | {d['damped_period_fd_s']:.4g} | "
                     f"{d['period_td_s']:.4g} | {100 * d['period_error']:+.2f} % | {d['zeta_fd']:.4f} | "
                     f"{d['zeta_td']:.4f} | {d['radiation']} |")
    L += ["", "## Regular beam waves: time domain against the RAO", "",
          "Wave amplitude 1 % of the draft at 0.8 w_n; amplitude at the wave frequency by least squares over "
          "periods 10-30 (the free oscillation at w_n and a drift fitted beside it).", "",
          "| hull | DOF | omega rad/s | RAO x a | twin | error |", "|---|---|---|---|---|---|"]
    for r in results:
        for dof, d in r["regular"].items():
            unit = "m" if dof == "heave" else "rad"
            L.append(f"| {r['name']} | {dof} | {d['omega_rad_s']:.4g} | {d['rao_amplitude']:.4g} {unit} | "
                     f"{d['td_amplitude']:.4g} {unit} | {100 * d['error']:+.2f} % |")
    for r in results:
        if r.get("hulme"):
            L += ["", f"## {r['name']}: heave against Hulme (1982), floating hemisphere", "",
                  "A33 / (rho 2/3 pi R^3) and B33 / (rho 2/3 pi R^3 omega) of the default database (the mesh file's "
                  "400 immersed panels), interpolated to Hulme's K R inside the grid.", "",
                  "| K R | A33 | Hulme | error | B33 | Hulme | error |", "|---|---|---|---|---|---|---|"]
            for x in r["hulme"]["rows"]:
                L.append(f"| {x['kR']:g} | {x['a33']:.4f} | {x['a33_hulme']:.4f} | {100 * x['a_error']:+.2f} % | "
                         f"{x['b33']:.4f} | {x['b33_hulme']:.4f} | {100 * x['b_error']:+.2f} % |")
    for r in results:
        if r.get("cylinder"):
            c = r["cylinder"]
            L += ["", f"## {r['name']}: heave against the eigenfunction matching of Yeung (1981)", "",
                  f"{c['normalisation']} of the default database ({r['hull_panels']} hull panels), interpolated to "
                  "k_0 a inside the grid, against `vtwin.hydro.cylinder_reference` (Yeung's formulation; his paper gives "
                  "figures only, so the reference numbers are computed here). Its truncation: the change from half "
                  "the terms; its damping also from the far-field energy flux. B33 error also as a fraction of "
                  "the largest reference B33 of the rows (the damping decays as exp(-2 k T) above the peak).", "",
                  "| k0 a | omega rad/s | A33 | reference | error | B33 | reference | error | of peak | "
                  "reference truncation | energy flux vs pressure |", "|---|---|---|---|---|---|---|---|---|---|---|"]
            for x in c["rows"]:
                L.append(f"| {x['k0a']:g} | {x['omega_rad_s']:.4g} | {x['a33']:.4f} | {x['a33_ref']:.4f} | "
                         f"{100 * x['a_error']:+.2f} % | {x['b33']:.4f} | {x['b33_ref']:.4f} | "
                         f"{100 * x['b_error']:+.2f} % | {100 * x['b_error_of_peak']:+.2f} % | "
                         f"{x['ref_truncation_change']:.1e} | {x['ref_energy_flux_error']:.1e} |")
    notes = sorted({n for r in results for d in r["decays"].values() for n in d["notes"]})
    if notes:
        L += ["", "## Notes of the runs", ""] + [f"- {n}" for n in notes]
    L.append("")
    path.write_text("\n".join(L))
    return {"results": results, "path": str(path)}
