"""Issue 12 case 5: what the service accepts it can take back: read, saved, exported, imported.

The server runs with small limits in the proportions the settings insist on (body at least
2.5 times the stored-mission limit, import at least 5 times), so a mission at the limit is
a few thousand waypoints rather than thirty thousand.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from api_samples import small_mission
from api_server import Server, serving, start_server

from weed_core.mission import Mission
from weed_core.mission.formats import FORMATS, write_mission

MISSION_LIMIT = 200_000
ENV = {
    "WEED_MAX_MISSION_JSON_BYTES": str(MISSION_LIMIT),
    "WEED_MAX_BODY_BYTES": str(5 * MISSION_LIMIT // 2),
    "WEED_MAX_MISSION_UPLOAD_BYTES": str(5 * MISSION_LIMIT),
    "WEED_LOAD_EXAMPLES": "false",
}


@pytest.fixture(scope="module")
def small_limits(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server whose stored missions are capped at 200 kB."""
    yield from serving(tmp_path_factory.mktemp("sizes") / "data", ENV)


def _stored_size(mission: dict[str, Any]) -> int:
    canonical = Mission.model_validate(mission).model_dump(mode="json")
    return len(json.dumps(canonical, separators=(",", ":")).encode())


def _largest_mission() -> dict[str, Any]:
    """The mission of most waypoints whose stored JSON is still within the limit."""
    low, high = 2, 10_000
    while low < high:
        mid = (low + high + 1) // 2
        if _stored_size(small_mission("big", mid, 1e-6)) <= MISSION_LIMIT:
            low = mid
        else:
            high = mid - 1
    return small_mission("big", low, 1e-6)


def test_a_mission_at_the_limit_round_trips_through_every_format(small_limits: Server) -> None:
    mission = _largest_mission()
    assert MISSION_LIMIT - 200 < _stored_size(mission) <= MISSION_LIMIT
    with small_limits.client() as c:
        created = c.post("/api/missions", json=mission)
        assert created.status_code == 201, created.text[:300]
        ident, tag = created.json()["id"], created.headers["etag"]
        got = c.get(f"/api/missions/{ident}")
        assert got.status_code == 200
        # Saved back as read, and indented the way the JSON export writes it.
        stored = got.json()["mission"]
        for body in (json.dumps(stored), json.dumps(stored, indent=2)):
            r = c.put(
                f"/api/missions/{ident}",
                content=body,
                headers={"If-Match": tag, "content-type": "application/json"},
            )
            assert r.status_code == 200, r.text[:300]
            tag = r.headers["etag"]
        for fmt in FORMATS:
            exported = c.get(f"/api/missions/{ident}/export", params={"format": fmt})
            assert exported.status_code == 200, fmt
            assert len(exported.content) <= 5 * MISSION_LIMIT, fmt
            name = "again" + FORMATS[fmt].extensions[0]
            back = c.post("/api/missions/import", files={"file": (name, exported.content)})
            assert back.status_code == 201, (fmt, back.text[:300])


def test_a_mission_over_the_limit_is_refused_at_the_door(small_limits: Server) -> None:
    mission = _largest_mission()
    n = len(mission["routes"][0]["waypoints"])
    over = small_mission("too big", n + 20, 1e-6)
    with small_limits.client() as c:
        before = c.get("/api/missions").json()
        r = c.post("/api/missions", json=over)
        assert r.status_code == 413, r.text[:300]
        detail = r.json()["detail"]
        assert f"the limit is {MISSION_LIMIT} bytes" in detail["message"]
        assert detail["limit"] == MISSION_LIMIT
        assert detail["size"] > MISSION_LIMIT
        # The same mission as a file (under the upload limit) is refused the same way.
        data = write_mission(Mission.model_validate(over), "json").data
        assert len(data) < 5 * MISSION_LIMIT
        r = c.post("/api/missions/import", files={"file": ("big.mission.json", data)})
        assert r.status_code == 413
        assert f"the limit is {MISSION_LIMIT} bytes" in r.json()["detail"]["message"]
        assert c.get("/api/missions").json() == before


def test_saving_a_mission_past_the_limit_keeps_the_stored_one(small_limits: Server) -> None:
    with small_limits.client() as c:
        created = c.post("/api/missions", json=small_mission("grows"))
        ident, tag = created.json()["id"], created.headers["etag"]
        n = len(_largest_mission()["routes"][0]["waypoints"])
        r = c.put(
            f"/api/missions/{ident}",
            json=small_mission("grows", n + 20, 1e-6),
            headers={"If-Match": tag},
        )
        assert r.status_code == 413
        kept = c.get(f"/api/missions/{ident}")
        assert kept.json()["revision"] == 1
        assert len(kept.json()["mission"]["routes"][0]["waypoints"]) == 3


def test_restoring_a_revision_over_a_lowered_limit_is_refused(
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    """A revision saved under a larger limit is not brought back past today's one."""
    data = tmp_path_factory.mktemp("lowered") / "data"
    larger = {
        **ENV,
        "WEED_MAX_MISSION_JSON_BYTES": str(2 * MISSION_LIMIT),
        "WEED_MAX_BODY_BYTES": str(5 * MISSION_LIMIT),
        "WEED_MAX_MISSION_UPLOAD_BYTES": str(10 * MISSION_LIMIT),
    }
    n = len(_largest_mission()["routes"][0]["waypoints"])
    big = small_mission("was allowed", n + 20, 1e-6)
    assert MISSION_LIMIT < _stored_size(big) <= 2 * MISSION_LIMIT
    srv = start_server(data, larger)
    try:
        with srv.client() as c:
            created = c.post("/api/missions", json=big)
            assert created.status_code == 201, created.text[:300]
            ident = created.json()["id"]
            saved = c.put(
                f"/api/missions/{ident}",
                json=small_mission("small now"),
                headers={"If-Match": created.headers["etag"]},
            )
            assert saved.status_code == 200
    finally:
        srv.stop()
    srv = start_server(data, ENV)  # the same data, the limit lowered
    try:
        with srv.client() as c:
            tag = c.get(f"/api/missions/{ident}").headers["etag"]
            r = c.post(f"/api/missions/{ident}/revisions/1/restore", headers={"If-Match": tag})
            assert r.status_code == 413, r.text[:300]
            detail = r.json()["detail"]
            assert f"the limit is {MISSION_LIMIT} bytes" in detail["message"]
            assert detail["size"] > MISSION_LIMIT
            kept = c.get(f"/api/missions/{ident}").json()
            assert (kept["revision"], kept["mission"]["name"]) == (2, "small now")
            # A revision within the limit is still restored.
            r = c.post(f"/api/missions/{ident}/revisions/2/restore", headers={"If-Match": tag})
            assert r.status_code == 200 and r.json()["revision"] == 3
    finally:
        srv.stop()


def test_settings_refuse_limits_that_could_not_round_trip() -> None:
    from pydantic import ValidationError

    from app.settings import Settings

    with pytest.raises(ValidationError, match=r"at least 2\.5 times"):
        Settings(max_mission_json_bytes=4_000_000, max_body_bytes=8_000_000)
    with pytest.raises(ValidationError, match="at least 5 times"):
        Settings(max_mission_json_bytes=3_000_000, max_mission_upload_bytes=12_000_000)
    defaults = Settings()
    assert defaults.max_mission_upload_bytes >= 5 * defaults.max_mission_json_bytes


def test_config_tells_the_browser_the_stored_mission_limit(small_limits: Server) -> None:
    limits = httpx.get(f"{small_limits.url}/api/config").json()["limits"]
    assert limits["max_mission_json_bytes"] == MISSION_LIMIT
