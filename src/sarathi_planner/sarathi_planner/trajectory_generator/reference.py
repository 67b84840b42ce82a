"""Paths to time outside ROS: the reference path on the KR5's limits, a path file, configured generators.

What ``bench/trajectory.py`` and ``sarathi plot trajectory`` share:

- `arm_limits`: the KR5 sixx R850's limits for a path's joints — the URDF's position
  and velocity limits and the trajectory generator's default acceleration limits
  (`ACCELERATION_RATIO` x velocity, the robot component's rule);
- `reference_path`: P (default 50) waypoints along a smooth random curve, a cubic
  through six seeded random configurations within 80 % of the joint range, sampled
  evenly, optionally roughened by Gaussian noise like an unsmoothed planner path;
- `read_path_file`: a path from a YAML file (``joint_names``, ``points``);
- `generator`: a generator plugin, loaded by name through its entry-point group
  (as the component loads it) and configured with its default parameters.
"""

from __future__ import annotations

import logging
import math
import pathlib
from collections.abc import Sequence

import numpy as np
import yaml
from scipy.interpolate import CubicSpline

from sarathi_core.framework.errors import ErrorCode, PluginError, SarathiError
from sarathi_core.framework.plugins import PluginContext, discover, load_plugin_class
from sarathi_planner.trajectory_generator.interface import TimingLimits, TrajectoryGeneratorPlugin
from sarathi_planner.trajectory_generator.robot_limits import RobotLimits
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

#: acceleration limit = this x velocity limit, 1/s (the trajectory generator's default acceleration_ratio)
ACCELERATION_RATIO = 2.0
#: the reference path: seed and number of waypoints
REFERENCE_SEED = 850
REFERENCE_POINTS = 50

logger = logging.getLogger(__name__)


def arm_limits(joint_names: Sequence[str] = ACTIVE_JOINTS, velocity_scaling: float = 1.0) -> TimingLimits:
    """The KR5 sixx R850's limits of `joint_names` (in that order), velocities times `velocity_scaling`.

    Raises:
        SarathiError: INVALID_JOINT_NAMES for a joint the robot does not have, or a repeated one.
    """
    robot = RobotLimits.from_urdf(pathlib.Path(urdf_path()).read_text())
    return robot.for_joints(list(joint_names), robot.acceleration(ACCELERATION_RATIO), velocity_scaling, 1.0)


def smooth_path(rng: np.random.Generator, points: int, lower: np.ndarray, upper: np.ndarray,
                rough_rad: float = 0.0) -> np.ndarray:
    """A cubic through six random configurations within 80 % of [lower, upper], `points` samples,
    plus `rough_rad` of Gaussian noise per waypoint and joint; shape (points, dof), rad."""
    middle, half = (upper + lower) / 2.0, (upper - lower) / 2.0 * 0.8
    anchors = rng.uniform(middle - half, middle + half, size=(6, len(lower)))
    path = CubicSpline(np.linspace(0.0, 1.0, 6), anchors)(np.linspace(0.0, 1.0, points))
    path = middle + (path - middle) * np.minimum(1.0, half / np.max(np.abs(path - middle), axis=0))
    if rough_rad:
        path += rng.normal(0.0, rough_rad, path.shape)
    return np.clip(path, lower, upper)


def reference_path(limits: TimingLimits, seed: int = REFERENCE_SEED, points: int = REFERENCE_POINTS,
                   rough_rad: float = 0.0) -> np.ndarray:
    """The bench's path within the position limits of `limits`, shape (points, dof), rad."""
    return smooth_path(np.random.default_rng(seed), points, limits.position_lower, limits.position_upper,
                       rough_rad)


def read_path_file(path: str | pathlib.Path) -> tuple[list[str], np.ndarray]:
    """The joint names and waypoints, shape (n, dof), rad, of a YAML path file::

        joint_names: [a1, a2, a3, a4, a5, a6]
        points:                 # two or more, one value per joint name, rad
          - [0.0, -1.57, 1.57, 0.0, 1.57, 0.0]
          - [0.5, -1.2, 1.4, 0.3, 1.0, -0.4]

    Raises:
        SarathiError: INVALID_REQUEST for a file that cannot be read or is not such a mapping,
            INVALID_JOINT_VALUES for a point of the wrong length or with a value that is not a
            finite number.
    """
    example = "joint_names: [a1, a2, ...] and points: [[...], [...], ...] (rad, one value per joint)"
    try:
        data = yaml.safe_load(pathlib.Path(path).read_text())
    except OSError as exc:
        raise SarathiError(f"cannot read the path file {path}: {exc.strerror or exc}",
                           code=ErrorCode.INVALID_REQUEST, hint="give the path of an existing YAML file") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise SarathiError(f"the path file {path} is not valid YAML{where}", code=ErrorCode.INVALID_REQUEST,
                           hint=f"the file holds {example}") from exc
    if not isinstance(data, dict) or not {"joint_names", "points"} <= data.keys():
        raise SarathiError(f"the path file {path} has no joint_names and points", code=ErrorCode.INVALID_REQUEST,
                           hint=f"the file holds {example}")
    names, points = data["joint_names"], data["points"]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise SarathiError(f"joint_names in {path} is not a list of names", code=ErrorCode.INVALID_JOINT_NAMES,
                           hint=f"e.g. joint_names: [{', '.join(ACTIVE_JOINTS)}]")
    if not isinstance(points, list) or len(points) < 2:
        raise SarathiError(f"points in {path} is not a list of two or more points", code=ErrorCode.INVALID_REQUEST,
                           hint="give the start and every waypoint to the goal, e.g. points: [[...], [...]]")
    for index, point in enumerate(points):
        if (not isinstance(point, list) or len(point) != len(names)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                           for v in point)):
            raise SarathiError(f"point {index + 1} in {path} is not {len(names)} finite numbers: {point!r}",
                               code=ErrorCode.INVALID_JOINT_VALUES,
                               hint=f"give one value per joint name ({', '.join(names)}), in radians")
    return names, np.array(points, dtype=float)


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
        raise PluginError(f"no trajectory generator '{name}' is installed", code=ErrorCode.UNKNOWN_PLUGIN,
                          hint=f"generators: {', '.join(available) or 'none'}")
    cls, _ = load_plugin_class(TrajectoryGeneratorPlugin.GROUP, name, TrajectoryGeneratorPlugin)
    plugin = cls()
    values = {spec.name: spec.default for spec in cls.parameters} | parameters
    plugin.configure(PluginContext("trajectory_generator", values, pathlib.Path("."), logger))
    return plugin


def jerk_limits(plugin: TrajectoryGeneratorPlugin, limits: TimingLimits) -> np.ndarray | None:
    """The jerk limits, shape (dof,), rad/s^3, `plugin` keeps to (its ``jerk_ratio`` x the acceleration
    limits), or None for a generator without one (jerk_ratio absent or 0)."""
    ratio = float(getattr(plugin, "jerk_ratio", 0.0) or 0.0)
    return np.asarray(limits.acceleration, dtype=float) * ratio if ratio > 0.0 else None
