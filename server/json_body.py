"""Well-formedness of a JSON request body, checked before FastAPI parses it.

FastAPI answers some malformed bodies with ``400`` and a character offset for a field;
this check gives every such body one answer (422, ``field: "body"``) with a reason a
person can act on, and bounds what handling may cost: nesting depth, number length and
the count of values (validating thousands of unknown keys costs ~15 ms of CPU held under
the GIL, beside the control loops; a trial request has fewer than 40 values).
"""

from __future__ import annotations

import json
from typing import Any

MAX_DEPTH = 32
MAX_NUMBER_CHARS = 40
MAX_VALUES = 500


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


def _check_shape(value: Any) -> None:
    """Bound the nesting depth and the count of values, without recursion."""
    pending, count = [(value, 1)], 0
    while pending:
        item, depth = pending.pop()
        count += 1
        if count > MAX_VALUES:
            raise MalformedBody(f"more than {MAX_VALUES} values (a trial request has < 40)")
        if isinstance(item, dict | list):
            if depth > MAX_DEPTH:
                raise MalformedBody(f"nested deeper than {MAX_DEPTH} levels")
            children = item.values() if isinstance(item, dict) else item
            pending.extend((child, depth + 1) for child in children)


def check_json(body: bytes) -> None:
    """Raise ``MalformedBody`` unless ``body`` is UTF-8 JSON of bounded depth, size, numbers."""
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
    _check_shape(value)
