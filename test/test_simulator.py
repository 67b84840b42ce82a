"""System test of the simulator node: ``python -m sarathi_sim.node`` in a subprocess, driven over UDP and ROS."""

from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_msgs.srv import InjectFault
from sarathi_robot_kuka.protocol import ArmCommand, ArmState, degrees_list_to_rad, hand_request, parse_hand_reply
from sarathi_sim.ports import free_udp_ports

pytestmark = pytest.mark.system

ROOT = pathlib.Path(__file__).resolve().parents[1]
TEST_URDF = ROOT / "src" / "sarathi_sim" / "test" / "data" / "kr5_sdh_test.urdf"
ARM_TARGET = (0.3, -0.4, 0.5, 0.2, -0.5, 0.8)
HAND_TARGET_DEG = (20.0, -15.0, 10.0, 30.0, 5.0, 10.0, -20.0)


def domain_id() -> int:
    return int(os.environ.get("ROS_DOMAIN_ID") or 100 + os.getpid() % 100)


@pytest.fixture
def simulator(tmp_path):
    """The node in a subprocess on free ports; stopped by its PID (SIGTERM, then SIGKILL) whatever happens."""
    arm_port, hand_port = free_udp_ports(2)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id()), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    log = open(tmp_path / "simulator.log", "w+")
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sarathi_sim.node",
            "--ros-args",
            "-p",
            f"urdf:={TEST_URDF}",
            "-p",
            f"arm_port:={arm_port}",
            "-p",
            f"hand_port:={hand_port}",
            "-p",
            "timing_log_period_s:=1.0",
            "-p",
            "max_late_cycles:=1000",
        ],  # this client is not real-time: a busy machine must not lose the link
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
    )
    handle = {"process": process, "arm_port": arm_port, "hand_port": hand_port, "log": log}
    try:
        yield handle
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGTERM)
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                process.wait()
        log.close()


def output(handle) -> str:
    handle["log"].flush()
    handle["log"].seek(0)
    return handle["log"].read()


@pytest.fixture
def ros():
    """A private rclpy context on the test's domain, spun on a thread."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id())
    node = rclpy.create_node("test_simulator", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        thread.join(5)


def call(node, client, request, timeout_s: float = 10.0):
    assert client.wait_for_service(timeout_sec=timeout_s), f"no service {client.srv_name}"
    future = client.call_async(request)
    deadline = time.monotonic() + timeout_s
    while not future.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert future.done(), f"{client.srv_name} did not answer"
    return future.result()


def test_simulator_node_moves_arm_and_hand_and_publishes_ground_truth(simulator, ros):
    arm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    hand = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        arm.bind(("127.0.0.1", 0))
        hand.bind(("127.0.0.1", 0))
        arm.settimeout(0.2)
        hand.settimeout(2.0)
        arm_server, hand_server = ("127.0.0.1", simulator["arm_port"]), ("127.0.0.1", simulator["hand_port"])
        truth: list[JointState] = []
        ros.create_subscription(JointState, "/sarathi_sim/ground_truth", truth.append, 10)

        # the node starts: hello until the first state
        deadline = time.monotonic() + 30.0
        state = None
        while state is None:
            assert simulator["process"].poll() is None, output(simulator)
            assert time.monotonic() < deadline, f"no arm state:\n{output(simulator)}"
            arm.sendto(ArmCommand("hello").encode(), arm_server)
            try:
                state = ArmState.decode(arm.recv(65536))
            except TimeoutError:
                pass
        assert state.mode == "idle" and len(state.position) == 6

        # hand: set targets, move (answered with the duration)
        targets = tuple(math.radians(v) for v in HAND_TARGET_DEG)
        hand.sendto(hand_request("p", targets), hand_server)
        assert parse_hand_reply(hand.recv(1024))[0] == "P"
        hand.sendto(b"m\n", hand_server)
        name, payload = parse_hand_reply(hand.recv(1024))
        assert name == "M" and float(payload) > 0.0
        hand_done = time.monotonic() + float(payload)

        # arm: answer every state, one ptp, until at rest at the target
        ipocs, sent_ptp, last = [], False, state
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            try:
                last = ArmState.decode(arm.recv(65536))
            except TimeoutError:
                continue
            ipocs.append(last.ipoc)
            command = ArmCommand("none", last.ipoc)
            if not sent_ptp:
                command = ArmCommand("ptp", last.ipoc, ARM_TARGET, (1.0,) * 6)
                sent_ptp = True
            arm.sendto(command.encode(), arm_server)
            if len(ipocs) > 50 and last.mode == "idle" and not last.moving:
                break
        assert last.error == "" and last.mode == "idle", last
        assert max(abs(a - b) for a, b in zip(last.position, ARM_TARGET)) < 2e-3
        assert all(b > a for a, b in zip(ipocs, ipocs[1:]))

        time.sleep(max(0.0, hand_done - time.monotonic()) + 0.2)
        hand.sendto(b"pos\n", hand_server)
        name, payload = parse_hand_reply(hand.recv(1024))
        assert name == "POS"
        assert max(abs(a - b) for a, b in zip(degrees_list_to_rad(payload), targets)) < 3e-3

        # ground truth over ROS agrees
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and not truth:
            time.sleep(0.05)
        time.sleep(0.1)
        assert truth, "no ground truth published"
        message = truth[-1]
        assert len(message.name) == len(message.position) == len(message.velocity) == len(message.effort) == 13
        position = dict(zip(message.name, message.position))
        assert position["a3"] == pytest.approx(ARM_TARGET[2], abs=2e-3)
        assert position["sdh_knuckle"] == pytest.approx(targets[0], abs=3e-3)

        # services
        faults = ros.create_client(InjectFault, "/sarathi_sim/inject_fault")
        answer = call(ros, faults, InjectFault.Request(fault="attach_payload", value=1.0, vector=[0.0, 0.0, 0.1]))
        assert answer.success, answer.message
        answer = call(ros, faults, InjectFault.Request(fault="levitate"))
        assert not answer.success and "unknown fault" in answer.message
        timing = call(ros, ros.create_client(Trigger, "/sarathi_sim/simulator/get_timing"), Trigger.Request())
        stats = json.loads(timing.message)
        assert timing.success and stats["cycles"] > 100 and stats["period_s"] == 0.004
    finally:
        arm.close()
        hand.close()

    # SIGTERM stops it cleanly and frees its ports
    process = simulator["process"]
    os.kill(process.pid, signal.SIGTERM)
    assert process.wait(timeout=10) == 0, output(simulator)
    text = output(simulator)
    assert "period error" in text and "Traceback" not in text, text
    for port in (simulator["arm_port"], simulator["hand_port"]):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", port))
        probe.close()
