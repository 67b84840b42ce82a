"""The robot component on the simulator: UDP to the MuJoCo arm and hand servers."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ErrorCode, KeyPoint
from sarathi_msgs.srv import GetPosition, InjectFault, SolveFK
from sarathi_sim.ports import free_udp_ports

pytestmark = pytest.mark.system

HOME = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]


def sim_config(arm: int, hand: int, extra: str = "", components: str = "", name: str = "robot-test") -> str:
    """The simulator, the event processor and the robot on ports `arm`, `hand`; `extra`: more robot
    parameters (", key: value"); `components`: more components (YAML lines under components:)."""
    return f"""
name: {name}
processes:
  simulator:
    command: [python, -m, sarathi_sim.node, --ros-args, -p, arm_port:={arm}, -p, hand_port:={hand},
              -p, encoder_noise_rad:=0.00002, -p, seed:=7, -p, max_late_cycles:=100]
components:
  event_processor:
  robot:
    plugin: kuka_kr5_sdh
    parameters: {{host_port: {arm}, kuka_kr5_sdh.hand_port: {hand}{extra}}}
{components}"""


@pytest.fixture
def kuka(system):
    arm, hand = free_udp_ports(2)
    return system(sim_config(arm, hand, ", velocity_scaling: 0.5"))


def joint_goal(positions, names=(), scaling=0.0) -> GotoPosition.Goal:
    goal = GotoPosition.Goal()
    goal.target.type = KeyPoint.JOINT
    goal.target.joint_names = list(names)
    goal.target.positions = [float(v) for v in positions]
    goal.velocity_scaling = scaling
    goal.timeout = 30.0
    return goal


def test_goto_joint_and_cartesian_targets_arrive_with_trapezoidal_profiles(kuka, client):
    assert "2/2 components active" in kuka.output, kuka.output
    sensor = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
    states = client.record(JointState, "/joint_states", qos=sensor)
    truth = client.record(JointState, "/sarathi_sim/ground_truth")
    targets = [HOME, [0.5, -1.2, 1.8, 0.3, 0.8, -0.4], [-0.6, -1.8, 2.1, -0.5, 1.2, 0.9]]
    windows = []
    now = lambda: client.node.get_clock().now().nanoseconds * 1e-9  # noqa: E731
    for target in targets:
        began = now()
        accepted, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(target))
        windows.append((began, now()))
        result = response.result
        assert accepted and result.error_code.val == ErrorCode.SUCCESS, result.error_code.message
        assert result.final_position_error <= 0.002
        assert np.allclose(result.final_state.position[:6], target, atol=0.002)
    stamp = lambda s: s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec  # noqa: E731
    deadline = time.monotonic() + 10
    settle = 0.5  # s of rest after the goal, beyond the clocks' offset (up to 50 ms)
    while (not states or stamp(states[-1][1]) < windows[-1][1] + settle) and time.monotonic() < deadline:
        time.sleep(0.05)  # the recorder may lag behind 250 Hz
    assert np.allclose(truth[-1][1].position[:6], targets[-1], atol=0.003)  # ground truth agrees
    last = sorted((s for _, s in states if windows[-1][0] - 0.1 <= stamp(s) <= windows[-1][1] + settle), key=stamp)
    t = np.array([stamp(s) for s in last])
    q = np.array([s.position[:6] for s in last])
    assert 0.003 < np.median(np.diff(t)) < 0.006  # /joint_states at the arm server's 4 ms rate

    # the last move: the joint that moves farthest accelerates, cruises, decelerates, ends at rest
    joint = int(np.argmax(np.abs(np.array(targets[2]) - np.array(targets[1]))))
    k = 8  # central differences over 2k samples (64 ms): receipt jitter and encoder noise average out
    speed = np.abs(q[2 * k :, joint] - q[: -2 * k, joint]) / (t[2 * k :] - t[: -2 * k])
    peak = np.percentile(speed, 99)
    moving = speed > 0.05 * peak
    first, last = int(np.argmax(moving)), len(speed) - int(np.argmax(moving[::-1]))
    phase = speed[first:last]
    assert np.mean(phase > 0.85 * peak) > 0.3, "no cruise phase near peak speed"
    assert np.argmax(phase > 0.85 * peak) > 5, "the motion began with a jump, not a ramp"
    assert len(phase) - 1 - np.flatnonzero(phase > 0.85 * peak)[-1] > 5, "it stopped without a ramp down"
    assert speed[-10:].max() < 0.05 * peak, "the motion did not end at rest"

    # Cartesian: the pose of the tcp at a known configuration, reached through IK
    fk = client.call(
        SolveFK, "/sarathi/solve_fk", SolveFK.Request(joint_state=JointState(position=[0.2, -1.4, 1.6, 0.1, 1.0, 0.2]))
    )
    assert fk.error_code.val == ErrorCode.SUCCESS, fk.error_code.message
    goal = GotoPosition.Goal(timeout=30.0)
    goal.target.type = KeyPoint.CARTESIAN
    goal.target.pose = fk.poses[0]
    accepted, response = client.send_goal(GotoPosition, "/sarathi/goto_position", goal)
    assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
    position = client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())
    reached, wanted = position.pose.pose.position, fk.poses[0].pose.position
    assert math.dist((reached.x, reached.y, reached.z), (wanted.x, wanted.y, wanted.z)) < 0.002


def test_bad_targets_get_clear_errors_and_the_robot_stays_up(kuka, client):
    cases = [
        (joint_goal([0.0] * 5), ErrorCode.INVALID_JOINT_VALUES, "takes 6"),
        (joint_goal([float("nan")] * 6), ErrorCode.INVALID_JOINT_VALUES, "finite"),
        (joint_goal([4.0, 0, 0, 0, 0, 0]), ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 4.0000 rad is outside"),
        (joint_goal([0.1], names=["elbow"]), ErrorCode.INVALID_JOINT_NAMES, "no joint(s): elbow"),
    ]
    for goal, code, text in cases:
        _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", goal)
        error = response.result.error_code
        assert error.val == code and text in error.message and error.hint, (error.val, error.message)
    far = GotoPosition.Goal()
    far.target.type = KeyPoint.CARTESIAN
    far.target.pose.pose.position.x = 2.0
    far.target.pose.pose.orientation.w = 1.0
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", far)
    assert response.result.error_code.val == ErrorCode.NO_IK_SOLUTION
    assert " active " in kuka.cli("status", "robot").stdout


def recent_events(client, kind: str) -> list:
    from sarathi_msgs.srv import GetStatus

    status = client.call(GetStatus, "/sarathi/get_status", GetStatus.Request(max_events=200))
    return [e for e in status.events if e.type == kind]


def test_a_dropped_link_is_detected_stops_the_robot_and_recovers_on_reset(kuka, client):
    drop = client.call(InjectFault, "/sarathi_sim/inject_fault", InjectFault.Request(fault="drop_link", value=1.0))
    assert drop.success, drop.message
    deadline = time.monotonic() + 5.0
    while not recent_events(client, "link_lost") and time.monotonic() < deadline:
        time.sleep(0.1)
    lost = recent_events(client, "link_lost")
    assert lost and lost[0].error.val == ErrorCode.COMMUNICATION_LOST and lost[0].error.hint
    assert lost[0].severity == lost[0].CRITICAL
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert response.result.error_code.val == ErrorCode.COMMUNICATION_LOST
    assert "reset" in response.result.error_code.hint
    client.call(InjectFault, "/sarathi_sim/inject_fault", InjectFault.Request(fault="clear"))
    reset = client.call(Trigger, "/sarathi/robot/reset", Trigger.Request())
    assert reset.success, reset.message
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
