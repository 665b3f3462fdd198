"""The keys of `weed plan --json` (and of a plan over HTTP) as ../shared/DESIGN.md lists them.

Written out from DESIGN.md, not taken from the code, so that a key the planner stops writing
fails the CLI and the HTTP tests alike.
"""

from __future__ import annotations

DESIGN_KEYS = frozenset(
    {
        "estimate_s",
        "budget_s",
        "scan_points",
        "value_covered",
        "value_total",
        "coverage",
        "waypoints",
        "backups",
        "plan_time_s",
        "candidates",
    }
)
