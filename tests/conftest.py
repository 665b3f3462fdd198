"""Fixtures shared by every test folder."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.browser_flags import CHROMIUM


@pytest.fixture(scope="session")
def playwright_driver() -> Iterator[Any]:
    """One Playwright (sync API) for the whole session.

    Playwright's sync API cannot run two instances in one thread, so the UI tests and the
    replay tests launch their browsers from this one.
    """
    if not Path(CHROMIUM).exists():
        # The install belongs to `make install-test` (scripts/ensure-chromium.sh), not to a test.
        pytest.fail(f"{CHROMIUM} is missing: `make install-test` installs Debian's chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        yield pw
