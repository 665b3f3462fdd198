"""``weed validate``, ``convert``, ``info`` and ``schema`` through a real subprocess."""

from __future__ import annotations

import json
from pathlib import Path

from cli_run import weed
from mission_samples import rich_mission

from weed_core.mission.formats import load_mission, write_mission

DATA = Path(__file__).parents[1] / "data" / "formats"


def test_validate_exits_zero_when_every_file_is_valid(tmp_path: Path) -> None:
    good = tmp_path / "good.mission.json"
    good.write_bytes(write_mission(rich_mission(), "json").data)
    run = weed("validate", good, DATA / "rover-survey.plan", DATA / "field.kml")
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.count(": ok (") == 3


def test_validate_prints_one_line_per_problem_and_exits_one(tmp_path: Path) -> None:
    doc = json.loads(write_mission(rich_mission(), "json").data)
    doc["routes"][1]["waypoints"][1]["lat"] = 123
    doc["settings"]["time_budget_s"] = -5
    bad = tmp_path / "bad.mission.json"
    bad.write_text(json.dumps(doc))
    good = tmp_path / "good.geojson"
    good.write_bytes(write_mission(rich_mission(), "geojson").data)
    run = weed("validate", bad, good)
    assert run.returncode == 1
    lines = run.stdout.splitlines()
    assert f"{bad}: routes[1] 'backup-a' waypoints[1]: lat: " in lines[0]
    assert lines[1].startswith(f"{bad}: settings: time_budget_s: Input should be greater than 0")
    assert lines[2].startswith(f"{good}: ok")
    assert len(lines) == 3


def test_convert_by_extension_reports_what_was_dropped(tmp_path: Path) -> None:
    src = tmp_path / "m.mission.json"
    src.write_bytes(write_mission(rich_mission(), "json").data)
    out = tmp_path / "m.plan"
    run = weed("convert", src, out)
    assert run.returncode == 0, run.stderr
    assert f"{out}: dropped: 2 backup route(s)" in run.stderr
    assert load_mission(out).primary.waypoints[0].lat == rich_mission().primary.waypoints[0].lat
    lossless = tmp_path / "m.geojson"
    run = weed("convert", src, lossless)
    assert run.returncode == 0 and "dropped" not in run.stderr
    assert load_mission(lossless) == rich_mission()


def test_convert_refuses_unknown_output_and_bad_input(tmp_path: Path) -> None:
    src = tmp_path / "m.mission.json"
    src.write_bytes(write_mission(rich_mission(), "json").data)
    assert weed("convert", src, tmp_path / "m.docx").returncode == 2
    broken = tmp_path / "broken.kml"
    broken.write_text("<kml><Document>")
    run = weed("convert", broken, tmp_path / "x.plan")
    assert run.returncode == 1 and "broken.kml: document: -: not well-formed XML" in run.stderr


def test_info_lists_routes_estimate_and_warnings(tmp_path: Path) -> None:
    src = tmp_path / "m.mission.json"
    src.write_bytes(write_mission(rich_mission(), "json").data)
    run = weed("info", src)
    assert run.returncode == 0, run.stderr
    assert "primary 'Main road' (primary): 4 waypoints, 1 scans" in run.stdout
    assert "backup 1 'backup-a'" in run.stdout and "budget" in run.stdout
    as_json = json.loads(weed("info", src, "--json").stdout)
    assert [r["id"] for r in as_json["routes"]] == ["primary", "backup-a", "backup-b"]
    assert as_json["estimated_time_s"] > 0
    assert all({"item", "field", "lat", "lon", "severity"} <= set(w) for w in as_json["warnings"])
    lines = [ln.strip() for ln in run.stdout.splitlines()]
    assert all(ln.startswith(("warning: ", "error: ")) for ln in lines if "[" in ln and "]" in ln)


def test_schema_command_prints_the_committed_schema() -> None:
    run = weed("schema")
    committed = (Path(__file__).parents[2] / "weed_core/schemas/mission.schema.json").read_text()
    assert run.returncode == 0 and run.stdout == committed
