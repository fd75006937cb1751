"""Hydrostatics by direct integration over the wetted surface of a panel mesh.

Every quantity comes from surface integrals over the part of the hull below
a plane (the still water surface, z = 0 in the earth frame), by the
divergence theorem, with the triangles clipped exactly at the waterline.
The integrands are polynomials of degree <= 2, integrated exactly by the
edge-midpoint rule, so the results are exact for the polyhedral hull:

    volume           V      = int_S  z n_z dS
    first moments    int x dV = int_S x z n_z dS,  int z dV = int_S z^2/2 n_z dS
    waterplane       int_WP f dA = - int_S f(x, y) n_z dS   (f independent of z)

Wells open to the sea (``open_bottom: true``) are prisms whose contributions
are subtracted: their water is sea water, neither displacement nor waterplane.

Reference point for the stiffness matrix: the centre of gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from vtwin.hydro.hull import hull_mesh, well_meshes
from vtwin.hydro.mesh import PanelMesh
from vtwin.hydro.vessel import Vessel


# ----------------------------------------------------------------------------- clipping
def clip_below(tri: np.ndarray, z0: float = 0.0) -> np.ndarray:
    """Part of triangles (k, 3, 3) below the plane z = z0, as triangles (same winding)."""
    return clip_wet(tri, tri[:, :, 2] - z0)[0]


def clip_wet(tri: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parts of triangles (k, 3, 3) where the vertex distances d (k, 3) are <= 0, linear along the
    edges (a plane, or a free surface taken linear over each triangle), same winding.

    Returns (sub-triangles, index of each one's parent triangle).
    """
    below = d <= 0.0
    nb = below.sum(axis=1)
    idx = np.arange(len(tri))
    keep = [tri[nb == 3]]
    par = [idx[nb == 3]]
    # one vertex below: one triangle; two below: a quad split in two
    for count in (1, 2):
        sel = nb == count
        if not sel.any():
            continue
        t = tri[sel]
        ds = d[sel]
        # rotate vertices so that the "odd one out" is vertex 0
        odd = below[sel] if count == 1 else ~below[sel]
        k0 = np.argmax(odd, axis=1)
        rot = (k0[:, None] + np.arange(3)[None, :]) % 3
        p = np.take_along_axis(t, rot[:, :, None], axis=1)
        dd = np.take_along_axis(ds, rot, axis=1)
        t1 = dd[:, 0] / (dd[:, 0] - dd[:, 1])
        t2 = dd[:, 0] / (dd[:, 0] - dd[:, 2])
        q1 = p[:, 0] + t1[:, None] * (p[:, 1] - p[:, 0])
        q2 = p[:, 0] + t2[:, None] * (p[:, 2] - p[:, 0])
        if count == 1:  # vertex 0 below
            keep.append(np.stack([p[:, 0], q1, q2], axis=1))
            par.append(idx[sel])
        else:  # vertex 0 above: quad q1, p1, p2, q2
            keep.append(np.stack([q1, p[:, 1], p[:, 2]], axis=1))
            keep.append(np.stack([q1, p[:, 2], q2], axis=1))
            par.extend([idx[sel], idx[sel]])
    return np.concatenate(keep), np.concatenate(par)


# ----------------------------------------------------------------------------- integrals
@dataclass(frozen=True)
class WetIntegrals:
    """Raw integrals of an immersed body (earth frame, still water at z = 0)."""

    volume: float  # m^3
    moment: np.ndarray  # (3,) int r dV, m^4
    wp_area: float  # m^2
    wp_first: np.ndarray  # (2,) int x dA, int y dA, m^3
    wp_second: np.ndarray  # (3,) int x^2, int y^2, int xy dA, m^4
    wetted_area: float  # m^2

    def __sub__(self, o: "WetIntegrals") -> "WetIntegrals":
        return WetIntegrals(self.volume - o.volume, self.moment - o.moment, self.wp_area - o.wp_area,
                            self.wp_first - o.wp_first, self.wp_second - o.wp_second,
                            self.wetted_area + o.wetted_area)


def wet_integrals(tri: np.ndarray) -> WetIntegrals:
    """Integrals over triangles already clipped below z = 0 (outward normals)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    cr = 0.5 * np.cross(b - a, c - a)  # area-weighted normal, |cr| = area
    nz_area = cr[:, 2]
    mids = np.stack([(a + b) / 2, (b + c) / 2, (c + a) / 2], axis=1)  # exact for degree 2

    def integ(f):  # f: (k, 3 midpoints) -> sum over triangles of int f n_z dS
        return float(np.sum(nz_area * f.mean(axis=1)))

    x, y, z = mids[..., 0], mids[..., 1], mids[..., 2]
    vol = integ(z)
    mom = np.array([integ(x * z), integ(y * z), integ(0.5 * z * z)])
    return WetIntegrals(
        volume=vol, moment=mom, wp_area=-integ(np.ones_like(z)),
        wp_first=-np.array([integ(x), integ(y)]),
        wp_second=-np.array([integ(x * x), integ(y * y), integ(x * y)]),
        wetted_area=float(np.linalg.norm(cr, axis=1).sum()))


# ----------------------------------------------------------------------------- vessel-level
@dataclass(frozen=True)
class Hydrostatics:
    """Hydrostatic particulars of a vessel at its loading condition (earth frame at rest).

    Positions are in the body frame (x from AP, y to port, z from baseline) for
    readability; the stiffness matrix is about the CoG, DOF order surge..yaw.
    """

    volume_m3: float
    displacement_kg: float
    center_of_buoyancy_m: np.ndarray  # body frame
    waterplane_area_m2: float
    center_of_flotation_m: np.ndarray  # (x, y) body frame
    kb_m: float
    kg_m: float
    bm_t_m: float
    bm_l_m: float
    gm_t_m: float
    gm_l_m: float
    wetted_area_m2: float
    stiffness: np.ndarray  # (6, 6)
    trim_moment_lever_m: float  # LCB - LCG, m: non-zero means the stated drafts are not in equilibrium
    heel_lever_m: float  # TCB - TCG, m

    def as_dict(self) -> dict:
        return {
            "volume_m3": self.volume_m3, "displacement_t": self.displacement_kg / 1000.0,
            "lcb_m": float(self.center_of_buoyancy_m[0]), "kb_m": self.kb_m, "kg_m": self.kg_m,
            "bm_t_m": self.bm_t_m, "bm_l_m": self.bm_l_m, "gm_t_m": self.gm_t_m, "gm_l_m": self.gm_l_m,
            "waterplane_area_m2": self.waterplane_area_m2,
            "lcf_m": float(self.center_of_flotation_m[0]), "wetted_area_m2": self.wetted_area_m2,
            "lcb_minus_lcg_m": self.trim_moment_lever_m,
            "stiffness_matrix": self.stiffness.tolist(),
        }


def _rot_x(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], float)


def _rot_y(th):
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], float)


class HydrostaticModel:
    """Hull and open wells of a vessel, ready to be integrated at any attitude.

    Parameters
    ----------
    vessel : the vessel
    panel_size : mesh size for hydrostatics, m (default: vessel's BEM panel size / 2)
    """

    def __init__(self, vessel: Vessel, *, panel_size: float | None = None):
        ps = panel_size or vessel.hydro.panel_size / 2.0
        self.vessel = vessel
        self.hull = hull_mesh(vessel, panel_size=ps)
        self.wells = well_meshes(vessel.wells, vessel.depth, panel_size=ps)
        self._tri = self.hull.triangles()
        self._well_tri = [w.triangles() for w in self.wells]

    def integrals(self, rotation: np.ndarray, translation: np.ndarray) -> WetIntegrals:
        """Integrals with the body placed at r_e = rotation @ r_b + translation."""
        def place(t):
            return t @ rotation.T + translation
        res = wet_integrals(clip_below(place(self._tri)))
        for wt in self._well_tri:
            res = res - wet_integrals(clip_below(place(wt)))
        return res

    def at_rest(self) -> Hydrostatics:
        v = self.vessel
        rot, tr = v.equilibrium_transform()
        I = self.integrals(rot, tr)
        if I.volume <= 0:
            raise ValueError("the hull has no immersed volume at the stated drafts")
        rho, g = v.environment.water_density, v.environment.gravity
        inv = rot.T
        cb_e = I.moment / I.volume
        cb_b = inv @ (cb_e - tr)
        cog_b = v.loading.cog
        cog_e = rot @ cog_b + tr
        xf, yf = I.wp_first / I.wp_area
        sxx, syy, sxy = I.wp_second
        # waterplane second moments about the centre of flotation and about the CoG
        it = syy - I.wp_area * yf ** 2
        il = sxx - I.wp_area * xf ** 2
        bm_t, bm_l = it / I.volume, il / I.volume
        kb = float(cb_b[2])
        kg = float(cog_b[2])
        zb_e, zg_e = cb_e[2], cog_e[2]
        gm_t = bm_t + zb_e - zg_e
        gm_l = bm_l + zb_e - zg_e
        # stiffness about the CoG (earth-fixed axes through G), cf. capytaine's hydrostatics
        xg, yg = cog_e[0], cog_e[1]
        s, sx, sy = I.wp_area, I.wp_first[0] - I.wp_area * xg, I.wp_first[1] - I.wp_area * yg
        sxx_g = sxx - 2 * xg * I.wp_first[0] + xg ** 2 * I.wp_area
        syy_g = syy - 2 * yg * I.wp_first[1] + yg ** 2 * I.wp_area
        sxy_g = sxy - xg * I.wp_first[1] - yg * I.wp_first[0] + xg * yg * I.wp_area
        mass = rho * I.volume
        C = np.zeros((6, 6))
        C[2, 2] = rho * g * s
        C[2, 3] = C[3, 2] = rho * g * sy
        C[2, 4] = C[4, 2] = -rho * g * sx
        C[3, 3] = rho * g * (syy_g + I.volume * zb_e) - mass * g * zg_e
        C[4, 4] = rho * g * (sxx_g + I.volume * zb_e) - mass * g * zg_e
        C[3, 4] = C[4, 3] = -rho * g * sxy_g
        C[3, 5] = -rho * g * I.volume * (cb_e[0] - xg)
        C[4, 5] = -rho * g * I.volume * (cb_e[1] - yg)
        return Hydrostatics(
            volume_m3=I.volume, displacement_kg=mass, center_of_buoyancy_m=cb_b,
            waterplane_area_m2=s,
            center_of_flotation_m=(inv @ (np.array([xf, yf, 0.0]) - tr))[:2],
            kb_m=kb, kg_m=kg, bm_t_m=bm_t, bm_l_m=bm_l, gm_t_m=gm_t, gm_l_m=gm_l,
            wetted_area_m2=I.wetted_area, stiffness=C,
            trim_moment_lever_m=float(cb_e[0] - cog_e[0]), heel_lever_m=float(cb_e[1] - cog_e[1]))

    def gz_curve(self, heel_deg, *, free_trim: bool = False):
        """Righting lever GZ (m) at constant displacement, heel to starboard (positive roll).

        For each heel the hull is rotated about the body x axis through the
        CoG and sunk until the immersed volume equals the upright one; with
        ``free_trim`` the pitch is also adjusted until LCB is below LCG.
        GZ > 0 is righting.  Returns (heel_deg, gz_m, sinkage_m, trim_deg).
        """
        v = self.vessel
        rot0, tr0 = v.equilibrium_transform()
        v0 = self.integrals(rot0, tr0).volume
        G = v.loading.cog
        heels = np.asarray(heel_deg, float)
        gz, sink, trims = [], [], []
        scale = max(v.depth, 1.0)

        def placement(phi, theta, dz):
            rot = _rot_y(theta) @ rot0 @ _rot_x(phi)
            # keep G where it was at rest (rotation about G), then sink by dz
            g_e = rot0 @ G + tr0
            t = g_e - rot @ G + np.array([0, 0, -dz])
            return rot, t

        for h in heels:
            phi = math.radians(h)

            def vol_err(dz, theta=0.0):
                return self.integrals(*placement(phi, theta, dz)).volume - v0

            def solve_dz(theta):
                # rotated about a G far above the hull (a high KG), the hull moves by about KG (1 - cos phi):
                # widen the bracket until it holds the root (issue 16: KG 500 m gave scipy's "f(a) and f(b)
                # must have different signs")
                lo, hi = -scale, scale
                f_lo, f_hi = vol_err(lo, theta), vol_err(hi, theta)
                while f_lo * f_hi > 0 and hi - lo < 1e5:
                    lo, hi = 2 * lo, 2 * hi
                    f_lo, f_hi = vol_err(lo, theta), vol_err(hi, theta)
                if f_lo * f_hi > 0:
                    from vtwin.base.errors import VtwinError

                    raise VtwinError(f"GZ at {h:g} deg heel: no sinkage within {hi:g} m gives the upright "
                                     f"displacement (KG {G[2]:g} m, hull depth {v.depth:g} m): check loading.cog_m")
                return brentq(lambda dz: vol_err(dz, theta), lo, hi, xtol=1e-6)

            theta = 0.0
            dz = solve_dz(theta)
            if free_trim:
                def lcb_err(th):
                    d = solve_dz(th)
                    rot, t = placement(phi, th, d)
                    I = self.integrals(rot, t)
                    return I.moment[0] / I.volume - (rot @ G + t)[0]
                theta = brentq(lcb_err, -0.2, 0.2, xtol=1e-7)
                dz = solve_dz(theta)
            rot, t = placement(phi, theta, dz)
            I = self.integrals(rot, t)
            yb = I.moment[1] / I.volume
            yg = (rot @ G + t)[1]
            gz.append(-(yb - yg))
            sink.append(dz)
            trims.append(math.degrees(theta))
        return heels, np.array(gz), np.array(sink), np.array(trims)


def hydrostatics(vessel: Vessel, *, panel_size: float | None = None) -> Hydrostatics:
    """Hydrostatic particulars of a vessel at its stated loading."""
    return HydrostaticModel(vessel, panel_size=panel_size).at_rest()


def check_displacement(vessel: Vessel, hs: Hydrostatics, *, tolerance: float = 0.01):
    """Raise VesselFileError if the stated displacement disagrees with the hull by > tolerance."""
    from vtwin.base.errors import VesselFileError

    stated = vessel.loading.displacement
    if stated is None:
        return
    rel = hs.displacement_kg / stated - 1.0
    if abs(rel) > tolerance:
        raise VesselFileError(
            vessel.path or vessel.name, "loading.displacement_t",
            f"stated {stated / 1000:.0f} t but the hull displaces {hs.displacement_kg / 1000:.0f} t "
            f"at the stated drafts ({100 * rel:+.1f} %, limit {100 * tolerance:.0f} %): "
            "correct the draft, the displacement or the hull")


def mesh_check(mesh: PanelMesh) -> dict:
    """Quality figures of a mesh: closedness (via volume from three axes) and panel count."""
    t = mesh.triangles()
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    cr = 0.5 * np.cross(b - a, c - a)
    cen = (a + b + c) / 3
    vols = [float(np.sum(cen[:, k] * cr[:, k])) for k in range(3)]
    return {"nb_faces": mesh.nb_faces, "volume_xyz_m3": vols,
            "closed": bool(np.ptp(vols) <= 1e-6 * max(abs(np.mean(vols)), 1.0))}
