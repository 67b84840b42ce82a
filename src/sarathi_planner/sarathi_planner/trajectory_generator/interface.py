"""Trajectory generator plugin interface (group ``sarathi.trajectory_generators``)."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


@dataclasses.dataclass(frozen=True)
class TimingLimits:
    """Per-joint limits, shape (dof,): rad/s, rad/s^2 (already scaled by the request)."""

    velocity: np.ndarray
    acceleration: np.ndarray


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """times shape (n,), s from start; positions/velocities/accelerations shape (n, dof)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


class TrajectoryGeneratorPlugin(Plugin):
    """Imposes a timing law on a path (thesis 3.2)."""

    GROUP = "sarathi.trajectory_generators"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def generate(self, waypoints: np.ndarray, limits: TimingLimits) -> Trajectory:
        """Time the path `waypoints` (shape (n, dof), rad) within `limits`."""


PendingTrajectoryGenerator = pending_plugin(TrajectoryGeneratorPlugin, "trajectory generation",
                                            "the trajectory generation and control issue")
