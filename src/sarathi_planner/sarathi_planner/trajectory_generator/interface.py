"""Trajectory generator plugin interface (group ``sarathi.trajectory_generators``)."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_core.framework.plugins import Plugin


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
class Trajectory:
    """A timed path, sampled at a constant period.

    times: shape (n,), s from the start, times[0] = 0; positions, velocities and
    accelerations: shape (n, dof), rad, rad/s, rad/s^2. The first sample is the
    first waypoint and the last sample the last waypoint, both at rest.
    waypoint_times: shape (m,), s, when the trajectory passes each of the m path
    points it was given (a dropped duplicate shares its predecessor's time); None
    if the generator does not pass through them.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    waypoint_times: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """s."""
        return float(self.times[-1])


class TrajectoryGeneratorPlugin(Plugin):
    """Imposes a timing law on a path (thesis 3.2)."""

    GROUP = "sarathi.trajectory_generators"
    INTERFACE_VERSION = 2

    @abc.abstractmethod
    def generate(self, waypoints: np.ndarray, limits: TimingLimits,
                 sample_period_s: float | None = None) -> Trajectory:
        """Time the path `waypoints` (shape (n, dof), n >= 2, rad) within `limits`.

        The result is sampled every `sample_period_s` (s), or at the plugin's own
        period when None. Raises a SarathiError (INVALID_REQUEST, INVALID_JOINT_VALUES,
        JOINT_LIMITS_VIOLATED, TRAJECTORY_GENERATION_FAILED) when it cannot.
        """
