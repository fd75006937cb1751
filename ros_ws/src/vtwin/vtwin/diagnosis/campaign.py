"""Concealed-effect test campaigns: recordings of a "truth" vessel that holds physics the twin lacks.

Issue 5 ("Proof on concealed-effect data") needs reproducible recordings in which a *truth*
configuration contains one effect the twin does not, recorded through the ``recording/1`` schema
exactly as a model-test campaign would be, with realistic sensor noise, bias and sample rate.
This module is the generator's physics (the truth, its trials, what the instruments log);
``vtwin_recording.campaign`` writes the recordings (rosbag2) and the truth files.

A :class:`Case` names the twin (a reference vessel), the concealed effect and its parameters.
The truth is built from the twin's own vessel file: its YAML is changed by the effect's recipe
(KG raised, a quadratic roll damping added, the wells' restricted openings given, an IMU moved),
and/or the truth runs with other simulation options (``nonlinear=True``, ``wells="dynamic"``),
and/or the sensors are distorted (a channel delayed).  Every trial of the campaign
(:class:`CampaignSpec`: roll decays at two or three initial heels in calm water, a white-noise
test, irregular seas at two or three Hs) is simulated with the truth, turned into what the
instruments would have logged (:class:`SensorModel`: white noise, constant biases, sample rate,
applied after the simulation, seeded) and written to ``<out>/<dir>/<trial>/`` (``<dir>`` =
:attr:`Case.directory`, a name that does not give the effect away) with the **twin's**
vessel file text on ``/vessel/description``, never the truth's.

The truth of each case is written to ``<out>/<dir>.truth.json``, outside the case's directory;
a README in ``<out>`` says that the diagnosis tool must never read it.  Generation is
deterministic: the same case, seed and mode give byte-identical recordings.

Hydrodynamic database.  ``vtwin.hydro.model.database_key`` hashes the hull mesh, the environment, the
frequency/heading grids *and the rotation centre (the CoG)*.  Damping, radii of gyration, wells,
points and mooring do not enter it, but a KG change does: :func:`truth_database` then moves the
twin's (shipped) database to the truth CoG with :func:`vtwin.hydro.hydrodb.transformed`, an exact rigid
transform, after checking that nothing else of the BEM input differs.  No BEM solve is ever run.

Timing and frames.  Recording time 0 is the release of a decay, or ``settle_s`` after the
wavemaker started for a wave trial (the vessel is then *not* at rest: the record starts once the
model has fully interacted with the waves, as in ``001_...`` section 2.4).  ``/vessel/pose`` and
the linear part of ``/vessel/twist`` are the motion of the body point that the twin's vessel file
calls the CoG (``loading.cog_m``), the pose angles the truth's Euler angles; each IMU reads the
specific force (REP 145, gravity included) and body rates at its *true* position; the probe
``origin`` reads the incident elevation at the hydro-frame origin (ramped as the run's forcing).
"""

from __future__ import annotations

import json
import logging
import math
import zlib
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from vtwin import DOF_NAMES
from vtwin.diagnosis.effects import EFFECT_IDS, LIBRARY, EffectError, apply_effect
from vtwin.base.errors import VtwinError
from vtwin.hydro.model import VesselModel, build_model, database_key, derived_database, load_database
from vtwin.signals.spectra import (
    PAPER_SCALE, PAPER_WHITE_NOISE_CORNERS, froude_scale_frequency, jonswap, trapezoid_white_noise
)
from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin, point_kinematics, wave_ramp
from vtwin.hydro.vessel import Vessel, load_vessel, parse_vessel
from vtwin.hydro.waves import WaveField


__all__ = [
    "EFFECTS", "CampaignError", "SensorModel", "CampaignSpec", "Trial", "Case", "TruthSetup", "MeasuredTrial",
    "default_cases", "truth_setup", "truth_database", "simulate_trial", "measure_trial", "truth_facts",
    "trial_seed", "TRUTH_SUFFIX", "TRUTH_SCHEMA", "PROBE", "CAMPAIGNS",
]

LOG = logging.getLogger(__name__)

EFFECTS = EFFECT_IDS
"""Effect ids a case can conceal (the ids of issue 5's report, :data:`vtwin.diagnosis.effects.EFFECT_IDS`)."""

TRUTH_SUFFIX = ".truth.json"
TRUTH_SCHEMA = "concealed_truth/1"
PROBE = "origin"  # the wave probe of wave trials, at the hydro-frame origin (above the mean CoG)


class CampaignError(VtwinError):
    """A concealed-effect case or campaign cannot be built as asked."""


# ----------------------------------------------------------------------------- sensors
@dataclass(frozen=True)
class SensorModel:
    """What the instruments add to the truth's motions (applied after the simulation).

    Noise is white and Gaussian, drawn per trial; biases are constant over a campaign (one draw
    per case and sensor axis, Gaussian with the stated standard deviation), as a sensor keeps its
    offset between runs.  All values are 1-sigma, SI units.

    Attributes
    ----------
    rate_hz : sample rate of every topic, Hz (full scale)
    accel_noise_m_s2, gyro_noise_rad_s : IMU accelerometer and gyro white noise, per axis
    accel_bias_m_s2, gyro_bias_rad_s : IMU bias spread, per axis
    pose_position_noise_m, pose_angle_noise_rad : motion tracker (``/vessel/pose``) noise
    pose_position_bias_m, pose_angle_bias_rad : its bias spread (zero offset, mounting misalignment)
    twist_velocity_noise_m_s, twist_rate_noise_rad_s : ``/vessel/twist`` noise
    probe_noise_m, probe_bias_m : wave probe noise and bias spread
    """

    rate_hz: float = 20.0
    accel_noise_m_s2: float = 0.01
    gyro_noise_rad_s: float = 1.0e-4
    accel_bias_m_s2: float = 0.02
    gyro_bias_rad_s: float = 5.0e-5
    pose_position_noise_m: float = 0.01
    pose_angle_noise_rad: float = math.radians(0.01)
    pose_position_bias_m: float = 0.01
    pose_angle_bias_rad: float = math.radians(0.02)
    twist_velocity_noise_m_s: float = 0.005
    twist_rate_noise_rad_s: float = 1.0e-4
    probe_noise_m: float = 0.005
    probe_bias_m: float = 0.005

    def validate(self):
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise CampaignError(f"sensor rate_hz must be > 0, got {self.rate_hz}")
        for k, v in asdict(self).items():
            if not (v >= 0 and math.isfinite(v)):
                raise CampaignError(f"sensor {k} must be a finite number >= 0, got {v}")

    def time_step(self) -> tuple[float, int]:
        """(simulation dt_s, output_every): dt <= 0.05 s and an integer number of steps per sample."""
        period = 1.0 / self.rate_hz
        every = max(1, math.ceil(period / 0.05 - 1e-9))
        return period / every, every

    def draw_biases(self, rng: np.random.Generator, points: list[str], probes: list[str]) -> dict:
        """One bias per sensor axis (JSON-able lists), in a fixed order."""
        b = {"pose_position_m": (rng.standard_normal(3) * self.pose_position_bias_m).tolist(),
             "pose_angle_rad": (rng.standard_normal(3) * self.pose_angle_bias_rad).tolist(),
             "imu": {}, "probe_m": {}}
        for p in points:
            b["imu"][p] = {"specific_force_m_s2": (rng.standard_normal(3) * self.accel_bias_m_s2).tolist(),
                           "body_rates_rad_s": (rng.standard_normal(3) * self.gyro_bias_rad_s).tolist()}
        for p in probes:
            b["probe_m"][p] = float(rng.standard_normal() * self.probe_bias_m)
        return b

    def apply(self, clean: dict, biases: dict, rng: np.random.Generator) -> dict:
        """Noisy, biased copies of clean channels (``pose6``, ``twist6``, ``imu``, ``probes``)."""
        n = clean["pose6"].shape[0]
        pose = clean["pose6"].copy()
        pose[:, :3] += rng.standard_normal((n, 3)) * self.pose_position_noise_m + biases["pose_position_m"]
        pose[:, 3:] += rng.standard_normal((n, 3)) * self.pose_angle_noise_rad + biases["pose_angle_rad"]
        twist = clean["twist6"].copy()
        twist[:, :3] += rng.standard_normal((n, 3)) * self.twist_velocity_noise_m_s
        twist[:, 3:] += rng.standard_normal((n, 3)) * self.twist_rate_noise_rad_s
        imu = {}
        for p, (f, w) in clean["imu"].items():
            b = biases["imu"][p]
            imu[p] = (f + rng.standard_normal((n, 3)) * self.accel_noise_m_s2 + b["specific_force_m_s2"],
                      w + rng.standard_normal((n, 3)) * self.gyro_noise_rad_s + b["body_rates_rad_s"])
        probes = {p: eta + rng.standard_normal(n) * self.probe_noise_m + biases["probe_m"].get(p, 0.0)
                  for p, eta in clean["probes"].items()}
        return {"pose6": pose, "twist6": twist, "imu": imu, "probes": probes}


# ----------------------------------------------------------------------------- trials
@dataclass(frozen=True)
class Trial:
    """One test of a campaign (one recording).

    ``duration_s`` is the recorded length; a wave trial is simulated for ``settle_s`` more
    before the recording starts (the wavemaker ramps up over ``ramp_s``).
    """

    name: str
    kind: str  # "decay" | "white_noise" | "irregular"
    duration_s: float
    initial_roll_deg: float | None = None
    spectrum: str | None = None  # "jonswap" | "trapezoid"
    hs_m: float | None = None
    tp_s: float | None = None
    gamma: float | None = None
    omega_corners_rad_s: tuple | None = None
    heading_deg: float | None = None
    wave_seed: int | None = None
    settle_s: float = 0.0
    ramp_s: float = 0.0

    @property
    def has_waves(self) -> bool:
        return self.kind != "decay"

    def waves(self, model: VesselModel, ds) -> WaveField | None:
        """The incident waves of the trial (None for a decay): seeded, on the FFT grid of the whole
        run (no repeat within it), inside the database's frequency range."""
        if not self.has_waves:
            return None
        env = model.vessel.environment
        if self.spectrum == "jonswap":
            def spec(w):
                return jonswap(w, self.hs_m, self.tp_s, self.gamma)
        else:
            def spec(w):
                return trapezoid_white_noise(w, self.hs_m, omega_corners=self.omega_corners_rad_s)
        return WaveField.from_spectrum(spec, math.radians(self.heading_deg), seed=self.wave_seed,
                                       omega_min=float(ds.omega.min()), omega_max=float(ds.omega.max()),
                                       method="fft", duration_s=self.settle_s + self.duration_s, g=env.gravity,
                                       water_depth=env.water_depth, info={"trial": self.name})

    def message(self, sample_rate_hz: float) -> dict:
        """The public /trial JSON: what a test log says (nothing about the truth)."""
        m = {"kind": self.kind, "trial": self.name, "scale": "full", "sample_rate_hz": sample_rate_hz,
             "duration_s": self.duration_s, "source": "vtwin_recording.campaign: synthetic model-test campaign"}
        if self.kind == "decay":
            m.update(dof="roll", initial_roll_deg=self.initial_roll_deg,
                     note="t = 0 at the release from the held initial heel; calm water")
        else:
            m.update(spectrum=self.spectrum, hs_m=self.hs_m, heading_deg=self.heading_deg,
                     heading_convention="going_towards", seed=self.wave_seed, wave_probe=PROBE,
                     record_start_after_s=self.settle_s,
                     note=f"the recording starts {self.settle_s:g} s after the wavemaker started "
                          f"(ramped in over {self.ramp_s:g} s): the vessel is not at rest at t = 0")
            if self.spectrum == "jonswap":
                m.update(tp_s=self.tp_s, gamma=self.gamma)
            else:
                m.update(omega_corners_rad_s=list(self.omega_corners_rad_s))
        return m


FULL_SCALE_WHITE_NOISE_CORNERS = froude_scale_frequency(PAPER_WHITE_NOISE_CORNERS, scale=PAPER_SCALE)
"""The white-noise trapezoid of ``001_...`` section 2.4 at full scale (1:35), rad/s."""


@dataclass(frozen=True)
class CampaignSpec:
    """The tests of a campaign, as in both papers: roll decays, a white-noise test, irregular seas.

    Full mode: decays of ``decay_periods`` twin roll periods, wave trials of ``wave_duration_s``
    recorded after ``settle_s``.  Quick mode (tests): the ``quick_*`` values.
    """

    decay_roll_deg: tuple
    irregular_hs_m: tuple
    tp_s: float
    gamma: float
    heading_deg: float = 90.0  # beam seas, going towards port
    white_noise_hs_m: float = 2.1  # 001_... section 2.4 (full scale)
    white_noise_corners_rad_s: tuple = FULL_SCALE_WHITE_NOISE_CORNERS
    wave_duration_s: float = 1800.0
    settle_s: float = 120.0
    ramp_s: float = 30.0
    decay_periods: float = 12.0
    quick_wave_duration_s: float = 60.0
    quick_settle_s: float = 20.0
    quick_ramp_s: float = 10.0
    quick_decay_periods: float = 5.0

    def trials(self, roll_period_s: float, *, quick: bool = False) -> list[Trial]:
        """The campaign's trials; decays last a whole number of 10 s covering the periods asked."""
        n_per = self.quick_decay_periods if quick else self.decay_periods
        dec = 10.0 * math.ceil(n_per * roll_period_s / 10.0)
        dur = self.quick_wave_duration_s if quick else self.wave_duration_s
        settle = self.quick_settle_s if quick else self.settle_s
        ramp = self.quick_ramp_s if quick else self.ramp_s
        out = [Trial(f"decay_roll_{a:g}deg", "decay", dec, initial_roll_deg=float(a)) for a in self.decay_roll_deg]
        out.append(Trial(f"white_noise_hs{self.white_noise_hs_m:g}", "white_noise", dur, spectrum="trapezoid",
                         hs_m=self.white_noise_hs_m, omega_corners_rad_s=tuple(self.white_noise_corners_rad_s),
                         heading_deg=self.heading_deg, wave_seed=101, settle_s=settle, ramp_s=ramp))
        for i, hs in enumerate(self.irregular_hs_m):
            out.append(Trial(f"irregular_hs{hs:g}", "irregular", dur, spectrum="jonswap", hs_m=float(hs),
                             tp_s=self.tp_s, gamma=self.gamma, heading_deg=self.heading_deg, wave_seed=201 + i,
                             settle_s=settle, ramp_s=ramp))
        return out


CAMPAIGNS = {
    # WTIV (001_...): JONSWAP gamma 1.0 as the paper's Table 3; Tp 10 s instead of its 8.2 s so that the
    # roll resonance (14.3 s) is excited in the irregular trials too; Hs from the paper's 1.8 m up to
    # 4.5 m.  Decays 3-7 deg: below the deck-edge immersion (about 8.6 deg, freeboard 3.8 m at B/2 25 m).
    "wtiv": CampaignSpec(decay_roll_deg=(3.0, 5.0, 7.0), irregular_hs_m=(1.8, 3.0, 4.5), tp_s=10.0, gamma=1.0),
    # Dual Draft (000_...): JONSWAP Tp 8.5 s, gamma 3.3 beam seas as the paper's Figs. 10-13, Hs 1.5-4.5 m;
    # decays 3 deg (top section dry) to 6 and 10 deg (the widening level, 1.68 m above the waterline at
    # half-breadth 18.2 m, enters the water near 5.3 deg).
    "dual_draft": CampaignSpec(decay_roll_deg=(3.0, 6.0, 10.0), irregular_hs_m=(1.5, 3.0, 4.5), tp_s=8.5, gamma=3.3),
}


# ----------------------------------------------------------------------------- effects
# How a case conceals its effect is the effect's own (vtwin.diagnosis.effects: Effect.conceal); nothing here
# names an effect.
def _conceal(effect: str):
    return LIBRARY[effect].conceal


@dataclass(frozen=True)
class Case:
    """A concealed-effect case: the twin (a reference vessel) and the one effect its truth adds.

    Attributes
    ----------
    id : directory name of the case, e.g. ``wtiv_gm_error``
    vessel : the twin, a built-in vessel name or a vessel file path
    effect : one of :data:`EFFECTS`
    summary : plain words on what the truth has that the twin lacks (truth file only)
    parameters : the concealed parameters, JSON-able; what the effect's recipe needs
        (``viscous_roll_damping``: ``roll_quadratic_N_m_s2_rad2`` added; ``trapped_fluid``:
        ``opening_fraction_of_well_area`` [, ``discharge_coefficient``]; ``gm_error``:
        ``kg_offset_m``; ``roll_inertia_error``: ``kxx_factor``; ``mooring_stiffness``:
        ``stiffness_factor``; ``sensor_lever_arm``: ``point``, ``offset_m`` (true minus file
        position, body frame); ``sensor_time_offset``: ``sensor`` (a point, or ``pose`` for the pose
        and twist) and ``offset_s`` (the sensor reports at t what happened at t - offset), the names of
        the diagnosis report; ``nonlinear_restoring`` and ``none``: nothing).  The effect's
        ``Effect.conceal`` says which it needs)
    campaign : the trials; default: :data:`CAMPAIGNS` of the vessel
    sensor : the instruments
    """

    id: str
    vessel: str
    effect: str
    summary: str
    parameters: dict = field(default_factory=dict)
    campaign: CampaignSpec | None = None
    sensor: SensorModel = field(default_factory=SensorModel)

    def validate(self):
        if self.effect not in LIBRARY:
            raise CampaignError(f"case {self.id}: unknown effect {self.effect!r}; use one of {', '.join(EFFECTS)}")
        missing = [k for k in _conceal(self.effect).required if k not in self.parameters]
        if missing:
            raise CampaignError(f"case {self.id}: effect {self.effect} needs parameters {missing}")
        if not self.id or not all(c.isalnum() or c in "_-" for c in self.id):
            raise CampaignError(f"case id {self.id!r} must be letters, digits, '_' or '-' (a directory name)")
        self.sensor.validate()

    @property
    def directory(self) -> str:
        """The case's directory name: ``<vessel>_<8 hex digits of crc32(id)>``, which does not name the
        effect (the diagnosis must not learn it from its input paths); the truth file maps it back."""
        name = Path(self.vessel).stem if str(self.vessel).endswith((".yaml", ".yml")) else str(self.vessel)
        return f"{name}_{zlib.crc32(self.id.encode()):08x}"

    def spec(self) -> CampaignSpec:
        if self.campaign is not None:
            return self.campaign
        name = Path(self.vessel).stem if str(self.vessel).endswith((".yaml", ".yml")) else str(self.vessel)
        if name not in CAMPAIGNS:
            raise CampaignError(f"case {self.id}: no default campaign for vessel {name!r} (known: "
                                f"{', '.join(CAMPAIGNS)}); give Case(campaign=CampaignSpec(...))")
        return CAMPAIGNS[name]

    def truth_document(self, twin_doc: dict) -> dict:
        """The truth's vessel file (a changed copy of the twin's YAML document)."""
        if not _conceal(self.effect).vessel_file:
            return json.loads(json.dumps(twin_doc))  # deep copy (YAML of a vessel file is JSON-able)
        try:
            return apply_effect(twin_doc, self.effect, self.parameters)
        except EffectError as e:
            raise CampaignError(str(e)) from None

    def truth_options(self) -> dict:
        r = _conceal(self.effect)
        return dict(r.options(self.parameters)) if r.options else {}

    def delays(self) -> dict:
        r = _conceal(self.effect)
        return dict(r.delays(self.parameters)) if r.delays else {}


def default_cases() -> dict[str, Case]:
    """The seven cases of issue 5 (id -> Case)."""
    cases = [
        Case("wtiv_viscous_roll_damping", "wtiv", "viscous_roll_damping",
             "The truth has a quadratic roll damping B2 phidot|phidot| on top of the twin's linear 4.5 % of "
             "critical (bilge-keel vortex shedding): extra damping ratio 8/(3 pi) w_n phi_a B2 / b_cr = "
             "1.4 % at 3 deg, 2.3 % at 5 deg, 3.3 % at 7 deg roll amplitude.",
             {"roll_quadratic_N_m_s2_rad2": 2.0e10}),
        Case("dual_draft_nonlinear_restoring", "dual_draft", "nonlinear_restoring",
             "The truth integrates hydrostatic and incident-wave pressure over the instantaneous wetted surface "
             "(vtwin nonlinear=True): the wide top section enters the water beyond about 5 deg heel and "
             "stiffens the restoring; the twin is linear (GM).",
             {"truth_simulation": {"nonlinear": True}}),
        Case("wtiv_trapped_fluid", "wtiv", "trapped_fluid",
             "Legs retracted: each of the four leg-spudcan wells is closed at the bottom by its spudcan except "
             "for an opening of 5 % of the well area (Cd 0.6); the water column in the well is a degree of "
             "freedom with orifice loss (vtwin wells='dynamic'); the twin treats the wells as fully open.",
             {"opening_fraction_of_well_area": 0.05, "discharge_coefficient": 0.6,
              "truth_simulation": {"wells": "dynamic"}}),
        Case("wtiv_gm_error", "wtiv", "gm_error",
             "The truth's KG is 0.5 m higher than the vessel file's (20.6 m instead of 20.1 m): GM_T 18.55 m "
             "instead of 19.05 m; radii of gyration, damping fraction and everything else as the file.",
             {"kg_offset_m": 0.5}),
        Case("wtiv_sensor_lever_arm", "wtiv", "sensor_lever_arm",
             "The IMU called P3_fwd_jacking_guide is mounted 1.0 m forward, 1.2 m to port and 0.8 m lower "
             "than the vessel file says (1.76 m away); vessel and all other sensors as the file.",
             {"point": "P3_fwd_jacking_guide", "offset_m": [1.0, 1.2, -0.8]}),
        Case("wtiv_sensor_time_offset", "wtiv", "sensor_time_offset",
             "The IMU at P5_helideck is logged 0.3 s late (its samples stamped t hold what happened at t - 0.3 s); "
             "vessel and all other channels as the file.",
             {"sensor": "P5_helideck", "offset_s": 0.3}),
        Case("wtiv_control", "wtiv", "none",
             "Control: the truth is the twin; only the sensor noise and biases differ from a twin run.", {}),
    ]
    return {c.id: c for c in cases}


# ----------------------------------------------------------------------------- truth set-up
def truth_database(twin_model: VesselModel, twin_ds, truth_model: VesselModel):
    """The hydrodynamic database of the truth, derived from the twin's (never a new BEM solve):
    :func:`vtwin.hydro.model.derived_database` (the twin's own, or moved to the truth's CoG)."""
    try:
        return derived_database(truth_model, twin_model, twin_ds)
    except VtwinError as e:
        raise CampaignError(f"truth of {truth_model.vessel.name}: {e}; change only loading.cog_m, damping, "
                            "wells, points, mooring or radii") from None


@dataclass
class TruthSetup:
    """Twin and truth of a case, ready to simulate."""

    case: Case
    twin: Vessel
    twin_model: VesselModel
    twin_ds: object
    truth: Vessel
    truth_model: VesselModel
    truth_ds: object
    truth_doc: dict
    options: dict  # SimulationOptions overrides of the truth
    delays: dict  # channel -> s
    roll_period_s: float  # the twin's linear natural roll period, s
    twin_database_key: str = ""

    def twin_td(self) -> TimeDomainTwin:
        return TimeDomainTwin(self.twin_model, self.twin_ds)

    def truth_td(self) -> TimeDomainTwin:
        return TimeDomainTwin(self.truth_model, self.truth_ds)


def _channels(vessel: Vessel, *, waves: bool) -> list[str]:
    return ["pose", "twist"] + [f"imu/{p}" for p in vessel.points] + ([f"probe/{PROBE}"] if waves else [])


_TWINS: dict = {}  # (vessel file path, text) -> (Vessel, VesselModel, database, key): the models are frozen


def _twin(name_or_path):
    """The twin's vessel, model, database and database key (loaded once per process and file content)."""
    v = load_vessel(name_or_path)
    k = (str(v.path), v.text)
    if k not in _TWINS:
        m = build_model(v)
        _TWINS[k] = (v, m, load_database(m, build=False), database_key(m))
    return _TWINS[k]


def truth_setup(case: Case) -> TruthSetup:
    """Load the twin, build the truth vessel file, model and database of a case."""
    from vtwin.dynamics.response import natural_frequency

    case.validate()
    twin, twin_model, twin_ds, twin_key = _twin(case.vessel)
    twin_doc = yaml.safe_load(twin.text)
    doc = case.truth_document(twin_doc)
    text = yaml.safe_dump(doc, sort_keys=False)
    truth = parse_vessel(doc, source=f"truth of case {case.id}", base=twin.path.parent if twin.path else None,
                         text=text)
    if doc == twin_doc:  # the truth's vessel file is the twin's: the same model and database
        truth_model, truth_ds = twin_model, twin_ds
    else:
        truth_model = build_model(truth)
        truth_ds = truth_database(twin_model, twin_ds, truth_model)
    opts = case.truth_options()
    bad = sorted(set(opts) - {f for f in SimulationOptions.__dataclass_fields__})
    if bad:
        raise CampaignError(f"case {case.id}: unknown simulation options {bad}")
    delays = case.delays()
    known = set(_channels(twin, waves=True))
    for ch, d in delays.items():
        if ch not in known:
            raise CampaignError(f"case {case.id}: delayed channel {ch!r} is not a channel of the recording "
                                f"({', '.join(sorted(known))})")
        if not (d >= 0 and math.isfinite(d)):
            raise CampaignError(f"case {case.id}: delay of {ch} must be >= 0 s, got {d}")
    wn = natural_frequency(twin_model, twin_ds, DOF_NAMES.index("roll"))
    return TruthSetup(case, twin, twin_model, twin_ds, truth, truth_model, truth_ds, doc, opts, delays,
                      2 * math.pi / wn, twin_key)


# ----------------------------------------------------------------------------- one trial
def trial_seed(seed: int, case_id: str, *stream) -> list[int]:
    return [int(seed), zlib.crc32(case_id.encode()), *[int(s) for s in stream]]


def simulate_trial(setup: TruthSetup, trial: Trial, *, truth: bool = True, sensor: SensorModel | None = None):
    """Run one trial with the truth (or, ``truth=False``, the twin, for comparisons).

    Returns (SimulationResult of the whole run, waves, SimulationOptions).  The run starts at sim
    time 0: the release of a decay, or the wavemaker start of a wave trial (recording time 0 is
    sim time ``trial.settle_s``).
    """
    sensor = sensor or setup.case.sensor
    dt, every = sensor.time_step()
    model, ds = (setup.truth_model, setup.truth_ds) if truth else (setup.twin_model, setup.twin_ds)
    waves = trial.waves(setup.twin_model, setup.twin_ds)
    x0 = np.zeros(6)
    if trial.kind == "decay":
        x0[DOF_NAMES.index("roll")] = math.radians(trial.initial_roll_deg)
    opts = SimulationOptions(duration_s=trial.settle_s + trial.duration_s, dt_s=dt, output_every=every,
                             ramp_s=trial.ramp_s if waves is not None else 0.0, initial_displacement=tuple(x0))
    if truth:
        opts = replace(opts, **setup.options)
    td = TimeDomainTwin(model, ds)
    res = td.simulate(waves, opts)
    return res, waves, opts


def _clean_channels(setup: TruthSetup, t, x, v, a, waves, ramp_s) -> dict:
    """Noise-free channels on the run's time base (sim time ``t``) from the truth's CoG motion."""
    m = setup.truth_model
    k0 = point_kinematics(m, setup.twin.loading.cog, x, v, a)  # the body point the twin calls the CoG
    ch = {"pose": np.hstack([k0["disp_earth"], x[:, 3:6]]), "twist": np.hstack([k0["vel_earth"], k0["body_rates"]])}
    for p in setup.twin.points:
        k = point_kinematics(m, m.vessel.points[p], x, v, a)  # the sensor's true position
        ch[f"imu/{p}"] = np.hstack([k["specific_force"], k["body_rates"]])
    if waves is not None:
        ch[f"probe/{PROBE}"] = (waves.elevation(t, 0.0, 0.0) * wave_ramp(t - waves.t0, ramp_s))[:, None]
    return ch


def _recorded_channels(setup: TruthSetup, trial: Trial, res, waves, ramp_s, sample_dt) -> tuple[np.ndarray, dict]:
    """(recording times, clean channels at them) with the case's delays applied."""
    t, x, v, a = res.t, res.x, res.v, res.a
    delays = setup.delays
    n_pre = int(math.ceil(max(delays.values(), default=0.0) / sample_dt)) + 1 if delays else 0
    if n_pre and trial.kind == "decay":  # held at the initial heel before the release: at rest
        t = np.concatenate([-sample_dt * np.arange(n_pre, 0, -1), t])
        x = np.vstack([np.repeat(x[:1], n_pre, axis=0), x])
        v = np.vstack([np.zeros((n_pre, 6)), v])
        a = np.vstack([np.zeros((n_pre, 6)), a])
    ch = _clean_channels(setup, t, x, v, a, waves, ramp_s)
    n_rec = int(round(trial.duration_s / sample_dt)) + 1
    t_rec = trial.settle_s + sample_dt * np.arange(n_rec)
    i0 = int(np.argmin(np.abs(t - t_rec[0])))
    if abs(t[i0] - t_rec[0]) > 1e-6 * sample_dt or i0 + n_rec > t.size:
        raise CampaignError(f"trial {trial.name}: the run's samples do not cover the recording (internal error)")
    out = {}
    for name, arr in ch.items():
        d = delays.get(name, 0.0)
        if d == 0.0:
            out[name] = arr[i0:i0 + n_rec]
        else:  # the channel shows at t what happened at t - d (before the run: its first state)
            out[name] = np.column_stack([np.interp(t_rec - d, t, arr[:, j]) for j in range(arr.shape[1])])
    return t_rec - trial.settle_s, out


@dataclass
class MeasuredTrial:
    """What the instruments of a trial logged (:func:`measure_trial`), ready to be written."""

    t_s: np.ndarray  # recording clock, s (0: release or settle_s after the wavemaker started)
    pose6: np.ndarray
    twist6: np.ndarray
    imu: dict  # point -> (specific force (n, 3), rates (n, 3))
    probes: dict  # name -> elevation (n,)
    probe_xy: dict  # name -> (x, y) m
    points: list
    info: dict  # the truth run's facts (for the truth file)


def measure_trial(setup: TruthSetup, trial: Trial, sensor: SensorModel, biases: dict,
                  rng: np.random.Generator) -> MeasuredTrial:
    """Simulate a trial with the truth and turn it into what the instruments logged (delays, sample rate,
    noise and biases of ``sensor``)."""
    dt, every = sensor.time_step()
    res, waves, opts = simulate_trial(setup, trial, truth=True, sensor=sensor)
    t_rec, ch = _recorded_channels(setup, trial, res, waves, opts.ramp_s, dt * every)
    points = list(setup.twin.points)
    clean = {"pose6": ch["pose"], "twist6": ch["twist"],
             "imu": {p: (ch[f"imu/{p}"][:, :3], ch[f"imu/{p}"][:, 3:]) for p in points},
             "probes": {PROBE: ch[f"probe/{PROBE}"][:, 0]} if waves is not None else {}}
    meas = sensor.apply(clean, biases, rng)
    info = res.info
    keep = {k: info[k] for k in ("nonlinear", "wells", "dynamic_wells", "notes", "well_substeps_max",
                                 "nonlinear_fallbacks", "wave_components") if k in info}
    roll = res.x[res.t >= trial.settle_s - 1e-9, DOF_NAMES.index("roll")]
    keep["truth_roll_max_deg"] = float(np.degrees(np.max(np.abs(roll))))
    return MeasuredTrial(t_rec, meas["pose6"], meas["twist6"], meas["imu"], meas["probes"],
                         {PROBE: (0.0, 0.0)} if waves is not None else {}, points, keep)


# ----------------------------------------------------------------------------- truth facts
def truth_facts(setup: TruthSetup, trials: list[Trial]) -> dict:
    """Numbers that follow from the concealed parameters (for the tests of the diagnosis tool)."""
    from vtwin.dynamics.response import natural_frequency

    tw, tr = setup.twin_model, setup.truth_model
    i = DOF_NAMES.index("roll")
    d = {"twin": {"kg_m": float(tw.vessel.loading.cog[2]), "gm_t_m": float(tw.hydrostatics.gm_t_m),
                  "roll_natural_period_s": setup.roll_period_s},
         "truth_linear": {"kg_m": float(tr.vessel.loading.cog[2]), "gm_t_m": float(tr.hydrostatics.gm_t_m),
                          "roll_natural_period_s": 2 * math.pi / natural_frequency(tr, setup.truth_ds, i)}}
    facts = _conceal(setup.case.effect).facts
    if facts is not None:
        d.update(facts(tw, tr, setup.truth_ds, setup.case.parameters,
                       [t.initial_roll_deg for t in trials if t.kind == "decay"]))
    return d
