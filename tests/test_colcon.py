"""`colcon build` builds the six packages (for users with a full ROS 2 install) with their entry points,
launch file, configuration and the core's data files."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("colcon") is None, reason="colcon is in requirements.lock; not on PATH here")
@pytest.mark.slow  # 9 s: a colcon build of the six packages
def test_colcon_build(tmp_path):
    r = subprocess.run(["colcon", "--log-base", str(tmp_path / "log"), "build", "--base-paths", str(ROOT / "ros_ws/src"),
                        "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "6 packages finished" in r.stdout, r.stdout[-2000:]
    inst = tmp_path / "install"
    for exe in ("vessel_sim", "recorder", "replay"):
        assert (inst / "vessel_sim/lib/vessel_sim" / exe).exists(), exe
    assert (inst / "vtwin_viewer/lib/vtwin_viewer/viewer").exists()
    assert (inst / "vtwin_bringup/lib/vtwin_bringup/vtwin").exists()
    assert (inst / "motion_monitor/lib/motion_monitor/motion_monitor").exists()
    share = inst / "vessel_sim/share/vessel_sim"
    for f in ("config/fastdds_localhost.xml", "config/vessel_sim.yaml", "config/motion_monitor.yaml", "package.xml"):
        assert (share / f).exists(), f
    launch = inst / "vtwin_bringup/share/vtwin_bringup/launch/vtwin.launch.py"
    ast.parse(launch.read_text())  # the launch file is valid Python
    site = inst / f"vtwin/lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages/vtwin"
    assert list((site / "data/hydrodb").glob("wtiv-*.nc")), "shipped databases missing from the install"
    assert (site / "data/criteria/default.yaml").exists()
    # the core's layer subpackages and the effect modules the library finds by name
    for f in ("base/errors.py", "dynamics/response.py", "diagnosis/effects/gm_error.py", "pages/validation.py"):
        assert (site / f).exists(), f
    assert (inst / f"vtwin_recording/lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages/"
            "vtwin_recording/bag.py").exists()
    # nothing was written into the source tree
    assert not list((ROOT / "ros_ws/src").glob("*/*.egg-info")) and not (ROOT / "ros_ws/src/vtwin/build").exists()
