"""Fixtures of the calibration tests: the browser tests' headless Chromium page."""

from tests.frontend.conftest import browser, page  # noqa: F401  (fixtures, used by name)
