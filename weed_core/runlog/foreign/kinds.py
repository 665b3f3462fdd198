"""ROS message types a robot log is read for, and the numbers taken from each decoded message.

A topic's role (``gps``, ``pose``, ``tf``, ``imu``, ``range``, ``image``) follows from its type;
the user may name the topic of a role instead (:func:`parse_topic_choice`). Decoded messages are
read by attribute (``msg.pose.pose.position.x``), which fits both ``mcap_ros2``'s dynamic classes
and ``rosbags``' dataclasses, so one set of row functions serves every container.
"""

from __future__ import annotations

import math
from typing import Any

# role -> the message types that can fill it, best first
ROLE_TYPES: dict[str, tuple[str, ...]] = {
    "gps": ("sensor_msgs/msg/NavSatFix",),
    "pose": (
        "nav_msgs/msg/Odometry",
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "geometry_msgs/msg/PoseStamped",
    ),
    "tf": ("tf2_msgs/msg/TFMessage",),
    "imu": ("sensor_msgs/msg/Imu",),
    "range": ("sensor_msgs/msg/Range",),
    "image": ("sensor_msgs/msg/CompressedImage", "foxglove_msgs/msg/CompressedImage"),
}
ROLES = tuple(ROLE_TYPES)
TYPE_ROLE = {t: role for role, types in ROLE_TYPES.items() for t in types}
# frames a TF message may carry the robot's body as (REP 105)
BODY_FRAMES = ("base_link", "base_footprint")
WORLD_FRAMES = ("odom", "map", "world")


class TopicChoiceError(ValueError):
    """A topic choice is malformed (``role=topic`` with a known role)."""


def normalise_type(name: str) -> str:
    """Return a ROS type name in ROS 2 form: ``sensor_msgs/NavSatFix`` -> ``.../msg/NavSatFix``."""
    parts = name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name.strip()


def parse_topic_choice(text: str | None) -> dict[str, str]:
    """Parse ``"gps=/fix,pose=/odom"`` (commas or whitespace between pairs) into role -> topic."""
    out: dict[str, str] = {}
    if not text:
        return out
    for item in text.replace(",", " ").split():
        role, sep, topic = item.partition("=")
        role = role.strip().lower()
        if not sep or not topic.strip():
            raise TopicChoiceError(f"topic choice {item!r}: write ROLE=TOPIC, e.g. gps=/fix")
        if role not in ROLE_TYPES:
            raise TopicChoiceError(
                f"topic choice {item!r}: unknown role {role!r} (roles: {', '.join(ROLES)})"
            )
        out[role] = topic.strip()
    return out


def yaw_of(q: Any) -> float:
    """Return the yaw (rad, CCW about +z) of a quaternion with x, y, z, w attributes."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _floats(v: Any) -> list[float]:
    """Return a covariance (list, tuple or numpy array, or None) as a list of floats."""
    return [] if v is None else [float(x) for x in v]


def fix_row(m: Any) -> tuple[float, float, float] | None:
    """Return (lat, lon, sigma_m) of a NavSatFix, or None for a message without a fix."""
    lat, lon = float(m.latitude), float(m.longitude)
    status = getattr(getattr(m, "status", None), "status", 0)
    if status < 0 or not (math.isfinite(lat) and math.isfinite(lon)):
        return None  # STATUS_NO_FIX (-1), or a receiver that writes NaN while searching
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0) or (lat == 0.0 and lon == 0.0):
        return None
    cov = _floats(getattr(m, "position_covariance", None))
    kind = int(getattr(m, "position_covariance_type", 0))
    sigma = math.sqrt(float(cov[0])) if kind > 0 and cov and float(cov[0]) >= 0 else math.nan
    return lat, lon, sigma


def pose_row(type_name: str, m: Any) -> tuple[float, float, float]:
    """Return (x_m, y_m, yaw_rad) of an Odometry, PoseStamped or PoseWithCovarianceStamped."""
    pose = m.pose.pose if type_name != "geometry_msgs/msg/PoseStamped" else m.pose
    p = pose.position
    return float(p.x), float(p.y), yaw_of(pose.orientation)


def tf_rows(m: Any) -> list[tuple[str, str, float, float, float]]:
    """Return (parent, child, x_m, y_m, yaw_rad) for each transform of a TFMessage."""
    out = []
    for tr in m.transforms:
        t = tr.transform.translation
        parent = str(tr.header.frame_id).lstrip("/")
        out.append(
            (
                parent,
                str(tr.child_frame_id).lstrip("/"),
                float(t.x),
                float(t.y),
                yaw_of(tr.transform.rotation),
            )
        )
    return out


def imu_row(m: Any) -> tuple[float, float]:
    """Return (yaw_rad, gyro_z_radps) of an Imu message; yaw NaN when it has no orientation."""
    cov = _floats(getattr(m, "orientation_covariance", None))
    q = m.orientation
    # REP 145: orientation_covariance[0] == -1 means "no orientation estimate"
    no_orientation = (cov and float(cov[0]) == -1.0) or (q.x == q.y == q.z == q.w == 0)
    yaw = math.nan if no_orientation else yaw_of(q)
    return yaw, float(m.angular_velocity.z)


def range_row(m: Any) -> float:
    """Return a Range message's distance (m), NaN when outside its min..max (no echo)."""
    r = float(m.range)
    lo, hi = float(m.min_range), float(m.max_range)
    return r if math.isfinite(r) and lo <= r <= hi else math.nan


def image_row(m: Any) -> tuple[str, bytes]:
    """Return (format, data) of a CompressedImage (ROS or Foxglove)."""
    return str(m.format), bytes(m.data)
