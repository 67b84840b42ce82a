"""The time-invariant motion controller (thesis 5.3.1, algorithm 1), pure Python.

The path is sampled along its straight segments — the edges the path planner
certified collision-free — every `sample_spacing_rad` (largest joint motion), and
the samples become successive point-to-point set-points of the robot's own servo
(the KUKA's trapezoidal profile). Algorithm 1, per control step:

1. first step: assert the gripper has not moved, go to the next set-point;
2. assert the robot is not stuck (no motion for `stuck_time_s`);
3. at the last set-point: finished once within `position_tolerance`, at rest;
4. close enough to the set-point being approached: assert the gripper has not
   moved, go to the next one.

"Close enough" is the larger of `approach_rad` (the first tuning parameter of thesis
6.2: tracking accuracy) and `smoothness` × the braking distance v²/2a at the current
speed (the second: the next set-point is fed before the servo's trapezoid starts to
ramp down, figure 5.8; 0 stops at every set-point). Each set-point carries per-joint
speeds and accelerations in proportion to the joint's share of the edge, so the
servo's profiles are scaled copies of one another and the robot stays on the edge
while set-points are blended. At a corner of the planned path (a waypoint) the robot
must come within `corner_approach_rad` and to rest first, so no corner is cut by
more than that. Where the thesis splined the path (GNU
spline), this follows the certified straight edges: a spline through a planned path
leaves the edges that were checked.
"""

from __future__ import annotations

import math

import numpy as np

from sarathi_control.motion_controller.edge_profile import checked_path
from sarathi_control.motion_controller.interface import (
    ControllerPlugin,
    ControlLimits,
    ControlStatus,
    ControlStep,
    RobotSample,
    SetPoint,
    check_gripper,
)
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec

#: the tracking error looks this many set-points back at most (the robot is never further behind)
_TRACKING_WINDOW = 12
#: a joint that moves less than this in a segment still gets this fraction of its speed limit (> 0 for safety checks)
_MIN_SPEED_FRACTION = 1e-3
#: the slowest a slowed motion goes, x the request's speed
_MIN_SPEED_FACTOR = 0.05
#: the robot's speed and rest are judged over this much of its recent motion, s: one 4 ms
#: difference of 1 mrad encoder noise reads as 0.35 rad/s; a 0.1 s least-squares slope as ~0.01
_MOTION_WINDOW_S = 0.1


class RecentMotion:
    """The robot's recent positions, so that encoder noise neither hides rest nor fakes motion: a
    least-squares slope and the mean over the last `window_s`, the noise's size,
    and a lightly low-passed speed of the newest samples (which sees a turn that the slope averages
    out)."""

    def __init__(self, window_s: float = _MOTION_WINDOW_S) -> None:
        self.window_s = window_s
        self._stamps: list[float] = []
        self._positions: list[np.ndarray] = []
        self._now: np.ndarray | None = None

    def add(self, stamp_s: float, position: np.ndarray) -> None:
        if self._stamps and stamp_s <= self._stamps[-1]:
            return  # the same sample again, or an older one
        if self._stamps:
            raw = (position - self._positions[-1]) / (stamp_s - self._stamps[-1])
            self._now = raw if self._now is None else 0.5 * self._now + 0.5 * raw
        self._stamps.append(stamp_s)
        self._positions.append(position.copy())
        while self._stamps[-1] - self._stamps[0] > self.window_s:
            del self._stamps[0], self._positions[0]

    def _fit(self) -> tuple[np.ndarray, np.ndarray]:
        """(slope, rad/s; the noise's standard deviation, rad), per joint. The noise comes from the
        third differences (a braking servo's constant deceleration cancels in them, its jerk adds
        next to nothing), robustly (median)."""
        t = np.array(self._stamps) - self._stamps[-1]
        q = np.array(self._positions)
        t0, q0 = t - t.mean(), q - q.mean(axis=0)
        slope = (t0 @ q0) / float(t0 @ t0)
        if len(q) < 4:
            return slope, np.zeros(q.shape[1])
        third = q[3:] - 3.0 * q[2:-1] + 3.0 * q[1:-2] - q[:-3]
        return slope, 1.4826 * np.median(np.abs(third), axis=0) / np.sqrt(20.0)

    def velocity(self) -> np.ndarray:
        """The slope over the window, rad/s, shape (dof,); zeros until three samples came."""
        if len(self._stamps) < 3:
            return np.zeros_like(self._positions[0]) if self._positions else np.zeros(0)
        return self._fit()[0]

    def speed_now(self) -> np.ndarray:
        """The low-passed speed of the newest samples, rad/s, shape (dof,) (zeros until two came):
        no lag worth speaking of, but noisy with a noisy encoder."""
        if self._now is None:
            return np.zeros_like(self._positions[0]) if self._positions else np.zeros(0)
        return self._now

    def at_rest(self, speed: float) -> bool:
        """Slower than `speed` (rad/s): over the window, and now, to within what the noise lets one
        tell (an exact encoder: strictly; 1 mrad of noise: the window's slope decides)."""
        if len(self._stamps) < 4 or self._now is None:
            return False
        slope, noise = self._fit()
        period = (self._stamps[-1] - self._stamps[0]) / (len(self._stamps) - 1)
        margin = 3.0 * np.sqrt(2.0) * noise / period  # ~3 sigma of the low-passed difference
        return bool(np.all(np.abs(slope) < speed) and np.all(np.abs(self._now) < speed + margin))

    def position(self) -> np.ndarray:
        """Mean of the window, rad, shape (dof,) (it trails a moving robot: for rest and stuck checks)."""
        return np.mean(self._positions, axis=0)


def sample_segments(waypoints: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every `spacing` rad (largest joint step) along the straight segments, and a flag
    per point: True where it is one of the waypoints (a corner). Shapes (m, dof), (m,)."""
    points, corner = [waypoints[0]], [True]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        count = max(1, math.ceil(float(np.max(np.abs(b - a))) / spacing))
        for k in range(1, count + 1):
            points.append(a + (b - a) * (k / count))
            corner.append(k == count)
    return np.array(points), np.array(corner)


def segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance of `q` from the segment a-b, rad."""
    d = b - a
    length2 = float(d @ d)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, float((q - a) @ d) / length2))
    return float(np.linalg.norm(q - (a + t * d)))


class TimeInvariant(ControllerPlugin):
    """Algorithm 1 of the thesis on certified straight edges, with live-tunable accuracy and smoothness."""

    interface_version = 3
    summary = "time-invariant point-to-point set-points along the path (thesis algorithm 1)"
    parameters = (
        ParameterSpec(
            "sample_spacing_rad",
            0.1,
            "Set-points every this much of the largest joint motion, rad.",
            min_value=0.001,
            max_value=1.0,
        ),
        ParameterSpec(
            "approach_rad",
            0.02,
            "Tracking accuracy: the next set-point is fed once the robot is "
            "this close to the current one, rad (largest joint error).",
            min_value=1e-4,
            max_value=1.0,
        ),
        ParameterSpec(
            "smoothness",
            1.0,
            "Feed the next set-point within this x the braking distance v^2/2a: "
            "1 = the latest moment before a trapezoidal servo ramps down (thesis figure 5.8), > 1 "
            "earlier; below 1 the servo is already braking, so it stops at every set-point like 0.",
            min_value=0.0,
            max_value=3.0,
        ),
        ParameterSpec(
            "corner_approach_rad",
            0.005,
            "At a waypoint of the planned path the robot must come this close before it is sent on, rad.",
            min_value=1e-4,
            max_value=0.5,
        ),
        ParameterSpec(
            "rest_speed_rad_s",
            0.01,
            "At a corner the robot counts as at rest below this speed, rad/s.",
            min_value=1e-4,
            max_value=1.0,
        ),
        ParameterSpec(
            "gripper_tolerance_rad",
            0.02,
            "A passive (gripper) joint that moves more than this aborts the motion, rad.",
            min_value=1e-4,
            max_value=1.0,
        ),
        ParameterSpec(
            "stuck_time_s",
            2.0,
            "No motion for this long before the end: the robot is stuck, s.",
            min_value=0.05,
            max_value=60.0,
        ),
    )

    def erase_path(self) -> None:
        self._points: np.ndarray | None = None
        self._corner = np.zeros(0, bool)
        self._index = 0
        self._passive_reference: np.ndarray | None = None

    def set_path(self, waypoints: np.ndarray, limits: ControlLimits, position_tolerance: float) -> int:
        points = checked_path(waypoints)
        self._points, self._corner = sample_segments(points, self.settings["sample_spacing_rad"])
        self._limits = limits
        self._tolerance = position_tolerance
        self._index = 0
        self._passive_reference = None
        self._velocity = np.zeros(points.shape[1])
        self._motion = RecentMotion()
        self._last_motion_s: float | None = None
        self._moved_from: np.ndarray | None = None  # with _last_motion_s, set by the first update
        self._speed = 1.0
        return len(self._points)

    def set_speed(self, factor: float) -> None:
        """Slowing scales the speeds of the set-points fed from now on; pausing (0) feeds none, so the
        robot comes to rest at the set-point it is approaching, on the path, and waits there."""
        self._speed = min(1.0, max(0.0, float(factor)))

    # ------------------------------------------------------------------ step
    def _path(self) -> np.ndarray:
        """The sampled path of `set_path`, shape (m, dof), rad; SarathiError before it."""
        if self._points is None:
            raise SarathiError(
                "no path to follow",
                code=ErrorCode.INVALID_REQUEST,
                hint="give the path with execute_path or set_path first",
            )
        return self._points

    def update(self, sample: RobotSample) -> ControlStep:
        points = self._path()
        q = sample.position
        self._estimate_velocity(sample)
        last = len(points) - 1
        command = None
        reference = self._passive_reference
        if reference is None:  # lines 2-5: moving for the first time
            reference = self._passive_reference = sample.passive.copy()
            self._last_motion_s, self._moved_from = sample.stamp_s, self._motion.position()
            if last > 0:
                self._index = 1
                command = self._set_point(points[0], points[1], q, from_rest=True)
        self._check_gripper(sample, reference)
        if self._speed == 0.0:  # paused: not stuck, nothing fed
            self._last_motion_s = sample.stamp_s
        self._check_stuck(sample)  # line 6
        target = points[self._index]
        error = float(np.max(np.abs(q - target)))
        if self._index == last:  # lines 7-9
            if error <= self._tolerance and self._at_rest():
                return self._step(ControlStatus.FINISHED, None, q)
        elif command is None and self._speed > 0.0 and error <= self._threshold() and self._may_leave():  # 10-13
            from_rest = bool(self._corner[self._index])
            self._index += 1
            command = self._set_point(target, points[self._index], q, from_rest)
        return self._step(ControlStatus.WORKING, command, q)

    def _may_leave(self) -> bool:
        """Off a corner only from rest: the next edge then starts synchronised, on its line."""
        return not self._corner[self._index] or self._at_rest()

    def _at_rest(self) -> bool:
        """Slower than rest_speed_rad_s over the recent motion (an estimator's velocity at rest is
        noise of ~0.1 rad/s with 1 mrad encoders: too much to tell rest by)."""
        return self._motion.at_rest(self.settings["rest_speed_rad_s"])

    def _threshold(self) -> float:
        if self._corner[self._index]:
            return self.settings["corner_approach_rad"]
        braking = float(np.max(self._velocity**2 / (2.0 * self._limits.acceleration)))
        return max(self.settings["approach_rad"], self.settings["smoothness"] * braking)

    def _set_point(self, start: np.ndarray, goal: np.ndarray, actual: np.ndarray, from_rest: bool = False) -> SetPoint:
        """Speeds and accelerations per joint in proportion to its share of the step: every joint's
        motion is then the same profile scaled, and the robot stays on the straight edge (the
        joint nearest its limit sets the pace). Set-points of one edge are collinear, so the
        shares carry over from one to the next while the robot moves. Sent on from a corner
        (`from_rest`), a joint that still moves faster than its share allows (a servo chattering
        about the corner below the rest speed) gets the acceleration to brake within its share
        instead of overshooting at the least one."""
        step = np.abs(goal - start)
        slowed = max(self._speed, _MIN_SPEED_FACTOR)
        vmax, amax = self._limits.velocity * slowed, self._limits.acceleration * slowed
        moving = step > 1e-12
        if not np.any(moving):
            return SetPoint(goal.copy(), vmax.copy(), amax.copy())
        pace_v = float(np.min(vmax[moving] / step[moving]))
        pace_a = float(np.min(amax[moving] / step[moving]))
        speeds = np.maximum(np.minimum(step * pace_v, vmax), vmax * _MIN_SPEED_FRACTION)
        accelerations = np.maximum(np.minimum(step * pace_a, amax), amax * _MIN_SPEED_FRACTION)
        # (the larger of the newest speed and the window's slope: chattering reads near 0 in the
        # one, its drift shows in the other)
        speed = np.maximum(np.abs(self._velocity), np.abs(self._motion.velocity()))
        over = (speed > speeds) & from_rest
        if np.any(over):
            to_go = np.maximum(np.abs(goal - actual), 1e-6)
            accelerations[over] = np.minimum(
                np.maximum(accelerations[over], speed[over] ** 2 / (2.0 * to_go[over])), amax[over]
            )
        return SetPoint(goal.copy(), speeds, accelerations)

    def _estimate_velocity(self, sample: RobotSample) -> None:
        """For the braking distance: the estimator's velocity where the sample has one, else the
        low-passed speed of the newest samples (the window's slope lags: fed by it, the servo
        would start to brake at every set-point while it accelerates)."""
        self._motion.add(sample.stamp_s, sample.position)
        self._velocity = sample.velocity if sample.velocity is not None else self._motion.speed_now()

    def _check_gripper(self, sample: RobotSample, reference: np.ndarray) -> None:
        check_gripper(reference, sample.passive, self.settings["gripper_tolerance_rad"])

    def _check_stuck(self, sample: RobotSample) -> None:
        here = self._motion.position()  # noise-free enough to tell 1 mrad
        moved_from, last_motion_s = self._moved_from, self._last_motion_s
        if moved_from is None or last_motion_s is None:
            raise RuntimeError("_check_stuck before update() set where the robot last moved")
        if float(np.max(np.abs(here - moved_from))) > 1e-3:
            self._last_motion_s, self._moved_from = sample.stamp_s, here
        elif sample.stamp_s - last_motion_s > self.settings["stuck_time_s"]:
            raise SarathiError(
                f"the robot has not moved for {sample.stamp_s - last_motion_s:.1f} s, "
                f"{float(np.max(np.abs(sample.position - self._path()[-1]))):.3f} rad from the end",
                code=ErrorCode.ROBOT_STUCK,
                hint="is a joint blocked or the robot stopped? see './sarathi status robot'",
            )

    def _step(self, status: ControlStatus, command: SetPoint | None, q: np.ndarray) -> ControlStep:
        i, points = self._index, self._path()
        # the robot may be several set-points behind the one it is sent to (they are fed ahead),
        # but not before the last corner it left
        corners = np.flatnonzero(self._corner[:i])
        first = max(int(corners[-1]) if len(corners) else 0, i - _TRACKING_WINDOW)
        tracking = min(segment_distance(q, points[j], points[min(j + 1, i)]) for j in range(first, i + 1))
        progress = 1.0 if status is ControlStatus.FINISHED else (i - 1) / max(1, len(points) - 1)
        return ControlStep(status, command, i, len(points), max(0.0, progress), tracking, speed_factor=self._speed)
