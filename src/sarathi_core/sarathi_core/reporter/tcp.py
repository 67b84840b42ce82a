"""Where the robot's tool centre point is and has been: the geometry behind the reporter's markers.

Pure Python (numpy). Joint values arrive by name (``/joint_states``, a planned path of
the active joints); `TcpModel` puts them into a kinematic model's joint vector — joints
a message does not name keep the last values seen (a path of the arm holds the hand
as it is) — and gives the tcp position by forward kinematics. A planned path's edges are
straight lines in joint space; `TcpModel.path_polyline` samples them, so the polyline
shows the curve the tcp really follows. `TcpTrail` keeps the tcp positions of the last
seconds.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Longest joint step between two samples of a path edge, rad.
PATH_STEP_RAD = 0.02


class TcpModel:
    """The tcp of one robot model.

    Args:
        kinematics: has ``joint_names`` (the order of q), ``neutral`` (a q within the
            limits) and ``fk(q)`` -> 4x4 pose of the tip link in the model's root frame, m;
            e.g. `sarathi_core.robot.kinematics.Kinematics`.
    """

    def __init__(self, kinematics: Any) -> None:
        self._kinematics = kinematics
        self._index = {name: i for i, name in enumerate(kinematics.joint_names)}
        self._q = np.array(kinematics.neutral, dtype=float)

    def update(self, names: Sequence[str], positions: Sequence[float]) -> np.ndarray:
        """Take the values of the joints named (unknown names are ignored); the joint vector now."""
        for name, value in zip(names, positions):
            i = self._index.get(name)
            if i is not None and math.isfinite(value):
                self._q[i] = value
        return self._q.copy()

    def position(self, q: np.ndarray | None = None) -> np.ndarray:
        """The tcp's position at `q` (default: the last values seen), shape (3,), m."""
        return np.asarray(self._kinematics.fk(self._q if q is None else q), dtype=float)[:3, 3].copy()

    def path_polyline(
        self, names: Sequence[str], waypoints: Sequence[Sequence[float]], step_rad: float = PATH_STEP_RAD
    ) -> np.ndarray:
        """The tcp along a joint-space path, shape (M, 3), m.

        Args:
            names: the joints of the waypoints; the others are held at their last values.
            waypoints: positions, shape (N, len(names)), rad.
            step_rad: longest joint step between samples of an edge.
        """
        columns = [self._index.get(name) for name in names]
        points = np.asarray(waypoints, dtype=float).reshape(len(waypoints), len(names))
        if not len(points):
            return np.zeros((0, 3))
        q = self._q.copy()
        known = [(k, i) for k, i in enumerate(columns) if i is not None]
        out = []
        for start, end in zip(points[:-1], points[1:]):
            steps = max(1, int(math.ceil(np.max(np.abs(end - start), initial=0.0) / step_rad)))
            for s in np.linspace(0.0, 1.0, steps, endpoint=False):
                for k, i in known:
                    q[i] = start[k] + s * (end[k] - start[k])
                out.append(self.position(q))
        for k, i in known:
            q[i] = points[-1][k]
        out.append(self.position(q))
        return np.array(out)


class TcpTrail:
    """The tcp positions of the last `window_s` seconds, at most one per `period_s`.

    Args:
        window_s: how far back the trail reaches, s.
        period_s: shortest time between two kept points, s.
    """

    def __init__(self, window_s: float, period_s: float = 0.02) -> None:
        self.window_s = float(window_s)
        self.period_s = float(period_s)
        self._points: collections.deque[tuple[float, np.ndarray]] = collections.deque()

    def due(self, t_s: float) -> bool:
        """Whether a point at time `t_s` would be kept (so that callers compute it only then)."""
        return self.window_s > 0 and (not self._points or t_s - self._points[-1][0] >= self.period_s)

    def add(self, t_s: float, position: Sequence[float]) -> bool:
        """Keep the tcp at `position` (m) at time `t_s` (s) if one is due; whether it was kept."""
        if not self.due(t_s):
            return False
        self._points.append((float(t_s), np.asarray(position, dtype=float)))
        return True

    def points(self, now_s: float | None = None) -> np.ndarray:
        """The trail, oldest first, shape (M, 3), m; points older than the window are dropped."""
        if self._points:
            newest = self._points[-1][0] if now_s is None else now_s
            while self._points and self._points[0][0] < newest - self.window_s:
                self._points.popleft()
        return np.array([p for _t, p in self._points]).reshape(-1, 3)

    def clear(self) -> None:
        self._points.clear()
