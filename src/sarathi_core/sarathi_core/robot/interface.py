"""Robot plugin interface (group ``sarathi.robots``), after thesis table 5.3.

A robot plugin describes its robot (a URDF and which joints are active) and talks
to the robot's servers. Kinematics (FK/IK) are computed by the robot component
from the description, the same way for every robot.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable

import numpy as np

from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.plugins import Plugin


@dataclasses.dataclass(frozen=True)
class RobotDescription:
    """What the rest of the framework knows of a robot.

    Attributes:
        name: robot name (the URDF's).
        urdf: the URDF text.
        active_joints: joints used for planning and motion, in order.
        passive_joints: joints held during planning (a gripper), in order.
        tip_link: default link for Cartesian targets.
        base_frame: frame of Cartesian poses.
    """

    name: str
    urdf: str
    active_joints: tuple[str, ...]
    passive_joints: tuple[str, ...]
    tip_link: str
    base_frame: str

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.active_joints + self.passive_joints


@dataclasses.dataclass(frozen=True)
class RobotReading:
    """The newest state from the robot's servers.

    positions: every joint (active then passive), shape (n,), rad; setpoint: the
    arm controller's set-point for the active joints, shape (robot_dof,), rad.
    stamp_s: the server's clock, s; received_s: our monotonic clock at receipt, s.
    """

    stamp_s: float
    received_s: float
    positions: np.ndarray
    setpoint: np.ndarray
    moving: bool
    error: str = ""
    torques: np.ndarray | None = None


class RobotPlugin(Plugin):
    """A uniform interface to one robot: description, state, motion (thesis 5.5)."""

    GROUP = "sarathi.robots"
    INTERFACE_VERSION = 2

    #: called from the plugin's receive thread with every new reading
    on_reading: Callable[[RobotReading], None] | None = None

    @abc.abstractmethod
    def description(self) -> RobotDescription:
        """The robot's description; available after configure."""

    @abc.abstractmethod
    def reading(self) -> RobotReading | None:
        """The newest reading, or None if nothing has arrived yet."""

    @abc.abstractmethod
    def link_error(self) -> str:
        """ "" while the link to the servers is alive, else why it is not (one sentence)."""

    @abc.abstractmethod
    def goto_position(self, target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
        """Start moving the active joints to `target` (shape (robot_dof,), rad), at most
        `velocity` (rad/s) and `acceleration` (rad/s^2) per joint; returns at once."""

    def stream(self, positions: np.ndarray) -> None:
        """Make `positions` (shape (robot_dof,), rad) the active joints' set-point of the robot's
        next interpolation cycle (RSI-like streaming); returns at once. The robot component
        has checked them (`safety`); the robot holds the last one until the next.

        A robot that cannot stream keeps this default, which refuses with NOT_AVAILABLE.
        """
        raise NotAvailableError(
            f"the robot plugin {type(self).__name__} cannot stream set-points",
            hint="send PTP commands (JointCommand.PTP) or use goto_position, or load a "
            "robot plugin that streams (./sarathi plugins lists the robots)",
        )

    @abc.abstractmethod
    def move_passive(self, target: np.ndarray) -> None:
        """Start moving the passive joints (the gripper) to `target` (rad)."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Bring the robot to rest now."""

    @abc.abstractmethod
    def reset(self) -> None:
        """Clear a server-side error (e.g. after a lost link) so the robot can move again."""
