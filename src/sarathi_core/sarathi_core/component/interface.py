"""How a component serves requests: action servers whose goals are always answered with an
error code, services whose calls may be recorded, and `service_handler`, which turns a raised
error into the response's ``error_code``. Requests are published as service events
(`sarathi_core.ros.introspection`) so that a recording holds them."""

from __future__ import annotations

import functools
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.ros.messages import error_from_exception, error_msg
from sarathi_msgs.msg import Event

if TYPE_CHECKING:
    from sarathi_core.component.base import Component


class InterfaceMixin:
    """The request side of `Component` (mixed into it; uses `require_active` and `emit`)."""

    def action_server(self, action_type: Any, name: str, execute: Callable[[Any], Any]) -> Any:
        """An action server whose goals are always accepted and answered.

        `execute(goal_handle)` returns the result message. A goal that arrives while
        the component is not active, or whose execution raises, is aborted with the
        error code, message and hint in ``result.error_code``, so a client always
        learns why (a plain goal rejection carries no reason in ROS 2). A goal that fails
        or is cancelled is also an event (``goal_failed``, WARN; ``goal_cancelled``, INFO)
        with the same code, message and hint, so the event log tells what happened.
        """
        from rclpy.action import ActionServer, CancelResponse
        from rclpy.callback_groups import ReentrantCallbackGroup

        from sarathi_core.ros.introspection import ActionIntrospection

        requests = ActionIntrospection(self, action_type, name)  # goals and results, for recordings

        def run(goal_handle: Any) -> Any:
            requests.goal_received(goal_handle)
            result = serve(goal_handle)
            requests.result_sent(goal_handle, result)
            self._report_goal_end(name, goal_handle, result.error_code)
            return result

        def cancel(goal_handle: Any) -> CancelResponse:
            requests.cancel_requested(goal_handle)
            return CancelResponse.ACCEPT

        def serve(goal_handle: Any) -> Any:
            try:
                self.require_active()
                result = execute(goal_handle)
                if goal_handle.is_active and not goal_handle.is_cancel_requested:
                    if result.error_code.val in (0, ErrorCode.SUCCESS):
                        result.error_code = error_msg()
                        goal_handle.succeed()
                    else:
                        goal_handle.abort()
                elif goal_handle.is_cancel_requested and goal_handle.is_active:
                    goal_handle.canceled()
                return result
            except Exception as exc:
                if not isinstance(exc, SarathiError):
                    self.get_logger().error(f"{name} raised:\n{traceback.format_exc()}")
                result = action_type.Result()
                result.error_code = error_from_exception(exc)
                if goal_handle.is_cancel_requested and result.error_code.val == ErrorCode.CANCELLED:
                    goal_handle.canceled()
                elif goal_handle.is_active:
                    goal_handle.abort()
                return result

        return ActionServer(
            self, action_type, name, run, cancel_callback=cancel, callback_group=ReentrantCallbackGroup()
        )

    def _report_goal_end(self, action: str, goal_handle: Any, error: Any) -> None:
        """An event for a goal of `action` that did not succeed (`error`: its result's ErrorCode)."""
        if error.val in (0, ErrorCode.SUCCESS):
            return
        try:
            code = ErrorCode(error.val)
        except ValueError:  # a plugin's own number: still reported
            code = ErrorCode.FAILURE
        data = {"action": action, "goal": goal_handle.goal_id.uuid.tobytes().hex()[:8]}
        if code == ErrorCode.CANCELLED:
            self.emit(Event.INFO, "goal_cancelled", code, error.message, error.hint, data)
        else:
            self.emit(Event.WARN, "goal_failed", code, error.message, error.hint, data)

    def create_service(self, srv_type: Any, srv_name: str, callback: Callable[[Any, Any], Any], **kwargs: Any) -> Any:
        """`rclpy.node.Node.create_service`; the calls of a service that changes what the framework
        does (`introspection.RECORDED_SERVICES`) are also published on ``<service>/_service_event``."""
        from sarathi_core.ros.introspection import introspect_service

        service = super().create_service(srv_type, srv_name, callback, **kwargs)
        introspect_service(self, service)
        return service


def service_handler(method: Callable) -> Callable:
    """Wrap a service callback: a raised error fills ``response.error_code``.

    SarathiError becomes its code, message and hint; anything else is reported as
    an internal error with the traceback in the log. The component keeps running.
    """

    @functools.wraps(method)
    def wrapper(self: Component, request: Any, response: Any) -> Any:
        try:
            result = method(self, request, response)
            if result is None:
                result = response
            if hasattr(result, "error_code") and result.error_code.val == 0:
                result.error_code = error_msg()
            return result
        except Exception as exc:  # report, never crash the component
            if not isinstance(exc, SarathiError):
                self.get_logger().error(f"{method.__name__} raised:\n{traceback.format_exc()}")
            response.error_code = error_from_exception(exc)
            return response

    return wrapper
