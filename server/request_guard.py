"""ASGI middleware in front of every route: the Host allow-list and the request-body limits.

- **Host** (DNS rebinding): a request or WebSocket whose ``Host`` header is not a name of
  this server is answered 421 before any handler runs. A page on a rebinding domain
  reaches the loopback port with its own name in ``Host`` and is refused here. A server
  bound to all interfaces also accepts any IP address as ``Host``: a browser sends an
  address only for a page loaded from that address, which rebinding cannot fake.
- **Body size and time**: bodies above ``max_body_bytes`` answer 413 (at once when
  ``Content-Length`` says so), and a body that has not fully arrived ``body_timeout_s``
  after the request began answers 408, so a stalled upload holds no handler.
- **Well-formed JSON** (``json_body``): a JSON body that is not UTF-8, not JSON, nested
  too deep or holding absurd numbers answers 422 ``validation_error`` on ``field: "body"``.
"""

from __future__ import annotations

import asyncio
import ipaddress
import time
from collections.abc import Iterable

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.http_errors import error_response
from server.json_body import MalformedBody, check_json

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


def host_name(header: str) -> str:
    """The name part of a ``Host`` header: no port, no IPv6 brackets, lower case."""
    value = header.strip().lower()
    if value.startswith("["):
        return value[1 : value.find("]")] if "]" in value else value
    return value.rsplit(":", 1)[0].rstrip(".") if value.count(":") <= 1 else value


def allowed_host_names(bound: str, extra: Iterable[str], machine: Iterable[str]) -> frozenset[str]:
    """Loopback names, the bound host (or the machine's names when bound to all), ``extra``."""
    names = set(LOOPBACK_NAMES) | {host_name(h) for h in extra}
    names |= {host_name(h) for h in machine} if bound in WILDCARD_HOSTS else {host_name(bound)}
    return frozenset(names)


def is_address(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def _json_type(scope: Scope) -> bool:
    for key, value in scope.get("headers", ()):
        if key == b"content-type":
            media = value.decode("latin-1").split(";")[0].strip().lower()
            return media == "application/json" or media.endswith("+json")
    return True  # FastAPI parses a body without a content type as JSON


class RequestGuard:
    def __init__(
        self,
        app: ASGIApp,
        *,
        hosts: frozenset[str],
        any_address: bool,
        max_body: int,
        body_timeout_s: float,
    ) -> None:
        self.app = app
        self.hosts = hosts
        self.any_address = any_address
        self.max_body = max_body
        self.body_timeout_s = body_timeout_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers", ()))
        host = headers.get(b"host", b"").decode("latin-1")
        name = host_name(host)
        if name not in self.hosts and not (self.any_address and is_address(name)):
            await self._refuse_host(scope, receive, send, host)
            return
        if scope["type"] == "websocket":
            await self.app(scope, receive, send)
            return
        declared = headers.get(b"content-length", b"0")
        if declared.isdigit() and int(declared) > self.max_body:
            await self._answer(scope, send, 413, "body_too_large", self._too_large())
            return
        body = await self._read_body(scope, receive, send)
        if body is None:
            return
        if body and _json_type(scope):
            try:
                check_json(body)
            except MalformedBody as exc:
                detail = [{"field": "body", "reason": exc.reason}]
                response = error_response(422, "validation_error", f"body: {exc.reason}", detail)
                await response(scope, receive, send)
                return
        await self.app(scope, _replay(body, receive), send)

    def _too_large(self) -> str:
        return f"request body larger than {self.max_body} bytes (max_body_bytes)"

    async def _read_body(self, scope: Scope, receive: Receive, send: Send) -> bytes | None:
        """The whole body within the limits, or None once a refusal has been sent."""
        chunks: list[bytes] = []
        size = 0
        deadline = time.monotonic() + self.body_timeout_s
        while True:
            try:
                message = await asyncio.wait_for(receive(), deadline - time.monotonic())
            except TimeoutError:
                text = f"the request body did not arrive within {self.body_timeout_s:g} s"
                await self._answer(scope, send, 408, "body_timeout", text)
                return None
            if message["type"] == "http.disconnect":
                return None
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body:
                await self._answer(scope, send, 413, "body_too_large", self._too_large())
                return None
            chunks.append(chunk)
            if not message.get("more_body", False):
                return b"".join(chunks)

    async def _answer(self, scope: Scope, send: Send, status: int, code: str, text: str) -> None:
        response = error_response(status, code, text, headers={"Connection": "close"})
        await response(scope, _no_more, send)

    async def _refuse_host(self, scope: Scope, receive: Receive, send: Send, host: str) -> None:
        names = ", ".join(sorted(self.hosts))
        text = (
            f"Host {host!r} is not a name of this server (allowed: {names});"
            " add it with --allowed-host if clients really use it"
        )
        response = error_response(421, "misdirected_request", text)
        if scope["type"] == "http":
            await response(scope, receive, send)
            return
        if "websocket.http.response" not in scope.get("extensions", {}):
            await send({"type": "websocket.close", "code": 1008})
            return
        await send(
            {
                "type": "websocket.http.response.start",
                "status": response.status_code,
                "headers": response.raw_headers,
            }
        )
        await send({"type": "websocket.http.response.body", "body": response.body})


async def _no_more() -> Message:
    return {"type": "http.disconnect"}


def _replay(body: bytes, receive: Receive) -> Receive:
    """The body already read, then the real channel (disconnects of streaming responses)."""
    sent = False

    async def replayed() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replayed
