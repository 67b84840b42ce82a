"""A second, different robot through urdf_generic, and switching robots on a running system."""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ErrorCode
from sarathi_sim.ports import free_udp_ports
from sarathi_system import alive
from test_robot import HOME, joint_goal

pytestmark = pytest.mark.system

UR5 = next(
    pathlib.Path(sys.prefix).glob(
        "lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    )
)


def test_switching_the_robot_plugin_at_run_time_drives_a_ur5_with_nothing_restarted(system, client):
    kuka_arm, kuka_hand, ur5_arm = free_udp_ports(3)
    up = system(f"""
name: two-robots
processes:
  kuka_simulator:
    command: [python, -m, sarathi_sim.node, --ros-args, -r, __node:=kuka_sim,
              -p, arm_port:={kuka_arm}, -p, hand_port:={kuka_hand}, -p, max_late_cycles:=100]
  ur5_simulator:
    command: [python, -m, sarathi_sim.node, --ros-args, -r, __node:=ur5_sim,
              -p, arm_port:={ur5_arm}, -p, "urdf:={UR5}", -p, max_late_cycles:=100]
components:
  event_processor:
  robot:
    plugin: kuka_kr5_sdh
    parameters: {{host_port: {kuka_arm}, kuka_kr5_sdh.hand_port: {kuka_hand}, urdf_generic.urdf: "{UR5}",
                 velocity_scaling: 0.6}}
""")
    assert "2/2 components active" in up.output, up.output
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
    assert len(response.result.final_state.position) == 13

    assert up.cli("param", "set", "robot", "host_port", str(ur5_arm)).returncode == 0
    switched = up.cli("param", "set", "robot", "plugin", "urdf_generic")
    assert switched.returncode == 0, switched.stderr
    status = up.cli("status", "robot").stdout
    assert "urdf_generic" in status and " active " in status and "idle" in status, status
    for name, expected in (("robot_dof", "6"), ("gripper_dof", "0")):
        got = up.cli("param", "get", "robot", name)
        assert got.stdout.strip() == expected, got.stderr

    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    descriptions = client.record(String, "/robot_description", latched)
    states = client.record(JointState, "/joint_states", 2000)
    target = [0.5, -1.0, 1.2, -0.4, 0.6, 0.3]
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(target))
    result = response.result
    assert result.error_code.val == ErrorCode.SUCCESS, result.error_code.message
    assert np.allclose(result.final_state.position, target, atol=0.002)
    assert "shoulder_pan_joint" in states[-1][1].name and len(states[-1][1].name) == 6
    assert descriptions and 'name="ur5"' in descriptions[-1][1].data

    # nothing was restarted: every process of the system is the one that started
    assert all(alive(pid) for pid in up.children), "a process died or was restarted"
