"""Replay labels spread on screen at the overview camera: lifted apart, or merged as a count."""

from __future__ import annotations

import math

import pytest

from app.replay.labels import Camera, boxes_touch, label_box, spread_labels
from app.replay.model import Label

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
