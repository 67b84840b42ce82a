"""What the command processor decides without ROS: goal queueing and what is left to plan after a stop.

`GoalQueue` admits move_to goals one at a time: with `capacity` 0 a goal that arrives
while another runs is refused (BUSY); otherwise up to `capacity` goals wait, in order,
and a goal beyond that is refused. A cancelled waiting goal leaves the queue.

`remaining_key_points` says which key points of a planned path are still ahead of
the robot after a motion stopped early (the sequencer stopped it because the scene
changed): the re-plan goes through those only.

`Timing` asks the trajectory generator for a path's timing now, or on a thread of
its own while a path controller already moves the robot.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError


class GoalQueue:
    """First come, first served; `capacity` goals may wait while one runs."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self._lock = threading.Condition()
        self._running: str | None = None
        self._waiting: list[str] = []

    def enter(
        self,
        goal_id: str,
        cancelled: Callable[[], bool],
        timeout_s: float = 3600.0,
        on_wait: Callable[[int], None] | None = None,
    ) -> None:
        """Return once `goal_id` may run; raises BUSY if there is no room, CANCELLED if cancelled while waiting.

        `on_wait(position)` is called about every 0.1 s while waiting (1 = next)."""
        with self._lock:
            if self._running is None and not self._waiting:
                self._running = goal_id
                return
            if len(self._waiting) >= self.capacity:
                # no goal runs between one leaving and the first waiting one taking its place
                holder = self._running if self._running is not None else self._waiting[0]
                raise SarathiError(
                    f"busy with goal {holder[:8]}; "
                    + (
                        "no goal may wait (queue_size 0)"
                        if self.capacity == 0
                        else f"{len(self._waiting)} goals wait already (queue_size {self.capacity})"
                    ),
                    code=ErrorCode.BUSY,
                    hint="wait for the running goal to end, cancel it, or raise the command processor's queue_size",
                )
            self._waiting.append(goal_id)
            try:
                waited = 0.0
                while not (self._running is None and self._waiting[0] == goal_id):
                    if cancelled():
                        raise SarathiError(
                            "cancelled while waiting in the queue",
                            code=ErrorCode.CANCELLED,
                            hint="nothing had moved for this goal",
                        )
                    if waited > timeout_s:
                        raise SarathiError(
                            f"waited {timeout_s:.0f} s in the queue",
                            code=ErrorCode.TIMEOUT,
                            hint="the goal before it is still running",
                        )
                    if on_wait is not None:
                        on_wait(self._waiting.index(goal_id) + 1)
                    self._lock.wait(0.1)
                    waited += 0.1
                self._running = goal_id
            finally:
                self._waiting.remove(goal_id)

    def leave(self, goal_id: str) -> None:
        with self._lock:
            if self._running == goal_id:
                self._running = None
                self._lock.notify_all()

    @property
    def waiting(self) -> int:
        return len(self._waiting)


def remaining_key_points(path: np.ndarray, key_point_indices: Sequence[int], position: np.ndarray) -> list[int]:
    """Indices (into the goal's key points) of those still ahead of `position` (dof,) on `path` (n, dof).

    The robot is taken to be on the path's segment nearest to it; a key point whose
    path index lies after that segment's start is still ahead. The last key point
    (the destination) always is.
    """
    if len(path) < 2:
        return list(range(len(key_point_indices)))[-1:]
    distances = []
    for a, b in zip(path[:-1], path[1:]):
        d = b - a
        t = float(np.clip((position - a) @ d / (d @ d), 0.0, 1.0)) if d @ d > 0 else 0.0
        distances.append(float(np.linalg.norm(position - (a + t * d))))
    segment = int(np.argmin(distances))
    ahead = [k for k, index in enumerate(key_point_indices) if index > segment]
    last = len(key_point_indices) - 1
    return ahead if ahead and ahead[-1] == last else ahead + [last]


class Timing:
    """The trajectory generator's answer for a path, asked on this thread (`run`) or on one of its own
    (`start`, then `join`); `seconds` it took, `error` what it raised."""

    def __init__(self, ask: Callable[[], Any]) -> None:
        self._ask = ask
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self.answer: Any = None
        self.error: Exception | None = None
        self.seconds = 0.0

    def run(self) -> Any:
        began = time.monotonic()
        try:
            self.answer = self._ask()
        finally:
            self.seconds = time.monotonic() - began
        return self.answer

    def start(self) -> None:
        """Ask on a thread of its own (once: later calls do nothing)."""
        self._started()

    def _started(self) -> threading.Thread:
        """The thread that asks, started by the first call."""

        def ask() -> None:
            try:
                self.run()
            except Exception as exc:  # reported with the result, never lost
                self.error = exc

        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=ask, name="command_processor-timing", daemon=True)
                self._thread.start()
            return self._thread

    def join(self, timeout_s: float) -> Any:
        """The answer, asked now if `start` was never called (the motion ended before it moved)."""
        self._started().join(timeout_s)
        return self.answer
