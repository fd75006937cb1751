"""Coefficients of the truth: capytaine on truthgen's own mesh, direct BIE, capytaine's lid; the
retardation kernel and the infinite-frequency added mass by its own transforms.

Results are kept in ``truthgen/data/`` (``npz``, a few kB each, committed: CI does not re-solve), keyed
by the hull and the settings; ``$TRUTHGEN_CACHE_DIR`` moves them.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .hull import G, RHO, Hull

ROOT = Path(__file__).resolve().parents[1]
DOFS = ("Sway", "Heave", "Roll")


@dataclass
class Coefficients:
    """(sway, heave, roll) about the CoG: omega (n,), A (n, 3, 3), B (n, 3, 3), X (n, 3) complex per unit
    wave amplitude at the origin (beam seas travelling towards +y, capytaine's e^{-i w t})."""

    omega: np.ndarray
    A: np.ndarray
    B: np.ndarray
    X: np.ndarray
    info: dict


def cache_dir() -> Path:
    d = Path(os.environ.get("TRUTHGEN_CACHE_DIR", Path(__file__).resolve().parent / "data"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def coefficients(hull: Hull, *, panel_m: float, omega: np.ndarray) -> Coefficients:
    """Solve (or read from the cache) radiation and diffraction of the hull in beam seas."""
    omega = np.asarray(omega, float)
    key = hashlib.sha256(json.dumps({"hull": asdict(hull), "panel_m": panel_m, "omega": omega.tolist(),
                                     "v": 1}, sort_keys=True).encode()).hexdigest()[:16]
    path = cache_dir() / f"coeffs_{key}.npz"
    if path.exists():
        z = np.load(path, allow_pickle=False)
        return Coefficients(z["omega"], z["A"], z["B"], z["X"], json.loads(str(z["info"])))
    os.environ.setdefault("CAPYTAINE_CACHE_DIR", str(ROOT / ".cache" / "capytaine"))
    import capytaine as cpt

    V, F = hull.wetted_mesh(panel_m)
    mesh = cpt.Mesh(vertices=V, faces=F, name="truth_hull")
    z_lid = float(mesh.lowest_lid_position(omega_max=float(omega.max())))
    z_lid = min(max(z_lid, -0.9 * hull.draft), -0.05 * hull.draft)
    lid = mesh.generate_lid(z=z_lid)
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid if lid.nb_faces else None,
                            dofs=cpt.rigid_body_dofs(only=list(DOFS), rotation_center=(0.0, 0.0, hull.kg - hull.draft)),
                            name="truth")
    solver = cpt.BEMSolver(method="direct")
    n = omega.size
    A = np.zeros((n, 3, 3))
    B = np.zeros((n, 3, 3))
    X = np.zeros((n, 3), complex)
    for i, w in enumerate(omega):
        for j, d in enumerate(DOFS):
            r = solver.solve(cpt.RadiationProblem(body=body, omega=float(w), radiating_dof=d, rho=RHO, g=G,
                                                  water_depth=np.inf), keep_details=False)
            for k, d2 in enumerate(DOFS):
                A[i, k, j] = r.added_mass[d2]
                B[i, k, j] = r.radiation_damping[d2]
        pb = cpt.DiffractionProblem(body=body, omega=float(w), wave_direction=math.pi / 2, rho=RHO, g=G,
                                    water_depth=np.inf)
        r = solver.solve(pb, keep_details=False)
        fk = cpt.bem.airy_waves.froude_krylov_force(pb)
        for k, d2 in enumerate(DOFS):
            X[i, k] = r.forces[d2] + fk[d2]
    info = {"panels": int(mesh.nb_faces), "lid_panels": int(lid.nb_faces), "lid_z_m": z_lid, "method": "direct"}
    np.savez(path, omega=omega, A=A, B=B, X=X, info=json.dumps(info))
    return Coefficients(omega, A, B, X, info)


def retardation(coef: Coefficients, *, dt: float, t_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Retardation kernel K(t) (n_t, 3, 3) on t = 0, dt, ..., t_max and A_inf (3, 3).

    K(t) = 2/pi int_0^wmax B(w) cos(w t) dw with B linear between the solved frequencies, zero at w = 0 and
    tapered to zero over the last 15 % of the range (the truncation's ringing); A_inf by Ogilvie's relation
    A(w) + 1/w int K(t) sin(w t) dt, the median over the lower half of the solved frequencies (the truncated
    tail of B(w) spoils the relation at the top of the range: a box's sway damping is still half its peak at
    kT = 2.4)."""
    w = np.concatenate([[0.0], coef.omega])
    Bw = np.concatenate([np.zeros((1, 3, 3)), coef.B])
    wf = np.linspace(0.0, w[-1], 4000)
    Bf = np.stack([np.stack([np.interp(wf, w, Bw[:, i, j]) for j in range(3)], -1) for i in range(3)], -2)
    taper = np.clip((w[-1] - wf) / (0.15 * w[-1]), 0.0, 1.0)
    Bf = Bf * (0.5 - 0.5 * np.cos(math.pi * taper))[:, None, None]
    t = np.arange(0.0, t_max + 0.5 * dt, dt)
    dw = wf[1] - wf[0]
    cw = np.cos(np.outer(t, wf)) * dw
    cw[:, [0, -1]] *= 0.5
    K = (2.0 / math.pi) * np.einsum("tw,wij->tij", cw, Bf)
    lo = coef.omega <= 0.5 * coef.omega.max()
    sw = np.sin(np.outer(coef.omega[lo], t)) * dt
    sw[:, [0, -1]] *= 0.5
    A_inf = np.median(coef.A[lo] + np.einsum("wt,tij->wij", sw, K) / coef.omega[lo][:, None, None], axis=0)
    return K, A_inf
