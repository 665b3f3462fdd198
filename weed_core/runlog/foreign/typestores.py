"""Which ROS distro's message definitions decode a bag that stores none (every bag before Iron).

A rosbag2 bag recorded before Iron keeps only type names; the definitions come from a rosbags
typestore (``rosbags.typesys.Stores``): the one the user names, else the distro the bag's
``metadata.yaml`` names (``ros_distro``, written since Iron), else :data:`NEWEST_LTS`. The
common message types (``NavSatFix``, ``Odometry``, ``Imu``, ``TFMessage``) are the same in
every ROS 2 distro, so the default decodes a Humble bag's positions exactly.
"""

from __future__ import annotations

from rosbags.typesys import Stores

# ROS 2 long-term-support releases, newest first (ROS 2's release list: the May release of
# an even year is supported for five years)
_LTS = ("ros2_lyrical", "ros2_jazzy", "ros2_humble", "ros2_foxy")
NAMES = tuple(s.value for s in Stores if s.value.startswith("ros2_"))
NEWEST_LTS = next(n for n in _LTS if n in NAMES)


class TypestoreChoiceError(ValueError):
    """A typestore name that is not a ROS 2 store of rosbags."""


def store(name: str) -> Stores:
    """Return the rosbags store of a name (``ros2_humble``, or just ``humble``)."""
    key = name.strip().lower()
    if key and not key.startswith("ros2_"):
        key = f"ros2_{key}"
    if key not in NAMES:
        raise TypestoreChoiceError(
            f"typestore {name!r} is not a ROS 2 distro rosbags knows (one of: {', '.join(NAMES)})"
        )
    return Stores(key)


def parse_choice(text: str | None) -> str | None:
    """Return the store name the user asked for (checked), or None for the default."""
    if text is None or not text.strip():
        return None
    return store(text).value


def choose(asked: str | None, ros_distro: str | None) -> tuple[str, str]:
    """Return (store name, why it was chosen) for a bag without stored definitions."""
    if asked:
        return store(asked).value, "as asked"
    distro = (ros_distro or "").strip().lower()
    if distro and f"ros2_{distro}" in NAMES:
        return f"ros2_{distro}", "the distro its metadata.yaml names"
    if distro:
        return NEWEST_LTS, f"its metadata.yaml names {distro!r}, which rosbags does not know"
    return NEWEST_LTS, "the newest LTS distro; its metadata.yaml names none"
