"""The recording/1 topic schema is one table (vtwin_recording.topics.SCHEMA) that every adapter reads (issue 15)."""

import ast
from pathlib import Path

import pytest
from vtwin_recording import topics as T

ROOT = Path(__file__).resolve().parents[1]


def _is_topic(s: str) -> bool:
    """A schema topic name, or a regular expression of one (a recorder filter)."""
    if not s.startswith(("/", "^/")):
        return False
    return T.classify(s.strip("^$").replace("[^/]+", "x").replace("\\", "")) is not None


@pytest.mark.parametrize("entry", T.SCHEMA, ids=lambda e: e.key)
def test_every_entry_is_recognised_from_its_name(entry):
    name = "P1_main_crane_rest" if entry.named else None
    topic = entry.topic(name)
    assert T.classify(topic) == (entry, name or "")
    assert T.classify(topic + "/extra") is None and T.classify("/x" + topic) is None


def test_the_reader_and_the_nodes_take_types_and_durability_from_the_schema():
    from vtwin_recording.recording import _expected_type

    for e in T.SCHEMA:
        topic = e.topic("a" if e.named else None)
        assert _expected_type(topic) == (e.msg_type if e.recorded else None), e.key
    assert set(T.LATCHED_TOPICS) == {T.DESCRIPTION, T.TRIAL}
    assert _expected_type("/not/in/the/schema") is None
    # the recorder's default filter is the schema's
    import re

    from vessel_sim.recorder_node import SCHEMA_TOPICS

    for e in T.SCHEMA:
        topic = e.topic("a" if e.named else None)
        assert sum(bool(re.search(p, topic)) for p in SCHEMA_TOPICS) == 1, topic


def test_no_topic_name_is_typed_outside_the_schema():
    # a topic name as a string constant anywhere in the adapters (not in a docstring or a sentence)
    found = []
    for pkg in ("vtwin_recording", "vessel_sim", "motion_monitor", "vtwin_viewer", "vtwin_bringup"):
        for f in (ROOT / "ros_ws/src" / pkg / pkg).glob("*.py"):
            if f.name == "topics.py":
                continue
            for n in ast.walk(ast.parse(f.read_text())):
                if isinstance(n, ast.Constant) and isinstance(n.value, str) and _is_topic(n.value):
                    found.append(f"{f.name}:{n.lineno}: {n.value}")
    assert found == []


def test_worked_example_a_new_topic_is_one_entry(monkeypatch):
    # the acceptance: a new topic of recording/1 is one entry of the schema.  Here an anemometer
    # per point (a PointStamped wind vector, already a layout the codec has): the reader's type check,
    # the recorder's filter and the monitor's discovery (classify) know it with nothing else changed
    import re

    from vtwin_recording.recording import _expected_type

    wind = T.Topic("wind", "/vessel/points/{name}/wind", "geometry_msgs/msg/PointStamped",
                   what="apparent wind at a named point")
    monkeypatch.setattr(T, "SCHEMA", T.SCHEMA + (wind,))
    topic = wind.topic("mast_top")
    assert T.classify(topic) == (wind, "mast_top")
    assert _expected_type(topic) == "geometry_msgs/msg/PointStamped"
    assert re.search(wind.regex, topic) and not re.search(wind.regex, T.point_imu("mast_top"))
    assert wind.stream("mast_top") == "wind/mast_top"
