"""Plan in the appendix B scene, time the path with every generator, execute it on the simulator,
re-check what the robot did against the scene; and a link lost while moving stops the robot."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from geometry_msgs.msg import Pose, Quaternion
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_srvs.srv import Trigger

from sarathi_msgs.action import ExecutePath, FreeMotion, GotoPosition, PlanPath
from sarathi_msgs.msg import ErrorCode, JointCommand, KeyPoint, SceneObject
from sarathi_msgs.srv import GenerateTrajectory, InjectFault, SetScene
from sarathi_sim.ports import free_udp_ports
from test_planning import BEHIND_CYLINDER, SCENE, exact_recheck
from test_robot import HOME, joint_goal, recent_events, sim_config

pytestmark = pytest.mark.system
STREAM = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)


def config(arm: int, hand: int) -> str:
    return sim_config(
        arm,
        hand,
        components=f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n"
        "  trajectory_generator:\n  motion_controller:\n  free_motion:\n",
        name="control-test",
    )


def planned_path(client):
    _, moved = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert moved.result.error_code.val == ErrorCode.SUCCESS, moved.result.error_code.message
    goal = PlanPath.Goal(key_points=[KeyPoint(type=KeyPoint.JOINT, positions=BEHIND_CYLINDER)])
    _, response = client.send_goal(PlanPath, "/sarathi/plan_path", goal)
    assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
    return response.result.path


def arm_positions(samples, since: float) -> np.ndarray:
    """The arm joints of recorded /joint_states received after `since` (monotonic s)."""
    return np.array([list(m.position[:6]) for t, m in samples if t >= since])


def test_plan_time_with_every_generator_execute_and_recheck_what_the_robot_did(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "6/6 components active" in up.output, up.output
    path = planned_path(client)
    for generator in ("toppra", "spline_scaling", "ruckig"):
        timed = client.call(
            GenerateTrajectory,
            "/sarathi/generate_trajectory",
            GenerateTrajectory.Request(path=path, generator=generator, velocity_scaling=0.5),
        )
        assert timed.error_code.val == ErrorCode.SUCCESS, (generator, timed.error_code.message)
        points = timed.trajectory.points
        assert timed.duration > 0.5 and np.allclose(points[-1].positions, BEHIND_CYLINDER, atol=1e-9)
        assert np.allclose(points[-1].velocities, 0.0, atol=1e-9)

    samples = client.record(JointState, "/joint_states", STREAM)
    began = time.monotonic()
    _, response = client.send_goal(ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=path), timeout=120.0)
    result = response.result
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert result.final_position_error <= 0.005 and result.execution_time > 0.5
    executed = arm_positions(samples, began)
    assert len(executed) > 100 and np.max(np.abs(executed[-1] - BEHIND_CYLINDER)) <= 0.005
    hits = exact_recheck(executed)  # every state the robot went through, and between them
    assert hits == [], diagnose(hits[0], np.array([p.positions for p in path.points]))

    # free motion: the straight line back home runs through the cylinder, a short one is free
    refused = client.send_goal(FreeMotion, "/sarathi/free_motion", FreeMotion.Goal(positions=HOME))[1].result
    assert refused.error_code.val == ErrorCode.PATH_IN_COLLISION, refused.error_code.message
    assert "skip_collision_check" in refused.error_code.hint
    nearby = list(np.add(BEHIND_CYLINDER, [0.05, 0.0, 0.0, 0.0, 0.05, 0.0]))
    moved = client.send_goal(FreeMotion, "/sarathi/free_motion", FreeMotion.Goal(positions=nearby))[1].result
    assert moved.error_code.val == ErrorCode.SUCCESS, moved.error_code.message
    assert moved.final_position_error < 0.005
    back = client.send_goal(FreeMotion, "/sarathi/free_motion", FreeMotion.Goal(positions=BEHIND_CYLINDER))[1].result
    assert back.error_code.val == ErrorCode.SUCCESS, back.error_code.message

    # no set-point outside the limits reaches the robot, whoever sends it
    commands = client.node.create_publisher(JointCommand, "/sarathi/robot/command", 10)
    bad = JointCommand(positions=[4.0, 0.0, 0.0, 0.0, 0.0, 0.0], velocities=[0.5] * 6)
    deadline = time.monotonic() + 10.0
    while not recent_events(client, "command_rejected") and time.monotonic() < deadline:
        commands.publish(bad)
        time.sleep(0.3)
    rejected = recent_events(client, "command_rejected")
    assert rejected and "a1 = 4.0000" in rejected[0].error.message
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    time.sleep(0.5)
    assert np.max(np.abs(np.array(truth[-1][1].position[:6]) - BEHIND_CYLINDER)) < 0.01  # it did not move


def diagnose(q: np.ndarray, waypoints: np.ndarray) -> str:
    """What a colliding executed state touches, and how far it is from the planned path (rad)."""
    import pathlib

    from sarathi_control.motion_controller.time_invariant import segment_distance
    from sarathi_planner.collision.checker import CollisionChecker
    from sarathi_planner.scene.loaders import load_scene
    from sarathi_robot_kuka.description import ACTIVE_JOINTS, HOME_RAD, urdf_path

    scene = load_scene(SCENE)
    checker = CollisionChecker(
        pathlib.Path(urdf_path()).read_text(), scene.robot_pose, scene, np.array(HOME_RAD), ACTIVE_JOINTS
    )
    off = min(segment_distance(q, a, b) for a, b in zip(waypoints[:-1], waypoints[1:]))
    return (
        f"executed state {np.round(q, 3).tolist()} touches {checker.collisions(q)}; {off:.4f} rad from the "
        f"planned path {np.round(waypoints, 3).tolist()}"
    )


def test_a_path_that_the_changed_scene_blocks_is_not_executed(system, client):
    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    path = planned_path(client)
    waypoints = np.array([p.positions for p in path.points])
    middle = waypoints[0] + 0.5 * (waypoints[1] - waypoints[0])  # on the first edge
    from test_planning import tcp_in_world

    block = SceneObject(
        id="block",
        primitives=[SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.12] * 3)],
        primitive_poses=[Pose(orientation=Quaternion(w=1.0))],
    )
    block.header.frame_id = "world"
    block.pose.position.x, block.pose.position.y, block.pose.position.z = tcp_in_world(middle)[:3, 3]
    block.pose.orientation.w = 1.0
    client.call(SetScene, "/sarathi/set_scene", SetScene.Request(mode=SetScene.Request.ADD, objects=[block]))
    result = client.send_goal(ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=path))[1].result
    assert result.error_code.val == ErrorCode.PATH_IN_COLLISION, result.error_code.message
    assert "plan again" in result.error_code.hint
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    time.sleep(0.5)
    assert np.max(np.abs(np.array(truth[-1][1].position[:6]) - waypoints[0])) < 0.01  # it never left


def test_a_link_lost_while_moving_stops_the_robot_in_a_defined_error_state(system, client):
    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    path = planned_path(client)
    outcome = {}

    def execute():
        outcome["response"] = client.send_goal(
            ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=path), timeout=60.0
        )[1]

    runner = threading.Thread(target=execute)
    runner.start()
    time.sleep(1.0)  # moving by now
    dropped = client.call(InjectFault, "/sarathi_sim/inject_fault", InjectFault.Request(fault="drop_link", value=1.0))
    assert dropped.success, dropped.message
    runner.join(30.0)
    result = outcome["response"].result
    assert result.error_code.val == ErrorCode.COMMUNICATION_LOST, result.error_code.message
    assert "reset" in result.error_code.hint
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    time.sleep(1.5)
    assert truth and max(abs(v) for v in truth[-1][1].velocity[:6]) < 1e-3  # the arm stands still
    client.call(InjectFault, "/sarathi_sim/inject_fault", InjectFault.Request(fault="clear"))
    assert client.call(Trigger, "/sarathi/robot/reset", Trigger.Request()).success
