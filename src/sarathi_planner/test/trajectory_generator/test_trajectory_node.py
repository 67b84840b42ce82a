"""The trajectory generator node in process: its service answers, and refuses bad input with
specific error codes and hints (a private rclpy context; the robot description handed in)."""

from __future__ import annotations

import math

import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import GenerateTrajectory
from sarathi_planner.trajectory_generator.node import TrajectoryGenerator
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path
from trajectory_testing import smooth_path

URDF = urdf_path().read_text()


@pytest.fixture
def node(context):
    node = TrajectoryGenerator(context=context)
    node.trigger_configure()
    node.trigger_activate()
    node._on_description(String(data=URDF))  # what /robot_description would deliver
    yield node
    node.destroy_node()


def path_msg(points, names=ACTIVE_JOINTS) -> JointTrajectory:
    return JointTrajectory(
        joint_names=list(names), points=[JointTrajectoryPoint(positions=[float(v) for v in q]) for q in points]
    )


def call(node, **fields) -> GenerateTrajectory.Response:
    return node._generate(GenerateTrajectory.Request(**fields), GenerateTrajectory.Response())


def test_a_path_is_timed_with_the_default_generator(node):
    waypoints = smooth_path(5, 10)
    response = call(node, path=path_msg(waypoints))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
    assert response.generator == "toppra" and response.duration > 0.0 and response.computation_time > 0.0
    trajectory = response.trajectory
    assert list(trajectory.joint_names) == list(ACTIVE_JOINTS)
    assert list(trajectory.points[0].positions) == list(waypoints[0])
    assert list(trajectory.points[-1].positions) == list(waypoints[-1])
    assert not any(trajectory.points[-1].velocities)
    last = trajectory.points[-1].time_from_start
    assert last.sec + last.nanosec * 1e-9 == pytest.approx(response.duration, abs=1e-9)
    step = trajectory.points[1].time_from_start
    assert step.sec == 0 and step.nanosec == 4_000_000  # the 4 ms control cycle


def test_a_request_chooses_its_generator_scaling_and_period(node):
    waypoints = smooth_path(5, 10)
    fast = call(node, path=path_msg(waypoints), generator="spline_scaling")
    slow = call(
        node,
        path=path_msg(waypoints),
        generator="spline_scaling",
        velocity_scaling=0.5,
        acceleration_scaling=0.25,
        sample_period=0.001,
    )
    assert fast.error_code.val == slow.error_code.val == ErrorCode.SUCCESS
    assert slow.generator == "spline_scaling" and "spline_scaling" in node._request_plugins
    assert slow.duration == pytest.approx(2.0 * fast.duration, rel=2e-3)
    assert slow.trajectory.points[1].time_from_start.nanosec == 1_000_000
    jerky = call(node, path=path_msg(waypoints), generator="ruckig")
    assert jerky.error_code.val == ErrorCode.SUCCESS and jerky.generator == "ruckig"


def test_a_subset_of_the_joints_in_any_order_can_be_timed(node):
    waypoints = smooth_path(5, 4)[:, [2, 0]]
    response = call(node, path=path_msg(waypoints, names=["a3", "a1"]))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
    assert list(response.trajectory.joint_names) == ["a3", "a1"]


def test_duplicate_points_are_dropped_not_refused(node):
    waypoints = smooth_path(5, 3)[[0, 0, 1, 2, 2]]
    response = call(node, path=path_msg(waypoints))
    assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message


@pytest.mark.parametrize(
    "fields, code, words",
    [
        ({"path": path_msg([])}, ErrorCode.INVALID_REQUEST, "no points"),
        ({"path": path_msg([[0.0] * 6])}, ErrorCode.INVALID_REQUEST, "one point"),
        ({"path": path_msg([[0.0] * 6, [math.nan] + [0.0] * 5])}, ErrorCode.INVALID_JOINT_VALUES, "not finite"),
        ({"path": path_msg([[0.0] * 6, [0.0] * 5])}, ErrorCode.INVALID_JOINT_VALUES, "5 positions for 6"),
        ({"path": path_msg([[0.0] * 2, [0.1] * 2], names=["a1", "elbow"])}, ErrorCode.INVALID_JOINT_NAMES, "elbow"),
        (
            {"path": path_msg([[0.0] * 2, [0.1] * 2], names=["a1", "a1"])},
            ErrorCode.INVALID_JOINT_NAMES,
            "more than once",
        ),
        ({"path": path_msg([[0.0] * 6, [4.0] + [0.0] * 5])}, ErrorCode.JOINT_LIMITS_VIOLATED, "outside"),
        ({"path": path_msg([[0.0] * 6, [0.1] * 6]), "velocity_scaling": 1.5}, ErrorCode.INVALID_REQUEST, "(0, 1]"),
        ({"path": path_msg([[0.0] * 6, [0.1] * 6]), "acceleration_scaling": -0.5}, ErrorCode.INVALID_REQUEST, "(0, 1]"),
        ({"path": path_msg([[0.0] * 6, [0.1] * 6]), "sample_period": -1.0}, ErrorCode.INVALID_REQUEST, "period"),
        ({"path": path_msg([[0.0] * 6, [0.1] * 6]), "generator": "nosuch"}, ErrorCode.UNKNOWN_PLUGIN, "nosuch"),
    ],
)
def test_bad_requests_get_specific_codes_and_hints(node, fields, code, words):
    response = call(node, **fields)
    assert response.error_code.val == code, response.error_code.message
    assert words in response.error_code.message and response.error_code.hint


def test_without_a_robot_description_it_says_so(context):
    node = TrajectoryGenerator(context=context)
    try:
        node.trigger_configure()
        node.trigger_activate()
        response = call(node, path=path_msg([[0.0] * 6, [0.1] * 6]))
        assert response.error_code.val == ErrorCode.NOT_READY
        assert "robot_description" in response.error_code.message and response.error_code.hint
    finally:
        node.destroy_node()


def test_acceleration_limits_given_per_joint_are_used(context):
    overrides = [Parameter("acceleration_limits", value=[1.0, 0.0, 1.0, 0.0, 0.0, 0.0])]
    node = TrajectoryGenerator(context=context, parameter_overrides=overrides)
    try:
        node.trigger_configure()
        node.trigger_activate()
        node._on_description(String(data=URDF))
        response = call(node, path=path_msg([[0.0] * 6, [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]]), sample_period=0.001)
        assert response.error_code.val == ErrorCode.SUCCESS, response.error_code.message
        peak = max(abs(p.accelerations[0]) for p in response.trajectory.points)
        assert 0.99 <= peak <= 1.0 + 1e-6  # a1 at 1 rad/s^2, not 2 x 4.36
    finally:
        node.destroy_node()
