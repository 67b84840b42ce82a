"""`cubic`: a piecewise cubic through every knot, at the knots' times.

- With the knots' velocities: on each interval the cubic Hermite polynomial with the
  knots' positions and velocities at its two ends (C1: positions and velocities are
  continuous and exact at the knots; the acceleration jumps at a knot).
- Without them: the C2 cubic spline through the positions with zero velocity at both
  ends ("clamped"); positions exact at the knots, velocities and accelerations continuous.

The knots' accelerations are not used: a cubic has no room for them. At a knot, where a
C1 cubic has two accelerations, a set-point carries the one of the interval that starts there.

Limits. Between feasible knots a cubic can still ask too much: a Hermite interval in
which the true acceleration changes sign peaks at up to 1.5 x it (measured: up to 1.25 x
on time-optimal trajectories sampled at 4 ms, ~1.002 x on the velocity). The peaks are
computed exactly from the polynomials (acceleration: at an interval's ends; velocity: also
where its acceleration is zero). If a peak is over its limit, the whole motion is slowed
uniformly by the least factor k that brings it within (t -> k t: velocities / k,
accelerations / k^2, positions unchanged), so the knots are still reached exactly, at k
times their times; or, with `slow_down` false, the request is refused with
JOINT_LIMITS_VIOLATED. Within the limits (k = 1) the knots are reached at their times.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline, PPoly

from sarathi_control.interpolator.interface import JointLimits, TimedTrajectory
from sarathi_control.interpolator.sampling import LIMIT_SLACK, MotionInterpolator
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec


def cubic_peaks(spline: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """The largest |velocity| (rad/s) and |acceleration| (rad/s^2) of each joint of a piecewise
    cubic `spline` (scipy, axis 0 = time), exactly; shape (dof,) each."""
    c3, c2, c1 = spline.c[0], spline.c[1], spline.c[2]  # shape (intervals, dof); x local to the interval
    h = np.diff(spline.x)[:, None]
    start_v, end_v = c1, 3.0 * c3 * h * h + 2.0 * c2 * h + c1
    start_a, end_a = 2.0 * c2, 6.0 * c3 * h + 2.0 * c2
    with np.errstate(divide="ignore", invalid="ignore"):
        turn = np.where(c3 != 0.0, -c2 / (3.0 * c3), -1.0)  # where the acceleration is zero
    inside = (turn > 0.0) & (turn < h)
    turn_v = np.where(inside, (3.0 * c3 * turn + 2.0 * c2) * turn + c1, 0.0)
    velocity = np.max(np.abs(np.stack([start_v, end_v, turn_v])), axis=(0, 1))
    acceleration = np.max(np.abs(np.stack([start_a, end_a])), axis=(0, 1))
    return velocity, acceleration


def cubic_extents(spline: PPoly) -> tuple[np.ndarray, np.ndarray]:
    """The lowest and highest position (rad) of each joint on each interval of a piecewise cubic
    `spline` (scipy, axis 0 = time), exactly; shape (intervals, dof) each."""
    c3, c2, c1, c0 = spline.c
    h = np.diff(spline.x)[:, None]
    ends = [c0, ((c3 * h + c2) * h + c1) * h + c0]
    with np.errstate(divide="ignore", invalid="ignore"):  # where the velocity 3 c3 x^2 + 2 c2 x + c1 is 0
        root = np.sqrt(np.maximum(c2 * c2 - 3.0 * c3 * c1, 0.0))
        turns = [
            np.where(c3 != 0.0, (-c2 + sign * root) / (3.0 * c3), np.where(c2 != 0.0, -c1 / (2.0 * c2), -1.0))
            for sign in (-1.0, 1.0)
        ]
    for x in turns:
        inside = (x > 0.0) & (x < h) & (c2 * c2 - 3.0 * c3 * c1 >= 0.0)
        ends.append(np.where(inside, ((c3 * x + c2) * x + c1) * x + c0, c0))
    values = np.stack(ends)
    return values.min(axis=0), values.max(axis=0)


class CubicMotion:
    """A piecewise cubic `spline` (knot times from 0), played `stretch` (>= 1) times slower."""

    def __init__(self, spline: PPoly, stretch: float = 1.0) -> None:
        self.spline = spline
        self.stretch = stretch
        self.duration = float(spline.x[-1]) * stretch

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        local = np.clip(np.asarray(times, dtype=float) / self.stretch, 0.0, self.spline.x[-1])
        return (
            self.spline(local),
            self.spline(local, 1) / self.stretch,
            self.spline(local, 2) / (self.stretch * self.stretch),
        )


def cubic_through(trajectory: TimedTrajectory) -> PPoly:
    """The Hermite cubic of the knots (with velocities) or their clamped C2 spline (without)."""
    if trajectory.velocities is not None:
        return CubicHermiteSpline(trajectory.times, trajectory.positions, trajectory.velocities, axis=0)
    return CubicSpline(trajectory.times, trajectory.positions, axis=0, bc_type="clamped")


class Cubic(MotionInterpolator):
    """Piecewise cubic through every knot at its time (Hermite with the knots' velocities, else C2 spline).

    Guarantees: every knot's position (and velocity, when given) exact; the first and last
    set-points the end knots; velocities continuous; within the velocity and acceleration
    limits (by slowing the motion uniformly, see the module docstring, or refusing).
    """

    interface_version = 2
    summary = "piecewise cubic through every knot (Hermite with the knots' velocities, else C2 spline)"
    parameters = (
        ParameterSpec(
            "slow_down",
            True,
            "If the cubic through the knots would exceed a velocity or "
            "acceleration limit: slow the whole motion uniformly just enough (true), or refuse the "
            "request with JOINT_LIMITS_VIOLATED (false).",
        ),
    )

    def motion(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> CubicMotion:
        spline = cubic_through(trajectory)
        velocity, acceleration = cubic_peaks(spline)
        over_v, over_a = velocity / limits.velocity, acceleration / limits.acceleration
        stretch = max(1.0, float(np.max(over_v)), math.sqrt(float(np.max(over_a))))
        if stretch <= 1.0 + LIMIT_SLACK:
            return CubicMotion(spline)
        what, over = ("velocity", over_v) if np.max(over_v) >= math.sqrt(np.max(over_a)) else ("acceleration", over_a)
        joint = int(np.argmax(over))
        if not self.option("slow_down"):
            raise SarathiError(
                f"the cubic through the knots asks joint {joint + 1} for {over[joint]:.3f} x its {what} limit",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="set the interpolator's cubic.slow_down to true, time the trajectory with "
                "lower scaling, or use the trapezoidal or ruckig method",
            )
        stretch *= 1.0 + 1e-9
        self.logger.info(
            f"cubic: slowed {stretch:.4f} x to keep joint {joint + 1} within its {what} "
            f"limit ({over[joint]:.3f} x it at the knots' times)"
        )
        return CubicMotion(spline, stretch)
