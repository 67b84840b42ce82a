"""Changes to a scene while running: add, move, remove, clear obstacles by id.

The operations and their numbers are those of ``sarathi_msgs/SceneUpdate``. Each
applied update gives a new `Scene` with ``revision + 1``; the scene passed in is
never changed, and an update that cannot be applied raises `SceneError`
(INVALID_SCENE) and changes nothing.

An `Obstacle` keeps only its parts' world poses, so MOVE takes either
- ``pose``: the new pose (4x4, -> world) of the obstacle's reference frame, which
  is the frame of its first part (every part keeps its place relative to it), or
- ``transform``: a displacement (4x4, in the world frame) applied to every part.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.model import Obstacle, Part, Scene


class UpdateOperation(enum.IntEnum):
    """Values equal ``sarathi_msgs/SceneUpdate`` constants."""

    ADD = 0  # add, or replace the obstacle with the same id (keeping its place in the order)
    MOVE = 1
    REMOVE = 2
    CLEAR = 3  # remove every obstacle (the robot's pose stays)


@dataclasses.dataclass(frozen=True)
class SceneUpdate:
    """One change. Build it with `add`, `move`, `remove` or `clear`.

    Attributes:
        operation: what to do.
        obstacle_id: the obstacle MOVE and REMOVE act on (ADD: the obstacle's id).
        obstacle: ADD: the new obstacle.
        pose: MOVE: new pose of the obstacle's first part (4x4 -> world).
        transform: MOVE: or a world-frame displacement of every part (4x4).
    """

    operation: UpdateOperation
    obstacle_id: str = ""
    obstacle: Obstacle | None = None
    pose: np.ndarray | None = None
    transform: np.ndarray | None = None

    @staticmethod
    def add(obstacle: Obstacle) -> SceneUpdate:
        return SceneUpdate(UpdateOperation.ADD, obstacle.id, obstacle=obstacle)

    @staticmethod
    def move(obstacle_id: str, pose: np.ndarray | None = None, transform: np.ndarray | None = None) -> SceneUpdate:
        return SceneUpdate(UpdateOperation.MOVE, obstacle_id, pose=pose, transform=transform)

    @staticmethod
    def remove(obstacle_id: str) -> SceneUpdate:
        return SceneUpdate(UpdateOperation.REMOVE, obstacle_id)

    @staticmethod
    def clear() -> SceneUpdate:
        return SceneUpdate(UpdateOperation.CLEAR)


def _check_pose(matrix: np.ndarray | None, what: str) -> np.ndarray:
    pose = np.asarray(matrix, dtype=float) if matrix is not None else np.empty(0)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise SceneError(
            f"{what} must be a finite 4x4 transform, got shape {pose.shape}",
            hint="give a homogeneous transform, e.g. numpy.eye(4) with a translation",
        )
    rotation = pose[:3, :3]
    if (
        not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6)
        or np.linalg.det(rotation) <= 0
        or not np.allclose(pose[3], [0.0, 0.0, 0.0, 1.0])
    ):
        raise SceneError(
            f"{what} is not a rigid transform (rotation and translation)",
            hint="the upper-left 3x3 must be a rotation matrix and the last row 0 0 0 1",
        )
    return pose


def _unknown(scene: Scene, obstacle_id: str, operation: UpdateOperation) -> SceneError:
    ids = [o.id for o in scene.obstacles]
    listed = ", ".join(ids[:10]) + (", ..." if len(ids) > 10 else "") if ids else "none"
    return SceneError(
        f"cannot {operation.name.lower()} '{obstacle_id}': no obstacle has that id",
        hint=f"obstacles in scene revision {scene.revision}: {listed}",
    )


def apply_update(scene: Scene, update: SceneUpdate) -> Scene:
    """`scene` with `update` applied and its revision one higher.

    Raises:
        SceneError: an unknown id (MOVE, REMOVE), a missing or malformed obstacle or pose.
    """
    operation = UpdateOperation(update.operation)
    obstacles = list(scene.obstacles)
    index = next((i for i, o in enumerate(obstacles) if o.id == update.obstacle_id), None)
    if operation is UpdateOperation.ADD:
        obstacle = update.obstacle
        if obstacle is None or not isinstance(obstacle.id, str) or not obstacle.id:
            raise SceneError(
                "ADD needs an obstacle with a non-empty id", hint="use SceneUpdate.add(Obstacle(id, parts))"
            )
        if not obstacle.parts:
            raise SceneError(f"cannot add '{obstacle.id}': it has no parts", hint="give it at least one shape")
        for number, part in enumerate(obstacle.parts):
            _check_pose(part.pose, f"pose of part {number} of '{obstacle.id}'")
        index = next((i for i, o in enumerate(obstacles) if o.id == obstacle.id), None)
        if index is None:
            obstacles.append(obstacle)
        else:
            obstacles[index] = obstacle
    elif operation is UpdateOperation.MOVE:
        if index is None:
            raise _unknown(scene, update.obstacle_id, operation)
        if (update.pose is None) == (update.transform is None):
            raise SceneError(
                f"MOVE of '{update.obstacle_id}' needs exactly one of pose and transform",
                hint="pose: where its first part goes; transform: a displacement of every part",
            )
        moved = obstacles[index]
        if update.pose is not None:
            target = _check_pose(update.pose, f"the new pose of '{moved.id}'")
            displacement = target @ np.linalg.inv(moved.parts[0].pose) if moved.parts else np.eye(4)
        else:
            displacement = _check_pose(update.transform, f"the displacement of '{moved.id}'")
        parts = tuple(Part(part.shape, displacement @ part.pose) for part in moved.parts)
        obstacles[index] = dataclasses.replace(moved, parts=parts)
    elif operation is UpdateOperation.REMOVE:
        if index is None:
            raise _unknown(scene, update.obstacle_id, operation)
        del obstacles[index]
    else:
        obstacles = []
    return dataclasses.replace(scene, obstacles=tuple(obstacles), revision=scene.revision + 1)


def apply_updates(scene: Scene, updates) -> Scene:
    """Every update in order (revision + len(updates)); all or nothing."""
    for update in updates:
        scene = apply_update(scene, update)
    return scene
