"""Replay time: poses at logged samples, interpolation, flips, event stepping, speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.replay.timeline import (
    next_event_time,
    parse_speed,
    pose_at,
    previous_event_time,
)
from weed_core.runlog.data import RunData


def test_pose_at_a_sample_time_is_the_logged_pose(square_run: RunData) -> None:
    for i in (0, 17, 400, len(square_run.t_s) - 1):
        p = pose_at(square_run, float(square_run.t_s[i]))
        assert p.x_m == pytest.approx(square_run.x_m[i], abs=1e-9)
        assert p.y_m == pytest.approx(square_run.y_m[i], abs=1e-9)
        assert math.remainder(p.yaw_rad - square_run.yaw_rad[i], 2 * math.pi) == pytest.approx(
            0.0, abs=1e-9
        )
        assert p.module_angles_rad == pytest.approx(tuple(square_run.module_angles_rad[i]))


def test_pose_between_samples_is_interpolated(square_run: RunData) -> None:
    t = 0.5 * (square_run.t_s[10] + square_run.t_s[11])
    p = pose_at(square_run, float(t))
    assert p.x_m == pytest.approx(0.5 * (square_run.x_m[10] + square_run.x_m[11]))


def test_pose_is_clamped_outside_the_run(square_run: RunData) -> None:
    assert pose_at(square_run, -5.0).x_m == square_run.x_m[0]
    assert pose_at(square_run, 1e9).y_m == square_run.y_m[-1]


def test_yaw_interpolates_the_short_way_across_pi() -> None:
    run = _two_samples(yaw=(math.pi - 0.1, -math.pi + 0.1))
    assert abs(pose_at(run, 0.5).yaw_rad) == pytest.approx(math.pi, abs=1e-9)


def test_module_flip_holds_instead_of_sweeping_through_the_body() -> None:
    run = _two_samples(angles=((1.5, 0.0, 0.0), (-1.5, 0.2, 0.0)))
    p = pose_at(run, 0.5)
    assert p.module_angles_rad[0] == pytest.approx(1.5)
    assert p.module_angles_rad[1] == pytest.approx(0.1)


def test_gps_only_log_draws_modules_straight() -> None:
    run = _two_samples(angles=((np.nan,) * 3, (np.nan,) * 3))
    assert pose_at(run, 0.3).module_angles_rad == (0.0, 0.0, 0.0)


def test_event_stepping_moves_to_strictly_later_or_earlier_events() -> None:
    times = np.array([1.0, 5.0, 9.0])
    assert next_event_time(times, 1.0) == 5.0
    assert next_event_time(times, 9.0) is None
    assert previous_event_time(times, 5.0) == 1.0
    assert previous_event_time(times, 1.0) is None


def test_speeds_outside_the_range_are_refused() -> None:
    assert parse_speed("0.1x") == 0.1 and parse_speed("50x") == 50.0
    with pytest.raises(ValueError, match="outside"):
        parse_speed("100x")


def _two_samples(
    yaw: tuple[float, float] = (0.0, 0.0),
    angles: tuple[tuple[float, ...], tuple[float, ...]] = ((0.0,) * 3, (0.0,) * 3),
) -> RunData:
    from app.replay.demo import demo_run

    base = demo_run(0.1)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(
        t_s=np.array([0.0, 1.0]), x_m=np.array([0.0, 1.0]), y_m=np.zeros(2),
        yaw_rad=np.array(yaw), module_angles_rad=np.array(angles, dtype=np.float64),
    )  # fmt: skip
    return RunData(**fields)
