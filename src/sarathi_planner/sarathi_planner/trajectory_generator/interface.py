"""Trajectory generator plugin interface (group ``sarathi.trajectory_generators``)."""

from __future__ import annotations

import abc

import numpy as np

from sarathi_core.framework.plugins import Plugin
from sarathi_core.framework.trajectory import Trajectory  # noqa: F401 - what generate returns
from sarathi_core.robot.limits import TimingLimits  # noqa: F401 - what generate takes


class TrajectoryGeneratorPlugin(Plugin):
    """Imposes a timing law on a path (thesis 3.2)."""

    GROUP = "sarathi.trajectory_generators"
    INTERFACE_VERSION = 2

    @abc.abstractmethod
    def generate(self, waypoints: np.ndarray, limits: TimingLimits, sample_period_s: float | None = None) -> Trajectory:
        """Time the path `waypoints` (shape (n, dof), n >= 2, rad) within `limits`.

        The trajectory starts at the first waypoint and ends at the last, both at rest, sampled
        at a constant period, with `waypoint_times` where the generator passes through them.

        The result is sampled every `sample_period_s` (s), or at the plugin's own
        period when None. Raises a SarathiError (INVALID_REQUEST, INVALID_JOINT_VALUES,
        JOINT_LIMITS_VIOLATED, TRAJECTORY_GENERATION_FAILED) when it cannot.
        """
