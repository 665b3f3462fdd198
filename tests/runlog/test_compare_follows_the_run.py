"""The plan comparison says what the run says: the robot's own "reached", the route followed.

QE2 seed 1: the Result said "primary: 6" and the comparison "5/6" with the last leg open, as it
judged arrival on the true position within 3 m while the executive, on its estimate, had
counted the waypoint. After a route switch only the primary was compared, so the backup's
stretch read as a huge cross-track error. Legs were numbered from 0, waypoints on the map from 1.
"""

from __future__ import annotations

from pathlib import Path

from simkit import BACKUP, FENCE_WORLD, GAP_BUILDINGS, PRIMARY, mission

from weed_core.mission.formats import load_mission
from weed_core.runlog import RunData, from_memory
from weed_core.runlog.compare import compare_run
from weed_core.sim.recorder import MemoryRecorder
from weed_core.sim.runner import run

QE2 = Path(__file__).resolve().parents[2] / "missions" / "mod-qe2-technical.mission.json"


def _simulate(m: object, seed: int) -> tuple[dict[str, object], RunData]:
    mem = MemoryRecorder()
    result = run(m, seed=seed, recorder=mem)  # type: ignore[arg-type]
    return result.summary, from_memory(mem)


def test_qe2_comparison_counts_the_waypoints_the_result_counts() -> None:
    m = load_mission(QE2)
    summary, data = _simulate(m, seed=1)
    c = compare_run(data, m.model_dump(mode="json"))
    assert summary["waypoints_reached"] == {"primary": 6}
    assert c["reached_by"] == "executive"
    assert c["waypoints_reached"] == 6 and c["waypoints"] == 6
    assert all(leg["time_s"] is not None for leg in c["legs"]), c["legs"]
    # The true track's count is there too, named: a GPS bias kept the robot off one waypoint.
    assert c["waypoints_reached_on_track"] == 5
    # Legs and waypoints are numbered from 1, as on the map and in the waypoint table.
    assert [leg["number"] for leg in c["legs"]] == list(range(1, len(c["legs"]) + 1))
    assert [(leg["from"], leg["to"]) for leg in c["legs"]] == [
        (1, 2),
        (2, 3),
        (3, 4),
        (4, 5),
        (5, 6),
    ]


def test_after_a_route_switch_each_stretch_is_compared_with_the_route_followed() -> None:
    m = mission([PRIMARY, BACKUP], obstacles=GAP_BUILDINGS, world=FENCE_WORLD)
    summary, data = _simulate(m, seed=1)
    (switch,) = summary["route_switches"]  # type: ignore[misc]
    c = compare_run(data, m.model_dump(mode="json"))
    primary, backup = c["stretches"]
    assert (primary["route"]["id"], backup["route"]["id"]) == ("primary", "backup")
    assert backup["t0_s"] >= switch["t_s"] - 0.1 and backup["from"] == "switch"
    assert {s["route"]["id"]: s["waypoints_reached"] for s in c["stretches"]} == {
        r: n
        for r, n in summary["waypoints_reached"].items()
        if n  # type: ignore[attr-defined]
    } | {"primary": primary["waypoints_reached"]}
    assert backup["waypoints_reached"] == summary["waypoints_reached"]["backup"]  # type: ignore[index]
    # Against the backup it followed, the detour is no cross-track error ...
    assert backup["cross_track_m"]["max"] < 5.0, backup
    # ... against the primary alone (route=) it is tens of metres.
    alone = compare_run(data, m.model_dump(mode="json"), route="primary")
    assert alone["cross_track_m"]["max"] > 40.0
    assert c["cross_track_m"]["max"] < 10.0
    assert {leg["route"] for leg in c["legs"]} == {"primary", "backup"}
    switch_leg = next(leg for leg in c["legs"] if leg["from"] == "switch")
    assert switch_leg["route"] == "backup" and switch_leg["to"] >= 1
