"""The geofence looks the same in the 3D replay as on the editor's map: green and dashed."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from app.replay.model import prepare_run
from weed_core.runlog.data import RunData

REPO = Path(__file__).resolve().parents[2]


def _map_style() -> tuple[tuple[int, int, int], str]:
    """The geofence's colour and dash pattern in the editor (static/js/features.js)."""
    src = (REPO / "static" / "js" / "features.js").read_text()
    m = re.search(r'geofence: \{ color: "#([0-9a-f]{6})".*dashArray: "([\d ]+)"', src)
    assert m, "the editor's geofence style moved"
    hex_ = m.group(1)
    return (int(hex_[0:2], 16), int(hex_[2:4], 16), int(hex_[4:6], 16)), m.group(2)


def test_replay_geofence_is_the_maps_green_and_dashed(square_run: RunData) -> None:
    mission = dict(square_run.info.mission or {})
    o = mission["origin"]
    d = 0.002  # about 445 m by 280 m around the square
    corners = [(-d, -d), (-d, d), (d, d), (d, -d)]
    mission["geofence"] = {
        "points": [{"lat": o["lat"] + a, "lon": o["lon"] + b} for a, b in corners]
    }
    data = dataclasses.replace(
        square_run, info=dataclasses.replace(square_run.info, mission=mission)
    )
    run = prepare_run("fence", data)
    (fence,) = [(seg, colour) for name, seg, colour in run.routes if name == "geofence"]
    segments, colour = fence
    map_colour, dashes = _map_style()
    assert tuple(colour) == map_colour
    dash, gap = (float(v) for v in dashes.split())
    lengths = np.linalg.norm(segments[:, 1, :2] - segments[:, 0, :2], axis=1)
    m_per_deg = 111_195.0  # on the mean sphere; the local frame agrees within 0.5 % here
    perimeter = 2 * 2 * d * m_per_deg * (1 + np.cos(np.radians(o["lat"])))
    # Dashed in the map's proportion: drawn length over perimeter = dash / (dash + gap).
    assert len(segments) > 20
    assert abs(lengths.sum() / perimeter - dash / (dash + gap)) < 0.03
