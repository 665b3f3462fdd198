"""The mission model: one immutable, validated description used by files, HTTP and the simulator.

Positions are WGS84 latitude/longitude in degrees. Headings in the file are compass degrees
(clockwise from north, as the UI shows them); :func:`compass_deg_to_enu_rad` converts to the
local frame's convention (radians, counter-clockwise from east). Lists are tuples so a validated
mission cannot change under the simulator.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Final, Literal, NamedTuple

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

FORMAT_NAME: Final = "weed-mission"
FORMAT_VERSION: Final = 1

# Size limits: a mission beyond these is refused at the edge, not simulated.
MAX_ROUTES = 32
MAX_WAYPOINTS_PER_ROUTE = 10_000
MAX_ITEMS = 10_000  # obstacles, no-go areas, hazards, targets: each list
MAX_VERTICES = 10_000  # per polygon or line
RING_DECIMALS = 9  # polygon vertices are compared to 1e-9 degrees, about 0.1 mm
RING_RESOLUTION_DEG = 10.0**-RING_DECIMALS

Id = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:-]+$")]
Name = Annotated[str, Field(max_length=200)]
# Properties another tool wrote on a feature (GeoJSON ``properties`` we do not know): kept so
# a GeoJSON export gives them back; the planner and simulator never read them.
ForeignProperties = Annotated[
    dict[str, Any],
    Field(
        default_factory=dict,
        max_length=200,
        description="properties from an imported file the planner does not use; "
        "written back on GeoJSON export",
    ),
]


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class LatLon(_Model):
    """A WGS84 position, degrees."""

    lat: float = Field(ge=-90.0, le=90.0, description="latitude, degrees north")
    lon: float = Field(ge=-180.0, le=180.0, description="longitude, degrees east")


def _check_ring(points: tuple[LatLon, ...]) -> None:
    """Refuse a polygon ring that is not a simple area, saying where it goes wrong."""
    import shapely
    from shapely.validation import explain_validity

    ring = [(p.lon, p.lat) for p in points]
    # Distinct and simple at the resolution of a position (RING_RESOLUTION_DEG, about 0.1 mm),
    # not of a float: vertices 1e-165 degrees apart are distinct floats, but the polygon they
    # make has no area in metres, and GEOS fails on it later (TopologyException in the checks).
    snapped = [(round(x, RING_DECIMALS), round(y, RING_DECIMALS)) for x, y in ring]
    if len(set(snapped)) < 3:
        raise ValueError(
            f"a polygon needs at least 3 distinct points (points closer than "
            f"{RING_RESOLUTION_DEG:g} degrees count as one)"
        )
    polygon = shapely.polygons(ring)  # the vectorised constructor: fast for 10k vertices
    if shapely.is_valid(polygon) and shapely.is_valid(shapely.polygons(snapped)):
        return
    if shapely.is_valid(polygon):
        polygon = shapely.polygons(snapped)  # valid only below the resolution: explain that
    reason = explain_validity(polygon)  # e.g. "Self-intersection[-2.03 51.18]"
    where = ""
    if "[" in reason and reason.endswith("]"):
        head, _, coords = reason[:-1].partition("[")
        parts = coords.split()
        if len(parts) == 2:
            where = f" at lat {float(parts[1]):.7f}, lon {float(parts[0]):.7f}"
        reason = head
    raise ValueError(
        f"polygon is not a simple area ({reason.lower()}{where}); reorder its points so "
        "edges do not cross, or split it"
    )


# --- heading modes: what the body faces on the leg that starts at a waypoint -----------------


class HeadingAlongTrack(_Model):
    """Face the direction of travel (the default)."""

    mode: Literal["along_track"] = "along_track"
    offset_deg: float = Field(0.0, ge=-180, le=180, description="added to the track, clockwise")


class HeadingHold(_Model):
    """Hold a fixed compass heading while moving in any direction."""

    mode: Literal["hold"] = "hold"
    heading_deg: float = Field(ge=0, lt=360, description="compass heading, clockwise from north")


class HeadingLookAt(_Model):
    """Keep the camera (body +x) on a point."""

    mode: Literal["look_at"] = "look_at"
    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)


class HeadingPan(_Model):
    """Swing the body side to side about the track, sinusoidally (paper 5.3)."""

    mode: Literal["pan"] = "pan"
    amplitude_deg: float = Field(45.0, gt=0, le=180)
    period_s: float = Field(8.0, gt=0)


class HeadingSpin(_Model):
    """Turn the body continuously while moving (paper 5.1)."""

    mode: Literal["spin"] = "spin"
    rate_deg_s: float = Field(30.0, description="clockwise positive, deg/s", ge=-360, le=360)


HeadingMode = Annotated[
    HeadingAlongTrack | HeadingHold | HeadingLookAt | HeadingPan | HeadingSpin,
    Field(discriminator="mode"),
]


class Scan(_Model):
    """A camera scan at a waypoint: the robot stops and turns the body through a sweep."""

    sweep_deg: float = Field(360.0, gt=0, le=360, description="360 for a full turn, else a sector")
    center_deg: float | None = Field(
        None, ge=0, lt=360, description="compass centre of a sector; None: the arrival heading"
    )
    rate_deg_s: float = Field(30.0, gt=0, le=360, description="body turn rate during the scan")
    frame_step_deg: float | None = Field(
        None, gt=0, le=360, description="a frame every this many degrees; None: camera default"
    )

    @property
    def duration_s(self) -> float:
        """Time the sweep takes at its rate, s."""
        return self.sweep_deg / self.rate_deg_s


class Waypoint(_Model):
    """A route point; pause, heading mode and speed apply from this point on."""

    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)
    name: Name = ""
    pause_s: float = Field(0.0, ge=0, le=86_400, description="wait here after arriving, s")
    heading: HeadingMode | None = Field(None, description="body heading from here on")
    speed_mps: float | None = Field(None, gt=0, le=10, description="cruise speed from here on")
    scan: Scan | None = None


SpeedProfile = Literal["conservative", "maximum"] | Annotated[float, Field(gt=0, le=10)]


class Route(_Model):
    """An ordered list of waypoints; routes[0] of a mission is primary, the rest backups."""

    id: Id
    name: Name = ""
    speed: SpeedProfile = "conservative"
    heading: HeadingMode = Field(default_factory=HeadingAlongTrack)
    waypoints: tuple[Waypoint, ...] = Field(min_length=1, max_length=MAX_WAYPOINTS_PER_ROUTE)
    properties: ForeignProperties


ObstacleKind = Literal[
    "building", "wall", "fence", "vehicle", "vegetation", "tree", "pole", "rock", "other"
]


class Obstacle(_Model):
    """A polygon (closed, first point not repeated) or a line with a width."""

    id: Id
    name: Name = ""
    kind: ObstacleKind = "other"
    shape: Literal["polygon", "line"] = "polygon"
    points: tuple[LatLon, ...] = Field(min_length=2, max_length=MAX_VERTICES)
    width_m: float = Field(0.3, gt=0, le=100, description="thickness of a line obstacle, m")
    height_m: float = Field(2.0, gt=0, le=200, description="for line of sight and 3D, m")
    properties: ForeignProperties

    @model_validator(mode="after")
    def _enough_points(self) -> Obstacle:
        if self.shape == "polygon" and len(self.points) < 3:
            raise ValueError("a polygon needs at least 3 points")
        if self.shape == "polygon":
            _check_ring(self.points)
        return self


class NoGoArea(_Model):
    """An area the robot must not enter (planner knowledge)."""

    id: Id
    name: Name = ""
    points: tuple[LatLon, ...] = Field(min_length=3, max_length=MAX_VERTICES)
    properties: ForeignProperties

    @field_validator("points")
    @classmethod
    def _simple(cls, points: tuple[LatLon, ...]) -> tuple[LatLon, ...]:
        _check_ring(points)
        return points


class Geofence(_Model):
    """The inclusion polygon: the robot must stay inside."""

    points: tuple[LatLon, ...] = Field(min_length=3, max_length=MAX_VERTICES)
    properties: ForeignProperties

    @field_validator("points")
    @classmethod
    def _simple(cls, points: tuple[LatLon, ...]) -> tuple[LatLon, ...]:
        _check_ring(points)
        return points


HazardKind = Literal["steep_bank", "ditch", "water", "soft_ground", "other"]


class Hazard(_Model):
    """Ground the sonar cannot see; entering it disables the robot."""

    id: Id
    name: Name = ""
    kind: HazardKind = "steep_bank"
    points: tuple[LatLon, ...] = Field(min_length=3, max_length=MAX_VERTICES)
    properties: ForeignProperties

    @field_validator("points")
    @classmethod
    def _simple(cls, points: tuple[LatLon, ...]) -> tuple[LatLon, ...]:
        _check_ring(points)
        return points


TargetKind = Literal["technical", "sniper", "ied", "vehicle", "person", "other"]


class Target(_Model):
    """Something the camera should identify."""

    id: Id
    name: Name = ""
    kind: TargetKind = "other"
    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)
    size_m: float = Field(2.0, gt=0, le=100, description="characteristic size, m")
    height_m: float = Field(1.5, ge=0, le=200, description="height above ground, m")
    properties: ForeignProperties


class PointOfInterest(_Model):
    """A place an imported file marked that is not on any route: shown on the map, not driven.

    Files from other tools carry points (GPX ``<wpt>``, KML and GeoJSON Points) that are often
    far from the route; splicing them in would rewrite the route. They are kept here instead,
    and the user can turn one into a scan stop in the editor.
    """

    id: Id
    name: Name = ""
    lat: float = Field(ge=-90.0, le=90.0)
    lon: float = Field(ge=-180.0, le=180.0)
    scan: Scan | None = Field(None, description="the scan the file gave it, used if made a stop")
    value: float = Field(
        1.0, ge=0, le=1e6, description="planner: what seeing it is worth (0: ignore it)"
    )
    properties: ForeignProperties


class InterestArea(_Model):
    """An area where threats are likely (planner knowledge); ``value`` is spread over it."""

    id: Id
    name: Name = ""
    points: tuple[LatLon, ...] = Field(min_length=3, max_length=MAX_VERTICES)
    value: float = Field(1.0, ge=0, le=1e6, description="what covering all of it is worth")
    properties: ForeignProperties

    @field_validator("points")
    @classmethod
    def _simple(cls, points: tuple[LatLon, ...]) -> tuple[LatLon, ...]:
        _check_ring(points)
        return points


SurveyTargetClass = Literal["ied", "person", "vehicle"]

# The planner's target classes as (size_m, height_m): DESIGN's camera section. Their critical
# dimension sqrt(size * height) sets the Johnson identification range (16, 48, 100 m by default).
SURVEY_TARGET_SIZES: Final[dict[str, tuple[float, float]]] = {
    "ied": (0.5, 0.2),
    "person": (0.5, 1.8),
    "vehicle": (2.0, 2.0),
}


class Survey(_Model):
    """What the planner is asked to do: find targets of one class in an area within the budget."""

    area: tuple[LatLon, ...] | None = Field(
        None, min_length=3, max_length=MAX_VERTICES, description="None: the geofence"
    )
    target_class: SurveyTargetClass = Field(
        "ied", description="the class to identify: sets the camera's Johnson range"
    )
    reserve_fraction: float = Field(
        0.1, ge=0, lt=1, description="share of the time budget the plan leaves unused"
    )
    end: LatLon | None = Field(None, description="where the plan ends; None: home (the origin)")

    @field_validator("area")
    @classmethod
    def _simple(cls, points: tuple[LatLon, ...] | None) -> tuple[LatLon, ...] | None:
        if points is not None:
            _check_ring(points)
        return points


class World(_Model):
    """What only the simulator sees: unknown obstacles, hazards and targets."""

    obstacles: tuple[Obstacle, ...] = Field((), max_length=MAX_ITEMS)
    hazards: tuple[Hazard, ...] = Field((), max_length=MAX_ITEMS)
    targets: tuple[Target, ...] = Field((), max_length=MAX_ITEMS)


class ProgressSettings(_Model):
    """Progress checker (Nav2 style): move more than radius_m within time_allowance_s."""

    radius_m: float = Field(3.0, gt=0, le=1000)
    time_allowance_s: float = Field(60.0, gt=0, le=86_400)


class SonarSettings(_Model):
    """Sonar reactions: slow below slow_range_m, avoid below avoid_range_m."""

    slow_range_m: float = Field(2.5, gt=0, le=6.0)
    avoid_range_m: float = Field(0.8, gt=0, le=6.0)
    avoid_duration_s: float = Field(3.0, gt=0, le=60)

    @model_validator(mode="after")
    def _ordered(self) -> SonarSettings:
        if self.avoid_range_m >= self.slow_range_m:
            raise ValueError("avoid_range_m must be below slow_range_m")
        return self


class Settings(_Model):
    """Mission-wide settings."""

    time_budget_s: float = Field(3600.0, gt=0, le=7 * 86_400)
    progress: ProgressSettings = Field(default_factory=ProgressSettings)
    sonar: SonarSettings = Field(default_factory=SonarSettings)
    waypoint_radius_m: float = Field(3.0, gt=0, le=100, description="arrival acceptance radius")
    perfect_sensing: bool = Field(False, description="no sensor noise: for deterministic checks")
    robot: dict[str, Any] = Field(
        default_factory=dict, description="RobotConfig overrides (nested), e.g. sensor noise"
    )

    @field_validator("robot")
    @classmethod
    def _robot_overrides_valid(cls, value: dict[str, Any]) -> dict[str, Any]:
        from weed_core.robot.config import RobotConfig

        RobotConfig().with_overrides(value)
        return value


class ScanPoint(NamedTuple):
    """A waypoint that scans: its route, its index in the route, the waypoint itself."""

    route_id: str
    waypoint_index: int
    waypoint: Waypoint

    @property
    def scan(self) -> Scan:
        """The waypoint's scan."""
        assert self.waypoint.scan is not None  # a ScanPoint is only built for scanning waypoints
        return self.waypoint.scan


class Mission(_Model):
    """A whole mission: origin, routes, planner knowledge, the simulator's world, settings."""

    format: Literal["weed-mission"] = FORMAT_NAME
    version: Literal[1] = FORMAT_VERSION
    name: Name = "untitled"
    description: Annotated[str, Field(max_length=20_000)] = ""
    origin: LatLon
    routes: tuple[Route, ...] = Field(min_length=1, max_length=MAX_ROUTES)
    obstacles: tuple[Obstacle, ...] = Field((), max_length=MAX_ITEMS)
    nogo: tuple[NoGoArea, ...] = Field((), max_length=MAX_ITEMS)
    geofence: Geofence | None = None
    world: World = Field(default_factory=World)
    settings: Settings = Field(default_factory=Settings)
    rally_points: tuple[LatLon, ...] = Field(
        (), max_length=MAX_ITEMS, description="safe places to go when aborting (QGC rally points)"
    )
    points_of_interest: tuple[PointOfInterest, ...] = Field(
        (),
        max_length=MAX_ITEMS,
        description="imported places not on a route; the robot does not drive to them",
    )
    survey: Survey | None = Field(None, description="the planner's task; None: no plan asked")
    interest_areas: tuple[InterestArea, ...] = Field(
        (), max_length=MAX_ITEMS, description="planner: where threats are likely, with a value"
    )

    @model_validator(mode="after")
    def _unique_ids(self) -> Mission:
        seen: dict[str, str] = {}
        groups: list[tuple[str, tuple[Any, ...]]] = [
            ("routes", self.routes),
            ("obstacles", self.obstacles),
            ("nogo", self.nogo),
            ("world.obstacles", self.world.obstacles),
            ("world.hazards", self.world.hazards),
            ("world.targets", self.world.targets),
            ("points_of_interest", self.points_of_interest),
            ("interest_areas", self.interest_areas),
        ]
        for group, items in groups:
            for i, item in enumerate(items):
                if item.id in seen:
                    raise ValueError(
                        f"{group}[{i}].id: duplicate id {item.id!r} (first used in {seen[item.id]})"
                    )
                seen[item.id] = f"{group}[{i}]"
        return self

    @property
    def primary(self) -> Route:
        """The primary route (priority 0)."""
        return self.routes[0]

    @property
    def backups(self) -> tuple[Route, ...]:
        """Backup routes in the order they are tried."""
        return self.routes[1:]

    @property
    def scan_points(self) -> tuple[ScanPoint, ...]:
        """Every waypoint with a scan, over all routes in order."""
        return tuple(
            ScanPoint(route.id, index, wp)
            for route in self.routes
            for index, wp in enumerate(route.waypoints)
            if wp.scan is not None
        )

    def route_speed_mps(self, route: Route, conservative_mps: float, maximum_mps: float) -> float:
        """Resolve a route's speed profile to m/s."""
        if route.speed == "conservative":
            return conservative_mps
        if route.speed == "maximum":
            return maximum_mps
        return float(route.speed)


def compass_deg_to_enu_rad(compass_deg: float) -> float:
    """Convert a compass heading (deg, clockwise from north) to ENU yaw (rad, CCW from east)."""
    return math.remainder(math.radians(90.0 - compass_deg), 2.0 * math.pi)


def enu_rad_to_compass_deg(yaw_rad: float) -> float:
    """Convert ENU yaw (rad, CCW from east) to a compass heading in [0, 360) degrees."""
    return (90.0 - math.degrees(yaw_rad)) % 360.0
