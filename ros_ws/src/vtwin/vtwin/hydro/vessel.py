"""The vessel file (``schema: vessel/1``): loading, validation, frozen core types.

A vessel file describes one vessel in one loading condition; its public
contract is ``docs/vessel_file.md``.  :func:`load_vessel` validates it and
returns a :class:`Vessel`; any defect raises :class:`VesselFileError` naming the
key path and what was expected (value, unit, range), never a traceback.

Body frame (``docs/conventions.md``): x forward from the aft perpendicular,
y to port from the centreline, z up from the baseline, metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from vtwin import DOF_NAMES
from vtwin.base.errors import VesselFileError

SCHEMA = "vessel/1"


# ----------------------------------------------------------------------------- types
@dataclass(frozen=True)
class Environment:
    water_density: float  # kg/m^3
    gravity: float  # m/s^2
    water_depth: float  # m, inf for deep water


@dataclass(frozen=True)
class OffsetsHull:
    stations_x: np.ndarray  # (ns,) m from AP, increasing
    waterlines_z: np.ndarray  # (nw,) m from baseline, increasing
    half_breadths: np.ndarray  # (ns, nw) m


@dataclass(frozen=True)
class BoxHull:
    length: float
    breadth: float
    depth: float
    bilge_radius: float


@dataclass(frozen=True)
class MeshFileHull:
    path: Path


@dataclass(frozen=True)
class Loading:
    draft_aft: float  # m at the aft perpendicular (x = 0)
    draft_fwd: float  # m at the forward perpendicular (x = lpp)
    displacement: float | None  # kg, as stated in the file (checked against the hull)
    cog: np.ndarray  # (3,) m, body frame
    radii_of_gyration: np.ndarray  # (3,) m: kxx, kyy, kzz about the CoG
    free_dofs: tuple[str, ...]


@dataclass(frozen=True)
class Damping:
    """Extra (viscous) damping not in potential flow.

    ``linear_fraction_critical`` maps DOF name to a fraction of critical damping
    (b_cr = 2 sqrt((M + A) C), ``000_...`` Eq. 5); ``roll_quadratic`` is B2 in
    B2 * phidot * |phidot|, N m s^2/rad^2; ``quadratic`` the same per DOF.
    """

    linear_fraction_critical: dict = field(default_factory=dict)
    quadratic: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Spring:
    attach: np.ndarray  # (3,) m, body frame
    direction: np.ndarray  # (3,) unit vector
    stiffness: float  # N/m


@dataclass(frozen=True)
class Mooring:
    springs: tuple[Spring, ...] = ()
    surge: float = 0.0  # N/m
    sway: float = 0.0  # N/m
    yaw: float = 0.0  # N m/rad


@dataclass(frozen=True)
class Well:
    name: str
    center: np.ndarray  # (2,) m: x, y in the body frame
    size: np.ndarray  # (2,) m: lx, ly
    open_bottom: bool
    # restricted opening to the sea (legs retracted: the spudcan plugs the well bottom), m^2;
    # None = fully open.  Used by the time-domain well-fluid model (wells="dynamic").
    opening_area_m2: float | None = None
    discharge_coefficient: float = 0.6  # of the restricted opening (sharp-edged orifice)
    column_added_length_m: float | None = None  # piston-mode added length; None: 0.41 sqrt(area)


@dataclass(frozen=True)
class Leg:
    """One leg of a jack-up (``legs.positions_m``): its centre in the body frame (x, y), m."""

    name: str
    center: np.ndarray  # (2,) m


@dataclass(frozen=True)
class Legs:
    """The leg-spudcan system of a jack-up (``legs:`` block; ``docs/vessel_file.md``).

    Attributes
    ----------
    legs : the legs (name, centre)
    length_m : leg length, m (informational; it must exceed ``site_water_depth_m`` minus the draught,
        checked on load)
    site_water_depth_m : water depth at the installation site, m: the spudcan tip is lowered to it
        at touchdown (``h`` of the impact estimate is measured from the CoG down to it)
    k_h_N_m, k_v_N_m : comprehensive lateral and vertical stiffness of one leg system at the
        spudcan (leg bending, jacking system, spudcan-seabed), N/m
    """

    legs: tuple
    length_m: float
    site_water_depth_m: float
    k_h_N_m: float
    k_v_N_m: float


@dataclass(frozen=True)
class HydroSettings:
    """How the hydrodynamic database is built (``hydrodynamics:`` block)."""

    omega: np.ndarray  # rad/s
    wave_directions: np.ndarray  # rad, going-towards, 0..pi for symmetric hulls
    panel_size: float  # m, target panel edge length
    database: Path | None  # explicit database file, else the built-in cache
    symmetric: bool
    database_origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # body frame, m
    # settings the file left out and vtwin.hydro.bem_settings chose from the hull ("omega", "panel_size"),
    # and how (notes); vtwin.hydro.model may still widen an automatic grid to the natural frequencies
    auto: tuple = ()
    notes: tuple = ()


@dataclass(frozen=True)
class Vessel:
    name: str
    description: str
    source: str
    environment: Environment
    hull: OffsetsHull | BoxHull | MeshFileHull
    loading: Loading
    damping: Damping
    mooring: Mooring
    wells: tuple[Well, ...]
    points: dict  # name -> (3,) array, body frame
    hydro: HydroSettings
    lpp: float  # m, length between perpendiculars (FP at x = lpp)
    depth: float  # m, baseline to deck (top of hull geometry)
    path: Path | None = None
    text: str = ""  # the YAML as read (published as /vessel/description later)
    # how the time-domain twin runs this vessel unless told otherwise (``simulation:`` block):
    # {"nonlinear": bool, "wells": "static" | "dynamic"}; empty = the SimulationOptions defaults
    simulation: dict = field(default_factory=dict)
    # recorded-minus-true time of a sensor's stamps (``sensors.time_offsets_s``), s: the channel
    # reports at t what happened at t - offset.  Keys: a point name (its IMU) or "pose".
    sensor_time_offsets: dict = field(default_factory=dict)
    # jack-up legs (``legs:`` block), None for a vessel without legs
    legs: Legs | None = None
    # points whose clearance above the water is watched (``clearance_points:``): deck edges, sponson
    # edges; name -> (3,) body frame, m.  Each leg adds ``leg_<name>`` at its centre on the deck.
    clearance_points: dict = field(default_factory=dict)
    # a change of the roll restoring above a heel that the hull geometry does not hold (``restoring:``
    # block: deck cargo, bulwarks, a knuckle): {"roll_knuckle_rad": phi_k, "roll_stiffening": s}, the
    # moment -s C44 sign(phi) (|phi| - phi_k) added above phi_k (C44 the linear roll restoring)
    restoring: dict = field(default_factory=dict)

    @property
    def watch_points(self) -> dict:
        """Points of the relative wave elevation: ``clearance_points`` and one ``leg_<name>`` per leg
        (leg centre at deck height); name -> (3,) body frame, m."""
        out = dict(self.clearance_points)
        if self.legs is not None:
            for leg in self.legs.legs:
                out[f"leg_{leg.name}"] = np.array([leg.center[0], leg.center[1], self.depth])
        return out

    @property
    def mean_draft(self) -> float:
        return 0.5 * (self.loading.draft_aft + self.loading.draft_fwd)

    @property
    def trim_angle(self) -> float:
        """Static trim, rad, positive bow down (REP 103 pitch)."""
        return math.atan2(self.loading.draft_fwd - self.loading.draft_aft, self.lpp)

    def equilibrium_transform(self):
        """(R, t) mapping body-frame points to the earth frame at rest: r_e = R r_b + t.

        Earth frame: origin in the mean free surface vertically below/above the
        body-frame origin at rest, z up.  The hull is rotated by the static
        trim about the aft perpendicular at the waterline.
        """
        th = self.trim_angle
        c, s = math.cos(th), math.sin(th)
        rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        pivot = np.array([0.0, 0.0, self.loading.draft_aft])
        return rot, -rot @ pivot

    def with_changes(self, **kwargs) -> "Vessel":
        from dataclasses import replace
        return replace(self, **kwargs)


# ----------------------------------------------------------------------------- validation helpers
class _Reader:
    def __init__(self, source):
        self.source = source

    def fail(self, path, msg):
        raise VesselFileError(self.source, path, msg)

    def mapping(self, d, path, *, required=True):
        if d is None and not required:
            return {}
        if not isinstance(d, dict):
            self.fail(path, f"expected a mapping, got {type(d).__name__}")
        return d

    def key(self, d, key, path, *, required=True, default=None):
        if key in d:
            return d[key]
        if required:
            self.fail(f"{path}.{key}" if path else key, "is required")
        return default

    def number(self, value, path, *, unit, lo=None, hi=None, lo_open=False, allow_inf=False):
        if isinstance(value, str):
            # PyYAML (YAML 1.1) reads exponents without a sign, such as 1.5e5, as strings
            try:
                value = float(value.strip().replace(".inf", "inf"))
            except ValueError:
                self.fail(path, f"expected a number in {unit}, got {value!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(path, f"expected a number in {unit}, got {value!r}")
        value = float(value)
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            self.fail(path, f"expected a finite number in {unit}, got {value}")
        rng = f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        if lo is not None and (value < lo or (lo_open and value == lo)):
            self.fail(path, f"{value:g} {unit} is out of range {rng} {unit}")
        if hi is not None and value > hi:
            self.fail(path, f"{value:g} {unit} is out of range {rng} {unit}")
        return value

    def vector(self, value, path, n, *, unit, lo=None, hi=None):
        if not isinstance(value, (list, tuple)) or len(value) != n:
            self.fail(path, f"expected a list of {n} numbers in {unit}, got {value!r}")
        return np.array([self.number(v, f"{path}[{i}]", unit=unit, lo=lo, hi=hi)
                         for i, v in enumerate(value)])

    def array(self, value, path, *, unit, ndim, lo=None):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self.fail(path, f"expected a {'table' if ndim == 2 else 'list'} of numbers in {unit}")
        if arr.ndim != ndim:
            self.fail(path, f"expected a {ndim}-dimensional array of numbers in {unit}, "
                            f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            self.fail(path, f"contains non-finite values; expected numbers in {unit}")
        if lo is not None and np.any(arr < lo):
            bad = np.argwhere(arr < lo)[0]
            self.fail(f"{path}{''.join(f'[{i}]' for i in bad)}", f"must be >= {lo} {unit}")
        return arr


def _unknown_keys(r, d, allowed, path):
    extra = sorted(set(d) - set(allowed))
    if extra:
        r.fail(f"{path}.{extra[0]}" if path else extra[0],
               f"unknown key; allowed here: {', '.join(sorted(allowed))}")


# ----------------------------------------------------------------------------- sections
def _environment(r, d):
    d = r.mapping(r.key(d, "environment", ""), "environment")
    _unknown_keys(r, d, {"water_density_kg_m3", "gravity_m_s2", "water_depth_m"}, "environment")
    rho = r.number(r.key(d, "water_density_kg_m3", "environment"), "environment.water_density_kg_m3",
                   unit="kg/m^3", lo=900, hi=1100)
    g = r.number(r.key(d, "gravity_m_s2", "environment"), "environment.gravity_m_s2",
                 unit="m/s^2", lo=9.7, hi=9.9)
    h = r.number(r.key(d, "water_depth_m", "environment"), "environment.water_depth_m",
                 unit="m (or .inf for deep water)", lo=0, lo_open=True, allow_inf=True)
    return Environment(rho, g, h)


def _hull(r, d, base: Path | None):
    d = r.mapping(r.key(d, "hull", ""), "hull")
    kinds = [k for k in ("offsets", "box", "mesh_file") if k in d]
    if len(kinds) != 1:
        r.fail("hull", f"needs exactly one of offsets, box, mesh_file; found {kinds or 'none'}")
    _unknown_keys(r, d, {"offsets", "box", "mesh_file", "length_between_perpendiculars_m",
                         "depth_m"}, "hull")
    kind = kinds[0]
    lpp = d.get("length_between_perpendiculars_m")
    depth = d.get("depth_m")
    if kind == "offsets":
        o = r.mapping(d["offsets"], "hull.offsets")
        _unknown_keys(r, o, {"stations_x_m", "waterlines_z_m", "half_breadths_m"}, "hull.offsets")
        xs = r.array(r.key(o, "stations_x_m", "hull.offsets"), "hull.offsets.stations_x_m",
                     unit="m", ndim=1)
        zs = r.array(r.key(o, "waterlines_z_m", "hull.offsets"), "hull.offsets.waterlines_z_m",
                     unit="m", ndim=1)
        hb = r.array(r.key(o, "half_breadths_m", "hull.offsets"), "hull.offsets.half_breadths_m",
                     unit="m", ndim=2, lo=0.0)
        for name, a in (("stations_x_m", xs), ("waterlines_z_m", zs)):
            if a.size < 2 or np.any(np.diff(a) <= 0):
                r.fail(f"hull.offsets.{name}", "must hold at least two strictly increasing values (m)")
        if hb.shape != (xs.size, zs.size):
            r.fail("hull.offsets.half_breadths_m",
                   f"shape {hb.shape} does not match (len(stations_x_m), len(waterlines_z_m)) = "
                   f"({xs.size}, {zs.size}); one row per station, one column per waterline")
        if abs(zs[0]) > 1e-9:
            r.fail("hull.offsets.waterlines_z_m[0]", "the first waterline must be the baseline, z = 0 m")
        hull = OffsetsHull(xs, zs, hb)
        lpp = r.number(lpp, "hull.length_between_perpendiculars_m", unit="m", lo=0,
                       lo_open=True) if lpp is not None else float(xs[-1])
        depth = float(zs[-1])
    elif kind == "box":
        b = r.mapping(d["box"], "hull.box")
        _unknown_keys(r, b, {"length_m", "breadth_m", "depth_m", "bilge_radius_m"}, "hull.box")
        vals = {k: r.number(r.key(b, k, "hull.box"), f"hull.box.{k}", unit="m", lo=0, lo_open=True)
                for k in ("length_m", "breadth_m", "depth_m")}
        rb = r.number(r.key(b, "bilge_radius_m", "hull.box"), "hull.box.bilge_radius_m", unit="m",
                      lo=0, hi=min(vals["breadth_m"] / 2, vals["depth_m"]))
        hull = BoxHull(vals["length_m"], vals["breadth_m"], vals["depth_m"], rb)
        lpp = vals["length_m"] if lpp is None else r.number(
            lpp, "hull.length_between_perpendiculars_m", unit="m", lo=0, lo_open=True)
        depth = vals["depth_m"]
    else:
        p = r.key(d, "mesh_file", "hull")
        if not isinstance(p, str):
            r.fail("hull.mesh_file", "expected a file path (relative to the vessel file)")
        path = (base / p) if base is not None and not Path(p).is_absolute() else Path(p)
        if not path.exists():
            r.fail("hull.mesh_file", f"file {path} does not exist")
        hull = MeshFileHull(path)
        if lpp is None:
            r.fail("hull.length_between_perpendiculars_m", "is required with mesh_file (m)")
        lpp = r.number(lpp, "hull.length_between_perpendiculars_m", unit="m", lo=0, lo_open=True)
        if depth is None:
            r.fail("hull.depth_m", "is required with mesh_file (m, baseline to deck)")
        depth = r.number(depth, "hull.depth_m", unit="m", lo=0, lo_open=True)
    return hull, float(lpp), float(depth)


def _loading(r, d, depth):
    d = r.mapping(r.key(d, "loading", ""), "loading")
    _unknown_keys(r, d, {"draft_m", "draft_aft_m", "draft_fwd_m", "displacement_t", "cog_m",
                         "radii_of_gyration_m", "free_dofs"}, "loading")
    if "draft_m" in d:
        if "draft_aft_m" in d or "draft_fwd_m" in d:
            r.fail("loading.draft_m", "give either draft_m or draft_aft_m/draft_fwd_m, not both")
        ta = tf = r.number(d["draft_m"], "loading.draft_m", unit="m", lo=0, hi=depth, lo_open=True)
    elif "draft_aft_m" in d and "draft_fwd_m" in d:
        ta = r.number(d["draft_aft_m"], "loading.draft_aft_m", unit="m", lo=0, hi=depth, lo_open=True)
        tf = r.number(d["draft_fwd_m"], "loading.draft_fwd_m", unit="m", lo=0, hi=depth, lo_open=True)
    else:
        r.fail("loading.draft_m", "is required (m), or both draft_aft_m and draft_fwd_m")
    disp = d.get("displacement_t")
    if disp is not None:
        disp = 1000.0 * r.number(disp, "loading.displacement_t", unit="t", lo=0, lo_open=True)
    cog = r.vector(r.key(d, "cog_m", "loading"), "loading.cog_m", 3, unit="m")
    rog = r.vector(r.key(d, "radii_of_gyration_m", "loading"), "loading.radii_of_gyration_m", 3,
                   unit="m", lo=0)
    if np.any(rog <= 0):
        r.fail("loading.radii_of_gyration_m", "kxx, kyy, kzz must be > 0 m")
    free = d.get("free_dofs", list(DOF_NAMES))
    if not isinstance(free, list) or not free:
        r.fail("loading.free_dofs", f"expected a non-empty list drawn from {list(DOF_NAMES)}")
    for i, name in enumerate(free):
        if name not in DOF_NAMES:
            r.fail(f"loading.free_dofs[{i}]", f"unknown DOF {name!r}; use {list(DOF_NAMES)}")
    free = tuple(n for n in DOF_NAMES if n in free)
    return Loading(ta, tf, disp, cog, rog, free)


def _damping(r, d):
    d = r.mapping(d.get("damping"), "damping", required=False)
    _unknown_keys(r, d, {"roll_linear_fraction_critical", "roll_quadratic_N_m_s2_rad2",
                         "linear_fraction_critical", "quadratic"}, "damping")
    lin, quad = {}, {}
    if "roll_linear_fraction_critical" in d:
        lin["roll"] = r.number(d["roll_linear_fraction_critical"], "damping.roll_linear_fraction_critical",
                               unit="(fraction of critical)", lo=0, hi=1)
    if "roll_quadratic_N_m_s2_rad2" in d:
        quad["roll"] = r.number(d["roll_quadratic_N_m_s2_rad2"], "damping.roll_quadratic_N_m_s2_rad2",
                                unit="N m s^2/rad^2", lo=0)
    for block, target, unit, hi in (("linear_fraction_critical", lin, "(fraction of critical)", 1),
                                    ("quadratic", quad, "N s^2/m^2 or N m s^2/rad^2", None)):
        sub = r.mapping(d.get(block), f"damping.{block}", required=False)
        for k, v in sub.items():
            if k not in DOF_NAMES:
                r.fail(f"damping.{block}.{k}", f"unknown DOF; use {list(DOF_NAMES)}")
            if k in target:
                r.fail(f"damping.{block}.{k}", "roll is already given by the roll_* key")
            target[k] = r.number(v, f"damping.{block}.{k}", unit=unit, lo=0, hi=hi)
    return Damping(lin, quad)


def _mooring(r, d):
    d = r.mapping(d.get("mooring"), "mooring", required=False)
    _unknown_keys(r, d, {"springs", "horizontal_stiffness", "description"}, "mooring")
    springs = []
    for i, s in enumerate(d.get("springs", []) or []):
        p = f"mooring.springs[{i}]"
        s = r.mapping(s, p)
        _unknown_keys(r, s, {"attach_m", "direction", "stiffness_N_m"}, p)
        a = r.vector(r.key(s, "attach_m", p), f"{p}.attach_m", 3, unit="m")
        u = r.vector(r.key(s, "direction", p), f"{p}.direction", 3, unit="(unit vector)")
        n = np.linalg.norm(u)
        if n < 1e-9:
            r.fail(f"{p}.direction", "must be a non-zero vector")
        k = r.number(r.key(s, "stiffness_N_m", p), f"{p}.stiffness_N_m", unit="N/m", lo=0)
        springs.append(Spring(a, u / n, k))
    hs = r.mapping(d.get("horizontal_stiffness"), "mooring.horizontal_stiffness", required=False)
    _unknown_keys(r, hs, {"surge_N_m", "sway_N_m", "yaw_N_m_rad"}, "mooring.horizontal_stiffness")
    vals = {k: r.number(hs.get(k, 0.0), f"mooring.horizontal_stiffness.{k}",
                        unit="N/m" if k != "yaw_N_m_rad" else "N m/rad", lo=0)
            for k in ("surge_N_m", "sway_N_m", "yaw_N_m_rad")}
    return Mooring(tuple(springs), vals["surge_N_m"], vals["sway_N_m"], vals["yaw_N_m_rad"])


def _wells(r, d):
    items = d.get("wells", []) or []
    if not isinstance(items, list):
        r.fail("wells", "expected a list of wells")
    wells = []
    for i, w in enumerate(items):
        p = f"wells[{i}]"
        w = r.mapping(w, p)
        _unknown_keys(r, w, {"name", "center_m", "size_m", "open_bottom", "opening_area_m2",
                             "discharge_coefficient", "column_added_length_m"}, p)
        c = r.vector(r.key(w, "center_m", p), f"{p}.center_m", 2, unit="m")
        s = r.vector(r.key(w, "size_m", p), f"{p}.size_m", 2, unit="m", lo=0)
        if np.any(s <= 0):
            r.fail(f"{p}.size_m", "lx and ly must be > 0 m")
        ob = r.key(w, "open_bottom", p)
        if not isinstance(ob, bool):
            r.fail(f"{p}.open_bottom", f"expected true or false, got {ob!r}")
        extra = {}
        if "opening_area_m2" in w:
            if not ob:
                r.fail(f"{p}.opening_area_m2", "only applies to a well with open_bottom: true")
            extra["opening_area_m2"] = r.number(w["opening_area_m2"], f"{p}.opening_area_m2", unit="m^2",
                                                lo=0, lo_open=True, hi=float(s[0] * s[1]))
        if "discharge_coefficient" in w:
            extra["discharge_coefficient"] = r.number(w["discharge_coefficient"], f"{p}.discharge_coefficient",
                                                      unit="(-)", lo=0, lo_open=True, hi=1)
        if "column_added_length_m" in w:
            extra["column_added_length_m"] = r.number(w["column_added_length_m"], f"{p}.column_added_length_m",
                                                      unit="m", lo=0)
        wells.append(Well(str(w.get("name", f"well{i}")), c, s, ob, **extra))
    return tuple(wells)


def _points(r, d):
    pts = r.mapping(d.get("points"), "points", required=False)
    out = {}
    for name, v in pts.items():
        if not isinstance(name, str) or not name.replace("_", "").isalnum():
            r.fail(f"points.{name}", "point names must be letters, digits and underscores "
                                     "(they become ROS topic names)")
        out[name] = r.vector(v, f"points.{name}", 3, unit="m")
    return out


def _point_name(r, name, path):
    if not isinstance(name, str) or not name.replace("_", "").isalnum():
        r.fail(path, "names must be letters, digits and underscores (they become ROS topic names)")


def _legs(r, d):
    if d.get("legs") is None:
        return None
    g = r.mapping(d.get("legs"), "legs")
    _unknown_keys(r, g, {"description", "positions_m", "length_m", "site_water_depth_m", "k_h_N_m", "k_v_N_m"},
                  "legs")
    pos = r.mapping(r.key(g, "positions_m", "legs"), "legs.positions_m")
    if not pos:
        r.fail("legs.positions_m", "give at least one leg: name: [x, y] (m, body frame)")
    legs = []
    for name, v in pos.items():
        _point_name(r, name, f"legs.positions_m.{name}")
        legs.append(Leg(str(name), r.vector(v, f"legs.positions_m.{name}", 2, unit="m")))
    length = r.number(r.key(g, "length_m", "legs"), "legs.length_m", unit="m", lo=0, lo_open=True)
    site = r.number(r.key(g, "site_water_depth_m", "legs"), "legs.site_water_depth_m", unit="m", lo=0,
                    lo_open=True)
    kh = r.number(r.key(g, "k_h_N_m", "legs"), "legs.k_h_N_m", unit="N/m", lo=0, lo_open=True)
    kv = r.number(r.key(g, "k_v_N_m", "legs"), "legs.k_v_N_m", unit="N/m", lo=0, lo_open=True)
    return Legs(tuple(legs), length, site, kh, kv)


def _clearance_points(r, d, legs):
    pts = r.mapping(d.get("clearance_points"), "clearance_points", required=False)
    taken = set((d.get("points") or {}).keys())
    leg_names = {f"leg_{leg.name}" for leg in legs.legs} if legs is not None else set()
    out = {}
    for name, v in pts.items():
        _point_name(r, name, f"clearance_points.{name}")
        if name in taken or name in leg_names:
            r.fail(f"clearance_points.{name}", "name already used by a point or a leg (leg_<name>): rename it")
        out[name] = r.vector(v, f"clearance_points.{name}", 3, unit="m")
    return out


def _simulation(r, d):
    s = r.mapping(d.get("simulation"), "simulation", required=False)
    _unknown_keys(r, s, {"nonlinear", "wells"}, "simulation")
    out = {}
    if "nonlinear" in s:
        if not isinstance(s["nonlinear"], bool):
            r.fail("simulation.nonlinear", f"expected true or false, got {s['nonlinear']!r}")
        out["nonlinear"] = s["nonlinear"]
    if "wells" in s:
        if s["wells"] not in ("static", "dynamic"):
            r.fail("simulation.wells", f"expected 'static' or 'dynamic', got {s['wells']!r}")
        out["wells"] = s["wells"]
    return out


def _restoring(r, d):
    s = r.mapping(d.get("restoring"), "restoring", required=False)
    _unknown_keys(r, s, {"roll_knuckle_deg", "roll_stiffening_above_knuckle"}, "restoring")
    if not s:
        return {}
    if ("roll_knuckle_deg" in s) != ("roll_stiffening_above_knuckle" in s):
        r.fail("restoring", "give both roll_knuckle_deg and roll_stiffening_above_knuckle (or neither)")
    return {"roll_knuckle_rad": math.radians(r.number(s["roll_knuckle_deg"], "restoring.roll_knuckle_deg", unit="deg",
                                                      lo=0.0, hi=60.0)),
            "roll_stiffening": r.number(s["roll_stiffening_above_knuckle"], "restoring.roll_stiffening_above_knuckle",
                                        unit="fraction of the linear roll restoring", lo=-0.9, hi=10.0)}


def _sensors(r, d):
    s = r.mapping(d.get("sensors"), "sensors", required=False)
    _unknown_keys(r, s, {"time_offsets_s"}, "sensors")
    offs = r.mapping(s.get("time_offsets_s"), "sensors.time_offsets_s", required=False)
    pts = set((d.get("points") or {}).keys()) | {"pose"}
    out = {}
    for k, v in offs.items():
        if k not in pts:
            r.fail(f"sensors.time_offsets_s.{k}", f"not a point of this file nor 'pose' (known: {', '.join(sorted(pts))})")
        out[str(k)] = r.number(v, f"sensors.time_offsets_s.{k}", unit="s", lo=-60, hi=60)
    return out


def hull_extent(hull, lpp, draft) -> tuple[float, float, float]:
    """(length, breadth, mean draft) of the wetted hull, m, for the default BEM settings."""
    if isinstance(hull, BoxHull):
        return hull.length, hull.breadth, draft
    if isinstance(hull, OffsetsHull):
        below = hull.waterlines_z <= draft + 1e-9
        cols = hull.half_breadths[:, below] if np.any(below) else hull.half_breadths[:, :1]
        wet = np.max(cols, axis=1) > 0
        xs = hull.stations_x[wet] if np.count_nonzero(wet) >= 2 else hull.stations_x
        return float(xs[-1] - xs[0]), 2.0 * float(np.max(hull.half_breadths)), draft
    import capytaine as cpt  # a mesh file: its bounding box (lazily: capytaine is slow to import)

    v = np.asarray(cpt.load_mesh(str(hull.path)).vertices)
    ext = v.max(axis=0) - v.min(axis=0)
    return float(ext[0] or lpp), float(ext[1]), draft


def _hydro(r, d, base, hull, lpp, draft, env):
    h = r.mapping(d.get("hydrodynamics"), "hydrodynamics", required=False)
    _unknown_keys(r, h, {"omega_rad_s", "wave_directions_deg", "panel_size_m", "database",
                         "database_origin_m", "symmetric"}, "hydrodynamics")
    from vtwin.hydro import bem_settings as bs

    auto, notes = [], []
    extent = None

    def dims():
        nonlocal extent
        if extent is None:
            try:
                extent = hull_extent(hull, lpp, draft)
            except Exception as exc:  # an unreadable mesh file is reported by the mesher with its path
                r.fail("hull.mesh_file", f"cannot be read to size the BEM grid: {exc}")
        return extent

    om = h.get("omega_rad_s")
    if om is None:
        L, B, T = dims()
        omega, why = bs.default_omega(L, B, T, g=env.gravity, depth=env.water_depth)
        auto.append("omega")
        notes += why
    elif isinstance(om, dict):
        _unknown_keys(r, om, {"min", "max", "n", "refine"}, "hydrodynamics.omega_rad_s")
        lo = r.number(om.get("min", 0.1), "hydrodynamics.omega_rad_s.min", unit="rad/s", lo=0, lo_open=True)
        hi = r.number(om.get("max", 2.0), "hydrodynamics.omega_rad_s.max", unit="rad/s", lo=lo, lo_open=True)
        n = int(r.number(om.get("n", 40), "hydrodynamics.omega_rad_s.n", unit="(count)", lo=2, hi=bs.MAX_OMEGA))
        omega = np.linspace(lo, hi, n)
        ref = om.get("refine")
        if ref is not None:
            rv = r.vector(ref, "hydrodynamics.omega_rad_s.refine", 3, unit="[min rad/s, max rad/s, n]")
            if not 2 <= rv[2] <= bs.MAX_OMEGA:
                r.fail("hydrodynamics.omega_rad_s.refine[2]", f"{rv[2]:g} frequencies is out of range "
                                                               f"[2, {bs.MAX_OMEGA}]")
            omega = np.union1d(omega, np.linspace(rv[0], rv[1], int(rv[2])))
    else:
        if isinstance(om, (list, tuple)) and len(om) > bs.MAX_OMEGA:
            r.fail("hydrodynamics.omega_rad_s", f"{len(om)} frequencies is more than the {bs.MAX_OMEGA} a "
                                                "database may hold (A, B and X are smooth: 30-60 suffice)")
        omega = r.array(om, "hydrodynamics.omega_rad_s", unit="rad/s", ndim=1, lo=0)
        if omega.size < 2 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
            r.fail("hydrodynamics.omega_rad_s", "must be positive and strictly increasing (rad/s)")
    if omega.size > bs.MAX_OMEGA:
        r.fail("hydrodynamics.omega_rad_s", f"{omega.size} frequencies is more than the {bs.MAX_OMEGA} a "
                                            "database may hold")
    wd = h.get("wave_directions_deg", list(range(0, 181, 15)))
    if isinstance(wd, (list, tuple)) and len(wd) > bs.MAX_DIRECTIONS:
        r.fail("hydrodynamics.wave_directions_deg", f"{len(wd)} directions is more than {bs.MAX_DIRECTIONS} "
                                                    "(every 5 deg round the compass)")
    wd = r.array(wd, "hydrodynamics.wave_directions_deg", unit="deg", ndim=1)
    if np.any(wd < 0) or np.any(wd > 360):
        r.fail("hydrodynamics.wave_directions_deg", "must lie in [0, 360] deg (going-towards)")
    if "panel_size_m" in h:
        ps = r.number(h["panel_size_m"], "hydrodynamics.panel_size_m", unit="m", lo=0, lo_open=True)
        if not isinstance(hull, MeshFileHull):
            why = bs.check_panel_count(*dims(), ps)
            if why:
                r.fail("hydrodynamics.panel_size_m", why)
    elif isinstance(hull, MeshFileHull):
        ps = 2.0 * draft / bs.DRAFT_PANELS  # wells and hydrostatics only: the file's own panels are solved
        auto.append("panel_size")
        notes.append("panel size of the hydrostatic and well meshes from the draft (the mesh file's own "
                     "panels are solved)")
    else:
        L, B, T = dims()
        ps, why = bs.default_panel_size(L, B, T, float(omega.max()), g=env.gravity, depth=env.water_depth)
        auto.append("panel_size")
        notes += why
    db = h.get("database")
    if db is not None:
        if not isinstance(db, str):
            r.fail("hydrodynamics.database", "expected a file path (relative to the vessel file)")
        db = (base / db) if base is not None and not Path(db).is_absolute() else Path(db)
    sym = h.get("symmetric", True)
    if not isinstance(sym, bool):
        r.fail("hydrodynamics.symmetric", "expected true or false")
    origin = np.zeros(3)
    if "database_origin_m" in h:
        if db is None:
            r.fail("hydrodynamics.database_origin_m", "only applies with hydrodynamics.database")
        origin = r.vector(h["database_origin_m"], "hydrodynamics.database_origin_m", 3, unit="m")
    return HydroSettings(np.asarray(omega, float), np.deg2rad(np.unique(wd)), ps, db, sym, origin,
                         auto=tuple(auto), notes=tuple(notes))


def parse_vessel(data: Any, *, source="vessel file", base: Path | None = None, text: str = "") -> Vessel:
    """Validate a parsed YAML document and build a :class:`Vessel`."""
    r = _Reader(source)
    d = r.mapping(data, "(top level)")
    if d.get("schema") != SCHEMA:
        r.fail("schema", f"must be {SCHEMA!r}, got {d.get('schema')!r}")
    _unknown_keys(r, d, {"schema", "name", "description", "source", "environment", "hull", "loading",
                         "damping", "mooring", "wells", "points", "hydrodynamics", "simulation", "sensors",
                         "legs", "clearance_points", "restoring"}, "")
    strings = {}
    for k in ("name", "description", "source"):
        v = r.key(d, k, "")
        if not isinstance(v, str) or not v.strip():
            r.fail(k, "expected a non-empty string")
        strings[k] = v.strip()
    env = _environment(r, d)
    hull, lpp, depth = _hull(r, d, base)
    loading = _loading(r, d, depth)
    legs = _legs(r, d)
    if legs is not None and legs.length_m <= legs.site_water_depth_m - loading.draft_aft:
        r.fail("legs.length_m", f"{legs.length_m:g} m legs cannot reach the seabed at "
                                f"site_water_depth_m {legs.site_water_depth_m:g} m below a {loading.draft_aft:g} m "
                                "draught: check both")
    return Vessel(
        name=strings["name"], description=strings["description"], source=strings["source"],
        environment=env, hull=hull, loading=loading, damping=_damping(r, d), mooring=_mooring(r, d),
        wells=_wells(r, d), points=_points(r, d),
        hydro=_hydro(r, d, base, hull, lpp, 0.5 * (loading.draft_aft + loading.draft_fwd), env), lpp=lpp,
        depth=depth, path=None, text=text, simulation=_simulation(r, d),
        sensor_time_offsets=_sensors(r, d), legs=legs, clearance_points=_clearance_points(r, d, legs),
        restoring=_restoring(r, d))


def builtin_vessels() -> list[str]:
    """Names of the reference vessels shipped with the package."""
    root = resources.files("vtwin") / "data" / "vessels"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def vessel_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in vessel name or a file path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.exists():
            raise VesselFileError(p, "(file)", "no such file")
        return p
    root = resources.files("vtwin") / "data" / "vessels"
    cand = Path(str(root / f"{name_or_path}.yaml"))
    if not cand.exists():
        raise VesselFileError(name_or_path, "(name)",
                              f"not a built-in vessel ({', '.join(builtin_vessels())}) nor a file")
    return cand


def vessel_from_text(text: str, *, source: str = "/vessel/description") -> Vessel:
    """A :class:`Vessel` from the YAML text of a vessel file, as a recording or ``/vessel/description``
    carries it (a ``hull.mesh_file`` relative path cannot be resolved from a message).

    Raises
    ------
    vtwin.base.errors.VesselFileError
        The text is not a valid vessel file.
    """
    from vtwin.base.userfile import UserFileError, load_yaml

    try:
        data = load_yaml(text)
    except UserFileError as exc:
        raise VesselFileError(source, exc.where, exc.message) from None
    return parse_vessel(data, source=source, text=text)


def load_vessel(name_or_path: str | Path) -> Vessel:
    """Load and validate a vessel file (or a built-in vessel by name)."""
    from vtwin.base.userfile import UserFileError, load_yaml, read_text

    path = vessel_path(name_or_path)
    try:
        text = read_text(path)
        data = load_yaml(text)
    except UserFileError as exc:
        raise VesselFileError(path, exc.where, exc.message) from None
    v = parse_vessel(data, source=path, base=path.parent, text=text)
    return v.with_changes(path=path)
