"""The library of physical effects a twin may leave out, and how each changes a vessel file.

One place for the effect ids of issue 5 (the ``diagnosis/1`` report and the concealed-effect
campaigns use the same ids) and for the *recipes*: functions that take a vessel file's YAML document
and an effect's parameters and return the changed document.  The campaign generator
(``vessel_sim.campaign``) uses them to build a truth; :mod:`vtwin.diagnosis.diagnose` uses them to build the
improved twin.  Each recipe adds to what the file already has (a KG *offset*, an *extra* quadratic
damping, a *factor* on the radius of gyration), so applying an effect to the twin the recording was
compared with is always meaningful.

Vessel-file keys touched (``docs/vessel_file.md``):

=====================  ==================================================  ============================
effect                 parameters                                          vessel-file change
=====================  ==================================================  ============================
viscous_roll_damping   ``roll_quadratic_N_m_s2_rad2`` (added)              ``damping.roll_quadratic_...``
nonlinear_restoring    none (the mesh's own), or ``roll_knuckle_deg``,    ``simulation.nonlinear: true``,
                       ``roll_stiffening_above_knuckle`` (fitted GZ)       or ``restoring:``
trapped_fluid          ``opening_fraction_of_well_area``                   ``wells[i].opening_area_m2`` of
                       [, ``discharge_coefficient``]                       every open-bottom well,
                                                                           ``simulation.wells: dynamic``
gm_error               ``kg_offset_m`` (added to KG)                       ``loading.cog_m[2]``
roll_inertia_error     ``kxx_factor``                                      ``loading.radii_of_gyration_m[0]``
mooring_stiffness      ``stiffness_factor``                                every mooring stiffness
sensor_lever_arm       ``point``, ``offset_m`` (true minus file, body)     ``points.<point>``
sensor_time_offset     ``sensor`` (a point or "pose"), ``offset_s``        ``sensors.time_offsets_s``
none                   none                                                none
=====================  ==================================================  ============================
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Callable

from vtwin.base.errors import VtwinError

__all__ = ["EFFECT_IDS", "EffectError", "Effect", "LIBRARY", "apply_effect"]

EFFECT_IDS = ("viscous_roll_damping", "nonlinear_restoring", "trapped_fluid", "gm_error", "roll_inertia_error",
              "mooring_stiffness", "sensor_lever_arm", "sensor_time_offset", "none")


class EffectError(VtwinError):
    """An effect cannot be applied to a vessel file as asked."""


def _raise_kg(doc, p):
    doc["loading"]["cog_m"][2] = float(doc["loading"]["cog_m"][2]) + float(p["kg_offset_m"])
    return doc


def _add_quadratic_roll(doc, p):
    d = doc.get("damping") or {}
    doc["damping"] = d
    d["roll_quadratic_N_m_s2_rad2"] = float(d.get("roll_quadratic_N_m_s2_rad2", 0.0)) + float(
        p["roll_quadratic_N_m_s2_rad2"])
    return doc


def _restrict_wells(doc, p):
    wells = [w for w in (doc.get("wells") or []) if w.get("open_bottom", False)]
    if not wells:
        raise EffectError("trapped_fluid needs open-bottom wells in the vessel file (it has none)")
    frac = float(p["opening_fraction_of_well_area"])
    if not 0.0 < frac <= 1.0:
        raise EffectError(f"trapped_fluid: opening_fraction_of_well_area must be in (0, 1], got {frac}")
    for w in wells:
        w["opening_area_m2"] = round(frac * float(w["size_m"][0]) * float(w["size_m"][1]), 6)
        if "discharge_coefficient" in p:
            w["discharge_coefficient"] = float(p["discharge_coefficient"])
    doc.setdefault("simulation", {})["wells"] = "dynamic"
    return doc


def _move_point(doc, p):
    pts = doc.get("points") or {}
    name = p["point"]
    if name not in pts:
        raise EffectError(f"sensor_lever_arm: point {name!r} is not in the vessel file (points: {', '.join(pts)})")
    pts[name] = [round(float(a) + float(b), 6) for a, b in zip(pts[name], p["offset_m"])]
    return doc


def _scale_roll_inertia(doc, p):
    f = float(p["kxx_factor"])
    if not f > 0:
        raise EffectError(f"roll_inertia_error: kxx_factor must be > 0, got {f}")
    doc["loading"]["radii_of_gyration_m"][0] = float(doc["loading"]["radii_of_gyration_m"][0]) * f
    return doc


def _scale_mooring(doc, p):
    m = doc.get("mooring") or {}
    f = float(p["stiffness_factor"])
    if not (m.get("springs") or m.get("horizontal_stiffness")):
        raise EffectError("mooring_stiffness: the vessel file has no mooring to scale")
    for s in m.get("springs", []) or []:
        s["stiffness_N_m"] = float(s["stiffness_N_m"]) * f
    hs = m.get("horizontal_stiffness") or {}
    for k in list(hs):
        hs[k] = float(hs[k]) * f
    return doc


def _nonlinear(doc, p):
    """Without parameters: the mesh's own nonlinear hydrostatics (``simulation.nonlinear``).  With
    ``roll_knuckle_deg`` and ``roll_stiffening_above_knuckle``: a fitted GZ change above a heel that the
    hull geometry does not hold (``restoring:``; added to any the file has: a later knuckle replaces it)."""
    if "roll_knuckle_deg" in p or "roll_stiffening_above_knuckle" in p:
        k, g = float(p["roll_knuckle_deg"]), float(p["roll_stiffening_above_knuckle"])
        if not (0.0 <= k <= 60.0 and -0.9 <= g <= 10.0):
            raise EffectError(f"nonlinear_restoring: knuckle {k} deg must be in [0, 60] and stiffening {g} in "
                              "[-0.9, 10]")
        doc["restoring"] = {"roll_knuckle_deg": round(k, 6), "roll_stiffening_above_knuckle": round(g, 6)}
        return doc
    doc.setdefault("simulation", {})["nonlinear"] = True
    return doc


def _time_offset(doc, p):
    s = doc.get("sensors") or {}
    doc["sensors"] = s
    offs = s.get("time_offsets_s") or {}
    s["time_offsets_s"] = offs
    offs[str(p["sensor"])] = round(float(offs.get(str(p["sensor"]), 0.0)) + float(p["offset_s"]), 6)
    return doc


@dataclass(frozen=True)
class Effect:
    """One effect of the library: what physics it is and how it enters a vessel file.

    Attributes
    ----------
    id : one of :data:`EFFECT_IDS`
    left_out : plain words: what a twin without it leaves out
    signature : the documented physical signature the diagnosis looks for
    required : parameter names the recipe needs
    recipe : (vessel YAML document, parameters) -> changed document (None: the effect changes nothing)
    """

    id: str
    left_out: str
    signature: str
    required: tuple = ()
    recipe: Callable | None = None


LIBRARY = {e.id: e for e in (
    Effect("viscous_roll_damping",
           "viscous (eddy-making, bilge-keel vortex) roll damping growing with amplitude, absent from potential flow "
           "and from a linear damping fraction",
           "decay damping grows with amplitude; the roll response per unit wave near resonance falls as the sea "
           "state grows; the natural period is unchanged",
           ("roll_quadratic_N_m_s2_rad2",), _add_quadratic_roll),
    Effect("nonlinear_restoring",
           "the change of the restoring moment with heel (flare, knuckle, sponson or a dual-draft top section "
           "entering the water): the twin's hydrostatics are linear (GM)",
           "the roll period changes with decay amplitude; the roll response per unit wave grows with the sea state; "
           "the roll amplitudes depart from Rayleigh",
           (), _nonlinear),
    Effect("trapped_fluid",
           "water in wells or tanks moving relative to the hull through restricted openings (an anti-roll-tank-like "
           "extra degree of freedom)",
           "roll period and damping both differ from the twin's in decays, with a frequency-dependent gain and "
           "phase change around the roll resonance; needs open-bottom wells or tanks",
           ("opening_fraction_of_well_area",), _restrict_wells),
    Effect("gm_error",
           "the vertical centre of gravity (KG, hence GM) is not the vessel file's",
           "the roll period differs by the same ratio at every amplitude; the quasi-static roll response below "
           "resonance scales with 1/GM; a static heel",
           ("kg_offset_m",), _raise_kg),
    Effect("roll_inertia_error",
           "the roll radius of gyration is not the vessel file's",
           "the roll period differs by the same ratio at every amplitude, while the response below resonance "
           "(stiffness-governed) is unchanged",
           ("kxx_factor",), _scale_roll_inertia),
    Effect("mooring_stiffness",
           "the horizontal restoring of the mooring or DP is not the vessel file's",
           "low-frequency surge, sway and yaw differ (their natural periods), wave-frequency motions agree",
           ("stiffness_factor",), _scale_mooring),
    Effect("sensor_lever_arm",
           "one sensor's position is not the vessel file's",
           "one IMU's accelerations differ while the CoG motion and the other IMUs agree, by a rigid-body "
           "lever-arm term alpha x dr + w x (w x dr); its rates agree",
           ("point", "offset_m"), _move_point),
    Effect("sensor_time_offset",
           "one sensor's clock is offset from the others (a logging delay)",
           "one sensor's channels lag (or lead) the twin by the same time at every frequency and in every trial, "
           "while the other channels do not",
           ("sensor", "offset_s"), _time_offset),
    Effect("none", "nothing: the twin explains the recording within its noise",
           "every mismatch within its uncertainty", (), None),
)}
"""The effects the diagnosis knows, by id."""


def apply_effect(doc: dict, effect: str, parameters: dict) -> dict:
    """A changed deep copy of a vessel file's YAML document with ``effect`` added.

    Raises
    ------
    EffectError
        Unknown effect, a missing parameter, or a vessel file the effect does not apply to.
    """
    if effect not in LIBRARY:
        raise EffectError(f"unknown effect {effect!r}; use one of {', '.join(EFFECT_IDS)}")
    e = LIBRARY[effect]
    missing = [k for k in e.required if k not in parameters]
    if missing:
        raise EffectError(f"effect {effect} needs parameters {missing}")
    out = json.loads(json.dumps(doc))  # deep copy (a vessel file's YAML is JSON-able)
    return e.recipe(out, parameters) if e.recipe else out
