"""Shared fixtures of the simulation tests: the shipped controller, loaded once."""

from __future__ import annotations

import pytest

from controllers import GrasperController


@pytest.fixture(scope="session")
def controller() -> GrasperController:
    return GrasperController.load()
