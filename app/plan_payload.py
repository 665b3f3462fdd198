"""The JSON of a finished plan: the ``weed plan --json`` keys, each candidate with its mission.

One definition of every figure: the summary is the core's :meth:`PlanResult.summary` (what
``weed plan --json`` prints); this only adds, per candidate, what the CLI keeps in the files
it writes (the mission, its backups and notes), and the candidate scan points for the map.
"""

from __future__ import annotations

from typing import Any

from app import missionio
from weed_core.planner import PlanResult


def plan_payload(result: PlanResult) -> dict[str, Any]:
    """Return the stored result of a plan (the poll's keys beyond status and progress)."""
    summary = result.summary()
    for entry, cand in zip(summary["candidates"], result.candidates, strict=True):
        entry["waypoints"] = cand.waypoints
        entry["value_covered"] = round(cand.value_covered, 4)
        entry["backups"] = [
            {
                "id": b.id,
                "overlap": round(b.overlap, 3),
                "reason": b.reason,
                "rejoins_at": b.rejoins_at,
                "detour_m": round(b.detour_m, 1),
                "detour_overlap": round(b.detour_overlap, 3),
            }
            for b in cand.backups
        ]
        entry["notes"] = list(cand.notes)
        entry["mission"] = missionio.mission_json(cand.mission)
    summary["chosen"] = result.chosen
    summary["target_class"] = result.target_class
    summary["range_m"] = round(result.range_m, 2)
    summary["candidate_points"] = [{"lat": p.lat, "lon": p.lon} for p in result.candidate_points]
    summary["notes"] = list(result.notes)
    return summary
