"""The tcp geometry behind the reporter's markers, on a planar two-link arm and on the KR5."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sarathi_core.reporter.tcp import TcpModel, TcpTrail


class PlanarArm:
    """Two revolute joints about z, links of 1 m and 0.5 m, and a passive 'finger' that moves nothing."""

    joint_names = ("shoulder", "elbow", "finger")
    neutral = np.zeros(3)

    @staticmethod
    def fk(q) -> np.ndarray:
        pose = np.eye(4)
        pose[0, 3] = math.cos(q[0]) + 0.5 * math.cos(q[0] + q[1])
        pose[1, 3] = math.sin(q[0]) + 0.5 * math.sin(q[0] + q[1])
        return pose


def test_joint_values_by_name_give_the_tcp_and_a_path_its_curve():
    tcp = TcpModel(PlanarArm())
    assert tcp.position() == pytest.approx([1.5, 0.0, 0.0])
    q = tcp.update(["elbow", "unknown", "shoulder"], [math.pi / 2, 9.0, 0.0])
    assert q == pytest.approx([0.0, math.pi / 2, 0.0])
    assert tcp.position() == pytest.approx([1.0, 0.5, 0.0])
    tcp.update(["elbow"], [float("nan")])  # a NaN keeps the last value
    assert tcp.position() == pytest.approx([1.0, 0.5, 0.0])

    # one edge of the shoulder from 0 to pi/2; the path names only the shoulder, so the elbow is held
    # at pi/2 and the tcp moves on a circle of radius |(1, 0.5)|
    points = tcp.path_polyline(["shoulder"], [[0.0], [math.pi / 2]], step_rad=0.01)
    assert len(points) == 159  # ceil(1.5708 / 0.01) samples + the end
    assert points[0] == pytest.approx([1.0, 0.5, 0.0])
    assert points[-1] == pytest.approx([-0.5, 1.0, 0.0])
    assert np.linalg.norm(points[:, :2], axis=1) == pytest.approx(math.hypot(1.0, 0.5))
    assert tcp.position() == pytest.approx([1.0, 0.5, 0.0])  # the path leaves the state alone
    assert tcp.path_polyline(["shoulder"], []).shape == (0, 3)
    assert tcp.path_polyline(["shoulder", "elbow"], [[0.0, 0.0]]) == pytest.approx(np.array([[1.5, 0.0, 0.0]]))


def test_the_trail_keeps_the_last_seconds_at_a_bounded_rate():
    trail = TcpTrail(window_s=1.0, period_s=0.1)
    times = np.arange(0.0, 3.0, 0.004)  # /joint_states at 250 Hz for 3 s
    kept = [trail.add(t, [t, 0.0, 0.0]) for t in times]
    assert 28 <= sum(kept) <= 30  # one point per 0.1 s at most
    t = trail.points()[:, 0]  # (x holds the time)
    assert np.all(np.diff(t) >= 0.1 - 1e-9) and t[-1] > 2.85
    assert t[-1] - t[0] <= 1.0 and len(t) >= 9  # only the last second
    assert len(trail.points(now_s=10.0)) == 0
    off = TcpTrail(window_s=0.0)
    assert not off.add(0.0, [0, 0, 0]) and off.points().shape == (0, 3)


def test_the_kr5_tcp_polyline_ends_where_fk_puts_the_tcp():
    kinematics_module = pytest.importorskip("sarathi_core.robot.kinematics")
    from sarathi_robot_kuka.description import urdf_path

    kinematics = kinematics_module.Kinematics(urdf_path())
    tcp = TcpModel(kinematics)
    home = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]
    target = [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]
    arm = ["a1", "a2", "a3", "a4", "a5", "a6"]
    points = tcp.path_polyline(arm, [home, target])
    q = np.array(kinematics.neutral)
    q[:6] = target
    assert points[-1] == pytest.approx(kinematics.fk(q)[:3, 3], abs=1e-9)
    assert np.max(np.linalg.norm(np.diff(points, axis=0), axis=1)) < 0.05  # finely sampled
