"""The camera's Johnson criteria: identify at 12 pixels across sqrt(size*height), detect at 2."""

from __future__ import annotations

import math

import pytest
from simkit import ll, mission, route

from weed_core.robot import RobotConfig
from weed_core.sensors.camera import Camera, johnson_range_m
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder
from weed_core.world.model import build_world

CAM = RobotConfig().camera
IED = {"kind": "ied", "size_m": 0.5, "height_m": 0.2}
PERSON = {"kind": "person", "size_m": 0.5, "height_m": 1.8}


@pytest.mark.parametrize(
    ("size_m", "height_m", "expected_m"),
    [(0.5, 0.2, 16.1), (0.5, 1.8, 48.3), (2.0, 2.0, 101.9)],  # DESIGN.md's IED, person, car
)
def test_identify_ranges_follow_the_johnson_criteria(
    size_m: float, height_m: float, expected_m: float
) -> None:
    identify = johnson_range_m(CAM, size_m, height_m, CAM.identify_px)
    assert identify == pytest.approx(expected_m, abs=0.1)
    # Detection needs a sixth of the pixels: six times as far.
    assert johnson_range_m(CAM, size_m, height_m, CAM.detect_px) == pytest.approx(
        6.0 * identify, rel=1e-3
    )


def test_a_finer_camera_identifies_further() -> None:
    fine = CAM.model_copy(update={"width_px": 1280})
    assert johnson_range_m(fine, 0.5, 0.2, 12) == pytest.approx(
        2.0 * johnson_range_m(CAM, 0.5, 0.2, 12), rel=1e-3
    )


def _camera(targets: list[dict[str, object]]) -> Camera:
    m = mission([route("p", [(0, 0), (10, 0)])], world={"targets": targets})
    return Camera(CAM, build_world(m))


def test_look_separates_identified_from_detected_by_distance() -> None:
    cam = _camera(
        [
            {"id": "ied-near", **IED, **ll(15.0, 0.0)},
            {"id": "ied-far", **IED, **ll(20.0, 1.0)},
            {"id": "person-near", **PERSON, **ll(46.0, -3.0)},
            {"id": "person-far", **PERSON, **ll(60.0, 2.0)},
            {"id": "ied-beyond", **IED, **ll(0.0, 120.0)},  # beyond its detect range (97 m)
            {"id": "ied-behind", **IED, **ll(-10.0, 0.0)},  # outside the 60 deg view
        ]
    )
    identified, detected = cam.look(0.0, 0.0, 0.0)
    assert identified == ("ied-near", "person-near")
    assert detected == ("ied-far", "person-far")
    # Turning to face the one up north: now it is out of range, not out of view.
    assert cam.look(0.0, 0.0, math.pi / 2) == ((), ())


def test_the_run_logs_detection_before_identification_as_it_closes_in() -> None:
    # The robot drives east towards an IED 5 m past the end of its route.
    m = mission(
        [route("p", [(0, 0), (60, 0)])], world={"targets": [{"id": "ied", **IED, **ll(65, 0)}]}
    )
    rec = MemoryRecorder()
    s = run(m, seed=3, recorder=rec).summary
    assert [t["id"] for t in s["targets_identified"]] == ["ied"]
    detected = [e for e in rec.events if e.kind == "target_detected"]
    identified = [e for e in rec.events if e.kind == "target_identified"]
    assert len(detected) == 1 and len(identified) == 1
    assert detected[0].t_s < identified[0].t_s
    # Where each happened: detection from afar, identification within the IED's 16 m.
    assert 65.0 - detected[0].data["x_m"] > 16.1
    assert math.hypot(65.0 - identified[0].data["x_m"], identified[0].data["y_m"]) <= 16.2
