"""Topic names, their schemas, and the names of the embedded records: the log's contract.

Keep these names stable: the web app, the 3D replay and anyone's Foxglove layout use them.
``docs/runlog.md`` describes every field.
"""

from __future__ import annotations

from typing import Final

POSE: Final = "/robot/pose"  # truth (simulator) or best pose, foxglove.PoseInFrame
POSE_ESTIMATE: Final = "/robot/pose_estimate"  # the robot's own estimate
TF: Final = "/tf"  # local_enu -> base_link -> module_1..3, camera
MODULES: Final = "/robot/modules"
WHEELS: Final = "/robot/wheels"
DRIVERS: Final = "/robot/drivers"
STATUS: Final = "/robot/status"  # written when route or mode changes
GPS: Final = "/gps/fix"
COMPASS: Final = "/compass"
SONAR: Final = "/sonar"
CAMERA: Final = "/camera/frames"
EVENTS: Final = "/events"
MISSION_GEOJSON: Final = "/mission/geojson"

#: topic -> schema name, in the order channels are registered
TOPICS: Final[dict[str, str]] = {
    POSE: "foxglove.PoseInFrame",
    POSE_ESTIMATE: "foxglove.PoseInFrame",
    TF: "foxglove.FrameTransforms",
    MODULES: "weed.ModuleStates",
    WHEELS: "weed.WheelSpeeds",
    DRIVERS: "weed.DriverTemperatures",
    STATUS: "weed.RobotStatus",
    GPS: "foxglove.LocationFix",
    COMPASS: "weed.Compass",
    SONAR: "weed.SonarRange",
    CAMERA: "weed.CameraFrame",
    EVENTS: "foxglove.Log",
    MISSION_GEOJSON: "foxglove.GeoJSON",
}

# Frames (foxglove FrameTransforms); the camera frame follows Foxglove's optical convention
# (+z forward, +x right, +y down), so the 3D panel draws the frustum the right way round.
FRAME_WORLD: Final = "local_enu"
FRAME_BODY: Final = "base_link"
FRAME_CAMERA: Final = "camera"
FRAME_GPS: Final = "gps"


# Embedded records
META_RUN: Final = "weed.run"  # metadata: format, seed, origin, source, extra (JSON)
META_SUMMARY: Final = "weed.summary"  # metadata at end: {"json": <simulate --json object>}
ATTACH_MISSION: Final = "weed.mission"  # attachment, application/json: native mission JSON
ATTACH_ROBOT: Final = "weed.robot_config"  # attachment, application/json: RobotConfig JSON

PROFILE: Final = ""  # no ROS profile: plain JSON channels
LOG_FORMAT: Final = "weed-runlog"
# 2: the status is repeated in every chunk; 3: the slow state topics at 5 Hz; 4: /tf at 2.5 Hz,
# numbers right-aligned in fixed-width fields (the batch encoder); 5: chunks of 256 KiB cut by
# time, each topic's messages of a chunk together (topics not interleaved inside a chunk)
LOG_FORMAT_VERSION: Final = 5
# /robot/pose_estimate, /tf, /robot/wheels and /robot/drivers: every 0.2 s of the states (the
# reader holds their last value in between, for at most SLOW_STATE_HOLD_NS); /tf on every other
# of those (encode_json.TF_EVERY)
SLOW_STATE_PERIOD_NS: Final = 200_000_000
SLOW_STATE_HOLD_NS: Final = 250_000_000
