"""Coordinates at the edge of a float's range: the model refuses what has no area, the checks
never raise on what it accepts (schemathesis found a TopologyException in the leg checks)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from weed_core.mission.checks import check_mission
from weed_core.mission.model import LatLon, Mission, NoGoArea, Obstacle, Route, Waypoint

# Degenerate magnitudes next to ordinary ones: subnormals, 1e-165, 1e-12 (a micrometre), 1e-9.
TINY = st.sampled_from(
    [0.0, 5e-324, 1e-300, 1e-165, 2e-165, -1e-165, 3e-165, 1e-12, 3e-12, 1e-9, 2e-9, 1e-5, 2e-5]
)


def _ring(values: list[float]) -> list[LatLon]:
    return [LatLon(lat=values[i], lon=values[i + 1]) for i in range(0, len(values), 2)]


def test_corners_1e_165_degrees_apart_are_one_point_to_the_model() -> None:
    ring = _ring([1e-165, 2e-165, 2e-165, 1e-165, 0.0, 1e-165])
    with pytest.raises(ValidationError, match="at least 3 distinct points"):
        Obstacle(id="o", points=ring)  # type: ignore[arg-type]


def test_a_polygon_simple_only_below_the_resolution_is_refused() -> None:
    # A notch whose tip is 1e-12 degrees from the opposite edge: simple as floats; as
    # positions the tip lies on that edge.
    ring = _ring([0.0, 0.0, 0.0, 1e-5, 1e-5, 1e-5, 1e-12, 5e-6, 1e-5, 0.0])
    with pytest.raises(ValidationError, match="not a simple area"):
        NoGoArea(id="n", points=ring)  # type: ignore[arg-type]


@settings(max_examples=300, deadline=None)
@given(st.lists(TINY, min_size=16, max_size=16))
def test_the_checks_never_raise_on_a_mission_the_model_accepts(v: list[float]) -> None:
    try:
        mission = Mission(
            origin=LatLon(lat=v[0], lon=v[1]),
            routes=(
                Route(
                    id="p", waypoints=(Waypoint(lat=v[2], lon=v[3]), Waypoint(lat=v[4], lon=v[5]))
                ),
            ),
            obstacles=(Obstacle(id="o", points=_ring(v[6:12])),),  # type: ignore[arg-type]
            nogo=(NoGoArea(id="n", points=_ring([*v[12:16], v[3], v[2]])),),  # type: ignore[arg-type]
        )
    except ValidationError:
        return
    assert isinstance(check_mission(mission), list)
