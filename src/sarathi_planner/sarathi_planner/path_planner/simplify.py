"""Path shortening under the scene's certified edge check (pure Python, no ROS).

Two passes, each keeping every edge of the path certified free (a splice is
accepted only after `motion_valid` of its new edge, so no shortcut goes unchecked —
the defect of pyroboplan 1.3.1's shortcutter, reference/planning-baselines.md):

1. *vertex reduction*: from each waypoint, jump to the farthest later waypoint the
   straight edge reaches;
2. *random partial shortcuts*: two random points on the path (anywhere along its
   edges), joined straight if that edge is free; stops after `patience` failures in
   a row or at the deadline.

OMPL's `simplifySolution` also B-spline-smooths the path, which puts new edges right
next to obstacles where certification needs the finest margins: measured here it was
80–90 % of planning time. Smoothing is the trajectory generator's job (issue 5).
"""

from __future__ import annotations

import time

import numpy as np

from sarathi_planner.path_planner.interface import Validity


def path_length(waypoints: np.ndarray) -> float:
    """Sum of the joint-space (Euclidean) lengths of the edges, rad; waypoints shape (n, dof)."""
    points = np.asarray(waypoints, float)
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))) if len(points) > 1 else 0.0


def reduce_vertices(waypoints: np.ndarray, validity: Validity, deadline: float) -> np.ndarray:
    """Drop every waypoint a straight certified edge can skip (greedy, farthest first)."""
    points = np.asarray(waypoints, float)
    kept = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1 and time.perf_counter() < deadline and not validity.motion_valid(points[i], points[j]):
            j -= 1
        if j > i + 1 and time.perf_counter() >= deadline:
            j = i + 1  # out of time: keep the rest as it is
        kept.append(points[j])
        i = j
    return np.array(kept)


def shortcut(
    waypoints: np.ndarray,
    validity: Validity,
    deadline: float,
    rng: np.random.Generator,
    patience: int = 2,
    min_gain: float = 1e-3,
) -> np.ndarray:
    """Random partial shortcuts; waypoints shape (n, dof), rad. Ends stay exactly as given."""
    points = np.asarray(waypoints, float).copy()
    failures = 0
    while failures < patience and len(points) > 2 and time.perf_counter() < deadline:
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        cumulative = np.concatenate(([0.0], np.cumsum(lengths)))
        total = cumulative[-1]
        if total <= 0.0:
            break
        s1, s2 = np.sort(rng.uniform(0.0, total, 2))
        k1 = min(int(np.searchsorted(cumulative, s1, side="right")) - 1, len(lengths) - 1)
        k2 = min(int(np.searchsorted(cumulative, s2, side="right")) - 1, len(lengths) - 1)
        if k1 == k2:  # both on one straight edge: nothing to gain
            failures += 1
            continue
        q1 = _along(points, cumulative, lengths, k1, s1)
        q2 = _along(points, cumulative, lengths, k2, s2)
        old = (cumulative[k1 + 1] - s1) + (cumulative[k2] - cumulative[k1 + 1]) + (s2 - cumulative[k2])
        if old - float(np.linalg.norm(q2 - q1)) < min_gain or not validity.motion_valid(q1, q2):
            failures += 1
            continue
        # q1 lies on the certified edge k1, q2 on edge k2: both halves stay certified
        points = np.vstack((points[: k1 + 1], q1, q2, points[k2 + 1 :]))
        points = _drop_duplicates(points)
        failures = 0
    return points


def simplify(waypoints: np.ndarray, validity: Validity, budget_s: float, seed: int = 0) -> np.ndarray:
    """Vertex reduction, then random shortcuts, then vertex reduction again, within `budget_s`."""
    deadline = time.perf_counter() + max(0.0, budget_s)
    rng = np.random.default_rng(seed)
    if not isinstance(validity, Remembered):
        validity = Remembered(validity)  # the second vertex pass asks many of the first one's edges again
    points = reduce_vertices(waypoints, validity, deadline)
    points = shortcut(points, validity, deadline, rng)
    return reduce_vertices(points, validity, deadline)


class Remembered:
    """`motion_valid` answers kept by the exact end points asked."""

    def __init__(self, validity: Validity) -> None:
        self._validity = validity
        self._answers: dict[tuple[bytes, bytes], bool] = {}

    def is_valid(self, q: np.ndarray) -> bool:
        return self._validity.is_valid(q)

    def motion_valid(self, q_a: np.ndarray, q_b: np.ndarray) -> bool:
        key = (q_a.tobytes(), q_b.tobytes())
        if key not in self._answers:
            self._answers[key] = self._validity.motion_valid(q_a, q_b)
        return self._answers[key]


def _along(points: np.ndarray, cumulative: np.ndarray, lengths: np.ndarray, k: int, s: float) -> np.ndarray:
    fraction = (s - cumulative[k]) / lengths[k] if lengths[k] > 0 else 0.0
    return points[k] + min(max(fraction, 0.0), 1.0) * (points[k + 1] - points[k])


def _drop_duplicates(points: np.ndarray, tolerance: float = 1e-12) -> np.ndarray:
    keep = np.concatenate(([True], np.linalg.norm(np.diff(points, axis=0), axis=1) > tolerance))
    if not keep[-1] and len(points) > 2:  # the end stays; its twin before it goes
        keep[-1], keep[-2] = True, bool(len(points) - 2 == 0)
    keep[0] = keep[-1] = True
    return points[keep]
