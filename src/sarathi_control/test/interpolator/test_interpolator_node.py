"""The interpolator node in process: /sarathi/interpolate answers with each method and refuses bad
input with specific error codes and hints, and keeps working after it (a private rclpy context; the
robot description handed in)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Duration, Time
from rclpy.parameter import Parameter
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from interpolator_testing import arm_limits, check_set_points, timed
from sarathi_control.interpolator.interface import SetPoints
from sarathi_control.interpolator.node import Interpolator
from sarathi_core.robot.semantic import JointGroups
from sarathi_core.ros.messages import trajectory_msg
from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import Interpolate
from sarathi_robot_kuka.description import ACTIVE_JOINTS, PASSIVE_JOINTS, urdf_path

LIMITS = arm_limits()


@pytest.fixture
def node():
    context = rclpy.Context()
    rclpy.init(context=context)
    instance = Interpolator(context=context)
    instance.trigger_configure()
    instance.trigger_activate()
    yield instance
    instance.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.fixture
def ready(node):
    # what /robot_description and /robot_description_semantic would deliver
    node._on_robot_model(urdf_path().read_text(), JointGroups("kr5_sixx_r850_sdh", ACTIVE_JOINTS, PASSIVE_JOINTS))
    return node


def request(trajectory=None, names=ACTIVE_JOINTS, **fields) -> Interpolate.Request:
    trajectory = trajectory or timed("toppra", scaling=0.5)
    return Interpolate.Request(trajectory=trajectory_msg(trajectory, list(names), "base_link", Time()), **fields)


def call(node, req: Interpolate.Request) -> Interpolate.Response:
    return node._interpolate(req, Interpolate.Response())


def arrays(msg: JointTrajectory):
    points = msg.points
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in points])
    return times, *(
        np.array([list(getattr(p, f)) for p in points]) for f in ("positions", "velocities", "accelerations")
    )


def test_a_trajectory_is_interpolated_with_the_default_method_and_period(ready):
    trajectory = timed("toppra", scaling=0.5)
    response = call(ready, request(trajectory, names=()))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
    assert response.method == "cubic" and response.computation_time > 0.0
    assert list(response.set_points.joint_names) == list(ACTIVE_JOINTS)
    times, q, v, a = arrays(response.set_points)
    assert times[1] == pytest.approx(0.004, abs=1e-9)  # control_period_s
    assert np.array_equal(q[0], trajectory.positions[0]) and np.array_equal(q[-1], trajectory.positions[-1])
    assert times[-1] == pytest.approx(trajectory.duration, abs=1e-9) and not v[-1].any()


@pytest.mark.parametrize("method", ["cubic", "trapezoidal", "ruckig"])
def test_each_method_and_period_can_be_asked_for(ready, method):
    trajectory = timed("spline_scaling")
    response = call(ready, request(trajectory, method=method, period=0.01))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
    assert response.method == method
    times, q, v, a = arrays(response.set_points)
    check_set_points(SetPoints(times, q, v, a), trajectory, LIMITS, 0.01)


def test_the_joints_may_come_in_any_order(ready):
    trajectory = timed("spline_scaling")
    order = [5, 0, 1, 2, 3, 4]
    shuffled = type(trajectory)(
        trajectory.times,
        trajectory.positions[:, order],
        trajectory.velocities[:, order],
        trajectory.accelerations[:, order],
    )
    response = call(ready, request(shuffled, names=[ACTIVE_JOINTS[i] for i in order], method="trapezoidal"))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
    assert list(response.set_points.joint_names) == [ACTIVE_JOINTS[i] for i in order]
    _, q, _, _ = arrays(response.set_points)
    assert np.array_equal(q[-1], trajectory.positions[-1, order])


def bad(field: str) -> Interpolate.Request:
    req = request(timed("spline_scaling"))
    points = req.trajectory.points
    if field == "names":
        req.trajectory.joint_names = ["a1", "a2", "a3", "a4", "a5", "finger"]
    elif field == "positions":
        points[3].positions = points[3].positions[:5]
    elif field == "velocities":
        points[2].velocities = []
    elif field == "nan":
        points[4].positions[1] = math.nan
    elif field == "empty":
        req.trajectory.points = []
    elif field == "time":
        points[2].time_from_start = points[1].time_from_start
    elif field == "period":
        req.period = -0.004
    elif field == "method":
        req.method = "quintic"
    return req


@pytest.mark.parametrize(
    "field, code, words",
    [
        ("names", ErrorCode.INVALID_JOINT_NAMES, "active joints"),
        ("positions", ErrorCode.INVALID_JOINT_VALUES, "point 4 has 5 positions"),
        ("velocities", ErrorCode.INVALID_REQUEST, "point 3 has 0 velocities"),
        ("nan", ErrorCode.INVALID_JOINT_VALUES, "knot 5, joint 2"),
        ("empty", ErrorCode.INVALID_REQUEST, "no knots"),
        ("time", ErrorCode.INVALID_REQUEST, "do not increase"),
        ("period", ErrorCode.INVALID_REQUEST, "period"),
        ("method", ErrorCode.UNKNOWN_PLUGIN, "quintic"),
    ],
)
def test_bad_input_is_answered_with_its_error_and_the_node_keeps_working(ready, field, code, words):
    response = call(ready, bad(field))
    assert response.error_code.val == code and words in response.error_code.message, response.error_code.message
    assert response.error_code.hint and not response.set_points.points
    if field == "method":
        assert "trapezoidal" in response.error_code.hint  # the installed methods
    again = call(ready, request(method="ruckig"))
    assert again.error_code.val == ErrorCode.SUCCESS and again.set_points.points


def test_without_a_robot_description_it_is_not_ready(node):
    response = call(node, request())
    assert response.error_code.val == ErrorCode.NOT_READY and "/robot_description" in response.error_code.message
    assert response.error_code.hint


def test_the_robot_limits_follow_the_acceleration_parameters(ready):
    trajectory = JointTrajectory(
        joint_names=list(ACTIVE_JOINTS),
        points=[
            JointTrajectoryPoint(positions=[0.0] * 6, time_from_start=Duration()),
            JointTrajectoryPoint(positions=[1.0] + [0.0] * 5, time_from_start=Duration(sec=0, nanosec=100_000_000)),
        ],
    )
    fast = call(ready, Interpolate.Request(trajectory=trajectory, method="trapezoidal"))
    ready.set_parameters([Parameter("acceleration_ratio", value=0.5)])
    slow = call(ready, Interpolate.Request(trajectory=trajectory, method="trapezoidal"))
    assert fast.error_code.val == slow.error_code.val == ErrorCode.SUCCESS
    _, _, _, a_fast = arrays(fast.set_points)
    _, _, _, a_slow = arrays(slow.set_points)
    assert np.max(np.abs(a_fast[:, 0])) == pytest.approx(LIMITS.acceleration[0])  # 2 x velocity limit
    assert np.max(np.abs(a_slow[:, 0])) == pytest.approx(LIMITS.velocity[0] * 0.5)
