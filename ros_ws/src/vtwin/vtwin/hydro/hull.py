"""Hull geometry: offsets tables, prismatic boxes and mesh files to panel meshes.

All meshes are of the *whole* hull, keel to deck, closed, in the body frame
(x from the aft perpendicular, y to port, z from the baseline), normals out of
the hull.  The part above the still waterline is kept because nonlinear
hydrostatics and Froude-Krylov need it; :mod:`vtwin.hydro.bem` clips what it solves.

Offsets are interpolated linearly between stations and between waterlines,
which keeps knuckles (the dual-draft widening level) sharp: a knuckle is two
waterlines close together in the table.
"""

from __future__ import annotations

import numpy as np

from vtwin.base.errors import VesselFileError
from vtwin.hydro.mesh import PanelMesh
from vtwin.hydro.vessel import BoxHull, MeshFileHull, OffsetsHull, Vessel, Well


def box_offsets(hull: BoxHull, *, n_bilge: int = 8) -> OffsetsHull:
    """Offsets table of a prismatic box with a circular bilge of radius ``bilge_radius``."""
    b2, r = hull.breadth / 2.0, hull.bilge_radius
    if r > 0:
        ang = np.linspace(0.0, np.pi / 2, n_bilge + 1)
        zb = r - r * np.cos(ang)
        yb = b2 - r + r * np.sin(ang)
    else:
        zb, yb = np.array([0.0]), np.array([b2])
    zs = np.concatenate([zb, [hull.depth]]) if hull.depth > zb[-1] + 1e-9 else zb
    ys = np.concatenate([yb, [b2]]) if zs.size > zb.size else yb
    xs = np.array([0.0, hull.length])
    return OffsetsHull(xs, zs, np.vstack([ys, ys]))


def _refine(values: np.ndarray, max_step: float, must_include=()) -> np.ndarray:
    """Refine a breakpoint list so no interval exceeds ``max_step``, keeping breakpoints."""
    pts = np.union1d(values, [v for v in must_include if values[0] < v < values[-1]])
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(np.ceil((b - a) / max_step - 1e-9)))
        out.extend(a + (b - a) * np.arange(1, n + 1) / n)
    return np.array(out)


def _prismatic_intervals(off: OffsetsHull) -> np.ndarray:
    """(n_stations - 1,) bool: the sections at both ends of the interval are the same (a prism there)."""
    hb = np.asarray(off.half_breadths, float)
    return np.all(np.abs(np.diff(hb, axis=0)) <= 1e-9, axis=1)


def _refine_stations(off: OffsetsHull, panel_size: float, prismatic_step: float | None) -> np.ndarray:
    """Stations refined to ``panel_size``; where the hull is a prism between two stations, to
    ``prismatic_step`` if given (the surface there is the same for any spacing along x)."""
    if not prismatic_step or prismatic_step <= panel_size:
        return _refine(off.stations_x, panel_size)
    x = np.asarray(off.stations_x, float)
    prism = _prismatic_intervals(off)
    out = [x[:1]]
    for i in range(len(x) - 1):
        step = prismatic_step if prism[i] else panel_size
        out.append(_refine(x[i:i + 2], step)[1:])
    return np.concatenate(out)


def offsets_mesh(off: OffsetsHull, *, panel_size: float, z_levels=(), name="hull",
                 prismatic_step: float | None = None) -> PanelMesh:
    """Closed panel mesh of a hull given by an offsets table.

    Parameters
    ----------
    off : offsets table (stations x from AP, waterlines z from baseline, m)
    panel_size : target panel edge length, m
    z_levels : heights (m) that must be mesh lines, e.g. the drafts, so the
        still waterline does not cut panels
    prismatic_step : panel length along x where the hull is a prism between two stations (same
        section at both), m; None: ``panel_size`` everywhere.  The surface is the same; only the
        sampling along x changes (the nonlinear Froude-Krylov mesh uses it in oblique and beam seas)
    """
    xs = _refine_stations(off, panel_size, prismatic_step)
    zs = _refine(off.waterlines_z, panel_size / 2.0, must_include=z_levels)
    # bilinear interpolation of the table on the refined grid (linear in z, then in x)
    hz = np.array([np.interp(zs, off.waterlines_z, row) for row in off.half_breadths])
    h = np.array([np.interp(xs, off.stations_x, hz[:, j]) for j in range(zs.size)]).T  # (nx, nz)
    nx, nz = h.shape
    bmax = float(h.max())
    ny = max(2, int(np.ceil(bmax / panel_size)))  # transverse divisions of bottom, deck, ends
    frac = np.linspace(0.0, 1.0, ny + 1)

    verts: list[np.ndarray] = []
    faces: list[list[int]] = []

    def add_grid(P):
        """P: (a, b, 3) grid of points; quads (i,j),(i+1,j),(i+1,j+1),(i,j+1)."""
        base = sum(len(v) for v in verts)
        a, b, _ = P.shape
        verts.append(P.reshape(-1, 3))
        idx = base + np.arange(a * b).reshape(a, b)
        for i in range(a - 1):
            for j in range(b - 1):
                faces.append([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]])

    X, Z = np.meshgrid(xs, zs, indexing="ij")
    # port side shell: grid over (x, z); outward normal +y needs (x then z) order reversed
    side = np.stack([X, h, Z], axis=-1)
    add_grid(side[:, ::-1])  # winding of every block is fixed by _orient_outward below
    # bottom (z = 0) from centreline to h[:,0], and deck (z = zmax)
    Yb = h[:, 0:1] * frac[None, :]
    add_grid(np.stack([np.repeat(xs[:, None], ny + 1, 1), Yb, np.zeros_like(Yb)], -1))
    Yd = h[:, -1:] * frac[None, :]
    add_grid(np.stack([np.repeat(xs[:, None], ny + 1, 1), Yd, np.full_like(Yd, zs[-1])], -1)[:, ::-1])
    # end faces (transom at the first station, bow at the last) where half-breadth > 0
    for i, sign in ((0, -1.0), (nx - 1, 1.0)):
        if h[i].max() <= 1e-9:
            continue
        Ye = h[i][:, None] * frac[None, :]
        E = np.stack([np.full_like(Ye, xs[i]), Ye, np.repeat(zs[:, None], ny + 1, 1)], -1)
        add_grid(E if sign > 0 else E[:, ::-1])
    v = np.concatenate(verts)
    f = np.array(faces, dtype=np.int64)
    port = PanelMesh(v, f, name)
    # make every face point away from the hull's inside (simpler than getting each block's winding right)
    port = _orient_outward(port, xs, zs, h)
    port = subdivide_long_panels(port, 1.5 * panel_size,
                                 max_edge_x=1.5 * max(panel_size, prismatic_step or panel_size))
    # side-shell panels where the half-breadth is zero lie in the centre plane: with their
    # mirror images they would form a zero-thickness double sheet inside the hull
    on_centre = np.all(np.abs(port.vertices[port.faces][:, :, 1]) < 1e-9, axis=1)
    port = PanelMesh(port.vertices, port.faces[~on_centre], name)
    # starboard = mirror (reverse winding to keep normals outward)
    mv = port.vertices * np.array([1.0, -1.0, 1.0])
    mf = port.faces[:, [0, 3, 2, 1]]  # reversed winding, same 0-2 diagonal as the port face
    full = PanelMesh(np.concatenate([port.vertices, mv]),
                     np.concatenate([port.faces, mf + len(port.vertices)]), name)
    return _drop_degenerate(_merge_vertices(full))


def _orient_outward(mesh: PanelMesh, xs, zs, h) -> PanelMesh:
    """Flip faces whose normal points into the (port half of the) hull.

    The test point is the face centre displaced a little along its normal:
    outside if it lies outside the half-breadth envelope, beyond the ends,
    below the baseline, above the deck or across the centreline (y < 0).
    """
    c, n, a = mesh.face_centers_normals_areas()
    eps = 1e-3 * max(1.0, float(np.ptp(xs)))
    p = c + eps * n
    from scipy.interpolate import RegularGridInterpolator
    interp = RegularGridInterpolator((xs, zs), h, bounds_error=False, fill_value=0.0)
    inside_env = np.abs(p[:, 1]) < interp(np.c_[p[:, 0], p[:, 2]])
    outside = (p[:, 1] < 0) | (p[:, 0] < xs[0]) | (p[:, 0] > xs[-1]) | (p[:, 2] < zs[0]) \
        | (p[:, 2] > zs[-1]) | ~inside_env
    faces = mesh.faces.copy()
    flip = ~outside & (a > 0)
    faces[flip] = faces[flip][:, ::-1]
    return PanelMesh(mesh.vertices, faces, mesh.name)


def _splits(e1, e2, max_edge, max_edge_x):
    """Pieces for a pair of opposite quad edges: by their length, with ``max_edge_x`` for edges along x
    (both exactly parallel to the x-axis: a prismatic stretch, where the split changes nothing)."""
    along_x = max_edge_x is not None and not np.any(np.abs(e1[1:]) > 1e-9) and not np.any(np.abs(e2[1:]) > 1e-9)
    lim = max(max_edge, max_edge_x) if along_x else max_edge
    return int(np.ceil(max(np.linalg.norm(e1), np.linalg.norm(e2)) / lim - 1e-9))


def subdivide_long_panels(mesh: PanelMesh, max_edge: float, *, max_edge_x: float | None = None) -> PanelMesh:
    """Split quads with an edge longer than ``max_edge`` bilinearly into smaller quads.

    ``max_edge_x`` (default ``max_edge``): the limit for edges parallel to the x-axis (panels long along
    x in a prismatic stretch stay whole; every other edge keeps ``max_edge``).

    Where a table's rising bottom or a flat of side falls between two waterlines, a
    panel can be far wider than the grid spacing.  The split is non-conforming
    (hanging nodes on the neighbours' edges), which constant-panel BEM and the
    divergence-theorem hydrostatics both accept: the new vertices lie on the
    straight parent edges, so the surface stays closed.
    """
    v = mesh.vertices
    new_v = [v]
    faces = []
    nv = len(v)
    for f in mesh.faces:
        p = v[f]
        if f[2] == f[3]:
            faces.append(f)
            continue
        nu, nw = _splits(p[1] - p[0], p[2] - p[3], max_edge, max_edge_x), _splits(p[3] - p[0], p[2] - p[1], max_edge,
                                                                                 max_edge_x)
        if nu <= 1 and nw <= 1:
            faces.append(f)
            continue
        u = np.linspace(0.0, 1.0, nu + 1)[:, None, None]
        w = np.linspace(0.0, 1.0, nw + 1)[None, :, None]
        grid = ((1 - u) * (1 - w) * p[0] + u * (1 - w) * p[1] + u * w * p[2] + (1 - u) * w * p[3])
        idx = nv + np.arange((nu + 1) * (nw + 1)).reshape(nu + 1, nw + 1)
        new_v.append(grid.reshape(-1, 3))
        nv += (nu + 1) * (nw + 1)
        for i in range(nu):
            for j in range(nw):
                faces.append([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]])
    return PanelMesh(np.concatenate(new_v), np.array(faces, dtype=np.int64), mesh.name)


def _merge_vertices(mesh: PanelMesh, tol=1e-6) -> PanelMesh:
    key = np.round(mesh.vertices / tol).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return PanelMesh(mesh.vertices[first], inv.ravel()[mesh.faces], mesh.name)


def _drop_degenerate(mesh: PanelMesh) -> PanelMesh:
    f = mesh.faces
    out = []
    for face in f:
        u = []
        for k in face:
            if not u or u[-1] != k:
                u.append(k)
        if len(u) > 1 and u[0] == u[-1]:
            u.pop()
        if len(u) == 4:
            out.append(u)
        elif len(u) == 3:
            out.append(u + [u[2]])
    faces = np.array(out, dtype=np.int64)
    m = PanelMesh(mesh.vertices, faces, mesh.name)
    _, _, areas = m.face_centers_normals_areas()
    return PanelMesh(mesh.vertices, faces[areas > 1e-12], mesh.name)


def box_mesh(lo, hi, *, panel_size: float, name="box") -> PanelMesh:
    """Closed axis-aligned box from corner ``lo`` to ``hi`` (m), outward normals."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    n = [max(1, int(np.ceil((hi[k] - lo[k]) / panel_size))) for k in range(3)]
    g = [np.linspace(lo[k], hi[k], n[k] + 1) for k in range(3)]
    verts, faces = [], []
    base = 0
    for axis in range(3):
        u, w = [k for k in range(3) if k != axis]
        for side, val in ((0, lo[axis]), (1, hi[axis])):
            U, W = np.meshgrid(g[u], g[w], indexing="ij")
            P = np.zeros(U.shape + (3,))
            P[..., axis], P[..., u], P[..., w] = val, U, W
            a, b = U.shape
            idx = base + np.arange(a * b).reshape(a, b)
            verts.append(P.reshape(-1, 3))
            base += a * b
            # (u, w, axis) right-handed if (u, w) = cyclic successors of axis
            right = (u - axis) % 3 == 1
            outward_pos = side == 1
            for i in range(a - 1):
                for j in range(b - 1):
                    q = [idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]]
                    faces.append(q if right == outward_pos else q[::-1])
    return _merge_vertices(PanelMesh(np.concatenate(verts), np.array(faces), name))


def well_meshes(wells: tuple[Well, ...], depth: float, *, panel_size: float) -> list[PanelMesh]:
    """Prisms (baseline to deck) of the wells open to the sea, to subtract from the hull."""
    out = []
    for w in wells:
        if not w.open_bottom:
            continue
        lo = [w.center[0] - w.size[0] / 2, w.center[1] - w.size[1] / 2, 0.0]
        hi = [w.center[0] + w.size[0] / 2, w.center[1] + w.size[1] / 2, depth]
        out.append(box_mesh(lo, hi, panel_size=panel_size, name=w.name))
    return out


def load_mesh_file(hull: MeshFileHull, name="hull") -> PanelMesh:
    """Read a panel mesh file (.stl, .gdf, .dat, .msh, ... through capytaine/meshio)."""
    import capytaine as cpt

    try:
        m = cpt.load_mesh(str(hull.path))
    except Exception as exc:  # capytaine raises several types for unreadable files
        raise VesselFileError(hull.path, "hull.mesh_file", f"cannot be read as a mesh: {exc}") from None
    faces = np.asarray(m.faces)
    return PanelMesh(np.asarray(m.vertices), faces, name)


_MESH_CACHE: dict = {}  # (hull, panel size, drafts, name) -> PanelMesh; meshes are never changed in place
_MESH_CACHE_MAX = 16


def hull_mesh(vessel: Vessel, *, panel_size: float | None = None, prismatic_step: float | None = None) -> PanelMesh:
    """Whole-hull mesh of a vessel in the body frame, with the drafts as mesh lines.

    ``prismatic_step``: panel length along x where an offsets (or box) hull is a prism between two
    stations (:func:`offsets_mesh`); mesh-file hulls are taken as they are.  Cached per hull
    definition, panel sizes and drafts (variants of one vessel that differ in KG, damping, wells or
    points, as the diagnosis builds by the hundred, share one mesh)."""
    import pickle

    ps = panel_size or vessel.hydro.panel_size
    h = vessel.hull
    key = (pickle.dumps(h), float(ps), float(prismatic_step or 0.0), float(vessel.loading.draft_aft),
           float(vessel.loading.draft_fwd), vessel.name)
    hit = _MESH_CACHE.get(key)
    if hit is not None and not isinstance(h, MeshFileHull):
        return hit
    m = _hull_mesh(vessel, ps, prismatic_step)
    if len(_MESH_CACHE) >= _MESH_CACHE_MAX:
        _MESH_CACHE.pop(next(iter(_MESH_CACHE)))
    _MESH_CACHE[key] = m
    return m


def _hull_mesh(vessel: Vessel, ps: float, prismatic_step: float | None = None) -> PanelMesh:
    h = vessel.hull
    if isinstance(h, MeshFileHull):
        m = load_mesh_file(h, vessel.name)
    else:
        off = box_offsets(h) if isinstance(h, BoxHull) else h
        levels = [vessel.loading.draft_aft, vessel.loading.draft_fwd]
        m = offsets_mesh(off, panel_size=ps, z_levels=levels, name=vessel.name, prismatic_step=prismatic_step)
    if m.enclosed_volume() <= 0:
        raise VesselFileError(vessel.path or vessel.name, "hull",
                              "mesh normals point into the hull (negative enclosed volume); "
                              "reverse the face orientation of the mesh file")
    return m
