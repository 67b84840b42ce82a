"""The public interface answers through its error codes: NOT_AVAILABLE, NOT_READY, with hints."""

from __future__ import annotations

import threading

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from sarathi_core.ros.actions import ActionClient
from sarathi_msgs.action import MoveTo, PlanPath
from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import GetStatus, SetScene

pytestmark = pytest.mark.system

CONFIG = """
components:
  event_processor:
  path_planner:
  command_processor:
"""


@pytest.fixture
def client_node():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("interface_test", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    thread.join(timeout=2.0)


def call(node, srv_type, name, request):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=10.0), f"{name} not available"
    future = client.call_async(request)
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    assert done.wait(10.0), f"{name} did not answer"
    return future.result()


def send_goal(node, action_type, name, goal):
    client = ActionClient(node, action_type, name)
    assert client.wait_for_server(timeout_sec=10.0), f"{name} not available"
    done = threading.Event()
    holder = {}

    def on_goal(future):
        handle = future.result()
        holder["accepted"] = handle.accepted
        result_future = handle.get_result_async()
        result_future.add_done_callback(lambda f: (holder.update(result=f.result()), done.set()))

    client.send_goal_async(goal).add_done_callback(on_goal)
    assert done.wait(10.0), f"{name} gave no result"
    return holder


def test_a_move_to_without_a_destination_gets_a_specific_error_and_no_fake_result(system, client_node):
    up = system(CONFIG)
    move = send_goal(client_node, MoveTo, "/sarathi/move_to", MoveTo.Goal())
    assert move["accepted"]
    error = move["result"].result.error_code
    assert error.val == ErrorCode.INVALID_REQUEST and "key point" in error.message and "destination" in error.hint
    assert move["result"].result.planned_path.points == []  # no fake path
    del up


def test_a_request_the_real_planner_cannot_serve_gets_a_specific_error(system, client_node):
    up = system(CONFIG)
    plan = send_goal(client_node, PlanPath, "/sarathi/plan_path", PlanPath.Goal())
    error = plan["result"].result.error_code
    assert error.val == ErrorCode.INVALID_REQUEST and "key point" in error.message and error.hint
    assert plan["result"].result.path.points == []
    scene = call(client_node, SetScene, "/sarathi/set_scene", SetScene.Request(file_path="/nonexistent/scene.yaml"))
    assert scene.error_code.val == ErrorCode.INVALID_SCENE and "/nonexistent/scene.yaml" in scene.error_code.message
    del up


def test_an_inactive_component_answers_not_ready_and_says_how_to_fix_it(system, client_node):
    up = system(CONFIG)
    assert up.cli("lifecycle", "path_planner", "deactivate").returncode == 0
    scene = call(client_node, SetScene, "/sarathi/set_scene", SetScene.Request())
    assert scene.error_code.val == ErrorCode.NOT_READY
    assert "inactive" in scene.error_code.message
    assert "./sarathi lifecycle path_planner activate" in scene.error_code.hint
    status = call(client_node, GetStatus, "/sarathi/get_status", GetStatus.Request(max_events=50))
    names = {c.name: c.lifecycle_state.label for c in status.components}
    assert names["path_planner"] == "inactive" and names["command_processor"] == "active"
    assert any(e.type == "plugin_loaded" for e in status.events)
