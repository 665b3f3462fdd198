"""Place search without internet: coordinates typed as decimal degrees, DMS, UTM or MGRS."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query

from app.errors import ApiError
from weed_core.places import PlaceError, parse_place

router = APIRouter(prefix="/api", tags=["places"])


@router.get("/places")
async def find_place(
    q: Annotated[str, Query(max_length=200, description="coordinates as typed")],
) -> dict[str, Any]:
    """Read coordinates (decimal, DMS, UTM, MGRS) and answer WGS84 latitude and longitude."""
    try:
        place = parse_place(q)
    except PlaceError as exc:
        raise ApiError(
            422,
            f"cannot read {q.strip()[:100]!r} as a place: {exc}",
            problems=[{"file": "query", "item": "q", "field": "q", "message": str(exc)}],
        ) from None
    return {"lat": place.lat, "lon": place.lon, "kind": place.kind, "query": q}
