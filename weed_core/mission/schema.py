"""The JSON Schema of the native mission format, generated from the model.

The committed copy lives in ``weed_core/schemas/mission.schema.json`` so editors and other tools
can validate mission files without Python; ``weed mission schema --write`` (or
``python -m weed_core.mission.schema``) regenerates it, and a test fails when it is stale.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from weed_core.mission.model import FORMAT_VERSION, Mission

SCHEMA_PATH = Path(__file__).resolve().parent.parent / "schemas" / "mission.schema.json"
SCHEMA_ID = "https://weed-robot.example/schemas/mission.schema.json"


def mission_schema() -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of a version-:data:`FORMAT_VERSION` mission."""
    schema = Mission.model_json_schema(mode="validation")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": f"weed mission, format version {FORMAT_VERSION}",
        **schema,
    }


def schema_text() -> str:
    """Return the schema as the committed file holds it."""
    return json.dumps(mission_schema(), indent=2, sort_keys=True) + "\n"


def write_schema(path: Path = SCHEMA_PATH) -> Path:
    """Write the schema file; return its path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(schema_text(), encoding="utf-8")
    return path


if __name__ == "__main__":
    print(write_schema())
    sys.exit(0)
