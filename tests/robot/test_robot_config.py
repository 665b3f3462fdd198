"""RobotConfig: DESIGN defaults, JSON round trip, overrides, and `weed robot --json`."""

import json
import math

import pytest
from cli_run import weed
from pydantic import ValidationError

from weed_core.robot import RobotConfig


def test_defaults_match_design_table() -> None:
    c = RobotConfig()
    assert c.pivot_radius_m == pytest.approx(0.2309, abs=1e-4)
    assert c.wheel_diameter_m == 0.12
    assert c.module_track_m == 0.15
    assert c.max_wheel_speed_mps == 2.9
    assert (c.conservative_speed_mps, c.maximum_speed_mps) == (0.8, 2.0)
    assert c.mass_kg == 15.0 and c.control_rate_hz == 50.0
    assert c.sonar.count == 6 and c.sonar.max_range_m == 6.0 and c.sonar.min_range_m == 0.16
    assert c.gps.rate_hz == 4.0 and c.gps.sigma_m == 2.0 and c.gps.bias_tau_s == 60.0
    assert c.camera.hfov_deg == 60.0


def test_module_pivots_form_equilateral_triangle_of_side_0_4() -> None:
    p = RobotConfig().module_pivots_m
    assert p[0][1] == pytest.approx(0.0) and p[0][0] > 0  # module 1 forward
    for i in range(3):
        j = (i + 1) % 3
        assert math.dist(p[i], p[j]) == pytest.approx(0.4, abs=1e-12)


def test_json_round_trip_and_overrides() -> None:
    c = RobotConfig()
    assert RobotConfig.from_json(c.to_json()) == c
    d = c.with_overrides({"gps": {"sigma_m": 5.0}, "mass_kg": 20})
    assert d.gps.sigma_m == 5.0 and d.mass_kg == 20 and d.gps.rate_hz == c.gps.rate_hz


def test_bad_values_are_refused_naming_the_field() -> None:
    with pytest.raises(ValidationError, match=r"gps\.sigma_m"):
        RobotConfig().with_overrides({"gps": {"sigma_m": -1}})
    with pytest.raises(ValidationError, match="mass_kg"):
        RobotConfig.from_json('{"mass_kg": NaN}')
    with pytest.raises(ValidationError, match="no_such_field"):
        RobotConfig.from_json('{"no_such_field": 1}')


def test_cli_robot_json_prints_the_defaults() -> None:
    run = weed("robot", "--json")
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert RobotConfig.model_validate(json.loads(out)) == RobotConfig()
