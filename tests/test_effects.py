"""The effect library (issue 15, item 2): one object per effect, found by module; adding one is one file."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.effects import EFFECT_IDS, LIBRARY, apply_effect, load_library, separating_test, trade_off

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "ros_ws/src/vtwin"
EXAMPLE = Path(__file__).parent / "worked_examples" / "roll_linear_damping.py"


def test_the_library_is_the_modules_of_the_package_in_their_order():
    mods = sorted(p.stem for p in (CORE / "vtwin/diagnosis/effects").glob("*.py") if not p.name.startswith("_"))
    assert sorted(EFFECT_IDS) == mods
    # the order the diagnosis tries them in (and lists them in): the library's before issue 15
    assert EFFECT_IDS == ("viscous_roll_damping", "nonlinear_restoring", "trapped_fluid", "gm_error",
                          "roll_inertia_error", "mooring_stiffness", "sensor_lever_arm", "sensor_time_offset", "none")


@pytest.mark.parametrize("effect", EFFECT_IDS)
def test_every_effect_says_what_it_is_and_what_it_needs(effect):
    e = LIBRARY[effect]
    assert e.left_out and e.signature and e.kind in ("physics", "sensor")
    names = [p.name for p in e.parameters]
    assert len(set(names)) == len(names)
    assert all(isinstance(p, Parameter) and p.unit is not None and p.what for p in e.parameters)
    # what a campaign case must give is a parameter of the effect, with the effect's name for it
    assert set(e.conceal.required) <= set(names), (effect, e.conceal.required, names)
    assert (e.recipe is None) == (effect == "none") and (e.hypotheses is None) == (effect == "none")
    for other in e.separates:
        assert other in LIBRARY and separating_test(effect, other) == separating_test(other, effect)


def test_bounds_are_checked_before_the_vessel_file_changes(wtiv_doc):
    with pytest.raises(EffectError, match=r"kxx_factor must be in \[0, inf\], got -1"):
        apply_effect(wtiv_doc, "roll_inertia_error", {"kxx_factor": -1.0})
    with pytest.raises(EffectError, match=r"roll_knuckle_deg must be in \[0, 60\] deg, got 75"):
        apply_effect(wtiv_doc, "nonlinear_restoring", {"roll_knuckle_deg": 75, "roll_stiffening_above_knuckle": 0.1})
    with pytest.raises(EffectError, match="must be a number"):
        apply_effect(wtiv_doc, "gm_error", {"kg_offset_m": "high"})
    assert separating_test("gm_error", "mooring_stiffness").startswith("a trial that excites")
    assert "wider range of heels" in trade_off("roll_linear_fraction_change", "roll_quadratic_N_m_s2_rad2")
    assert trade_off("kg_offset_m", "kxx_factor") is None


@pytest.fixture
def wtiv_doc():
    from vtwin.hydro.vessel import load_vessel

    return yaml.safe_load(load_vessel("wtiv").text)


def test_a_module_without_an_effect_is_refused(tmp_path):
    pkg = tmp_path / "fx"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "stray.py").write_text("X = 1\n")
    sys.path.insert(0, str(tmp_path))
    try:
        with pytest.raises(EffectError, match="defines no EFFECT"):
            load_library([str(pkg)], "fx")
        (pkg / "stray.py").write_text("from vtwin.diagnosis.effect import Effect\nEFFECT = Effect('other', 1, 'a', 'b')\n")
        sys.modules.pop("fx.stray", None)
        with pytest.raises(EffectError, match="must be the module's name"):
            load_library([str(pkg)], "fx")
    finally:
        sys.path.remove(str(tmp_path))
        for m in [m for m in sys.modules if m == "fx" or m.startswith("fx.")]:
            sys.modules.pop(m)


WORKED = r"""
import json, sys, yaml
from vtwin.diagnosis import diagnose as D
from vtwin.diagnosis.effects import EFFECT_IDS, LIBRARY, apply_effect, separating_test
from vtwin.hydro.vessel import load_vessel
from vtwin.diagnosis.campaign import Case

doc = yaml.safe_load(load_vessel("wtiv").text)
new = apply_effect(doc, "roll_linear_damping", {"roll_linear_fraction_change": 0.01})

class Base:  # the twin variant a hypothesis starts from (only its document is read here)
    doc = doc
hyps = D._hypotheses(None, Base(), ["roll_linear_damping"])
Case("x", "wtiv", "roll_linear_damping", "?", {"roll_linear_fraction_change": 0.01}).validate()
try:
    Case("x", "wtiv", "roll_linear_damping", "?", {}).validate()
    refused = ""
except Exception as e:
    refused = str(e)
print(json.dumps({"ids": list(EFFECT_IDS), "default": list(D.DiagnoseOptions().effects or [])
                  or [e for e in EFFECT_IDS if e != "none"],
                  "zeta": [doc["damping"].get("roll_linear_fraction_critical"),
                           new["damping"]["roll_linear_fraction_critical"]],
                  "hyps": [type(h).__name__ for h in hyps], "doc_of_hyp": hyps[0]._doc(
                      {"roll_linear_fraction_change": 0.02})["damping"]["roll_linear_fraction_critical"],
                  "separates": separating_test("viscous_roll_damping", "roll_linear_damping"),
                  "left_out": LIBRARY["roll_linear_damping"].left_out, "refused": refused}))
"""


def test_worked_example_a_new_effect_is_one_file(tmp_path):
    """The issue's acceptance: tests/worked_examples/roll_linear_damping.py, copied into the effects
    package of a copy of the core, is an effect the diagnosis tries, the campaign conceals and the report
    explains; nothing else of the tree changes."""
    src = tmp_path / "src"
    shutil.copytree(CORE / "vtwin", src / "vtwin", ignore=shutil.ignore_patterns("__pycache__", "data"))
    (src / "vtwin" / "data").symlink_to(CORE / "vtwin" / "data")
    shutil.copy(EXAMPLE, src / "vtwin/diagnosis/effects" / EXAMPLE.name)
    env_path = [str(src)]
    res = subprocess.run([sys.executable, "-c", WORKED], capture_output=True, text=True,
                         env={**__import__("os").environ, "PYTHONPATH": ":".join(env_path)})
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["ids"][:2] == ["viscous_roll_damping", "roll_linear_damping"]  # its order, 15
    assert "roll_linear_damping" in out["default"]  # tried by default
    z0 = out["zeta"][0] or 0.0
    assert out["zeta"][1] == pytest.approx(z0 + 0.01) and out["doc_of_hyp"] == pytest.approx(z0 + 0.02)
    assert out["hyps"] == ["RollLinearDamping"]
    assert out["separates"].startswith("decays from several heels") and "linear roll damping" in out["left_out"]
    assert "needs parameters" in out["refused"]
    # and the tree itself is untouched: the library without the example
    assert "roll_linear_damping" not in EFFECT_IDS


def test_effect_and_concealment_are_plain_data():
    e = Effect("x", 1, "a", "b", parameters=(Parameter("k", "m", "c", (0.0, 1.0)),), recipe=lambda d, p: d)
    assert e.required == ("k",) and e.conceal == Concealment(vessel_file=False)
    with pytest.raises(EffectError, match="needs parameters"):
        e.apply({}, {})
    assert e.apply({"a": [1]}, {"k": 0.5}) == {"a": [1]}
