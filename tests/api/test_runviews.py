"""The run views (map GeoJSON, plot series, time track) on synthetic runs, without a server."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from app.jsonsafe import json_safe
from app.runviews import decimate_indices, json_floats, series, track, trajectory_geojson
from weed_core.geo import LocalFrame
from weed_core.runlog import RunData, from_memory
from weed_core.runlog.synthetic import ORIGIN_LAT, ORIGIN_LON, synthetic_header, synthetic_run
from weed_core.sim.recorder import MemoryRecorder


def _synthetic(duration_s: float = 120.0, mission: dict[str, object] | None = None) -> RunData:
    rec = MemoryRecorder()
    header = synthetic_header()
    if mission is not None:
        header = dataclasses.replace(header, mission=mission)
    synthetic_run(rec, duration_s=duration_s, header=header)
    return from_memory(rec)


@given(n=st.integers(0, 5000), max_points=st.integers(2, 3000))
def test_decimation_keeps_the_ends_in_order_within_the_budget(n: int, max_points: int) -> None:
    idx = decimate_indices(n, max_points)
    assert len(idx) <= max_points
    assert len(idx) == min(n, max_points) or n > max_points
    assert np.all(np.diff(idx) > 0)
    if n:
        assert idx[0] == 0 and idx[-1] == n - 1


def test_json_floats_turn_nan_and_inf_into_null() -> None:
    assert json_floats(np.array([1.23456789, np.nan, np.inf, -2.0]), 3) == [1.235, None, None, -2.0]
    assert json.dumps(json_safe({"a": (math.nan, 1.0), "b": [math.inf]})) == (
        '{"a": [null, 1.0], "b": [null]}'
    )


def test_trajectory_simplifies_the_track_and_places_the_events() -> None:
    run = _synthetic()
    fc = trajectory_geojson(run, tolerance_m=0.5)
    json.dumps(fc, allow_nan=False)  # strict JSON
    track = next(f for f in fc["features"] if f["properties"]["role"] == "track")
    coords = np.asarray(track["geometry"]["coordinates"])
    assert len(coords) < track["properties"]["points_original"] / 10  # a square: few corners
    # every original sample lies within the tolerance of the simplified line
    frame = LocalFrame(ORIGIN_LAT, ORIGIN_LON)
    x, y = frame.to_local_array(coords[:, 1], coords[:, 0])
    from shapely.geometry import LineString, Point

    line = LineString(np.column_stack([x, y]))
    worst = max(line.distance(Point(px, py)) for px, py in zip(run.x_m, run.y_m, strict=True))
    assert worst <= 0.5 + 1e-6
    assert any(f["properties"]["role"] == "track_estimate" for f in fc["features"])
    events = [f for f in fc["features"] if f["properties"]["role"] == "event"]
    cats = {f["properties"]["category"] for f in events}
    assert {"start", "route_switch", "target", "end"} <= cats
    switch = next(f for f in events if f["properties"]["category"] == "route_switch")
    t = switch["properties"]["t_s"]
    i = int(np.argmin(np.abs(run.t_s - t)))
    ex, ey = frame.to_local(
        switch["geometry"]["coordinates"][1], switch["geometry"]["coordinates"][0]
    )
    assert math.hypot(ex - run.x_m[i], ey - run.y_m[i]) < 1.0  # on the track at its time


def test_an_identified_target_is_marked_on_the_target() -> None:
    truck = {"lat": ORIGIN_LAT + 0.0003, "lon": ORIGIN_LON + 0.0002}
    mission = {
        **synthetic_header().mission,
        "world": {"targets": [{"id": "truck", "kind": "technical", **truck}]},
    }
    fc = trajectory_geojson(_synthetic(mission=mission))
    marks = [f for f in fc["features"] if f["properties"].get("category") == "target"]
    assert marks
    for m in marks:
        assert m["geometry"]["coordinates"] == [truck["lon"], truck["lat"]]
        assert m["properties"]["target_id"] == "truck"
        assert abs(m["properties"]["robot_lat"] - truck["lat"]) > 1e-5  # seen from elsewhere


def test_planned_routes_come_from_the_given_mission_when_the_log_has_none() -> None:
    run = _synthetic()
    run = dataclasses.replace(run, info=dataclasses.replace(run.info, mission=None))
    mission = {
        "routes": [
            {
                "id": "a",
                "name": "A",
                "waypoints": [{"lat": 51.18, "lon": -2.03}, {"lat": 51.181, "lon": -2.03}],
            },
            {
                "id": "b",
                "name": "B",
                "waypoints": [{"lat": 51.18, "lon": -2.03}, {"lat": 51.18, "lon": -2.029}],
            },
        ]
    }
    routes = [
        f
        for f in trajectory_geojson(run, mission)["features"]
        if f["properties"]["role"] == "route"
    ]
    assert [(r["properties"]["name"], r["properties"]["priority"]) for r in routes] == [
        ("A", 0),
        ("B", 1),
    ]


def test_series_and_track_decimate_every_signal_alike() -> None:
    run = _synthetic()
    s = series(run, 300)
    n = len(s["t_s"])
    assert n == 300 and s["points_original"] == len(run.t_s)
    for key in ("speed_mps", "derate_factor", "speed_scale_k"):
        assert len(s[key]) == n
    assert [len(a) for a in s["module_angles_rad"]] == [n] * 3
    assert [len(a) for a in s["driver_temps_c"]] == [n] * 6
    assert s["derate_factor"][0] == 1.0 and s["derate_factor"][-1] == 0.75
    assert abs(np.nanmedian(np.asarray(s["speed_mps"], dtype=float)) - 1.2) < 0.05
    t = track(run, 100)
    assert len(t["lat"]) == 100
    assert t["lat"][0] == round(ORIGIN_LAT, 8) or abs(t["lat"][0] - ORIGIN_LAT) < 1e-7
    json.dumps(s, allow_nan=False)
    json.dumps(t, allow_nan=False)
