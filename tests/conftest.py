"""Fixtures shared by every test folder."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def playwright_driver() -> Iterator[Any]:
    """One Playwright (sync API) for the whole session.

    Playwright's sync API cannot run two instances in one thread, so the UI tests and the
    replay tests launch their browsers from this one.
    """
    subprocess.run(["bash", str(REPO / "scripts" / "ensure-chromium.sh")], check=True)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        yield pw
