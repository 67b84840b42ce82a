"""Scene updates: add, move, remove, clear by id; revisions; errors."""

import math

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape
from sarathi_planner.scene.updates import SceneUpdate, UpdateOperation, apply_update, apply_updates
from sarathi_planner.scene.yaml_format import pose_matrix


def at(x, y, z, yaw=0.0):
    return pose_matrix((x, y, z), (0, 0, yaw))


@pytest.fixture
def scene():
    table = Obstacle("table", (Part(Shape.box(1, 1, 0.01), at(0, 0, -0.005)),))
    rack = Obstacle("rack", (Part(Shape.sphere(0.1), at(1, 0, 0)), Part(Shape.box(0.1, 0.1, 0.1), at(1, 0.5, 0))))
    return Scene((table, rack), robot_pose=at(0, 0, 0.1), robot_file="r.urdf", revision=4)


def test_operation_numbers_match_the_message():
    assert [op.value for op in UpdateOperation] == [0, 1, 2, 3]


def test_add_appends_and_replaces_in_place(scene):
    ball = Obstacle("ball", (Part(Shape.sphere(0.2), at(0, 1, 1)),))
    added = apply_update(scene, SceneUpdate.add(ball))
    assert [o.id for o in added.obstacles] == ["table", "rack", "ball"] and added.revision == 5
    new_table = Obstacle("table", (Part(Shape.box(2, 2, 0.01), at(0, 0, -0.005)),), check_collision=False)
    replaced = apply_update(added, SceneUpdate.add(new_table))
    assert [o.id for o in replaced.obstacles] == ["table", "rack", "ball"] and replaced.revision == 6
    assert replaced.obstacle("table") is new_table
    assert scene.revision == 4 and len(scene.obstacles) == 2, "the input scene is not changed"


def test_move_to_a_pose_keeps_the_parts_relative_to_the_first(scene):
    moved = apply_update(scene, SceneUpdate.move("rack", pose=at(0, 2, 0, math.pi / 2)))
    first, second = moved.obstacle("rack").parts
    assert np.allclose(first.pose, at(0, 2, 0, math.pi / 2))
    assert np.allclose(second.pose[:3, 3], [-0.5, 2, 0])  # was 0.5 m along +y of the first part
    assert moved.revision == 5 and moved.obstacle("table") is scene.obstacle("table")


def test_move_by_a_displacement(scene):
    moved = apply_update(scene, SceneUpdate.move("rack", transform=at(0, 0, 1)))
    assert [p.pose[2, 3] for p in moved.obstacle("rack").parts] == pytest.approx([1, 1])


def test_remove_and_clear(scene):
    removed = apply_update(scene, SceneUpdate.remove("table"))
    assert [o.id for o in removed.obstacles] == ["rack"] and removed.revision == 5
    cleared = apply_update(removed, SceneUpdate.clear())
    assert cleared.obstacles == () and cleared.revision == 6
    assert np.allclose(cleared.robot_pose, scene.robot_pose) and cleared.robot_file == "r.urdf"


def test_apply_updates_counts_revisions_and_is_all_or_nothing(scene):
    done = apply_updates(scene, [SceneUpdate.remove("table"), SceneUpdate.move("rack", transform=at(1, 0, 0))])
    assert done.revision == 6
    with pytest.raises(SceneError):
        apply_updates(scene, [SceneUpdate.remove("table"), SceneUpdate.remove("table")])
    assert len(scene.obstacles) == 2


@pytest.mark.parametrize("update", [SceneUpdate.remove("nope"), SceneUpdate.move("nope", pose=np.eye(4))])
def test_unknown_ids_are_refused_with_the_known_ones(scene, update):
    with pytest.raises(SceneError) as caught:
        apply_update(scene, update)
    assert caught.value.code == ErrorCode.INVALID_SCENE
    assert "'nope'" in caught.value.message and "table, rack" in caught.value.hint


def test_malformed_updates(scene):
    with pytest.raises(SceneError, match="exactly one of pose and transform"):
        apply_update(scene, SceneUpdate.move("rack"))
    with pytest.raises(SceneError, match="4x4"):
        apply_update(scene, SceneUpdate.move("rack", pose=np.eye(3)))
    with pytest.raises(SceneError, match="finite"):
        apply_update(scene, SceneUpdate.move("rack", pose=np.full((4, 4), np.nan)))
    with pytest.raises(SceneError, match="rigid"):
        apply_update(scene, SceneUpdate.move("rack", transform=np.diag([2.0, 1, 1, 1])))
    with pytest.raises(SceneError, match="non-empty id"):
        apply_update(scene, SceneUpdate.add(Obstacle("", (Part(Shape.sphere(1), np.eye(4)),))))
    with pytest.raises(SceneError, match="no parts"):
        apply_update(scene, SceneUpdate.add(Obstacle("empty", ())))
