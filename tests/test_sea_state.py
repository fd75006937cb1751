"""One sea-state type, one set of defaults and ranges (issue 15): `vtwin up`, the simulator node started
alone (its declared parameters), its parameters file, the launch file and the CLI run the same sea."""

import ast
import re
from pathlib import Path

import pytest
import yaml

from vtwin.base.sea_state import DEFAULT, RANGES, SeaStateSetting

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "ros_ws" / "src" / "vessel_sim"


def test_vtwin_up_defaults_are_the_nodes():
    # the node declares SeaStateSetting()'s values (sim_node: for name in SEA_PARAMS ... getattr(d, name))
    from vtwin_bringup.launcher import parser

    a = parser().parse_args([])
    for name in ("hs_m", "tp_s", "gamma", "heading_deg", "seed"):
        assert getattr(a, name) == getattr(DEFAULT, name), name


def test_the_parameters_file_and_the_launch_file_hold_the_same_defaults():
    cfg = yaml.safe_load((PKG / "config" / "vessel_sim.yaml").read_text())["vessel_sim"]["ros__parameters"]
    for name in ("kind", "hs_m", "tp_s", "gamma", "heading_deg", "seed"):
        assert cfg[name] == getattr(DEFAULT, name), name
    launch = (ROOT / "ros_ws/src/vtwin_bringup/launch/vtwin.launch.py").read_text()
    for name, value in re.findall(r'DeclareLaunchArgument\("(\w+)", default_value="([^"]*)"\)', launch):
        if hasattr(DEFAULT, name):
            assert float(value) == getattr(DEFAULT, name), name


def test_the_cli_defaults_are_the_same():
    from vtwin.cli import build_parser

    ap = build_parser()
    checked = 0
    for cmd in (["simulate", "wtiv"], ["response", "wtiv", "--heading-deg", "90"]):  # (rao takes no sea state)
        a = ap.parse_args(cmd)
        for name in ("hs_m", "tp_s", "gamma"):
            assert getattr(a, name) == getattr(DEFAULT, name), (cmd, name)
            checked += 1
    assert checked == 6


def test_the_node_declares_every_ranged_value_from_the_one_table():
    # read, not run (rclpy-free): the node's declarations loop over vtwin.base.sea_state.RANGES
    src = (PKG / "vessel_sim" / "sim_node.py").read_text()
    tree = ast.parse(src)
    literal_ranges = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") in
                      ("float_param", "int_param") and n.args and isinstance(n.args[0], ast.Constant)
                      and any(k in n.args[0].value for k in ("wave", "peak", "JONSWAP"))]
    assert not literal_ranges, "a sea-state range typed in sim_node.py instead of vtwin.base.sea_state.RANGES"
    assert "RANGES[name]" in src


@pytest.mark.parametrize("name", sorted(RANGES))
def test_validate_refuses_a_value_outside_its_range_and_names_it(name):
    lo, hi, _ = RANGES[name]
    kind = "regular" if name in ("amplitude_m", "period_s") else "irregular"
    SeaStateSetting(kind=kind, **{name: type(getattr(DEFAULT, name))(hi)}).validate()
    rng = re.escape(f"[{lo:g}, {hi:g}]" if isinstance(lo, float) else f"[{lo}, {hi}]")
    with pytest.raises(ValueError, match=rf"{name} = .* is outside {rng}"):
        SeaStateSetting(kind=kind, **{name: type(getattr(DEFAULT, name))(hi + 1)}).validate()
