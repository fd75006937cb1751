"""Quality checks of a hydrodynamic database, and the repair of the frequencies that fail them.

A BEM solve can return unphysical numbers: negative radiation damping on a mesh too coarse for the
highest frequency, irregular-frequency spikes where no lid suppresses them, an infinite-frequency
added mass that does not belong to the A(w) beside it.  The time-domain twin turns such numbers into
energy from nowhere, so every database is checked when it is built and when it is loaded
(:func:`vtwin.hydro.model.load_database`), imported WAMIT databases included.

Checks (all per frequency; each threshold is stated with the data it was set on in
``docs/vessel_file.md``, "Database checks")
-----------------------------------------------------------------------------------------------
``damping_diagonal``   B_ii(w) >= -NEG_TOL max_w |B_ii|: damping radiates energy away, so no diagonal
                       term may be negative (1 % allows BEM noise on a term that is near zero)
``damping_psd``        the symmetric part of B(w), scaled by the peak diagonal values (a congruence:
                       the same signs of eigenvalues, no mixing of units), has no eigenvalue below
                       -PSD_TOL
``symmetry``           |A_ij - A_ji| and |B_ij - B_ji| below SYM_TOL sqrt(peak_ii peak_jj) over the
                       free DOFs (reciprocity; the indirect BIE is not exactly symmetric: 0.016-0.046
                       on the reference vessels, 0.05-0.12 on boxes at their default panels, largest
                       for sway-roll about a CoG near the waterline).  Advisory: a note, not a
                       failure, since the radiation model and the RAOs use (A + A^T) / 2
``a_inf``              A_inf against the high-frequency A(w) through the Kramers-Kronig relation
                       A(w) = A_inf + (2 / pi) PV int_0^inf B(v) / (v^2 - w^2) dv, with B continued
                       as the retardation kernel continues it (:func:`vtwin.hydro.radiation.damping_on_fine_grid`:
                       quadratic to 0, w^-3 above the grid): the A_inf that makes the upper half of the grid agree, against the
                       database's, relative to max |A_ii|; above AINF_TOL is reported
``haskind``            the energy relation B_jj = k / (8 pi rho g C_g) int_0^2pi |X_j(beta)|^2 dbeta
                       (Newman 1976; C_g the group velocity, deep or finite depth), where B_jj is more
                       than 10 % of its peak: the median ratio per DOF within HASKIND_TOL of 1 (a
                       wrong scale, sign or unit of X or B shows as a median far from 1); needs
                       directions every 30 deg or closer over the half circle (the other half by
                       port/starboard symmetry) or the whole circle
``spikes``             a narrow jump: a value that departs from the line through its two neighbours by
                       more than SPIKE_TOL of the entry's peak *and* SPIKE_FACTOR times the median such
                       departure of that entry (irregular frequencies; resonances are broad on the grid)

Failures at a frequency (negative diagonal damping, a non-PSD damping matrix, a spike) make that
frequency *bad*.  :func:`repaired` drops bad interior frequencies (the database stays usable by
linear interpolation between its neighbours; dropped highest frequencies shorten the grid) and notes
each: frequency, check, DOF, value.  A database whose bad frequencies are more than a quarter of its
grid is reported ``sound: false`` with the fix that would help (finer panels, a narrower grid).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from vtwin import DOF_NAMES
from vtwin.hydro.hydrodb import wavenumber
from vtwin.hydro.radiation import damping_on_fine_grid

SCHEMA = "hydrocheck/1"
NEG_TOL = 0.01
PSD_TOL = 0.02
SYM_TOL = 0.10
AINF_TOL = 0.10
HASKIND_TOL = 0.15
HASKIND_MIN_B = 0.10
SPIKE_TOL = 0.08
SPIKE_FACTOR = 8.0
MAX_BAD_FRACTION = 0.25
NEGLIGIBLE = 1e-8
ADVISORY = ("symmetry",)
"""Checks reported (with a note) that do not make a database fail: the twin symmetrises A and B."""
MAX_DIRECTION_STEP = math.radians(30.0) + 1e-9


def _rad(ds, name) -> np.ndarray:
    """(n_omega, 6, 6) in the M_ij convention: force i, motion j (the database is radiating, influenced)."""
    return np.swapaxes(np.asarray(ds[name].values, float), 1, 2)


def _peaks(M) -> np.ndarray:
    return np.max(np.abs(np.diagonal(M, axis1=1, axis2=2)), axis=0)


def kramers_kronig_a(omega, b) -> np.ndarray:
    """(2 / pi) PV int_0^inf B(v) / (v^2 - w^2) dv at each grid frequency (so A(w) - A_inf)."""
    v, f = damping_on_fine_grid(omega, b)  # the B(w) the retardation kernel integrates
    out = np.empty(omega.size)
    vmax = v[-1]
    for k, w in enumerate(omega):
        bw = float(np.interp(w, v, f))
        den = v ** 2 - w ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.where(np.abs(den) > 1e-12 * w * w, (f - bw) / den, 0.0)
        near = np.abs(den) <= 1e-12 * w * w
        if np.any(near):  # the limit (B'(w) / 2w) at a node that hits w
            g[near] = np.interp(w, v[1:], np.diff(f) / np.diff(v)) / (2 * w)
        reg = np.trapezoid(g, v)
        pv = bw * math.log(abs((vmax - w) / (vmax + w))) / (2 * w)
        out[k] = (2 / math.pi) * (reg + pv)
    return out


def _spikes(omega, y) -> tuple[np.ndarray, np.ndarray]:
    """(indices, departure / peak) of the spikes of one real series.

    Each interior value is predicted from its neighbours without it (the cubic through two on each
    side; the line through one on each side next to the ends); a spike is a departure that exceeds
    ``SPIKE_TOL`` of the peak, ``SPIKE_FACTOR`` times the median departure, and those of both
    neighbours (their predictions contain the spike, so they depart too, by less).
    """
    scale = float(np.max(np.abs(y)))
    n = y.size
    if scale == 0 or n < 5:
        return np.zeros(0, int), np.zeros(0)
    d = np.zeros(n)
    for k in range(1, n - 1):
        nb = [j for j in (k - 2, k - 1, k + 1, k + 2) if 0 <= j < n] if 2 <= k <= n - 3 else [k - 1, k + 1]
        xs, ys = omega[nb], y[nb]
        pred = 0.0
        for a in range(len(nb)):  # Lagrange polynomial through the neighbours
            la = 1.0
            for b in range(len(nb)):
                if b != a:
                    la *= (omega[k] - xs[b]) / (xs[a] - xs[b])
            pred += la * ys[a]
        d[k] = abs(y[k] - pred) / scale
    med = float(np.median(d[1:-1]))
    hit = [k for k in range(1, n - 1) if d[k] > SPIKE_TOL and d[k] > SPIKE_FACTOR * max(med, 1e-12)
           and d[k] >= d[k - 1] and d[k] >= d[k + 1]]
    return np.asarray(hit, int), d[hit]


def _haskind(ds, B) -> tuple[dict | None, str | None]:
    """B_Haskind / B per DOF where B is significant, or (None, why not)."""
    beta = np.mod(np.asarray(ds.wave_direction.values, float), 2 * np.pi)
    X = np.asarray(ds.excitation_force.values)  # (omega, dir, dof)
    order = np.argsort(beta)
    beta, X = beta[order], X[:, order]
    if beta.max() <= np.pi + 1e-9:  # half circle: the other half by port/starboard symmetry (|X| even)
        if beta.min() > 1e-9 or beta.max() < np.pi - 1e-9:
            return None, "the directions do not span 0-180 deg"
        keep = (beta > 1e-9) & (beta < np.pi - 1e-9)
        beta = np.concatenate([beta, 2 * np.pi - beta[keep][::-1]])
        X = np.concatenate([X, X[:, keep][:, ::-1]], axis=1)
    step = np.diff(np.concatenate([beta, beta[:1] + 2 * np.pi]))
    if step.max() > MAX_DIRECTION_STEP:
        return None, (f"directions {math.degrees(step.max()):.0f} deg apart: the energy relation needs 30 deg "
                      "or closer over the circle")
    rho, g, h = float(ds.attrs["rho"]), float(ds.attrs["g"]), float(ds.attrs["water_depth"])
    om = np.asarray(ds.omega.values, float)
    k = wavenumber(om, g, h)
    if math.isfinite(h):
        cg = om / (2 * k) * (1 + 2 * k * h / np.sinh(np.minimum(2 * k * h, 700)))
    else:
        cg = g / (2 * om)
    # periodic trapezoid over the circle
    w = 0.5 * (step + np.roll(step, 1))
    integral = np.einsum("wdk,d->wk", np.abs(X) ** 2, w)
    bh = k[:, None] / (8 * math.pi * rho * g * cg[:, None]) * integral
    out = {}
    for i in range(6):
        bii = B[:, i, i]
        peak = float(np.max(np.abs(bii)))
        sig = bii > HASKIND_MIN_B * peak if peak > 0 else np.zeros(om.size, bool)
        if not np.any(sig):
            continue
        r = bh[sig, i] / bii[sig]
        j = int(np.argmax(np.abs(r - 1)))
        out[DOF_NAMES[i]] = {"median_ratio": float(np.median(r)), "worst_ratio": float(r[j]),
                             "at_omega_rad_s": float(om[sig][j])}
    return out, None


def check(ds: xr.Dataset, *, free=None) -> dict:
    """Quality report of a database (JSON-able; see the module docstring).

    Parameters
    ----------
    ds : database (:mod:`vtwin.hydro.hydrodb` layout)
    free : (6,) bool, optional: the DOFs the vessel moves in (default all); the checks are judged on
        them (and the damping matrix's definiteness over them); held DOFs are reported, never judged
    """
    free = np.ones(6, bool) if free is None else np.asarray(free, bool)
    om = np.asarray(ds.omega.values, float)
    A, B = _rad(ds, "added_mass"), _rad(ds, "radiation_damping")
    A_inf = np.asarray(ds.added_mass_inf.values, float).T
    checks, bad = {}, {}

    def flag(k, check_name, dof, value):
        bad.setdefault(int(k), []).append({"check": check_name, "dof": dof, "value": float(value)})

    # damping diagonal; a DOF whose damping is at round-off level (yaw of a body of revolution: 1e-15 of
    # rho V w l^2) has none, and its sign is noise: it is left out of every check
    pb = _peaks(B)
    vol = max(float(np.max(np.abs(A_inf.diagonal()[:3]))) / float(ds.attrs["rho"]), 1e-30)
    ell2 = np.array([1.0, 1.0, 1.0, vol ** (2 / 3), vol ** (2 / 3), vol ** (2 / 3)])
    pb = np.where(pb > NEGLIGIBLE * float(ds.attrs["rho"]) * vol * float(om[-1]) * ell2, pb, 0.0)
    worst = {"value": 0.0}
    for i in range(6):
        if pb[i] == 0:
            continue
        rel = B[:, i, i] / pb[i]
        for k in np.flatnonzero(rel < -NEG_TOL):
            flag(k, "damping_diagonal", DOF_NAMES[i], B[k, i, i])
        j = int(np.argmin(rel))
        if rel[j] < worst["value"] and free[i]:  # judged on the DOFs the vessel moves in
            worst = {"value": float(rel[j]), "dof": DOF_NAMES[i], "at_omega_rad_s": float(om[j]),
                     "B": float(B[j, i, i])}
    checks["damping_diagonal"] = {"ok": worst["value"] >= -NEG_TOL, "threshold": -NEG_TOL,
                                  "worst_relative": worst["value"],
                                  **{k: v for k, v in worst.items() if k != "value"}}
    # damping positive semi-definite
    d = np.where(pb > 0, pb, 1.0)
    S = 0.5 * (B + np.swapaxes(B, 1, 2)) / np.sqrt(np.outer(d, d))[None]
    idx = np.flatnonzero((pb > 0) & free)
    ev = np.linalg.eigvalsh(S[:, idx][:, :, idx]) if idx.size else np.zeros((om.size, 1))
    lo = ev.min(axis=1)
    for k in np.flatnonzero(lo < -PSD_TOL):
        flag(k, "damping_psd", "coupled", lo[k])
    j = int(np.argmin(lo))
    checks["damping_psd"] = {"ok": bool(lo[j] >= -PSD_TOL), "threshold": -PSD_TOL, "min_eigenvalue": float(lo[j]),
                             "at_omega_rad_s": float(om[j])}
    # symmetry
    sym = {}
    for name, M in (("A", A), ("B", B)):
        p = _peaks(M)
        p = np.where(p > 0, p, np.inf)
        rel = np.max(np.abs(M - np.swapaxes(M, 1, 2)), axis=0) / np.sqrt(np.outer(p, p))
        rel = rel * np.outer(free, free)  # pairs of held DOFs never act
        i, jj = np.unravel_index(int(np.argmax(rel)), rel.shape)
        sym[name] = {"worst": float(rel[i, jj]), "pair": f"{DOF_NAMES[i]}-{DOF_NAMES[jj]}"}
    checks["symmetry"] = {"ok": all(s["worst"] <= SYM_TOL for s in sym.values()), "threshold": SYM_TOL, **sym}
    # A_inf by Kramers-Kronig
    half = om >= om[0] + 0.5 * (om[-1] - om[0])
    ainf = {}
    for i in range(6):
        peak = max(float(np.max(np.abs(A[:, i, i]))), abs(float(A_inf[i, i])))
        if peak == 0 or pb[i] == 0:
            continue
        est = float(np.median((A[:, i, i] - kramers_kronig_a(om, B[:, i, i]))[half]))
        ainf[DOF_NAMES[i]] = {"a_inf_database": float(A_inf[i, i]), "a_inf_kramers_kronig": est,
                              "relative": (est - float(A_inf[i, i])) / peak}
    worst_ainf = max((abs(v["relative"]) for k, v in ainf.items() if free[DOF_NAMES.index(k)]), default=0.0)
    checks["a_inf"] = {"ok": worst_ainf <= AINF_TOL, "threshold": AINF_TOL, "worst_relative": worst_ainf,
                       "per_dof": ainf}
    # Haskind
    hk, why = _haskind(ds, B)
    if hk is None:
        checks["haskind"] = {"ok": None, "skipped": why}
    else:
        # judged on the median ratio over the band where B matters: at the top of a grid the waves are
        # short and |X(beta)| has lobes narrower than the directions resolve (15 deg: ratios 0.3-1.9
        # at 2 rad/s on the reference vessels, whose medians are 0.96-1.06), so single frequencies
        # are reported, not judged
        worst_h = max((abs(v["median_ratio"] - 1) for k, v in hk.items() if free[DOF_NAMES.index(k)]), default=0.0)
        checks["haskind"] = {"ok": worst_h <= HASKIND_TOL, "threshold": HASKIND_TOL, "worst_deviation": worst_h,
                             "per_dof": hk}
    # spikes, on the grid without near-duplicate frequencies (a refined grid's union can hold two
    # values 1e-16 apart); the excitation is left to the energy relation: in oblique seas |X| has
    # interference lobes that a coarse grid samples as sharply as a spike
    spikes = []
    uniq = np.flatnonzero(np.concatenate([[True], np.diff(om) > 1e-9 * (om[-1] - om[0])]))
    series = [(f"A_{DOF_NAMES[i]}", A[:, i, i], DOF_NAMES[i]) for i in range(6) if pb[i] > 0]
    series += [(f"B_{DOF_NAMES[i]}", B[:, i, i], DOF_NAMES[i]) for i in range(6) if pb[i] > 0]
    for label, y, dof in series:
        for k, dv in zip(*_spikes(om[uniq], y[uniq])):
            flag(uniq[k], "spike", dof, y[uniq[k]])
            spikes.append({"series": label, "omega_rad_s": float(om[uniq[k]]), "departure": float(dv)})
    checks["spikes"] = {"ok": not spikes, "threshold": SPIKE_TOL, "found": spikes[:20], "n": len(spikes)}

    bad_list = [{"omega_rad_s": float(om[k]), "failures": v} for k, v in sorted(bad.items())]
    relevant = [b for b in bad_list if any(f["dof"] == "coupled" or free[DOF_NAMES.index(f["dof"])]
                                           for f in b["failures"])]
    return {"schema": SCHEMA, "n_omega": int(om.size), "omega_rad_s": [float(om[0]), float(om[-1])],
            "checks": checks, "bad_frequencies": bad_list, "ok": not relevant and all(
                c.get("ok") is not False for name, c in checks.items() if name not in ADVISORY)}


def describe(b) -> str:
    f = b["failures"][0]
    more = f" (+{len(b['failures']) - 1} more)" if len(b["failures"]) > 1 else ""
    what = {"damping_diagonal": "negative damping", "damping_psd": "damping matrix not positive semi-definite",
            "spike": "spike"}[f["check"]]
    return f"{b['omega_rad_s']:.4g} rad/s: {what} of {f['dof']} ({f['value']:.3g}){more}"


def repaired(ds: xr.Dataset, *, free=None, source: str = "database", panel_size: float | None = None) -> xr.Dataset:
    """The database checked (report in ``attrs["quality"]``, JSON) with its bad frequencies dropped.

    Dropping is the repair: the frequencies either side are sound and A, B, X are smooth between them,
    so the twin interpolates across the gap.  The notes (``attrs["quality_notes"]``, JSON list) name each
    dropped frequency, its check, DOF and value; ``attrs["quality_sound"]`` is 0 when the database
    cannot be made sound this way (too many bad frequencies, or the highest ones), with the fix.
    Never touches a file: the caller decides what to save.
    """
    rep = check(ds, free=free)
    notes = []
    out = ds
    fr = np.ones(6, bool) if free is None else np.asarray(free, bool)
    bad = [b for b in rep["bad_frequencies"]  # failures of held DOFs never act on the twin: kept
           if any(f["dof"] == "coupled" or fr[DOF_NAMES.index(f["dof"])] for f in b["failures"])]
    om = np.asarray(ds.omega.values, float)
    sound = True
    if bad:
        drop = [b["omega_rad_s"] for b in bad]
        frac = len(drop) / om.size
        top = sum(1 for w in drop if w >= om[-max(2, om.size // 10)])
        keep = ~np.isin(om, drop)
        if np.count_nonzero(keep) >= 4:
            out = ds.isel(omega=np.flatnonzero(keep))
        for b in bad:
            notes.append(f"{source}: dropped {describe(b)}")
        if top >= 2 and np.count_nonzero(keep) >= 4:
            notes.append(f"{source}: the grid now ends at {float(om[keep][-1]):.4g} rad/s (its highest frequencies "
                         "failed the checks); above it the radiation memory follows its high-frequency tail")
        if frac > MAX_BAD_FRACTION or np.count_nonzero(keep) < 4:
            sound = False
            fix = (f"rebuild with finer panels (hydrodynamics.panel_size_m: {0.7 * panel_size:.3g})"
                   if panel_size else "re-solve it with finer panels")
            notes.append(f"{source}: {len(drop)} of {om.size} frequencies failed the checks: it cannot be made "
                         f"sound by dropping them; {fix} or stop the grid below {min(drop):.3g} rad/s")
        after = check(out, free=free) if out is not ds else rep
    else:
        after = rep
    for name in ("symmetry", "a_inf", "haskind"):
        c = after["checks"][name]
        if c.get("ok") is False:
            if name == "symmetry":
                notes.append(f"{source}: reciprocity error {max(c['A']['worst'], c['B']['worst']):.3g} of the "
                             f"diagonal scale (A {c['A']['pair']}, B {c['B']['pair']}; threshold {SYM_TOL:g})")
            elif name == "a_inf":
                notes.append(f"{source}: A_inf differs from the Kramers-Kronig value of the high-frequency A(w) by "
                             f"{c['worst_relative']:.3g} of max A_ii (threshold {AINF_TOL:g}); the radiation fit "
                             "corrects A_inf")
            else:
                worst = max(c["per_dof"].items(), key=lambda kv: abs(kv[1]["worst_ratio"] - 1))
                notes.append(f"{source}: Haskind (energy) relation off by {c['worst_deviation']:.2f} for {worst[0]} "
                             f"at {worst[1]['at_omega_rad_s']:.3g} rad/s (threshold {HASKIND_TOL:g})")
    out = out.copy()
    out.attrs = dict(out.attrs)
    out.attrs["quality"] = json.dumps({"before_repair": rep, "after_repair": after})
    out.attrs["quality_notes"] = json.dumps(notes)
    out.attrs["quality_sound"] = int(sound)
    return out


def notes_of(ds: xr.Dataset) -> list[str]:
    """The quality notes stored by :func:`repaired` (empty when none)."""
    try:
        return list(json.loads(ds.attrs.get("quality_notes", "[]")))
    except (TypeError, ValueError):
        return []
