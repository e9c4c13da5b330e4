"""Well-formedness of a JSON request body, checked before FastAPI parses it.

FastAPI answers some malformed bodies with ``400`` and a character offset for a field;
this check gives every such body one answer (422, ``field: "body"``) with a reason a
person can act on, and bounds what parsing may cost: nesting depth and number length.
"""

from __future__ import annotations

import json
from typing import Any

MAX_DEPTH = 32
MAX_NUMBER_CHARS = 40


class MalformedBody(ValueError):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _bounded(parse: type[int] | type[float]) -> Any:
    def parse_number(text: str) -> int | float:
        if len(text) > MAX_NUMBER_CHARS:
            raise MalformedBody(
                f"a number of {len(text)} characters (at most {MAX_NUMBER_CHARS} are accepted)"
            )
        return parse(text)

    return parse_number


def _depth(value: Any) -> int:
    """Nesting depth of a parsed document, without recursion."""
    deepest, pending = 0, [(value, 1)]
    while pending:
        item, depth = pending.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, depth)
            children = item.values() if isinstance(item, dict) else item
            pending.extend((child, depth + 1) for child in children)
    return deepest


def check_json(body: bytes) -> None:
    """Raise ``MalformedBody`` unless ``body`` is UTF-8 JSON of bounded depth and numbers."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MalformedBody(f"not valid UTF-8 (byte {exc.start})") from None
    try:
        value = json.loads(text, parse_int=_bounded(int), parse_float=_bounded(float))
    except json.JSONDecodeError as exc:
        raise MalformedBody(
            f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise MalformedBody(f"nested deeper than {MAX_DEPTH} levels") from None
    if _depth(value) > MAX_DEPTH:
        raise MalformedBody(f"nested deeper than {MAX_DEPTH} levels")
