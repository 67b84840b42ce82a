"""RealtimeLoop timing and its scheduling fallback; the node in-process (private context)."""

from __future__ import annotations

import json
import os
import time

import pytest

from sarathi_sim import realtime
from sarathi_sim.ports import free_udp_ports
from sarathi_sim.realtime import RealtimeLoop
from sim_testing import TEST_URDF


def test_loop_keeps_its_period_and_sleeps_every_cycle():
    cycles, waits = [], []

    def wait(timeout_s: float) -> None:
        waits.append(timeout_s)
        time.sleep(timeout_s)

    loop = RealtimeLoop(0.002, lambda: cycles.append(time.perf_counter()), wait=wait, priority=0)
    loop.start()
    time.sleep(1.0)
    loop.stop()
    assert not loop.running and loop.error is None
    # about 500 at 2 ms; a loaded machine can stall the thread for a few 100 ms (timing: bench/udp.py):
    # this checks that it runs and never runs ahead of its period, not how well it keeps it
    assert 20 <= len(cycles) <= 505
    assert len(waits) >= len(cycles) and min(waits) > 0.0
    stats = loop.stats()
    assert stats.cycles == len(cycles) - 1 and stats.period_s == 0.002
    assert 0.0 <= stats.error_p50_ms <= stats.error_max_ms  # how well it keeps it: bench/udp.py
    assert "period error p50" in stats.summary()


def test_a_refused_real_time_priority_says_how_to_allow_it(monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    granted, note = realtime.set_realtime_priority(50)
    assert not granted
    assert "ulimit -r 50" in note and "/etc/security/limits.conf" in note


def test_node_in_process_declares_parameters_and_serves_faults_and_timing():
    rclpy = pytest.importorskip("rclpy")
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    from sarathi_msgs.srv import InjectFault
    from sarathi_sim.node import SimulatorNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID") or 0))
    node = None
    arm_port, hand_port = free_udp_ports(2)
    try:
        node = SimulatorNode(
            context=context,
            parameter_overrides=[
                Parameter("urdf", value=str(TEST_URDF)),
                Parameter("arm_port", value=arm_port),
                Parameter("hand_port", value=hand_port),
                Parameter("realtime", value=False),
            ],
        )
        assert node.get_fully_qualified_name() == "/sarathi_sim/simulator"
        descriptor = node.describe_parameter("cycle_s")
        assert descriptor.read_only and descriptor.floating_point_range[0].to_value == 0.012
        assert node.describe_parameter("loss_probability").description
        result = node.set_parameters([Parameter("loss_probability", value=2.0)])[0]
        assert not result.successful
        assert node.set_parameters([Parameter("encoder_noise_rad", value=1e-4)])[0].successful
        assert node.simulator.options.encoder_noise_rad == 1e-4 and node.simulator.arm.options.encoder_noise_rad == 1e-4
        answer = node._on_inject_fault(
            InjectFault.Request(fault="freeze_joint", target="a2", value=1.0), InjectFault.Response()
        )
        assert answer.success and "a2" in answer.message and node.simulator.physics.frozen == ("a2",)
        answer = node._on_inject_fault(
            InjectFault.Request(fault="freeze_joint", target="a9", value=1.0), InjectFault.Response()
        )
        assert not answer.success and "a9" in answer.message
        time.sleep(0.2)
        timing = json.loads(node._on_get_timing(Trigger.Request(), Trigger.Response()).message)
        assert timing["cycles"] > 10 and timing["scheduling"].startswith("not paced")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
