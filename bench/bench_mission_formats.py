"""Measure mission file reading/writing per format and how fast hostile input is refused.

Prints one line per case: the largest example mission written and read back in every format,
then each hostile input with the time until MissionError (the target is well under 1 s).
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import FORMATS, load_mission, read_mission, write_mission

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn: Callable[[], object], repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _refusal(data: bytes, name: str) -> float:
    def attempt() -> None:
        try:
            read_mission(data, name)
        except MissionError:
            return
        raise AssertionError(f"{name} was accepted")

    return _timed(attempt)


def main() -> None:
    """Print the figures."""
    path = ROOT / "missions" / "mod-qe3-village.mission.json"
    mission = load_mission(path)
    n = len(mission.obstacles)
    print(f"{path.name}: {n} obstacles, {path.stat().st_size} bytes")
    for fmt in FORMATS:
        out = write_mission(mission, fmt)
        w = _timed(lambda fmt=fmt: write_mission(mission, fmt))  # type: ignore[misc]
        r = _timed(lambda out=out: read_mission(out.data, f"x{out.extension}"))  # type: ignore[misc]
        print(f"  {fmt:9s} write {1000 * w:7.1f} ms  read {1000 * r:7.1f} ms  {len(out.data):8d} B")
    laughs = "".join(f'<!ENTITY l{i} "{("&l" + str(i - 1) + ";") * 10}">' for i in range(1, 10))
    bomb = io.BytesIO()
    with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", b"<kml>" + b" " * (60 * 1024 * 1024) + b"</kml>")
    doc = json.loads(write_mission(mission, "json").data)
    doc["routes"][0]["waypoints"] = [{"lat": 51.18, "lon": -2.03}] * 10_001
    cases = {
        "20 MB + 1 file": (b" " * (20 * 1024 * 1024 + 1), "big.mission.json"),
        "NaN in JSON": (b'{"origin": {"lat": NaN, "lon": 0}}', "nan.mission.json"),
        "100k-deep nesting": (b"[" * 100_000 + b"]" * 100_000, "deep.mission.json"),
        "10001 waypoints": (json.dumps(doc).encode(), "many.mission.json"),
        "billion laughs": (
            f'<!DOCTYPE kml [<!ENTITY l0 "ha">{laughs}]><kml>&l9;</kml>'.encode(),
            "laughs.kml",
        ),
        "external entity": (
            b'<!DOCTYPE gpx [<!ENTITY x SYSTEM "file:///etc/passwd">]><gpx>&x;</gpx>',
            "xxe.gpx",
        ),
        "KMZ zip bomb (60 MB)": (bomb.getvalue(), "bomb.kmz"),
    }
    for label, (data, name) in cases.items():
        print(f"  refuse {label:22s} {1000 * _refusal(data, name):7.1f} ms")


if __name__ == "__main__":
    main()
