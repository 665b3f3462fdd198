"""The simulator's sample, event and recorder types, re-exported from :mod:`weed_core.records`.

They live in that leaf module (it imports nothing of the package) so that navigation and the
robot core can emit events without importing the simulator that drives them.
"""

from __future__ import annotations

from weed_core.records import (
    DEBUG,
    ERROR,
    FATAL,
    INFO,
    WARNING,
    CameraFrame,
    CompassReading,
    Event,
    EventKind,
    GpsFix,
    MemoryRecorder,
    NullRecorder,
    Recorder,
    RunHeader,
    SonarReading,
    StateSample,
)

__all__ = [
    "DEBUG",
    "ERROR",
    "FATAL",
    "INFO",
    "WARNING",
    "CameraFrame",
    "CompassReading",
    "Event",
    "EventKind",
    "GpsFix",
    "MemoryRecorder",
    "NullRecorder",
    "Recorder",
    "RunHeader",
    "SonarReading",
    "StateSample",
]
