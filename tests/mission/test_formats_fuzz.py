"""Mangled files give a MissionError, never another exception (the web API answers 4xx)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import FORMATS, load_mission, read_mission, write_mission

MISSION = load_mission(
    Path(__file__).resolve().parents[2] / "missions" / "mod-qe1-road.mission.json"
)
SAMPLES = {name: write_mission(MISSION, name) for name in FORMATS}
V0 = {
    "format": "weed-mission",
    "version": 0,
    "home": [51.18, -2.03],
    "routes": [{"name": "a", "points": [[51.18, -2.03], [51.181, -2.03]]}],
    "scan_points": [{"lat": 51.1805, "lon": -2.03}],
    "obstacles": [
        {"type": "car", "polygon": [[51.1802, -2.0302], [51.1802, -2.0301], [51.1803, -2.0301]]}
    ],
    "nogo": [],
}


def _read_or_refuse(data: bytes, filename: str) -> None:
    try:
        read_mission(data, filename)
    except MissionError as exc:
        assert exc.problems and all(p.file for p in exc.problems)


@pytest.mark.parametrize("fmt", sorted(FORMATS))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mangled_bytes_are_read_or_refused(fmt: str, data: st.DataObject) -> None:
    original = bytearray(SAMPLES[fmt].data)
    for _ in range(data.draw(st.integers(1, 8))):
        at = data.draw(st.integers(0, len(original) - 1))
        action = data.draw(st.sampled_from(["flip", "delete", "insert", "truncate"]))
        if action == "flip":
            original[at] = data.draw(st.integers(0, 255))
        elif action == "delete":
            del original[at : at + data.draw(st.integers(1, 40))]
        elif action == "insert":
            original[at:at] = data.draw(
                st.sampled_from([b"null", b"[", b"}", b"<a>", b"\t", b"-1e9", b'"x"', b","])
            )
        elif len(original) > 1:
            del original[at:]
        if not original:
            original = bytearray(b" ")
    _read_or_refuse(bytes(original), f"fuzz{SAMPLES[fmt].extension}")


# (sample, path) pairs: where a value of the wrong type is put; "v0" is the version-0 draft
PLACES = [
    ("json", "routes.0.waypoints.0"),
    ("json", "settings"),
    ("json", "world"),
    ("geojson", "features"),
    ("geojson", "features.0.properties"),
    ("geojson", "features.0.geometry"),
    ("geojson", "weed"),
    ("plan", "mission.items"),
    ("plan", "mission.items.1"),
    ("plan", "geoFence"),
    ("plan", "geoFence.polygons"),
    ("plan", "geoFence.circles"),
    ("plan", "rallyPoints"),
    ("v0", "home"),
    ("v0", "routes"),
    ("v0", "routes.0.points"),
    ("v0", "routes.0.points.1"),
    ("v0", "scan_points"),
    ("v0", "scan_points.0"),
    ("v0", "obstacles.0.polygon"),
    ("v0", "nogo"),
]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    value=st.recursive(
        st.none()
        | st.booleans()
        | st.integers()
        | st.floats(allow_nan=False)
        | st.text(max_size=5),
        lambda inner: (
            st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
        ),
        max_leaves=8,
    ),
    place=st.sampled_from(PLACES),
)
def test_wrong_json_types_anywhere_are_refused_cleanly(
    value: object, place: tuple[str, str]
) -> None:
    fmt, path = place
    doc = json.loads(json.dumps(V0)) if fmt == "v0" else json.loads(SAMPLES[fmt].data)
    target = doc
    parts = path.split(".")
    for part in parts[:-1]:
        target = target[int(part)] if isinstance(target, list) else target[part]
    if isinstance(target, list):
        target[int(parts[-1])] = value
    else:
        target[parts[-1]] = value
    ext = ".mission.json" if fmt == "v0" else SAMPLES[fmt].extension
    _read_or_refuse(json.dumps(doc).encode(), f"fuzz{ext}")
