"""Import (and export, for round trips) a WAMIT hydrodynamic database.

Reads WAMIT's numeric output files into the :mod:`vtwin.hydro.hydrodb` layout:

``.1``   ``PER  I  J  Abar(I,J)  [Bbar(I,J)]`` added mass and damping
``.3``   ``PER  BETA  I  Mod  Pha  Re  Im``   diffraction excitation (``.2``, Haskind, if no ``.3``)
``.3fk`` / ``.3sc``  the Froude-Krylov / scattering parts, same layout as ``.3`` (optional)
``.hst`` ``I  J  Cbar(I,J)``                  hydrostatic restoring (optional)

Conventions, and what they were checked against
-----------------------------------------------
* Nondimensional values, L = ULEN, ``k = 1`` for each rotational index (4-6):
  ``A = Abar rho L^(3+k_i+k_j)``, ``B = Bbar rho omega L^(3+k_i+k_j)``,
  ``X = Xbar rho g A L^(2+k_i)`` (per unit wave amplitude A = 1 m),
  ``C = Cbar rho g L^(2+k_i+k_j)`` (WAMIT User Manual v7, ch. 4-5, numeric output
  files and the .hst file; the A, B, X factors agree with capytaine's
  ``capytaine/io/wamit.py`` exporter -- which however scales .hst with L^(3..5),
  not the manual's L^(2..4) used here).
* ``I`` is the influenced mode (force), ``J`` the radiating mode (motion):
  ``A(I,J)`` is stored at ``radiating_dof=J, influenced_dof=I`` (capytaine's exporter
  does the same).  Indices are 1-based; entries absent from a file are zero.
* ``PER`` is the wave period in s by default (WAMIT ``IPEROUT=1``); ``per_kind``
  selects the other IPEROUT options.  The two limits carry markers:
  **PER = 0 is zero period = infinite frequency** (-> ``added_mass_inf``) and
  **PER < 0 (written -1) is infinite period = zero frequency** (skipped: the layout
  has no zero-frequency variable).  This is what OpenFAST HydroDyn's ``WAMIT.f90``
  ("Periods less than zero in WAMIT represent infinite period = zero frequency")
  and BEMRosetta's ``Wamit::Load_1`` read, and it is borne out by the
  IEA-15-240-RWT UMaine semi files (IEAWindTask37/IEA-15-240-RWT,
  ``OpenFAST/IEA-15-240-RWT-UMaineSemi/HydroData``): the PER = -1 rows of the .1
  equal the .out block "Wave period = infinite / Wavenumber = zero" (A11 =
  12332-12334 m^3, close to A11 = 12347 at T = 125.7 s), the PER = 0 rows the block
  "Wave period = zero" (A11 = 9406).  capytaine's ``export_wamit_1`` writes the
  markers the other way round (-1 for omega = inf); read such files with
  ``limit_convention="swapped"``.  The excitation files carry no limit rows (any
  PER <= 0 row there is ignored).
* Time dependence: WAMIT uses ``Re(X e^{+i omega t})``, this project
  ``Re(X e^{-i omega t})``, so complex values are conjugated on import (capytaine
  ``docs/user_manual/conventions.rst``, citing WAMIT manual v7.2 eq. 15.4: the WAMIT
  incident potential is minus the conjugate of capytaine's).  Checked on the
  IEA-15 .out: at T = 125.7 s and heading 0 the surge force leads the elevation by
  +90 deg in WAMIT's convention, as the long-wave limit F = (rho V + A11) du/dt
  requires for e^{+i omega t}.
* ``BETA`` is the propagation direction in degrees from +x towards +y (WAMIT's
  "wave heading"), the same angle as our ``wave_direction``: converted to rad only.
* Phases are relative to the incident-wave elevation at the origin of the WAMIT
  body coordinates; moments are about that origin.  ``rotation_center`` states
  where that origin lies in the vessel's body frame -- nothing is transformed.

Files that are not WAMIT's own (HAMS, or a WAMIT-format export from another solver)
may follow other conventions; check a known case before trusting them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import xarray as xr

from vtwin.base.errors import HydroDatabaseError
from vtwin.hydro.hydrodb import DOF_COORDS, validate

__all__ = ["read_wamit", "write_wamit"]

_ROT = np.array([0, 0, 0, 1, 1, 1])
_K_RAD = 3 + _ROT[:, None] + _ROT[None, :]   # exponent of L in A and B
_K_HST = 2 + _ROT[:, None] + _ROT[None, :]   # exponent of L in C
_M_EXC = 2 + _ROT                            # exponent of L in X

_EXTS = ("1", "2", "3", "3fk", "3sc", "hst")
_PER_KINDS = ("period", "omega", "deep_wavenumber", "finite_wavenumber")


# --------------------------------------------------------------------------- files

def _resolve_files(prefix_or_files) -> dict[str, Path]:
    """Map extension (without dot) -> existing path."""
    if isinstance(prefix_or_files, Mapping):
        files = {str(k).lstrip(".").lower(): Path(v) for k, v in prefix_or_files.items()}
        unknown = set(files) - set(_EXTS)
        if unknown:
            raise HydroDatabaseError(f"unknown WAMIT file kinds {sorted(unknown)}; expected some of {list(_EXTS)}")
    elif isinstance(prefix_or_files, (str, Path)):
        p = Path(prefix_or_files)
        if p.is_file() and p.suffix.lstrip(".").lower() in _EXTS:
            p = p.with_suffix("")
        files = {}
        for ext in _EXTS:
            for cand in (Path(f"{p}.{ext}"), Path(f"{p}.{ext.upper()}")):
                if cand.is_file():
                    files[ext] = cand
                    break
    else:
        files = {}
        for item in prefix_or_files:
            item = Path(item)
            ext = item.suffix.lstrip(".").lower()
            if ext not in _EXTS:
                raise HydroDatabaseError(f"{item}: not a WAMIT numeric output file (extension not in {list(_EXTS)})")
            files[ext] = item
    for ext, path in files.items():
        if not path.is_file():
            raise HydroDatabaseError(f"{path}: no such file (WAMIT .{ext})")
    if "1" not in files:
        raise HydroDatabaseError(f"{prefix_or_files}: no WAMIT .1 file (added mass and damping) found")
    if "3" not in files and "2" not in files:
        raise HydroDatabaseError(f"{prefix_or_files}: no WAMIT .3 (or .2) file (excitation forces) found")
    return files


def _number(token: str) -> float:
    return float(token.replace("D", "E").replace("d", "e"))


def _rows(path: Path, ncols: tuple[int, ...], layout: str):
    """(line number, values) of the numeric lines of a WAMIT file.

    Blank lines are skipped, and so are leading text lines (a header) whose first
    token is not a number; any other line that is not ``ncols`` finite numbers
    raises with the file name and line number.
    """
    rows = []
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise HydroDatabaseError(f"{path}: cannot read ({exc})") from exc
    for lineno, line in enumerate(text.splitlines(), 1):
        tok = line.split()
        if not tok:
            continue
        try:
            vals = [_number(v) for v in tok]
        except ValueError:
            try:
                _number(tok[0])
                leading_number = True
            except ValueError:
                leading_number = False
            if not rows and not leading_number:
                continue  # header text before the data
            raise HydroDatabaseError(
                f"{path}:{lineno}: expected {layout}, cannot read {line.strip()!r}") from None
        if len(vals) not in ncols:
            raise HydroDatabaseError(
                f"{path}:{lineno}: expected {layout} ({' or '.join(map(str, ncols))} numbers), "
                f"got {len(vals)}: {line.strip()!r}")
        if not all(np.isfinite(vals)):
            raise HydroDatabaseError(f"{path}:{lineno}: non-finite value in {line.strip()!r}")
        rows.append((lineno, vals))
    if not rows:
        raise HydroDatabaseError(f"{path}: no data lines (expected {layout})")
    return rows


def _dof(path: Path, lineno: int, value: float, name: str) -> int:
    if value != int(value) or not 1 <= value <= 6:
        raise HydroDatabaseError(
            f"{path}:{lineno}: mode index {name} = {value:g} is not 1-6; only one rigid body "
            "with modes 1-6 is supported (multiple bodies / generalised modes are not)")
    return int(value) - 1


def _omega_from_per(per: float, per_kind: str, *, g: float, ulen: float, water_depth: float) -> float:
    if per_kind == "period":
        return 2.0 * np.pi / per
    if per_kind == "omega":
        return per
    if per_kind == "deep_wavenumber":          # IPEROUT=3: K L = omega^2 L / g
        return float(np.sqrt(per * g / ulen))
    nu = per / ulen                              # IPEROUT=4: nu L, nu tanh(nu h) = omega^2 / g
    return float(np.sqrt(g * nu * (np.tanh(nu * water_depth) if np.isfinite(water_depth) else 1.0)))


# --------------------------------------------------------------------------- readers

def _read_1(path, *, limit_convention, conv):
    """Regular rows {omega: {(i, j): (a, b)}}, infinite-frequency {(i, j): a}, notes."""
    regular: dict[float, dict] = {}
    inf_rows: dict = {}
    first_line: dict = {}
    n_zero = 0
    for lineno, v in _rows(path, (4, 5), "PER I J A(I,J) [B(I,J)]"):
        per = v[0]
        i, j = _dof(path, lineno, v[1], "I"), _dof(path, lineno, v[2], "J")
        if limit_convention == "wamit":
            is_inf, is_zero = per == 0.0, per < 0.0
        else:
            is_inf, is_zero = per < 0.0, per == 0.0
        if is_zero:
            n_zero += 1
            continue
        if is_inf:
            key = ("inf", i, j)
            target = inf_rows
            value = v[3]
        else:
            if len(v) != 5:
                raise HydroDatabaseError(
                    f"{path}:{lineno}: PER = {per:g} needs PER I J A(I,J) B(I,J) (5 numbers), got 4")
            w = conv(per)
            key = (w, i, j)
            target = regular.setdefault(w, {})
            value = (v[3], v[4])
        if key in first_line:
            raise HydroDatabaseError(
                f"{path}:{lineno}: duplicate entry PER = {per:g}, I = {i + 1}, J = {j + 1} "
                f"(first at line {first_line[key]})")
        first_line[key] = lineno
        target[(i, j)] = value
    return regular, inf_rows, n_zero


def _read_exc(path, *, conv):
    """{(omega, beta_deg): {i: complex (WAMIT convention, nondimensional)}}."""
    rows = _rows(path, (7,), "PER BETA I Mod Pha Re Im")
    max_mod = max(abs(v[3]) for _, v in rows)
    out: dict = {}
    first_line: dict = {}
    for lineno, v in rows:
        per, beta = v[0], round(v[1], 6)
        if per <= 0.0:
            continue  # no excitation at the limits
        i = _dof(path, lineno, v[2], "I")
        x = complex(v[5], v[6])
        if abs(abs(x) - abs(v[3])) > 1e-3 * abs(v[3]) + 1e-9 * max_mod:
            raise HydroDatabaseError(
                f"{path}:{lineno}: Mod = {v[3]:g} disagrees with |Re + i Im| = {abs(x):g}; "
                "columns must be PER BETA I Mod Pha Re Im")
        key = (conv(per), beta, i)
        if key in first_line:
            raise HydroDatabaseError(
                f"{path}:{lineno}: duplicate entry PER = {per:g}, BETA = {beta:g}, I = {i + 1} "
                f"(first at line {first_line[key]})")
        first_line[key] = lineno
        out.setdefault((key[0], beta), {})[i] = x
    if not out:
        raise HydroDatabaseError(f"{path}: no excitation rows with PER > 0")
    return out


def _read_hst(path):
    c = np.zeros((6, 6))
    seen: dict = {}
    for lineno, v in _rows(path, (3,), "I J C(I,J)"):
        i, j = _dof(path, lineno, v[0], "I"), _dof(path, lineno, v[1], "J")
        if (i, j) in seen:
            raise HydroDatabaseError(
                f"{path}:{lineno}: duplicate entry I = {i + 1}, J = {j + 1} (first at line {seen[(i, j)]})")
        seen[(i, j)] = lineno
        c[i, j] = v[2]
    return c


def _match_omegas(path, exc: dict, omegas: np.ndarray, path1) -> dict:
    """Re-key the excitation table on the .1 frequencies (relative tolerance 1e-4)."""
    out: dict = {}
    used = set()
    for (w, beta), vals in exc.items():
        k = int(np.argmin(np.abs(omegas - w)))
        if abs(omegas[k] - w) > 1e-4 * omegas[k]:
            raise HydroDatabaseError(
                f"{path}: frequency {w:.6g} rad/s is not in {path1}; both files must come from the same run")
        out[(k, beta)] = vals
        used.add(k)
    missing = sorted(set(range(omegas.size)) - used)
    if missing:
        raise HydroDatabaseError(
            f"{path}: no excitation at {omegas[missing].round(6).tolist()} rad/s, present in {path1}")
    return out


def read_wamit(prefix_or_files, *, rho: float = 1025.0, g: float = 9.81, ulen: float = 1.0,
               water_depth: float = np.inf, rotation_center=(0.0, 0.0, 0.0),
               per_kind: str = "period", limit_convention: str = "wamit",
               added_mass_inf=None) -> xr.Dataset:
    """Read WAMIT numeric output files into a hydrodynamic database (:mod:`vtwin.hydro.hydrodb`).

    Parameters
    ----------
    prefix_or_files : str, Path, mapping or sequence of paths
        A common prefix (``"run/semi"`` finds ``semi.1``, ``semi.3`` (else ``.2``),
        ``semi.hst``, ``semi.3fk``, ``semi.3sc``), one of those files, a mapping
        ``{"1": path, "3": path, "hst": path, ...}`` or a list of paths (classified
        by extension).  ``.1`` and ``.3``/``.2`` are required.
    rho : float
        Water density used to redimensionalise, kg/m^3 (WAMIT's own files are
        nondimensional, so this must be the value intended for the vessel).
    g : float
        Gravitational acceleration, m/s^2.
    ulen : float
        WAMIT's length scale ULEN, m (from the .gdf / .out).
    water_depth : float
        Water depth, m (``inf`` for deep water); stored as an attribute and used
        only for ``per_kind="finite_wavenumber"``.
    rotation_center : 3 floats
        Position of WAMIT's body-coordinate origin in the vessel body frame, m.
    per_kind : {"period", "omega", "deep_wavenumber", "finite_wavenumber"}
        Meaning of the PER column (WAMIT IPEROUT = 1, 2, 3, 4): period in s,
        angular frequency in rad/s, K L = omega^2 L / g, or nu L with
        nu tanh(nu h) = omega^2 / g.
    limit_convention : {"wamit", "swapped"}
        ``"wamit"``: PER = 0 marks infinite frequency, PER < 0 zero frequency
        (WAMIT's own files).  ``"swapped"``: PER < 0 marks infinite frequency and
        PER = 0 zero frequency (files written by capytaine's ``export_wamit_1``).
    added_mass_inf : (6, 6) array_like, optional
        Dimensional infinite-frequency added mass (kg, kg m, kg m^2), indexed
        [radiating, influenced], to use when the .1 file has no infinite-frequency
        rows.  Giving it when the file has them is an error.

    Returns
    -------
    xarray.Dataset
        Validated database: ``added_mass``, ``radiation_damping`` (omega increasing),
        ``added_mass_inf``, ``excitation_force`` (complex, our e^{-i omega t}
        convention, per metre of wave amplitude), ``Froude_Krylov_force`` and
        ``diffraction_force`` if .3fk / .3sc exist, ``hydrostatic_stiffness`` if
        .hst exists.

    Raises
    ------
    HydroDatabaseError
        Missing files, malformed lines (file:line in the message), frequencies that
        differ between files, or no infinite-frequency added mass.
    """
    for name, value in (("rho", rho), ("g", g), ("ulen", ulen)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    if per_kind not in _PER_KINDS:
        raise ValueError(f"per_kind must be one of {_PER_KINDS}, got {per_kind!r}")
    if limit_convention not in ("wamit", "swapped"):
        raise ValueError(f"limit_convention must be 'wamit' or 'swapped', got {limit_convention!r}")
    files = _resolve_files(prefix_or_files)

    def conv(per):
        return _omega_from_per(per, per_kind, g=g, ulen=ulen, water_depth=water_depth)

    path1 = files["1"]
    regular, inf_rows, n_zero = _read_1(path1, limit_convention=limit_convention, conv=conv)
    if len(regular) < 2:
        raise HydroDatabaseError(f"{path1}: need at least 2 wave frequencies, found {len(regular)}")
    omegas = np.array(sorted(regular))
    if np.any(omegas <= 0) or np.any(np.diff(omegas) <= 1e-9 * omegas[1:]):
        raise HydroDatabaseError(f"{path1}: frequencies must be positive and distinct, got {omegas.tolist()}")

    nw = omegas.size
    a_bar = np.zeros((nw, 6, 6))   # [omega, I (influenced), J (radiating)]
    b_bar = np.zeros((nw, 6, 6))
    for k, w in enumerate(omegas):
        for (i, j), (a, b) in regular[w].items():
            a_bar[k, i, j], b_bar[k, i, j] = a, b
    scale_rad = rho * ulen**_K_RAD
    added_mass = np.swapaxes(a_bar * scale_rad, 1, 2)              # -> [omega, radiating, influenced]
    damping = np.swapaxes(b_bar * scale_rad * omegas[:, None, None], 1, 2)

    if inf_rows:
        if added_mass_inf is not None:
            raise HydroDatabaseError(
                f"{path1}: the file has infinite-frequency rows; do not also pass added_mass_inf")
        ainf_bar = np.zeros((6, 6))
        for (i, j), a in inf_rows.items():
            ainf_bar[i, j] = a
        a_inf = (ainf_bar * scale_rad).T
        inf_note = "A(inf) from file"
    elif added_mass_inf is not None:
        a_inf = np.asarray(added_mass_inf, dtype=float)
        if a_inf.shape != (6, 6) or not np.all(np.isfinite(a_inf)):
            raise ValueError("added_mass_inf must be a finite (6, 6) array")
        inf_note = "A(inf) supplied by the caller"
    else:
        marker, other = ("PER = 0", "PER = -1") if limit_convention == "wamit" else ("PER = -1", "PER = 0")
        hint = ""
        if n_zero:
            hint = (f" The file has {other} rows, which mark the zero-frequency limit in this convention; "
                    "if it was written by a tool that marks infinite frequency the other way "
                    "(capytaine's export_wamit_1), pass limit_convention="
                    f"{'swapped' if limit_convention == 'wamit' else 'wamit'!r}.")
        raise HydroDatabaseError(
            f"{path1}: no infinite-frequency added mass (rows with {marker}). Include the "
            f"infinite-frequency limit in the WAMIT run (period 0 in the .pot period list; in WAMIT's "
            f"output PER = 0 is infinite frequency and PER = -1 zero frequency), or estimate it "
            f"(e.g. by Ogilvie's relation from A(omega), B(omega)) and pass added_mass_inf=.{hint}")

    exc_key = "3" if "3" in files else "2"
    exc_tables = {"excitation_force": files[exc_key]}
    for ext, name in (("3fk", "Froude_Krylov_force"), ("3sc", "diffraction_force")):
        if ext in files:
            exc_tables[name] = files[ext]
    parsed = {name: _match_omegas(p, _read_exc(p, conv=conv), omegas, path1) for name, p in exc_tables.items()}
    betas_deg = sorted({beta for table in parsed.values() for (_, beta) in table})
    beta_index = {b: n for n, b in enumerate(betas_deg)}
    exc_scale = rho * g * ulen**_M_EXC
    data_vars = {
        "added_mass": (("omega", "radiating_dof", "influenced_dof"), added_mass),
        "radiation_damping": (("omega", "radiating_dof", "influenced_dof"), damping),
        "added_mass_inf": (("radiating_dof", "influenced_dof"), a_inf),
    }
    for name, table in parsed.items():
        x = np.zeros((nw, len(betas_deg), 6), dtype=complex)
        for (k, beta), vals in table.items():
            for i, value in vals.items():
                x[k, beta_index[beta], i] = value
        data_vars[name] = (("omega", "wave_direction", "influenced_dof"), np.conj(x) * exc_scale)
    if "hst" in files:
        c = _read_hst(files["hst"]) * rho * g * ulen**_K_HST
        data_vars["hydrostatic_stiffness"] = (("radiating_dof", "influenced_dof"), c.T)

    names = ", ".join(p.name for p in files.values())
    ds = xr.Dataset(
        data_vars,
        coords={
            "omega": omegas,
            "wave_direction": np.radians(np.array(betas_deg, dtype=float)),
            "radiating_dof": list(DOF_COORDS),
            "influenced_dof": list(DOF_COORDS),
        },
        attrs={
            "rho": float(rho), "g": float(g), "water_depth": float(water_depth),
            "rotation_center": np.asarray(rotation_center, dtype=float),
            "source": (f"WAMIT {names} (ulen={ulen:g} m, PER as {per_kind}, limits {limit_convention}; "
                       f"{inf_note}; {n_zero} zero-frequency rows skipped; excitation from .{exc_key}; "
                       "conjugated to e^-iwt)"),
        },
    )
    ds["omega"].attrs["units"] = "rad/s"
    ds["wave_direction"].attrs["units"] = "rad"
    return validate(ds, source=str(path1))


# --------------------------------------------------------------------------- writer

def _fmt(x: float) -> str:
    return f"{x: .9E}"


def write_wamit(ds: xr.Dataset, prefix, *, ulen: float = 1.0) -> dict[str, Path]:
    """Write a database as WAMIT numeric output files (for round-trip tests and exchange).

    Writes ``prefix.1`` (PER = 0 rows for ``added_mass_inf``, then one block per
    frequency, PER = period in s), ``prefix.3`` and, when present, ``prefix.3fk``,
    ``prefix.3sc``, ``prefix.hst``; all 36 (I, J) entries, nondimensionalised and
    conjugated to WAMIT's e^{+i omega t} convention as described in the module
    docstring, with 10 significant digits.

    Parameters
    ----------
    ds : xarray.Dataset
        A valid database (:func:`vtwin.hydro.hydrodb.validate`).
    prefix : str or Path
        Output path without extension; parent directories are created.
    ulen : float
        Length scale ULEN for the nondimensionalisation, m.

    Returns
    -------
    dict
        Extension -> written path.
    """
    validate(ds)
    if not (np.isfinite(ulen) and ulen > 0):
        raise ValueError(f"ulen must be finite and > 0, got {ulen!r}")
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    rho, g = float(ds.attrs["rho"]), float(ds.attrs["g"])
    dofs = list(DOF_COORDS)
    omega = np.asarray(ds["omega"].values, dtype=float)
    scale_rad = rho * ulen**_K_RAD

    def matrix(var, k=None):
        """6x6 values indexed [influenced (I), radiating (J)], at frequency index k if given."""
        da = ds[var] if k is None else ds[var].isel(omega=k)
        return np.asarray(da.transpose("influenced_dof", "radiating_dof").sel(
            influenced_dof=dofs, radiating_dof=dofs).values, dtype=float)

    written: dict[str, Path] = {}
    lines = []
    a_inf = matrix("added_mass_inf") / scale_rad
    for i in range(6):
        for j in range(6):
            lines.append(f"{_fmt(0.0)} {i + 1:5d} {j + 1:5d} {_fmt(a_inf[i, j])}")
    for k, w in enumerate(omega):
        a = matrix("added_mass", k) / scale_rad
        b = matrix("radiation_damping", k) / (scale_rad * w)
        for i in range(6):
            for j in range(6):
                lines.append(f"{_fmt(2 * np.pi / w)} {i + 1:5d} {j + 1:5d} {_fmt(a[i, j])} {_fmt(b[i, j])}")
    path = Path(f"{prefix}.1")
    path.write_text("\n".join(lines) + "\n")
    written["1"] = path

    exc_scale = rho * g * ulen**_M_EXC
    beta_deg = np.degrees(np.asarray(ds["wave_direction"].values, dtype=float))
    for name, ext in (("excitation_force", "3"), ("Froude_Krylov_force", "3fk"), ("diffraction_force", "3sc")):
        if name not in ds:
            continue
        x = np.conj(np.asarray(ds[name].transpose("omega", "wave_direction", "influenced_dof")
                               .sel(influenced_dof=dofs).values)) / exc_scale
        lines = []
        for k, w in enumerate(omega):
            for n, beta in enumerate(beta_deg):
                for i in range(6):
                    v = x[k, n, i]
                    lines.append(f"{_fmt(2 * np.pi / w)} {beta: .8f} {i + 1:5d} {_fmt(abs(v))} "
                                 f"{np.degrees(np.angle(v)): .6f} {_fmt(v.real)} {_fmt(v.imag)}")
        path = Path(f"{prefix}.{ext}")
        path.write_text("\n".join(lines) + "\n")
        written[ext] = path

    if "hydrostatic_stiffness" in ds:
        c = matrix("hydrostatic_stiffness") / (rho * g * ulen**_K_HST)
        path = Path(f"{prefix}.hst")
        path.write_text("\n".join(f"{i + 1:5d} {j + 1:5d} {_fmt(c[i, j])}"
                                  for i in range(6) for j in range(6)) + "\n")
        written["hst"] = path
    return written
