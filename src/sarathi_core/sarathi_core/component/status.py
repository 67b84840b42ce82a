"""What a component tells the world: its `ComponentStatus` (on ``~/get_status``,
``/sarathi/component_status`` and ``/diagnostics``), its events on ``/sarathi/events``, and
the bridge that forwards a plugin's Python logging to the node's ROS logger."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING

from diagnostic_msgs.msg import DiagnosticArray, KeyValue

from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.status import Activity
from sarathi_core.ros.messages import diagnostic_status, error_msg, status_msg
from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import GetStatus

if TYPE_CHECKING:
    from sarathi_core.component.base import Component


class StatusMixin:
    """The status and event side of `Component` (mixed into it; publishers made in its ``__init__``)."""

    @contextlib.contextmanager
    def busy(self, detail: str, goal_id: str = "") -> Iterator[None]:
        """Mark the component busy while the block runs."""
        self.state.activity, self.state.detail, self.state.active_goal_id = Activity.BUSY, detail, goal_id
        self.publish_status()
        try:
            yield
        finally:
            self.state.activity = Activity.IDLE if self.is_active else Activity.INACTIVE
            self.state.detail, self.state.active_goal_id = "", ""
            self.publish_status()

    def status(self, lifecycle: tuple[int, str] | None = None) -> ComponentStatus:
        return status_msg(
            self.state,
            self.get_fully_qualified_name(),
            lifecycle or self.lifecycle_state,
            self.get_clock().now().to_msg(),
        )

    def publish_status(self, lifecycle: tuple[int, str] | None = None) -> None:
        """Publish status; `lifecycle` overrides the state during a transition (its end state)."""
        status = self.status(lifecycle)
        self._status_pub.publish(status)
        array = DiagnosticArray()
        array.header.stamp = status.stamp
        array.status = [diagnostic_status(status)]
        self._diagnostics_pub.publish(array)

    def emit(
        self,
        severity: int,
        kind: str,
        code: ErrorCode = ErrorCode.SUCCESS,
        message: str = "",
        hint: str = "",
        data: Mapping[str, str] | None = None,
    ) -> Event:
        """Publish an event on /sarathi/events and log it."""
        event = Event(
            source=self.get_fully_qualified_name(),
            severity=severity,
            type=kind,
            error=error_msg(code, message, hint),
            data=[KeyValue(key=k, value=str(v)) for k, v in (data or {}).items()],
        )
        event.header.stamp = self.get_clock().now().to_msg()
        self._events.append(event)
        self._events_pub.publish(event)
        text = f"[{kind}] {message}" + (f" (hint: {hint})" if hint else "")
        log = self.get_logger()  # rclpy fixes a call site's severity: one call per level
        if severity <= Event.DEBUG:
            log.debug(text)
        elif severity == Event.INFO:
            log.info(text)
        elif severity == Event.WARN:
            log.warning(text)
        else:
            log.error(text)
        return event

    def _on_get_status(self, request: GetStatus.Request, response: GetStatus.Response) -> GetStatus.Response:
        response.error_code = error_msg()
        response.components = [self.status()]
        if request.max_events:
            response.events = list(self._events)[-request.max_events :]
        return response


def plugin_logger(node: Component, plugin: str):
    """The Python logger handed to `node`'s plugin `plugin`, forwarding to the node's ROS logger."""
    import logging

    logger = logging.getLogger(f"sarathi.{node.COMPONENT}.{plugin}")
    if not any(isinstance(h, _RosLogHandler) for h in logger.handlers):
        logger.addHandler(_RosLogHandler(node))
        logger.setLevel(logging.DEBUG)
        logger.propagate = False
    return logger


class _RosLogHandler:
    """Forwards a plugin's Python logging to the node's ROS logger."""

    level = 0

    def __init__(self, node: Component) -> None:
        self._node = node

    def handle(self, record) -> None:  # logging.Handler protocol, minimal
        log = self._node.get_logger()
        message = record.getMessage()
        if record.levelno >= 40:
            log.error(message)
        elif record.levelno >= 30:
            log.warning(message)
        elif record.levelno >= 20:
            log.info(message)
        else:
            log.debug(message)
