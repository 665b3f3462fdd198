"""The committed JSON Schema matches the model, and validates what the writer writes."""

from __future__ import annotations

import json

import jsonschema
from mission_samples import rich_mission

from weed_core.mission.formats import write_mission
from weed_core.mission.schema import SCHEMA_PATH, mission_schema, schema_text


def test_committed_schema_is_up_to_date() -> None:
    assert SCHEMA_PATH.read_text(encoding="utf-8") == schema_text(), (
        "weed_core/schemas/mission.schema.json is stale: run `weed mission schema --write`"
    )


def test_schema_accepts_a_written_mission_and_rejects_a_bad_one() -> None:
    schema = mission_schema()
    validator = jsonschema.Draft202012Validator(schema)
    doc = json.loads(write_mission(rich_mission(), "json").data)
    assert list(validator.iter_errors(doc)) == []
    doc["routes"][0]["waypoints"][0]["lat"] = 95
    assert list(validator.iter_errors(doc)), "the schema must carry the latitude range"
