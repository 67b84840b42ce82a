"""A periodic loop on its own thread, timed as shared/reference/control-timing.md says (no ROS).

Each cycle the thread sleeps (through the given `wait`, which may read sockets
meanwhile) until `spin_s` before the deadline, spins to the deadline (calling
`poll`, if given, while more than 50 us are left), then runs the cycle. It
sleeps every cycle, even when late, so a SCHED_FIFO thread never starves the
machine. A cycle that ends after the next deadline re-anchors the
schedule (the missed deadlines are counted as overruns, not caught up in a burst).

Garbage collection: while a paced loop runs, automatic collection is off for the
whole process and the loop thread collects itself right after each cycle, with
CPython's own thresholds (700 allocations, then every 10th of the younger
generation), so that a collection never delays a deadline; collection is back
to automatic when the loop stops.

Period error: ``|t_k - t_(k-1) - period|`` with ``t_k`` the moment cycle k starts,
over the last `history` cycles.
"""

from __future__ import annotations

import dataclasses
import gc
import logging
import threading
import time
from collections.abc import Callable

import numpy as np

from sarathi_core.framework.realtime import set_realtime_priority, spin_time_s  # noqa: F401 (re-exported)

logger = logging.getLogger(__name__)

_MIN_SLEEP_S = 20e-6
_POLL_MARGIN_S = 50e-6


@dataclasses.dataclass(frozen=True)
class TimingStats:
    """Achieved timing of a `RealtimeLoop`; errors in ms."""

    cycles: int
    period_s: float
    error_p50_ms: float
    error_p99_ms: float
    error_max_ms: float
    overruns: int
    scheduling: str

    def as_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)

    def summary(self) -> str:
        return (
            f"cycle {self.period_s * 1e3:.3f} ms: period error p50 {self.error_p50_ms:.3f} ms, "
            f"p99 {self.error_p99_ms:.3f} ms, max {self.error_max_ms:.3f} ms over {self.cycles} cycles, "
            f"{self.overruns} overruns ({self.scheduling})"
        )


class RealtimeLoop:
    """Runs `cycle` every `period_s` on a thread.

    Args:
        period_s: cycle period, s.
        cycle: the work of one cycle.
        wait: sleeps for its argument (s); default `time.sleep`.
        poll: quick non-blocking work done while spinning (e.g. reading sockets).
        spin_s: how long before the deadline the sleep ends and spinning begins, s; None: as the
            loop thread's scheduling suits (`spin_time_s`: shorter under SCHED_FIFO).
        priority: SCHED_FIFO priority to ask for; 0: do not ask.
        paced: False runs cycles back to back (still sleeping briefly every cycle).
        history: how many cycles the statistics cover.
    """

    def __init__(
        self,
        period_s: float,
        cycle: Callable[[], None],
        wait: Callable[[float], None] | None = None,
        poll: Callable[[], None] | None = None,
        spin_s: float | None = None,
        priority: int = 50,
        paced: bool = True,
        history: int = 100_000,
    ) -> None:
        self.period_s = period_s
        self._cycle = cycle
        self._wait = wait or time.sleep
        self._poll = poll
        self.spin_s = spin_s
        self.priority = priority
        self.paced = paced
        self.realtime = False
        self.scheduling = "not started"
        self.error: BaseException | None = None
        self._errors = np.zeros(history)
        self._count = 0
        self._overruns = 0
        self._stop = threading.Event()
        self._started = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Start the thread; returns once it has its scheduling (see `realtime`, `scheduling`)."""
        self._thread = threading.Thread(target=self._run, name="sarathi_sim-realtime", daemon=True)
        self._thread.start()
        self._started.wait(5.0)

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def stats(self) -> TimingStats:
        n = min(self._count, self._errors.size)
        errors = np.abs(self._errors[:n]) * 1e3 if n else np.zeros(1)
        p50, p99 = np.percentile(errors, [50, 99])
        return TimingStats(
            self._count,
            self.period_s,
            round(float(p50), 4),
            round(float(p99), 4),
            round(float(errors.max()), 4),
            self._overruns,
            self.scheduling,
        )

    def _run(self) -> None:
        if self.priority > 0 and self.paced:
            self.realtime, self.scheduling = set_realtime_priority(self.priority)
        else:
            self.scheduling = "normal scheduling" if self.paced else "not paced (as fast as possible)"
        if self.spin_s is None:
            self.spin_s = spin_time_s()
        self._started.set()
        clock = time.perf_counter
        deadline = clock() + self.period_s
        last_start = None
        collect = self.paced and gc.isenabled()
        if collect:
            gc.disable()
        try:
            while not self._stop.is_set():
                if self.paced:
                    remaining = deadline - clock() - self.spin_s
                    self._wait(remaining if remaining > _MIN_SLEEP_S else _MIN_SLEEP_S)
                    while clock() < deadline:
                        if self._poll is not None and deadline - clock() > _POLL_MARGIN_S:
                            self._poll()
                else:
                    self._wait(0.0)
                    time.sleep(0)
                start = clock()
                if last_start is not None:
                    self._errors[self._count % self._errors.size] = start - last_start - self.period_s
                    self._count += 1
                last_start = start
                self._cycle()
                if collect:
                    _collect_garbage()
                deadline += self.period_s
                if self.paced and clock() > deadline:
                    missed = int((clock() - deadline) // self.period_s) + 1
                    self._overruns += missed
                    deadline += missed * self.period_s
        except BaseException as exc:  # reported by the owner (the node logs it)
            self.error = exc
            logger.exception("real-time loop stopped")
        finally:
            if collect:
                gc.enable()


def _collect_garbage() -> None:
    """What CPython's automatic collection would do now (thresholds 700, 10, 10)."""
    allocations, young, middle = gc.get_count()
    if middle >= 10:
        gc.collect(2)
    elif young >= 10:
        gc.collect(1)
    elif allocations >= 700:
        gc.collect(0)
