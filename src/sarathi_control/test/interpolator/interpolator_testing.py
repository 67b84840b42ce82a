"""Helpers of the interpolator tests: the KR5's arm limits, timed trajectories from the three
trajectory generators, configured plugins, and the checks every interpolator must pass."""

from __future__ import annotations

import functools
import logging
import pathlib

import numpy as np

from sarathi_control.interpolator.interface import JointLimits, SetPoints, TimedTrajectory
from sarathi_core.framework.plugins import PluginContext
from sarathi_core.robot.limits import RobotLimits
from sarathi_planner.trajectory_generator.jerk_limited import Ruckig as RuckigTiming
from sarathi_planner.trajectory_generator.spline_scaling import SplineScaling
from sarathi_planner.trajectory_generator.time_optimal import Toppra
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

TIMING_LAWS = {"toppra": Toppra, "spline_scaling": SplineScaling, "ruckig": RuckigTiming}
SLACK = 1e-9  # relative numerical slack on the limits


@functools.cache
def robot_limits():
    """The KR5 sixx R850's arm joints: URDF position and velocity limits, acceleration 2 x velocity
    (the robot component's and the trajectory generator's default ratio)."""
    robot = RobotLimits.from_urdf(urdf_path().read_text())
    return robot.for_joints(ACTIVE_JOINTS, robot.acceleration(2.0), 1.0, 1.0)


def arm_limits() -> JointLimits:
    limits = robot_limits()
    return JointLimits(limits.velocity, limits.acceleration)


def plugin(cls, **parameters):
    """An instance of the plugin class `cls`, configured with its defaults updated by `parameters`."""
    instance = cls()
    values = {spec.name: spec.default for spec in cls.parameters}
    values.update(parameters)
    instance.configure(PluginContext("interpolator", values, pathlib.Path("."), logging.getLogger("interpolator")))
    return instance


def path(seed: int, points: int = 8) -> np.ndarray:
    """A seeded path of `points` joint configurations of the arm (rad), shape (points, 6): straight
    lines through four random configurations within 60 % of the position limits."""
    limits = robot_limits()
    middle = (limits.position_upper + limits.position_lower) / 2.0
    half = (limits.position_upper - limits.position_lower) / 2.0
    corners = np.random.default_rng(seed).uniform(middle - 0.6 * half, middle + 0.6 * half, size=(4, 6))
    along = np.linspace(0.0, 3.0, points)
    return np.stack([np.interp(along, np.arange(4.0), corners[:, joint]) for joint in range(6)], axis=1)


@functools.cache
def timed(law: str, seed: int = 3, period_s: float = 0.05, scaling: float = 1.0) -> TimedTrajectory:
    """The path of `seed` timed by trajectory generator `law` within `scaling` x the arm's limits,
    sampled every `period_s`."""
    limits = robot_limits()
    generator = TIMING_LAWS[law]()
    generator.configure(
        PluginContext(
            "trajectory_generator",
            {s.name: s.default for s in generator.parameters},
            pathlib.Path("."),
            logging.getLogger("trajectory_generator"),
        )
    )
    scaled = type(limits)(
        limits.velocity * scaling, limits.acceleration * scaling, limits.position_lower, limits.position_upper
    )
    result = generator.generate(path(seed), scaled, period_s)
    return TimedTrajectory(result.times, result.positions, result.velocities, result.accelerations)


def check_set_points(set_points: SetPoints, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> None:
    """What every interpolator guarantees: the period, exact ends at rest, the limits, continuity."""
    times, q, v, a = set_points.times, set_points.positions, set_points.velocities, set_points.accelerations
    m, dof = q.shape
    assert times.shape == (m,) and v.shape == a.shape == (m, dof) and m >= 2
    steps = np.diff(times)
    assert times[0] == 0.0 and np.allclose(steps[:-1], period_s, rtol=0.0, atol=1e-12)
    assert 0.0 < steps[-1] <= period_s * (1.0 + 1e-6)
    assert np.array_equal(q[0], trajectory.positions[0]) and np.array_equal(q[-1], trajectory.positions[-1])
    assert not v[-1].any() and not a[-1].any()  # these trajectories end at rest
    assert np.allclose(v[0], 0.0, atol=1e-9)
    assert np.max(np.abs(v) / limits.velocity) <= 1.0 + SLACK
    assert np.max(np.abs(a) / limits.acceleration) <= 1.0 + SLACK
    # continuity: no velocity jump above what the acceleration limit allows in one step
    assert np.all(np.abs(np.diff(v, axis=0)) <= limits.acceleration * steps[:, None] * (1.0 + 1e-6) + 1e-12)
    # consistency: the positions are the integral of the velocities (to the step's curvature)
    drift = np.abs(np.diff(q, axis=0) - (v[1:] + v[:-1]) / 2.0 * steps[:, None])
    assert np.all(drift <= limits.acceleration * steps[:, None] ** 2 + 1e-9)
