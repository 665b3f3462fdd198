"""Guidance: blended legs, heading modes, sonar slow-down and avoidance, progress, executive."""

from weed_core.nav.executive import Command, Executive, Outcome
from weed_core.nav.leg import Leg
from weed_core.nav.lspb import Profile, profile, sample
from weed_core.nav.progress import DisplacementProgressChecker, ProgressChecker, make_checker

__all__ = [
    "Command",
    "DisplacementProgressChecker",
    "Executive",
    "Leg",
    "Outcome",
    "Profile",
    "ProgressChecker",
    "make_checker",
    "profile",
    "sample",
]
