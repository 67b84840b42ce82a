"""The planning world's answers to requests it cannot serve: no scene, malformed Cartesian key points."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_msgs.msg import KeyPoint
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


@pytest.mark.parametrize(
    "position, quaternion, says",
    [
        ((math.nan, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0), "position is not finite"),
        ((0.5, 0.0, 0.5), (0.0, 0.0, 0.0, 0.0), "quaternion is zero"),
    ],
)
def test_a_malformed_pose_is_an_invalid_request_not_an_internal_error(world, position, quaternion, says):
    point = KeyPoint(type=KeyPoint.CARTESIAN, link_name="tcp")
    p = point.pose.pose
    p.position.x, p.position.y, p.position.z = position
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quaternion
    with pytest.raises(SarathiError) as caught:
        world.resolve_key_point(point, np.zeros(6), checker=None, solutions=1)
    assert caught.value.code == ErrorCode.INVALID_REQUEST and says in caught.value.message
    assert "unit quaternion" in caught.value.hint


def test_encoder_noise_on_the_held_hand_keeps_the_checker_and_a_moved_hand_rebuilds_it():
    from sarathi_planner.scene.model import Scene

    world = PlanningWorld()
    world.set_robot(pathlib.Path(urdf_path()).read_text(), tuple(PASSIVE_JOINTS))
    names = list(world.kinematics.joint_names)
    held = np.array([n in PASSIVE_JOINTS for n in names])
    rest = np.where(held, 0.2, 0.0)
    world.set_scene(Scene())
    rng = np.random.default_rng(7)
    noisy = lambda: rest + rng.normal(0.0, 1e-3, len(names))  # noqa: E731  1 mrad encoders
    for _ in range(50):
        world.set_joint_state(names, noisy())
    first, _ = world.checker()
    rebuilt = 0
    for _ in range(40):  # requests, 5 samples apart
        for _ in range(5):
            world.set_joint_state(names, noisy())
        checker, start = world.checker()
        rebuilt += checker is not first
        first = checker
        assert np.allclose(start, 0.0, atol=5e-3)  # the active joints: the latest sample
    assert rebuilt == 0
    # the held values are the mean: within a few tenths of a milliradian of the truth
    q_held = first.full_configuration(np.zeros(6))[world._passive_indices()]
    assert np.all(np.abs(q_held - 0.2) < 6e-4), q_held
    # the hand closes by 0.1 rad: the mean follows at once, and the next request has a new checker
    rest = np.where(held, 0.3, 0.0)
    world.set_joint_state(names, noisy())
    moved, _ = world.checker()
    assert moved is not first
    assert np.all(np.abs(moved.full_configuration(np.zeros(6))[world._passive_indices()] - 0.3) < 5e-3)
