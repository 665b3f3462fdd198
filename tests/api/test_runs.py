"""Runs with the real simulator over HTTP: life cycle, MCAP download, map and plot views, log
upload (our own log, a foreign foxglove-sdk log, a GPS-only log, a broken file)."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import httpx
import pytest
from api_samples import small_mission
from api_server import Server
from api_wait import start_run, wait_run
from mcap.reader import make_reader

LAT0, LON0 = 51.18, -2.03


@pytest.fixture(scope="module")
def finished(server: Server) -> dict[str, Any]:
    """A short mission simulated to the end: 3 waypoints 14 m apart with a scan."""
    m = small_mission("short run", n=3, step_deg=0.0002)
    m["routes"][0]["waypoints"][1]["scan"] = {"sweep_deg": 90, "rate_deg_s": 90}
    with server.client() as c:
        mid = c.post("/api/missions", json=m).json()["id"]
        return wait_run(c, start_run(c, mid, seed=3), timeout_s=60)


def test_a_simulated_run_completes_with_its_summary(finished: dict[str, Any]) -> None:
    assert finished["status"] == "completed", finished
    summary = finished["summary"]
    assert summary["status"] == "completed"
    assert summary["waypoints_reached"] == {"primary": 3}
    assert 20 < summary["distance_m"] < 40
    assert finished["progress"] == 1.0
    assert finished["sim_time_s"] == pytest.approx(summary["sim_time_s"])
    assert finished["seed"] == 3


def test_the_mcap_download_reads_back_with_the_mcap_library(
    client: httpx.Client, finished: dict[str, Any]
) -> None:
    r = client.get(f"/api/runs/{finished['id']}/log.mcap")
    assert r.status_code == 200
    assert "attachment" in r.headers["content-disposition"]
    reader = make_reader(io.BytesIO(r.content))
    summary = reader.get_summary()
    assert summary is not None
    schemas = {s.name for s in summary.schemas.values()}
    assert {"foxglove.PoseInFrame", "foxglove.LocationFix", "foxglove.Log"} <= schemas
    logs = [
        json.loads(msg.data)
        for _, channel, msg in reader.iter_messages()
        if summary.schemas[channel.schema_id].name == "foxglove.Log"
    ]
    assert any("mission" in str(entry.get("message", "")).lower() for entry in logs)


def test_trajectory_is_geojson_with_track_routes_and_events(
    client: httpx.Client, finished: dict[str, Any]
) -> None:
    fc = client.get(f"/api/runs/{finished['id']}/trajectory").json()
    assert fc["type"] == "FeatureCollection"
    by_role: dict[str, list[dict[str, Any]]] = {}
    for f in fc["features"]:
        by_role.setdefault(f["properties"]["role"], []).append(f)
    track = by_role["track"][0]
    assert track["geometry"]["type"] == "LineString"
    coords = track["geometry"]["coordinates"]
    # simplified: far fewer vertices than samples, and it starts at the origin (lon, lat order)
    assert 2 <= len(coords) < track["properties"]["points_original"]
    assert coords[0][0] == pytest.approx(LON0, abs=1e-4)
    assert coords[0][1] == pytest.approx(LAT0, abs=1e-4)
    route = by_role["route"][0]
    assert route["properties"]["priority"] == 0
    assert len(route["geometry"]["coordinates"]) == 3
    kinds = {f["properties"]["kind"] for f in by_role["event"]}
    assert {"mission_start", "scan_start", "mission_end"} <= kinds
    for f in by_role["event"]:
        assert f["geometry"]["type"] == "Point"
        assert f["properties"]["t_s"] >= 0
        assert f["properties"]["message"]


def test_series_and_track_are_decimated_arrays(
    client: httpx.Client, finished: dict[str, Any]
) -> None:
    s = client.get(f"/api/runs/{finished['id']}/series", params={"max_points": 50}).json()
    n = len(s["t_s"])
    assert n == 50 < s["points_original"]
    assert len(s["speed_mps"]) == n and len(s["derate_factor"]) == n
    assert len(s["module_angles_rad"]) == 3 and all(len(a) == n for a in s["module_angles_rad"])
    assert len(s["driver_temps_c"]) == 6 and all(len(a) == n for a in s["driver_temps_c"])
    assert s["t_s"] == sorted(s["t_s"])
    assert max(v for v in s["speed_mps"] if v is not None) > 0.3
    t = client.get(f"/api/runs/{finished['id']}/track", params={"max_points": 20}).json()
    assert len(t["t_s"]) == len(t["lat"]) == len(t["lon"]) == len(t["yaw_rad"]) == 20
    assert t["lat"][0] == pytest.approx(LAT0, abs=1e-4)
    bad = client.get(f"/api/runs/{finished['id']}/series", params={"max_points": 0})
    assert bad.status_code == 422


def test_run_history_lists_the_run_under_its_mission(
    client: httpx.Client, finished: dict[str, Any]
) -> None:
    runs = client.get(f"/api/missions/{finished['mission_id']}/runs").json()
    assert [r["id"] for r in runs] == [finished["id"]]
    assert runs[0]["mission_revision"] == 1


def test_our_own_log_uploaded_replays_like_the_run(
    client: httpx.Client, finished: dict[str, Any]
) -> None:
    log = client.get(f"/api/runs/{finished['id']}/log.mcap").content
    r = client.post(
        "/api/runs/import",
        files={"file": ("field-test.mcap", log, "application/octet-stream")},
        data={"mission_id": finished["mission_id"]},
    )
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["status"] == "imported"
    assert run["mission_id"] == finished["mission_id"]
    assert run["summary"]["distance_m"] == finished["summary"]["distance_m"]
    assert run["sim_time_s"] > 30
    fc = client.get(f"/api/runs/{run['id']}/trajectory").json()
    assert {"track", "route", "event"} <= {f["properties"]["role"] for f in fc["features"]}
    again = client.get(f"/api/runs/{run['id']}/log.mcap")
    assert again.content == log
    ids = [x["id"] for x in client.get(f"/api/missions/{finished['mission_id']}/runs").json()]
    assert run["id"] in ids


def _foxglove_gps_log(path: Path) -> None:
    import foxglove
    from foxglove.channels import LocationFixChannel
    from foxglove.messages import LocationFix, Timestamp

    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    channel = LocationFixChannel("/fix", context=ctx)
    t0_ns = 1_765_000_000 * 10**9
    for i in range(120):
        t_ns = t0_ns + i * 250_000_000
        channel.log(
            LocationFix(
                timestamp=Timestamp(sec=t_ns // 10**9, nsec=t_ns % 10**9),
                latitude=LAT0 + i * 2e-6,
                longitude=LON0,
            ),
            log_time=t_ns,
        )
    writer.close()


def test_a_foreign_foxglove_sdk_gps_log_becomes_a_run(client: httpx.Client, tmp_path: Path) -> None:
    path = tmp_path / "robot.mcap"
    _foxglove_gps_log(path)
    r = client.post("/api/runs/import", files={"file": ("robot.mcap", path.read_bytes())})
    assert r.status_code == 201, r.text
    run = r.json()
    assert run["status"] == "imported" and run["mission_id"] is None
    assert run["source"] == "robot"
    assert run["sim_time_s"] == pytest.approx(119 * 0.25)
    fc = client.get(f"/api/runs/{run['id']}/trajectory").json()
    track = next(f for f in fc["features"] if f["properties"]["role"] == "track")
    lats = [c[1] for c in track["geometry"]["coordinates"]]
    assert lats[0] == pytest.approx(LAT0, abs=1e-6)
    assert lats[-1] == pytest.approx(LAT0 + 119 * 2e-6, abs=1e-6)
    series = client.get(f"/api/runs/{run['id']}/series").json()
    assert all(v is None for v in series["module_angles_rad"][0])  # a GPS log has no modules
    assert client.get(f"/api/runs/{run['id']}/track").json()["lat"][0] == pytest.approx(
        LAT0, abs=1e-6
    )


def test_a_log_of_our_recorder_with_only_gps_becomes_a_run(
    client: httpx.Client, tmp_path: Path
) -> None:
    from weed_core.runlog import McapRecorder
    from weed_core.sim.recorder import GpsFix, RunHeader

    path = tmp_path / "gps-only.mcap"
    mission = small_mission("gps only", n=2, step_deg=0.001)
    with McapRecorder(path) as rec:
        rec.begin(RunHeader(mission, {}, seed=0, origin_lat=LAT0, origin_lon=LON0, source="robot"))
        for i in range(40):
            x = i * 1.5
            lon = LON0 + x / (111_320 * math.cos(math.radians(LAT0)))
            rec.gps(GpsFix(t_s=i * 0.5, lat=LAT0, lon=lon, x_m=x, y_m=0.0, sigma_m=2.0))
        rec.end({"status": "completed"})
    r = client.post("/api/runs/import", files={"file": ("gps-only.mcap", path.read_bytes())})
    assert r.status_code == 201, r.text
    run = r.json()
    fc = client.get(f"/api/runs/{run['id']}/trajectory").json()
    roles = {f["properties"]["role"] for f in fc["features"]}
    assert {"track", "route"} <= roles  # the route comes from the mission inside the log


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("empty.mcap", b""),
        ("text.mcap", b"this is not an MCAP file at all"),
        ("truncated.mcap", b"\x89MCAP0\r\n" + b"\x01" * 100),
    ],
)
def test_a_broken_log_is_refused_naming_the_file(
    server: Server, client: httpx.Client, name: str, data: bytes
) -> None:
    before = set((server.data_dir / "runs").iterdir())
    r = client.post("/api/runs/import", files={"file": (name, data)})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert name in detail["message"]
    assert detail["problems"][0]["file"] == name
    assert set((server.data_dir / "runs").iterdir()) == before
    assert list((server.data_dir / "tmp").glob("*.part")) == []


def test_log_upload_to_an_unknown_mission_is_404(client: httpx.Client) -> None:
    r = client.post(
        "/api/runs/import", files={"file": ("x.mcap", b"x")}, data={"mission_id": "nope"}
    )
    assert r.status_code == 404


def test_a_long_simulation_can_be_cancelled(client: httpx.Client) -> None:
    m = small_mission("long run", n=2, step_deg=0.05)  # 3.5 km: minutes of simulated time
    m["settings"]["time_budget_s"] = 7200
    mid = client.post("/api/missions", json=m).json()["id"]
    run_id = start_run(client, mid)
    wait_run(client, run_id, {"running"}, timeout_s=30, interval_s=0.05)
    assert client.post(f"/api/runs/{run_id}/cancel").status_code == 200
    run = wait_run(client, run_id, timeout_s=20)
    assert run["status"] == "cancelled", run
    assert run["summary"]["reason"] == "cancelled"
    assert 0 < run["sim_time_s"] < 4000
    # what was simulated before the cancel is still a readable log
    assert client.get(f"/api/runs/{run_id}/log.mcap").status_code == 200
