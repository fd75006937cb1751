"""Shared fixtures: a writable vessel-file factory and the repository paths."""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
for sub in ("ros_ws/src/vtwin", "ros_ws/src/vtwin_recording", "ros_ws/src/vessel_sim", "ros_ws/src/motion_monitor",
            "ros_ws/src/vtwin_viewer", "ros_ws/src/vtwin_bringup"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

BOX = {
    "schema": "vessel/1", "name": "box", "description": "test barge", "source": "closed forms",
    "environment": {"water_density_kg_m3": 1025.0, "gravity_m_s2": 9.81, "water_depth_m": float("inf")},
    "hull": {"box": {"length_m": 100.0, "breadth_m": 20.0, "depth_m": 10.0, "bilge_radius_m": 0.0}},
    "loading": {"draft_m": 5.0, "cog_m": [50.0, 0.0, 6.0], "radii_of_gyration_m": [7.0, 25.0, 25.0]},
    "points": {"bow": [100.0, 0.0, 10.0], "port_stern": [0.0, 10.0, 10.0]},
    "hydrodynamics": {"omega_rad_s": {"min": 0.2, "max": 1.6, "n": 8}, "wave_directions_deg": [0, 90, 180],
                      "panel_size_m": 4.0},
}


@pytest.fixture
def box_doc():
    """A fresh, valid box-barge vessel document (dict) to modify."""
    return copy.deepcopy(BOX)


@pytest.fixture
def write_vessel(tmp_path):
    """Write a vessel document to a YAML file and return its path."""
    def _write(doc, name="vessel.yaml"):
        p = tmp_path / name
        p.write_text(yaml.safe_dump(doc, sort_keys=False))
        return p
    return _write


@pytest.fixture
def figures(request):
    """Figures a test measured (probes tried, what was kept, what was lost), for docs/reliability.md.

    ``figures["name"] = value`` in a test; with ``VTWIN_FIGURES_DIR`` set, they are written to
    ``<dir>/<test id>.json`` when the test passes (``scripts/reliability_page.py`` runs the tests so and
    writes the page).  Without it nothing is written."""
    import json
    import os

    rec: dict = {}
    yield rec
    out = os.environ.get("VTWIN_FIGURES_DIR")
    if out and rec:
        rep = getattr(request.node, "rep_call", None)
        if rep is not None and rep.passed:
            name = request.node.nodeid.split("::", 1)[1].replace("/", "_")
            Path(out).mkdir(parents=True, exist_ok=True)
            (Path(out) / f"{name}.json").write_text(json.dumps({"test": request.node.nodeid, **rec}, indent=1,
                                                                default=str))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if rep.when == "call":
        item.rep_call = rep
