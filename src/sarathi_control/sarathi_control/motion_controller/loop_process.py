"""The motion controller's control loop in a process of its own.

`LoopProcess` (in the component) starts the process once, hands it one `Job` per
motion over a pipe, forwards control messages (speed, abort, stop, parameter
changes) and receives feedback and the `Outcome`. The process (`main`) has its own
rclpy context with one plain node, ``/sarathi/motion_controller/loop``: it reads
``/joint_states``, ``/sarathi/joint_estimate`` (only while a motion runs), the
robot's status and its refusals of set-points (``command_rejected`` on
``/sarathi/events``, which end the motion with the robot's reason) on an input thread
(`FastInput`), and publishes the set-points on ``/sarathi/robot/command`` and
``/sarathi/tracking`` from the loop's thread. It dies with the component's process.
"""

from __future__ import annotations

import gc
import multiprocessing
import sys
import threading
import time
from typing import Any

from sarathi_control.motion_controller.control_loop import (
    Feedback,
    Job,
    Outcome,
    active_sample,
    feedback,
    plugin_class,
    run,
    stamp_s,
)
from sarathi_control.motion_controller.interface import ControlStep, RobotSample, SetPoint
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.ros.fast_input import FastInput

#: the input thread runs just below the loop, so that it too is not preempted while it holds the GIL
_INPUT_PRIORITY_BELOW_LOOP = 1


class LoopProcess:
    """The component's side of the loop's process (one motion at a time)."""

    def __init__(self, state_source: str) -> None:
        context = multiprocessing.get_context("spawn")  # never fork a process with rclpy threads
        self._conn, child = context.Pipe()
        self._send_lock = threading.Lock()
        self.process = context.Process(
            target=main, args=(child, state_source), name="sarathi-control-loop", daemon=True
        )
        self.process.start()
        child.close()

    def alive(self) -> bool:
        return self.process.is_alive()

    def send(self, message: tuple) -> None:
        with self._send_lock:
            self._conn.send(message)

    def run(self, job: Job, on_feedback, should_stop, timeout_s: float) -> Outcome:
        """Run `job`; `on_feedback(progress, index, tracking_error, actual)` as it goes; `should_stop()`
        polled every 50 ms sends a stop. Raises CONTROL_FAILED if the process dies."""
        self.send(("run", job))
        stopped, deadline = False, time.monotonic() + timeout_s
        while True:
            if not self._conn.poll(0.05):
                if not self.process.is_alive():
                    raise SarathiError(
                        "the control loop's process died",
                        code=ErrorCode.CONTROL_FAILED,
                        hint="see the motion controller's log; the next motion starts a new one",
                    )
                if not stopped and should_stop():
                    self.send(("stop",))
                    stopped = True
                if time.monotonic() > deadline:
                    self.send(("stop",))
                    raise SarathiError(
                        "the control loop did not end in time", code=ErrorCode.TIMEOUT, hint="raise timeout_s"
                    )
                continue
            message = self._conn.recv()
            if message[0] == "feedback":
                on_feedback(*message[1:])
            elif message[0] == "done":
                return message[1]

    def close(self) -> None:
        try:
            self.send(("quit",))
        except (OSError, EOFError, BrokenPipeError):
            pass
        self.process.join(timeout=2.0)
        if self.process.is_alive():
            self.process.kill()
        self._conn.close()


class _RosIO:
    """The loop's rclpy side: inputs kept by the input thread, outputs published from the loop."""

    def __init__(self, conn: Any, state_source: str) -> None:
        import rclpy
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState

        from sarathi_msgs.msg import ComponentStatus, Event, JointCommand, JointEstimate, Tracking

        self._conn, self._state_source = conn, state_source
        self._JointCommand, self._Tracking = JointCommand, Tracking
        self.context = rclpy.Context()
        rclpy.init(context=self.context, args=[])
        self._lock = threading.Lock()
        self._state = self._estimate = None
        self._robot_error = ""
        self._refusals: list[tuple] = []  # ("abort", ...) of the robot's refusals during this motion
        self._since_s = 0.0  # ROS time the current motion began, s
        self._input = FastInput(
            self.context,
            "/sarathi/motion_controller",
            "loop",
            rclpy.logging.get_logger("sarathi.motion_controller.loop"),
        )
        self.node = self._input.node
        # the two 250 Hz streams are taken only while a motion runs (idle, they cost ~10 % of a core)
        self._streams = (
            self._input.subscribe(JointState, "/joint_states", self._on_state, 50),
            self._input.subscribe(JointEstimate, "/sarathi/joint_estimate", self._on_estimate, 50),
        )
        self._input.pause(*self._streams)
        self._input.subscribe(
            ComponentStatus,
            "/sarathi/component_status",
            self._on_status,
            QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE),
        )
        self._input.subscribe(
            Event, "/sarathi/events", self._on_event, QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        )
        self._command_pub = self.node.create_publisher(JointCommand, "/sarathi/robot/command", 10)
        self._tracking_pub = self.node.create_publisher(Tracking, "/sarathi/tracking", 50)
        self.input_thread = self._input.thread
        self.job: Job | None = None

    def follow(self, on: bool) -> None:
        """Take the robot's state streams (a motion starts: forget the last motion's state) or stop taking them."""
        if on:
            with self._lock:
                self._state = self._estimate = None
                self._refusals.clear()
                self._since_s = self.node.get_clock().now().nanoseconds * 1e-9
            self._input.resume(*self._streams)
        else:
            self._input.pause(*self._streams)

    # inputs (input thread)
    def _on_state(self, msg) -> None:
        state = Feedback.of_joint_state(msg)
        with self._lock:
            self._state = state

    def _on_estimate(self, msg) -> None:
        estimate = Feedback.of_estimate(msg)
        if estimate is not None:
            with self._lock:
                self._estimate = estimate

    def _on_status(self, msg) -> None:
        if msg.name == "robot":
            self._robot_error = msg.last_error.message if msg.last_error.val == ErrorCode.COMMUNICATION_LOST else ""

    def _on_event(self, msg) -> None:
        """The robot refused a set-point during this motion: the motion ends with its reason (the
        robot would otherwise wait at the last set-point it took, and the controller call it stuck).
        Only a refusal itself (ERROR): the WARN of a stream's commands dropped after the robot was
        stopped follows a reason that reaches the motion by its own way (the sequencer's abort)."""
        if msg.type != "command_rejected" or msg.severity < msg.ERROR or msg.source.rsplit("/", 1)[-1] != "robot":
            return
        with self._lock:
            if self._since_s and stamp_s(msg.header) >= self._since_s and not self._refusals:
                try:
                    code = ErrorCode(msg.error.val)
                except ValueError:
                    code = ErrorCode.CONTROL_FAILED
                self._refusals.append(
                    ("abort", code, f"the robot refused a set-point: {msg.error.message}", msg.error.hint)
                )

    # the loop (its own thread)
    def sample(self) -> tuple[RobotSample | None, float, str]:
        with self._lock:
            chosen = feedback(self._state, self._estimate, self._state_source)
        if chosen is None:
            return None, float("inf"), self._robot_error
        try:
            sample = active_sample(
                chosen.names,
                chosen.positions,
                chosen.velocities,
                chosen.received_s,
                self.job.robot_joints,
                self.job.joint_names,
            )
        except KeyError as exc:
            return None, float("inf"), f"/joint_states lacks {exc}"
        return sample, time.monotonic() - chosen.received_s, self._robot_error

    def robot_listening(self) -> bool:
        return self._command_pub.get_subscription_count() > 0

    def command(self, set_point: SetPoint, stream: bool, sequence: int) -> None:
        command = self._JointCommand(
            mode=self._JointCommand.STREAM if stream else self._JointCommand.PTP,
            positions=set_point.positions.tolist(),
            velocities=set_point.velocities.tolist(),
            accelerations=set_point.accelerations.tolist(),
            sequence=sequence,
        )
        command.header.stamp = self.node.get_clock().now().to_msg()
        self._command_pub.publish(command)

    def tracking(self, job: Job, step: ControlStep, sample: RobotSample) -> None:
        msg = self._Tracking(
            goal_id=job.goal_id,
            controller=job.plugin,
            joint_names=list(job.joint_names),
            trajectory_time=step.trajectory_time,
            progress=step.progress,
            speed_factor=step.speed_factor,
            lag=step.lag_s,
            clock_rate=step.clock_rate,
            desired=step.desired.tolist() if step.desired is not None else [],
            actual=sample.position.tolist(),
            tracking_error=step.tracking_error,
            set_point_index=step.index,
        )
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._tracking_pub.publish(msg)

    def feedback(self, step: ControlStep, sample: RobotSample) -> None:
        self._conn.send(("feedback", step.progress, step.index, step.tracking_error, sample.position.tolist()))

    def control(self) -> list[tuple]:
        with self._lock:
            messages, self._refusals = self._refusals, []
        while self._conn.poll():
            messages.append(self._conn.recv())
        return messages

    def close(self) -> None:
        import rclpy

        self._input.close()
        rclpy.try_shutdown(context=self.context)


def _thread_priority(native_id: int | None, priority: int) -> None:
    """SCHED_FIFO `priority` for thread `native_id` (0: normal scheduling); quietly nothing if not allowed."""
    import os

    if native_id is None:
        return
    try:
        if priority > 0:
            os.sched_setscheduler(native_id, os.SCHED_FIFO, os.sched_param(priority))
        else:
            os.sched_setscheduler(native_id, os.SCHED_OTHER, os.sched_param(0))
    except (PermissionError, OSError):
        pass


def main(conn: Any, state_source: str) -> None:
    """The loop's process: wait for jobs, run each, answer its outcome; end on "quit" or a closed pipe."""
    import ctypes
    import signal

    try:  # die with the component's process, even if it is killed
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    sys.setswitchinterval(0.0002)  # the loop gets the GIL back within 0.2 ms, not CPython's 5 ms
    io = _RosIO(conn, state_source)
    try:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                return
            if message[0] == "quit":
                return
            if message[0] == "state_source":
                io._state_source = message[1]
            elif message[0] == "warm":
                try:
                    plugin_class(message[1])
                except SarathiError:
                    pass  # the motion that asks for it reports why it does not load
            elif message[0] == "run":
                job = io.job = message[1]
                _thread_priority(io.input_thread.native_id, job.realtime_priority - _INPUT_PRIORITY_BELOW_LOOP)
                io.follow(True)
                try:
                    outcome = run(job, io)
                finally:
                    io.follow(False)
                    _thread_priority(io.input_thread.native_id, 0)
                conn.send(("done", outcome))
                gc.collect()  # the motion's garbage, now that nothing waits (not before a motion: 35-50 ms)
            # a stray control message (the motion already ended) is dropped
    finally:
        io.close()
