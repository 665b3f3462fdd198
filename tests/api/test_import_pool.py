"""The import workers' caps (app.importpool): CPU seconds and memory end an import cleanly."""

from __future__ import annotations

import multiprocessing as mp
from typing import Any

MiB = 1024**2


def _burn(q: Any) -> None:
    from app.importpool import ImportCpuLimitError, limit_worker
    from app.orphans import server_identity

    limit_worker(1, 512 * MiB, server_identity())
    try:
        n = 0
        while True:
            n += 1
    except ImportCpuLimitError as exc:
        q.put(str(exc))


def _grab(q: Any) -> None:
    from app.importpool import limit_worker
    from app.orphans import server_identity

    limit_worker(60, 256 * MiB, server_identity())
    try:
        block = bytearray(1024 * MiB)
        q.put(f"allocated {len(block)}")
    except MemoryError:
        q.put("MemoryError")
    small = bytearray(16 * MiB)  # under the cap, the worker goes on
    q.put(f"then {len(small)}")


def _run(target: Any) -> list[str]:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=target, args=(q,))
    p.start()
    out = [q.get(timeout=60)]
    if target is _grab:
        out.append(q.get(timeout=60))
    p.join(timeout=30)
    return out


def test_an_import_past_its_cpu_seconds_raises_a_message_naming_the_limit() -> None:
    (message,) = _run(_burn)
    assert "more than 1 CPU seconds, the limit of an import" in message
    assert "WEED_IMPORT_CPU_S" in message


def test_an_import_past_its_memory_gets_memory_error_and_can_go_on() -> None:
    assert _run(_grab) == ["MemoryError", f"then {16 * MiB}"]


def _niceness(q: Any) -> None:
    import os

    from app.importpool import limit_worker
    from app.orphans import server_identity

    base = os.nice(0)
    limit_worker(60, 512 * MiB, server_identity())
    q.put(str(os.nice(0) - base))


def test_an_import_worker_runs_below_the_server() -> None:
    assert _run(_niceness) == ["10"]
