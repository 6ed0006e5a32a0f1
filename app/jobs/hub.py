"""Event fan-out: job threads publish each stored record once, every stream listening to that
job receives it (an asyncio queue per listener, fed thread-safely into its event loop).

The store stays the source of truth: a listener reads the records stored before it subscribed
from the store, then takes new ones from its queue, and reads the store again if it ever sees a
gap. The hub only saves the listeners from polling.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass(frozen=True)
class Published:
    """A record stored as event ``sequence`` (``data``: its JSON text), or, with ``end`` set,
    the job's end."""

    sequence: int
    data: str = ""
    end: bool = False


class EventHub:
    """Listeners by job id; ``publish`` may be called from any thread."""

    def __init__(self) -> None:
        self._listeners: dict[str, set[tuple[asyncio.AbstractEventLoop, asyncio.Queue[Published]]]]
        self._listeners = {}
        self._lock = threading.Lock()

    @contextmanager
    def subscribe(self, job_id: str) -> Iterator[asyncio.Queue[Published]]:
        """A queue receiving what is published for ``job_id`` while the block runs (call from
        the event loop that reads the queue)."""
        entry = (asyncio.get_running_loop(), asyncio.Queue[Published]())
        with self._lock:
            self._listeners.setdefault(job_id, set()).add(entry)
        try:
            yield entry[1]
        finally:
            with self._lock:
                listeners = self._listeners.get(job_id)
                if listeners is not None:
                    listeners.discard(entry)
                    if not listeners:
                        del self._listeners[job_id]

    def listeners(self, job_id: str) -> int:
        with self._lock:
            return len(self._listeners.get(job_id, ()))

    def publish(self, job_id: str, event: Published) -> None:
        with self._lock:
            listeners = list(self._listeners.get(job_id, ()))
        for loop, events in listeners:
            try:
                loop.call_soon_threadsafe(events.put_nowait, event)
            except RuntimeError:
                pass  # that loop is closed: its listener is gone
