"""Small planner maps for the tests: a geofence, buildings, interest areas, in local metres."""

from __future__ import annotations

from typing import Any

from mission_samples import ORIGIN, box, ll

from weed_core.mission.model import Mission


def mission(
    buildings: list[tuple[float, float, float, float]] = (),  # type: ignore[assignment]
    interest: list[tuple[str, float, float, float, float, float]] = (),  # type: ignore[assignment]
    fence: tuple[float, float, float, float] = (100, 100, 400, 400),
    survey: dict[str, Any] | None = None,
    budget_s: float = 1800,
    origin_xy: tuple[float, float] = (0.0, 0.0),
    **extra: Any,
) -> Mission:
    """Build a mission: buildings (cx, cy, w, h), interest (id, cx, cy, w, h, value), fence box."""
    origin = ll(*origin_xy)
    doc: dict[str, Any] = {
        "origin": origin.model_dump(),
        "routes": [{"id": "primary", "waypoints": [ll(10, 10).model_dump()]}],
        "obstacles": [
            {
                "id": f"house-{k}",
                "kind": "building",
                "height_m": 5,
                "points": [p.model_dump() for p in box(*b)],
            }
            for k, b in enumerate(buildings)
        ],
        "geofence": {"points": [p.model_dump() for p in box(*fence)]},
        "interest_areas": [
            {"id": i, "value": v, "points": [p.model_dump() for p in box(x, y, w, h)]}
            for i, x, y, w, h, v in interest
        ],
        "survey": survey if survey is not None else {"target_class": "person"},
        "settings": {"time_budget_s": budget_s, "perfect_sensing": True},
        **extra,
    }
    assert ORIGIN  # the samples' origin: local (0, 0) is ll(0, 0)
    return Mission.model_validate(doc)
