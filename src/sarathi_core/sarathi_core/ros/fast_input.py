"""High-rate subscriptions on a node and executor of their own.

Under rclpy (Jazzy)'s MultiThreadedExecutor, which the component runner uses so
that long goals and the services they call can run at once, one 250 Hz
subscription costs about a quarter to a whole core and can still fall behind
(ros2/rclpy#1223). A plain node spun by a SingleThreadedExecutor on a thread of its
own takes the same stream at about a tenth of a core. `FastInput` is that: a side
node `<namespace>/<name>` whose callbacks run one at a time on its thread (keep
them short; they must not block), and whose failures are logged, never fatal. With
a `priority` its thread runs SCHED_FIFO where allowed: under load a normal thread
took a robot's 250 Hz commands 100-150 ms late, and the robot lagged its trajectory.
"""

from __future__ import annotations

import threading
import traceback
from typing import Any, Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


class FastInput:
    """A side node for high-rate subscriptions; `close()` ends it (idempotent)."""

    def __init__(self, context: Any, namespace: str, name: str, logger: Any, priority: int = 0) -> None:
        self._logger, self._priority = logger, priority
        self.node = rclpy.create_node(name, namespace=namespace, context=context, start_parameter_services=False)
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self.node)
        self._context = context
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f"{name}-input", daemon=True)
        self._thread.start()

    def subscribe(self, msg_type: type, topic: str, callback: Callable[[Any], None], qos: Any = 50) -> Any:
        """Subscribe on the side node (default depth 50: a 0.2 s stall at 250 Hz loses nothing)."""
        return self.node.create_subscription(msg_type, topic, callback, qos)

    def _spin(self) -> None:
        if self._priority > 0:
            from sarathi_core.framework.realtime import set_realtime_priority

            granted, what = set_realtime_priority(self._priority)
            if not granted:
                self._logger.warning(f"input thread: {what}")
        while not self._stop.is_set() and self._context.ok():
            try:
                self._executor.spin_once(timeout_sec=0.1)
            except ExternalShutdownException:
                return
            except Exception:          # whatever a callback raised, the input keeps going
                self._logger.error(f"input callback raised:\n{traceback.format_exc()}", throttle_duration_sec=10.0)

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        self._executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=2.0)
        self.node.destroy_node()
