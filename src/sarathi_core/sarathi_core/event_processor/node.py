"""Event processor node: gathers every component's status and events, latches faults.

Serves ``/sarathi/get_status`` (all components, the event log, the fault) and
``/sarathi/reset`` (clears a latched fault). A CRITICAL event latches a fault.
"""

from __future__ import annotations

import time

from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import GetStatus
from std_srvs.srv import Trigger

from sarathi_core.component import (EVENTS_QOS, EVENTS_TOPIC, STATUS_QOS, STATUS_TOPIC, Component,
                                    service_handler)
from sarathi_core.event_processor.log import EventLog, Fault, fault_from, stale
from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.status import Activity
from sarathi_core.ros.messages import error_msg


class EventProcessor(Component):
    COMPONENT = "event_processor"
    PARAMETERS = (
        ParameterSpec("event_log_size", 1000, "Events kept in the log (oldest dropped first).",
                      min_value=10, max_value=100000),
        ParameterSpec("status_period_s", 1.0, "Period at which components publish their status, s; "
                      "a component silent for 3 periods is reported as not responding.",
                      min_value=0.1, max_value=60.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._log: EventLog[Event] = EventLog(self.param("event_log_size"))
        self._components: dict[str, tuple[ComponentStatus, float]] = {}
        self.fault = Fault()
        # Gathering runs in every lifecycle state, so status is there from the first moment.
        self.create_subscription(ComponentStatus, STATUS_TOPIC, self._on_status, STATUS_QOS)
        self.create_subscription(Event, EVENTS_TOPIC, self._on_event, EVENTS_QOS)
        self.create_service(GetStatus, "/sarathi/get_status", self._on_get_all)
        self.create_service(Trigger, "/sarathi/reset", self._on_reset)

    def on_parameters_changed(self, changed: dict) -> None:
        if "event_log_size" in changed:
            self._log.resize(changed["event_log_size"])

    def _on_status(self, status: ComponentStatus) -> None:
        self._components[status.node] = (status, time.monotonic())

    def _on_event(self, event: Event) -> None:
        self._log.append(event)
        if event.severity >= Event.CRITICAL and not self.fault.active:
            self.fault = fault_from(event.source, event.error.val, event.error.message, event.error.hint)
            self.get_logger().error(f"fault latched from {event.source}: {event.error.message}")

    @service_handler
    def _on_get_all(self, request: GetStatus.Request, response: GetStatus.Response) -> GetStatus.Response:
        self._components[self.get_fully_qualified_name()] = (self.status(), time.monotonic())
        wanted = {n.strip("/").split("/")[-1] for n in request.components}
        now = time.monotonic()
        for node, (status, seen) in sorted(self._components.items()):
            if wanted and status.name not in wanted:
                continue
            if stale(now - seen, self.param("status_period_s")):
                status.activity = Activity.ERROR
                status.last_error = error_msg(
                    ErrorCode.COMPONENT_CRASHED, f"no status from {node} for {now - seen:.0f} s",
                    "its process may have died; see './sarathi status' and the component's log")
            response.components.append(status)
        missing = wanted - {s.name for s in response.components}
        if missing:
            response.error_code = error_msg(
                ErrorCode.INVALID_REQUEST, f"no status from: {', '.join(sorted(missing))}",
                f"running components: {', '.join(s.name for s, _ in self._components.values())}")
        response.events = self._log.recent(request.max_events)
        response.fault_active = self.fault.active
        response.fault = error_msg(self.fault.code, self.fault.message, self.fault.hint) \
            if self.fault.active else error_msg()
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        was = self.fault
        self.fault = Fault()
        response.success = True
        response.message = f"cleared fault from {was.source}: {was.message}" if was.active else "no fault was active"
        self.emit(Event.INFO, "fault_reset", message=response.message)
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([EventProcessor], args)
