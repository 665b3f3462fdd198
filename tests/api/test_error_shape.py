"""Issue 12 cases 3, 7 and 8: one error shape, no bare exception names, 405s, health stays up.

Case 7 is checked on the functions that word the errors (a MemoryError cannot be provoked on
demand over HTTP) and over HTTP for every kind of refusal the service answers; case 3 by
polling ``/api/health`` while a large mission is being validated, and counting the answers
that came back before the upload's did (the latency figures are bench/bench_hostile.py's).
"""

from __future__ import annotations

import json
import threading

import httpx
from api_samples import small_mission
from api_server import Server

from app.errors import describe, unexpected_response


def test_an_unexpected_error_names_no_exception_and_no_path() -> None:
    secret = FileNotFoundError(2, "No such file", "/srv/weed/data/runs/abc.mcap")
    response = unexpected_response("GET", "/api/runs/abc", secret)
    body = json.loads(bytes(response.body))
    assert response.status_code == 500
    message = body["detail"]["message"]
    assert "FileNotFoundError" not in message and "/srv" not in message
    assert body["detail"]["incident"] in message


def test_memory_error_is_told_in_words() -> None:
    response = unexpected_response("POST", "/api/runs/import", MemoryError())
    body = json.loads(bytes(response.body))
    assert response.status_code == 413
    assert "MemoryError" not in body["detail"]["message"]
    assert "more memory than the server" in body["detail"]["message"]
    assert describe(MemoryError()) == "it needs more memory than the server allows"
    assert "Error" not in describe(ValueError())
    assert describe(ValueError("bad chunk 3")) == "bad chunk 3"


def _assert_error_shape(r: httpx.Response) -> dict[str, object]:
    assert 400 <= r.status_code < 500, (r.status_code, r.text[:200])
    assert r.headers["content-type"].startswith("application/json")
    detail = r.json()["detail"]
    assert isinstance(detail, dict) and isinstance(detail["message"], str)
    for name in ("Error:", "Exception", "Traceback", "/tmp/", "/work/"):
        assert name not in r.text, (name, r.text[:300])
    return detail


def test_every_kind_of_refusal_has_the_one_shape(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("shape")).json()["id"]
    answers = [
        client.get("/api/missions/nope"),
        client.get(f"/api/missions/{ident}/revisions/abc"),
        client.get(f"/api/missions/{ident}/revisions/{10**30}"),
        client.put(f"/api/missions/{ident}", json=small_mission()),
        client.put(f"/api/missions/{ident}", json=small_mission(), headers={"If-Match": '"x-1"'}),
        client.post("/api/missions", content=b"{", headers={"content-type": "application/json"}),
        client.post("/api/missions", json={"seed": False}),
        client.post(f"/api/missions/{ident}/runs", json={"seed": False}),
        client.post(f"/api/missions/{ident}/runs", json={"seed": 1.5}),
        client.get(f"/api/missions/{ident}/export", params={"format": "docx"}),
        client.post("/api/missions/import", files={"file": ("x.gpx", b"<gpx><unclosed>")}),
        # Run-log import errors (server paths in them) belong to the robotlogs work.
        client.delete("/api/health"),
        client.get("/api/no/such/thing"),
    ]
    statuses = [r.status_code for r in answers]
    assert statuses[:4] == [404, 422, 422, 428]
    assert statuses[4] == 412
    for r in answers:
        _assert_error_shape(r)


def test_booleans_are_not_numbers(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission("strict")).json()["id"]
    r = client.post(f"/api/missions/{ident}/runs", json={"seed": False})
    assert r.status_code == 422
    assert r.json()["detail"]["problems"][0]["field"] == "seed"
    mission = small_mission("strict")
    mission["routes"][0]["waypoints"][1]["lat"] = True
    r = client.post("/api/missions", json=mission)
    assert r.status_code == 422
    problem = r.json()["detail"]["problems"][0]
    assert (problem["item"], problem["field"]) == ("routes[0] 'primary' waypoints[1]", "lat")
    mission["routes"][0]["waypoints"][1]["lat"] = "51.18"
    assert client.post("/api/missions", json=mission).status_code == 422


def test_wrong_methods_on_api_paths_are_405_with_allow(client: httpx.Client) -> None:
    cases = {
        ("DELETE", "/api/health"): "GET",
        ("PUT", "/api/missions"): "GET, POST",
        ("PATCH", "/api/missions/abc"): "GET, PUT, DELETE",
        ("PUT", "/api/runs/import"): "POST",
        # Literal paths that a templated sibling took for an id (404 "no mission 'import'").
        ("GET", "/api/missions/import"): "POST",
        ("DELETE", "/api/missions/validate"): "POST",
        ("GET", "/api/runs/import"): "POST",
        ("DELETE", "/api/runs/abc/log.mcap"): "GET",
    }
    for (method, path), allow in cases.items():
        r = client.request(method, path)
        assert r.status_code == 405, (method, path, r.status_code)
        assert r.headers["allow"] == allow, (method, path)
        assert f"use {allow}" in _assert_error_shape(r)["message"]  # type: ignore[operator]


def test_health_answers_while_a_large_mission_is_validated(server: Server) -> None:
    mission = small_mission("many obstacles")
    mission["obstacles"] = [
        {
            "id": f"o{i}",
            "points": [
                {"lat": 51.181 + (i // 60) * 2e-4 + dy, "lon": -2.03 + (i % 60) * 2e-4 + dx}
                for dx, dy in ((0, 0), (1e-4, 0), (1e-4, 1e-4), (0, 1e-4))
            ],
        }
        for i in range(3000)
    ]
    done = threading.Event()
    result: dict[str, int] = {}

    def upload() -> None:
        with server.client() as c:
            result["status"] = c.post("/api/missions", json=mission).status_code
        done.set()

    health_during = 0
    worker = threading.Thread(target=upload)
    with server.client() as c:
        worker.start()
        while not done.is_set():
            assert c.get("/api/health").status_code == 200
            if not done.is_set():
                health_during += 1
    worker.join()
    assert result["status"] == 201
    # Validation on the event loop answered no health check until it was over.
    assert health_during >= 3
