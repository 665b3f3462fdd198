"""What a campaign varies: ``--vary KEY=SPEC`` parsed, checked against a mission, drawn per run.

Run ``i`` of a campaign with seed ``S`` draws each varied key from its own generator seeded with
``(S, i, tag(key))``: a run's parameters depend on the spec and ``S`` only (never on the worker
count or the engine), and adding a key to a campaign does not change the draws of the others.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import ValidationError

from weed_core.mission.model import Mission, Settings
from weed_core.robot.config import RobotConfig

VaryKind = Literal["uniform", "choice", "value"]
Param = float | str

WORLD_KEYS = ("world.unknown_obstacles", "world.obstacle_jitter_m", "world.random_targets")
COUNT_KEYS = ("world.unknown_obstacles", "world.random_targets")  # whole numbers
MAX_RUNS = 100_000  # per campaign; a larger one is a typo more often than a plan
MAX_UNKNOWN_OBSTACLES = 500  # random obstacles per run
MAX_JITTER_M = 100.0  # sigma of the known map's error, m
MAX_RANDOM_TARGETS = 1000  # random targets per run: the camera tests each one every frame


@dataclass(frozen=True)
class Vary:
    """One ``--vary KEY=SPEC``: a uniform range ``(low, high)``, choices, or one ``(value,)``."""

    key: str
    kind: VaryKind
    values: tuple[Param, ...]

    def to_text(self) -> str:
        """Return the ``KEY=SPEC`` form that :func:`parse_vary` reads back."""
        if self.kind == "uniform":
            return f"{self.key}={_fmt(self.values[0])}:{_fmt(self.values[1])}"
        return f"{self.key}={','.join(_fmt(v) for v in self.values)}"


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign: ``runs`` runs, run ``i`` simulated with seed ``seed + i``, and what varies."""

    runs: int
    seed: int = 0
    vary: tuple[Vary, ...] = ()

    def __post_init__(self) -> None:
        if not 1 <= self.runs <= MAX_RUNS:
            raise ValueError(f"runs: must be between 1 and {MAX_RUNS}, got {self.runs}")
        if not 0 <= self.seed < 2**62:
            raise ValueError(f"seed: must be a non-negative integer below 2**62, got {self.seed}")
        keys = [v.key for v in self.vary]
        for key in keys:
            if keys.count(key) > 1:
                raise ValueError(f"--vary {key}: given more than once")

    def to_dict(self) -> dict[str, Any]:
        """Return the spec as JSON-ready data (``vary`` as ``KEY=SPEC`` texts)."""
        return {"runs": self.runs, "seed": self.seed, "vary": [v.to_text() for v in self.vary]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CampaignSpec:
        """Read back :meth:`to_dict`."""
        vary = tuple(parse_vary(str(t)) for t in d.get("vary", ()))
        return cls(runs=int(d["runs"]), seed=int(d.get("seed", 0)), vary=vary)


def _fmt(value: Param) -> str:
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def parse_vary(text: str) -> Vary:
    """Parse ``KEY=SPEC``: ``A:B`` uniform, ``A,B,C`` choice, else one value."""
    key, sep, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not sep or not key:
        raise ValueError(f"--vary {text!r}: expected KEY=SPEC, e.g. robot.gps.sigma_m=0.5:2")
    if not (key.startswith(("robot.", "settings.")) or key == "speed_profile" or key in WORLD_KEYS):
        raise ValueError(
            f"--vary {key}: unknown key; use robot.<config path>, settings.<settings path>, "
            f"speed_profile, {', '.join(WORLD_KEYS[:-1])} or {WORLD_KEYS[-1]}"
        )
    if not spec:
        raise ValueError(f"--vary {key}: empty SPEC; give A:B, A,B,C or one value")
    if ":" in spec:
        parts = spec.split(":")
        nums = [_number(p.strip()) for p in parts]
        if len(parts) != 2 or nums[0] is None or nums[1] is None:
            raise ValueError(f"--vary {key}: uniform range {spec!r} must be two numbers LOW:HIGH")
        if nums[0] > nums[1]:
            raise ValueError(f"--vary {key}: uniform range {spec!r} has LOW above HIGH")
        return Vary(key, "uniform", (nums[0], nums[1]))
    items = [p.strip() for p in spec.split(",")]
    if any(not p for p in items):
        raise ValueError(f"--vary {key}: empty choice in {spec!r}")
    values = tuple(_choice(p) for p in items)
    return Vary(key, "choice" if len(values) > 1 else "value", values)


def _choice(text: str) -> Param:
    num = _number(text)
    return text if num is None else num


def _leaf(tree: dict[str, Any], path: list[str]) -> Any:
    node: Any = tree
    for part in path:
        if not isinstance(node, dict) or part not in node:
            raise KeyError(part)
        node = node[part]
    return node


def _default_leaf(key: str) -> Any:
    """Return the default value behind a robot/settings key (KeyError when there is none)."""
    if key.startswith("robot."):
        return _leaf(RobotConfig().model_dump(), key.split(".")[1:])
    if key.startswith("settings.robot"):
        raise KeyError("robot")
    return _leaf(Settings().model_dump(), key.split(".")[1:])


def is_integer_key(key: str) -> bool:
    """Whether the key takes whole numbers (an obstacle count, an int config field)."""
    if key in COUNT_KEYS:
        return True
    if key.startswith(("robot.", "settings.")):
        try:
            value = _default_leaf(key)
        except KeyError:
            return False
        return isinstance(value, int) and not isinstance(value, bool)
    return False


def key_tag(key: str) -> int:
    """Return the stable number that separates one key's random stream from the others'."""
    return zlib.crc32(key.encode())


def draw(vary: Vary, seed: int, index: int) -> Param:
    """Draw the value of one varied key for run ``index`` of a campaign with ``seed``."""
    if vary.kind == "value":
        value = vary.values[0]
    else:
        rng = np.random.default_rng([seed, index, key_tag(vary.key)])
        if vary.kind == "choice":
            value = vary.values[int(rng.integers(len(vary.values)))]
        else:
            low, high = float(vary.values[0]), float(vary.values[1])
            if is_integer_key(vary.key):
                return int(rng.integers(math.ceil(low), math.floor(high) + 1))
            return low + (high - low) * float(rng.random())
    if isinstance(value, float) and is_integer_key(vary.key) and value.is_integer():
        return int(value)
    return value


def run_params(spec: CampaignSpec, index: int) -> dict[str, Param]:
    """Return the varied keys' values of run ``index``, drawn from a generator of (S, i)."""
    return {v.key: draw(v, spec.seed, index) for v in spec.vary}


def apply_params(mission: Mission, params: dict[str, Param]) -> Mission:
    """Return the mission with robot, settings and speed keys set (world keys are left out)."""
    keys = [k for k in params if k not in WORLD_KEYS]
    if not keys:
        return mission
    data = mission.model_dump(mode="json")
    for key in keys:
        value = params[key]
        if key == "speed_profile":
            for r in data["routes"]:
                r["speed"] = value
            continue
        parts = key.split(".")
        node = data["settings"]["robot"] if parts[0] == "robot" else data["settings"]
        for part in parts[1:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise ValueError(f"{where}: {err['msg']}") from None


def check_vary(mission: Mission, vary: Vary) -> None:
    """Raise ValueError naming the key when it does not exist or a value does not fit it."""
    key = vary.key
    if key in WORLD_KEYS:
        top = {
            "world.unknown_obstacles": MAX_UNKNOWN_OBSTACLES,
            "world.random_targets": MAX_RANDOM_TARGETS,
        }.get(key, MAX_JITTER_M)
        for v in vary.values:
            if isinstance(v, str) or not 0 <= v <= top:
                raise ValueError(f"--vary {key}: {v!r} is not a number between 0 and {top:g}")
        if key in COUNT_KEYS and vary.kind != "uniform":
            bad = [v for v in vary.values if isinstance(v, float) and not v.is_integer()]
            if bad:
                raise ValueError(f"--vary {key}: {bad[0]!r} is not a whole count")
        if key in COUNT_KEYS and vary.kind == "uniform":
            low, high = float(vary.values[0]), float(vary.values[1])
            if math.ceil(low) > math.floor(high):
                span = f"{_fmt(low)}:{_fmt(high)}"
                raise ValueError(f"--vary {key}: range {span} holds no whole number")
        if key == "world.random_targets":
            _check_target_area(mission)
        return
    if key != "speed_profile":
        try:
            leaf = _default_leaf(key)
        except KeyError as exc:
            raise ValueError(f"--vary {key}: no such setting ({exc.args[0]!r} not found)") from None
        if isinstance(leaf, dict | list):
            raise ValueError(f"--vary {key}: names a group, not one value")
        if vary.kind == "uniform" and (isinstance(leaf, bool) or not isinstance(leaf, int | float)):
            raise ValueError(f"--vary {key}: a uniform range needs a numeric setting")
    if vary.kind == "uniform" and is_integer_key(key):
        low, high = float(vary.values[0]), float(vary.values[1])
        if math.ceil(low) > math.floor(high):
            raise ValueError(f"--vary {key}: range {_fmt(low)}:{_fmt(high)} holds no whole number")
    for value in vary.values:
        if isinstance(value, float) and is_integer_key(key) and value.is_integer():
            value = int(value)
        try:
            apply_params(mission, {key: value})
        except ValueError as exc:
            raise ValueError(f"--vary {key}: value {_fmt(value)} is refused ({exc})") from None


def _check_target_area(mission: Mission) -> None:
    """Raise ValueError when the mission has nowhere to draw random targets."""
    from weed_core.campaign.targets import target_regions
    from weed_core.geo import LocalFrame

    try:
        target_regions(mission, LocalFrame(mission.origin.lat, mission.origin.lon))
    except ValueError as exc:
        raise ValueError(f"--vary {exc}") from None
