"""Fixtures of the calibration tests: the dashboard tests' headless Chromium page."""
