"""Waiting for one action goal's result, or one service answer, from a thread other than the executor's."""

from __future__ import annotations

import threading
from typing import Any


def result_of(client: Any, goal: Any, timeout_s: float, feedback: Any = None) -> Any | None:
    """Send `goal` with the rclpy ActionClient `client` and wait up to `timeout_s` (s) for its
    result message; None if none came (the goal is then asked to cancel). The executor that
    spins the client's node must run in another thread."""
    done, holder = threading.Event(), {}

    def accepted(future: Any) -> None:
        holder["handle"] = future.result()
        holder["handle"].get_result_async().add_done_callback(
            lambda f: (holder.update(result=f.result()), done.set()))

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
        future.add_done_callback(lambda _f: done.set())
        if done.wait(timeout_s / attempts):
            return future.result()
        future.cancel()
    return None
