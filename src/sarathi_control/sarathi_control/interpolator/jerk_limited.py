"""`ruckig`: jerk-limited set-points that follow the knots in turn, with the ruckig library.

Ruckig (Berscheid and Kroeger 2021) computes the time-optimal jerk-limited motion of
all joints from their current kinematic state to a target state (position, velocity,
acceleration), synchronised to arrive together, in no less than a minimum duration if
asked. Here the targets are the trajectory's knots, one after another, as an online
controller would give them: from the last knot reached (at time tau), the next target
is a knot j with its position, velocity and acceleration (unknown ones estimated from
a cubic through the knots; each made reachable within the limits) and t_j - tau as the
minimum duration where that is > 0, so that the knot is reached at its time where the
limits allow. Each motion ends exactly in its target's state, so the next one starts there.

Choosing the target. A knot whose state the jerk limit cannot reach by its time (a
time-optimal trajectory's bang-bang accelerations change instantly) would be reached
late, or only by swinging past it and back. So the target is the first knot, up to
`lookahead_s` after the next one, that is reached no later (relative to its time) than
the current knot was; if none is, the one reached least late (the nearest within one
period of that). A motion is accepted only if every joint stays within the range the
trajectory spans between the two knots (the cubic through the knots with their
velocities, exactly), widened by `overshoot_tolerance_rad` (ruckig's position extrema,
exactly); with the minimum duration first, then without it. If no knot up to the last
is accepted, the follower goes back (up to 1 s) and aims from an earlier target past
the trouble; failing that, it takes the next knot's motion even outside its box.

Knots passed over are not reached exactly. How far the motion passes from each (its
joints' largest distance from the knot when the joint that moves most passes the
knot's value) must stay within `path_tolerance_rad`; where it does not, the whole
trajectory is followed slower — 1.1, 1.25, 1.5, then 2 times (t -> k t) — and the
fastest attempt within the tolerance is used (the 2x one if none is, with a warning).
Measured on the KR5 (the test): trajectories timed by the `ruckig` generator are
followed exactly; `toppra`'s, at the joints' limits, 1.5x slower.

Guarantees: starts at the first knot, ends at the last exactly (at rest if the
trajectory does); every target knot reached exactly (to ruckig's precision) with its
(reachable) velocity and acceleration; within the velocity, acceleration and jerk
limits (ruckig's guarantee; jerk limit = `jerk_ratio` x the acceleration limit unless
the limits give one); velocities and accelerations continuous.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from sarathi_control.interpolator.cubic import cubic_extents, cubic_through
from sarathi_control.interpolator.interface import JointLimits, TimedTrajectory
from sarathi_control.interpolator.sampling import MotionInterpolator
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec

#: how much slower the knots are followed when the set-points pass too far from them, tried in turn
SLOWDOWNS = (1.0, 1.1, 1.25, 1.5, 2.0)
#: a target reached this much (s) later than the lag so far counts as on time (rounding)
LATE_SLACK_S = 1e-6
#: how far back (s) the follower may go to aim from an earlier target at a later knot
BACKTRACK_S = 1.0


def knot_states(trajectory: TimedTrajectory) -> tuple[np.ndarray, np.ndarray]:
    """The knots' velocities and accelerations, shape (n, dof) each: as given, else estimated —
    velocities and accelerations of the C2 spline through the positions, or accelerations as the
    finite differences of given velocities. The ends of a trajectory at rest there have zero of both."""
    if trajectory.velocities is None:
        spline = cubic_through(trajectory)
        velocity, acceleration = spline(trajectory.times, 1), spline(trajectory.times, 2)
    else:
        velocity = trajectory.velocities.copy()
        acceleration = (
            trajectory.accelerations.copy()
            if trajectory.accelerations is not None
            else np.gradient(velocity, trajectory.times, axis=0)
        )
    for end in (0, -1):
        if not np.any(velocity[end]):
            velocity[end], acceleration[end] = 0.0, 0.0
    return velocity, acceleration


def reachable(
    velocity: np.ndarray, acceleration: np.ndarray, limits: JointLimits, jerk: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """`velocity`, `acceleration` (shape (n, dof)) clipped to states ruckig accepts as targets: within
    the limits, and with an acceleration the jerk limit can bring to zero before the velocity
    limit, |v| + a^2 / (2 j) <= v_max, either way in time."""
    velocity = np.clip(velocity, -limits.velocity, limits.velocity)
    room = np.maximum(limits.velocity - np.abs(velocity), 0.0)
    most = np.minimum(limits.acceleration, np.sqrt(2.0 * jerk * room) * (1.0 - 1e-6))
    return velocity, np.clip(acceleration, -most, most)


@dataclasses.dataclass
class Segment:
    """The ruckig motion from knot `origin` to knot `knot`, starting at `start` (s); `deviation`: how far
    (rad, largest over joints) it passes from the knots in between (see `KnotFollower.deviation`)."""

    start: float
    origin: int
    knot: int
    trajectory: Any  # a ruckig.Trajectory (ruckig ships no types)
    deviation: float = 0.0

    @property
    def end(self) -> float:
        """When it reaches its knot, s."""
        return self.start + self.trajectory.duration


class KnotChain:
    """The ruckig segments from target knot to target knot, played one after the other (a `Motion`).

    fallbacks: how many segments had to leave their box (see `KnotFollower.follow`).
    """

    def __init__(self, segments: list[Segment], dof: int, fallbacks: int = 0) -> None:
        self.segments = segments
        self.dof = dof
        self.fallbacks = fallbacks
        self._starts = np.array([s.start for s in segments])
        self.duration = segments[-1].end

    @property
    def targets(self) -> np.ndarray:
        """The index of each target knot, shape (targets,)."""
        return np.array([s.knot for s in self.segments])

    @property
    def arrivals(self) -> np.ndarray:
        """When each target knot is reached, s, shape (targets,)."""
        return np.array([s.end for s in self.segments])

    @property
    def deviation(self) -> float:
        """How far the motion passes from the knots it does not target, rad (largest over joints)."""
        return max(s.deviation for s in self.segments)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=float)
        out = np.empty((3, len(times), self.dof))
        index = np.clip(np.searchsorted(self._starts, times, side="right") - 1, 0, len(self.segments) - 1)
        for n, (k, t) in enumerate(zip(index.tolist(), times.tolist())):
            segment = self.segments[k]
            out[:, n] = segment.trajectory.at_time(min(max(t - segment.start, 0.0), segment.trajectory.duration))[:3]
        return out[0], out[1], out[2]


class Deviating(Exception):
    """A segment passes farther from a knot than the tolerance asked of `KnotFollower.follow`."""


class KnotFollower:
    """Chooses and plans the segments from knot to knot (see the module docstring)."""

    def __init__(
        self,
        trajectory: TimedTrajectory,
        limits: JointLimits,
        jerk: np.ndarray,
        lookahead_s: float,
        tolerance_rad: float,
        period_s: float,
    ) -> None:
        import ruckig

        self._ruckig = ruckig
        self.times, self.positions = trajectory.times, trajectory.positions
        self.dof = self.positions.shape[1]
        self.velocity, self.acceleration = reachable(*knot_states(trajectory), limits, jerk)
        # where the trajectory goes between its knots: the cubic with the knots' velocities
        self._lowest, self._highest = cubic_extents(
            cubic_through(TimedTrajectory(self.times, self.positions, self.velocity))
        )
        self.lookahead_s, self.tolerance_rad, self.period_s = lookahead_s, tolerance_rad, period_s
        self._otg = ruckig.Ruckig(self.dof)
        self._input = ruckig.InputParameter(self.dof)
        self._input.max_velocity = limits.velocity.tolist()
        self._input.max_acceleration = limits.acceleration.tolist()
        self._input.max_jerk = jerk.tolist()

    def _plan(self, k: int, j: int, tau: float, boxed: bool):
        """The motion from knot k (reached at `tau`) to knot j: with the minimum duration t_j - tau
        where it is > 0, else (or if that leaves the box) without; None if none stays in the box."""
        ruckig, state = self._ruckig, self._input
        state.current_position = self.positions[k].tolist()
        state.current_velocity = self.velocity[k].tolist()
        state.current_acceleration = self.acceleration[k].tolist()
        state.target_position = self.positions[j].tolist()
        state.target_velocity = self.velocity[j].tolist()
        state.target_acceleration = self.acceleration[j].tolist()
        low = (np.min(self._lowest[k:j], axis=0) - self.tolerance_rad).tolist()
        high = (np.max(self._highest[k:j], axis=0) + self.tolerance_rad).tolist()
        wait = self.times[j] - tau
        for minimum in (wait, None) if wait > 0.0 else (None,):
            state.minimum_duration = minimum
            trajectory = ruckig.Trajectory(self.dof)
            try:
                result = self._otg.calculate(state, trajectory)
            except ruckig.RuckigError:
                continue
            if result not in (ruckig.Result.Working, ruckig.Result.Finished):
                continue
            if not boxed or all(
                lo <= e.min and e.max <= hi for e, lo, hi in zip(trajectory.position_extrema, low, high)
            ):
                return trajectory
        return None

    def _candidates(self, k: int, after: int):
        """The knots after `after` to try as the target from knot k, nearest first: every knot up to
        `lookahead_s` past the next one, then, window after doubling window, up to 16 knots of each."""
        n = len(self.times)
        first = after + 1
        window, j = self.lookahead_s, first
        while j < n and (j == first or self.times[j] <= self.times[first] + window):
            yield j, True
            j += 1
        while j < n:
            window = 2.0 * window if window > 0.0 else max(self.period_s, 0.01)
            end = min(max(int(np.searchsorted(self.times, self.times[first] + window, side="right")), j + 1), n)
            for candidate in sorted(set(np.linspace(j, end - 1, min(16, end - j)).round().astype(int).tolist())):
                yield candidate, False
            j = end

    def _step(self, k: int, tau: float, after: int) -> Segment | None:
        """The segment from knot k (reached at `tau`) to the best target after knot `after`, or None
        if no motion to any stays in its box."""
        lag = tau - self.times[k]
        found: list[tuple[float, int, object]] = []  # (lateness, knot, motion)
        for j, near in self._candidates(k, after):
            if found and not near:
                break  # the far windows are a last resort
            motion = self._plan(k, j, tau, boxed=True)
            if motion is None:
                continue
            late = tau + motion.duration - self.times[j]
            found.append((late, j, motion))
            if late <= max(lag, 0.0) + LATE_SLACK_S:
                break
        if not found:
            return None
        least = min(late for late, _, _ in found)
        _, j, motion = next(f for f in found if f[0] <= least + self.period_s)
        return Segment(tau, k, j, motion, self.deviation(k, j, tau, motion))

    def deviation(self, k: int, j: int, tau: float, motion) -> float:
        """How far the motion from knot k (at `tau`) to knot j passes from the knots between them, rad:
        each knot's largest joint distance from the motion when the joint that moves most from k to j
        passes the knot's value (or, if it does not, at the knot's time shifted by the lag
        interpolated between k and j)."""
        if j == k + 1:
            return 0.0
        lead = int(np.argmax(np.abs(self.positions[j] - self.positions[k])))
        share = (self.times[k + 1 : j] - self.times[k]) / (self.times[j] - self.times[k])
        worst = 0.0
        for knot, fallback in zip(self.positions[k + 1 : j], (share * motion.duration).tolist()):
            when = motion.get_first_time_at_position(lead, float(knot[lead]))
            position = np.asarray(motion.at_time(fallback if when is None else when)[0])
            worst = max(worst, float(np.max(np.abs(position - knot))))
        return worst

    def follow(self, tolerance_rad: float = np.inf) -> KnotChain:
        """The segments from the first knot to the last (see the module docstring).

        Raises:
            Deviating: as soon as a segment passes farther than `tolerance_rad` from a knot.
        """
        n = len(self.times)
        segments: list[Segment] = []
        fallbacks = 0
        k, tau = 0, 0.0
        while k < n - 1:
            segment = self._step(k, tau, k)
            back = len(segments)
            while segment is None and back > 0 and tau - segments[back - 1].start <= BACKTRACK_S:
                back -= 1  # aim from an earlier target past knot k
                segment = self._step(segments[back].origin, segments[back].start, k)
            if segment is None:
                back = len(segments)
                motion = self._plan(k, k + 1, tau, boxed=False)
                if motion is None:
                    raise SarathiError(
                        f"ruckig found no motion from knot {k + 1} to knot {k + 2}",
                        code=ErrorCode.TRAJECTORY_GENERATION_FAILED,
                        hint="check the limits and the knots; or use the cubic or trapezoidal method",
                    )
                segment, fallbacks = Segment(tau, k, k + 1, motion), fallbacks + 1
            if segment.deviation > tolerance_rad:
                raise Deviating(f"knots {segment.origin + 2} to {segment.knot}: {segment.deviation:.4f} rad")
            del segments[back:]
            segments.append(segment)
            k, tau = segment.knot, segment.end
        return KnotChain(segments, self.dof, fallbacks)


def slowed(trajectory: TimedTrajectory, factor: float) -> TimedTrajectory:
    """`trajectory` played `factor` (>= 1) times slower: times x f, velocities / f, accelerations / f^2."""
    return TimedTrajectory(
        trajectory.times * factor,
        trajectory.positions,
        None if trajectory.velocities is None else trajectory.velocities / factor,
        None if trajectory.accelerations is None else trajectory.accelerations / factor**2,
    )


class Ruckig(MotionInterpolator):
    """Jerk-limited set-points following the knots in turn as ruckig targets (see the module docstring).

    Guarantees: the end knots exact (at rest if the trajectory ends at rest), the target knots
    reached exactly, the other knots passed within `path_tolerance_rad` (by following the
    trajectory up to 2x slower), within the velocity, acceleration and jerk limits.
    """

    interface_version = 2
    summary = "jerk-limited set-points following the knots in turn as online targets (ruckig)"
    parameters = (
        ParameterSpec(
            "jerk_ratio",
            10.0,
            "Jerk limit of each joint = this x its acceleration limit, 1/s "
            "(when the request's limits give no jerk limit).",
            min_value=0.1,
            max_value=1000.0,
        ),
        ParameterSpec(
            "lookahead_s",
            0.25,
            "How far past the next knot a later knot may be chosen as the "
            "target when the next one cannot be reached by its time, s.",
            min_value=0.0,
            max_value=10.0,
        ),
        ParameterSpec(
            "overshoot_tolerance_rad",
            0.005,
            "How far a joint may pass beyond the range the trajectory spans between two targets, rad.",
            min_value=0.0,
            max_value=1.0,
        ),
        ParameterSpec(
            "path_tolerance_rad",
            0.01,
            "How far from a knot the set-points may pass it before the trajectory is followed slower (up to 2x), rad.",
            min_value=1e-6,
            max_value=10.0,
        ),
    )

    def motion(self, trajectory: TimedTrajectory, limits: JointLimits, period_s: float) -> KnotChain:
        jerk = limits.jerk if limits.jerk is not None else limits.acceleration * float(self.option("jerk_ratio"))
        tolerance = float(self.option("path_tolerance_rad"))
        attempts = []
        for n, factor in enumerate(SLOWDOWNS):
            reference = slowed(trajectory, factor)
            follower = KnotFollower(
                reference,
                limits,
                jerk,
                float(self.option("lookahead_s")),
                float(self.option("overshoot_tolerance_rad")),
                period_s,
            )
            last = n + 1 == len(SLOWDOWNS)
            try:
                chain = follower.follow(np.inf if last else tolerance)
            except Deviating as exc:
                self.logger.debug(f"ruckig: {factor:g} x slower passes too far from {exc}")
                continue
            attempts.append((chain.deviation, factor, chain))
            slower = np.inf if last else SLOWDOWNS[n + 1] * trajectory.duration
            if chain.deviation <= tolerance and chain.duration <= slower:
                break  # following slower could not end sooner
        close = [a for a in attempts if a[0] <= tolerance]
        deviation, factor, chain = min(close, key=lambda a: a[2].duration) if close else attempts[-1]
        message = (
            f"ruckig: {len(chain.segments)} targets of {len(trajectory.times) - 1} knots, followed "
            f"{factor:g} x slower, {trajectory.duration:.3f} s -> {chain.duration:.3f} s, at most "
            f"{deviation:.4f} rad from a knot"
        )
        if deviation > tolerance:
            self.logger.warning(message + f" (more than path_tolerance_rad {tolerance:g})")
        elif factor > 1.0:
            self.logger.info(message)
        return chain
