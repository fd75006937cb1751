"""The vessel file's ``restoring:`` block (a GZ change above a knuckle heel) in the time-domain twin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtwin.diagnosis.effects import EffectError, apply_effect
from vtwin.base.errors import VesselFileError
from vtwin.hydro.vessel import parse_vessel


def test_restoring_block_is_checked(box_doc):
    d = dict(box_doc, restoring={"roll_knuckle_deg": 4.0})
    with pytest.raises(VesselFileError, match="both"):
        parse_vessel(d)
    d = dict(box_doc, restoring={"roll_knuckle_deg": 75.0, "roll_stiffening_above_knuckle": 0.5})
    with pytest.raises(VesselFileError, match="roll_knuckle_deg"):
        parse_vessel(d)
    v = parse_vessel(dict(box_doc, restoring={"roll_knuckle_deg": 4.0, "roll_stiffening_above_knuckle": 0.5}))
    assert v.restoring == {"roll_knuckle_rad": pytest.approx(math.radians(4.0)), "roll_stiffening": 0.5}
    out = apply_effect(box_doc, "nonlinear_restoring", {"roll_knuckle_deg": 3.5, "roll_stiffening_above_knuckle": 0.4})
    assert out["restoring"] == {"roll_knuckle_deg": 3.5, "roll_stiffening_above_knuckle": 0.4}
    assert "simulation" not in out  # the mesh's own nonlinearity is a separate hypothesis
    with pytest.raises(EffectError):
        apply_effect(box_doc, "nonlinear_restoring", {"roll_knuckle_deg": 3.5, "roll_stiffening_above_knuckle": 20})


def _piecewise_period(w1, g, k, a):
    """Undamped period of x'' = -w1^2 (x + g sign(x) (|x| - k)_+) from rest at amplitude a > k."""
    w2 = w1 * math.sqrt(1 + g)
    xc = g * k / (1 + g)  # the outer branch oscillates about xc
    t2 = math.acos((k - xc) / (a - xc)) / w2
    v = w2 * math.sqrt((a - xc) ** 2 - (k - xc) ** 2)
    t1 = math.atan2(k, v / w1) / w1
    return 4 * (t1 + t2)


@pytest.mark.slow  # 16 s: time-domain decays at four heels
def test_knuckle_shortens_the_roll_period_as_a_piecewise_linear_spring(box_doc, write_vessel):
    from vtwin.hydro.model import build_model, load_database
    from vtwin.dynamics.timedomain import SimulationOptions, TimeDomainTwin

    box_doc["loading"]["free_dofs"] = ["roll"]

    def period(doc, heel_deg):
        m = build_model(write_vessel(doc, f"v{abs(hash(str(doc))) % 10**8}.yaml"))
        r = TimeDomainTwin(m, load_database(m, build=True)).simulate(
            None, SimulationOptions(duration_s=60.0, dt_s=0.02, initial_displacement=(0, 0, 0, math.radians(heel_deg), 0, 0)))
        x = r.x[:, 3]
        up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
        tz = r.t[up] - x[up] / (x[up + 1] - x[up]) * (r.t[1] - r.t[0])
        return float(tz[1] - tz[0]), r
    t_lin, r0 = period(box_doc, 6.0)
    # a knuckle above the amplitude changes nothing
    t_hi, r1 = period(dict(box_doc, restoring={"roll_knuckle_deg": 8.0, "roll_stiffening_above_knuckle": 0.6}), 6.0)
    assert np.max(np.abs(r1.x[:, 3] - r0.x[:, 3])) < 1e-12
    g, k = 0.6, 3.0
    t_k, _ = period(dict(box_doc, restoring={"roll_knuckle_deg": k, "roll_stiffening_above_knuckle": g}), 6.0)
    w1 = 2 * math.pi / t_lin
    # the cycle measured starts below 6 deg (damping, and the first up-crossing comes after a quarter period)
    lo, hi = _piecewise_period(w1, g, math.radians(k), math.radians(6.0)), t_lin
    assert lo * 0.99 < t_k < hi, (lo, t_k, hi)
    assert t_k < 0.97 * t_lin
