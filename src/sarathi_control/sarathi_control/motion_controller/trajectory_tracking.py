"""The trajectory-tracking motion controller, pure Python.

It follows a timed trajectory as the interpolator's dense set-points, streaming one
set-point per control period to the robot (RSI-like: the robot's servo moves to it in
its next cycle). Modern practice (ros2_control's joint trajectory controller on a
position interface) rather than the thesis's point-to-point feeding:

- the set-point is the trajectory at the trajectory time t (+ `lookahead_s`, which
  makes up for the transport delay to the servo), plus a bounded proportional
  correction `feedback_gain` x (desired - estimated) with the desired value taken
  `feedback_delay_s` earlier (the measurement lags the command by about that);
- t advances with the loop's clock (not the samples' arrival) times a speed factor, which the sequencer sets
  to slow (0 < f < 1), pause (0) or resume (1); the factor changes at most by 1 per
  `speed_ramp_s`, so the robot slows down smoothly, on the trajectory;
- t waits for the robot (a time-scaling governor, as in path-following control): how late
  the robot is, `lag` = t minus the time of the trajectory's state it is at, slows the
  clock from `lag_slow_s` on and stops it at `lag_stop_s`; one step advances t by at most
  `max_clock_step_s`. A stalled loop, robot component or servo (a loaded machine) thus
  delays the motion instead of asking the robot to catch up with a jump, which a servo
  does joint by joint, off the certified path. Held for `stall_timeout_s`: ROBOT_STUCK;
- the tracking error it reports is the robot's distance from the trajectory's states
  of the last `lag_window_s` (its path, not its timing: the servo lags by design);
- after the end, the final set-point is held until the robot is within
  `position_tolerance`, at rest (`settle_time_s` at most: then GOAL_TOLERANCE_VIOLATED);
- the passive (gripper) joints must not move (GRIPPER_MOVED).

Watching the tracking error against a tolerance and acting on it is the sequencer's job.
"""

from __future__ import annotations

import time

import numpy as np

from sarathi_control.motion_controller.interface import (
    ControllerPlugin,
    ControlLimits,
    ControlStatus,
    ControlStep,
    RobotSample,
    SetPoint,
    Trajectory,
    check_gripper,
)
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec

#: at rest: every joint slower than this, rad/s
_REST_SPEED = 0.02


class TrajectoryTracking(ControllerPlugin):
    """Streams the interpolated trajectory's set-points, with bounded feedback and a speed factor."""

    interface_version = 3
    INPUT = "trajectory"
    COMMAND_MODE = "stream"
    summary = "streams the interpolated trajectory every control period, with bounded feedback"
    parameters = (
        ParameterSpec(
            "lookahead_s",
            0.004,
            "Set-points are sent this far ahead of the trajectory time, s (the delay to the robot's servo).",
            min_value=0.0,
            max_value=0.1,
        ),
        ParameterSpec(
            "feedback_gain",
            0.0,
            "Fraction of the tracking error added to the set-point, 0..1 "
            "(0: the robot's own servo closes the loop, as on a position interface).",
            min_value=0.0,
            max_value=1.0,
        ),
        ParameterSpec(
            "feedback_delay_s",
            0.012,
            "The measured state lags the commanded one by about this, s.",
            min_value=0.0,
            max_value=0.2,
        ),
        ParameterSpec(
            "max_correction_rad", 0.01, "Largest feedback correction per joint, rad.", min_value=0.0, max_value=0.1
        ),
        ParameterSpec(
            "lag_window_s",
            0.2,
            "The tracking error is the distance from the trajectory's states of "
            "the last this many seconds (the robot follows a few cycles late by design), s.",
            min_value=0.0,
            max_value=2.0,
        ),
        ParameterSpec(
            "lag_slow_s",
            0.04,
            "The trajectory time slows down once the robot is this late on it, s "
            "(the measurement and the servo lag by 10-20 ms by design).",
            min_value=0.0,
            max_value=1.0,
        ),
        ParameterSpec(
            "lag_stop_s",
            0.12,
            "... and stands still once the robot is this late, s (at most lag_window_s).",
            min_value=0.005,
            max_value=2.0,
        ),
        ParameterSpec(
            "max_clock_step_s",
            0.012,
            "One step advances the trajectory time by at most this, s "
            "(a stalled loop does not make the robot catch up).",
            min_value=0.001,
            max_value=0.1,
        ),
        ParameterSpec(
            "stall_timeout_s",
            2.0,
            "The trajectory time held by a robot that does not follow for this long: ROBOT_STUCK, s.",
            min_value=0.05,
            max_value=60.0,
        ),
        ParameterSpec(
            "speed_ramp_s",
            0.5,
            "A change of the speed factor by 1 takes this long, s (also the speed-up once a late robot has caught up).",
            min_value=0.01,
            max_value=10.0,
        ),
        ParameterSpec(
            "settle_time_s",
            2.0,
            "After the trajectory's end the robot has this long to come within the position tolerance, s.",
            min_value=0.05,
            max_value=60.0,
        ),
        ParameterSpec(
            "gripper_tolerance_rad",
            0.02,
            "A passive (gripper) joint that moves more than this aborts the motion, rad.",
            min_value=1e-4,
            max_value=1.0,
        ),
    )

    #: the trajectory time runs with this clock (s): the loop's, not the samples' arrival, which comes in
    #: bursts (a burst would jump the set-point by several cycles at once)
    clock = staticmethod(time.monotonic)

    def erase_path(self) -> None:
        self._set_points: Trajectory | None = None

    def set_trajectory(self, set_points: Trajectory, limits: ControlLimits, position_tolerance: float) -> int:
        times = np.asarray(set_points.times, float)
        positions, velocities, accelerations = (
            np.asarray(a, float) for a in (set_points.positions, set_points.velocities, set_points.accelerations)
        )
        arrays = [positions, velocities, accelerations]
        if times.ndim != 1 or len(times) < 2 or any(a.shape != (len(times), len(limits.velocity)) for a in arrays):
            raise SarathiError(
                f"set-points of shapes {times.shape}, {[a.shape for a in arrays]} do not fit "
                f"{len(limits.velocity)} joints",
                code=ErrorCode.INVALID_REQUEST,
                hint="times (m,) and positions/velocities/accelerations (m, dof), m >= 2",
            )
        if not all(np.all(np.isfinite(a)) for a in [times, *arrays]) or np.any(np.diff(times) <= 0.0):
            raise SarathiError(
                "the set-points hold a value that is not finite, or times that do not increase",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="check the interpolator's output",
            )
        self._set_points = Trajectory(times - times[0], positions, velocities, accelerations)
        self._limits, self._tolerance = limits, position_tolerance
        self._t = 0.0
        self._speed, self._target_speed = 1.0, 1.0
        self._rate = 1.0  # the governor's factor on the clock, 0..1
        self._held_since: float | None = None
        self._clock: float | None = None
        self._passive_reference: np.ndarray | None = None
        self._ended_s: float | None = None
        self._previous: RobotSample | None = None
        self._velocity = np.zeros(len(limits.velocity))
        return len(times)

    def set_speed(self, factor: float) -> None:
        self._target_speed = min(1.0, max(0.0, float(factor)))

    # ------------------------------------------------------------------ step
    def _trajectory(self) -> Trajectory:
        """The set-points of `set_trajectory`; SarathiError before it."""
        if self._set_points is None:
            raise SarathiError(
                "no trajectory to follow",
                code=ErrorCode.INVALID_REQUEST,
                hint="execute a path or trajectory with this controller first",
            )
        return self._set_points

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (position rad, velocity rad/s, acceleration rad/s^2) at trajectory time `t`, each (dof,):
        linear between the dense set-points, held at the ends."""
        sp = self._trajectory()
        k, w = self._segments(np.array([t]))
        blend = lambda a: a[k[0]] + w[0] * (a[k[0] + 1] - a[k[0]])  # noqa: E731
        return blend(sp.positions), blend(sp.velocities), blend(sp.accelerations)

    def _segments(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For times `ts` (n,), s: the set-point segment each falls in (n,) and the weight in it (n,)."""
        sp = self._trajectory()
        ts = np.clip(ts, 0.0, sp.duration)
        k = np.clip(np.searchsorted(sp.times, ts, side="right") - 1, 0, len(sp.times) - 2)
        return k, (ts - sp.times[k]) / (sp.times[k + 1] - sp.times[k])

    def update(self, sample: RobotSample) -> ControlStep:
        settings, sp = self.settings, self._trajectory()
        if self._passive_reference is None:
            self._passive_reference = sample.passive.copy()
        check_gripper(self._passive_reference, sample.passive, settings["gripper_tolerance_rad"])
        velocity = self._estimate_velocity(sample)

        now = self.clock()
        dt = 0.0 if self._clock is None else min(settings["max_clock_step_s"], max(0.0, now - self._clock))
        self._clock = now
        desired, tracking, lag = self._nearest(sample.position)
        self._govern(lag, now, dt)
        ramp = dt / settings["speed_ramp_s"]
        speed_before = self._speed
        self._speed += float(np.clip(self._target_speed - self._speed, -ramp, ramp))
        self._t = min(sp.duration, self._t + dt * self._rate * 0.5 * (speed_before + self._speed))
        ds = self._rate * (self._speed - speed_before) / dt if dt > 0.0 else 0.0
        rate = self._rate * self._speed  # trajectory seconds per second, now

        progress = self._t / sp.duration if sp.duration > 0.0 else 1.0
        final = sp.positions[-1]

        if self._t >= sp.duration:
            if self._ended_s is None:
                self._ended_s = now
            at_goal = float(np.max(np.abs(sample.position - final))) <= self._tolerance
            if at_goal and float(np.max(np.abs(velocity))) < _REST_SPEED:
                return ControlStep(
                    ControlStatus.FINISHED,
                    None,
                    len(sp.times) - 1,
                    len(sp.times),
                    1.0,
                    tracking,
                    desired,
                    self._t,
                    self._speed,
                    lag,
                    self._rate,
                )
            if now - self._ended_s > settings["settle_time_s"]:
                worst = float(np.max(np.abs(sample.position - final)))
                raise SarathiError(
                    f"the robot is {worst:.4f} rad from the goal {settings['settle_time_s']:.1f} s "
                    f"after the trajectory's end (tolerance {self._tolerance:.4f} rad)",
                    code=ErrorCode.GOAL_TOLERANCE_VIOLATED,
                    hint="raise position_tolerance or settle_time_s, or check the robot's servo",
                )
            command = SetPoint(final.copy(), np.zeros_like(final), np.zeros_like(final))
            return ControlStep(
                ControlStatus.WORKING,
                command,
                len(sp.times) - 1,
                len(sp.times),
                1.0,
                tracking,
                desired,
                self._t,
                self._speed,
                lag,
                self._rate,
            )

        ahead = min(sp.duration, self._t + rate * settings["lookahead_s"])
        position, vel, acc = self.sample(ahead)
        lagged, _, _ = self.sample(self._t - rate * settings["feedback_delay_s"])
        correction = np.clip(
            settings["feedback_gain"] * (lagged - sample.position),
            -settings["max_correction_rad"],
            settings["max_correction_rad"],
        )
        position = np.clip(position + correction, self._limits.lower, self._limits.upper)
        command = SetPoint(position, vel * rate, acc * rate**2 + vel * ds)
        index = int(np.searchsorted(sp.times, self._t))
        return ControlStep(
            ControlStatus.WORKING,
            command,
            index,
            len(sp.times),
            progress,
            tracking,
            desired,
            self._t,
            self._speed,
            lag,
            self._rate,
        )

    def _nearest(self, position: np.ndarray) -> tuple[np.ndarray, float, float]:
        """The trajectory's state within `lag_window_s` before now nearest to `position`, that distance
        (rad, largest joint): how far the robot is off the trajectory's path, not how late it is on it
        (the servo and the transport delay it by a few cycles by design), and how late it is (s: now
        minus the latest time whose state is within 1 mrad of that distance, so a trajectory that stays
        put does not count as late)."""
        window = self.settings["lag_window_s"]
        ts = np.linspace(self._t - window, self._t, max(2, int(round(window / 0.004)) + 1))
        ts = ts[ts >= 0.0] if self._t >= window else np.concatenate([[0.0], ts[ts > 0.0]])
        k, w = self._segments(ts)
        q = self._trajectory().positions
        states = q[k] + w[:, None] * (q[k + 1] - q[k])
        errors = np.max(np.abs(states - position), axis=1)
        best = int(np.argmin(errors))
        latest = int(np.nonzero(errors <= errors[best] + 1e-3)[0][-1])
        return states[best], float(errors[best]), float(self._t - ts[latest])

    def _govern(self, lag: float, now: float, dt: float) -> None:
        """Set the clock's rate from how late the robot is (see the module): down at once, up at most by
        1 per `speed_ramp_s` (a robot let go again accelerates smoothly); ROBOT_STUCK if held too long."""
        settings = self.settings
        slow, stop = settings["lag_slow_s"], max(settings["lag_stop_s"], settings["lag_slow_s"] + 1e-3)
        wanted = float(np.clip((stop - lag) / (stop - slow), 0.0, 1.0))
        self._rate = min(wanted, self._rate + dt / settings["speed_ramp_s"])
        if self._rate > 0.05 or self._target_speed == 0.0 or self._t >= self._trajectory().duration:
            self._held_since = None
            return
        if self._held_since is None:
            self._held_since = now
        elif now - self._held_since > settings["stall_timeout_s"]:
            raise SarathiError(
                f"the robot has not followed its set-points for {now - self._held_since:.1f} s "
                f"({lag:.3f} s late on the trajectory at t = {self._t:.2f} s)",
                code=ErrorCode.ROBOT_STUCK,
                hint="check for a blocked joint or a robot that does not take stream commands; "
                "on a loaded machine raise lag_stop_s or stall_timeout_s",
            )

    def _estimate_velocity(self, sample: RobotSample) -> np.ndarray:
        if sample.velocity is not None:
            self._velocity = sample.velocity
        elif self._previous is not None and sample.stamp_s > self._previous.stamp_s:
            raw = (sample.position - self._previous.position) / (sample.stamp_s - self._previous.stamp_s)
            self._velocity = 0.5 * self._velocity + 0.5 * raw
        self._previous = sample
        return self._velocity
