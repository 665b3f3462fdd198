"""Generate the example missions of the competition (paper, section 6) near Copehill Down.

Geometry is synthetic but plausible: roads and tracks, buildings as rectangles, parked and
abandoned cars, trees, shrubs and telegraph poles, around 51.18 N, 2.03 W. Scattered items
come from a seeded generator and are kept clear of every route leg, so the files are
reproducible and the routes drivable except where a scenario wants otherwise (the world's
unknown car, bank and fence).

Run ``.venv/bin/python missions/make_examples.py`` to rewrite the ``*.mission.json`` files;
it checks each with :func:`weed_core.mission.checks.check_mission` and stops if a mission
warns about anything other than what it is meant to show.
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

from layout import XY, Layout

from weed_core.mission.checks import check_mission, estimate_mission
from weed_core.mission.formats import write_mission
from weed_core.mission.model import Mission

HERE = Path(__file__).resolve().parent


def _road_hedges(lay: Layout) -> None:
    """Hedges along the straight road (x = +-5 m) and the side road east at y = 500 m."""
    lay.line_obstacle("vegetation", [(-5, -20), (-5, 560)], 1.0, 2.0, "west hedge")
    lay.line_obstacle("vegetation", [(5, -20), (5, 494)], 1.0, 2.0, "east hedge, south")
    lay.line_obstacle("vegetation", [(5, 506), (5, 560)], 1.0, 2.0, "east hedge, north")
    lay.line_obstacle("vegetation", [(5, 494), (70, 494)], 1.0, 2.0, "side road, south hedge")
    lay.line_obstacle("vegetation", [(5, 506), (70, 506)], 1.0, 2.0, "side road, north hedge")
    for y in (140.0, 310.0):  # cars parked on the east verge, 2 m clear of the centre line
        lay.obstacle("vehicle", lay.rect(3.0, y, 1.8, 4.5), 1.5, "parked car")
    lay.geofence(-30, -30, 90, 570)


QE1_DESCRIPTION = (
    "Qualifying event 1: drive down a straight road for about 500 m, then turn right into a "
    "side road for 40 m. Hedges line both roads and two cars are parked on the verge. "
    "Intended outcome: completes at the conservative speed with no planning warnings, in "
    "about {t:.0f} s as planned plus a minute or two: the GPS error (1.5 m bias, 2 m noise) "
    "lets the robot wander up to 3-4 m off the centre line of the 10 m road, so the sonar "
    "slows it now and then and may start an avoidance beside a parked car or a hedge."
)


def qe1_road() -> Mission:
    """Qualifying 1 as it should be planned: few waypoints."""
    lay = Layout("MOD qualifying 1: the road", 51.1800, -2.0300, seed=1)
    lay.route("primary", "road then right turn", [(0, 0), (0, 250), (0, 500), (40, 500)])
    _road_hedges(lay)
    m = lay.finish("")
    t = estimate_mission(m).total_time_s
    return m.model_copy(update={"description": QE1_DESCRIPTION.format(t=t)})


def qe1_road_scans() -> Mission:
    """Qualifying 1 as the team first ran it: about 20 waypoints, each a full slow scan."""
    lay = Layout("MOD qualifying 1: the road, scanning at every waypoint", 51.1800, -2.0300, 1)
    points: list[XY] = [(0.0, 500.0 * k / 17) for k in range(18)]
    points += [(40.0 * k / 3, 500.0) for k in (1, 2, 3)]
    waypoints = lay.route("primary", "road, 21 scanning waypoints", points)
    for wp in waypoints:
        wp["scan"] = {"sweep_deg": 360, "rate_deg_s": 6, "frame_step_deg": 10}
    _road_hedges(lay)
    m = lay.finish("")
    est = estimate_mission(m)
    description = (
        "Qualifying event 1 as first run (paper, section 6): the same road with 21 waypoints, "
        "each doing a full 360 deg scan at 6 deg/s with a frame every 10 deg. Intended outcome: "
        f"completes, but takes about {est.total_time_s:.0f} s instead of about "
        f"{estimate_mission(qe1_road()).total_time_s:.0f} s; the scans alone take "
        f"{est.routes[0].scan_time_s:.0f} s, so `weed info` warns scan_time."
    )
    return m.model_copy(update={"description": description})


def qe2_technical() -> Mission:
    """Qualifying 2: tracks through clutter to find the technical (truck with a mounted gun)."""
    lay = Layout("MOD qualifying 2: find the technical", 51.1850, -2.0200, seed=2)
    track: list[XY] = [(20, 5), (20, 140), (160, 150), (170, 280), (300, 290), (310, 390)]
    waypoints = lay.route("primary", "dirt tracks to the copse", track)
    waypoints[-1]["scan"] = {"sweep_deg": 360, "rate_deg_s": 20}
    waypoints[3]["scan"] = {"sweep_deg": 180, "center_deg": 45, "rate_deg_s": 20}
    lay.target("technical", 335, 405, "technical: pick-up with a mounted gun", 5.5, 2.6)
    for a, b in itertools.pairwise(track):  # telegraph poles along the tracks
        for (x, y), _ in lay.along(a, b, 45.0, 4.0):
            ring = lay.rect(x, y, 0.3, 0.3)
            if lay.clear(ring, 3.0):
                lay.obstacle("pole", ring, 8.0, "telegraph pole")
    for i, (a, b) in enumerate(itertools.pairwise(track)):  # abandoned cars
        for (x, y), heading in lay.along(a, b, 80.0, -5.5 if i % 2 else 5.5):
            ring = lay.car(x, y, heading + 15.0)
            if lay.clear(ring, 3.0):
                lay.obstacle("vehicle", ring, 1.5, "abandoned car")
    area = (0.0, 0.0, 500.0, 500.0)
    lay.scatter("tree", 60, area, 3.0, lay.tree, (5.0, 12.0))
    lay.scatter("vegetation", 40, area, 2.5, lay.shrub, (0.8, 1.8))
    # The copse: a screen of trees south of the truck hides it from the track that runs north
    # to the last waypoint (a 5.5 x 2.6 m truck is identified from about 190 m); the opening
    # faces that waypoint. Fixed sizes, placed last: the scattered items keep their places.
    for k in range(5):  # centres 245..273 deg from the truck: they hide 232..286 deg
        a = math.radians(245.0 + 7.0 * k)
        lay.obstacle(
            "tree", lay.round_shape(335 + 9 * math.cos(a), 405 + 9 * math.sin(a), 2.0), 9.0
        )
    lay.nogo("pond", lay.round_shape(420, 120, 25, 12))
    lay.geofence(-10, -10, 510, 510)
    return lay.finish(
        "Qualifying event 2: a 0.5 x 0.5 km area of dirt tracks with several turns among "
        "trees, shrubs, telegraph poles and abandoned cars. The technical (a truck with a "
        "mounted gun) stands in the copse at the north-east, 29 m from the last waypoint, "
        "which does a full scan; trees screen it from the track to the south. Intended "
        "outcome: completes, and the camera identifies the technical during the final scan "
        "(driving in, the trees hide it and it is outside the 60 deg view for the last metres)."
    )


def qe3_village() -> Mission:
    """Qualifying 3: a dense village survey; an unknown car, then a steep bank in the park."""
    lay = Layout("MOD qualifying 3: village survey", 51.1900, -2.0300, seed=3)
    route: list[XY] = [
        (200, 20),
        (200, 150),
        (200, 450),
        (500, 450),
        (500, 750),
        (650, 880),
        (800, 880),
        (800, 980),
    ]
    waypoints = lay.route("primary", "west street, market street, through the park", route)
    for i in (2, 4, 6):
        waypoints[i]["scan"] = {"sweep_deg": 360, "rate_deg_s": 30}
    streets_x, streets_y = (200.0, 500.0, 800.0), (150.0, 450.0, 750.0)
    park = (505.0, 755.0, 800.0, 1000.0)  # no houses here: the route goes off road

    def in_park(x: float, y: float) -> bool:
        return park[0] < x < park[2] and park[1] < y < park[3]

    for sx in streets_x:  # houses face the north-south streets
        for side in (-1, 1):
            for (_, y), _ in lay.along((sx, 0), (sx, 1000), 22.0, 0.0):
                cx = sx + side * (9 + 6)
                ring = lay.rect(cx, y, 12, float(lay.rng.uniform(9, 14)))
                if not in_park(cx, y) and lay.clear(ring, 6.0):
                    lay.obstacle("building", ring, round(float(lay.rng.uniform(5, 9)), 1), "house")
    for sy in streets_y:
        for side in (-1, 1):
            for (x, _), _ in lay.along((0, sy), (1000, sy), 22.0, 0.0):
                cy = sy + side * (9 + 6)
                ring = lay.rect(x, cy, float(lay.rng.uniform(9, 14)), 12)
                if not in_park(x, cy) and lay.clear(ring, 6.0):
                    lay.obstacle("building", ring, round(float(lay.rng.uniform(5, 9)), 1), "house")
    for sx in streets_x:  # cars parked along the kerbs, 4.5 m off the centre line
        for (x, y), heading in lay.along((sx, 0), (sx, 1000), 60.0, 4.5):
            ring = lay.car(x, y, heading)
            if lay.clear(ring, 2.0):
                lay.obstacle("vehicle", ring, 1.5, "parked car")
    lay.scatter("tree", 150, (0.0, 0.0, 1000.0, 1000.0), 3.0, lay.tree, (5.0, 14.0))
    lay.scatter("vegetation", 80, (0.0, 0.0, 1000.0, 1000.0), 2.5, lay.shrub, (0.8, 1.8))
    # the world: an abandoned car the planner does not know, in the middle of the west street
    lay.world_obstacle("vehicle", lay.rect(200.5, 300, 1.9, 4.6, 10.0), 1.5, "abandoned car")
    # and a steep bank across the off-road leg through the park, which the sonar cannot see
    (ax, ay), (bx, by) = route[4], route[5]
    mx, my = (ax + bx) / 2, (ay + by) / 2
    across = math.degrees(math.atan2(by - ay, bx - ax)) + 90.0
    lay.hazard("steep_bank", lay.rect(mx, my, 60.0, 6.0, across), "steep bank down to the stream")
    lay.target("sniper", 215, 465, "sniper on a roof", 1.0, 6.5)
    lay.target("person", 515, 700, "armed person in a doorway", 0.6, 1.8)
    lay.target("vehicle", 470, 455, "suspicious van", 5.0, 2.2)
    lay.geofence(-20, -20, 1020, 1020)
    return lay.finish(
        "Qualifying event 3: a 1 x 1 km dense village of houses, parked cars, trees and "
        "shrubs, surveyed along two streets and through the park, scanning at three junctions. "
        "The world holds an abandoned car on the west street at (200, 300) m, unknown to the "
        "planner, and a steep bank across the off-road leg in the park. Intended outcome: the "
        "sonar slows the robot and it avoids the car, then drives off the bank (the sonar "
        "cannot see it) and is disabled: status failed, reason a hazard, about halfway along "
        "the leg from waypoints[4] to waypoints[5].",
    )


def finale() -> Mission:
    """The finale: direct route at maximum speed, an unknown fence a third of the way, backups."""
    lay = Layout("MOD finale: threats and IEDs", 51.1700, -2.0400, seed=4)
    primary: list[XY] = [
        (100, 100),
        (400, 500),
        (650, 800),
        (900, 1100),
        (1300, 1400),
        (1900, 1900),
    ]
    ux, uy = 250 / math.hypot(250, 300), 300 / math.hypot(250, 300)  # leg 3 direction
    px, py = -uy, ux  # its left normal

    def on_leg3(s: float, offset: float) -> XY:
        return (650 + ux * s + px * offset, 800 + uy * s + py * offset)

    lay.route("primary", "direct, between the buildings", primary, speed="maximum")
    # the backups leave the primary 22 m before the fence, short of the barns (from s = 18 m)
    right: list[XY] = [
        on_leg3(8, 0),
        on_leg3(8, -110),
        on_leg3(120, -110),
        (900, 1100),
        (1300, 1400),
        (1900, 1900),
    ]
    left: list[XY] = [
        on_leg3(8, 0),
        on_leg3(8, 110),
        on_leg3(140, 110),
        (950, 1180),
        (1300, 1400),
        (1900, 1900),
    ]
    lay.route("backup-east", "round the fence to the east", right, speed="maximum")
    lay.route("backup-west", "round the fence to the west", left, speed="maximum")
    # two buildings flank the gap the primary drives through, off road, 8 m either side
    for side in (-1, 1):
        cx, cy = on_leg3(30, side * 14)
        angle = math.degrees(math.atan2(uy, ux))
        lay.obstacle("building", lay.rect(cx, cy, 24, 12, angle), 7.0, "barn")
    # the unknown fence: 160 m across the gap at 30 m into leg 3, into both barns
    fence = [on_leg3(30, -80), on_leg3(30, 80)]
    lay.line_obstacle("fence", fence, 0.1, 1.8, "unexpected fence", world=True)
    for cx, cy, n in ((550, 650, 30), (1100, 1250, 25), (1650, 1700, 20), (300, 300, 10)):
        for _ in range(n * 20):  # a hamlet of buildings around each centre
            if n == 0:
                break
            x, y = cx + lay.rng.normal(0, 90), cy + lay.rng.normal(0, 90)
            ring = lay.rect(
                x,
                y,
                float(lay.rng.uniform(8, 20)),
                float(lay.rng.uniform(8, 14)),
                float(lay.rng.choice([0.0, 15.0, 30.0, 90.0])),
            )
            if lay.clear(ring, 8.0):
                lay.obstacle("building", ring, round(float(lay.rng.uniform(4, 9)), 1), "building")
                n -= 1
    lay.scatter("tree", 200, (0.0, 0.0, 2000.0, 2000.0), 3.0, lay.tree, (5.0, 15.0))
    lay.scatter("vegetation", 100, (0.0, 0.0, 2000.0, 2000.0), 2.5, lay.shrub, (0.8, 1.8))
    lay.scatter("vehicle", 25, (0.0, 0.0, 2000.0, 2000.0), 3.0, lay.car, (1.4, 1.6))
    lay.nogo("marked minefield", lay.rect(1500, 600, 200, 120, 20))
    for s_m, offset, leg in ((150.0, 6.0, 0), (200.0, -7.0, 3), (350.0, 5.0, 4), (500.0, -6.0, 4)):
        (ax, ay), (bx, by) = primary[leg], primary[leg + 1]
        length = math.hypot(bx - ax, by - ay)
        dx, dy = (bx - ax) / length, (by - ay) / length
        lay.target(
            "ied",
            ax + dx * s_m - dy * offset,
            ay + dy * s_m + dx * offset,
            "IED by the track",
            0.5,
            0.2,
        )
    lay.target("sniper", *on_leg3(-60, 25), "sniper at a window", 1.0, 5.0)
    lay.target("technical", 1280, 1430, "technical at the crossroads", 5.5, 2.6)
    lay.target("person", *on_leg3(60, -105), "armed person behind the barns", 0.6, 1.8)
    lay.target("sniper", 1880, 1870, "sniper by the objective", 1.0, 4.0)
    lay.geofence(-20, -20, 2020, 2020)
    return lay.finish(
        "Finale: a 2 x 2 km area with threats (snipers, a technical, an armed person) and "
        "IEDs. The primary route is the most direct, at maximum speed. A third of the way, "
        "30 m into the leg from waypoints[2], it drives off road through a 16 m gap between "
        "two barns; the world holds an unexpected 160 m fence across that gap (unknown to the "
        "planner). Intended outcome: the robot stalls at the fence, the progress checker ends "
        "the primary and the mission switches to backup-east, which starts on the primary "
        "route 22 m before the fence (just short of the barns) and goes round its east end; "
        "backup-west goes round the west end if that stalls too. Maximum speed heats the "
        "motor drivers: expect derating events in a long run. The progress radius is 6 m, "
        "three GPS sigmas: with the default 3 m the wandering position estimate and the "
        "robot's own avoidance moves can pass for progress and delay the switch.",
        progress={"radius_m": 6.0, "time_allowance_s": 60.0},
    )


EXAMPLES = {
    "mod-qe1-road.mission.json": (qe1_road, set()),
    "mod-qe1-road-scans.mission.json": (qe1_road_scans, {"scan_time"}),
    "mod-qe2-technical.mission.json": (qe2_technical, set()),
    "mod-qe3-village.mission.json": (qe3_village, set()),
    "mod-finale.mission.json": (finale, set()),
}


def main() -> int:
    """Write every example; fail if one warns about anything it is not meant to."""
    status = 0
    for filename, (build, expected) in EXAMPLES.items():
        mission = build()
        codes = {w.code for w in check_mission(mission)}
        if codes != expected:
            for w in check_mission(mission):
                print(f"  {filename}: {w}")
            print(f"{filename}: warnings {sorted(codes)}, expected {sorted(expected)}")
            status = 1
        (HERE / filename).write_bytes(write_mission(mission, "json").data)
        est = estimate_mission(mission)
        print(f"{filename}: {len(mission.obstacles)} obstacles, {est.total_time_s:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
