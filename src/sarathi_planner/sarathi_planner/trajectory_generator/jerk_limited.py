"""`ruckig`: jerk-limited timing through every waypoint, with the ruckig library.

Ruckig (Berscheid and Kroeger 2021) computes the time-optimal jerk-limited motion
of all joints from one kinematic state (position, velocity, acceleration) to
another, synchronised to end together. Its community version takes no
intermediate waypoints, so the path is driven segment by segment: from the state
at waypoint k to the state at waypoint k + 1. Each segment therefore *ends
exactly on its waypoint* (to ruckig's numerical precision: below 1e-15 rad measured,
1e-8 rad tested), and
the waypoint states must be chosen:

- at the first and the last waypoint, rest (zero velocity and acceleration);
- a joint that turns back at a waypoint (its motion changes sign there) passes it
  at rest, so that it does not swing past the waypoint;
- elsewhere, the velocity and acceleration the time-optimal `toppra` timing of
  the C2 spline has at that waypoint, slowed uniformly by a factor f (velocity
  times f, acceleration times f^2), since ruckig, jerk-limited, cannot follow the
  time-optimal motion's instant changes of acceleration. f is chosen among a few
  values (then refined) to make the whole motion shortest.

Between its two waypoints a segment is free to leave the straight line and the
spline (each joint follows its own time-optimal profile). It is accepted only if
every joint stays within its position limits and within the range of its values
at the two waypoints widened by `overshoot_tolerance_rad` — checked exactly with
ruckig's position extrema. A segment that fails is replanned with both its
waypoints passed at rest, and its neighbours are replanned towards those rest
states. This ends: every round puts a waypoint at rest, and ruckig's rest-to-rest
segments move every joint monotonically (should one ever fail the check, the
request fails with TRAJECTORY_GENERATION_FAILED rather than leave the box).

Guarantees: starts at the first and ends at the last waypoint at rest with zero
acceleration; passes through every waypoint (to ruckig's precision, at
`Trajectory.waypoint_times`); between waypoints k and k + 1 each joint stays within
[min(q_k, q_k+1) - tol, max(q_k, q_k+1) + tol] and within its position limits; no
joint exceeds its velocity, acceleration or jerk limit (ruckig's guarantee).
"""

from __future__ import annotations

import logging

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.trajectory_generator.path import SplinePath
from sarathi_planner.trajectory_generator.time_optimal import time_optimal
from sarathi_planner.trajectory_generator.timing import SAMPLE_PERIOD, PathRequest, TimingLawPlugin

logger = logging.getLogger(__name__)

#: slow-down factors of the time-optimal waypoint states tried first; the best one is then refined
SLOWDOWN_CANDIDATES = (0.25, 0.4, 0.55, 0.7, 0.85)


class SegmentTiming:
    """The ruckig trajectories of consecutive segments, played one after the other."""

    def __init__(self, segments: list, dof: int) -> None:
        self.segments = segments
        self.dof = dof
        durations = np.array([segment.duration for segment in segments])
        self.waypoint_times = np.concatenate(([0.0], np.cumsum(durations)))
        self.duration = float(self.waypoint_times[-1])

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=float)
        out = np.empty((3, len(times), self.dof))
        index = np.clip(np.searchsorted(self.waypoint_times, times, side="right") - 1, 0, len(self.segments) - 1)
        local = np.clip(times - self.waypoint_times[index], 0.0, None)
        for n, (k, t) in enumerate(zip(index.tolist(), local.tolist())):
            segment = self.segments[k]
            out[:, n] = segment.at_time(min(t, segment.duration))
        return out[0], out[1], out[2]


class _Planner:
    """Plans the segments for given waypoint states; replans the ones that leave their box."""

    def __init__(
        self,
        points: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
        jerk: np.ndarray,
        lower: np.ndarray | None,
        upper: np.ndarray | None,
        tolerance: float,
    ) -> None:
        import ruckig

        self._ruckig = ruckig
        self.points = points
        self.dof = points.shape[1]
        self._otg = ruckig.Ruckig(self.dof)
        self._input = ruckig.InputParameter(self.dof)
        self._input.max_velocity = velocity.tolist()
        self._input.max_acceleration = acceleration.tolist()
        self._input.max_jerk = jerk.tolist()
        self.velocity, self.acceleration, self.jerk = velocity, acceleration, jerk
        low, high = np.minimum(points[:-1], points[1:]) - tolerance, np.maximum(points[:-1], points[1:]) + tolerance
        if lower is not None and upper is not None:
            low, high = np.maximum(low, lower), np.minimum(high, upper)
        # the waypoints themselves may lie a hair outside the limits (path.LIMIT_TOLERANCE_RAD)
        self._low = np.minimum(low, np.minimum(points[:-1], points[1:]))
        self._high = np.maximum(high, np.maximum(points[:-1], points[1:]))

    def feasible_state(self, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`v`, `a` (shape (n, dof)) within the limits, and such that the jerk limit can stop the
        acceleration before the velocity limit: |v + a |a| / (2 j)| <= v_max."""
        v = np.clip(v, -self.velocity, self.velocity)
        a = np.clip(a, -self.acceleration, self.acceleration)
        room = np.maximum(self.velocity - np.abs(v), 0.0)
        outward = np.sign(a) == np.sign(v)
        a_max = np.sqrt(2.0 * self.jerk * room) * 0.999
        a = np.where(outward, np.clip(a, -a_max, a_max), a)
        return v, a

    def _solve(self, k: int, v: np.ndarray, a: np.ndarray):
        ruckig = self._ruckig
        state = self._input
        state.current_position = self.points[k].tolist()
        state.current_velocity = v[k].tolist()
        state.current_acceleration = a[k].tolist()
        state.target_position = self.points[k + 1].tolist()
        state.target_velocity = v[k + 1].tolist()
        state.target_acceleration = a[k + 1].tolist()
        trajectory = ruckig.Trajectory(self.dof)
        try:
            result = self._otg.calculate(state, trajectory)
        except ruckig.RuckigError:
            return None
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            return None
        extrema = trajectory.position_extrema
        lowest = np.array([e.min for e in extrema])
        highest = np.array([e.max for e in extrema])
        if np.any(lowest < self._low[k] - 1e-12) or np.any(highest > self._high[k] + 1e-12):
            return None
        return trajectory

    def plan(self, v: np.ndarray, a: np.ndarray) -> tuple[list, int]:
        """Segments through every waypoint from the states `v`, `a` (shape (n, dof); changed where a
        segment had to be replanned from rest), and the number of waypoints put at rest."""
        n = len(self.points)
        segments: list = [None] * (n - 1)
        todo = set(range(n - 1))
        stopped = 0
        while todo:
            k = min(todo)
            todo.discard(k)
            trajectory = self._solve(k, v, a)
            if trajectory is not None:
                segments[k] = trajectory
                continue
            if not (v[k].any() or a[k].any() or v[k + 1].any() or a[k + 1].any()):
                raise SarathiError(
                    f"ruckig found no motion from rest at waypoint {k + 1} to rest at waypoint {k + 2}",
                    code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
                    hint="check the limits; or use the toppra generator",
                )
            for end in (k, k + 1):
                if v[end].any() or a[end].any():
                    v[end], a[end] = 0.0, 0.0
                    stopped += 1
            todo.update(j for j in (k - 1, k, k + 1) if 0 <= j < n - 1)
        return segments, stopped


def jerk_limited(
    points: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    tolerance: float = 0.005,
) -> SegmentTiming:
    """A jerk-limited motion through every row of `points` (shape (n, dof), n >= 2, rad).

    velocity, acceleration, jerk: limits, shape (dof,), rad/s, rad/s^2, rad/s^3; lower,
    upper: position limits, rad, or None; tolerance: rad a joint may pass beyond the range
    of a segment's two waypoints.
    """
    planner = _Planner(points, velocity, acceleration, jerk, lower, upper, tolerance)
    n = len(points)
    if n == 2:
        zeros = np.zeros((2, points.shape[1]))
        return SegmentTiming(planner.plan(zeros, zeros.copy())[0], points.shape[1])
    reference = time_optimal(SplinePath(points, lower, upper), velocity, acceleration)
    _, ref_v, ref_a = reference.evaluate(reference.waypoint_times)
    motion = np.diff(points, axis=0)
    turning = np.ones(points.shape, dtype=bool)  # the ends, and joints that turn back, pass at rest
    turning[1:-1] = np.sign(motion[:-1]) * np.sign(motion[1:]) <= 0

    def attempt(factor: float) -> tuple[list, int]:
        v, a = planner.feasible_state(
            np.where(turning, 0.0, ref_v * factor), np.where(turning, 0.0, ref_a * factor * factor)
        )
        return planner.plan(v, a)

    def duration(factor: float) -> float:
        return sum(segment.duration for segment in attempt(factor)[0])

    tried = {f: duration(f) for f in SLOWDOWN_CANDIDATES}
    best = min(tried, key=tried.__getitem__)
    step = 0.075
    for _ in range(4):  # a few refinements around the best
        for f in (best - step, best + step):
            if 0.05 <= f <= 1.0 and f not in tried:
                tried[f] = duration(f)
        best = min(tried, key=tried.__getitem__)
        step /= 2.0
    segments, stopped = attempt(best)
    logger.debug("ruckig: waypoint states %.3f x the time-optimal ones; %d waypoints passed at rest", best, stopped)
    return SegmentTiming(segments, points.shape[1])


class Ruckig(TimingLawPlugin):
    """Jerk-limited through every waypoint (ruckig, segment by segment).

    Guarantees: see the module docstring — every waypoint passed (to ruckig's precision),
    start and end at rest with zero acceleration, velocity, acceleration and jerk
    within the limits, and between two waypoints each joint within the range of
    their values widened by `overshoot_tolerance_rad` and within its position limits.
    """

    interface_version = 2
    summary = "jerk-limited through every waypoint (ruckig, segment by segment)"
    parameters = (
        SAMPLE_PERIOD,
        ParameterSpec(
            "jerk_ratio",
            10.0,
            "Jerk limit of each joint = this x its acceleration limit, 1/s.",
            min_value=0.1,
            max_value=1000.0,
        ),
        ParameterSpec(
            "overshoot_tolerance_rad",
            0.005,
            "How far a joint may pass beyond the range of a segment's two waypoints, rad.",
            min_value=0.0,
            max_value=1.0,
        ),
    )

    jerk_ratio: float = 10.0
    overshoot_tolerance_rad: float = 0.005

    def time_path(self, request: PathRequest) -> SegmentTiming:
        """The continuous timed path of a checked path of two or more points."""
        return jerk_limited(
            request.points,
            request.velocity,
            request.acceleration,
            request.acceleration * self.jerk_ratio,
            request.lower,
            request.upper,
            self.overshoot_tolerance_rad,
        )
