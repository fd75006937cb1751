"""No effect: the twin explains the recording within its noise (a campaign's control case)."""

from __future__ import annotations

from vtwin.diagnosis.effect import Concealment, Effect

EFFECT = Effect("none", 1000, "nothing: the twin explains the recording within its noise",
                "every mismatch within its uncertainty", conceal=Concealment(vessel_file=False))
