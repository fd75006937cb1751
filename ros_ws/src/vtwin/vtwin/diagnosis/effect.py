"""What an effect of the diagnosis library is: one object per physical effect a twin may leave out.

An :class:`Effect` holds everything the project knows of one effect, so that adding an effect is one
module of :mod:`vtwin.diagnosis.effects` plus its test (``docs/architecture.md``, "A new effect"):

* what it models and the signature the diagnosis looks for (plain words, for the report);
* its parameters, with units and bounds (:class:`Parameter`);
* how it changes a vessel file (``recipe``: the twin improved by the diagnosis, a campaign's truth);
* how the diagnosis fits it (``hypotheses``: the hypothesis objects of :mod:`vtwin.diagnosis.workspace`
  it tries on a recording), the evidence it quotes from the mismatch map, the tests that separate it
  from effects it is confused with, and what separates its parameters from each other;
* how a concealed-effect campaign hides it in a truth (:class:`Concealment`).

Imports nothing of the project but its errors: every layer of the diagnosis may use it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable

from vtwin.base.errors import VtwinError

__all__ = ["EffectError", "Parameter", "Concealment", "Effect", "copied"]


class EffectError(VtwinError):
    """An effect cannot be applied to a vessel file as asked."""


def copied(doc: dict) -> dict:
    """A deep copy of a vessel file's YAML document (JSON-able by the vessel file's schema)."""
    return json.loads(json.dumps(doc))


@dataclass(frozen=True)
class Parameter:
    """One parameter of an effect.

    Attributes
    ----------
    name : its key in the effect's parameters (the report, a campaign case, the recipe)
    unit : SI unit, "1" for a dimensionless number, "" for a name (a point, a sensor)
    what : plain words
    bounds : (low, high), inclusive, None for an open side ((None, None): any finite number); None for a
        name or a vector (not checked here: the recipe checks those)
    required : the recipe needs it (else it has a default or is reported only)
    """

    name: str
    unit: str
    what: str
    bounds: tuple | None = None
    required: bool = True

    def check(self, effect: str, value) -> None:
        if self.bounds is None:
            return
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise EffectError(f"{effect}: {self.name} must be a number ({self.unit}), got {value!r}") from None
        lo, hi = self.bounds
        if not math.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
            unit = "" if self.unit in ("", "1") else f" {self.unit}"
            raise EffectError(f"{effect}: {self.name} must be in {rng}{unit}, got {v:g}")


@dataclass(frozen=True)
class Concealment:
    """How a concealed-effect campaign (``vtwin_recording.campaign``) puts the effect into its truth.

    Attributes
    ----------
    vessel_file : the truth's vessel file is the twin's changed by the effect's recipe
    options : parameters -> overrides of the truth's ``SimulationOptions`` (``{"nonlinear": True}``)
    delays : parameters -> {recorded channel (``pose``, ``twist``, ``imu/<point>``): delay s}
    required : parameters a campaign case must give
    facts : (twin model, truth model, truth database, parameters, decay heels deg) -> numbers that follow
        from the concealed parameters, written to the truth file for the tests
    """

    vessel_file: bool = True
    options: Callable | None = None
    delays: Callable | None = None
    required: tuple = ()
    facts: Callable | None = None


@dataclass(frozen=True)
class Effect:
    """One effect of the library (the attributes are the module docstring's list).

    ``order``: the effects are tried, and listed, in this order (``none`` last); ``kind``: "physics" (the
    vessel) or "sensor" (one instrument: the diagnosis then asks that it single out its sensor).
    ``hypotheses(ws, base)``: the hypothesis objects to try on a workspace and twin variant;
    ``evidence(lr, fit)``: lines of evidence from a :class:`vtwin.diagnosis.locate.LocateResult` (and the
    fit, or None); ``separates``: {other effect id: the test that separates the two};
    ``trade_offs``: {frozenset of two of its parameters: what separates them when fitted side by side}.
    """

    id: str
    order: int
    left_out: str
    signature: str
    parameters: tuple = ()
    recipe: Callable | None = None
    hypotheses: Callable | None = None
    evidence: Callable | None = None
    separates: dict = field(default_factory=dict)
    trade_offs: dict = field(default_factory=dict)
    kind: str = "physics"
    conceal: Concealment = field(default_factory=lambda: Concealment(vessel_file=False))

    @property
    def required(self) -> tuple:
        """The parameters its recipe needs."""
        return tuple(p.name for p in self.parameters if p.required)

    def parameter(self, name: str) -> Parameter | None:
        return next((p for p in self.parameters if p.name == name), None)

    def apply(self, doc: dict, parameters: dict) -> dict:
        """A changed deep copy of a vessel file's YAML document with this effect added.

        Raises
        ------
        EffectError
            A missing parameter, one outside its bounds, or a vessel file the effect does not apply to.
        """
        missing = [k for k in self.required if k not in parameters]
        if missing:
            raise EffectError(f"effect {self.id} needs parameters {missing}")
        for k, v in parameters.items():
            p = self.parameter(k)
            if p is not None:
                p.check(self.id, v)
        out = copied(doc)
        return self.recipe(out, parameters) if self.recipe else out
