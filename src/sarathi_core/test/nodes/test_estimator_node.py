"""The estimator node with its default `kalman` plugin, in-process: /joint_states in,
/sarathi/joint_estimate out, bad input counted and survived, ~/reset, live parameters."""

from __future__ import annotations

import math
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_core.estimator.node import Estimator
from sarathi_msgs.msg import JointEstimate

NAMES = ["a1", "a2", "a3"]


@pytest.fixture
def graph(tmp_path, monkeypatch):
    """An active estimator, a test node publishing /joint_states and recording estimates, spinning."""
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    context = rclpy.Context()
    rclpy.init(context=context)
    estimator = Estimator(context=context, parameter_overrides=[Parameter("kalman.measurement_noise_rad", value=0.001)])
    estimator.trigger_configure()
    estimator.trigger_activate()
    peer = rclpy.create_node("estimator_test", context=context)
    received: list[JointEstimate] = []
    peer.create_subscription(JointEstimate, "/sarathi/joint_estimate", received.append, 100)
    publisher = peer.create_publisher(JointState, "/joint_states", 100)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(peer)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    deadline = time.monotonic() + 5.0
    while (
        publisher.get_subscription_count() < 1 or estimator.count_subscribers("/sarathi/joint_estimate") < 1
    ) and time.monotonic() < deadline:
        time.sleep(0.02)
    yield estimator, peer, publisher, received
    executor.shutdown(timeout_sec=1.0)
    estimator.destroy_node()
    peer.destroy_node()
    rclpy.try_shutdown(context=context)
    thread.join(timeout=2.0)


def state(stamp_s: float, positions, names=NAMES) -> JointState:
    msg = JointState(name=list(names), position=[float(p) for p in positions])
    msg.header.stamp.sec = int(stamp_s)
    msg.header.stamp.nanosec = int(round((stamp_s % 1.0) * 1e9))
    msg.header.frame_id = "base_link"
    return msg


def wait_for(received: list, count: int, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while len(received) < count and time.monotonic() < deadline:
        time.sleep(0.01)
    assert len(received) >= count, f"{len(received)} of {count} estimates arrived"


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_estimates_follow_the_stream_and_bad_samples_are_counted_not_fatal(graph):
    estimator, _, publisher, received = graph
    assert estimator.param("plugin") == "kalman" and estimator.param("kalman.measurement_noise_rad") == 0.001
    t0 = 100.0
    for k in range(20):  # a ramp of 0.5 rad/s
        publisher.publish(state(t0 + 0.004 * k, [0.5 * 0.004 * k, 1.0, -1.0]))
        time.sleep(0.002)
    wait_for(received, 20)
    last = received[-1]
    assert last.estimator == "kalman" and list(last.name) == NAMES and last.header.frame_id == "base_link"
    assert stamp_s(last) == pytest.approx(t0 + 0.004 * 19, abs=1e-6)  # the header's stamp, not ours
    assert abs(last.velocity[0] - 0.5) < 0.2 and abs(last.velocity[1]) < 0.2
    assert all(0.0 < v < 1e-6 for v in last.position_variance)
    assert all(r.samples_dropped == 0 for r in received)

    bad = [
        state(t0 + 0.1, [math.nan, 1.0, -1.0]),  # NaN
        state(t0 + 0.1, [0.0, 1.0]),  # wrong length
        state(t0 + 0.004 * 10, [0.0, 1.0, -1.0]),  # older than the last
        state(t0 + 0.004 * 19, [0.0, 1.0, -1.0]),
    ]  # duplicate stamp
    for msg in bad:
        publisher.publish(msg)
    publisher.publish(state(t0 + 0.004 * 20, [0.04, 1.0, -1.0]))
    wait_for(received, 21)
    time.sleep(0.2)
    assert len(received) == 21  # none of the bad ones gave an estimate
    assert received[-1].samples_dropped == len(bad)
    assert estimator.lifecycle_state[1] == "active"


def test_a_zero_stamp_is_replaced_by_the_time_of_receipt(graph):
    estimator, _, publisher, received = graph
    publisher.publish(JointState(name=NAMES, position=[0.0, 0.0, 0.0]))
    wait_for(received, 1)
    now = estimator.get_clock().now().nanoseconds * 1e-9
    assert 0.0 <= now - stamp_s(received[0]) < 2.0


def test_reset_restarts_from_the_next_sample_and_parameters_apply_live(graph):
    estimator, peer, publisher, received = graph
    for k in range(10):
        publisher.publish(state(50.0 + 0.004 * k, [0.1, 0.2, 0.3]))
        time.sleep(0.002)
    wait_for(received, 10)
    settled = received[-1].position_variance[0]

    client = peer.create_client(Trigger, "/sarathi/estimator/reset")
    assert client.wait_for_service(timeout_sec=5.0)
    done = threading.Event()
    future = client.call_async(Trigger.Request())
    future.add_done_callback(lambda _f: done.set())
    assert done.wait(5.0) and future.result().success, future.result()
    publisher.publish(state(50.04, [0.5, 0.5, 0.5]))
    wait_for(received, 11)
    restarted = received[-1]
    assert list(restarted.position) == [0.5, 0.5, 0.5] and list(restarted.velocity) == [0.0, 0.0, 0.0]
    assert restarted.velocity_variance[0] > 1.0  # nothing known of the velocity yet

    refused = estimator.set_parameters([Parameter("kalman.measurement_noise_rad", value=-1.0)])[0]
    assert not refused.successful and "range" in refused.reason
    assert estimator.set_parameters([Parameter("kalman.measurement_noise_rad", value=0.01)])[0].successful
    assert estimator.plugin.filter.options.measurement_noise_rad == 0.01
    for k in range(1, 40):
        publisher.publish(state(50.04 + 0.004 * k, [0.5, 0.5, 0.5]))
        time.sleep(0.002)
    wait_for(received, 50)
    assert received[-1].position_variance[0] > 10 * settled  # the noisier sensor is trusted less
