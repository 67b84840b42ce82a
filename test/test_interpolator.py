"""The interpolator in the running graph: a trajectory from /sarathi/generate_trajectory, set-points
every control period from /sarathi/interpolate with each method — the period, exact ends at rest,
the robot's limits, continuity — and a bad request answered without harm."""

from __future__ import annotations

import time

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_core.robot.limits import RobotLimits
from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import GenerateTrajectory, Interpolate
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path
from sarathi_sim.ports import free_udp_ports
from test_robot import HOME, sim_config

pytestmark = pytest.mark.system
TARGET = [0.6, -1.1, 1.9, 0.4, 0.9, -0.5]
VIA = [0.3, -1.4, 1.4, 0.8, 1.3, 0.6]


def limits():
    """The arm's velocity limits (URDF) and acceleration limits (2 x velocity: the components' default)."""
    robot = RobotLimits.from_urdf(urdf_path().read_text())
    arm = robot.for_joints(ACTIVE_JOINTS, robot.acceleration(2.0), 1.0, 1.0)
    return arm.velocity, arm.acceleration


def ready_call(client, srv_type, name: str, request, timeout_s: float = 15.0):
    """The answer to `request` once the component has the robot (/robot_description is latched, but
    reaches a freshly started component after discovery: until then it answers NOT_READY)."""
    deadline = time.monotonic() + timeout_s
    while True:
        answer = client.call(srv_type, name, request, timeout=30.0)
        if answer.error_code.val != ErrorCode.NOT_READY or time.monotonic() > deadline:
            return answer
        time.sleep(0.2)


def columns(trajectory: JointTrajectory):
    """times (s), positions, velocities, accelerations of a trajectory message, as arrays."""
    points = trajectory.points
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in points])
    return times, *(
        np.array([list(getattr(p, field)) for p in points]) for field in ("positions", "velocities", "accelerations")
    )


def test_every_method_gives_set_points_every_period_within_the_limits(system, client):
    arm, hand = free_udp_ports(2)
    up = system(
        sim_config(arm, hand, components="  trajectory_generator:\n  interpolator:\n", name="interpolator-test")
    )
    assert "4/4 components active" in up.output, up.output
    path = JointTrajectory(
        joint_names=list(ACTIVE_JOINTS), points=[JointTrajectoryPoint(positions=q) for q in (HOME, VIA, TARGET)]
    )
    timed = ready_call(
        client,
        GenerateTrajectory,
        "/sarathi/generate_trajectory",
        GenerateTrajectory.Request(path=path, velocity_scaling=0.5, acceleration_scaling=0.5, sample_period=0.04),
    )
    assert timed.error_code.val == ErrorCode.SUCCESS, timed.error_code.message
    knots_t, knots_q, _, _ = columns(timed.trajectory)
    velocity, acceleration = limits()

    for method in ("cubic", "trapezoidal", "ruckig"):
        answer = ready_call(
            client, Interpolate, "/sarathi/interpolate", Interpolate.Request(trajectory=timed.trajectory, method=method)
        )
        assert answer.error_code.val == ErrorCode.SUCCESS, (method, answer.error_code.message)
        assert answer.method == method and 0.0 < answer.computation_time < 5.0
        assert list(answer.set_points.joint_names) == list(ACTIVE_JOINTS)
        t, q, v, a = columns(answer.set_points)
        steps = np.diff(t)
        assert len(t) >= 10 * (len(knots_t) - 1)  # 10 set-points per knot
        assert np.allclose(steps[:-1], 0.004, rtol=0.0, atol=1e-9), method
        assert 0.0 < steps[-1] <= 0.004 * (1.0 + 1e-6) + 1e-9, method
        assert np.array_equal(q[0], knots_q[0]) and np.array_equal(q[-1], TARGET), method
        assert not v[-1].any() and not a[-1].any() and np.allclose(v[0], 0.0, atol=1e-9)
        assert t[-1] >= knots_t[-1] - 0.004
        assert np.max(np.abs(v) / velocity) <= 1.0 + 1e-9, method
        assert np.max(np.abs(a) / acceleration) <= 1.0 + 1e-9, method
        assert np.all(np.abs(np.diff(v, axis=0)) <= acceleration * steps[:, None] * (1.0 + 1e-6) + 1e-9), method
        if method == "cubic":  # timed at half the limits: every knot exact at its time
            assert t[-1] == pytest.approx(knots_t[-1], abs=1e-9)
            at = np.rint(knots_t / 0.004).astype(int)
            assert np.allclose(t[at], knots_t, rtol=0.0, atol=1e-9)
            assert np.max(np.abs(q[at] - knots_q)) <= 1e-9

    # a request's own period; a bad request is answered with its reason, and the next one works
    coarse = client.call(
        Interpolate,
        "/sarathi/interpolate",
        Interpolate.Request(trajectory=timed.trajectory, method="trapezoidal", period=0.012),
    )
    assert coarse.error_code.val == ErrorCode.SUCCESS
    assert np.allclose(np.diff(columns(coarse.set_points)[0])[:-1], 0.012, rtol=0.0, atol=1e-9)
    wrong = timed.trajectory
    wrong.joint_names = ["a1", "a2", "a3", "a4", "a5", "thumb"]
    refused = client.call(Interpolate, "/sarathi/interpolate", Interpolate.Request(trajectory=wrong))
    assert refused.error_code.val == ErrorCode.INVALID_JOINT_NAMES and "a6" in refused.error_code.hint
    assert not refused.set_points.points
    wrong.joint_names = []  # = the robot's active joints, in order
    again = client.call(Interpolate, "/sarathi/interpolate", Interpolate.Request(trajectory=wrong))
    assert again.error_code.val == ErrorCode.SUCCESS and again.method == "cubic"
