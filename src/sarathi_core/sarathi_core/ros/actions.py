"""Action clients safe to use from any thread, and waiting for one action goal's result, or one
service answer, from a thread other than the executor's.

The goals a component sends to another (the command processor's ``plan_path`` and ``execute_path``,
free motion's) carry ids of the framework's own (`request_log.framework_goal_id`), so that a recording tells
them from the requests made from outside (`reporter.request_log`)."""

from __future__ import annotations

import threading
from typing import Any

import rclpy.action

from sarathi_core.reporter.request_log import framework_goal_id


class ActionClient(rclpy.action.ActionClient):
    """rclpy's ActionClient, with its race between a request and its response closed.

    rclpy (Jazzy) sends a goal, cancel or result request and only then files the request's
    future by its sequence number, unlocked. If the executor thread takes the response in
    between — the sending thread lost the GIL to a busy executor, and the server answered
    within those milliseconds — the response is dropped ("Ignoring unexpected goal response")
    and the caller waits for its timeout. Here sending and filing happen under one lock, and
    handling a response first waits for a send in progress to finish filing.

    Args:
        framework: the client is a component's: its goals get `framework_goal_id`s (a client of
            the framework from outside leaves this False).
    """

    def __init__(self, *args: Any, framework: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._sending = threading.RLock()
        self._framework = framework

    def send_goal_async(self, goal: Any, feedback_callback: Any = None, goal_uuid: Any = None) -> Any:
        if goal_uuid is None and self._framework:
            from unique_identifier_msgs.msg import UUID

            goal_uuid = UUID(uuid=list(framework_goal_id()))
        with self._sending:
            return super().send_goal_async(goal, feedback_callback=feedback_callback, goal_uuid=goal_uuid)

    def _cancel_goal_async(self, goal_handle: Any) -> Any:
        with self._sending:
            return super()._cancel_goal_async(goal_handle)

    def _get_result_async(self, goal_handle: Any) -> Any:
        with self._sending:
            return super()._get_result_async(goal_handle)

    async def execute(self, taken_data: Any) -> None:
        with self._sending:  # a barrier: the request this answers has been filed
            pass
        await super().execute(taken_data)


def result_of(client: Any, goal: Any, timeout_s: float, feedback: Any = None) -> Any | None:
    """Send `goal` with the rclpy ActionClient `client` and wait up to `timeout_s` (s) for its
    result message; None if none came (the goal is then asked to cancel). The executor that
    spins the client's node must run in another thread."""
    done, holder = threading.Event(), {}

    def accepted(future: Any) -> None:
        holder["handle"] = future.result()
        holder["handle"].get_result_async().add_done_callback(lambda f: (holder.update(result=f.result()), done.set()))

    client.send_goal_async(goal, feedback_callback=feedback).add_done_callback(accepted)
    if not done.wait(timeout_s):
        if "handle" in holder:
            holder["handle"].cancel_goal_async()
        return None
    return holder["result"].result


def answer_of(client: Any, request: Any, timeout_s: float, attempts: int = 1) -> Any | None:
    """Call the rclpy service `client` and wait up to `timeout_s` (s) in all for its answer; None if
    none came. attempts > 1 asks again (only for calls without side effects: a fresh client's
    first answer can be lost while DDS still matches the server's reply writer)."""
    for _attempt in range(attempts):
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f, done=done: done.set())
        if done.wait(timeout_s / attempts):
            return future.result()
        future.cancel()
    return None
