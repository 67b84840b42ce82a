"""Target poses are refused with a hint before any IK runs when they cannot be meant (pure, no ROS graph)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.interface import RobotDescription
from sarathi_core.robot.targets import MAX_TARGET_DISTANCE_M, target_matrix

ROBOT = RobotDescription("arm", "<robot name='arm'/>", ("j1",), (), "tip", "base_link")


def pose(x: float, y: float = 0.0, z: float = 0.0, w: float = 1.0, frame: str = "") -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    msg.pose.orientation.w = w
    return msg


def test_a_reachable_looking_pose_becomes_its_matrix():
    matrix = target_matrix(pose(0.5, 0.1, 0.2), ROBOT)
    assert np.allclose(matrix[:3, 3], [0.5, 0.1, 0.2]) and np.allclose(matrix[:3, :3], np.eye(3))


@pytest.mark.parametrize("x", [1e217, -2 * MAX_TARGET_DISTANCE_M, 1.5e3])
def test_a_target_kilometres_away_is_refused_with_a_hint(x):
    with pytest.raises(SarathiError) as caught:
        target_matrix(pose(x), ROBOT)
    assert caught.value.code == ErrorCode.INVALID_REQUEST and "metres" in caught.value.hint


@pytest.mark.parametrize("x, w", [(math.nan, 1.0), (math.inf, 1.0), (0.0, 0.0), (0.0, math.inf), (0.0, 1e-12)])
def test_a_pose_that_is_not_finite_or_has_no_orientation_is_refused(x, w):
    with pytest.raises(SarathiError) as caught:
        target_matrix(pose(x, w=w), ROBOT)
    assert caught.value.code == ErrorCode.INVALID_REQUEST and caught.value.hint


def test_a_huge_quaternion_is_a_rotation_like_any_other():
    assert np.allclose(target_matrix(pose(0.5, w=1e300), ROBOT)[:3, :3], np.eye(3))


def test_another_frame_is_refused():
    with pytest.raises(SarathiError) as caught:
        target_matrix(pose(0.5, frame="world"), ROBOT)
    assert caught.value.code == ErrorCode.INVALID_FRAME and "base_link" in caught.value.hint
