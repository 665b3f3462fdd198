"""Downloadable replays: a .viser recording and a self-contained HTML page."""

from __future__ import annotations

import struct
from pathlib import Path

import msgspec
import pytest
import zstandard

from app.replay.export import record_replay, replay_html, write_replay_file
from weed_core.runlog.data import RunData


def _decode(recording: bytes) -> dict[str, object]:
    inner_size = struct.unpack("<Q", recording[:8])[0]
    inner = zstandard.ZstdDecompressor().decompress(recording[8:], max_output_size=inner_size)
    meta_len = struct.unpack("<Q", inner[:8])[0]
    decoded: dict[str, object] = msgspec.msgpack.decode(inner[8 : 8 + meta_len])
    return decoded


def test_recording_holds_the_scene_once_and_the_robot_moving(small_run: RunData) -> None:
    rec = _decode(record_replay(small_run, fps=5.0, max_length_s=30.0))
    messages = rec["messages"]
    assert isinstance(messages, list)
    geometry = [m["name"] for _, m in messages if m["type"] == "LineSegmentsMessage"]
    assert geometry.count("/run/track") == 1  # geometry is sent once ...
    assert geometry.count("/run/frustums/all") == 1
    later = [m for t, m in messages if t > 0.0]
    # ... then only poses (unchanged ones are skipped by viser, so fewer than the frames).
    assert {m["type"] for m in later} <= {"SetPositionMessage", "SetOrientationMessage"}
    moves = [m for m in later if m["type"] == "SetPositionMessage" and m["name"] == "/run/robot"]
    assert len(moves) > 50
    # A 60 s run squeezed into 30 s of playback at 5 fps.
    assert rec["durationSeconds"] == pytest.approx(30.0, abs=0.5)
    assert not any(m["type"].startswith("Gui") for _, m in messages)


def test_html_page_inlines_the_recording_in_the_viser_client(small_run: RunData) -> None:
    page = replay_html(record_replay(small_run, max_length_s=5.0), title="demo <run>")
    assert "window.__VISER_EMBED_DATA__=" in page
    assert "<title>demo &lt;run&gt;</title>" in page
    assert page.index("__VISER_EMBED_DATA__") < page.index("</head>")


def test_write_replay_file_by_extension(tmp_path: Path, small_run: RunData) -> None:
    out = write_replay_file(small_run, tmp_path / "run.viser")
    assert _decode(out.read_bytes())["messages"]
    with pytest.raises(ValueError, match=r"run\.txt: replay files are \.viser or \.html"):
        write_replay_file(small_run, tmp_path / "run.txt")
