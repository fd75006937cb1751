"""The main job (./vtwin = vtwin report wtiv) runs on the shipped database and writes its report."""

import json

import pytest

from vtwin.cli import main


@pytest.mark.slow  # fast tier < 3 min: a BEM solve, a fit or a process of several s
def test_default_report(tmp_path, capsys):
    assert main(["report", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = tmp_path / "wtiv"
    for f in ("report.md", "report.json", "gz.png", "rao.png"):
        assert (d / f).stat().st_size > 1000, f
    md = (d / "report.md").read_text()
    assert "| 135 | roll_deg |" in md and "P5_helideck" in md
    data = json.loads((d / "report.json").read_text())
    assert set(data["responses"]) == {"90", "135", "180"}
    # the report's numbers are the model's: roll period printed equals the JSON value
    assert f"| roll | {out['natural_periods_s']['roll']:.2f} s |" in md
