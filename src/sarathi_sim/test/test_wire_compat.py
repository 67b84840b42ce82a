"""The robot's client codec against the simulator's server codec, and both against the protocol document.

`sarathi_robot_kuka.protocol` (the client side: it encodes commands and hand
requests, decodes states and hand replies) and `sarathi_sim.wire` (the server
side) are separate implementations of ``docs/robots/kuka-protocol.md``. Here every
message kind goes from one to the other, in both directions, with ordinary and
edge values, and every fenced example of the document is decoded by both.

What is compared:

- states and hand replies: both codecs can encode them, and the document fixes
  their form (state keys in order, compact JSON, each number rounded and written
  as Python's shortest repr; hand values in degrees with 6 decimals), so the
  bytes must be equal;
- commands and hand requests: only the client encodes them (the server has no
  encoder), so the decoded values are compared, bit for bit (``float.hex``, which
  tells -0.0 from 0.0). A server must accept any key order or number form; the
  document's examples are the client's own form, so the client re-encodes them
  to the same bytes;
- ``ERR`` reasons are free text in the protocol; only the document's examples pin
  the simulator's wording.

The server is stricter than the robot package's decoders, which no client uses on
the wire (`STRICTER_*` lists where, and checks it stays so).
"""

from __future__ import annotations

import ast
import math
import pathlib
import re

import pytest

from sarathi_robot_kuka import protocol as robot
from sarathi_sim import wire as sim

DOF = 6
HAND_DOF = 7
DOC = pathlib.Path(__file__).resolve().parents[3] / "docs" / "robots" / "kuka-protocol.md"
PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "sarathi_sim"

#: Joint vectors, rad (or rad/s, N m): ordinary, zero and signed zero, negative, large, tiny, many digits.
VECTORS = {
    "home": (0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0),
    "ordinary": (0.4, -0.3, 0.5, 0.2, -0.6, 1.0),
    "zeros": (0.0,) * DOF,
    "signed_zeros": (-0.0, 0.0, -0.0, 0.0, -0.0, 0.0),
    "negative": (-1e-3, -2.5, -3.141592653589793, -170.0, -1e-12, -7.0),
    "large": (1e6, -1e9, 123456789.123456789, 1e15, -9.87654321e20, 1e300),
    "tiny": (5e-324, 1e-300, -2.2250738585072014e-308, 1e-10, -4.9e-10, 5e-10),
    "many_digits": (1 / 3, -2 / 3, math.e, math.sqrt(2), 0.1 + 0.2, 1.0000000000000002),
    "rounding_halves": (0.0000000005, -0.0000000015, 2.0000000025, 1.23456789049, -0.9999999995, 0.5),
}
POSITIVE = {name: tuple(abs(v) or 1e-9 for v in values) for name, values in VECTORS.items()}
IPOCS = (0, 1, 1234, 2**31 - 1, 2**31, 2**53 + 1, 2**63 - 1, 2**70)

#: Hand vectors, rad: ordinary, zero, negative, large, many digits, and values at the edge of 1e-6 deg.
HAND_VECTORS = {
    "targets": tuple(math.radians(v) for v in (30.0, -20.0, 10.0, 40.0, 5.0, 15.0, -25.0)),
    "zeros": (0.0,) * HAND_DOF,
    "signed_zeros": (-0.0, 0.0, -0.0, 0.0, -0.0, 0.0, -0.0),
    "negative": tuple(-math.radians(v) for v in (0.000001, 1.0, 45.5, 90.0, 179.999999, 360.0, 1e-9)),
    "large": (1e4, -1e6, math.radians(1e9), 123.456, -98765.4321, 2 * math.pi * 1000, 1e12),
    "many_digits": (1 / 3, -2 / 3, math.e, math.sqrt(2), 0.1 + 0.2, math.pi, -math.pi / 7),
    "below_resolution": (1e-9, -1e-9, math.radians(4.9e-7), math.radians(-5.1e-7), 1e-300, -5e-324, 0.0),
}


def bits(values) -> tuple[str, ...]:
    """Exact identity of floats (-0.0 differs from 0.0)."""
    return tuple(float(v).hex() for v in values)


def same_command(client: robot.ArmCommand, server: sim.ArmCommand) -> None:
    assert (server.cmd, server.ipoc) == (client.cmd, client.ipoc)
    assert type(server.ipoc) is int
    assert bits(server.target_rad) == bits(client.target)
    assert bits(server.velocity_rad_s) == bits(client.velocity)
    assert bits(server.acceleration_rad_s2) == bits(client.acceleration)
    assert bits(server.correction_rad) == bits(client.correction)


def commands():
    """Every command kind with every vector set and a spread of ipocs."""
    for i, (name, values) in enumerate(VECTORS.items()):
        ipoc = IPOCS[i % len(IPOCS)]
        positive = POSITIVE[name]
        yield robot.ArmCommand("hello")
        yield robot.ArmCommand("none", ipoc)
        yield robot.ArmCommand("ptp", ipoc, target=values, velocity=positive)
        yield robot.ArmCommand("ptp", ipoc, target=values, velocity=positive, acceleration=positive[::-1])
        yield robot.ArmCommand("rsi", ipoc, correction=values)
        yield robot.ArmCommand("stream", ipoc, target=values)
        yield robot.ArmCommand("stop", ipoc)
        yield robot.ArmCommand("reset", ipoc)
    for ipoc in IPOCS:
        yield robot.ArmCommand("none", ipoc)


def states():
    modes = sim.ARM_MODES
    errors = ("", "link_lost", "following_error", "joint_frozen")
    stamps = (0.0, 0.004, 4.936, 1e-7, 5e-7, 123456.7890125, 86400.0 * 365, 1e15)
    for i, (name, values) in enumerate(VECTORS.items()):
        other = VECTORS["many_digits"] if name != "many_digits" else VECTORS["negative"]
        yield dict(
            ipoc=IPOCS[i % len(IPOCS)] or 1,
            stamp_s=stamps[i % len(stamps)],
            mode=modes[i % len(modes)],
            position=values,
            setpoint=other,
            moving=bool(i % 2),
            late_cycles=i * 7,
            error=errors[i % len(errors)],
            torque=values[::-1],
        )
    yield dict(
        ipoc=1, stamp_s=0.0, mode="idle", position=(), setpoint=(), moving=False, late_cycles=0, error="", torque=()
    )  # a robot without joints: empty vectors


def sim_state(fields: dict) -> sim.ArmState:
    return sim.ArmState(
        fields["ipoc"],
        fields["stamp_s"],
        fields["mode"],
        fields["position"],
        fields["setpoint"],
        fields["moving"],
        fields["late_cycles"],
        fields["error"],
        fields["torque"],
    )


def same_state(client: robot.ArmState, fields: dict) -> None:
    """The client's decoded state against the values the server was given, rounded as documented."""
    assert (client.ipoc, client.mode, client.moving, client.late_cycles, client.error) == (
        fields["ipoc"],
        fields["mode"],
        fields["moving"],
        fields["late_cycles"],
        fields["error"],
    )
    assert bits([client.stamp_s]) == bits([round(fields["stamp_s"], 6)])
    assert bits(client.position) == bits(round(v, 9) for v in fields["position"])
    assert bits(client.setpoint) == bits(round(v, 9) for v in fields["setpoint"])
    assert bits(client.torque) == bits(round(v, 6) for v in fields["torque"])


# ------------------------------------------------------------------ arm, both ways
@pytest.mark.parametrize("command", list(commands()), ids=lambda c: f"{c.cmd}-{c.ipoc}")
def test_every_client_command_decodes_to_the_same_values_on_the_server(command):
    data = command.encode()
    same_command(command, sim.decode_arm_command(data, DOF))
    same_command(robot.ArmCommand.decode(data, DOF), sim.decode_arm_command(data, DOF))


@pytest.mark.parametrize("fields", list(states()), ids=lambda f: f"{f['mode']}-{f['ipoc']}")
def test_every_server_state_is_the_clients_bytes_and_decodes_to_the_rounded_values(fields):
    data = sim.encode_arm_state(sim_state(fields))
    assert data == robot.ArmState(**fields).encode()
    same_state(robot.ArmState.decode(data), fields)


def test_a_command_in_another_key_order_spacing_and_number_form_means_the_same():
    """Formatting a server must accept although Sarathi's client never writes it."""
    plain = robot.ArmCommand(
        "ptp", 42, target=(1.0, 0.0, -2.0, 0.5, 3.0, -0.25), velocity=(1.0,) * DOF, acceleration=(2.0,) * DOF
    )
    variants = (
        b'{"velocity":[1,1,1,1,1,1],"target":[1,0,-2,0.5,3,-0.25],"acceleration":[2,2,2,2,2,2],"ipoc":42,"cmd":"ptp"}',
        b' { "cmd" : "ptp" , "ipoc" : 42 , "target" : [ 1e0, -0.0e5, -2.000, 5E-1, 0.3e1, -25e-2 ] ,\n'
        b'"velocity": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0], "acceleration": [2, 2, 2, 2, 2, 2], "extra": {"x": 1}} ',
    )
    for data in variants:
        decoded = sim.decode_arm_command(data, DOF)
        assert decoded.target_rad == plain.target and decoded.velocity_rad_s == plain.velocity
        assert decoded.acceleration_rad_s2 == plain.acceleration and decoded.ipoc == 42
        robot_decoded = robot.ArmCommand.decode(data, DOF)
        assert (robot_decoded.target, robot_decoded.acceleration) == (plain.target, plain.acceleration)
    missing_ipoc = sim.decode_arm_command(b'{"cmd":"none"}', DOF)
    assert missing_ipoc.ipoc == 0 and missing_ipoc.is_ping
    assert (
        sim.decode_arm_command(
            b'{"cmd":"ptp","ipoc":3,"target":[0,0,0,0,0,0],"velocity":[1,1,1,1,1,1],"acceleration":[]}', DOF
        ).acceleration_rad_s2
        == ()
    )


REJECTED_BY_BOTH = (
    b"",
    b"\xff\xfe not json",
    b"[1, 2]",
    b'"ptp"',
    b"null",
    b'{"ipoc":1}',
    b'{"cmd":"fly"}',
    b'{"cmd":"PTP"}',
    b'{"cmd":"ptp","ipoc":7,"target":[1.0],"velocity":[1.0]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0],"velocity":[1,1,1,1,1,0]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0],"velocity":[1,1,1,1,1,-1]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0],"velocity":[1,1,1,1,1,1],"acceleration":[1,1]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0],"velocity":[1,1,1,1,1,1],"acceleration":[1,1,1,1,1,0]}',
    b'{"cmd":"ptp","ipoc":7,"target":[0,0,0,0,0,0,0],"velocity":[1,1,1,1,1,1]}',
    b'{"cmd":"rsi","ipoc":8,"correction":[NaN,0,0,0,0,0]}',
    b'{"cmd":"rsi","ipoc":8,"correction":[Infinity,0,0,0,0,0]}',
    b'{"cmd":"rsi","ipoc":8,"correction":[1e999,0,0,0,0,0]}',
    b'{"cmd":"rsi","ipoc":8}',
    b'{"cmd":"stream","ipoc":9,"target":[0,0,0,0,0]}',
    b'{"cmd":"stream","ipoc":9,"target":[0,0,0,0,0,"x"]}',
    b'{"cmd":"stream","ipoc":9,"target":[0,0,0,0,0,null]}',
    b'{"cmd":"stream","ipoc":"nine","target":[0,0,0,0,0,0]}',
    b'{"cmd":"none","ipoc":[1]}',
    b'{"cmd":"stop","ipoc":1,"target":7}',
)
#: Accepted by the robot package's decoder, refused by the server: types the document does not allow.
STRICTER_ARM = (
    b'{"cmd":"none","ipoc":"5"}',  # ipoc: an integer, not a string
    b'{"cmd":"none","ipoc":1.5}',
    b'{"cmd":"none","ipoc":5.0}',
    b'{"cmd":"none","ipoc":-1}',  # ipoc >= 0
    b'{"cmd":"none","ipoc":true}',
    b'{"cmd":"stream","ipoc":9,"target":[true,false,0,0,0,0]}',  # vectors: numbers, not booleans
    b'{"cmd":"stream","ipoc":9,"target":["1","2","3","4","5","6"]}',
    b'{"cmd":"none","ipoc":2,"target":{}}',  # vectors: arrays
)


@pytest.mark.parametrize("data", REJECTED_BY_BOTH)
def test_malformed_commands_are_refused_by_both(data):
    with pytest.raises(robot.ProtocolError):
        robot.ArmCommand.decode(data, DOF)
    with pytest.raises(sim.WireError):
        sim.decode_arm_command(data, DOF)


@pytest.mark.parametrize("data", STRICTER_ARM)
def test_the_server_refuses_what_the_document_does_not_allow_though_the_robot_decoder_takes_it(data):
    robot.ArmCommand.decode(data, DOF)
    with pytest.raises(sim.WireError):
        sim.decode_arm_command(data, DOF)


def test_ping_is_a_none_without_ipoc_and_nothing_else():
    assert sim.decode_arm_command(robot.ArmCommand("none").encode(), DOF).is_ping
    assert sim.might_be_ping(robot.ArmCommand("none").encode())
    for command in (
        robot.ArmCommand("none", 1),
        robot.ArmCommand("hello"),
        robot.ArmCommand("reset"),
        robot.ArmCommand("stop"),
    ):
        assert not sim.decode_arm_command(command.encode(), DOF).is_ping


# ----------------------------------------------------------------- hand, both ways
def hand_requests():
    for values in HAND_VECTORS.values():
        yield "p", values
        yield "v", tuple(abs(v) or 1e-3 for v in values)
        yield "a", tuple(abs(v) or 1e-3 for v in values)
    for name in sim.HAND_REQUEST_NAMES:
        yield name, None


def within_wire_resolution(sent_rad: float, received_rad: float) -> bool:
    """Sent as degrees with 6 decimals: off by at most half of 1e-6 deg (plus float rounding)."""
    sent_deg = math.degrees(sent_rad)
    return abs(math.degrees(received_rad) - sent_deg) <= 0.5e-6 * (1 + 1e-9) + abs(sent_deg) * 1e-15


def positive_on_the_wire(name: str, values) -> bool:
    """v and a values must be > 0 as written (6 decimals of degrees)."""
    return name not in ("v", "a") or values is None or all(float(f"{math.degrees(v):.6f}") > 0.0 for v in values)


@pytest.mark.parametrize("name,values", list(hand_requests()), ids=lambda x: x if isinstance(x, str) else "")
def test_every_hand_request_decodes_to_the_same_radians_on_the_server(name, values):
    line = robot.hand_request(name, values)
    client_name, client_values = robot.parse_hand_request(line)
    if not positive_on_the_wire(name, values):
        with pytest.raises(sim.WireError, match="> 0"):
            sim.decode_hand_request(line, HAND_DOF)
        return
    request = sim.decode_hand_request(line, HAND_DOF)
    assert request.name == client_name == name
    if values is None:
        assert request.values is None and client_values is None
        return
    assert bits(request.values) == bits(client_values)
    assert all(map(within_wire_resolution, values, request.values))


@pytest.mark.parametrize(
    "line", [b"POS\n", b"  pos  \r\n", b"Pos", b"p = 1, -2 ,3.5,+4,5e1,.5,6.\n", b"P=-0,0,0,0,0,0,0", b"state\n\n"]
)
def test_case_spacing_and_line_ends_mean_the_same_to_both(line):
    client_name, client_values = robot.parse_hand_request(line)
    request = sim.decode_hand_request(line, HAND_DOF)
    assert request.name == client_name
    assert (request.values is None and client_values is None) or bits(request.values) == bits(client_values)


@pytest.mark.parametrize(
    "name,values", [(name, values) for name in ("p", "v", "a", "pos", "vel") for values in HAND_VECTORS.values()]
)
def test_every_hand_value_reply_is_the_clients_bytes_and_reads_back_in_radians(name, values):
    data = sim.hand_reply_values(name, values)
    assert data == robot.hand_reply(name, values)
    assert data.endswith(b"\n") and data.count(b"\n") == 1 and data.isascii()
    reply_name, payload = robot.parse_hand_reply(data)
    assert reply_name == name.upper()
    assert all(re.fullmatch(r"-?\d+\.\d{6}", field) for field in payload.split(","))
    back = robot.degrees_list_to_rad(payload)
    assert len(back) == HAND_DOF
    assert all(map(within_wire_resolution, values, back))


def test_degrees_on_the_wire():
    assert robot.hand_request("p", [math.radians(30.0)] + [0.0] * 6) == b"p=30.000000" + b",0.000000" * 6 + b"\n"
    assert sim.hand_reply_values("pos", [math.pi, -math.pi / 2, -1e-12, 0.0, -0.0, 1.0, 2 * math.pi]) == (
        b"POS=180.000000,-90.000000,-0.000000,0.000000,-0.000000,57.295780,360.000000\n"
    )
    assert sim.decode_hand_request(b"p=180,-90,0,45,1e2,0.5,-0.000001", HAND_DOF).values == (
        math.pi,
        -math.pi / 2,
        0.0,
        math.pi / 4,
        math.radians(100.0),
        math.radians(0.5),
        math.radians(-1e-6),
    )


@pytest.mark.parametrize(
    "sim_reply,robot_reply",
    [
        (sim.hand_reply_text("state", "idle"), robot.hand_reply("state", "idle")),
        (sim.hand_reply_text("state", "moving"), robot.hand_reply("state", "moving")),
        (sim.hand_reply_text("stop"), robot.hand_reply("stop")),
        (sim.hand_reply_duration(0.5123), robot.hand_reply("m", "0.512")),
        (sim.hand_reply_duration(0.0), robot.hand_reply("m", "0.000")),
        (sim.hand_reply_duration(12345.6785), robot.hand_reply("m", f"{12345.6785:.3f}")),
        (sim.hand_reply_error("unknown command 'fly'"), robot.hand_reply("err", "unknown command 'fly'")),
        (sim.hand_reply_error("two\nlines"), robot.hand_reply("err", "two lines")),
    ],
)
def test_text_replies_are_the_clients_bytes(sim_reply, robot_reply):
    assert sim_reply == robot_reply
    assert robot.parse_hand_reply(sim_reply)[0] in ("STATE", "STOP", "M", "ERR")


HAND_REJECTED_BY_BOTH = (
    b"fly\n",
    b"\n",
    b"",
    b"=1,2\n",
    b"p=a,b,c,d,e,f,g\n",
    b"p=1,,2,3,4,5,6\n",
    b"p=\n",
    b"p=inf,0,0,0,0,0,0\n",
    b"p=nan,0,0,0,0,0,0\n",
    b"p=1e999,0,0,0,0,0,0\n",
    b"\xc3\xbc\n",
    b"posx\n",
)
#: The robot package's parser checks the syntax only; the server also checks what a request may carry.
STRICTER_HAND = (
    b"p=1,2\n",
    b"p=1,2,3,4,5,6,7,8\n",
    b"m=3\n",
    b"pos=1,2,3,4,5,6,7\n",
    b"state=1\n",
    b"v=0,1,1,1,1,1,1\n",
    b"a=1,1,1,1,1,1,-1\n",
    b"p=1_0,0,0,0,0,0,0\n",
    b"p=0x10,0,0,0,0,0,0\n",
)


@pytest.mark.parametrize("line", HAND_REJECTED_BY_BOTH)
def test_bad_hand_requests_are_refused_by_both(line):
    with pytest.raises(robot.ProtocolError):
        robot.parse_hand_request(line)
    with pytest.raises(sim.WireError):
        sim.decode_hand_request(line, HAND_DOF)


@pytest.mark.parametrize("line", STRICTER_HAND)
def test_the_server_refuses_what_a_request_may_not_carry(line):
    try:
        robot.parse_hand_request(line)
    except robot.ProtocolError:  # 0x10: not even the robot's float() takes it
        pass
    with pytest.raises(sim.WireError):
        sim.decode_hand_request(line, HAND_DOF)


# -------------------------------------------------------------- the document's examples
#: A marked example: ``<!-- wire: KIND [rejected] -->`` right before a json or text fence.
EXAMPLE = re.compile(
    r"<!-- wire: (?P<kind>[a-z-]+)(?P<rejected> rejected)? -->\n"
    r"```(?:json|text)\n(?P<body>.*?)```",
    re.DOTALL,
)


def doc_examples() -> list[tuple[str, bool, bytes]]:
    """(kind, rejected, datagram) of every marked fenced block: JSON without its line end, hand lines with."""
    examples = []
    for match in EXAMPLE.finditer(DOC.read_text(encoding="utf-8")):
        body = match["body"].encode("utf-8")
        if match["kind"].startswith("arm-"):
            body = body.removesuffix(b"\n")
        examples.append((match["kind"], bool(match["rejected"]), body))
    return examples


def test_the_document_shows_every_message_kind():
    examples = doc_examples()
    assert len(examples) == DOC.read_text(encoding="utf-8").count("<!-- wire:")  # none left unparsed
    commands = {
        robot.ArmCommand.decode(body).cmd for kind, rejected, body in examples if kind == "arm-command" and not rejected
    }
    assert commands == set(sim.ARM_COMMAND_NAMES)
    assert any(kind == "arm-state" for kind, _, _ in examples)
    assert any(kind == "arm-command" and rejected for kind, rejected, _ in examples)
    requests = {
        sim.decode_hand_request(body, HAND_DOF).name
        for kind, rejected, body in examples
        if kind == "hand-request" and not rejected
    }
    assert requests == set(sim.HAND_REQUEST_NAMES)
    replies = {robot.parse_hand_reply(body)[0] for kind, _, body in examples if kind == "hand-reply"}
    assert replies == {name.upper() for name in sim.HAND_REQUEST_NAMES} | {"ERR"}


def example_id(value) -> str:
    return value.decode(errors="replace")[:40] if isinstance(value, bytes) else str(value)


@pytest.mark.parametrize("kind,rejected,data", doc_examples(), ids=example_id)
def test_each_document_example_is_what_both_sides_read_and_write(kind, rejected, data):
    if kind == "arm-command" and rejected:
        with pytest.raises(robot.ProtocolError):
            robot.ArmCommand.decode(data, DOF)
        with pytest.raises(sim.WireError):
            sim.decode_arm_command(data, DOF)
    elif kind == "arm-command":
        client = robot.ArmCommand.decode(data, DOF)
        same_command(client, sim.decode_arm_command(data, DOF))
        assert client.encode() == data  # the client's own form
    elif kind == "arm-state":
        client = robot.ArmState.decode(data)
        server = sim.ArmState(
            client.ipoc,
            client.stamp_s,
            client.mode,
            client.position,
            client.setpoint,
            client.moving,
            client.late_cycles,
            client.error,
            client.torque,
        )
        assert sim.encode_arm_state(server) == data  # the server's own form
        assert client.mode in sim.ARM_MODES and len(client.position) == len(client.setpoint) == DOF
    elif kind == "hand-request" and rejected:
        with pytest.raises(sim.WireError):
            sim.decode_hand_request(data, HAND_DOF)
    elif kind == "hand-request":
        name, values = robot.parse_hand_request(data)
        request = sim.decode_hand_request(data, HAND_DOF)
        assert request.name == name
        assert (values is None and request.values is None) or bits(values) == bits(request.values)
        assert robot.hand_request(name, values) == data  # the client's own form
    else:
        assert kind == "hand-reply"
        name, payload = robot.parse_hand_reply(data)
        if name in ("P", "V", "A", "POS", "VEL"):
            assert sim.hand_reply_values(name, robot.degrees_list_to_rad(payload)) == data
        elif name == "M":
            assert sim.hand_reply_duration(float(payload)) == data
        elif name == "ERR":
            assert sim.hand_reply_error(payload) == data
        else:
            assert sim.hand_reply_text(name, payload) == data


def test_each_document_request_gets_the_documented_reply_shape():
    """Requests and replies alternate in the hand examples; a refused request's ERR is the server's text."""
    hand = [(kind, rejected, body) for kind, rejected, body in doc_examples() if kind.startswith("hand-")]
    assert [kind for kind, _, _ in hand] == ["hand-request", "hand-reply"] * (len(hand) // 2)
    for (_, rejected, request), (_, _, reply) in zip(hand[::2], hand[1::2]):
        if rejected:
            with pytest.raises(sim.WireError) as refused:
                sim.decode_hand_request(request, HAND_DOF)
            assert sim.hand_reply_error(str(refused.value)) == reply
        else:
            assert robot.parse_hand_reply(reply)[0] == sim.decode_hand_request(request, HAND_DOF).name.upper()


# ------------------------------------------------------------------ independence
def test_the_simulator_package_does_not_import_the_robot_package():
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                modules = [node.module or ""]
            else:
                continue
            assert not any(m.split(".")[0] == "sarathi_robot_kuka" for m in modules), f"{path}:{node.lineno}"
