"""A robot's joint limits from its URDF, as timing and interpolation need them for a path's joints.

Position and velocity limits come from the robot description (URDF). URDFs carry
no acceleration limits; like the robot component (its ``acceleration_ratio``
parameter, default 2 /s, which sizes the accelerations of its point-to-point
motions), a joint's acceleration limit is `acceleration_ratio` times its
velocity limit, unless `acceleration_limits` gives it explicitly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError


@dataclasses.dataclass(frozen=True)
class TimingLimits:
    """Per-joint limits, shape (dof,) each.

    velocity: rad/s and acceleration: rad/s^2, both > 0 and already scaled by the
    request; position_lower/position_upper: rad, or None when the path's positions
    need not be checked against position limits.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    position_lower: np.ndarray | None = None
    position_upper: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class RobotLimits:
    """Limits of every joint of a robot, in its description's joint order.

    joint_names: shape (n,); lower, upper: rad; velocity: rad/s; all shape (n,).
    """

    robot_name: str
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    @classmethod
    def from_urdf(cls, urdf: str) -> RobotLimits:
        """The limits of the URDF text `urdf` (every non-mimic joint).

        Raises:
            SarathiError: INVALID_REQUEST if the URDF cannot be used, or a joint has no
                velocity limit > 0.
        """
        import xml.etree.ElementTree as ElementTree

        from sarathi_core.robot.kinematics import Kinematics

        kinematics = Kinematics(urdf)
        try:
            name = ElementTree.fromstring(urdf).get("name", "robot")
        except ElementTree.ParseError:
            name = "robot"
        velocity = np.array(kinematics.velocity_limits_rad_s, dtype=float)
        missing = [j for j, v in zip(kinematics.joint_names, velocity) if not (math.isfinite(v) and v > 0.0)]
        if missing:
            raise SarathiError(
                f"the robot description gives no velocity limit > 0 for: {', '.join(missing)}",
                code=ErrorCode.INVALID_REQUEST,
                hint="add <limit velocity=...> to those joints of the URDF",
            )
        return cls(
            name,
            kinematics.joint_names,
            np.array(kinematics.lower_limits_rad, dtype=float),
            np.array(kinematics.upper_limits_rad, dtype=float),
            velocity,
        )

    def acceleration(self, ratio: float, explicit: Sequence[float] = ()) -> np.ndarray:
        """Acceleration limits of every joint, rad/s^2: `explicit[i]` where it is > 0, else
        `ratio` (1/s) times the joint's velocity limit.

        Raises:
            SarathiError: INVALID_PARAMETER if `explicit` has more values than the robot has joints.
        """
        values = np.asarray(list(explicit), dtype=float)
        if len(values) > len(self.joint_names):
            raise SarathiError(
                f"acceleration_limits has {len(values)} values but {self.robot_name} has "
                f"{len(self.joint_names)} joints",
                code=ErrorCode.INVALID_PARAMETER,
                hint=f"give at most one value per joint, in this order: {', '.join(self.joint_names)}",
            )
        derived = self.velocity * ratio
        derived[: len(values)] = np.where(values > 0.0, values, derived[: len(values)])
        return derived

    def for_joints(
        self, names: Sequence[str], acceleration: np.ndarray, velocity_scaling: float, acceleration_scaling: float
    ) -> TimingLimits:
        """The limits of the joints `names` (in that order), scaled.

        Raises:
            SarathiError: INVALID_JOINT_NAMES for a name the robot does not have, a repeated
                name or no names.
        """
        if not names:
            raise SarathiError(
                "the path names no joints",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint=f"set path.joint_names, e.g. to: {', '.join(self.joint_names)}",
            )
        unknown = [n for n in names if n not in self.joint_names]
        if unknown:
            raise SarathiError(
                f"{self.robot_name} has no joint {', '.join(repr(n) for n in unknown)}",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint=f"its joints are: {', '.join(self.joint_names)}",
            )
        if len(set(names)) != len(names):
            repeated = sorted({n for n in names if list(names).count(n) > 1})
            raise SarathiError(
                f"the path names joint(s) {', '.join(repeated)} more than once",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint="name each joint once",
            )
        index = [self.joint_names.index(n) for n in names]
        return TimingLimits(
            velocity=self.velocity[index] * velocity_scaling,
            acceleration=acceleration[index] * acceleration_scaling,
            position_lower=self.lower[index],
            position_upper=self.upper[index],
        )
