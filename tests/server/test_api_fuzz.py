"""Schema-driven fuzz of the running API (schemathesis on its own OpenAPI): never a 500."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis.checks import not_a_server_error

from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
EXAMPLES_PER_OPERATION = 40


def test_no_operation_answers_with_a_server_error(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json")
        operations = [result.ok() for result in schema.get_all_operations()]
        assert {op.path for op in operations} >= {
            "/trials",
            "/trials/{trial_id}",
            "/trials/{trial_id}/abort",
            "/trials/{trial_id}/steps",
            "/trials/{trial_id}/steps.csv",
            "/rig",
            "/rig/estop",
            "/health",
        }
        for operation, mode in itertools.product(operations, list(schemathesis.GenerationMode)):

            @given(case=operation.as_strategy(mode))
            @settings(
                max_examples=EXAMPLES_PER_OPERATION,
                deadline=None,
                suppress_health_check=list(HealthCheck),
                database=None,
            )
            def fuzz(case: schemathesis.Case) -> None:
                case.call_and_validate(base_url=server.url, checks=[not_a_server_error])

            try:
                fuzz()
            except Unsatisfiable:
                # negative data for an operation without any input (GET /health, /rig, ...)
                assert mode is schemathesis.GenerationMode.NEGATIVE
                assert operation.path in (
                    "/health",
                    "/rig",
                    "/notes",
                    "/controller/network",
                    "/controller/versions",
                    "/viewer",
                    "/calibrations/active",
                    "/experiments/options",
                )
    finally:
        server.stop()
    log = server.log.read_text()
    assert "Traceback" not in log, log[-3000:]
