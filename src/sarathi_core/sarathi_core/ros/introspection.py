"""Requests as topics: what a component was asked to do, published so that a bag can hold it.

ROS 2 service introspection publishes each call of a service on ``<service>/_service_event``
(type ``<srv>_Event``: a ``service_msgs/ServiceEventInfo`` and the request or the
response). rclpy on Jazzy can switch it on for a service (`introspect_service`), but
not for an action server. `ActionIntrospection` publishes an action server's goals,
cancels and results in the same form, on the topics of the action's three services —
``<action>/_action/send_goal/_service_event``, ``.../cancel_goal/_service_event`` and
``.../get_result/_service_event`` — as rcl_action's introspection does in later
distributions. With ``<action>/_action/feedback`` and ``/_action/status`` (published by
every action server anyway) a recording then holds each request, its progress and its
answer; ``sarathi replay --requests`` re-issues them.

Events published here: REQUEST_RECEIVED of send_goal (``request`` = goal id and goal)
when a goal starts, REQUEST_RECEIVED of cancel_goal (the goal's id) when a cancel
arrives, and RESPONSE_SENT of get_result (``request`` = the goal id, ``response`` =
status and result) when the goal ends.
"""

from __future__ import annotations

import itertools
import threading
from typing import Any

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.service_introspection import ServiceIntrospectionState
from service_msgs.msg import ServiceEventInfo

#: Services whose calls are published on ``<service>/_service_event`` (with their contents):
#: those that change what the framework does, not queries.
RECORDED_SERVICES = frozenset(
    {
        "/sarathi/set_scene",
        "/sarathi/stop",
        "/sarathi/reset",
        "/sarathi/robot/reset",
        "/sarathi/motion_controller/set_path",
        "/sarathi/motion_controller/erase_path",
        "/sarathi/motion_controller/stop",
        "/sarathi/motion_controller/abort",
        "/sarathi/motion_controller/set_speed",
    }
)

#: QoS of the event topics: reliable and latched with the last 100 events, so that a recorder that
#: discovers a server late (DDS discovery takes seconds here) still gets the requests made before.
#: Each event carries the time the server received the request or sent the answer.
EVENTS_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def introspect_service(node: Any, service: Any) -> bool:
    """Switch on rcl's service introspection, with contents, for `service` if it is one of
    `RECORDED_SERVICES`; whether it was."""
    if service.service_name not in RECORDED_SERVICES:
        return False
    service.configure_introspection(node.get_clock(), EVENTS_QOS, ServiceIntrospectionState.CONTENTS)
    return True


class ActionIntrospection:
    """Publishes the goals, cancels and results of one action server as service events.

    Args:
        node: the server's node.
        action_type: the action (e.g. ``sarathi_msgs.action.GotoPosition``).
        name: the action's name, e.g. ``/sarathi/goto_position``.
    """

    def __init__(self, node: Any, action_type: Any, name: str) -> None:
        impl = action_type.Impl
        self._node = node
        self._send_goal = impl.SendGoalService
        self._get_result = impl.GetResultService
        self._cancel = impl.CancelGoalService
        base = node.resolve_topic_name(name)
        self._publishers = {
            "send_goal": node.create_publisher(
                self._send_goal.Event, f"{base}/_action/send_goal/_service_event", EVENTS_QOS
            ),
            "cancel_goal": node.create_publisher(
                self._cancel.Event, f"{base}/_action/cancel_goal/_service_event", EVENTS_QOS
            ),
            "get_result": node.create_publisher(
                self._get_result.Event, f"{base}/_action/get_result/_service_event", EVENTS_QOS
            ),
        }
        self._sequence = itertools.count(1)
        self._lock = threading.Lock()

    def _info(self, event_type: int) -> ServiceEventInfo:
        with self._lock:
            number = next(self._sequence)
        return ServiceEventInfo(
            event_type=event_type, stamp=self._node.get_clock().now().to_msg(), sequence_number=number
        )

    def _publish(self, service: str, event: Any) -> None:
        try:
            self._publishers[service].publish(event)
        except Exception as exc:  # a lost record must never fail the goal it records
            self._node.get_logger().warning(f"could not publish the {service} event: {exc}", throttle_duration_sec=5.0)

    def goal_received(self, goal_handle: Any) -> None:
        """A goal starts: its id and the goal itself."""
        event = self._send_goal.Event(info=self._info(ServiceEventInfo.REQUEST_RECEIVED))
        event.request = [self._send_goal.Request(goal_id=goal_handle.goal_id, goal=goal_handle.request)]
        self._publish("send_goal", event)

    def cancel_requested(self, goal_handle: Any) -> None:
        """A client asked to cancel the goal."""
        request = self._cancel.Request()
        request.goal_info.goal_id = goal_handle.goal_id
        event = self._cancel.Event(info=self._info(ServiceEventInfo.REQUEST_RECEIVED), request=[request])
        self._publish("cancel_goal", event)

    def result_sent(self, goal_handle: Any, result: Any) -> None:
        """The goal ended with `result`, in the goal's final status."""
        event = self._get_result.Event(info=self._info(ServiceEventInfo.RESPONSE_SENT))
        event.request = [self._get_result.Request(goal_id=goal_handle.goal_id)]
        event.response = [self._get_result.Response(status=goal_handle.status, result=result)]
        self._publish("get_result", event)
