"""The control loop with a scripted robot: it waits for the robot's subscription, and ends with the
robot's reason when a set-point is refused (not as a stuck robot seconds later)."""

import time

import numpy as np
import pytest

from controller_testing import PERIOD, limits
from sarathi_control.motion_controller import control_loop
from sarathi_control.motion_controller.control_loop import Job, run
from sarathi_control.motion_controller.interface import RobotSample
from sarathi_core.framework.errors import ErrorCode

DOF = 2
JOINTS = ("j1", "j2")


class ScriptedRobot:
    """A LoopIO whose robot moves toward its last PTP target at 1 rad/s, sampled when asked."""

    def __init__(self, listening: bool = True, refuse_after: int | None = None) -> None:
        self.position = np.zeros(DOF)
        self.target = self.position.copy()
        self.listening = listening
        self.refuse_after = refuse_after
        self.commands = 0
        self._control: list[tuple] = []
        self._last_s = time.monotonic()

    def sample(self):
        now = time.monotonic()
        step = np.clip(self.target - self.position, -(now - self._last_s), now - self._last_s)
        self.position, self._last_s = self.position + step, now
        return RobotSample(self.position.copy(), np.zeros(0), now, None), 0.0, ""

    def robot_listening(self) -> bool:
        return self.listening

    def command(self, set_point, stream, sequence) -> None:
        assert not stream and sequence == self.commands + 1
        self.commands += 1
        if self.refuse_after is not None and self.commands > self.refuse_after:
            self._control.append(
                (
                    "abort",
                    ErrorCode.JOINT_LIMITS_VIOLATED,
                    "the robot refused a set-point: a1 beyond its limit",
                    "keep inside the limits",
                )
            )
            return
        self.target = np.asarray(set_point.positions, float)

    def tracking(self, job, step, sample) -> None:
        pass

    def feedback(self, step, sample) -> None:
        pass

    def control(self):
        messages, self._control = self._control, []
        return messages


def job(goal) -> Job:
    return Job(
        goal_id="g",
        plugin="time_invariant",
        parameters={
            "sample_spacing_rad": 0.05,
            "approach_rad": 0.02,
            "smoothness": 1.0,
            "corner_approach_rad": 0.005,
            "rest_speed_rad_s": 0.01,
            "gripper_tolerance_rad": 0.02,
            "stuck_time_s": 2.0,
        },
        limits=limits(DOF),
        position_tolerance=0.005,
        control_period_s=PERIOD,
        link_timeout_s=0.5,
        timeout_s=20.0,
        realtime_priority=0,
        tracking_every=10,
        joint_names=JOINTS,
        robot_joints=JOINTS,
        waypoints=np.array([np.zeros(DOF), goal]),
    )


def test_a_followed_path_ends_at_its_goal():
    robot = ScriptedRobot()
    outcome = run(job([0.2, -0.1]), robot)
    assert outcome.code == ErrorCode.SUCCESS, outcome.message
    assert np.max(np.abs(np.array(outcome.final_position) - [0.2, -0.1])) <= 0.005
    assert robot.commands >= 4  # 0.2 rad in set-points 0.05 rad apart


def test_without_a_robot_subscription_nothing_is_sent_and_the_error_says_why(monkeypatch):
    monkeypatch.setattr(control_loop, "_MATCH_TIMEOUT_S", 0.2)
    robot = ScriptedRobot(listening=False)
    outcome = run(job([0.2, -0.1]), robot)
    assert outcome.code == ErrorCode.COMMUNICATION_LOST and "/sarathi/robot/command" in outcome.message
    assert "status robot" in outcome.hint and robot.commands == 0


def test_a_late_subscription_is_waited_for():
    robot = ScriptedRobot(listening=False)
    import threading

    threading.Timer(0.3, lambda: setattr(robot, "listening", True)).start()
    began = time.monotonic()
    outcome = run(job([0.1, 0.0]), robot)
    assert outcome.code == ErrorCode.SUCCESS, outcome.message
    assert time.monotonic() - began >= 0.3


@pytest.mark.parametrize("refuse_after", [0, 2])
def test_a_refused_set_point_ends_the_motion_with_the_robots_reason(refuse_after):
    robot = ScriptedRobot(refuse_after=refuse_after)
    began = time.monotonic()
    outcome = run(job([0.3, 0.0]), robot)
    assert outcome.code == ErrorCode.JOINT_LIMITS_VIOLATED
    assert outcome.message.startswith("the robot refused a set-point") and outcome.hint == "keep inside the limits"
    assert robot.commands == refuse_after + 1  # nothing sent after the refusal
    assert time.monotonic() - began < 1.5  # not the stuck check's 2 s


def test_the_estimate_is_fed_only_while_it_estimates_the_newest_measurement():
    from sarathi_control.motion_controller.control_loop import Feedback, feedback

    state = Feedback(["j1", "j2"], np.array([0.5, 0.0]), None, received_s=100.0, stamp_s=10.0)
    current = Feedback(["j1", "j2"], np.array([0.49, 0.0]), np.array([0.1, 0.0]), received_s=100.0, stamp_s=9.99)
    behind = Feedback(["j1", "j2"], np.array([0.2, 0.0]), np.array([0.1, 0.0]), received_s=100.001, stamp_s=9.5)
    other = Feedback(["j1"], np.array([0.49]), np.array([0.1]), received_s=100.0, stamp_s=10.0)
    assert feedback(state, current, "estimate") is current
    assert feedback(state, behind, "estimate") is state  # received just now, but of 0.5 s ago
    assert feedback(state, other, "estimate") is state
    assert feedback(state, current, "joint_states") is state
    assert feedback(None, current, "estimate") is None and feedback(state, None, "estimate") is state


def test_only_the_robots_own_refusals_during_the_motion_end_it():
    import threading

    from sarathi_control.motion_controller.loop_process import _RosIO
    from sarathi_msgs.msg import Event

    io = object.__new__(_RosIO)  # its input side only: no rclpy context
    io._lock, io._refusals, io._since_s = threading.Lock(), [], 5.0

    def event(severity, source="/sarathi/robot", kind="command_rejected", sec=6, code=ErrorCode.JOINT_LIMITS_VIOLATED):
        msg = Event(source=source, severity=severity, type=kind)
        msg.header.stamp.sec = sec
        msg.error.val, msg.error.message, msg.error.hint = int(code), "step of a1 too large", "stream smoothly"
        return msg

    io._on_event(event(Event.WARN, code=ErrorCode.FAILURE))  # dropped after a stop: not the reason
    io._on_event(event(Event.ERROR, source="/sarathi/sequencer"))
    io._on_event(event(Event.ERROR, kind="link_lost"))
    io._on_event(event(Event.ERROR, sec=4))  # before this motion began
    assert io._refusals == []
    io._on_event(event(Event.ERROR))
    io._on_event(event(Event.ERROR, code=ErrorCode.BUSY))  # the first refusal is the reason
    assert io._refusals == [
        (
            "abort",
            ErrorCode.JOINT_LIMITS_VIOLATED,
            "the robot refused a set-point: step of a1 too large",
            "stream smoothly",
        )
    ]
