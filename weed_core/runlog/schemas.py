"""JSON Schemas of every topic we write: Foxglove well-known ones and our ``weed.*`` ones.

The ``foxglove.*`` schemas are written here from the field lists of Foxglove's message reference
(timestamps as ``{sec, nsec}``); their names must be exactly ``foxglove.X`` so that Foxglove's
panels recognise them. The ``weed.*`` schemas are ours and documented in ``docs/runlog.md``.
Numbers that can be missing (a sonar with no echo) are ``null``, never NaN: JSON has no NaN.
"""

from __future__ import annotations

from typing import Any

Schema = dict[str, Any]

_NUM: Schema = {"type": "number"}
_NUM_OR_NULL: Schema = {"type": ["number", "null"]}


def _obj(title: str, description: str, props: dict[str, Schema], required: list[str]) -> Schema:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
    }


def _vec(n: int, item: Schema, description: str) -> Schema:
    return {
        "type": "array",
        "items": item,
        "minItems": n,
        "maxItems": n,
        "description": description,
    }


TIME: Schema = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
    "required": ["sec", "nsec"],
}
VECTOR3: Schema = {
    "type": "object",
    "properties": {"x": _NUM, "y": _NUM, "z": _NUM},
    "required": ["x", "y", "z"],
}
QUATERNION: Schema = {
    "type": "object",
    "properties": {"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM},
    "required": ["x", "y", "z", "w"],
}
POSE: Schema = {
    "type": "object",
    "properties": {"position": VECTOR3, "orientation": QUATERNION},
    "required": ["position", "orientation"],
}
FRAME_TRANSFORM: Schema = {
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": VECTOR3,
        "rotation": QUATERNION,
    },
    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
}

FOXGLOVE: dict[str, Schema] = {
    "foxglove.PoseInFrame": _obj(
        "foxglove.PoseInFrame",
        "A timestamped pose for an object or reference frame in 3D space",
        {"timestamp": TIME, "frame_id": {"type": "string"}, "pose": POSE},
        ["timestamp", "frame_id", "pose"],
    ),
    "foxglove.FrameTransforms": _obj(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        {"transforms": {"type": "array", "items": FRAME_TRANSFORM}},
        ["transforms"],
    ),
    "foxglove.LocationFix": _obj(
        "foxglove.LocationFix",
        "A navigation satellite fix for any Global Navigation Satellite System",
        {
            "timestamp": TIME,
            "frame_id": {"type": "string"},
            "latitude": {"type": "number", "minimum": -90, "maximum": 90},
            "longitude": {"type": "number", "minimum": -180, "maximum": 180},
            "altitude": _NUM,
            "position_covariance": _vec(9, _NUM, "ENU, row-major, m^2"),
            "position_covariance_type": {"type": "integer", "enum": [0, 1, 2, 3]},
            "heading": {"type": "number", "description": "rad, clockwise from north"},
        },
        ["timestamp", "frame_id", "latitude", "longitude", "altitude"],
    ),
    "foxglove.Log": _obj(
        "foxglove.Log",
        "A log message",
        {
            "timestamp": TIME,
            "level": {"type": "integer", "enum": [0, 1, 2, 3, 4, 5]},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        },
        ["timestamp", "level", "message", "name", "file", "line"],
    ),
    "foxglove.GeoJSON": _obj(
        "foxglove.GeoJSON",
        "GeoJSON data for annotating maps",
        {"geojson": {"type": "string", "description": "GeoJSON data encoded as a UTF-8 string"}},
        ["geojson"],
    ),
}

WEED: dict[str, Schema] = {
    "weed.ModuleStates": _obj(
        "weed.ModuleStates",
        "The three steering modules: angle relative to the body (rad, CCW, within +-pi/2), "
        "target angle, and module ground speed (m/s, mean of its two wheels)",
        {
            "timestamp": TIME,
            "angles_rad": _vec(3, _NUM_OR_NULL, "modules 1..3"),
            "target_angles_rad": _vec(3, _NUM_OR_NULL, "modules 1..3"),
            "speeds_mps": _vec(3, _NUM_OR_NULL, "modules 1..3"),
        },
        ["timestamp", "angles_rad", "target_angles_rad", "speeds_mps"],
    ),
    "weed.WheelSpeeds": _obj(
        "weed.WheelSpeeds",
        "Wheel speeds v1..v6 (m/s, paper numbering), body twist (body frame, +x forward, "
        "+y left, CCW) and the forward-kinematics slip residual (m/s)",
        {
            "timestamp": TIME,
            "speeds_mps": _vec(6, _NUM_OR_NULL, "v1..v6"),
            "vx_mps": _NUM_OR_NULL,
            "vy_mps": _NUM_OR_NULL,
            "w_radps": _NUM_OR_NULL,
            "slip_mps": _NUM_OR_NULL,
        },
        ["timestamp", "speeds_mps", "vx_mps", "vy_mps", "w_radps", "slip_mps"],
    ),
    "weed.DriverTemperatures": _obj(
        "weed.DriverTemperatures",
        "Motor-driver temperatures (deg C, drivers 1..6), the derating factor (1 = full "
        "power) and the sonar speed scale k (1 = no obstacle)",
        {
            "timestamp": TIME,
            "temps_c": _vec(6, _NUM_OR_NULL, "drivers 1..6"),
            "derate_factor": _NUM_OR_NULL,
            "speed_scale_k": _NUM_OR_NULL,
        },
        ["timestamp", "temps_c", "derate_factor", "speed_scale_k"],
    ),
    "weed.RobotStatus": _obj(
        "weed.RobotStatus",
        "The executive's state, written when it changes: route (0 = primary) and mode",
        {
            "timestamp": TIME,
            "route_index": {
                "type": "integer",
                "minimum": -1,
                "description": "index into the mission's routes; -1: none (an imported log)",
            },
            "mode": {"type": "string"},
        },
        ["timestamp", "route_index", "mode"],
    ),
    "weed.SonarRange": _obj(
        "weed.SonarRange",
        "One sonar ranging: sonar 0..5, its bearing in the body (rad, CCW from +x), range "
        "(m; null when nothing echoed within max range)",
        {
            "timestamp": TIME,
            "frame_id": {"type": "string"},
            "index": {"type": "integer", "minimum": 0, "maximum": 5},
            "bearing_body_rad": _NUM,
            "range_m": _NUM_OR_NULL,
        },
        ["timestamp", "frame_id", "index", "bearing_body_rad", "range_m"],
    ),
    "weed.Compass": _obj(
        "weed.Compass",
        "Compass and gyro as measured: ENU yaw (rad, CCW from east), the same as a compass "
        "heading (deg, clockwise from north, 0..360) and the gyro rate (rad/s, CCW)",
        {
            "timestamp": TIME,
            "yaw_rad": _NUM,
            "heading_deg": {"type": "number", "minimum": 0, "maximum": 360},
            "gyro_radps": _NUM_OR_NULL,
        },
        ["timestamp", "yaw_rad", "heading_deg", "gyro_radps"],
    ),
    "weed.CameraFrame": _obj(
        "weed.CameraFrame",
        "A camera frame's pose in the local ENU frame, field of view, identification range, "
        "scan id ('<route id>:<waypoint index>' during a scan) and targets identified",
        {
            "timestamp": TIME,
            "frame_id": {"type": "string"},
            "pose": {
                "type": "object",
                "properties": {"x_m": _NUM, "y_m": _NUM, "yaw_rad": _NUM},
                "required": ["x_m", "y_m", "yaw_rad"],
            },
            "hfov_rad": {"type": "number", "exclusiveMinimum": 0},
            "range_m": {
                "type": ["number", "null"],
                "minimum": 0,
                "description": "m; null when not known (an imported log)",
            },
            "scan_id": {"type": ["string", "null"]},
            "targets": {"type": "array", "items": {"type": "string"}},
        },
        ["timestamp", "frame_id", "pose", "hfov_rad", "range_m", "scan_id", "targets"],
    ),
}

ALL: dict[str, Schema] = {**FOXGLOVE, **WEED}
