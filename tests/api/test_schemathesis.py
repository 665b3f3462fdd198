"""Issue 12 case 8: schemathesis, every check, against a real server, a few cases an operation.

The server's OpenAPI document must describe what it does: every status it answers is
declared with the one error shape, required headers are required, wrong methods get 405
with ``Allow``. ``bench/bench_schemathesis.py`` runs the same with many more examples.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from api_server import Server, serving
from schema_fuzz import FUZZ_ENV, run_schemathesis, still_up


@pytest.fixture(scope="module")
def fuzz_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """A server of its own: the fuzzer deletes and overwrites what it finds."""
    yield from serving(tmp_path_factory.mktemp("fuzz") / "data", FUZZ_ENV)


def test_api_answers_as_its_schema_says(fuzz_server: Server, tmp_path: Path) -> None:
    result = run_schemathesis(fuzz_server, tmp_path, examples=2)
    assert result.scenarios >= 25  # every operation but the event stream, in each phase
    assert not result.errors, "\n".join(result.errors)
    assert not result.failures, "\n\n".join(result.failures)
    assert still_up(fuzz_server)
