"""Wave scatter diagrams and long-term operability (issue 6, part 3b).

A scatter diagram gives the probability of occurrence of sea states in (Hs, period) classes; with a
limiting significant wave height per period (from the criteria of :mod:`vtwin.ops.operability`, one curve
per relative wave heading and operation mode) it gives the percentage of time the operation can go on.

File format ``scatter/1`` (YAML, ``vtwin/data/scatter/<name>.yaml``)
---------------------------------------------------------------------
::

    schema: scatter/1                 # required, first key
    description: ...                  # required, free text
    source: ...                       # required, citation of the table (document, table number)
    period_kind: tz                   # required, "tp" (peak period) or "tz" (zero up-crossing period)
    gamma: 1.0                        # optional, JONSWAP peak enhancement of the sea states (default 3.3)
    units: occurrences per 100000     # optional, free text (the table is normalised on load anyway)
    hs_m: [0.5, 1.5, ...]             # required, Hs class CENTRES, m, strictly increasing, > 0
    hs_edges_m: [0, 1, 2, ...]        # optional, n+1 class edges, m (default: see below)
    tz_s: [1.5, 2.5, ...]             # tz_s if period_kind is tz, tp_s if tp: class centres, s
    occurrences:                      # required, rows = Hs classes, columns = period classes,
      - [0.0, 1.3, ...]               #   counts / parts per thousand / probabilities, >= 0, not all 0
    stated_row_sums: [...]            # optional: row / column sums and total printed in the source;
    stated_column_sums: [...]         #   checked on load (transcription check), tolerance 0.5 + 0.05
    stated_total: 100000              #   per summed cell (integer sums of cells rounded to 0.1)

Hs classes are given by their centres; unless ``hs_edges_m`` is given, the edges are the midpoints
between neighbouring centres, the first lower edge is half the first spacing below the first centre
(but not below 0 m) and the last upper edge half the last spacing above the last centre.  Periods
are class centres too; the period of a class is represented by its centre only.

A CSV variant (``.csv``) holds the same table: lines starting with ``#`` are comments, except
``# description: ...``, ``# source: ...``, ``# gamma: ...`` and ``# units: ...`` which set those keys;
the first other line is the header ``hs_m/tp_s`` (or ``hs_m/tz_s``) followed by the period centres,
each further line an Hs centre followed by that row's occurrences.

Periods: Tz -> Tp
-----------------
The twin's sea states are JONSWAP spectra in (Hs, Tp, gamma) (:func:`vtwin.signals.spectra.jonswap`); a table
in Tz is converted with ``Tp = Tz * tp_over_tz(gamma)``.  The ratio is computed from the spectrum
itself, ``Tz = 2 pi sqrt(m0 / m2)`` with ``m_n`` the adaptive-quadrature moments of
:func:`vtwin.signals.spectra.jonswap` (sigma 0.07 / 0.09), not a fitted constant.  For Pierson-Moskowitz
(gamma = 1) the moments are closed-form: with ``S ~ w^-5 exp(-B w^-4)``, ``B = 5/4 wp^4``,
``m_n = B^((n-4)/4) Gamma((4-n)/4) / 4``, so ``m0/m2 = 1 / (sqrt(pi B))`` and
``Tp / Tz = (5 pi / 4)^(1/4) = 1.40772`` (:data:`PM_TP_OVER_TZ`); JONSWAP gamma = 3.3 gives about
1.29 (the ratio falls as gamma grows: a narrower peak has its zero crossings closer to Tp).
Without a ``gamma`` key, 3.3 is used (the default of :func:`vtwin.signals.spectra.jonswap`); a table meant
for Pierson-Moskowitz / Bretschneider sea states must say ``gamma: 1``.

Operability
-----------
:func:`operability_pct` counts, for every cell, the fraction of its probability that is operable:
the limit ``Hs_lim(Tp)`` is evaluated at the cell's Tp centre and the Hs of the class is taken as
uniformly distributed between its edges, so the cell counts ``clip((Hs_lim - lo) / (hi - lo), 0, 1)``
(``cell_rule="uniform"``, default); ``cell_rule="centre"`` counts a cell fully when its Hs centre is
<= the limit, else not at all.  Operability = 100 * sum(probability * fraction) %.  Headings are
per call (the scatter carries no direction): :func:`per_heading_operability` takes one limit curve
per heading, in the project's heading convention (``docs/conventions.md``).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from vtwin.base.errors import VtwinError

__all__ = ["DEFAULT_GAMMA", "PM_TP_OVER_TZ", "SCHEMA", "OperabilityResult", "Scatter", "ScatterError",
           "builtin_scatters", "load_scatter", "make_scatter", "operability_pct", "per_heading_operability",
           "plot_operability", "tp_over_tz"]

SCHEMA = "scatter/1"
DEFAULT_GAMMA = 3.3
PM_TP_OVER_TZ = (5.0 * math.pi / 4.0) ** 0.25
"""Tp / Tz of the Pierson-Moskowitz spectrum, closed form (5 pi / 4)^(1/4) = 1.40772."""

_REQUIRED = ("schema", "description", "source", "period_kind", "hs_m", "occurrences")
_OPTIONAL = ("gamma", "units", "hs_edges_m", "tp_s", "tz_s", "stated_row_sums", "stated_column_sums",
             "stated_total")
_CSV_META = ("description", "source", "gamma", "units")


class ScatterError(VtwinError):
    """A scatter diagram file or an operability limit is malformed."""


# ----------------------------------------------------------------------------- Tz -> Tp
@lru_cache(maxsize=64)
def _tp_over_tz_cached(gamma: float, sigma_a: float, sigma_b: float) -> float:
    from scipy import integrate

    from vtwin.signals.spectra import jonswap

    # Unit spectrum with omega_p = 1 rad/s (Tp = 2 pi): then Tp / Tz = sqrt(m2 / m0).
    def s(w: float) -> float:
        return float(jonswap(np.array([w]), 1.0, 2.0 * math.pi, gamma, sigma_a=sigma_a, sigma_b=sigma_b)[0])

    def moment(n: int) -> float:
        # Below w = 0.2 wp the spectrum is < 1e-300 (exp(-1.25 * 625)); split around the peak.
        pieces = [(0.2, 0.8), (0.8, 1.0), (1.0, 1.3), (1.3, 3.0), (3.0, np.inf)]
        return sum(integrate.quad(lambda w: w**n * s(w), a, b, epsabs=0.0, epsrel=1e-12, limit=400)[0]
                   for a, b in pieces)

    return math.sqrt(moment(2) / moment(0))


def tp_over_tz(gamma: float = DEFAULT_GAMMA, *, sigma_a: float = 0.07, sigma_b: float = 0.09) -> float:
    """Ratio Tp / Tz of a JONSWAP spectrum (dimensionless), from its spectral moments.

    ``Tz = 2 pi sqrt(m0 / m2)`` with ``m0``, ``m2`` integrated by adaptive quadrature (relative
    accuracy ~1e-10) over :func:`vtwin.signals.spectra.jonswap`; cached per (gamma, sigma_a, sigma_b).
    gamma = 1 reproduces the Pierson-Moskowitz closed form :data:`PM_TP_OVER_TZ` = 1.40772.

    Parameters
    ----------
    gamma : float, default 3.3
        Peak-enhancement factor, > 0.
    sigma_a, sigma_b : float
        JONSWAP peak widths below / above the peak.
    """
    if not (np.isfinite(gamma) and gamma > 0):
        raise ScatterError(f"gamma must be a finite number > 0, got {gamma!r}; use 1 for Pierson-Moskowitz")
    return _tp_over_tz_cached(float(gamma), float(sigma_a), float(sigma_b))


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class Scatter:
    """A wave scatter diagram, normalised.

    Attributes
    ----------
    hs_m : (n,) Hs class centres, m
    tp_s : (m,) Tp class centres, s (``tz_s * tp_over_tz(gamma)`` if the table is in Tz)
    probability : (n, m) probability of each (Hs, Tp) class, sums to 1
    hs_edges_m : (n + 1,) Hs class edges, m
    period_kind_original : "tp" or "tz", the period of the source table
    tz_s : (m,) Tz class centres of the source, s, or None for a Tp table
    gamma : JONSWAP peak enhancement of the sea states (and of the Tz -> Tp conversion)
    description, source : text of the file
    path : file it was loaded from ("" if built in memory)
    occurrences : (n, m) the table as given (before normalisation)
    """

    hs_m: np.ndarray
    tp_s: np.ndarray
    probability: np.ndarray
    hs_edges_m: np.ndarray
    period_kind_original: str
    tz_s: np.ndarray | None
    gamma: float
    description: str
    source: str
    path: str = ""
    occurrences: np.ndarray | None = None

    @property
    def marginal_hs(self) -> np.ndarray:
        """(n,) probability of each Hs class."""
        return self.probability.sum(axis=1)

    @property
    def marginal_tp(self) -> np.ndarray:
        """(m,) probability of each period class."""
        return self.probability.sum(axis=0)

    def sea_states(self, *, min_probability: float = 0.0):
        """Cells with probability > ``min_probability``: arrays (hs_m, tp_s, probability), each (k,)."""
        i, j = np.nonzero(self.probability > min_probability)
        return self.hs_m[i], self.tp_s[j], self.probability[i, j]


def _fail(where: str, msg: str):
    raise ScatterError(f"{where}: {msg}")


def _vector(value, where: str, key: str, *, positive: bool = True, allow_zero_first: bool = False) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        _fail(where, f"{key} must be a list of numbers, got {value!r}")
    if arr.ndim != 1 or arr.size == 0:
        _fail(where, f"{key} must be a non-empty flat list of numbers")
    if not np.all(np.isfinite(arr)):
        _fail(where, f"{key} contains a non-finite value; give finite numbers")
    if positive:
        low = arr[1:] if allow_zero_first else arr
        if np.any(low <= 0) or (allow_zero_first and arr[0] < 0):
            _fail(where, f"{key} must be > 0 (got {arr.min():g}); give class centres in SI units")
    d = np.diff(arr)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        _fail(where, f"{key} must be strictly increasing, but entry {k + 1} ({arr[k + 1]:g}) follows "
                     f"{arr[k]:g}; sort the classes (and the table with them)")
    return arr


def _default_edges(c: np.ndarray, where: str) -> np.ndarray:
    if c.size < 2:
        _fail(where, "a single Hs class needs its edges: add hs_edges_m: [lower, upper]")
    mid = 0.5 * (c[1:] + c[:-1])
    lo = max(0.0, c[0] - 0.5 * (c[1] - c[0]))
    hi = c[-1] + 0.5 * (c[-1] - c[-2])
    return np.concatenate([[lo], mid, [hi]])


def _check_stated(where: str, label: str, computed: np.ndarray, stated, n_terms: int):
    st = np.asarray(stated, dtype=float).ravel()
    if st.shape != computed.shape:
        _fail(where, f"{label} has {st.size} entries but the table gives {computed.size}; "
                     "copy one sum per row/column from the source")
    tol = 0.5 + 0.05 * n_terms
    bad = np.nonzero(np.abs(computed - st) > tol)[0]
    if bad.size:
        k = int(bad[0])
        _fail(where, f"{label}[{k}] = {st[k]:g} but the cells sum to {computed[k]:.6g} (tolerance {tol:g}): "
                     "a cell was mistyped; re-check that row/column against the source")


def make_scatter(hs_m, period_s, occurrences, *, period_kind: str = "tp", gamma: float | None = None,
                 description: str = "", source: str = "", hs_edges_m=None, path: str = "",
                 stated_row_sums=None, stated_column_sums=None, stated_total=None,
                 where: str = "scatter") -> Scatter:
    """Validate a table and build a normalised :class:`Scatter` (what :func:`load_scatter` calls).

    Parameters
    ----------
    hs_m : (n,) Hs class centres, m, strictly increasing, > 0
    period_s : (m,) period class centres, s, strictly increasing, > 0 (Tp or Tz, ``period_kind``)
    occurrences : (n, m) occurrences (any unit), >= 0, not all zero
    period_kind : "tp" or "tz"
    gamma : JONSWAP peak enhancement, default :data:`DEFAULT_GAMMA`
    hs_edges_m : optional (n + 1,) class edges, each centre inside its class (default: module doc)
    stated_row_sums, stated_column_sums, stated_total : optional sums printed in the source, checked
    where : prefix of error messages (file name)

    Raises
    ------
    ScatterError
        Non-increasing or non-positive classes, negative or non-finite occurrences, a shape mismatch,
        an all-zero table, a bad ``period_kind`` or ``gamma``, stated sums that do not match.
    """
    if period_kind not in ("tp", "tz"):
        _fail(where, f"period_kind must be 'tp' or 'tz', got {period_kind!r}")
    pkey = f"{period_kind}_s"
    gamma = DEFAULT_GAMMA if gamma is None else gamma
    try:
        gamma = float(gamma)
    except (TypeError, ValueError):
        _fail(where, f"gamma must be a number > 0, got {gamma!r}")
    if not (math.isfinite(gamma) and gamma > 0):
        _fail(where, f"gamma must be a finite number > 0, got {gamma!r}; use 1 for Pierson-Moskowitz")
    hs = _vector(hs_m, where, "hs_m")
    per = _vector(period_s, where, pkey)
    try:
        occ = np.asarray(occurrences, dtype=float)
    except (TypeError, ValueError):
        rows = occurrences if isinstance(occurrences, (list, tuple)) else []
        lens = sorted({len(r) for r in rows if isinstance(r, (list, tuple))})
        _fail(where, f"occurrences must be a table of numbers with {per.size} columns per row "
                     f"(one per {pkey}); rows have lengths {lens}")
    if occ.ndim != 2 or occ.shape != (hs.size, per.size):
        _fail(where, f"occurrences has shape {occ.shape} but must be ({hs.size}, {per.size}): one row per "
                     f"hs_m entry, one column per {pkey} entry")
    if not np.all(np.isfinite(occ)):
        i, j = np.argwhere(~np.isfinite(occ))[0]
        _fail(where, f"occurrences[{i}][{j}] is not finite; give 0 for empty classes")
    if np.any(occ < 0):
        i, j = np.argwhere(occ < 0)[0]
        _fail(where, f"occurrences[{i}][{j}] = {occ[i, j]:g} (Hs {hs[i]:g} m, {period_kind.upper()} "
                     f"{per[j]:g} s) is negative; occurrences must be >= 0")
    total = float(occ.sum())
    if total <= 0:
        _fail(where, "occurrences are all zero; a scatter diagram needs at least one non-zero class")
    if hs_edges_m is None:
        edges = _default_edges(hs, where)
    else:
        edges = _vector(hs_edges_m, where, "hs_edges_m", allow_zero_first=True)
        if edges.size != hs.size + 1:
            _fail(where, f"hs_edges_m has {edges.size} entries but must have len(hs_m) + 1 = {hs.size + 1}")
        out = np.nonzero((hs <= edges[:-1]) | (hs >= edges[1:]))[0]
        if out.size:
            k = int(out[0])
            _fail(where, f"hs_m[{k}] = {hs[k]:g} m is not inside its class [{edges[k]:g}, {edges[k + 1]:g}] "
                         "of hs_edges_m; give the edges in the same order as the centres")
    if stated_row_sums is not None:
        _check_stated(where, "stated_row_sums", occ.sum(axis=1), stated_row_sums, per.size)
    if stated_column_sums is not None:
        _check_stated(where, "stated_column_sums", occ.sum(axis=0), stated_column_sums, hs.size)
    if stated_total is not None:
        _check_stated(where, "stated_total", np.array([total]), [stated_total], occ.size)
    if period_kind == "tz":
        tz, tp = per, per * tp_over_tz(gamma)
    else:
        tz, tp = None, per
    return Scatter(hs_m=hs, tp_s=tp, probability=occ / total, hs_edges_m=edges, period_kind_original=period_kind,
                   tz_s=tz, gamma=gamma, description=str(description), source=str(source), path=str(path),
                   occurrences=occ)


def _scatter_root():
    return resources.files("vtwin") / "data" / "scatter"


def builtin_scatters() -> list[str]:
    """Names of the scatter diagrams shipped in ``vtwin/data/scatter``."""
    root = _scatter_root()
    return sorted(q.name.rsplit(".", 1)[0] for q in root.iterdir() if q.name.endswith((".yaml", ".csv")))


def _resolve(path_or_name) -> Path:
    p = Path(path_or_name)
    if p.suffix.lower() in (".yaml", ".yml", ".csv") or p.exists():
        if not p.exists():
            raise ScatterError(f"{p}: no such file (give a scatter/1 YAML or CSV file, or a built-in name: "
                               f"{', '.join(builtin_scatters())})")
        return p
    root = _scatter_root()
    for ext in (".yaml", ".csv"):
        cand = root / f"{path_or_name}{ext}"
        if cand.is_file():
            return Path(str(cand))
    raise ScatterError(f"{path_or_name!r} is neither a file nor a built-in scatter diagram "
                       f"({', '.join(builtin_scatters())})")


def _load_yaml(p: Path) -> Scatter:
    from vtwin.base.userfile import UserFileError, load_yaml, read_text

    where = str(p)
    try:
        data = load_yaml(read_text(p))
    except UserFileError as exc:
        raise ScatterError(f"{where}: {exc.where}: {exc.message}") from None
    if not isinstance(data, dict):
        _fail(where, "must be a YAML mapping starting with 'schema: scatter/1'")
    if "schema" not in data:
        _fail(where, f"missing 'schema'; add 'schema: {SCHEMA}' as the first line")
    if data["schema"] != SCHEMA:
        _fail(where, f"schema is {data['schema']!r}, this reader understands {SCHEMA!r}")
    unknown = sorted(set(map(str, data)) - set(_REQUIRED) - set(_OPTIONAL))
    if unknown:
        _fail(where, f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_REQUIRED + _OPTIONAL)}")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        _fail(where, f"missing key(s) {', '.join(missing)}")
    kind = data["period_kind"]
    if kind not in ("tp", "tz"):
        _fail(where, f"period_kind must be 'tp' or 'tz', got {kind!r}")
    other = "tz" if kind == "tp" else "tp"
    if f"{kind}_s" not in data:
        _fail(where, f"period_kind is {kind!r} but '{kind}_s' (the period class centres) is missing")
    if f"{other}_s" in data:
        _fail(where, f"period_kind is {kind!r} but the file also has '{other}_s'; give only '{kind}_s'")
    for key in ("description", "source"):
        if not isinstance(data[key], str) or not data[key].strip():
            _fail(where, f"{key} must be a non-empty text")
    return make_scatter(data["hs_m"], data[f"{kind}_s"], data["occurrences"], period_kind=kind,
                        gamma=data.get("gamma"), description=data["description"], source=data["source"],
                        hs_edges_m=data.get("hs_edges_m"), path=where,
                        stated_row_sums=data.get("stated_row_sums"),
                        stated_column_sums=data.get("stated_column_sums"),
                        stated_total=data.get("stated_total"), where=where)


def _load_csv(p: Path) -> Scatter:
    from vtwin.base.userfile import UserFileError, read_text

    where = str(p)
    meta: dict[str, str] = {}
    rows = []
    try:
        text = read_text(p)
    except UserFileError as exc:
        raise ScatterError(f"{p}: {exc.where}: {exc.message}") from None
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            body = s[1:].strip()
            key, sep, val = body.partition(":")
            if sep and key.strip() in _CSV_META:
                meta[key.strip()] = val.strip()
            continue
        rows.append(next(csv.reader(io.StringIO(s))))
    if not rows:
        _fail(where, "no table found; the first non-comment line must be 'hs_m/tp_s,<periods...>'")
    head = [c.strip() for c in rows[0]]
    if head[0] not in ("hs_m/tp_s", "hs_m/tz_s"):
        _fail(where, f"the header's first cell is {head[0]!r}; it must be 'hs_m/tp_s' or 'hs_m/tz_s'")
    kind = head[0][-4:-2]
    try:
        per = [float(c) for c in head[1:]]
        hs = [float(r[0]) for r in rows[1:]]
        occ = [[float(c) for c in r[1:]] for r in rows[1:]]
    except (ValueError, IndexError) as exc:
        raise ScatterError(f"{where}: a cell is not a number ({exc}); use '.' decimals and ',' separators") from None
    if any(len(r) != len(per) for r in occ):
        bad = next(i for i, r in enumerate(occ) if len(r) != len(per))
        _fail(where, f"row {bad + 2} has {len(occ[bad])} occurrences but the header has {len(per)} periods")
    for key in ("description", "source"):
        if not meta.get(key):
            _fail(where, f"missing '# {key}: ...' comment line")
    return make_scatter(hs, per, occ, period_kind=kind, gamma=meta.get("gamma"),
                        description=meta["description"], source=meta["source"], path=where, where=where)


def load_scatter(path_or_name) -> Scatter:
    """Load and validate a scatter diagram (``scatter/1`` YAML or the CSV variant).

    Parameters
    ----------
    path_or_name : str or Path
        A ``.yaml`` / ``.yml`` / ``.csv`` file, or the name of a built-in table
        (:func:`builtin_scatters`, e.g. ``"north_atlantic_iacs34"``).

    Returns
    -------
    Scatter
        Probabilities summing to 1, periods as Tp (converted from Tz with the table's gamma).

    Raises
    ------
    ScatterError
        Unknown name or missing file, invalid YAML, missing or wrong schema, unknown or missing
        keys, and everything :func:`make_scatter` rejects.
    """
    p = _resolve(path_or_name)
    return _load_csv(p) if p.suffix.lower() == ".csv" else _load_yaml(p)


# ----------------------------------------------------------------------------- operability
@dataclass(frozen=True)
class OperabilityResult:
    """Long-term operability against a scatter diagram.

    Attributes
    ----------
    operability_pct : percentage of time (of probability) the operation is within its limit
    fraction : (n, m) operable fraction of each (Hs, Tp) cell, in [0, 1]
    operable : (n, m) bool, cells entirely operable (fraction == 1)
    hs_limit_m : (m,) limiting Hs used for each Tp class (inf: no limit), m
    cell_rule : "uniform" or "centre"
    notes : remarks (limit grid held constant outside its range, Tz converted, ...)
    """

    operability_pct: float
    fraction: np.ndarray
    operable: np.ndarray
    hs_limit_m: np.ndarray
    cell_rule: str
    notes: tuple[str, ...] = field(default_factory=tuple)


def _interp_with_inf(t: np.ndarray, grid: np.ndarray, vals: np.ndarray) -> np.ndarray:
    """Linear interpolation in t, ends held; a segment touching an inf node is inf inside."""
    if grid.size == 1:
        return np.full(t.shape, vals[0])
    tc = np.clip(t, grid[0], grid[-1])
    k = np.clip(np.searchsorted(grid, tc, side="right") - 1, 0, grid.size - 2)
    w = (tc - grid[k]) / (grid[k + 1] - grid[k])
    a, b = vals[k], vals[k + 1]
    with np.errstate(invalid="ignore"):
        lin = (1.0 - w) * np.where(np.isinf(a), 0.0, a) + w * np.where(np.isinf(b), 0.0, b)
    lin = np.where(np.isinf(a) | np.isinf(b), np.inf, lin)
    return np.where(w == 0.0, a, np.where(w == 1.0, b, lin))


def _limit_values(scatter: Scatter, limiting_hs, notes: list[str]) -> np.ndarray:
    tp = scatter.tp_s
    if callable(limiting_hs):
        out = np.empty(tp.size)
        for j, t in enumerate(tp):
            v = limiting_hs(float(t))
            try:
                out[j] = np.inf if v is None else float(v)
            except (TypeError, ValueError):
                raise ScatterError(f"limiting_hs({t:g}) returned {v!r}; it must return a number in m, "
                                   "None or inf for no limit") from None
        where = "limiting_hs(Tp)"
    else:
        try:
            grid, vals = limiting_hs
        except (TypeError, ValueError):
            raise ScatterError("limiting_hs must be a callable Tp_s -> Hs_m or a pair (tp_grid_s, hs_limit_m)") \
                from None
        vals = np.array([np.inf if v is None else v for v in np.ravel(np.asarray(vals, dtype=object))],
                        dtype=float)
        grid = _vector(grid, "limiting_hs", "tp_grid_s")
        if vals.shape != grid.shape:
            raise ScatterError(f"limiting_hs: hs_limit_m has {vals.size} values but tp_grid_s has {grid.size}; "
                               "give one limit per grid period")
        if np.any(np.isnan(vals)):
            raise ScatterError("limiting_hs: hs_limit_m contains NaN; use inf for 'no limit' and 0 for "
                               "'never operable'")
        out = _interp_with_inf(tp, grid, vals)
        outside = (tp < grid[0]) | (tp > grid[-1])
        if np.any(outside):
            notes.append(f"{int(outside.sum())} of {tp.size} Tp classes ({tp[outside].min():.3g}-"
                         f"{tp[outside].max():.3g} s) lie outside the limit's Tp grid [{grid[0]:g}, {grid[-1]:g}] s: "
                         "the end values of the limit are held there")
        where = "limiting_hs"
    if np.any(np.isnan(out)):
        raise ScatterError(f"{where} gave NaN; use inf (or None) for 'no limit' and 0 for 'never operable'")
    if np.any(out < 0):
        raise ScatterError(f"{where} gave a negative Hs ({out.min():g} m); limits are >= 0 m")
    return out


def operability_pct(scatter: Scatter, limiting_hs, *, cell_rule: str = "uniform") -> OperabilityResult:
    """Percentage of time an operation is possible, against a scatter diagram.

    Parameters
    ----------
    scatter : Scatter
    limiting_hs : callable or (tp_grid_s, hs_limit_m)
        Limiting significant wave height as a function of Tp: a callable ``f(tp_s) -> hs_m`` (None or
        inf: no limit), or arrays on a strictly increasing Tp grid, interpolated linearly in Tp
        (an interval next to an inf node is inf inside; outside the grid the end values are held and
        a note says so).  Evaluated at each Tp class centre.
    cell_rule : {"uniform", "centre"}
        "uniform": the Hs of a class is uniform between its edges, the cell counts the fraction below
        the limit; "centre": the cell counts fully if its Hs centre is <= the limit.

    Returns
    -------
    OperabilityResult
    """
    if cell_rule not in ("uniform", "centre"):
        raise ScatterError(f"cell_rule must be 'uniform' or 'centre', got {cell_rule!r}")
    notes: list[str] = []
    lim = _limit_values(scatter, limiting_hs, notes)
    if scatter.period_kind_original == "tz":
        notes.append(f"table in Tz: limits evaluated at Tp = {tp_over_tz(scatter.gamma):.4f} Tz "
                     f"(JONSWAP gamma {scatter.gamma:g})")
    lo = scatter.hs_edges_m[:-1, None]
    hi = scatter.hs_edges_m[1:, None]
    L = lim[None, :]
    if cell_rule == "uniform":
        with np.errstate(invalid="ignore"):
            frac = np.clip((L - lo) / (hi - lo), 0.0, 1.0)
        frac = np.where(np.isinf(L), 1.0, frac)
    else:
        frac = (scatter.hs_m[:, None] <= L).astype(float)
    pct = 100.0 * float(np.sum(scatter.probability * frac))
    return OperabilityResult(operability_pct=pct, fraction=frac, operable=frac >= 1.0, hs_limit_m=lim,
                             cell_rule=cell_rule, notes=tuple(notes))


def per_heading_operability(scatter: Scatter, tp_grid_s, hs_limit_m_by_heading, *,
                            cell_rule: str = "uniform") -> np.ndarray:
    """Operability (%) per heading from one limiting-Hs curve per heading.

    Parameters
    ----------
    scatter : Scatter
    tp_grid_s : (n_tp,) strictly increasing Tp grid, s
    hs_limit_m_by_heading : (n_heading, n_tp) limiting Hs, m (inf: no limit), one row per heading
    cell_rule : as :func:`operability_pct`

    Returns
    -------
    numpy.ndarray
        (n_heading,) operability in %.
    """
    lim = np.asarray(hs_limit_m_by_heading, dtype=float)
    grid = np.asarray(tp_grid_s, dtype=float)
    if lim.ndim != 2 or lim.shape[1] != grid.size:
        raise ScatterError(f"hs_limit_m_by_heading has shape {lim.shape}; it must be (n_heading, {grid.size}): "
                           "one row per heading, one column per tp_grid_s entry")
    return np.array([operability_pct(scatter, (grid, row), cell_rule=cell_rule).operability_pct for row in lim])


def plot_operability(path, headings_deg, operability_pct_by_mode: dict, *, title: str | None = None,
                     kind: str = "polar") -> Path:
    """Operability per heading, one curve (or bar group) per operation mode, as a PNG.

    Parameters
    ----------
    path : file to write (parents created)
    headings_deg : (n,) relative wave headings, deg (waves going towards, from the bow towards port;
        180 = head seas).  The polar plot draws 180 at the top, 90 (waves from starboard) on the right,
        as :func:`vtwin.ops.operability.polar_plot`.
    operability_pct_by_mode : mode -> (n,) operability, %
    title : plot title
    kind : {"polar", "bar"}

    Returns
    -------
    pathlib.Path of the PNG written
    """
    if kind not in ("polar", "bar"):
        raise ScatterError(f"kind must be 'polar' or 'bar', got {kind!r}")
    h = np.asarray(headings_deg, dtype=float)
    series = {}
    for mode, vals in operability_pct_by_mode.items():
        v = np.asarray(vals, dtype=float)
        if v.shape != h.shape:
            raise ScatterError(f"operability of mode {mode!r} has shape {v.shape}, headings_deg has {h.shape}")
        series[str(mode)] = v
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cmap = plt.get_cmap("tab10")
    if kind == "polar":
        order = np.argsort(np.mod(h, 360.0))
        th = np.radians(np.mod(h[order], 360.0))
        closed = h.size > 2 and abs(np.mod(h.max() - h.min() + 360.0 / h.size, 360.0)) < 1e-6
        fig = plt.figure(figsize=(8.0, 7.0))
        ax = fig.add_subplot(projection="polar")
        ax.set_theta_zero_location("S")
        ax.set_theta_direction(1)
        for i, (mode, v) in enumerate(series.items()):
            vv = v[order]
            tt, yy = (np.append(th, th[0]), np.append(vv, vv[0])) if closed else (th, vv)
            ax.plot(tt, yy, "-", marker="o", ms=3, lw=1.5, color=cmap(i % 10), label=mode)
        ax.set_rlim(0, 100)
        ax.set_thetagrids(np.arange(0, 360, 30))
        ax.set_rlabel_position(202.5)
        fig.text(0.01, 0.01, "angle: wave heading, going towards (deg); 180 = head seas (top), 90 = waves from "
                             "starboard (right); radius: operability (%)", fontsize=7, va="bottom")
    else:
        fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * h.size * max(len(series), 1)), 4.5))
        x = np.arange(h.size)
        width = 0.8 / max(len(series), 1)
        for i, (mode, v) in enumerate(series.items()):
            ax.bar(x + (i - (len(series) - 1) / 2) * width, v, width, color=cmap(i % 10), label=mode)
        ax.set_xticks(x, [f"{d:g}" for d in h])
        ax.set_xlabel("wave heading, going towards (deg; 180 = head seas)")
        ax.set_ylabel("operability (%)")
        ax.set_ylim(0, 100)
        ax.grid(axis="y", alpha=0.4)
    ax.set_title(title or "Operability per heading", pad=18, fontsize=10)
    ax.legend(loc="upper right", bbox_to_anchor=(1.32, 1.08) if kind == "polar" else None, fontsize=8)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
