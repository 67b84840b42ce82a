"""What the timing laws share: the continuous timed path they produce, and its sampling.

Each generator builds a `TimedPath` (continuous in time) and `sample` turns it into
the `Trajectory` a controller plays back, one sample per control period. The
duration is rounded up to a whole number of periods by slowing the whole timed
path uniformly (t -> k t with k <= 1 + period/duration: velocities divide by k,
accelerations by k^2, so no limit can be crossed), so that every sample lies on
the timed path and the last one is the last waypoint, at rest, exactly.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.trajectory_generator.interface import TimingLimits, Trajectory, TrajectoryGeneratorPlugin
from sarathi_planner.trajectory_generator.path import as_path_array, clean_waypoints

#: every generator's output period (the 4 ms control cycle of the KUKA arm server)
#: SAMPLE_PERIOD's default, s, typed for the attribute it sets
DEFAULT_SAMPLE_PERIOD_S = 0.004

SAMPLE_PERIOD = ParameterSpec(
    "sample_period_s",
    DEFAULT_SAMPLE_PERIOD_S,
    "Period of the trajectory's samples when the request gives none, s.",
    min_value=0.0001,
    max_value=1.0,
)
#: a trajectory longer than this is refused rather than sampled (a day at 4 ms is 21.6 M samples)
MAX_SAMPLES = 5_000_000


class TimedPath(Protocol):
    """A trajectory continuous in time, from the first waypoint at rest to the last at rest.

    Attributes:
        duration: s.
        waypoint_times: when each path point is passed, shape (m,), s.
    """

    duration: float
    waypoint_times: np.ndarray

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, accelerations at `times` (shape (n,), s in [0, duration]),
        each shape (n, dof): rad, rad/s, rad/s^2."""
        ...


class Stationary:
    """A path whose points are all the same: the robot stays where it is."""

    duration = 0.0

    def __init__(self, position: np.ndarray, points: int) -> None:
        self._position = np.asarray(position, dtype=float)
        self.waypoint_times = np.zeros(points)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zeros = np.zeros((len(times), len(self._position)))
        return np.tile(self._position, (len(times), 1)), zeros, zeros.copy()


def check_limits(limits: TimingLimits, dof: int) -> tuple[np.ndarray, np.ndarray]:
    """The velocity and acceleration limits as float arrays of shape (dof,).

    Raises:
        SarathiError: INVALID_REQUEST for a wrong number of limits or a limit that is
            not a finite number > 0.
    """
    arrays = []
    for name, unit, value in (("velocity", "rad/s", limits.velocity), ("acceleration", "rad/s^2", limits.acceleration)):
        array = np.asarray(value, dtype=float)
        if array.shape != (dof,) or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
            raise SarathiError(
                f"{name} limits must be {dof} finite numbers > 0 ({unit}), got {array.tolist()}",
                code=ErrorCode.INVALID_REQUEST,
                hint="give one limit per joint of the path, in the path's joint order",
            )
        arrays.append(array)
    return arrays[0], arrays[1]


def position_limits(limits: TimingLimits, dof: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The position limits as arrays of shape (dof,), or (None, None) when not given."""
    if limits.position_lower is None or limits.position_upper is None:
        return None, None
    lower, upper = (np.asarray(v, dtype=float) for v in (limits.position_lower, limits.position_upper))
    if lower.shape != (dof,) or upper.shape != (dof,) or np.any(lower > upper):
        raise SarathiError(
            f"position limits must be {dof} pairs lower <= upper (rad)",
            code=ErrorCode.INVALID_REQUEST,
            hint="give one limit pair per joint of the path",
        )
    return lower, upper


def peak_ratio(values: np.ndarray, limit: np.ndarray) -> float:
    """The largest |value| / limit over samples (shape (n, dof)) and joints; 0 for no samples."""
    return float(np.max(np.abs(values) / limit)) if len(values) else 0.0


@dataclasses.dataclass(frozen=True)
class PathRequest:
    """A path and its limits, checked: what every timing law starts from.

    points: the waypoints without consecutive duplicates, shape (m, dof), rad;
    index: for each given waypoint the index of its point in `points`, shape (n,);
    start, end: the first and last given waypoint, shape (dof,), rad;
    velocity, acceleration: limits, shape (dof,), rad/s, rad/s^2;
    lower, upper: position limits, shape (dof,), rad, or None.
    """

    points: np.ndarray
    index: np.ndarray
    start: np.ndarray
    end: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None


def prepare(waypoints: np.ndarray, limits: TimingLimits) -> PathRequest:
    """Check `waypoints` (shape (n, dof), rad) and `limits`; drop consecutive duplicate points.

    Raises:
        SarathiError: INVALID_REQUEST, INVALID_JOINT_VALUES or JOINT_LIMITS_VIOLATED,
            saying which point or limit is wrong.
    """
    given = as_path_array(waypoints)
    dof = given.shape[1]
    velocity, acceleration = check_limits(limits, dof)
    lower, upper = position_limits(limits, dof)
    points, index = clean_waypoints(given, lower, upper)
    return PathRequest(points, index, given[0].copy(), given[-1].copy(), velocity, acceleration, lower, upper)


def sample(timed: TimedPath, period_s: float, request: PathRequest) -> Trajectory:
    """`timed` sampled every `period_s`, from `request.start` to `request.end` exactly.

    Raises:
        SarathiError: INVALID_REQUEST for a period that is not > 0, TRAJECTORY_GENERATION_FAILED
            for a trajectory of more than MAX_SAMPLES samples.
    """
    if not (math.isfinite(period_s) and period_s > 0.0):
        raise SarathiError(
            f"sample period {period_s} s is not > 0",
            code=ErrorCode.INVALID_REQUEST,
            hint="give the period in seconds, e.g. 0.004, or 0 for the generator's default",
        )
    duration = float(timed.duration)
    steps = math.ceil(duration / period_s - 1e-9) if duration > 0.0 else 0
    if steps + 1 > MAX_SAMPLES:
        raise SarathiError(
            f"the trajectory lasts {duration:.1f} s: {steps + 1} samples at {period_s} s are more than {MAX_SAMPLES}",
            code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
            hint="sample it more coarsely, or raise the velocity and acceleration scaling",
        )
    stretch = steps * period_s / duration if steps else 1.0  # >= 1
    times = np.arange(steps + 1) * period_s
    positions, velocities, accelerations = timed.evaluate(np.minimum(times / stretch, duration))
    velocities /= stretch
    accelerations /= stretch * stretch
    positions[0], velocities[0] = request.start, 0.0
    positions[-1], velocities[-1] = request.end, 0.0
    waypoint_times = np.asarray(timed.waypoint_times, dtype=float)[request.index] * stretch
    return Trajectory(times, positions, velocities, accelerations, waypoint_times)


def generate(time_path, waypoints: np.ndarray, limits: TimingLimits, period_s: float) -> Trajectory:
    """The trajectory of `time_path(request)` (a `TimedPath`) for the checked `waypoints`, sampled."""
    request = prepare(waypoints, limits)
    timed = Stationary(request.points[0], 1) if len(request.points) == 1 else time_path(request)
    return sample(timed, period_s, request)


class TimingLawPlugin(TrajectoryGeneratorPlugin):
    """A generator made of a `time_path(request) -> TimedPath` and the shared sampling.

    Every parameter of `parameters` is kept as the attribute of its name, typed like
    its default (int or float), set at configure and when it changes.
    """

    sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S

    def configure(self, context) -> None:
        super().configure(context)
        for spec in self.parameters:
            setattr(self, spec.name, type(spec.default)(context.parameters.get(spec.name, spec.default)))

    def on_parameter_changed(self, name: str, value) -> None:
        spec = next((s for s in self.parameters if s.name == name), None)
        if spec is not None:
            setattr(self, name, type(spec.default)(value))

    def time_path(self, request: PathRequest) -> TimedPath:
        raise NotImplementedError

    def generate(self, waypoints: np.ndarray, limits: TimingLimits, sample_period_s: float | None = None) -> Trajectory:
        return generate(self.time_path, waypoints, limits, sample_period_s or self.sample_period_s)
