"""Wire formats of the lab's two robot servers (thesis 5.5.1, 6.3), the robot (client) side.

Arm server (UDP, one JSON object per datagram, in the spirit of KUKA RSI):

- Every interpolation cycle (default 4 ms) the server sends a `ArmState` to the
  client that registered last (``{"cmd": "hello"}``), with a cycle counter
  ``ipoc``. The client answers each state with an `ArmCommand` echoing ``ipoc``:
  ``none`` (keep going), ``ptp`` (move every joint to ``target`` with at most
  ``velocity``/``acceleration``, synchronised trapezoids that end at rest, as the
  KUKA controller's PTP motion), ``rsi`` (a per-cycle ``correction`` added to the
  current set-point), ``stream`` (the absolute set-point ``target`` of the next
  cycle, as RSI's absolute mode), ``stop`` (decelerate to rest) or ``reset``
  (clear an error).
- Stream mode: the server moves its set-point to the newest ``target`` at its next
  cycle, clamped to the joint velocity and acceleration limits; a cycle that brings
  no new target holds the last one (the set-point comes to rest there). A client
  repeats its newest target in every reply until it has a newer one, so a lost
  datagram costs one cycle only. ``ptp`` or ``stop`` leave stream mode.
- A reply that does not arrive before the next cycle is counted late; more than
  ``max_late_cycles`` in a row stop the arm with the error ``link_lost`` until a
  ``reset``. Only the newest datagram counts: a state with an ``ipoc`` not newer
  than the last one seen is stale and dropped by the client.

Hand server (UDP, ASCII lines, in the spirit of the Schunk SDH command set; angles
in degrees, 7 values in PASSIVE joint order): ``p=v0,...,v6`` target angles,
``v=...`` velocities (deg/s), ``a=...`` accelerations (deg/s^2), ``m`` move
(reply ``M=<duration s>``), ``stop``, ``pos``, ``vel``, ``state``. Replies echo
the command in upper case (``P=...``, ``POS=...``, ``STATE=idle``); an unusable
command gets ``ERR=<reason>``.

Units inside are SI (rad, rad/s); the hand's degrees are converted at this edge.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

ARM_COMMANDS = ("hello", "none", "ptp", "rsi", "stream", "stop", "reset")
HAND_COMMANDS = ("p", "v", "a", "m", "stop", "pos", "vel", "state")


class ProtocolError(ValueError):
    """A datagram that does not follow the protocol."""


@dataclasses.dataclass(frozen=True)
class ArmState:
    """What the arm server sends each cycle. Positions in rad, shape (dof,)."""

    ipoc: int
    stamp_s: float  # server (simulation) time
    mode: str  # idle | ptp | rsi | stream | stopped | error
    position: tuple[float, ...]  # measured (with encoder noise)
    setpoint: tuple[float, ...]  # the controller's current set-point
    moving: bool
    late_cycles: int  # replies missed in a row
    error: str = ""  # "" or a short code, e.g. link_lost, joint_frozen
    torque: tuple[float, ...] = ()  # measured joint torques, N m (for payload estimation)

    def encode(self) -> bytes:
        return json.dumps(
            {
                "ipoc": self.ipoc,
                "t": round(self.stamp_s, 6),
                "mode": self.mode,
                "q": [round(v, 9) for v in self.position],
                "q_set": [round(v, 9) for v in self.setpoint],
                "moving": self.moving,
                "late": self.late_cycles,
                "error": self.error,
                "tau": [round(v, 6) for v in self.torque],
            },
            separators=(",", ":"),
        ).encode()

    @classmethod
    def decode(cls, data: bytes) -> ArmState:
        obj = _json(data)
        try:
            return cls(
                int(obj["ipoc"]),
                float(obj["t"]),
                str(obj["mode"]),
                _floats(obj["q"]),
                _floats(obj["q_set"]),
                bool(obj["moving"]),
                int(obj["late"]),
                str(obj.get("error", "")),
                _floats(obj.get("tau", [])),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ProtocolError(f"bad arm state: {exc}") from exc


@dataclasses.dataclass(frozen=True)
class ArmCommand:
    """What the client sends to the arm server (see module docstring)."""

    cmd: str
    ipoc: int = 0
    target: tuple[float, ...] = ()  # rad, ptp and stream (the next cycle's set-point)
    velocity: tuple[float, ...] = ()  # rad/s, ptp (per joint maximum)
    acceleration: tuple[float, ...] = ()  # rad/s^2, ptp (per joint maximum; empty = server default)
    correction: tuple[float, ...] = ()  # rad, rsi

    def encode(self) -> bytes:
        obj: dict[str, Any] = {"cmd": self.cmd, "ipoc": self.ipoc}
        for name in ("target", "velocity", "acceleration", "correction"):
            value = getattr(self, name)
            if value:
                obj[name] = list(value)
        return json.dumps(obj, separators=(",", ":")).encode()

    @classmethod
    def decode(cls, data: bytes, dof: int | None = None) -> ArmCommand:
        obj = _json(data)
        cmd = obj.get("cmd")
        if cmd not in ARM_COMMANDS:
            raise ProtocolError(f"unknown arm command {cmd!r}; commands: {', '.join(ARM_COMMANDS)}")
        try:
            command = cls(
                cmd,
                int(obj.get("ipoc", 0)),
                _floats(obj.get("target", [])),
                _floats(obj.get("velocity", [])),
                _floats(obj.get("acceleration", [])),
                _floats(obj.get("correction", [])),
            )
        except (TypeError, ValueError) as exc:
            raise ProtocolError(f"bad arm command: {exc}") from exc
        if dof is not None:
            command.check(dof)
        return command

    def check(self, dof: int) -> None:
        """Raise ProtocolError unless the vectors this command needs have `dof` finite values."""
        needed = {"ptp": ("target", "velocity"), "rsi": ("correction",), "stream": ("target",)}.get(self.cmd, ())
        for name in needed:
            if len(getattr(self, name)) != dof:
                raise ProtocolError(f"{self.cmd} needs {dof} values in '{name}', got {len(getattr(self, name))}")
        if self.cmd == "ptp":
            if any(v <= 0.0 for v in self.velocity):
                raise ProtocolError("ptp velocities must be > 0")
            if self.acceleration and (len(self.acceleration) != dof or any(a <= 0.0 for a in self.acceleration)):
                raise ProtocolError(f"ptp accelerations must be {dof} values > 0")


def _json(data: bytes) -> dict[str, Any]:
    try:
        obj = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProtocolError(f"not JSON: {exc}") from exc
    if not isinstance(obj, dict):
        raise ProtocolError("not a JSON object")
    return obj


def _floats(values: Sequence[Any]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        raise ValueError("non-finite value")
    return out


# ---------------------------------------------------------------- hand (ASCII)
def hand_request(command: str, values_rad: Iterable[float] | None = None) -> bytes:
    """One hand-server command line; `values_rad` (rad or rad/s) are sent in degrees."""
    if command not in HAND_COMMANDS:
        raise ProtocolError(f"unknown hand command {command!r}")
    if values_rad is None:
        return f"{command}\n".encode()
    return (f"{command}=" + ",".join(f"{math.degrees(v):.6f}" for v in values_rad) + "\n").encode()


def parse_hand_request(line: bytes) -> tuple[str, tuple[float, ...] | None]:
    """(command, values in rad) of one request line; raises ProtocolError."""
    text = line.decode("ascii", errors="replace").strip()
    name, sep, rest = text.partition("=")
    name = name.strip().lower()
    if name not in HAND_COMMANDS:
        raise ProtocolError(f"unknown command '{name}'")
    if not sep:
        return name, None
    try:
        values = tuple(math.radians(float(v)) for v in rest.split(","))
    except ValueError as exc:
        raise ProtocolError(f"bad number in '{text}'") from exc
    if not all(math.isfinite(v) for v in values):
        raise ProtocolError(f"non-finite value in '{text}'")
    return name, values


def hand_reply(command: str, payload: str | Sequence[float] = "") -> bytes:
    """A reply line: ``COMMAND=payload``; a sequence payload (rad) is sent in degrees."""
    if not isinstance(payload, str):
        payload = ",".join(f"{math.degrees(v):.6f}" for v in payload)
    return (f"{command.upper()}={payload}\n" if payload else f"{command.upper()}\n").encode()


def parse_hand_reply(line: bytes) -> tuple[str, str]:
    """(COMMAND, payload text) of a reply line."""
    text = line.decode("ascii", errors="replace").strip()
    name, _, payload = text.partition("=")
    return name.strip().upper(), payload.strip()


def degrees_list_to_rad(payload: str) -> tuple[float, ...]:
    try:
        return tuple(math.radians(float(v)) for v in payload.split(","))
    except ValueError as exc:
        raise ProtocolError(f"bad hand values '{payload}'") from exc
