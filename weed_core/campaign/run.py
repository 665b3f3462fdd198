"""One run of a campaign: its prepared inputs, its simulation without a log, its result row."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from weed_core.campaign.spec import CampaignSpec, Param, apply_params, key_tag, run_params
from weed_core.campaign.targets import add_random_targets
from weed_core.campaign.world import add_unknown_obstacles, jitter_known_obstacles
from weed_core.geo import LocalFrame
from weed_core.mission.estimate import BUDGET_RESERVE_FRACTION
from weed_core.mission.model import Mission
from weed_core.outcome import mission_outcome
from weed_core.robot.config import RobotConfig

WORLD_TAG = key_tag("world")  # the world's random stream, apart from every key's own
# Random targets have a stream of their own: adding them to a campaign leaves the draws of its
# unknown obstacles as they were (bar an obstacle that would have covered a target).
TARGETS_TAG = key_tag("world.targets")


@dataclass(frozen=True)
class PreparedRun:
    """Everything run ``index`` simulates: the varied, randomized mission, its config and seed."""

    index: int
    seed: int
    params: dict[str, Param]
    mission: Mission
    config: RobotConfig
    unknown_placed: int = 0
    random_targets: tuple[str, ...] = ()  # ids of the targets world.random_targets drew


def prepare_run(mission: Mission, spec: CampaignSpec, index: int) -> PreparedRun:
    """Return run ``index``'s inputs; simulating them with a log replays that run in full."""
    from weed_core.sim.runner import effective_config

    params = run_params(spec, index)
    varied = apply_params(mission, params)
    rng = np.random.default_rng([spec.seed, index, WORLD_TAG])
    # Jitter first, so random obstacles keep clear of where known ones really stand.
    sigma = float(params.get("world.obstacle_jitter_m", 0.0))
    varied = jitter_known_obstacles(varied, sigma, rng)
    # Targets before obstacles, so no random obstacle is dropped on top of a target.
    target_rng = np.random.default_rng([spec.seed, index, TARGETS_TAG])
    count = int(params.get("world.random_targets", 0))
    varied, random_targets = add_random_targets(varied, count, target_rng)
    drawn = add_unknown_obstacles(varied, int(params.get("world.unknown_obstacles", 0)), rng)
    return PreparedRun(
        index=index,
        seed=spec.seed + index,
        params=params,
        mission=drawn.mission,
        config=effective_config(drawn.mission, None),
        unknown_placed=drawn.unknown_placed,
        random_targets=random_targets,
    )


@dataclass(frozen=True)
class RunRow:
    """One finished run of a campaign: small, picklable, JSON-ready through :meth:`to_dict`.

    ``status`` is completed, failed or error; ``reason`` why it failed (None when completed;
    the message for an error). Times in simulated seconds, distance in metres, temperatures
    in degrees C; ``end_lon``/``end_lat`` where the robot stopped (None for an error);
    ``within_budget``: completed with the reserve left, by ``1 - BUDGET_RESERVE_FRACTION`` of
    this run's own ``time_budget_s`` (a run that reaches the budget has failed, so "completed
    inside the budget" would only restate ``completed``); ``random_targets`` how many
    ``world.random_targets`` placed and ``random_identified`` how many of them were identified.
    """

    index: int
    seed: int
    status: str
    reason: str | None
    sim_time_s: float = 0.0
    distance_m: float = 0.0
    route_switches: int = 0
    targets_identified: tuple[str, ...] = ()
    peak_driver_c: float = 0.0
    derated_s: float = 0.0
    within_budget: bool = False
    time_budget_s: float | None = None  # this run's own budget (it may be varied), s
    end_lon: float | None = None
    end_lat: float | None = None
    params: dict[str, Param] = field(default_factory=dict)
    random_targets: int = 0
    random_identified: int = 0

    @property
    def outcome(self) -> str:
        """Return ``completed``, ``error`` or ``failed/<reason>``."""
        return mission_outcome(self.status, self.reason)

    def to_dict(self) -> dict[str, Any]:
        """Return the row as JSON-ready data."""
        d = asdict(self)
        d["targets_identified"] = list(self.targets_identified)
        d["params"] = dict(self.params)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunRow:
        """Read back :meth:`to_dict` (keys a store adds, such as ``seq``, are left out)."""
        data = {k: v for k, v in d.items() if k in _ROW_FIELDS}
        data["targets_identified"] = tuple(data.get("targets_identified", ()))
        data["params"] = dict(data.get("params", {}))
        return cls(**data)


_ROW_FIELDS = frozenset(f.name for f in fields(RunRow))


def finished_with_reserve(sim_time_s: float, time_budget_s: float) -> bool:
    """Whether a run that took ``sim_time_s`` left the budget's reserve untouched."""
    return sim_time_s <= (1.0 - BUDGET_RESERVE_FRACTION) * time_budget_s


def error_row(spec: CampaignSpec, index: int, message: str) -> RunRow:
    """Return the row of a run that could not finish (an exception, a worker that died)."""
    try:
        params = run_params(spec, index)
    except Exception:  # the spec itself is broken: keep the row, lose only its params
        params = {}
    return RunRow(
        index=index, seed=spec.seed + index, status="error", reason=message, params=params
    )


_missions: dict[str, Mission] = {}


def _mission(mission_json: str) -> Mission:
    """Return the mission of a JSON text, parsed once per process (workers run many)."""
    mission = _missions.get(mission_json)
    if mission is None:
        mission = Mission.model_validate_json(mission_json)
        _missions.clear()  # one campaign at a time per worker: keep memory flat
        _missions[mission_json] = mission
    return mission


def simulate_prepared(prepared: PreparedRun) -> RunRow:
    """Simulate a prepared run without a log and return its row."""
    from weed_core.sim.runner import run

    m = prepared.mission
    result = run(m, seed=prepared.seed, config=prepared.config)
    s = result.summary
    frame = LocalFrame(m.origin.lat, m.origin.lon)
    end_x, end_y = result.extra.get("end_x_m"), result.extra.get("end_y_m")
    end_lat = end_lon = None
    if end_x is not None and end_y is not None and math.isfinite(end_x + end_y):
        end_lat, end_lon = (round(v, 7) for v in frame.to_geodetic(end_x, end_y))
    completed = s["status"] == "completed"
    identified = tuple(t["id"] for t in s["targets_identified"])
    drawn = set(prepared.random_targets)
    budget_s = float(m.settings.time_budget_s)
    return RunRow(
        index=prepared.index,
        seed=prepared.seed,
        status=str(s["status"]),
        reason=None if completed else str(s["reason"]),
        sim_time_s=float(s["sim_time_s"]),
        distance_m=float(s["distance_m"]),
        route_switches=len(s["route_switches"]),
        targets_identified=identified,
        peak_driver_c=float(s["peak_driver_temp_c"]),
        derated_s=float(s["derated_time_s"]),
        within_budget=completed and finished_with_reserve(s["sim_time_s"], budget_s),
        time_budget_s=budget_s,
        end_lon=end_lon,
        end_lat=end_lat,
        params=prepared.params,
        random_targets=len(drawn),
        random_identified=len(drawn.intersection(identified)),
    )


def simulate_run(mission_json: str, spec: CampaignSpec, index: int) -> RunRow:
    """Simulate run ``index`` of a campaign without a log; an exception becomes an error row."""
    try:
        return simulate_prepared(prepare_run(_mission(mission_json), spec, index))
    except Exception as exc:  # one broken run must not end the campaign
        return error_row(spec, index, f"{type(exc).__name__}: {exc}"[:500])
