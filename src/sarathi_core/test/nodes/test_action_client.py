"""Sarathi's ActionClient keeps a goal's response that arrives before rclpy has filed the request."""

import threading
import time

import pytest
import rclpy
import rclpy.action
from rclpy.action import ActionServer
from rclpy.executors import SingleThreadedExecutor

from sarathi_core.ros.actions import ActionClient
from sarathi_msgs.action import PlanPath


class SlowToFile:
    """Stands in for the client's C handle: after sending a goal request it holds the sending thread
    (as a busy executor taking the GIL does) long enough for the server's answer to come back."""

    def __init__(self, handle) -> None:
        self._handle = handle

    def send_goal_request(self, request):
        sequence = self._handle.send_goal_request(request)
        time.sleep(0.3)
        return sequence

    def __getattr__(self, name):
        return getattr(self._handle, name)


@pytest.fixture
def graph():
    context = rclpy.Context()
    rclpy.init(context=context)
    server_node = rclpy.create_node("race_server", context=context)
    client_node = rclpy.create_node("race_client", context=context)
    server = ActionServer(server_node, PlanPath, "/race", lambda handle: (handle.succeed(), PlanPath.Result())[1])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(server_node)
    executor.add_node(client_node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    yield client_node
    executor.shutdown(timeout_sec=1.0)
    server.destroy()
    server_node.destroy_node()
    client_node.destroy_node()
    rclpy.try_shutdown(context=context)
    spinner.join(timeout=2.0)


def accepted_within(client, timeout_s: float) -> bool:
    assert client.wait_for_server(timeout_sec=5.0)
    time.sleep(0.3)  # the server sees us too
    client._client_handle = SlowToFile(client._client_handle)
    done = threading.Event()
    client.send_goal_async(PlanPath.Goal()).add_done_callback(lambda _f: done.set())
    return done.wait(timeout_s)


def test_a_response_that_comes_before_the_request_is_filed_is_kept(graph):
    assert accepted_within(ActionClient(graph, PlanPath, "/race"), 3.0)


def test_rclpys_own_client_drops_it(graph):
    # the defect ours works around: if rclpy fixes it, this fails and the subclass can go
    assert not accepted_within(rclpy.action.ActionClient(graph, PlanPath, "/race"), 3.0)
