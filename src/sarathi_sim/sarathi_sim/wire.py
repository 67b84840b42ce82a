"""The servers' side of the two wire formats, written from ``docs/robots/kuka-protocol.md``.

The simulator stands in for the lab's servers, so it decodes what a client sends
and encodes what a server sends, and nothing else. It keeps its own codec rather
than the robot package's so that a mistake in either shows as a disagreement:
``test_wire_compat.py`` (in ``src/sarathi_sim/test``) runs both against each
other and against the document's examples.

Arm server: one compact JSON object per UDP datagram. `decode_arm_command` reads a
client's datagram and checks it against the arm's number of joints;
`encode_arm_state` writes the state sent every cycle. Hand server: ASCII lines,
angles in degrees on the wire; `decode_hand_request` reads one request line, the
``hand_reply_*`` functions write one reply line each.

Where the document leaves a choice to the server, this side is strict: an
``ipoc`` must be a JSON integer, a vector a JSON array of numbers (not
booleans), and the non-standard ``NaN``/``Infinity`` tokens are not JSON.

Units: SI (rad, rad/s, rad/s^2, N m, s) in every Python value; degrees only on
the hand's wire.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Iterable
from typing import Any

#: The ``cmd`` values a client may send to the arm server.
ARM_COMMAND_NAMES = ("hello", "none", "ptp", "rsi", "stream", "stop", "reset")
#: The ``mode`` values of an arm state.
ARM_MODES = ("idle", "ptp", "rsi", "stream", "stopped", "error")
#: The request names of the hand server (lower case; requests are case-insensitive).
HAND_REQUEST_NAMES = ("p", "v", "a", "m", "stop", "pos", "vel", "state")
#: The hand requests that may carry values (degrees, deg/s, deg/s^2).
HAND_VALUE_REQUESTS = ("p", "v", "a")

#: Decimals of each rounded number in an arm state: stamp (1 us), positions (1e-9 rad), torques (1e-6 N m).
STAMP_DECIMALS = 6
POSITION_DECIMALS = 9
TORQUE_DECIMALS = 6
#: Decimals of every angle, velocity and acceleration of a hand reply (degrees).
HAND_DECIMALS = 6
#: Decimals of the move duration of an ``M=`` reply, s.
DURATION_DECIMALS = 3

_VECTOR_KEYS = ("target", "velocity", "acceleration", "correction")
#: The vectors each command needs (ptp's acceleration is optional).
_NEEDED = {"ptp": ("target", "velocity"), "rsi": ("correction",), "stream": ("target",)}
#: A decimal number as the hand protocol writes it: sign, digits, optional fraction and exponent.
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


class WireError(ValueError):
    """A datagram or line that does not follow the protocol (the message says how)."""


# ------------------------------------------------------------------------ arm
@dataclasses.dataclass(frozen=True)
class ArmCommand:
    """One decoded client datagram of the arm server.

    Attributes:
        cmd: one of `ARM_COMMAND_NAMES`.
        ipoc: the ``ipoc`` of the state it answers (0: none given).
        target_rad: ptp target, or stream set-point of the next cycle; shape (dof,) or ().
        velocity_rad_s: ptp maximum velocity per joint, > 0; shape (dof,) or ().
        acceleration_rad_s2: ptp maximum acceleration per joint, > 0; () means the server's default.
        correction_rad: rsi correction added to the set-point; shape (dof,) or ().
    """

    cmd: str
    ipoc: int = 0
    target_rad: tuple[float, ...] = ()
    velocity_rad_s: tuple[float, ...] = ()
    acceleration_rad_s2: tuple[float, ...] = ()
    correction_rad: tuple[float, ...] = ()

    @property
    def is_ping(self) -> bool:
        """A ``none`` without an ``ipoc`` (or with 0): answered at once, registers nobody."""
        return self.cmd == "none" and self.ipoc == 0


@dataclasses.dataclass(frozen=True)
class ArmState:
    """What the arm server sends each cycle; vectors have shape (dof,).

    Attributes:
        ipoc: cycle counter, 1 for the server's first cycle, +1 per cycle.
        stamp_s: server (simulation) time of the measurement, s.
        mode: one of `ARM_MODES`.
        position_rad: measured joint positions.
        setpoint_rad: the set-points that measurement belongs to.
        moving: the set-point is moving or not yet at its target.
        late_cycles: states in a row left unanswered before this one.
        error: "" or a code (link_lost, following_error, joint_frozen).
        torque_nm: measured joint torques, N m.
    """

    ipoc: int
    stamp_s: float
    mode: str
    position_rad: tuple[float, ...]
    setpoint_rad: tuple[float, ...]
    moving: bool
    late_cycles: int
    error: str = ""
    torque_nm: tuple[float, ...] = ()


def decode_arm_command(data: bytes, dof: int) -> ArmCommand:
    """The command in one datagram from a client, checked for an arm of `dof` joints.

    Raises:
        WireError: not a JSON object, an unknown ``cmd``, an ``ipoc`` that is not a
            non-negative integer, a vector that is not finite numbers, or a vector the
            command needs without `dof` values (ptp velocities and accelerations > 0).
    """
    obj = _json_object(data)
    cmd = obj.get("cmd")
    if cmd not in ARM_COMMAND_NAMES:
        raise WireError(f"unknown arm command {cmd!r}; commands: {', '.join(ARM_COMMAND_NAMES)}")
    ipoc = obj.get("ipoc", 0)
    if type(ipoc) is not int or ipoc < 0:
        raise WireError(f"'ipoc' must be a non-negative integer, got {ipoc!r}")
    vectors = {key: _vector(obj, key) for key in _VECTOR_KEYS}
    for key in _NEEDED.get(cmd, ()):
        if len(vectors[key]) != dof:
            raise WireError(f"{cmd} needs {dof} values in '{key}', got {len(vectors[key])}")
    if cmd == "ptp":
        if any(v <= 0.0 for v in vectors["velocity"]):
            raise WireError("ptp velocities must be > 0")
        acceleration = vectors["acceleration"]
        if acceleration and (len(acceleration) != dof or any(a <= 0.0 for a in acceleration)):
            raise WireError(f"ptp accelerations must be {dof} values > 0 (or none: the server's default)")
    return ArmCommand(cmd, ipoc, vectors["target"], vectors["velocity"], vectors["acceleration"], vectors["correction"])


def encode_arm_state(state: ArmState) -> bytes:
    """One state datagram: compact JSON, keys in the documented order, numbers rounded as documented."""
    return json.dumps(
        {
            "ipoc": state.ipoc,
            "t": round(state.stamp_s, STAMP_DECIMALS),
            "mode": state.mode,
            "q": [round(v, POSITION_DECIMALS) for v in state.position_rad],
            "q_set": [round(v, POSITION_DECIMALS) for v in state.setpoint_rad],
            "moving": bool(state.moving),
            "late": state.late_cycles,
            "error": state.error,
            "tau": [round(v, TORQUE_DECIMALS) for v in state.torque_nm],
        },
        separators=(",", ":"),
    ).encode("ascii")


def might_be_ping(data: bytes) -> bool:
    """Cheap test before decoding: only a datagram that mentions ``none`` can be a ping."""
    return b"none" in data


def _json_object(data: bytes) -> dict[str, Any]:
    try:
        obj = json.loads(data.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise WireError(f"not JSON: {exc}") from exc
    if not isinstance(obj, dict):
        raise WireError("not a JSON object")
    return obj


def _no_constant(token: str) -> float:
    raise WireError(f"'{token}' is not a JSON number (values must be finite)")


def _vector(obj: dict[str, Any], key: str) -> tuple[float, ...]:
    values = obj.get(key, [])
    if not isinstance(values, list) or not all(type(v) in (int, float) for v in values):
        raise WireError(f"'{key}' must be an array of numbers")
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):  # e.g. 1e999
        raise WireError(f"'{key}' has a non-finite value")
    return out


# ----------------------------------------------------------------------- hand
@dataclasses.dataclass(frozen=True)
class HandRequest:
    """One decoded request line of the hand server.

    Attributes:
        name: one of `HAND_REQUEST_NAMES`, lower case.
        values: None (a query or an action), or the `dof` values converted to SI:
            rad for ``p``, rad/s for ``v``, rad/s^2 for ``a``.
    """

    name: str
    values: tuple[float, ...] | None = None


def decode_hand_request(line: bytes, dof: int) -> HandRequest:
    """The request in one line (without or with its line end) for a hand of `dof` joints.

    Raises:
        WireError: not ASCII, an unknown name, values on a request that takes none,
            a value that is not a finite decimal number, not `dof` values, or a
            ``v``/``a`` value that is not > 0.
    """
    try:
        text = line.decode("ascii").strip()
    except UnicodeDecodeError as exc:
        raise WireError("not ASCII") from exc
    name, has_values, rest = text.partition("=")
    name = name.strip().lower()
    if name not in HAND_REQUEST_NAMES:
        raise WireError(f"unknown command '{name}'" if name else "empty command")
    if not has_values:
        return HandRequest(name)
    if name not in HAND_VALUE_REQUESTS:
        raise WireError(f"'{name}' takes no values")
    fields = [field.strip() for field in rest.split(",")]
    if not all(_NUMBER.fullmatch(field) for field in fields):
        raise WireError(f"bad number in '{text}'")
    degrees = [float(field) for field in fields]
    if not all(math.isfinite(v) for v in degrees):
        raise WireError(f"non-finite value in '{text}'")
    if len(degrees) != dof:
        raise WireError(f"'{name}' needs {dof} values, got {len(degrees)}")
    if name in ("v", "a") and any(v <= 0.0 for v in degrees):
        raise WireError(f"'{name}' values must be > 0")
    return HandRequest(name, tuple(math.radians(v) for v in degrees))


def hand_reply_values(name: str, values: Iterable[float]) -> bytes:
    """``NAME=v0,...`` with `values` (rad, rad/s or rad/s^2) in degrees, fixed point."""
    return _reply(name, ",".join(f"{math.degrees(v):.{HAND_DECIMALS}f}" for v in values))


def hand_reply_text(name: str, text: str = "") -> bytes:
    """``NAME=text``, or ``NAME`` alone when `text` is empty (``STOP``)."""
    return _reply(name, text)


def hand_reply_duration(duration_s: float) -> bytes:
    """The reply to ``m``: ``M=<duration of the move, s>``."""
    return _reply("m", f"{duration_s:.{DURATION_DECIMALS}f}")


def hand_reply_error(reason: str) -> bytes:
    """``ERR=<reason>``; the reason is one line of text for people, not for parsing."""
    reason = " ".join(reason.split()) or "error"
    return _reply("err", reason.encode("ascii", errors="replace").decode("ascii"))


def _reply(name: str, payload: str) -> bytes:
    return (f"{name.upper()}={payload}\n" if payload else f"{name.upper()}\n").encode("ascii")
