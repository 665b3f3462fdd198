"""Whatever JSON is posted, the answer is never a 500: a mission or a 4xx with a message."""

from __future__ import annotations

import json
from typing import Any

import httpx
from api_samples import small_mission
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

scalars = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
FIELDS = ["name", "origin", "routes", "settings", "world", "obstacles", "geofence", "version"]


@st.composite
def damaged_missions(draw: st.DrawFn) -> Any:
    """A valid mission with one field, or one waypoint field, replaced by anything."""
    m = small_mission()
    if draw(st.booleans()):
        m[draw(st.sampled_from(FIELDS))] = draw(values)
    else:
        wp = m["routes"][0]["waypoints"][draw(st.integers(0, 2))]
        wp[draw(st.sampled_from(["lat", "lon", "pause_s", "heading", "scan", "speed_mps"]))] = draw(
            values
        )
    return m


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(body=damaged_missions())
def test_damaged_missions_get_a_mission_or_a_located_4xx(client: httpx.Client, body: Any) -> None:
    text = json.dumps(body, allow_nan=True)
    for path in ("/api/missions", "/api/missions/validate"):
        r = client.post(path, content=text, headers={"content-type": "application/json"})
        assert r.status_code < 500, (path, r.status_code, r.text)
        if r.status_code >= 400:
            detail = r.json()["detail"]
            assert detail["message"]
            assert all(p["item"] or p["field"] for p in detail.get("problems", []))
        elif path.endswith("validate") and not r.json()["valid"]:
            assert all(p["message"] for p in r.json()["problems"])


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(body=values)
def test_any_json_value_is_answered_without_a_500(client: httpx.Client, body: Any) -> None:
    r = client.post(
        "/api/missions",
        content=json.dumps(body, allow_nan=True),
        headers={"content-type": "application/json"},
    )
    assert 400 <= r.status_code < 500, (r.status_code, r.text)
    assert r.json()["detail"]["message"]
