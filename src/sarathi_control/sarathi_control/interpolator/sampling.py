"""What the interpolators share: checking a request, the set-point times, sampling a motion.

Each interpolator builds a `Motion` (continuous in time) from the checked
trajectory and limits; `sample` evaluates it every period. The set-points are
`period_s` apart from 0, and the last one is the motion's end exactly: the last
interval is at most period_s (to 1e-6 of it) rather than the motion being
stretched to a whole number of periods, so that the knots keep their times. The
last set-point is the last knot exactly, at rest (zero velocity and acceleration)
if the trajectory ends at rest.
"""

from __future__ import annotations

import logging
import math
from typing import Any, Protocol

import numpy as np

from sarathi_control.interpolator.interface import InterpolatorPlugin, JointLimits, SetPoints, TimedTrajectory
from sarathi_core.framework.errors import ErrorCode, SarathiError

logger = logging.getLogger(__name__)

#: a request that would give more set-points than this is refused (a day at 4 ms is 21.6 M)
MAX_SET_POINTS = 5_000_000
#: relative slack of the limit checks (rounding of the motions' own arithmetic)
LIMIT_SLACK = 1e-9


class Motion(Protocol):
    """A trajectory continuous in time, from the first knot at t = 0 to the last at `duration` (s)."""

    duration: float

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, accelerations at `times` (shape (m,), s in [0, duration]),
        each shape (m, dof): rad, rad/s, rad/s^2."""
        ...


def _invalid(message: str, hint: str, code: ErrorCode = ErrorCode.INVALID_REQUEST) -> SarathiError:
    return SarathiError(message, code=code, hint=hint)


def _knot_values(name: str, unit: str, value: Any, shape: tuple[int, int]) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise _invalid(
            f"trajectory {name} have shape {array.shape}, not {shape} (knots, joints)",
            f"give one row of {name} ({unit}) per knot and one column per joint, or none at all",
        )
    bad = np.argwhere(~np.isfinite(array))
    if len(bad):
        knot, joint = bad[0]
        raise _invalid(
            f"trajectory {name} at knot {knot + 1}, joint {joint + 1} is {array[knot, joint]}",
            f"give finite {name} ({unit})",
            ErrorCode.INVALID_JOINT_VALUES,
        )
    return array


def _limit(name: str, unit: str, value: Any, dof: int) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (dof,) or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise _invalid(
            f"{name} limits must be {dof} finite numbers > 0 ({unit}), got {np.ravel(array).tolist()}",
            "give one limit per joint of the trajectory, in its joint order",
        )
    return array


def check_request(
    trajectory: TimedTrajectory, limits: JointLimits, period_s: float
) -> tuple[TimedTrajectory, JointLimits]:
    """`trajectory` and `limits` as float arrays, checked; `period_s` checked.

    Raises:
        SarathiError: INVALID_REQUEST for no knots, times that are not strictly increasing
            from 0, a shape that does not fit, limits that are not > 0, a period that is not
            > 0 or more than MAX_SET_POINTS set-points; INVALID_JOINT_VALUES for a value that
            is not finite. Each names the knot or joint and has a hint.
    """
    try:
        period = float(period_s)
    except (TypeError, ValueError):
        period = math.nan
    if not (math.isfinite(period) and period > 0.0):
        raise _invalid(
            f"the set-point period {period_s!r} s is not > 0",
            "give the period in seconds, e.g. 0.004 (the KUKA arm server's cycle)",
        )
    times = np.asarray(trajectory.times, dtype=float)
    if times.ndim != 1 or len(times) == 0:
        raise _invalid(
            f"the trajectory has no knots (times of shape {times.shape})", "give at least the start point, at time 0"
        )
    if not np.all(np.isfinite(times)):
        raise _invalid(
            "the trajectory's times are not all finite",
            "give every knot's time in s from the start",
            ErrorCode.INVALID_JOINT_VALUES,
        )
    if times[0] != 0.0:
        raise _invalid(
            f"the trajectory starts at t = {times[0]} s, not 0",
            "make the first knot the start state, at time_from_start 0",
        )
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise _invalid(
            f"the trajectory's times do not increase: knot {k + 2} at {times[k + 1]} s follows "
            f"knot {k + 1} at {times[k]} s",
            "give every knot a later time than the one before",
        )
    positions = np.asarray(trajectory.positions, dtype=float)
    if positions.ndim != 2 or positions.shape[0] != len(times) or positions.shape[1] == 0:
        raise _invalid(
            f"trajectory positions have shape {positions.shape} for {len(times)} times",
            "give one row of positions (rad) per knot, one column per joint",
        )
    shape = positions.shape
    positions = _knot_values("positions", "rad", positions, shape)
    velocities = (
        None if trajectory.velocities is None else _knot_values("velocities", "rad/s", trajectory.velocities, shape)
    )
    accelerations = (
        None
        if trajectory.accelerations is None
        else _knot_values("accelerations", "rad/s^2", trajectory.accelerations, shape)
    )
    dof = shape[1]
    checked_limits = JointLimits(
        _limit("velocity", "rad/s", limits.velocity, dof),
        _limit("acceleration", "rad/s^2", limits.acceleration, dof),
        None if limits.jerk is None else _limit("jerk", "rad/s^3", limits.jerk, dof),
    )
    set_point_times(float(times[-1]), period)  # refuses too many set-points early
    return TimedTrajectory(times, positions, velocities, accelerations), checked_limits


def set_point_times(duration_s: float, period_s: float) -> np.ndarray:
    """0, period_s, 2 period_s, ... and `duration_s` last, shape (m,), s. The last interval is in
    (1e-6, 1 + 1e-6] x period_s: a duration a hair over a whole number of periods (rounding) ends
    with a hair-long interval rather than one a few nanoseconds long.

    Raises:
        SarathiError: INVALID_REQUEST for more than MAX_SET_POINTS set-points.
    """
    steps = math.ceil(duration_s / period_s - 1e-6) if duration_s > 0.0 else 0
    if steps + 1 > MAX_SET_POINTS:
        raise _invalid(
            f"{duration_s:.1f} s at {period_s} s are {steps + 1} set-points, more than {MAX_SET_POINTS}",
            "interpolate with a longer period, or a shorter trajectory",
        )
    times = np.arange(steps + 1) * period_s
    times[-1] = duration_s
    return times


def sample(motion: Motion, period_s: float, trajectory: TimedTrajectory) -> SetPoints:
    """`motion` every `period_s` (s), its first and last set-points the trajectory's ends exactly."""
    times = set_point_times(float(motion.duration), period_s)
    positions, velocities, accelerations = motion.evaluate(times)
    positions[0] = trajectory.positions[0]
    positions[-1] = trajectory.positions[-1]
    if trajectory.ends_at_rest:
        velocities[-1] = 0.0
        accelerations[-1] = 0.0
    return SetPoints(times, positions, velocities, accelerations)


def peak_ratio(values: np.ndarray, limit: np.ndarray) -> tuple[float, int, int]:
    """The largest |value| / limit over samples (shape (m, dof)) and joints, with its sample and joint."""
    ratio = np.abs(values) / limit
    sample_index, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return float(ratio[sample_index, joint]), int(sample_index), int(joint)


class MotionInterpolator(InterpolatorPlugin):
    """An interpolator made of `motion(trajectory, limits)` and the shared checks and sampling.

    A subclass lists its tunables in `parameters` and reads them with `option(name)`:
    the configured value, updated when the parameter changes at run time.
    """

    def configure(self, context) -> None:
        super().configure(context)
        self._options = {
            spec.name: spec.coerce(context.parameters.get(spec.name, spec.default)) for spec in self.parameters
        }

    def on_parameter_changed(self, name: str, value) -> None:
        if name in getattr(self, "_options", {}):
            self._options[name] = value

    def option(self, name: str) -> Any:
        """The current value of this plugin's parameter `name` (its default before configure)."""
        options = getattr(self, "_options", None)
        if options is None:
            return next(spec.default for spec in self.parameters if spec.name == name)
        return options[name]

    @property
    def logger(self) -> logging.Logger:
        """Where the plugin logs: its component's logger once configured."""
        context = getattr(self, "context", None)
        return context.logger if context is not None else logger

    def motion(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> Motion:
        """The continuous motion along the checked `trajectory` (at least two knots), within `limits`,
        to be sampled every `period_s` (s)."""
        raise NotImplementedError

    def interpolate(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> SetPoints:
        trajectory, limits = check_request(trajectory, limits, period_s)
        if len(trajectory.times) == 1:  # a trajectory of one knot: stay there
            dof = trajectory.positions.shape[1]
            return SetPoints(np.zeros(1), trajectory.positions.copy(), np.zeros((1, dof)), np.zeros((1, dof)))
        return sample(self.motion(trajectory, limits, float(period_s)), float(period_s), trajectory)
