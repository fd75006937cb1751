#!/usr/bin/env python3
"""Generate the offsets tables of the reference vessels from a few hull-form parameters.

Neither paper publishes hull lines, so the lines are ours: a parametric
hull form whose free parameters are fitted (least squares) so that the
hydrostatics computed by ``vtwin.hydro.hydrostatics`` reproduce the papers' Table 1.
The fitted parameters, targets and achieved values are written into each
vessel file's header, so every number there is traceable.

    python scripts/make_reference_hulls.py            # fit and rewrite the hull blocks
    python scripts/make_reference_hulls.py --check    # only print targets vs achieved

Run from the repository root with the project's venv (``./vtwin`` does that).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros_ws/src/vtwin"))

from vtwin.hydro.hydrostatics import HydrostaticModel  # noqa: E402
from vtwin.hydro.vessel import OffsetsHull, load_vessel  # noqa: E402

VESSELS = ROOT / "ros_ws/src/vtwin/vtwin/data/vessels"


# ----------------------------------------------------------------------------- hull forms
def section_half_breadth(z, *, keel, half, f0, zc):
    """Half-breadth at height z of a section: f0*half at the keel, widening parabolically
    (vertical tangent at the top) to ``half`` at ``zc`` above the keel, vertical sides above.

    keel: height of the flat bottom above the baseline (m); f0 = 1 - r/half and zc = r give a
    bilge of about radius r; a small f0 with a large zc gives V-shaped sections.
    """
    z = np.asarray(z, float)
    t = np.clip((z - keel) / max(zc, 1e-6), 0.0, 1.0)
    h = half * (f0 + (1.0 - f0) * (1.0 - (1.0 - t) ** 2))
    return np.where(z < keel - 1e-9, 0.0, h)


def wtiv_offsets(p):
    """WTIV: box-like jack-up hull, tapered bow, stern bottom rising to the transom.

    p = (x_bow, x_stern): bow taper starts at x_bow, the aft bottom rises 4 m over the aft
    x_stern metres. Lwl 125 m, B 50 m, D 10 m (Table 1); bilge radius 2.5 m (ours).
    """
    x_bow, x_stern = p
    L, B, D, r = 125.0, 50.0, 10.0, 2.5
    xs = np.unique(np.concatenate([np.linspace(0, x_stern, 7), np.linspace(x_stern, x_bow, 8),
                                   np.linspace(x_bow, L, 9)]))
    zs = np.unique(np.concatenate([np.linspace(0, 6.2, 9), np.linspace(6.2, D, 4)]))
    hb = np.zeros((xs.size, zs.size))
    for i, x in enumerate(xs):
        keel = 4.0 * max(0.0, (x_stern - x) / x_stern) ** 1.5
        half = B / 2
        if x > x_bow:
            s = (x - x_bow) / (L - x_bow)
            half = B / 2 * (1 - 0.7 * s ** 2)  # bow: 30 % of the half-breadth at the FP
            keel = max(keel, 4.0 * s ** 2)  # forefoot rises 4 m towards the FP
        hb[i] = section_half_breadth(zs, keel=keel, half=half, f0=1 - r / half, zc=r)
    return OffsetsHull(xs, zs, np.round(hb, 3))


def dual_draft_offsets(p, *, sponson=(120.0, 9.5)):
    """Dual Draft: narrow lower hull (B_WL 36.4 m) and aft sponsons widening it to 47 m.

    p = (x_fwd, f0, zc, bow_exp) for the lower hull: fore-body taper from x_fwd with exponent
    bow_exp, section bottom fraction f0 and bilge height zc; the stern bottom rises 3 m over
    the aft 25 m.
    sponson = (length from the transom m, widening level z m).
    LPP 170 m, B 47 / 36.4 m (Table 1); depth 20 m (our choice).
    """
    x_fwd, f0, zc, bow_exp = p
    ls, zk = sponson
    L, D = 170.0, 20.0
    b_low, b_top = 36.4 / 2, 47.0 / 2
    xs = np.unique(np.concatenate([np.linspace(0, 25, 6), np.linspace(25, x_fwd, 8),
                                   np.linspace(x_fwd, L, 11), [ls - 8.0, ls]]))
    zs = np.unique(np.concatenate([np.linspace(0, zk, 13), [zk + 0.5], np.linspace(zk + 0.5, D, 6),
                                   [7.51, 13.5]]))
    hb = np.zeros((xs.size, zs.size))
    for i, x in enumerate(xs):
        keel = 3.0 * max(0.0, (25.0 - x) / 25.0) ** 1.5
        half = b_low
        if x > x_fwd:
            s = (x - x_fwd) / (L - x_fwd)
            half = b_low * max(0.05, 1 - s ** bow_exp)
            keel = max(keel, 2.0 * s ** 3)
        h = section_half_breadth(zs, keel=keel, half=half, f0=f0, zc=zc)
        # sponsons: full 47 m breadth above the widening level over the aft part,
        # tapering back into the hull over their last 8 m
        if x <= ls:
            wide = b_top if x <= ls - 8.0 else half + (b_top - half) * (ls - x) / 8.0
            h = np.where(zs >= zk + 0.5, np.maximum(h, wide), h)
        hb[i] = h
    return OffsetsHull(xs, zs, np.round(hb, 3))


# ----------------------------------------------------------------------------- fitting
def _hydro(vessel_name, off, draft=None):
    v = load_vessel(vessel_name)
    v = v.with_changes(hull=off, depth=float(off.waterlines_z[-1]))
    if draft is not None:
        from dataclasses import replace
        v = v.with_changes(loading=replace(v.loading, draft_aft=draft, draft_fwd=draft))
    return HydrostaticModel(v, panel_size=2.5).at_rest()


def fit_wtiv():
    # Table 1 of 001_...: displacement 32,530 t (seawater 1025 kg/m^3), LCG 62.5 m
    target_vol, target_lcb = 32530 / 1.025, 62.5

    def res(p):
        h = _hydro("wtiv", wtiv_offsets(p))
        return [(h.volume_m3 - target_vol) / target_vol * 100, (h.center_of_buoyancy_m[0] - target_lcb)]

    sol = least_squares(res, x0=[95.0, 20.0], bounds=([70.0, 5.0], [115.0, 60.0]), diff_step=1e-2)
    return sol.x, wtiv_offsets(sol.x)


def fit_dual_draft():
    # Table 1 of 000_...: pipelay T 7.51 m, V 33,358 m^3, LCG 74.99 m, KM = KG + GM = 15.95 + 4.20 m;
    # heavy-lift T 13.5 m, V 70,977 m^3, KM = 12.10 + 11.70 m
    def lower(p):
        h = _hydro("dual_draft", dual_draft_offsets(p))
        km = h.kb_m + h.bm_t_m
        return [(h.volume_m3 - 33358) / 33358 * 100, h.center_of_buoyancy_m[0] - 74.99, km - 20.15]

    s1 = least_squares(lower, x0=[110.0, 0.6, 5.0, 2.0], bounds=([60, 0.2, 1.0, 1.2], [150, 0.95, 7.5, 4.0]),
                       diff_step=1e-2)

    def upper(q):
        off = dual_draft_offsets(s1.x, sponson=tuple(q))
        h = _hydro("dual_draft", off, draft=13.5)
        km = h.kb_m + h.bm_t_m
        return [(h.volume_m3 - 70977) / 70977 * 100, km - 23.80]

    s2 = least_squares(upper, x0=[120.0, 9.5], bounds=([85, 8.0], [153, 12.0]), diff_step=1e-2)
    return s1.x, s2.x, dual_draft_offsets(s1.x, sponson=tuple(s2.x))


def offsets_yaml(off: OffsetsHull, indent="    ") -> str:
    def row(a):
        return "[" + ", ".join(f"{v:g}" for v in a) + "]"
    lines = [f"{indent}stations_x_m: {row(off.stations_x)}",
             f"{indent}waterlines_z_m: {row(off.waterlines_z)}",
             f"{indent}half_breadths_m:  # one row per station, one column per waterline"]
    lines += [f"{indent}  - {row(r)}" for r in off.half_breadths]
    return "\n".join(lines) + "\n"


def replace_block(path: Path, body: str, header: str):
    text = path.read_text()
    start, end = "# >>> generated offsets", "# <<< generated offsets"
    i, j = text.index(start), text.index(end)
    path.write_text(text[:i] + start + "\n" + header + "  offsets:\n" + body + text[j:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    pw, ow = fit_wtiv()
    hw = _hydro("wtiv", ow)
    hdr = (f"  # fitted parameters: bow taper from x = {pw[0]:.2f} m, aft bottom rising 4 m over the aft\n"
           f"  # {pw[1]:.2f} m, bilge radius 2.5 m (scripts/make_reference_hulls.py)\n"
           f"  # fit: hull minus open wells V = {hw.volume_m3:.0f} m^3 (Table 1: 32,530 t / 1.025 = "
           f"31,737 m^3), LCB {hw.center_of_buoyancy_m[0]:.2f} m (LCG 62.5 m)\n")
    print("wtiv", pw, hw.volume_m3, hw.center_of_buoyancy_m, hw.gm_t_m)
    p1, p2, od = fit_dual_draft()
    h1 = _hydro("dual_draft", od)
    h2 = _hydro("dual_draft", od, draft=13.5)
    hdr_d = (f"  # fitted lower hull: bow taper from x = {p1[0]:.2f} m (exponent {p1[3]:.3f}), sections {p1[1]:.3f} of the half-breadth\n"
             f"  # at the keel widening to full over {p1[2]:.3f} m; sponsons {p2[0]:.2f} m long from the transom,\n"
             f"  # widening level z = {p2[1]:.3f} m (flare to 47 m over 0.5 m above it).\n"
             f"  # fit at T 7.51 m: V {h1.volume_m3:.0f} m^3 (Table 1: 33,358), LCB "
             f"{h1.center_of_buoyancy_m[0]:.2f} m (74.99), KM {h1.kb_m + h1.bm_t_m:.2f} m (15.95 + 4.20)\n"
             f"  # fit at T 13.5 m: V {h2.volume_m3:.0f} m^3 (70,977), KM {h2.kb_m + h2.bm_t_m:.2f} m "
             f"(12.10 + 11.70), LCB {h2.center_of_buoyancy_m[0]:.2f} m (not fitted; LCG 72.31)\n")
    print("dual_draft", p1, p2, h1.volume_m3, h1.center_of_buoyancy_m, h1.kb_m + h1.bm_t_m,
          h2.volume_m3, h2.kb_m + h2.bm_t_m, h2.center_of_buoyancy_m)
    if a.check:
        return
    replace_block(VESSELS / "wtiv.yaml", offsets_yaml(ow), hdr)
    for name in ("dual_draft", "dual_draft_heavy_lift"):
        replace_block(VESSELS / f"{name}.yaml", offsets_yaml(od), hdr_d)


if __name__ == "__main__":
    main()
