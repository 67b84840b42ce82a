"""Long operations by id: a `Job` wraps the client library's `ActionHandle` of a goal (move_to, plan,
execute, free_motion), keeps its latest feedback and its outcome, and tells `on_change` of every
change (the WebSocket stream). A watcher thread per running job waits for its end. No rclpy here."""

from __future__ import annotations

import collections
import logging
import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

from sarathi_core.client.types import Feedback
from sarathi_core.framework.errors import CancelledError, ErrorCode, SarathiError

logger = logging.getLogger(__name__)

RUNNING, SUCCEEDED, FAILED, CANCELLED = "running", "succeeded", "failed", "cancelled"


class Job:
    """One goal: `state` is running, succeeded, failed or cancelled; `value` its result (a client result
    dataclass) once succeeded, `error` its SarathiError once failed or cancelled."""

    def __init__(self, kind: str, on_change: Callable[[Job], None]) -> None:
        self.id = uuid.uuid4().hex[:12]
        self.kind = kind
        self.state = RUNNING
        self.created_s = time.time()
        self.ended_s: float | None = None
        self.feedback: Feedback | None = None
        self.value: Any = None
        self.error: SarathiError | None = None
        self._handle: Any = None
        self._on_change = on_change
        self._ended = threading.Event()

    def on_feedback(self, feedback: Feedback) -> None:
        """The client's feedback callback (runs in its executor thread)."""
        self.feedback = feedback
        self._on_change(self)

    def start(self, handle: Any) -> None:
        """Watch `handle` (an ActionHandle) until the goal ends."""
        self._handle = handle
        threading.Thread(target=self._watch, name=f"job-{self.id}", daemon=True).start()

    def _watch(self) -> None:
        try:
            self.value = self._handle.result()
            self.state = SUCCEEDED
        except CancelledError as exc:
            self.state, self.error = CANCELLED, exc
        except SarathiError as exc:
            self.state, self.error = FAILED, exc
        except Exception as exc:  # a bug must not lose the job
            logger.exception("job %s raised", self.id)
            self.state, self.error = (
                FAILED,
                SarathiError(
                    f"the job raised {type(exc).__name__}: {exc}",
                    hint="this is a bug; the gateway's log has the traceback",
                ),
            )
        self.ended_s = time.time()
        self._ended.set()
        self._on_change(self)

    def cancel(self, timeout_s: float) -> None:
        """Ask the goal to stop and wait (up to `timeout_s`) until it has ended."""
        if self._ended.is_set():
            return
        self._handle.cancel(timeout=timeout_s)
        self._ended.wait(timeout_s)

    def wait(self, timeout_s: float) -> bool:
        return self._ended.wait(timeout_s)

    @property
    def running(self) -> bool:
        return self.state == RUNNING


class JobRegistry:
    """The jobs by id: every running one, and the latest `keep` that ended."""

    def __init__(self, keep: int = 100, on_change: Callable[[Job], None] | None = None) -> None:
        self.keep = keep
        self._on_change = on_change or (lambda job: None)
        self._jobs: collections.OrderedDict[str, Job] = collections.OrderedDict()
        self._lock = threading.Lock()

    def new(self, kind: str) -> Job:
        job = Job(kind, self._on_change)
        with self._lock:
            self._jobs[job.id] = job
            ended = [j.id for j in self._jobs.values() if not j.running]
            for old in ended[: max(0, len(ended) - self.keep)]:
                del self._jobs[old]
        return job

    def drop(self, job: Job) -> None:
        """Forget a job whose goal was never sent."""
        with self._lock:
            self._jobs.pop(job.id, None)

    def get(self, job_id: str) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id)

    def all(self) -> list[Job]:
        with self._lock:
            return list(self._jobs.values())

    def cancel_all(self, timeout_s: float) -> None:
        for job in self.all():
            if job.running:
                try:
                    job.cancel(timeout_s)
                except SarathiError as exc:
                    logger.warning("cancelling job %s: %s", job.id, exc)


def error_code_of(job: Job) -> ErrorCode:
    return job.error.code if job.error is not None else ErrorCode.SUCCESS
