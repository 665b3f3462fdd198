"""``weed robot``: print the robot configuration."""

from __future__ import annotations

import argparse
from typing import Any

from weed_core.robot import RobotConfig


def register(sub: Any) -> None:
    """Add the ``robot`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser("robot", help="print the robot configuration")
    p.add_argument("--json", action="store_true", help="print every number as JSON")
    p.add_argument("--config", help="a RobotConfig JSON file to load instead of the defaults")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the configuration, as JSON or as a short table."""
    config = RobotConfig.from_file(args.config) if args.config else RobotConfig()
    if args.json:
        print(config.to_json())
        return 0
    print(f"module pivots (body frame, m): {config.module_pivots_m}")
    print(f"pivot radius: {config.pivot_radius_m:.4f} m")
    print(f"wheel diameter {config.wheel_diameter_m} m, module track {config.module_track_m} m")
    print(
        f"max wheel speed {config.max_wheel_speed_mps} m/s at {config.control_rate_hz} Hz control"
    )
    print("use --json for every number")
    return 0
