"""One motion's control loop, pure Python: plugin steps at a fixed period, with the checks around them.

The motion controller runs it in a process of its own (see `loop_process`), with one
Python thread for the loop (SCHED_FIFO where allowed) and one for its subscriptions:
in the component's process the loop shared the interpreter lock with the executor's
threads, and a thread of normal priority that holds the lock while the machine is
busy stalls a real-time loop for many milliseconds (priority inversion).

`run(job, io)` drives the plugin named in the `Job` until it finishes, fails or is
told to stop; `io` is where robot samples come from and set-points, tracking and
feedback go (`LoopIO`), and where control messages (speed, abort, stop, parameter
changes) arrive between steps.
"""

from __future__ import annotations

import dataclasses
import gc
import time
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from sarathi_control.motion_controller.interface import (
    ControllerPlugin,
    ControlLimits,
    ControlStatus,
    ControlStep,
    RobotSample,
    SetPoint,
    Trajectory,
)
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.realtime import Pacer, normal_priority, set_realtime_priority, spin_time_s
from sarathi_core.framework.recovery import reset_hint


@dataclasses.dataclass(frozen=True)
class Job:
    """What one motion needs (picklable: it crosses to the loop's process).

    waypoints (n, dof) rad for a path controller; set_points for a trajectory controller;
    limits of the active joints (already scaled); times in s.
    """

    goal_id: str
    plugin: str
    parameters: Mapping[str, Any]  # the plugin's own, without its "<plugin>." prefix
    limits: ControlLimits
    position_tolerance: float
    control_period_s: float
    link_timeout_s: float
    timeout_s: float
    realtime_priority: int
    tracking_every: int
    joint_names: tuple[str, ...]  # the active joints, in order
    robot_joints: tuple[str, ...]  # every joint of the robot, in its description's order
    waypoints: np.ndarray | None = None
    set_points: Trajectory | None = None


@dataclasses.dataclass
class Outcome:
    """How a motion ended: code SUCCESS, CANCELLED or an error (message, hint); figures of the loop."""

    code: int = ErrorCode.SUCCESS
    message: str = ""
    hint: str = ""
    final_position: list[float] = dataclasses.field(default_factory=list)
    max_tracking_error: float = 0.0
    execution_time: float = 0.0
    period_errors_ms: list[float] = dataclasses.field(default_factory=list)
    scheduling: str = ""
    #: from the job's start in the loop's process to its first command, s (-1: none was sent)
    first_command_s: float = -1.0


class LoopIO(Protocol):
    def sample(self) -> tuple[RobotSample | None, float, str]:
        """(newest sample or None, its age s, the robot's link error or "")."""

    def robot_listening(self) -> bool:
        """Whether the robot subscribes to the set-points (a command sent before it does is lost)."""

    def command(self, set_point: SetPoint, stream: bool, sequence: int) -> None: ...
    def tracking(self, job: Job, step: ControlStep, sample: RobotSample) -> None: ...
    def feedback(self, step: ControlStep, sample: RobotSample) -> None: ...

    def control(self) -> list[tuple]:
        """Control messages that arrived since the last call: ("speed", f), ("abort", code, message, hint),
        ("stop",), ("param", name, value); the robot's refusal of a set-point comes as an abort."""


#: how long a motion waits for the robot's state and its set-point subscription to be matched, s
_MATCH_TIMEOUT_S = 5.0

#: controller classes by plugin name, as loaded in this process
_CLASSES: dict[str, type] = {}


def plugin_class(name: str) -> type:
    """The controller class of plugin `name`, found once per process (entry points take 10-50 ms)."""
    from sarathi_core.framework.plugins import load_plugin_class

    cls = _CLASSES.get(name)
    if cls is None:
        cls = _CLASSES[name] = load_plugin_class(ControllerPlugin.GROUP, name, ControllerPlugin)[0]
    return cls


def make_plugin(job: Job) -> ControllerPlugin:
    """The job's plugin, configured with its parameters and given the path or trajectory."""
    import logging
    import pathlib

    from sarathi_core.framework.plugins import PluginContext

    plugin = plugin_class(job.plugin)()
    plugin.configure(
        PluginContext(
            "motion_controller",
            dict(job.parameters),
            pathlib.Path("."),
            logging.getLogger(f"sarathi.motion_controller.{job.plugin}"),
        )
    )
    if job.set_points is not None:
        plugin.set_trajectory(job.set_points, job.limits, job.position_tolerance)
    else:
        plugin.set_path(job.waypoints, job.limits, job.position_tolerance)
    return plugin


def run(job: Job, io: LoopIO, plugin: ControllerPlugin | None = None) -> Outcome:
    """Run one motion to its end; never raises (an error becomes the outcome's code)."""
    outcome = Outcome()
    pacer = Pacer(job.control_period_s)
    began = time.monotonic()
    sample = None
    try:
        plugin = plugin or make_plugin(job)
        stream = plugin.COMMAND_MODE == "stream"
        gc.freeze()  # what exists now is never scanned again: no full collection stalls the loop
        # (no gc.collect() first: 35-50 ms before the first command; the loop's process collects after)
        granted, outcome.scheduling = (
            set_realtime_priority(job.realtime_priority)
            if job.realtime_priority > 0
            else (False, "normal scheduling (realtime_priority 0)")
        )
        pacer.spin_s = spin_time_s()  # shorter once SCHED_FIFO is granted
        # a new loop process, or a robot component (re)started: its endpoints may still be matching
        deadline = time.monotonic() + _MATCH_TIMEOUT_S
        while (io.sample()[0] is None or not io.robot_listening()) and time.monotonic() < deadline:
            time.sleep(0.001)
        if not io.robot_listening():
            raise SarathiError(
                f"no robot takes set-points: nothing subscribes to /sarathi/robot/command "
                f"after {_MATCH_TIMEOUT_S:.0f} s",
                code=ErrorCode.COMMUNICATION_LOST,
                hint="is the robot component active? see './sarathi status robot'",
            )
        sequence = cycle = 0
        next_feedback = began
        while True:
            sample, age, link_error = io.sample()
            if sample is None or age > job.link_timeout_s or link_error:
                why = link_error or ("no robot state" if sample is None else f"no state for {age:.2f} s")
                raise SarathiError(
                    f"robot link lost while moving: {why}",
                    code=ErrorCode.COMMUNICATION_LOST,
                    hint=reset_hint("robot", "the robot was stopped; fix the link"),
                )
            for message in io.control():
                if message[0] == "stop":
                    outcome.code, outcome.message = ErrorCode.CANCELLED, "execution cancelled; the robot was stopped"
                    return _finish(outcome, sample, began, pacer)
                if message[0] == "abort":
                    raise SarathiError(message[2], code=message[1], hint=message[3])
                if message[0] == "speed":
                    plugin.set_speed(message[1])  # NOT_AVAILABLE aborts: the sequencer asked for it
                if message[0] == "param":
                    plugin.on_parameter_changed(message[1], message[2])
            if time.monotonic() - began > job.timeout_s:
                raise SarathiError(
                    f"execution took longer than {job.timeout_s:.0f} s",
                    code=ErrorCode.TIMEOUT,
                    hint="raise timeout_s or velocity_scaling",
                )
            step = plugin.update(sample)
            outcome.max_tracking_error = max(outcome.max_tracking_error, step.tracking_error)
            if step.command is not None:
                sequence += 1
                io.command(step.command, stream, sequence)
                if sequence == 1:
                    outcome.first_command_s = time.monotonic() - began
            cycle += 1
            if cycle % job.tracking_every == 0 or step.status is ControlStatus.FINISHED:
                io.tracking(job, step, sample)
            if step.status is ControlStatus.FINISHED:
                return _finish(outcome, sample, began, pacer)
            if time.monotonic() >= next_feedback:
                io.feedback(step, sample)
                next_feedback += 0.1
            pacer.wait()
    except SarathiError as exc:
        outcome.code, outcome.message, outcome.hint = int(exc.code), exc.message, exc.hint
    except Exception as exc:  # a plugin's bug: the motion fails, the loop's process lives on
        outcome.code, outcome.message = ErrorCode.CONTROL_FAILED, f"the controller raised {exc!r}"
        outcome.hint = "a bug in the controller plugin; see the motion controller's log"
    return _finish(outcome, sample, began, pacer)


def _finish(outcome: Outcome, sample: RobotSample | None, began: float, pacer: Pacer) -> Outcome:
    normal_priority()
    gc.unfreeze()
    outcome.execution_time = time.monotonic() - began
    outcome.final_position = sample.position.tolist() if sample is not None else []
    outcome.period_errors_ms = pacer.errors_ms().tolist()
    return outcome


#: an estimate counts as current when it estimates a measurement at most this much older than the newest, s
_ESTIMATE_AGE_S = 0.05


@dataclasses.dataclass(frozen=True)
class Feedback:
    """One joint state or estimate as received: joint `names`, `positions` rad, `velocities` rad/s (None
    for a bare joint state), `received_s` (monotonic) and `stamp_s`, the measurement's time (ROS clock)."""

    names: list[str]
    positions: np.ndarray
    velocities: np.ndarray | None
    received_s: float
    stamp_s: float

    @classmethod
    def of_joint_state(cls, msg: Any) -> Feedback:
        """A sensor_msgs/JointState, received now."""
        return cls(list(msg.name), np.asarray(msg.position, float), None, time.monotonic(), stamp_s(msg.header))

    @classmethod
    def of_estimate(cls, msg: Any) -> Feedback | None:
        """A sarathi_msgs/JointEstimate, received now; None unless it has a velocity for every position."""
        if not len(msg.velocity) == len(msg.position) == len(msg.name):
            return None
        return cls(
            list(msg.name),
            np.asarray(msg.position, float),
            np.asarray(msg.velocity, float),
            time.monotonic(),
            stamp_s(msg.header),
        )


def stamp_s(header: Any) -> float:
    """A message header's stamp, s."""
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def feedback(state: Feedback | None, estimate: Feedback | None, source: str) -> Feedback | None:
    """What the controller is fed: the estimate where `source` is "estimate" and it is of the same
    joints and of (nearly) the newest measurement, else the raw state. Judged by the measurement
    stamps, not by receipt: an estimator that falls behind sends old positions that arrive fresh."""
    if (
        source == "estimate"
        and state is not None
        and estimate is not None
        and estimate.names == state.names
        and estimate.stamp_s >= state.stamp_s - _ESTIMATE_AGE_S
    ):
        return estimate
    return state


def active_sample(
    names: list[str],
    positions: np.ndarray,
    velocities: np.ndarray | None,
    received_s: float,
    joint_names: tuple[str, ...],
    active: tuple[str, ...],
) -> RobotSample:
    """A RobotSample of a joint state message's `names`/`positions` (and `velocities`, or None): the active
    joints in `active` order, the rest of the robot's `joint_names` as the passive ones. Raises KeyError
    for a joint the message lacks."""
    index = {n: i for i, n in enumerate(names)}
    q = np.array([positions[index[j]] for j in joint_names])
    order = [joint_names.index(j) for j in active]
    passive = [i for i in range(len(joint_names)) if i not in set(order)]
    v = np.array([velocities[index[j]] for j in active]) if velocities is not None else None
    return RobotSample(q[order], q[passive], received_s, v)
