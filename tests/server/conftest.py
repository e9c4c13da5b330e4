"""Fixtures of the server tests: one shared sim-rig supervisor process per module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from harness.server_process import ServerProcess


@pytest.fixture(scope="module")
def sim_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    server = ServerProcess(tmp_path_factory.mktemp("sim") / "log.sqlite").start()
    yield server
    server.stop()
