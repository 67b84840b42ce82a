"""What the path planner knows of the world: robot, its state, the scene (pure Python, no ROS).

`PlanningWorld` keeps the robot's URDF and kinematics, the latest joint state, the
scene, and a collision checker that is rebuilt only when one of them changes in a
way that matters (scene revision, robot, held passive joint values).
"""

from __future__ import annotations

import pathlib
import threading
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_planner.scene.loaders import load_scene
from sarathi_planner.scene.model import Scene
from sarathi_planner.scene.updates import apply_update

if TYPE_CHECKING:  # imported where used: both load pinocchio
    from sarathi_core.robot.kinematics import Kinematics
    from sarathi_planner.collision.checker import CollisionChecker

#: a held (passive) joint must move more than this for the checker to be rebuilt: encoder
#: noise must not cost a rebuild (~0.5 s) per request; 2 mrad is 0.2 mm at an SDH fingertip
HELD_TOLERANCE_RAD = 2e-3
#: held joints are taken from a running mean of their samples (weight of the newest), which
#: brings 1 mrad of encoder noise down to ~0.2 mrad; two noisy samples differed by more than
#: HELD_TOLERANCE_RAD in one of 7 hand joints for most requests, and each rebuilt the checker
HELD_SMOOTHING = 0.1
#: a held joint this far from its mean has moved (a grasp): the mean restarts at the sample
HELD_JUMP_RAD = 5e-3


class PlanningWorld:
    """Robot + state + scene, and the checker built from them."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self.urdf = ""
        self.robot_name = ""
        self.base_frame = "base_link"
        self.kinematics: Kinematics | None = None
        self.active_joints: tuple[str, ...] = ()
        self.scene = Scene()
        self._scene_set = False
        self._names: tuple[str, ...] = ()
        self._positions = np.zeros(0)
        self._held_mean = np.zeros(0)  # running mean of every joint's samples; used for held joints
        # (checker, (scene revision, urdf), held joint values) it was built for
        self._checker: tuple[CollisionChecker, tuple[int, str], np.ndarray] | None = None

    # ------------------------------------------------------------------ robot
    def set_robot(self, urdf: str, held_joints: tuple[str, ...] = ()) -> None:
        """Adopt a robot; `held_joints` (those it has) stay at their current values while planning."""
        from sarathi_core.robot.kinematics import Kinematics

        root = ElementTree.fromstring(urdf)
        name = root.get("name", "robot")
        passive = set(held_joints)
        kinematics = Kinematics(urdf)
        active = tuple(j for j in kinematics.joint_names if j not in passive)
        with self._lock:
            self.urdf, self.robot_name = urdf, name
            self.kinematics = Kinematics(urdf, active_joints=active)
            self.active_joints = active
            children = {
                child.get("link") for child in (j.find("child") for j in root.findall("joint")) if child is not None
            }
            links = [link.get("name") for link in root.findall("link")]
            self.base_frame = next((link for link in links if link is not None and link not in children), "base_link")
            self._checker = None

    def require_robot(self) -> Kinematics:
        """The robot's kinematics; NotReadyError before `set_robot`."""
        if self.kinematics is None:
            raise NotReadyError(
                "the path planner has no robot yet (nothing on /robot_description)",
                hint="start the robot component; it publishes /robot_description",
            )
        return self.kinematics

    def set_joint_state(self, names: Sequence[str], positions: npt.ArrayLike) -> None:
        """The latest joint state; shape (len(names),), rad. Also updates the held joints' running mean."""
        values = np.asarray(positions, dtype=float)
        with self._lock:
            key = tuple(names)
            mean = self._held_mean
            if key != self._names or mean.shape != values.shape or not np.isfinite(mean).all():
                mean = values.copy()
            else:
                mean = np.where(np.abs(values - mean) > HELD_JUMP_RAD, values, mean + HELD_SMOOTHING * (values - mean))
            self._names, self._positions, self._held_mean = key, values, mean

    def joint_state(self) -> tuple[tuple[str, ...], np.ndarray]:
        with self._lock:
            return self._names, self._positions.copy()

    def current(self) -> np.ndarray:
        """Every joint of the model (its order): active joints from the latest /joint_states, held
        joints from their running mean (see HELD_SMOOTHING)."""
        kinematics = self.require_robot()
        with self._lock:
            names = self._names
            positions = np.where(self._held_mask(names), self._held_mean, self._positions)
        if not names:
            raise NotReadyError(
                "no robot state yet (nothing on /joint_states)",
                hint="is the robot component active? './sarathi status robot'",
            )
        index = {n: i for i, n in enumerate(names)}
        missing = [j for j in kinematics.joint_names if j not in index]
        if missing:
            raise NotReadyError(
                f"/joint_states lacks {', '.join(missing)}",
                hint="the robot on /robot_description and on /joint_states differ",
            )
        return np.array([positions[index[j]] for j in kinematics.joint_names])

    def active_limits(self) -> tuple[np.ndarray, np.ndarray]:
        kinematics = self.require_robot()
        idx = kinematics.active_indices
        return kinematics.lower_limits_rad[idx].copy(), kinematics.upper_limits_rad[idx].copy()

    # ------------------------------------------------------------------ scene
    def set_scene(self, scene: Scene) -> None:
        with self._lock:
            revision = self.scene.revision + 1
            self.scene = Scene(scene.obstacles, scene.robot_pose, scene.robot_file, revision)
            self._scene_set = True

    def set_scene_file(self, path: str) -> None:
        self.set_scene(load_scene(pathlib.Path(path)))

    def apply_update(self, update) -> None:
        with self._lock:
            self.scene = apply_update(self.scene, update)
            self._scene_set = True

    # ---------------------------------------------------------------- checker
    def checker(self, start_state=None) -> tuple[CollisionChecker, np.ndarray]:
        """(collision checker for the current scene and held hand, start of the active joints)."""
        from sarathi_planner.collision.checker import CollisionChecker

        if not self._scene_set:
            raise NotReadyError(
                "no scene is set: nothing is planned or checked for collisions before one is",
                hint="load one with './sarathi scene load config/scenes/appendix_b.yaml' (service "
                "/sarathi/set_scene), or give the path_planner a scene_file in the system config; "
                "a scene without obstacles is a YAML file holding 'obstacles: []'",
            )
        q = self.current()
        kinematics = self.require_robot()
        if start_state is not None and start_state.name:
            q = _merge(q, kinematics.joint_names, list(start_state.name), list(start_state.position))
        held = q[self._passive_indices()]
        key = (self.scene.revision, self.urdf)
        with self._lock:
            built = self._checker
            if built is None or built[1] != key or np.any(np.abs(built[2] - held) > HELD_TOLERANCE_RAD):
                checker = CollisionChecker(self.urdf, self.scene.robot_pose, self.scene, q, self.active_joints)
                built = self._checker = (checker, key, held)
        return built[0], q[kinematics.active_indices].copy()

    def _held_mask(self, names: tuple[str, ...]) -> np.ndarray:
        """True for the held (not active) joints among `names`."""
        return np.array([n not in self.active_joints for n in names], dtype=bool)

    def _passive_indices(self) -> list[int]:
        return [i for i, n in enumerate(self.require_robot().joint_names) if n not in self.active_joints]

    # -------------------------------------------------------------- key points
    def resolve_key_point(self, key_point, start: np.ndarray, checker, solutions: int) -> np.ndarray:
        """Active joint values a key point asks for; a Cartesian one through IK, the first
        collision-free of several solutions (closest to `start` first)."""
        from sarathi_msgs.msg import KeyPoint

        full = self.current()
        kinematics = self.require_robot()
        full[kinematics.active_indices] = start
        if key_point.type == KeyPoint.JOINT:
            if not key_point.joint_names and len(key_point.positions) != len(self.active_joints):
                raise SarathiError(
                    f"{len(key_point.positions)} joint values for {len(self.active_joints)} active joints",
                    code=ErrorCode.INVALID_JOINT_VALUES,
                    hint=f"give {len(self.active_joints)} values ({', '.join(self.active_joints)}), "
                    "or name the joints you give",
                )
            q = _merge(
                full,
                kinematics.joint_names,
                list(key_point.joint_names) or list(self.active_joints[: len(key_point.positions)]),
                list(key_point.positions),
            )
            return q[kinematics.active_indices]
        if key_point.type != KeyPoint.CARTESIAN:
            raise SarathiError(
                f"unknown key point type {key_point.type}",
                code=ErrorCode.INVALID_REQUEST,
                hint="use KeyPoint.JOINT (0) or KeyPoint.CARTESIAN (1)",
            )
        from sarathi_core.robot.poses import pose_to_matrix

        frame = key_point.pose.header.frame_id.lstrip("/")
        if frame not in ("", self.base_frame, "world"):
            raise SarathiError(
                f"key point poses must be in '{self.base_frame}' or 'world', not '{frame}'",
                code=ErrorCode.INVALID_FRAME,
                hint="set the pose's header.frame_id",
            )
        try:
            target = pose_to_matrix(key_point.pose.pose)
        except ValueError as exc:
            raise SarathiError(
                f"bad pose: {exc}",
                code=ErrorCode.INVALID_REQUEST,
                hint="give a finite position and a unit quaternion ((0, 0, 0, 1): no rotation)",
            ) from exc
        if frame == "world":
            target = np.linalg.inv(self.scene.robot_pose) @ target
        link = key_point.link_name or None
        found = kinematics.solutions(target, link, seed=full, max_solutions=solutions)
        for solution in found:
            q = solution.q[kinematics.active_indices]
            if checker.is_valid(q):
                return q
        raise SarathiError(
            f"every IK solution of the Cartesian key point ({len(found)} tried) is in collision",
            code=ErrorCode.GOAL_IN_COLLISION,
            hint="move the pose away from the obstacles, or raise ik_solutions",
        )


def _merge(q: np.ndarray, joints: tuple[str, ...], names: list[str], values: list[float]) -> np.ndarray:
    q = q.copy()
    if len(names) != len(values):
        raise SarathiError(
            f"{len(names)} joint names but {len(values)} values",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="give one value per joint",
        )
    for name, value in zip(names, values, strict=True):  # lengths checked above
        if name not in joints:
            raise SarathiError(
                f"the robot has no joint '{name}'",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint=f"joints: {', '.join(joints)}",
            )
        if not np.isfinite(value):
            raise SarathiError(
                f"{name} = {value} is not a finite number",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="check the values you send",
            )
        q[joints.index(name)] = value
    return q
