"""The limit scans refuse hostile documents and never a mission the model accepts."""

from __future__ import annotations

from pathlib import Path

import pytest

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import FORMATS, load_mission, write_mission
from weed_core.mission.formats._readlimits import (
    ReadLimits,
    scan,
    scan_json,
    scan_xml,
)

MISSIONS = sorted((Path(__file__).resolve().parents[2] / "missions").glob("*.mission.json"))
TIGHT = ReadLimits(max_depth=6, max_container_items=5, max_json_values=50, max_xml_elements=20)


@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.name)
def test_every_example_in_every_format_passes_the_scans(path: Path) -> None:
    mission = load_mission(path)
    for name in FORMATS:
        scan(write_mission(mission, name).data, name, f"x.{name}")  # raises if refused


def test_json_counts_ignore_brackets_and_commas_inside_strings() -> None:
    text = b'{"name": "a, [b], {c}, \\"d,[", "list": [1, 2, 3]}'
    scan_json(text, "s.json", TIGHT)


def test_json_largest_container_is_found_at_any_depth() -> None:
    scan_json(b'{"a": [[1, 2, 3, 4, 5]]}', "ok.json", TIGHT)
    with pytest.raises(MissionError, match="holds 6 members; the limit is 5"):
        scan_json(b'{"a": [[1, 2], {"b": [1, 2, 3, 4, 5, 6]}]}', "big.json", TIGHT)


def test_json_depth_and_values() -> None:
    with pytest.raises(MissionError, match="nested too deeply: 7 levels"):
        scan_json(b"[" * 7 + b"]" * 7, "deep.json", TIGHT)
    with pytest.raises(MissionError, match="more than 50 values"):
        scan_json(b"[" + b",".join([b"[1,1,1]"] * 20) + b"]", "many.json", TIGHT)


def test_xml_elements_are_counted_with_and_without_comments() -> None:
    body = b"<gpx>" + b"<wpt/>" * 25 + b"</gpx>"
    with pytest.raises(MissionError, match="more than 20 XML elements"):
        scan_xml(body, "fast.gpx", TIGHT)  # no "<!": counted without a parser
    with pytest.raises(MissionError, match="more than 20 XML elements"):
        scan_xml(b"<!-- a < b -->" + body, "slow.gpx", TIGHT)  # the expat path
    scan_xml(b"<gpx><!-- <<<<<<<<<<<<<<<<<<<<<<<<<<<< --><wpt/></gpx>", "c.gpx", TIGHT)


def test_xml_entities_are_refused_before_expansion() -> None:
    laughs = b'<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaa">]><l>&a;</l>'
    with pytest.raises(MissionError, match="DTD is refused"):
        scan_xml(laughs, "laughs.kml")
