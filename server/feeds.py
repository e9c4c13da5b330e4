"""Live fan-out of a running trial's steps to its WebSocket subscribers.

The control loop runs in its rig's process; the server's link thread for that process
encodes each step once (``trial_sink``) and hands the text to ``Feeds.publish``, which
hops onto the server's event loop. Every subscriber has its own
queue, so a slow client never slows the loop or the others; a client that falls more than
``MAX_BACKLOG`` messages behind is dropped (its socket is closed with a reason) rather than
silently missing steps.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, field

MAX_BACKLOG = 20000


@dataclass(eq=False)
class Subscription:
    queue: asyncio.Queue[tuple[int, str] | None] = field(default_factory=asyncio.Queue)
    dropped: bool = False
    start_seq: int = -1
    """Steps up to this ``seq`` were published before subscribing (replay them from the log)."""


@dataclass(eq=False)
class TrialFeed:
    trial_id: int
    last_seq: int = -1
    ended: bool = False
    subscribers: set[Subscription] = field(default_factory=set)

    def subscribe(self) -> Subscription:
        sub = Subscription(start_seq=self.last_seq)
        if self.ended:
            sub.queue.put_nowait(None)
        else:
            self.subscribers.add(sub)
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        self.subscribers.discard(sub)

    def publish(self, seq: int, text: str) -> None:
        self.last_seq = seq
        for sub in list(self.subscribers):
            if sub.queue.qsize() >= MAX_BACKLOG:
                sub.dropped = True
                self.subscribers.discard(sub)
                sub.queue.put_nowait(None)
            else:
                sub.queue.put_nowait((seq, text))

    def end(self) -> None:
        self.ended = True
        for sub in self.subscribers:
            sub.queue.put_nowait(None)
        self.subscribers.clear()


class Feeds:
    """Feeds of the trials running now, owned by the server's event loop."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop = loop
        self._feeds: dict[int, TrialFeed] = {}

    def open(self, trial_id: int) -> None:
        """Called from any thread before the trial's first step."""
        self._loop.call_soon_threadsafe(self._open, trial_id)

    def _open(self, trial_id: int) -> None:
        self._feeds.setdefault(trial_id, TrialFeed(trial_id))

    def publish(self, trial_id: int, seq: int, text: str) -> None:
        """Called from a rig link's thread; never blocks."""
        self._loop.call_soon_threadsafe(self._publish, trial_id, seq, text)

    def _publish(self, trial_id: int, seq: int, text: str) -> None:
        feed = self._feeds.get(trial_id)
        if feed is not None:
            feed.publish(seq, text)

    def close(self, trial_id: int) -> None:
        """Called from any thread after the trial's final status is stored."""
        self._loop.call_soon_threadsafe(self._close, trial_id)

    def _close(self, trial_id: int) -> None:
        feed = self._feeds.pop(trial_id, None)
        if feed is not None:
            feed.end()

    def get(self, trial_id: int) -> TrialFeed | None:
        """The live feed of a running trial (on the server loop), or None."""
        return self._feeds.get(trial_id)
