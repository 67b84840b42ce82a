"""Bad input through every entry point — the move_to action, the client library and the CLI — on one system,
brought up once without a scene: a move before any scene, a broken scene file, invalid goals (unknown joints,
NaN, wrong counts, beyond the limits, unknown plugins, unreachable or malformed poses), a cancel in each stage
(planning, timing, executing), two clients at once, and the scene replaced while a move_to runs. Each answer
has its specific error code and a hint, the system keeps serving, and the event log tells what happened. And
damaged bags given to ``sarathi replay``.

Covered elsewhere and not repeated here: a component killed mid-goal (test_faults), bad planner requests
(test_planning), bad robot targets (test_robot), bad execute_path goals (test_tracking), arguments the CLI and
the library refuse before sending anything (src/sarathi_core/test/cli, .../client), a missing bag and a bad
--rate (test_recording).
"""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from sarathi_core.client import (
    BusyError,
    CancelledError,
    CollisionError,
    IKError,
    InvalidRequestError,
    NotReadyError,
    PluginError,
    Sarathi,
    joint,
    pose,
)
from sarathi_msgs.action import MoveTo
from sarathi_msgs.msg import ErrorCode, KeyPoint
from sarathi_msgs.srv import GetStatus
from sarathi_sim.ports import free_udp_ports
from sarathi_system import cli
from test_control import STREAM, arm_positions
from test_move_to import home, moving
from test_planning import BEHIND_CYLINDER, ROOT, tcp_in_world
from test_robot import HOME, sim_config

pytestmark = pytest.mark.system
SCENE_FILE = ROOT / "config" / "scenes" / "appendix_b.yaml"
#: every component a move_to needs, free motion, and no scene_file: the system starts without a scene
COMPONENTS = (
    "  path_planner:\n  trajectory_generator:\n  interpolator:\n  estimator:\n  motion_controller:\n"
    "  sequencer:\n  command_processor:\n  free_motion:\n"
)
HOME_TEXT = ",".join(f"{v:.6f}" for v in HOME)


def key(positions, names=()) -> KeyPoint:
    return KeyPoint(type=KeyPoint.JOINT, positions=[float(v) for v in positions], joint_names=list(names))


def pose_key(x: float, frame: str = "") -> KeyPoint:
    point = KeyPoint(type=KeyPoint.CARTESIAN, link_name="tcp")
    point.pose.header.frame_id = frame
    point.pose.pose.position.x, point.pose.pose.position.z = x, 0.5
    return point


def move(client, **fields):
    return client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(**fields), timeout=120.0)[1].result


def events(client, kind: str, source: str = "") -> list:
    """The event processor's log: the events of `kind` from a source whose name holds `source`."""
    status = client.call(GetStatus, "/sarathi/get_status", GetStatus.Request(max_events=1000))
    return [e for e in status.events if e.type == kind and source in e.source]


def logged(client, kind: str, code: int, text: str, source: str = "command_processor", count: int = 1) -> None:
    """The event log holds (within 5 s: events travel on their own topic) `count` `kind` events of `source`
    with `code` whose message says `text`, with a hint if it is an error."""
    deadline = time.monotonic() + 5.0
    while True:
        found = [e for e in events(client, kind, source) if e.error.val == code and text in e.error.message]
        if len(found) >= count or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    seen = [(e.type, e.error.message) for e in events(client, kind)][-8:]
    assert len(found) >= count and (found[-1].error.hint or code == ErrorCode.SUCCESS), (kind, code, text, seen)


def start_cli(env, *args: str) -> subprocess.Popen:
    """``sarathi ARGS`` started, not waited for (see `finished`): the CLI takes seconds to connect."""
    return subprocess.Popen(
        [sys.executable, "-m", "sarathi_core.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def finished(process: subprocess.Popen, code: int, *says: str) -> str:
    """The CLI's stderr once it exited with `code`, saying each of `says` and a hint."""
    out, err = process.communicate(timeout=60)
    assert process.returncode == code, (process.args, process.returncode, out, err)
    if code:
        assert "hint:" in err and "Traceback" not in err, err
    assert all(text in out + err for text in says), (process.args, out, err)
    return err


def at(sarathi, positions, tolerance: float = 0.01) -> bool:
    """The robot's arm joints are within `tolerance` (rad) of `positions`."""
    return bool(np.max(np.abs(sarathi.get_position().positions[:6] - positions)) <= tolerance)


def test_bad_input_through_every_entry_point_gets_its_error_and_the_system_keeps_serving(system, client, tmp_path, env):
    up = system(sim_config(*free_udp_ports(2), components=COMPONENTS, name="bad-input-test"))
    assert "10/10 components active" in up.output, up.output
    broken = tmp_path / "broken.yaml"
    broken.write_text("obstacles:\n  - id: a\n    box: [0.1, 0.1]\n")
    with Sarathi(timeout_s=20.0) as sarathi:
        # ---- no scene yet: nothing is planned or checked; the robot's own goto_position works
        no_scene_cli = start_cli(env, "move", "--joint", HOME_TEXT)
        broken_cli = start_cli(env, "scene", "load", str(broken))
        refused = move(client, key_points=[key(HOME)])
        assert refused.error_code.val == ErrorCode.NOT_READY, refused.error_code.message
        assert refused.error_code.message.startswith("planning: no scene is set")
        assert "scene load" in refused.error_code.hint and "obstacles: []" in refused.error_code.hint
        with pytest.raises(NotReadyError, match="no scene is set"):
            sarathi.plan(joint(HOME))
        with pytest.raises(NotReadyError, match="no scene is set") as unchecked:  # not a collision
            sarathi.execute([[0.0] * 6, HOME])
        assert "re-check" in unchecked.value.message and "scene" in unchecked.value.hint
        with pytest.raises(NotReadyError, match="no scene is set"):
            sarathi.free_motion(HOME)
        assert at(sarathi, [0.0] * 6)  # nothing moved
        finished(no_scene_cli, 1, "no scene is set")
        finished(broken_cli, 1, "broken.yaml:3")
        logged(client, "goal_failed", ErrorCode.NOT_READY, "planning: no scene is set")
        for component in ("path_planner", "motion_controller", "free_motion"):
            logged(client, "goal_failed", ErrorCode.NOT_READY, "no scene is set", component)
        logged(client, "scene_rejected", ErrorCode.INVALID_SCENE, "broken.yaml:3", "path_planner")
        loading = start_cli(env, "scene", "load", str(SCENE_FILE))
        home(client)  # the robot component needs no scene
        finished(loading, 0, "3 obstacle(s): box, cyl, table")
        assert [e for e in events(client, "scene_set", "path_planner") if "replaced" in e.error.message]

        # ---- invalid goals through the action: each its code, the stage in its message, a hint, an event
        cases = [
            (dict(key_points=[key([0.1], ["elbow"])]), ErrorCode.INVALID_JOINT_NAMES, "no joint 'elbow'"),
            (dict(key_points=[key([math.nan] * 6)]), ErrorCode.INVALID_JOINT_VALUES, "a1 = nan is not a finite"),
            (dict(key_points=[key([0.1, 0.2])]), ErrorCode.INVALID_JOINT_VALUES, "2 joint values for 6"),
            (dict(key_points=[key([5.0, -1.5, 1.5, 0.0, 1.5, 0.0])]), ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 5.0000"),
            (
                dict(key_points=[key(BEHIND_CYLINDER)], planner="nosuch"),
                ErrorCode.UNKNOWN_PLUGIN,
                "planning: no plugin 'nosuch'",
            ),
            (
                dict(key_points=[key(BEHIND_CYLINDER)], trajectory_generator="nosuch"),
                ErrorCode.UNKNOWN_PLUGIN,
                "timing: no plugin 'nosuch'",
            ),
            (
                dict(key_points=[key(BEHIND_CYLINDER)], controller="nosuch"),
                ErrorCode.UNKNOWN_PLUGIN,
                "execution: no plugin 'nosuch'",
            ),
            (dict(key_points=[pose_key(3.0)]), ErrorCode.NO_IK_SOLUTION, "key point 1: no joint values"),
            (dict(key_points=[pose_key(math.nan)]), ErrorCode.INVALID_REQUEST, "bad pose: pose position is not finite"),
            (dict(key_points=[pose_key(0.5, frame="map")]), ErrorCode.INVALID_FRAME, "not 'map'"),
        ]
        for fields, code, text in cases:
            result = move(client, **fields)
            assert result.error_code.val == code and text in result.error_code.message, (
                fields,
                result.error_code.val,
                result.error_code.message,
            )
            assert result.error_code.hint and result.execution_time == 0.0
            logged(client, "goal_failed", code, text)
        assert at(sarathi, HOME)

        # ---- the same through the library (its exception classes) and the CLI (exit 1, the hint)
        cli_plan = start_cli(env, "plan", "--joint", "5,-1.5,1.5,0,1.5,0")
        cli_move = start_cli(env, "move", "--joint", ",".join(map(str, BEHIND_CYLINDER)), "--controller", "nosuch")
        with pytest.raises(InvalidRequestError) as names:
            sarathi.move_to(joint([0.1], names=["elbow"]))
        assert names.value.code == ErrorCode.INVALID_JOINT_NAMES and "a1" in names.value.hint
        with pytest.raises(InvalidRequestError, match="2 joint values for 6"):
            sarathi.move_to(joint([0.1, 0.2]))
        with pytest.raises(PluginError, match="timing: no plugin 'nosuch'") as plugin:
            sarathi.move_to(joint(BEHIND_CYLINDER), generator="nosuch")
        assert "toppra" in plugin.value.hint
        with pytest.raises(IKError, match="key point 1"):
            sarathi.move_to(pose([3.0, 0.0, 0.5]))
        finished(cli_plan, 1, "a1 = 5.0000", "outside the joint limits")
        finished(cli_move, 1, "execution: no plugin 'nosuch'", "time_invariant")
        path_file = tmp_path / "path.yaml"
        path_file.write_text(f"joint_names: [x1, x2, x3, x4, x5, x6]\npoints:\n  - {list(HOME)}\n  - {list(HOME)}\n")
        cli_execute = start_cli(env, "execute", str(path_file))

        # ---- a cancel in each stage: planning (stops the search at once), timing, executing
        seen = threading.Event()

        def watch(stage: str):
            return lambda feedback: seen.set() if feedback.stage == stage else None

        planning = sarathi.move_to(
            joint(BEHIND_CYLINDER), planner="rrt_star", planning_time=20.0, on_feedback=watch("planning"), wait=False
        )
        assert seen.wait(20.0)
        time.sleep(0.3)
        asked = time.monotonic()
        assert planning.cancel(timeout=10.0)
        assert time.monotonic() - asked < 3.0, "the planner went on searching after the cancel"
        with pytest.raises(CancelledError, match="during planning"):
            planning.result()
        logged(client, "goal_cancelled", ErrorCode.CANCELLED, "cancelled", "path_planner")
        finished(cli_execute, 1, "the path must name the active joints", "not x1, x2")
        sarathi.set_parameter("trajectory_generator", "toppra.grid_points", 5000)  # timing takes seconds
        seen.clear()
        # a trajectory controller waits for the timing (a path controller starts at once and times alongside)
        timing = sarathi.move_to(
            joint(BEHIND_CYLINDER), controller="trajectory_tracking", on_feedback=watch("timing"), wait=False
        )
        assert seen.wait(20.0)
        assert timing.cancel(timeout=30.0)
        with pytest.raises(CancelledError, match="before the motion started"):
            timing.result()
        sarathi.set_parameter("trajectory_generator", "toppra.grid_points", 400)
        assert at(sarathi, HOME)  # neither moved the robot

        # ---- the scene replaced while a move_to runs: the robot stops short, the re-plan says why
        goal_tcp = tcp_in_world(BEHIND_CYLINDER)[:3, 3]
        blocked = tmp_path / "blocked.yaml"
        x, y, z = goal_tcp
        blocked.write_text(
            SCENE_FILE.read_text() + f"  - id: block\n    pose: {{xyz: [{x:.4f}, {y:.4f}, {z:.4f}]}}\n"
            "    box: [0.15, 0.15, 0.15]\n"
        )
        samples = client.record(JointState, "/joint_states", STREAM)
        began = time.monotonic()
        replaced = sarathi.move_to(joint(BEHIND_CYLINDER), velocity_scaling=0.1, wait=False)  # time to react
        moving(samples, np.array(HOME))
        change = sarathi.set_scene(blocked)  # REPLACE, through the library
        assert "block" in change.object_ids
        with pytest.raises(CollisionError) as stopped:
            replaced.result(timeout=60.0)
        assert stopped.value.code == ErrorCode.GOAL_IN_COLLISION and "touches block" in stopped.value.message
        assert stopped.value.message.startswith("planning:") and stopped.value.hint
        time.sleep(0.5)
        executed = arm_positions(samples, began)
        from independent_check import FclScene

        checker = FclScene.appendix_b([(0.15, goal_tcp)])
        assert not [q for q in executed[::5] if checker.in_collision(q)], "the robot ran into the new scene"
        assert np.max(np.abs(executed[-1] - BEHIND_CYLINDER)) > 0.05  # it stopped short,
        assert np.max(np.abs(executed[-1] - executed[-20])) < 1e-3  # at rest
        logged(client, "scene_set", ErrorCode.SUCCESS, "replaced: revision", "path_planner")
        logged(client, "replan_requested", ErrorCode.SCENE_CHANGED, "the scene changed", "sequencer")
        logged(client, "replanning", ErrorCode.SCENE_CHANGED, "the scene changed")
        logged(client, "goal_failed", ErrorCode.GOAL_IN_COLLISION, "touches block")
        sarathi.set_scene(SCENE_FILE)  # the block gone, the goal is reached
        assert sarathi.move_to(joint(BEHIND_CYLINDER), velocity_scaling=0.5).final_error <= 0.005

        # ---- two clients at once: the second (the action, the CLI, the library) is BUSY; executing, cancelled
        seen.clear()
        running = sarathi.move_to(joint(HOME), velocity_scaling=0.1, on_feedback=watch("executing"), wait=False)
        busy_cli = start_cli(env, "move", "--joint", HOME_TEXT)
        assert seen.wait(20.0)
        busy = move(client, key_points=[key(HOME)])
        assert busy.error_code.val == ErrorCode.BUSY and "queue_size" in busy.error_code.hint
        with pytest.raises(BusyError, match="busy with goal"):
            sarathi.move_to(joint(BEHIND_CYLINDER))
        finished(busy_cli, 1, "busy with goal", "queue_size")
        assert not running.done(), "the running goal ended before the second clients came"
        truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
        assert running.cancel(timeout=20.0)
        with pytest.raises(CancelledError, match="during execution"):
            running.result()
        time.sleep(1.0)
        assert max(abs(v) for v in truth[-1][1].velocity[:6]) < 1e-3  # at rest, short of the goal
        assert not at(sarathi, HOME, 0.05)
        logged(client, "goal_failed", ErrorCode.BUSY, "busy with goal", count=3)  # action, CLI, library
        logged(client, "goal_cancelled", ErrorCode.CANCELLED, "during execution")

        # ---- and after all that it still serves: home from where it stopped; every component active, no fault
        assert sarathi.move_to(joint(HOME), velocity_scaling=0.5).final_error <= 0.005
        status = sarathi.status()
        assert not status.fault_active and all(c.lifecycle_state == "active" for c in status.components), status


def damaged(path, at: int, size: int) -> None:
    with open(path, "r+b") as stream:
        stream.seek(at)
        stream.write(b"\xff" * size)


def test_damaged_bags_given_to_replay_are_refused_with_a_hint(tmp_path, env):
    from rclpy.serialization import serialize_message

    from sarathi_core.reporter.recording import Recording

    with Recording(tmp_path / "overwritten", "mcap") as recording:
        recording.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for k in range(2000):
            recording.write(
                "/joint_states",
                serialize_message(JointState(name=["a1"], position=[0.001 * k])),
                1_700_000_000_000_000_000 + k * 4_000_000,
            )
    data = tmp_path / "overwritten" / "overwritten.mcap"
    damaged(data, data.stat().st_size // 4, data.stat().st_size // 10)
    with Recording(tmp_path / "request", "mcap") as recording:  # a request that is not its type's CDR
        recording.add_topic("/sarathi/set_scene/_service_event", "sarathi_msgs/srv/SetScene_Event")
        recording.write(
            "/sarathi/set_scene/_service_event", b"\x00\x01\x00\x00" + b"\xff" * 40, 1_700_000_000_000_000_000
        )
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "metadata.yaml").write_text((tmp_path / "overwritten" / "metadata.yaml").read_text())
    (tmp_path / "cut" / "overwritten.mcap").write_bytes(data.read_bytes()[:1000])
    cases = [
        (["replay", str(tmp_path / "overwritten"), "--delay", "0", "--rate", "100"], "is damaged: reading failed"),
        (["replay", str(tmp_path / "cut")], "cannot read the bag"),
        (["replay", str(tmp_path / "request"), "--requests"], "is not a sarathi_msgs/srv/SetScene_Event"),
    ]
    for args, says in cases:
        done = cli(*args, env=env)
        assert done.returncode == 2 and says in done.stderr, done.stdout + done.stderr
        assert "hint:" in done.stderr and "Traceback" not in done.stderr and "damaged" in done.stderr, done.stderr
    assert "nothing was re-issued" in done.stderr
