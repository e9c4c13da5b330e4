"""Fixtures of the calibration tests: the dashboard tests' headless Chromium page."""

from tests.frontend.test_dashboard import page  # noqa: F401  (a fixture, used by name)
