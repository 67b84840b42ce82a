"""The planning world's answers to requests it cannot serve: no scene, malformed Cartesian key points."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from sarathi_msgs.msg import KeyPoint

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_planner.path_planner.world import PlanningWorld
from sarathi_robot_kuka.description import PASSIVE_JOINTS, urdf_path


@pytest.fixture(scope="module")
def world() -> PlanningWorld:
    world = PlanningWorld()
    world.set_robot(pathlib.Path(urdf_path()).read_text(), tuple(PASSIVE_JOINTS))
    names = list(world.kinematics.joint_names)
    world.set_joint_state(names, np.zeros(len(names)))
    return world


def test_without_a_scene_nothing_is_planned_and_the_hint_says_how_to_load_one(world):
    with pytest.raises(SarathiError) as caught:
        world.checker()
    assert caught.value.code == ErrorCode.NOT_READY and "no scene is set" in caught.value.message
    assert "./sarathi scene load" in caught.value.hint and "obstacles: []" in caught.value.hint


@pytest.mark.parametrize("position, quaternion, says", [
    ((math.nan, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0), "position is not finite"),
    ((0.5, 0.0, 0.5), (0.0, 0.0, 0.0, 0.0), "quaternion is zero"),
])
def test_a_malformed_pose_is_an_invalid_request_not_an_internal_error(world, position, quaternion, says):
    point = KeyPoint(type=KeyPoint.CARTESIAN, link_name="tcp")
    p = point.pose.pose
    p.position.x, p.position.y, p.position.z = position
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quaternion
    with pytest.raises(SarathiError) as caught:
        world.resolve_key_point(point, np.zeros(6), checker=None, solutions=1)
    assert caught.value.code == ErrorCode.INVALID_REQUEST and says in caught.value.message
    assert "unit quaternion" in caught.value.hint
