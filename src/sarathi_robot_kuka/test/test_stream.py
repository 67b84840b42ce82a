"""STREAM commands: the ``stream`` arm command on the wire and on the link, the robot
plugins' `stream`, and the robot component's checks of a stream (`safety`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.interface import RobotPlugin
from sarathi_core.robot.safety import JointLimits, StreamEnded, StreamGuard, StreamOptions, check_stream
from sarathi_robot_kuka.links import ArmLink
from sarathi_robot_kuka.plugins import UdpArmRobot
from sarathi_robot_kuka.protocol import ArmCommand, ArmState, ProtocolError

JOINTS = ("a1", "a2", "a3")
LIMITS = JointLimits(JOINTS, np.full(3, -1.0), np.full(3, 1.0), np.array([2.0, 2.0, 4.0]), np.full(3, 8.0))
CYCLE = 0.004
HERE = np.array([0.1, 0.2, 0.3])


# ------------------------------------------------------------------ protocol
def test_a_stream_command_round_trips_and_needs_one_finite_target_per_joint():
    command = ArmCommand("stream", 17, target=(0.1, -0.2, 1e-9))
    decoded = ArmCommand.decode(command.encode(), dof=3)
    assert decoded == command and decoded.target == (0.1, -0.2, 1e-9)
    with pytest.raises(ProtocolError, match="3 values in 'target'"):
        ArmCommand.decode(ArmCommand("stream", 1, target=(0.1, 0.2)).encode(), dof=3)
    with pytest.raises(ProtocolError, match="non-finite"):
        ArmCommand.decode(b'{"cmd": "stream", "ipoc": 1, "target": [0.1, NaN, 0.3]}', dof=3)
    state = ArmState(5, 0.02, "stream", (0.0,) * 3, (0.0,) * 3, True, 0)
    assert ArmState.decode(state.encode()).mode == "stream"


# ---------------------------------------------------------------------- link
def replies(server, client, ipocs) -> list[ArmCommand]:
    out = []
    for ipoc in ipocs:
        server.sendto(ArmState(ipoc, ipoc * CYCLE, "idle", (0.0,) * 2, (0.0,) * 2, False, 0).encode(), client)
        out.append(ArmCommand.decode(server.recvfrom(4096)[0]))
    return out


def test_the_link_repeats_the_newest_stream_target_in_every_reply_until_the_next_command(server):
    link = ArmLink("127.0.0.1", server.getsockname()[1], dof=2, timeout_s=0.5, repeat_cycles=3)
    try:
        _, client = server.recvfrom(4096)
        link.stream(np.array([0.1, 0.2]))
        link.stream(np.array([0.3, 0.4]))  # newer before the next reply: only it goes out
        first = replies(server, client, range(1, 7))
        assert [(c.cmd, c.target) for c in first] == [("stream", (0.3, 0.4))] * 6
        assert [c.ipoc for c in first] == list(range(1, 7))
        link.stream(np.array([0.5, 0.6]))
        assert replies(server, client, [7])[0].target == (0.5, 0.6)
        link.stop()  # a stop replaces the stream, rides 3 replies
        assert [c.cmd for c in replies(server, client, range(8, 13))] == ["stop"] * 3 + ["none"] * 2
        with pytest.raises(ProtocolError, match="2 values"):
            link.stream(np.array([0.1]))
    finally:
        link.close()


def test_the_udp_plugins_stream_and_other_plugins_refuse_with_not_available(server):
    class Streaming(UdpArmRobot):
        pass

    robot = Streaming()
    robot._arm, robot._hand = ArmLink("127.0.0.1", server.getsockname()[1], dof=2, timeout_s=0.5), None
    try:
        _, client = server.recvfrom(4096)
        robot.stream(np.array([0.25, -0.25]))
        assert replies(server, client, [1])[0] == ArmCommand("stream", 1, target=(0.25, -0.25))
    finally:
        robot.deactivate()

    class Static(RobotPlugin):  # a robot without streaming keeps the default
        description = reading = link_error = goto_position = move_passive = stop = reset = None

    with pytest.raises(SarathiError) as caught:
        Static().stream(np.zeros(2))
    assert caught.value.code == ErrorCode.NOT_AVAILABLE and "cannot stream" in caught.value.message
    assert "PTP" in caught.value.hint


# -------------------------------------------------------------------- safety
def check(q=(0.11, 0.21, 0.3), v=(), a=(), names=(), reference=HERE, elapsed_s=CYCLE, options=None):
    return check_stream(list(names), list(q), list(v), list(a), LIMITS, reference, elapsed_s, options)


def test_a_good_stream_command_comes_back_in_the_robots_order():
    q, v, a = check(names=("a3", "a1", "a2"), q=(0.3, 0.11, 0.21), v=(-4.0, 0.5, -2.0), a=(8.0, -8.0, 0.0))
    assert np.allclose(q, [0.11, 0.21, 0.3]) and np.allclose(v, [0.5, -2.0, -4.0]) and np.allclose(a, [-8, 0, 8])
    q, v, a = check()
    assert v is None and a is None  # no feed-forward given


@pytest.mark.parametrize(
    "fields, code, text",
    [
        (dict(q=(1.2, 0.2, 0.3), reference=(1.0, 0.2, 0.3)), ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 1.2000"),
        (dict(v=(1.0, -2.5, 1.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "velocity of a2 = -2.5000"),
        (dict(a=(0.0, 0.0, 9.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "acceleration of a3"),
        (dict(q=(math.nan, 0.2, 0.3)), ErrorCode.INVALID_JOINT_VALUES, "not finite"),
        (dict(v=(0.0, math.inf, 0.0)), ErrorCode.INVALID_JOINT_VALUES, "not finite"),
        (dict(q=(0.1, 0.2)), ErrorCode.INVALID_JOINT_VALUES, "2 positions"),
        (dict(v=(0.0, 0.0)), ErrorCode.INVALID_JOINT_VALUES, "2 velocities"),
        (dict(names=("a1", "a2", "x")), ErrorCode.INVALID_JOINT_NAMES, "every active joint"),
        # 1.5 x 2 rad/s x 4 ms = 12 mrad; a2 moves 13
        (dict(q=(0.1, 0.213, 0.3)), ErrorCode.JOINT_LIMITS_VIOLATED, "step of a2 = 0.0130 rad"),
        (dict(q=(0.1, 0.2, 0.3), reference=(0.1, math.nan, 0.3)), ErrorCode.JOINT_LIMITS_VIOLATED, "step of a2"),
    ],
)
def test_a_bad_stream_command_is_refused_with_the_joint_and_the_limit(fields, code, text):
    with pytest.raises(SarathiError) as caught:
        check(**fields)
    assert caught.value.code == code and text in caught.value.message and caught.value.hint


def test_the_step_allowed_is_the_margin_times_the_velocity_limit_over_the_elapsed_time():
    allowed = 1.5 * 2.0 * CYCLE  # a1: 12 mrad per cycle
    check(q=(0.1 + 0.999 * allowed, 0.2, 0.3))
    with pytest.raises(SarathiError, match="step of a1"):
        check(q=(0.1 + 1.001 * allowed, 0.2, 0.3))
    check(q=(0.1 + 0.999 * allowed, 0.2, 0.3), elapsed_s=0.001)  # early: still one cycle's worth
    check(q=(0.1 + 2.99 * allowed, 0.2, 0.3), elapsed_s=3 * CYCLE)  # late: three cycles' worth
    with pytest.raises(SarathiError, match="step of a1"):
        check(q=(0.1 + 0.999 * allowed, 0.2, 0.3), options=StreamOptions(step_margin=1.0))


def smooth_stream(start: np.ndarray, steps: int, speed=(1.5, -1.5, 3.0)) -> np.ndarray:
    return start + np.outer(np.arange(1, steps + 1) * CYCLE, speed)


class Stream:
    """Feeds commands to a `StreamGuard` as the robot component does; the robot's set-point is `robot`."""

    def __init__(self) -> None:
        self.guard = StreamGuard()
        self.robot = HERE.copy()
        self.asked = 0

    def current(self) -> np.ndarray:
        self.asked += 1
        return self.robot

    def send(self, q, t, sequence):
        self.guard.admit(sequence, t)
        return self.guard.check([], list(q), [], [], t, LIMITS, self.current)[0]


def test_a_stream_is_judged_from_the_robot_then_from_its_own_last_set_point():
    stream = Stream()
    for k, q in enumerate(smooth_stream(HERE, 50)):
        np.testing.assert_array_equal(stream.send(q, 1.0 + k * CYCLE, k), q)
    assert stream.asked == 1 and stream.guard.running  # only the first was judged from the robot
    stream.robot = HERE + 1.0  # (the robot's set-point does not matter now)
    stream.send(smooth_stream(HERE, 51)[-1], 1.0 + 50 * CYCLE, 50)


def test_a_jump_ends_the_stream_until_a_new_one_begins_by_a_sequence_reset_or_a_pause():
    stream = Stream()
    qs = smooth_stream(HERE, 20)
    for k in range(10):
        stream.send(qs[k], k * CYCLE, k + 1)
    with pytest.raises(SarathiError) as caught:
        stream.send(qs[10] + [0.05, 0.0, 0.0], 10 * CYCLE, 11)  # 50 mrad in one cycle
    assert caught.value.code == ErrorCode.JOINT_LIMITS_VIOLATED and not stream.guard.running
    with pytest.raises(StreamEnded) as dropped:  # the rest of it: dropped, reported once
        stream.send(qs[11], 11 * CYCLE, 12)
    assert not dropped.value.announce and "refused" in dropped.value.message and dropped.value.hint
    with pytest.raises(StreamEnded):
        stream.send(qs[12], 12 * CYCLE, 13)
    stream.robot = qs[9]  # where the robot stopped
    np.testing.assert_array_equal(stream.send(qs[9], 13 * CYCLE, 0), qs[9])  # a new motion: sequence 0
    assert stream.guard.running and stream.asked == 2
    stream.guard.end("the robot was stopped")  # e.g. /sarathi/stop
    with pytest.raises(StreamEnded) as dropped:
        stream.send(qs[10], 14 * CYCLE, 1)
    assert dropped.value.announce and "stopped" in dropped.value.message
    with pytest.raises(StreamEnded) as dropped:
        stream.send(qs[10], 15 * CYCLE, 2)
    assert not dropped.value.announce
    late = 15 * CYCLE + StreamOptions().gap_s + 0.001  # a pause longer than gap_s: new stream
    np.testing.assert_array_equal(stream.send(qs[10], late, 3), qs[10])
    assert stream.asked == 3


def test_the_first_command_of_a_stream_may_move_one_cycle_from_the_robots_set_point():
    stream = Stream()
    with pytest.raises(SarathiError, match="step of a1"):
        stream.send(HERE + [0.02, 0.0, 0.0], 0.0, 1)  # 20 mrad > 12 mrad from the robot
    stream.send(HERE + [0.01, 0.0, 0.0], 1.0, 1)  # new stream after a pause: 10 mrad
    with pytest.raises(SarathiError, match="not finite"):  # NaN: refused, stream ended
        stream.send([math.nan, 0.2, 0.3], 1.004, 2)
    stream.guard.reset()
    stream.send(HERE, 1.008, 3)  # reset: a new stream at once
    stream.guard.forget()  # a PTP was sent: judge from the robot
    stream.robot = HERE + [0.5, 0.0, 0.0]
    with pytest.raises(SarathiError, match="step of a1"):
        stream.send(HERE + [0.001, 0.0, 0.0], 1.012, 4)
