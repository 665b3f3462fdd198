"""The example missions are loaded on first start, once: restarts add nothing twice."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from api_samples import small_mission
from api_server import start_server


@pytest.mark.slow
def test_examples_are_loaded_once_and_deletions_stick(tmp_path: Path) -> None:
    examples = tmp_path / "examples"
    examples.mkdir()
    for name in ("alpha", "bravo"):
        text = json.dumps(small_mission(f"example {name}"))
        (examples / f"{name}.mission.json").write_text(text)
    (examples / "broken.mission.json").write_text("{not json")
    env = {"WEED_EXAMPLES_DIR": str(examples)}
    data = tmp_path / "data"

    srv = start_server(data, env)
    try:
        with srv.client() as c:
            listed = {m["id"]: m["name"] for m in c.get("/api/missions").json()}
            assert listed == {"alpha": "example alpha", "bravo": "example bravo"}
            assert c.delete("/api/missions/bravo").status_code == 200
    finally:
        srv.stop()
    assert "broken.mission.json" in srv.log()

    (examples / "charlie.mission.json").write_text(json.dumps(small_mission("example charlie")))
    srv = start_server(data, env)
    try:
        with srv.client() as c:
            listed = {m["id"]: m["name"] for m in c.get("/api/missions").json()}
    finally:
        srv.stop()
    assert listed == {"alpha": "example alpha", "charlie": "example charlie"}
