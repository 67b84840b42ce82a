"""Robot plugin interface (group ``sarathi.robots``), after thesis table 5.3."""

from __future__ import annotations

import abc

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


class RobotPlugin(Plugin):
    """A uniform interface to one robot: state, motion, kinematics (thesis 5.5)."""

    GROUP = "sarathi.robots"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def joint_names(self) -> tuple[str, ...]:
        """All joints, active first then passive (gripper)."""

    @abc.abstractmethod
    def get_position(self) -> np.ndarray:
        """Current joint positions, shape (robot_dof + gripper_dof,), rad."""

    @abc.abstractmethod
    def goto_position(self, target: np.ndarray, velocity_scaling: float) -> None:
        """Start moving the active joints to `target` (shape (robot_dof,), rad)."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Bring the robot to rest now."""


PendingRobot = pending_plugin(RobotPlugin, "robot communication",
                              "the robot and simulator issue (KUKA KR5 sixx R850 + Schunk SDH)")
