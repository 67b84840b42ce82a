"""`toppra`: the time-optimal timing law within joint velocity and acceleration limits.

The path is the C2 cubic spline through every waypoint (`SplinePath`); TOPP-RA
(Pham and Pham 2018, the toppra library, seidel solver) finds the fastest ds/dt
along it that starts and ends at rest. TOPP-RA works on a grid of s, and toppra's
"interpolation" discretisation holds the acceleration limits at both ends of
every grid interval. The grid always contains the spline's knots (so that each
interval lies within one cubic piece) and is built in two passes: TOPP-RA first
runs on a coarse uniform grid, and the final grid of about `grid_points`
intervals is spread uniformly in that first solution's *time* (points where the
motion is slow, where a fixed spacing in s loses most) and made denser where
the accelerations would bulge between grid points (see `gridpoints`).

The result is played back exactly as TOPP-RA models it: ds/dt squared is linear
in s on each grid interval (constant path acceleration), so s(t) is piecewise
quadratic and every sample lies on the spline. Between grid points the limits are
not part of TOPP-RA's problem and can be exceeded by a little (of the order of
the grid spacing squared; sampled naively at 1 kHz, toppra's own output exceeds
the acceleration limits by up to 10 %, see bench/trajectory.py). That excess is
measured on the continuous trajectory — exactly for the accelerations (a
quadratic in s on each interval), at 16 points per interval for the velocities —
and removed by slowing the whole trajectory uniformly by the factor it needs
(typically 1.0003-1.003, logged at debug level). With the default grid the
duration is within about 0.5 % of the time-optimal bound for smooth paths and
about 1-1.5 % for rough ones (waypoints with 0.02 rad of noise); a finer grid
(`grid_points`) narrows that at the cost of time (about 20 us per grid point).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.trajectory_generator.path import SplinePath
from sarathi_planner.trajectory_generator.timing import SAMPLE_PERIOD, PathRequest, TimingLawPlugin

logger = logging.getLogger(__name__)

#: velocity samples per grid interval in the check of the continuous trajectory
VELOCITY_CHECKS_PER_INTERVAL = 16
#: the grid is made fine enough that the accelerations bulge at most this much (relative) between points
BULGE_TOLERANCE = 2e-3
#: ... but the grid grows to at most this many times the intervals asked for
MAX_GRID_GROWTH = 3.0


class GridTiming:
    """s(t) from ds/dt squared given on a grid of s, linear in s between grid points.

    Args:
        path: the geometric path.
        grid: s of the grid points, shape (N + 1,), strictly increasing, from 0 to the
            path's length, containing the knots (each interval within one cubic piece).
        x: (ds/dt)^2 at the grid points, shape (N + 1,), >= 0; zero at both ends.
        scale: the whole timing is slowed by this factor (>= 1).

    Attributes:
        path_acceleration: d2s/dt2 on each grid interval, shape (N,) (at scale 1).
        duration: s. waypoint_times: when the path passes each knot, shape (n,), s.

    Raises:
        SarathiError: TRAJECTORY_GENERATION_FAILED if ds/dt is zero on a whole interval.
    """

    def __init__(self, path: SplinePath, grid: np.ndarray, x: np.ndarray, scale: float = 1.0) -> None:
        self.path, self.grid, self.scale = path, grid, scale
        self.x = np.maximum(x, 0.0)
        self.x[0] = self.x[-1] = 0.0
        self._ds = np.diff(grid)
        self._sd = np.sqrt(self.x)
        self.path_acceleration = (self.x[1:] - self.x[:-1]) / (2.0 * self._ds)
        speed_sum = self._sd[:-1] + self._sd[1:]
        if np.any(speed_sum <= 0.0):
            raise SarathiError(
                "the timing stops on the path before its end",
                code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
                hint="check the limits; or use the spline_scaling generator",
            )
        self._dt = 2.0 * self._ds / speed_sum
        self._t = np.concatenate(([0.0], np.cumsum(self._dt)))
        self._piece = path.segment_of(0.5 * (grid[:-1] + grid[1:]))
        self.duration = float(self._t[-1]) * scale
        self.waypoint_times = self._t[np.searchsorted(grid, path.knots).clip(0, len(grid) - 1)] * scale

    def rescaled(self, scale: float) -> GridTiming:
        """The same timing slowed by `scale` (>= 1) in all."""
        return GridTiming(self.path, self.grid, self.x, self.scale * scale)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(times, dtype=float) / self.scale
        i = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(self._dt) - 1)
        u = self.path_acceleration[i]
        tau = np.clip(t - self._t[i], 0.0, self._dt[i])
        sd = self._sd[i] + u * tau
        s = np.clip(self.grid[i] + tau * (self._sd[i] + 0.5 * u * tau), self.grid[i], self.grid[i + 1])
        piece = self._piece[i]
        d1 = self.path(s, 1, piece)
        qd = d1 * sd[:, None]
        qdd = d1 * u[:, None] + self.path(s, 2, piece) * (sd * sd)[:, None]
        return self.path(s, 0, piece), qd / self.scale, qdd / (self.scale * self.scale)

    def peak_ratios(self, velocity: np.ndarray, acceleration: np.ndarray) -> tuple[float, float]:
        """The largest |joint velocity| / limit and |joint acceleration| / limit anywhere (scale 1)."""
        grid, piece, u = self.grid, self._piece, self.path_acceleration
        # acceleration: p'(s) u + p''(s) x(s) is a quadratic in s on each interval; its peak from 3 values
        values = []
        for s in (grid[:-1], 0.5 * (grid[:-1] + grid[1:]), grid[1:]):
            x = self.x[:-1] + 2.0 * u * (s - grid[:-1])
            values.append(self.path(s, 1, piece) * u[:, None] + self.path(s, 2, piece) * x[:, None])
        f0, fm, f1 = values
        b, c = -3.0 * f0 + 4.0 * fm - f1, 2.0 * f0 - 4.0 * fm + 2.0 * f1  # f(r) = f0 + b r + c r^2
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.clip(np.nan_to_num(np.where(c != 0.0, -b / (2.0 * c), 0.0)), 0.0, 1.0)
        peak_acc = np.maximum(np.maximum(np.abs(f0), np.abs(f1)), np.abs(f0 + r * (b + c * r)))
        # velocity: p'(s) sqrt(x(s)), sampled densely on each interval
        fractions = np.linspace(0.0, 1.0, VELOCITY_CHECKS_PER_INTERVAL + 1)
        s = (grid[:-1, None] + np.outer(self._ds, fractions)).ravel()
        pieces = np.repeat(piece, len(fractions))
        x = np.repeat(self.x[:-1], len(fractions)) + 2.0 * np.repeat(u, len(fractions)) * (
            s - np.repeat(grid[:-1], len(fractions))
        )
        speed = np.abs(self.path(s, 1, pieces)) * np.sqrt(np.maximum(x, 0.0))[:, None]
        return float(np.max(speed / velocity)), float(np.max(peak_acc / acceleration))


def gridpoints(
    path: SplinePath,
    intervals: int,
    acceleration: np.ndarray | None = None,
    guide: GridTiming | None = None,
    tolerance: float = BULGE_TOLERANCE,
) -> np.ndarray:
    """About `intervals` grid intervals on `path`, plus the spline's knots.

    Without a `guide` the grid is uniform in s. With one (a coarse solution), the
    points are spread uniformly in the guide's time, which puts them where the
    motion is slow and the timing has most to gain, and made denser wherever the
    joint accelerations would bulge more than `tolerance` (relative) between grid
    points: on one cubic piece the acceleration along an interval of width ds is a
    quadratic in s that bulges 5/8 ds^2 |p'''(s) s''| beyond its chord.
    Where a joint is interpolated shape-preservingly (its acceleration jumps at the
    knots), a grid point just before each interior knot holds the limits on both
    sides of it.
    """
    knots = path.knots
    if guide is None:
        step = path.length / intervals
        pieces = [
            np.linspace(start, end, max(1, math.ceil((end - start) / step - 1e-9)) + 1)[:-1]
            for start, end in zip(knots[:-1], knots[1:])
        ]
        grid = np.concatenate(pieces + [knots[-1:]])
    else:
        s = np.union1d(np.linspace(0.0, path.length, 8 * intervals + 1), knots)
        interval = np.clip(np.searchsorted(guide.grid, s, side="right") - 1, 0, len(guide.grid) - 2)
        x = np.interp(s, guide.grid, guide.x)
        in_time = 1.0 / np.sqrt(np.maximum(x, 0.01 * x.max()))
        in_time *= intervals / _cumulative(s, in_time)[-1]
        jerk = np.max(np.abs(path(s, 3)) / acceleration, axis=1)
        bulge = np.sqrt(0.625 * jerk * np.abs(guide.path_acceleration[interval]) / tolerance)
        excess = _cumulative(s, bulge)[-1] / ((MAX_GRID_GROWTH - 1.0) * intervals)
        cumulative = _cumulative(s, np.maximum(in_time, bulge / max(1.0, excess)))
        count = max(1, math.ceil(cumulative[-1]))
        grid = _with_knots(np.interp(np.linspace(0.0, cumulative[-1], count + 1), cumulative, s), knots)
    if path.shape_preserving:
        before = np.searchsorted(grid, knots[1:-1]) - 1
        grid = np.union1d(grid, knots[1:-1] - 1e-3 * (knots[1:-1] - grid[before]))
    return grid


def _with_knots(points: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """`points` and `knots` merged, without the points much closer to a knot than to their
    other neighbour (a sliver interval would be badly conditioned for TOPP-RA)."""
    grid = np.union1d(points, knots)
    is_knot = np.isin(grid, knots)
    gaps = np.diff(grid)
    left, right = np.concatenate(([np.inf], gaps)), np.concatenate((gaps, [np.inf]))
    sliver = ~is_knot & ((np.roll(is_knot, 1) & (left < 0.25 * right)) | (np.roll(is_knot, -1) & (right < 0.25 * left)))
    return grid[~sliver]


def _cumulative(s: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The integral of f over s from s[0] to each s (trapezoids)."""
    return np.concatenate(([0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s))))


def _constraints(velocity: np.ndarray, acceleration: np.ndarray) -> list:
    """toppra's joint velocity and acceleration constraints ("interpolation" discretisation)."""
    import toppra.constraint

    return [
        toppra.constraint.JointVelocityConstraint(np.column_stack((-velocity, velocity))),
        toppra.constraint.JointAccelerationConstraint(
            np.column_stack((-acceleration, acceleration)),
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        ),
    ]


def _solve(path: SplinePath, grid: np.ndarray, constraints: list) -> GridTiming:
    """TOPP-RA (seidel solver) on `grid`: the fastest rest-to-rest timing at the grid points."""
    import toppra.algorithm

    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid, solver_wrapper="seidel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise SarathiError(
            f"TOPP-RA found no timing of the path ({instance.problem_data.return_code})",
            code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
            hint="check that the velocity and acceleration limits are > 0; or use the spline_scaling generator",
        )
    return GridTiming(path, grid, np.asarray(sd, dtype=float) ** 2)


def time_optimal(
    path: SplinePath, velocity: np.ndarray, acceleration: np.ndarray, intervals: int = 400, guide_intervals: int = 60
) -> GridTiming:
    """The time-optimal rest-to-rest timing of `path` within the limits (shape (dof,), rad/s, rad/s^2).

    TOPP-RA runs twice: on a coarse uniform grid of `guide_intervals`, then on a grid
    of about `intervals` shaped by that first solution (`gridpoints`); with 0 guide
    intervals, once on a uniform grid. Whatever the result still exceeds between grid
    points is removed by slowing it uniformly.

    Raises:
        SarathiError: TRAJECTORY_GENERATION_FAILED if TOPP-RA finds no parameterisation.
    """
    constraints = _constraints(velocity, acceleration)
    guide = _solve(path, gridpoints(path, guide_intervals), constraints) if guide_intervals else None
    timing = _solve(path, gridpoints(path, intervals, acceleration, guide), constraints)
    peak_velocity, peak_acceleration = timing.peak_ratios(velocity, acceleration)
    scale = max(1.0, peak_velocity, math.sqrt(peak_acceleration))
    if scale > 1.0:
        logger.debug(
            "TOPP-RA exceeds the limits between grid points by %.2e: slowed by %.6f",
            max(peak_velocity, peak_acceleration) - 1.0,
            scale,
        )
        timing = timing.rescaled(scale * (1.0 + 1e-9))
    return timing


class Toppra(TimingLawPlugin):
    """Time-optimal under joint velocity and acceleration limits (TOPP-RA) on the C2 spline.

    Guarantees: starts at the first and ends at the last waypoint, at rest (the
    acceleration at the two ends is not zero: an acceleration-limited time-optimal
    motion starts at full acceleration); passes exactly through every waypoint
    (`Trajectory.waypoint_times`); no joint exceeds its velocity or acceleration
    limit anywhere; positions stay within the position limits when the waypoints do.
    Jerk is not limited (use `ruckig` for that).
    """

    interface_version = 2
    summary = "time-optimal under joint velocity and acceleration limits (TOPP-RA on a C2 cubic spline)"
    parameters = (
        SAMPLE_PERIOD,
        ParameterSpec(
            "grid_points",
            400,
            "About how many intervals TOPP-RA's grid has on the path (the "
            "spline's knots are added); more: closer to time-optimal, slower.",
            min_value=20,
            max_value=100_000,
        ),
    )

    grid_points: int = 400

    def time_path(self, request: PathRequest) -> GridTiming:
        """The continuous time-optimal trajectory of a checked path of two or more points."""
        path = SplinePath(request.points, request.lower, request.upper)
        return time_optimal(path, request.velocity, request.acceleration, self.grid_points)
