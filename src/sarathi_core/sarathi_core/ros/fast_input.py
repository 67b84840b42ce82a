"""High-rate subscriptions on a node of their own, taken by a lean wait-set loop.

Under rclpy (Jazzy)'s MultiThreadedExecutor, which the component runner uses so
that long goals and the services they call can run at once, one 250 Hz
subscription costs about a quarter to a whole core and can still fall behind
(ros2/rclpy#1223). Even a SingleThreadedExecutor costs ~0.5 ms of Python per
message (it rebuilds its wait set and wraps each callback in a Task): 12 % of a core
for one 250 Hz JointState topic on this machine. `FastInput` takes its node's
subscriptions with one wait set and rcl's take, nothing else: ~4 % for the same
topic. Its callbacks run one at a time on its thread (keep them short; they must
not block), and their failures are logged, never fatal. With a `priority` its
thread runs SCHED_FIFO where allowed: under load a normal thread took a robot's
250 Hz commands 100-150 ms late, and the robot lagged its trajectory.

A subscription can be paused (`pause`, `resume`): a stream needed only now and then costs
nothing in between. The side node `<namespace>/<name>` serves nothing (no timers, services or
parameters are run on it): subscriptions only, made with `subscribe` or with
``node.create_subscription`` (raw, or with message info, as rclpy allows).
"""

from __future__ import annotations

import contextlib
import threading
import traceback
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.exceptions import InvalidHandle
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

#: longest wait before the loop looks at its stop flag and its node's subscriptions again, ns
_WAIT_NS = 100_000_000
#: most messages taken from one subscription before the others get their turn
_TAKE_AT_ONCE = 64


class FastInput:
    """A side node for high-rate subscriptions; `close()` ends it (idempotent)."""

    def __init__(self, context: Any, namespace: str, name: str, logger: Any, priority: int = 0) -> None:
        self._logger, self._priority = logger, priority
        self.node = rclpy.create_node(name, namespace=namespace, context=context, start_parameter_services=False)
        self._context = context
        self._wake = GuardCondition(None, None, context=context)
        self._stop = threading.Event()
        self._pause_lock = threading.Lock()
        self._paused: set[int] = set()  # ids of subscriptions not taken
        self._stale: set[int] = set()  # ids of resumed subscriptions whose queue is dropped
        self.thread = threading.Thread(target=self._spin, name=f"{name}-input", daemon=True)
        self.thread.start()

    def subscribe(self, msg_type: type, topic: str, callback: Callable[[Any], None], qos: Any = 50) -> Any:
        """Subscribe on the side node (default depth 50: a 0.2 s stall at 250 Hz loses nothing)."""
        subscription = self.node.create_subscription(msg_type, topic, callback, qos)
        self._wake.trigger()  # taken from the next wait on, not after the current one
        return subscription

    def pause(self, *subscriptions: Any) -> None:
        """Take nothing from `subscriptions` until `resume`: DDS keeps only their newest `depth`
        messages meanwhile, and no Python runs for them (a stream needed only while moving)."""
        with self._pause_lock:
            self._paused.update(id(s) for s in subscriptions)
        self._wake.trigger()

    def resume(self, *subscriptions: Any) -> None:
        """Take from `subscriptions` again; what queued while they were paused is dropped unseen (it
        is old), so the first callback is a message sent after this call (or within the wait it ends)."""
        with self._pause_lock:
            ids = {id(s) for s in subscriptions} & self._paused
            self._paused -= ids
            self._stale |= ids
        self._wake.trigger()

    def _spin(self) -> None:
        if self._priority > 0:
            from sarathi_core.framework.realtime import set_realtime_priority

            granted, what = set_realtime_priority(self._priority)
            if not granted:
                self._logger.warning(f"input thread: {what}")
        wait_set, sized_for = None, -1
        while not self._stop.is_set() and self._context.ok():
            with self._pause_lock:
                subscriptions = [s for s in self.node.subscriptions if id(s) not in self._paused]
                stale = [s for s in subscriptions if id(s) in self._stale]
                self._stale.clear()
            for subscription in stale:
                self._drop_queued(subscription)
            try:
                with contextlib.ExitStack() as held:
                    taken = []
                    for subscription in subscriptions:
                        try:
                            held.enter_context(subscription.handle)
                            taken.append(subscription)
                        except InvalidHandle:  # destroyed meanwhile
                            pass
                    held.enter_context(self._wake.handle)
                    held.enter_context(self._context.handle)
                    if wait_set is None or sized_for != len(taken):
                        wait_set = _rclpy.WaitSet(len(taken), 1, 0, 0, 0, 0, self._context.handle)
                        sized_for = len(taken)
                    wait_set.clear_entities()
                    for subscription in taken:
                        wait_set.add_subscription(subscription.handle)
                    wait_set.add_guard_condition(self._wake.handle)
                    wait_set.wait(_WAIT_NS)
                    ready = wait_set.get_ready_entities("subscription")
                    if ready:
                        current = list(self.node.subscriptions)  # not those destroyed during the wait
                        for subscription in taken:
                            if subscription.handle.pointer in ready and subscription in current:
                                self._take(subscription)
            except (InvalidHandle, rclpy.exceptions.ROSInterruptException):
                return  # the context is shutting down
            except Exception as exc:
                if not self._context.ok() or self._stop.is_set():
                    return
                if isinstance(exc, _rclpy.RCLError) and "context" in str(exc).lower():
                    return
                self._logger.error(f"input loop: {exc!r}", throttle_duration_sec=10.0)

    def _drop_queued(self, subscription: Any) -> None:
        try:
            with subscription.handle:
                while subscription.handle.take_message(subscription.msg_type, True) is not None:
                    pass
        except InvalidHandle:
            pass

    def _take(self, subscription: Any) -> None:
        """Take and hand over what is queued for `subscription` (at most _TAKE_AT_ONCE messages)."""
        message_only = getattr(subscription, "_callback_type", None) is Subscription.CallbackType.MessageOnly
        for _ in range(_TAKE_AT_ONCE):
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if taken is None:
                return
            try:
                if message_only:
                    subscription.callback(taken[0])
                else:
                    subscription.callback(*taken)
            except Exception:  # whatever a callback raised, the input keeps going
                self._logger.error(f"input callback raised:\n{traceback.format_exc()}", throttle_duration_sec=10.0)

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        try:
            self._wake.trigger()
        except Exception:  # a context already shut down: the loop has ended
            pass
        self.thread.join(timeout=2.0)
        self.node.destroy_node()
        with contextlib.suppress(Exception):
            self._wake.destroy()
