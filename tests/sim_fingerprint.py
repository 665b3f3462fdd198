"""Fingerprints of simulated runs: the summary and a hash of every sample a run records.

A refactor or speed-up of the hot path must leave runs bit-identical; comparing these against
the committed ``tests/data/sim_fingerprints.json`` says whether it did. Floats are hashed by
their exact bits (``float.hex``), so a change in the last place shows.

Regenerate (only after a deliberate model change, and say so in the commit):
``WEED_PURE_PYTHON=1 PYTHONPATH=. python tests/sim_fingerprint.py --write``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from weed_core.mission.formats import load_mission  # noqa: E402
from weed_core.sim import run  # noqa: E402
from weed_core.sim.recorder import MemoryRecorder  # noqa: E402

FINGERPRINTS = Path(__file__).resolve().parent / "data" / "sim_fingerprints.json"
MISSIONS = (
    "mod-finale",
    "mod-qe1-road",
    "mod-qe1-road-scans",
    "mod-qe2-technical",
    "mod-qe3-village",
)
SEED = 1
_VOLATILE = ("wall_time_s", "real_time_factor")  # wall clock, not the run


def _exact(value: Any) -> Any:
    """Return ``value`` with every float replaced by its exact hex form (recursively)."""
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, dict):
        return {str(k): _exact(v) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple):
        return [_exact(v) for v in value]
    return value


def _digest(samples: Iterable[Any]) -> str:
    """Return the sha256 of a stream of dataclass samples, field by field, bit-exact."""
    h = hashlib.sha256()
    for s in samples:
        row = [getattr(s, f.name) for f in dataclasses.fields(s)]
        h.update(json.dumps(_exact(row), separators=(",", ":")).encode())
        h.update(b"\n")
    return h.hexdigest()


def fingerprint(name: str, seed: int = SEED) -> dict[str, Any]:
    """Simulate one example mission with a memory recorder; return its fingerprint."""
    mission = load_mission(ROOT / "missions" / f"{name}.mission.json")
    rec = MemoryRecorder()
    result = run(mission, seed=seed, recorder=rec)
    summary = {k: v for k, v in result.summary.items() if k not in _VOLATILE}
    return {
        "summary": summary,
        "steps": result.steps,
        "events": result.events,
        "end": _exact(result.extra),
        "counts": {
            "states": len(rec.states),
            "fixes": len(rec.fixes),
            "compasses": len(rec.compasses),
            "sonars": len(rec.sonars),
            "frames": len(rec.frames),
            "events": len(rec.events),
        },
        "sha256": {
            "states": _digest(rec.states),
            "fixes": _digest(rec.fixes),
            "compasses": _digest(rec.compasses),
            "sonars": _digest(rec.sonars),
            "frames": _digest(rec.frames),
            "events": _digest(rec.events),
        },
    }


def main() -> int:
    """Print the fingerprints (``--write``: store them as the committed reference)."""
    prints = {name: fingerprint(name) for name in MISSIONS}
    text = json.dumps(prints, indent=1, sort_keys=True) + "\n"
    if "--write" in sys.argv:
        FINGERPRINTS.write_text(text)
        print(f"wrote {FINGERPRINTS}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
