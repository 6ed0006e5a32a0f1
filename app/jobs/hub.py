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
    the job's end after ``sequence`` records (``data``: the end event's JSON)."""

    sequence: int
    data: str = ""
    end: bool = False


# What a slow listener may have waiting (some 3 kB a sweep record); beyond it, its queue is
# replaced by OVERFLOW and it catches up from the store.
INBOX_SIZE = 2_000
OVERFLOW = Published(-1)


class EventHub:
    """Listeners by job id; ``publish`` may be called from any thread."""

    def __init__(self) -> None:
        self._listeners: dict[str, set[tuple[asyncio.AbstractEventLoop, asyncio.Queue[Published]]]]
        self._listeners = {}
        self._lock = threading.Lock()

    @contextmanager
    def subscribe(self, job_id: str) -> Iterator[asyncio.Queue[Published]]:
        """A queue receiving what is published for ``job_id`` while the block runs (call from
        the event loop that reads the queue); :data:`OVERFLOW` in it means events were
        dropped."""
        entry = (asyncio.get_running_loop(), asyncio.Queue[Published](maxsize=INBOX_SIZE))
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
        by_loop: dict[asyncio.AbstractEventLoop, list[asyncio.Queue[Published]]] = {}
        with self._lock:
            for loop, events in self._listeners.get(job_id, ()):
                by_loop.setdefault(loop, []).append(events)
        # One wake-up of each event loop, not one per listener (50 listeners of a sweep that
        # releases hundreds of records at once would otherwise flood the loop).
        for loop, queues in by_loop.items():
            try:
                loop.call_soon_threadsafe(_deliver, queues, event)
            except RuntimeError:
                pass  # that loop is closed: its listeners are gone


def _deliver(queues: list[asyncio.Queue[Published]], event: Published) -> None:
    for events in queues:
        try:
            events.put_nowait(event)
        except asyncio.QueueFull:  # a listener that does not keep up: it reads the store
            while not events.empty():
                events.get_nowait()
            events.put_nowait(OVERFLOW)
