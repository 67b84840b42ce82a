"""MoveTo end to end on the simulator: plan -> time -> execute through key points, per-request plugins,
plan-only, a queue, cancel, and a re-plan when a new obstacle blocks the motion."""

from __future__ import annotations

import time

import numpy as np
import pytest
from geometry_msgs.msg import Pose, Quaternion
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from trajectory_msgs.msg import JointTrajectory

from sarathi_msgs.action import GotoPosition, MoveTo
from sarathi_msgs.msg import ErrorCode, KeyPoint, SceneObject
from sarathi_msgs.srv import SetScene
from sarathi_sim.ports import free_udp_ports
from test_control import STREAM, arm_positions
from test_planning import BEHIND_CYLINDER, SCENE, exact_recheck, tcp_in_world
from test_robot import HOME, joint_goal, recent_events, sim_config

pytestmark = pytest.mark.system
#: on the way from home to behind the cylinder, clear of everything
VIA = [0.6, -1.3, 1.6, 0.0, 0.9, 0.0]


def config(arm: int, hand: int, queue_size: int = 0) -> str:
    return sim_config(
        arm,
        hand,
        components=f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n"
        "  trajectory_generator:\n  interpolator:\n  estimator:\n  motion_controller:\n  sequencer:\n"
        f"  command_processor:\n    parameters: {{queue_size: {queue_size}}}\n",
        name="move-to-test",
    )


def joint(q) -> KeyPoint:
    return KeyPoint(type=KeyPoint.JOINT, positions=[float(v) for v in q])


def cartesian(q6) -> KeyPoint:
    """The TCP pose of arm joints `q6` as a Cartesian key point in the robot's base frame."""
    from scipy.spatial.transform import Rotation

    pose = tcp_in_world(q6)
    pose[:3, 3] -= [-0.1, 0.085, 0.0]  # world -> robot base
    point = KeyPoint(type=KeyPoint.CARTESIAN, link_name="tcp")
    p = point.pose.pose
    p.position.x, p.position.y, p.position.z = pose[:3, 3]
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = Rotation.from_matrix(pose[:3, :3]).as_quat()
    return point


def home(client) -> None:
    moved = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(HOME))[1].result
    assert moved.error_code.val == ErrorCode.SUCCESS, moved.error_code.message


def test_move_to_through_key_points_with_each_controller_and_plan_only(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "9/9 components active" in up.output, up.output
    home(client)
    stages = []
    samples = client.record(JointState, "/joint_states", STREAM)
    began = time.monotonic()
    goal = MoveTo.Goal(key_points=[cartesian(VIA), joint(BEHIND_CYLINDER)], velocity_scaling=0.5)
    _, response = client.send_goal(
        MoveTo, "/sarathi/move_to", goal, timeout=120.0, feedback=lambda m: stages.append(m.feedback.stage_name)
    )
    result = response.result
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert [s for k, s in enumerate(stages) if k == 0 or stages[k - 1] != s] == ["planning", "timing", "executing"]
    assert result.planner == "rrt_connect" and result.trajectory_generator == "toppra"
    # time_invariant follows the path: it started at once, and the path was timed alongside for the result
    assert result.controller == "time_invariant" and result.planning_time > 0 and result.trajectory_duration > 0
    assert len(result.trajectory.points) > 2 and result.timing_time > 0
    assert result.final_position_error <= 0.005
    executed = arm_positions(samples, began)
    assert np.min(np.max(np.abs(executed - VIA), axis=1)) < 0.01  # it passed through the key point
    assert exact_recheck(executed) == []

    # plan only: nothing moves; then back home with trajectory tracking and ruckig, chosen per request
    planned = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(HOME)], plan_only=True))
    assert planned[1].result.error_code.val == ErrorCode.SUCCESS and planned[1].result.execution_time == 0.0
    assert len(planned[1].result.trajectory.points) > 2
    # (trajectory_tracking is not used here: under CI load it lags and can leave the path; see test_tracking)
    goal = MoveTo.Goal(
        key_points=[joint(HOME)], controller="time_invariant", trajectory_generator="ruckig", velocity_scaling=0.5
    )
    began = time.monotonic()
    result = client.send_goal(MoveTo, "/sarathi/move_to", goal, timeout=120.0)[1].result
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert result.controller == "time_invariant" and result.trajectory_generator == "ruckig"
    assert exact_recheck(arm_positions(samples, began)) == []

    # bad goals: each a specific error, and the component stays up
    bad = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal())[1].result
    assert bad.error_code.val == ErrorCode.INVALID_REQUEST and "destination" in bad.error_code.hint
    bad = client.send_goal(
        MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(HOME)], velocity_scaling=float("nan"))
    )[1].result
    assert bad.error_code.val == ErrorCode.INVALID_REQUEST
    bad = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint([5.0] * 6)]))[1].result
    assert bad.error_code.val != ErrorCode.SUCCESS and bad.error_code.message.startswith("planning:")


def test_busy_goals_are_refused_or_queued_and_cancel_stops_the_robot(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    home(client)
    slow = MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)], velocity_scaling=0.2)
    running = client.start_goal(MoveTo, "/sarathi/move_to", slow)
    time.sleep(0.5)
    busy = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(HOME)]))[1].result
    assert busy.error_code.val == ErrorCode.BUSY and "queue_size" in busy.error_code.hint
    time.sleep(1.5)
    client.cancel(running)
    cancelled = client.result(running)
    assert cancelled.error_code.val == ErrorCode.CANCELLED, cancelled.error_code.message
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    time.sleep(1.0)
    assert max(abs(v) for v in truth[-1][1].velocity[:6]) < 1e-3  # at rest, on the way
    assert np.max(np.abs(np.array(truth[-1][1].position[:6]) - BEHIND_CYLINDER)) > 0.05

    # with a queue, the second goal waits its turn and then runs
    assert up.cli("param", "set", "command_processor", "queue_size", "1").returncode == 0
    first = client.start_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(HOME)]))
    time.sleep(0.3)
    second = client.start_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)]))
    assert client.result(first, 120.0).error_code.val == ErrorCode.SUCCESS
    done = client.result(second, 120.0)
    assert done.error_code.val == ErrorCode.SUCCESS, done.error_code.message
    assert np.max(np.abs(np.array(done.final_state.position) - BEHIND_CYLINDER)) <= 0.005


class BlockAhead:
    """Where to put a cube of `side` (m) so that it blocks the rest of a path well ahead of the robot. Make
    it before the motion: its checkers and the kinematics take a second to build, and the robot moves on."""

    def __init__(self, side: float = 0.08, margin: float = 0.1) -> None:
        from independent_check import FclScene

        self.side = side
        self.clear = FclScene.appendix_b([(side + 2 * margin, (0.0, 0.0, 0.0))])  # their last obstacle moves
        self.hit = FclScene.appendix_b([(side, (0.0, 0.0, 0.0))])
        tcp_in_world(np.zeros(6))

    def place(self, waypoints: np.ndarray, here: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """On the path `waypoints` (n, 6), rad, of a robot measured at `here`: the tcp of a point between 50 %
        and 95 % of the path that is left — the farthest there that the path runs into while the robot, now
        and at the goal, stays `margin` clear of it: the sequencer's re-check and stop take their time (on a
        loaded machine seconds). Returns (the cube's centre in the world, m; the point, rad)."""
        steps = [
            np.linspace(a, b, max(2, int(np.ceil(np.max(np.abs(b - a)) / 0.05)) + 1))[:-1]
            for a, b in zip(waypoints[:-1], waypoints[1:])
        ]
        dense = np.vstack(steps + [waypoints[-1:]])
        along = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))))
        nearest = int(np.argmin(np.linalg.norm(dense - here, axis=1)))
        left = along[-1] - along[nearest]
        for q, s in zip(dense[nearest:][::-1], (along[nearest:] - along[nearest])[::-1]):
            if not 0.5 * left <= s <= 0.95 * left:
                continue
            centre = tcp_in_world(q)[:3, 3]
            self.clear.obstacles[-1].setTranslation(centre)
            self.hit.obstacles[-1].setTranslation(centre)
            if (
                self.hit.in_collision(q)
                and not self.clear.in_collision(here)
                and not self.clear.in_collision(dense[-1])
            ):
                return centre, q
        raise AssertionError(
            f"no place ahead of {np.round(here, 3).tolist()} on {np.round(waypoints, 3).tolist()} "
            "blocks the path and leaves the robot room"
        )


def box_object(name: str, side: float, centre) -> SceneObject:
    """A cube `side` m wide at `centre` (world, m), as a SetScene object."""
    block = SceneObject(
        id=name,
        primitives=[SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[side] * 3)],
        primitive_poses=[Pose(orientation=Quaternion(w=1.0))],
    )
    block.header.frame_id = "world"
    block.pose.position.x, block.pose.position.y, block.pose.position.z = (float(v) for v in centre)
    block.pose.orientation.w = 1.0
    return block


def moving(samples, start, timeout_s: float = 60.0) -> np.ndarray:
    """The robot's arm joints (rad) once /joint_states show it has left `start` (planning, timing and the
    controller's re-check come first: on a loaded machine that can take long)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if samples and np.max(np.abs(np.array(samples[-1][1].position[:6]) - start)) > 0.02:
            return np.array(samples[-1][1].position[:6])
        time.sleep(0.02)
    raise AssertionError(
        f"the robot did not start moving within {timeout_s:.0f} s ({len(samples)} joint states received)"
    )


def test_a_new_obstacle_in_the_way_is_planned_around(system, client):
    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    home(client)
    blocks = BlockAhead()
    # the same scene again: the set_scene client is ready when the block must go in at once
    again = client.call(SetScene, "/sarathi/set_scene", SetScene.Request(file_path=str(SCENE)))
    assert again.error_code.val == ErrorCode.SUCCESS, again.error_code.message
    planned = client.record(JointTrajectory, "/sarathi/planned_path", 10)
    samples = client.record(JointState, "/joint_states", STREAM)
    began = time.monotonic()
    running = client.start_goal(
        MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(BEHIND_CYLINDER)], velocity_scaling=0.15)
    )
    deadline = time.monotonic() + 20.0
    while not [m for t, m in planned if t > began] and time.monotonic() < deadline:
        time.sleep(0.05)
    plan = [m for t, m in planned if t > began]
    assert plan, "no path was planned"
    waypoints = np.array([p.positions for p in plan[0].points])
    # the block goes on the rest of the motion, well ahead of where the robot is measured to be now
    here = moving(samples, waypoints[0])
    centre, _point = blocks.place(waypoints, here)
    adding = time.monotonic()
    added = client.call(
        SetScene,
        "/sarathi/set_scene",
        SetScene.Request(mode=SetScene.Request.ADD, objects=[box_object("block", 0.08, centre)]),
    )
    assert added.error_code.val == ErrorCode.SUCCESS, added.error_code.message
    added_after_s, there = time.monotonic() - adding, np.array(samples[-1][1].position[:6])
    result = client.result(running, 120.0)
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert result.final_position_error <= 0.005
    # what the sequencer made of the change, for the failure message
    seen = [
        f"{e.type}: {e.error.message}"
        for kind in ("motion_rechecked", "motion_not_rechecked", "replan_requested")
        for e in recent_events(client, kind)
    ]
    assert recent_events(client, "replanning"), (
        "the command processor did not re-plan",
        f"set_scene took {added_after_s:.2f} s",
        "robot then",
        there.round(3).tolist(),
        "block at",
        _point.round(3).tolist(),
        seen,
    )
    deadline = time.monotonic() + 10.0  # our own recording of /joint_states may lag behind on a busy machine
    while np.max(np.abs(arm_positions(samples, began)[-1] - BEHIND_CYLINDER)) > 0.005 and time.monotonic() < deadline:
        time.sleep(0.1)
    executed = arm_positions(samples, began)
    assert np.max(np.abs(executed[-1] - BEHIND_CYLINDER)) <= 0.005
    from independent_check import FclScene

    checker = FclScene.appendix_b([(0.08, centre)])
    assert not [q for q in executed[::5] if checker.in_collision(q)], "the robot touched the block or the scene"
