"""The command processor's queue and its choice of what is left to plan after a stop."""

import threading
import time

import numpy as np
import pytest

from sarathi_core.command_processor.pipeline import GoalQueue, Timing, remaining_key_points
from sarathi_core.framework.errors import ErrorCode, SarathiError


def test_without_a_queue_a_second_goal_is_refused_with_a_hint():
    queue = GoalQueue(0)
    queue.enter("a" * 8, lambda: False)
    with pytest.raises(SarathiError) as caught:
        queue.enter("b" * 8, lambda: False)
    assert caught.value.code == ErrorCode.BUSY and "queue_size" in caught.value.hint
    queue.leave("a" * 8)
    queue.enter("c" * 8, lambda: False)  # free again


def test_queued_goals_run_in_order_and_a_cancelled_one_leaves_the_queue():
    queue = GoalQueue(2)
    queue.enter("first", lambda: False)
    order, cancel_second = [], threading.Event()

    def wait(goal_id, cancelled):
        try:
            queue.enter(goal_id, cancelled)
            order.append(goal_id)
            queue.leave(goal_id)
        except SarathiError as exc:
            order.append(f"{goal_id}:{exc.code.name}")

    second = threading.Thread(target=wait, args=("second", cancel_second.is_set))
    third = threading.Thread(target=wait, args=("third", lambda: False))
    second.start()
    time.sleep(0.05)
    third.start()
    time.sleep(0.05)
    assert queue.waiting == 2
    with pytest.raises(SarathiError):  # the queue is full
        queue.enter("fourth", lambda: False)
    cancel_second.set()
    time.sleep(0.3)
    queue.leave("first")
    second.join(2.0)
    third.join(2.0)
    assert order == ["second:CANCELLED", "third"]


def test_what_is_left_after_a_stop():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])
    key_point_indices = [2, 4]  # key point 0 at path[2], the destination at path[4]
    assert remaining_key_points(path, key_point_indices, np.array([0.5, 0.0])) == [0, 1]
    assert remaining_key_points(path, key_point_indices, np.array([1.5, 1.0])) == [1]
    assert remaining_key_points(path, key_point_indices, np.array([2.0, 2.0])) == [1]  # the destination stays


def test_a_timing_is_asked_once_however_often_it_is_started_and_even_if_it_never_was():
    asked = []

    def ask():
        asked.append(threading.current_thread().name)
        time.sleep(0.05)
        return "trajectory"

    timing = Timing(ask)
    for _ in range(5):  # every feedback of the motion starts it
        timing.start()
    assert timing.join(5.0) == "trajectory" and asked == ["command_processor-timing"]
    assert timing.seconds >= 0.05 and timing.error is None

    never_started = Timing(ask)  # the motion ended before its first feedback
    assert never_started.join(5.0) == "trajectory" and len(asked) == 2

    def fail():
        raise RuntimeError("generator down")

    failing = Timing(fail)
    failing.start()
    assert failing.join(5.0) is None and isinstance(failing.error, RuntimeError)
    assert Timing(lambda: "now").run() == "now"  # on the caller's thread
