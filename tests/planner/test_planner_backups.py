"""Backups that really differ: the detour keeps out of the corridor of the stretch it replaces,
the rest of the backup does not come back into it, and the figures reported are those shares.

Every share here is recomputed from the written mission's waypoints with shapely, not taken
from the planner's own geometry.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from planner_routes import local_xy, share, split_backup
from shapely.geometry import LineString
from shapely.ops import substring

from weed_core.mission.model import Mission
from weed_core.planner import PlanOptions, plan_mission
from weed_core.planner.result import BackupInfo

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from planner_village import village_mission

CORRIDOR_M = 25.0
# The detour leaves and rejoins at stops of the stretch, so some of it lies inside the stretch's
# corridor at each end: the planner lets it run along the primary for a half-width plus 1 m
# before turning out, at most hypot(26, 25) = 36 m per end; nothing more may.
ENDS_MAX_M = 2.0 * float(np.hypot(CORRIDOR_M + 1.0, CORRIDOR_M)) + 1.0
DETOUR_OVERLAP_MAX = 0.5  # the shortest stretch backed up is 4 half-widths: detours of 140 m


@pytest.fixture(scope="module")
def village_plan() -> tuple[Mission, tuple[BackupInfo, ...]]:
    """Plan a synthetic 2 km village with three backups."""
    m = village_mission(200, seed=1)
    result = plan_mission(m, PlanOptions(candidates=1, backups=3, scan_points=120))
    assert result.best.backups, result.best.notes
    return result.best.mission, result.best.backups


def test_the_detour_keeps_out_of_the_corridor_of_the_stretch_it_replaces(
    village_plan: tuple[Mission, tuple[BackupInfo, ...]],
) -> None:
    mission, infos = village_plan
    for info in infos:
        stretch, detour, _rest = split_backup(mission, info)
        corridor = LineString(stretch).buffer(CORRIDOR_M)
        measured = share(detour, corridor)
        assert info.detour_overlap == pytest.approx(measured, abs=0.01), info.id
        assert measured < DETOUR_OVERLAP_MAX, info.id
        assert LineString(detour).intersection(corridor).length < ENDS_MAX_M, info.id
        assert LineString(detour).length == pytest.approx(info.detour_m, rel=0.01)


def test_no_part_of_a_backup_crosses_the_middle_of_the_stretch_it_replaces(
    village_plan: tuple[Mission, tuple[BackupInfo, ...]],
) -> None:
    """A fence anywhere across the stretch's corridor, more than a corridor width from its
    ends, blocks the primary but neither the detour nor the rest of the plan after it."""
    mission, infos = village_plan
    for info in infos:
        stretch, detour, rest = split_backup(mission, info)
        line = LineString(stretch)
        cut = CORRIDOR_M + 1.0
        middle = substring(line, cut, line.length - cut).buffer(CORRIDOR_M - 0.5, cap_style="flat")
        assert LineString(detour).intersection(middle).length < 0.5, info.id
        if len(rest) >= 2:
            assert LineString(rest).intersection(middle).length < 0.5, info.id


def test_overlap_is_the_whole_backup_routes_share_of_the_primary_corridor(
    village_plan: tuple[Mission, tuple[BackupInfo, ...]],
) -> None:
    """DESIGN's overlap counts the rest of the plan the backup follows after rejoining."""
    mission, infos = village_plan
    corridor = LineString(local_xy(mission, mission.primary)).buffer(CORRIDOR_M)
    for info in infos:
        route = next(r for r in mission.routes if r.id == info.id)
        assert info.overlap == pytest.approx(share(local_xy(mission, route), corridor), abs=0.01)
        # After rejoining, the backup follows every later primary waypoint in order (going
        # round the replaced stretch's corridor where a later leg would cross it again).
        _stretch, _detour, rest = split_backup(mission, info)
        later = local_xy(mission, mission.primary)[info.rejoins_at + 1 :]
        found = iter(rest)
        assert all(any(np.allclose(p, q, atol=0.01) for q in found) for p in later), info.id
