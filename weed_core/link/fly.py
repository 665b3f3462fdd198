"""Run the simulator as a MAVLink rover for ``weed simulate --mavlink`` (see :mod:`.rover`)."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.model import Mission

LINGER_S = 1.5  # [s] wall: heartbeats after the end, so ground stations see the last state


def fly(
    mission: Mission, args: argparse.Namespace, seed: int, config: Any, recorder: Any
) -> Any | None:
    """Fly ``mission`` (or the one uploaded) as a MAVLink rover; return the run's result.

    Returns None (after a message) for bad input: an endpoint pymavlink cannot open, a rate
    that is not positive, an upload that is not a ground route.
    """
    from weed_core.link import LinkError
    from weed_core.link.rover import MavRover
    from weed_core.sim import run as simulate

    if not args.rate > 0:
        print("error: --rate must be above 0", file=sys.stderr)
        return None
    try:
        rover = MavRover(args.mavlink, mission, rate=args.rate, inner=recorder)
    except (LinkError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None
    rover.start()
    try:
        if args.wait_upload:
            print("waiting for a mission upload and start", file=sys.stderr, flush=True)
            while not (rover.uploaded.is_set() and rover.started.is_set()):
                rover.started.wait(0.2)
                if rover.started.is_set() and not rover.uploaded.is_set():
                    rover.started.clear()  # a start before any upload starts nothing
                    rover.status_text("Upload a mission first", 4)
        try:
            run_mission = rover.mission_to_run()
        except MissionError as exc:
            for problem in exc.problems:
                print(f"upload: {problem}", file=sys.stderr)
            return None
        for note in rover.notes:
            print(f"upload: {note}", file=sys.stderr)
        result = simulate(run_mission, seed=seed, config=config, recorder=rover)
        time.sleep(LINGER_S)
        return result
    finally:
        rover.close()
