"""The parameter estimator node in-process: /robot_description and /joint_states (torques from Pinocchio
for a known payload) in, /sarathi/payload_estimate out, bad samples counted, ~/estimate_payload's
answers and reasons, ~/reset, payload_link checked against the robot."""

from __future__ import annotations

import math
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from sarathi_core.component import SLOW_JOINT_STATES_TOPIC
from sarathi_core.parameter_estimator.node import ParameterEstimator
from sarathi_msgs.msg import PayloadEstimate
from sarathi_robot_kuka.description import JOINT_NAMES, urdf_path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "parameter_estimator"))
from test_payload import COM_M, MASS_KG, PERIOD_S, Robot, poses  # noqa: E402

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture
def graph(tmp_path, monkeypatch):
    """An active parameter estimator and a test node, spinning."""
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    context = rclpy.Context()
    rclpy.init(context=context)
    node = ParameterEstimator(
        context=context,
        parameter_overrides=[
            Parameter("publish_rate_hz", value=5.0),
            Parameter("window_s", value=20.0),
            Parameter("min_samples", value=50),
        ],
    )
    node.trigger_configure()
    node.trigger_activate()
    peer = rclpy.create_node("parameter_estimator_test", context=context)
    received: list[PayloadEstimate] = []
    peer.create_subscription(PayloadEstimate, "/sarathi/payload_estimate", received.append, 10)
    states = peer.create_publisher(JointState, SLOW_JOINT_STATES_TOPIC, 100)
    description = peer.create_publisher(String, "/robot_description", LATCHED)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(peer)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    deadline = time.monotonic() + 5.0
    while states.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.02)
    yield node, peer, states, description, received
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    peer.destroy_node()
    rclpy.try_shutdown(context=context)
    thread.join(timeout=2.0)


def call(peer, name: str) -> Trigger.Response:
    client = peer.create_client(Trigger, name)
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    deadline = time.monotonic() + 5.0
    while not future.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert future.done(), f"{name} did not answer"
    return future.result()


def state(t_s: float, q, tau, names=JOINT_NAMES) -> JointState:
    msg = JointState(name=list(names), position=[float(v) for v in q], effort=[float(v) for v in tau])
    msg.header.stamp.sec = int(t_s)
    msg.header.stamp.nanosec = int(round((t_s % 1.0) * 1e9))
    return msg


def send_rest(states, robot: Robot, pose: np.ndarray, t_s: float, seconds: float) -> float:
    """Publish `seconds` of rest at `pose` (stamps 4 ms apart, sent faster than real time)."""
    tau = list(robot.torques(pose)) + [0.0] * 7
    for _ in range(int(seconds / PERIOD_S)):
        t_s += PERIOD_S
        states.publish(state(t_s, pose, tau))
        time.sleep(0.0005)
    return t_s


def wait_until(condition, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert condition()


def test_estimates_from_joint_states_with_reasons_when_there_is_none(graph):
    node, peer, states, description, received = graph
    answer = call(peer, "/sarathi/parameter_estimator/estimate_payload")
    assert not answer.success and "no robot yet" in answer.message and "hint:" in answer.message

    description.publish(String(data=urdf_path().read_text()))
    wait_until(lambda: "robot" in node.state.values)
    answer = call(peer, "/sarathi/parameter_estimator/estimate_payload")
    assert not answer.success and "no joint states" in answer.message

    robot = Robot()
    home = np.array([0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0] + [0.0] * 7)
    t = send_rest(states, robot, home, 100.0, 0.8)
    wait_until(lambda: received)
    first = received[-1]
    assert first.link == first.header.frame_id == "flange" and first.poses == 1
    assert first.mass == pytest.approx(MASS_KG, rel=0.01)
    assert list(first.com_observable) == [False, True, True] and math.isnan(first.com[0])
    answer = call(peer, "/sarathi/parameter_estimator/estimate_payload")
    assert answer.success and "x not observable" in answer.message

    tau = list(robot.torques(home)) + [0.0] * 7
    count = len(received)
    for bad in (
        state(t + 0.001, [math.nan] + list(home[1:]), tau),  # NaN
        state(t + 0.001, home, []),  # no efforts
        state(t + 0.001, home, tau, ("elbow",) + JOINT_NAMES[1:]),
    ):  # another robot
        states.publish(bad)
    for pose in poses(2, seed=6):  # two more poses (the jumps between them are not at rest)
        t = send_rest(states, robot, pose, t, 0.8)
    stamp = lambda msg: msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec  # noqa: E731
    wait_until(lambda: abs(stamp(received[-1]) - t) < 1e-6)  # stamped by the newest sample
    last = received[-1]
    assert last.poses == 3 and last.mass == pytest.approx(MASS_KG, rel=0.01) and all(last.com_observable)
    assert np.max(np.abs(np.array(last.com) - COM_M)) < 0.003
    assert last.mass_std < 0.01 and last.residual_rms < 0.01
    assert sum(m.samples_dropped for m in received[count:]) == 3  # each counted once
    answer = call(peer, "/sarathi/parameter_estimator/estimate_payload")
    assert answer.success and "3 samples dropped" in answer.message, answer.message

    assert call(peer, "/sarathi/parameter_estimator/reset").success
    answer = call(peer, "/sarathi/parameter_estimator/estimate_payload")
    assert not answer.success and "no joint states" in answer.message


def test_payload_link_is_checked_against_the_robot(graph):
    node, _, _, description, _ = graph
    description.publish(String(data=urdf_path().read_text()))
    wait_until(lambda: "robot" in node.state.values)
    refused = node.set_parameters([Parameter("payload_link", value="gripper")])[0]
    assert not refused.successful and "no link 'gripper'" in refused.reason
    assert node.set_parameters([Parameter("payload_link", value="sdh_palm")])[0].successful
    assert "payload on sdh_palm" in node.state.values["robot"]
    assert node.lifecycle_state[1] == "active"
