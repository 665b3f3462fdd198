"""Parse the pieces of a QGC ``.plan``: simple and complex items, position lists, fences.

Each function names what it refuses by its place in the plan (``mission.items[3]``,
``geoFence.circles[0]``). Older item layouts are converted here: four ``params`` plus a
``coordinate``, and the oldest ``param1``..``param4`` keys.
"""

from __future__ import annotations

from typing import Any

from weed_core.geo import destination
from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import Change, changed, check_latlon, dropped, list_member
from weed_core.mission.formats._mavlink import MavItem

CIRCLE_SEGMENTS = 36
_EXPANDABLE = {"survey", "CorridorScan"}


def is_number(value: Any) -> bool:
    """Tell whether a JSON value is a number (booleans are not)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def simple_item(raw: Any, file: str, label: str) -> MavItem:
    """Read one SimpleItem (any of the three layouts) as a mission item."""
    if not isinstance(raw, dict):
        raise MissionError.single(file, label, "", "expected an object")
    command, frame = raw.get("command"), raw.get("frame", 0)
    if not isinstance(command, int) or isinstance(command, bool):
        raise MissionError.single(file, label, "command", "must be an integer MAV_CMD")
    if not isinstance(frame, int) or isinstance(frame, bool):
        raise MissionError.single(file, label, "frame", "must be an integer MAV_FRAME")
    params = raw.get("params")
    coordinate = raw.get("coordinate")
    if params is None and all(f"param{n}" in raw for n in range(1, 5)):
        params = [raw[f"param{n}"] for n in range(1, 5)]  # oldest layout: param1..param4 keys
    if isinstance(params, list) and len(params) == 4 and isinstance(coordinate, list):
        if len(coordinate) != 3:
            raise MissionError.single(file, label, "coordinate", "must be [lat, lon, alt]")
        params = [*params, *coordinate]  # legacy layout: 4 params plus [lat, lon, alt]
    if not isinstance(params, list) or len(params) != 7:
        raise MissionError.single(file, label, "params", "must hold exactly 7 entries")
    if not all(p is None or is_number(p) for p in params):
        raise MissionError.single(file, label, "params", "entries are numbers or null")
    return MavItem(label, command, frame, tuple(None if p is None else float(p) for p in params))


def complex_items(raw: dict[str, Any], file: str, label: str, notes: list[Change]) -> list[MavItem]:
    """Expand a survey or corridor ComplexItem into the items QGC generated for it."""
    kind = raw.get("complexItemType")
    if kind not in _EXPANDABLE:
        raise MissionError.single(
            file,
            label,
            "complexItemType",
            f"{kind!r} cannot be expanded to ground waypoints; replace it with waypoints in QGC",
        )
    transect = raw.get("TransectStyleComplexItem")
    generated = transect.get("Items") if isinstance(transect, dict) else None
    if isinstance(generated, list) and generated:
        items = [simple_item(g, file, f"{label} Items[{i}]") for i, g in enumerate(generated)]
        notes.append(changed(label, f"{kind} expanded to its {len(items)} generated items"))
        return items
    visual = transect.get("VisualTransectPoints") if isinstance(transect, dict) else None
    if isinstance(visual, list) and visual:
        out = []
        for i, point in enumerate(visual):
            if not (isinstance(point, list) and len(point) >= 2 and all(map(is_number, point[:2]))):
                raise MissionError.single(
                    file, f"{label} VisualTransectPoints[{i}]", "", "expected [lat, lon]"
                )
            params = (0.0, 0.0, 0.0, None, float(point[0]), float(point[1]), 0.0)
            out.append(MavItem(f"{label} VisualTransectPoints[{i}]", 16, 3, params))
        notes.append(changed(label, f"{kind} expanded to its {len(out)} transect points"))
        return out
    raise MissionError.single(
        file,
        label,
        "TransectStyleComplexItem",
        f"the {kind} has no generated transects (Items or VisualTransectPoints); "
        "open and save it in QGroundControl first",
    )


def latlon_list(value: Any, file: str, label: str) -> list[dict[str, float]]:
    """Read a list of [lat, lon(, alt)] positions, refusing one out of range."""
    if not isinstance(value, list):
        raise MissionError.single(file, label, "", "expected a list of [lat, lon]")
    out = []
    for i, point in enumerate(value):
        if not (isinstance(point, list) and len(point) >= 2 and all(map(is_number, point[:2]))):
            raise MissionError.single(file, f"{label}[{i}]", "", "expected [lat, lon]")
        check_latlon(float(point[0]), float(point[1]), file, f"{label}[{i}]", "")
        out.append({"lat": float(point[0]), "lon": float(point[1])})
    return out


def _circle(center: dict[str, float], radius_m: float) -> list[dict[str, float]]:
    """Return a circle as a polygon of CIRCLE_SEGMENTS points."""
    points = []
    for k in range(CIRCLE_SEGMENTS):
        lat, lon = destination(center["lat"], center["lon"], 360.0 * k / CIRCLE_SEGMENTS, radius_m)
        points.append({"lat": lat, "lon": lon})
    return points


Areas = list[tuple[str, list[dict[str, float]]]]


def fences(fence: Any, file: str, notes: list[Change]) -> tuple[Areas, Areas]:
    """Return (inclusion areas, exclusion areas), each as (label in the file, points)."""
    inclusion: Areas = []
    exclusion: Areas = []
    if not isinstance(fence, dict):
        return inclusion, exclusion
    if fence.get("version", 2) != 2:
        notes.append(
            dropped("a fence of a version other than 2 is ignored (as QGC does)", "geoFence")
        )
        return inclusion, exclusion
    for i, poly in enumerate(list_member(fence, "polygons", file, "geoFence")):
        label = f"geoFence.polygons[{i}]"
        if not isinstance(poly, dict):
            raise MissionError.single(file, label, "", "expected an object")
        points = latlon_list(poly.get("polygon"), file, f"{label}.polygon")
        (inclusion if poly.get("inclusion", True) else exclusion).append((label, points))
    for i, circle in enumerate(list_member(fence, "circles", file, "geoFence")):
        label = f"geoFence.circles[{i}]"
        body = circle.get("circle") if isinstance(circle, dict) else None
        if not isinstance(body, dict):
            raise MissionError.single(file, label, "circle", "expected {center, radius}")
        (center,) = latlon_list([body.get("center")], file, f"{label}.circle.center")
        radius: Any = body.get("radius")
        if not is_number(radius) or not 0 < radius <= 100_000:
            raise MissionError.single(file, label, "circle.radius", "must be 0-100000 m")
        area = _circle(center, float(radius))
        (inclusion if circle.get("inclusion", True) else exclusion).append((label, area))
        notes.append(changed(label, f"circle kept as a {CIRCLE_SEGMENTS}-sided polygon"))
    return inclusion, exclusion
