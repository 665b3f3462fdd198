"""Body heading by the waypoint's heading mode: the body can face away from the travel."""

from __future__ import annotations

import math
from typing import Final

from weed_core.geo import LocalFrame, wrap_pi
from weed_core.mission.model import (
    HeadingAlongTrack,
    HeadingHold,
    HeadingLookAt,
    HeadingMode,
    HeadingPan,
    HeadingSpin,
    compass_deg_to_enu_rad,
)

YAW_GAIN_PER_S: Final = 2.0  # yaw-rate command per radian of heading error, 1/s


class HeadingControl:
    """Target yaw and a yaw-rate command for one leg, from the leg's heading mode."""

    def __init__(
        self, mode: HeadingMode, track_rad: float, start_yaw_rad: float, frame: LocalFrame
    ) -> None:
        self.mode = mode
        self.track_rad = track_rad
        self._spin_yaw = start_yaw_rad
        self._look: tuple[float, float] | None = None
        if isinstance(mode, HeadingLookAt):
            self._look = frame.to_local(mode.lat, mode.lon)
        self._hold = (
            compass_deg_to_enu_rad(mode.heading_deg) if isinstance(mode, HeadingHold) else 0.0
        )
        # A constant target over the leg (along_track, hold): a plain float and a flag, as an
        # Optional float would be boxed in the compiled build.
        self._has_fixed = False
        self._fixed_rad = 0.0
        if isinstance(mode, HeadingAlongTrack):
            self._has_fixed = True
            self._fixed_rad = wrap_pi(track_rad - math.radians(mode.offset_deg))
        elif isinstance(mode, HeadingHold):
            self._has_fixed = True
            self._fixed_rad = self._hold

    def command(
        self, t_leg_s: float, dt_s: float, x_m: float, y_m: float, yaw_rad: float, max_w: float
    ) -> float:
        """Return the yaw-rate command (rad/s CCW) for this step."""
        if self._has_fixed:  # along_track and hold: a constant target over the leg
            e = self._fixed_rad - yaw_rad
            if e > math.pi or e < -math.pi:
                e = wrap_pi(e)
            w = YAW_GAIN_PER_S * e
            return max_w if w > max_w else (-max_w if w < -max_w else w)
        m = self.mode
        ff = 0.0
        if isinstance(m, HeadingAlongTrack):
            target = self.track_rad - math.radians(m.offset_deg)
        elif isinstance(m, HeadingHold):
            target = self._hold
        elif isinstance(m, HeadingLookAt):
            assert self._look is not None
            target = math.atan2(self._look[1] - y_m, self._look[0] - x_m)
        elif isinstance(m, HeadingPan):
            amp, om = math.radians(m.amplitude_deg), 2.0 * math.pi / m.period_s
            target = self.track_rad + amp * math.sin(om * t_leg_s)
            ff = amp * om * math.cos(om * t_leg_s)
        elif isinstance(m, HeadingSpin):
            ff = -math.radians(m.rate_deg_s)  # clockwise positive in the file
            self._spin_yaw = wrap_pi(self._spin_yaw + ff * dt_s)
            target = self._spin_yaw
        else:  # pragma: no cover - the union is exhaustive
            target = yaw_rad
        w = ff + YAW_GAIN_PER_S * wrap_pi(target - yaw_rad)
        return max(-max_w, min(max_w, w))
