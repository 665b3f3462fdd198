"""Missions over HTTP: create, read, list, save with If-Match, revisions, restore, delete."""

from __future__ import annotations

import httpx
from api_samples import small_mission


def _create(client: httpx.Client, name: str = "crud") -> httpx.Response:
    r = client.post("/api/missions", json=small_mission(name))
    assert r.status_code == 201, r.text
    return r


def test_create_returns_the_mission_with_checks_and_an_etag(client: httpx.Client) -> None:
    r = _create(client, "created")
    body = r.json()
    assert body["revision"] == 1
    assert r.headers["etag"] == f'"{body["id"]}-1"'
    assert body["mission"]["name"] == "created"
    assert body["mission"]["routes"][0]["waypoints"][0]["lat"] == 51.18
    assert "warnings" in body["checks"]
    assert "estimate" in body


def test_get_and_list_show_what_was_saved(client: httpx.Client) -> None:
    ident = _create(client, "listed").json()["id"]
    r = client.get(f"/api/missions/{ident}")
    assert r.status_code == 200
    assert r.headers["etag"] == f'"{ident}-1"'
    assert r.json()["mission"]["name"] == "listed"
    rows = {m["id"]: m for m in client.get("/api/missions").json()}
    assert rows[ident]["name"] == "listed"
    assert rows[ident]["route_count"] == 1
    assert rows[ident]["waypoint_count"] == 3
    assert rows[ident]["revision"] == 1
    assert rows[ident]["updated_at"]


def test_save_with_the_current_etag_makes_a_new_revision(client: httpx.Client) -> None:
    r = _create(client)
    ident, tag = r.json()["id"], r.headers["etag"]
    r2 = client.put(
        f"/api/missions/{ident}", json=small_mission("renamed", n=4), headers={"If-Match": tag}
    )
    assert r2.status_code == 200, r2.text
    assert r2.json()["revision"] == 2
    assert r2.headers["etag"] == f'"{ident}-2"'
    got = client.get(f"/api/missions/{ident}").json()
    assert got["mission"]["name"] == "renamed"
    assert len(got["mission"]["routes"][0]["waypoints"]) == 4


def test_conflicting_edits_the_second_writer_gets_412(client: httpx.Client) -> None:
    r = _create(client, "shared")
    ident, tag = r.json()["id"], r.headers["etag"]
    alice = client.put(
        f"/api/missions/{ident}", json=small_mission("alice"), headers={"If-Match": tag}
    )
    assert alice.status_code == 200
    bob = client.put(f"/api/missions/{ident}", json=small_mission("bob"), headers={"If-Match": tag})
    assert bob.status_code == 412
    detail = bob.json()["detail"]
    assert detail["current_revision"] == 2
    assert "revision" in detail["message"]
    assert bob.headers["etag"] == f'"{ident}-2"'
    # Alice's edit was not lost.
    assert client.get(f"/api/missions/{ident}").json()["mission"]["name"] == "alice"


def test_save_without_if_match_is_428(client: httpx.Client) -> None:
    ident = _create(client).json()["id"]
    r = client.put(f"/api/missions/{ident}", json=small_mission("x"))
    assert r.status_code == 428
    assert "If-Match" in r.json()["detail"]["message"]


def test_if_match_of_another_mission_is_412(client: httpx.Client) -> None:
    a = _create(client).json()["id"]
    b = _create(client)
    r = client.put(
        f"/api/missions/{a}", json=small_mission("x"), headers={"If-Match": b.headers["etag"]}
    )
    assert r.status_code == 412


def test_concurrent_saves_from_one_revision_exactly_one_wins(client: httpx.Client) -> None:
    from concurrent.futures import ThreadPoolExecutor

    r = _create(client, "race")
    ident, tag = r.json()["id"], r.headers["etag"]

    def save(i: int) -> int:
        with httpx.Client(base_url=str(client.base_url), timeout=30) as c:
            resp = c.put(
                f"/api/missions/{ident}", json=small_mission(f"w{i}"), headers={"If-Match": tag}
            )
            return resp.status_code

    with ThreadPoolExecutor(8) as pool:
        codes = sorted(pool.map(save, range(8)))
    assert codes == [200] + [412] * 7
    assert client.get(f"/api/missions/{ident}").json()["revision"] == 2


def test_revisions_are_kept_listed_and_restorable(client: httpx.Client) -> None:
    r = _create(client, "v1")
    ident, tag = r.json()["id"], r.headers["etag"]
    for name in ("v2", "v3"):
        r = client.put(
            f"/api/missions/{ident}", json=small_mission(name), headers={"If-Match": tag}
        )
        tag = r.headers["etag"]
    revs = client.get(f"/api/missions/{ident}/revisions").json()
    assert [(x["revision"], x["name"]) for x in revs] == [(3, "v3"), (2, "v2"), (1, "v1")]
    assert all(x["saved_at"] for x in revs)
    assert client.get(f"/api/missions/{ident}/revisions/1").json()["name"] == "v1"
    restored = client.post(f"/api/missions/{ident}/revisions/1/restore", headers={"If-Match": tag})
    assert restored.status_code == 200, restored.text
    assert restored.json()["revision"] == 4
    assert restored.json()["mission"]["name"] == "v1"
    assert client.get(f"/api/missions/{ident}").json()["mission"]["name"] == "v1"
    # Restoring with the old tag is a stale write.
    stale = client.post(f"/api/missions/{ident}/revisions/2/restore", headers={"If-Match": tag})
    assert stale.status_code == 412
    assert client.post(f"/api/missions/{ident}/revisions/2/restore").status_code == 428
    missing = client.get(f"/api/missions/{ident}/revisions/99")
    assert missing.status_code == 404
    assert "99" in missing.json()["detail"]["message"]


def test_delete_removes_the_mission(client: httpx.Client) -> None:
    r = _create(client)
    ident = r.json()["id"]
    stale = client.delete(f"/api/missions/{ident}", headers={"If-Match": f'"{ident}-7"'})
    assert stale.status_code == 412
    assert client.delete(f"/api/missions/{ident}").status_code == 200
    assert client.get(f"/api/missions/{ident}").status_code == 404
    assert ident not in {m["id"] for m in client.get("/api/missions").json()}
    assert client.delete(f"/api/missions/{ident}").status_code == 404


def test_validate_reports_problems_without_saving(client: httpx.Client) -> None:
    before = len(client.get("/api/missions").json())
    ok = client.post("/api/missions/validate", json=small_mission()).json()
    assert ok["valid"] is True and ok["problems"] == []
    bad = small_mission()
    bad["routes"][0]["waypoints"][1]["lat"] = 123.0
    r = client.post("/api/missions/validate", json=bad)
    assert r.status_code == 200
    body = r.json()
    assert body["valid"] is False
    assert body["problems"][0]["item"] == "routes[0] 'primary' waypoints[1]"
    assert body["problems"][0]["field"] == "lat"
    assert len(client.get("/api/missions").json()) == before


def test_import_native_json_and_export_it_back(client: httpx.Client) -> None:
    import json

    data = json.dumps(small_mission("imported")).encode()
    r = client.post(
        "/api/missions/import",
        files={"file": ("imported.mission.json", data, "application/json")},
    )
    assert r.status_code == 201, r.text
    ident = r.json()["id"]
    assert r.headers["etag"] == f'"{ident}-1"'
    out = client.get(f"/api/missions/{ident}/export", params={"format": "json"})
    assert out.status_code == 200
    assert "attachment" in out.headers["content-disposition"]
    assert 'filename="imported' in out.headers["content-disposition"]
    assert json.loads(out.content)["name"] == "imported"


def test_export_in_an_unknown_format_is_400(client: httpx.Client) -> None:
    ident = _create(client).json()["id"]
    r = client.get(f"/api/missions/{ident}/export", params={"format": "docx"})
    assert r.status_code == 400
    assert "docx" in r.json()["detail"]["message"]


def test_checks_warn_with_a_position_and_the_estimate_has_the_budget(
    client: httpx.Client,
) -> None:
    m = small_mission("close points", n=3, step_deg=0.0001)
    m["routes"][0]["waypoints"][1]["lon"] = m["routes"][0]["waypoints"][0]["lon"] + 2e-6
    body = client.post("/api/missions", json=m).json()
    assert body["checks"]["available"] is True
    warnings = body["checks"]["warnings"]
    assert warnings, body["checks"]
    w = warnings[0]
    assert w["item"].startswith("route 'primary'") and w["message"]
    assert (w["route"], w["waypoint"], w["severity"]) == (0, 1, "warning")
    assert abs(w["lat"] - 51.18) < 0.01 and abs(w["lon"] + 2.03) < 0.01
    assert body["estimate"]["budget_s"] == 600
    assert body["estimate"]["total_time_s"] > 0
    live = client.post("/api/missions/validate", json=m).json()
    assert live["valid"] is True
    assert [x["message"] for x in live["warnings"]] == [x["message"] for x in warnings]


def test_the_example_missions_are_there_on_first_start(client: httpx.Client) -> None:
    from pathlib import Path

    from app.examples import example_id

    files = sorted((Path(__file__).resolve().parents[2] / "missions").glob("*.mission.json"))
    assert len(files) >= 4
    ids = {m["id"] for m in client.get("/api/missions").json()}
    assert {example_id(f) for f in files} <= ids
    for f in files:
        got = client.get(f"/api/missions/{example_id(f)}").json()
        assert got["mission"]["routes"], f.name
