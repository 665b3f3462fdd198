"""The replay link carries the opening time; large scenes get far clip planes and few labels."""

from __future__ import annotations

import urllib.parse

from app.replay.demo import demo_run
from app.replay.model import Label, _declutter, prepare_run
from app.replay.scene import clip_planes, legend_html
from app.replay.server import ReplayServer, run_id_from_path, start_time_from_path


def test_url_carries_the_opening_time_in_the_websocket_path() -> None:
    server = ReplayServer(host="127.0.0.1", port=0)
    try:
        url = server.url_for("run 1", t_s=612.34)
    finally:
        server.stop()
    socket = urllib.parse.parse_qs(urllib.parse.urlsplit(url).query)["websocket"][0]
    path = urllib.parse.urlsplit(socket)
    full = f"{path.path}?{path.query}"
    assert run_id_from_path(full) == "run 1"
    assert start_time_from_path(full) == 612.3
    for bad in ("/run/x?t=-1", "/run/x?t=nan", "/run/x?t=soon", "/run/x", None):
        assert start_time_from_path(bad) is None


def test_small_scene_keeps_default_clipping_and_names_its_colours() -> None:
    run = prepare_run("square", demo_run(60.0))
    near, far = clip_planes(run)
    assert far == 1000.0 and near == 0.01
    html = legend_html(run)
    assert "track" in html and "primary" in html and "robot" in html


def test_nearby_labels_merge_into_the_first_with_a_count() -> None:
    labels = [
        Label("target ied-1 (identified)", (10.0, 10.0, 1.0)),
        Label("57 s target identified: ied-1 (+2 more: scan start)", (12.0, 9.0, 1.0)),
        Label("900 s derate: drivers at 80%", (500.0, 500.0, 1.0)),
    ]
    merged = _declutter(labels, 80.0)
    assert [m.text for m in merged] == [
        "target ied-1 (identified) (+3 more)",
        "900 s derate: drivers at 80%",
    ]
