"""Helpers of the trajectory generator tests: the KR5's arm limits, seeded paths, plugins."""

from __future__ import annotations

import logging
import pathlib

import numpy as np
from scipy.interpolate import CubicSpline

from sarathi_core.framework.plugins import PluginContext
from sarathi_core.robot.limits import RobotLimits
from sarathi_planner.trajectory_generator.interface import TimingLimits
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path


def arm_limits(acceleration_ratio: float = 2.0) -> TimingLimits:
    """The KR5 sixx R850's six arm joints: URDF position and velocity limits, acceleration
    = `acceleration_ratio` x velocity (the robot component's default)."""
    robot = RobotLimits.from_urdf(urdf_path().read_text())
    return robot.for_joints(ACTIVE_JOINTS, robot.acceleration(acceleration_ratio), 1.0, 1.0)


def smooth_path(
    seed: int, points: int = 50, limits: TimingLimits | None = None, noise_rad: float = 0.0, reach: float = 0.8
) -> np.ndarray:
    """A smooth random path of `points` waypoints within `reach` x the position limits, shape (points, 6):
    a cubic through six random configurations, sampled evenly; `noise_rad` of Gaussian noise
    per waypoint and joint makes it rough, like a planner's."""
    limits = limits or arm_limits()
    rng = np.random.default_rng(seed)
    lower, upper = limits.position_lower, limits.position_upper
    middle, half = (upper + lower) / 2.0, (upper - lower) / 2.0 * reach
    anchors = rng.uniform(middle - half, middle + half, size=(6, len(lower)))
    path = CubicSpline(np.linspace(0.0, 1.0, 6), anchors)(np.linspace(0.0, 1.0, points))
    path = middle + (path - middle) * np.minimum(1.0, half / np.max(np.abs(path - middle), axis=0))
    path += rng.normal(0.0, noise_rad, path.shape) if noise_rad else 0.0
    return np.clip(path, lower, upper)


def make(cls, **parameters):
    """A configured plugin of class `cls` with its default parameters, updated by `parameters`."""
    plugin = cls()
    values = {spec.name: spec.default for spec in cls.parameters} | parameters
    plugin.configure(PluginContext("trajectory_generator", values, pathlib.Path("."), logging.getLogger("test")))
    return plugin


def scaled(limits: TimingLimits, velocity: float, acceleration: float) -> TimingLimits:
    return TimingLimits(
        limits.velocity * velocity, limits.acceleration * acceleration, limits.position_lower, limits.position_upper
    )
