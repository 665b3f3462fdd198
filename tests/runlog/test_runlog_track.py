"""The decimated GeoJSON track for the web map."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from runlog_util import write_synthetic
from shapely.geometry import LineString

from weed_core.geo import LocalFrame
from weed_core.runlog import read_run, track_geojson
from weed_core.runlog.track import simplify_xy


def test_track_is_decimated_within_tolerance_in_lon_lat_order(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=240.0)
    run = read_run(path)
    fc = track_geojson(run, tolerance_m=0.5)
    json.dumps(fc, allow_nan=False)  # valid JSON, no NaN
    track = next(f for f in fc["features"] if f["properties"]["role"] == "track")
    coords = np.array(track["geometry"]["coordinates"])
    assert 4 <= len(coords) < len(run.t_s) / 10
    assert track["properties"]["samples"] == len(run.t_s) == 2401
    # RFC 7946 order: longitude first (the synthetic run is near 2.03 W, 51.18 N)
    assert np.all(np.abs(coords[:, 0] + 2.03) < 0.01) and np.all(
        np.abs(coords[:, 1] - 51.18) < 0.01
    )
    # every sample lies within the tolerance (+ rounding) of the simplified line, in metres
    frame = LocalFrame(run.info.origin_lat, run.info.origin_lon)
    x, y = frame.to_local_array(coords[:, 1], coords[:, 0])
    line = LineString(np.column_stack([x, y]))
    original = LineString(np.column_stack([run.x_m, run.y_m]))
    assert line.hausdorff_distance(original) <= 0.5 + 0.02
    assert np.hypot(x[0] - run.x_m[0], y[0] - run.y_m[0]) < 0.02  # ends are kept
    roles = [f["properties"]["role"] for f in fc["features"]]
    assert "estimate" in roles and roles.count("event") == len(run.events)


def test_larger_tolerance_gives_fewer_points() -> None:
    t = np.linspace(0, 20 * np.pi, 5000)
    x, y = 10 * np.cos(t / 10) + 0.05 * np.sin(7 * t), 10 * np.sin(t / 10)
    counts = [len(simplify_xy(x, y, tol)[0]) for tol in (0.01, 0.1, 1.0)]
    assert counts[0] > counts[1] > counts[2] >= 2


def test_nan_samples_are_dropped_and_a_standing_robot_keeps_two_points() -> None:
    x = np.array([0.0, np.nan, 0.0, 0.0, 0.0])
    y = np.zeros(5)
    sx, sy = simplify_xy(x, y, 0.5)
    assert len(sx) == len(sy) == 2 and np.isfinite(sx).all()
