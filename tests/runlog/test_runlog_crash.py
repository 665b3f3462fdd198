"""A run whose process dies mid-way leaves a log the reader still reads."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from weed_core.runlog import McapRecorder, read_run, summarize_log
from weed_core.runlog.encode_json import BATCH_STATES
from weed_core.runlog.synthetic import synthetic_run

BATCH_S = BATCH_STATES / 10.0  # the synthetic run's states come at 10 Hz, as the simulator's
WRITER = f"""
import sys, time
from weed_core.runlog import McapRecorder
from weed_core.runlog.synthetic import synthetic_run

PAST_S = {3 * BATCH_S + 10.0}

class Slow(McapRecorder):
    # a simulator that keeps running: pace the states so the parent can kill us mid-run, once
    # three batches of states have been written (the encoder keeps one batch in memory)
    def state(self, s):
        super().state(s)
        if s.t_s > PAST_S:
            print("past", flush=True)
            time.sleep(0.001)

synthetic_run(Slow(sys.argv[1]), 3600.0)
print("finished", flush=True)
"""


def test_killed_writer_leaves_a_readable_log(tmp_path: Path) -> None:
    path = tmp_path / "crash.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if "past" in proc.stdout.readline():
            break
    time.sleep(0.5)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL

    run = read_run(path)
    # everything of the batches written (three, each written whole), no summary
    assert run.t_s[-1] > 2 * BATCH_S and run.t_s[-1] < 3600.0
    assert np.all(np.diff(run.t_s) > 0)
    assert run.info.summary is None
    assert run.info.mission is not None and run.info.seed == 0
    assert np.isfinite(run.x_m).all() and np.isfinite(run.est_x_m[:-1]).all()
    info = summarize_log(path)
    assert info["truncated"] and not info["indexed"] and info["has_mission"]

    # the mcap library's streaming reader reads the same poses up to the cut (then raises)
    poses, topics = 0, {}
    with path.open("rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    poses += topics[record.channel_id] == "/robot/pose"
        except (struct.error, EndOfFile):
            pass  # the library's error at the cut: what came before it is what we compare
    assert poses == len(run.t_s)


def test_exception_in_the_run_closes_the_log_through_the_context_manager(tmp_path: Path) -> None:
    path = tmp_path / "raised.mcap"
    try:
        with McapRecorder(path) as rec:
            synthetic_run(rec, 20.0, finish=False)
            raise RuntimeError("simulator bug")
    except RuntimeError:
        pass
    run = read_run(path)
    assert abs(run.t_s[-1] - 20.0) < 1e-9 and run.info.summary is None
    assert summarize_log(path)["indexed"]
