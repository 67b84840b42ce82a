"""What a component reports about itself, independent of ROS messages."""

from __future__ import annotations

import dataclasses
import enum

from sarathi_core.framework.errors import ErrorCode, SarathiError


class Activity(enum.IntEnum):
    """Values equal sarathi_msgs/ComponentStatus activity constants."""

    IDLE = 0
    BUSY = 1
    ERROR = 2
    INACTIVE = 3


@dataclasses.dataclass
class LastError:
    code: ErrorCode = ErrorCode.SUCCESS
    message: str = ""
    hint: str = ""

    @classmethod
    def from_exception(cls, exc: SarathiError) -> LastError:
        return cls(exc.code, exc.message, exc.hint)


@dataclasses.dataclass
class ComponentState:
    """The mutable status record a component node keeps and publishes.

    `activity` and `detail` say what it does now; `last_error` holds the most
    recent failure until the next success clears it.
    """

    name: str
    plugin_group: str = ""
    plugin: str = ""
    plugin_version: str = ""
    plugin_loaded: bool = False
    available_plugins: list[str] = dataclasses.field(default_factory=list)
    activity: Activity = Activity.INACTIVE
    detail: str = ""
    active_goal_id: str = ""
    last_error: LastError = dataclasses.field(default_factory=LastError)
    values: dict[str, str] = dataclasses.field(default_factory=dict)

    def fail(self, exc: SarathiError) -> None:
        self.last_error = LastError.from_exception(exc)
        self.activity = Activity.ERROR
        self.detail = exc.message

    def clear_error(self) -> None:
        self.last_error = LastError()
