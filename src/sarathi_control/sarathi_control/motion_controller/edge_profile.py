"""The time-optimal motion along a path's straight edges, rest to rest at each corner (pure, no ROS).

A planned path is piecewise linear in joint space: its edges are what the path planner
certified collision-free. Moving along an edge from waypoint a to b as q = a + (b - a) s,
s in [0, 1], joint j moves |b_j - a_j| ds/dt, so the joint limits bound the path speed:

    ds/dt <= min_j v_j / |b_j - a_j|,   d2s/dt2 <= min_j a_j / |b_j - a_j|,   d3s/dt3 <= min_j j_j / |b_j - a_j|

At a corner the direction jumps, so a motion that keeps to the edges must be at rest there.
Within those bounds the time-optimal rest-to-rest motion of s on one edge is bang-bang: a
trapezoid of ds/dt (or a triangle on a short edge), and with a jerk limit the seven-phase
double-S profile (jerk +J, 0, -J while accelerating, cruise, and the mirror image). Its
duration, summed over the edges, is the time-optimal bound for executing the certified path
itself (a blend that leaves the edges could be faster; it is not certified).

Units: rad, rad/s, rad/s^2, rad/s^3, s. Arrays: positions shape (n, dof), limits (dof,).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.trajectory import Trajectory

#: edges shorter than this (largest joint motion, rad) take no time
_EPS = 1e-12


def checked_path(waypoints: np.ndarray) -> np.ndarray:
    """`waypoints` as a float array of shape (n, dof), n >= 1; SarathiError INVALID_JOINT_VALUES if not, or
    with a value that is not finite."""
    points = np.asarray(waypoints, float)
    if points.ndim != 2 or len(points) < 1 or not np.all(np.isfinite(points)):
        raise SarathiError(
            f"a path of shape {points.shape} with finite values is needed",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="give (n, dof) joint positions, rad",
        )
    return points


def jerk_limits(values: Sequence[float], dof: int) -> np.ndarray | None:
    """The jerk limits of the `dof` joints (rad/s^3) that the parameter `values` give; None when it
    is the single 0 of "no jerk limit".

    Raises:
        SarathiError: INVALID_REQUEST when not one value per joint, or a value is not finite or not > 0.
    """
    array = np.asarray(list(values), float)
    if array.shape == (1,) and array[0] == 0.0:
        return None
    if array.shape != (dof,) or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise SarathiError(
            f"jerk_limits {array.tolist()} are not {dof} finite values > 0 (one per joint)",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"give {dof} jerk limits in rad/s^3 in the active joints' order, e.g. 10 x each "
            "acceleration limit, or [0.0] for no jerk limit",
        )
    return array


@dataclasses.dataclass(frozen=True)
class _Edge:
    """One edge's motion of s from 0 to 1: pieces of constant jerk, each (start time s, start s,
    start ds/dt, start d2s/dt2, jerk), relative to the edge's start."""

    start: np.ndarray  # (dof,) rad
    delta: np.ndarray  # (dof,) rad
    duration: float
    pieces: tuple[tuple[float, float, float, float, float], ...]

    def evaluate(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s, ds/dt, d2s/dt2, d3s/dt3 at times `tau` (m,) since the edge's start."""
        starts = np.array([p[0] for p in self.pieces])
        k = np.clip(np.searchsorted(starts, tau, side="right") - 1, 0, len(self.pieces) - 1)
        t0, s0, v0, a0, j = (np.array([p[i] for p in self.pieces])[k] for i in range(5))
        u = np.clip(tau - t0, 0.0, None)
        s = s0 + v0 * u + a0 * u**2 / 2.0 + j * u**3 / 6.0
        v = v0 + a0 * u + j * u**2 / 2.0
        a = a0 + j * u
        done = tau >= self.duration
        return (
            np.where(done, 1.0, np.clip(s, 0.0, 1.0)),
            np.where(done, 0.0, v),
            np.where(done, 0.0, a),
            np.where(done, 0.0, j),
        )


def _accelerating(v: float, a_max: float, j_max: float) -> tuple[float, float]:
    """(duration of the rise from rest to speed v, the jerk phase's length) at a_max and j_max."""
    if math.isinf(j_max):
        return v / a_max, 0.0
    if v * j_max >= a_max * a_max:
        return v / a_max + a_max / j_max, a_max / j_max
    rise = math.sqrt(v / j_max)
    return 2.0 * rise, rise


def _edge_pieces(v_max: float, a_max: float, j_max: float) -> tuple[float, list]:
    """The time-optimal rest-to-rest motion over s in [0, 1] (duration, pieces as in _Edge)."""
    v = v_max
    if v * _accelerating(v, a_max, j_max)[0] > 1.0:  # v_max is not reached: the peak speed fits the edge
        low, high = 0.0, v_max
        for _ in range(100):  # distance v * rise(v) grows with v
            middle = 0.5 * (low + high)
            low, high = (middle, high) if middle * _accelerating(middle, a_max, j_max)[0] <= 1.0 else (low, middle)
        v = low
    rise, jerk_time = _accelerating(v, a_max, j_max)
    cruise = max(0.0, (1.0 - v * rise) / v)
    peak = a_max if math.isinf(j_max) else min(a_max, j_max * jerk_time)
    j = 0.0 if math.isinf(j_max) else j_max
    flat = rise - 2.0 * jerk_time
    phases = [  # (duration, jerk, acceleration at its start when it is a jump)
        (jerk_time, j, 0.0),
        (flat, 0.0, peak),
        (jerk_time, -j, peak),
        (cruise, 0.0, 0.0),
        (jerk_time, -j, 0.0),
        (flat, 0.0, -peak),
        (jerk_time, j, -peak),
    ]
    pieces, t, s, sv, sa = [], 0.0, 0.0, 0.0, 0.0
    for duration, jerk, jump in phases:
        if duration <= 0.0:
            continue
        if jerk == 0.0:
            sa = jump  # a constant-acceleration phase (without a jerk limit the acceleration jumps)
        elif j and jump:
            sa = jump
        pieces.append((t, s, sv, sa, jerk))
        s += sv * duration + sa * duration**2 / 2.0 + jerk * duration**3 / 6.0
        sv += sa * duration + jerk * duration**2 / 2.0
        sa += jerk * duration
        t += duration
    return t, pieces


class EdgeTiming:
    """The time-optimal motion along the straight edges of `waypoints` (n, dof), rad, at rest at
    every waypoint, within `velocity` (rad/s), `acceleration` (rad/s^2) and, if given, `jerk`
    (rad/s^3) per joint, each shape (dof,) and > 0."""

    def __init__(
        self,
        waypoints: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
        jerk: np.ndarray | None = None,
    ) -> None:
        points = checked_path(waypoints)
        jerks = np.full(points.shape[1], np.inf) if jerk is None else np.asarray(jerk, float)
        self.waypoints = points
        self._edges: list[_Edge] = []
        times = [0.0]
        for a, b in zip(points[:-1], points[1:]):
            delta = b - a
            moving = np.abs(delta) > _EPS
            if not np.any(moving):
                times.append(times[-1])
                continue
            span = np.abs(delta[moving])
            duration, pieces = _edge_pieces(
                float(np.min(velocity[moving] / span)),
                float(np.min(acceleration[moving] / span)),
                float(np.min(jerks[moving] / span)),
            )
            self._edges.append(_Edge(a, delta, duration, tuple(pieces)))
            times.append(times[-1] + duration)
        #: when the motion is at each waypoint, s, shape (n,)
        self.waypoint_times = np.array(times)
        self._edge_starts = np.array([t for t, t1 in zip(times[:-1], times[1:]) if t1 > t] or [0.0])

    @property
    def duration(self) -> float:
        """s from the first waypoint to the last."""
        return float(self.waypoint_times[-1])

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Positions (rad), velocities (rad/s), accelerations (rad/s^2) and jerks (rad/s^3) at `times`
        (m,), s, each shape (m, dof); held at the ends."""
        times = np.asarray(times, float)
        dof = self.waypoints.shape[1]
        if not self._edges:
            rest = np.zeros((len(times), dof))
            return np.tile(self.waypoints[-1], (len(times), 1)), rest, rest.copy(), rest.copy()
        k = np.clip(np.searchsorted(self._edge_starts, times, side="right") - 1, 0, len(self._edges) - 1)
        out = [np.empty((len(times), dof)) for _ in range(4)]
        for e in np.unique(k):
            rows = k == e
            edge = self._edges[e]
            s, v, a, j = edge.evaluate(np.clip(times[rows] - self._edge_starts[e], 0.0, None))
            out[0][rows] = edge.start + s[:, None] * edge.delta
            for o, value in zip(out[1:], (v, a, j)):
                o[rows] = value[:, None] * edge.delta
        before = times <= 0.0
        out[0][before] = self.waypoints[0]
        for o in out[1:]:
            o[before] = 0.0
        return out[0], out[1], out[2], out[3]

    def sampled(self, period_s: float) -> Trajectory:
        """Samples every `period_s` (s) and at every waypoint time (so straight lines between
        consecutive samples stay on the edges), ending exactly at the last waypoint, at rest."""
        grid = np.arange(0.0, self.duration, period_s)
        times = np.unique(np.concatenate((grid, self.waypoint_times)))
        if len(times) < 2:  # a path that does not move: two samples at rest
            times = np.array([0.0, period_s])
        positions, velocities, accelerations, _ = self.evaluate(times)
        positions[-1] = self.waypoints[-1]
        return Trajectory(times, positions, velocities, accelerations, waypoint_times=self.waypoint_times.copy())
