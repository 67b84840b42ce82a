"""Interpolator plugin interface (group ``sarathi.interpolators``), version 2.

An interpolator turns a timed trajectory (a few knots, or the trajectory
generator's samples) into set-points every control period (thesis 5.1.1), within
the joints' limits. Version 1 (one set-point at a time, `set_point(t_s)`) is gone:
a plugin now returns every set-point of the trajectory at once.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from sarathi_control.motion_controller.interface import Trajectory
from sarathi_core.framework.plugins import Plugin


@dataclasses.dataclass(frozen=True)
class TimedTrajectory:
    """The trajectory to interpolate, n knots of dof joints.

    times: shape (n,), s from the start, times[0] = 0, strictly increasing;
    positions: shape (n, dof), rad; velocities: shape (n, dof), rad/s, or None when
    unknown; accelerations: shape (n, dof), rad/s^2, or None when unknown.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """s."""
        return float(self.times[-1])

    @property
    def ends_at_rest(self) -> bool:
        """True if the last knot's velocities are zero (or unknown: then it is taken to end at rest)."""
        return self.velocities is None or not np.any(self.velocities[-1])


@dataclasses.dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, shape (dof,) each, finite and > 0.

    velocity: rad/s; acceleration: rad/s^2; jerk: rad/s^3, or None, in which case a
    method that needs one derives it from its own parameters (e.g. ``ruckig.jerk_ratio``).
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray | None = None


#: Dense set-points, m samples of dof joints: times shape (m,), s from the start, times[0] = 0,
#: every `period_s` apart but the last interval, which is at most period_s (to 1e-6 of it): the
#: last sample is the end of the motion; positions, velocities, accelerations shape (m, dof), rad,
#: rad/s, rad/s^2. The motion controller's own type for what it plays back, so that an
#: interpolator's result needs no conversion there.
SetPoints = Trajectory


class InterpolatorPlugin(Plugin):
    """A set-point every control period from the active trajectory (thesis 5.1.1)."""

    GROUP = "sarathi.interpolators"
    INTERFACE_VERSION = 2

    @abc.abstractmethod
    def interpolate(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> SetPoints:
        """Set-points every `period_s` (s, > 0) along `trajectory`, within `limits`.

        The first set-point is the first knot, the last one the last knot exactly (at
        rest if the trajectory ends at rest). Each plugin states how closely it follows
        the knots in between and when its timing may differ from the knots' times.

        Raises:
            SarathiError: INVALID_REQUEST (empty trajectory, times not increasing from 0,
                wrong shapes, bad limits, period <= 0, too many set-points) or
                INVALID_JOINT_VALUES (a value that is not finite), with a hint; a plugin
                may add its own (e.g. JOINT_LIMITS_VIOLATED).
        """
