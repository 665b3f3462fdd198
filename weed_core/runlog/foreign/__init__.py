"""Robot logs of other software (ROS 2 MCAP, rosbag2 folders, ROS 1 bags) read into runs.

:func:`detect` tells a file's container by its first bytes; :func:`read_foreign` reads a ROS
log into a fused :class:`~weed_core.runlog.foreign.fuse.Track`; :func:`record_track` feeds that
track to any :class:`~weed_core.sim.recorder.Recorder`, so an import becomes one of our MCAP
logs (:func:`convert_log`) and ``weed replay`` reads it in memory (:func:`load_log`). Our own
and Foxglove MCAP logs go straight to :func:`~weed_core.runlog.read_run`.
"""

from __future__ import annotations

from weed_core.runlog.foreign.convert import (
    ImportNotes,
    convert_log,
    detect,
    load_log,
    read_foreign,
    record_track,
)
from weed_core.runlog.foreign.kinds import ROLES, TopicChoiceError, parse_topic_choice

__all__ = [
    "ROLES",
    "ImportNotes",
    "TopicChoiceError",
    "convert_log",
    "detect",
    "load_log",
    "parse_topic_choice",
    "read_foreign",
    "record_track",
]
