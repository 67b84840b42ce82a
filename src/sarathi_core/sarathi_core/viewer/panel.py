"""The viewer's side panel as text: each component's state and the latest events (pure, no ROS)."""

from __future__ import annotations

import collections
import dataclasses
import time
from collections.abc import Iterable


@dataclasses.dataclass(frozen=True)
class ComponentLine:
    """One component as its status last said: lifecycle state ("active", ...), activity ("idle", "busy",
    "error", "inactive"), what it is doing, and its last error ("" when none) with the hint."""

    name: str
    lifecycle: str
    activity: str
    detail: str = ""
    error: str = ""
    hint: str = ""


@dataclasses.dataclass(frozen=True)
class EventLine:
    """One event: when (s since the epoch), who raised it, severity ("info", "warn", ...), its kind, and
    the error code's name with message and hint."""

    stamp_s: float
    source: str
    severity: str
    kind: str
    code: str = ""
    message: str = ""
    hint: str = ""


def _cell(text: str) -> str:
    return text.replace("|", "/").replace("\n", " ").strip()


def components_markdown(components: Iterable[ComponentLine]) -> str:
    """A table of the components, sorted by name."""
    rows = sorted(components, key=lambda c: c.name)
    if not rows:
        return "_no component status yet_"
    lines = ["| component | state | activity |", "|---|---|---|"]
    for c in rows:
        activity = c.activity + (f": {c.detail}" if c.detail else "")
        if c.error:
            activity += f" — **{c.error}**" + (f" (hint: {c.hint})" if c.hint else "")
        lines.append(f"| {_cell(c.name)} | {_cell(c.lifecycle)} | {_cell(activity)} |")
    return "\n".join(lines)


class EventLog:
    """The last `size` events, newest first."""

    def __init__(self, size: int = 8) -> None:
        self._events: collections.deque[EventLine] = collections.deque(maxlen=size)

    def resize(self, size: int) -> None:
        self._events = collections.deque(self._events, maxlen=size)

    def add(self, event: EventLine) -> None:
        self._events.append(event)

    def markdown(self) -> str:
        if not self._events:
            return "_none yet_"
        lines = []
        for e in reversed(self._events):
            clock = time.strftime("%H:%M:%S", time.localtime(e.stamp_s))
            text = f"`{clock}` **{_cell(e.severity)}** {_cell(e.source)}: {_cell(e.kind)}"
            if e.code:
                text += f" ({_cell(e.code)})"
            if e.message:
                text += f" — {_cell(e.message)}"
            if e.hint:
                text += f" _hint: {_cell(e.hint)}_"
            lines.append(f"- {text}")
        return "\n".join(lines)
