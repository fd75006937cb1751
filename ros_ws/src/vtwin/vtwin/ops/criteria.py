"""Seakeeping criteria: the criteria file (``schema: criteria/1``), the formulas, evaluation.

A criteria file lists *operation modes* (transit, DP jack-down, helideck, ...), each a set
of *criteria*: a statistic of one channel at one location compared with a cited limit.
:func:`load_criteria` validates the file and converts every number to SI; any defect
raises :class:`CriteriaError` naming the key path.  :meth:`CriteriaSet.for_vessel`
expands location patterns (``"*crane_rest*"``) against a vessel's points;
:func:`evaluate` turns statistics into utilisation and a level per criterion.  The
shipped file is ``vtwin/data/criteria/default.yaml``; its numbers and their sources
are discussed in ``docs/criteria.md``.

Locations and channels (all SI, ``docs/conventions.md``)
--------------------------------------------------------
* ``"vessel"``: ``surge``, ``sway``, ``heave`` (m), ``roll``, ``pitch``, ``yaw`` (rad),
  ``inclination`` (rad, arccos(cos roll cos pitch)).
* ``"vessel"`` also: ``impact_h``, ``impact_v`` (N): the leg-seabed impact force of DP jack-down
  per unit of the roll / pitch angular velocity (:mod:`vtwin.dynamics.leg_impact`, paper Eq. 17 / 18), so
  their ``max_abs`` is the design impact load (vessels with a ``legs:`` block).
* a point name of the vessel file: ``acc_x``, ``acc_y``, ``acc_z`` (m/s^2, ship-fixed:
  accelerometer reading minus static gravity, body axes), ``disp_z`` (m, earth-vertical
  displacement from rest), ``vel_z`` (m/s, its rate).
* a watch point (``clearance_points`` and ``leg_<name>``, :attr:`vtwin.hydro.vessel.Vessel.watch_points`):
  ``rel_z`` (m, relative wave elevation, :mod:`vtwin.dynamics.relative_motion`) and ``air_gap`` (m, the
  point's height above the local water surface; its mean is the static clearance).

Statistics: ``rms`` (standard deviation about the mean), ``significant`` (2 rms),
``max_abs`` (largest |x|), and the derived ``msi_ohanlon`` / ``msi_iso`` (percent, from
``acc_z``), ``mii_rate`` (events per minute, from ``acc_y`` or ``acc_x``) and
``p_immersion_per_hour`` (percent, from ``air_gap``: the probability that the water reaches
the point at least once in an hour, Rice's up-crossing rate of a Gaussian process with the
channel's mean, rms and Tz, :func:`vtwin.dynamics.relative_motion.immersion_probability`) and
``p_immersion_per_cycle`` (percent, the Rayleigh probability that one oscillation reaches the point,
``exp(-mean^2 / 2 rms^2)``: NORDFORSK's deck-wetness measure).

Formulas (sources in each docstring): :func:`msi_ohanlon_mccauley` (McCauley et al.
1976 fit with exposure time), :func:`msi_ohanlon_2h` (O'Hanlon & McCauley 1974, the
2-hour form of Lloyd 1989 / PNA), :func:`iso2631_wf` (ISO 2631-1:1997 W_f weighting),
:func:`msdv`, :func:`msi_iso2631` (ISO 2631-1 Annex D), :func:`mii_rate_per_min`
(Graham 1990).
"""

from __future__ import annotations

import fnmatch
import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import signal, special

from vtwin.base.errors import VtwinError

__all__ = [
    "STANDARD_GRAVITY",
    "LEVELS",
    "CriteriaError",
    "ChannelStatistics",
    "Criterion",
    "OperationMode",
    "CriteriaSet",
    "CriterionResult",
    "StatsLookup",
    "load_criteria",
    "parse_criteria",
    "evaluate_criterion",
    "evaluate",
    "msi_ohanlon_mccauley",
    "msi_ohanlon_2h",
    "iso2631_wf",
    "iso2631_wf_sos",
    "iso2631_wf_weighted_rms",
    "msdv",
    "msi_iso2631",
    "mii_rate_per_min",
]

SCHEMA = "criteria/1"

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity g_n, m/s^2 (3rd CGPM 1901; ISO 80000-3).  Criteria
quoted "in g" are fractions of g_n; using a local 9.81 instead changes them by 0.03 %."""

LEVELS = ("OK", "WARN", "ERROR", "NO_DATA")

VESSEL_CHANNELS = {"surge": "length", "sway": "length", "heave": "length", "roll": "angle",
                   "pitch": "angle", "yaw": "angle", "inclination": "angle",
                   "impact_h": "force", "impact_v": "force"}
POINT_CHANNELS = {"acc_x": "acceleration", "acc_y": "acceleration", "acc_z": "acceleration",
                  "disp_z": "length", "vel_z": "velocity", "rel_z": "length", "air_gap": "length"}
WATCH_CHANNELS = ("rel_z", "air_gap")  # channels of the watch points (Vessel.watch_points), not the IMU points
STATISTICS = ("rms", "significant", "max_abs", "msi_ohanlon", "msi_iso", "mii_rate", "p_immersion_per_hour",
              "p_immersion_per_cycle")

# display unit -> (quantity, factor to SI)
UNITS = {
    "g": ("acceleration", STANDARD_GRAVITY),
    "m/s2": ("acceleration", 1.0),
    "deg": ("angle", math.pi / 180.0),
    "rad": ("angle", 1.0),
    "m": ("length", 1.0),
    "m/s": ("velocity", 1.0),
    "percent": ("percent", 1.0),
    "per_min": ("rate", 1.0),
    "N": ("force", 1.0),
    "kN": ("force", 1e3),
    "MN": ("force", 1e6),
}
SI_UNITS = {"acceleration": "m/s^2", "angle": "rad", "length": "m", "velocity": "m/s",
            "percent": "percent", "rate": "1/min", "force": "N"}

# YAML parameter name -> (key in Criterion.parameters, {unit: factor to SI}, lower bound (open))
_PARAMETERS = {
    "exposure": ("exposure_s", {"s": 1.0, "min": 60.0, "h": 3600.0}, 0.0),
    "tipping_ratio": ("tipping_ratio", {"1": 1.0}, 0.0),
    "k_m": ("k_m", {"percent/(m/s^1.5)": 1.0}, 0.0),
    "sides": ("sides", {"1": 1.0}, 0.0),
}
_FLAG_PARAMETERS = {"include_vertical": "include_vertical"}
# statistic -> (required, optional) YAML parameter names
_STAT_PARAMETERS = {
    "rms": ((), ()), "significant": ((), ()), "max_abs": ((), ()),
    "msi_ohanlon": (("exposure",), ()),
    "msi_iso": (("exposure",), ("k_m",)),
    "mii_rate": (("tipping_ratio",), ("sides", "include_vertical")),
    "p_immersion_per_hour": ((), ()),
    "p_immersion_per_cycle": ((), ()),
}

_ID = re.compile(r"^[a-z][a-z0-9_]*$")
_LOCATION = re.compile(r"^[A-Za-z0-9_*?\[\]!]+$")
_GLOB_CHARS = set("*?[")


class CriteriaError(VtwinError):
    """A criteria file is malformed.  ``path`` is the offending key path."""

    def __init__(self, source, path, message):
        self.source = str(source)
        self.path = path
        super().__init__(f"{self.source}: {path}: {message}")


# ----------------------------------------------------------------------------- types
@dataclass(frozen=True)
class ChannelStatistics:
    """Statistics of one channel over a window (time domain) or a sea state (spectral).

    Attributes
    ----------
    rms : float
        Standard deviation about the mean, SI unit of the channel.
    mean : float
        Mean, SI.
    max_abs : float
        Largest |x| in the window (spectral: most probable maximum of |x - mean| in the
        stated exposure), SI.
    tz_s : float
        Mean zero-up-crossing period ``2 pi sqrt(m0/m2)`` of the channel, s (nan if unknown).
    n : int
        Number of samples (spectral: 0).
    duration_s : float
        Window length covered (spectral: the stated exposure), s.
    weighted_rms : float or None
        ISO 2631-1 W_f frequency-weighted rms (``acc_z`` only), m/s^2.
    significant : float
        Significant single amplitude, ``2 rms`` (set from ``rms`` when left nan).
    """

    rms: float
    mean: float
    max_abs: float
    tz_s: float
    n: int
    duration_s: float
    weighted_rms: float | None = None
    significant: float = math.nan

    def __post_init__(self):
        if math.isnan(self.significant):
            object.__setattr__(self, "significant", 2.0 * float(self.rms))


StatsLookup = Callable[[str, str], "ChannelStatistics | None"]
"""``(location, channel) -> ChannelStatistics`` or ``None`` when there is no data."""


@dataclass(frozen=True)
class Criterion:
    """One limit: ``statistic(channel at location) < limit``.

    Attributes
    ----------
    id : str
        Unique within its mode, e.g. ``"vertical_acc_rms"``.
    mode : str
        Operation mode id.
    location : str
        ``"vessel"``, a point name, or a glob pattern on point names (``"*"``,
        ``"*crane_rest*"``); patterns never match ``"vessel"``.
    channel : str
        Channel name (module docstring); for msi/mii the channel they derive from.
    statistic : str
        One of ``rms``, ``significant``, ``max_abs``, ``msi_ohanlon``, ``msi_iso``, ``mii_rate``.
    limit : float
        Limit in SI (m/s^2, rad, m, m/s), MSI in percent, MII in events per minute.
    unit : str
        Display unit of the YAML value (``g``, ``m/s2``, ``deg``, ``rad``, ``m``, ``m/s``,
        ``percent``, ``per_min``).
    warn_fraction : float
        WARN when utilisation >= warn_fraction, ERROR when utilisation >= 1.
    parameters : Mapping
        SI parameters: ``exposure_s`` (s), ``k_m`` (percent per m/s^1.5),
        ``tipping_ratio`` (l/h), ``sides`` (1 or 2), ``include_vertical`` (bool).
    source : str
        Citation of the limit.
    note : str
        Free text (reasoning, reconstruction, what could not be verified).
    """

    id: str
    mode: str
    location: str
    channel: str
    statistic: str
    limit: float
    unit: str
    warn_fraction: float = 0.8
    parameters: Mapping = field(default_factory=dict)
    source: str = ""
    note: str = ""

    @property
    def quantity(self) -> str:
        """``acceleration``, ``angle``, ``length``, ``velocity``, ``msi`` or ``rate``."""
        return UNITS[self.unit][0]

    @property
    def si_unit(self) -> str:
        """SI unit of :attr:`limit` and of evaluated values (``m/s^2``, ``rad``, ``percent``, ...)."""
        return SI_UNITS[self.quantity]

    @property
    def limit_display(self) -> float:
        """The limit in :attr:`unit` (as written in the file)."""
        return self.limit / UNITS[self.unit][1]

    @property
    def is_pattern(self) -> bool:
        """True when :attr:`location` is a glob pattern still to be expanded."""
        return self.location != "vessel" and bool(_GLOB_CHARS & set(self.location))

    def channels(self) -> tuple[tuple[str, str], ...]:
        """The ``(location, channel)`` pairs whose statistics the evaluation needs."""
        need = [(self.location, self.channel)]
        if self.statistic == "mii_rate" and self.parameters.get("include_vertical", False):
            need.append((self.location, "acc_z"))
        return tuple(need)


@dataclass(frozen=True)
class OperationMode:
    """An operation mode: an id, a description and its criteria."""

    id: str
    description: str
    criteria: tuple[Criterion, ...]
    source: str = ""


@dataclass(frozen=True)
class CriteriaSet:
    """All operation modes of one criteria file.

    Attributes
    ----------
    modes : dict
        Mode id -> :class:`OperationMode`, in file order.
    path : str
        Where the set was read from.
    """

    modes: dict[str, OperationMode]
    path: str

    def criteria(self) -> list[Criterion]:
        """Every criterion of every mode, in file order."""
        return [c for m in self.modes.values() for c in m.criteria]

    def for_vessel(self, point_names, watch_names=None) -> tuple["CriteriaSet", list[str]]:
        """Expand location patterns against a vessel's point names.

        Parameters
        ----------
        point_names : iterable of str, or an object with a ``points`` mapping
            The vessel's point names (e.g. ``vessel.points`` or the vessel itself; a vessel also gives
            its ``watch_points``).
        watch_names : iterable of str, optional
            The watch points (``clearance_points`` and legs) the ``rel_z`` / ``air_gap`` channels
            (``WATCH_CHANNELS``) are matched against; every other point channel matches
            ``point_names``.

        Returns
        -------
        (CriteriaSet, list of str)
            A set in which every pattern is replaced by one criterion per matching point
            (same id, ``location`` = the point name, vessel point order), and notes on
            what was dropped: patterns matching no point, point names the vessel lacks,
            modes left without criteria.  ``"vessel"`` criteria are kept as they are.
        """
        if watch_names is None and hasattr(point_names, "watch_points"):
            watch_names = point_names.watch_points
        if hasattr(point_names, "points"):
            point_names = point_names.points
        imu_names = [str(n) for n in point_names]
        watch = [str(n) for n in (watch_names or ())]
        notes: list[str] = []
        modes: dict[str, OperationMode] = {}
        for mid, mode in self.modes.items():
            out = []
            for c in mode.criteria:
                names = watch if c.channel in WATCH_CHANNELS else imu_names
                if c.location == "vessel":
                    out.append(c)
                elif c.is_pattern:
                    hits = [n for n in names if fnmatch.fnmatchcase(n, c.location)]
                    if not hits:
                        notes.append(f"{mid}/{c.id}: location pattern {c.location!r} matches no point "
                                     f"of the vessel ({', '.join(names) or 'none'}); criterion dropped")
                    out.extend(replace(c, location=n) for n in hits)
                elif c.location in names:
                    out.append(c)
                else:
                    kind = "watch point" if c.channel in WATCH_CHANNELS else "point"
                    notes.append(f"{mid}/{c.id}: the vessel has no {kind} {c.location!r}; criterion dropped")
            if mode.criteria and not out:
                notes.append(f"{mid}: no criterion applies to this vessel")
            modes[mid] = replace(mode, criteria=tuple(out))
        return CriteriaSet(modes=modes, path=self.path), notes


@dataclass(frozen=True)
class CriterionResult:
    """A criterion evaluated at one location.

    Attributes
    ----------
    criterion : Criterion
    location : str
    value : float or None
        The statistic in SI (MSI percent, MII per minute); None without data.
    limit : float
        SI, as :attr:`Criterion.limit`.
    utilisation : float or None
        ``value / limit``.
    level : str
        ``"OK"``, ``"WARN"``, ``"ERROR"`` or ``"NO_DATA"``.
    detail : str
        Human-readable one-line explanation.
    """

    criterion: Criterion
    location: str
    value: float | None
    limit: float
    utilisation: float | None
    level: str
    detail: str


# ----------------------------------------------------------------------------- formulas
def _phi(z):
    return special.ndtr(z)


def msi_ohanlon_mccauley(acc_rms_m_s2, tz_s, exposure_s, *, g: float = STANDARD_GRAVITY):
    """Motion sickness incidence with exposure time (McCauley et al. 1976 fit).

    ``MSI = 100 Phi(z_a) Phi(z_t)`` with

    * ``z_a = 2.128 log10(a) - 9.277 log10(f) - 5.809 log10(f)^2 - 1.851``
    * ``z_t = 1.134 z_a + 1.989 log10(t) - 2.904``

    where ``a`` is the **mean absolute** vertical acceleration in units of g, ``f`` the
    frequency in Hz and ``t`` the exposure in minutes; ``Phi`` is the standard normal
    distribution function.  ``Phi(z_a)`` is the incidence after long exposure, ``Phi(z_t)``
    its growth with time.  The fit is to vomiting incidence of young unadapted men under
    vertical *sinusoidal* motion, 0.083-0.7 Hz, 0.03-0.55 g, up to 2 h.

    For a random (Gaussian) acceleration the mean absolute value is
    ``sqrt(2/pi) rms = 0.798 rms``, and ``f = 1 / tz_s`` (mean zero-up-crossing frequency
    of the acceleration) stands in for the sinusoid's frequency, as in the usual
    seakeeping use of the model (Lloyd 1989; PNA vol. III).

    Sources: McCauley, Royal, Wylie, O'Hanlon & Mackie (1976), "Motion sickness
    incidence: exploratory studies of habituation, pitch and roll, and the refinement of a
    mathematical model", Human Factors Research Inc. TR 1733-2 (AD-A024709), as quoted
    in the seakeeping literature; constants cross-checked against :func:`msi_ohanlon_2h`
    (the 2-hour O'Hanlon & McCauley 1974 fit): both have their most provocative frequency
    at 0.159 Hz (1.00 rad/s) and at 2 h agree within 2.3 percentage points at 0.7-1.4 rad/s
    (4.2 at 0.5-2 rad/s; ``tests/test_criteria.py``).  The constants are not confirmed against the report
    itself here (``docs/criteria.md``).

    Parameters
    ----------
    acc_rms_m_s2 : float or array_like
        RMS vertical acceleration (about the mean), m/s^2.
    tz_s : float or array_like
        Mean zero-up-crossing period of the vertical acceleration, s.
    exposure_s : float or array_like
        Exposure time, s.
    g : float
        Gravity used to express ``a`` in g, m/s^2.

    Returns
    -------
    float or numpy.ndarray
        MSI in percent (0..100); nan where ``tz_s`` is not finite and positive or an
        input is nan.
    """
    a = np.asarray(acc_rms_m_s2, dtype=float) * math.sqrt(2.0 / math.pi) / g
    tz = np.asarray(tz_s, dtype=float)
    t_min = np.asarray(exposure_s, dtype=float) / 60.0
    with np.errstate(divide="ignore", invalid="ignore"):
        lf = np.log10(1.0 / tz)
        z_a = 2.128 * np.log10(a) - 9.277 * lf - 5.809 * lf**2 - 1.851
        z_t = 1.134 * z_a + 1.989 * np.log10(t_min) - 2.904
        msi = 100.0 * _phi(z_a) * _phi(z_t)
    bad = ~(np.isfinite(tz) & (tz > 0)) | np.isnan(a) | np.isnan(t_min)
    msi = np.where(bad, np.nan, np.where((a <= 0) | (t_min <= 0), 0.0, msi))
    return float(msi) if msi.ndim == 0 else msi


def msi_ohanlon_2h(mean_abs_m_s2, omega_rad_s, *, g: float = STANDARD_GRAVITY):
    """Motion sickness incidence after 2 hours (O'Hanlon & McCauley 1974, Lloyd's form).

    ``MSI = 100 Phi((log10(a/g) - mu) / 0.4)``, ``mu = -0.819 + 2.32 (log10 omega)^2``,
    with ``a`` the mean absolute vertical acceleration and ``omega`` in rad/s.

    Sources: O'Hanlon & McCauley (1974), Aerospace Medicine 45(4):366-369, as given by
    Lloyd (1989) "Seakeeping: ship behaviour in rough weather" p. 335 and PNA vol. III
    (Lewis ed. 1989); the same constants are in the MSS toolbox (Fossen & Perez)
    ``HMmsi.m``, whose ``erf`` note explains that Lloyd's erf is the normal integral.

    Parameters
    ----------
    mean_abs_m_s2 : float or array_like
        Mean absolute vertical acceleration, m/s^2 (0.798 rms for a Gaussian process).
    omega_rad_s : float or array_like
        (Encounter) frequency, rad/s.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float or numpy.ndarray
        MSI in percent after 2 h.
    """
    a = np.asarray(mean_abs_m_s2, dtype=float) / g
    w = np.asarray(omega_rad_s, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = -0.819 + 2.32 * np.log10(w) ** 2
        msi = 100.0 * _phi((np.log10(a) - mu) / 0.4)
    msi = np.where(a <= 0, 0.0, msi)
    return float(msi) if msi.ndim == 0 else msi


# ISO 2631-1:1997 Table A.2 (W_f) / Annex A; f3 = infinity (no a-v transition zero)
_WF = dict(f1=0.08, f2=0.63, f3=math.inf, f4=0.25, q4=0.86, f5=0.0625, q5=0.80, f6=0.1, q6=0.80, k=1.0)
_Q_BAND = 1.0 / math.sqrt(2.0)  # Q1 = Q2 = 1/sqrt(2): second-order Butterworth band limits


def _iso2631_weighting(f_hz, *, f1, f2, f3, f4, q4, f5=math.inf, q5=1.0, f6=math.inf, q6=1.0, k=1.0):
    """ISO 2631-1:1997 Annex A weighting ``H = K H_h H_l H_t H_s`` at ``s = i 2 pi f``.

    High pass ``H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)``, low pass
    ``H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)`` (Q1 = Q2 = 1/sqrt 2), acceleration-velocity
    transition ``H_t = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)``, upward step
    ``H_s = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)`` (gain (f5/f6)^2 at low
    frequency, 1 at high; with this form W_k is 0.482 at 1 Hz as in ISO 2631-1 Table 3).
    ``f = inf`` removes the corresponding term.
    """
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w1, w2, w4 = 2 * np.pi * f1, 2 * np.pi * f2, 2 * np.pi * f4
    with np.errstate(divide="ignore", invalid="ignore"):
        h = s**2 / (s**2 + w1 * s / _Q_BAND + w1**2)
        if math.isfinite(f2):
            h = h * w2**2 / (s**2 + w2 * s / _Q_BAND + w2**2)
        num_t = 1.0 + s / (2 * np.pi * f3) if math.isfinite(f3) else 1.0
        h = h * num_t / (1.0 + s / (q4 * w4) + s**2 / w4**2)
        if math.isfinite(f5) and math.isfinite(f6):
            w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
            h = h * (s**2 + w5 * s / q5 + w5**2) / (s**2 + w6 * s / q6 + w6**2)
    return k * h


def iso2631_wf(f_hz):
    """ISO 2631-1:1997 frequency weighting W_f (motion sickness, vertical acceleration).

    Parameters of ISO 2631-1 Table A.2 (Annex A): band limits f1 = 0.08 Hz, f2 = 0.63 Hz
    (Q = 1/sqrt 2); a-v transition f3 = infinity, f4 = 0.25 Hz, Q4 = 0.86; upward step
    f5 = 0.0625 Hz, Q5 = 0.80, f6 = 0.1 Hz, Q6 = 0.80; gain K = 1.  Transfer functions in
    :func:`_iso2631_weighting`.  The same parameters (f3 infinite) are used by the ISO
    2631-1 implementation of Duan (TU Munich, ``FrequencyWeighting2631.m``) and by BS
    6841:1987 W_f code (``bs6841bandlimit.m``, f3 = 1e6); |W_f| is about 1.0 at 0.16 Hz.

    Parameters
    ----------
    f_hz : float or array_like
        Frequency, Hz.

    Returns
    -------
    complex or numpy.ndarray of complex
        The weighting ``W_f(i 2 pi f)`` (take ``abs`` for the gain); 0 at f = 0.
    """
    h = _iso2631_weighting(f_hz, **_WF)
    h = np.where(np.asarray(f_hz) == 0, 0.0 + 0.0j, h)
    return complex(h) if np.ndim(h) == 0 else h


def _wf_zpk():
    p = _WF
    w = {k: 2 * np.pi * p[k] for k in ("f1", "f2", "f4", "f5", "f6")}

    def roots(a1, a0):  # roots of s^2 + a1 s + a0
        return list(np.roots([1.0, a1, a0]))

    zeros = [0.0, 0.0] + roots(w["f5"] / p["q5"], w["f5"] ** 2)
    poles = (roots(w["f1"] / _Q_BAND, w["f1"] ** 2) + roots(w["f2"] / _Q_BAND, w["f2"] ** 2)
             + roots(w["f4"] / p["q4"], w["f4"] ** 2) + roots(w["f6"] / p["q6"], w["f6"] ** 2))
    gain = p["k"] * w["f2"] ** 2 * w["f4"] ** 2
    return np.array(zeros), np.array(poles), gain


def iso2631_wf_sos(fs_hz: float) -> np.ndarray:
    """Digital W_f filter (bilinear transform) as second-order sections.

    Use with ``scipy.signal.sosfilt(sos, acc_z)`` on a record sampled at ``fs_hz``.  The
    bilinear transform maps a digital frequency f to the analog ``(fs/pi) tan(pi f/fs)``;
    at 20 Hz sampling that is a 0.2 % frequency shift at 0.5 Hz, a gain error below 0.7 %
    where W_f matters (<= 0.5 Hz), and smaller at higher sampling rates.

    Parameters
    ----------
    fs_hz : float
        Sampling frequency, Hz (> 2 Hz).

    Returns
    -------
    numpy.ndarray
        ``(n_sections, 6)`` second-order sections.
    """
    if not fs_hz > 2.0:
        raise ValueError(f"fs_hz must be > 2 Hz for the W_f filter, got {fs_hz}")
    z, p, k = _wf_zpk()
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs_hz)
    return signal.zpk2sos(zd, pd, kd)


def iso2631_wf_weighted_rms(omega_rad_s, spectrum) -> float:
    """W_f-weighted rms of a vertical acceleration given by its spectrum.

    ``a_w = sqrt(int |W_f(omega / 2 pi)|^2 S(omega) d omega)`` (trapezoidal rule).

    Parameters
    ----------
    omega_rad_s : array_like
        Increasing frequencies, rad/s.
    spectrum : array_like
        One-sided acceleration spectrum per rad/s, (m/s^2)^2 s/rad.

    Returns
    -------
    float
        Weighted rms, m/s^2.
    """
    w = np.asarray(omega_rad_s, dtype=float)
    s = np.asarray(spectrum, dtype=float)
    gain2 = np.abs(iso2631_wf(w / (2 * np.pi))) ** 2
    return float(np.sqrt(np.trapezoid(gain2 * s, w)))


def msdv(weighted_rms_m_s2, exposure_s):
    """Motion sickness dose value ``MSDV = a_w,rms sqrt(T)`` (ISO 2631-1:1997 Annex D).

    Exact for a stationary record, where ``(int a_w^2 dt)^(1/2) = a_w,rms sqrt(T)``.

    Parameters
    ----------
    weighted_rms_m_s2 : float or array_like
        W_f-weighted rms vertical acceleration, m/s^2.
    exposure_s : float or array_like
        Exposure time T, s.

    Returns
    -------
    float or numpy.ndarray
        MSDV, m/s^1.5.
    """
    out = np.asarray(weighted_rms_m_s2, dtype=float) * np.sqrt(np.asarray(exposure_s, dtype=float))
    return float(out) if out.ndim == 0 else out


def msi_iso2631(weighted_rms_m_s2, exposure_s, k_m: float = 1.0 / 3.0):
    """Motion sickness incidence from the MSDV: ``MSI = K_m MSDV`` (ISO 2631-1:1997 Annex D).

    ``K_m = 1/3`` for a mixed population of unadapted male and female adults
    (ISO 2631-1 Annex D.2; BS 6841:1987 uses the same constant for its vomiting
    incidence).  Valid for MSI well below 100 % (capped at 100 here).

    Parameters
    ----------
    weighted_rms_m_s2 : float or array_like
        W_f-weighted rms vertical acceleration, m/s^2.
    exposure_s : float or array_like
        Exposure time, s.
    k_m : float
        Constant, percent per m/s^1.5.

    Returns
    -------
    float or numpy.ndarray
        MSI in percent.
    """
    out = np.minimum(k_m * np.asarray(msdv(weighted_rms_m_s2, exposure_s)), 100.0)
    return float(out) if out.ndim == 0 else out


def mii_rate_per_min(lat_acc_rms, tz_s, tipping_ratio, vert_acc_rms=0.0, *, sides: int = 1,
                     g: float = STANDARD_GRAVITY):
    """Motion-induced interruptions (tipping) per minute, Graham (1990).

    A standing person tips when the lateral force estimator (LFE, the ship-fixed
    horizontal acceleration including the gravity component of roll/pitch) exceeds
    ``l/h`` times the effective vertical acceleration, ``l/h`` being half the stance width
    over the height of the centre of gravity (the tipping ratio).  For a Gaussian
    narrow-band LFE the rate of up-crossings of the level ``(l/h) g`` (Rice) gives

    ``MII = (60 / T_z) exp(-((l/h) g)^2 / (2 sigma^2))`` per minute,

    the form of Graham (1990), "Motion-induced interruptions as ship operability
    criteria", Naval Engineers Journal 102(2), with ``sigma`` the LFE rms and
    ``T_z = 2 pi sqrt(m0/m2)`` its zero-up-crossing period.  This counts tips to one side
    (``sides=1``); ``sides=2`` counts both directions of a symmetric process.

    With ``vert_acc_rms > 0`` the tipping condition ``LFE > (l/h)(g + a_z)`` is used with
    ``a_z`` independent of the LFE: the exceedance variable ``LFE - (l/h) a_z`` has variance
    ``sigma^2 + (l/h)^2 sigma_z^2`` (a project approximation: the correlation between
    lateral and vertical acceleration is neglected, and so is Graham's small
    ``h/3 roll acceleration`` term).

    Parameters
    ----------
    lat_acc_rms : float or array_like
        RMS ship-fixed lateral (or longitudinal) acceleration at the point, m/s^2.
    tz_s : float or array_like
        Its mean zero-up-crossing period, s.
    tipping_ratio : float
        l/h (e.g. 0.25 lateral for a standing person, Graham 1990 / Baitis et al.).
    vert_acc_rms : float or array_like
        RMS vertical acceleration at the point, m/s^2 (0: Graham's form).
    sides : int
        1 (tips one way, the published form) or 2 (both ways).
    g : float
        Gravity, m/s^2.

    Returns
    -------
    float or numpy.ndarray
        Expected interruptions per minute; nan where ``tz_s`` is not finite and positive.
    """
    if sides not in (1, 2):
        raise ValueError(f"sides must be 1 or 2, got {sides}")
    sig2 = np.asarray(lat_acc_rms, dtype=float) ** 2 + (tipping_ratio * np.asarray(vert_acc_rms, dtype=float)) ** 2
    tz = np.asarray(tz_s, dtype=float)
    level = tipping_ratio * g
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rate = sides * 60.0 / tz * np.exp(-(level**2) / (2.0 * sig2))
    rate = np.where(sig2 <= 0, 0.0, rate)
    rate = np.where(np.isfinite(tz) & (tz > 0), rate, np.nan)
    return float(rate) if rate.ndim == 0 else rate


# ----------------------------------------------------------------------------- loading
def _check_duplicate_keys(node, path, source):
    if isinstance(node, yaml.MappingNode):
        seen = set()
        for k, v in node.value:
            key = k.value
            sub = f"{path}.{key}" if path else str(key)
            if key in seen:
                raise CriteriaError(source, sub, f"duplicate key (line {k.start_mark.line + 1}); "
                                                 "every mode id and key must appear once")
            seen.add(key)
            _check_duplicate_keys(v, sub, source)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _check_duplicate_keys(v, f"{path}[{i}]", source)


class _Reader:
    def __init__(self, source):
        self.source = source

    def fail(self, path, msg):
        raise CriteriaError(self.source, path, msg)

    def mapping(self, d, path):
        if not isinstance(d, dict):
            self.fail(path, f"expected a mapping, got {type(d).__name__}")
        return d

    def keys(self, d, path, allowed, required=()):
        for k in d:
            if k not in allowed:
                self.fail(f"{path}.{k}" if path else str(k),
                          f"unknown key; allowed here: {', '.join(sorted(allowed))}")
        for k in required:
            if k not in d:
                self.fail(f"{path}.{k}" if path else k, "is required")

    def text(self, d, key, path, *, required=True):
        v = d.get(key)
        if v is None and not required:
            return ""
        if not isinstance(v, str) or not v.strip():
            self.fail(f"{path}.{key}", "expected a non-empty string" + ("" if required else " (or omit it)"))
        return " ".join(v.split())

    def number(self, value, path, *, what):
        if isinstance(value, str):
            try:  # PyYAML (YAML 1.1) reads 1e-3 as a string
                value = float(value)
            except ValueError:
                self.fail(path, f"expected a number ({what}), got {value!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(path, f"expected a finite number ({what}), got {value!r}")
        return float(value)

    def quantity(self, d, path, *, units: Mapping[str, float], what):
        """``{value, unit, source}`` -> (SI value, unit, source)."""
        d = self.mapping(d, path)
        self.keys(d, path, {"value", "unit", "source"}, ("value", "unit", "source"))
        unit = d["unit"]
        if isinstance(unit, int) and not isinstance(unit, bool):
            unit = str(unit)  # unit: 1 (unquoted) for dimensionless parameters
        if unit not in units:
            self.fail(f"{path}.unit", f"unknown unit {unit!r} for {what}; use one of: {', '.join(units)}")
        value = self.number(d["value"], f"{path}.value", what=f"{what} in {unit}")
        source = self.text(d, "source", path)
        return value * units[unit], unit, source


def _parse_criterion(r, d, path, mode_id, default_warn):
    d = r.mapping(d, path)
    r.keys(d, path, {"id", "location", "channel", "statistic", "limit", "parameters", "warn_fraction", "note"},
           ("id", "location", "channel", "statistic", "limit"))
    cid = d["id"]
    if not isinstance(cid, str) or not _ID.match(cid):
        r.fail(f"{path}.id", f"expected a snake_case id (letters, digits, _), got {cid!r}")
    loc = d["location"]
    if not isinstance(loc, str) or not _LOCATION.match(loc):
        r.fail(f"{path}.location", f"expected 'vessel', a point name or a glob pattern such as '*crane_rest*', "
                                   f"got {loc!r}")
    stat = d["statistic"]
    if stat not in STATISTICS:
        r.fail(f"{path}.statistic", f"unknown statistic {stat!r}; use one of: {', '.join(STATISTICS)}")
    chan = d["channel"]
    allowed_channels = VESSEL_CHANNELS if loc == "vessel" else POINT_CHANNELS
    if chan not in allowed_channels:
        where = "location 'vessel'" if loc == "vessel" else "a point location"
        r.fail(f"{path}.channel", f"unknown channel {chan!r} for {where}; use one of: {', '.join(allowed_channels)}")
    if stat in ("msi_ohanlon", "msi_iso") and chan != "acc_z":
        r.fail(f"{path}.channel", f"statistic {stat} derives from acc_z at a point, got {chan!r}")
    if stat == "mii_rate" and chan not in ("acc_x", "acc_y"):
        r.fail(f"{path}.channel", f"statistic mii_rate derives from acc_y (or acc_x) at a point, got {chan!r}")
    if stat.startswith("p_immersion") and chan != "air_gap":
        r.fail(f"{path}.channel", f"statistic {stat} derives from air_gap at a watch point, got {chan!r}")
    if stat.startswith("msi") or stat.startswith("p_immersion"):
        quantity = "percent"
    elif stat == "mii_rate":
        quantity = "rate"
    else:
        quantity = allowed_channels[chan]
    units = {u: f for u, (q, f) in UNITS.items() if q == quantity}
    what = f"{stat} of {chan}"
    limit, unit, source = r.quantity(d["limit"], f"{path}.limit", units=units, what=what)
    if not limit > 0:
        r.fail(f"{path}.limit.value", f"the limit must be > 0, got {d['limit']['value']!r}")

    required, optional = _STAT_PARAMETERS[stat]
    params_in = d.get("parameters", {}) or {}
    params_in = r.mapping(params_in, f"{path}.parameters")
    r.keys(params_in, f"{path}.parameters", set(required) | set(optional), required)
    params: dict[str, Any] = {}
    for name, spec in params_in.items():
        ppath = f"{path}.parameters.{name}"
        if name in _FLAG_PARAMETERS:
            if not isinstance(spec, bool):
                r.fail(ppath, f"expected true or false, got {spec!r}")
            params[_FLAG_PARAMETERS[name]] = spec
            continue
        key, punits, lo = _PARAMETERS[name]
        value, _, _ = r.quantity(spec, ppath, units=punits, what=name)
        if not value > lo:
            r.fail(f"{ppath}.value", f"must be > {lo:g}, got {spec['value']!r}")
        if name == "sides":
            if value not in (1.0, 2.0):
                r.fail(f"{ppath}.value", f"must be 1 or 2, got {spec['value']!r}")
            value = int(value)
        if name == "tipping_ratio" and value > 1.0:
            r.fail(f"{ppath}.value", f"l/h must be <= 1 (a person's half stance over CoG height), got {value:g}")
        params[key] = value

    warn = default_warn
    if "warn_fraction" in d:
        warn = _warn_fraction(r, d["warn_fraction"], f"{path}.warn_fraction")
    note = r.text(d, "note", path, required=False)
    return Criterion(id=cid, mode=mode_id, location=loc, channel=chan, statistic=stat, limit=limit, unit=unit,
                     warn_fraction=warn, parameters=params, source=source, note=note)


def _warn_fraction(r, d, path):
    d = r.mapping(d, path)
    r.keys(d, path, {"value", "source"}, ("value", "source"))
    v = r.number(d["value"], f"{path}.value", what="fraction of the limit")
    if not 0 < v <= 1:
        r.fail(f"{path}.value", f"must lie in (0, 1], got {v:g}")
    r.text(d, "source", path)
    return v


def parse_criteria(data: Any, *, source: str = "criteria file") -> CriteriaSet:
    """Validate a parsed criteria document and build a :class:`CriteriaSet`.

    Parameters
    ----------
    data : Any
        The YAML document as loaded (mapping).
    source : str
        Name used in error messages and as :attr:`CriteriaSet.path`.

    Raises
    ------
    CriteriaError
        On any defect, naming the key path.
    """
    r = _Reader(source)
    d = r.mapping(data, "(top level)")
    r.keys(d, "", {"schema", "description", "source", "warn_fraction", "modes"}, ("schema", "modes"))
    if d["schema"] != SCHEMA:
        r.fail("schema", f"must be {SCHEMA!r}, got {d['schema']!r}")
    if "description" in d:
        r.text(d, "description", "")
    warn = _warn_fraction(r, d["warn_fraction"], "warn_fraction") if "warn_fraction" in d else 0.8
    modes_in = r.mapping(d["modes"], "modes")
    if not modes_in:
        r.fail("modes", "no operation modes defined")
    modes: dict[str, OperationMode] = {}
    for mid, md in modes_in.items():
        mpath = f"modes.{mid}"
        if not isinstance(mid, str) or not _ID.match(mid):
            r.fail(mpath, "mode ids must be snake_case (lower-case letters, digits, _)")
        md = r.mapping(md, mpath)
        r.keys(md, mpath, {"description", "source", "criteria"}, ("description", "criteria"))
        desc = r.text(md, "description", mpath)
        msrc = r.text(md, "source", mpath, required=False)
        crit_in = md["criteria"]
        if not isinstance(crit_in, list) or not crit_in:
            r.fail(f"{mpath}.criteria", "expected a non-empty list of criteria")
        crits = []
        ids = set()
        for i, c in enumerate(crit_in):
            crit = _parse_criterion(r, c, f"{mpath}.criteria[{i}]", mid, warn)
            if crit.id in ids:
                r.fail(f"{mpath}.criteria[{i}].id", f"duplicate criterion id {crit.id!r} in mode {mid}")
            ids.add(crit.id)
            crits.append(crit)
        modes[mid] = OperationMode(id=mid, description=desc, criteria=tuple(crits), source=msrc)
    return CriteriaSet(modes=modes, path=str(source))


def _criteria_path(path) -> Path:
    root = resources.files("vtwin") / "data" / "criteria"
    if path is None:
        return Path(str(root / "default.yaml"))
    p = Path(path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.exists():
            raise CriteriaError(p, "(file)", "no such file")
        return p
    cand = Path(str(root / f"{path}.yaml"))
    if not cand.exists():
        builtin = sorted(q.name[:-5] for q in root.iterdir() if q.name.endswith(".yaml"))
        raise CriteriaError(path, "(name)", f"not a built-in criteria set ({', '.join(builtin)}) nor a file")
    return cand


def load_criteria(path=None) -> CriteriaSet:
    """Load and validate a criteria file.

    Parameters
    ----------
    path : str or Path, optional
        A YAML file, or the name of a built-in set; default: the shipped
        ``vtwin/data/criteria/default.yaml``.

    Returns
    -------
    CriteriaSet
        Limits and parameters in SI.

    Raises
    ------
    CriteriaError
        Unreadable file, invalid YAML, duplicate keys, unknown keys or units, a number
        without its ``source``, a criterion without its ``limit``, ...
    """
    from vtwin.base.userfile import UserFileError, read_text

    p = _criteria_path(path)
    try:
        text = read_text(p)
    except UserFileError as exc:
        raise CriteriaError(p, exc.where, exc.message) from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "(file)"
        raise CriteriaError(p, where, f"is not valid YAML: {getattr(exc, 'problem', exc)}") from None
    except RecursionError:
        raise CriteriaError(p, "(file)", "is nested too deeply to read: not a criteria file") from None
    _check_duplicate_keys(node, "", p)
    return parse_criteria(data, source=str(p))


# ----------------------------------------------------------------------------- evaluation
def _fmt(value_si: float, c: Criterion) -> str:
    disp = value_si / UNITS[c.unit][1]
    if c.unit in ("percent", "per_min"):
        return f"{disp:.3g} {'%' if c.unit == 'percent' else '/min'}"
    return f"{disp:.3g} {c.unit}"


def _no_data(c: Criterion, why: str) -> CriterionResult:
    return CriterionResult(criterion=c, location=c.location, value=None, limit=c.limit, utilisation=None,
                           level="NO_DATA", detail=f"{c.statistic} of {c.channel} at {c.location}: {why}")


def evaluate_criterion(criterion: Criterion, lookup: StatsLookup) -> CriterionResult:
    """Evaluate one criterion from channel statistics.

    Parameters
    ----------
    criterion : Criterion
        With a concrete location (expand patterns with :meth:`CriteriaSet.for_vessel`).
    lookup : callable
        ``lookup(location, channel) -> ChannelStatistics | None``.

    Returns
    -------
    CriterionResult
        ``ERROR`` when utilisation >= 1, ``WARN`` when >= ``warn_fraction``, ``OK`` below,
        ``NO_DATA`` when the statistics (or what the statistic needs: the zero-crossing
        period, the W_f-weighted rms, ``acc_z`` for MII with ``include_vertical``) are
        missing or not finite.
    """
    c = criterion
    if c.is_pattern:
        return _no_data(c, "location pattern not expanded; call CriteriaSet.for_vessel first")
    stats = lookup(c.location, c.channel)
    if stats is None:
        return _no_data(c, "no data")
    p = c.parameters
    if c.statistic in ("rms", "significant", "max_abs"):
        value = float(getattr(stats, c.statistic))
    elif c.statistic == "msi_ohanlon":
        if not (math.isfinite(stats.tz_s) and stats.tz_s > 0):
            return _no_data(c, "the zero-crossing period of acc_z is unknown")
        value = msi_ohanlon_mccauley(stats.rms, stats.tz_s, p["exposure_s"])
    elif c.statistic == "msi_iso":
        if stats.weighted_rms is None:
            return _no_data(c, "no W_f-weighted rms of acc_z")
        value = msi_iso2631(stats.weighted_rms, p["exposure_s"], p.get("k_m", 1.0 / 3.0))
    elif c.statistic == "mii_rate":
        if not (math.isfinite(stats.tz_s) and stats.tz_s > 0):
            return _no_data(c, f"the zero-crossing period of {c.channel} is unknown")
        vert = 0.0
        if p.get("include_vertical", False):
            vs = lookup(c.location, "acc_z")
            if vs is None:
                return _no_data(c, "include_vertical needs acc_z, which has no data")
            vert = vs.rms
        value = mii_rate_per_min(stats.rms, stats.tz_s, p["tipping_ratio"], vert, sides=p.get("sides", 1))
    elif c.statistic == "p_immersion_per_hour":
        if stats.mean > 0 and not (math.isfinite(stats.tz_s) and stats.tz_s > 0):
            return _no_data(c, "the zero-crossing period of air_gap is unknown")
        from vtwin.dynamics.relative_motion import immersion_probability

        value = 100.0 * float(immersion_probability(stats.mean, stats.rms, stats.tz_s))
    elif c.statistic == "p_immersion_per_cycle":
        from vtwin.dynamics.relative_motion import immersion_probability_per_cycle

        value = 100.0 * float(immersion_probability_per_cycle(stats.mean, stats.rms))
    else:  # pragma: no cover - rejected at load
        raise ValueError(f"unknown statistic {c.statistic}")
    if value is None or not math.isfinite(value):
        return _no_data(c, f"statistic is not finite ({value})")
    util = value / c.limit
    level = "ERROR" if util >= 1.0 else "WARN" if util >= c.warn_fraction else "OK"
    detail = (f"{c.statistic} of {c.channel} at {c.location} = {_fmt(value, c)}, limit {_fmt(c.limit, c)}: "
              f"{100 * util:.0f} % of the limit")
    return CriterionResult(criterion=c, location=c.location, value=float(value), limit=c.limit,
                           utilisation=float(util), level=level, detail=detail)


def evaluate(criteria: CriteriaSet | Iterable[Criterion], lookup: StatsLookup) -> list[CriterionResult]:
    """Evaluate every criterion of a (vessel-expanded) set; each statistic is looked up once.

    Parameters
    ----------
    criteria : CriteriaSet or iterable of Criterion
    lookup : callable
        ``lookup(location, channel) -> ChannelStatistics | None``.

    Returns
    -------
    list of CriterionResult
        In the order of :meth:`CriteriaSet.criteria`.
    """
    items = criteria.criteria() if isinstance(criteria, CriteriaSet) else list(criteria)
    memo: dict[tuple[str, str], ChannelStatistics | None] = {}

    def cached(location, channel):
        key = (location, channel)
        if key not in memo:
            memo[key] = lookup(location, channel)
        return memo[key]

    return [evaluate_criterion(c, cached) for c in items]
