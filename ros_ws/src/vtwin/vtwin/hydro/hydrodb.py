"""The hydrodynamic database: the one frequency-domain data structure of the project.

A database is an :class:`xarray.Dataset` in the layout of capytaine's
``assemble_dataset`` (see ``../shared/STYLE.md`` §4), restricted to what the
twin needs, so a BEM solve (:mod:`vtwin.hydro.bem`) and an import from another code
(:mod:`vtwin.hydro.wamit`) give interchangeable objects.

Dimensions and coordinates
--------------------------
``omega``           wave angular frequency, rad/s, increasing, > 0
``wave_direction``  direction of wave *propagation*, rad, measured from +x
                    (bow) towards +y (port): pi = head seas (``docs/conventions.md``)
``radiating_dof``, ``influenced_dof``  the six names of :data:`DOF_COORDS`

Data variables (all dimensional SI, moments about ``rotation_center``)
-----------------------------------------------------------------------
``added_mass``          (omega, radiating_dof, influenced_dof)  kg, kg m, kg m^2
``radiation_damping``   (omega, radiating_dof, influenced_dof)  kg/s, ...
``added_mass_inf``      (radiating_dof, influenced_dof)         infinite-frequency added mass
``excitation_force``    complex (omega, wave_direction, influenced_dof), N/m or N m/m,
                        Froude-Krylov + diffraction, per unit wave amplitude,
                        phase relative to the incident wave elevation at the origin
                        of the body frame, time dependence Re(X e^{-i omega t})
``Froude_Krylov_force``, ``diffraction_force``  the two parts of it (optional)
``hydrostatic_stiffness`` (radiating_dof, influenced_dof), optional, N/m ...

Attributes
----------
``rho`` kg/m^3, ``g`` m/s^2, ``water_depth`` m (``inf`` for deep water),
``rotation_center`` [x, y, z] m in the database's own frame (the frame of the mesh
it was solved on; for the twin's databases the hydro frame, and the CoG),
``source`` free text (capytaine version, WAMIT file names, ...),
``key`` the cache key (hash of mesh + environment + grid) when built by BEM.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from vtwin.base.errors import HydroDatabaseError

DOF_COORDS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
"""DOF names in databases (capytaine's spelling)."""

REQUIRED_VARS = ("added_mass", "radiation_damping", "added_mass_inf", "excitation_force")

_COMPLEX_VARS = ("excitation_force", "Froude_Krylov_force", "diffraction_force")


def validate(ds: xr.Dataset, *, source: str = "database") -> xr.Dataset:
    """Check the layout of a database; return it unchanged or raise HydroDatabaseError."""
    missing = [v for v in REQUIRED_VARS if v not in ds]
    if missing:
        raise HydroDatabaseError(f"{source}: missing variables {missing}")
    for dim in ("radiating_dof", "influenced_dof"):
        if tuple(str(d) for d in ds[dim].values) != DOF_COORDS:
            raise HydroDatabaseError(
                f"{source}: coordinate {dim} must be {list(DOF_COORDS)}, got {list(ds[dim].values)}")
    omega = np.asarray(ds["omega"].values, dtype=float)
    if omega.size < 2 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise HydroDatabaseError(f"{source}: omega must be positive and strictly increasing")
    for attr in ("rho", "g", "water_depth", "rotation_center"):
        if attr not in ds.attrs:
            raise HydroDatabaseError(f"{source}: missing attribute {attr!r}")
    if not np.iscomplexobj(ds["excitation_force"].values):
        raise HydroDatabaseError(f"{source}: excitation_force must be complex")
    return ds


def save(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a database to netCDF (complex variables split into real/imag parts)."""
    validate(ds)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = ds.copy()
    for name in _COMPLEX_VARS:
        if name in out:
            out[name + "__re"] = np.real(out[name])
            out[name + "__im"] = np.imag(out[name])
            out = out.drop_vars(name)
    attrs = dict(out.attrs)
    attrs["rotation_center"] = np.asarray(attrs["rotation_center"], dtype=float)
    attrs["water_depth"] = float(attrs["water_depth"])
    out.attrs = attrs
    tmp = path.with_suffix(path.suffix + ".tmp")
    out.to_netcdf(tmp, engine="netcdf4")
    tmp.replace(path)
    return path


def load(path: str | Path) -> xr.Dataset:
    """Read a database written by :func:`save`."""
    path = Path(path)
    if not path.exists():
        raise HydroDatabaseError(f"{path}: no such hydrodynamic database")
    with xr.open_dataset(path, engine="netcdf4") as raw:
        ds = raw.load()
    for name in _COMPLEX_VARS:
        if name + "__re" in ds:
            ds[name] = ds[name + "__re"] + 1j * ds[name + "__im"]
            ds = ds.drop_vars([name + "__re", name + "__im"])
    ds.attrs["rotation_center"] = np.asarray(ds.attrs["rotation_center"], dtype=float)
    ds.attrs["water_depth"] = float(ds.attrs["water_depth"])
    return validate(ds, source=str(path))


def interpolate(ds: xr.Dataset, omega: np.ndarray) -> xr.Dataset:
    """Database on another frequency grid (linear in omega; no extrapolation).

    Frequencies outside the solved range raise: extrapolating A, B, X silently
    is how frequency-domain tools produce wrong RAOs at the ends.
    """
    omega = np.asarray(omega, dtype=float)
    lo, hi = float(ds.omega.min()), float(ds.omega.max())
    if omega.min() < lo * (1 - 1e-9) or omega.max() > hi * (1 + 1e-9):
        raise HydroDatabaseError(
            f"requested omega {omega.min():.3f}-{omega.max():.3f} rad/s lies outside the database's "
            f"{lo:.3f}-{hi:.3f} rad/s; rebuild it with a wider grid (vtwin hydro)")
    return ds.interp(omega=np.clip(omega, lo, hi))


def wavenumber(omega, g: float, water_depth: float) -> np.ndarray:
    """Wavenumber k (rad/m) from the linear dispersion relation w^2 = g k tanh(k h)."""
    omega = np.asarray(omega, dtype=float)
    k = omega ** 2 / g
    if not np.isfinite(water_depth):
        return k
    h = float(water_depth)
    for _ in range(100):  # Newton on f(k) = g k tanh(kh) - w^2, from the deep-water guess
        t = np.tanh(k * h)
        f = g * k * t - omega ** 2
        df = g * t + g * k * h * (1 - t ** 2)
        step = f / df
        k = k - step
        if np.max(np.abs(step) / np.maximum(k, 1e-30)) < 1e-13:
            break
    return k


def _shift_matrix(d) -> np.ndarray:
    """T with q_old = T q_new when the reference point moves from P_old to P_new = P_old - d."""
    x, y, z = d
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    T = np.eye(6)
    T[:3, 3:] = -skew
    return T


RADIATION_VARS = ("omega", "added_mass", "radiation_damping", "added_mass_inf")
"""The variables a radiation fit depends on (:func:`content_hash`)."""


def content_hash(ds: xr.Dataset) -> str:
    """SHA-1 of the radiation coefficients (:data:`RADIATION_VARS`): what a radiation fit depends on."""
    import hashlib

    h = hashlib.sha1()
    for name in RADIATION_VARS:
        h.update(np.ascontiguousarray(ds[name].values, dtype=float).tobytes())
    return h.hexdigest()


def derivation(ds: xr.Dataset):
    """(parent content hash, T) when ``ds`` is :func:`transformed` from a parent and its radiation
    coefficients are still those of the transform, else None: its radiation memory is then the parent's
    moved by T (velocities q_P = T q_Q, forces T^T)."""
    import json

    rec = ds.attrs.get("derived_from")
    if not rec:
        return None
    d = json.loads(rec)
    if d.get("self") != content_hash(ds):
        return None
    return d["parent"], np.asarray(d["T"], float)


def transformed(ds: xr.Dataset, *, origin_shift, rotation_center) -> xr.Dataset:
    """The database expressed in another frame with parallel axes and about another point.

    Parameters
    ----------
    ds : database whose positions (``rotation_center`` attribute, wave phase origin)
        are in its own frame F
    origin_shift : (3,) position of F's origin in the target frame, m
    rotation_center : (3,) new rotation centre in the target frame, m

    Motions about the old centre P are ``xi_P = xi_Q + theta x (P - Q)`` for the
    new centre Q, i.e. ``q_P = T q_Q``; forces and matrices transform by
    ``T^T``: ``M_Q = T^T M_P T``, ``X_Q = T^T X_P``.  The excitation's phase
    reference moves from F's origin to the target origin:
    ``X <- X exp(i k (s_x cos beta + s_y sin beta))`` with ``s`` the horizontal shift.
    Hydrostatic stiffness, if present, is dropped (it is not a rigid transform of
    itself: recompute it).
    """
    s = np.asarray(origin_shift, dtype=float)
    new_rc = np.asarray(rotation_center, dtype=float)
    old_rc = np.asarray(ds.attrs["rotation_center"], dtype=float) + s
    T = _shift_matrix(old_rc - new_rc)
    out = ds.copy(deep=True)
    for name in ("added_mass", "radiation_damping"):
        m = np.swapaxes(np.asarray(ds[name].values), -1, -2)  # [influenced(i), radiating(j)]
        m = T.T @ m @ T
        out[name].values[...] = np.swapaxes(m, -1, -2)
    m = np.asarray(ds["added_mass_inf"].values).T
    out["added_mass_inf"].values[...] = (T.T @ m @ T).T
    k = wavenumber(ds.omega.values, float(ds.attrs["g"]), float(ds.attrs["water_depth"]))
    beta = np.asarray(ds.wave_direction.values, dtype=float)
    phase = np.exp(1j * k[:, None] * (s[0] * np.cos(beta) + s[1] * np.sin(beta))[None, :])
    for name in _COMPLEX_VARS:
        if name in ds:
            x = np.asarray(ds[name].values) * phase[:, :, None]
            out[name].values[...] = x @ T  # (T^T X) for each (omega, beta): row vector times T
    if "hydrostatic_stiffness" in out:
        out = out.drop_vars("hydrostatic_stiffness")
    import json

    out.attrs["rotation_center"] = new_rc
    out.attrs["derived_from"] = json.dumps({"parent": content_hash(ds), "self": content_hash(out), "T": T.tolist()})
    out.attrs["source"] = (str(ds.attrs.get("source", "")) +
                           f"; moved by {s.round(6).tolist()} m, about {new_rc.round(6).tolist()} m")
    return out
