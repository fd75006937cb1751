"""Prismatic hulls (box, box with bilge radius): section, panel mesh, closed-form hydrostatics.

Frame: origin at midship on the centreline in the still-water plane, x forward, y to port, z up
(the hull's CoG is at midship).  SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RHO = 1025.0
G = 9.81


@dataclass(frozen=True)
class Hull:
    """A prismatic hull at rest: length, breadth, depth, draft, bilge radius (m), KG (m above keel),
    roll radius of gyration (m)."""

    length: float
    breadth: float
    depth: float
    draft: float
    bilge_radius: float
    kg: float
    kxx: float

    def section_contour(self, n_per_m: float) -> np.ndarray:
        """(y, z) points of the immersed section from the port waterline round the keel to the
        starboard waterline, about ``n_per_m`` per metre (at least 2 per segment, 4 per bilge)."""
        B, T, r = self.breadth, self.draft, self.bilge_radius
        pts = []

        def line(p, q):
            n = max(2, int(math.ceil(math.hypot(q[0] - p[0], q[1] - p[1]) * n_per_m)))
            for s in np.linspace(0.0, 1.0, n, endpoint=False):
                pts.append((p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])))

        def arc(cy, cz, a0, a1):
            n = max(4, int(math.ceil(abs(a1 - a0) * r * n_per_m)))
            for a in np.linspace(a0, a1, n, endpoint=False):
                pts.append((cy + r * math.cos(a), cz + r * math.sin(a)))

        line((B / 2, 0.0), (B / 2, -T + r))
        if r > 0:
            arc(B / 2 - r, -T + r, 0.0, -math.pi / 2)
        line((B / 2 - r, -T), (-B / 2 + r, -T))
        if r > 0:
            arc(-B / 2 + r, -T + r, -math.pi / 2, -math.pi)
        line((-B / 2, -T + r), (-B / 2, 0.0))
        pts.append((-B / 2, 0.0))
        return np.array(pts)

    # ------------------------------------------------------------------ hydrostatics
    def section_area_centroid(self) -> tuple[float, float]:
        """Immersed section area (m^2) and the height of its centroid above the keel (m), by the
        polygon formulas on a fine contour (exact for the box)."""
        c = self.section_contour(200.0 / self.breadth)
        y, z = c[:, 0], c[:, 1]  # closed by the waterline from the last point back to the first
        yn, zn = np.roll(y, -1), np.roll(z, -1)
        cross = y * zn - yn * z
        area = 0.5 * cross.sum()
        zc = (z + zn) @ cross / (6.0 * area)
        return abs(area), float(zc + self.draft)

    @property
    def volume(self) -> float:
        return self.length * self.section_area_centroid()[0]

    @property
    def mass(self) -> float:
        return RHO * self.volume

    @property
    def kb(self) -> float:
        return self.section_area_centroid()[1]

    @property
    def gm(self) -> float:
        """Transverse metacentric height, m (the waterline is wall-sided: r <= draft)."""
        bm = self.length * self.breadth ** 3 / 12.0 / self.volume
        return self.kb + bm - self.kg

    def restoring(self) -> np.ndarray:
        """3x3 hydrostatic restoring of (sway, heave, roll) about the CoG, N/m, N m/rad."""
        C = np.zeros((3, 3))
        C[1, 1] = RHO * G * self.length * self.breadth
        C[2, 2] = RHO * G * self.volume * self.gm
        return C

    def mass_matrix(self) -> np.ndarray:
        m = self.mass
        return np.diag([m, m, m * self.kxx ** 2])

    # ------------------------------------------------------------------ panels
    def wetted_mesh(self, panel_m: float) -> tuple[np.ndarray, list]:
        """Vertices (n, 3) and faces (lists of 3 or 4 vertex indices, normals out of the hull) of the
        immersed surface: the sides and bottom extruded along x, the two end caps in rings."""
        L = self.length
        con = self.section_contour(1.0 / panel_m)
        nx = max(2, int(math.ceil(L / panel_m)))
        xs = np.linspace(-L / 2, L / 2, nx + 1)
        verts, faces = [], []

        def vid(p):
            verts.append(p)
            return len(verts) - 1

        m = len(con)
        grid = [[vid((x, y, z)) for (y, z) in con] for x in xs]
        for i in range(nx):
            for j in range(m - 1):
                faces.append([grid[i][j], grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1]])
        # end caps: the section closed by the waterline, in rings scaled about (0, -T/2)
        top = [(y, 0.0) for y in np.linspace(-self.breadth / 2, self.breadth / 2,
                                               max(2, int(math.ceil(self.breadth / panel_m))) + 1)[1:-1]]
        ring0 = np.vstack([con, np.array(top)]) if top else con
        centre = np.array([0.0, -self.draft / 2])
        nr = max(1, int(math.ceil(0.5 * max(self.breadth, self.draft) / panel_m)))
        for x in (-L / 2, L / 2):
            rings = [[vid((x, *(centre + s * (p - centre)))) for p in ring0] for s in np.linspace(1.0, 0.0, nr + 1)[:-1]]
            c = vid((x, *centre))
            k = len(ring0)
            for a in range(nr - 1):
                for j in range(k):
                    faces.append([rings[a][j], rings[a][(j + 1) % k], rings[a + 1][(j + 1) % k], rings[a + 1][j]])
            for j in range(k):
                faces.append([rings[-1][j], rings[-1][(j + 1) % k], c])
        V = np.array(verts, float)
        # orient every face outward: away from the hull's axis (for the caps: along +-x)
        out = []
        for f in faces:
            p = V[f]
            nrm = np.cross(p[1] - p[0], p[2] - p[0])
            ctr = p.mean(axis=0)
            if abs(abs(ctr[0]) - L / 2) < 1e-9 and abs(nrm[0]) > 0.5 * np.linalg.norm(nrm):
                outward = np.array([math.copysign(1.0, ctr[0]), 0.0, 0.0])
            else:
                outward = np.array([0.0, ctr[1], ctr[2] + self.draft / 2])
            out.append(f if nrm @ outward >= 0 else f[::-1])
        return V, out
