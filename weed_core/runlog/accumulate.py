"""Compact columns that messages are decoded into, and their assembly into state arrays.

Each topic's messages go into an ``array('q')`` of log times and an ``array('d')`` of values
(a few bytes per number, not a Python object per message). State topics written at the same
instant as ``/robot/pose`` are joined to it by log time: ``/robot/modules`` exactly (a sample
missing, e.g. a crash between two messages of one state, becomes NaN rather than shifting the
others); the slow state topics, written every 0.2 s, hold their latest sample at or before each
pose for at most ``topics.SLOW_STATE_HOLD_NS`` (NaN beyond).
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable
from typing import Any

import numpy as np
import numpy.typing as npt

from weed_core.runlog import topics as tp
from weed_core.runlog.rows import yaw_from_quaternions

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


class Columns:
    """Log times (ns, relative to the run's t0) and ``width`` float values per message."""

    __slots__ = ("t", "values", "width")

    def __init__(self, width: int) -> None:
        self.width = width
        self.t: array[int] = array("q")
        self.values: array[float] = array("d")

    def add(self, t_ns: int, row: Iterable[float]) -> None:
        """Append one message."""
        self.t.append(t_ns)
        self.values.extend(row)

    def extend(self, t_ns: list[int], rows: array[float]) -> None:
        """Append messages: their times, and their rows one after the other."""
        if len(rows) != len(t_ns) * self.width:
            raise ValueError(f"{len(rows)} values for {len(t_ns)} rows of {self.width}")
        self.t.extend(t_ns)
        self.values.extend(rows)


def sort_by_time(cols: Columns) -> tuple[F64, F64]:
    """Return (t_s (n,), values (n, width)) sorted by time (stable: file order breaks ties)."""
    t, v = sort_ns(cols)
    return t.astype(np.float64) / 1e9, v


def sort_ns(cols: Columns) -> tuple[I64, F64]:
    """Return (t_ns (n,) int64, values (n, width)) sorted by time."""
    t = np.frombuffer(cols.t, dtype=np.int64).copy() if len(cols.t) else np.zeros(0, np.int64)
    v = np.frombuffer(cols.values, dtype=np.float64).copy() if len(cols.values) else np.zeros(0)
    v = v.reshape(len(t), cols.width)
    if len(t) > 1 and np.any(np.diff(t) < 0):
        order = np.argsort(t, kind="stable")
        t, v = t[order], v[order]
    return t, v


def align(t_main: I64, cols: Columns | None, width: int) -> F64:
    """Return the rows of ``cols`` at exactly the times ``t_main`` (NaN where absent)."""
    out = np.full((len(t_main), width), np.nan)
    if cols is None or not len(cols.t):
        return out
    t, v = sort_ns(cols)
    idx = np.searchsorted(t, t_main)
    idx_c = np.minimum(idx, len(t) - 1)
    hit = t[idx_c] == t_main
    out[hit] = v[idx_c[hit]]
    return out


def hold(t_main: I64, cols: Columns | None, width: int, max_age_ns: int) -> F64:
    """Return the latest row of ``cols`` at or before each of ``t_main``, at most that old."""
    out = np.full((len(t_main), width), np.nan)
    if cols is None or not len(cols.t):
        return out
    t, v = sort_ns(cols)
    idx = np.searchsorted(t, t_main, side="right") - 1
    idx_c = np.maximum(idx, 0)
    hit = (idx >= 0) & (t_main - t[idx_c] <= max_age_ns)
    out[hit] = v[idx_c[hit]]
    return out


def build_state(
    cols: dict[str, Columns], status_cols: Columns | None, modes: list[str]
) -> dict[str, Any]:
    """Assemble the state-sample fields of RunData from the columns of the state topics."""
    t_ns, pose = sort_ns(cols[tp.POSE])  # x, y, then the orientation quaternion
    age = tp.SLOW_STATE_HOLD_NS
    est = hold(t_ns, cols.get(tp.POSE_ESTIMATE), 6, age)
    mod = align(t_ns, cols.get(tp.MODULES), 6)
    wheels = hold(t_ns, cols.get(tp.WHEELS), 10, age)
    drivers = hold(t_ns, cols.get(tp.DRIVERS), 8, age)
    route = np.full(len(t_ns), -1, dtype=np.int64)
    mode = [""] * len(t_ns)
    if status_cols is not None and len(status_cols.t):
        st_raw = np.frombuffer(status_cols.t, dtype=np.int64)
        order = np.argsort(st_raw, kind="stable")
        st = st_raw[order]
        sv = np.frombuffer(status_cols.values, dtype=np.float64)[order]
        smodes = [modes[i] for i in order]
        k = np.searchsorted(st, t_ns, side="right") - 1
        known = k >= 0
        route[known] = sv[k[known]].astype(np.int64)
        mode = [smodes[i] if i >= 0 else "" for i in k.tolist()]
    return {
        "t_s": t_ns.astype(np.float64) / 1e9,
        "x_m": pose[:, 0].copy(),
        "y_m": pose[:, 1].copy(),
        "yaw_rad": yaw_from_quaternions(pose[:, 2:6]),
        "est_x_m": est[:, 0].copy(),
        "est_y_m": est[:, 1].copy(),
        "est_yaw_rad": yaw_from_quaternions(est[:, 2:6]),
        "module_angles_rad": mod[:, 0:3].copy(),
        "module_target_angles_rad": mod[:, 3:6].copy(),
        "wheel_speeds_mps": wheels[:, 0:6].copy(),
        "body_vx_mps": wheels[:, 6].copy(),
        "body_vy_mps": wheels[:, 7].copy(),
        "body_w_radps": wheels[:, 8].copy(),
        "slip_mps": wheels[:, 9].copy(),
        "driver_temps_c": drivers[:, 0:6].copy(),
        "derate_factor": drivers[:, 6].copy(),
        "speed_scale_k": drivers[:, 7].copy(),
        "route_index": route,
        "mode": mode,
    }
