"""A vessel made ready for dynamics: rigid-body matrices, stiffness, mooring, hydro database.

:class:`VesselModel` gathers, in one frozen object, what the frequency-domain
response (:mod:`vtwin.response`) and later the time-domain twin need:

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

from . import DOF_NAMES, hydrodb
from .errors import HydroDatabaseError
from .hydrostatics import HydrostaticModel, Hydrostatics, check_displacement
from .mesh import PanelMesh
from .vessel import Vessel, load_vessel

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

    def hull_mesh_hydro(self, panel_size: float | None = None) -> PanelMesh:
        """Whole-hull mesh in the hydro frame (for BEM and nonlinear hydrostatics)."""
        from .hull import hull_mesh

        R, t = self.body_to_hydro
        return hull_mesh(self.vessel, panel_size=panel_size).transformed(R, t)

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


def build_model(vessel: Vessel | str, *, check: bool = True) -> VesselModel:
    """Hydrostatics, mass and stiffness of a vessel; checks its stated displacement."""
    if isinstance(vessel, (str, os.PathLike)):
        vessel = load_vessel(vessel)
    hm = HydrostaticModel(vessel)
    hs = hm.at_rest()
    if check:
        check_displacement(vessel, hs)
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


# ----------------------------------------------------------------------------- databases
SHIPPED_DIR = Path(str(resources.files("vtwin") / "data" / "hydrodb"))


def cache_dir() -> Path:
    """Where databases built by BEM are kept: $VTWIN_CACHE_DIR, the repository's .cache/hydrodb
    when running from a checkout, else ~/.cache/vtwin/hydrodb (an installed package)."""
    root = os.environ.get("VTWIN_CACHE_DIR")
    if root:
        return Path(root)
    repo = Path(__file__).resolve().parents[4]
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
    from . import bem

    args = bem_arguments(model)
    return bem.database_key(**args)


def shipped_database_path(model: VesselModel) -> Path:
    return SHIPPED_DIR / f"{model.vessel.name}-{database_key(model)}.nc"


def load_database(model: VesselModel, *, build: bool = True, progress: bool = True) -> xr.Dataset:
    """The hydrodynamic database of a vessel.

    Order: the file named in the vessel file (``hydrodynamics.database``); a database
    shipped with the package for exactly this mesh, environment and grid; the
    local cache; else a BEM solve (when ``build``), which is then cached.
    """
    v = model.vessel
    if v.hydro.database is not None:
        ds = hydrodb.load(v.hydro.database)
        _check_matches(model, ds, str(v.hydro.database))
        origin = model.to_hydro(v.hydro.database_origin)
        return hydrodb.transformed(ds, origin_shift=origin, rotation_center=model.cog_hydro)
    key = database_key(model)
    for p in (SHIPPED_DIR / f"{v.name}-{key}.nc", cache_dir() / f"{key}.nc"):
        if p.exists():
            return hydrodb.load(p)
    if not build:
        raise HydroDatabaseError(
            f"no hydrodynamic database for {v.name} (key {key}); build it with: vtwin hydro {v.name}")
    from . import bem

    LOG.warning("no hydrodynamic database for %s yet: solving with capytaine (key %s)", v.name, key)
    args = bem_arguments(model)
    return bem.cached_solve(cache_dir(), progress=progress, name=v.name, **args)


def derived_database(model: VesselModel, reference: VesselModel, reference_ds: xr.Dataset) -> xr.Dataset:
    """The hydrodynamic database of ``model`` derived from a reference model's, without a BEM solve.

    Same database key: the reference's database itself.  A key that differs only by the rotation
    centre (KG or LCG changed; same hull, drafts, environment and grids): the reference database moved
    to ``model``'s CoG (:func:`vtwin.hydrodb.transformed`, an exact rigid transform of the radiation and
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
    from . import bem

    shift = np.asarray(model.body_to_hydro[1], float) - np.asarray(reference.body_to_hydro[1], float)
    same_axes = np.allclose(model.body_to_hydro[0], reference.body_to_hydro[0], atol=1e-12)
    args = bem_arguments(model)
    args["rotation_center"] = np.asarray(reference.cog_hydro, float) + shift
    mesh = args.pop("mesh")
    if not same_axes or bem.database_key(mesh, **args) != database_key(reference):
        raise HydroDatabaseError(
            f"{model.vessel.name}: the change from the reference vessel moves more than the CoG (hull, drafts, "
            "environment or grids differ), so the reference hydrodynamic database does not apply; build one "
            f"with: vtwin hydro <vessel file>")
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
