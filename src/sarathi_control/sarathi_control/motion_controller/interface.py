"""Controller plugin interface (group ``sarathi.controllers``): a step API, pure Python.

The motion controller node calls `set_path` (a path controller, INPUT "path") or
`set_trajectory` (a trajectory controller, INPUT "trajectory": dense set-points from
the interpolator) once per motion, then `update` every control period with the
newest robot sample; each step may return a set-point for the robot, sent as a
point-to-point target (COMMAND_MODE "ptp") or as the next cycle's set-point
(COMMAND_MODE "stream"). The node checks nothing itself: the robot component's
safety check does, for every controller.
"""

from __future__ import annotations

import abc
import dataclasses
import enum

import numpy as np

from sarathi_core.framework.errors import ErrorCode, NotAvailableError, SarathiError
from sarathi_core.framework.plugins import Plugin
from sarathi_core.framework.trajectory import Trajectory  # noqa: F401 - what set_trajectory takes


class ControlStatus(enum.Enum):
    """What one control step reports."""

    WORKING = "working"
    FINISHED = "finished"


@dataclasses.dataclass(frozen=True)
class ControlLimits:
    """Of the active joints, shape (dof,): rad, rad/s, rad/s^2 (already scaled by the request);
    jerk: rad/s^3 (scaled likewise), None where no jerk limit is set."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class RobotSample:
    """position: active joints, shape (dof,), rad; passive: the held joints, rad; stamp_s: s
    (monotonic, at receipt); velocity: active joints, rad/s, where an estimator gives it."""

    position: np.ndarray
    passive: np.ndarray
    stamp_s: float
    velocity: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class SetPoint:
    """Where the robot should go next: positions (rad), at most at velocities (rad/s) and
    accelerations (rad/s^2), shape (dof,)."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


@dataclasses.dataclass(frozen=True)
class ControlStep:
    """The result of one `update`.

    Attributes:
        status: WORKING or FINISHED (errors are raised as SarathiError).
        command: a new set-point to send now, or None (keep the last one).
        index: index of the set-point being approached; count: how many there are.
        progress: 0..1 along the path.
        tracking_error: distance of the robot from the path it should follow, rad.
        desired: where the robot should be now, shape (dof,), rad (None: not defined).
        trajectory_time: s along the trajectory (a path controller: 0).
        speed_factor: the speed now, x the timed speed (1 unless slowed or paused).
        lag_s: how late the robot is on the trajectory, s; clock_rate: 0..1, the trajectory clock's rate
            (below 1 while it waits for a late robot).
    """

    status: ControlStatus
    command: SetPoint | None
    index: int
    count: int
    progress: float
    tracking_error: float
    desired: np.ndarray | None = None
    trajectory_time: float = 0.0
    speed_factor: float = 1.0
    lag_s: float = 0.0
    clock_rate: float = 1.0


class ControllerPlugin(Plugin):
    """Moves the robot along a path (thesis 5.3)."""

    GROUP = "sarathi.controllers"
    INTERFACE_VERSION = 3
    #: what the controller follows: "path" (positions) or "trajectory" (timed, interpolated)
    INPUT = "path"
    #: how its set-points reach the robot: "ptp" (point-to-point targets) or "stream" (one per cycle)
    COMMAND_MODE = "ptp"

    def configure(self, context) -> None:
        """Reads the plugin's (numeric) parameters into `settings`; they stay live-tunable."""
        super().configure(context)
        self.settings = {spec.name: float(context.parameters.get(spec.name, spec.default)) for spec in self.parameters}
        self.erase_path()

    def on_parameter_changed(self, name: str, value) -> None:
        if name in self.settings:
            self.settings[name] = float(value)  # live: takes effect at the next step

    def set_path(self, waypoints: np.ndarray, limits: ControlLimits, position_tolerance: float) -> int:
        """Take the path to follow, shape (n, dof), rad; returns the number of set-points made of it."""
        raise NotAvailableError(
            f"{type(self).__name__} follows timed trajectories, not paths", hint="give it a trajectory (set_trajectory)"
        )

    def set_trajectory(self, set_points: Trajectory, limits: ControlLimits, position_tolerance: float) -> int:
        """Take the dense set-points to follow; returns how many there are."""
        raise NotAvailableError(
            f"{type(self).__name__} follows paths, not timed trajectories", hint="give it a path (set_path)"
        )

    @abc.abstractmethod
    def update(self, sample: RobotSample) -> ControlStep:
        """One control step; raises a SarathiError (ROBOT_STUCK, GRIPPER_MOVED, ...) to abort."""

    def set_speed(self, factor: float) -> None:
        """Slow (0 < factor < 1), pause (0) or resume (1) the motion, from the next step on."""
        raise NotAvailableError(
            f"{type(self).__name__} cannot change its speed while it moves", hint="abort the motion instead"
        )

    def erase_path(self) -> None:
        """Forget the path."""


def check_gripper(reference: np.ndarray, passive: np.ndarray, tolerance_rad: float) -> None:
    """Raise GRIPPER_MOVED if a passive joint left `reference` (shape (k,), rad) by more than the tolerance."""
    moved = np.abs(passive - reference)
    if len(moved) and float(np.max(moved)) > tolerance_rad:
        joint = int(np.argmax(moved))
        raise SarathiError(
            f"passive joint {joint + 1} moved {moved[joint]:.4f} rad during the motion",
            code=ErrorCode.GRIPPER_MOVED,
            hint="something pushed the gripper, or it was commanded while the arm moved",
        )
