"""Controller plugin interface (group ``sarathi.controllers``)."""

from __future__ import annotations

import abc
import enum

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


class ControlStatus(enum.Enum):
    """What one control step reports (a step API, like ruckig's Result)."""

    WORKING = "working"
    FINISHED = "finished"
    ERROR = "error"


class ControllerPlugin(Plugin):
    """Moves the robot along a path (thesis 5.3)."""

    GROUP = "sarathi.controllers"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def set_path(self, waypoints: np.ndarray) -> int:
        """Take the path to follow, shape (n, dof), rad; returns the number of set-points."""

    @abc.abstractmethod
    def update(self, position: np.ndarray, stamp_s: float) -> ControlStatus:
        """One control step with the measured position (shape (dof,), rad) at `stamp_s`."""


PendingController = pending_plugin(ControllerPlugin, "motion control",
                                   "the trajectory generation and control issue")
