"""Requests the server must refuse before any handler runs: foreign Host names (DNS
rebinding), oversized or stalled bodies, malformed JSON; and strict request parsing."""

from __future__ import annotations

import json
import re
import socket
import time

import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from harness.server_process import ServerProcess


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> ServerProcess:
    server = ServerProcess(
        tmp_path_factory.mktemp("guard") / "log.sqlite",
        "--allowed-host",
        "lab.example",
        env={"GRASPER_BODY_TIMEOUT_S": "1"},
    ).start()
    yield server
    server.stop()


def test_foreign_host_names_are_refused_with_421_for_http_and_websocket(
    guarded: ServerProcess,
) -> None:
    port = guarded.port
    rebinding = {"Host": f"evil.example:{port}", "Origin": f"http://evil.example:{port}"}
    with guarded.client() as c:
        for method, path in (("GET", "/health"), ("POST", "/trials"), ("POST", "/rig/estop")):
            answer = c.request(method, path, headers=rebinding)
            assert answer.status_code == 421, (method, path)
            assert answer.json()["error"] == "misdirected_request"
        assert c.get("/trials").json()["total"] == 0
        for host in (f"localhost:{port}", f"127.0.0.1:{port}", f"LAB.example:{port}"):
            assert c.get("/health", headers={"Host": host}).status_code == 200, host
    loopback = socket.create_connection(("127.0.0.1", port), timeout=5)
    with pytest.raises(InvalidStatus) as refused:  # ws://evil.example:PORT, resolved to us
        connect(f"ws://evil.example:{port}/trials/1/stream", sock=loopback, open_timeout=5)
    assert refused.value.response.status_code == 421
    assert b"misdirected_request" in refused.value.response.body


def test_oversized_and_stalled_bodies_are_refused_quickly(guarded: ServerProcess) -> None:
    huge = json.dumps({f"k{i}": i for i in range(714_285)}).encode()
    with guarded.client() as c:
        t0 = time.monotonic()
        answer = c.post("/trials", content=huge, headers={"Content-Type": "application/json"})
        assert answer.status_code == 413 and answer.json()["error"] == "body_too_large"
        assert time.monotonic() - t0 < 2.0

        def chunked() -> object:
            for _ in range(20):
                yield b" " * 8192

        answer = c.post("/trials", content=chunked())  # no Content-Length: counted as read
        assert answer.status_code == 413
        many = json.dumps({f"k{i}": 0 for i in range(300)})
        answer = c.post("/trials", content=many, headers={"Content-Type": "application/json"})
        assert answer.status_code == 422
        assert len(answer.json()["detail"]) == 20
        assert answer.json()["message"].endswith("and 280 more errors")

    with socket.create_connection(("127.0.0.1", guarded.port), timeout=10) as sock:
        sock.sendall(
            b"POST /trials HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            b'Content-Length: 100\r\n\r\n{"seed":'
        )
        t0 = time.monotonic()
        reply = b""
        while chunk := sock.recv(4096):  # the server closes the connection after answering
            reply += chunk
        assert reply.startswith(b"HTTP/1.1 408"), reply
        assert 0.8 < time.monotonic() - t0 < 5.0
        assert b"body_timeout" in reply


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        (b'{"seed": 1, "realtime": tr', "invalid JSON"),
        (b'{"object": "\xff\xfe"}', "not valid UTF-8"),
        (b"[" * 1000 + b"]" * 1000, "nested deeper"),
        (b'{"seed": ' + b"9" * 5000 + b"}", "a number of 5000 characters"),
        (json.dumps({f"k{i}": 0 for i in range(3000)}).encode(), "more than 500 values"),
    ],
)
def test_malformed_bodies_are_422_on_the_body_field(
    guarded: ServerProcess, body: bytes, reason: str
) -> None:
    with guarded.client() as c:
        answer = c.post("/trials", content=body, headers={"Content-Type": "application/json"})
    assert answer.status_code == 422, answer.text
    payload = answer.json()
    assert payload["error"] == "validation_error"
    assert payload["detail"][0]["field"] == "body"
    assert reason in payload["detail"][0]["reason"]


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"seed": True}, "seed"),
        ({"realtime": "no"}, "realtime"),
        ({"seed": "3"}, "seed"),
        ({"options": {"pneumatics": 1}}, "options.pneumatics"),
    ],
)
def test_requests_are_parsed_strictly(guarded: ServerProcess, body: object, field: str) -> None:
    with guarded.client() as c:
        answer = c.post("/trials", json=body)
    assert answer.status_code == 422
    assert [d["field"] for d in answer.json()["detail"]] == [field]


def test_no_body_is_the_same_as_an_empty_object(guarded: ServerProcess) -> None:
    with guarded.client() as c:
        created = c.post("/trials")
        assert created.status_code == 201, created.text
        config = created.json()["config"]["request"]
        assert config["object"] == "cube" and config["seed"] == 0
        c.post("/rig/estop")


def test_docs_work_offline(guarded: ServerProcess) -> None:
    with guarded.client() as c:
        for page in ("/docs", "/redoc"):
            html = c.get(page).text
            assert "://" not in html, page
            assets = re.findall(r"""(?:src|href|url)\s*[=:]\s*["']([^"']+)""", html)
            assert any(a.endswith(".js") for a in assets), page
            for asset in assets:
                assert asset.startswith(("/docs-assets/", "/openapi.json")), asset
                assert c.get(asset).status_code == 200, asset
        assert c.get("/openapi.json").status_code == 200


def test_stream_refusals_carry_json_bodies(guarded: ServerProcess) -> None:
    for path, headers, status in (
        ("/trials/abc/stream", {}, 404),
        ("/trials/1/stream", {"Origin": "http://evil.example"}, 403),
    ):
        with pytest.raises(InvalidStatus) as refused:
            connect(f"{guarded.ws_url}{path}", additional_headers=headers, open_timeout=5)
        response = refused.value.response
        assert response.status_code == status, path
        assert json.loads(response.body)["error"] == "stream_refused"


@pytest.mark.slow
def test_oversized_bodies_beside_a_paced_trial_do_not_stall_its_loop(
    guarded: ServerProcess,
) -> None:
    huge = json.dumps({f"k{i}": i for i in range(714_285)}).encode()
    with guarded.client() as c:
        trial_id = c.post("/trials", json={"realtime": True}).json()["id"]
        statuses = [
            c.post(
                "/trials", content=huge, headers={"Content-Type": "application/json"}
            ).status_code
            for _ in range(20)
        ]
        time.sleep(1.0)
        trial = c.post(f"/trials/{trial_id}/abort").json()
    assert statuses == [413] * 20
    # Unlimited, one such body took 6-7 s of the server's CPU and stalled a step by 2.3 s.
    assert trial["summary"]["max_period_error_ms"] < 1000, trial["summary"]
