"""Panel meshes: a light, dependency-free representation used across the core.

A :class:`PanelMesh` holds ``vertices`` (n, 3) in metres and ``faces`` (m, 4)
vertex indices, counter-clockwise seen from outside the hull, so normals point
out of the hull into the water.  Triangles repeat their last vertex
(capytaine's convention), so quads and triangles share one array.

Frames: a hull is built in the *body frame* (x forward from the aft
perpendicular, y to port from the centreline, z up from the baseline).
:meth:`PanelMesh.transformed` moves it into the earth frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PanelMesh:
    """Closed or open surface mesh of quads and triangles.

    Parameters
    ----------
    vertices : (n, 3) float array, m
    faces : (m, 4) int array; triangles repeat their last index
    name : str
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        v = np.ascontiguousarray(self.vertices, dtype=float)
        f = np.ascontiguousarray(self.faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3:
            raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
        if f.ndim != 2 or f.shape[1] not in (3, 4):
            raise ValueError(f"faces must have shape (m, 3) or (m, 4), got {f.shape}")
        if f.shape[1] == 3:
            f = np.concatenate([f, f[:, 2:3]], axis=1)
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError("faces refer to vertices that do not exist")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    @property
    def nb_faces(self) -> int:
        return len(self.faces)

    def triangles(self) -> np.ndarray:
        """Vertex coordinates of a triangulation, shape (k, 3, 3).

        Quads are split along their 0-2 diagonal; degenerate triangles dropped.
        """
        if "tri" not in self._cache:
            f = self.faces
            quad = f[:, 2] != f[:, 3]
            t1 = f[:, [0, 1, 2]]
            t2 = f[quad][:, [0, 2, 3]]
            tri = np.concatenate([t1, t2])
            p = self.vertices[tri]
            area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
            self._cache["tri"] = p[area2 > 1e-14]
        return self._cache["tri"]

    def transformed(self, rotation: np.ndarray, translation) -> "PanelMesh":
        """Mesh with every vertex mapped to ``rotation @ v + translation``."""
        v = self.vertices @ np.asarray(rotation, dtype=float).T + np.asarray(translation, dtype=float)
        return PanelMesh(v, self.faces, self.name)

    def face_centers_normals_areas(self):
        """Centres (m, 3), unit outward normals (m, 3) and areas (m,) of the faces."""
        p = self.vertices[self.faces]
        centers = np.where(
            (self.faces[:, 2] == self.faces[:, 3])[:, None],
            p[:, :3].mean(axis=1), p.mean(axis=1))
        n = 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        tri = self.faces[:, 2] == self.faces[:, 3]
        n[tri] = 0.5 * np.cross(p[tri, 1] - p[tri, 0], p[tri, 2] - p[tri, 0])
        areas = np.linalg.norm(n, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            normals = n / areas[:, None]
        return centers, np.nan_to_num(normals), areas

    def enclosed_volume(self) -> float:
        """Volume enclosed (divergence theorem); positive for outward normals."""
        t = self.triangles()
        return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)
