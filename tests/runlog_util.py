"""Helpers shared by the run-log tests: write synthetic runs, compare RunData field by field."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import foxglove
import numpy as np
from foxglove.channels import LocationFixChannel
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import LocationFix

from weed_core.runlog import McapRecorder, RunData, from_memory
from weed_core.runlog.synthetic import synthetic_run
from weed_core.sim.recorder import MemoryRecorder

# Precision the writer keeps (docs/runlog.md): 0.1 mm, ~1e-6 rad, 1e-5 m/s, 1e-3 deg C.
ATOL = {"default": 1e-4, "driver_temps_c": 1e-3, "gps_lat": 1e-9, "gps_lon": 1e-9}
ANGLES = {"yaw_rad", "est_yaw_rad", "compass_yaw_rad", "frame_yaw_rad"}


# The fields of the slow state topics (/robot/pose_estimate, /robot/wheels, /robot/drivers),
# which the log keeps every 0.2 s and the reader holds in between (docs/runlog.md).
SLOW_FIELDS = (
    "est_x_m",
    "est_y_m",
    "est_yaw_rad",
    "wheel_speeds_mps",
    "body_vx_mps",
    "body_vy_mps",
    "body_w_radps",
    "slip_mps",
    "driver_temps_c",
    "derate_factor",
    "speed_scale_k",
)


def slow_states(t_s: np.ndarray) -> np.ndarray:
    """Return, per state, the index of the state whose slow topics the log holds for it."""
    held = np.zeros(len(t_s), dtype=np.int64)
    last, next_t = 0, -np.inf
    for i, t in enumerate(t_s):
        if t >= next_t - 1e-9:  # a slow state: 0.15 s after the last (every other at 10 Hz)
            last, next_t = i, t + 0.15
        held[i] = last
    return held


def as_logged(run: RunData) -> RunData:
    """Return ``run`` as its log keeps it: the slow state fields held from the last 5 Hz state."""
    held = slow_states(run.t_s)
    return dataclasses.replace(run, **{f: getattr(run, f)[held] for f in SLOW_FIELDS})


def write_synthetic(path: Path, duration_s: float = 60.0, seed: int = 0, **kw: object) -> RunData:
    """Write a synthetic run to ``path``; return that run as its log keeps it (as_logged)."""
    mem = MemoryRecorder()
    synthetic_run(mem, duration_s, seed)
    with McapRecorder(path, **kw) as rec:  # type: ignore[arg-type]
        synthetic_run(rec, duration_s, seed)
    return as_logged(from_memory(mem))


def assert_same_run(got: RunData, want: RunData) -> None:
    """Assert every field of two RunData agrees within the writer's precision."""
    for f in dataclasses.fields(want):
        a, b = getattr(got, f.name), getattr(want, f.name)
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape, f"{f.name}: shape {a.shape} != {b.shape}"
            assert a.dtype == b.dtype, f"{f.name}: dtype {a.dtype} != {b.dtype}"
            if f.name in ANGLES:
                a = np.remainder(a - b + np.pi, 2 * np.pi) - np.pi
                b = np.zeros_like(b)
            tol = ATOL.get(f.name, ATOL["default"])
            assert np.allclose(a, b, atol=tol, rtol=0, equal_nan=True), (
                f"{f.name}: max error {np.nanmax(np.abs(a - b))}"
            )
        elif f.name == "events":
            assert len(a) == len(b)
            for ea, eb in zip(a, b, strict=True):
                assert ea["kind"] == eb["kind"] and ea["message"] == eb["message"]
                assert ea["data"] == eb["data"] and ea["level"] == eb["level"]
                assert abs(ea["t_s"] - eb["t_s"]) < 1e-9
        else:
            assert a == b, f"{f.name}: {a!r} != {b!r}"


def write_sdk_fixes(path: Path, count: int, *, heading: bool = False) -> None:
    """Write ``count`` GPS fixes at 4 Hz with ``foxglove-sdk``, in small (2 KiB) zstd chunks.

    The fixes go 0.11 m north each; ``heading`` adds a heading (so a compass track) to each.
    Log times are wall-clock, as a robot's are.
    """
    ctx = foxglove.Context()
    options = MCAPWriteOptions(compression=MCAPCompression.Zstd, chunk_size=2048)
    writer = foxglove.open_mcap(str(path), context=ctx, writer_options=options)
    channel = LocationFixChannel("/fix", context=ctx)
    for i in range(count):
        extra = {"heading": 0.1 * (i % 7)} if heading else {}
        fix = LocationFix(latitude=51.18 + i * 1e-6, longitude=-2.03, **extra)
        channel.log(fix, log_time=1_765_000_000 * 10**9 + i * 250_000_000)
    writer.close()
