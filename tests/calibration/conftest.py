"""Fixtures of the calibration tests: a headless Chromium page of the browser fixture."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from tests.frontend.conftest import browser  # noqa: F401  (a fixture, used by name)


@pytest.fixture
def page(browser: Any) -> Iterator[Any]:  # noqa: F811  (the fixture above, by name)
    page = browser.new_page(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    yield page
    page.close()
