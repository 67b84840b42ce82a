"""Point-to-point motion of a KUKA-like controller, as a step API (no ROS).

`PtpProfile` keeps a set-point and a velocity per joint and moves them to a
target the way the KUKA controller's PTP motion does:

- From rest, every joint follows the same normalised trapezoid (triangle if the
  move is short), scaled by its distance: all joints start and finish together
  and the set-point moves on a straight line in joint space. The slowest joint
  (distance against its ``vmax``/``amax``) sets the duration.
- A new target while moving re-plans from the current set-point and velocity:
  each joint gets an accelerate / cruise / decelerate profile of one common
  duration (the smallest all joints can meet), with ramps at the joint's
  ``amax`` and a cruise velocity within ``vmax``. Velocity stays continuous; the
  path is no longer a straight line (the motion is not at rest when it begins).
- `stop` decelerates to rest on the current path direction: the joint that needs
  longest brakes at its ``amax``, the others proportionally, so all stop together.
- `add_correction` adds an RSI correction (rad) to the set-point of the next step,
  clamped so that the set-point velocity stays within ``vmax``.
- `stream` gives an absolute set-point for the next step (RSI's absolute mode). The
  step goes exactly there when the set-point velocity stays within ``vmax``, changes
  by at most ``joint_amax`` x dt, and differs from the target's own velocity by at
  most that much (so that the set-point can stay on the target). Otherwise the
  velocity is clamped to those limits, aiming (per joint) at the fastest approach
  that can still match the target's velocity on arrival: its rate of change when
  it has just changed, zero once it is held. A jump thus ends at rest on the
  target instead of swinging about it, and a cycle without a new target followed
  by a double step costs a fraction of a step. `clamped_steps` counts the clamped
  steps. `set_target`, `stop` and `hold` leave stream mode; RSI corrections shift
  the streamed target.

Every profile is piecewise constant acceleration, evaluated in closed form at the
time since it was planned: the set-point reaches the target exactly, at rest.
Joint position limits clamp the target and every set-point.

Units: rad, rad/s, rad/s^2, s. Arrays have shape (dof,).
"""

from __future__ import annotations

import logging

import numpy as np
import numpy.typing as npt

logger = logging.getLogger(__name__)

_EPS = 1e-12


def _vector(values: npt.ArrayLike, dof: int, name: str) -> np.ndarray:
    array = np.array(values, dtype=float)
    if array.ndim == 0:
        array = np.full(dof, float(array))
    if array.shape != (dof,):
        raise ValueError(f"{name} needs {dof} values, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def minimum_time(distance: np.ndarray, v0: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> np.ndarray:
    """Shortest time per joint from velocity `v0` to rest after travelling `distance` (rad).

    Bang-(cruise)-bang with |acceleration| <= `amax` and cruise |velocity| <= `vmax`;
    `v0` may point either way and may exceed `vmax` (then it first slows to it).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        stopping = v0 * np.abs(v0) / (2.0 * amax)
        sign = np.where(distance >= stopping, 1.0, -1.0)
        d, v = sign * distance, sign * v0  # now we must travel in +
        peak = np.sqrt(np.maximum(amax * d + 0.5 * v * v, 0.0))
        triangle = (2.0 * peak - v) / amax
        # peak above vmax: ramp v -> vmax (either way), cruise, vmax -> 0
        ramp = np.abs(vmax - v) / amax
        ramp_distance = 0.5 * (v + vmax) * ramp + 0.5 * vmax * vmax / amax
        trapezoid = ramp + vmax / amax + np.maximum(d - ramp_distance, 0.0) / vmax
        time = np.where(peak <= vmax, triangle, trapezoid)
    return np.where((np.abs(distance) < _EPS) & (np.abs(v0) < _EPS), 0.0, time)


def cruise_velocity(distance: np.ndarray, v0: np.ndarray, duration: float, amax: np.ndarray) -> np.ndarray:
    """Cruise velocity per joint of the ramp / cruise / ramp profile of `duration` s.

    Ramps at `amax` from `v0` to the cruise velocity and from it to rest; the
    travelled distance grows monotonically with the cruise velocity (its slope is
    the cruise time), so each of the three cases below has one root.
    """
    flip = np.where(v0 < 0.0, -1.0, 1.0)
    d, v, a, t = flip * distance, flip * v0, amax, duration  # now v >= 0
    at_v = v * t - v * v / (2.0 * a)  # distance with cruise velocity = v
    at_zero = v * v / (2.0 * a)  # distance with cruise velocity = 0
    with np.errstate(divide="ignore", invalid="ignore"):
        # cruise >= v: vc^2 - vc (a t + v) + (a d + v^2/2) = 0, smaller root
        b = a * t + v
        high = 0.5 * (b - np.sqrt(np.maximum(b * b - 4.0 * (a * d + 0.5 * v * v), 0.0)))
        # 0 <= cruise <= v: linear
        middle = np.where(t - v / a > _EPS, (d - at_zero) / (t - v / a), 0.0)
        # cruise <= 0: vc^2 + vc (a t - v) + (v^2/2 - a d) = 0, larger root
        c = a * t - v
        low = 0.5 * (-c + np.sqrt(np.maximum(c * c - 4.0 * (0.5 * v * v - a * d), 0.0)))
    vc = np.where(d >= at_v, high, np.where(d >= at_zero, middle, low))
    return flip * np.nan_to_num(vc)


class PtpProfile:
    """Synchronised trapezoidal point-to-point motion, stepped once per control cycle.

    Args:
        start: initial set-point (rad), at rest.
        lower, upper: joint position limits (rad); None means unlimited.
        vmax: velocity limit per joint (rad/s): caps every commanded velocity and
            the set-point speed under RSI corrections.
        amax: default acceleration per joint (rad/s^2), used when `set_target`
            gets none.
        joint_amax: acceleration limit per joint (rad/s^2) of streamed set-points;
            None means `amax`.
    """

    def __init__(
        self,
        start: npt.ArrayLike,
        lower: npt.ArrayLike | None = None,
        upper: npt.ArrayLike | None = None,
        vmax: npt.ArrayLike = 1.0,
        amax: npt.ArrayLike = 5.0,
        joint_amax: npt.ArrayLike | None = None,
    ) -> None:
        start_array = np.array(start, dtype=float)
        self.dof = start_array.size
        n = self.dof
        self.lower = _vector(lower, n, "lower") if lower is not None else np.full(n, -np.inf)
        self.upper = _vector(upper, n, "upper") if upper is not None else np.full(n, np.inf)
        self.joint_vmax = _vector(vmax, n, "vmax")
        self.default_amax = _vector(amax, n, "amax")
        self.joint_amax = self.default_amax.copy() if joint_amax is None else _vector(joint_amax, n, "joint_amax")
        if np.any(self.joint_vmax <= 0.0) or np.any(self.default_amax <= 0.0) or np.any(self.joint_amax <= 0.0):
            raise ValueError("vmax and amax must be > 0")
        self._amax = self.default_amax.copy()  # of the last plan, used by stop()
        self._setpoint = np.clip(start_array, self.lower, self.upper)
        self._velocity = np.zeros(n)
        self._plan_velocity = np.zeros(n)
        self._correction = np.zeros(n)
        # the plan: p(t) piecewise constant acceleration from _start, _v0 over [0, _duration]
        self._start = self._setpoint.copy()
        self._target = self._setpoint.copy()
        self._v0 = np.zeros(n)
        self._a1 = np.zeros(n)
        self._t1 = np.zeros(n)
        self._vc = np.zeros(n)
        self._t2 = np.zeros(n)
        self._a3 = np.zeros(n)
        self._duration = 0.0
        self._time = 0.0
        self._offset = np.zeros(n)  # sum of RSI corrections since the plan began
        # stream mode: the streamed target (None: not streaming) and the one before its last change
        self._stream_target: np.ndarray | None = None
        self._stream_previous = np.zeros(n)
        self._stream_steps = 0  # steps since the streamed target last changed
        self._stream_gap = 1  # steps between the previous target and the current one
        self.clamped_steps = 0  # stream steps whose set-point was clamped to the limits

    # ------------------------------------------------------------------ state
    @property
    def setpoint(self) -> np.ndarray:
        """Current set-point, rad (a copy)."""
        return self._setpoint.copy()

    @property
    def velocity(self) -> np.ndarray:
        """Set-point velocity of the last step, rad/s (a copy)."""
        return self._velocity.copy()

    @property
    def target(self) -> np.ndarray:
        """Where the current plan ends (without RSI corrections), rad; when streaming, the streamed target."""
        return (self._target if self._stream_target is None else self._stream_target).copy()

    @property
    def streaming(self) -> bool:
        """True in stream mode (after `stream`, until `set_target`, `stop` or `hold`)."""
        return self._stream_target is not None

    @property
    def remaining_s(self) -> float:
        return max(self._duration - self._time, 0.0)

    @property
    def moving(self) -> bool:
        """True while a plan runs, a streamed target is not reached, or the last step moved the set-point."""
        if self._stream_target is not None and (self._stream_target != self._setpoint).any():
            return True
        return self._time < self._duration or bool(self._velocity.any())

    # --------------------------------------------------------------- commands
    def set_target(self, target: npt.ArrayLike, vmax: npt.ArrayLike, amax: npt.ArrayLike | None = None) -> float:
        """Plan a motion from the current set-point and velocity to `target`.

        The target is clamped to the position limits and `vmax` to the joint
        velocity limits. Returns the duration of the motion, s.
        """
        n = self.dof
        goal = np.clip(_vector(target, n, "target"), self.lower, self.upper)
        vm = _vector(vmax, n, "vmax")
        am = self.default_amax.copy() if amax is None else _vector(amax, n, "amax")
        if np.any(vm <= 0.0) or np.any(am <= 0.0):
            raise ValueError("vmax and amax must be > 0")
        self._stream_target = None
        vm = np.minimum(vm, self.joint_vmax)
        self._amax = am
        start = self._setpoint.copy()
        v0 = self._plan_velocity.copy()
        distance = goal - start
        if not np.any(v0):
            # from rest: one normalised trapezoid s(t) in [0, 1], scaled per joint
            moving = np.abs(distance) > _EPS
            if not np.any(moving):
                self._begin(start, goal, v0, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), 0.0)
                return 0.0
            span = np.abs(distance[moving])
            vs = float(np.min(vm[moving] / span))
            as_ = float(np.min(am[moving] / span))
            vm_eff = np.where(moving, vs * np.abs(distance), 1.0)
            am_eff = np.where(moving, as_ * np.abs(distance), 1.0)
        else:
            moving = np.ones(n, dtype=bool)
            vm_eff, am_eff = vm, am
        times = minimum_time(distance, v0, vm_eff, am_eff)
        duration = float(np.max(np.where(moving, times, 0.0)))
        vc = np.clip(
            cruise_velocity(distance, v0, duration, am_eff),
            -np.maximum(vm_eff, np.abs(v0)),
            np.maximum(vm_eff, np.abs(v0)),
        )
        vc = np.where(moving, vc, 0.0)
        a1 = np.where(vc >= v0, am_eff, -am_eff)
        t1 = np.abs(vc - v0) / am_eff
        a3 = np.where(vc > 0.0, -am_eff, am_eff)
        t3 = np.abs(vc) / am_eff
        t2 = np.maximum(duration - t1 - t3, 0.0)
        self._begin(start, goal, v0, a1, t1, vc, t2, duration, a3)
        return duration

    def stop(self) -> float:
        """Decelerate to rest along the current direction; returns the time to rest, s."""
        self._stream_target = None
        v0 = self._plan_velocity.copy()
        duration = float(np.max(np.abs(v0) / self._amax)) if np.any(v0) else 0.0
        zeros = np.zeros(self.dof)
        if duration <= 0.0:
            self._begin(self._setpoint.copy(), self._setpoint.copy(), v0, zeros, zeros, zeros, zeros, 0.0)
            return 0.0
        a1 = -v0 / duration
        goal = np.clip(self._setpoint + 0.5 * v0 * duration, self.lower, self.upper)
        self._begin(self._setpoint.copy(), goal, v0, a1, np.full(self.dof, duration), zeros, zeros, duration)
        return duration

    def hold(self, position: npt.ArrayLike) -> None:
        """Forget any motion and rest at `position` (e.g. the measured position after a reset)."""
        goal = np.clip(_vector(position, self.dof, "position"), self.lower, self.upper)
        zeros = np.zeros(self.dof)
        self._stream_target = None
        self._setpoint = goal.copy()
        self._velocity = zeros.copy()
        self._plan_velocity = zeros.copy()
        self._correction = zeros.copy()
        self._begin(goal, goal.copy(), zeros, zeros, zeros, zeros, zeros, 0.0)

    def add_correction(self, delta: npt.ArrayLike) -> None:
        """Add an RSI correction (rad) to the set-point at the next step.

        At that step the correction is clamped so that the set-point, running plan
        included, moves at most the joint velocity limit; corrections given within
        one cycle add up.
        """
        self._correction = self._correction + _vector(delta, self.dof, "correction")

    def stream(self, target: npt.ArrayLike) -> None:
        """The set-point of the next step (rad; clamped to the position limits).

        The first call enters stream mode (a running plan is dropped, the set-point's
        velocity carries on); a target equal to the current one counts as held.
        """
        goal = np.clip(_vector(target, self.dof, "target"), self.lower, self.upper)
        if self._stream_target is None:
            here, zeros = self._setpoint.copy(), np.zeros(self.dof)
            self._begin(here, here.copy(), zeros, zeros, zeros, zeros, zeros, 0.0)
            self._amax = self.joint_amax.copy()  # a stop from stream mode brakes at the limits
            self._stream_target, self._stream_previous, self._stream_steps = here, here.copy(), 1
        if np.array_equal(goal, self._stream_target):
            return
        if self._stream_steps > 0:  # the first change since the last step
            self._stream_previous, self._stream_gap = self._stream_target, self._stream_steps
        self._stream_target = goal
        self._stream_steps = 0

    # ------------------------------------------------------------------- step
    def step(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance by `dt` s; returns (set-point rad, velocity rad/s), both copies."""
        if dt <= 0.0:
            raise ValueError("dt must be > 0")
        if self._stream_target is not None:
            return self._stream_step(dt, self._stream_target)
        previous = self._setpoint
        self._time += dt
        plan_position, plan_velocity = self._evaluate(self._time)
        plan_delta = plan_position + self._offset - previous
        if self._correction.any():
            limit = self.joint_vmax * dt
            applied = np.clip(plan_delta + self._correction, -limit, limit) - plan_delta
            applied = np.where(np.abs(plan_delta) > limit, 0.0, applied)  # plan alone at the limit
            self._offset = self._offset + applied
            self._correction = np.zeros(self.dof)
        setpoint = np.clip(plan_position + self._offset, self.lower, self.upper)
        self._velocity = (setpoint - previous) / dt
        self._plan_velocity = plan_velocity
        self._setpoint = setpoint
        return setpoint.copy(), self._velocity.copy()

    # -------------------------------------------------------------- internals
    def _stream_step(self, dt: float, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`step` in stream mode; `target` is `self._stream_target`, which stream mode has set."""
        if self._correction.any():  # RSI on top of a stream shifts its target
            target = np.clip(target + self._correction, self.lower, self.upper)
            self._stream_target = target
            self._correction = np.zeros(self.dof)
        previous, v0 = self._setpoint, self._velocity
        if self._stream_steps == 0:  # just changed: the target moves at this rate
            target_velocity = (target - self._stream_previous) / (self._stream_gap * dt)
        else:  # held: come to rest on it
            target_velocity = np.zeros(self.dof)
        self._stream_steps += 1
        reach = self.joint_amax * dt
        low = np.clip(v0 - reach, -self.joint_vmax, self.joint_vmax)
        high = np.clip(v0 + reach, -self.joint_vmax, self.joint_vmax)
        error = target - previous
        exact = error / dt
        feasible = (exact >= low - _EPS) & (exact <= high + _EPS) & (np.abs(exact - target_velocity) <= reach + _EPS)
        # fastest approach that can still brake to the target's velocity (discrete: v^2/2a + v dt/2)
        closing = np.sqrt(0.25 * reach * reach + 2.0 * self.joint_amax * np.abs(error)) - 0.5 * reach
        wanted = np.where(feasible, exact, target_velocity + np.sign(error) * closing)
        velocity = np.clip(wanted, low, high)
        if not np.all(feasible):
            self.clamped_steps += 1
        setpoint = np.where(feasible, target, np.clip(previous + velocity * dt, self.lower, self.upper))
        self._velocity = (setpoint - previous) / dt
        self._plan_velocity = self._velocity.copy()
        self._setpoint = setpoint
        return setpoint.copy(), self._velocity.copy()

    def _begin(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        v0: np.ndarray,
        a1: np.ndarray,
        t1: np.ndarray,
        vc: np.ndarray,
        t2: np.ndarray,
        duration: float,
        a3: np.ndarray | None = None,
    ) -> None:
        self._start, self._target, self._v0 = start, goal, v0
        self._a1, self._t1, self._vc, self._t2 = a1, t1, vc, t2
        self._a3 = a3 if a3 is not None else np.zeros(self.dof)
        self._duration, self._time, self._offset = duration, 0.0, np.zeros(self.dof)
        # segment end positions, relative to start
        self._d1 = v0 * t1 + 0.5 * a1 * t1 * t1
        self._d2 = self._d1 + vc * t2

    def _evaluate(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        if time >= self._duration:
            return self._target.copy(), np.zeros(self.dof)
        t1, t2 = self._t1, self._t2
        u1 = np.minimum(time, t1)
        u2 = np.clip(time - t1, 0.0, t2)
        u3 = np.maximum(time - t1 - t2, 0.0)
        position = (
            self._start
            + self._v0 * u1
            + 0.5 * self._a1 * u1 * u1
            + self._vc * u2
            + self._vc * u3
            + 0.5 * self._a3 * u3 * u3
        )
        velocity = np.where(
            time < t1, self._v0 + self._a1 * u1, np.where(time < t1 + t2, self._vc, self._vc + self._a3 * u3)
        )
        return position, velocity
