"""The library of physical effects a twin may leave out: one module per effect, found by name.

Every module of this package (not starting with ``_``) defines ``EFFECT``, an
:class:`vtwin.diagnosis.effect.Effect`: what it models, its signature, its parameters with units and
bounds, how it changes a vessel file, the hypotheses the diagnosis fits, the evidence it quotes, the
tests that separate it from others, and how a concealed-effect campaign hides it.  Adding an effect is
adding a module here (and its test); nothing else names it (``docs/architecture.md``).

The ids are those of the ``diagnosis/1`` report and of the concealed-effect campaigns.  Vessel-file keys
touched (``docs/vessel_file.md``):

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

import importlib
import pkgutil

from vtwin.diagnosis.effect import Effect, EffectError

__all__ = ["EFFECT_IDS", "EffectError", "Effect", "LIBRARY", "apply_effect", "load_library", "separating_test",
           "trade_off"]


def load_library(package_path=None, package: str = __name__) -> dict:
    """{effect id: Effect} from the modules of a package (default: this one), in the effects' ``order``.

    Raises
    ------
    EffectError
        A module without ``EFFECT``, two modules with the same id, or an id that is not its module's name.
    """
    found = {}
    for info in pkgutil.iter_modules(__path__ if package_path is None else package_path):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{package}.{info.name}")
        e = getattr(mod, "EFFECT", None)
        if not isinstance(e, Effect):
            raise EffectError(f"{package}.{info.name} defines no EFFECT (a vtwin.diagnosis.effect.Effect)")
        if e.id != info.name or e.id in found:
            raise EffectError(f"{package}.{info.name}: effect id {e.id!r} must be the module's name, once")
        found[e.id] = e
    return dict(sorted(found.items(), key=lambda kv: (kv[1].order, kv[0])))


LIBRARY = load_library()
"""The effects the diagnosis knows, by id, in the order they are tried (``none`` last)."""

EFFECT_IDS = tuple(LIBRARY)


def apply_effect(doc: dict, effect: str, parameters: dict) -> dict:
    """A changed deep copy of a vessel file's YAML document with ``effect`` added (:meth:`Effect.apply`).

    Raises
    ------
    EffectError
        Unknown effect, a missing parameter or one out of bounds, or a vessel file the effect does not
        apply to.
    """
    if effect not in LIBRARY:
        raise EffectError(f"unknown effect {effect!r}; use one of {', '.join(EFFECT_IDS)}")
    return LIBRARY[effect].apply(doc, parameters)


def separating_test(a: str, b: str) -> str:
    """The trial that separates two effects the data explain nearly equally well (either effect may say)."""
    for x, y in ((a, b), (b, a)):
        text = LIBRARY[x].separates.get(y) if x in LIBRARY else None
        if text:
            return text
    return "a trial that excites the two effects differently (another amplitude or frequency range) would separate them"


def trade_off(p: str, q: str) -> str | None:
    """What separates two parameters of one effect fitted side by side, where the library says."""
    key = frozenset({p, q})
    return next((e.trade_offs[key] for e in LIBRARY.values() if key in e.trade_offs), None)
