"""The last check before a streamed set-point reaches a robot (pure Python, no ROS).

Every `JointCommand` passes these checks in the robot component, whatever
controller or plugin sent it: a set-point outside the joint position limits, a
speed above the joint velocity limits, a NaN or an unknown joint never leaves the
framework (issue 5, "safety that no plugin can bypass").

- PTP commands: `check_command`.
- STREAM commands (the set-point of the robot's next interpolation cycle):
  `check_stream`, and around it `StreamGuard`, which knows which stream runs. A
  stream step may not move a joint further from the previous set-point than its
  velocity limit allows over the time since the previous command, with a margin
  for the commands' arrival jitter: ``|q - q_prev| <= step_margin x vmax x
  max(elapsed, cycle_s)`` (defaults 1.5 and 4 ms). The first command of a stream
  is judged from the robot's own set-point over one cycle. A new stream begins
  with the first command, after a pause longer than ``gap_s`` or when ``sequence``
  goes back (a new motion restarts it). ``gap_s`` defaults to 0.1 s (25 cycles):
  on a loaded machine the commands' way through DDS and the robot node stalls for
  50-150 ms now and then, and a stall judged as a new stream (one cycle's step
  from where the robot held) would stop a healthy stream. Within a stream the
  allowance grows with the stall, up to 0.1 s x vmax x 1.5. A refused command ends
  its stream: the rest of it is dropped until a new stream begins.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable, Sequence

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError

#: position and velocity checks allow this much numerical slack (rad, relative)
SLACK = 1e-9


@dataclasses.dataclass(frozen=True)
class JointLimits:
    """The limits of a robot's active joints, each shape (dof,), in `active_joints` order."""

    active_joints: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


@dataclasses.dataclass(frozen=True)
class StreamOptions:
    """How STREAM commands are judged against each other.

    Attributes:
        cycle_s: the stream's control period, s: the shortest time a step is judged over.
        step_margin: a step may be this x what the velocity limit allows over the
            elapsed time (>= 1; the slack is for the commands' arrival jitter).
        gap_s: a command later than this after the previous one starts a new stream, s.
    """

    cycle_s: float = 0.004
    step_margin: float = 1.5
    gap_s: float = 0.1


class StreamEnded(SarathiError):
    """A STREAM command of a stream that has ended (refused, stopped or preempted): dropped.

    `announce` is True for the first dropped command of a stream whose end has not
    been reported yet.
    """

    default_code = ErrorCode.CANCELLED

    def __init__(self, message: str, hint: str, announce: bool) -> None:
        super().__init__(message, hint)
        self.announce = announce


def _order(names: Sequence[str], active_joints: Sequence[str]) -> list[int]:
    """Index into the command's vectors of each active joint; every active joint must be given."""
    names = list(names) or list(active_joints)
    if sorted(names) != sorted(active_joints):
        raise SarathiError(
            f"a command must give every active joint ({', '.join(active_joints)}), got {', '.join(names)}",
            code=ErrorCode.INVALID_JOINT_NAMES,
            hint="leave joint_names empty to give them in the robot's order",
        )
    return [names.index(j) for j in active_joints]


def _finite(*arrays: np.ndarray) -> None:
    if not all(np.all(np.isfinite(array)) for array in arrays):
        raise SarathiError(
            "a command holds a value that is not finite",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="the controller sent NaN or infinity",
        )


def _within_position_limits(q: np.ndarray, active_joints: Sequence[str], lower: np.ndarray, upper: np.ndarray) -> None:
    for i, joint in enumerate(active_joints):
        if not lower[i] - SLACK <= q[i] <= upper[i] + SLACK:
            raise SarathiError(
                f"set-point {joint} = {q[i]:.4f} rad is outside [{lower[i]:.4f}, {upper[i]:.4f}]",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="a controller must keep within the limits",
            )


def check_command(
    names: Sequence[str],
    positions: Sequence[float],
    velocities: Sequence[float],
    accelerations: Sequence[float],
    active_joints: Sequence[str],
    lower: np.ndarray,
    upper: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions, velocities, accelerations) of every active joint, in the robot's order, of a
    checked command.

    names: joints of the command (empty: every active joint in order); accelerations:
    empty for the limits; lower/upper: position limits of the active joints, rad;
    velocity_limits: rad/s, acceleration_limits: rad/s^2, shape (dof,).

    Raises:
        SarathiError: INVALID_JOINT_NAMES, INVALID_JOINT_VALUES or JOINT_LIMITS_VIOLATED,
            naming the joint and the limit.
    """
    order = _order(names, active_joints)
    n = len(order)
    accelerations = list(accelerations)
    if len(positions) != n or len(velocities) != n or len(accelerations) not in (0, n):
        raise SarathiError(
            f"{n} joints but {len(positions)} positions, {len(velocities)} velocities and "
            f"{len(accelerations)} accelerations",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="one position and one velocity per joint; accelerations: one per joint or none",
        )
    q = np.asarray(positions, float)[order]
    v = np.asarray(velocities, float)[order]
    a = np.asarray(accelerations, float)[order] if accelerations else np.asarray(acceleration_limits, float)
    _finite(q, v, a)
    _within_position_limits(q, active_joints, lower, upper)
    for i, joint in enumerate(active_joints):
        if not 0.0 < v[i] <= velocity_limits[i] * (1.0 + SLACK):
            raise SarathiError(
                f"speed of {joint} = {v[i]:.4f} rad/s is not in (0, {velocity_limits[i]:.4f}]",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="a controller must keep within the velocity limits",
            )
        if not 0.0 < a[i] <= acceleration_limits[i] * (1.0 + SLACK):
            raise SarathiError(
                f"acceleration of {joint} = {a[i]:.4f} rad/s^2 is not in (0, {acceleration_limits[i]:.4f}]",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="a controller must keep within the acceleration limits",
            )
    return q, v, a


def check_stream(
    names: Sequence[str],
    positions: Sequence[float],
    velocities: Sequence[float],
    accelerations: Sequence[float],
    limits: JointLimits,
    reference: np.ndarray,
    elapsed_s: float,
    options: StreamOptions | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(positions, velocities or None, accelerations or None) of every active joint, in the
    robot's order, of a checked STREAM command.

    names: joints of the command (empty: every active joint in order); velocities and
    accelerations: the set-point's feed-forward derivatives, one per joint or none;
    reference: the set-point the step is judged from (rad, robot order); elapsed_s: the
    time since that set-point was commanded, s.

    Raises:
        SarathiError: INVALID_JOINT_NAMES, INVALID_JOINT_VALUES (a wrong number of
            values, NaN) or JOINT_LIMITS_VIOLATED (position, velocity, acceleration, or
            a step too large for the velocity limit), naming the joint and the limit.
    """
    options = options or StreamOptions()
    joints = limits.active_joints
    order = _order(names, joints)
    n = len(order)
    if len(positions) != n or len(velocities) not in (0, n) or len(accelerations) not in (0, n):
        raise SarathiError(
            f"{n} joints but {len(positions)} positions, {len(velocities)} velocities and "
            f"{len(accelerations)} accelerations",
            code=ErrorCode.INVALID_JOINT_VALUES,
            hint="one position per joint; velocities and accelerations: one per joint or none",
        )
    q = np.asarray(positions, float)[order]
    v = np.asarray(velocities, float)[order] if len(velocities) else None
    a = np.asarray(accelerations, float)[order] if len(accelerations) else None
    _finite(q, *(x for x in (v, a) if x is not None))
    _within_position_limits(q, joints, limits.lower_rad, limits.upper_rad)
    for values, limit, what, unit in (
        (v, limits.velocity_rad_s, "velocity", "rad/s"),
        (a, limits.acceleration_rad_s2, "acceleration", "rad/s^2"),
    ):
        if values is None:
            continue
        for i, joint in enumerate(joints):
            if abs(values[i]) > limit[i] * (1.0 + SLACK):
                raise SarathiError(
                    f"{what} of {joint} = {values[i]:.4f} {unit} is beyond the limit {limit[i]:.4f} {unit}",
                    code=ErrorCode.JOINT_LIMITS_VIOLATED,
                    hint=f"a controller must keep within the {what} limits",
                )
    span = max(elapsed_s, options.cycle_s)
    allowed = options.step_margin * limits.velocity_rad_s * span
    step = np.abs(q - np.asarray(reference, float))
    for i, joint in enumerate(joints):
        if not step[i] <= allowed[i] + SLACK:  # also refuses a NaN reference
            raise SarathiError(
                f"step of {joint} = {step[i]:.4f} rad in {elapsed_s * 1e3:.1f} ms is more than "
                f"{options.step_margin:g} x {limits.velocity_rad_s[i]:.4f} rad/s x {span * 1e3:.1f} ms = "
                f"{allowed[i]:.4f} rad",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="stream a smooth trajectory, one set-point per control period, that starts at the "
                "robot's current set-point",
            )
    return q, v, a


class StreamGuard:
    """Which stream of STREAM commands runs, and where it last put the set-point (thread-safe).

    For each STREAM command call `admit` first (before any other check), then `check`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.reset()

    def reset(self) -> None:
        """Forget every stream (e.g. when the robot component deactivates)."""
        self._last_s: float | None = None  # receipt of the stream's newest command
        self._sequence = 0
        self._previous: tuple[np.ndarray, float] | None = None  # last accepted (set-point, receipt s)
        self._ended: tuple[str, str] | None = None  # (message, hint) once the stream ended
        self._announced = False

    @property
    def running(self) -> bool:
        """A stream has set-points accepted and has not ended."""
        return self._previous is not None and self._ended is None

    def admit(self, sequence: int, received_s: float, options: StreamOptions | None = None) -> bool:
        """Note a STREAM command's arrival (monotonic `received_s`); True if it begins a new stream.

        Raises:
            StreamEnded: the command belongs to a stream that has ended; drop it.
        """
        options = options or StreamOptions()
        with self._lock:
            new = self._last_s is None or received_s - self._last_s > options.gap_s or sequence < self._sequence
            self._last_s, self._sequence = received_s, sequence
            if new:
                self._previous, self._ended, self._announced = None, None, False
            if self._ended is not None:
                announce, self._announced = not self._announced, True
                raise StreamEnded(*self._ended, announce=announce)
            return new

    def check(
        self,
        names: Sequence[str],
        positions: Sequence[float],
        velocities: Sequence[float],
        accelerations: Sequence[float],
        received_s: float,
        limits: JointLimits,
        current_setpoint: Callable[[], np.ndarray],
        options: StreamOptions | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """`check_stream` of an admitted command, judged from the stream's previous set-point, or
        for its first command from `current_setpoint()` (the robot's, rad) over one cycle.

        A refused command ends the stream (see `end`), announced: the caller reports it.
        """
        options = options or StreamOptions()
        with self._lock:
            try:
                if self._previous is None:
                    reference, elapsed_s = np.asarray(current_setpoint(), float), options.cycle_s
                else:
                    reference, elapsed_s = self._previous[0], received_s - self._previous[1]
                checked = check_stream(
                    names, positions, velocities, accelerations, limits, reference, elapsed_s, options
                )
            except SarathiError as exc:
                self._end_locked(f"a command of this stream was refused ({exc.message})", announced=True)
                raise
            self._previous = (checked[0], received_s)
            return checked

    def end(self, message: str, announced: bool = False) -> None:
        """End the running stream: its further commands raise `StreamEnded` with `message`
        (the first with `announce` unless `announced`) until a new stream begins."""
        with self._lock:
            self._end_locked(message, announced)

    def forget(self) -> None:
        """The robot was given other motion (a PTP): judge the next STREAM command from its set-point."""
        with self._lock:
            self._previous = None

    def _end_locked(self, message: str, announced: bool) -> None:
        if self._ended is None:
            hint = (
                "start a new stream from the robot's current set-point: restart `sequence`, or pause "
                "longer than the robot's stream_gap_s"
            )
            self._ended, self._announced = (f"STREAM command dropped: {message}", hint), announced
        self._previous = None
