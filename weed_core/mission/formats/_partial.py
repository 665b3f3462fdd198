"""Files that hold only points or only areas: one rule for every format.

Another tool's file often holds no route at all: a GPS device's waypoints, a GeoJSON of
Points, QGC's own ``PolygonGood.kml`` (one survey polygon). What they become is the user's
choice at import (:class:`ImportOptions`), the same whichever format carried them:

- points only: a route through them in file order (``points="route"``, the default, as GPX and
  KML always did), or points of interest (``points="poi"``);
- areas only (or points kept as points of interest): the areas become what ``polygons`` says
  (obstacles, no-go areas or the geofence); since a mission needs a route, a one-waypoint
  placeholder route at the centre of what was read stands in for it, said so in the change
  list, and merging the file into another mission (:mod:`.merge`) leaves the placeholder out.
"""

from __future__ import annotations

from typing import Any, Final

from weed_core.mission.formats._common import Change, ImportOptions, dropped, interpreted

PLACEHOLDER_ID: Final = "placeholder"
PLACEHOLDER_NOTE: Final = "the file holds no route: a one-waypoint placeholder route"


def take_points(
    points: list[dict[str, Any]], options: ImportOptions, notes: list[Change], what: str
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Turn a points-only file's points into (routes, points of interest), as chosen.

    Each point is a dict with ``lat``, ``lon`` and optionally ``name``, ``scan``, ``id`` and
    ``properties``; ``what`` names them the way the file does ("waypoints", "Points").
    """
    if options.points == "poi":
        pois = []
        for k, point in enumerate(points):
            poi = {key: point[key] for key in ("lat", "lon", "name", "scan") if point.get(key)}
            poi["id"] = str(point.get("id") or f"poi-{k}")
            if point.get("properties"):
                poi["properties"] = point["properties"]
            pois.append(poi)
        notes.append(
            interpreted(
                "",
                f"no route: the {len(pois)} {what} kept as points of interest, as chosen at "
                "import (choose a route to drive them in file order)",
            )
        )
        return [], pois
    waypoints = []
    for point in points:
        wp = {"lat": point["lat"], "lon": point["lon"], "name": str(point.get("name") or "")}
        if point.get("scan") is not None:
            wp["scan"] = point["scan"]
        waypoints.append(wp)
    notes.append(
        interpreted(
            "",
            f"no route: the {len(waypoints)} {what} form the route, in file order (choose "
            "points of interest at import to keep them as places)",
        )
    )
    lost = sum(1 for point in points if point.get("properties"))
    if lost:
        notes.append(dropped(f"the properties of {lost} {what} (a waypoint holds none)"))
    return [{"id": "primary", "waypoints": waypoints}], []


def _positions(mission: dict[str, Any]) -> list[tuple[float, float]]:
    """Every position a plain-data mission holds outside its routes."""
    out = [(p["lat"], p["lon"]) for p in mission.get("points_of_interest") or []]
    areas = [*(mission.get("obstacles") or []), *(mission.get("nogo") or [])]
    world = mission.get("world") or {}
    areas += [*(world.get("obstacles") or []), *(world.get("hazards") or [])]
    if mission.get("geofence"):
        areas.append(mission["geofence"])
    out += [(p["lat"], p["lon"]) for area in areas for p in area.get("points") or []]
    out += [(t["lat"], t["lon"]) for t in world.get("targets") or []]
    return out


def placeholder_route(mission: dict[str, Any], notes: list[Change]) -> bool:
    """Give a plain-data mission without routes a placeholder route; tell whether it did.

    The placeholder is one waypoint at the centre of the mission's areas and points (the
    midpoint of their bounding box), so the map opens on them and nothing is driven.
    """
    if mission.get("routes"):
        return False
    positions = _positions(mission)
    if not positions:
        return False  # nothing at all: the reader's own "no route" refusal says so
    lats = [p[0] for p in positions]
    lons = [p[1] for p in positions]
    centre = {"lat": (min(lats) + max(lats)) / 2, "lon": (min(lons) + max(lons)) / 2}
    mission["routes"] = [{"id": PLACEHOLDER_ID, "name": "placeholder", "waypoints": [centre]}]
    notes.append(
        interpreted(
            "",
            f"{PLACEHOLDER_NOTE} at the centre of its {len(positions)} positions stands in "
            f"({centre['lat']:.6f}, {centre['lon']:.6f}); draw the route, or merge the file "
            "into a mission instead",
        )
    )
    return True


def is_placeholder(notes: list[Change]) -> bool:
    """Tell whether an import's only route is the placeholder (from its change list)."""
    return any(c.kind == "interpreted" and c.message.startswith(PLACEHOLDER_NOTE) for c in notes)
