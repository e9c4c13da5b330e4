"""Access control: a bearer token for mutations and streams, and a same-origin check.

Without a configured token (loopback only, enforced by the settings) nothing is required.
With one, every mutating endpoint and every WebSocket needs ``Authorization: Bearer <t>``.
Browsers cannot set headers on a WebSocket, so a stream also accepts the token as the
subprotocol pair ``["bearer", <token>]`` (the dashboard does this).

Independently of the token, a request whose ``Origin`` header names another site is
refused for mutations and WebSockets: no CORS is configured, and this stops a web page
elsewhere from driving the rig through the user's browser.
"""

from __future__ import annotations

import secrets
from urllib.parse import urlsplit

from fastapi import HTTPException, Request, WebSocket, status
from starlette.requests import HTTPConnection

BEARER_SUBPROTOCOL = "bearer"


def _expected_token(conn: HTTPConnection) -> str | None:
    token = conn.app.state.settings.token
    return None if token is None else str(token.get_secret_value())


def _same_origin(conn: HTTPConnection) -> bool:
    origin = conn.headers.get("origin")
    if origin is None or origin == "null":
        return origin is None
    host = conn.headers.get("host", "")
    return urlsplit(origin).netloc.lower() == host.lower()


def _bearer(conn: HTTPConnection) -> str | None:
    header = conn.headers.get("authorization", "")
    scheme, _, value = header.partition(" ")
    return value.strip() if scheme.lower() == "bearer" and value.strip() else None


def _matches(given: str | None, expected: str) -> bool:
    return given is not None and secrets.compare_digest(given.encode(), expected.encode())


def require_mutation_access(request: Request) -> None:
    """Dependency of every mutating endpoint."""
    if not _same_origin(request):
        raise HTTPException(status.HTTP_403_FORBIDDEN, "cross-origin request refused")
    expected = _expected_token(request)
    if expected is not None and not _matches(_bearer(request), expected):
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            "this server requires 'Authorization: Bearer <token>' for changes",
            headers={"WWW-Authenticate": "Bearer"},
        )


def websocket_access(websocket: WebSocket) -> tuple[tuple[int, str] | None, str | None]:
    """``(refusal as (status, message) or None, subprotocol to accept)`` for a handshake."""
    if not _same_origin(websocket):
        return (status.HTTP_403_FORBIDDEN, "cross-origin stream refused"), None
    expected = _expected_token(websocket)
    if expected is None:
        return None, None
    if _matches(_bearer(websocket), expected):
        return None, None
    protocols = websocket.scope.get("subprotocols", [])
    if (
        len(protocols) == 2
        and protocols[0] == BEARER_SUBPROTOCOL
        and _matches(protocols[1], expected)
    ):
        return None, BEARER_SUBPROTOCOL
    return (status.HTTP_401_UNAUTHORIZED, "this stream requires a bearer token"), None
