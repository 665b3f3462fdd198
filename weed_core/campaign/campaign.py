"""Run a campaign on an engine and write its results (``runs.csv``, ``summary.json``)."""

from __future__ import annotations

import csv
import json
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, Protocol

from weed_core.campaign.run import RunRow
from weed_core.campaign.spec import CampaignSpec, check_vary
from weed_core.campaign.stats import summarize
from weed_core.mission.model import Mission

CSV_COLUMNS = (
    "index",
    "seed",
    "status",
    "reason",
    "sim_time_s",
    "distance_m",
    "route_switches",
    "targets_identified",
    "peak_driver_c",
    "derated_s",
    "within_budget",
    "time_budget_s",
    "end_lat",
    "end_lon",
)


class Engine(Protocol):
    """Where a campaign's runs are simulated: ``local`` processes or a ``dask`` cluster."""

    name: str

    def map_runs(
        self,
        mission_json: str,
        spec: CampaignSpec,
        indices: Sequence[int],
        cancel: threading.Event | None = None,
    ) -> Iterator[RunRow]:
        """Yield rows as runs finish (any order); a dead worker's runs are retried once."""
        ...


def run_campaign(
    mission: Mission,
    spec: CampaignSpec,
    engine: Engine,
    on_row: Callable[[RunRow], None] | None = None,
    cancel: threading.Event | None = None,
) -> dict[str, Any]:
    """Run every run of ``spec`` on ``engine`` and return the full summary.

    ``on_row`` sees each row as it arrives; after a cancel the summary covers the runs that
    finished (``cancelled`` is True). Rows are kept in memory only as small ``RunRow`` objects.
    """
    for v in spec.vary:
        check_vary(mission, v)
    mission_json = mission.model_dump_json()
    rows: list[RunRow] = []
    t0 = time.perf_counter()
    for row in engine.map_runs(mission_json, spec, range(spec.runs), cancel):
        rows.append(row)
        if on_row is not None:
            on_row(row)
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: r.index)
    summary = summarize(rows, spec, mission)
    summary.update(
        {
            "engine": engine.name,
            "wall_time_s": round(wall, 3),
            "runs_per_s": round(len(rows) / wall, 4) if wall > 0 else None,
            "cancelled": len(rows) < spec.runs,
            "rows": [r.to_dict() for r in rows],
        }
    )
    return summary


def csv_columns(spec: CampaignSpec) -> list[str]:
    """Return the ``runs.csv`` header: the fixed columns, then one per varied key."""
    return [*CSV_COLUMNS, *(v.key for v in spec.vary)]


def csv_record(row: RunRow, spec: CampaignSpec) -> list[Any]:
    """Return one ``runs.csv`` record (identified targets joined with ``;``)."""
    d = row.to_dict()
    d["targets_identified"] = ";".join(row.targets_identified)
    d["reason"] = row.reason or ""
    if d["time_budget_s"] is None:
        d["time_budget_s"] = ""
    return [*(d[c] for c in CSV_COLUMNS), *(row.params.get(v.key, "") for v in spec.vary)]


def write_outputs(folder: str | Path, summary: dict[str, Any], spec: CampaignSpec) -> None:
    """Write ``runs.csv`` (one row per run) and ``summary.json`` (without the rows) to a folder."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    rows = [RunRow.from_dict(d) for d in summary.get("rows", [])]
    with (out / "runs.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(csv_columns(spec))
        for row in rows:
            w.writerow(csv_record(row, spec))
    data = {k: v for k, v in summary.items() if k != "rows"}
    data["spec"] = spec.to_dict()
    (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
