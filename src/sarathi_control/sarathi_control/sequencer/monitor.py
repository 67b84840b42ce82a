"""Execution monitoring (thesis 5.1.1: the sequencer watches execution against the trajectory), pure Python.

`TrackingMonitor` takes the motion controller's tracking samples (how far the robot
is from where it should be) and decides what to do about a violation of
`path_tolerance`, per `violation_action`:

- ``abort``: stop the motion with TRACKING_ERROR;
- ``slow``: slow the motion to `slow_factor` of its timed speed, back to full speed
  once the error has stayed below `recover_fraction` x the tolerance for `recover_time_s`;
- ``pause``: stop on the trajectory (speed 0), resume likewise once the robot caught up;
  still off after `pause_timeout_s`: abort;
- ``replan``: abort, asking the command processor for a new plan from where the robot is.

Whatever the action, an error beyond `abort_factor` x the tolerance aborts at once: a
robot that far off the certified path is not slowed, it is stopped.

`remaining_path` cuts what is left of a path or trajectory at the robot's progress, for
re-checking it against a changed scene; `still_running` says whether a motion is still on.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from sarathi_control.motion_controller.time_invariant import segment_distance


class Action(enum.Enum):
    NONE = "none"
    SLOW = "slow"
    PAUSE = "pause"
    RESUME = "resume"
    ABORT = "abort"
    REPLAN = "replan"


@dataclasses.dataclass(frozen=True)
class Decision:
    action: Action
    speed_factor: float = 1.0  # for SLOW / PAUSE / RESUME
    reason: str = ""


NOTHING = Decision(Action.NONE)


@dataclasses.dataclass
class MonitorSettings:
    """Tolerances in rad, times in s (the sequencer's parameters)."""

    path_tolerance: float = 0.15
    violation_action: str = "abort"
    slow_factor: float = 0.5
    recover_fraction: float = 0.5
    recover_time_s: float = 0.3
    pause_timeout_s: float = 5.0
    abort_factor: float = 3.0


class TrackingMonitor:
    """Decides, sample by sample, what a tracking error calls for; one motion (goal) at a time."""

    def __init__(self, settings: MonitorSettings) -> None:
        self.settings = settings
        self.restart("")

    def restart(self, goal_id: str) -> None:
        """A new motion: nothing is slowed or paused, nothing violated yet."""
        self.goal_id = goal_id
        self.mode = Action.NONE  # NONE, SLOW or PAUSE: what the monitor has done to the motion
        self._since_s: float | None = None  # when the error fell below the recovery level / the pause began
        self._paused_s: float | None = None
        self.finished = False
        self.violations = 0

    def update(self, goal_id: str, stamp_s: float, error_rad: float, joint: str = "") -> Decision:
        """One tracking sample: `error_rad` the largest joint error, `stamp_s` its time (s)."""
        if goal_id != self.goal_id:
            self.restart(goal_id)
        if self.finished:
            return NOTHING
        s = self.settings
        where = f" ({joint})" if joint else ""
        if not np.isfinite(error_rad) or error_rad > s.abort_factor * s.path_tolerance:
            self.finished = True
            return Decision(
                Action.ABORT,
                reason=f"the robot is {error_rad:.4f} rad{where} off the trajectory, beyond "
                f"{s.abort_factor:g} x path_tolerance ({s.path_tolerance:g} rad)",
            )
        if error_rad > s.path_tolerance:
            self._since_s = None
            if self.mode is not Action.NONE:
                if self._paused_too_long(stamp_s):
                    self.finished = True
                    return Decision(
                        Action.ABORT,
                        reason=f"paused {s.pause_timeout_s:g} s and the robot is still "
                        f"{error_rad:.4f} rad{where} off the trajectory",
                    )
                return NOTHING
            self.violations += 1
            reason = f"tracking error {error_rad:.4f} rad{where} > path_tolerance {s.path_tolerance:g} rad"
            action = s.violation_action
            if action == "slow":
                self.mode = Action.SLOW
                return Decision(Action.SLOW, s.slow_factor, reason)
            if action == "pause":
                self.mode, self._paused_s = Action.PAUSE, stamp_s
                return Decision(Action.PAUSE, 0.0, reason)
            self.finished = True
            return Decision(Action.REPLAN if action == "replan" else Action.ABORT, reason=reason)
        if self.mode is Action.NONE:
            return NOTHING
        if error_rad > s.recover_fraction * s.path_tolerance:
            self._since_s = None
            if self._paused_too_long(stamp_s):
                self.finished = True
                return Decision(Action.ABORT, reason=f"paused {s.pause_timeout_s:g} s and the robot has not caught up")
            return NOTHING
        if self._since_s is None:
            self._since_s = stamp_s
        if stamp_s - self._since_s >= s.recover_time_s:
            self.mode, self._since_s = Action.NONE, None
            return Decision(Action.RESUME, 1.0, f"tracking error back below {s.recover_fraction:g} x path_tolerance")
        return NOTHING

    def _paused_too_long(self, stamp_s: float) -> bool:
        """Paused (by this monitor) for more than pause_timeout_s at `stamp_s`."""
        if self.mode is not Action.PAUSE:
            return False
        if self._paused_s is None:
            raise RuntimeError("the monitor is in PAUSE without the time the pause began")
        return stamp_s - self._paused_s > self.settings.pause_timeout_s


def remaining_path(
    points: np.ndarray, times: np.ndarray | None, actual: np.ndarray, trajectory_time: float
) -> np.ndarray:
    """What is left to do: `actual` (dof,) followed by the points (n, dof) still ahead.

    A timed trajectory (`times` (n,), s) is cut at `trajectory_time`; a path at the
    segment nearest to `actual` (the robot follows the path's straight edges).
    """
    if times is not None and len(times) == len(points):
        ahead = points[times > trajectory_time]
    else:
        distances = [segment_distance(actual, a, b) for a, b in zip(points[:-1], points[1:])]
        nearest = int(np.argmin(distances)) if distances else 0
        ahead = points[nearest + 1 :]
    if len(ahead) == 0:
        ahead = points[-1:]
    return np.vstack((actual, ahead))


def still_running(progress: float, age_s: float, goal_id: str, executing_goal: str, within_s: float = 0.5) -> bool:
    """Whether the motion of the newest tracking sample (at `progress`, 0..1, received `age_s` ago, of
    ExecutePath goal `goal_id`) still runs: it has not reached its end, and its samples keep coming (within
    `within_s`) — or the motion controller's status says it is busy with that goal (`executing_goal`): on a
    machine so busy that the sequencer falls behind the samples, a changed scene must still be checked."""
    if progress >= 1.0:
        return False
    return age_s <= within_s or (bool(goal_id) and goal_id == executing_goal)
