"""A real simulator run, logged: the documented per-topic rates, and it reads back as it ran."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from runlog_util import SLOW_FIELDS, as_logged, assert_same_run, slow_states
from simkit import mission, route

from weed_core.runlog import McapRecorder, from_memory, read_run
from weed_core.runlog import topics as tp
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder


def _both(keep: Callable[[Any], None], write: Callable[[Any], None]) -> Callable[[Any], None]:
    """One recorder method calling both recorders; returns None as the compiled loop checks."""

    def call(x: Any) -> None:
        keep(x)
        write(x)

    return call


class Both(McapRecorder):
    """An McapRecorder that also keeps every sample in memory (the same run, both ways)."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self.mem = MemoryRecorder()
        for name in ("state", "gps", "compass", "sonar", "camera", "event"):
            setattr(self, name, _both(getattr(self.mem, name), getattr(self, name)))

    def begin(self, header):  # type: ignore[no-untyped-def]
        self.mem.begin(header)
        super().begin(header)

    def end(self, summary):  # type: ignore[no-untyped-def]
        self.mem.end(summary)
        super().end(summary)


def _logged_run(path: Path) -> MemoryRecorder:
    rec = Both(path)
    m = mission([route("p", [(0, 0), (25, 0), (25, 12)])])
    assert run(m, seed=3, recorder=rec).summary["status"] == "completed"
    return rec.mem


def test_topics_are_written_at_their_documented_rates(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    mem = _logged_run(path)
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    counts = {
        summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()
    }
    states = len(mem.states)
    assert states > 200 and counts[tp.POSE] == counts[tp.MODULES] == states  # 10 Hz
    slow = len(set(slow_states(np.array([s.t_s for s in mem.states])).tolist()))
    assert abs(slow - states / 2) <= 1  # every other state: 5 Hz
    for topic in (tp.POSE_ESTIMATE, tp.WHEELS, tp.DRIVERS):
        assert counts[topic] == slow, topic
    assert counts[tp.TF] == (slow + 1) // 2  # every other slow state, from the first: 2.5 Hz
    assert counts[tp.GPS] == len(mem.fixes) and counts[tp.SONAR] == len(mem.sonars)
    assert counts[tp.COMPASS] == len(mem.compasses) and counts[tp.EVENTS] == len(mem.events)


def test_a_logged_run_reads_back_as_it_ran_with_the_slow_topics_held(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    mem = _logged_run(path)
    want = as_logged(from_memory(mem))
    got = read_run(path)
    assert_same_run(got, want)
    # held, not invented: a held state repeats the last slow one, and the truth moved meanwhile
    full = from_memory(mem)
    odd = np.arange(1, len(full.t_s), 2)
    assert np.array_equal(got.driver_temps_c[odd], got.driver_temps_c[odd - 1])
    assert not np.allclose(full.est_x_m[odd], got.est_x_m[odd], atol=1e-6)
    # a window starting on a held state knows its value from the slow state before it
    t = float(full.t_s[odd[40]])
    part = read_run(path, t, t + 1.0)
    assert part.t_s[0] == t and np.isfinite(part.derate_factor).all()
    for name in SLOW_FIELDS:
        assert np.allclose(getattr(part, name)[0], getattr(want, name)[odd[40]], atol=1e-3)
