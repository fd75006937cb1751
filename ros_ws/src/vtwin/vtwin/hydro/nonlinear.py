"""Nonlinear hydrostatic + Froude-Krylov force on the instantaneous wetted surface of the whole hull.

Physics
-------
*Pose.*  ``x6 = (x, y, z, roll, pitch, yaw)``: the CoG's displacement from its rest position
``G0 = model.cog_hydro`` (hydro frame) and Euler angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``
(``docs/conventions.md``).  A hull point with rest position ``r`` (hydro frame) is at
``G + R (r - G0)`` with ``G = G0 + x6[:3]``.

*Waves.*  A long-crested incident wave travelling towards ``beta``, components ``(omega_i, A_i)``
(complex amplitude at the hydro-frame origin), ``k_i`` from the dispersion relation
(:func:`vtwin.hydro.hydrodb.wavenumber`, depth ``h`` finite or infinite).  The caller owns the phasors
``z_i(t) = A_i exp(-i omega_i t)`` and passes ``z`` (complex, ``(n_c,)``) to every evaluation.
With ``s = x cos beta + y sin beta``:

* elevation ``eta(s) = Re sum_i z_i exp(i k_i s)``;
* for ``z <= 0``: ``p = -rho g z + p_d``, ``p_d = rho g Re sum_i z_i f_i(z) exp(i k_i s)``,
  ``f_i = exp(k_i z)`` (deep) or ``cosh(k_i (z + h)) / cosh(k_i h)``;
* for ``0 < z``: hydrostatic extrapolation ``p = rho g (eta(s) - z)`` (continuous at ``z = 0``;
  not clipped at zero: it is only used below the local surface, and as the linear
  extrapolation the clipping needs);
* a point is wet where ``z < eta(s)``.  Each triangle is clipped against the local surface with
  the vertex depths ``d_v = z_v - eta(s_v)`` (linear interpolation along the edges, as
  :func:`vtwin.hydro.hydrostatics.clip_below` does for a plane; ``d <= 0`` counts as wet).

*Force.*  ``F = -int p n dS``, ``M = -int p (r - G) x n dS`` over the hull triangles minus the
open-well prisms (weight -1, as in :class:`~vtwin.hydro.hydrostatics.HydrostaticModel`: the water in
an open well is sea water at the local surface), earth (hydro) axes, moment about the
*instantaneous* CoG, ``(6,)``.  In calm water at rest ``F = (0, 0, rho g V, ~0, ~0, 0)``.

Two evaluations
---------------
:meth:`NonlinearHydro.force_reference` -- plain numpy, no approximation beyond the quadrature:
every triangle clipped with the exact elevation at its vertices, pressure evaluated by the
per-point sums above at the 3 edge midpoints of every wet (sub-)triangle (exact for pressures
linear on the triangle, i.e. for the hydrostatic part).

:meth:`NonlinearHydro.force` / :func:`nl_force_kernel` -- the fast path (numba):

0. **Mesh.**  The vessel's hull mesh at its BEM panel size, except along x where the hull is a prism
   between two offsets stations (the same section at both ends: any spacing along x gives the same
   surface, tested by its volume): there the panels are ``panel / |cos(beta - hull axis)|`` long, at
   most PRISMATIC_STEP_MAX panels -- the same number of points per *apparent* wavelength along x
   as the panel size gives along the waves.  Beam seas: 3x longer midbody panels (the triangle
   counts are in benchmarks/results/timedomain.txt); head seas: no change.  ``prismatic_step_m=None``
   keeps the BEM mesh.
1. **Split at build time.**  DEEP triangles have every vertex at rest below ``-band_depth_m``
   (default ``4 sigma_eta + motion_margin_m``: the trough bound of the sea state plus a motion
   margin of 2 m); BAND triangles are the rest, deck and everything above included.
2. **Body-following s-grid.**  The phasors are moved to the instantaneous CoG,
   ``Z_i = z_i exp(i k_i s_G)`` (from the grid's cos/sin table and a 7th-order Taylor step: no
   sincos), and ``eta`` and ``L`` depth-mode series are tabulated on a grid of ``s - s_G``
   covering the hull +- ``s_margin_m``, spacing ``h = min(lambda_min / 12, panel / 2)``: one
   float32 product ``(L + 1, n_c) @ (n_c, n_s)`` per call.  Following the body instead of an
   earth-fixed grid gives no limit on the horizontal excursion and the DEEP translation exactly
   (step 5).  Linear interpolation: error ``<= sum_i |z_i| (k_i h)^2 / 8`` (3.4 % of the
   *shortest* component's amplitude; a few mm, ~2e-3 sigma_eta RMS, in a JONSWAP sea whose short
   components are small -- tested).  Only the grid points the hull spans at the pose are computed
   (its rest bounding box rotated: in beam seas the beam, not the grid's margins), the whole grid
   when a point can leave it or for :meth:`NonlinearHydro.field_fast`; the force is the same (tested).
3. **Depth modes instead of a z-grid.**  ``f_i(z) - 1`` on ``[z_bot, 0]`` is approximated by
   ``sum_l c_il phi_l(z)``, ``phi_l`` the leading right singular vectors of ``|A_i| (f_i(z_j) - 1)``
   (amplitude weighted: optimal in the RMS pressure error for this sea), the smallest rank ``L``
   with relative RMS error <= ``BASIS_TOL`` = 2e-3 (``L = 3`` down to ~30 m).  Then
   ``p_d / (rho g) = eta(s) + sum_l phi_l(z) Q_l(s)``, ``Q_l(s) = Re sum_i c_il Z_i e^{i k_i s}``,
   and as ``phi_l(0) = 0`` exactly, ``phi_l(min(z, 0))`` also gives the hydrostatic extrapolation
   above ``z = 0``.  ``phi_l`` is tabulated every 5 cm (linear, ``(k dz)^2 / 8 < 1e-4``).  Points
   outside the tables (``s`` beyond the margin, ``z < z_bot``) are evaluated by the exact sums and
   counted (``exact_point_count``).  Pressure error, tested: ~1 mm of head RMS.
4. **BAND: pressure at the vertices (P1), wet vertices aggregated.**  The pressure is computed at
   the band vertices and taken linear on each triangle: exact for the hydrostatic part, ``O((k
   l)^2)`` of the dynamic part for a triangle of size ``l`` -- the order of the reference's midpoint
   rule -- from 1/6 of the pressure evaluations (a vertex is shared by ~6 triangles).  Integrated in
   the rest (body) axes, ``F_rest = sum_v p_v W_v`` over the wet vertices with weights ``W_v`` (6,)
   precomputed from the triangles around ``v``: a fully wet triangle costs nothing beyond its
   vertices.  The waterline triangles (wet and dry vertices) are corrected exactly (their dry
   sub-triangle of the linear pressure removed); they are found from the wet vertices within one
   edge of the surface (``|d_u - d_v| <= (|a| + slope |b|) . |r_u - r_v|``), not by a scan.
   The band vertices are split into 8 buckets (hull side x quarter of the length), each sorted by
   rest height: in each, those surely above the local crest (the highest grid elevation over the
   bucket's s-range, the bucket's box rotated) are skipped in one step.  The rest go through three
   passes with unsigned indices (numba then drops the negative-index wrap-around test and the loops
   vectorise): cells, pressures and states (the 3 depth modes written out; fewer are padded with
   zero modes), then the six weighted sums as dot products.  ``F = R F_rest[:3]``, ``M = R F_rest[3:]``.
5. **DEEP: O(1) hydrostatics, O(n_c) Froude-Krylov.**  ``-rho g z`` is linear in the rest
   positions once ``R, x`` are given: ``F_rest = rho g (G_z S1 + S2 a)``, ``M_rest = rho g (G_z T1
   + T2 a)``, ``a = R^T e_z``, ``S1 = sum n A``, ``S2 = int n r^T dS``, ``T1 = int r x n dS``, ``T2 =
   int (r x n) r^T dS`` (rest positions about G0; exact, tested against the per-triangle sum).  The
   dynamic part is the reference's 3-midpoint integral at the rest position, ``Phi_i`` (n_c x 6),
   moved exactly by the translation (``exp(k_i dz)``, the phase ``exp(i k_i s_G)``; finite depth:
   two exponentials ``exp(+-k z)``) and corrected to *first order in the rotation* (beyond the brief,
   which allowed to ignore it: at 5 deg of yaw the bow of a 170 m hull moves 7 m across beam seas):
   the body sees the wave vector ``R^T q``, so ``Phi_i + Psi_i (R^T - I) q_i`` with ``Psi_i = int
   e^{q_i . r} [n; r x n] r^T dS`` precomputed.  Neglected: the second-order remainder, estimated per
   call (RMS of ``|Z_i| |Phi_i| (k_i r_w)^2 / 2``, ``r_w`` the rotation's reach over the DEEP set).
   The DEEP set must stay wet: every vertex of a DEEP triangle is checked (``z < min(eta_min, 0) -
   margin`` first, cheap; else against its local elevation; ``margin`` = the grid's error bound).
   If it could be dry, or the rotation remainder exceeds ``ROTATION_TOL`` = 1e-3 of ``rho g V``,
   the whole hull goes through the band path for that call (exact hydrostatics, grid-based
   dynamic pressure; the extra cost is the DEEP-only vertices' pressures, against the reference's
   ~0.4 s) and ``fallback_count`` grows.

Compilation: the kernel and its helpers allocate nothing and are compiled without numba's runtime
(``_nrt=False``), as are the RK4 step functions that call them: with it, every call increments and
decrements the reference counts of its 20-65 array arguments, which cost more than the arithmetic
(an RK4 derivative took 10x longer with it).

Accuracy against the reference (``tests/test_nonlinear.py``: random poses, 200-component JONSWAP,
Hs 4.5 m, deep and finite depth, wells): every component within 0.5 % of the norm, seen <= 7e-4
(forces, and moments divided by the half-length).  ``benchmarks/timedomain.py`` measures it on the
poses of runs at the time-domain validation page's sea states, and the cost per call by stage
(:data:`PROFILE_STAGES`, :meth:`NonlinearHydro.set_profile_stop`): its ``results/timedomain.txt``
has the figures.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.hydro.hydrodb import wavenumber
from vtwin.hydro.hydrostatics import clip_wet

try:
    from numba import njit, uint64
except ImportError:  # pragma: no cover - numba is a hard dependency of the fast path
    def njit(*a, **k):
        if a and callable(a[0]):
            return a[0]
        return lambda f: f

    uint64 = int

_FM = {"nsz", "arcp", "contract", "reassoc"}  # no nnan/ninf: the kernel relies on comparisons with inf
BASIS_TOL = 2e-3  # relative RMS error of the depth modes (see module docstring, step 3)
BASIS_MAX_RANK = 6  # at most this many depth modes (each costs a term per vertex; 3 are written out)
Z_TABLE_STEP_M = 0.05
GRID_POINTS_PER_WAVELENGTH = 12
KERNEL_ARG_NAMES = ("fp", "ip", "comp", "C", "S", "cm", "ztab", "VT", "VX", "VY", "VZ", "Wb", "Wa", "T", "NA",
                    "vt_start", "vt_adj", "DXYZ", "dvert", "deep_hs", "K", "fam", "Q", "Y", "a32", "b32", "Qt", "zp",
                    "vw", "st", "cand", "plist", "o42", "R", "ZZ", "MI", "FR", "JI", "FZ", "PW", "CF", "FS", "BS", "BB",
                    "PC", "ADJ6", "HIGH", "DH", "KV", "CT", "ST")
"""Names of :attr:`NonlinearHydro.kernel_args`, in order (see :func:`nl_force_kernel`)."""

# int parameter slots of the kernel (ip array)
_IP_NBV, _IP_NV, _IP_NBT, _IP_NT, _IP_L, _IP_FINITE, _IP_NDV, _IP_STOP, _IP_FULL_GRID = range(9)
PROFILE_STAGES = ("wave field (phasors at the CoG, s-grid)", "DEEP-set dry and rotation checks",
                  "vertex pressures and sums", "waterline search", "waterline triangles (clipping)",
                  "DEEP closed form + Froude-Krylov")
"""Stages of nl_force_kernel; :meth:`NonlinearHydro.set_profile_stop` ends a call after one (profiling)."""
# float parameter slots (fp array)
(_FP_RHOG, _FP_CB, _FP_SB, _FP_G0X, _FP_G0Y, _FP_G0Z, _FP_S0, _FP_INVH, _FP_ZBOT, _FP_INVDZ,
 _FP_DEPTH) = range(11)
_FP_BOX = 11  # 6 slots: bounding box (lo, hi) of the rest positions about G0
_FP_DEEPR = 17  # 3 slots: largest |x|, |y|, |z| of the DEEP vertices about G0
_FP_FSCALE = 20  # rho g V, N: scale of the DEEP linearisation's error budget
PRISMATIC_STEP_MAX = 3.0  # longest panel along x in a prismatic stretch, in panel sizes (NonlinearHydro)
ROTATION_TOL = 1e-3  # DEEP Froude-Krylov: second-order rotation remainder allowed (RMS), fraction of rho g V


# ============================================================================ numba kernels
@njit(cache=True, fastmath=_FM, _nrt=False)
def _rotation(phi, theta, psi, R):
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    R[0, 0] = cp * ct
    R[0, 1] = cp * st * sf - sp * cf
    R[0, 2] = cp * st * cf + sp * sf
    R[1, 0] = sp * ct
    R[1, 1] = sp * st * sf + cp * cf
    R[1, 2] = sp * st * cf - cp * sf
    R[2, 0] = -st
    R[2, 1] = ct * sf
    R[2, 2] = ct * cf


@njit(cache=True, fastmath=_FM, inline="always")
def _depth_factor(k, z, depth):
    """cosh(k (z + h)) / cosh(k h) in a form that is stable for large k h (exp(k z) for h = inf)."""
    return math.exp(k * z) * (1.0 + math.exp(-2.0 * k * (z + depth))) / (1.0 + math.exp(-2.0 * k * depth))


@njit(cache=True, fastmath=_FM, inline="always")
def _exact_point(zz, s, zp, comp, depth, rho_g):
    """Exact (eta, p) at a point from the per-component sums (phasors zp relative to s_G)."""
    n_c = comp.shape[0]
    eta = 0.0
    pd = 0.0
    zc = min(zz, 0.0)
    for i in range(n_c):
        th = comp[i, 0] * s
        re = zp[0, i] * math.cos(th) - zp[1, i] * math.sin(th)
        eta += re
        pd += re * _depth_factor(comp[i, 0], zc, depth)
    if zz > 0.0:
        return eta, rho_g * (eta - zz)
    return eta, rho_g * (pd - zz)


@njit(cache=True, fastmath=_FM, _nrt=False)
def _grid(zp, cm, C, S, Q, Y, a32, b32, Qt, m_lo, m_hi):
    """Qt[m, 2l] = Q_l(s_m) = sum_i c_il Re(Z_i e^{i k_i s_m}), Qt[m, 2l+1] = forward difference.

    Only for the grid points m_lo..m_hi (those the hull spans at this pose; the differences up to
    m_hi - 1).  float32 products (``Y_i = Re(Z_i e^{i k_i s_m})`` then ``Q = c Y``, four components at
    a time): the sums are ~1e-6 m accurate, far below the interpolation error, at half the memory
    traffic.  Unsigned loop indices: no negative-index wrap-around test, so the loops vectorise.
    """
    n_c, n_s = C.shape
    L1 = cm.shape[0]
    lo = uint64(m_lo)
    hi = uint64(m_hi + 1)
    for i in range(n_c):  # flush what would be a float32 subnormal (100x slower arithmetic) to zero
        a32[i] = zp[0, i] if abs(zp[0, i]) > 1e-30 else 0.0
        b32[i] = zp[1, i] if abs(zp[1, i]) > 1e-30 else 0.0
    for l in range(L1):
        for m in range(lo, hi):
            Q[l, m] = 0.0
    n4 = n_c - n_c % 4
    for i in range(0, n4, 4):
        for q in range(4):
            aq = a32[i + q]
            bq = b32[i + q]
            for m in range(lo, hi):
                Y[q, m] = aq * C[i + q, m] - bq * S[i + q, m]
        for l in range(L1):
            c0 = cm[l, i]
            c1 = cm[l, i + 1]
            c2 = cm[l, i + 2]
            c3 = cm[l, i + 3]
            for m in range(lo, hi):
                Q[l, m] += (c0 * Y[0, m] + c1 * Y[1, m]) + (c2 * Y[2, m] + c3 * Y[3, m])
    for i in range(n4, n_c):
        aq = a32[i]
        bq = b32[i]
        for m in range(lo, hi):
            Y[0, m] = aq * C[i, m] - bq * S[i, m]
        for l in range(L1):
            c0 = cm[l, i]
            for m in range(lo, hi):
                Q[l, m] += c0 * Y[0, m]
    for m in range(lo, hi):
        for l in range(L1):
            Qt[m, 2 * l] = Q[l, m]
    for m in range(m_lo, m_hi):
        for l in range(L1):
            Qt[m, 2 * l + 1] = Qt[m + 1, 2 * l] - Qt[m, 2 * l]
    for l in range(L1):
        Qt[m_hi, 2 * l + 1] = 0.0


@njit(cache=True, fastmath=_FM, inline="always")
def _waterline_correction(ax, ay, az, bx, by, bz, cx, cy, cz, da, db, dc, pa, pb, pc, nx, ny, nz, sign):
    """Correction of the vertex-aggregated sum for a waterline triangle (scalars only: no array refcounts).

    Vertex ``a`` is the odd one: the single wet vertex (``sign = -1``) or the single dry one
    (``sign = +1``).  The vertex sum holds ``-p_v w_v`` for every wet vertex, ``w_v = (NA/3, (r_v +
    r_sum)/12 x NA)`` (the P1 integral of the triangle is ``sum_v p_v w_v``).  The wet part is the
    sub-triangle ``(a, a + tb (b - a), a + tc (c - a))`` (one wet vertex) or the full triangle minus
    it (two): correction ``sign (I_sub - p_a w_a)``, ``I_sub`` the sub-triangle's P1 integral.
    """
    eb = da - db  # nonzero: a is on the other side of the surface from b and c
    ec = da - dc
    r = da / (eb * ec)  # one division instead of two
    tb = r * ec
    tc = r * eb
    qb = pa + tb * (pb - pa)
    qc = pa + tc * (pc - pa)
    ps = pa + qb + qc
    alpha = tb * tc
    f = sign * (alpha * ps - pa) / 3.0
    qbx, qby, qbz = ax + tb * (bx - ax), ay + tb * (by - ay), az + tb * (bz - az)
    qcx, qcy, qcz = ax + tc * (cx - ax), ay + tc * (cy - ay), az + tc * (cz - az)
    h = sign * alpha / 12.0
    k = -sign * pa / 12.0
    X = h * (pa * ax + qb * qbx + qc * qcx + ps * (ax + qbx + qcx)) + k * (2.0 * ax + bx + cx)
    Y = h * (pa * ay + qb * qby + qc * qcy + ps * (ay + qby + qcy)) + k * (2.0 * ay + by + cy)
    Z = h * (pa * az + qb * qbz + qc * qcz + ps * (az + qbz + qcz)) + k * (2.0 * az + bz + cz)
    return f * nx, f * ny, f * nz, Y * nz - Z * ny, Z * nx - X * nz, X * ny - Y * nx


@njit(cache=True, fastmath=_FM, _nrt=False)
def _vertex_prepass(VX, VY, VZ, lo, hi, Gz, a0, a1, a2, b0, b1, b2, s0, inv_h, z_bot, inv_dz, n_zt, ZZ, MI, FR, JI, FZ):
    """Vertex heights and table cells, branch-free over 1-D arrays so that it vectorises (SIMD).

    Returns how many vertices lie below the depth table (their cell is clamped to its bottom).
    """
    n_below = 0
    for v in range(uint64(lo), uint64(hi)):  # unsigned: no negative-index wrap-around test, so it vectorises
        x = VX[v]
        y = VY[v]
        zr = VZ[v]
        zz = Gz + a0 * x + a1 * y + a2 * zr
        u = (b0 * x + b1 * y + b2 * zr - s0) * inv_h
        m = int(u)
        ZZ[v] = zz
        MI[v] = m
        FR[v] = u - m
        uz = (min(zz, 0.0) - z_bot) * inv_dz
        n_below += uz < 0.0
        uz = max(uz, 0.0)
        j = min(int(uz), n_zt - 2)
        JI[v] = j
        FZ[v] = uz - j
    return n_below


@njit(cache=True, fastmath=_FM, inline="always")
def _modes(eta, L, Qt, m, fr, ztab, j, fz):
    """p_d / (rho g) at a point from its s-cell (m, fr) and z-cell (j, fz): eta + sum_l phi_l(z) Q_l(s)."""
    pd = eta
    for l in range(L):
        pd += (ztab[j, 2 * l] + fz * ztab[j, 2 * l + 1]) * (Qt[m, 2 * l + 2] + fr * Qt[m, 2 * l + 3])
    return pd


@njit(cache=True, fastmath=_FM, inline="always")
def _store_vertex(v, zz, eta, p, vw, st, PW, CF, DXYZ, cx, cy, cz, margin):
    """A computed vertex's d = z - eta, pressure and state (0 wet, 3 dry), its wet pressure PW and CF = 1
    for a wet vertex that can have a dry neighbour (``d > -c . |r_u - r_v|``)."""
    d = zz - eta
    vw[0, v] = d
    vw[1, v] = p
    wet = d <= 0.0
    st[v] = 0 if wet else 3
    PW[v] = p if wet else 0.0
    CF[v] = wet & (d > -(cx * DXYZ[0, v] + cy * DXYZ[1, v] + cz * DXYZ[2, v] + margin))


@njit(cache=True, fastmath=_FM, _nrt=False)
def _vertex_pressures(lo, hi, L, rho_g, ZZ, MI, FR, JI, FZ, Qt, ztab, vw, st, PW, CF, DXYZ, cx, cy, cz, margin):
    """Inside the tables: elevation, pressure and state of vertices lo..hi-1 (from the prepass's cells).

    Writes ``vw[0] = d = z - eta``, ``vw[1] = p``, ``st`` (0 wet, 3 dry), ``PW = p`` where wet (else 0)
    and ``CF`` = 1 for a wet vertex that can have a dry neighbour (``d > -c . |r_u - r_v|``).  No
    reduction and no data-dependent store, unsigned indices: the loop vectorises (gathers from the
    small tables).  ``L = 3`` (the build pads fewer modes with zero modes to 3) is written out.
    """
    for v in range(uint64(lo), uint64(hi)):  # unsigned index (see _vertex_prepass)
        zz = ZZ[v]
        m = uint64(MI[v])
        j = uint64(JI[v])
        fr = FR[v]
        fz = FZ[v]
        eta = Qt[m, 0] + fr * Qt[m, 1]
        if L == 3:
            pd = (eta + (ztab[j, 0] + fz * ztab[j, 1]) * (Qt[m, 2] + fr * Qt[m, 3])
                  + (ztab[j, 2] + fz * ztab[j, 3]) * (Qt[m, 4] + fr * Qt[m, 5])
                  + (ztab[j, 4] + fz * ztab[j, 5]) * (Qt[m, 6] + fr * Qt[m, 7]))
        else:
            pd = _modes(eta, L, Qt, m, fr, ztab, j, fz)
        _store_vertex(v, zz, eta, rho_g * (pd - zz), vw, st, PW, CF, DXYZ, cx, cy, cz, margin)


@njit(cache=True, fastmath=_FM, _nrt=False)
def _weighted_sums(lo, hi, PW, W, F):
    """F[k] += sum_v PW[v] W[k, v], k = 0..5 (contiguous rows: six vectorised dot products)."""
    for k in range(6):
        acc = 0.0
        for v in range(uint64(lo), uint64(hi)):  # unsigned index (see _vertex_prepass)
            acc += PW[v] * W[k, v]
        F[k] += acc


@njit(cache=True, _nrt=False)
def _compress(lo, hi, CF, cand, n):
    """Append the vertices v in lo..hi-1 with CF[v] to cand[n:], return the new count."""
    for v in range(uint64(lo), uint64(hi)):
        cand[n] = v
        n += CF[v]
    return n


@njit(cache=True, fastmath=_FM, _nrt=False)
def nl_force_kernel(x6, z, out, counters, fp, ip, comp, C, S, cm, ztab, VT, VX, VY, VZ, Wb, Wa, T, NA, vt_start,
                    vt_adj, DXYZ, dvert, deep_hs, K, fam, Q, Y, a32, b32, Qt, zp, vw, st, cand, plist, o42, R,
                    ZZ, MI, FR, JI, FZ, PW, CF, FS, BS, BB, PC, ADJ6, HIGH, DH, KV, CT, ST):
    """Pressure force and moment (6,) on the instantaneous wetted hull; see the module docstring.

    Arguments (numpy arrays; ``NonlinearHydro.kernel_args`` holds everything after ``counters`` in
    this order, so a caller's njit loop does ``nl_force_kernel(x6, z, out, counters, *args)``):

    x6 : float64 (6,) pose (m, rad)
    z : complex128 (n_c,) phasors z_i(t) = A_i exp(-i omega_i t), m
    out : float64 (6,) result: force (N) and moment about the instantaneous CoG (N m), hydro axes
    counters : int64 (4,), incremented: [0] fallbacks (whole hull: the DEEP set could be dry or the
        rotation is too large for its linearisation), [1] points evaluated by the exact
        sums, [2] calls, [3] waterline triangles
    fp : float64 (21,) rho g, cos beta, sin beta, G0 (3), s-grid start, 1/h, z_bot, 1/dz, depth,
        bounding box of the rest positions about G0 (lo (3), hi (3)), largest |x|, |y|, |z| of the DEEP
        vertices, rho g V
    ip : int64 (9,) band vertices, vertices, band triangles, triangles, L, finite depth, deep-check vertices,
        profiling stop (0: none), full grid (1: every grid point, else only those the hull spans)
    comp : (n_c, 2) [k_i, (k_i h)^2 / 8 * 1.01]
    C, S : float32 (n_c, n_s) cos(k_i s_m), sin(k_i s_m)
    cm : float32 (L + 1, n_c) depth-mode coefficients c_il (row 0 = 1)
    ztab : (n_zt, 2 L) depth modes phi_l(z_j) and their forward differences
    VT : (3, n_v) rest vertex positions relative to G0, band vertices first (each part by rest z);
        VX, VY, VZ : the same as three 1-D arrays
    Wb, Wa : (6, n_bv), (6, n_v) per-vertex weights, band set and whole hull: F_rest = sum_v p_v W[:, v]
    T : int32 (n_t, 3) triangles (band first); NA : (n_t, 3) weighted area vectors (wells -1)
    vt_start : int64 (n_v + 1,), vt_adj : int32 (., 3) [triangle, next vertex, previous vertex] around
        each vertex; DXYZ : float32 (3, n_v) largest |dx|, |dy|, |dz| of its edges
    dvert : int32 (n_dv,) vertices of DEEP triangles; deep_hs : (6, 4) [S1 | S2] / [T1 | T2]
    K : (2 n_e, 42) DEEP Froude-Krylov rows for Re z / Im z: [Re Phi | Re sigma Psi | Im Psi];
    fam : (n_e, 4) [k, sigma, component, |Phi[:3]|] (n_e = n_c deep water, 2 n_c finite depth)
    Q, Y, a32, b32, Qt, zp, vw, st, cand, plist, o42, R : work arrays, float32 (L+1, n_s), float32 (4, n_s),
        float32 (n_c,) x 2, (n_s, 2 (L+1)), (2, n_c), (2, n_v) [d, p], int8 (n_v,), int32 (n_v,), int32 (n_t,),
        (48,), (3, 3), ZZ, MI, FR, JI, FZ : (n_v,) float, int64, float, int64, float, and PW (n_v,) float,
        CF (n_v,) int64, FS (6,)
    BS : int64 (n_b + 2,) segment starts: n_b band buckets (hull side x length quarter), then the
        DEEP-only vertices, then n_v; BB : (n_b + 1, 6) their boxes (x, y, z lo/hi, rest about G0)
    PC : int64 (2,), incremented: vertices whose pressure was computed, waterline candidates (profile)
    ADJ6 : int32 (n_v, 6, 3) vt_adj per vertex at a fixed width, padded with (n_t, v, v); HIGH : int8 (n_v,)
        1 where a vertex has more than 6 triangles (then vt_start/vt_adj are read)
    DH : (3, n_h) the vertices of the convex hull of the DEEP vertices (rest, about G0)
    KV : (n_c,) k_i; CT, ST : float32 (n_s, n_c) C and S transposed (the row at the CoG, contiguous)
    """
    rho_g = fp[_FP_RHOG]
    cb = fp[_FP_CB]
    sb = fp[_FP_SB]
    s0 = fp[_FP_S0]
    inv_h = fp[_FP_INVH]
    z_bot = fp[_FP_ZBOT]
    inv_dz = fp[_FP_INVDZ]
    depth = fp[_FP_DEPTH]
    L = ip[_IP_L]
    n_s = C.shape[1]
    n_c = z.shape[0]
    counters[2] += 1
    # ------------------------------------------------------------ pose
    _rotation(x6[3], x6[4], x6[5], R)
    Gz = fp[_FP_G0Z] + x6[2]
    a0, a1, a2 = R[2, 0], R[2, 1], R[2, 2]  # z' = Gz + a . r
    b0 = cb * R[0, 0] + sb * R[1, 0]  # s' - s_G = b . r
    b1 = cb * R[0, 1] + sb * R[1, 1]
    b2 = cb * R[0, 2] + sb * R[1, 2]
    sG = (fp[_FP_G0X] + x6[0]) * cb + (fp[_FP_G0Y] + x6[1]) * sb
    # ------------------------------------------------------------ phasors at the CoG, grid
    s_hi = s0 + (n_s - 1) / inv_h
    margin = 1e-5  # bound of the grid's error in eta, m: float32 sums (~1e-6 m) + linear interpolation
    # exp(i k s_G) = its table value at the nearest grid point times a short Taylor series (no sincos)
    ug = (sG - s0) * inv_h
    table = (ug >= -0.5) & (ug < n_s - 0.5)
    mg = int(round(ug)) if table else 0
    dsg = sG - (s0 + mg / inv_h)
    if table:  # the grid's row at the CoG (CT, ST: the tables transposed) and the Taylor step: vectorises
        mr = uint64(mg)
        for i in range(n_c):
            x = KV[i] * dsg  # |x| <= pi / 12: truncation < 6e-10
            x2 = x * x
            cd = 1.0 - 0.5 * x2 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0))
            sd = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)))
            cg = CT[mr, i]
            sg = ST[mr, i]
            c = cg * cd - sg * sd
            sn = sg * cd + cg * sd
            zr = z[i].real
            zi = z[i].imag
            zp[0, i] = zr * c - zi * sn
            zp[1, i] = zr * sn + zi * c
    else:
        for i in range(n_c):
            th = comp[i, 0] * sG
            c = math.cos(th)
            sn = math.sin(th)
            zr = z[i].real
            zi = z[i].imag
            zp[0, i] = zr * c - zi * sn
            zp[1, i] = zr * sn + zi * c
    for i in range(n_c):
        margin += (abs(z[i].real) + abs(z[i].imag)) * comp[i, 1]
    # can any hull point leave the s-grid (bounding box of the rest positions, rotated)?  If not, the
    # grid is needed only where the hull is: points m_lo..m_hi
    s_lo_b = 0.0
    s_hi_b = 0.0
    for k, bk in enumerate((b0, b1, b2)):
        lo_k = fp[_FP_BOX + k]
        hi_k = fp[_FP_BOX + 3 + k]
        s_lo_b += min(bk * lo_k, bk * hi_k)
        s_hi_b += max(bk * lo_k, bk * hi_k)
    inside = (s_lo_b >= s0) & (s_hi_b < s_hi)
    m_lo = 0
    m_hi = n_s - 1
    if inside and ip[_IP_FULL_GRID] == 0:
        m_lo = int((s_lo_b - s0) * inv_h)
        m_hi = min(int((s_hi_b - s0) * inv_h) + 1, n_s - 1)
    _grid(zp, cm, C, S, Q, Y, a32, b32, Qt, m_lo, m_hi)
    if ip[_IP_STOP] == 1:  # profiling only (set_profile_stop)
        return
    eta_min = np.inf
    eta_max = -np.inf
    slope = 0.0
    for m in range(m_lo, m_hi + 1):
        e = Qt[m, 0]
        eta_min = min(eta_min, e)
        eta_max = max(eta_max, e)
        slope = max(slope, abs(Qt[m, 1]))
    slope *= inv_h
    # ------------------------------------------------------------ can the DEEP set be dry?
    mode_all = False
    ndv = ip[_IP_NDV]
    if ndv > 0:
        # the DEEP Froude-Krylov is first order in the rotation: size of the remainder, RMS over random
        # phases of |Z_i| |Phi_i| (k_i r_w)^2 / 2, r_w >= |(R^T - I) q_i . r| / k_i over the DEEP set
        r_w = ((abs(b0 - cb) + abs(a0)) * fp[_FP_DEEPR] + (abs(b1 - sb) + abs(a1)) * fp[_FP_DEEPR + 1]
               + (abs(b2) + abs(a2 - 1.0)) * fp[_FP_DEEPR + 2])
        e2 = 0.0
        for e in range(fam.shape[0]):
            i = int(fam[e, 2])
            x = fam[e, 0] * r_w
            t = (zp[0, i] * zp[0, i] + zp[1, i] * zp[1, i]) * (fam[e, 3] * 0.5 * x * x) ** 2
            e2 += t
        mode_all = e2 > (ROTATION_TOL * fp[_FP_FSCALE]) ** 2
        thr = min(eta_min, 0.0) - margin
        # the highest DEEP vertex is a vertex of the set's convex hull (DH): if it is surely below every
        # trough, so is the whole set, and the per-vertex test is skipped
        z_top = -np.inf
        for q in range(DH.shape[1]):
            z_top = max(z_top, a0 * DH[0, q] + a1 * DH[1, q] + a2 * DH[2, q])
        n_check = ndv if (not mode_all and Gz + z_top >= thr) else 0
        for q in range(n_check):
            v = dvert[q]
            zz = Gz + a0 * VT[0, v] + a1 * VT[1, v] + a2 * VT[2, v]
            if zz < thr:
                continue
            if zz >= -margin:
                mode_all = True
                break
            s = b0 * VT[0, v] + b1 * VT[1, v] + b2 * VT[2, v]
            if s < s0 or s >= s_hi:
                eta, p = _exact_point(zz, s, zp, comp, depth, rho_g)
            else:
                u = (s - s0) * inv_h
                m = int(u)
                eta = Qt[m, 0] + (u - m) * Qt[m, 1]
            if zz - eta >= -margin:
                mode_all = True
                break
        if mode_all:
            counters[0] += 1
    if ip[_IP_STOP] == 2:  # profiling only (set_profile_stop)
        return
    nvm = ip[_IP_NV] if mode_all else ip[_IP_NBV]
    ntm = ip[_IP_NT] if mode_all else ip[_IP_NBT]
    W = Wa if mode_all else Wb
    # ------------------------------------------------------------ vertices: wet ones summed with their weights
    # (hot loops are written out: numba helpers taking arrays cost reference counting per call)
    n_zt = ztab.shape[0]
    F0 = 0.0
    F1 = 0.0
    F2 = 0.0
    F3 = 0.0
    F4 = 0.0
    F5 = 0.0
    n_exact_s = 0
    n_exact_z = 0
    n_below = 0
    n_cand = 0
    # candidate threshold: |d_u - d_v| <= c . |r_u - r_v| componentwise (rotation + elevation slope)
    cx = abs(a0) + slope * abs(b0)
    cy = abs(a1) + slope * abs(b1)
    cz = abs(a2) + slope * abs(b2)
    n_seg = BS.shape[0] - 2  # band buckets; segment n_seg is the DEEP-only vertices (whole-hull calls)
    for seg in range(n_seg + 1 if mode_all else n_seg):
        lo = BS[seg]
        hi = BS[seg + 1]
        # each segment is sorted by rest z: above z_cut every vertex is surely dry (far), nothing to compute.
        # Its box bounds the rise a0 x + a1 y and the s-range, so the local crest, not the hull's highest
        v_cut = hi
        if inside and a2 > 0.0 and hi > lo:
            rise = min(a0 * BB[seg, 0], a0 * BB[seg, 1]) + min(a1 * BB[seg, 2], a1 * BB[seg, 3])
            s_a = (min(b0 * BB[seg, 0], b0 * BB[seg, 1]) + min(b1 * BB[seg, 2], b1 * BB[seg, 3])
                   + min(b2 * BB[seg, 4], b2 * BB[seg, 5]))
            s_b = (max(b0 * BB[seg, 0], b0 * BB[seg, 1]) + max(b1 * BB[seg, 2], b1 * BB[seg, 3])
                   + max(b2 * BB[seg, 4], b2 * BB[seg, 5]))
            m_a = max(int((s_a - s0) * inv_h), m_lo)
            m_b = min(int((s_b - s0) * inv_h) + 1, m_hi)
            e_top = -np.inf
            for m in range(m_a, m_b + 1):
                e_top = max(e_top, Qt[m, 0])
            z_cut = (e_top - Gz - rise) / a2
            v_cut = lo + np.searchsorted(VT[2, lo:hi], z_cut, side="right")
        for v in range(uint64(v_cut), uint64(hi)):  # surely dry, far from the surface
            st[v] = 2
        PC[0] += v_cut - lo
        if inside:
            n_below += _vertex_prepass(VX, VY, VZ, lo, v_cut, Gz, a0, a1, a2, b0, b1, b2, s0, inv_h, z_bot, inv_dz,
                                       n_zt, ZZ, MI, FR, JI, FZ)
            _vertex_pressures(lo, v_cut, L, rho_g, ZZ, MI, FR, JI, FZ, Qt, ztab, vw, st, PW, CF, DXYZ, cx, cy,
                              cz, margin)
        else:
            for v in range(lo, v_cut):  # some hull point can leave the s-grid (rare): exact sums where needed
                zz = Gz + a0 * VX[v] + a1 * VY[v] + a2 * VZ[v]
                s = b0 * VX[v] + b1 * VY[v] + b2 * VZ[v]
                if s < s0 or s >= s_hi:  # beyond the grid, exact sums
                    eta, p = _exact_point(zz, s, zp, comp, depth, rho_g)
                    n_exact_s += 1
                else:
                    u = (s - s0) * inv_h
                    m = int(u)
                    fr = u - m
                    eta = Qt[m, 0] + fr * Qt[m, 1]
                    uz = (min(zz, 0.0) - z_bot) * inv_dz
                    n_below += uz < 0.0
                    uz = max(uz, 0.0)
                    j = min(int(uz), n_zt - 2)
                    p = rho_g * (_modes(eta, L, Qt, m, fr, ztab, j, uz - j) - zz)
                _store_vertex(v, zz, eta, p, vw, st, PW, CF, DXYZ, cx, cy, cz, margin)
        for k in range(6):
            FS[k] = 0.0
        _weighted_sums(lo, v_cut, PW, W, FS)
        F0 += FS[0]
        F1 += FS[1]
        F2 += FS[2]
        F3 += FS[3]
        F4 += FS[4]
        F5 += FS[5]
        n_cand = _compress(lo, v_cut, CF, cand, n_cand)
    if ip[_IP_STOP] == 3:  # profiling only (set_profile_stop)
        return
    if n_below > 0:  # below the depth table: exact pressure (the state, from the grid elevation, is kept)
        for v in range(nvm):
            if st[v] == 2:
                continue
            zz = Gz + a0 * VT[0, v] + a1 * VT[1, v] + a2 * VT[2, v]
            s = b0 * VT[0, v] + b1 * VT[1, v] + b2 * VT[2, v]
            if zz < z_bot and s >= s0 and s < s_hi:
                eta, p = _exact_point(zz, s, zp, comp, depth, rho_g)
                if st[v] == 0:
                    dp = p - vw[1, v]
                    F0 += dp * W[0, v]
                    F1 += dp * W[1, v]
                    F2 += dp * W[2, v]
                    F3 += dp * W[3, v]
                    F4 += dp * W[4, v]
                    F5 += dp * W[5, v]
                vw[1, v] = p
                n_exact_z += 1
    counters[1] += n_exact_s + n_exact_z
    PC[1] += n_cand
    # ------------------------------------------------------------ waterline triangles
    n_part = 0
    if n_exact_s > 0:  # exact elevations break the candidate bound: look at every triangle
        for t in range(ntm):
            nw = int(st[T[t, 0]] == 0) + int(st[T[t, 1]] == 0) + int(st[T[t, 2]] == 0)
            if nw == 1 or nw == 2:
                plist[n_part] = t
                n_part += 1
    else:
        for q in range(n_cand):
            vi = cand[q]
            if HIGH[vi]:  # more than 6 triangles around it (rare): the compressed rows
                for e in range(vt_start[vi], vt_start[vi + 1]):
                    t = vt_adj[e, 0]
                    iu = vt_adj[e, 1]
                    iw = vt_adj[e, 2]
                    wu = st[iu] == 0
                    ww = st[iw] == 0
                    # waterline triangle, taken once: from its wet vertex of lowest index
                    take = (t < ntm) & ~(wu & ww) & ((vi < iu) | ~wu) & ((vi < iw) | ~ww)
                    plist[n_part] = t
                    n_part += take
                continue
            v = uint64(vi)
            for e in range(6):  # fixed width (padded with a triangle index >= ntm): unrolled, no wrap-around
                t = ADJ6[v, e, 0]
                iu = uint64(ADJ6[v, e, 1])
                iw = uint64(ADJ6[v, e, 2])
                wu = st[iu] == 0
                ww = st[iw] == 0
                take = (t < ntm) & ~(wu & ww) & ((v < iu) | ~wu) & ((v < iw) | ~ww)
                plist[n_part] = t
                n_part += take
    if ip[_IP_STOP] == 4:  # profiling only (set_profile_stop)
        return
    counters[3] += n_part
    for q in range(n_part):
        t = plist[q]
        for kv in range(3):  # dry vertices: d and the (extrapolated) pressure, if not done yet
            v = T[t, kv]
            if st[v] == 2:  # far vertex next to a wet one (inside the grid: no exact points in this branch)
                zz = Gz + a0 * VT[0, v] + a1 * VT[1, v] + a2 * VT[2, v]
                u = (b0 * VT[0, v] + b1 * VT[1, v] + b2 * VT[2, v] - s0) * inv_h
                m = int(u)
                fr = u - m
                eta = Qt[m, 0] + fr * Qt[m, 1]
                vw[0, v] = zz - eta
                uz = (min(zz, 0.0) - z_bot) * inv_dz
                pd = eta
                if uz >= 0.0:  # a dry vertex lies above the local surface, so inside the table
                    j = min(int(uz), n_zt - 2)
                    pd = _modes(eta, L, Qt, m, fr, ztab, j, uz - j)
                vw[1, v] = rho_g * (pd - zz)
                st[v] = 3
        i0 = T[t, 0]
        i1 = T[t, 1]
        i2 = T[t, 2]
        w0 = st[i0] == 0
        w1 = st[i1] == 0
        nw = int(w0) + int(w1) + int(st[i2] == 0)
        if nw == 1:  # the odd vertex ia: the single wet one, or the single dry one
            odd0, odd1 = w0, w1
            sign = -1.0
        else:
            odd0, odd1 = not w0, not w1
            sign = 1.0
        if odd0:
            ia, ib, ic = i0, i1, i2
        elif odd1:
            ia, ib, ic = i1, i2, i0
        else:
            ia, ib, ic = i2, i0, i1
        c0, c1, c2, c3, c4, c5 = _waterline_correction(
            VT[0, ia], VT[1, ia], VT[2, ia], VT[0, ib], VT[1, ib], VT[2, ib], VT[0, ic], VT[1, ic], VT[2, ic],
            vw[0, ia], vw[0, ib], vw[0, ic], vw[1, ia], vw[1, ib], vw[1, ic], NA[t, 0], NA[t, 1], NA[t, 2], sign)
        F0 += c0
        F1 += c1
        F2 += c2
        F3 += c3
        F4 += c4
        F5 += c5
    if ip[_IP_STOP] == 5:  # profiling only (set_profile_stop)
        return
    # ------------------------------------------------------------ DEEP set: closed form + linearised FK
    if not mode_all and ndv > 0:
        hs = o42[42:]
        for j in range(6):
            hs[j] = rho_g * (Gz * deep_hs[j, 0] + deep_hs[j, 1] * a0 + deep_hs[j, 2] * a1 + deep_hs[j, 3] * a2)
        n_e = fam.shape[0]
        for j in range(42):
            o42[j] = 0.0
        for e in range(n_e):
            i = int(fam[e, 2])
            f = math.exp(fam[e, 1] * fam[e, 0] * x6[2])
            zr = zp[0, i] * f
            zi = zp[1, i] * f
            for j in range(42):
                o42[j] += zr * K[2 * e, j] + zi * K[2 * e + 1, j]
        wr0, wr1, wr2 = a0, a1, a2 - 1.0  # (R^T - I) e_z
        wi0, wi1, wi2 = b0 - cb, b1 - sb, b2  # (R^T - I) (cos beta, sin beta, 0)
        for j in range(6):
            hs[j] += (o42[j] + o42[6 + 3 * j] * wr0 + o42[7 + 3 * j] * wr1 + o42[8 + 3 * j] * wr2
                      - o42[24 + 3 * j] * wi0 - o42[25 + 3 * j] * wi1 - o42[26 + 3 * j] * wi2)
        F0 += hs[0]
        F1 += hs[1]
        F2 += hs[2]
        F3 += hs[3]
        F4 += hs[4]
        F5 += hs[5]
    if ip[_IP_STOP] == 6:  # profiling only (set_profile_stop)
        return
    # ------------------------------------------------------------ to hydro axes
    for j in range(3):
        out[j] = R[j, 0] * F0 + R[j, 1] * F1 + R[j, 2] * F2
        out[3 + j] = R[j, 0] * F3 + R[j, 1] * F4 + R[j, 2] * F5


# ============================================================================ build-time helpers
def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (body to earth), rad."""
    R = np.empty((3, 3))
    _rotation(float(roll), float(pitch), float(yaw), R)
    return R


def _indexed_triangles(mesh):
    """Vertex indices (k, 3) of PanelMesh.triangles() (same split, same degenerate-triangle rule)."""
    f = mesh.faces
    quad = f[:, 2] != f[:, 3]
    tri = np.concatenate([f[:, [0, 1, 2]], f[quad][:, [0, 2, 3]]])
    p = mesh.vertices[tri]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return tri[area2 > 1e-14]


def _depth_factor_np(k, z, depth):
    k = np.asarray(k, float)
    z = np.asarray(z, float)
    if not np.isfinite(depth):
        return np.exp(k * z)
    return np.exp(k * z) * (1.0 + np.exp(-2.0 * k * (z + depth))) / (1.0 + np.exp(-2.0 * k * depth))


# ============================================================================ the model
class NonlinearHydro:
    """Hydrostatic + Froude-Krylov pressure force on the instantaneous wetted hull (module docstring).

    Parameters
    ----------
    model : :class:`vtwin.hydro.model.VesselModel`
    omega : (n_c,) wave angular frequencies, rad/s (> 0)
    amplitude : (n_c,) complex amplitudes A_i at the hydro-frame origin, m; only used to size the
        band, the depth modes and the grid (may be all zeros for calm water)
    heading : direction of travel beta, rad (going-towards)
    band_depth_m : rest depth below which a triangle is DEEP, m (default ``4 sigma_eta +
        motion_margin_m``)
    panel_size : hull mesh size, m (default: the vessel's BEM panel size)
    s_margin_m : the s-grid extends this far beyond the hull's extent along the wave direction,
        m; it covers the horizontal displacement of hull points relative to the CoG by rotation
        (yaw, heel); points beyond are evaluated exactly (``exact_point_count``)
    motion_margin_m : vertical motion margin of the default band depth, m
    z_bottom_m : lowest depth of the depth-mode table, m (negative; default: the hull's lowest
        rest point minus ``motion_margin_m`` + 35 % of the half-beam + 5 % of the half-length,
        i.e. heel ~20 deg and trim ~3 deg; deeper points are evaluated exactly)
    wells : subtract the open wells' prisms (default True, as the hydrostatics do)
    prismatic_step_m : panel length along the hull's x where it is a prism between two stations of
        its offsets (the same section at both: the surface is the same for any spacing there), m.
        "auto": the panel size divided by ``|cos|`` of the wave heading relative to the hull's x-axis,
        at most PRISMATIC_STEP_MAX panel sizes -- the same number of points per apparent wavelength
        along x as the panel size gives along the waves (beam seas: 3 panel sizes; head seas: the
        panel size, no change).  None: the panel size everywhere (the BEM mesh)

    Attributes
    ----------
    kernel_args : tuple of arrays for :func:`nl_force_kernel` (names in ``KERNEL_ARG_NAMES``)
    counters : int64 (4,) fallbacks, exactly evaluated points, calls, waterline triangles
    band_depth_m, z_bottom_m, grid_spacing_m (m), nb_grid_points, nb_modes : the sizes chosen
    """

    def __init__(self, model, *, omega, amplitude, heading, band_depth_m=None, panel_size=None,
                 s_margin_m=20.0, motion_margin_m=2.0, z_bottom_m=None, wells=True, prismatic_step_m="auto"):
        from vtwin.hydro.hull import well_meshes

        v = model.vessel
        env = v.environment
        self.rho = float(env.water_density)
        self.g = float(env.gravity)
        self.depth = float(env.water_depth)
        self.heading = float(heading)
        self.omega = np.atleast_1d(np.asarray(omega, float))
        A = np.atleast_1d(np.asarray(amplitude, complex))
        if A.shape != self.omega.shape:
            raise ValueError(f"amplitude has shape {A.shape}, omega {self.omega.shape}: give one complex "
                             "amplitude per frequency")
        if np.any(self.omega <= 0) or not np.all(np.isfinite(self.omega)):
            raise ValueError("omega must be finite and > 0 (rad/s)")
        self.amplitude = A
        self.k = wavenumber(self.omega, self.g, self.depth) if self.omega.size else np.zeros(0)
        n_c = self.omega.size
        self.G0 = np.asarray(model.cog_hydro, float).copy()
        cb, sb = math.cos(self.heading), math.sin(self.heading)
        self._cb, self._sb = cb, sb
        sigma = math.sqrt(0.5 * float(np.sum(np.abs(A) ** 2)))
        self.band_depth_m = float(band_depth_m) if band_depth_m is not None else 4.0 * sigma + motion_margin_m

        # ------------------------------------------------ mesh: hull (+1) and open wells (-1), hydro frame
        ps = panel_size or v.hydro.panel_size
        if isinstance(prismatic_step_m, str):
            if prismatic_step_m != "auto":
                raise ValueError(f"prismatic_step_m must be 'auto', None or a length in m, got {prismatic_step_m!r}")
            ux = np.asarray(model.body_to_hydro[0], float)[:, 0]  # the hull's x-axis in the hydro frame
            c = abs(ux[0] * cb + ux[1] * sb)
            prismatic_step_m = ps / max(c, 1.0 / PRISMATIC_STEP_MAX)
        self.prismatic_step_m = float(prismatic_step_m) if prismatic_step_m else float(ps)
        hull = model.hull_mesh_hydro(panel_size, prismatic_step=self.prismatic_step_m)
        parts = [(hull, 1.0)]
        if wells:
            Rb, tb = model.body_to_hydro
            parts += [(w.transformed(Rb, tb), -1.0) for w in well_meshes(v.wells, v.depth, panel_size=ps)]
        verts, tris, wts = [], [], []
        base = 0
        for mesh, w in parts:
            ti = _indexed_triangles(mesh)
            verts.append(mesh.vertices)
            tris.append(ti + base)
            wts.append(np.full(len(ti), w))
            base += len(mesh.vertices)
        V = np.concatenate(verts)
        Tg = np.concatenate(tris)
        wt = np.concatenate(wts)
        self._tri_rest = V[Tg]  # (nt, 3, 3) hydro frame at rest, for the reference
        self._tri_w = wt
        self._v_rest, self._t_index = V, Tg
        nt = len(Tg)
        deep = np.all(V[Tg][:, :, 2] < -self.band_depth_m, axis=1)
        self._deep_mask = deep
        self._nb_deep = int(deep.sum())
        self._nb_band = nt - self._nb_deep

        # ------------------------------------------------ vertex order: band vertices, then deep-only; by rest z
        used_band = np.zeros(len(V), bool)
        used_band[Tg[~deep].ravel()] = True
        used_deep = np.zeros(len(V), bool)
        used_deep[Tg[deep].ravel()] = True
        band_v = np.flatnonzero(used_band)
        deep_only = np.flatnonzero(used_deep & ~used_band)
        # band buckets: hull side x quarter of the length (equal counts), each sorted by rest z, so that
        # the surely dry part of each is cut off at its own crest and heel (kernel: BS, BB)
        rb = V[band_v] - self.G0
        xq = np.quantile(rb[:, 0], [0.25, 0.5, 0.75]) if len(band_v) else np.zeros(3)
        bucket = 2 * np.searchsorted(xq, rb[:, 0], side="right") + (rb[:, 1] < 0)
        band_v = band_v[np.lexsort((V[band_v, 2], bucket))]
        bucket = np.sort(bucket, kind="stable")
        deep_only = deep_only[np.argsort(V[deep_only, 2], kind="stable")]
        order_v = np.concatenate([band_v, deep_only])
        counts = np.bincount(bucket, minlength=8) if len(band_v) else np.zeros(8, np.int64)
        BS = np.concatenate([[0], np.cumsum(counts), [len(band_v) + len(deep_only)]]).astype(np.int64)
        BB = np.zeros((9, 6))
        for b in range(9):
            pts = V[order_v[BS[b]:BS[b + 1]]] - self.G0
            if len(pts):
                BB[b, 0::2] = pts.min(axis=0)
                BB[b, 1::2] = pts.max(axis=0)
        new_index = np.full(len(V), -1, np.int64)
        new_index[order_v] = np.arange(len(order_v))
        rel = V[order_v] - self.G0  # rest positions relative to G0
        nv, nbv = len(order_v), len(band_v)
        t_order = np.concatenate([np.flatnonzero(~deep), np.flatnonzero(deep)])
        Tn = new_index[Tg[t_order]]
        deep_sorted = deep[t_order]
        wt_sorted = wt[t_order]
        nbt = int((~deep).sum())
        P = rel[Tn]  # (nt, 3, 3)
        NAt = 0.5 * np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]) * wt_sorted[:, None]

        # ------------------------------------------------ per-vertex weights (F_rest = sum p_v W_v), adjacency
        W = np.zeros((nv, 12))
        rs = P.sum(axis=1)
        for j in range(3):
            w6 = np.hstack([-NAt / 3.0, -np.cross((P[:, j] + rs) / 12.0, NAt)])
            np.add.at(W[:, 6:], Tn[:, j], w6)
            np.add.at(W[:, :6], Tn[~deep_sorted, j], w6[~deep_sorted])
        flat_v = Tn.ravel()
        flat_adj = np.stack([np.repeat(np.arange(nt), 3), np.roll(Tn, -1, axis=1).ravel(),
                             np.roll(Tn, 1, axis=1).ravel()], axis=1)
        o = np.argsort(flat_v, kind="stable")
        vt_adj = np.ascontiguousarray(flat_adj[o], dtype=np.int32)
        vt_start = np.concatenate([[0], np.cumsum(np.bincount(flat_v, minlength=nv))]).astype(np.int64)
        deg = np.diff(vt_start)
        HIGH = (deg > 6).astype(np.int8)
        ADJ6 = np.empty((nv, 6, 3), np.int32)
        ADJ6[:, :, 0] = nt
        ADJ6[:, :, 1] = np.arange(nv)[:, None]
        ADJ6[:, :, 2] = np.arange(nv)[:, None]
        slot = np.arange(len(vt_adj)) - np.repeat(vt_start[:-1], deg)  # position of each entry around its vertex
        low = np.repeat(deg <= 6, deg)
        ADJ6[np.repeat(np.arange(nv), deg)[low], slot[low]] = vt_adj[low]
        edge = np.abs(P - np.roll(P, -1, axis=1))  # (nt, 3 edges, xyz): edge j from vertex j to j + 1
        DXYZ = np.zeros((nv, 3))
        for j in range(3):
            np.maximum.at(DXYZ, Tn[:, j], np.maximum(edge[:, j], edge[:, (j - 1) % 3]))
        DXYZ = np.ascontiguousarray(DXYZ.T, dtype=np.float32)  # (3, nv): rows read in vectorised loops

        # ------------------------------------------------ DEEP closed-form moments
        Pd = P[deep_sorted]
        NAd = NAt[deep_sorted]
        mids = np.stack([(Pd[:, 0] + Pd[:, 1]) / 2, (Pd[:, 1] + Pd[:, 2]) / 2, (Pd[:, 2] + Pd[:, 0]) / 2], 1)
        deep_hs = np.zeros((6, 4))
        if len(Pd):
            cd = Pd.mean(axis=1)
            deep_hs[:3, 0] = NAd.sum(axis=0)
            deep_hs[:3, 1:] = NAd.T @ cd
            deep_hs[3:, 0] = np.cross(cd, NAd).sum(axis=0)
            for q in range(3):
                deep_hs[3:, 1:] += np.cross(mids[:, q], NAd).T @ mids[:, q] / 3.0
        self._deep_hs = deep_hs
        dvert = np.unique(Tn[deep_sorted].ravel()).astype(np.int32)
        DH = np.ascontiguousarray(rel[dvert].T) if len(dvert) else np.zeros((3, 0))
        if len(dvert) > 4:
            from scipy.spatial import ConvexHull, QhullError

            try:
                DH = np.ascontiguousarray(rel[dvert][ConvexHull(rel[dvert]).vertices].T)
            except QhullError:  # a flat DEEP set (a bottom only): every vertex is checked
                pass

        # ------------------------------------------------ s-grid (body-following) and depth modes
        uh = np.array([cb, sb, 0.0])
        s_rel = rel @ uh
        # spacing: lambda_min / 12, and no coarser than half a panel (the vertices resolve the hull at
        # the panel size; for a few long waves the finer grid costs nothing)
        h = min(2 * math.pi / float(self.k.max()) / GRID_POINTS_PER_WAVELENGTH, 0.5 * ps) if n_c else 1.0
        s_lo = float(s_rel.min()) - s_margin_m
        s_hi = float(s_rel.max()) + s_margin_m
        n_s = max(2, int(math.ceil((s_hi - s_lo) / h)) + 1)
        h = (s_hi - s_lo) / (n_s - 1)
        s_grid = s_lo + h * np.arange(n_s)
        self.grid_spacing_m = h
        self.nb_grid_points = n_s
        zmin_rest = float((rel[:, 2] + self.G0[2]).min())
        half_b = float(np.abs(rel[:, 1]).max())
        half_l = float(np.abs(rel[:, 0]).max())
        if z_bottom_m is None:
            z_bot = zmin_rest - (motion_margin_m + 0.35 * half_b + 0.05 * half_l)
        else:
            z_bot = float(z_bottom_m)
        if np.isfinite(self.depth):
            z_bot = max(z_bot, -self.depth)
        n_zt = int(math.ceil(-z_bot / Z_TABLE_STEP_M)) + 1
        zt = np.linspace(z_bot, 0.0, n_zt)
        dz = zt[1] - zt[0]
        Lr = 0
        phi = np.zeros((n_zt, 0))
        cmat = np.ones((1, n_c))
        if n_c:
            gz = _depth_factor_np(self.k[:, None], zt[None, :], self.depth) - 1.0
            gz[:, -1] = 0.0
            wgt = np.abs(A) if np.any(np.abs(A) > 0) else np.ones(n_c)
            _, S, Vt = np.linalg.svd(wgt[:, None] * gz, full_matrices=False)
            tot = float(np.sum(S ** 2))
            if tot > 0:
                tail = np.sqrt(np.maximum(tot - np.cumsum(S ** 2), 0.0) / tot)  # RMS error of rank index + 1
                Lr = int(np.argmax(tail <= BASIS_TOL)) + 1 if np.any(tail <= BASIS_TOL) else len(S)
                Lr = min(Lr, BASIS_MAX_RANK)
            phi = Vt[:Lr].T.copy()
            phi[-1] = 0.0
            cmat = np.vstack([np.ones(n_c), (gz @ phi).T])  # least-squares coefficients (orthonormal phi)
        self.nb_modes = Lr
        if Lr < 3:  # zero modes up to 3: the vertex loop is written out for 3 (see _vertex_pressures)
            phi = np.hstack([phi, np.zeros((n_zt, 3 - Lr))])
            cmat = np.vstack([cmat, np.zeros((3 - Lr, n_c))])
            Lr = 3
        ztab = np.zeros((n_zt, 2 * Lr))
        ztab[:, 0::2] = phi
        ztab[:-1, 1::2] = np.diff(phi, axis=0)
        self.z_bottom_m = z_bot

        # ------------------------------------------------ DEEP Froude-Krylov: exponential families
        fams = []  # (k, sign, component, coefficient): f_i(z) = sum over the component's families
        for i in range(n_c):
            ki = float(self.k[i])
            if np.isfinite(self.depth):
                e2 = math.exp(-2 * ki * self.depth)
                fams.append((ki, 1.0, i, 1.0 / (1.0 + e2)))
                fams.append((ki, -1.0, i, e2 / (1.0 + e2)))
            else:
                fams.append((ki, 1.0, i, 1.0))
        n_e = len(fams) if len(Pd) else 0
        Phi = np.zeros((n_e, 6), complex)
        Psi = np.zeros((n_e, 18), complex)
        fam = np.zeros((n_e, 4))
        if n_e:
            fam[:, :3] = np.array([f[:3] for f in fams])
            coef = np.array([f[3] for f in fams])
            mq = mids.reshape(-1, 3)  # midpoint q of deep triangle t at row 3 t + q
            NAq = np.repeat(NAd, 3, axis=0) / 3.0
            vec6 = np.hstack([NAq, np.cross(mq, NAq)])  # (nq, 6)
            rg = self.rho * self.g
            for a in range(0, n_e, 64):
                b = min(a + 64, n_e)
                kk, sg = fam[a:b, 0:1], fam[a:b, 1:2]
                E = coef[a:b, None] * np.exp(sg * kk * (self.G0[2] + mq[None, :, 2]) + 1j * kk * (mq @ uh)[None, :])
                Phi[a:b] = -rg * (E @ vec6)
                Psi[a:b] = -rg * kk * (E @ (vec6[:, :, None] * mq[:, None, :]).reshape(-1, 18))
        sg = fam[:, 1:2]
        K = np.zeros((2 * n_e, 42))
        K[0::2] = np.hstack([Phi.real, sg * Psi.real, Psi.imag])
        K[1::2] = np.hstack([-Phi.imag, -sg * Psi.imag, Psi.real])
        fam[:, 3] = np.linalg.norm(Phi[:, :3], axis=1)  # DEEP Froude-Krylov force per unit phasor, N/m
        self._Phi, self._Psi, self._fam = Phi, Psi, fam

        # ------------------------------------------------ kernel arrays
        fp = np.zeros(21)
        if len(Pd):
            fp[_FP_DEEPR:_FP_DEEPR + 3] = np.abs(rel[dvert]).max(axis=0)
        fp[_FP_FSCALE] = self.rho * self.g * float(model.hydrostatics.volume_m3)
        fp[_FP_BOX:_FP_BOX + 3] = rel.min(axis=0)
        fp[_FP_BOX + 3:_FP_BOX + 6] = rel.max(axis=0)
        fp[_FP_RHOG] = self.rho * self.g
        fp[_FP_CB], fp[_FP_SB] = cb, sb
        fp[_FP_G0X:_FP_G0Z + 1] = self.G0
        fp[_FP_S0] = s_lo
        fp[_FP_INVH] = 1.0 / h
        fp[_FP_ZBOT] = z_bot
        fp[_FP_INVDZ] = 1.0 / dz
        fp[_FP_DEPTH] = self.depth
        ip = np.zeros(9, np.int64)
        ip[_IP_NBV], ip[_IP_NV], ip[_IP_NBT], ip[_IP_NT] = nbv, nv, nbt, nt
        ip[_IP_L] = Lr
        ip[_IP_FINITE] = int(np.isfinite(self.depth))
        ip[_IP_NDV] = len(dvert) if len(Pd) else 0
        comp = np.zeros((n_c, 2))
        comp[:, 0] = self.k
        comp[:, 1] = (self.k * h) ** 2 / 8.0 * 1.01
        ks = np.outer(self.k, s_grid)
        f32 = np.float32
        self._counters = np.zeros(4, np.int64)
        self.kernel_args = (
            fp, ip, comp, np.cos(ks).astype(f32), np.sin(ks).astype(f32), np.ascontiguousarray(cmat, f32), ztab,
            np.ascontiguousarray(rel.T), rel[:, 0].copy(), rel[:, 1].copy(), rel[:, 2].copy(),
            np.ascontiguousarray(W[:nbv, :6].T), np.ascontiguousarray(W[:, 6:].T), Tn.astype(np.int32),
            np.ascontiguousarray(NAt), vt_start, vt_adj,
            DXYZ, dvert, deep_hs, K, fam,
            np.zeros((Lr + 1, n_s), f32), np.zeros((4, n_s), f32), np.zeros(n_c, f32), np.zeros(n_c, f32),
            np.zeros((n_s, 2 * (Lr + 1))), np.zeros((2, n_c)), np.zeros((2, nv)), np.zeros(nv, np.int8),
            np.zeros(nv, np.int32), np.zeros(nt, np.int32), np.zeros(48), np.zeros((3, 3)),
            np.zeros(nv), np.zeros(nv, np.int64), np.zeros(nv), np.zeros(nv, np.int64), np.zeros(nv),
            np.zeros(nv), np.zeros(nv, np.int64), np.zeros(6), BS, BB, np.zeros(2, np.int64), ADJ6, HIGH, DH,
            self.k.copy(), np.ascontiguousarray(np.cos(ks).T.astype(f32)),
            np.ascontiguousarray(np.sin(ks).T.astype(f32)))
        """Arguments of :func:`nl_force_kernel` after ``(x6, z, out, counters)`` (names: KERNEL_ARG_NAMES)."""
        assert len(self.kernel_args) == len(KERNEL_ARG_NAMES)

    # ------------------------------------------------------------------ properties
    @property
    def nb_triangles(self) -> int:
        return self._nb_band + self._nb_deep

    @property
    def nb_band(self) -> int:
        return self._nb_band

    @property
    def nb_deep(self) -> int:
        return self._nb_deep

    @property
    def fallback_count(self) -> int:
        """Calls in which the DEEP set could have been dry (whole hull through the band path)."""
        return int(self._counters[0])

    @property
    def exact_point_count(self) -> int:
        """Points evaluated by the exact sums because they left the s-grid or the depth table."""
        return int(self._counters[1])

    @property
    def counters(self) -> np.ndarray:
        """int64 (4,): fallbacks, exact points, calls, waterline triangles (pass to nl_force_kernel)."""
        return self._counters

    def set_profile_stop(self, stage: int) -> None:
        """Profiling only: end every kernel call after ``stage`` (1..6 of PROFILE_STAGES; 0 = full call).

        The force is then incomplete; benchmarks/timedomain.py times the stages' cumulative cost."""
        if not 0 <= int(stage) <= len(PROFILE_STAGES):
            raise ValueError(f"stage must be 0..{len(PROFILE_STAGES)}, got {stage}")
        self._arg("ip")[_IP_STOP] = int(stage)

    @property
    def profile_counts(self) -> np.ndarray:
        """int64 (2,): vertices whose pressure was computed and waterline candidates, summed over calls."""
        return self._arg("PC")

    # ------------------------------------------------------------------ evaluations
    def _check(self, x6, z):
        x6 = np.ascontiguousarray(x6, dtype=float)
        z = np.ascontiguousarray(z, dtype=complex)
        if x6.shape != (6,):
            raise ValueError(f"x6 must have shape (6,), got {x6.shape}")
        if z.shape != self.omega.shape:
            raise ValueError(f"z has shape {z.shape} but the model was built for {self.omega.size} components")
        return x6, z

    def force(self, x6, z) -> np.ndarray:
        """Force (N) and moment about the instantaneous CoG (N m), hydro axes, (6,): fast path."""
        x6, z = self._check(x6, z)
        out = np.empty(6)
        nl_force_kernel(x6, z, out, self._counters, *self.kernel_args)
        return out

    def force_reference(self, x6, z, *, chunk: int = 4096) -> np.ndarray:
        """The same force by plain numpy: exact elevation, exact per-point sums, no split, no grid."""
        x6, z = self._check(x6, z)
        R = rotation_matrix(*x6[3:])
        G = self.G0 + x6[:3]
        verts = G + (self._v_rest - self.G0) @ R.T
        eta_v, _ = self._exact_field(verts, z, chunk, need_p=False)
        tri = verts[self._t_index]
        d = (verts[:, 2] - eta_v)[self._t_index]
        sub, par = clip_wet(tri, d)
        if not len(sub):
            return np.zeros(6)
        a, b, c = sub[:, 0], sub[:, 1], sub[:, 2]
        nA = 0.5 * np.cross(b - a, c - a) * self._tri_w[par][:, None]
        mids = np.stack([(a + b) / 2, (b + c) / 2, (c + a) / 2], axis=1)
        _, p = self._exact_field(mids.reshape(-1, 3), z, chunk, need_p=True)
        p = p.reshape(-1, 3)
        F = -np.einsum("k,kj->j", p.sum(axis=1) / 3.0, nA)
        M = -np.einsum("kq,kqj->j", p / 3.0, np.cross(mids - G, nA[:, None, :]))
        return np.concatenate([F, M])

    def _exact_field(self, pts, z, chunk, need_p):
        """Elevation above points and the pressure at them (formulas of the module docstring)."""
        s = pts[:, 0] * self._cb + pts[:, 1] * self._sb
        zz = pts[:, 2]
        eta = np.zeros(len(pts))
        p = np.zeros(len(pts)) if need_p else None
        zr, zi = np.ascontiguousarray(z.real), np.ascontiguousarray(z.imag)
        for a in range(0, len(pts), chunk):
            sl = slice(a, a + chunk)
            if not len(z):
                continue
            ks = np.outer(s[sl], self.k)
            c, sn = np.cos(ks), np.sin(ks)  # Re(z e^{i k s}) = Re z cos - Im z sin
            eta[sl] = c @ zr - sn @ zi
            if need_p:
                f = _depth_factor_np(self.k[None, :], np.minimum(zz[sl], 0.0)[:, None], self.depth)
                p[sl] = (c * f) @ zr - (sn * f) @ zi
        if need_p:
            rg = self.rho * self.g
            p = np.where(zz > 0.0, rg * (eta - zz), rg * (p - zz))
        return eta, p

    # ------------------------------------------------------------------ diagnostics
    def _arg(self, name):
        return self.kernel_args[KERNEL_ARG_NAMES.index(name)]

    def field_fast(self, x6, z, points) -> tuple[np.ndarray, np.ndarray]:
        """Elevation above and pressure at hydro-frame points (m, Pa) from the fast path's tables.

        The grid and depth modes of a :meth:`force` call at pose ``x6`` (the grid follows the
        CoG); points must lie within the tables (``|s - s_G|`` in the grid, ``z >= z_bottom_m``).
        """
        x6, z = self._check(x6, z)
        ip = self._arg("ip")
        ip[_IP_FULL_GRID] = 1  # the whole grid, not only where the hull is
        try:
            nl_force_kernel(x6, z, np.empty(6), np.zeros(4, np.int64), *self.kernel_args)
        finally:
            ip[_IP_FULL_GRID] = 0
        pts = np.atleast_2d(np.asarray(points, float))
        fp, Qt, ztab = self._arg("fp"), self._arg("Qt"), self._arg("ztab")
        uh = np.array([self._cb, self._sb, 0.0])
        s_rel = (pts - (self.G0 + x6[:3])) @ uh
        u = (s_rel - fp[_FP_S0]) * fp[_FP_INVH]
        if np.any(u < 0) or np.any(u >= Qt.shape[0] - 1):
            raise ValueError("points lie outside the s-grid of the fast path")
        m = np.floor(u).astype(int)
        fr = u - m
        eta = Qt[m, 0] + fr * Qt[m, 1]
        uz = (np.minimum(pts[:, 2], 0.0) - fp[_FP_ZBOT]) * fp[_FP_INVDZ]
        if np.any(uz < 0):
            raise ValueError(f"points lie below the depth-mode table (z_bottom_m = {self.z_bottom_m:.2f} m)")
        j = np.minimum(np.floor(uz).astype(int), ztab.shape[0] - 2)
        fz = uz - j
        pd = eta.copy()
        for l in range(self.nb_modes):
            pd += (ztab[j, 2 * l] + fz * ztab[j, 2 * l + 1]) * (Qt[m, 2 * l + 2] + fr * Qt[m, 2 * l + 3])
        return eta, fp[_FP_RHOG] * (pd - pts[:, 2])

    def field_reference(self, z, points) -> tuple[np.ndarray, np.ndarray]:
        """Elevation above and pressure at hydro-frame points (m, Pa) by the exact per-point sums."""
        z = np.ascontiguousarray(z, dtype=complex)
        return self._exact_field(np.atleast_2d(np.asarray(points, float)), z, 4096, need_p=True)

    def deep_hydrostatic_force(self, x6) -> np.ndarray:
        """Closed-form hydrostatic force and moment (6,) on the DEEP set at pose x6 (hydro axes, about G)."""
        x6 = np.asarray(x6, float)
        R = rotation_matrix(*x6[3:])
        Gz = self.G0[2] + x6[2]
        a = R[2]
        F6 = self.rho * self.g * (Gz * self._deep_hs[:, 0] + self._deep_hs[:, 1:] @ a)
        return np.concatenate([R @ F6[:3], R @ F6[3:]])
