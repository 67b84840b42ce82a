"""`spline_scaling`: the thesis's timing law — a cubic spline traversed at a constant rate.

Thesis 3.2: the path p(s) is a cubic spline that interpolates every path point
(3.2.1; here `SplinePath`, s the chord length); the simplest timing law is the
proportional one, s = lambda t, and eq. 3.7 picks the largest lambda for which no
joint exceeds its velocity, acceleration (or jerk) limit:

    lambda = min(v / max|p'|, sqrt(a / max|p''|), cbrt(j / max|p'''|)).

A constant rate cannot start or end at rest, which the thesis notes "is usually a
requirement"; "in this case, some other continuous motion law must be imposed".
The motion law here is the one of modern point-to-point practice (a trapezoidal
velocity with cycloidal blends, "modified trapezoid"): s = L sigma(t / T), where
sigma rises from 0 to 1 with a constant rate in the middle — the thesis's
constant timing law — and a blend of fraction r of the duration at each end, in
which the rate grows from zero as (1 - cos) so that velocity and acceleration are
continuous and both are zero at the start and the end (the jerk is bounded). Eq. 3.7
is then applied to the whole composite curve q(tau) = p(L sigma(tau)), tau = t / T
in [0, 1]: its derivatives scale by 1/T, 1/T^2, 1/T^3, so the smallest duration
within the limits is

    T = max_j max(max|dq_j/dtau| / v_j, sqrt(max|d2q_j/dtau2| / a_j), cbrt(max|d3q_j/dtau3| / j_j)),

and r is chosen (among a few candidates, then refined) to make T smallest.

The maxima are taken on a grid of tau that includes the instants of every knot
(where the acceleration of the constant-rate phase peaks: p'' is piecewise linear)
and of every stationary point of each joint's p' (where its velocity peaks); the
candidates are compared on a coarse grid, the chosen law's duration is computed on
a fine one (20,000 instants plus the critical ones). Being the same
spline at a constant rate for most of the way, the result is slower than the
time-optimal `toppra` everywhere the path is easy and as slow as its hardest spot
requires: that is the price of the thesis's simplicity (see bench/trajectory.py).
"""

from __future__ import annotations

import math

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.trajectory_generator.path import SplinePath
from sarathi_planner.trajectory_generator.timing import SAMPLE_PERIOD, PathRequest, TimingLawPlugin

#: blend fractions tried first; the best one is then refined
BLEND_CANDIDATES = (0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)


class MotionLaw:
    """sigma(tau) on [0, 1]: a constant rate between two cycloidal blends of fraction `blend`.

    sigma(0) = 0, sigma(1) = 1; its first and second derivatives are zero at both ends.
    """

    def __init__(self, blend: float) -> None:
        if not 0.0 < blend <= 0.5:
            raise ValueError(f"blend fraction {blend} is not in (0, 0.5]")
        self.blend = blend
        self.rate = 1.0 / (1.0 - blend)  # sigma' in the constant phase

    def __call__(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """sigma and its first three derivatives at `tau` (shape (n,), in [0, 1])."""
        tau = np.asarray(tau, dtype=float)
        mirrored = tau > 0.5
        t = np.where(mirrored, 1.0 - tau, tau)  # by symmetry, sigma(tau) = 1 - sigma(1 - tau)
        r, c = self.blend, self.rate
        w = math.pi / r
        blending = t < r
        tb = np.minimum(t, r)
        sigma = np.where(blending, 0.5 * c * (tb - np.sin(w * tb) / w), 0.5 * c * r + c * (t - r))
        d1 = np.where(blending, 0.5 * c * (1.0 - np.cos(w * tb)), c)
        d2 = np.where(blending, 0.5 * c * w * np.sin(w * tb), 0.0)
        d3 = np.where(blending, 0.5 * c * w * w * np.cos(w * tb), 0.0)
        sign = np.where(mirrored, -1.0, 1.0)
        return np.where(mirrored, 1.0 - sigma, sigma), d1, sign * d2, d3

    def inverse(self, sigma: np.ndarray) -> np.ndarray:
        """tau at which the law reaches each `sigma` (in [0, 1])."""
        table = np.linspace(0.0, 1.0, 4001)
        values = self(table)[0]
        tau = np.interp(sigma, values, table)
        for _ in range(3):  # Newton steps from the table's estimate
            value, rate = self(tau)[:2]
            tau = np.clip(tau - np.where(rate > 1e-9, (value - sigma) / np.maximum(rate, 1e-9), 0.0), 0.0, 1.0)
        return tau


class ScaledTiming:
    """q(t) = p(L sigma(t / T)): the path at the motion law `law`, lasting `duration`."""

    def __init__(self, path: SplinePath, law: MotionLaw, duration: float) -> None:
        self.path, self.law, self.duration = path, law, float(duration)
        self.waypoint_times = law.inverse(path.knots / path.length) * self.duration
        self.waypoint_times[0], self.waypoint_times[-1] = 0.0, self.duration

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        length, duration = self.path.length, self.duration
        sigma, d1, d2, _ = self.law(np.clip(np.asarray(times, dtype=float) / duration, 0.0, 1.0))
        s = np.clip(length * sigma, 0.0, length)
        p1, p2 = self.path(s, 1), self.path(s, 2)
        rate = (length * d1 / duration)[:, None]
        return (self.path(s, 0), p1 * rate, p1 * (length * d2 / duration**2)[:, None] + p2 * rate * rate)


def _stationary_s(path: SplinePath) -> np.ndarray:
    """s of every stationary point of a joint's p' (p'' = 0) inside a piece."""
    c = path.coefficients  # (n-1, 4, dof)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -c[:, 2] / (3.0 * c[:, 3])
    widths = np.diff(path.knots)[:, None]
    inside = np.isfinite(h) & (h > 0.0) & (h < widths)
    return np.unique((path.knots[:-1, None] + np.where(inside, h, 0.0))[inside])


def _derivatives(
    path: SplinePath, length: float, s: np.ndarray, segment: np.ndarray, law_values: tuple, third: bool
) -> list[np.ndarray]:
    """d^k q / dtau^k of q(tau) = p(L sigma(tau)) for k = 1, 2 (and 3), each shape (n, dof)."""
    _, d1, d2, d3 = law_values
    p1, p2 = path(s, 1, segment), path(s, 2, segment)
    rate, rate_change = (length * d1)[:, None], (length * d2)[:, None]
    out = [p1 * rate, p1 * rate_change + p2 * rate * rate]
    if third:
        out.append(path(s, 3, segment) * rate**3 + 3.0 * p2 * rate * rate_change + p1 * (length * d3)[:, None])
    return out


def required_duration(
    path: SplinePath,
    law: MotionLaw,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    jerk: np.ndarray | None = None,
    samples: int = 2000,
    stationary_s: np.ndarray | None = None,
) -> float:
    """The shortest duration of `path` under `law` within the limits (eq. 3.7 on the composite
    curve), from `samples` values of tau (half of them in the blends), the instants of
    `stationary_s` (s) and of every knot.

    At a knot both polynomial pieces count: a shape-preserving joint's p'' jumps there,
    and every joint's p''' does.
    """
    length, knots = path.length, path.knots
    r = law.blend  # half the samples in the blends, where sigma'' lives
    tau = np.concatenate(
        (
            np.linspace(0.0, r, samples // 4 + 1),
            np.linspace(r, 1.0 - r, samples // 2 + 1),
            np.linspace(1.0 - r, 1.0, samples // 4 + 1),
        )
    )
    if stationary_s is not None and len(stationary_s):
        tau = np.union1d(tau, law.inverse(stationary_s / length))
    values = law(tau)
    s = np.clip(length * values[0], 0.0, length)
    derivatives = _derivatives(path, length, s, path.segment_of(s), values, jerk is not None)
    at_knots = law(law.inverse(knots / length))
    pieces = np.arange(len(knots) - 1)
    for knot in (pieces, pieces + 1):  # each piece at the knots at both its ends
        more = _derivatives(path, length, knots[knot], pieces, tuple(v[knot] for v in at_knots), jerk is not None)
        derivatives = [np.concatenate((d, e)) for d, e in zip(derivatives, more)]
    limits = [velocity, acceleration] + ([jerk] if jerk is not None else [])
    return float(
        max(
            np.max(np.abs(d) / limit) ** (1.0 / order)
            for order, (d, limit) in enumerate(zip(derivatives, limits), start=1)
        )
    )


def scaled_timing(
    path: SplinePath, velocity: np.ndarray, acceleration: np.ndarray, jerk: np.ndarray | None = None
) -> ScaledTiming:
    """The fastest timing of `path` by a constant rate with cycloidal blends within the limits.

    velocity, acceleration, jerk: shape (dof,), rad/s, rad/s^2, rad/s^3 (jerk None: not limited).

    Raises:
        SarathiError: TRAJECTORY_GENERATION_FAILED if no finite duration keeps the limits.
    """
    stationary = _stationary_s(path)

    def cost(blend: float) -> float:
        return required_duration(path, MotionLaw(blend), velocity, acceleration, jerk, 1000, stationary)

    costs = {blend: cost(blend) for blend in BLEND_CANDIDATES}
    best = min(costs, key=costs.__getitem__)
    # golden-section refinement between the best candidate's neighbours
    index = BLEND_CANDIDATES.index(best)
    low = BLEND_CANDIDATES[index - 1] if index else 0.001
    high = BLEND_CANDIDATES[min(len(BLEND_CANDIDATES) - 1, index + 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = high - ratio * (high - low), low + ratio * (high - low)
    fa, fb = cost(a), cost(b)
    for _ in range(10):
        if fa < fb:
            high, b, fb = b, a, fa
            a = high - ratio * (high - low)
            fa = cost(a)
        else:
            low, a, fa = a, b, fb
            b = low + ratio * (high - low)
            fb = cost(b)
    costs.update({a: fa, b: fb})
    best = min(costs, key=costs.__getitem__)
    law = MotionLaw(best)
    duration = required_duration(path, law, velocity, acceleration, jerk, 20_000, stationary)
    if not (math.isfinite(duration) and duration > 0.0):
        raise SarathiError(
            f"no duration keeps the path within the limits (got {duration})",
            code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
            hint="check that the velocity and acceleration limits are > 0",
        )
    return ScaledTiming(path, law, duration * (1.0 + 1e-9))


class SplineScaling(TimingLawPlugin):
    """The thesis's timing law: the cubic spline at a constant rate (eq. 3.7), starting and ending at rest.

    Guarantees: starts at the first and ends at the last waypoint at rest, with zero
    acceleration too; passes exactly through every waypoint (`Trajectory.waypoint_times`);
    velocity and acceleration continuous, no joint beyond its velocity or acceleration
    limit (nor, with `jerk_ratio` > 0, its jerk limit) anywhere; positions within the
    position limits when the waypoints are. Never faster than `toppra` on the same
    path (both follow the same spline).
    """

    interface_version = 2
    summary = "the thesis's timing law: a cubic spline at a constant rate (eq. 3.7), cycloidal start and stop"
    parameters = (
        SAMPLE_PERIOD,
        ParameterSpec(
            "jerk_ratio",
            0.0,
            "Jerk limit of each joint = this x its acceleration limit, 1/s "
            "(the third term of eq. 3.7); 0: jerk not limited.",
            min_value=0.0,
            max_value=1000.0,
        ),
    )

    jerk_ratio: float = 0.0

    def time_path(self, request: PathRequest) -> ScaledTiming:
        """The continuous timed path of a checked path of two or more points."""
        path = SplinePath(request.points, request.lower, request.upper)
        jerk = request.acceleration * self.jerk_ratio if self.jerk_ratio > 0.0 else None
        return scaled_timing(path, request.velocity, request.acceleration, jerk)
