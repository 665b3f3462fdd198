"""Every bad request is a 4xx whose body says what is wrong and where; never a 500."""

from __future__ import annotations

import json
import socket

import httpx
from api_samples import small_mission, with_waypoint_lat
from api_server import Server


def _detail(r: httpx.Response) -> dict[str, object]:
    assert 400 <= r.status_code < 500, (r.status_code, r.text)
    detail = r.json()["detail"]
    assert isinstance(detail, dict) and detail["message"], r.text
    return detail


def test_malformed_json_is_400_saying_so(client: httpx.Client) -> None:
    r = client.post(
        "/api/missions", content=b'{"name": "x", ', headers={"content-type": "application/json"}
    )
    assert r.status_code == 400
    assert "JSON" in str(_detail(r)["message"])


def test_wrong_type_names_the_item_and_field(client: httpx.Client) -> None:
    r = client.post("/api/missions", json=with_waypoint_lat(small_mission(), 2, "north"))
    assert r.status_code == 422
    detail = _detail(r)
    problem = detail["problems"][0]  # type: ignore[index]
    assert problem["item"] == "routes[0] 'primary' waypoints[2]"
    assert problem["field"] == "lat"
    assert "routes[0] 'primary' waypoints[2].lat" in str(detail["message"])


def test_nan_is_refused_with_its_location(client: httpx.Client) -> None:
    text = json.dumps(small_mission()).replace('"lat": 51.18', '"lat": NaN', 1)
    assert "NaN" in text
    r = client.post("/api/missions", content=text, headers={"content-type": "application/json"})
    assert r.status_code == 422
    problems = _detail(r)["problems"]
    assert any(p["field"] == "lat" for p in problems)  # type: ignore[attr-defined]


def test_missing_and_unknown_fields_are_named(client: httpx.Client) -> None:
    m = small_mission()
    del m["origin"]
    m["routes"][0]["colour"] = "red"
    problems = _detail(client.post("/api/missions", json=m))["problems"]
    where = {(p["item"], p["field"]) for p in problems}  # type: ignore[attr-defined]
    assert ("mission", "origin") in where
    assert ("routes[0] 'primary'", "colour") in where


def test_model_rule_violations_come_back_as_problems(client: httpx.Client) -> None:
    m = small_mission()
    m["routes"].append(dict(m["routes"][0]))
    r = client.post("/api/missions", json=m)
    assert r.status_code == 422
    assert "duplicate id" in str(_detail(r)["message"])


def test_a_body_that_is_not_an_object_is_a_4xx(client: httpx.Client) -> None:
    for body in ("[]", '"mission"', "42", "null", ""):
        r = client.post("/api/missions", content=body, headers={"content-type": "application/json"})
        _detail(r)


def test_unknown_ids_are_404(client: httpx.Client) -> None:
    for method, path in (
        ("GET", "/api/missions/nope"),
        ("GET", "/api/missions/nope/revisions"),
        ("GET", "/api/missions/nope/revisions/1"),
        ("GET", "/api/missions/nope/export"),
        ("GET", "/api/missions/nope/runs"),
        ("POST", "/api/missions/nope/runs"),
        ("DELETE", "/api/missions/nope"),
        ("GET", "/api/runs/nope"),
        ("GET", "/api/runs/nope/log.mcap"),
        ("POST", "/api/runs/nope/cancel"),
        ("GET", "/api/runs/..%2f..%2fweed.sqlite3/log.mcap"),
    ):
        r = client.request(method, path)
        assert r.status_code == 404, (method, path, r.status_code)
        message = str(_detail(r)["message"])
        assert "nope" in message or "nope" not in path, (path, message)


def test_put_to_an_unknown_mission_is_404(client: httpx.Client) -> None:
    r = client.put("/api/missions/nope", json=small_mission(), headers={"If-Match": '"nope-1"'})
    assert r.status_code == 404


def test_non_integer_revision_is_422_naming_the_parameter(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission()).json()["id"]
    r = client.get(f"/api/missions/{ident}/revisions/latest")
    assert r.status_code == 422
    assert "revision" in json.dumps(_detail(r))


def test_oversize_body_with_content_length_is_413(client: httpx.Client) -> None:
    limit = client.get("/api/config").json()["limits"]["max_body_bytes"]
    r = client.post(
        "/api/missions/validate",
        content=b" " * (limit + 1),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 413
    assert str(limit) in str(_detail(r)["message"])


def test_oversize_chunked_body_is_cut_off_while_reading(server: Server) -> None:
    """The server answers 413 before the body ends: it never buffers a body past the limit."""
    limit = httpx.get(f"{server.url}/api/config").json()["limits"]["max_body_bytes"]
    host, port = server.url.removeprefix("http://").split(":")
    chunk = b" " * 65536
    with socket.create_connection((host, int(port)), timeout=20) as s:
        s.sendall(
            b"POST /api/missions/validate HTTP/1.1\r\nHost: 127.0.0.1\r\n"
            b"Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
        )
        sent = 0
        try:
            while sent <= limit + len(chunk):
                s.sendall(b"%x\r\n%s\r\n" % (len(chunk), chunk))
                sent += len(chunk)
        except (BrokenPipeError, ConnectionResetError):
            pass
        # The terminating chunk is never sent: only a streaming limit can answer now.
        data = b""
        try:
            while chunk_in := s.recv(65536):
                data += chunk_in
                if b"\r\n\r\n" in data and b"}}" in data:
                    break
        except ConnectionResetError:
            pass
    assert data.startswith(b"HTTP/1.1 413"), data[:200]
    assert b"too large" in data


def test_oversize_upload_is_413(client: httpx.Client) -> None:
    limit = client.get("/api/config").json()["limits"]["max_mission_upload_bytes"]
    r = client.post(
        "/api/missions/import",
        files={"file": ("big.mission.json", b" " * (limit + 10), "application/json")},
    )
    assert r.status_code == 413


def test_import_without_a_file_is_422_naming_the_field(client: httpx.Client) -> None:
    r = client.post("/api/missions/import", files={"other": (None, "x")})
    assert r.status_code == 422
    assert "file" in json.dumps(_detail(r))


def test_import_that_is_not_multipart_is_415(client: httpx.Client) -> None:
    r = client.post("/api/missions/import", data={"file": "x"})
    assert r.status_code == 415
    assert "multipart" in str(_detail(r)["message"])


def test_uploads_leave_nothing_behind_in_the_data_folder(server: Server) -> None:
    with server.client() as c:
        c.post("/api/missions/import", files={"file": ("x.mission.json", b"{", "text/plain")})
    assert list((server.data_dir / "tmp").glob("*.part")) == []


def test_import_of_a_broken_file_names_the_file(client: httpx.Client) -> None:
    r = client.post(
        "/api/missions/import",
        files={"file": ("broken.mission.json", b'{"routes": [', "application/json")},
    )
    detail = _detail(r)
    assert "broken.mission.json" in str(detail["message"])
    assert detail["problems"][0]["file"] == "broken.mission.json"  # type: ignore[index]


def test_import_of_an_invalid_mission_names_item_and_field(client: httpx.Client) -> None:
    data = json.dumps(with_waypoint_lat(small_mission(), 1, 95.0)).encode()
    r = client.post(
        "/api/missions/import", files={"file": ("bad.mission.json", data, "application/json")}
    )
    assert r.status_code == 422
    p = _detail(r)["problems"][0]  # type: ignore[index]
    assert p["file"] == "bad.mission.json"
    assert p["item"] == "routes[0] 'primary' waypoints[1]"
    assert p["field"] == "lat"


def test_run_request_with_a_bad_seed_is_422(client: httpx.Client) -> None:
    ident = client.post("/api/missions", json=small_mission()).json()["id"]
    for body in ({"seed": "abc"}, {"seed": -1}, {"seed": 1.5}, {"speed": 3}):
        r = client.post(f"/api/missions/{ident}/runs", json=body)
        assert r.status_code == 422, body
        _detail(r)


def test_an_upload_named_like_a_path_writes_nothing_outside_the_data_folder(
    server: Server, client: httpx.Client
) -> None:
    data = json.dumps(small_mission("sneaky")).encode()
    before = {p for p in server.data_dir.parent.iterdir()}
    for name in ("../../outside.mission.json", "/etc/cron.d/x.mission.json", "..\\..\\x.json"):
        r = client.post("/api/missions/import", files={"file": (name, data)})
        assert r.status_code == 201, r.text
        out = client.get(f"/api/missions/{r.json()['id']}/export", params={"format": "json"})
        disposition = out.headers["content-disposition"]
        assert "/" not in disposition and "\\" not in disposition and ".." not in disposition
    assert {p for p in server.data_dir.parent.iterdir()} == before
    assert not (server.data_dir.parent / "outside.mission.json").exists()


def _degenerate_mission() -> dict[str, object]:
    """A mission whose obstacle's corners are 1e-165 degrees apart (schemathesis found it)."""
    tiny = [(1e-165, 2e-165), (2e-165, 1e-165), (0.0, 1e-165)]
    return {
        "origin": {"lat": 2e-05, "lon": 1e-165},
        "routes": [
            {"id": "p", "waypoints": [{"lat": 0.0, "lon": 0.0}, {"lat": 2e-165, "lon": 3e-165}]}
        ],
        "obstacles": [{"id": "o", "points": [{"lat": a, "lon": b} for a, b in tiny]}],
    }


def test_a_polygon_below_the_position_resolution_is_refused_naming_it(
    client: httpx.Client,
) -> None:
    r = client.post("/api/missions", json=_degenerate_mission())
    assert r.status_code == 422, r.text
    saved = _detail(r)["problems"]
    r = client.post("/api/missions/validate", json=_degenerate_mission())
    assert r.status_code == 200, r.text
    assert r.json()["valid"] is False
    for problems in (saved, r.json()["problems"]):
        assert any(
            p["item"] == "obstacles[0] 'o'" and "3 distinct points" in p["message"]
            for p in problems  # type: ignore[attr-defined]
        ), problems


def test_a_seq_beyond_64_bits_is_422_naming_the_parameter(client: httpx.Client) -> None:
    r = client.get("/api/campaigns/anything/runs", params={"after": 2**63})
    assert r.status_code == 422, r.text
    assert "after" in str(_detail(r)["message"])
