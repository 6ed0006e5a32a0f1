"""The job lifecycle as a small state machine with no I/O: given a status and an event it
returns the new status and what the caller must do (the shape of dask/distributed's
``WorkerState``: decisions here, effects in the service).

    queued --start--> running --finish--> succeeded
       |                 |------fail----> failed
       |                 |------cancel--> cancelled
       |                 '----interrupt-> interrupted --resume--> queued
       '------cancel----------------------> cancelled
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class JobStatus(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"
    INTERRUPTED = "interrupted"  # the server stopped while it ran; its records are kept

    @property
    def finished(self) -> bool:
        return self in (JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.CANCELLED)


class Event(StrEnum):
    START = "start"
    FINISH = "finish"
    FAIL = "fail"
    CANCEL = "cancel"
    INTERRUPT = "interrupt"
    RESUME = "resume"


class Action(StrEnum):
    RUN = "run"  # hand the job to a worker
    STOP_WORKER = "stop_worker"  # stop the worker running it
    CLOSE_STREAMS = "close_streams"  # send the final event to the job's listeners
    ENQUEUE = "enqueue"  # put it back in the queue


@dataclass(frozen=True)
class Transition:
    status: JobStatus
    actions: tuple[Action, ...]


class InvalidTransition(ValueError):
    """The event is not allowed in the job's status."""


_TABLE: dict[tuple[JobStatus, Event], Transition] = {
    (JobStatus.QUEUED, Event.START): Transition(JobStatus.RUNNING, (Action.RUN,)),
    (JobStatus.QUEUED, Event.CANCEL): Transition(JobStatus.CANCELLED, (Action.CLOSE_STREAMS,)),
    (JobStatus.RUNNING, Event.FINISH): Transition(JobStatus.SUCCEEDED, (Action.CLOSE_STREAMS,)),
    (JobStatus.RUNNING, Event.FAIL): Transition(JobStatus.FAILED, (Action.CLOSE_STREAMS,)),
    (JobStatus.RUNNING, Event.CANCEL): Transition(
        JobStatus.CANCELLED, (Action.STOP_WORKER, Action.CLOSE_STREAMS)
    ),
    (JobStatus.RUNNING, Event.INTERRUPT): Transition(JobStatus.INTERRUPTED, ()),
    (JobStatus.QUEUED, Event.INTERRUPT): Transition(JobStatus.QUEUED, ()),
    (JobStatus.INTERRUPTED, Event.RESUME): Transition(JobStatus.QUEUED, (Action.ENQUEUE,)),
    (JobStatus.INTERRUPTED, Event.CANCEL): Transition(JobStatus.CANCELLED, (Action.CLOSE_STREAMS,)),
}


def transition(status: JobStatus, event: Event) -> Transition:
    """The status after ``event`` and the actions it asks for; raises InvalidTransition."""
    try:
        return _TABLE[(status, event)]
    except KeyError:
        raise InvalidTransition(f"a {status.value} job cannot {event.value}") from None
