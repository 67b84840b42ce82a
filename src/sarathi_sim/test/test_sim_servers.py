"""Arm and hand servers over real UDP on loopback, stepped by the test (no real time)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sarathi_robot_kuka.protocol import ArmState, degrees_list_to_rad, hand_request, parse_hand_reply
from sarathi_sim.simulator import FaultError, Simulator, SimulatorOptions
from sim_testing import TEST_URDF, example_robot

TARGET = (0.4, -0.3, 0.5, 0.2, -0.6, 1.0)
VELOCITY = (1.0,) * 6


def exchange(sim, client, cycles, command=None, reply=True):
    """Run `cycles` cycles; answer each state with `command(state)` (default none). Returns the states."""
    states = []
    for _ in range(cycles):
        sim.cycle()
        state = client.state()
        if state is None:
            continue
        states.append(state)
        if reply:
            fields = command(state) if command else None
            if fields:
                client.command(ipoc=state.ipoc, **fields)
            else:
                client.command("none", state.ipoc)
    return states


def registered(sim, make_client, timeout_s=0.5):
    client = make_client(sim.arm.port, timeout_s)
    client.command("hello")
    return client


def test_hello_then_a_state_every_cycle_with_increasing_ipoc(make_sim, make_client):
    sim = make_sim()
    client = make_client(sim.arm.port, timeout_s=0.05)
    sim.cycle()
    assert client.state() is None  # nobody registered: nothing sent
    client.command("hello")
    states = exchange(sim, client, 20)
    assert len(states) == 20
    ipocs = [s.ipoc for s in states]
    assert ipocs == list(range(ipocs[0], ipocs[0] + 20))
    assert all(s.mode == "idle" and not s.moving and s.error == "" and s.late_cycles == 0 for s in states)
    assert len(states[0].position) == len(states[0].setpoint) == len(states[0].torque) == 6
    assert states[1].stamp_s - states[0].stamp_s == pytest.approx(0.004)


def test_ptp_moves_along_a_trapezoid_and_ends_at_rest_at_the_target(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    sent = []

    def ptp_once(state):
        if not sent:
            sent.append(state.ipoc)
            return dict(cmd="ptp", target=TARGET, velocity=VELOCITY, acceleration=(4.0,) * 6)
        return None

    states = exchange(sim, client, 500, ptp_once)
    moving = [s for s in states if s.moving]
    assert moving and moving[0].mode == "ptp"
    last = states[-1]
    assert last.mode == "idle" and not last.moving
    np.testing.assert_allclose(last.setpoint, TARGET, atol=1e-12)
    np.testing.assert_allclose(last.position, TARGET, atol=1e-3)
    setpoints = np.array([s.setpoint for s in states])
    speed = np.abs(np.diff(setpoints[:, 5])) / 0.004  # the joint with the longest way sets the pace
    assert speed.max() == pytest.approx(1.0, rel=1e-6)
    rising = np.flatnonzero(np.diff(speed) > 1e-9)
    falling = np.flatnonzero(np.diff(speed) < -1e-9)
    cruise = np.flatnonzero(np.isclose(speed, 1.0))
    assert rising.max() < cruise.min() <= cruise.max() <= falling.min()
    tracking = max(np.abs(np.subtract(s.position, s.setpoint)).max() for s in states)
    assert tracking < 3e-3


def test_malformed_datagrams_get_no_answer_are_counted_and_the_server_goes_on(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    exchange(sim, client, 3)
    rogue = make_client(sim.arm.port, timeout_s=0.05)
    for garbage in (
        b"\xff\xfe not json",
        b"[1, 2]",
        b'{"cmd": "fly"}',
        b'{"cmd": "ptp", "target": [1]}',
        b'{"cmd": "rsi", "correction": [NaN, 0, 0, 0, 0, 0]}',
    ):
        rogue.send(garbage)
    states = exchange(sim, client, 5)
    assert rogue.receive() is None
    assert sim.arm.malformed == 5
    assert len(states) == 5 and all(s.error == "" and s.late_cycles == 0 for s in states)
    first = []
    states = exchange(
        sim,
        client,
        400,
        lambda s: None if first or first.append(1) else dict(cmd="ptp", target=TARGET, velocity=VELOCITY),
    )
    np.testing.assert_allclose(states[-1].setpoint, TARGET)


def test_missing_replies_stop_the_arm_with_link_lost_until_reset(make_sim, make_client):
    sim = make_sim(max_late_cycles=5)
    client = registered(sim, make_client)
    exchange(sim, client, 3)
    silent = exchange(sim, client, 8, reply=False)
    assert [s.late_cycles for s in silent] == [0, 1, 2, 3, 4, 5, 6, 7]  # the first was answered above
    assert silent[5].error == "" and silent[6].error == "link_lost" and silent[6].mode == "error"
    assert sim.arm.profile.moving is False
    states = exchange(sim, client, 3)  # answering again: not late, still in error
    assert states[-1].late_cycles == 0 and states[-1].error == "link_lost"
    exchange(sim, client, 3, lambda s: dict(cmd="ptp", target=TARGET, velocity=VELOCITY))
    assert sim.arm.profile.target.tolist() != list(TARGET)  # ptp is refused while in error
    client.command("reset", states[-1].ipoc)
    states = exchange(sim, client, 2)
    assert states[-1].error == "" and states[-1].mode == "idle"
    start = []
    states = exchange(
        sim,
        client,
        400,
        lambda s: None if start or start.append(1) else dict(cmd="ptp", target=TARGET, velocity=VELOCITY),
    )
    np.testing.assert_allclose(states[-1].setpoint, TARGET)


def test_late_replies_count_as_missing(make_sim, make_client):
    sim = make_sim(max_late_cycles=10, delay_s=0.006)  # each reply arrives after the next cycle began
    client = registered(sim, make_client, timeout_s=0.02)
    states = exchange(sim, client, 30)
    assert states[-1].error == "link_lost"


def test_stop_and_rsi(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    exchange(sim, client, 1)
    exchange(sim, client, 1, lambda s: dict(cmd="ptp", target=TARGET, velocity=VELOCITY))
    states = exchange(sim, client, 60)
    states += exchange(sim, client, 1, lambda s: dict(cmd="stop"))
    states += exchange(sim, client, 200)
    assert states[-1].mode == "stopped" and not states[-1].moving
    assert abs(states[-1].setpoint[5] - TARGET[5]) > 0.1  # stopped on the way
    before = np.array(states[-1].setpoint)
    correction = (0.001, 0.0, 0.0, 0.0, 0.0, 1.0)  # the last one is far above vmax per cycle
    states = exchange(sim, client, 2, lambda s: dict(cmd="rsi", correction=correction))
    states += exchange(sim, client, 2)  # a reply to state k moves the set-point sent with state k+2
    assert states[1].mode == "rsi"
    moved = np.array(states[-1].setpoint) - before
    assert moved[0] == pytest.approx(0.002)
    a6_limit = sim.physics.velocity_limit[5] * 0.004
    assert moved[5] == pytest.approx(2 * a6_limit)


def test_loss_and_noise_are_seeded_and_reproducible(make_sim, make_client):
    def record(seed):
        sim = make_sim(seed=seed, loss_probability=0.3, encoder_noise_rad=1e-3, max_late_cycles=1000)
        client = make_client(sim.arm.port, timeout_s=0.005)
        for _ in range(10):
            client.command("hello")  # some hellos are lost too
        return [(s.ipoc, s.position) for s in exchange(sim, client, 60)]

    first, again, other = record(3), record(3), record(4)
    assert first == again
    assert first != other
    assert 20 < len(first) < 55  # about 30 % of the states lost
    noise = np.array([p for _, p in first]) - np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert 0.5e-3 < noise.std() < 2e-3


def test_ping_is_answered_at_once_with_the_last_state(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    exchange(sim, client, 2)
    pinger = make_client(sim.arm.port)
    pinger.send(b'{"cmd":"none"}')
    sim.poll()  # between cycles
    state = ArmState.decode(pinger.receive())
    assert state.ipoc == sim.arm.ipoc
    assert sim.arm.client == client.socket.getsockname()  # a ping does not steal the link


def test_faults_drop_freeze_push_payload_clear(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client, timeout_s=0.02)
    exchange(sim, client, 2)
    assert sim.inject_fault("drop_link", "arm", 1.0) == "arm link dropped"
    assert client.pending() == [] and exchange(sim, client, 3) == []
    sim.inject_fault("drop_link", "", 0.0)
    states = exchange(sim, client, 2)
    assert states and states[-1].late_cycles == 0

    base = sim.ground_truth.effort.copy()
    sim.inject_fault("attach_payload", value=3.0, vector=[0.0, 0.0, 0.05])
    exchange(sim, client, 50)
    assert abs(sim.ground_truth.effort[1] - base[1]) > 5.0

    sim.inject_fault("push", "link_6", vector=[0.0, 0.0, -150.0], duration_s=0.05)
    before = sim.ground_truth.position.copy()
    exchange(sim, client, 10)
    assert np.abs(sim.ground_truth.position - before).max() > 1e-3
    exchange(sim, client, 100)
    assert np.abs(sim.ground_truth.position - before).max() < 1e-4  # the push is over

    sim.inject_fault("freeze_joint", "a1", 1.0)
    states = exchange(sim, client, 150, lambda s: dict(cmd="ptp", target=TARGET, velocity=VELOCITY))
    assert states[-1].error == "joint_frozen" and states[-1].mode == "error"
    assert abs(sim.ground_truth.position[0]) < 1e-3

    assert "cleared" in sim.inject_fault("clear")
    assert sim.physics.frozen == () and sim.physics.payload[0] == 0.0
    for bad in [
        ("freeze_joint", "a9", 1.0),
        ("drop_link", "leg", 1.0),
        ("push", "link_6", 0.0, [1.0], 0.1),
        ("teleport", "", 0.0),
        ("delay_link", "arm", -1.0),
    ]:
        with pytest.raises(FaultError):
            sim.inject_fault(*bad)


def hand_ask(sim, client, request: bytes, cycles: int = 1) -> tuple[str, str]:
    client.send(request)
    for _ in range(cycles):
        sim.cycle()
    return parse_hand_reply(client.receive())


def test_hand_commands(make_sim, make_client):
    sim = make_sim()
    hand = make_client(sim.hand.port)
    targets = tuple(math.radians(v) for v in (30.0, -20.0, 10.0, 40.0, 5.0, 15.0, -25.0))
    name, payload = hand_ask(sim, hand, hand_request("p", targets))
    assert name == "P" and degrees_list_to_rad(payload) == pytest.approx(targets, abs=1e-6)
    name, payload = hand_ask(sim, hand, b"v\n")
    assert name == "V" and degrees_list_to_rad(payload) == pytest.approx(
        [math.radians(v) for v in (80, 100, 100, 100, 100, 100, 100)]
    )
    assert hand_ask(sim, hand, b"state\n") == ("STATE", "idle")
    name, payload = hand_ask(sim, hand, b"m\n")
    duration = float(payload)
    assert name == "M" and 0.3 < duration < 1.0
    assert hand_ask(sim, hand, b"state\n") == ("STATE", "moving")
    for _ in range(int(duration / 0.004) + 100):
        sim.cycle()
    assert hand_ask(sim, hand, b"state\n") == ("STATE", "idle")
    name, payload = hand_ask(sim, hand, b"pos\n")
    assert name == "POS" and degrees_list_to_rad(payload) == pytest.approx(targets, abs=2e-3)
    name, payload = hand_ask(sim, hand, b"vel\n")
    assert name == "VEL" and max(abs(v) for v in degrees_list_to_rad(payload)) < 1e-2
    assert hand_ask(sim, hand, b"stop\n") == ("STOP", "")
    for nonsense in (b"fly\n", b"p=1,2\n", b"v=0,1,1,1,1,1,1\n", b"m=3\n", b"p=a,b\n", b"\n"):
        name, payload = hand_ask(sim, hand, nonsense)
        assert name == "ERR" and payload, nonsense
    assert sim.hand.errors == 6
    assert sim.ground_truth.position[6] == pytest.approx(targets[0], abs=2e-3)  # the physics moved too


def test_hand_link_can_be_dropped(make_sim, make_client):
    sim = make_sim()
    hand = make_client(sim.hand.port, timeout_s=0.05)
    sim.inject_fault("drop_link", "hand", 1.0)
    hand.send(b"state\n")
    sim.cycle()
    assert hand.receive() is None
    sim.inject_fault("drop_link", "hand", 0.0)
    assert hand_ask(sim, hand, b"state\n") == ("STATE", "idle")


def test_a_robot_without_hand_gets_every_joint_on_the_arm_and_no_hand_server(make_client):
    urdf = example_robot("ur_description/urdf/ur5_robot.urdf")
    with Simulator(SimulatorOptions(urdf=str(urdf), arm_port=0, hand_port=0)) as sim:
        assert sim.hand is None and len(sim.arm_joints) == 6
        client = make_client(sim.arm.port)
        client.command("hello")
        target = (0.3, -0.5, 0.4, -0.2, 0.3, 0.5)
        sent = []
        states = exchange(
            sim,
            client,
            400,
            lambda s: None if sent or sent.append(1) else dict(cmd="ptp", target=target, velocity=(1.0,) * 6),
        )
        assert states[-1].mode == "idle"
        np.testing.assert_allclose(states[-1].position, target, atol=1e-3)
        with pytest.raises(FaultError, match="no hand"):
            sim.inject_fault("drop_link", "hand", 1.0)


def test_test_urdf_is_found(make_sim):
    assert TEST_URDF.is_file()
    sim = make_sim()
    assert sim.has_hand and sim.arm_joints == ("a1", "a2", "a3", "a4", "a5", "a6")
