"""Paths to time outside ROS: the reference path within a robot's limits, configured generators.

What ``bench/trajectory.py`` and ``sarathi plot trajectory`` share:

- `arm_limits`: a robot's limits for a path's joints — the URDF's position and
  velocity limits and the trajectory generator's default acceleration limits
  (`ACCELERATION_RATIO` x velocity, the robot component's rule);
- `reference_path`: P (default 50) waypoints along a smooth random curve, a cubic
  through six seeded random configurations within 80 % of the joint range, sampled
  evenly, optionally roughened by Gaussian noise like an unsmoothed planner path;
- `generator`: a generator plugin, loaded by name through its entry-point group
  (as the component loads it) and configured with its default parameters.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from sarathi_core.framework.errors import ErrorCode, PluginError
from sarathi_core.framework.motion_parameters import DEFAULT_ACCELERATION_RATIO
from sarathi_core.framework.plugins import configured_plugin, discover
from sarathi_core.robot.limits import RobotLimits
from sarathi_planner.trajectory_generator.interface import TimingLimits, TrajectoryGeneratorPlugin

#: the reference path: seed and number of waypoints
REFERENCE_SEED = 850
REFERENCE_POINTS = 50


def arm_limits(urdf: str, joint_names: Sequence[str], velocity_scaling: float = 1.0) -> TimingLimits:
    """The limits of `joint_names` (in that order) of the robot in the URDF text `urdf`, velocities
    times `velocity_scaling`, accelerations by the trajectory generator's default rule.

    Raises:
        SarathiError: INVALID_JOINT_NAMES for a joint the robot does not have, or a repeated one.
    """
    robot = RobotLimits.from_urdf(urdf)
    return robot.for_joints(list(joint_names), robot.acceleration(DEFAULT_ACCELERATION_RATIO), velocity_scaling, 1.0)


def smooth_path(
    rng: np.random.Generator, points: int, lower: np.ndarray, upper: np.ndarray, rough_rad: float = 0.0
) -> np.ndarray:
    """A cubic through six random configurations within 80 % of [lower, upper], `points` samples,
    plus `rough_rad` of Gaussian noise per waypoint and joint; shape (points, dof), rad."""
    middle, half = (upper + lower) / 2.0, (upper - lower) / 2.0 * 0.8
    anchors = rng.uniform(middle - half, middle + half, size=(6, len(lower)))
    path = CubicSpline(np.linspace(0.0, 1.0, 6), anchors)(np.linspace(0.0, 1.0, points))
    path = middle + (path - middle) * np.minimum(1.0, half / np.max(np.abs(path - middle), axis=0))
    if rough_rad:
        path += rng.normal(0.0, rough_rad, path.shape)
    return np.clip(path, lower, upper)


def reference_path(
    limits: TimingLimits, seed: int = REFERENCE_SEED, points: int = REFERENCE_POINTS, rough_rad: float = 0.0
) -> np.ndarray:
    """The bench's path within the position limits of `limits`, shape (points, dof), rad."""
    if limits.position_lower is None or limits.position_upper is None:
        raise ValueError("the reference path needs position limits (arm_limits gives them)")
    return smooth_path(np.random.default_rng(seed), points, limits.position_lower, limits.position_upper, rough_rad)


def available_generators() -> list[str]:
    """Names of the installed generator plugins."""
    return list(discover(TrajectoryGeneratorPlugin.GROUP))


def generator(name: str, **parameters) -> TrajectoryGeneratorPlugin:
    """The generator plugin `name`, configured with its defaults updated by `parameters`.

    Raises:
        PluginError: UNKNOWN_PLUGIN (with the installed generators) or PLUGIN_LOAD_FAILED.
    """
    available = available_generators()
    if name not in available:
        raise PluginError(
            f"no trajectory generator '{name}' is installed",
            code=ErrorCode.UNKNOWN_PLUGIN,
            hint=f"generators: {', '.join(available) or 'none'}",
        )
    return configured_plugin(TrajectoryGeneratorPlugin, name, "trajectory_generator", **parameters)  # type: ignore[return-value]


def jerk_limits(plugin: TrajectoryGeneratorPlugin, limits: TimingLimits) -> np.ndarray | None:
    """The jerk limits, shape (dof,), rad/s^3, `plugin` keeps to (its ``jerk_ratio`` x the acceleration
    limits), or None for a generator without one (jerk_ratio absent or 0)."""
    ratio = float(getattr(plugin, "jerk_ratio", 0.0) or 0.0)
    return np.asarray(limits.acceleration, dtype=float) * ratio if ratio > 0.0 else None
