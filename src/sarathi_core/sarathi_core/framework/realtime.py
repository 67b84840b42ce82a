"""Real-time scheduling and deadline pacing for periodic loops (pure Python, no ROS).

As shared/reference/control-timing.md measured: a Python loop holds a 4 ms period
under load only with SCHED_FIFO, and must sleep every cycle. `Pacer` sleeps to just
before each deadline (`spin_time_s`), then spins the rest, and keeps the period errors.
"""

from __future__ import annotations

import os
import time

import numpy as np


def set_realtime_priority(priority: int) -> tuple[bool, str]:
    """Try SCHED_FIFO at `priority` for the calling thread; (granted, what happened)."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError, AttributeError) as exc:
        return False, (
            f"real-time scheduling refused ({exc}); running with normal scheduling, expect "
            f"period errors of milliseconds under load. To allow it: `ulimit -r {priority}` in the "
            f"shell that starts the process, or a line '<user> - rtprio {priority}' in "
            f"/etc/security/limits.conf (then log in again)"
        )
    return True, f"SCHED_FIFO {priority}"


#: how long before a deadline a loop stops sleeping and spins, s: under SCHED_FIFO a 3.5 ms sleep
#: overshot by 52 us (p50), 112 us (p99) here with a whole Sarathi graph running; with normal
#: scheduling the overshoot is milliseconds under load, and spinning longer helps at light load only
SPIN_REALTIME_S = 150e-6
SPIN_NORMAL_S = 400e-6


def spin_time_s() -> float:
    """The spin before a deadline that suits the calling thread's scheduling, s."""
    try:
        realtime = os.sched_getscheduler(0) in (os.SCHED_FIFO, os.SCHED_RR)
    except (OSError, AttributeError):
        realtime = False
    return SPIN_REALTIME_S if realtime else SPIN_NORMAL_S


def normal_priority() -> None:
    """Back to SCHED_OTHER for the calling thread (e.g. an executor thread lent to a loop)."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (PermissionError, OSError, AttributeError):
        pass


class Pacer:
    """Waits for successive deadlines `period_s` apart; `errors_ms()` are |t_k - t_(k-1) - period|.

    Late cycles re-anchor the schedule (no burst to catch up); it always sleeps a little.
    """

    def __init__(self, period_s: float, spin_s: float | None = None) -> None:
        """`spin_s`: the spin before each deadline, s; None: `spin_time_s()` of the creating thread."""
        self.period_s, self.spin_s = period_s, spin_time_s() if spin_s is None else spin_s
        self._next = time.perf_counter() + period_s
        self._starts: list[float] = []

    def wait(self) -> None:
        remaining = self._next - time.perf_counter()
        if remaining > self.spin_s:
            time.sleep(remaining - self.spin_s)
        else:
            time.sleep(20e-6)
        while time.perf_counter() < self._next:
            pass
        now = time.perf_counter()
        self._starts.append(now)
        self._next = self._next + self.period_s if now - self._next < self.period_s else now + self.period_s

    def errors_ms(self) -> np.ndarray:
        starts = np.array(self._starts)
        return np.abs(np.diff(starts) - self.period_s) * 1e3 if len(starts) > 1 else np.zeros(0)
