"""Two device calls at once, within one deadline: how the rig keeps a control step bounded.

A dead device must not hold a control step: whichever call has not finished when the
deadline passes is cancelled and the step fails with ``DeviceTimeout`` naming that device.
A call that fails first cancels the other and its error is raised (the first fault is the
one reported).
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Iterable
from typing import Any

from devices.errors import DeviceTimeout


async def both_within(
    calls: tuple[tuple[str, Awaitable[Any]], tuple[str, Awaitable[Any]]],
    timeout_s: float,
    what: str,
) -> tuple[Any, Any]:
    """Run two named calls concurrently; return both results or raise the first failure."""
    named = {asyncio.ensure_future(call): name for name, call in calls}
    tasks = list(named)
    try:
        done, pending = await asyncio.wait(
            tasks, timeout=timeout_s, return_when=asyncio.FIRST_EXCEPTION
        )
    except BaseException:
        await _cancel(tasks)
        raise
    await _cancel(pending)
    failed = [t for t in tasks if t in done and t.exception() is not None]
    for task in tasks:  # retrieve every exception so none is reported as never retrieved
        if not task.cancelled():
            task.exception()
    if failed:
        error = failed[0].exception()
        assert error is not None
        raise error
    if pending:
        late = " and ".join(named[t] for t in tasks if t in pending)
        raise DeviceTimeout(
            f"{late} did not answer within {timeout_s:.2f} s ({what}: the control period"
            " plus the step margin)"
        )
    return tasks[0].result(), tasks[1].result()


async def _cancel(tasks: Iterable[asyncio.Future[Any]]) -> None:
    tasks = list(tasks)
    for task in tasks:
        task.cancel()
    await asyncio.gather(*tasks, return_exceptions=True)
