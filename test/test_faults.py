"""Faults: a component process that dies mid-motion is reported, its goal aborted with the reason, the robot
stopped, the process restarted by the lifecycle manager; no goal is taken until the fault is reset."""

from __future__ import annotations

import os
import pathlib
import signal
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from sarathi_msgs.action import MoveTo
from sarathi_msgs.msg import ErrorCode
from sarathi_sim.ports import free_udp_ports
from sarathi_system import children_of
from test_control import STREAM
from test_move_to import home, joint
from test_planning import BEHIND_CYLINDER, SCENE
from test_robot import recent_events, sim_config

pytestmark = pytest.mark.system


def component_pid(manager_pid: int, component: str) -> int:
    for pid in children_of(manager_pid):
        command = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        if b"sarathi_core.bringup.runner" in command and component.encode() in command:
            return pid
    raise AssertionError(f"no process runs {component}")


def test_a_component_that_dies_mid_motion_is_reported_restarted_and_its_goal_aborted(system, client):
    arm, hand = free_udp_ports(2)
    up = system(
        sim_config(
            arm,
            hand,
            components=f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n"
            "  trajectory_generator:\n  motion_controller:\n  command_processor:\n",
            name="faults-test",
        )
    )
    home(client)
    deadline = time.monotonic() + 20.0  # the planner has the robot's description (it may come late)
    while time.monotonic() < deadline:
        planned = client.send_goal(
            MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)], plan_only=True)
        )[1].result
        if planned.error_code.val == ErrorCode.SUCCESS:
            break
        time.sleep(0.5)
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    running = client.start_goal(
        MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)], velocity_scaling=0.3)
    )
    time.sleep(2.0)  # executing by now
    victim = component_pid(up.process.pid, "motion_controller")
    os.kill(victim, signal.SIGKILL)
    result = client.result(running, 30.0)
    assert result.error_code.val == ErrorCode.COMPONENT_CRASHED, result.error_code.message
    assert "motion controller" in result.error_code.message and result.error_code.hint
    time.sleep(1.5)
    assert max(abs(v) for v in truth[-1][1].velocity[:6]) < 1e-3  # the robot was stopped
    assert np.max(np.abs(np.array(truth[-1][1].position[:6]) - BEHIND_CYLINDER)) > 0.05
    assert recent_events(client, "component_crashed")

    # restarted by the lifecycle manager: a new process, active again
    deadline = time.monotonic() + 30.0
    status = ""
    while time.monotonic() < deadline:
        status = up.cli("status", "motion_controller").stdout
        if " active " in status:
            break
        time.sleep(0.5)
    assert " active " in status, status
    assert component_pid(up.process.pid, "motion_controller") != victim

    # the fault holds until it is reset; then the same goal works
    refused = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)]))[1]
    assert refused.result.error_code.val == ErrorCode.FAULT_ACTIVE and "reset" in refused.result.error_code.hint
    reset = up.cli("reset")
    assert reset.returncode == 0 and "cleared fault" in reset.stdout, reset.stdout + reset.stderr
    time.sleep(1.5)  # the cleared fault reaches the command processor
    done = client.send_goal(
        MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)]), timeout=120.0
    )[1].result
    assert done.error_code.val == ErrorCode.SUCCESS, f"{done.error_code.message} ({done.error_code.hint})"
    assert "restarted motion_controller" in up.stop()
