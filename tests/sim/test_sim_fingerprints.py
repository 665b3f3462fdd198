"""Runs of the example missions stay bit-identical to the committed fingerprints.

The hot path (``sim/loop.py``, ``robot/*``) is restructured and tuned for speed; none of that
may change a run. Each example mission (seed 1) is simulated and its summary, step count and
the sha256 of every recorded sample (exact float bits) compared with
``tests/data/sim_fingerprints.json``. A deliberate model change regenerates that file
(``tests/sim_fingerprint.py --write``) in the same commit.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from tests.sim_fingerprint import FINGERPRINTS, MISSIONS, ROOT, SEED, fingerprint
from weed_core.mission.formats import load_mission
from weed_core.sim import run

pytestmark = pytest.mark.slow  # each case simulates a whole example mission


@pytest.fixture(scope="module")
def reference() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(FINGERPRINTS.read_text())
    return data


@pytest.mark.parametrize("name", MISSIONS)
def test_example_mission_run_is_bit_identical_to_its_fingerprint(
    name: str, reference: dict[str, Any]
) -> None:
    got = fingerprint(name)
    want = reference[name]
    assert got["summary"] == want["summary"]
    assert (got["steps"], got["events"], got["end"]) == (want["steps"], want["events"], want["end"])
    assert got["counts"] == want["counts"]
    assert got["sha256"] == want["sha256"]


def test_a_run_without_recorder_ends_where_the_recorded_run_does(
    reference: dict[str, Any],
) -> None:
    name = "mod-qe3-village"
    mission = load_mission(ROOT / "missions" / f"{name}.mission.json")
    result = run(mission, seed=SEED)
    want = reference[name]
    assert result.steps == want["steps"]
    assert {"end_x_m": result.extra["end_x_m"].hex(), "end_y_m": result.extra["end_y_m"].hex()} == (
        want["end"]
    )
    summary = {
        k: v for k, v in result.summary.items() if k not in ("wall_time_s", "real_time_factor")
    }
    assert summary == want["summary"]
