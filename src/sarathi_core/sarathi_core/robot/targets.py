"""Key points and joint states from messages -> full joint vectors, with clear refusals."""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Pose, PoseStamped
from sensor_msgs.msg import JointState

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, SarathiError
from sarathi_core.robot.interface import RobotDescription
from sarathi_core.robot.kinematics import Kinematics
from sarathi_core.robot.poses import pose_to_matrix
from sarathi_msgs.msg import KeyPoint


def merge_joint_state(state: JointState, description: RobotDescription, base: np.ndarray) -> np.ndarray:
    """`base` (all joints) with the joints named in `state` replaced; empty names = active order."""
    return merge(list(state.name), list(state.position), description, base)


def merge(names: list[str], values: list[float], description: RobotDescription, base: np.ndarray) -> np.ndarray:
    joints = description.joint_names
    if not all(isinstance(v, float) and math.isfinite(v) for v in values):
        raise SarathiError(
            "joint values must be finite numbers (got NaN or infinity)",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="check the values you send",
        )
    q = np.array(base, dtype=float)
    if not names:
        if len(values) not in (0, len(description.active_joints), len(joints)):
            raise SarathiError(
                f"{len(values)} joint values given; {description.name} takes "
                f"{len(description.active_joints)} (active) or {len(joints)} (all)",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint=f"give values for: {', '.join(description.active_joints)}, or name the joints",
            )
        q[: len(values)] = values
        return q
    if len(names) != len(values):
        raise SarathiError(
            f"{len(names)} joint names but {len(values)} values",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="give one value per joint name",
        )
    unknown = [n for n in names if n not in joints]
    if unknown:
        raise SarathiError(
            f"{description.name} has no joint(s): {', '.join(unknown)}",
            code=ErrorCode.INVALID_JOINT_NAMES,
            hint=f"joints: {', '.join(joints)}",
        )
    for name, value in zip(names, values):
        q[joints.index(name)] = value
    return q


def check_limits(
    q: np.ndarray, kinematics: Kinematics, description: RobotDescription, current: np.ndarray | None = None
) -> None:
    """Refuse joint values beyond the limits; joints left at `current` are not judged
    (a measured value may sit a hair outside a limit through encoder noise)."""
    lower, upper = kinematics.lower_limits_rad, kinematics.upper_limits_rad
    judged = range(len(q)) if current is None else [i for i in range(len(q)) if q[i] != current[i]]
    bad = [i for i in judged if not lower[i] - 1e-9 <= q[i] <= upper[i] + 1e-9]
    if bad:
        details = "; ".join(
            f"{description.joint_names[i]} = {q[i]:.4f} rad is outside [{lower[i]:.4f}, {upper[i]:.4f}]" for i in bad
        )
        raise SarathiError(
            f"target outside the joint limits: {details}",
            code=ErrorCode.JOINT_LIMITS_VIOLATED,
            hint="choose a target within the limits (the URDF on /robot_description lists them)",
        )


def pose_in_base(pose: PoseStamped, description: RobotDescription) -> Pose:
    frame = pose.header.frame_id.lstrip("/")
    if frame not in ("", description.base_frame):
        raise SarathiError(
            f"poses must be in the robot's base frame '{description.base_frame}', got '{frame}'",
            code=ErrorCode.INVALID_FRAME,
            hint=f"set header.frame_id to '{description.base_frame}' or leave it empty",
        )
    return pose.pose


#: a target farther than this from the base is a mistake, not a pose any arm reaches, m
MAX_TARGET_DISTANCE_M = 1000.0


def target_matrix(pose: PoseStamped, description: RobotDescription) -> np.ndarray:
    """The 4x4 matrix of a target pose in the robot's base frame (m).

    Raises:
        SarathiError: INVALID_FRAME for another frame; INVALID_REQUEST for a position that is not
            finite or farther than MAX_TARGET_DISTANCE_M, or a quaternion that is zero or not finite.
    """
    try:
        target = pose_to_matrix(pose_in_base(pose, description))
    except ValueError as exc:
        raise SarathiError(
            f"bad pose: {exc}", code=ErrorCode.INVALID_REQUEST, hint="give a finite position and a non-zero quaternion"
        ) from exc
    distance = math.hypot(*target[:3, 3])  # hypot: a huge coordinate must not overflow the norm
    if distance > MAX_TARGET_DISTANCE_M:
        raise SarathiError(
            f"the target is {distance:.3g} m from the robot's base",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"give the position in metres in the base frame '{description.base_frame}' (not millimetres)",
        )
    return target


def resolve_key_point(
    key_point: KeyPoint, description: RobotDescription, kinematics: Kinematics, current: np.ndarray
) -> np.ndarray:
    """The full joint vector a key point asks for (Cartesian through IK from `current`)."""
    if key_point.type == KeyPoint.JOINT:
        if not key_point.positions:
            raise InvalidRequestError(
                "the joint key point has no positions", hint=f"give values for {', '.join(description.active_joints)}"
            )
        q = merge(list(key_point.joint_names), list(key_point.positions), description, current)
    elif key_point.type == KeyPoint.CARTESIAN:
        link = key_point.link_name or description.tip_link
        target = target_matrix(key_point.pose, description)
        kwargs = {}
        if key_point.position_tolerance:
            kwargs["position_tolerance"] = key_point.position_tolerance
        if key_point.orientation_tolerance:
            kwargs["orientation_tolerance"] = key_point.orientation_tolerance
        q = kinematics.ik(target, link, seed=current, **kwargs).q
    else:
        raise InvalidRequestError(
            f"unknown key point type {key_point.type}", hint="use KeyPoint.JOINT (0) or KeyPoint.CARTESIAN (1)"
        )
    check_limits(q, kinematics, description, current)
    return q


def ik_solutions(kinematics: Kinematics, target: np.ndarray, link: str, seed: np.ndarray, count: int, **kwargs) -> list:
    """Up to `count` IK solutions, best first."""
    if count > 1 and hasattr(kinematics, "solutions"):
        return list(kinematics.solutions(target, link, seed=seed, max_solutions=count, **kwargs))
    return [kinematics.ik(target, link, seed=seed, **kwargs)]
