"""Prepare a run for 3D replay: everything the scene needs, computed once per loaded run.

A :class:`ReplayRun` holds the run's arrays (:class:`~weed_core.runlog.data.RunData`) plus the
static geometry derived from them and from the mission inside the log, so that a browser
connecting to the replay only costs sending, never recomputing. Positions are local ENU metres
at the mission origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, get_args

import numpy as np
from shapely.geometry import Polygon

from app.replay import geometry as g
from app.replay.pictures import Picture
from weed_core.geo import LocalFrame
from weed_core.mission.model import Mission, Obstacle
from weed_core.outcome import outcome_of, outcome_text
from weed_core.records import EventKind
from weed_core.robot.config import RobotConfig
from weed_core.runlog.data import RunData

# The editor's route colours (static/js/routes.js ROUTE_COLOURS), so a route looks the same in
# the map and in the replay: primary blue, backup 1 orange, backup 2 green, ...
ROUTE_COLOURS: tuple[tuple[int, int, int], ...] = (
    (21, 101, 192),
    (239, 108, 0),
    (46, 125, 50),
    (142, 36, 170),
    (0, 131, 143),
    (109, 76, 65),
    (194, 24, 91),
    (84, 110, 122),
)
KIND_COLOURS: dict[str, tuple[int, int, int]] = {
    "building": (150, 140, 130),
    "wall": (120, 110, 100),
    "fence": (110, 90, 60),
    "vehicle": (90, 100, 120),
    "tree": (60, 130, 60),
    "vegetation": (90, 150, 80),
}
DEFAULT_OBSTACLE_COLOUR = (120, 120, 120)
WORLD_COLOUR = (230, 60, 60)  # world-only items: what the planner did not know
NOGO_COLOUR = (255, 80, 80)
# The editor's map draws the geofence green and dashed (static/js/features.js STYLES.geofence,
# #2e7d32, dashes 12 px, gaps 5 px): the 3D scene draws it the same, its dashes in metres.
GEOFENCE_COLOUR = (46, 125, 50)
GEOFENCE_DASH_FRACTION = 1.0 / 120.0  # dash length per metre of the fence's larger side
GEOFENCE_GAP_RATIO = 5.0 / 12.0
HAZARD_COLOUR = (160, 90, 30)
TARGET_FOUND_COLOUR = (255, 200, 0)
TARGET_MISSED_COLOUR = (150, 0, 200)
# The simulator's event kinds that get no label, and why; every other EventKind is labelled, so
# a kind added to weed_core.records is shown until someone decides otherwise.
UNLABELLED_EVENTS: dict[str, str] = {
    "leg_start": "every leg starts where a waypoint_reached is labelled",
    "scan_frame": "drawn as frustums",
    "scan_end": "the scan_start label marks the scan",
    "target_detected": "seen, not identified: the target's colour says it was not identified",
    "sonar_slow": "many a minute when near obstacles; the speed plot shows them",
    "sonar_clear": "the end of a sonar_slow",
    "avoidance_end": "the avoidance_start label marks the avoidance",
}
LABELLED_EVENTS = frozenset(get_args(EventKind)) - UNLABELLED_EVENTS.keys()
# Frequent events that on a large scene would bury the robot and the track under labels; there
# they are only stops of the Previous/Next event buttons.
FREQUENT_EVENTS = frozenset({"waypoint_reached", "scan_start", "mission_start"})
LARGE_SCENE_M = 300.0
MAX_EVENT_LABELS = 60
EVENT_LABEL_CELL_M = 3.0  # events closer than this share a label (small scenes)
# On a large scene labels a few metres apart overlap into a smear at overview distance: the
# cell grows with the scene so labels stay about a label's width apart on screen.
EVENT_LABEL_CELL_FRACTION = 1.0 / 12.0
MAX_WORLD_LABELS = 100


# What the legend lists after the track, the robot and the routes: (colour, meaning).
LEGEND_ITEMS: tuple[tuple[tuple[int, int, int], str], ...] = (
    (GEOFENCE_COLOUR, "geofence"),
    (NOGO_COLOUR, "no-go area"),
    (KIND_COLOURS["building"], "known obstacle (by kind)"),
    (WORLD_COLOUR, "world only: obstacle the planner did not know"),
    (HAZARD_COLOUR, "world only: hazard"),
    (TARGET_FOUND_COLOUR, "target identified"),
    (TARGET_MISSED_COLOUR, "target not identified"),
    ((130, 130, 150), "camera frames (red: a target in view)"),
    ((40, 40, 40), "camera pictures of the log, in their frustums"),
)


@dataclass(frozen=True)
class Label:
    """A text label at a point of the local frame."""

    text: str
    position_m: tuple[float, float, float]


@dataclass(frozen=True)
class MeshGroup:
    """A merged mesh drawn with one colour and opacity."""

    name: str
    mesh: g.Mesh
    colour: tuple[int, int, int]
    opacity: float | None = None


@dataclass
class ReplayRun:
    """One run made ready for replay (static geometry plus the time series it came from)."""

    run_id: str
    title: str
    data: RunData
    config: RobotConfig
    mission: Mission | None
    extent_m: tuple[float, float, float, float]  # x_min, y_min, x_max, y_max
    meshes: list[MeshGroup] = field(default_factory=list)
    routes: list[tuple[str, g.F32, tuple[int, int, int]]] = field(default_factory=list)
    track: g.F32 = field(default_factory=lambda: np.zeros((0, 2, 3), np.float32))
    frustums: g.F32 = field(default_factory=lambda: np.zeros((0, 2, 3), np.float32))
    frustums_hit: g.F32 = field(default_factory=lambda: np.zeros((0, 2, 3), np.float32))
    labels: list[Label] = field(default_factory=list)
    pictures: list[Picture] = field(default_factory=list)  # textured frustums, see pictures.py
    event_times_s: g.F64 = field(default_factory=lambda: np.zeros(0))
    t0_s: float = 0.0

    @property
    def duration_s(self) -> float:
        """Replay length, s (time is shown from the first state sample)."""
        return self.data.duration_s

    @property
    def outcome(self) -> str | None:
        """The mission's outcome as the product words it ("failed: disabled"), when logged."""
        outcome = outcome_of("completed", self.data.info.summary)
        return None if outcome is None else outcome_text(outcome)


def _config(data: RunData) -> RobotConfig:
    raw = data.info.robot_config
    return RobotConfig.model_validate(raw) if raw else RobotConfig()


def _mission(data: RunData) -> Mission | None:
    raw: dict[str, Any] | None = data.info.mission
    if not raw:
        return None
    try:
        return Mission.model_validate(raw)
    except ValueError:
        # A log whose mission no longer validates still replays: the track is the point.
        return None


def _xy(frame: LocalFrame, pts: Any) -> g.F64:
    lat = np.array([p.lat for p in pts], np.float64)
    lon = np.array([p.lon for p in pts], np.float64)
    x, y = frame.to_local_array(lat, lon)
    return np.stack([x, y], axis=1)


def _obstacle_mesh(frame: LocalFrame, ob: Obstacle) -> g.Mesh:
    xy = _xy(frame, ob.points)
    if ob.shape == "line":
        return g.wall(xy, ob.width_m, ob.height_m)
    poly = Polygon(xy)
    if not poly.is_valid:
        poly = poly.buffer(0)
    if isinstance(poly, Polygon):
        return g.prism(poly, 0.0, ob.height_m)
    return g.Mesh.merge([g.prism(p, 0.0, ob.height_m) for p in getattr(poly, "geoms", [])])


def _flat(frame: LocalFrame, pts: Any, z_m: float) -> g.Mesh:
    poly = Polygon(_xy(frame, pts))
    return g.prism(poly if poly.is_valid else poly.buffer(0), z_m, z_m + 0.02)


def _mission_geometry(run: ReplayRun, frame: LocalFrame, mission: Mission) -> None:
    by_kind: dict[str, list[g.Mesh]] = {}
    for ob in mission.obstacles:
        by_kind.setdefault(ob.kind, []).append(_obstacle_mesh(frame, ob))
    for kind, meshes in by_kind.items():
        colour = KIND_COLOURS.get(kind, DEFAULT_OBSTACLE_COLOUR)
        run.meshes.append(MeshGroup(f"obstacles/known_{kind}", g.Mesh.merge(meshes), colour))
    world = mission.world
    world_meshes = [_obstacle_mesh(frame, ob) for ob in world.obstacles]
    run.meshes.append(MeshGroup("obstacles/world", g.Mesh.merge(world_meshes), WORLD_COLOUR, 0.55))
    for ob in world.obstacles[:MAX_WORLD_LABELS]:
        c = _xy(frame, ob.points).mean(axis=0)
        text = f"world only: {ob.kind} {ob.name or ob.id}"
        run.labels.append(Label(text, (float(c[0]), float(c[1]), ob.height_m + 0.5)))
    hazards = [_flat(frame, hz.points, 0.01) for hz in world.hazards]
    run.meshes.append(MeshGroup("hazards", g.Mesh.merge(hazards), HAZARD_COLOUR, 0.5))
    for hz in world.hazards[:MAX_WORLD_LABELS]:
        c = _xy(frame, hz.points).mean(axis=0)
        run.labels.append(Label(f"world only: {hz.kind} {hz.name or hz.id}", (c[0], c[1], 0.5)))
    nogo = [_flat(frame, n.points, 0.005) for n in mission.nogo]
    run.meshes.append(MeshGroup("nogo", g.Mesh.merge(nogo), NOGO_COLOUR, 0.3))
    identified = {tid for ids in run.data.frame_targets for tid in ids}
    found: list[g.Mesh] = []
    missed: list[g.Mesh] = []
    for tg in world.targets:
        x, y = frame.to_local(tg.lat, tg.lon)
        s = tg.size_m
        part = g.box((s, s, max(tg.height_m, 0.2)), (x, y, max(tg.height_m, 0.2) / 2))
        (found if tg.id in identified else missed).append(part)
        state = "identified" if tg.id in identified else "not identified"
        run.labels.append(Label(f"target {tg.name or tg.id} ({state})", (x, y, s + 1.0)))
    run.meshes.append(MeshGroup("targets/identified", g.Mesh.merge(found), TARGET_FOUND_COLOUR))
    run.meshes.append(MeshGroup("targets/missed", g.Mesh.merge(missed), TARGET_MISSED_COLOUR))
    for i, route in enumerate(mission.routes):
        xy = _xy(frame, route.waypoints)
        seg = g.polyline_segments(xy[:, 0], xy[:, 1], 0.05)
        colour = ROUTE_COLOURS[i % len(ROUTE_COLOURS)]
        run.routes.append((f"routes/{i}_{route.id}", seg, colour))
    if mission.geofence is not None:
        xy = _xy(frame, mission.geofence.points)
        xy = np.concatenate([xy, xy[:1]])
        side = float(max(np.ptp(xy[:, 0]), np.ptp(xy[:, 1]), 10.0))
        dash = max(1.0, side * GEOFENCE_DASH_FRACTION)
        fence = g.dashed_segments(xy[:, 0], xy[:, 1], 0.05, dash, dash * GEOFENCE_GAP_RATIO)
        run.routes.append(("geofence", fence, GEOFENCE_COLOUR))


def _extent(data: RunData, run: ReplayRun) -> tuple[float, float, float, float]:
    xs = [data.x_m[np.isfinite(data.x_m)]]
    ys = [data.y_m[np.isfinite(data.y_m)]]
    for _, seg, _ in run.routes:
        xs.append(seg[:, :, 0].ravel().astype(np.float64))
        ys.append(seg[:, :, 1].ravel().astype(np.float64))
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    if len(x) == 0:
        return (-10.0, -10.0, 10.0, 10.0)
    return (float(x.min()), float(y.min()), float(x.max()), float(y.max()))


def position_at(data: RunData, t_s: float) -> tuple[float, float]:
    """Interpolate the robot's position at a time (clamped to the run)."""
    if len(data.t_s) == 0:
        return (0.0, 0.0)
    return (float(np.interp(t_s, data.t_s, data.x_m)), float(np.interp(t_s, data.t_s, data.y_m)))


def _event_labels(data: RunData, events: list[dict[str, Any]], span_m: float) -> list[Label]:
    """One label per place: events close together share it (laps, scans at a corner).

    "Close" is a cell of a few metres, or a 12th of the scene's span when that is larger.
    """
    cell = max(EVENT_LABEL_CELL_M, span_m * EVENT_LABEL_CELL_FRACTION)
    groups: dict[tuple[int, int], list[tuple[float, float, dict[str, Any]]]] = {}
    for ev in events:
        x, y = position_at(data, float(ev["t_s"]))
        key = (round(x / cell), round(y / cell))
        groups.setdefault(key, []).append((x, y, ev))
    labels: list[Label] = []
    for items in list(groups.values())[:MAX_EVENT_LABELS]:
        x, y, ev = items[0]
        kind = str(ev["kind"]).replace("_", " ")
        text = f"{float(ev['t_s']):.0f} s {kind}: {str(ev.get('message', ''))[:30]}"
        if len(items) > 1:
            kinds = sorted({str(e["kind"]).replace("_", " ") for _, _, e in items[1:]})
            text += f" (+{len(items) - 1} more: {', '.join(kinds)})"
        labels.append(Label(text, (x, y, 1.2)))
    return labels


def _declutter(labels: list[Label], cell_m: float) -> list[Label]:
    """Merge labels that share a cell of cell_m into the first one, "(+n more)" added.

    Target and world labels come before event labels, so where they meet the item keeps its
    name and the events become a count.
    """
    groups: dict[tuple[int, int], list[Label]] = {}
    for label in labels:
        x, y, _ = label.position_m
        groups.setdefault((round(x / cell_m), round(y / cell_m)), []).append(label)
    out = []
    for items in groups.values():
        first = items[0]
        extra = sum(count_of(label) for label in items[1:])
        text = strip_count(first.text)
        total = count_of(first) - 1 + extra
        out.append(Label(f"{text} (+{total} more)" if total else text, first.position_m))
    return out


def count_of(label: Label) -> int:
    """How many labels one label stands for (itself plus its "(+n more...)")."""
    _, sep, tail = label.text.rpartition(" (+")
    number = tail.split(" ", 1)[0]
    return 1 + int(number) if sep and number.isdigit() and " more" in tail else 1


def strip_count(text: str) -> str:
    """Return a label's text without its "(+n more...)" suffix."""
    head, sep, tail = text.rpartition(" (+")
    return head if sep and " more" in tail else text


def run_title(data: RunData, name: str) -> str:
    """Return a replay's title: the run's name and, when its log says, the mission's outcome.

    A log ends with the mission's summary, so a replay of a robot disabled on a bank is
    titled "... · failed: disabled", never as if it had completed.
    """
    outcome = outcome_of("completed", data.info.summary)  # a log read back: the job has ended
    return name if outcome is None else f"{name} · {outcome_text(outcome)}"


def prepare_run(
    run_id: str, data: RunData, title: str | None = None, pictures: list[Picture] | None = None
) -> ReplayRun:
    """Compute a run's static replay geometry (done once when a run is opened).

    ``pictures`` are the log's camera pictures (:func:`app.replay.pictures.load_pictures`),
    drawn as frustums showing what the camera saw.
    """
    mission = _mission(data)
    frame = LocalFrame(data.info.origin_lat, data.info.origin_lon)
    run = ReplayRun(
        run_id=run_id,
        title=run_title(data, title or (mission.name if mission else run_id)),
        data=data,
        config=_config(data),
        mission=mission,
        extent_m=(0.0, 0.0, 0.0, 0.0),
        t0_s=float(data.t_s[0]) if len(data.t_s) else 0.0,
        pictures=list(pictures or []),
    )
    if mission is not None:
        _mission_geometry(run, frame, mission)
    run.track = g.polyline_segments(data.x_m, data.y_m, 0.03)
    run.frustums = g.frustum_segments(
        data.frame_x_m, data.frame_y_m, data.frame_yaw_rad, data.frame_hfov_rad
    )
    hit = np.array([len(t) > 0 for t in data.frame_targets], bool)
    if len(hit) == len(data.frame_t_s) and hit.any():
        run.frustums_hit = g.frustum_segments(
            data.frame_x_m[hit], data.frame_y_m[hit], data.frame_yaw_rad[hit],
            data.frame_hfov_rad[hit],
        )  # fmt: skip
    run.extent_m = _extent(data, run)
    labelled = [e for e in data.events if e.get("kind") in LABELLED_EVENTS]
    x0, y0, x1, y1 = run.extent_m
    span = max(x1 - x0, y1 - y0)
    shown = [e for e in labelled if span < LARGE_SCENE_M or e.get("kind") not in FREQUENT_EVENTS]
    run.labels += _event_labels(data, shown, span)
    if span >= LARGE_SCENE_M:
        run.labels = _declutter(run.labels, span * EVENT_LABEL_CELL_FRACTION)
    run.event_times_s = np.unique(np.array([float(e["t_s"]) for e in labelled], np.float64))
    return run


def grid_size_m(run: ReplayRun) -> tuple[float, float, tuple[float, float]]:
    """Return the ground grid's width, height (m) and centre, a margin around everything."""
    x0, y0, x1, y1 = run.extent_m
    width = max(20.0, math.ceil((x1 - x0 + 20.0) / 10.0) * 10.0)
    height = max(20.0, math.ceil((y1 - y0 + 20.0) / 10.0) * 10.0)
    return width, height, ((x0 + x1) / 2.0, (y0 + y1) / 2.0)
