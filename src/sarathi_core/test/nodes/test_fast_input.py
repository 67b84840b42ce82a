"""FastInput's wait-set loop: every message in order, raw and with-info callbacks, a failing callback,
subscriptions added while it waits, and a clean close."""

import logging
import time

import pytest
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32

from sarathi_core.ros.fast_input import FastInput

RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)


class Logger:
    """What FastInput logs (rclpy's logger signature: throttle_duration_sec)."""

    def __init__(self) -> None:
        self.errors: list[str] = []

    def error(self, text: str, **_kwargs) -> None:
        self.errors.append(text)

    def warning(self, text: str, **_kwargs) -> None:
        logging.getLogger("fast_input").warning(text)


def until(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return condition()


def wait_matched(publisher, count: int = 1) -> None:
    assert until(lambda: publisher.get_subscription_count() >= count), "the subscription was never matched"


@pytest.fixture
def rig(context):
    """(a publishing node, a FastInput, its logger), both closed after the test."""
    logger = Logger()
    source = rclpy.create_node("fast_input_source", context=context)
    fast = FastInput(context, "/fast_input_test", "input", logger)
    yield source, fast, logger
    fast.close()
    source.destroy_node()


def test_every_message_arrives_in_order_in_every_callback_form(rig):
    source, fast, logger = rig
    publisher = source.create_publisher(Int32, "/fast_input_test", RELIABLE)
    plain, raw, with_info = [], [], []
    fast.subscribe(Int32, "/fast_input_test", lambda msg: plain.append(msg.data), RELIABLE)
    fast.node.create_subscription(Int32, "/fast_input_test", lambda data: raw.append(data), RELIABLE, raw=True)
    fast.node.create_subscription(
        Int32, "/fast_input_test", lambda msg, info: with_info.append((msg.data, info)), RELIABLE
    )
    wait_matched(publisher, 3)
    for k in range(150):
        publisher.publish(Int32(data=k))
    assert until(lambda: len(plain) == len(raw) == len(with_info) == 150), (len(plain), len(raw), len(with_info))
    assert plain == list(range(150))
    assert all(isinstance(data, bytes) for data in raw)
    assert [d for d, _ in with_info] == list(range(150))
    assert all(info["received_timestamp"] >= info["source_timestamp"] > 0 for _, info in with_info)
    assert logger.errors == []
    fast.close()
    assert not fast.thread.is_alive()
    fast.close()  # idempotent


def test_a_failing_callback_is_logged_and_the_input_goes_on(rig):
    source, fast, logger = rig
    publisher = source.create_publisher(Int32, "/fast_input_fails", RELIABLE)
    got = []

    def callback(msg) -> None:
        if msg.data == 3:
            raise ValueError("three is refused")
        got.append(msg.data)

    fast.subscribe(Int32, "/fast_input_fails", callback, RELIABLE)
    wait_matched(publisher)
    for k in range(6):
        publisher.publish(Int32(data=k))
    assert until(lambda: len(got) == 5)
    assert got == [0, 1, 2, 4, 5]
    assert len(logger.errors) == 1 and "three is refused" in logger.errors[0]


def test_a_subscription_added_later_is_taken_while_the_first_keeps_going(context):
    source = rclpy.create_node("fast_input_source", context=context)
    first_pub = source.create_publisher(Int32, "/fast_input_first", RELIABLE)
    second_pub = source.create_publisher(Int32, "/fast_input_second", RELIABLE)
    fast = FastInput(context, "/fast_input_later", "input", Logger())
    try:
        first, second = [], []
        fast.subscribe(Int32, "/fast_input_first", lambda msg: first.append(msg.data), RELIABLE)
        wait_matched(first_pub)
        first_pub.publish(Int32(data=1))
        assert until(lambda: first == [1])
        subscription = fast.subscribe(Int32, "/fast_input_second", lambda msg: second.append(msg.data), RELIABLE)
        wait_matched(second_pub)
        second_pub.publish(Int32(data=2))
        first_pub.publish(Int32(data=3))
        assert until(lambda: second == [2] and first == [1, 3])
        fast.node.destroy_subscription(subscription)  # gone while the loop waits on it
        second_pub.publish(Int32(data=4))
        first_pub.publish(Int32(data=5))
        assert until(lambda: first == [1, 3, 5])
        assert second == [2]
    finally:
        fast.close()
        source.destroy_node()


def test_close_ends_the_loop_at_once_and_a_shut_down_context_ends_it_too(context):
    fast = FastInput(context, "/fast_input_close", "input", Logger())
    began = time.monotonic()
    fast.close()
    assert not fast.thread.is_alive() and time.monotonic() - began < 1.0
    other = rclpy.Context()
    rclpy.init(context=other)
    orphan = FastInput(other, "/fast_input_close", "orphan", Logger())
    rclpy.try_shutdown(context=other)
    orphan.thread.join(timeout=2.0)
    assert not orphan.thread.is_alive()
    orphan.close()


def test_a_paused_subscription_takes_nothing_and_resumes_with_what_is_sent_after(rig):
    source, fast, logger = rig
    publisher = source.create_publisher(Int32, "/fast_input_pause", RELIABLE)
    got = []
    subscription = fast.subscribe(Int32, "/fast_input_pause", lambda msg: got.append(msg.data), RELIABLE)
    wait_matched(publisher)
    publisher.publish(Int32(data=1))
    assert until(lambda: got == [1])
    fast.pause(subscription)
    time.sleep(0.3)  # the loop has seen the pause
    for k in range(2, 6):
        publisher.publish(Int32(data=k))
    time.sleep(0.3)
    assert got == [1]  # nothing taken while paused
    fast.resume(subscription)
    time.sleep(0.3)  # what queued meanwhile is dropped
    publisher.publish(Int32(data=9))
    assert until(lambda: got == [1, 9]), got
