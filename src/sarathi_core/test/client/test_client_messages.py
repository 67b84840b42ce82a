"""The client's types to sarathi_msgs and back (messages only, no ROS graph)."""

from __future__ import annotations

import numpy as np
from shape_msgs.msg import SolidPrimitive

from sarathi_core.client import messages as m
from sarathi_core.client import types as t
from sarathi_msgs.msg import KeyPoint as KeyPointMsg


def test_key_points_become_joint_and_cartesian_messages():
    joint = m.key_point_msg(t.joint([0.1, 0.2], names=("a1", "a2"), tolerance=0.01))
    assert joint.type == KeyPointMsg.JOINT and list(joint.joint_names) == ["a1", "a2"]
    assert list(joint.positions) == [0.1, 0.2] and joint.position_tolerance == 0.01
    pose = m.key_point_msg(t.pose([0.5, 0.0, 0.6], [0.0, 1.0, 0.0, 0.0], link="tcp", frame="base_link"))
    assert pose.type == KeyPointMsg.CARTESIAN and pose.link_name == "tcp" and pose.pose.header.frame_id == "base_link"
    assert (pose.pose.pose.position.x, pose.pose.pose.orientation.y) == (0.5, 1.0)


def test_a_trajectory_survives_the_round_trip_through_its_message():
    times = t.frozen([0.0, 0.5, 1.25])
    positions = t.frozen(np.arange(6.0).reshape(3, 2))
    trajectory = t.Trajectory(
        times, positions, t.frozen(np.ones((3, 2))), t.frozen(np.zeros((0, 2))), joint_names=("a1", "a2")
    )
    back = m.trajectory_of(m.trajectory_msg(trajectory))
    assert back.joint_names == ("a1", "a2") and back.duration == 1.25
    np.testing.assert_allclose(back.times, times, atol=1e-9)
    np.testing.assert_array_equal(back.positions, positions)
    assert back.velocities.shape == (3, 2) and back.accelerations.shape == (0, 2)
    assert m.path_of(m.path_msg(("a1", "a2"), positions)).shape == (3, 2)


def test_obstacles_become_scene_objects_with_shape_msgs_dimensions():
    post = t.cylinder("post", 0.05, 0.8, [0.4, 0.4, 0.4])
    msg = m.obstacle_msg(post)
    primitive = msg.primitives[0]
    assert primitive.type == SolidPrimitive.CYLINDER
    assert primitive.dimensions[SolidPrimitive.CYLINDER_RADIUS] == 0.05
    assert primitive.dimensions[SolidPrimitive.CYLINDER_HEIGHT] == 0.8
    back = m.obstacle_of(msg)
    assert back.id == "post" and back.parts[0].kind == "cylinder" and back.parts[0].dimensions == (0.05, 0.8)
    assert back.parts[0].xyz.tolist() == [0.4, 0.4, 0.4]
