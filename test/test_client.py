"""The client library (sarathi_core.client) and the CLI on top of it, against the whole graph on the
simulator: free motion, move_to through a Cartesian and a joint key point, plan + execute, scenes,
status, parameters, errors raised as their subclass with a hint, a non-blocking move cancelled, and
``sarathi move --plan-only`` / ``sarathi scene show``."""

from __future__ import annotations

import time

import numpy as np
import pytest

from sarathi_core.client import (
    CancelledError,
    CollisionError,
    ErrorCode,
    IKError,
    InvalidRequestError,
    InvalidSceneError,
    LimitError,
    NotReadyError,
    ParameterError,
    Sarathi,
    box,
    joint,
    pose,
)
from sarathi_sim.ports import free_udp_ports
from test_move_to import VIA, config
from test_planning import BEHIND_CYLINDER, ROOT
from test_robot import HOME

pytestmark = pytest.mark.system
NEEDED = ("robot", "path_planner", "trajectory_generator", "motion_controller", "command_processor", "free_motion")


def test_the_client_library_and_the_cli_drive_the_simulator(system):
    # test_move_to's graph and free motion; without the sequencer, whose watch of the motion is not what
    # this test is about (test_tracking covers it) and which on a loaded machine can stop a motion here
    up = system(config(*free_udp_ports(2)).replace("  sequencer:\n", "") + "  free_motion:\n")
    with Sarathi(timeout_s=20.0) as sarathi:
        # `up` saw every component active; the event processor hears of one once DDS has matched its
        # status publisher (seconds on a loaded machine), so its view may lag the bring-up a little
        deadline = time.monotonic() + 10.0
        while True:
            states = {c.name: c.lifecycle_state for c in sarathi.status().components}
            if all(states.get(name) == "active" for name in NEEDED) or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        assert all(states.get(name) == "active" for name in NEEDED), states
        robot = sarathi.status("robot")
        assert robot.plugin == "kuka_kr5_sdh" and robot.activity == "idle"
        # parameters, through the nodes' parameter services. A component starved for 3.5 s on a loaded
        # machine looks dead to the event processor (a fault, and every motion stops): give it 9.5 s
        sarathi.set_parameter("event_processor", "status_period_s", 3.0)
        assert sarathi.get_parameter("event_processor", "status_period_s") == 3.0
        if sarathi.status().fault_active:
            assert "cleared fault" in sarathi.reset()
        with pytest.raises(ParameterError) as bad:
            sarathi.set_parameter("path_planner", "planning_time", "soon")
        assert "double" in bad.value.message and bad.value.hint

        # the robot starts at zero, in the appendix B cylinder: the straight line is refused, then forced
        with pytest.raises(CollisionError) as refused:
            sarathi.free_motion(HOME)
        assert "collision" in refused.value.message and refused.value.hint
        moved = sarathi.free_motion(HOME, velocity_scaling=0.5, skip_collision_check=True)
        assert moved.final_error <= 0.005 and moved.final_joint_names[0] == "a1"

        # through a Cartesian key point (the tcp pose of VIA) to behind the cylinder
        via = sarathi.solve_fk(VIA)
        stages: list[str] = []
        done = sarathi.move_to(
            pose(via.xyz, via.quat_xyzw),
            joint(BEHIND_CYLINDER),
            velocity_scaling=0.5,
            on_feedback=lambda f: stages.append(f.stage),
        )
        assert {"planning", "timing", "executing"} <= set(stages)
        assert done.planner == "rrt_connect" and done.controller == "time_invariant" and not done.plan_only
        assert done.path.shape[1] == 6 and done.joint_names == ("a1", "a2", "a3", "a4", "a5", "a6")
        assert done.planning_time > 0 and done.duration > 0 and done.execution_time > 0
        assert done.trajectory.positions.shape == (len(done.trajectory.times), 6)
        assert done.final_error <= 0.005
        here = sarathi.get_position()
        assert np.max(np.abs(here.positions[:6] - BEHIND_CYLINDER)) <= 0.005 and here.pose.frame == "base_link"
        ik = sarathi.solve_ik(pose(via.xyz, via.quat_xyzw))
        assert ik.position_error < 1e-3 and ik.positions.shape == (13,)

        # plan, then execute what was planned
        planned = sarathi.plan(joint(HOME))
        assert (
            planned.path.shape[0] >= 2 and planned.length > 0 and planned.key_point_indices[-1] == len(planned.path) - 1
        )
        executed = sarathi.execute(planned, velocity_scaling=0.5)
        assert executed.final_error <= 0.005 and executed.controller == "time_invariant"

        # scenes: a YAML file replaces the Inventor one; an obstacle is added and removed
        loaded = sarathi.set_scene(ROOT / "config" / "scenes" / "shelf.yaml")
        scene = sarathi.get_scene()
        assert scene.ids() == list(loaded.object_ids) and scene.revision == loaded.revision
        added = sarathi.set_scene(box("crate", [0.1, 0.1, 0.1], [0.3, -0.5, 0.05]), mode="add")
        assert "crate" in added.object_ids and added.revision > loaded.revision
        assert "crate" not in sarathi.remove_objects("crate").object_ids
        with pytest.raises(InvalidSceneError) as missing:
            sarathi.set_scene(ROOT / "config" / "scenes" / "nowhere.yaml")
        assert "YAML" in missing.value.hint
        sarathi.set_scene(ROOT / "config" / "scenes" / "appendix_b" / "kuka_scene.iv")

        # errors: an unreachable pose is the IK error, a joint beyond its limits the limit error (from the
        # planner, through move_to); a NaN is refused here, nothing is sent
        with pytest.raises(IKError) as unreachable:
            sarathi.solve_ik(pose([3.0, 0.0, 0.5]))
        assert unreachable.value.hint and unreachable.value.code == ErrorCode.NO_IK_SOLUTION
        with pytest.raises(LimitError) as beyond:
            sarathi.move_to(joint([5.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]))
        assert beyond.value.message.startswith("planning:") and "a1" in beyond.value.message and beyond.value.hint
        last_goal = sarathi.status("command_processor").values["last_goal"]
        with pytest.raises(InvalidRequestError, match="is nan"):
            sarathi.move_to(joint([0.0, float("nan"), 0.0, 0.0, 0.0, 0.0]))
        assert sarathi.status("command_processor").values["last_goal"] == last_goal

        # a move that does not wait, cancelled on the way: the robot stops short of the goal
        running = sarathi.move_to(joint(BEHIND_CYLINDER), velocity_scaling=0.2, wait=False)
        deadline = time.monotonic() + 20.0
        while (
            running.feedback is None or running.feedback.stage != "executing" or running.feedback.progress < 0.1
        ) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert running.feedback is not None and running.feedback.stage == "executing"
        assert running.cancel(timeout=20.0) and running.done()
        with pytest.raises(CancelledError):
            running.result()
        stopped = sarathi.get_position().positions[:6]
        assert np.max(np.abs(stopped - BEHIND_CYLINDER)) > 0.05

    # the CLI on the same library
    cli = up.cli("move", "--joint", ",".join(str(v) for v in HOME), "--plan-only", "--scaling", "0.5")
    assert cli.returncode == 0, cli.stderr
    assert "planned with rrt_connect" in cli.stdout and "trajectory of" in cli.stdout and "not moved" in cli.stdout
    shown = up.cli("scene", "show")
    assert shown.returncode == 0, shown.stderr
    assert all(name in shown.stdout for name in ("box", "cyl", "table")) and "cylinder" in shown.stdout


def test_a_system_that_is_not_running_is_not_ready_with_a_hint():
    with Sarathi(timeout_s=1.0) as sarathi:
        with pytest.raises(NotReadyError) as caught:
            sarathi.get_scene()
    # the hint says how to start it (or, if other components answer, which config to fix)
    assert "not running" in caught.value.message and (
        "./sarathi up" in caught.value.hint or "system config" in caught.value.hint
    )
