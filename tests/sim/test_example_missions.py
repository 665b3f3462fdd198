"""Every example in missions/ validates, is reproducible, converts everywhere and back, and
sets up the scenario its description promises."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from shapely.geometry import LineString, Point, Polygon

from weed_core.geo import LocalFrame, distance_m
from weed_core.mission.checks import check_mission, estimate_mission
from weed_core.mission.formats import FORMATS, load_mission, read_mission, write_mission
from weed_core.mission.model import Mission
from weed_core.robot.config import RobotConfig
from weed_core.sensors.camera import johnson_range_m

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FILES = sorted(MISSIONS.glob("*.mission.json"))
EXPECTED = {
    "mod-qe1-road.mission.json",
    "mod-qe1-road-scans.mission.json",
    "mod-qe2-technical.mission.json",
    "mod-qe3-village.mission.json",
    "mod-finale.mission.json",
}


def _local(mission: Mission) -> LocalFrame:
    return LocalFrame(mission.origin.lat, mission.origin.lon)


def _path(mission: Mission, route_index: int = 0) -> LineString:
    frame = _local(mission)
    return LineString([frame.to_local(w.lat, w.lon) for w in mission.routes[route_index].waypoints])


def test_all_examples_are_there() -> None:
    assert {f.name for f in FILES} == EXPECTED


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_example_validates_and_is_described(path: Path) -> None:
    mission = load_mission(path)
    assert mission.description and "Intended outcome" in mission.description
    assert abs(mission.origin.lat - 51.18) < 0.05 and abs(mission.origin.lon + 2.03) < 0.05


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_example_converts_and_back(path: Path, fmt: str) -> None:
    mission = load_mission(path)
    out = write_mission(mission, fmt)
    back = read_mission(out.data, f"{path.stem}{out.extension}")
    if FORMATS[fmt].lossless:
        assert back == mission and out.dropped == []
        return
    assert out.dropped, "a lossy export must say what it dropped"
    got, want = back.primary.waypoints, mission.primary.waypoints
    assert len(got) == len(want)
    for a, b in zip(got, want, strict=True):
        assert abs(a.lat - b.lat) <= 1e-7 and abs(a.lon - b.lon) <= 1e-7


@pytest.mark.slow
def test_committed_examples_match_the_generator() -> None:
    sys.path.insert(0, str(MISSIONS))
    try:
        import make_examples
    finally:
        sys.path.remove(str(MISSIONS))
    for name, (build, expected_warnings) in make_examples.EXAMPLES.items():
        built = build()
        assert built == load_mission(MISSIONS / name), f"{name} is stale: run make_examples.py"
        assert {w.code for w in check_mission(built)} == expected_warnings


def test_qe1_is_a_500_m_road_and_a_40_m_right_turn() -> None:
    m = load_mission(MISSIONS / "mod-qe1-road.mission.json")
    wps = m.primary.waypoints
    assert len(wps) <= 6
    assert distance_m(wps[0].lat, wps[0].lon, wps[-2].lat, wps[-2].lon) == pytest.approx(500, abs=1)
    assert distance_m(wps[-2].lat, wps[-2].lon, wps[-1].lat, wps[-1].lon) == pytest.approx(
        40, abs=1
    )
    assert check_mission(m) == []


def test_qe1_scans_variant_has_about_20_full_scans_that_delay_it() -> None:
    plain = load_mission(MISSIONS / "mod-qe1-road.mission.json")
    m = load_mission(MISSIONS / "mod-qe1-road-scans.mission.json")
    assert 18 <= len(m.scan_points) <= 22
    assert all(p.scan.sweep_deg == 360 for p in m.scan_points)
    assert estimate_mission(m).total_time_s > 2.5 * estimate_mission(plain).total_time_s
    assert [w.code for w in check_mission(m)] == ["scan_time"]


def test_qe2_technical_is_in_camera_range_of_a_scan() -> None:
    m = load_mission(MISSIONS / "mod-qe2-technical.mission.json")
    (truck,) = [t for t in m.world.targets if t.kind == "technical"]
    reach = johnson_range_m(RobotConfig().camera, truck.size_m, truck.height_m, 12.0)
    gaps = [distance_m(p.waypoint.lat, p.waypoint.lon, truck.lat, truck.lon) for p in m.scan_points]
    assert min(gaps) < reach
    kinds = {o.kind for o in m.obstacles}
    assert {"tree", "vegetation", "pole", "vehicle"} <= kinds


def test_qe3_route_crosses_the_unknown_bank_and_car() -> None:
    m = load_mission(MISSIONS / "mod-qe3-village.mission.json")
    frame, path = _local(m), _path(m)
    (bank,) = m.world.hazards
    assert bank.kind == "steep_bank"
    assert path.intersects(Polygon([frame.to_local(p.lat, p.lon) for p in bank.points]))
    (car,) = m.world.obstacles
    assert path.intersects(Polygon([frame.to_local(p.lat, p.lon) for p in car.points]))
    assert sum(o.kind == "building" for o in m.obstacles) > 200


def test_finale_fence_blocks_a_third_of_the_way_and_backups_avoid_it() -> None:
    m = load_mission(MISSIONS / "mod-finale.mission.json")
    assert all(r.speed == "maximum" for r in m.routes) and len(m.backups) >= 1
    frame, primary = _local(m), _path(m)
    (fence,) = [o for o in m.world.obstacles if o.kind == "fence"]
    fence_line = LineString([frame.to_local(p.lat, p.lon) for p in fence.points])
    crossing = primary.intersection(fence_line)
    assert isinstance(crossing, Point)
    fraction = primary.project(crossing) / primary.length
    assert 0.28 < fraction < 0.40
    for r in range(1, len(m.routes)):
        backup = _path(m, r)
        assert not backup.buffer(0.5).intersects(fence_line)
        start = Point(backup.coords[0])
        assert primary.distance(start) < 1.0  # it starts on the primary route
        assert 0 < crossing.distance(start) < 30  # just before the fence
    assert {"ied", "sniper", "technical"} <= {t.kind for t in m.world.targets}
