"""CLI contract: JSON keys of the documented sub-commands (on the shipped reference databases)."""

import json

import pytest

from vtwin.cli import main
from vtwin.hydro.model import build_model, shipped_database_path


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_vessels(capsys):
    assert {"wtiv", "dual_draft"} <= set(_json(capsys, ["vessels", "--json"])["vessels"])


def test_hydrostatics_keys(capsys):
    d = _json(capsys, ["hydrostatics", "dual_draft", "--json", "--heel-step-deg", "5"])
    for k in ("displacement_t", "kb_m", "bm_t_m", "gm_t_m", "gm_l_m", "waterplane_area_m2"):
        assert isinstance(d[k], float)
    assert len(d["gz_curve"]["heel_deg"]) == len(d["gz_curve"]["gz_m"]) == 7


@pytest.mark.parametrize("vessel", ["wtiv", "dual_draft", "dual_draft_heavy_lift"])
def test_reference_databases_are_shipped(vessel):
    """The default run must solve nothing: each reference vessel's database is in the package
    under the key of its current mesh, environment and grid (rebuild: vtwin hydro NAME --ship)."""
    assert shipped_database_path(build_model(vessel)).exists()


def test_rao_and_response_keys(capsys):
    d = _json(capsys, ["rao", "wtiv", "--heading-deg", "90", "--json"])
    assert set(d["dofs"]) == {"surge", "sway", "heave", "roll", "pitch", "yaw"}
    assert len(d["dofs"]["roll"]["amplitude"]) == len(d["omega_rad_s"])
    assert set(d["natural_periods_s"]) == {"heave", "roll", "pitch"}
    d = _json(capsys, ["response", "wtiv", "--hs-m", "1.8", "--tp-s", "8.2", "--gamma", "1.0",
                       "--heading-deg", "135", "--json"])
    for m in ("heave_m", "roll_deg", "pitch_deg"):
        assert set(d["motions"][m]) >= {"significant", "one_100", "one_1000", "mpm"}
    assert set(d["points"]["P1_main_crane_rest"]) >= {"vertical_acc_m_s2", "lateral_acc_m_s2"}
