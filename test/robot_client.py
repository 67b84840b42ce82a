"""A small rclpy client for system tests: actions, services and topic recording."""

from __future__ import annotations

import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

from sarathi_core.ros.actions import ActionClient


class Client:
    """Owns a context, a node and a spinning executor; call close() (or use the fixture)."""

    def __init__(self, name: str = "system_test") -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self._clients: dict = {}
        self.executor = SingleThreadedExecutor(context=self.context)  # far less overhead per callback
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.thread.join(timeout=2.0)  # the spin has ended before the node goes
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def _client(self, kind, srv_type, name: str):
        """One client per (type, name), kept: a fresh client's first answer can be lost while DDS
        matches the server's writer to it (the server saw the request, the reply had nowhere to go)."""
        key = (kind, srv_type, name)
        if key not in self._clients:
            client = (
                ActionClient(self.node, srv_type, name) if kind == "action" else self.node.create_client(srv_type, name)
            )
            ready = (
                client.wait_for_server(timeout_sec=10.0)
                if kind == "action"
                else client.wait_for_service(timeout_sec=10.0)
            )
            assert ready, f"{name} not available"
            time.sleep(0.3)  # let the server discover us too
            self._clients[key] = client
        return self._clients[key]

    def action_client(self, action_type, name: str):
        """The kept ActionClient of action `name`, its server found (for timing a goal's acceptance)."""
        return self._client("action", action_type, name)

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        client = self._client("service", srv_type, name)
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        assert done.wait(timeout), f"{name} did not answer"
        return future.result()

    def send_goal(self, action_type, name: str, goal, timeout: float = 60.0, feedback=None):
        """(accepted, result response) of one goal, waiting for its result."""
        client = self._client("action", action_type, name)
        done = threading.Event()
        holder = {}

        def on_goal(future):
            handle = future.result()
            holder["accepted"] = handle.accepted
            holder["handle"] = handle
            handle.get_result_async().add_done_callback(lambda f: (holder.update(result=f.result()), done.set()))

        client.send_goal_async(goal, feedback_callback=feedback).add_done_callback(on_goal)
        assert done.wait(timeout), f"{name} gave no result within {timeout} s"
        return holder["accepted"], holder["result"]

    def start_goal(self, action_type, name: str, goal, timeout: float = 10.0):
        """The handle of a goal once the server has it; `result(handle)` waits for its result."""
        client = self._client("action", action_type, name)
        done, holder = threading.Event(), {}
        client.send_goal_async(goal).add_done_callback(lambda f: (holder.update(handle=f.result()), done.set()))
        assert done.wait(timeout), f"{name} did not take the goal within {timeout} s"
        return holder["handle"]

    @staticmethod
    def result(handle, timeout: float = 60.0):
        done, holder = threading.Event(), {}
        handle.get_result_async().add_done_callback(lambda f: (holder.update(result=f.result()), done.set()))
        assert done.wait(timeout), f"no result within {timeout} s"
        return holder["result"].result

    def cancel(self, handle, timeout: float = 10.0) -> None:
        done = threading.Event()
        handle.cancel_goal_async().add_done_callback(lambda _f: done.set())
        assert done.wait(timeout), "the cancel request was not answered"

    def record(self, msg_type, topic: str, qos=10) -> list:
        """Messages of `topic` from now on, with our receive time: list of (t_s, msg)."""
        samples: list = []
        self.node.create_subscription(msg_type, topic, lambda m: samples.append((time.monotonic(), m)), qos)
        return samples
