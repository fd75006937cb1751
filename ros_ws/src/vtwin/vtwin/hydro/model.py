"""A vessel made ready for dynamics: rigid-body matrices, stiffness, mooring, hydro database.

:class:`VesselModel` gathers, in one frozen object, what the frequency-domain
response (:mod:`vtwin.dynamics.response`) and later the time-domain twin need:

* the *hydro frame*: the earth frame at rest with its origin in the still
  water surface vertically above the centre of gravity, x forward, y to port,
  z up (``docs/conventions.md``); wave phases refer to this origin;
* 6x6 mass, hydrostatic and mooring stiffness matrices about the CoG;
* the hydrodynamic database (built by BEM on first use, cached, or shipped).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import xarray as xr

from vtwin import DOF_NAMES

from vtwin.hydro import hydrodb
from vtwin.base.errors import HydroDatabaseError
from vtwin.hydro.hydrostatics import HydrostaticModel, Hydrostatics, check_displacement
from vtwin.hydro.mesh import PanelMesh
from vtwin.hydro.vessel import MeshFileHull, Vessel, hull_extent, load_vessel

LOG = logging.getLogger(__name__)


def skew(r) -> np.ndarray:
    """Matrix of the cross product: skew(r) @ v == np.cross(r, v)."""
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def point_jacobian(r) -> np.ndarray:
    """(3, 6) map from the 6 DOF motion about the CoG to the small displacement of a point.

    ``u_P = xi + theta x r = xi - r x theta`` with ``r`` the point relative to the CoG.
    """
    return np.hstack([np.eye(3), -skew(r)])


@dataclass(frozen=True)
class VesselModel:
    vessel: Vessel
    hydrostatics: Hydrostatics
    mass: float  # kg (= rho * displaced volume: the hull floats at the stated drafts)
    mass_matrix: np.ndarray  # (6, 6) about the CoG
    stiffness: np.ndarray  # (6, 6) hydrostatic, about the CoG
    mooring: np.ndarray  # (6, 6)
    cog_hydro: np.ndarray  # (3,) CoG in the hydro frame: (0, 0, z_G)
    body_to_hydro: tuple  # (R, t): r_hydro = R @ r_body + t
    free: np.ndarray  # (6,) bool mask of free DOFs
    hydrostatic_model: HydrostaticModel = None  # the meshes behind ``hydrostatics`` (GZ, nonlinear restoring)

    # -------------------------------------------------------------- geometry
    def to_hydro(self, r_body) -> np.ndarray:
        R, t = self.body_to_hydro
        return np.asarray(r_body, float) @ R.T + t

    def point_offset(self, r_body) -> np.ndarray:
        """Position of a body-frame point relative to the CoG, in hydro-frame axes (m)."""
        return self.to_hydro(r_body) - self.cog_hydro

    def hull_mesh_hydro(self, panel_size: float | None = None, *, prismatic_step: float | None = None) -> PanelMesh:
        """Whole-hull mesh in the hydro frame (for BEM and nonlinear hydrostatics; ``prismatic_step``:
        :func:`vtwin.hydro.hull.hull_mesh`)."""
        from vtwin.hydro.hull import hull_mesh

        R, t = self.body_to_hydro
        return hull_mesh(self.vessel, panel_size=panel_size, prismatic_step=prismatic_step).transformed(R, t)

    @property
    def point_names(self):
        return list(self.vessel.points)


def _mooring_matrix(vessel: Vessel, to_hydro, cog_h) -> np.ndarray:
    K = np.zeros((6, 6))
    K[0, 0] += vessel.mooring.surge
    K[1, 1] += vessel.mooring.sway
    K[5, 5] += vessel.mooring.yaw
    R = to_hydro[0]
    for s in vessel.mooring.springs:
        r = (R @ s.attach + to_hydro[1]) - cog_h
        u = R @ s.direction
        J = point_jacobian(r)
        K += s.stiffness * J.T @ np.outer(u, u) @ J
    return K


def natural_frequency_estimates(vessel: Vessel, hs: Hydrostatics) -> dict:
    """Rough natural frequencies (rad/s) of the free heave, roll, pitch and moored surge, sway, yaw before
    any BEM solve.

    Added mass guessed as the strip value of a half circle of the beam for heave (rho pi B^2 / 8 per
    metre, between 0.3 and 2 times the mass), 25 % of the roll and 100 % of the pitch inertia: enough
    to place the default BEM grid (:func:`vtwin.hydro.bem_settings.cover_natural_frequencies`), not a result.
    """
    m = hs.displacement_kg
    k = vessel.loading.radii_of_gyration
    C = hs.stiffness
    rho = vessel.environment.water_density
    breadth = hs.waterplane_area_m2 / max(vessel.lpp, 1e-9)
    a33 = min(max(rho * np.pi * breadth ** 2 / 8.0 * vessel.lpp, 0.3 * m), 2.0 * m)
    guesses = {"heave": (C[2, 2], m + a33), "roll": (C[3, 3], 1.25 * m * k[0] ** 2),
               "pitch": (C[4, 4], 2.0 * m * k[1] ** 2)}
    # a mooring's horizontal modes (added mass guessed: 10 % surge, 50 % sway and yaw): the grid must
    # reach them, or the twin's slow surge, sway and yaw take the added mass of the lowest solved frequency
    mo = vessel.mooring
    kh = {"surge": mo.surge, "sway": mo.sway, "yaw": mo.yaw}
    for sp in mo.springs:
        d = np.asarray(sp.direction, float)
        d = d / max(float(np.linalg.norm(d)), 1e-300)
        kh["surge"] += sp.stiffness * d[0] ** 2
        kh["sway"] += sp.stiffness * d[1] ** 2
    guesses.update({"surge": (kh["surge"], 1.1 * m), "sway": (kh["sway"], 1.5 * m),
                    "yaw": (kh["yaw"], 1.5 * m * k[2] ** 2)})
    return {name: float(np.sqrt(c / mm)) for name, (c, mm) in guesses.items()
            if name in vessel.loading.free_dofs and c > 0}


def _cover_natural_frequencies(vessel: Vessel, hs: Hydrostatics) -> Vessel:
    """The vessel with its automatic BEM grid widened to its natural frequencies (itself when inside)."""
    from dataclasses import replace

    from vtwin.hydro import bem_settings as bs

    env = vessel.environment
    omega, notes = bs.cover_natural_frequencies(vessel.hydro.omega, natural_frequency_estimates(vessel, hs),
                                                g=env.gravity, depth=env.water_depth)
    if not notes:
        return vessel
    hydro = replace(vessel.hydro, omega=omega, notes=vessel.hydro.notes + tuple(notes))
    if "panel_size" in hydro.auto and omega[-1] > vessel.hydro.omega[-1] and not isinstance(vessel.hull, MeshFileHull):
        ps, why = bs.default_panel_size(*hull_extent(vessel.hull, vessel.lpp, vessel.mean_draft), float(omega[-1]),
                                        g=env.gravity, depth=env.water_depth)
        hydro = replace(hydro, panel_size=ps, notes=hydro.notes + tuple(why))
    return vessel.with_changes(hydro=hydro)


def build_model(vessel: Vessel | str, *, check: bool = True) -> VesselModel:
    """Hydrostatics, mass and stiffness of a vessel; checks its stated displacement."""
    if isinstance(vessel, (str, os.PathLike)):
        vessel = load_vessel(vessel)
    hm = HydrostaticModel(vessel)
    hs = hm.at_rest()
    if "omega" in vessel.hydro.auto:
        widened = _cover_natural_frequencies(vessel, hs)
        if widened.hydro.panel_size != vessel.hydro.panel_size:  # the hydrostatic mesh follows the panel size
            hm = HydrostaticModel(widened)
            hs = hm.at_rest()
        vessel = widened
    if check:
        check_displacement(vessel, hs)
        _check_stable(vessel, hs)
    R, t = vessel.equilibrium_transform()
    cog_e = R @ vessel.loading.cog + t
    shift = np.array([cog_e[0], cog_e[1], 0.0])
    to_hydro = (R, t - shift)
    cog_h = cog_e - shift
    m = hs.displacement_kg
    k = vessel.loading.radii_of_gyration
    M = np.diag([m, m, m, m * k[0] ** 2, m * k[1] ** 2, m * k[2] ** 2])
    free = np.array([d in vessel.loading.free_dofs for d in DOF_NAMES])
    return VesselModel(vessel=vessel, hydrostatics=hs, mass=m, mass_matrix=M, stiffness=hs.stiffness,
                       mooring=_mooring_matrix(vessel, to_hydro, cog_h), cog_hydro=cog_h,
                       body_to_hydro=to_hydro, free=free, hydrostatic_model=hm)


def _check_stable(vessel: Vessel, hs) -> None:
    """A free roll or pitch with GM <= 0 has no equilibrium to oscillate about: every response computed from
    it would be meaningless (issue 16: KG 500 m on a 10 m deep hull ran the BEM solve, then nonsense)."""
    from vtwin.base.errors import VesselFileError

    for dof, gm, name in (("roll", hs.gm_t_m, "GM_T"), ("pitch", hs.gm_l_m, "GM_L")):
        if dof in vessel.loading.free_dofs and not gm > 0:
            raise VesselFileError(vessel.path or vessel.name, "loading.cog_m",
                                  f"{name} = {gm:.3g} m: the vessel is unstable in {dof} at this loading (KG "
                                  f"{hs.kg_m:.3g} m, KB + BM {hs.kb_m + (hs.bm_t_m if dof == 'roll' else hs.bm_l_m):.3g}"
                                  " m); check the centre of gravity (loading.cog_m[2]) and the hull")


# ----------------------------------------------------------------------------- databases
SHIPPED_DIR = Path(str(resources.files("vtwin") / "data" / "hydrodb"))


def cache_dir() -> Path:
    """Where databases built by BEM are kept: $VTWIN_CACHE_DIR, the repository's .cache/hydrodb
    when running from a checkout, else ~/.cache/vtwin/hydrodb (an installed package)."""
    root = os.environ.get("VTWIN_CACHE_DIR")
    if root:
        return Path(root)
    repo = Path(__file__).resolve().parents[5]  # <checkout>/ros_ws/src/vtwin/vtwin/hydro/model.py
    if (repo / "ros_ws").is_dir():
        return repo / ".cache" / "hydrodb"
    return Path.home() / ".cache" / "vtwin" / "hydrodb"


def bem_arguments(model: VesselModel) -> dict:
    """Everything a BEM solve depends on (also the cache key's input)."""
    v = model.vessel
    return dict(
        mesh=model.hull_mesh_hydro(), rotation_center=model.cog_hydro, omega=v.hydro.omega,
        wave_directions=v.hydro.wave_directions, rho=v.environment.water_density,
        g=v.environment.gravity, water_depth=v.environment.water_depth, symmetric=v.hydro.symmetric,
        lid=True)


def database_key(model: VesselModel) -> str:
    from vtwin.hydro import bem

    args = bem_arguments(model)
    return bem.database_key(**args)


def shipped_database_path(model: VesselModel) -> Path:
    return SHIPPED_DIR / f"{model.vessel.name}-{database_key(model)}.nc"


def checked_database(model: VesselModel, ds: xr.Dataset, source: str) -> xr.Dataset:
    """A loaded database with the quality checks applied in memory (the file is never rewritten).

    A database built by this version carries its report (``attrs["quality"]``); any other (shipped
    before the checks, imported from WAMIT, named in the vessel file) is checked here, and its failing
    frequencies are dropped with a note (:func:`vtwin.hydro.hydrocheck.repaired`)."""
    from vtwin.hydro import hydrocheck

    if "quality" in ds.attrs:
        return ds
    out = hydrocheck.repaired(ds, free=model.free, source=source, panel_size=None)
    for n in hydrocheck.notes_of(out):
        LOG.warning("hydrodynamic database: %s", n)
    return out


def hydro_command(model: VesselModel) -> str:
    """The command that builds this vessel's database, as a user can type it (the file's path, or the
    name of a built-in vessel)."""
    v = model.vessel
    builtin = Path(str(resources.files("vtwin") / "data" / "vessels"))
    if v.path is None or Path(v.path).resolve().parent == builtin.resolve():
        return f"vtwin hydro {v.name}"
    return f"vtwin hydro {v.path}"


def load_database(model: VesselModel, *, build: bool = True, progress: bool = True) -> xr.Dataset:
    """The hydrodynamic database of a vessel, checked (:mod:`vtwin.hydro.hydrocheck`).

    Order: the file named in the vessel file (``hydrodynamics.database``); a database
    shipped with the package for exactly this mesh, environment and grid; the
    local cache; else a BEM solve (when ``build``), which is then checked, repaired and cached.
    """
    v = model.vessel
    if v.hydro.database is not None:
        ds = hydrodb.load(v.hydro.database)
        _check_matches(model, ds, str(v.hydro.database))
        origin = model.to_hydro(v.hydro.database_origin)
        ds = hydrodb.transformed(ds, origin_shift=origin, rotation_center=model.cog_hydro)
        return checked_database(model, ds, str(v.hydro.database))
    key = database_key(model)
    for p in (SHIPPED_DIR / f"{v.name}-{key}.nc", cache_dir() / f"{key}.nc"):
        if p.exists():
            return checked_database(model, hydrodb.load(p), p.name)
    if not build:
        raise HydroDatabaseError(
            f"no hydrodynamic database for {v.name} (key {key}); build it with: {hydro_command(model)}")
    from vtwin.hydro import bem

    LOG.warning("no hydrodynamic database for %s yet: solving with capytaine (key %s)", v.name, key)
    args = bem_arguments(model)
    return bem.cached_solve(cache_dir(), progress=progress, name=v.name, free=model.free,
                            panel_size=v.hydro.panel_size, **args)


def derived_database(model: VesselModel, reference: VesselModel, reference_ds: xr.Dataset) -> xr.Dataset:
    """The hydrodynamic database of ``model`` derived from a reference model's, without a BEM solve.

    Same database key: the reference's database itself.  A key that differs only by the rotation
    centre (KG or LCG changed; same hull, drafts, environment and grids): the reference database moved
    to ``model``'s CoG (:func:`vtwin.hydro.hydrodb.transformed`, an exact rigid transform of the radiation and
    excitation coefficients).  A vessel file naming its own database: that file, moved to its CoG.

    Raises
    ------
    HydroDatabaseError
        Anything else of the BEM input differs (hull, drafts, environment or frequency grids): the
        reference database does not apply; build one with ``vtwin hydro``.
    """
    if model.vessel.hydro.database is not None:
        return load_database(model, build=False)
    key = database_key(model)
    if key == database_key(reference):
        return reference_ds
    from vtwin.hydro import bem

    shift = np.asarray(model.body_to_hydro[1], float) - np.asarray(reference.body_to_hydro[1], float)
    same_axes = np.allclose(model.body_to_hydro[0], reference.body_to_hydro[0], atol=1e-12)
    args = bem_arguments(model)
    args["rotation_center"] = np.asarray(reference.cog_hydro, float) + shift
    mesh = args.pop("mesh")
    if not same_axes or bem.database_key(mesh, **args) != database_key(reference):
        raise HydroDatabaseError(
            f"{model.vessel.name}: the change from the reference vessel moves more than the CoG (hull, drafts, "
            "environment or grids differ), so the reference hydrodynamic database does not apply; build one "
            f"with: {hydro_command(model)}")
    return hydrodb.transformed(reference_ds, origin_shift=shift, rotation_center=model.cog_hydro)


def _check_matches(model: VesselModel, ds: xr.Dataset, source: str):
    env = model.vessel.environment
    if abs(float(ds.attrs["rho"]) - env.water_density) > 1e-6 * env.water_density:
        raise HydroDatabaseError(f"{source}: rho {ds.attrs['rho']} differs from the vessel's "
                                 f"{env.water_density} kg/m^3")
    if abs(float(ds.attrs["g"]) - env.gravity) > 1e-6 * env.gravity:
        raise HydroDatabaseError(f"{source}: g {ds.attrs['g']} differs from the vessel's {env.gravity} m/s^2")
    h_db, h_v = float(ds.attrs["water_depth"]), env.water_depth
    if (np.isfinite(h_db) != np.isfinite(h_v)) or (np.isfinite(h_v) and abs(h_db - h_v) > 1e-3 * h_v):
        raise HydroDatabaseError(f"{source}: water depth {h_db} m differs from the vessel's {h_v} m")


# ----------------------------------------------------------------------------- free surface at watch points
FREE_SURFACE_SCHEMA = 1
_BOUNDARY_TOL_M = 0.05  # a watch point this close to the waterline lies on the hull side
_BOUNDARY_SHIFT_M = 0.3  # ... and is evaluated this far out on the water
_FS_CACHE: dict = {}


def _waterline_segments(mesh: PanelMesh, z: float = -1e-3) -> np.ndarray:
    """(m, 2, 2) horizontal segments where the hull panels cross the plane ``z`` (the waterline)."""
    v = mesh.vertices
    segs = []
    for f in mesh.faces:
        idx = list(dict.fromkeys(int(i) for i in f))  # triangles repeat their last vertex
        p = v[idx]
        pts = []
        for a, b in zip(p, np.roll(p, -1, axis=0)):
            if (a[2] - z) * (b[2] - z) < 0:
                s = (z - a[2]) / (b[2] - a[2])
                pts.append(a[:2] + s * (b[:2] - a[:2]))
        if len(pts) == 2:
            segs.append(pts)
    return np.asarray(segs, float).reshape(-1, 2, 2)


def _segment_distance(p, segs) -> float:
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    d = a + t[:, None] * ab - p
    return float(np.sqrt(np.min(np.einsum("ij,ij->i", d, d)))) if segs.size else float("inf")


def _inside(p, segs) -> bool:
    """Ray casting along +x: an odd number of waterline crossings = inside the hull's waterplane."""
    a, b = segs[:, 0], segs[:, 1]
    cross = (a[:, 1] > p[1]) != (b[:, 1] > p[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (p[1] - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(cross & (x > p[0])) % 2)


def free_surface_points(model: VesselModel) -> dict:
    """Where the diffracted / radiated elevation of each watch point is evaluated (hydro frame).

    Returns name -> ``{"xy": (2,) or None, "why": str}``: ``xy`` the point's rest horizontal position, or
    one ``_BOUNDARY_SHIFT_M`` out on the water when it lies on the waterline (a deck edge above a
    wall side); None for points inside the waterplane (no water there) or inside a well (its water
    column resonates undamped in potential flow: ``vtwin.dynamics.timedomain``'s dynamic wells model it).
    """
    mesh = model.hull_mesh_hydro()
    segs = _waterline_segments(mesh)
    R, t = model.body_to_hydro
    out = {}
    for name, r in model.vessel.watch_points.items():
        xy = model.to_hydro(r)[:2]
        in_well = [w.name for w in model.vessel.wells if w.open_bottom
                   and np.all(np.abs(np.asarray(r[:2], float) - w.center) <= 0.5 * w.size + 1e-9)]
        if in_well:
            out[name] = {"xy": None, "why": f"inside well {in_well[0]}: incident wave only"}
            continue
        d = _segment_distance(xy, segs)
        if d > _BOUNDARY_TOL_M:
            out[name] = ({"xy": None, "why": "inside the hull's waterplane: incident wave only"}
                         if _inside(xy, segs) else {"xy": xy, "why": "on the water"})
            continue
        cands = [xy + _BOUNDARY_SHIFT_M * np.array(u) for u in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        cands = [c for c in cands if not _inside(c, segs)]
        if not cands:
            out[name] = {"xy": None, "why": "on the waterline with no water next to it: incident wave only"}
            continue
        best = max(cands, key=lambda c: _segment_distance(c, segs))
        out[name] = {"xy": best, "why": f"on the waterline: evaluated {_BOUNDARY_SHIFT_M:g} m out on the water"}
    return out


def free_surface_key(model: VesselModel, points: dict) -> str:
    import hashlib
    import json

    h = hashlib.sha256()
    h.update(f"vtwin.free_surface/{FREE_SURFACE_SCHEMA}/{database_key(model)}/".encode())
    h.update(json.dumps({n: [round(float(c), 6) for c in p["xy"]] for n, p in sorted(points.items())
                         if p["xy"] is not None}).encode())
    return h.hexdigest()[:16]


def free_surface_directions(model: VesselModel) -> np.ndarray:
    """The database's wave directions and their mirror images (the watch points are not symmetric)."""
    b = np.mod(np.asarray(model.vessel.hydro.wave_directions, float), 2 * np.pi)
    return np.unique(np.round(np.concatenate([b, np.mod(2 * np.pi - b, 2 * np.pi)]), 12))


def free_surface_database(model: VesselModel, *, build: bool = False, progress: bool = True,
                          ship: bool = False) -> xr.Dataset | None:
    """Diffracted and radiated free-surface elevation at the vessel's watch points
    (:func:`vtwin.hydro.bem.free_surface_elevation`), or None when there is none and ``build`` is False.

    Looked up shipped (``data/hydrodb/<name>-<key>-fs.nc``) then in the cache; built by BEM on the
    vessel's frequency grid and the database's directions with their mirror images when ``build``
    (stored with the package when ``ship``).  Points that cannot be evaluated
    (:func:`free_surface_points`) are absent from it.  Cached in the process per key.
    """
    hit = _FS_BY_MODEL.get(id(model))
    if hit is not None and hit[0] is model and not build:  # the same model object: no re-meshing
        return hit[1]
    pts = free_surface_points(model)
    use = {n: p for n, p in pts.items() if p["xy"] is not None}
    if not use:
        _remember(model, None)
        return None
    key = free_surface_key(model, pts)
    if key in _FS_CACHE and not build:
        return _remember(model, _FS_CACHE[key])
    shipped = SHIPPED_DIR / f"{model.vessel.name}-{key}-fs.nc"
    cached = cache_dir() / f"{key}-fs.nc"
    for p in (shipped, cached):
        if p.exists():
            ds = _load_free_surface(p)
            _FS_CACHE[key] = ds
            return _remember(model, ds)
    if not build:
        return _remember(model, None)
    from vtwin.hydro import bem

    args = bem_arguments(model)
    args.pop("symmetric")
    ds = bem.free_surface_elevation(args.pop("mesh"), omega=args.pop("omega"),
                                    wave_directions=free_surface_directions(model),
                                    points_xy=np.array([p["xy"] for p in use.values()]), point_names=list(use),
                                    progress=progress, name=model.vessel.name,
                                    **{k: v for k, v in args.items() if k != "wave_directions"})
    import json

    ds = ds.assign_coords(rest_x=("point", [float(model.to_hydro(model.vessel.watch_points[n])[0]) for n in use]),
                          rest_y=("point", [float(model.to_hydro(model.vessel.watch_points[n])[1]) for n in use]))
    ds.attrs["key"] = key
    ds.attrs["database_key"] = database_key(model)
    ds.attrs["where"] = json.dumps({n: p["why"] for n, p in pts.items()})
    _save_free_surface(ds, shipped if ship else cached)
    _FS_CACHE[key] = ds
    return _remember(model, ds)


_FS_BY_MODEL: dict = {}  # id(model) -> (model, free-surface database or None): lookups without re-meshing


def _remember(model, ds):
    if len(_FS_BY_MODEL) >= 64:
        _FS_BY_MODEL.pop(next(iter(_FS_BY_MODEL)))
    _FS_BY_MODEL[id(model)] = (model, ds)
    return ds


_FS_VARS = ("eta_diffraction", "eta_radiation")


def _save_free_surface(ds: xr.Dataset, path: Path) -> None:
    """netCDF has no complex type: real and imaginary parts as ``<name>__re`` / ``__im``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    out = ds.copy()
    for name in _FS_VARS:
        out[name + "__re"] = np.real(out[name])
        out[name + "__im"] = np.imag(out[name])
        out = out.drop_vars(name)
    out.attrs = {k: (np.asarray(v, float) if k == "rotation_center" else v) for k, v in out.attrs.items()}
    tmp = path.with_suffix(path.suffix + ".tmp")
    out.to_netcdf(tmp, engine="netcdf4")
    tmp.replace(path)


def _load_free_surface(path: Path) -> xr.Dataset:
    with xr.open_dataset(path, engine="netcdf4") as raw:
        ds = raw.load()
    for name in _FS_VARS:
        ds[name] = ds[name + "__re"] + 1j * ds[name + "__im"]
        ds = ds.drop_vars([name + "__re", name + "__im"])
    return ds
