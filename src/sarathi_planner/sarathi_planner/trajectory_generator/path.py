"""The geometric path every timing law works on: a cubic spline through the waypoints.

Thesis 3.2.1: the path points come from the path planner, which certified the
motion between them, so the curve *interpolates* them (passes exactly through
each one) rather than approximating them. The spline is C2 (continuous
acceleration, scipy's not-a-knot end conditions) and its parameter ``s`` is the
cumulative chord length of the waypoints in joint space (rad), so that
``|dp/ds|`` stays close to 1 and no segment is traversed much faster than another.

A cubic spline can overshoot its waypoints. When a joint's spline leaves the
joint's position limits (the waypoints being within them), that joint alone is
interpolated by a monotone, shape-preserving cubic (PCHIP, Fritsch-Carlson)
instead: it passes through the same points at the same ``s`` and never leaves
the range of the two waypoints it joins, at the price of being only C1 in that
joint (its acceleration jumps at the waypoints; the timing laws account for it).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from sarathi_core.framework.errors import ErrorCode, SarathiError

logger = logging.getLogger(__name__)

#: consecutive waypoints closer than this (max over the joints, rad) are one point
DUPLICATE_TOLERANCE_RAD = 1e-6
#: a waypoint this far beyond a position limit (rad) is refused; closer ones are accepted as they are
LIMIT_TOLERANCE_RAD = 1e-6


def as_path_array(waypoints: np.ndarray) -> np.ndarray:
    """`waypoints` as a float array of shape (n, dof), n >= 1, dof >= 1.

    Raises:
        SarathiError: INVALID_REQUEST for another shape.
    """
    try:
        points = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SarathiError(
            f"a path is an (n, dof) array of joint values: {exc}",
            code=ErrorCode.INVALID_REQUEST,
            hint="give the same number of joint values in every path point",
        ) from exc
    if points.size == 0:
        raise SarathiError(
            "the path is empty", code=ErrorCode.INVALID_REQUEST, hint="give at least a start and an end point"
        )
    if points.ndim != 2:
        raise SarathiError(
            f"a path is an (n, dof) array of joint values, got shape {points.shape}",
            code=ErrorCode.INVALID_REQUEST,
            hint="give one row of joint values per path point",
        )
    return points


def refine(waypoints: np.ndarray, step_rad: float) -> np.ndarray:
    """The path with points added on its straight edges, so that no joint moves more than `step_rad`
    between consecutive points; shape (m, dof), m >= n, the given points kept exactly.

    The planner certified the straight edges between its waypoints; a spline through
    few waypoints bows far from them (and can hit what the edges cleared), a spline
    through points close together on the edges keeps to them except for a small
    rounding at the corners. `step_rad` <= 0 returns the path as it is."""
    points = np.asarray(waypoints, float)
    if step_rad <= 0.0 or len(points) < 2 or points.ndim != 2 or not np.all(np.isfinite(points)):
        return points  # nothing to refine, or a path the timing law refuses with the reason
    refined = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        count = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / step_rad)))
        refined.extend(a + (b - a) * (k / count) for k in range(1, count))
        refined.append(b)  # exactly: a + (b - a) * 1.0 may differ from b by rounding
    return np.array(refined)


def clean_waypoints(
    waypoints: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The waypoints, checked, without consecutive duplicates.

    Returns the kept points, shape (m, dof), rad, 1 <= m <= n, the first and the last
    exactly as given; and for each given point the index of the kept point it is,
    shape (n,).

    Args:
        waypoints: shape (n, dof), n >= 2, rad.
        lower, upper: position limits, shape (dof,), rad; None: not checked.

    Raises:
        SarathiError: INVALID_REQUEST for fewer than two points or a wrong shape,
            INVALID_JOINT_VALUES for NaN or infinite values, JOINT_LIMITS_VIOLATED for a
            waypoint outside the position limits.
    """
    points = as_path_array(waypoints)
    if len(points) < 2:
        raise SarathiError(
            f"a path needs at least two points (a start and an end), got {len(points)}",
            code=ErrorCode.INVALID_REQUEST,
            hint="include the start configuration as the first path point",
        )
    bad = np.argwhere(~np.isfinite(points))
    if len(bad):
        point, joint = bad[0]
        raise SarathiError(
            f"path point {point + 1} has a value that is not finite (joint {joint + 1}: {points[point, joint]})",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="every joint value must be a finite number of radians",
        )
    if lower is not None and upper is not None:
        outside = np.argwhere((points < lower - LIMIT_TOLERANCE_RAD) | (points > upper + LIMIT_TOLERANCE_RAD))
        if len(outside):
            point, joint = outside[0]
            raise SarathiError(
                f"path point {point + 1} is outside the position limits: joint {joint + 1} = "
                f"{points[point, joint]:.6f} rad not in [{lower[joint]:.6f}, {upper[joint]:.6f}]",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="plan the path within the robot's joint limits",
            )
    keep, index = [0], np.zeros(len(points), dtype=int)
    for i in range(1, len(points)):
        if np.max(np.abs(points[i] - points[keep[-1]])) > DUPLICATE_TOLERANCE_RAD:
            keep.append(i)
        index[i] = len(keep) - 1
    if len(keep) > 1 and keep[-1] != len(points) - 1:
        keep[-1] = len(points) - 1  # a run of duplicates at the end: keep the exact last point
    if len(keep) < len(points):
        logger.debug("dropped %d duplicate path points", len(points) - len(keep))
    return points[keep], index


class SplinePath:
    """p(s), a piecewise cubic through `waypoints`; s in [0, length], rad of chord length.

    Evaluation follows toppra's geometric-path protocol (``path(s, order)``, `dof`,
    `path_interval`), so the same object feeds toppra and the other timing laws.

    Args:
        waypoints: shape (n, dof), n >= 2, distinct consecutive points, rad.
        lower, upper: position limits, shape (dof,), rad; None: no overshoot check.

    Attributes:
        knots: s of each waypoint, shape (n,), strictly increasing, knots[0] = 0.
        coefficients: shape (n - 1, 4, dof); on segment i, with h = s - knots[i],
            p(s) = c[i, 0] + c[i, 1] h + c[i, 2] h^2 + c[i, 3] h^3.
        shape_preserving: joints interpolated by PCHIP because their C2 spline
            left the position limits.
    """

    def __init__(self, waypoints: np.ndarray, lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> None:
        points = np.asarray(waypoints, dtype=float)
        self.waypoints_rad = points
        self.knots = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))
        self.coefficients = _power_basis(CubicSpline(self.knots, points, bc_type="not-a-knot"))
        self.shape_preserving: tuple[int, ...] = ()
        if lower is not None and upper is not None:
            low, high = self.position_range()
            # the waypoints may touch a limit within LIMIT_TOLERANCE_RAD: they bound the check too
            over = np.flatnonzero(
                (low < np.minimum(lower, points.min(axis=0))) | (high > np.maximum(upper, points.max(axis=0)))
            )
            if len(over):
                monotone = _power_basis(PchipInterpolator(self.knots, points))
                self.coefficients[:, :, over] = monotone[:, :, over]
                self.shape_preserving = tuple(int(j) for j in over)
                logger.debug(
                    "cubic spline overshoots the position limits in joints %s: shape-preserving interpolation there",
                    [j + 1 for j in over],
                )

    @property
    def dof(self) -> int:
        return self.waypoints_rad.shape[1]

    @property
    def length(self) -> float:
        """Chord length of the path, rad."""
        return float(self.knots[-1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self.length])

    def segment_of(self, s: np.ndarray) -> np.ndarray:
        """Index of the segment each s lies in (a knot belongs to the segment it starts)."""
        return np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, len(self.knots) - 2)

    def __call__(self, s: float | np.ndarray, order: int = 0, segment: np.ndarray | None = None) -> np.ndarray:
        """The `order`-th derivative (0-3) at `s`: shape (m, dof) for an array, (dof,) for a scalar.

        `segment` picks the polynomial piece for each s (e.g. the left one at a knot);
        default `segment_of(s)`.
        """
        scalar = np.ndim(s) == 0
        s = np.atleast_1d(np.asarray(s, dtype=float))
        index = self.segment_of(s) if segment is None else np.atleast_1d(segment)
        c = self.coefficients[index]  # (m, 4, dof)
        h = (s - self.knots[index])[:, None]
        if order == 0:
            value = c[:, 0] + h * (c[:, 1] + h * (c[:, 2] + h * c[:, 3]))
        elif order == 1:
            value = c[:, 1] + h * (2.0 * c[:, 2] + 3.0 * h * c[:, 3])
        elif order == 2:
            value = 2.0 * c[:, 2] + 6.0 * h * c[:, 3]
        elif order == 3:
            value = np.broadcast_to(6.0 * c[:, 3], h.shape[:1] + c.shape[2:]).copy()
        else:
            raise ValueError(f"order {order} is not 0-3")
        return value[0] if scalar else value

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        """The exact lowest and highest value of each joint along the path, shape (dof,) each, rad."""
        c = self.coefficients  # (n-1, 4, dof)
        widths = np.diff(self.knots)[:, None]
        candidates = [c[:, 0], c[:, 0] + widths * (c[:, 1] + widths * (c[:, 2] + widths * c[:, 3]))]
        # stationary points: c1 + 2 c2 h + 3 c3 h^2 = 0 inside the segment
        a, b, k = 3.0 * c[:, 3], 2.0 * c[:, 2], c[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.sqrt(np.maximum(b * b - 4.0 * a * k, 0.0))
            quadratic = np.abs(a) > 1e-12 * (np.abs(b) + np.abs(k) + 1e-300)
            roots = (
                np.where(quadratic, (-b + root) / (2.0 * a), -k / b),
                np.where(quadratic, (-b - root) / (2.0 * a), -k / b),
            )
        for h in roots:
            valid = np.isfinite(h) & (h > 0.0) & (h < widths) & (b * b - 4.0 * a * k >= 0.0)
            h = np.where(valid, h, 0.0)
            candidates.append(np.where(valid, c[:, 0] + h * (c[:, 1] + h * (c[:, 2] + h * c[:, 3])), c[:, 0]))
        stacked = np.concatenate(candidates)
        return stacked.min(axis=0), stacked.max(axis=0)


def _power_basis(spline) -> np.ndarray:
    """scipy's piecewise polynomial (coefficients highest power first) as (n - 1, 4, dof), lowest first."""
    return np.ascontiguousarray(np.transpose(spline.c[::-1], (1, 0, 2)))
