"""The client's types (`sarathi_core.client.types`) to sarathi_msgs and back."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, PoseStamped
from sensor_msgs.msg import JointState
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_core.client.types import (
    ComponentInfo,
    ErrorInfo,
    Feedback,
    JointKeyPoint,
    KeyPoint,
    LinkPose,
    Obstacle,
    Part,
    Trajectory,
    frozen,
)
from sarathi_core.framework.errors import ErrorCode
from sarathi_core.ros.messages import ACTIVITY_NAMES
from sarathi_msgs.msg import ComponentStatus, SceneObject
from sarathi_msgs.msg import KeyPoint as KeyPointMsg

_PRIMITIVES = {"box": SolidPrimitive.BOX, "sphere": SolidPrimitive.SPHERE, "cylinder": SolidPrimitive.CYLINDER}


def pose_msg(xyz: Sequence[float], quat_xyzw: Sequence[float]) -> Pose:
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in xyz)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in quat_xyzw)
    return msg


def pose_of(msg: Pose) -> tuple[np.ndarray, np.ndarray]:
    """(xyz, quat_xyzw) of a geometry_msgs/Pose."""
    p, q = msg.position, msg.orientation
    return frozen([p.x, p.y, p.z]), frozen([q.x, q.y, q.z, q.w])


def key_point_msg(point: KeyPoint) -> KeyPointMsg:
    if isinstance(point, JointKeyPoint):
        return KeyPointMsg(
            type=KeyPointMsg.JOINT,
            joint_names=list(point.names),
            positions=point.positions.tolist(),
            position_tolerance=point.tolerance,
        )
    msg = KeyPointMsg(
        type=KeyPointMsg.CARTESIAN,
        link_name=point.link,
        pose=PoseStamped(pose=pose_msg(point.xyz, point.quat_xyzw)),
        position_tolerance=point.position_tolerance,
        orientation_tolerance=point.orientation_tolerance,
    )
    msg.pose.header.frame_id = point.frame
    return msg


def joint_state_msg(point: JointKeyPoint | None) -> JointState:
    """A start state (empty: the robot's current state)."""
    if point is None:
        return JointState()
    return JointState(name=list(point.names), position=point.positions.tolist())


def path_msg(joint_names: Sequence[str], path: np.ndarray) -> JointTrajectory:
    return JointTrajectory(
        joint_names=list(joint_names), points=[JointTrajectoryPoint(positions=row.tolist()) for row in np.asarray(path)]
    )


def trajectory_msg(trajectory: Trajectory) -> JointTrajectory:
    msg = JointTrajectory(joint_names=list(trajectory.joint_names))
    for k, t in enumerate(trajectory.times):
        point = JointTrajectoryPoint(positions=trajectory.positions[k].tolist())
        if trajectory.velocities.shape[0]:
            point.velocities = trajectory.velocities[k].tolist()
        if trajectory.accelerations.shape[0]:
            point.accelerations = trajectory.accelerations[k].tolist()
        seconds = int(t)
        point.time_from_start = Duration(sec=seconds, nanosec=int(round((float(t) - seconds) * 1e9)))
        msg.points.append(point)
    return msg


def path_of(msg: JointTrajectory) -> np.ndarray:
    """Positions of a JointTrajectory, shape (n, dof)."""
    dof = len(msg.joint_names) or (len(msg.points[0].positions) if msg.points else 0)
    return frozen(np.array([p.positions for p in msg.points], float).reshape(len(msg.points), dof))


def trajectory_of(msg: JointTrajectory) -> Trajectory:
    path = path_of(msg)
    n, dof = path.shape

    def column(name: str) -> np.ndarray:
        rows = [getattr(p, name) for p in msg.points]
        if not n or any(len(r) != dof for r in rows):
            return frozen(np.zeros((0, dof)))
        return frozen(np.array(rows, float))

    times = frozen([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points])
    return Trajectory(times, path, column("velocities"), column("accelerations"), joint_names=tuple(msg.joint_names))


def error_info(msg: Any) -> ErrorInfo:
    try:
        code = ErrorCode(msg.val)
    except ValueError:
        code = ErrorCode.FAILURE
    return ErrorInfo(code, msg.message, msg.hint)


def component_info(msg: ComponentStatus) -> ComponentInfo:
    return ComponentInfo(
        msg.name,
        msg.node,
        msg.lifecycle_state.label,
        msg.plugin,
        msg.plugin_loaded,
        tuple(msg.available_plugins),
        ACTIVITY_NAMES.get(msg.activity, "?"),
        msg.activity_detail,
        error_info(msg.last_error),
        {kv.key: kv.value for kv in msg.values},
    )


def link_pose(msg: PoseStamped, link: str) -> LinkPose:
    xyz, quat = pose_of(msg.pose)
    return LinkPose(link, msg.header.frame_id, xyz, quat)


def feedback(
    stage: str, progress: float, tracking_error: float = 0.0, actual: JointState | None = None, detail: str = ""
) -> Feedback:
    names = tuple(actual.name) if actual is not None else ()
    positions = frozen(list(actual.position) if actual is not None else [])
    return Feedback(stage, float(progress), float(tracking_error), names, positions, detail)


# ---------------------------------------------------------------- obstacles
def obstacle_msg(obstacle: Obstacle) -> SceneObject:
    msg = SceneObject(id=obstacle.id, visual_only=obstacle.visual_only)
    msg.header.frame_id = obstacle.frame
    msg.pose.orientation.w = 1.0
    for part in obstacle.parts:
        if part.kind == "mesh":
            msg.meshes.append(
                Mesh(
                    vertices=[Point(x=float(x), y=float(y), z=float(z)) for x, y, z in part.vertices],
                    triangles=[MeshTriangle(vertex_indices=[int(i) for i in t]) for t in part.triangles],
                )
            )
            msg.mesh_poses.append(pose_msg(part.xyz, part.quat_xyzw))
            continue
        dimensions = list(part.dimensions)
        if part.kind == "cylinder":  # ours: (radius, height); shape_msgs: by its index constants
            radius, height = dimensions
            dimensions = [0.0, 0.0]
            dimensions[SolidPrimitive.CYLINDER_RADIUS], dimensions[SolidPrimitive.CYLINDER_HEIGHT] = radius, height
        msg.primitives.append(SolidPrimitive(type=_PRIMITIVES[part.kind], dimensions=dimensions))
        msg.primitive_poses.append(pose_msg(part.xyz, part.quat_xyzw))
    return msg


def obstacle_of(msg: SceneObject) -> Obstacle:
    """A SceneObject of get_scene as an Obstacle (get_scene gives each object the identity pose and
    its parts' poses in the robot's base frame)."""
    parts = []
    kinds = {v: k for k, v in _PRIMITIVES.items()}
    for primitive, pose in zip(msg.primitives, msg.primitive_poses):
        kind = kinds.get(primitive.type, "box")
        dimensions = list(primitive.dimensions)
        if kind == "cylinder":
            dimensions = [dimensions[SolidPrimitive.CYLINDER_RADIUS], dimensions[SolidPrimitive.CYLINDER_HEIGHT]]
        parts.append(Part(kind, tuple(dimensions), *pose_of(pose)))
    for mesh, pose in zip(msg.meshes, msg.mesh_poses):
        vertices = frozen(np.array([[p.x, p.y, p.z] for p in mesh.vertices], float).reshape(-1, 3))
        triangles = frozen(
            np.array([list(t.vertex_indices) for t in mesh.triangles], np.int64).reshape(-1, 3), np.int64
        )
        parts.append(Part("mesh", (), *pose_of(pose), vertices=vertices, triangles=triangles))
    return Obstacle(msg.id, tuple(parts), msg.header.frame_id, msg.visual_only)
