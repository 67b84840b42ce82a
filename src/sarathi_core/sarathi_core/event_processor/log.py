"""The event processor's core: latest component states, a bounded event log, the fault latch."""

from __future__ import annotations

import collections
import dataclasses
from typing import Any, Generic, TypeVar

from sarathi_core.framework.recovery import reset_hint

T = TypeVar("T")


@dataclasses.dataclass
class Fault:
    active: bool = False
    source: str = ""
    code: int = 1
    message: str = ""
    hint: str = ""


class EventLog(Generic[T]):
    """The most recent `capacity` events, oldest dropped first; counts what was dropped."""

    def __init__(self, capacity: int) -> None:
        self._events: collections.deque[T] = collections.deque(maxlen=capacity)
        self.dropped = 0

    def append(self, event: T) -> None:
        if len(self._events) == self._events.maxlen:
            self.dropped += 1
        self._events.append(event)

    def recent(self, count: int) -> list[T]:
        return list(self._events)[-count:] if count > 0 else []

    def resize(self, capacity: int) -> None:
        self._events = collections.deque(self._events, maxlen=capacity)

    def __len__(self) -> int:
        return len(self._events)


def stale(age_s: float, period_s: float, missed: int = 3) -> bool:
    """True when a component's status is older than `missed` status periods."""
    return age_s > missed * period_s + 0.5


def fault_from(source: str, code: int, message: str, hint: str) -> Fault:
    return Fault(True, source, code, message, hint or reset_hint(source))


def describe(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items())
