"""The sea state a run is driven by: one type, one set of defaults, one table of ranges.

:class:`SeaStateSetting` is what a user sets (boundary units in the names): the CLI (``vtwin rao``,
``vtwin simulate``, ``vtwin up``), the simulator node's parameters, the live twin and the ``/trial``
document all take it, its defaults and :data:`RANGES`.  What a frequency-domain computation integrates
over is a discretised spectrum, :class:`vtwin.dynamics.response.WaveSpectrum` (``WaveSpectrum.jonswap``).

Defaults: the WTIV paper's Table 3 sea (JONSWAP Hs 1.8 m, Tp 8.2 s, gamma 1.0), heading 135 deg going
towards (``docs/conventions.md``).  Plain Python: no ROS here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["SEA_KINDS", "RANGES", "SeaStateSetting", "DEFAULT"]

SEA_KINDS = ("irregular", "regular", "calm")

# name -> (lowest, highest, what it is): the simulator node declares its parameters with these ranges and
# SeaStateSetting.validate checks them, so a value the node refuses is refused everywhere
RANGES = {
    "hs_m": (0.0, 20.0, "significant wave height, m"),
    "tp_s": (2.0, 30.0, "spectral peak period, s"),
    "gamma": (1.0, 10.0, "JONSWAP peak enhancement factor"),
    "heading_deg": (-360.0, 360.0, "wave heading, deg: going towards, from the bow towards port (180 head seas)"),
    "amplitude_m": (0.0, 20.0, "regular wave amplitude, m"),
    "period_s": (1.0, 60.0, "regular wave period, s"),
    "seed": (0, 2**31 - 1, "random phases of the irregular sea"),
    "n_components": (10, 5000, "wave components of the irregular sea"),
}
# the values each kind of sea uses (the others are carried but not checked)
_USES = {"irregular": ("hs_m", "tp_s", "gamma", "heading_deg", "seed", "n_components"),
         "regular": ("amplitude_m", "period_s", "heading_deg"),
         "calm": ("heading_deg",)}


def _num(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


@dataclass(frozen=True)
class SeaStateSetting:
    """A sea state as a user sets it.

    kind : "irregular" (JONSWAP hs_m, tp_s, gamma), "regular" (amplitude_m, period_s) or "calm"
    heading_deg : wave heading, project convention (going towards, from the bow towards port)
    seed : phases of the irregular realisation
    n_components : jittered components of the irregular realisation (they never repeat)
    """

    kind: str = "irregular"
    hs_m: float = 1.8
    tp_s: float = 8.2
    gamma: float = 1.0
    heading_deg: float = 135.0
    seed: int = 1
    amplitude_m: float = 1.0
    period_s: float = 8.0
    n_components: int = 200

    def validate(self) -> "SeaStateSetting":
        """Itself, or ValueError naming the value outside :data:`RANGES` and the range."""
        if self.kind not in SEA_KINDS:
            raise ValueError(f"sea state kind {self.kind!r} is not one of {', '.join(SEA_KINDS)}")
        for name in _USES[self.kind]:
            v = getattr(self, name)
            lo, hi, what = RANGES[name]
            if not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{name} = {v} is outside [{_num(lo)}, {_num(hi)}] ({what})")
        return self

    def trial(self) -> dict:
        """The /trial JSON of this setting."""
        d = {"kind": self.kind if self.kind != "calm" else "live", "heading_deg": self.heading_deg,
             "heading_convention": "going_towards"}
        if self.kind == "irregular":
            d.update(hs_m=self.hs_m, tp_s=self.tp_s, gamma=self.gamma, seed=self.seed, spectrum="jonswap")
        elif self.kind == "regular":
            d.update(amplitude_m=self.amplitude_m, period_s=self.period_s, hs_m=0.0)
        else:
            d.update(hs_m=0.0)
        return d

    @classmethod
    def names(cls) -> tuple:
        return tuple(f.name for f in fields(cls))


DEFAULT = SeaStateSetting()
