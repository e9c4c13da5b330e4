"""Every error the API returns is JSON: ``{"error": code, "message": text, "detail": ...}``.

Validation errors (malformed JSON, a field out of range, an unknown preset) are 422 with
``detail`` a list of ``{"field": "object_position.2", "reason": "..."}``, at most
``MAX_ERRORS`` long (the message says how many more there were). A trial log that cannot
be read or written answers 503 ``log_unavailable``, never 500.
"""

from __future__ import annotations

import logging
import sqlite3
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from server.errors import InvalidTrial, ServerError
from server.models import UNION_TAGS

log = logging.getLogger(__name__)
MAX_ERRORS = 20


def error_response(
    status: int, code: str, message: str, detail: Any = None, headers: dict[str, str] | None = None
) -> JSONResponse:
    return JSONResponse(
        {"error": code, "message": message, "detail": detail}, status_code=status, headers=headers
    )


def _field(loc: tuple[Any, ...] | list[Any], kind: str = "") -> str:
    if kind == "json_invalid":
        return "body"  # its location is a character offset, not a field
    parts = [str(p) for p in loc if p not in UNION_TAGS]
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:]
    return ".".join(parts) or "body"


def _validation(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = exc.errors()
    fields = [
        {
            "field": _field(e.get("loc", ()), e.get("type", "")),
            "reason": str(e.get("msg", "invalid")),
        }
        for e in errors[:MAX_ERRORS]
    ]
    message = "; ".join(f"{f['field']}: {f['reason']}" for f in fields) or "invalid request"
    if len(errors) > MAX_ERRORS:
        message += f"; and {len(errors) - MAX_ERRORS} more errors"
    return error_response(422, "validation_error", message, fields)


def _server_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ServerError)
    if isinstance(exc, InvalidTrial):
        detail: Any = [{"field": exc.field, "reason": exc.reason}]
        return error_response(exc.status_code, "validation_error", exc.message, detail)
    return error_response(exc.status_code, exc.code, exc.message, exc.detail or None)


def _http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    return error_response(
        exc.status_code, "http_error", str(exc.detail), headers=getattr(exc, "headers", None)
    )


def _log_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, sqlite3.Error)
    log.error("trial log error on %s %s: %s", request.method, request.url.path, exc)
    return error_response(
        503, "log_unavailable", f"the trial log cannot be used: {exc}; try again later"
    )


def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    log.exception("unhandled error on %s %s", request.method, request.url.path)
    return error_response(500, "internal_error", f"internal error: {type(exc).__name__}")


def install(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _validation)
    app.add_exception_handler(ServerError, _server_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    app.add_exception_handler(sqlite3.Error, _log_error)
    app.add_exception_handler(Exception, _unexpected)
