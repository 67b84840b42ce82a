"""The UDP links against a scripted server socket in the test (no simulator)."""

import time

import numpy as np
import pytest

from sarathi_robot_kuka.links import ArmLink, HandLink
from sarathi_robot_kuka.protocol import ArmCommand, ArmState, ProtocolError, hand_reply, parse_hand_request


def state(ipoc, q=(0.0, 0.0), error=""):
    return ArmState(ipoc, ipoc * 0.004, "idle", tuple(q), tuple(q), False, 0, error).encode()


def test_arm_link_registers_answers_each_state_and_drops_stale_ones(server):
    link = ArmLink("127.0.0.1", server.getsockname()[1], dof=2, timeout_s=0.5)
    try:
        hello, client = server.recvfrom(4096)
        assert ArmCommand.decode(hello).cmd == "hello"
        server.sendto(state(10, (0.1, 0.2)), client)
        reply = ArmCommand.decode(server.recvfrom(4096)[0])
        assert reply.cmd == "none" and reply.ipoc == 10
        server.sendto(state(9, (9.0, 9.0)), client)  # reordered: older than the newest
        server.sendto(state(11, (0.3, 0.4)), client)
        assert ArmCommand.decode(server.recvfrom(4096)[0]).ipoc == 11
        assert link.state[0].position == (0.3, 0.4)
        assert link.stats.stale == 1 and link.error() == ""
    finally:
        link.close()


def test_a_motion_command_rides_on_several_replies_then_stops(server):
    link = ArmLink("127.0.0.1", server.getsockname()[1], dof=2, timeout_s=0.5, repeat_cycles=3)
    try:
        _, client = server.recvfrom(4096)
        link.ptp(np.array([1.0, -1.0]), np.array([0.5, 0.5]))
        commands = []
        for ipoc in range(1, 6):
            server.sendto(state(ipoc), client)
            commands.append(ArmCommand.decode(server.recvfrom(4096)[0]))
        assert [c.cmd for c in commands] == ["ptp", "ptp", "ptp", "none", "none"]
        assert commands[0].target == (1.0, -1.0) and [c.ipoc for c in commands] == [1, 2, 3, 4, 5]
        with pytest.raises(ProtocolError, match="2 values"):
            link.ptp(np.array([1.0]), np.array([0.5]))
    finally:
        link.close()


def test_a_silent_server_is_detected_and_a_server_error_reported(server):
    link = ArmLink("127.0.0.1", server.getsockname()[1], dof=2, timeout_s=0.05)
    try:
        _, client = server.recvfrom(4096)
        server.sendto(state(1), client)
        assert link.wait_alive(1.0)
        time.sleep(0.1)
        assert "silent" in link.error()
        server.sendto(state(2, error="link_lost"), client)
        deadline = time.monotonic() + 1.0
        while "link_lost" not in link.error() and time.monotonic() < deadline:
            time.sleep(0.005)
        assert "reports 'link_lost'" in link.error()
    finally:
        link.close()


def test_hand_link_polls_positions_and_sends_moves(server):
    link = HandLink("127.0.0.1", server.getsockname()[1], dof=7, poll_s=0.01)
    try:
        command, values = None, None
        while command != "pos":
            data, client = server.recvfrom(4096)
            command, values = parse_hand_request(data)
        server.sendto(hand_reply("pos", [0.1] * 7), client)
        deadline = time.monotonic() + 1.0
        while link.positions[0] is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert np.allclose(link.positions[0], 0.1)
        link.move(np.full(7, 0.5))
        seen = set()
        while not {"p", "m"} <= seen:
            command, values = parse_hand_request(server.recvfrom(4096)[0])
            seen.add(command)
            if command == "p":
                assert np.allclose(values, 0.5)
        with pytest.raises(ValueError):
            link.move(np.full(7, np.nan))
    finally:
        link.close()
