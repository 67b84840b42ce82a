"""``sarathi demo``: the main job on the simulator, end to end through the public interface.

Brings up config/sim.yaml (simulator + every component, the appendix B scene),
shows every component's state and plugin, moves the KR5 home, then with
``/sarathi/move_to`` from home through a tcp pose and a joint position to a tcp pose
behind the appendix B cylinder — planned around the scene, timed, executed — and
prints a summary. Exits 0 only if everything came up and the motion succeeded.

The run is recorded and plotted into a run folder (`run_folder`: ``--out``, default
``$SARATHI_STATE_DIR/runs/demo-<local time>/``): the reporter records a bag there
(its ``bag_dir`` set in the config the demo brings up, its ``record`` parameter switched
on before the motion and off after it, as ``sarathi param set reporter record true``
would), and `write_run_plots` draws from that bag and the move_to result, with
`sarathi_core.plots`, the executed joint positions against the
planned trajectory and the trajectory's velocities and accelerations against the limits
it was timed within. A recording or a plot that fails is reported with a hint; it does
not change the exit code.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import pathlib
import threading
import time
from typing import Any

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.ros.actions import result_of

HOME = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]


def _goto(node, goal, timeout_s: float = 60.0):
    from sarathi_msgs.action import GotoPosition

    return _action(node, GotoPosition, "/sarathi/goto_position", goal, timeout_s, "robot")


_CLIENTS: dict = {}


def _action(node, action_type, name: str, goal, timeout_s: float, component: str, feedback=None):
    """The result of one goal of `name`, waiting up to `timeout_s`. One client per action, kept and
    given a moment to be discovered: a fresh client's first answer can be lost."""
    from sarathi_core.ros.actions import ActionClient

    client = _CLIENTS.get(name)
    if client is None:
        client = ActionClient(node, action_type, name)
        if not client.wait_for_server(timeout_sec=10.0):
            raise SarathiError(
                f"{name} is not available",
                code=ErrorCode.NOT_READY,
                hint=f"is the {component} component active? see './sarathi status {component}'",
            )
        time.sleep(0.3)
        _CLIENTS[name] = client
    result = result_of(client, goal, timeout_s, feedback)
    if result is None:
        raise SarathiError(f"{name} gave no result within {timeout_s:.0f} s", code=ErrorCode.TIMEOUT)
    return result


#: behind the appendix B cylinder seen from the robot, at its height (tcp at (0.75, 0.24, 0.47) m);
#: the straight joint-space line from home runs through the cylinder
BEHIND_CYLINDER = [-0.173, 0.392, -0.284, 0.041, -1.492, 0.0]
#: the two key points on the way: a tcp pose to the robot's left (reached through IK), then a joint position
VIA_POSE_JOINTS = [0.6, -1.3, 1.6, 0.0, 0.9, 0.0]
VIA_JOINTS = [0.3, -1.8, 1.9, 0.0, 1.2, 0.0]


#: fraction of the joint velocity and acceleration limits of the demo's motions
SCALING = 0.5


def move_behind_the_cylinder(graph) -> Any | None:
    """Home, then move_to through a Cartesian and a joint key point to a tcp pose behind the cylinder;
    the MoveTo result, or None if a step failed (what failed is printed)."""
    from sensor_msgs.msg import JointState

    from sarathi_msgs.action import GotoPosition, MoveTo
    from sarathi_msgs.msg import KeyPoint
    from sarathi_msgs.srv import SolveFK

    goal = GotoPosition.Goal(velocity_scaling=SCALING, timeout=60.0)
    goal.target.type, goal.target.positions = KeyPoint.JOINT, HOME
    moved = _goto(graph.node, goal)
    if moved.error_code.val != ErrorCode.SUCCESS:  # e.g. a link hiccup while everything starts
        time.sleep(1.0)
        moved = _goto(graph.node, goal)
    if moved.error_code.val != ErrorCode.SUCCESS:
        print(f"  could not go home first: {moved.error_code.message} (hint: {moved.error_code.hint})")
        return None
    poses = []
    for q in (VIA_POSE_JOINTS, BEHIND_CYLINDER):
        fk = graph.call(SolveFK, "/sarathi/solve_fk", SolveFK.Request(joint_state=JointState(position=q)))
        if fk.error_code.val != ErrorCode.SUCCESS:
            print(f"  forward kinematics failed: {fk.error_code.message}")
            return None
        poses.append(KeyPoint(type=KeyPoint.CARTESIAN, pose=fk.poses[0]))
    key_points = [poses[0], KeyPoint(type=KeyPoint.JOINT, positions=VIA_JOINTS), poses[1]]
    where = ", ".join(
        f"({p.pose.pose.position.x:.2f}, {p.pose.pose.position.y:.2f}, {p.pose.pose.position.z:.2f}) m" for p in poses
    )
    print(
        f"\nmove_to from home through a tcp pose, a joint position and to a tcp pose behind the appendix B "
        f"cylinder (poses {where}):"
    )
    stages: list[str] = []

    def progress(message) -> None:
        if not stages or stages[-1] != message.feedback.stage_name:
            stages.append(message.feedback.stage_name)
            print(f"  {message.feedback.stage_name} ...", flush=True)

    goal = MoveTo.Goal(key_points=key_points, velocity_scaling=SCALING, acceleration_scaling=SCALING)
    result = _action(graph.node, MoveTo, "/sarathi/move_to", goal, 180.0, "command_processor", feedback=progress)
    if result.error_code.val != ErrorCode.SUCCESS:
        print(f"  FAILED: {result.error_code.message} (hint: {result.error_code.hint})")
        return None
    print(
        f"  planned by {result.planner} in {result.planning_time * 1000:.0f} ms: {len(result.planned_path.points)} "
        f"waypoints, every edge certified collision-free"
    )
    print(
        f"  timed by {result.trajectory_generator}: {result.trajectory_duration:.2f} s "
        f"(computed in {result.timing_time * 1000:.0f} ms)"
    )
    print(
        f"  executed by {result.controller} in {result.execution_time:.2f} s; final joint error "
        f"{result.final_position_error * 1000:.2f} mrad"
    )
    return result


# ------------------------------------------------------------------ recording and plots
REPORTER = "/sarathi/reporter"
TRAJECTORY_GENERATOR = "/sarathi/trajectory_generator"
#: the action whose goals mark an execution in the bag (the command processor's request to the controller)
EXECUTE_PATH = "/sarathi/execute_path"
#: the execution plot shows this much of the recording before the execution starts and after it ends, s
PLOT_MARGIN_S = 0.5
#: the recording runs on this long after the motion, so that the bag holds the robot at rest, s
TAIL_S = 0.5


def run_folder(out: str | None, now: datetime.datetime | None = None) -> pathlib.Path:
    """The folder of the run's bag and plots: `out`, or ``$SARATHI_STATE_DIR/runs/demo-<local time>``
    (``_2``, ... appended if taken); created.

    Raises:
        RecordingError: INVALID_PARAMETER if it cannot be created or written to.
    """
    from sarathi_core.framework.settings import state_dir
    from sarathi_core.reporter.recording import check_writable, new_bag_path

    return check_writable(out if out is not None else new_bag_path(state_dir() / "runs", now, prefix="demo-"))


def recording_into(config, folder: pathlib.Path):
    """`config` with the reporter's bags going into `folder` and its recording off until the demo starts it.

    Raises:
        SarathiError: NOT_AVAILABLE if the config runs no reporter.
    """
    reporter = config.component("reporter")
    if reporter is None:
        raise SarathiError(
            f"{config.source} runs no reporter, which records",
            code=ErrorCode.NOT_AVAILABLE,
            hint="add 'reporter:' to the config's components",
        )
    changed = dataclasses.replace(reporter, parameters={**reporter.parameters, "bag_dir": str(folder), "record": False})
    return dataclasses.replace(
        config, components=tuple(changed if c.name == "reporter" else c for c in config.components)
    )


def _values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def start_recording(graph) -> pathlib.Path:
    """Switch the reporter's recording on (its ``record`` parameter); the bag's directory.

    Raises:
        SarathiError: the reporter refused, or did not start a recording (its last error says why).
    """
    from sarathi_core.cli import params

    params.set_(graph, REPORTER, "record", "true")
    status = graph.status(REPORTER)
    path = _values(status).get("recording", "off")
    if path == "off":
        raise _reporter_failed(status, "did not start recording", "see './sarathi status reporter' and its log")
    return pathlib.Path(path)


def stop_recording(graph, bag: pathlib.Path) -> None:
    """Switch the reporter's recording off; the bag is closed when this returns.

    Raises:
        SarathiError: the reporter did not close the bag.
    """
    from sarathi_core.cli import params

    params.set_(graph, REPORTER, "record", "false")
    if not (bag / "metadata.yaml").is_file():
        raise _reporter_failed(
            graph.status(REPORTER),
            f"did not close the bag {bag}",
            "see the reporter's log; 'mcap recover' saves what an unclosed MCAP file holds",
        )


def _reporter_failed(status, what: str, hint: str) -> SarathiError:
    """The reporter's failure to do `what`, with its last error's reason and hint (else `hint`)."""
    return SarathiError(
        f"the reporter {what}: {status.last_error.message or 'no reason given'}",
        code=ErrorCode.FAILURE,
        hint=status.last_error.hint or hint,
    )


def robot_description(graph, timeout_s: float = 5.0) -> str:
    """The URDF on /robot_description (latched).

    Raises:
        SarathiError: TIMEOUT if nothing came within `timeout_s`.
    """
    from std_msgs.msg import String

    from sarathi_core.ros.qos import LATCHED

    got: list[str] = []
    arrived = threading.Event()
    subscription = graph.node.create_subscription(
        String, "/robot_description", lambda msg: (got.append(msg.data), arrived.set()), LATCHED
    )
    try:
        if not arrived.wait(timeout_s):
            raise SarathiError(
                f"nothing on /robot_description within {timeout_s:g} s",
                code=ErrorCode.TIMEOUT,
                hint="is the robot component active? it publishes the robot's description",
            )
    finally:
        graph.node.destroy_subscription(subscription)
    return got[0]


def _parameter(graph, node: str, name: str) -> Any:
    """The value of one parameter, None if `node` has no such parameter."""
    from sarathi_core.cli.params import value_of

    values = graph.get_parameters(node, [name])
    return value_of(values[0]) if values else None


def timing_limits(graph, urdf: str, joint_names, generator: str, velocity_scaling: float, acceleration_scaling: float):
    """The limits the trajectory generator timed a trajectory of `joint_names` within: the URDF's
    velocity limits and its acceleration rule (``acceleration_ratio``, ``acceleration_limits``),
    scaled as the request was, and `generator`'s jerk limits (None if it keeps none)."""
    from sarathi_core.robot.limits import RobotLimits

    robot = RobotLimits.from_urdf(urdf)
    acceleration = robot.acceleration(
        _parameter(graph, TRAJECTORY_GENERATOR, "acceleration_ratio"),
        _parameter(graph, TRAJECTORY_GENERATOR, "acceleration_limits") or (),
    )
    limits = robot.for_joints(list(joint_names), acceleration, velocity_scaling, acceleration_scaling)
    jerk_ratio = _parameter(graph, TRAJECTORY_GENERATOR, f"{generator}.jerk_ratio") or 0.0
    return limits, (np.asarray(limits.acceleration) * jerk_ratio if jerk_ratio > 0.0 else None)


@dataclasses.dataclass(frozen=True)
class ExecutedMotion:
    """What a bag holds of one execution.

    Attributes:
        times_s: shape (m,), s from the start of the execution (the controller's receipt of the goal),
            from `PLOT_MARGIN_S` before it to as much after its end; the robot's own stamps.
        positions: shape (m, dof), rad, the joints asked for, in their order.
        duration_s: from the goal's receipt to its result, s.
        controller: the controller that executed it ("" if the bag does not say).
    """

    times_s: np.ndarray
    positions: np.ndarray
    duration_s: float
    controller: str


def executed_motion(bag_path: str | pathlib.Path, joint_names) -> ExecutedMotion:
    """The last execution of a path in the bag (an ``/sarathi/execute_path`` goal and its result)
    and the robot's ``/joint_states`` of `joint_names` while it ran. No ROS needed.

    Raises:
        RecordingError: not a readable bag.
        SarathiError: INVALID_REQUEST if the bag holds no finished execution, or no joint states of
            these joints while it ran.
    """
    from sarathi_core.reporter import request_log
    from sarathi_core.reporter.recording import Bag

    goal_topics = [f"{EXECUTE_PATH}/_action/{role}/_service_event" for role in ("send_goal", "get_result")]
    with Bag(bag_path) as bag:
        topics = bag.topics
        store = bag.typestore()
        events = (
            (t, topics[t].type_name, store.deserialize_cdr(d, topics[t].type_name))
            for t, _stamp, d in bag.messages([t for t in goal_topics if t in topics])
        )
        runs = [
            r
            for r in request_log.collect(events, since_ns=bag.started_ns)
            if r.kind == request_log.RequestKind.GOAL and r.answered_ns is not None
        ]
        if not runs:
            raise SarathiError(
                f"{bag.path} holds no finished {EXECUTE_PATH} goal",
                code=ErrorCode.INVALID_REQUEST,
                hint="record while the robot moves, with the reporter's record_requests on",
            )
        run = runs[-1]
        begin_ns, end_ns = run.stamp_ns - int(PLOT_MARGIN_S * 1e9), run.answered_ns + int(PLOT_MARGIN_S * 1e9)
        stamps, rows = [], []
        type_name = topics["/joint_states"].type_name if "/joint_states" in topics else ""
        for _topic, _received, data in bag.messages(["/joint_states"]):
            msg = store.deserialize_cdr(data, type_name)
            stamp_ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            if not begin_ns <= stamp_ns <= end_ns or not set(joint_names) <= set(msg.name):
                continue
            index = {name: k for k, name in enumerate(msg.name)}
            stamps.append(stamp_ns)
            rows.append([msg.position[index[name]] for name in joint_names])
    if not stamps:
        raise SarathiError(
            f"{bag.path} holds no /joint_states of {', '.join(joint_names)} while the path was executed",
            code=ErrorCode.INVALID_REQUEST,
            hint="record /joint_states (the reporter's record_topics)",
        )
    order = np.argsort(stamps, kind="stable")
    times = (np.asarray(stamps, dtype=np.int64)[order] - run.stamp_ns) * 1e-9
    controller = getattr(run.answer, "controller", "") or ""
    return ExecutedMotion(
        times, np.asarray(rows, dtype=float)[order], (run.answered_ns - run.stamp_ns) * 1e-9, controller
    )


def failed(what: str, exc: Exception) -> str:
    """The summary's line for `what` (``recording``, ``limits plot``, ...) that failed with `exc`."""
    if isinstance(exc, SarathiError):
        return f"{what} FAILED: {exc.message} (hint: {exc.hint})"
    return f"{what} FAILED: {exc} (hint: is the run folder writable, and the disk not full?)"


def write_run_plots(
    folder: pathlib.Path, result, limits, jerk_limits, bag: pathlib.Path | None, problems: list[str]
) -> list[tuple[pathlib.Path, str]]:
    """The plots of one move_to `result` in `folder`: the executed joint positions against the planned
    trajectory (from the `bag`, if there is one) and the trajectory against its `limits`.
    (path, what it shows) of each plot written; what could not be drawn is added to `problems`."""
    from sarathi_core import plots
    from sarathi_core.client.messages import trajectory_of

    planned = timed = trajectory_of(result.trajectory)
    names = list(timed.joint_names)
    written = []
    if bag is not None:
        try:
            motion = executed_motion(bag, names)
            note = (
                f"executed by {motion.controller or result.controller} in {motion.duration_s:.2f} s, "
                f"recorded in {bag.name}"
            )
            path = plots.write_execution_plot(
                planned, motion.times_s, motion.positions, names, folder / "execution.png", note
            )
            written.append((path, "the executed joint positions against the planned trajectory"))
        except (SarathiError, OSError) as exc:
            problems.append(failed("execution plot", exc))
    if timed.velocities.shape[0] == 0 or timed.accelerations.shape[0] == 0:
        problems.append(
            "limits plot FAILED: the trajectory has no velocities or accelerations (hint: time it "
            "with a trajectory generator)"
        )
        return written
    generator = result.trajectory_generator or "trajectory"
    scaling = "" if np.isclose(SCALING, 1.0) else f" x {SCALING:g}"
    try:
        for path in plots.write_plots(
            {generator: planned},
            limits,
            names,
            folder,
            {generator: jerk_limits},
            f"the demo's move_to, joint limits{scaling}",
            comparison=False,
        ):
            written.append(
                (path, f"the trajectory's position, velocity, acceleration and jerk against the limits{scaling}")
            )
    except (SarathiError, OSError) as exc:
        problems.append(failed("limits plot", exc))
    return written


def run(graph, folder: pathlib.Path | None, record: bool = True, problems: list[str] | None = None) -> bool:
    """The demo's motion, recorded by the reporter (if `record`) into `folder` and plotted there
    (None: neither); prints what it did, where the bag and the plots are, and what failed (with
    `problems` found before). Whether the motion succeeded."""
    from sarathi_core.reporter.recording import Bag

    bag, problems = None, list(problems or [])
    if folder is not None and record:
        try:
            bag = start_recording(graph)
        except SarathiError as exc:
            problems.append(failed("recording", exc))
    try:
        result = move_behind_the_cylinder(graph)
    except SarathiError as exc:
        print(f"  FAILED: {exc.message} (hint: {exc.hint})")
        result = None
    finally:
        if bag is not None:
            time.sleep(TAIL_S)
            try:
                stop_recording(graph, bag)
            except SarathiError as exc:
                problems.append(failed("recording", exc))
                bag = None
    print("\nsummary:")
    print(f"  motion {'succeeded' if result is not None else 'FAILED'}")
    if bag is not None:
        try:
            with Bag(bag) as recorded:
                counts = {t: info.message_count for t, info in recorded.topics.items()}
                span_s = (recorded.end_ns - recorded.start_ns) * 1e-9
            print(f"  recorded to {bag}")
            print(
                f"    {sum(counts.values())} messages on {len(counts)} topics over {span_s:.1f} s "
                f"(/joint_states: {counts.get('/joint_states', 0)}); './sarathi replay {bag}' plays it"
            )
        except SarathiError as exc:
            problems.append(failed("recording", exc))
            bag = None
    if result is not None and folder is not None:
        written = []
        try:
            limits, jerk = timing_limits(
                graph,
                robot_description(graph),
                result.trajectory.joint_names,
                result.trajectory_generator,
                SCALING,
                SCALING,
            )
            written = write_run_plots(folder, result, limits, jerk, bag, problems)
        except (SarathiError, OSError) as exc:
            problems.append(failed("plots", exc))
        if written:
            print(f"  plots in {folder}")
            for path, what in written:
                print(f"    {path.name}: {what}")
    for problem in problems:
        print(f"  ! {problem}")
    return result is not None
