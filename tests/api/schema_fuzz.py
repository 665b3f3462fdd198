"""Run schemathesis's engine against a real server: real ids, every check, our expectations.

Shared by ``tests/api/test_schemathesis.py`` (a few examples per operation) and
``bench/bench_schemathesis.py`` (a long run). The engine runs the examples, coverage and
fuzzing phases (the coverage phase is where missing required headers and wrong methods are
tried) with every built-in check on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import schemathesis
from api_samples import small_mission
from api_server import Server
from api_wait import start_run, wait_campaign, wait_run
from schemathesis.config import SchemathesisConfig
from schemathesis.engine import Status, events, from_schema

# Valid by the schema is not always valid by the mission's rules (a self-crossing polygon,
# duplicate ids) nor possible in the resource's state (a run that already ended, a stale
# If-Match, a full queue, WEED_CAMPAIGNS_AT_ONCE campaigns already running): those answers
# are declared per operation.
STATEFUL_ANSWERS = ["2XX", "400", "404", "409", "412", "413", "422", "428", "429", "503"]
# RFC 6585: a write without the required If-Match is 428 Precondition Required.
MISSING_HEADER_ANSWERS = ["400", "401", "403", "406", "415", "422", "428"]

CHECKS = [
    "not_a_server_error",
    "status_code_conformance",
    "content_type_conformance",
    "response_schema_conformance",
    "response_headers_conformance",
    "positive_data_acceptance",
    "negative_data_rejection",
    "use_after_free",
    "ensure_resource_availability",
    "missing_required_header",
    "ignored_auth",
    "unsupported_method",
    "allow_header_conformance",
]


# The fuzzer's server: one worker, and campaigns too small to load the machine (the fuzzer
# starts them with any run count the schema allows).
FUZZ_ENV = {
    "WEED_LOAD_EXAMPLES": "false",
    "WEED_WORKERS": "1",
    "WEED_CAMPAIGN_MAX_RUNS": "3",
    "WEED_CAMPAIGNS_AT_ONCE": "1",
}


def seed_resources(server: Server, scratch: Path) -> dict[str, Any]:
    """A mission, a finished run and campaign, an imagery pack and an imported ROS log with
    camera images on ``server``: the ids the fuzzer is given (``scratch``: a folder for files).
    """
    from tests.rosbag_util import drive_messages, write_mcap_ros2
    from tests.tilepack_util import make_pmtiles

    with server.client() as c:
        created = c.post("/api/missions", json=small_mission("fuzzed"))
        created.raise_for_status()
        mission_id = created.json()["id"]
        run_id = start_run(c, mission_id, seed=1)
        wait_run(c, run_id)
        campaign = c.post(f"/api/missions/{mission_id}/campaigns", json={"runs": 2})
        campaign.raise_for_status()
        campaign_id = campaign.json()["id"]
        wait_campaign(c, campaign_id)
        tiles = make_pmtiles(scratch / "fuzz.pmtiles", (40, 160, 40), name="Fuzz")
        pack = c.post(
            "/api/tiles", files={"file": ("fuzz.pmtiles", (scratch / "fuzz.pmtiles").read_bytes())}
        )
        pack.raise_for_status()
        z, x, y = min(tiles)
        write_mcap_ros2(scratch / "drive.mcap", drive_messages(20.0))
        log = c.post(
            "/api/runs/import",
            files={"file": ("drive.mcap", (scratch / "drive.mcap").read_bytes())},
            data={"mission_id": mission_id},
        )
        log.raise_for_status()
    ids = {"mission_id": mission_id, "run_id": run_id, "campaign_id": campaign_id}
    tile = {"name": pack.json()["name"], "z": z, "x": x, "y": y, "ext": "png"}
    return {"global": ids, "tiles": tile, "imported_run": log.json()["id"]}


@dataclass
class FuzzResult:
    """What a run found."""

    scenarios: int = 0
    failures: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def run_schemathesis(
    server: Server, scratch: Path, examples: int, seed: int | None = 1
) -> FuzzResult:
    """Run the examples, coverage and fuzzing phases; every failure and error, described."""
    ids = seed_resources(server, scratch)
    generation: dict[str, Any] = {"max-examples": examples}
    seeding: dict[str, Any] = {}
    if seed is not None:
        generation["deterministic"] = True
        seeding["seed"] = seed
    config = SchemathesisConfig.from_dict(
        {
            **seeding,
            "base-url": server.url,
            "request-timeout": 30,
            "workers": 1,
            "parameters": ids["global"],
            "generation": generation,
            "phases": {"stateful": {"enabled": False}},
            "checks": {
                **{name: {"enabled": True} for name in CHECKS},
                "positive_data_acceptance": {"expected-statuses": STATEFUL_ANSWERS},
                "missing_required_header": {"expected-statuses": MISSING_HEADER_ANSWERS},
            },
            # The event stream of a live run would not end.
            "operations": [
                {"include-path-regex": "/stream$", "enabled": False},
                # The tiles of the pack, and the camera images of the imported log.
                {"include-path-regex": "^/tiles/", "parameters": ids["tiles"]},
                {
                    "include-path-regex": "^/api/tiles/",
                    "parameters": {"name": ids["tiles"]["name"]},
                },
                {"include-path-regex": "/images", "parameters": {"run_id": ids["imported_run"]}},
                # The imported drive against its plan and against the simulated run.
                {
                    "include-path-regex": "/comparison$",
                    "parameters": {
                        "run_id": ids["imported_run"],
                        "with": ids["global"]["run_id"],
                        "route": "primary",
                    },
                },
            ],
        }
    )
    schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json", config=config)
    result = FuzzResult()
    for event in from_schema(schema).execute():
        if isinstance(event, events.ScenarioFinished):
            result.scenarios += 1
            if event.status in (Status.FAILURE, Status.ERROR):
                result.failures.extend(_describe(event))
        elif isinstance(event, events.NonFatalError):
            result.errors.append(f"{event.label}: {event.info.message}"[:600])
        elif isinstance(event, events.FatalError):
            result.errors.append(f"fatal: {event.exception}"[:600])
    return result


def _describe(event: events.ScenarioFinished) -> list[str]:
    found = []
    for case_id, checks in event.recorder.checks.items():
        for check in checks:
            if check.failure_info is None:
                continue
            failure = check.failure_info.failure
            case = event.recorder.cases.get(case_id)
            request = ""
            if case is not None:
                request = f" [{case.value.method} {case.value.formatted_path}]"
            found.append(
                f"{event.recorder.label}{request}: {check.name}: {failure.title}: "
                f"{failure.message}"[:800]
            )
    return found


def still_up(server: Server) -> bool:
    """Whether the server answers its health check after the run."""
    return httpx.get(f"{server.url}/api/health", timeout=10).status_code == 200
