"""`trapezoidal`: linear segments with parabolic blends (LSPB) through the knots.

Each joint moves at constant velocity along the straight line from one knot to the
next (velocity = the difference of their positions over the difference of their
times) and changes from one line to the next in a parabolic blend centred on the
knot's time, at its full acceleration limit (the shortest blend). It starts with a
blend from rest at the first knot and ends with one to rest at the last, both exact
(the lines of the first and last segments are chosen so that they are: Craig,
*Introduction to Robotics*, 3rd ed., 7.3). Only the knots' positions and times are
used.

A blend cuts the knot's corner: at the knot's time the joint is |dv|^2 / (8 a) from
it (dv: the change of velocity, a: the acceleration limit; for knots d apart on a
trajectory within the acceleration limit, at most a d^2 / 8: 1.7e-5 rad at 4 ms and
8.7 rad/s^2). The knots' times are kept where the limits allow. Where they do not:

- a segment whose velocity is above the velocity limit, whose two blends would overlap
  (they do not fit at that acceleration), or, first or last, that is too short to
  start from or stop at rest, is made longer (repeatedly, until none is short): the
  knots after it are delayed;
- if a knot's blend would pass farther than `via_tolerance_rad` from it, the whole
  motion is slowed uniformly by the factor that brings it within (the distance falls
  as 1/k^2): coarse knots on a fast curve cannot be blended closely at full speed.

Guarantees: starts at the first knot and ends at the last exactly, at rest; passes every
other knot within `via_tolerance_rad` (rad, per joint), at its time plus the delays
above; |velocity| <= its limit and |acceleration| <= its limit (it is 0 or the limit);
velocities continuous; no joint beyond the range of the knots' positions.
"""

from __future__ import annotations

import numpy as np

from sarathi_control.interpolator.interface import JointLimits, TimedTrajectory
from sarathi_control.interpolator.sampling import LIMIT_SLACK, MotionInterpolator
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec

#: rounds of lengthening segments one by one before every segment is lengthened alike (that always ends)
LOCAL_ROUNDS = 200


class Blends:
    """The blends of every joint for given segment durations (n knots, n - 1 segments).

    velocity: of each segment's line, shape (n - 1, dof), rad/s; blend: duration of the blend
    at each knot, shape (n, dof), s (the first and last are the start and the stop);
    corner: how far each knot's blend passes from it, shape (n, dof), rad (0 at the ends);
    stretch: per segment, the factor by which it must be longer for its blends to fit,
    its velocity to be within the limit and, at the ends, to start or stop in time, shape (n - 1,).
    """

    def __init__(self, durations: np.ndarray, positions: np.ndarray, limits: JointLimits) -> None:
        a, d = limits.acceleration, durations[:, None]
        step = np.diff(positions, axis=0)
        n = len(positions)
        need = np.zeros_like(step)  # the shortest first/last segment that starts/stops in time
        if n == 2:  # one segment: a start and a stop blend, symmetric
            need[0] = np.sqrt(4.0 * np.abs(step[0]) / a)
            blend = d[0] / 2.0 - np.sqrt(np.maximum(d[0] * d[0] / 4.0 - np.abs(step[0]) / a, 0.0))
            velocity = step / (d - blend)
            self.blend = np.stack([blend, blend])
        else:
            velocity = step / d
            self.blend = np.empty((n, step.shape[1]))
            for end, segment in ((0, 0), (n - 1, n - 2)):
                need[segment] = np.sqrt(2.0 * np.abs(step[segment]) / a)
                duration = d[segment]
                self.blend[end] = duration - np.sqrt(
                    np.maximum(duration * duration - 2.0 * np.abs(step[segment]) / a, 0.0)
                )
                velocity[segment] = step[segment] / (duration - self.blend[end] / 2.0)
            self.blend[1:-1] = np.abs(np.diff(velocity, axis=0)) / a
        self.velocity = velocity
        self.corner = np.zeros_like(self.blend)
        self.corner[1:-1] = np.diff(velocity, axis=0) ** 2 / (8.0 * a)
        weight = np.full((n, 1), 0.5)
        weight[[0, -1]] = 1.0
        occupied = weight[:-1] * self.blend[:-1] + weight[1:] * self.blend[1:]
        # a blend's duration shrinks as the segment's velocity, ~1/duration: its ratio is taken as a root
        factors = np.stack([np.abs(velocity) / limits.velocity, np.sqrt(occupied / d), need / d])
        self.stretch = np.max(factors, axis=(0, 2))

    @property
    def fits(self) -> bool:
        return bool(np.all(self.stretch <= 1.0 + LIMIT_SLACK))


def lspb_durations(
    times: np.ndarray, positions: np.ndarray, limits: JointLimits, tolerance: float
) -> tuple[np.ndarray, Blends]:
    """Segment durations (shape (n - 1,), s), at least the knots' own, with which every blend fits
    and passes its knot within `tolerance` (rad): segments whose blends do not fit are made longer
    one by one; a corner too far makes every segment longer alike (its distance falls as 1/k^2)."""
    durations = np.diff(times)
    for _ in range(LOCAL_ROUNDS):
        blends = Blends(durations, positions, limits)
        corner = float(np.max(blends.corner))
        if corner > tolerance * (1.0 + LIMIT_SLACK):
            durations = durations * (np.sqrt(corner / tolerance) * (1.0 + 1e-6))
        elif not blends.fits:
            durations = durations * np.where(blends.stretch > 1.0 + LIMIT_SLACK, blends.stretch * (1.0 + 1e-6), 1.0)
        else:
            return durations, blends
    for _ in range(200):  # every segment alike: velocities ~ 1/k, blends ~ 1/k^2
        blends = Blends(durations, positions, limits)
        if blends.fits and np.max(blends.corner) <= tolerance * (1.0 + LIMIT_SLACK):
            return durations, blends
        durations = durations * 1.25
    raise SarathiError(
        "no linear-parabolic motion through the knots fits the limits",
        code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
        hint="check the limits and the knots; or use the cubic or ruckig method",
    )


class LspbMotion:
    """Every joint's phases: start blend, line, blend, line, ..., stop blend (2n - 1 of them),
    each with constant acceleration; phase boundaries shape (2n, dof), s."""

    def __init__(self, times: np.ndarray, positions: np.ndarray, blends: Blends) -> None:
        n, dof = positions.shape
        velocity, blend = blends.velocity, blends.blend
        self.duration = float(times[-1])
        self._end = positions[-1].copy()
        bounds = np.empty((2 * n, dof))
        bounds[0], bounds[-1] = 0.0, times[-1]
        bounds[1], bounds[-2] = blend[0], times[-1] - blend[-1]
        bounds[2:-2:2] = times[1:-1, None] - blend[1:-1] / 2.0
        bounds[3:-2:2] = times[1:-1, None] + blend[1:-1] / 2.0
        self._bounds = np.maximum.accumulate(bounds, axis=0)  # rounding: never backwards
        # the line of each segment passes through an anchor: the knot after the first segment,
        # the knot before every other one; a single segment's passes through its middle
        if n == 2:
            anchor_t, anchor_q = np.array([times[1] / 2.0]), (positions[:1] + positions[1:]) / 2.0
        else:
            anchor_t = np.concatenate(([times[1]], times[1:-1]))
            anchor_q = np.vstack([positions[1:2], positions[1:-1]])
        start_v = np.zeros((2 * n - 1, dof))
        start_v[1::2] = velocity  # line k
        start_v[2::2] = velocity  # blend k + 1 (and the stop) begins on line k
        segment = (np.arange(1, 2 * n - 1) - 1) // 2
        start_q = np.empty((2 * n - 1, dof))
        start_q[0] = positions[0]
        start_q[1:] = anchor_q[segment] + velocity[segment] * (self._bounds[1:-1] - anchor_t[segment, None])
        change = np.diff(np.vstack([np.zeros((1, dof)), velocity, np.zeros((1, dof))]), axis=0)  # at each knot
        acceleration = np.zeros((2 * n - 1, dof))
        with np.errstate(divide="ignore", invalid="ignore"):
            acceleration[0::2] = np.where(blend > 0.0, change / blend, 0.0)
        self._start_q, self._start_v, self._acceleration = start_q, start_v, acceleration

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=float)
        out = np.empty((3, len(times), self._bounds.shape[1]))
        last = self._bounds.shape[0] - 2
        for joint in range(self._bounds.shape[1]):
            phase = np.clip(np.searchsorted(self._bounds[:, joint], times, side="right") - 1, 0, last)
            dt = times - self._bounds[phase, joint]
            a = self._acceleration[phase, joint]
            v = self._start_v[phase, joint] + a * dt
            out[0, :, joint] = self._start_q[phase, joint] + (self._start_v[phase, joint] + 0.5 * a * dt) * dt
            out[1, :, joint] = v
            out[2, :, joint] = a
        done = times >= self.duration
        out[0, done], out[1, done], out[2, done] = self._end, 0.0, 0.0
        return out[0], out[1], out[2]


class Trapezoidal(MotionInterpolator):
    """Linear segments with parabolic blends at the acceleration limits (LSPB), rest to rest.

    Guarantees: see the module docstring — the end knots exact and at rest, every other
    knot passed within `via_tolerance_rad`, within the velocity and acceleration limits,
    knot times kept where the limits allow and delayed where they do not.
    """

    interface_version = 2
    summary = "linear segments with parabolic blends at the acceleration limits, rest to rest"
    parameters = (
        ParameterSpec(
            "via_tolerance_rad",
            0.01,
            "How far a blend may pass from an intermediate knot, rad "
            "per joint; segments are lengthened where a blend would pass farther.",
            min_value=1e-6,
            max_value=1.0,
        ),
    )

    def motion(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> LspbMotion:
        durations, blends = lspb_durations(
            trajectory.times, trajectory.positions, limits, float(self.option("via_tolerance_rad"))
        )
        times = np.concatenate(([0.0], np.cumsum(durations)))
        if times[-1] > trajectory.duration * (1.0 + 1e-6):
            self.logger.info(
                f"trapezoidal: {trajectory.duration:.3f} s -> {times[-1]:.3f} s to fit the blends within the limits"
            )
        return LspbMotion(times, trajectory.positions, blends)
