"""Event processor node: gathers every component's status and events, latches faults.

Serves ``/sarathi/get_status`` (all components, the event log, the fault) and
``/sarathi/reset`` (clears a latched fault). A CRITICAL event latches a fault — the
robot's link lost, a tracking violation the sequencer stopped, a component that
hangs (no status for ``hung_after_s``: a ``component_crashed`` event; after 3 status
periods it is only reported, ``component_silent``) — and a latched fault stops
motion: the motion controller's running goal is aborted with the fault's code and
reason, and the robot is stopped (``/sarathi/stop``). The command processor takes no
new goal until the fault is reset. The fault is in this
component's status values (``fault``), so every component can see it.
"""

from __future__ import annotations

import time

from rclpy.callback_groups import ReentrantCallbackGroup
from std_srvs.srv import Trigger

from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC, STATUS_QOS, STATUS_TOPIC, Component, service_handler
from sarathi_core.event_processor.log import EventLog, Fault, fault_from, stale
from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.recovery import reset_hint
from sarathi_core.framework.status import Activity
from sarathi_core.ros.messages import error_msg
from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import Abort, GetStatus


class EventProcessor(Component):
    COMPONENT = "event_processor"
    PARAMETERS = (
        ParameterSpec(
            "event_log_size", 1000, "Events kept in the log (oldest dropped first).", min_value=10, max_value=100000
        ),
        ParameterSpec(
            "hung_after_s",
            15.0,
            "A component silent this long counts as hung: a CRITICAL component_crashed event latches a fault, s.",
            min_value=1.0,
            max_value=3600.0,
        ),
        ParameterSpec(
            "status_period_s",
            1.0,
            "Period at which components publish their status, s; "
            "a component silent for 3 periods is reported as not responding.",
            min_value=0.1,
            max_value=60.0,
        ),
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
        calls = ReentrantCallbackGroup()
        self._stop_client = self.create_client(Trigger, "/sarathi/stop", callback_group=calls)
        self._abort_client = self.create_client(Abort, "/sarathi/motion_controller/abort", callback_group=calls)
        self._silent: dict[str, int] = {}  # node -> 1 reported silent, 2 reported hung
        self.create_timer(0.5, self._watch_components)
        self.state.values.update(fault="")

    def on_parameters_changed(self, changed: dict) -> None:
        if "event_log_size" in changed:
            self._log.resize(changed["event_log_size"])

    def _on_status(self, status: ComponentStatus) -> None:
        self._components[status.node] = (status, time.monotonic())

    def _on_event(self, event: Event) -> None:
        self._log.append(event)
        if event.severity >= Event.CRITICAL and not self.fault.active:
            self._latch(fault_from(event.source, event.error.val, event.error.message, event.error.hint))

    def _latch(self, fault: Fault) -> None:
        """Latch `fault` and stop motion: abort the running motion with the reason, stop the robot."""
        self.fault = fault
        self.get_logger().error(f"fault latched from {fault.source}: {fault.message}")
        self.state.values["fault"] = f"{fault.source}: {fault.message}"
        self.state.values["fault_hint"] = fault.hint  # the command processor refuses goals with it
        # the running motion ends with the fault's own code (COMMUNICATION_LOST, COMPONENT_CRASHED, ...)
        code = fault.code if fault.code != ErrorCode.SUCCESS else ErrorCode.FAULT_ACTIVE
        request = Abort.Request(error=error_msg(code, f"{fault.message} (fault from {fault.source})", fault.hint))
        if self._abort_client.service_is_ready():
            self._abort_client.call_async(request)
        if self._stop_client.service_is_ready():
            self._stop_client.call_async(Trigger.Request())
        self.publish_status()

    def _watch_components(self) -> None:
        """A component whose status stops arriving: a WARN after 3 status periods (on a busy machine a
        component can be starved that long), a CRITICAL component_crashed once it has been silent for
        `hung_after_s` — it hangs. (A process that exits is reported at once by the lifecycle manager.)"""
        now, period = time.monotonic(), self.param("status_period_s")
        for node, (status, seen) in list(self._components.items()):
            if node == self.get_fully_qualified_name():
                continue
            silent_s = now - seen
            level = self._silent.get(node, 0)
            data = {"node": node, "component": status.name}
            if level < 1 and stale(silent_s, period):
                self._silent[node] = 1
                self.emit(
                    Event.WARN,
                    "component_silent",
                    ErrorCode.COMPONENT_CRASHED,
                    f"{status.name} has not published its status for {silent_s:.1f} s",
                    "it may be starved of CPU, hang or have died; see './sarathi status'",
                    data=data,
                )
            elif level < 2 and silent_s > self.param("hung_after_s"):
                self._silent[node] = 2
                self.emit(
                    Event.CRITICAL,
                    "component_crashed",
                    ErrorCode.COMPONENT_CRASHED,
                    f"{status.name} has not answered for {silent_s:.1f} s: it hangs, has died, or was "
                    "starved of CPU on a loaded machine",
                    reset_hint(
                        status.name,
                        "see its log; the lifecycle manager restarts a process that exits; once it is "
                        "active again ('./sarathi status'; if it only stalled on a loaded machine, allow "
                        f"longer than {self.param('hung_after_s'):g} s: "
                        "'./sarathi param set event_processor hung_after_s 60')",
                    ),
                    data=data,
                )
            elif level and not stale(silent_s, period):
                del self._silent[node]
                self.emit(Event.INFO, "component_recovered", message=f"{status.name} answers again", data=data)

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
                    ErrorCode.COMPONENT_CRASHED,
                    f"no status from {node} for {now - seen:.0f} s",
                    "its process may have died; see './sarathi status' and the component's log",
                )
            response.components.append(status)
        missing = wanted - {s.name for s in response.components}
        if missing:
            response.error_code = error_msg(
                ErrorCode.INVALID_REQUEST,
                f"no status from: {', '.join(sorted(missing))}",
                f"running components: {', '.join(s.name for s, _ in self._components.values())}",
            )
        response.events = self._log.recent(request.max_events)
        response.fault_active = self.fault.active
        response.fault = (
            error_msg(self.fault.code, self.fault.message, self.fault.hint) if self.fault.active else error_msg()
        )
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        was = self.fault
        self.fault = Fault()
        self.state.values["fault"] = self.state.values["fault_hint"] = ""
        self.publish_status()
        response.success = True
        response.message = f"cleared fault from {was.source}: {was.message}" if was.active else "no fault was active"
        self.emit(Event.INFO, "fault_reset", message=response.message)
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([EventProcessor], args)
