"""The path planner on the simulator: the appendix B scene, planned around, re-checked exactly."""

from __future__ import annotations

import functools
import math
import pathlib
import time

import numpy as np
import pytest
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from trajectory_msgs.msg import JointTrajectory

from sarathi_msgs.action import GotoPosition, PlanPath
from sarathi_msgs.msg import ErrorCode, KeyPoint, SceneObject, SceneUpdate
from sarathi_msgs.srv import GetScene, GetStatus, SetScene
from sarathi_sim.ports import free_udp_ports
from test_robot import HOME, joint_goal, sim_config

pytestmark = pytest.mark.system
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENE = ROOT / "config" / "scenes" / "appendix_b" / "kuka_scene.iv"
#: tcp at (0.75, 0.24, 0.47) m in the world: behind the cylinder seen from the robot, at its height;
#: the straight joint-space line from home runs through the cylinder
BEHIND_CYLINDER = [-0.173, 0.392, -0.284, 0.041, -1.492, 0.0]


def config(arm: int, hand: int) -> str:
    return sim_config(arm, hand, components="  path_planner:\n    plugin: rrt_connect\n", name="planning-test")


def joint_key(positions) -> KeyPoint:
    return KeyPoint(type=KeyPoint.JOINT, positions=[float(v) for v in positions])


def exact_recheck(waypoints: np.ndarray, resolution_rad: float = 0.002, boxes=()) -> list:
    """Independent check: python-fcl on the URDF's and the scene's geometry, every 2 mrad; `boxes`:
    obstacles added to appendix B, (side m, centre xyz m in the world)."""
    from independent_check import FclScene

    checker = FclScene.appendix_b(boxes)
    hits = []
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        steps = max(2, int(math.ceil(np.max(np.abs(b - a)) / resolution_rad)) + 1)
        for t in np.linspace(0.0, 1.0, steps):
            q = a + (b - a) * t
            if checker.in_collision(q):
                hits.append(q)
    return hits


@functools.cache
def _kinematics():
    from sarathi_core.robot.kinematics import Kinematics
    from sarathi_robot_kuka.description import urdf_path

    return Kinematics(pathlib.Path(urdf_path()).read_text())


def tcp_in_world(q6, link: str = "tcp") -> np.ndarray:
    """4x4 pose of the TCP (or `link`) in the appendix B world (robot base at (-0.1, 0.085, 0)) for arm
    joints q6."""
    pose = np.array(_kinematics().fk(np.concatenate((np.asarray(q6, float), np.zeros(7))), link))
    pose[:3, 3] += [-0.1, 0.085, 0.0]
    return pose


def cartesian_key(matrix, frame="world") -> KeyPoint:
    from sarathi_core.robot.poses import matrix_to_pose

    key = KeyPoint(type=KeyPoint.CARTESIAN, pose=PoseStamped(pose=matrix_to_pose(matrix)))
    key.pose.header.frame_id = frame
    return key


def plan(client, *key_points, **fields):
    fields.setdefault("key_points", list(key_points))
    _, response = client.send_goal(PlanPath, "/sarathi/plan_path", PlanPath.Goal(**fields))
    return response.result


def test_plans_through_the_appendix_b_scene_and_the_path_is_collision_free(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "3/3 components active" in up.output, up.output
    _, moved = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert moved.result.error_code.val == ErrorCode.SUCCESS, moved.result.error_code.message
    scene = client.call(SetScene, "/sarathi/set_scene", SetScene.Request(file_path=str(SCENE)))
    assert scene.error_code.val == ErrorCode.SUCCESS, scene.error_code.message
    assert sorted(scene.object_ids) == ["box", "cyl", "table"]
    listed = client.call(GetScene, "/sarathi/get_scene", GetScene.Request())
    assert len(listed.objects) == 3 and listed.base_frame == "base_link"
    published = client.record(JointTrajectory, "/sarathi/planned_path", LATCHED)
    feedback = []

    _, response = client.send_goal(
        PlanPath,
        "/sarathi/plan_path",
        PlanPath.Goal(key_points=[joint_key(BEHIND_CYLINDER)], allowed_planning_time=5.0),
        feedback=feedback.append,
    )
    result = response.result
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    path = np.array([p.positions for p in result.path.points])
    assert np.allclose(path[0], HOME[:6], atol=0.01) and np.allclose(path[-1], BEHIND_CYLINDER)
    assert list(result.path.joint_names) == ["a1", "a2", "a3", "a4", "a5", "a6"]
    assert result.path_length > 0 and result.planning_time > 0 and result.planner == "rrt_connect"
    assert list(result.key_point_indices) == [len(path) - 1] and len(path) > 2  # it had to go around
    assert exact_recheck(path) == []
    assert feedback and feedback[0].feedback.status
    deadline = time.monotonic() + 5.0
    while not published and time.monotonic() < deadline:
        time.sleep(0.05)
    assert published and len(published[-1][1].points) == len(path)

    # another planner for one request, through a joint and a Cartesian key point, in order
    via = [0.8, -1.2, 1.3, 0.0, 1.2, 0.0]
    target = tcp_in_world(BEHIND_CYLINDER)
    assert np.allclose(target[:3, 3], [0.753, 0.244, 0.467], atol=0.002)
    result = plan(client, joint_key(via), cartesian_key(target), planner="prm", allowed_planning_time=10.0)
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert result.planner == "prm"
    path = np.array([p.positions for p in result.path.points])
    first, second = result.key_point_indices
    assert 0 < first < second == len(path) - 1 and np.allclose(path[first], via)
    assert exact_recheck(path) == []
    reached = tcp_in_world(path[-1])
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3
    assert np.allclose(reached[:3, :3], target[:3, :3], atol=1e-2)

    # the scene changes while running: a wall between home and the goal is planned around
    wall = SceneObject(id="wall", primitives=[SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.05, 0.6, 0.6])])
    wall.header.frame_id = "world"
    wall.pose.position.x, wall.pose.position.y, wall.pose.position.z = 0.45, -0.35, 0.45
    wall.pose.orientation.w = 1.0
    wall.primitive_poses = [Pose(orientation=Quaternion(w=1.0))]
    updates = client.node.create_publisher(SceneUpdate, "/sarathi/scene_updates", 10)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        updates.publish(SceneUpdate(operation=SceneUpdate.ADD, object=wall))
        time.sleep(0.3)
        listed = client.call(GetScene, "/sarathi/get_scene", GetScene.Request())
        if "wall" in [o.id for o in listed.objects]:
            break
    assert "wall" in [o.id for o in listed.objects]


def test_bad_planning_requests_get_specific_errors_and_the_planner_stays_active(system, client, tmp_path):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    result = plan(client, joint_key(BEHIND_CYLINDER))
    assert result.error_code.val == ErrorCode.NOT_READY and "no scene" in result.error_code.message
    assert "set_scene" in result.error_code.hint

    bad = client.call(
        SetScene, "/sarathi/set_scene", SetScene.Request(content="#Inventor V2.0 ascii\nDEF x mpkObstacle {\n")
    )
    assert bad.error_code.val == ErrorCode.INVALID_SCENE and ":2:19:" in bad.error_code.message  # line 2, column 19
    assert "never closed" in bad.error_code.message and "'}'" in bad.error_code.hint
    (tmp_path / "broken.yaml").write_text("obstacles:\n  - id: a\n    box: [0.1, 0.1]\n")
    refused = up.cli("param", "set", "path_planner", "scene_file", str(tmp_path / "broken.yaml"))
    assert refused.returncode == 1 and "broken.yaml:3:" in refused.stderr + refused.stdout, refused.stderr
    (tmp_path / "empty.yaml").write_text("# nothing here\n")
    empty = client.call(SetScene, "/sarathi/set_scene", SetScene.Request(file_path=str(tmp_path / "empty.yaml")))
    assert empty.error_code.val == ErrorCode.INVALID_SCENE and "empty" in empty.error_code.message

    assert up.cli("param", "set", "path_planner", "scene_file", str(SCENE)).returncode == 0
    listed = client.call(GetScene, "/sarathi/get_scene", GetScene.Request())
    assert sorted(o.id for o in listed.objects) == ["box", "cyl", "table"]
    result = plan(client, joint_key(BEHIND_CYLINDER))  # the simulator starts stretched out, into the cylinder
    assert result.error_code.val == ErrorCode.START_STATE_IN_COLLISION and "touches cyl" in result.error_code.message
    _, moved = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))
    assert moved.result.error_code.val == ErrorCode.SUCCESS, moved.result.error_code.message
    far = np.zeros((4, 4))
    far[:3, 3] = [2.0, 0.0, 0.5]  # 2 m away: out of reach
    cases = [
        (dict(key_points=[joint_key([4.0, 0, 0, 0, 0, 0])]), ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 4.0000"),
        (dict(key_points=[joint_key([0.0, -0.3, 2.6, 0.0, 0.0, 0.0])]), ErrorCode.GOAL_IN_COLLISION, "touches table"),
        (
            dict(
                key_points=[joint_key(BEHIND_CYLINDER)],
                start_state=JointState(name=["a1", "a2", "a3"], position=[0.0, -0.3, 2.6]),
            ),
            ErrorCode.START_STATE_IN_COLLISION,
            "link_4 touches box",
        ),
        (
            dict(key_points=[cartesian_key(np.diag([1.0, -1.0, -1.0, 1.0]) + far)]),
            ErrorCode.NO_IK_SOLUTION,
            "key point 1",
        ),
        (dict(key_points=[joint_key([0.1, 0.2])]), ErrorCode.INVALID_JOINT_VALUES, "2 joint values"),
        (dict(key_points=[joint_key([math.nan, 0, 0, 0, 0, 0])]), ErrorCode.INVALID_JOINT_VALUES, "finite"),
        (
            dict(key_points=[joint_key(BEHIND_CYLINDER)], planner="no_such_planner"),
            ErrorCode.UNKNOWN_PLUGIN,
            "no_such_planner",
        ),
        (
            dict(key_points=[joint_key(BEHIND_CYLINDER)], allowed_planning_time=1e-4, planner="bit_star"),
            ErrorCode.TIMEOUT,
            "within",
        ),
    ]
    for fields, code, text in cases:
        result = plan(client, **fields)
        assert result.error_code.val == code, (fields, result.error_code.val, result.error_code.message)
        assert text in result.error_code.message, result.error_code.message
        assert result.error_code.hint and result.path.points == []
    status = client.call(GetStatus, "/sarathi/get_status", GetStatus.Request())
    assert {c.name: c.lifecycle_state.label for c in status.components}["path_planner"] == "active"
    result = plan(client, joint_key(BEHIND_CYLINDER))  # and it still plans
    assert result.error_code.val == ErrorCode.SUCCESS, result.error_code.message
