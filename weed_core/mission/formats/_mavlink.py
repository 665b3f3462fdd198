"""MAVLink mission items shared by the QGC ``.plan`` and WPL ``.waypoints`` formats.

A route maps to NAV_WAYPOINT items (param 1 = hold time, the waypoint's pause) with
DO_CHANGE_SPEED (param 2 = m/s) after a waypoint whose speed changes, and a waypoint's scan as
turns in place after it (NAV_SET_YAW_SPEED, see :mod:`._mav_scans`); reading also accepts
LOITER_TIME (param 1 = seconds) and SPLINE_WAYPOINT as waypoints and NAV_DELAY (param 1 =
seconds) as more pause at the waypoint before it. Commands a ground robot has
no use for (take-off, land, camera triggers) are skipped and noted. A speed above the robot's
maximum is clamped to it with a note (air-vehicle plans ask for 15 m/s), never refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Final

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import (
    Change,
    changed,
    check_latlon,
    dropped,
    interpreted,
)
from weed_core.mission.formats._mav_scans import (
    NAV_SET_YAW_SPEED,
    is_scan_turn,
    scan_of_turns,
    scan_turns,
)
from weed_core.mission.model import Mission, Route, Scan
from weed_core.robot.config import RobotConfig

NAV_WAYPOINT: Final = 16
NAV_LOITER_UNLIM: Final = 17
NAV_LOITER_TURNS: Final = 18
NAV_LOITER_TIME: Final = 19
NAV_RETURN_TO_LAUNCH: Final = 20
NAV_LAND: Final = 21
NAV_TAKEOFF: Final = 22
NAV_SPLINE_WAYPOINT: Final = 82
NAV_DELAY: Final = 93
DO_JUMP: Final = 177
DO_CHANGE_SPEED: Final = 178

FRAME_GLOBAL: Final = 0
FRAME_MISSION: Final = 2
FRAME_GLOBAL_RELATIVE_ALT: Final = 3
_GLOBAL_FRAMES: Final = {0, 3, 5, 6, 10, 11}  # positions in lat/lon (int variants included)
_NAV_POSITION: Final = {NAV_WAYPOINT, NAV_LOITER_TIME, NAV_SPLINE_WAYPOINT}


def command_name(command: int) -> str:
    """Name a MAV_CMD as MAVLink does (``MAV_CMD_DO_CHANGE_SPEED``), from pymavlink's enums.

    The ArduPilot dialect is a superset of common (it adds ArduPilot's own commands, such as
    DO_JUMP_TAG's neighbours); it is imported on first use (about 30 ms), only when a file
    holds a command the reader skips.
    """
    from pymavlink.dialects.v20 import ardupilotmega  # type: ignore[import-untyped]

    entry = ardupilotmega.enums["MAV_CMD"].get(command)
    if entry is None or entry.name.endswith("_ENUM_END"):
        return f"command {command} (not a MAVLink command)"
    return str(entry.name)


@dataclass(frozen=True)
class MavItem:
    """One mission item: command, frame and its seven params (None stands for NaN)."""

    label: str  # where it came from, for messages: "mission.items[3]" or "line 5"
    command: int
    frame: int
    params: tuple[float | None, ...]

    def param_field(self, n: int) -> str:
        """Name param ``n`` (1-7) the way the file does: ``params[1]`` or ``param2``."""
        if self.label.startswith("mission"):
            return f"params[{n - 1}]"  # a .plan's JSON array, 0-based
        return f"param{n}"  # a WPL row's column, as QGC names it

    def param_where(self, n: int) -> str:
        """Name the item and param ``n``: ``mission.items[3].params[1]``, ``line 5 param2``."""
        sep = "." if self.label.startswith("mission") else " "
        return f"{self.label}{sep}{self.param_field(n)}"


def clamp_speed(speed_mps: float, where: str, notes: list[Change]) -> float:
    """Return a speed the robot can drive: above its maximum, the maximum (with a note)."""
    top = RobotConfig().maximum_speed_mps
    if speed_mps <= top:
        return speed_mps
    notes.append(
        changed(
            where,
            f"speed {speed_mps:g} m/s is above the robot's {top:g} m/s maximum; "
            f"clamped to {top:g} m/s",
        )
    )
    return top


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


MAX_HOLD_S: Final = 86_400.0


def items_to_route(
    items: list[MavItem],
    file: str,
    notes: list[Change],
    route_id: str = "primary",
    sources: list[MavItem] | None = None,
    home: tuple[float, float] | None = None,
    zero_is_here: bool = True,
) -> dict[str, Any]:
    """Build a plain-data route from mission items; raise MissionError on a broken item.

    ``sources``, when given, receives the item each waypoint came from, so a later problem
    with waypoint k can be named by its place in the file. A position item at latitude 0,
    longitude 0 is read as ArduPilot reads it when ``zero_is_here`` (see :func:`_here`),
    from ``home`` when it comes first; else it is refused.
    """
    waypoints: list[dict[str, Any]] = []
    route_speed: float | None = None
    turns: list[tuple[float | None, ...]] = []  # the scan turns since the last waypoint
    for item in items:
        p = item.params
        if is_scan_turn(item.command, p) and waypoints:
            turns.append(p)
            continue
        _end_scan(waypoints, turns)
        if item.command in _NAV_POSITION:
            if item.frame not in _GLOBAL_FRAMES:
                raise MissionError.single(
                    file, item.label, "frame", f"frame {item.frame} has no latitude/longitude"
                )
            lat, lon = p[4], p[5]
            if lat is None or lon is None:
                raise MissionError.single(
                    file, item.label, "params", "param 5 and 6 (lat, lon) must be numbers"
                )
            check_latlon(lat, lon, file, item.label, "params 5-6 (lat, lon)")
            if lat == 0 and lon == 0:
                here = _here(item, waypoints, home, zero_is_here, file, notes)
                if here is None:
                    continue  # the robot stays at the previous waypoint
                lat, lon = here
            wp: dict[str, Any] = {"lat": lat, "lon": lon}
            hold = p[0]
            if _number(hold) and hold is not None and hold > 0:
                if hold > MAX_HOLD_S:
                    raise MissionError.single(
                        file,
                        item.label,
                        item.param_field(1),
                        f"hold time {hold:g} s is more than a day ({MAX_HOLD_S:g} s)",
                    )
                wp["pause_s"] = hold
            waypoints.append(wp)
            if sources is not None:
                sources.append(item)
        elif item.command == NAV_DELAY and waypoints and _number(p[0]) and (p[0] or 0) > 0:
            pause = waypoints[-1].get("pause_s", 0.0) + (p[0] or 0.0)
            if pause > MAX_HOLD_S:
                raise MissionError.single(
                    file,
                    item.label,
                    item.param_field(1),
                    f"delay {p[0]:g} s makes a pause of more than a day ({MAX_HOLD_S:g} s)",
                )
            waypoints[-1]["pause_s"] = pause
        elif item.command == DO_CHANGE_SPEED:
            speed = p[1]
            if not _number(speed) or speed is None or speed <= 0:
                continue  # -1 or 0: "no change" in MAVLink
            speed = clamp_speed(speed, item.param_where(2), notes)
            if waypoints:
                waypoints[-1]["speed_mps"] = speed
            else:
                route_speed = speed
        else:
            name = command_name(item.command)
            if item.command == NAV_SET_YAW_SPEED:
                name += " while driving"  # a turn in place after a waypoint is its scan
            notes.append(
                dropped(f"{name} ignored (no meaning for a ground robot route)", item.label)
            )
    _end_scan(waypoints, turns)
    if not waypoints:
        raise MissionError.single(file, "mission", "items", "no waypoint (NAV_WAYPOINT) found")
    route: dict[str, Any] = {"id": route_id, "waypoints": waypoints}
    if route_speed is not None:
        route["speed"] = profile_of(route_speed)
    return route


def _here(
    item: MavItem,
    waypoints: list[dict[str, Any]],
    home: tuple[float, float] | None,
    zero_is_here: bool,
    file: str,
    notes: list[Change],
) -> tuple[float, float] | None:
    """Resolve a position item at 0, 0: "where the vehicle is", as ArduPilot reads it.

    ArduPilot's ``Location::sanitize`` replaces latitude and longitude 0 by the vehicle's
    position when the item starts (ArduRover's ``end-mission.txt`` ends so): the previous
    waypoint, reached by then, or home for the first item. A further waypoint there adds
    only its hold, so it is merged into the previous one (None is returned); the first item
    becomes a waypoint at home. Without ``zero_is_here`` (a PX4 plan, which takes 0, 0 as a
    place in the Gulf of Guinea) or without home to stand for, it is refused.
    """
    meaning = "latitude 0, longitude 0 means 'where the vehicle is' to ArduPilot"
    if not zero_is_here:
        raise MissionError.single(
            file,
            item.label,
            "params 5-6 (lat, lon)",
            f"{meaning}, but this plan is not for ArduPilot; give the waypoint a position",
        )
    hold = item.params[0]
    if waypoints:
        previous = waypoints[-1]
        if _number(hold) and hold is not None and hold > 0:
            previous["pause_s"] = previous.get("pause_s", 0.0) + hold
        notes.append(
            interpreted(
                item.label,
                f"{meaning}: the robot stays at the previous waypoint "
                f"({previous['lat']:.6f}, {previous['lon']:.6f})"
                + (f" for {hold:g} s more" if _number(hold) and hold and hold > 0 else ""),
            )
        )
        return None
    if home is None:
        raise MissionError.single(
            file,
            item.label,
            "params 5-6 (lat, lon)",
            f"{meaning}; the first waypoint has no earlier position or home to stand for",
        )
    notes.append(
        interpreted(
            item.label, f"{meaning}: the first waypoint, so home ({home[0]:.6f}, {home[1]:.6f})"
        )
    )
    return home


def _end_scan(waypoints: list[dict[str, Any]], turns: list[tuple[float | None, ...]]) -> None:
    """Give the last waypoint the scan its turns make, and forget the turns."""
    if turns and waypoints:
        scan = scan_of_turns(turns)
        if scan is not None:
            waypoints[-1]["scan"] = scan
    turns.clear()


def profile_of(speed_mps: float) -> str | float:
    config = RobotConfig()
    if speed_mps == config.conservative_speed_mps:
        return "conservative"
    if speed_mps == config.maximum_speed_mps:
        return "maximum"
    return speed_mps


def route_speed_mps(mission: Mission, route: Route) -> float:
    """Resolve a route's speed profile with the default robot's speeds."""
    config = RobotConfig()
    return mission.route_speed_mps(route, config.conservative_speed_mps, config.maximum_speed_mps)


def route_to_items(mission: Mission, lost: list[Change]) -> list[MavItem]:
    """Turn the primary route into items (speed first, then waypoints); note what is lost."""
    route = mission.primary
    items = [
        MavItem(
            "speed",
            DO_CHANGE_SPEED,
            FRAME_MISSION,
            (1.0, route_speed_mps(mission, route), -1.0, 0.0, 0.0, 0.0, 0.0),
        )
    ]
    for wp in route.waypoints:
        params = (wp.pause_s, 0.0, 0.0, None, wp.lat, wp.lon, 0.0)
        items.append(MavItem("wp", NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, params))
        if wp.scan is not None:
            turns = scan_turns(wp.scan)
            items.extend(MavItem("scan", NAV_SET_YAW_SPEED, FRAME_MISSION, t) for t in turns)
        if wp.speed_mps is not None:
            speed = (1.0, wp.speed_mps, -1.0, 0.0, 0.0, 0.0, 0.0)
            items.append(MavItem("speed", DO_CHANGE_SPEED, FRAME_MISSION, speed))
    lost.extend(dropped(what) for what in common_drops(mission))
    return items


def common_drops(mission: Mission) -> list[str]:
    """Say what a MAVLink mission cannot hold, whatever the file around it."""
    out: list[str] = []
    if mission.backups:
        out.append(f"{len(mission.backups)} backup route(s): MAVLink holds one mission")
    route = mission.primary
    default_rate = Scan().rate_deg_s
    scans = [w.scan for w in route.waypoints if w.scan is not None]
    tuned = [s for s in scans if s.rate_deg_s != default_rate or s.frame_step_deg is not None]
    if tuned:
        out.append(
            f"the turn rate and frame step of {len(tuned)} scan(s): a scan is written as "
            "turns in place (NAV_SET_YAW_SPEED), which the rover makes at its own turn rate"
        )
    headings = sum(1 for w in route.waypoints if w.heading is not None)
    if headings or route.heading.mode != "along_track":
        out.append("heading modes (a rover faces along its track)")
    if any(w.name for w in route.waypoints) or route.name or route.id != "primary":
        out.append("route and waypoint names and the route id")
    world = mission.world
    if world.obstacles or world.hazards or world.targets:
        out.append("the simulator's world (unknown obstacles, hazards, targets)")
    if mission.points_of_interest:
        out.append(f"{len(mission.points_of_interest)} point(s) of interest")
    out.append("mission name, description and settings")
    return out
