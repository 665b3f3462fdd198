"""Replay labels spread on screen: lifted, turned, merged as a count, never under the panel."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from app.replay.framing import free_box
from app.replay.labels import (
    REFERENCE_VIEW_PX,
    Box,
    Camera,
    PlacedLabel,
    boxes_touch,
    label_box,
    overview_label_camera,
    panel_box,
    spread_labels,
)
from app.replay.model import (
    FREQUENT_EVENTS,
    LABELLED_EVENTS,
    Label,
    ReplayRun,
    count_of,
    prepare_run,
)
from app.replay.scene import (
    LABEL_LIFT_FRACTION,
    labels_for_view,
    overview_camera,
    placed_labels,
    scene_span_m,
)
from app.replay.service import load_run_file

REPO = Path(__file__).resolve().parents[2]
FINALE = REPO / "missions" / "mod-finale.mission.json"

# Looking north from 1 km south and 1 km up at the origin, as the overview of a large scene.
CAMERA = Camera((0.0, -1000.0, 1000.0), (0.0, 0.0, 0.0), math.radians(75.0), (900, 640))


def _boxes(labels: list[Label]) -> list[tuple[float, float, float, float]]:
    boxes = []
    for label in labels:
        at = CAMERA.project(label.position_m)
        assert at is not None
        boxes.append(label_box(label.text, at))
    return boxes


def test_the_look_at_point_projects_to_the_centre_and_behind_is_none() -> None:
    assert CAMERA.project((0.0, 0.0, 0.0)) == pytest.approx((450.0, 320.0))
    x, y = CAMERA.project((100.0, 0.0, 0.0)) or (0.0, 0.0)
    assert x > 450.0 and y == pytest.approx(320.0)
    assert CAMERA.project((0.0, -2000.0, 1000.0)) is None


def test_a_label_that_would_touch_another_floats_above_it() -> None:
    labels = [
        Label("target IED-1 (identified)", (0.0, 0.0, 0.0)),
        Label("600 s derate", (5.0, 3.0, 0.0)),
    ]
    out = spread_labels(labels, CAMERA, lift_m=25.0)
    assert [label.text for label in out] == [label.text for label in labels]
    assert out[0].position_m == (0.0, 0.0, 25.0)  # the first keeps its place
    assert out[1].position_m[:2] == (5.0, 3.0) and out[1].position_m[2] > 25.0
    a, b = _boxes(out)
    assert not boxes_touch(a, b)


def test_labels_beyond_reach_of_a_lift_join_the_first_as_a_count() -> None:
    labels = [Label(f"{t} s scan start: corner", (0.0, 0.0, 0.0)) for t in range(0, 200, 10)]
    out = spread_labels(labels, CAMERA, lift_m=25.0)
    assert 2 <= len(out) < len(labels)
    assert "more)" in out[0].text
    shown = sum(
        1 + int(label.text.split("(+")[1].split()[0]) if "(+" in label.text else 1 for label in out
    )
    assert shown == len(labels)  # every label is still counted somewhere
    boxes = _boxes(out)
    assert not any(boxes_touch(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])


# --- the finale (2 x 2 km): the layout the scene is built with, and zoomed out -------------


@pytest.fixture(scope="module")
def finale(tmp_path_factory: pytest.TempPathFactory) -> ReplayRun:
    """The finale simulated through the CLI (about 2 s) and prepared for replay."""
    out = tmp_path_factory.mktemp("finale") / "finale.mcap"
    cmd = [sys.executable, "-m", "app.cli", "simulate", str(FINALE), "--out", str(out)]
    subprocess.run([*cmd, "--seed", "1", "--quiet"], check=True, cwd=REPO, timeout=300)
    return prepare_run("finale", load_run_file(out))


def _screen_boxes(labels: list[PlacedLabel], camera: Camera) -> list[tuple[str, Box]]:
    """The boxes of the shown labels as the camera draws them, with their anchors."""
    out = []
    for label in labels:
        if not label.visible:
            continue
        at = camera.project(label.position_m)
        assert at is not None, f"{label.text!r} is shown but behind the camera"
        out.append((label.text, label_box(label.text, at, anchor=label.anchor)))
    return out


def _assert_apart_and_clear_of_the_panel(labels: list[PlacedLabel], camera: Camera) -> None:
    boxes = _screen_boxes(labels, camera)
    assert len(boxes) >= 5, "the finale's labels should mostly be shown"
    touching = [
        (a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1 :] if boxes_touch(ba, bb)
    ]
    assert not touching, f"labels overlap: {touching}"
    panel = panel_box(camera.size_px)
    under = [text for text, box in boxes if boxes_touch(box, panel)]
    assert not under, f"labels under the control panel: {under}"
    width, height = camera.size_px
    cut = [t for t, b in boxes if b[0] < 0 or b[1] < 0 or b[2] > width or b[3] > height]
    assert not cut, f"labels cut by the edge of the view: {cut}"


def _counted(labels: list[Label]) -> int:
    return sum(count_of(label) for label in labels)


def test_finale_labels_at_the_opening_view_are_apart_and_every_event_is_counted(
    finale: ReplayRun,
) -> None:
    camera = overview_label_camera(*overview_camera(finale))
    out = placed_labels(finale, scene_span_m(finale) * LABEL_LIFT_FRACTION)
    _assert_apart_and_clear_of_the_panel(out, camera)
    # Every item and event is in some label's count, none lost to a merge: counted from the
    # run itself (the targets, the world-only items and the events a 2 km scene labels).
    assert finale.mission is not None
    world = finale.mission.world
    events = [
        e for e in finale.data.events
        if e.get("kind") in LABELLED_EVENTS and e.get("kind") not in FREQUENT_EVENTS
    ]  # fmt: skip
    expected = len(world.targets) + len(world.obstacles) + len(world.hazards) + len(events)
    assert expected >= 20
    assert _counted(list(out)) == expected
    assert len(out) < expected  # the overview merges some
    assert all(label.visible for label in out), "the opening view shows the whole scene"


def test_the_opening_view_frames_the_scene_left_of_the_panel(finale: ReplayRun) -> None:
    camera = overview_label_camera(*overview_camera(finale))
    x0, y0, x1, y1 = finale.extent_m
    left, top, right, bottom = free_box()
    corners = [camera.project((x, y, 0.0)) for x in (x0, x1) for y in (y0, y1)]
    xs = [c[0] for c in corners if c is not None]
    ys = [c[1] for c in corners if c is not None]
    assert len(xs) == 4
    assert left - 1 <= min(xs) and max(xs) <= right + 1 and top - 1 <= min(ys)
    assert max(ys) <= bottom + 1
    assert max(xs) < panel_box(REFERENCE_VIEW_PX)[0]
    # It fills the free part: neither a thumbnail nor cut.
    assert max(xs) - min(xs) > 0.9 * (right - left) or max(ys) - min(ys) > 0.9 * (bottom - top)


@pytest.mark.parametrize("zoom_out", [1.5, 2.0, 4.0])
@pytest.mark.parametrize("size_px", [(900, 640), (1280, 720)])
def test_finale_labels_stay_apart_when_zoomed_out(
    finale: ReplayRun, zoom_out: float, size_px: tuple[int, int]
) -> None:
    pos, look = overview_camera(finale)
    far = tuple(q + (p - q) * zoom_out for p, q in zip(pos, look, strict=True))
    camera = Camera(far, look, math.radians(75.0), size_px)  # type: ignore[arg-type]
    out = labels_for_view(finale, camera)
    _assert_apart_and_clear_of_the_panel(out, camera)
    assert _counted(list(out)) == _counted(finale.labels)


def test_a_label_whose_place_is_under_the_panel_is_hidden_not_drawn_over_it() -> None:
    # At x = 300 m the place projects right of x = 501 px on a 900 px view: under the panel.
    labels = [Label("far east", (300.0, 0.0, 0.0)), Label("centre", (0.0, 0.0, 0.0))]
    out = spread_labels(labels, CAMERA, lift_m=0.0)
    at = CAMERA.project((300.0, 0.0, 0.0))
    assert at is not None and at[0] > panel_box(CAMERA.size_px)[0]
    shown = {label.text: label.visible for label in out}
    assert shown == {"far east": False, "centre": True}


def test_a_label_that_would_run_under_the_panel_grows_leftwards() -> None:
    # The place is left of the panel but its text would reach under it.
    x_m = 150.0
    at = CAMERA.project((x_m, 0.0, 0.0))
    assert at is not None and 380.0 < at[0] < panel_box(CAMERA.size_px)[0]
    (label,) = spread_labels([Label("a label long enough to run under the panel", (x_m, 0, 0))],
                             CAMERA, lift_m=0.0)  # fmt: skip
    assert label.visible and label.anchor == "bottom-right"
