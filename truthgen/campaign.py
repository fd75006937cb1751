"""Concealed-effect campaigns of the independent truth (module docstring of :mod:`truthgen`).

    python -m truthgen.campaign --hull box100 --effect gm_error --rate-hz 20 --seed 1 --out DIR

writes ``DIR/<trial>/`` recordings (decays from two heels, held before release; beam-sea wave trials
coming from starboard; optionally a white-noise trial), ``DIR/vessel.yaml`` (the nominal vessel file:
what the user believes, also on ``/vessel/description``) and ``DIR/truth.json`` (what was concealed).

    python -m truthgen.campaign --hull bilge80 --effect viscous_roll_damping --basin --scale 40 --out DIR

is a model-basin campaign instead: the same decays and regular beam waves at frequencies around the
roll resonance (``--regular-ratios``, of the nominal w_n), their amplitude set for a nominal linear
resonant roll of ``--regular-roll-deg``; probes several metres from the model (upwave, abeam, downwave)
with their positions in ``/trial``; with ``--scale N`` every record is at model scale 1:N (Froude: lengths
/ N, times / sqrt N, rates x sqrt N) and ``/trial`` says ``scale: "1:N"``; ``--rate-hz`` is then the
model-scale rate.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from . import bag, hydro
from .hull import G, Hull
from .sensors import SensorSpec, point_kinematics, point_position, sample
from .sim import Sea, Truth, integrate

HULLS = {
    # plain box barge, heavy deck cargo
    "box100": Hull(length=100.0, breadth=30.0, depth=10.0, draft=5.0, bilge_radius=0.0, kg=11.0, kxx=11.5),
    # rounded-bilge pontoon
    "bilge80": Hull(length=80.0, breadth=24.0, depth=9.0, draft=4.5, bilge_radius=2.0, kg=8.5, kxx=9.2),
}
EFFECTS = ("none", "gm_error", "viscous_roll_damping", "roll_inertia_error", "sensor_lever_arm",
           "sensor_time_offset", "trial_time_offset", "nonlinear_restoring")
PANEL_M = {"box100": 1.25, "bilge80": 1.2}  # roll added mass within ~3 % of the panel-converged value
# (box100 at 0.55 rad/s: 1.303e9 at 2.5 m, 1.262e9 at 1.7 m, 1.241e9 at 1.25 m; linear extrapolation 1.18e9)
ZETA_ROLL = 0.02  # linear viscous roll damping of the nominal file and the truth, fraction of critical
MOORING_PERIOD_S = 120.0  # the soft sway mooring's natural period


@dataclass
class CampaignSpec:
    hull: str = "box100"
    effect: str = "none"
    rate_hz: float = 10.0
    seed: int = 0
    wave_duration_s: float = 1200.0
    hs_m: tuple = (1.5, 3.0)
    tp_s: float = 10.0
    white_noise: bool = False
    decay_heels_deg: tuple = (3.0, 6.0)
    decay_s: float = 240.0
    panel_m: float | None = None  # default: the hull's (PANEL_M)
    n_omega: int = 36
    strength: dict = field(default_factory=dict)  # effect parameters (defaults below)
    basin: bool = False  # regular waves around the roll resonance instead of the irregular seas
    regular_ratios: tuple = (0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25)
    regular_roll_deg: float = 5.0  # nominal linear roll at resonance sets the regular waves' amplitude
    scale: float | None = None  # model scale 1:scale of the records (None: full scale)


def default_strength(effect, hull: Hull) -> dict:
    return {"gm_error": {"kg_offset_m": 0.6},
            "viscous_roll_damping": {"extra_zeta_at_5deg": 0.02},
            "roll_inertia_error": {"kxx_factor": 1.10},
            "sensor_lever_arm": {"point": "imu_port", "offset_m": [0.0, 0.0, -3.0]},
            "sensor_time_offset": {"sensor": "pose", "offset_s": 0.8},
            "trial_time_offset": {"sensor": "pose", "offset_s": 2.0, "trial_index": -1},
            "nonlinear_restoring": {"knuckle_deg": 4.0, "gain": 0.6}}.get(effect, {})


def imu_points(h: Hull) -> dict:
    """IMU positions in the vessel file's body frame (aft perpendicular, baseline, centreline)."""
    L, B, D = h.length, h.breadth, h.depth
    return {"imu_bow": [0.95 * L, 0.0, D], "imu_port": [0.5 * L, 0.45 * B, D], "imu_stbd_aft": [0.1 * L, -0.45 * B, D]}


def _transfer(T, A, B, X):
    """Coefficients about another reference point: q_P = T q_Q  =>  A_Q = T' A_P T, X_Q = T' X_P."""
    return (np.einsum("ji,njk,kl->nil", T, A, T), np.einsum("ji,njk,kl->nil", T, B, T), X @ T)


def vessel_yaml(h: Hull, moor_k: float) -> str:
    doc = {"schema": "vessel/1", "name": f"truthgen_{h.length:g}x{h.breadth:g}",
           "description": "prismatic hull of the independent truth generator (truthgen)",
           "source": "truthgen.campaign (nominal: what the user believes)",
           "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": G, "water_depth_m": float("inf")},
           "hull": {"box": {"length_m": h.length, "breadth_m": h.breadth, "depth_m": h.depth,
                            "bilge_radius_m": h.bilge_radius}},
           "loading": {"draft_m": h.draft, "cog_m": [h.length / 2, 0.0, h.kg],
                       "radii_of_gyration_m": [h.kxx, 0.27 * h.length, 0.27 * h.length],
                       "free_dofs": ["sway", "heave", "roll"]},
           "mooring": {"horizontal_stiffness": {"surge_N_m": 0.0, "sway_N_m": float(round(moor_k, 1)), "yaw_N_m_rad": 0.0}},
           "damping": {"roll_linear_fraction_critical": ZETA_ROLL},
           "points": imu_points(h)}
    return yaml.safe_dump(doc, sort_keys=False)


def build_truth(spec: CampaignSpec, dt: float):
    """(Truth, nominal hull, truth hull, extras) of a campaign."""
    nom = HULLS[spec.hull]
    st = {**default_strength(spec.effect, nom), **spec.strength}
    true = nom
    if spec.effect == "gm_error":
        true = replace(nom, kg=nom.kg + st["kg_offset_m"])
    elif spec.effect == "roll_inertia_error":
        true = replace(nom, kxx=nom.kxx * st["kxx_factor"])
    w_hi = min(3.0, math.sqrt(G * 2.5 / nom.draft))
    omega = np.linspace(w_hi / spec.n_omega, w_hi, spec.n_omega)
    coef = hydro.coefficients(nom, panel_m=spec.panel_m or PANEL_M[spec.hull], omega=omega)  # about the nominal CoG
    dz = true.kg - nom.kg
    Tm = np.array([[1.0, 0.0, dz], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    A, B, X = _transfer(Tm, coef.A, coef.B, coef.X)
    coef = hydro.Coefficients(coef.omega, A, B, X, coef.info)
    K, A_inf = hydro.retardation(coef, dt=dt, t_max=60.0)
    M = true.mass_matrix()
    C = true.restoring()
    # the nominal file's mooring and linear roll damping, computed the truth's own way
    m22 = M[0, 0] + np.interp(2 * math.pi / MOORING_PERIOD_S, coef.omega, coef.A[:, 0, 0])
    moor_k = m22 * (2 * math.pi / MOORING_PERIOD_S) ** 2
    C = C.copy()
    C[0, 0] += moor_k
    wn = math.sqrt(C[2, 2] / (M[2, 2] + A_inf[2, 2]))
    for _ in range(5):
        wn = math.sqrt(C[2, 2] / (M[2, 2] + np.interp(wn, coef.omega, coef.A[:, 2, 2])))
    bcr = 2 * math.sqrt((M[2, 2] + np.interp(wn, coef.omega, coef.A[:, 2, 2])) * C[2, 2])
    tr = Truth(M=M, A_inf=A_inf, C=C, K=K, dt=dt, b1_roll=ZETA_ROLL * bcr)
    if spec.effect == "viscous_roll_damping":
        a = math.radians(5.0)
        tr.b2_roll = st["extra_zeta_at_5deg"] * bcr * 3 * math.pi / (8 * wn * a)
        st["roll_quadratic_N_m_s2_rad2"] = tr.b2_roll
    if spec.effect == "nonlinear_restoring":
        tr.knuckle_rad = math.radians(st["knuckle_deg"])
        tr.knuckle_gain = st["gain"]
    extras = {"strength": st, "moor_k": moor_k, "roll_natural_period_s": 2 * math.pi / wn, "b_cr": bcr,
              "coefficients": coef, "gm_true_m": true.gm, "gm_nominal_m": nom.gm}
    if spec.basin:
        extras["regular_amplitude_m"] = _amplitude_for_roll(coef, M, C, tr.b1_roll, wn, math.radians(spec.regular_roll_deg))
    return tr, nom, true, extras


def full_scale_rate(spec: CampaignSpec) -> float:
    """The sample rate at full scale, Hz (``rate_hz`` is the records' rate, at model scale when ``scale``)."""
    return spec.rate_hz / math.sqrt(spec.scale) if spec.scale else spec.rate_hz


def _amplitude_for_roll(coef, M, C, b1_roll, wn, roll):
    """Wave amplitude (m) of a regular beam wave at wn whose linear roll (potential flow + the linear
    viscous roll damping) is ``roll`` rad."""
    A = np.array([np.interp(wn, coef.omega, coef.A[:, i, j]) for i in range(3) for j in range(3)]).reshape(3, 3)
    B = np.array([np.interp(wn, coef.omega, coef.B[:, i, j]) for i in range(3) for j in range(3)]).reshape(3, 3)
    B[2, 2] += b1_roll
    X = np.array([np.interp(wn, coef.omega, coef.X[:, j].real) + 1j * np.interp(wn, coef.omega, coef.X[:, j].imag)
                  for j in range(3)])
    H = -wn * wn * (M + A) - 1j * wn * B + C
    return float(roll / abs(np.linalg.solve(H, X)[2]))


def _trial_recordings(spec, tr, nom, true, extras, rng):
    """Yield (name, trial dict, pose, imu, probes) of every trial."""
    dt = tr.dt
    fs = full_scale_rate(spec)
    st = extras["strength"]
    points = imu_points(nom)
    cog_nom = np.array([nom.length / 2, 0.0, nom.kg])
    cog_true = np.array([nom.length / 2, 0.0, true.kg])
    rel = {}  # true body positions of the IMUs from the true CoG
    for p, r in points.items():
        r = np.array(r, float)
        if spec.effect == "sensor_lever_arm" and p == st["point"]:
            r = r + np.array(st["offset_m"], float)
        rel[p] = r - cog_true
    pose_point = cog_nom - cog_true  # the tracker follows what the file calls the CoG
    probes_xy = {"wp_down": (0.0, nom.breadth / 2 + 25.0), "wp_up": (0.0, -(nom.breadth / 2 + 25.0))}
    if spec.basin:  # a basin's probes: upwave in the tank, abeam of the model off its bow, downwave
        probes_xy = {"wp_upwave": (0.0, -(nom.breadth / 2 + 2.0 * nom.breadth)),
                     "wp_abeam": (nom.length / 2 + 1.0 * nom.breadth, 0.0),
                     "wp_downwave": (0.0, nom.breadth / 2 + 1.0 * nom.breadth)}
    t_epoch = 1000.0 + 100.0 * rng.uniform()  # recordings do not start at 0
    trials = []
    for k, heel in enumerate(spec.decay_heels_deg):
        trials.append(("decay", f"decay_{heel:g}deg", heel))
    if spec.basin:
        for r in spec.regular_ratios:
            trials.append(("regular", f"regular_{r:g}wn", r))
    else:
        for hs in spec.hs_m:
            trials.append(("irregular", f"irregular_hs{hs:g}", hs))
    if spec.white_noise:
        trials.append(("white_noise", "white_noise_hs1", 1.0))
    i_lag = st.get("trial_index", -1) % len(trials) if spec.effect == "trial_time_offset" else None
    imu_spec = {"f": SensorSpec(noise=0.004, quantum=5e-4), "w": SensorSpec(noise=1.5e-4, quantum=1e-5)}
    for it, (kind, name, par) in enumerate(trials):
        pose_lag = 0.0
        if spec.effect == "sensor_time_offset" and st["sensor"] == "pose":
            pose_lag = st["offset_s"]
        if i_lag is not None and it == i_lag:
            pose_lag = st["offset_s"]
        if kind == "decay":
            hold = rng.uniform(5.0, 20.0)
            n = int(round((hold + spec.decay_s) / dt))
            n_hold = int(round(hold / dt))
            phi0 = math.radians(par) * rng.uniform(0.9, 1.1)
            push = rng.choice([0.0, 0.0, 0.3]) * math.radians(par) * 2 * math.pi / extras["roll_natural_period_s"]
            x, v, a = integrate(tr, np.zeros((n, 3)), x0=(0.0, 0.0, phi0), v0=(0.0, 0.0, push), hold_steps=n_hold)
            drift = rng.uniform(-0.01, 0.01) * math.pi / 180  # rad/s, during the hold
            tt = np.arange(n) * dt
            x = x.copy()
            x[:n_hold, 2] += drift * (tt[:n_hold] - tt[n_hold])
            meta = {"kind": "decay", "trial": name, "dof": "roll", "initial_roll_deg": round(par, 1),
                    "notes": "calm water; vessel held at the initial heel, then released"}
            eta = {}
            truth_rel = {"hold_s": hold, "release_t_s": t_epoch + tt[n_hold], "heel_deg": math.degrees(phi0),
                         "push_rad_s": push}
        else:
            lead = 600.0  # a slow ramp and a long lead: the 120 s sway mooring mode is hardly damped, and a
            # fast start would leave it swinging through the record
            dur = spec.wave_duration_s + lead
            n = int(round(dur / dt))
            if kind == "regular":
                w_reg = par * 2 * math.pi / extras["roll_natural_period_s"]
                amp = extras["regular_amplitude_m"]
                sea = Sea(np.array([w_reg]), np.array([amp * np.exp(1j * rng.uniform(0, 2 * math.pi))]), math.pi / 2)
            else:
                sea = Sea.irregular(par, spec.tp_s, beta=math.pi / 2, seed=int(rng.integers(1 << 31)),
                                    white=(kind == "white_noise"), w_lo=0.25,
                                    w_hi=min(1.8, extras["coefficients"].omega[-1]))
            tt = np.arange(n) * dt
            ramp = 0.5 - 0.5 * np.cos(math.pi * np.clip(tt / (0.8 * lead), 0.0, 1.0))
            F = sea.force(tt, extras["coefficients"].omega, extras["coefficients"].X) * ramp[:, None]
            x, v, a = integrate(tr, F)
            cut = int(round(lead / dt))  # the recording starts after the start-up transient
            x, v, a, tt = x[cut:], v[cut:], a[cut:], tt[cut:]
            eta = {p: sea.elevation(tt, *xy) for p, xy in probes_xy.items()}
            if kind == "regular":
                meta = {"kind": kind, "trial": name, "wave_amplitude_m": amp, "wave_period_s": 2 * math.pi / w_reg,
                        "heading_deg": 270.0, "heading_convention": "coming_from",
                        "probe_positions_m": {p: list(xy) for p, xy in probes_xy.items()},
                        "notes": "regular beam waves from starboard; probes upwave, abeam off the bow, downwave"}
            else:
                meta = {"kind": kind, "trial": name, "hs_m": par, "tp_s": spec.tp_s,
                        "gamma": 3.3 if kind == "irregular" else None,
                        "heading_deg": 270.0, "heading_convention": "coming_from",
                        "probe_positions_m": {p: list(xy) for p, xy in probes_xy.items()},
                        "notes": "beam seas from starboard; probes 25 m off each side"}
            truth_rel = {}
        t_int = tt - tt[0] + t_epoch
        t_out = np.arange(t_int[0] + 0.5 / fs, t_int[-1] - 1.0, 1.0 / fs)
        imu = {}
        for p, r in rel.items():
            f, w = point_kinematics(x, v, a, r)
            _, fs_ = sample(t_int, f, fs, replace(imu_spec["f"], bias=rng.uniform(-0.01, 0.01)), rng, t_out=t_out)
            _, ws_ = sample(t_int, w, fs, replace(imu_spec["w"], bias=rng.uniform(-5e-5, 5e-5)), rng, t_out=t_out)
            imu[p] = (t_out, fs_, ws_)
        disp = point_position(x, pose_point)
        _, pos = sample(t_int, disp, fs, SensorSpec(noise=0.003, quantum=1e-4, lag_s=pose_lag), rng, t_out=t_out, filt=False)
        _, ang = sample(t_int, x[:, 2], fs, SensorSpec(noise=5e-5, quantum=1e-5, lag_s=pose_lag), rng, t_out=t_out, filt=False)
        rpy = np.column_stack([ang, np.zeros_like(ang), np.zeros_like(ang)])
        probes = {}
        for p, e in eta.items():
            _, es = sample(t_int, e, fs, SensorSpec(noise=0.003, quantum=1e-4), rng, t_out=t_out)
            probes[p] = (t_out, probes_xy[p], es)
        if spec.scale:
            meta, (t_out, pos, rpy), imu, probes = _to_model_scale(spec.scale, meta, (t_out, pos, rpy), imu, probes)
        yield name, meta, (t_out, pos, rpy), imu, probes, {**truth_rel, "pose_lag_s": pose_lag}


def _to_model_scale(lam, meta, pose, imu, probes):
    """Records at model scale 1:lam by Froude similarity: lengths / lam, times / sqrt(lam), angles and
    accelerations unchanged, angular rates x sqrt(lam)."""
    ts = math.sqrt(lam)
    t, pos, rpy = pose
    imu = {p: (ti / ts, f, w * ts) for p, (ti, f, w) in imu.items()}
    probes = {p: (ti / ts, (xy[0] / lam, xy[1] / lam), e / lam) for p, (ti, xy, e) in probes.items()}
    meta = dict(meta, scale=f"1:{lam:g}")
    for k in ("hs_m", "wave_amplitude_m"):
        if meta.get(k) is not None:
            meta[k] = meta[k] / lam
    for k in ("tp_s", "wave_period_s"):
        if meta.get(k) is not None:
            meta[k] = meta[k] / ts
    if "probe_positions_m" in meta:
        meta["probe_positions_m"] = {p: [xy[0] / lam, xy[1] / lam] for p, xy in meta["probe_positions_m"].items()}
    return meta, (t / ts, pos / lam, rpy), imu, probes


def make_campaign(spec: CampaignSpec, out: Path) -> dict:
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise SystemExit(f"error: {out} exists and is not empty; choose a new --out (nothing was written)")
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(spec.seed)
    fs = full_scale_rate(spec)
    k = max(1, math.ceil(1.0 / (fs * 0.05) - 1e-9))
    dt = 1.0 / (fs * k)  # internal step (full scale): the sample interval split in parts of at most 0.05 s
    tr, nom, true, extras = build_truth(spec, dt)
    vy = vessel_yaml(nom, extras["moor_k"])
    (out / "vessel.yaml").write_text(vy)
    trials = {}
    for name, meta, pose, imu, probes, trel in _trial_recordings(spec, tr, nom, true, extras, rng):
        bag.write(out / name, vessel_yaml=vy, trial=meta, pose=pose, imu=imu, probes=probes)
        trials[name] = trel
    st = dict(extras["strength"])
    truth = {"generator": "truthgen", "hull": spec.hull, "effect": spec.effect, "parameters": st,
             "rate_hz": spec.rate_hz, "seed": spec.seed, "wave_duration_s": spec.wave_duration_s,
             "white_noise": spec.white_noise, "hs_m": list(spec.hs_m), "trials": trials,
             "basin": spec.basin, "scale": spec.scale,
             "regular_amplitude_m_full_scale": extras.get("regular_amplitude_m"),
             "units": "full scale (the records are at model scale 1:scale when scale is set)",
             "roll_natural_period_s": extras["roll_natural_period_s"], "gm_true_m": extras["gm_true_m"],
             "gm_nominal_m": extras["gm_nominal_m"], "coefficients": extras["coefficients"].info,
             "internal_dt_s": dt}
    (out / "truth.json").write_text(json.dumps(truth, indent=1))
    return truth


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m truthgen.campaign", description=__doc__.split("\n\n")[0])
    p.add_argument("--hull", choices=sorted(HULLS), default="box100")
    p.add_argument("--effect", choices=EFFECTS, default="none")
    p.add_argument("--rate-hz", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--wave-duration-s", type=float, default=1200.0)
    p.add_argument("--hs-m", type=float, nargs="+", default=[1.5, 3.0])
    p.add_argument("--white-noise", action="store_true")
    p.add_argument("--panel-m", type=float, default=None)
    p.add_argument("--n-omega", type=int, default=36)
    p.add_argument("--basin", action="store_true", help="regular waves around the roll resonance (a basin test)")
    p.add_argument("--regular-ratios", type=float, nargs="+", default=list(CampaignSpec.regular_ratios))
    p.add_argument("--regular-roll-deg", type=float, default=CampaignSpec.regular_roll_deg)
    p.add_argument("--scale", type=float, default=None, help="records at model scale 1:SCALE (Froude)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    spec = CampaignSpec(hull=a.hull, effect=a.effect, rate_hz=a.rate_hz, seed=a.seed, wave_duration_s=a.wave_duration_s,
                        hs_m=tuple(a.hs_m), white_noise=a.white_noise, panel_m=a.panel_m, n_omega=a.n_omega,
                        basin=a.basin, regular_ratios=tuple(a.regular_ratios), regular_roll_deg=a.regular_roll_deg,
                        scale=a.scale)
    truth = make_campaign(spec, Path(a.out))
    print(json.dumps({k: truth[k] for k in ("hull", "effect", "parameters", "roll_natural_period_s")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
