"""The one timed-trajectory type of the framework (pure, no ROS).

The trajectory generator returns it, the interpolator fills it with dense set-points,
the motion controller plays it back and the client library hands it to users.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """A timed motion of dof joints, m samples.

    Attributes:
        times: shape (m,), s from the start, increasing (times[0] = 0 where a generator made it).
        positions: shape (m, dof), rad.
        velocities: shape (m, dof), rad/s (or (0, dof) when the trajectory has none).
        accelerations: shape (m, dof), rad/s^2 (or (0, dof) when the trajectory has none).
        waypoint_times: shape (k,), s, when the trajectory passes each of the k path points it
            was timed on (a dropped duplicate shares its predecessor's time); None if unknown.
        joint_names: the columns of the arrays; () where the context gives them (the active joints).
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    waypoint_times: np.ndarray | None = None
    joint_names: tuple[str, ...] = ()

    @property
    def duration(self) -> float:
        """s, 0 for an empty trajectory."""
        return float(self.times[-1]) if self.times.size else 0.0
