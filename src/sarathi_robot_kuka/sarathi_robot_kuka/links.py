"""UDP clients of the arm server and the hand server (see `protocol`). Pure Python, no ROS.

`ArmLink` answers every state datagram at once from its receive thread, so the
arm server sees a reply within the cycle; only the newest state counts (stale or
reordered datagrams are dropped). A link that hears nothing for `timeout_s` is
dead until it hears again. `HandLink` polls the hand server's position.

What a reply carries: a ``ptp`` or ``stop`` rides on `repeat_cycles` replies, an
``rsi`` correction on one; a ``stream`` target (absolute, so repeating it is
harmless) on every reply until a newer command replaces it, so a lost reply costs
one cycle only.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import socket
import threading
import time
from collections.abc import Callable

import numpy as np

from sarathi_robot_kuka.protocol import (
    ArmCommand,
    ArmState,
    ProtocolError,
    degrees_list_to_rad,
    hand_request,
    parse_hand_reply,
)

logger = logging.getLogger(__name__)


def _silence(
    server: str,
    address: tuple[str, int],
    heard: bool,
    received_s: float,
    opened_s: float,
    timeout_s: float,
    first_answer_s: float,
    listened_s: float | None = None,
) -> str:
    """Why a link is down ("" if it is not): never answered, or silent for too long.

    `listened_s`: when our receive thread last returned from the socket. Silence counts
    only up to then — if our own process stalled (CPU load, a long import), datagrams
    wait in the socket buffer and the server is not to blame — unless the thread itself
    has not run for a second.
    """
    now = time.monotonic()
    if not heard:
        return f"no answer from the {server} at {address[0]}:{address[1]}" if now - opened_s > first_answer_s else ""
    if listened_s is not None and now - listened_s > max(1.0, timeout_s):
        return f"the {server} link's receive thread has not run for {now - listened_s:.2f} s (this process stalled)"
    heard_until = now if listened_s is None else min(now, listened_s)
    if heard_until - received_s > timeout_s:
        return f"the {server} at {address[0]}:{address[1]} has been silent for {heard_until - received_s:.2f} s"
    return ""


def _datagrams(sock: socket.socket, closing: threading.Event, size: int):
    """Yield datagrams from `sock` until `closing` is set, None at each socket timeout (so the
    caller knows it listened); transient errors wait."""
    while not closing.is_set():
        try:
            data, _ = sock.recvfrom(size)
        except TimeoutError:
            yield None
            continue
        except OSError:
            if closing.is_set():
                return
            time.sleep(0.01)
            continue
        yield data


def _udp_socket(host: str, timeout_s: float = 0.05) -> socket.socket:
    """A UDP socket on an ephemeral port: loopback for a local server, else every interface."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1" if host in ("127.0.0.1", "localhost") else "0.0.0.0", 0))
    sock.settimeout(timeout_s)
    return sock


def _realtime(priority: int) -> None:
    """Run the calling thread under SCHED_FIFO at `priority` (0: leave it), so replies stay
    within the cycle while other processes load the CPU; warn with a fix if refused."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        logger.warning(
            "arm link: real-time scheduling refused (%s); replies may be late under load. "
            "Allow it with 'ulimit -r %d' or an rtprio entry in /etc/security/limits.conf",
            exc,
            priority,
        )


#: `ArmLink._repeats_left` of a command sent in every reply until the next one (stream)
_UNTIL_REPLACED = -1


@dataclasses.dataclass
class LinkStats:
    received: int = 0
    stale: int = 0  # older than the newest seen (reordered or duplicated)
    malformed: int = 0
    replies: int = 0


class ArmLink:
    """Client of one arm server at (host, port).

    Args:
        dof: number of joints the server moves.
        timeout_s: silence after which the link counts as dead.
        repeat_cycles: a motion command is repeated in this many replies, so a
            lost datagram does not lose it.
        on_state: called from the receive thread with each new state.
    """

    def __init__(
        self,
        host: str,
        port: int,
        dof: int,
        timeout_s: float = 0.05,
        repeat_cycles: int = 10,
        on_state: Callable[[ArmState, float], None] | None = None,
        realtime_priority: int = 40,
    ) -> None:
        self.realtime_priority = realtime_priority
        self.address = (host, port)
        self.dof = dof
        self.timeout_s = timeout_s
        self.repeat_cycles = repeat_cycles
        self.on_state = on_state
        self.stats = LinkStats()
        self._lock = threading.Lock()
        self._state: ArmState | None = None
        self._received_s = 0.0
        self._command = ArmCommand("none")
        self._repeats_left = 0
        self._closing = threading.Event()
        self._listen_s = min(0.01, timeout_s / 4)  # the receive thread wakes at least this often
        self._socket = _udp_socket(host, self._listen_s)
        self._thread = threading.Thread(target=self._receive, name=f"arm-link-{port}", daemon=True)
        self._opened_s = self._listened_s = time.monotonic()
        self._thread.start()
        self._send(ArmCommand("hello"))

    # ----------------------------------------------------------------- public
    @property
    def state(self) -> tuple[ArmState | None, float]:
        """(newest state, our monotonic time at its receipt)."""
        with self._lock:
            return self._state, self._received_s

    def error(self) -> str:
        """ "" if alive, else why not."""
        state, received = self.state
        silence = _silence(
            "arm server",
            self.address,
            state is not None,
            received,
            self._opened_s,
            self.timeout_s,
            max(1.0, 10 * self.timeout_s),
            self._listened_s,
        )
        if silence or state is None:
            return silence
        return f"the arm server reports '{state.error}'" if state.error else ""

    def wait_alive(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            state, received = self.state
            if state is not None and time.monotonic() - received <= self.timeout_s:
                return True
            self._send(ArmCommand("hello"))
            time.sleep(0.02)
        return False

    def ptp(self, target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray | None = None) -> None:
        self._set(
            ArmCommand(
                "ptp",
                target=tuple(map(float, target)),
                velocity=tuple(map(float, velocity)),
                acceleration=tuple(map(float, acceleration)) if acceleration is not None else (),
            )
        )

    def stream(self, target: np.ndarray) -> None:
        """The absolute set-point (rad) of the arm's next cycle; repeated in every reply until the
        next command."""
        command = ArmCommand("stream", target=tuple(map(float, target)))
        command.check(self.dof)
        with self._lock:
            self._command, self._repeats_left = command, _UNTIL_REPLACED

    def correct(self, delta: np.ndarray) -> None:
        """An RSI-style correction, sent once in the next reply."""
        with self._lock:
            self._command, self._repeats_left = ArmCommand("rsi", correction=tuple(map(float, delta))), 1

    def stop(self) -> None:
        self._set(ArmCommand("stop"))

    def reset(self) -> None:
        self._set(ArmCommand("reset"))
        self._send(ArmCommand("reset"))

    def close(self) -> None:
        self._closing.set()
        self._thread.join(timeout=1.0)
        self._socket.close()

    # --------------------------------------------------------------- internal
    def _set(self, command: ArmCommand) -> None:
        command.check(self.dof)
        with self._lock:
            self._command, self._repeats_left = command, self.repeat_cycles

    def _send(self, command: ArmCommand) -> None:
        try:
            self._socket.sendto(command.encode(), self.address)
        except OSError as exc:  # e.g. nothing listens yet: the link stays dead, we keep trying
            logger.debug("arm link send failed: %s", exc)

    def _newest(self, data: bytes) -> bytes:
        """The last of the datagrams already queued on the socket (`data` if none); the
        skipped ones count as stale."""
        self._socket.setblocking(False)
        try:
            while True:
                try:
                    data, _ = self._socket.recvfrom(65535)
                    self.stats.stale += 1
                except (BlockingIOError, InterruptedError):
                    return data
        finally:
            self._socket.settimeout(self._listen_s)

    def _receive(self) -> None:
        _realtime(self.realtime_priority)
        for data in _datagrams(self._socket, self._closing, 65535):
            if data is None:
                self._listened_s = time.monotonic()
                continue
            data = self._newest(data)  # after a stall, answer only the newest state
            now = self._listened_s = time.monotonic()
            try:
                state = ArmState.decode(data)
            except ProtocolError:
                self.stats.malformed += 1
                continue
            with self._lock:
                if self._state is not None and state.ipoc <= self._state.ipoc and state.ipoc != 0:
                    self.stats.stale += 1
                    continue
                self._state, self._received_s = state, now
                command = self._command
                if self._repeats_left > 0:
                    self._repeats_left -= 1
                    if self._repeats_left == 0:
                        self._command = ArmCommand("none")
                elif self._repeats_left != _UNTIL_REPLACED:
                    command = ArmCommand("none")
            self.stats.received += 1
            self._send(dataclasses.replace(command, ipoc=state.ipoc))
            self.stats.replies += 1
            if self.on_state is not None:
                try:
                    self.on_state(state, now)
                except Exception:  # a consumer's bug must not stop the replies
                    logger.exception("arm link: the state callback failed")


class HandLink:
    """Client of the hand server: polls positions, sends targets and moves.

    Positions and velocities in rad and rad/s, in the hand's joint order. `timeout_s`: silence
    after which the hand counts as lost (1 s: a loaded machine delayed the simulated server 0.6 s).
    """

    def __init__(self, host: str, port: int, dof: int, poll_s: float = 0.02, timeout_s: float = 1.0) -> None:
        self.address = (host, port)
        self.dof = dof
        self.poll_s = poll_s
        self.timeout_s = timeout_s
        self._lock = threading.Lock()
        self._positions: np.ndarray | None = None
        self._received_s = 0.0
        self._state = ""
        self._last_error = ""
        self._closing = threading.Event()
        self._socket = _udp_socket(host)
        self._opened_s = time.monotonic()
        self._receiver = threading.Thread(target=self._receive, name=f"hand-link-{port}", daemon=True)
        self._poller = threading.Thread(target=self._poll, name=f"hand-poll-{port}", daemon=True)
        self._receiver.start()
        self._poller.start()

    @property
    def positions(self) -> tuple[np.ndarray | None, float]:
        with self._lock:
            return (None if self._positions is None else self._positions.copy()), self._received_s

    def error(self) -> str:
        positions, received = self.positions
        return _silence(
            "hand server",
            self.address,
            positions is not None,
            received,
            self._opened_s,
            self.timeout_s,
            max(1.0, 2 * self.timeout_s),
        )

    def move(self, target: np.ndarray, velocity: np.ndarray | None = None) -> None:
        if len(target) != self.dof or not all(math.isfinite(v) for v in target):
            raise ValueError(f"the hand needs {self.dof} finite target angles")
        if velocity is not None:
            self._send(hand_request("v", velocity))
        self._send(hand_request("p", target))
        self._send(hand_request("m"))

    def stop(self) -> None:
        self._send(hand_request("stop"))

    def close(self) -> None:
        self._closing.set()
        self._poller.join(timeout=1.0)
        self._receiver.join(timeout=1.0)
        self._socket.close()

    def _send(self, line: bytes) -> None:
        try:
            self._socket.sendto(line, self.address)
        except OSError as exc:
            logger.debug("hand link send failed: %s", exc)

    def _poll(self) -> None:
        while not self._closing.wait(self.poll_s):
            self._send(hand_request("pos"))

    def _receive(self) -> None:
        for data in _datagrams(self._socket, self._closing, 4096):
            for line in (data or b"").splitlines():
                name, payload = parse_hand_reply(line)
                if name == "POS":
                    try:
                        values = np.asarray(degrees_list_to_rad(payload))
                    except ProtocolError:
                        continue
                    if len(values) == self.dof:
                        with self._lock:
                            self._positions, self._received_s = values, time.monotonic()
                elif name == "ERR":
                    self._last_error = payload
                    logger.warning("hand server: %s", payload)
