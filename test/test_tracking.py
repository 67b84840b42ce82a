"""Trajectory tracking on the simulator: toppra's and ruckig's trajectories streamed through the
interpolator, the executed states re-checked against the scene; a motion paused and resumed on the
trajectory, one whose joint is blocked aborted, one that a new obstacle blocks stopped; bad requests."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from geometry_msgs.msg import Pose, Quaternion
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive

from sarathi_msgs.action import ExecutePath
from sarathi_msgs.msg import ErrorCode, SceneObject, Tracking
from sarathi_msgs.srv import GenerateTrajectory, InjectFault, SetScene
from sarathi_sim.ports import free_udp_ports
from test_control import STREAM, arm_positions, planned_path
from test_planning import BEHIND_CYLINDER, SCENE, exact_recheck, tcp_in_world
from test_robot import recent_events, sim_config

pytestmark = pytest.mark.system


def config(arm: int, hand: int) -> str:
    text = sim_config(
        arm,
        hand,
        components=f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n"
        "  trajectory_generator:\n  interpolator:\n  estimator:\n"
        "  motion_controller:\n    plugin: trajectory_tracking\n"
        # a frozen joint that is let go catches up with a jolt that swings the fingers;
        # a robot held up for 2 s by a loaded CI machine is not a blocked joint (one took 2 s)
        "    parameters: {trajectory_tracking.gripper_tolerance_rad: 0.1, "
        "trajectory_tracking.stall_timeout_s: 5.0}\n"
        "  sequencer:\n",
        name="tracking-test",
    )
    # a frozen joint must not trip the simulator's own following-error stop before the sequencer acts
    return text.replace("max_late_cycles:=100]", "max_late_cycles:=100, -p, following_error_rad:=0.5]")


def reversed_path(path):
    back = type(path)(joint_names=list(path.joint_names))
    back.points = list(reversed(path.points))
    return back


def test_timed_trajectories_are_tracked_to_the_goal_without_touching_the_scene(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "8/8 components active" in up.output, up.output
    path = planned_path(client)
    start = np.array(path.points[0].positions)
    samples = client.record(JointState, "/joint_states", STREAM)
    tracking = client.record(Tracking, "/sarathi/tracking", 200)
    # (spline_scaling's slower trajectories are executed in test_control; the stream follows any timing)
    legs = [("toppra", path, BEHIND_CYLINDER), ("ruckig", reversed_path(path), start)]
    for generator, leg, goal in legs:
        timed = client.call(
            GenerateTrajectory,
            "/sarathi/generate_trajectory",
            GenerateTrajectory.Request(path=leg, generator=generator, velocity_scaling=0.3, acceleration_scaling=0.3),
        )
        assert timed.error_code.val == ErrorCode.SUCCESS, (generator, timed.error_code.message)
        began = time.monotonic()
        _, response = client.send_goal(
            ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=timed.trajectory), timeout=120.0
        )
        result = response.result
        assert result.error_code.val == ErrorCode.SUCCESS, (
            f"{generator}: {result.error_code.message} ({result.error_code.hint})"
        )
        assert result.final_position_error <= 0.005, generator
        # streamed as timed: it takes about the trajectory's duration, not the stop-and-go of algorithm 1
        # (the clock waits for a late robot: on a loaded machine it may take a little longer)
        leg_tracking = [m for stamp, m in tracking if stamp >= began]
        waited = (max(m.lag for m in leg_tracking), min(m.clock_rate for m in leg_tracking))
        assert timed.duration <= result.execution_time <= timed.duration + 2.0, (
            generator,
            timed.duration,
            result.execution_time,
            "max lag s, min clock rate",
            waited,
        )
        assert result.max_tracking_error < 0.15, (generator, result.max_tracking_error)  # the path tolerance
        deadline = time.monotonic() + 5.0  # our subscription may still be behind the robot
        while np.max(np.abs(arm_positions(samples, began)[-1] - goal)) > 0.005 and time.monotonic() < deadline:
            time.sleep(0.05)
        executed = arm_positions(samples, began)
        assert len(executed) > 100 and np.max(np.abs(executed[-1] - goal)) <= 0.005, generator
        hits = exact_recheck(executed)
        assert hits == [], f"{generator}: executed state {np.round(hits[0], 3).tolist()} collides"
    assert tracking and {m.controller for _, m in tracking} == {"trajectory_tracking"}
    assert all(len(m.desired) == 6 and len(m.actual) == 6 for _, m in tracking)


def _execute_in_background(client, goal, outcome):
    def run():
        outcome["response"] = client.send_goal(ExecutePath, "/sarathi/execute_path", goal, timeout=120.0)[1]

    runner = threading.Thread(target=run)
    runner.start()
    return runner


def _moving(tracking, outcome, after_s: float = 0.5) -> None:
    """Wait until the motion has been executing for `after_s` (its tracking samples arrive); if its
    goal (run by `_execute_in_background` into `outcome`) ends first, say how."""
    deadline = time.monotonic() + 20.0
    while not tracking and "response" not in outcome and time.monotonic() < deadline:
        time.sleep(0.05)
    if "response" in outcome:
        error = outcome["response"].result.error_code
        assert tracking, f"the motion ended before it was seen: {error.message} ({error.hint})"
    assert tracking, "the motion did not start within 20 s (no /sarathi/tracking)"
    time.sleep(after_s)


def _inject(client, fault, target="", value=0.0):
    done = client.call(
        InjectFault, "/sarathi_sim/inject_fault", InjectFault.Request(fault=fault, target=target, value=value)
    )
    assert done.success, done.message


def test_a_paused_motion_stops_on_the_trajectory_resumes_and_a_blocked_joint_aborts_it(system, client):
    from sarathi_msgs.srv import SetSpeed

    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    path = planned_path(client)
    outcome = {}
    tracking = client.record(Tracking, "/sarathi/tracking", 200)
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    runner = _execute_in_background(client, ExecutePath.Goal(path=path, velocity_scaling=0.4), outcome)
    _moving(tracking, outcome)
    speed = "/sarathi/motion_controller/set_speed"
    assert client.call(SetSpeed, speed, SetSpeed.Request(speed_factor=0.0, reason="test")).success
    time.sleep(1.5)  # the speed ramps down in 0.5 s: at rest by now
    paused_at = tracking[-1][1].trajectory_time
    assert max(abs(v) for v in truth[-1][1].velocity[:6]) < 0.02 and tracking[-1][1].speed_factor == 0.0
    assert "response" not in outcome  # still running, paused
    assert client.call(SetSpeed, speed, SetSpeed.Request(speed_factor=1.0, reason="test")).success
    runner.join(60.0)
    result = outcome["response"].result
    assert result.error_code.val == ErrorCode.SUCCESS, f"{result.error_code.message} ({result.error_code.hint})"
    assert result.final_position_error <= 0.005 and tracking[-1][1].trajectory_time > paused_at
    refused = client.call(SetSpeed, speed, SetSpeed.Request(speed_factor=float("nan")))
    assert not refused.success

    # a blocked joint: the sequencer aborts the motion with the reason, the robot stops
    back = planned_path(client)
    tracking.clear()
    outcome.clear()
    runner = _execute_in_background(client, ExecutePath.Goal(path=back, velocity_scaling=0.4), outcome)
    _moving(tracking, outcome)
    _inject(client, "freeze_joint", "a1", 1.0)
    runner.join(30.0)
    _inject(client, "clear")
    result = outcome["response"].result
    # whichever layer sees it first: the controller (the trajectory waits for the robot, then ROBOT_STUCK;
    # or the fingers, jolted by the joint's sudden stop, swing past the gripper tolerance), the sequencer
    # (path_tolerance) or the arm server's own following-error stop, which the robot reports as the
    # reason the link went down
    error = result.error_code
    assert (
        (error.val == ErrorCode.ROBOT_STUCK and "not followed" in error.message)
        or (error.val == ErrorCode.GRIPPER_MOVED and "passive joint" in error.message)
        or (error.val == ErrorCode.TRACKING_ERROR and "path_tolerance" in error.message)
        or (error.val == ErrorCode.COMMUNICATION_LOST and "joint_frozen" in error.message)
    ), error.message
    assert error.hint


def test_a_new_obstacle_on_the_rest_of_the_motion_stops_it_before_it_gets_there(system, client):
    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    path = planned_path(client)
    waypoints = np.array([p.positions for p in path.points])
    ahead = waypoints[-2] + 0.5 * (waypoints[-1] - waypoints[-2])  # on the last edge
    block = SceneObject(
        id="block",
        primitives=[SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1] * 3)],
        primitive_poses=[Pose(orientation=Quaternion(w=1.0))],
    )
    block.header.frame_id = "world"
    block.pose.position.x, block.pose.position.y, block.pose.position.z = tcp_in_world(ahead)[:3, 3]
    block.pose.orientation.w = 1.0
    samples = client.record(JointState, "/joint_states", STREAM)
    deadline = time.monotonic() + 20.0
    while not samples and time.monotonic() < deadline:  # subscribed (a loaded machine: seconds)
        time.sleep(0.05)
    outcome = {}
    began = time.monotonic()
    # the sequencer's re-check does not depend on the controller: the time-invariant one follows the
    # certified edges themselves (a trajectory's rounded corners may already graze the cylinder)
    runner = _execute_in_background(
        client, ExecutePath.Goal(path=path, velocity_scaling=0.3, controller="time_invariant"), outcome
    )
    # the block goes in once the robot is under way, as measured (not after a time: the goal's way
    # to the loop can take long on a loaded machine), far from the block yet
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        done = arm_positions(samples, began)
        if len(done) and np.max(np.abs(done[-1] - waypoints[0])) > 0.05:
            break
        time.sleep(0.01)
    else:
        raise AssertionError("the robot did not start moving")
    added = client.call(SetScene, "/sarathi/set_scene", SetScene.Request(mode=SetScene.Request.ADD, objects=[block]))
    assert added.error_code.val == ErrorCode.SUCCESS, added.error_code.message
    runner.join(60.0)
    result = outcome["response"].result
    assert result.error_code.val == ErrorCode.SCENE_CHANGED, result.error_code.message
    assert "plan again" in result.error_code.hint and recent_events(client, "replan_requested")
    time.sleep(0.5)
    executed = arm_positions(samples, began)
    # it stopped short of the block: the TCP never came near it
    distances = [np.linalg.norm(tcp_in_world(q)[:3, 3] - tcp_in_world(ahead)[:3, 3]) for q in executed[::10]]
    assert min(distances) > 0.1, min(distances)
    assert np.max(np.abs(executed[-1] - waypoints[-1])) > 0.05  # and did not finish


def _joint_path(*points):
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    return JointTrajectory(
        joint_names=[f"a{k}" for k in range(1, 7)],
        points=[JointTrajectoryPoint(positions=[float(v) for v in q]) for q in points],
    )


def test_bad_requests_end_in_specific_errors_and_the_next_request_works(system, client):
    arm, hand = free_udp_ports(2)
    system(config(arm, hand))
    path = planned_path(client)  # the robot is at its start now
    start = list(path.points[0].positions)
    execute = lambda goal: client.send_goal(ExecutePath, "/sarathi/execute_path", goal)[1].result  # noqa: E731

    far = execute(ExecutePath.Goal(path=_joint_path(BEHIND_CYLINDER)))  # one point, far away
    assert far.error_code.val == ErrorCode.INVALID_REQUEST and "plan from" in far.error_code.hint
    nan = execute(ExecutePath.Goal(path=_joint_path(start, [float("nan")] * 6)))
    assert nan.error_code.val == ErrorCode.INVALID_JOINT_VALUES, nan.error_code.message
    one = client.call(
        GenerateTrajectory, "/sarathi/generate_trajectory", GenerateTrajectory.Request(path=_joint_path(start))
    )
    assert one.error_code.val != ErrorCode.SUCCESS and one.error_code.hint
    # repeated points are no error: a path that stays put at a point still times and executes
    repeated = [start, start, list(path.points[1].positions), list(path.points[1].positions)]
    timed = client.call(
        GenerateTrajectory,
        "/sarathi/generate_trajectory",
        GenerateTrajectory.Request(path=_joint_path(*repeated), velocity_scaling=0.5),
    )
    assert timed.error_code.val == ErrorCode.SUCCESS, timed.error_code.message
    # a time-stamped trajectory twice as fast as its limits allow is refused before anything moves
    fast = timed.trajectory
    for point in fast.points:
        t = (point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec) / 4.0
        point.time_from_start.sec, point.time_from_start.nanosec = int(t), int((t - int(t)) * 1e9)
        point.velocities = [4.0 * v for v in point.velocities]
        point.accelerations = [16.0 * a for a in point.accelerations]
    refused = execute(ExecutePath.Goal(path=fast))
    assert refused.error_code.val == ErrorCode.JOINT_LIMITS_VIOLATED, refused.error_code.message
    assert "above its limit" in refused.error_code.message and refused.error_code.hint

    # a second goal while one runs is refused with BUSY; cancelling the first brings the arm to rest
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    tracking = client.record(Tracking, "/sarathi/tracking", 200)
    running = client.start_goal(ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=path, velocity_scaling=0.3))
    _moving(tracking, {})  # it runs (on a loaded machine its start can take seconds)
    busy = execute(ExecutePath.Goal(path=path))
    assert busy.error_code.val == ErrorCode.BUSY and "cancel" in busy.error_code.hint
    client.cancel(running)
    cancelled = client.result(running)
    assert cancelled.error_code.val == ErrorCode.CANCELLED, cancelled.error_code.message
    time.sleep(1.0)
    assert max(abs(v) for v in truth[-1][1].velocity[:6]) < 1e-3  # at rest
    stopped_at = np.array(truth[-1][1].position[:6])
    assert np.max(np.abs(stopped_at - BEHIND_CYLINDER)) > 0.05  # it did stop on the way

    # and the next request works: plan from where it stopped, execute to the goal
    from sarathi_msgs.action import PlanPath
    from sarathi_msgs.msg import KeyPoint

    goal = PlanPath.Goal(key_points=[KeyPoint(type=KeyPoint.JOINT, positions=BEHIND_CYLINDER)])
    replanned = client.send_goal(PlanPath, "/sarathi/plan_path", goal)[1].result
    assert replanned.error_code.val == ErrorCode.SUCCESS, replanned.error_code.message
    done = execute(ExecutePath.Goal(path=replanned.path))
    assert done.error_code.val == ErrorCode.SUCCESS, f"{done.error_code.message} ({done.error_code.hint})"
