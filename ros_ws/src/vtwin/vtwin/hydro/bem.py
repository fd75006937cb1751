"""Radiation-diffraction by the boundary element method: the capytaine adapter.

:func:`solve` turns a hull mesh and an environment into a hydrodynamic
database (:mod:`vtwin.hydro.hydrodb` layout): added mass and radiation damping on an
``omega`` grid, the infinite-frequency added mass, and the excitation force
(Froude-Krylov + diffraction) for each wave direction.  :func:`cached_solve`
stores each database under a key that hashes everything it depends on, so a
rebuild only happens when the mesh, the environment, the grid or the major
version of capytaine change.

Depends on: numpy, scipy, xarray, tqdm, capytaine (imported lazily: importing
this module is cheap), :mod:`vtwin.hydro.hydrodb`, :mod:`vtwin.hydro.mesh`.

Conventions (same as capytaine, ``docs/conventions.md``): time dependence
``Re(X e^{-i omega t})``; ``wave_direction`` is the direction of propagation,
radians from +x towards +y (pi = head seas); excitation phases relative to the
incident wave elevation at the origin of the frame of the mesh.

Memory
------
capytaine 3.0 caches :meth:`NestedBlockCirculantMatrix.to_BlockCirculantMatrix`
with an unbounded ``functools.lru_cache``, which keeps every frequency's
interaction matrices alive when a mesh has two reflection symmetries (measured:
+155 MB per frequency at 2,550 panels with a lid, +24 MB at 990 panels; a single
xOz symmetry, as used here, builds no nested matrices and stays flat).  The
engine also keeps the last matrices.  :func:`solve` therefore solves in batches
of one frequency (its 6 radiation and all diffraction problems share the
matrices; nothing is shared across frequencies) and clears both caches after
each batch, so the peak is one frequency's matrices whatever symmetry capytaine
ends up using (``benchmarks/bem_solvers.py`` measures it).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from vtwin.base.errors import HydroDatabaseError
from vtwin.hydro.hydrodb import DOF_COORDS, load, save, validate
from vtwin.hydro.mesh import PanelMesh

LOG = logging.getLogger(__name__)

KEY_SCHEMA = 2
"""Bumped when the adapter changes what it computes, to invalidate cached databases."""

_ROUND_DECIMALS = 6
"""Mesh coordinates and grids are rounded to the micrometre/microradian in the cache key."""


# --------------------------------------------------------------------------------------------
# Environment
# --------------------------------------------------------------------------------------------

def capytaine_cache_dir() -> Path:
    """Folder for capytaine's on-disk cache (Green function tabulation).

    ``$CAPYTAINE_CACHE_DIR`` when set; otherwise ``.cache/capytaine`` at the
    top of the source checkout (gitignored), or ``~/.cache/vtwin/capytaine``
    when this module does not run from a checkout.
    """
    if os.environ.get("CAPYTAINE_CACHE_DIR"):
        return Path(os.environ["CAPYTAINE_CACHE_DIR"])
    here = Path(__file__).resolve()
    # <checkout>/ros_ws/src/vtwin/vtwin/hydro/bem.py: the checkout is five levels up.
    if len(here.parents) > 5 and (here.parents[5] / ".gitignore").is_file() \
            and (here.parents[5] / "ros_ws").is_dir():
        return here.parents[5] / ".cache" / "capytaine"
    return Path.home() / ".cache" / "vtwin" / "capytaine"


def import_capytaine():
    """Import capytaine with its cache directory set (it reads the variable at import)."""
    os.environ.setdefault("CAPYTAINE_CACHE_DIR", str(capytaine_cache_dir()))
    import capytaine as cpt
    return cpt


def capytaine_version() -> str:
    """Installed capytaine version, read without importing it."""
    try:
        return metadata.version("capytaine")
    except metadata.PackageNotFoundError as exc:  # pragma: no cover - environment problem
        raise HydroDatabaseError("capytaine is not installed: pip install capytaine") from exc


# --------------------------------------------------------------------------------------------
# Argument checks
# --------------------------------------------------------------------------------------------

def _check_grid(omega, wave_directions):
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or omega.size < 2:
        raise HydroDatabaseError(f"omega must be a 1-D grid of at least 2 frequencies, got shape {omega.shape}")
    if not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise HydroDatabaseError(
            f"omega must be finite and > 0 rad/s (got min {np.nanmin(omega):g}); the infinite-frequency "
            "added mass is always computed, do not put 0 or inf in the grid")
    if np.any(np.diff(omega) <= 0):
        raise HydroDatabaseError("omega must be strictly increasing")
    beta = np.atleast_1d(np.asarray(wave_directions, dtype=float))
    if beta.ndim != 1 or beta.size < 1 or not np.all(np.isfinite(beta)):
        raise HydroDatabaseError("wave_directions must be a non-empty 1-D array of finite angles in radians")
    if np.max(np.abs(beta)) > 2 * np.pi + 1e-9:
        raise HydroDatabaseError(
            f"wave_directions up to {np.max(np.abs(beta)):g}: they look like degrees; give radians "
            "(direction of propagation from +x towards +y, pi = head seas)")
    if len(np.unique(np.round(beta, 9))) != beta.size:
        raise HydroDatabaseError("wave_directions contains duplicates")
    return omega, beta


def _check_method(method):
    if method not in ("indirect", "direct"):
        raise HydroDatabaseError(f"method must be 'indirect' or 'direct', got {method!r}")
    return method


def _check_environment(rotation_center, rho, g, water_depth):
    rc = np.asarray(rotation_center, dtype=float)
    if rc.shape != (3,) or not np.all(np.isfinite(rc)):
        raise HydroDatabaseError(f"rotation_center must be 3 finite coordinates in m, got {rotation_center!r}")
    if not (np.isfinite(rho) and rho > 0):
        raise HydroDatabaseError(f"rho must be > 0 kg/m^3, got {rho!r}")
    if not (np.isfinite(g) and g > 0):
        raise HydroDatabaseError(f"g must be > 0 m/s^2, got {g!r}")
    water_depth = float(water_depth)
    if not water_depth > 0:
        raise HydroDatabaseError(f"water_depth must be > 0 m or inf, got {water_depth!r}")
    return rc, float(rho), float(g), water_depth


# --------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------

def _to_capytaine_mesh(mesh: PanelMesh, name: str):
    """capytaine Mesh of a PanelMesh (faces passed as lists, triangles with 3 indices).

    Lists rather than an (m, 4) array: capytaine guesses that an array whose
    first column holds only 3s and 4s is a column of vertex counts.
    """
    cpt = import_capytaine()
    f = mesh.faces
    faces = [list(row[:3]) if row[2] == row[3] else list(row) for row in f.tolist()]
    return cpt.Mesh(vertices=mesh.vertices, faces=faces, name=name)


def _size(cmesh) -> float:
    v = cmesh.vertices
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) if len(v) else 0.0


def is_xoz_symmetric(cmesh, *, rtol: float = 1e-5) -> bool:
    """Whether a mesh is its own mirror image about the xOz plane (y = 0).

    Panel by panel: every face centre mirrored in y must be the centre of a
    face of the same area whose normal is the mirrored normal, within
    ``rtol`` times the size of the mesh.  A geometrically symmetric hull with
    an asymmetric panelling is reported as asymmetric (it is then solved
    without symmetry, which is exact, only slower).
    """
    from scipy.spatial import cKDTree

    if cmesh.nb_faces == 0:
        return False
    c = np.asarray(cmesh.faces_centers)
    n = np.asarray(cmesh.faces_normals)
    a = np.asarray(cmesh.faces_areas)
    tol = rtol * max(_size(cmesh), 1e-12)
    flip = np.array([1.0, -1.0, 1.0])
    dist, idx = cKDTree(c).query(c * flip)
    if dist.max() > tol:
        return False
    if not np.allclose(a[idx], a, rtol=1e-4, atol=tol * tol):
        return False
    return bool(np.allclose(n[idx], n * flip, atol=1e-4))


LID_OMEGA_MARGIN = 1.25
"""The lid is placed for ``LID_OMEGA_MARGIN * max(omega)``.

capytaine's ``lowest_lid_position(omega_max)`` leaves the lid's own first
irregular frequency only a few per cent above ``omega_max`` (a 0.9 factor on
the depth), and the discrete one sits lower than the estimate: on a
20 x 8 x 3 m box with ``omega_max = 2.6`` rad/s it gave negative pitch
damping at 2.6 rad/s.  A 25 % margin on the frequency removes that.
"""


def _lid_position(hull, omega_max, g) -> float:
    """Depth of the lid, m: capytaine's lowest position, with a margin, kept in the upper half of the draft.

    ``lowest_lid_position`` is the deepest lid that moves every irregular
    frequency above its argument (here ``LID_OMEGA_MARGIN * omega_max``); it
    is NaN or 0 when there is none below it at any lid depth
    (``pi g p >= omega^2``), and it can lie below the keel.  A shallower lid
    only moves the irregular frequencies higher, so clamping to half the draft
    never lets one in; it keeps the lid away from the keel panels.
    """
    draft = -float(hull.vertices[:, 2].min())
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            z = float(hull.lowest_lid_position(omega_max=LID_OMEGA_MARGIN * float(omega_max), g=g))
    except (ValueError, ZeroDivisionError, FloatingPointError):
        z = float("nan")
    if not np.isfinite(z) or z >= 0.0:
        z = -0.5 * draft
    return max(z, -0.5 * draft)


def _half_lid(lid):
    """The y >= 0 half of a lid, as :func:`_port_half` (its own panels when none crosses y = 0)."""
    return _port_half(lid)


def _section_area(hull, z) -> float:
    """Approximate area of the horizontal section of the immersed hull at depth z, m^2.

    Divergence theorem on the part below z closed by the section: the section
    is minus the vertical projection of the panels below it (panels are
    counted whole by their centre, which is ample for the coverage check).
    """
    c = np.asarray(hull.faces_centers)
    below = c[:, 2] < z
    return float(-np.sum(np.asarray(hull.faces_normals)[below, 2] * np.asarray(hull.faces_areas)[below]))


def _port_half(hull):
    """The y >= 0 half of a port/starboard symmetric hull.

    When no panel crosses the centre plane the half is the panels with y > 0 at their centre:
    clipping at y = 0 would also keep zero-width slivers of the starboard panels that touch the
    plane, which capytaine 3.0 merges away with their mirror images, leaving the symmetric
    block matrices of unequal size (``cannot reshape``; seen on the wtiv hull).
    """
    v = np.asarray(hull.vertices)
    y = v[np.asarray(hull.faces)][:, :, 1]
    tol = 1e-9 * max(_size(hull), 1.0)
    if not np.any((y.max(axis=1) > tol) & (y.min(axis=1) < -tol)):
        return hull.extract_faces(np.flatnonzero(np.asarray(hull.faces_centers)[:, 1] > 0.0))
    return hull.clipped(origin=(0.0, 0.0, 0.0), normal=(0.0, -1.0, 0.0))  # keeps y >= 0


def _generate_lid(hull, z):
    """capytaine's lid at z, or at the first shallower depth where it covers the section.

    ``Mesh.generate_lid`` (capytaine 3.0) decides which candidate points are
    inside the hull by counting the panels above them, and that count goes
    wrong just below a row of vertices: on a box with 1 m panels it returns
    an empty lid for z in about [-1.10, -1.0] m.  A shallower lid is always
    admissible (it moves the irregular frequencies up), so the depth is
    reduced step by step until the lid covers half the section or more.
    """
    for factor in (1.0, 0.95, 0.9, 0.85, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3):
        zf = z * factor
        lid = hull.generate_lid(z=zf)
        section = _section_area(hull, zf)
        area = float(np.sum(lid.faces_areas)) if lid.nb_faces else 0.0
        if lid.nb_faces and (section <= 0.0 or area >= 0.5 * section):
            if factor != 1.0:
                LOG.info("lid moved from z = %.3f m to z = %.3f m (capytaine left it %.0f %% covered)",
                         z, zf, 100 * area / section if section > 0 else 0.0)
            return zf, lid
    return z, hull.generate_lid(z=z)


# --------------------------------------------------------------------------------------------
# Solve
# --------------------------------------------------------------------------------------------

def _clear_capytaine_caches(solver) -> None:
    """Drop the matrices capytaine keeps between problems (see the module docstring)."""
    try:
        from capytaine.tools.block_circulant_matrices import NestedBlockCirculantMatrix
        NestedBlockCirculantMatrix.to_BlockCirculantMatrix.cache_clear()
    except (ImportError, AttributeError):  # pragma: no cover - other capytaine versions
        pass
    engine = getattr(solver, "engine", None)
    if engine is not None and hasattr(engine, "last_computed_matrices"):
        engine.last_computed_matrices = None
        engine.last_computed_inputs = None


def _raise_failures(results, what):
    failed = [r for r in results if hasattr(r, "exception")]
    if failed:
        r = failed[0]
        raise HydroDatabaseError(
            f"capytaine failed on {len(failed)} {what} problem(s), first at omega={r.problem.omega:g} rad/s: "
            f"{type(r.exception).__name__}: {r.exception}")


def _prepare_body(mesh, *, rotation_center, omega_max, g, water_depth, symmetric, lid, name, lid_factor=1.0):
    """Clip, symmetrise and lid the hull; return (body, info dict)."""
    cpt = import_capytaine()
    if not isinstance(mesh, PanelMesh):
        raise HydroDatabaseError(f"mesh must be a vtwin.hydro.mesh.PanelMesh, got {type(mesh).__name__}")
    if mesh.nb_faces == 0:
        raise HydroDatabaseError(f"mesh {name!r} has no faces")
    full = _to_capytaine_mesh(mesh, name)
    zmin = float(full.vertices[:, 2].min())
    if zmin >= 0.0:
        raise HydroDatabaseError(
            f"mesh {name!r} has no immersed part (lowest point z = {zmin:g} m >= 0): place the hull in the "
            "earth frame at rest, free surface at z = 0, before solving")
    if np.isfinite(water_depth) and zmin <= -water_depth:
        raise HydroDatabaseError(
            f"mesh {name!r} reaches z = {zmin:g} m, at or below the sea bottom (water_depth = {water_depth:g} m)")
    hull = full.immersed_part()
    if hull.nb_faces == 0:
        raise HydroDatabaseError(f"mesh {name!r} has no immersed panels after clipping at z = 0")

    solved_hull = hull
    mirror = False
    if symmetric:
        mirror = is_xoz_symmetric(hull)
        if mirror:
            # Halved at y = 0 (which splits the panels straddling the centreline) and mirrored.
            half = _port_half(hull)
            solved_hull = cpt.ReflectionSymmetricMesh(half=half, plane="xOz", name=f"{name}_immersed")
        else:
            LOG.warning("mesh %r is not port/starboard symmetric (about y = 0): solving without symmetry "
                        "(slower, same result)", name)
    info = {"hull_panels": int(solved_hull.nb_faces), "symmetry": "xOz" if mirror else "none",
            "lid": 0, "lid_panels": 0, "lid_z": float("nan")}

    lid_mesh = None
    if lid:
        z_lid, lid_mesh = _generate_lid(hull, lid_factor * _lid_position(hull, omega_max, g))
        if lid_mesh.nb_faces and mirror:
            # The lid of the whole waterplane, halved: a lid generated from the half hull would be
            # panelled differently (~0.2 % on A, B, X); this one is the plain solve's lid when it
            # has no panel across the centreline.
            lid_mesh = cpt.ReflectionSymmetricMesh(half=_half_lid(lid_mesh), plane="xOz", name=f"{name}_lid")
        if lid_mesh.nb_faces == 0:
            LOG.info("no lid could be generated for %r at z = %.3f m; solving without a lid", name, z_lid)
            lid_mesh = None
        else:
            info.update(lid=1, lid_panels=int(lid_mesh.nb_faces), lid_z=float(z_lid))

    body = cpt.FloatingBody(mesh=solved_hull, lid_mesh=lid_mesh,
                            dofs=cpt.rigid_body_dofs(rotation_center=tuple(rotation_center)), name=name)
    if list(body.dofs) != list(DOF_COORDS):  # pragma: no cover - capytaine changed its names
        raise HydroDatabaseError(f"unexpected capytaine DOF names {list(body.dofs)}")
    return body, info


def _check_problems(problems):
    """capytaine's warnings (mesh resolution, deep finite depth, irregular frequencies), once for the grid."""
    try:
        from capytaine.bem.problems_checks import (
            _check_wavelength_and_irregular_frequencies, _check_wavelength_and_mesh_resolution,
            _check_wavelength_and_water_depth)
    except ImportError:  # pragma: no cover - private API moved
        return
    for check in (_check_wavelength_and_mesh_resolution, _check_wavelength_and_water_depth,
                  _check_wavelength_and_irregular_frequencies):
        try:
            check(problems)
        except Exception as exc:  # advisory only; capytaine 3.0's irregular-frequency estimate
            # raises IndexError on some reflection-symmetric meshes (connected_components)
            LOG.info("capytaine check %s failed (%s: %s); skipped", check.__name__, type(exc).__name__, exc)


def solve(mesh: PanelMesh, *, rotation_center, omega, wave_directions, rho: float = 1025.0,
          g: float = 9.81, water_depth: float = np.inf, symmetric: bool = True, lid: bool = True,
          progress: bool = True, name: str = "hull", method: str = "indirect",
          lid_factor: float = 1.0) -> xr.Dataset:
    """Hydrodynamic database of a rigid hull by capytaine.

    Parameters
    ----------
    mesh : PanelMesh
        The whole hull, closed, above and below water, placed in the earth
        frame at rest (free surface z = 0, z up, normals out of the hull), m.
        Only the part below z = 0 is solved.
    rotation_center : array_like, shape (3,)
        Point about which the rotation DOFs and moments are defined, m, in the
        frame of ``mesh``.
    omega : array_like, shape (n,)
        Wave angular frequencies, rad/s, > 0, strictly increasing, n >= 2.
    wave_directions : array_like, shape (d,)
        Directions of wave propagation, rad, from +x towards +y (pi = head seas).
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Acceleration of gravity, m/s^2.
    water_depth : float, optional
        Water depth, m; ``inf`` for deep water.
    symmetric : bool, optional
        Use the port/starboard (xOz) symmetry when the immersed mesh has it
        (same result, measured 1.2-1.4x faster at 1,000 panels, more on larger
        meshes).  An asymmetric mesh falls back to a plain solve with a logged
        warning.
    lid : bool, optional
        Add a lid inside the waterplane to remove irregular frequencies, at
        ``lowest_lid_position(1.25 * max(omega))`` (see :data:`LID_OMEGA_MARGIN`),
        no deeper than half the draft.
    progress : bool, optional
        Show a progress bar over frequencies on stderr.
    name : str, optional
        Name of the body (log messages, ``attrs["name"]``).
    method : {"indirect", "direct"}, optional
        Boundary integral equation: source distribution (capytaine's default,
        as Nemoh) or potential formulation (as WAMIT, HAMS).  On coarse meshes
        the direct one has the smaller reciprocity error (A_ij - A_ji) and is
        closer to Hulme's hemisphere added mass, but the indirect one is much
        closer to the converged roll added mass and damping (box 20 x 8 x 3 m,
        328 panels: roll damping +17 % vs +47 % above the 2,952-panel value).
    lid_factor : float, optional
        Scales the depth of the lid (1: the default position; 0.5: half as deep).  A coarse lid has
        narrow spurious resonances of its own whose frequency moves with its depth
        (:func:`solve_checked` re-solves a failing frequency with a shallower lid).

    Returns
    -------
    xarray.Dataset
        In the layout of :mod:`vtwin.hydro.hydrodb` (passes :func:`vtwin.hydro.hydrodb.validate`):
        ``added_mass``, ``radiation_damping`` (omega, radiating_dof, influenced_dof),
        ``added_mass_inf`` (radiating_dof, influenced_dof), complex
        ``excitation_force``, ``Froude_Krylov_force``, ``diffraction_force``
        (omega, wave_direction, influenced_dof); attributes ``rho``, ``g``,
        ``water_depth``, ``rotation_center``, ``source``, ``name``,
        ``hull_panels`` (solved hull panels), ``lid_panels``, ``lid`` (0/1),
        ``lid_z`` (m), ``symmetry`` ("xOz" or "none"), ``method``,
        ``capytaine_version``; coordinate ``wavenumber`` (rad/m) along omega.

    Raises
    ------
    HydroDatabaseError
        For a mesh without immersed part, a hull reaching the sea bottom, a bad
        grid (omega <= 0, not increasing, directions in degrees) or
        environment, or when capytaine fails on a problem.
    """
    omega, beta = _check_grid(omega, wave_directions)
    rc, rho, g, water_depth = _check_environment(rotation_center, rho, g, water_depth)
    method = _check_method(method)
    cpt = import_capytaine()
    from tqdm.auto import tqdm

    body, info = _prepare_body(mesh, rotation_center=rc, omega_max=omega.max(), g=g,
                               water_depth=water_depth, symmetric=symmetric, lid=lid, name=name,
                               lid_factor=float(lid_factor))
    gf = cpt.Delhommeau(tabulation_cache_dir=str(capytaine_cache_dir()))
    solver = cpt.BEMSolver(green_function=gf, method=method)
    env = dict(rho=rho, g=g, water_depth=water_depth)

    def problems_at(w):
        pbs = [cpt.RadiationProblem(body=body, omega=w, radiating_dof=dof, **env) for dof in DOF_COORDS]
        if np.isfinite(w):
            pbs += [cpt.DiffractionProblem(body=body, omega=w, wave_direction=float(b), **env) for b in beta]
        return pbs

    _check_problems([pb for w in omega for pb in problems_at(w)])

    results = []
    bar = tqdm(total=omega.size + 1, desc=f"BEM {name}", unit="freq", file=sys.stderr,
               disable=not progress, leave=False)
    try:
        for w in [*omega, np.inf]:
            batch = solver.solve_all(problems_at(float(w)), keep_details=False, progress_bar=False,
                                     _check_wavelength=False)
            _raise_failures(batch, "radiation/diffraction")
            results.extend(batch)
            _clear_capytaine_caches(solver)
            bar.update(1)
    finally:
        bar.close()
        _clear_capytaine_caches(solver)

    finite = [r for r in results if np.isfinite(float(r.omega))]
    infinite = [r for r in results if not np.isfinite(float(r.omega))]
    raw = cpt.assemble_dataset(finite, wavenumber=True, wavelength=False, period=False, freq=False,
                               hydrostatics=False)
    raw_inf = cpt.assemble_dataset(infinite, wavenumber=False, wavelength=False, period=False,
                                   freq=False, hydrostatics=False)
    info["method"] = method
    return _to_hydrodb(raw, raw_inf, omega=omega, beta=beta, rc=rc, env=env, info=info, name=name)


def _to_hydrodb(raw, raw_inf, *, omega, beta, rc, env, info, name) -> xr.Dataset:
    dofs = list(DOF_COORDS)
    rad_dims = ("omega", "radiating_dof", "influenced_dof")
    exc_dims = ("omega", "wave_direction", "influenced_dof")

    def radiation(var, source):
        return source[var].sel(radiating_dof=dofs, influenced_dof=dofs)

    raw = raw.sortby("omega")
    raw_omega = np.asarray(raw.omega.values, dtype=float)
    if raw_omega.size != omega.size or not np.allclose(raw_omega, omega, rtol=1e-12):
        raise HydroDatabaseError("capytaine returned a different omega grid than requested")  # pragma: no cover
    # Exact requested directions, in the requested order (capytaine sorts them).
    raw_beta = np.asarray(raw.wave_direction.values, dtype=float)
    order = [int(np.argmin(np.abs(raw_beta - b))) for b in beta]

    coords = {"omega": omega, "wave_direction": beta, "radiating_dof": dofs, "influenced_dof": dofs}
    data = {
        "added_mass": (rad_dims, radiation("added_mass", raw).transpose(*rad_dims).values.astype(float)),
        "radiation_damping": (rad_dims,
                              radiation("radiation_damping", raw).transpose(*rad_dims).values.astype(float)),
    }
    a_inf = radiation("added_mass", raw_inf).squeeze("omega", drop=True)
    data["added_mass_inf"] = (rad_dims[1:], a_inf.transpose(*rad_dims[1:]).values.astype(float))
    for var in ("Froude_Krylov_force", "diffraction_force", "excitation_force"):
        x = raw[var].sel(influenced_dof=dofs).transpose(*exc_dims).values[:, order, :]
        data[var] = (exc_dims, x.astype(complex))
    ds = xr.Dataset(data, coords=coords)
    if "wavenumber" in raw.coords:
        ds = ds.assign_coords(wavenumber=("omega", np.asarray(raw.wavenumber.values, dtype=float)))

    units = {"added_mass": "kg, kg m, kg m^2", "radiation_damping": "kg/s, kg m/s, kg m^2/s",
             "added_mass_inf": "kg, kg m, kg m^2", "excitation_force": "N/m, N m/m"}
    for var, unit in units.items():
        ds[var].attrs["units"] = unit
    ds["Froude_Krylov_force"].attrs["units"] = units["excitation_force"]
    ds["diffraction_force"].attrs["units"] = units["excitation_force"]
    ds.omega.attrs["units"] = "rad/s"
    ds.wave_direction.attrs["units"] = "rad"

    version = capytaine_version()
    ds.attrs = {
        "rho": env["rho"], "g": env["g"], "water_depth": float(env["water_depth"]),
        "rotation_center": np.asarray(rc, dtype=float),
        "name": str(name),
        "source": (f"capytaine {version} (Delhommeau Green function, {info['method']} BIE) via vtwin.hydro.bem; "
                   f"{info['hull_panels']} hull panels, symmetry {info['symmetry']}, "
                   + (f"lid of {info['lid_panels']} panels at z = {info['lid_z']:.3f} m"
                      if info["lid"] else "no lid")),
        "capytaine_version": version,
        "hull_panels": info["hull_panels"],
        "lid_panels": info["lid_panels"],
        "lid": int(info["lid"]),
        "lid_z": float(info["lid_z"]),
        "symmetry": info["symmetry"],
        "method": info["method"],
    }
    return validate(ds, source=f"BEM database of {name!r}")


def solve_checked(mesh: PanelMesh, *, free=None, panel_size: float | None = None, progress: bool = True,
                  name: str = "hull", **kwargs) -> xr.Dataset:
    """:func:`solve`, then the quality checks of :mod:`vtwin.hydro.hydrocheck`, with the repair.

    A frequency that fails (negative diagonal damping, a damping matrix that is not positive
    semi-definite, a narrow spike) is solved again with the lid at half its depth: the spurious
    resonances of a coarse lid move with its depth, the physics does not.  What still fails is dropped
    from the database.  ``attrs["quality"]``, ``["quality_notes"]`` and ``["quality_sound"]`` say what
    was done (:func:`vtwin.hydro.hydrocheck.repaired`).

    Parameters
    ----------
    free : (6,) bool, optional: the vessel's free DOFs (failures of held DOFs do not count)
    panel_size : the target panel size the mesh was made with, m (for the fix the notes suggest)
    other parameters : as :func:`solve`
    """
    from vtwin.hydro import hydrocheck

    ds = solve(mesh, progress=progress, name=name, **kwargs)
    rep = hydrocheck.check(ds, free=free)
    bad = [b["omega_rad_s"] for b in rep["bad_frequencies"]]
    notes, fixed_sets = [], []  # a re-solve note is kept only if its frequencies survive the final repair
    if bad and kwargs.get("lid", True):
        om = np.asarray(ds.omega.values, float)
        good = om[~np.isin(om, bad)]
        extra = [float(good[np.argmin(np.abs(good - bad[0]))])] if bad and good.size else []
        grid = np.unique(np.concatenate([bad, extra]))
        if grid.size >= 2:
            again = dict(kwargs, omega=grid)
            redo = solve(mesh, progress=False, name=name, lid_factor=0.5, **again)
            merged = ds.copy(deep=True)
            for var in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
                        "diffraction_force"):
                for w in bad:
                    k = int(np.argmin(np.abs(om - w)))
                    j = int(np.argmin(np.abs(grid - w)))
                    merged[var].values[k] = redo[var].values[j]
            rep2 = hydrocheck.check(merged, free=free)
            still = {b["omega_rad_s"] for b in rep2["bad_frequencies"]}
            fixed = [w for w in bad if w not in still]
            for var in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
                        "diffraction_force"):  # keep the first solve where the second did not help
                for w in bad:
                    if w in still:
                        k = int(np.argmin(np.abs(om - w)))
                        merged[var].values[k] = ds[var].values[k]
            if fixed:
                notes.append(f"{name}: re-solved {', '.join(f'{w:.4g}' for w in fixed)} rad/s with the lid at "
                             f"z = {redo.attrs['lid_z']:.3g} m (the first solve failed the checks there: "
                             + "; ".join(hydrocheck.describe(b) for b in rep["bad_frequencies"]
                                         if b["omega_rad_s"] in fixed) + ")")
                fixed_sets.append(fixed)
            ds = merged
    out = hydrocheck.repaired(ds, free=free, source=name, panel_size=panel_size)
    kept = set(np.round(np.asarray(out.omega.values, float), 12))
    notes = [n for n, ws in zip(notes, fixed_sets) if all(round(w, 12) in kept for w in ws)]
    if notes:
        import json as _json

        out.attrs["quality_notes"] = _json.dumps(notes + hydrocheck.notes_of(out))
    return out


# --------------------------------------------------------------------------------------------
# Cache
# --------------------------------------------------------------------------------------------

def _rounded(a) -> bytes:
    a = np.round(np.asarray(a, dtype=float), _ROUND_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def database_key(mesh: PanelMesh, *, rotation_center, omega, wave_directions, rho: float = 1025.0,
                 g: float = 9.81, water_depth: float = np.inf, symmetric: bool = True,
                 lid: bool = True, method: str = "indirect") -> str:
    """Cache key of a database: 16 hex digits of a sha256.

    Parameters
    ----------
    mesh, rotation_center, omega, wave_directions, rho, g, water_depth, symmetric, lid, method
        As for :func:`solve` (``progress`` and ``name`` do not change the result
        and are not part of the key).

    Returns
    -------
    str
        Hash of the mesh (vertices rounded to 1e-6 m, faces), the rotation
        centre, the grids (rounded to 1e-6), rho, g, water depth, the
        symmetry and lid flags, the method, the major version of capytaine and
        :data:`KEY_SCHEMA`.
    """
    h = hashlib.sha256()
    h.update(b"vtwin.bem/%d/" % KEY_SCHEMA)  # the salt: the module's name before issue 15 (keys kept)
    h.update(f"capytaine-{capytaine_version().split('.')[0]}/".encode())
    h.update(_rounded(mesh.vertices))
    h.update(np.ascontiguousarray(mesh.faces, dtype="<i8").tobytes())
    h.update(_rounded(rotation_center))
    h.update(_rounded(np.atleast_1d(omega)))
    h.update(b"|")
    h.update(_rounded(np.atleast_1d(wave_directions)))
    env = {"rho": round(float(rho), _ROUND_DECIMALS), "g": round(float(g), _ROUND_DECIMALS),
           "water_depth": "inf" if not np.isfinite(water_depth) else round(float(water_depth), _ROUND_DECIMALS),
           "symmetric": bool(symmetric), "lid": bool(lid), "method": str(method)}
    h.update(json.dumps(env, sort_keys=True).encode())
    return h.hexdigest()[:16]


def cached_solve(cache_dir, mesh: PanelMesh, *, rotation_center, omega, wave_directions,
                 rho: float = 1025.0, g: float = 9.81, water_depth: float = np.inf,
                 symmetric: bool = True, lid: bool = True, progress: bool = True,
                 name: str = "hull", method: str = "indirect", free=None,
                 panel_size: float | None = None) -> xr.Dataset:
    """:func:`solve_checked`, or the database already stored for the same inputs.

    Parameters
    ----------
    cache_dir : str or Path
        Folder of the databases, one ``<key>.nc`` each (:func:`database_key`).
    mesh, rotation_center, omega, wave_directions, rho, g, water_depth, symmetric, lid, progress, name, method
        As for :func:`solve`.

    Returns
    -------
    xarray.Dataset
        The database, with ``attrs["key"]``.  An unreadable cache file is
        rebuilt (with a warning).
    """
    key = database_key(mesh, rotation_center=rotation_center, omega=omega, wave_directions=wave_directions,
                       rho=rho, g=g, water_depth=water_depth, symmetric=symmetric, lid=lid, method=method)
    path = Path(cache_dir) / f"{key}.nc"
    if path.exists():
        try:
            ds = load(path)
        except (HydroDatabaseError, OSError, ValueError, KeyError) as exc:
            LOG.warning("cached database %s is unreadable (%s); rebuilding it", path, exc)
        else:
            if ds.attrs.get("key") == key:
                LOG.info("loaded hydrodynamic database %s", path)
                return ds
            LOG.warning("cached database %s carries key %r, expected %r; rebuilding it",
                        path, ds.attrs.get("key"), key)
    ds = solve_checked(mesh, rotation_center=rotation_center, omega=omega, wave_directions=wave_directions,
                       rho=rho, g=g, water_depth=water_depth, symmetric=symmetric, lid=lid, progress=progress,
                       name=name, method=method, free=free, panel_size=panel_size)
    ds.attrs["key"] = key
    save(ds, path)
    LOG.info("saved hydrodynamic database %s", path)
    return ds


# --------------------------------------------------------------------------------------------
# Free-surface elevation at points (relative wave elevation, vtwin.dynamics.relative_motion)
# --------------------------------------------------------------------------------------------

def free_surface_elevation(mesh: PanelMesh, *, rotation_center, omega, wave_directions, points_xy,
                           point_names=None, rho: float = 1025.0, g: float = 9.81, water_depth: float = np.inf,
                           lid: bool = True, progress: bool = True, name: str = "hull",
                           method: str = "indirect") -> xr.Dataset:
    """Diffracted and radiated free-surface elevation at points on the water around a hull, by capytaine.

    The same problems as :func:`solve` (no symmetry: the source distributions are kept for the points),
    and for each result the elevation ``eta = (i omega / g) phi`` at the points (time dependence
    ``e^{-i omega t}``, ``docs/conventions.md``):

    * ``eta_diffraction`` (omega, wave_direction, point): the *diffracted* (scattered) wave per metre of
      incident amplitude, the incident wave itself excluded (capytaine's diffraction potential);
    * ``eta_radiation`` (omega, radiating_dof, point): the radiated wave per unit motion amplitude
      (m, or rad about ``rotation_center``) of each DOF (capytaine's radiation boundary condition is
      ``d phi / dn = -i omega (dof . n)``: unit displacement).

    The total elevation in a linear response is ``eta_inc + eta_diffraction + sum_j eta_radiation_j xi_j``.

    Parameters
    ----------
    points_xy : (n, 2) horizontal positions in the frame of ``mesh`` (hydro frame), m; they must lie on
        the water (outside the hull's waterplane): inside the hull the potential has no meaning, and the
        caller (:func:`vtwin.hydro.model.free_surface_database`) leaves such points out
    point_names : n names (default "p0", "p1", ...)
    other parameters : as :func:`solve`
    """
    omega, beta = _check_grid(omega, wave_directions)
    rc, rho, g, water_depth = _check_environment(rotation_center, rho, g, water_depth)
    method = _check_method(method)
    pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] == 0 or not np.all(np.isfinite(pts)):
        raise HydroDatabaseError(f"points_xy must be a finite (n, 2) array of horizontal positions, got shape "
                                 f"{np.shape(points_xy)}")
    names = [f"p{i}" for i in range(pts.shape[0])] if point_names is None else [str(n) for n in point_names]
    if len(names) != pts.shape[0]:
        raise HydroDatabaseError(f"{len(names)} point names for {pts.shape[0]} points")
    cpt = import_capytaine()
    from tqdm.auto import tqdm

    body, info = _prepare_body(mesh, rotation_center=rc, omega_max=omega.max(), g=g, water_depth=water_depth,
                               symmetric=False, lid=lid, name=name)
    gf = cpt.Delhommeau(tabulation_cache_dir=str(capytaine_cache_dir()))
    solver = cpt.BEMSolver(green_function=gf, method=method)
    env = dict(rho=rho, g=g, water_depth=water_depth)
    dofs = list(DOF_COORDS)
    diff = np.zeros((omega.size, beta.size, pts.shape[0]), complex)
    rad = np.zeros((omega.size, len(dofs), pts.shape[0]), complex)
    bar = tqdm(total=omega.size, desc=f"free surface {name}", unit="freq", file=sys.stderr, disable=not progress,
               leave=False)
    try:
        for i, w in enumerate(omega):
            pbs = [cpt.RadiationProblem(body=body, omega=float(w), radiating_dof=d, **env) for d in dofs]
            pbs += [cpt.DiffractionProblem(body=body, omega=float(w), wave_direction=float(b), **env) for b in beta]
            res = solver.solve_all(pbs, keep_details=True, progress_bar=False, _check_wavelength=False)
            _raise_failures(res, "free-surface")
            for r in res:
                eta = np.asarray(solver.compute_free_surface_elevation(pts, r), complex).reshape(-1)
                if isinstance(r.problem, cpt.RadiationProblem):
                    rad[i, dofs.index(r.problem.radiating_dof)] = eta
                else:
                    diff[i, int(np.argmin(np.abs(beta - float(r.problem.wave_direction))))] = eta
            _clear_capytaine_caches(solver)
            bar.update(1)
    finally:
        bar.close()
        _clear_capytaine_caches(solver)
    ds = xr.Dataset(
        {"eta_diffraction": (("omega", "wave_direction", "point"), diff),
         "eta_radiation": (("omega", "radiating_dof", "point"), rad)},
        coords={"omega": omega, "wave_direction": beta, "radiating_dof": dofs, "point": names,
                "point_x": ("point", pts[:, 0]), "point_y": ("point", pts[:, 1])})
    ds["eta_diffraction"].attrs["units"] = "m/m (diffracted wave per incident amplitude)"
    ds["eta_radiation"].attrs["units"] = "m/m, m/rad (radiated wave per unit motion amplitude)"
    version = capytaine_version()
    ds.attrs = {"rho": rho, "g": g, "water_depth": float(water_depth), "rotation_center": np.asarray(rc, float),
                "name": str(name), "capytaine_version": version, "lid": int(info["lid"]),
                "source": (f"capytaine {version} free-surface elevation (vtwin.hydro.bem.free_surface_elevation); "
                           f"{info['hull_panels']} hull panels, no symmetry, "
                           + (f"lid of {info['lid_panels']} panels at z = {info['lid_z']:.3f} m"
                              if info["lid"] else "no lid"))}
    return ds
