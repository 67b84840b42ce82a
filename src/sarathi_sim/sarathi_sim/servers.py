"""The lab's arm server and hand server, simulated over UDP on loopback (no ROS).

Both speak the protocol of ``docs/robots/kuka-protocol.md`` through the simulator's
own codec, `sarathi_sim.wire`. Neither owns the physics: the
`~sarathi_sim.simulator.Simulator` calls, every cycle, ``begin_cycle`` (take in
the commands that are due; the arm server sends its state, which carries the
measurement of the previous cycle, then steps its motion profile: the
set-points for the physics), steps the physics, then ``end_cycle`` with the
new measurement. Sending first keeps the state's timing independent of the
physics; a command answering state k moves the set-point in the cycle that
sends state k+1, and shows in the measurement of state k+2.

Imperfections, all seeded through the `numpy.random.Generator` each server gets:

- encoder noise: Gaussian, std `encoder_noise_rad`, on every measured position;
- `Link`: each received datagram is lost with `loss_probability`, else delayed by
  ``delay_s + U(0, delay_jitter_s)`` (queued, handled at the first cycle after
  its release time, so delayed datagrams may overtake each other); each sent
  datagram is lost with `loss_probability`. A dropped link (fault) neither
  receives nor sends.

Arm server lateness: every cycle the server sends one `ArmState` to the
registered client. A state counts as answered when a command echoing its
``ipoc`` is handled before the next cycle begins (so a reply delayed past the
cycle is late even if it arrives). Each unanswered state adds one to
``late_cycles``, an answered one resets it; more than `max_late_cycles` in a row
stop the arm with the error ``link_lost`` until a ``reset``.

Stream mode (``stream`` commands, absolute set-points): each cycle the set-point
moves to the newest target handled (one with an ``ipoc`` older than the newest
``stream``, ``ptp`` or ``stop`` was reordered and is ignored), clamped to the joint
velocity limits and to `ArmServerOptions.stream_acceleration_ratio` x those limits
(`stream_clamped` counts the clamped cycles; see `PtpProfile.stream`). A
stream-mode cycle that brings no target (its reply lost or late, also counted in
``late_cycles``) holds the last one (`stream_held`); the mode stays ``stream``
until a ``ptp``, a ``stop`` or an error.

Ping: a ``{"cmd": "none"}`` with ``ipoc`` 0 (or without ``ipoc``) is answered at
once, when it is read (between cycles too), with the last state sent; it neither
registers the sender nor counts as a reply. A protocol client drops that state
as stale; ``bench/udp.py`` uses it to time the loopback round trip.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import logging
import math
import socket
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from sarathi_sim.profile import PtpProfile
from sarathi_sim.wire import (
    ArmState,
    HandRequest,
    WireError,
    decode_arm_command,
    decode_hand_request,
    encode_arm_state,
    hand_reply_duration,
    hand_reply_error,
    hand_reply_text,
    hand_reply_values,
    might_be_ping,
)

logger = logging.getLogger(__name__)

#: The Schunk SDH's joints in the hand protocol's (PASSIVE) order.
HAND_JOINTS = (
    "sdh_knuckle",
    "sdh_finger1_proximal",
    "sdh_finger1_distal",
    "sdh_finger2_proximal",
    "sdh_finger2_distal",
    "sdh_thumb_proximal",
    "sdh_thumb_distal",
)
HAND_VELOCITY_DEG_S = (80.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0)

Address = tuple[str, int]
Clock = Callable[[], float]


@dataclasses.dataclass(frozen=True)
class LinkOptions:
    """Imperfections of one UDP link.

    Attributes:
        loss_probability: chance that a datagram is lost, each direction.
        delay_s: delay of every received datagram, s.
        delay_jitter_s: extra delay, uniform in [0, delay_jitter_s], s.
    """

    loss_probability: float = 0.0
    delay_s: float = 0.0
    delay_jitter_s: float = 0.0


class Link:
    """A non-blocking UDP socket on 127.0.0.1 with loss, delay and jitter.

    Args:
        port: UDP port to bind (0: any free port, see `port`).
        options: imperfections; changeable later through `options`.
        rng: random source of loss and jitter.
        clock: time source of the delays, s.
    """

    def __init__(self, port: int, options: LinkOptions | None, rng: np.random.Generator, clock: Clock) -> None:
        self.options = options or LinkOptions()
        self.down = False  # fault: drop everything
        self.extra_delay_s = 0.0  # fault: added to every received datagram
        self.lost = 0  # datagrams lost, both directions (not counting a dropped link)
        self._rng = rng
        self._clock = clock
        self._queue: list[tuple[float, int, bytes, Address]] = []
        self._order = itertools.count()
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            self.socket.bind(("127.0.0.1", port))
        except OSError:
            self.socket.close()
            raise
        self.socket.setblocking(False)
        self.port: int = self.socket.getsockname()[1]

    def read(self) -> list[tuple[bytes, Address]]:
        """Every datagram waiting in the socket that the link does not drop."""
        received: list[tuple[bytes, Address]] = []
        while True:
            try:
                data, address = self.socket.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return received
            except OSError:  # e.g. ICMP port unreachable of an earlier send
                continue
            if self.down:
                continue
            if self.options.loss_probability > 0.0 and self._rng.random() < self.options.loss_probability:
                self.lost += 1
                continue
            received.append((data, address))

    def enqueue(self, data: bytes, address: Address) -> None:
        """Queue a received datagram for release after the link's delay."""
        delay = self.options.delay_s + self.extra_delay_s
        if self.options.delay_jitter_s > 0.0:
            delay += self._rng.uniform(0.0, self.options.delay_jitter_s)
        heapq.heappush(self._queue, (self._clock() + delay, next(self._order), data, address))

    def due(self) -> list[tuple[bytes, Address]]:
        """The queued datagrams whose release time has come, in release order."""
        now = self._clock()
        released = []
        while self._queue and self._queue[0][0] <= now + 1e-9:
            _, _, data, address = heapq.heappop(self._queue)
            released.append((data, address))
        return released

    def send(self, data: bytes, address: Address) -> None:
        if self.down:
            return
        if self.options.loss_probability > 0.0 and self._rng.random() < self.options.loss_probability:
            self.lost += 1
            return
        try:
            self.socket.sendto(data, address)
        except OSError as exc:  # a vanished client must not stop the server
            logger.debug("send to %s failed: %s", address, exc)

    def clear_faults(self) -> None:
        self.down = False
        self.extra_delay_s = 0.0

    def close(self) -> None:
        self.socket.close()
        self._queue.clear()


@dataclasses.dataclass(frozen=True)
class ArmServerOptions:
    """Tunables of the arm server.

    Attributes:
        port: UDP port on 127.0.0.1.
        cycle_s: interpolation cycle, s.
        max_late_cycles: more unanswered states in a row than this stop the arm (link_lost).
        encoder_noise_rad: std of the Gaussian noise on measured positions, rad.
        default_acceleration_rad_s2: ptp acceleration when a command gives none.
        following_error_rad: a joint further than this from its set-point stops the
            arm (error joint_frozen if the joint is frozen, else following_error).
        stream_acceleration_ratio: in stream mode, the acceleration limit of each joint
            is this x its velocity limit, 1/s (as the robot component's acceleration_ratio).
        link: loss, delay and jitter of the link.
    """

    port: int = 49152
    cycle_s: float = 0.004
    max_late_cycles: int = 25
    encoder_noise_rad: float = 0.0
    default_acceleration_rad_s2: float = 5.0
    following_error_rad: float = 0.1
    stream_acceleration_ratio: float = 2.0
    link: LinkOptions = dataclasses.field(default_factory=LinkOptions)


class ArmServer:
    """The KUKA arm server: one `ArmState` per cycle out, `ArmCommand` in.

    Args:
        joint_names: the arm's joints, in the order of every vector on the wire.
        start: initial position, rad.
        lower, upper: position limits, rad.
        velocity_limit: joint velocity limits, rad/s (cap every ptp velocity).
        options: tunables; None means the defaults.
        rng: random source of noise and link imperfections.
        clock: time source of the link delays, s.
    """

    def __init__(
        self,
        joint_names: Sequence[str],
        start: npt.ArrayLike,
        lower: npt.ArrayLike,
        upper: npt.ArrayLike,
        velocity_limit: npt.ArrayLike,
        options: ArmServerOptions | None,
        rng: np.random.Generator,
        clock: Clock,
    ) -> None:
        self.options = options or ArmServerOptions()
        self.joint_names = tuple(joint_names)
        self.dof = len(self.joint_names)
        noise_rng, link_rng = rng.spawn(2)
        self._noise_rng = noise_rng
        self.link = Link(self.options.port, self.options.link, link_rng, clock)
        self.profile = PtpProfile(
            start,
            lower,
            upper,
            vmax=velocity_limit,
            amax=self.options.default_acceleration_rad_s2,
            joint_amax=np.asarray(velocity_limit, dtype=float) * self.options.stream_acceleration_ratio,
        )
        self.client: Address | None = None
        self.ipoc = 0
        self.mode = "idle"
        self.error = ""
        self.late_cycles = 0
        self.malformed = 0
        self.last_malformed = ""
        self.commands = 0
        self.stream_held = 0  # stream-mode cycles that brought no target
        self._motion_ipoc = 0  # ipoc of the newest ptp, stop or stream applied
        self.frozen: frozenset[int] = frozenset()  # indices of frozen joints (for the error code)
        self._answered = True
        self._sent_state = False  # a state went out since the client registered
        self._last_state: ArmState | None = None
        self._last_datagram = b""  # _last_state as sent
        self._setpoint = self.profile.setpoint
        self._velocity = np.zeros(self.dof)
        self._truth = self.profile.setpoint  # true position at the end of the last cycle
        # (stamp s, measured position, its set-point, torque) of the last cycle: the next state's content
        self._measurement = (0.0, tuple(self._truth.tolist()), tuple(self._truth.tolist()), (0.0,) * self.dof)

    @property
    def port(self) -> int:
        return self.link.port

    def configure(
        self,
        max_late_cycles: int | None = None,
        encoder_noise_rad: float | None = None,
        link: LinkOptions | None = None,
    ) -> None:
        """Change tunables while running."""
        options = self.options
        if max_late_cycles is not None:
            options = dataclasses.replace(options, max_late_cycles=int(max_late_cycles))
        if encoder_noise_rad is not None:
            options = dataclasses.replace(options, encoder_noise_rad=float(encoder_noise_rad))
        if link is not None:
            options = dataclasses.replace(options, link=link)
            self.link.options = link
        self.options = options

    # ------------------------------------------------------------------ cycle
    def poll(self) -> None:
        """Read the socket: answer pings now, queue everything else behind the link's delay."""
        for data, address in self.link.read():
            if _is_ping(data, self.dof):
                if self._last_datagram:
                    self.link.send(self._last_datagram, address)
            else:
                self.link.enqueue(data, address)

    def begin_cycle(self) -> tuple[np.ndarray, np.ndarray]:
        """Start a cycle: handle the due commands, count lateness, send the state, step the profile.

        The state goes out first thing, so that its timing does not depend on
        the physics; it carries the measurement taken at the end of the last
        cycle (`end_cycle`). Returns the new (set-point rad, velocity rad/s).
        """
        self.poll()
        handled = set()
        for data, address in self.link.due():
            handled.add(self._handle(data, address))
        rsi = "rsi" in handled
        if self.mode == "stream" and "stream" not in handled:
            self.stream_held += 1
        if self.client is not None and self._sent_state:
            self.late_cycles = 0 if self._answered else self.late_cycles + 1
            if self.late_cycles > self.options.max_late_cycles and self.mode != "error":
                self._fail("link_lost")
        if self.mode == "ptp" and not self.profile.moving:
            self.mode = "idle"
        elif self.mode == "rsi" and not rsi and not self.profile.moving:
            self.mode = "idle"
        self._send_state()
        self._setpoint, self._velocity = self.profile.step(self.options.cycle_s)
        return self._setpoint, self._velocity

    def end_cycle(self, stamp_s: float, position: np.ndarray, torque: np.ndarray) -> None:
        """Take the measurement of this cycle (true position rad, torque N m); check the following error."""
        self._truth = position.copy()
        error = np.abs(position - self._setpoint)
        if self.mode != "error" and (error > self.options.following_error_rad).any():
            worst = int(np.argmax(error))
            self._fail("joint_frozen" if worst in self.frozen else "following_error")
        measured = position
        if self.options.encoder_noise_rad > 0.0:
            measured = position + self._noise_rng.normal(0.0, self.options.encoder_noise_rad, self.dof)
        self._measurement = (stamp_s, tuple(measured.tolist()), tuple(self._setpoint.tolist()), tuple(torque.tolist()))

    @property
    def stream_clamped(self) -> int:
        """Stream-mode cycles whose set-point was clamped to the velocity or acceleration limits."""
        return self.profile.clamped_steps

    @property
    def last_state(self) -> ArmState | None:
        """The state sent last, as given to the encoder (before its rounding); None before the first."""
        return self._last_state

    def close(self) -> None:
        self.link.close()

    # -------------------------------------------------------------- internals
    def _send_state(self) -> None:
        stamp_s, position, setpoint, torque = self._measurement
        self.ipoc += 1
        self._last_state = ArmState(
            ipoc=self.ipoc,
            stamp_s=stamp_s,
            mode=self.mode,
            position_rad=position,
            setpoint_rad=setpoint,
            moving=self.profile.moving,
            late_cycles=self.late_cycles,
            error=self.error,
            torque_nm=torque,
        )
        self._last_datagram = encode_arm_state(self._last_state)
        if self.client is not None:
            self.link.send(self._last_datagram, self.client)
            self._sent_state = True
            self._answered = False

    def _handle(self, data: bytes, address: Address) -> str:
        """Apply one command; returns its name if it moved the set-point (rsi, stream), else ""."""
        try:
            command = decode_arm_command(data, self.dof)
        except WireError as exc:
            self.malformed += 1
            self.last_malformed = str(exc)
            logger.debug("malformed datagram from %s: %s", address, exc)
            return ""
        self.commands += 1
        if address != self.client:
            self.client = address
            self._sent_state = False
            self.late_cycles = 0
        if command.ipoc == self.ipoc and self._sent_state:
            self._answered = True
        if command.cmd == "reset":
            if self.mode == "error":
                self.profile.hold(self._truth)
                self.mode = "idle"
            self.error = ""
            self.late_cycles = 0
        elif command.cmd == "stop":
            self.profile.stop()
            self._motion_ipoc = max(self._motion_ipoc, command.ipoc)
            if self.mode != "error":
                self.mode = "stopped"
        elif self.mode == "error" or command.cmd in ("hello", "none"):
            pass
        elif command.cmd == "ptp":
            self.profile.set_target(command.target_rad, command.velocity_rad_s, command.acceleration_rad_s2 or None)
            self._motion_ipoc = max(self._motion_ipoc, command.ipoc)
            self.mode = "ptp"
        elif command.cmd == "rsi":
            self.profile.add_correction(command.correction_rad)
            self.mode = "stream" if self.profile.streaming else "rsi"
            return "rsi"
        elif command.cmd == "stream":
            if command.ipoc < self._motion_ipoc:
                return ""  # overtaken by a newer target, ptp or stop
            self.profile.stream(command.target_rad)
            self.mode, self._motion_ipoc = "stream", command.ipoc
            return "stream"
        return ""

    def _fail(self, code: str) -> None:
        self.error = code
        self.mode = "error"
        self.profile.stop()
        logger.info("arm stopped: %s", code)


def _is_ping(data: bytes, dof: int) -> bool:
    """A well-formed ``none`` without ``ipoc``; anything else (malformed too) waits behind the link's delay."""
    if not might_be_ping(data):
        return False
    try:
        return decode_arm_command(data, dof).is_ping
    except WireError:
        return False


@dataclasses.dataclass(frozen=True)
class HandServerOptions:
    """Tunables of the hand server.

    Attributes:
        port: UDP port on 127.0.0.1.
        cycle_s: control cycle of the hand motion, s.
        encoder_noise_rad: std of the Gaussian noise on measured positions, rad.
        velocity_deg_s: default velocity per joint (knuckle first), deg/s.
        acceleration_deg_s2: default acceleration of every joint, deg/s^2.
        link: loss, delay and jitter of the link.
    """

    port: int = 49153
    cycle_s: float = 0.004
    encoder_noise_rad: float = 0.0
    velocity_deg_s: tuple[float, ...] = HAND_VELOCITY_DEG_S
    acceleration_deg_s2: float = 500.0
    link: LinkOptions = dataclasses.field(default_factory=LinkOptions)


class HandServer:
    """The Schunk SDH hand server: ASCII command lines in, one reply line per command out.

    Args:
        start: initial position of the 7 joints (`HAND_JOINTS` order), rad.
        lower, upper: position limits, rad.
        velocity_limit: joint velocity limits, rad/s (cap every commanded velocity).
        options: tunables; None means the defaults.
        rng: random source of noise and link imperfections.
        clock: time source of the link delays, s.
    """

    def __init__(
        self,
        start: npt.ArrayLike,
        lower: npt.ArrayLike,
        upper: npt.ArrayLike,
        velocity_limit: npt.ArrayLike,
        options: HandServerOptions | None,
        rng: np.random.Generator,
        clock: Clock,
    ) -> None:
        self.options = options or HandServerOptions()
        self.dof = len(HAND_JOINTS)
        noise_rng, link_rng = rng.spawn(2)
        self._noise_rng = noise_rng
        self.link = Link(self.options.port, self.options.link, link_rng, clock)
        self.velocity_limit = np.asarray(velocity_limit, dtype=float)
        self.profile = PtpProfile(
            start, lower, upper, vmax=self.velocity_limit, amax=math.radians(self.options.acceleration_deg_s2)
        )
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        self.target = self.profile.setpoint
        self.velocity = np.minimum(np.radians(self.options.velocity_deg_s), self.velocity_limit)
        self.acceleration = np.full(self.dof, math.radians(self.options.acceleration_deg_s2))
        self.requests = 0
        self.errors = 0
        self._position = self.profile.setpoint
        self._joint_velocity = np.zeros(self.dof)
        self._setpoint = self.profile.setpoint

    @property
    def port(self) -> int:
        return self.link.port

    def configure(self, encoder_noise_rad: float | None = None, link: LinkOptions | None = None) -> None:
        if encoder_noise_rad is not None:
            self.options = dataclasses.replace(self.options, encoder_noise_rad=float(encoder_noise_rad))
        if link is not None:
            self.options = dataclasses.replace(self.options, link=link)
            self.link.options = link

    def poll(self) -> None:
        """Read the socket; requests wait behind the link's delay, then are answered at once."""
        for data, address in self.link.read():
            self.link.enqueue(data, address)
        self.answer_due()

    def answer_due(self) -> None:
        for data, address in self.link.due():
            lines = [line for line in data.splitlines() if line.strip()] or [b""]
            for line in lines:
                self.link.send(self.handle(line), address)

    def begin_cycle(self) -> tuple[np.ndarray, np.ndarray]:
        """Answer the due requests, step the hand's motion; returns (set-point, velocity)."""
        self.poll()
        self._setpoint, velocity = self.profile.step(self.options.cycle_s)
        return self._setpoint, velocity

    def end_cycle(self, position: np.ndarray, velocity: np.ndarray) -> None:
        self._position = position.copy()
        self._joint_velocity = velocity.copy()

    def handle(self, line: bytes) -> bytes:
        """The reply line to one request line."""
        self.requests += 1
        try:
            return self._command(decode_hand_request(line, self.dof))
        except WireError as exc:
            self.errors += 1
            return hand_reply_error(str(exc))

    def close(self) -> None:
        self.link.close()

    # -------------------------------------------------------------- internals
    def _command(self, request: HandRequest) -> bytes:
        name, values = request.name, request.values
        if name == "p":
            if values is not None:
                self.target = np.clip(values, self.lower, self.upper)
            return hand_reply_values("p", self.target)
        if name in ("v", "a"):
            if values is not None:
                if name == "v":
                    self.velocity = np.minimum(values, self.velocity_limit)
                else:
                    self.acceleration = np.asarray(values)
            return hand_reply_values(name, self.velocity if name == "v" else self.acceleration)
        if name == "m":
            return hand_reply_duration(self.profile.set_target(self.target, self.velocity, self.acceleration))
        if name == "stop":
            self.profile.stop()
            return hand_reply_text("stop")
        if name == "pos":
            measured = self._position
            if self.options.encoder_noise_rad > 0.0:
                measured = measured + self._noise_rng.normal(0.0, self.options.encoder_noise_rad, self.dof)
            return hand_reply_values("pos", measured)
        if name == "vel":
            return hand_reply_values("vel", self._joint_velocity)
        return hand_reply_text("state", "moving" if self.profile.moving else "idle")  # state
