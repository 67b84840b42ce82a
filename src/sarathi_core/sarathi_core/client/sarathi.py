"""`Sarathi`: a client of a running Sarathi system (thesis 5.7, libsarathi), over its public ROS interface.

It owns an rclpy context, a node and an executor thread (through `GraphClient`), keeps
one client per action and service, and turns every answer into a result dataclass or
an exception: each failure raises the `SarathiError` subclass of its error code (see
`sarathi_core.framework.errors.ERROR_CLASSES`) with the framework's message and hint.
Arguments are checked here before anything is sent.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import pathlib
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import yaml
from action_msgs.msg import GoalStatus
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_core.client import messages as m
from sarathi_core.client import types as t
from sarathi_core.framework.errors import (
    ERROR_CLASSES,
    CommunicationError,
    ErrorCode,
    InvalidRequestError,
    InvalidSceneError,
    NotReadyError,
    SarathiError,
    SarathiTimeout,
    error_for,
)
from sarathi_core.ros.actions import ActionClient
from sarathi_core.ros.graph import NAMESPACE, GraphClient
from sarathi_msgs.action import ExecutePath, FreeMotion, MoveTo, PlanPath
from sarathi_msgs.srv import GetPosition, GetScene, GetStatus, SetScene, SolveFK, SolveIK

#: what to do when nothing runs
START_HINT = "start it with './sarathi up' (config/sim.yaml) or './sarathi demo'"
#: how long the graph must stay unchanged before its node list counts, s
SETTLE_S = 0.3
#: how long the settling probe (the component's get_status) may take on a loaded machine, s
PROBE_S = 10.0
#: a server unseen this long while its goal runs has gone away, s
GONE_AFTER_S = 3.0
_instances = itertools.count()
logger = logging.getLogger(__name__)

FeedbackCallback = Callable[[t.Feedback], None]


def _mapped(exc: SarathiError) -> SarathiError:
    """`exc` as the subclass its code raises (GraphError and the CLI's errors carry only a code)."""
    wanted = ERROR_CLASSES.get(exc.code, SarathiError)
    return exc if type(exc) is wanted else error_for(exc.code, exc.message, exc.hint)


def _check(error_code: Any) -> None:
    if error_code.val not in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS):
        raise error_for(error_code.val, error_code.message, error_code.hint)


def _plugin(name: str, what: str) -> str:
    if not isinstance(name, str):
        raise InvalidRequestError(
            f"{what} must be a plugin name (a string), not {name!r}",
            hint="empty = the component's `plugin` parameter; './sarathi plugins' lists them",
        )
    return name


class ActionHandle:
    """A goal on its way (what a call with ``wait=False`` returns).

    `result()` waits for the outcome and returns the call's result or raises its error;
    `cancel()` asks the server to stop (the robot is brought to rest) and waits for the end;
    `feedback` is the latest progress (`Feedback`, None before the first). Callbacks given
    as ``on_feedback`` run in the client's executor thread: keep them short.
    """

    def __init__(
        self,
        client: ActionClient,
        name: str,
        goal: Any,
        convert: Callable[[Any], Any],
        to_feedback: Callable[[Any], t.Feedback],
        on_feedback: FeedbackCallback | None,
        timeout_s: float,
    ) -> None:
        self.name = name
        self._client, self._convert, self._to_feedback = client, convert, to_feedback
        self._on_feedback, self._timeout_s = on_feedback, timeout_s
        self._feedback: t.Feedback | None = None
        self._done = threading.Event()
        self._response: Any = None
        self._outcome: tuple[Any, SarathiError | None] | None = None
        taken, holder = threading.Event(), {}

        def sent(future: Any) -> None:
            holder["future"] = future
            taken.set()

        client.send_goal_async(goal, feedback_callback=self._feedback_message).add_done_callback(sent)
        if not taken.wait(timeout_s):
            raise SarathiTimeout(
                f"{name} did not take the goal within {timeout_s:.1f} s",
                hint="the goal may run all the same: see './sarathi status'",
            )
        if holder["future"].exception() is not None:
            raise CommunicationError(f"sending the goal to {name} failed: {holder['future'].exception()}")
        self._handle = holder["future"].result()
        if not self._handle.accepted:
            raise SarathiError(
                f"{name} refused the goal",
                hint="Sarathi's servers take every goal: is this Sarathi's server? see './sarathi status'",
            )
        self._handle.get_result_async().add_done_callback(self._finished)

    def _feedback_message(self, message: Any) -> None:
        self._feedback = self._to_feedback(message.feedback)
        if self._on_feedback is not None:
            try:
                self._on_feedback(self._feedback)
            except Exception:  # noqa: BLE001 (a user's callback must not stop the executor)
                self._on_feedback = None
                logger.exception("on_feedback of %s raised; it is not called again for this goal", self.name)

    def _finished(self, future: Any) -> None:
        self._response = future.result()
        self._done.set()

    @property
    def feedback(self) -> t.Feedback | None:
        """The latest feedback, None before the first."""
        return self._feedback

    def done(self) -> bool:
        """True once the goal has ended (succeeded, failed or cancelled)."""
        return self._done.is_set()

    def _wait(self, timeout_s: float | None) -> None:
        """Until the goal ends; SarathiTimeout after `timeout_s`, CommunicationError if the server goes away."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        unseen_since = None
        while not self._done.wait(0.1):
            now = time.monotonic()
            if deadline is not None and now > deadline:
                raise SarathiTimeout(
                    f"{self.name}: no result within {timeout_s:.1f} s",
                    hint="the goal is still running: wait longer, or cancel() it",
                )
            if self._client.server_is_ready():
                unseen_since = None
            elif unseen_since is None:
                unseen_since = now
            elif now - unseen_since > GONE_AFTER_S:
                raise CommunicationError(
                    f"{self.name} went away while the goal ran",
                    hint="its component may have crashed: see './sarathi status' and its log",
                )

    def result(self, timeout: float | None = None) -> Any:
        """The call's result once the goal ends (waiting up to `timeout` s; None: as long as it runs).

        Raises:
            the SarathiError subclass of the goal's error code (CancelledError once cancelled),
            SarathiTimeout if `timeout` passes first (the goal keeps running).
        """
        self._wait(timeout)
        if self._outcome is None:
            status, result = self._response.status, self._response.result
            code = result.error_code
            if status == GoalStatus.STATUS_SUCCEEDED and code.val in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS):
                self._outcome = (self._convert(result), None)
            elif code.val not in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS):
                self._outcome = (None, error_for(code.val, code.message, code.hint))
            elif status == GoalStatus.STATUS_CANCELED:
                self._outcome = (
                    None,
                    error_for(
                        ErrorCode.CANCELLED, f"{self.name}: the goal was cancelled", "send a new goal when ready"
                    ),
                )
            else:
                self._outcome = (
                    None,
                    SarathiError(
                        f"{self.name}: the goal ended with status {status} and no error code",
                        hint="see the component's log",
                    ),
                )
        value, error = self._outcome
        if error is not None:
            raise error
        return value

    def cancel(self, timeout: float | None = None) -> bool:
        """Ask the server to cancel the goal and wait (up to `timeout` s) until it has ended.

        Returns True if the goal ended cancelled, False if it had ended before the cancel took effect.
        """
        if not self._done.is_set():
            answered = threading.Event()
            self._handle.cancel_goal_async().add_done_callback(lambda _f: answered.set())
            if not answered.wait(self._timeout_s):
                raise SarathiTimeout(
                    f"{self.name} did not answer the cancel request within {self._timeout_s:.1f} s",
                    hint="the robot may still move: call stop()",
                )
        self._wait(timeout)
        return self._response.status == GoalStatus.STATUS_CANCELED


class Sarathi:
    """A connection to a running Sarathi system. Use as a context manager, or call `close()`.

    Every call blocks until its answer by default; the action calls (`move_to`, `plan`,
    `execute`, `free_motion`) take ``wait=False`` and then return an `ActionHandle`.

    Args:
        timeout_s: longest wait, s, for a server to be found (at most 5 s of it: discovery on
            loopback takes up to ~3 s) and for a query's answer or a goal's acceptance. A motion
            itself is waited for as long as it runs (its components have their own time limits).
        name: prefix of this client's node name (under /sarathi).

    Raises (every call): NotReadyError when the server is not running (with a hint how to
    start Sarathi), InvalidRequestError (or a subclass) for arguments refused before anything is
    sent, and for the framework's answers the subclass of its error code.
    """

    def __init__(self, timeout_s: float = 10.0, name: str = "sarathi_client") -> None:
        if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
            raise InvalidRequestError(f"timeout_s {timeout_s!r} must be a time > 0 s", hint="e.g. 10.0")
        self.timeout_s = float(timeout_s)
        self._graph = GraphClient(f"{name}_{next(_instances)}")
        self._actions: dict[str, ActionClient] = {}
        self._ready: set[str] = set()
        self._lock = threading.Lock()
        self._closed = False

    def close(self) -> None:
        """Disconnect. Goals still running (``wait=False``) keep running."""
        if self._closed:
            return
        self._closed = True
        for client in self._actions.values():
            client.destroy()
        self._graph.close()

    def __enter__(self) -> Sarathi:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ------------------------------------------------------------- plumbing
    @property
    def _discovery_s(self) -> float:
        return min(self.timeout_s, 5.0)

    def _not_running(self, name: str, component: str) -> NotReadyError:
        if not self._graph.sarathi_nodes(settle_s=SETTLE_S):
            return NotReadyError(
                f"Sarathi is not running ({name} was not found within {self._discovery_s:.0f} s)", hint=START_HINT
            )
        return NotReadyError(
            f"{name} is not available: the {component} component is not running",
            hint=f"the system config must list {component}; './sarathi status' shows what runs",
        )

    def _discovered(self, wait: Callable[[float], bool], component: str) -> bool:
        """`wait(s)` for a server, for `_discovery_s`; for the rest of `timeout_s` too if any
        Sarathi node is up (a system still starting, or a loaded machine, announces its servers
        after its nodes, and a new client may see some nodes seconds before the others)."""
        if wait(self._discovery_s):
            return True
        remaining = self.timeout_s - self._discovery_s
        if remaining <= 0 or not self._graph.sarathi_nodes(settle_s=SETTLE_S):
            return False
        return wait(remaining)

    def _settle(self, component: str) -> None:
        """Before the first call that must not be repeated (a goal, a scene change) on a new client:
        wait until the component's process has matched this client (`GraphClient.matched`; a fixed
        sleep was not enough on a loaded machine). No answer: the call itself says why."""
        self._graph.matched(f"{NAMESPACE}/{component}", PROBE_S)

    def _action(self, action_type: type, name: str, component: str) -> ActionClient:
        with self._lock:
            client = self._actions.get(name)
            if client is None:
                client = self._actions[name] = ActionClient(self._graph.node, action_type, name)
        if name not in self._ready:
            if not self._discovered(lambda s: client.wait_for_server(timeout_sec=s), component):
                raise self._not_running(name, component)
            self._settle(component)
            self._ready.add(name)
        return client

    def _call(self, srv_type: type, name: str, request: Any, component: str, repeatable: bool) -> Any:
        """The answer of service `name`, its error code checked. `repeatable`: asked again if lost."""
        if name not in self._ready:
            if not self._discovered(lambda s: self._graph.wait_service(name, srv_type, s), component):
                raise self._not_running(name, component)
            if not repeatable:
                self._settle(component)
            self._ready.add(name)
        try:
            response = self._graph.call(srv_type, name, request, self.timeout_s, attempts=3 if repeatable else 1)
        except SarathiError as exc:
            raise _mapped(exc) from None
        if hasattr(response, "error_code"):
            _check(response.error_code)
        return response

    def _goal(
        self,
        action_type: type,
        name: str,
        component: str,
        goal: Any,
        convert: Callable[[Any], Any],
        to_feedback: Callable[[Any], t.Feedback],
        on_feedback: FeedbackCallback | None,
        wait: bool,
    ) -> Any:
        handle = ActionHandle(
            self._action(action_type, name, component), name, goal, convert, to_feedback, on_feedback, self.timeout_s
        )
        if not wait:
            return handle
        try:
            return handle.result()
        except KeyboardInterrupt:  # Ctrl-C in a blocking call stops what it started
            handle.cancel(timeout=10.0)
            raise

    # --------------------------------------------------------------- motion
    def move_to(
        self,
        *key_points: Any,
        planner: str = "",
        generator: str = "",
        controller: str = "",
        velocity_scaling: float = 0.0,
        acceleration_scaling: float = 0.0,
        planning_time: float = 0.0,
        plan_only: bool = False,
        start: Any = None,
        on_feedback: FeedbackCallback | None = None,
        wait: bool = True,
    ) -> t.MoveResult | ActionHandle:
        """Plan a collision-free path through `key_points` (in order; the last is the destination), time
        it and move the robot along it (``/sarathi/move_to``).

        Args:
            key_points: `joint(...)`, `pose(...)`, or plain lists of joint values (rad).
            planner, generator, controller: plugins for this request; "" = each component's own.
            velocity_scaling, acceleration_scaling: fractions of the joint limits in [0, 1]; 0 = the
                command processor's default (acceleration: as velocity).
            planning_time: s; 0 = the planner's default.
            plan_only: plan and time, do not move (the result's path and trajectory can go to `execute`).
            start: joint values to plan from; None = the robot's current state.
            on_feedback: called with each `Feedback` (stages queued, planning, timing, executing).
        """
        points = t.key_points(key_points, "move_to")
        goal = MoveTo.Goal(
            key_points=[m.key_point_msg(p) for p in points],
            start_state=m.joint_state_msg(t.start_state(start)),
            planner=_plugin(planner, "planner"),
            trajectory_generator=_plugin(generator, "generator"),
            controller=_plugin(controller, "controller"),
            velocity_scaling=t.check_scaling(velocity_scaling, "velocity_scaling"),
            acceleration_scaling=t.check_scaling(acceleration_scaling, "acceleration_scaling"),
            allowed_planning_time=t.check_non_negative(planning_time, "planning_time"),
            plan_only=bool(plan_only),
        )
        return self._goal(
            MoveTo,
            f"{NAMESPACE}/move_to",
            "command_processor",
            goal,
            lambda result: _move_result(result, goal.plan_only),
            lambda f: m.feedback(f.stage_name, f.progress, f.tracking_error, f.actual),
            on_feedback,
            wait,
        )

    def plan(
        self,
        *key_points: Any,
        planner: str = "",
        planning_time: float = 0.0,
        start: Any = None,
        on_feedback: FeedbackCallback | None = None,
        wait: bool = True,
    ) -> t.PlanResult | ActionHandle:
        """A collision-free path through `key_points` from `start` (default: the robot's state), nothing
        moved (``/sarathi/plan_path``); `planning_time` s, 0 = the planner's default."""
        points = t.key_points(key_points, "plan")
        goal = PlanPath.Goal(
            key_points=[m.key_point_msg(p) for p in points],
            start_state=m.joint_state_msg(t.start_state(start)),
            planner=_plugin(planner, "planner"),
            allowed_planning_time=t.check_non_negative(planning_time, "planning_time"),
        )
        count = len(points)
        return self._goal(
            PlanPath,
            f"{NAMESPACE}/plan_path",
            "path_planner",
            goal,
            _plan_result,
            lambda f: m.feedback("planning", min(1.0, (f.key_point + 0.5) / count), detail=f.status),
            on_feedback,
            wait,
        )

    def execute(
        self,
        path_or_trajectory: Any,
        controller: str = "",
        velocity_scaling: float = 0.0,
        joint_names: Sequence[str] = (),
        on_feedback: FeedbackCallback | None = None,
        wait: bool = True,
    ) -> t.ExecuteResult | ActionHandle:
        """Move the robot along a path (``/sarathi/execute_path``); it must start near the robot.

        Args:
            path_or_trajectory: a `MoveResult` (its path and its trajectory: what ``move_to(...,
                plan_only=True)`` returns), a `PlanResult` (the path; a trajectory controller has it
                timed), an array of waypoints, shape (n, dof), rad, of `joint_names` (default: the
                active joints), or a `Trajectory` (sent as a timed path: for a trajectory controller,
                e.g. ``controller="trajectory_tracking"``; a path controller would stop at every sample).
            controller: plugin for this request; "" = the motion controller's own.
            velocity_scaling: fraction of the joint velocity limits in [0, 1]; 0 = the controller's default.
        """
        path, trajectory = _execute_input(path_or_trajectory, joint_names)
        goal = ExecutePath.Goal(
            path=path,
            trajectory=trajectory,
            controller=_plugin(controller, "controller"),
            velocity_scaling=t.check_scaling(velocity_scaling, "velocity_scaling"),
        )
        return self._goal(
            ExecutePath,
            f"{NAMESPACE}/execute_path",
            "motion_controller",
            goal,
            _execute_result,
            lambda f: m.feedback("executing", f.progress, f.tracking_error, f.actual),
            on_feedback,
            wait,
        )

    def free_motion(
        self,
        positions: Any,
        velocity_scaling: float = 0.0,
        skip_collision_check: bool = False,
        on_feedback: FeedbackCallback | None = None,
        wait: bool = True,
    ) -> t.FreeMotionResult | ActionHandle:
        """Move straight in joint space to `positions` (rad; a `joint(...)` to name the joints), bypassing
        planning (``/sarathi/free_motion``). The straight line is checked for collisions first unless
        `skip_collision_check`; the limits always apply."""
        target = positions if isinstance(positions, t.JointKeyPoint) else t.joint(positions)
        goal = FreeMotion.Goal(
            joint_names=list(target.names),
            positions=target.positions.tolist(),
            velocity_scaling=t.check_scaling(velocity_scaling, "velocity_scaling"),
            skip_collision_check=bool(skip_collision_check),
        )
        return self._goal(
            FreeMotion,
            f"{NAMESPACE}/free_motion",
            "free_motion",
            goal,
            _free_motion_result,
            lambda f: m.feedback("moving", f.progress, actual=f.actual),
            on_feedback,
            wait,
        )

    def stop(self) -> str:
        """Stop the robot now (``/sarathi/stop``); the robot component's answer."""
        response = self._call(Trigger, f"{NAMESPACE}/stop", Trigger.Request(), "robot", repeatable=True)
        if not response.success:
            raise SarathiError(f"the robot did not stop: {response.message}", hint="see './sarathi status robot'")
        return response.message

    def reset(self, robot: bool = False) -> str:
        """Clear the latched fault (``/sarathi/reset``), once its cause is gone; `robot`: also reset the
        robot's link first (``/sarathi/robot/reset``). The event processor's answer."""
        if robot:
            link = self._call(Trigger, f"{NAMESPACE}/robot/reset", Trigger.Request(), "robot", repeatable=True)
            if not link.success:
                raise CommunicationError(
                    f"the robot did not reset: {link.message}", hint="check that the robot servers run and answer"
                )
        answer = self._call(Trigger, f"{NAMESPACE}/reset", Trigger.Request(), "event_processor", repeatable=True)
        return answer.message

    # ---------------------------------------------------------------- scene
    def set_scene(self, file_or_objects: Any, mode: str = "replace") -> t.SceneChange:
        """Load a scene file (YAML or Open Inventor, a path on this machine) or put obstacles
        (`box(...)`, `sphere(...)`, `cylinder(...)`, one or a list) into the planning scene.

        Args:
            mode: "replace" (the new obstacles replace every obstacle) or "add" (added, or replacing
                those with the same id).
        """
        modes = {"replace": SetScene.Request.REPLACE, "add": SetScene.Request.ADD}
        if mode not in modes:
            raise InvalidRequestError(
                f"mode {mode!r} is not one of {', '.join(modes)}",
                hint="'replace' replaces every obstacle, 'add' adds to them",
            )
        request = SetScene.Request(mode=modes[mode])
        if isinstance(file_or_objects, (str, os.PathLike)):
            path = pathlib.Path(file_or_objects).expanduser().resolve()
            if not path.is_file():
                raise InvalidSceneError(
                    f"no scene file {path}", hint="give the path of a YAML (.yaml) or Open Inventor (.iv) scene file"
                )
            request.file_path = str(path)
        else:
            request.objects = [m.obstacle_msg(o) for o in t.obstacles(file_or_objects)]
        response = self._call(SetScene, f"{NAMESPACE}/set_scene", request, "path_planner", repeatable=False)
        return t.SceneChange(tuple(response.object_ids), int(response.revision))

    def remove_objects(self, *ids: str) -> t.SceneChange:
        """Take the obstacles `ids` out of the planning scene (every other one stays as it is)."""
        if not ids or not all(isinstance(i, str) and i for i in ids):
            raise InvalidRequestError(
                f"give the ids of the obstacles to remove, not {ids!r}", hint="get_scene().ids() lists them"
            )
        scene = self._call(GetScene, f"{NAMESPACE}/get_scene", GetScene.Request(), "path_planner", repeatable=True)
        present = [o.id for o in scene.objects]
        missing = [i for i in ids if i not in present]
        if missing:
            raise InvalidSceneError(
                f"no obstacle {', '.join(repr(i) for i in missing)} in the scene",
                hint=f"obstacles: {', '.join(present) or 'none'}",
            )
        request = SetScene.Request(mode=SetScene.Request.REPLACE, objects=[o for o in scene.objects if o.id not in ids])
        response = self._call(SetScene, f"{NAMESPACE}/set_scene", request, "path_planner", repeatable=False)
        return t.SceneChange(tuple(response.object_ids), int(response.revision))

    def get_scene(self) -> t.Scene:
        """The planning scene: obstacles (in the robot's base frame), revision, the robot's held state."""
        response = self._call(GetScene, f"{NAMESPACE}/get_scene", GetScene.Request(), "path_planner", repeatable=True)
        return t.Scene(
            response.robot_name,
            response.base_frame,
            int(response.revision),
            tuple(m.obstacle_of(o) for o in response.objects),
            tuple(response.robot_state.name),
            t.frozen(list(response.robot_state.position)),
        )

    # --------------------------------------------------------------- status
    def status(self, component: str | None = None) -> t.SystemStatus | t.ComponentInfo:
        """Every component's status and the latched fault (from the event processor), or one
        component's own status (`component`: ``robot`` or ``/sarathi/robot``)."""
        if component is None:
            response = self._call(
                GetStatus, f"{NAMESPACE}/get_status", GetStatus.Request(), "event_processor", repeatable=True
            )
            return t.SystemStatus(
                tuple(m.component_info(s) for s in response.components),
                response.fault_active,
                m.error_info(response.fault),
            )
        node = self._resolve(component)
        response = self._call(GetStatus, f"{node}/get_status", GetStatus.Request(), component, repeatable=True)
        return m.component_info(response.components[0])

    def _resolve(self, component: str) -> str:
        if not isinstance(component, str) or not component:
            raise InvalidRequestError(f"a component name is needed, not {component!r}", hint="e.g. 'robot'")
        try:
            return self._graph.resolve(component)
        except SarathiError as exc:
            if not self._graph.sarathi_nodes(settle_s=SETTLE_S):
                raise NotReadyError(f"Sarathi is not running (no component '{component}')", hint=START_HINT) from None
            raise _mapped(exc) from None

    def get_position(self, link: str = "") -> t.Position:
        """The robot's joints (rad, active then passive) and the pose of `link` (default the tcp)
        in its base frame."""
        response = self._call(
            GetPosition, f"{NAMESPACE}/get_position", GetPosition.Request(link_name=link), "robot", repeatable=True
        )
        state = response.joint_state
        return t.Position(tuple(state.name), t.frozen(list(state.position)), m.link_pose(response.pose, link))

    def solve_ik(self, pose: Any, link: str = "", seed: Any = None, max_solutions: int = 1) -> t.IKResult:
        """Joint values that put `link` (default: the pose's link, else the tcp) at `pose` (a `pose(...)`,
        or xyz in m), closest to `seed` (joint values; default the current state) first."""
        target = pose if isinstance(pose, t.PoseKeyPoint) else t.pose(pose)
        if not isinstance(max_solutions, int) or max_solutions < 1:
            raise InvalidRequestError(f"max_solutions {max_solutions!r} must be a whole number >= 1", hint="e.g. 1")
        request = SolveIK.Request(
            link_name=link or target.link,
            max_solutions=max_solutions,
            seed=m.joint_state_msg(t.start_state(seed)),
            position_tolerance=target.position_tolerance,
            orientation_tolerance=target.orientation_tolerance,
        )
        request.pose.pose = m.pose_msg(target.xyz, target.quat_xyzw)
        request.pose.header.frame_id = target.frame
        response = self._call(SolveIK, f"{NAMESPACE}/solve_ik", request, "robot", repeatable=True)
        names = tuple(response.solutions[0].name) if response.solutions else ()
        return t.IKResult(
            names,
            t.frozen([list(s.position) for s in response.solutions]),
            response.position_error,
            response.orientation_error,
        )

    def solve_fk(self, positions: Any, link: str = "") -> t.LinkPose:
        """The pose of `link` (default the tcp) in the base frame for joint values `positions` (rad; the
        active joints, all joints, or a `joint(...)` with names; joints left out keep their current value)."""
        point = positions if isinstance(positions, t.JointKeyPoint) else t.joint(positions)
        request = SolveFK.Request(joint_state=m.joint_state_msg(point), link_names=[link] if link else [])
        response = self._call(SolveFK, f"{NAMESPACE}/solve_fk", request, "robot", repeatable=True)
        return m.link_pose(response.poses[0], link)

    # ----------------------------------------------------------- parameters
    def get_parameter(self, component: str, name: str) -> Any:
        """The value of parameter `name` of `component` (e.g. ``"path_planner", "planning_time"``)."""
        from sarathi_core.cli import params

        node = self._resolve(component)
        try:
            return yaml.safe_load(params.get(self._graph, node, name))
        except SarathiError as exc:
            raise _mapped(exc) from None

    def set_parameter(self, component: str, name: str, value: Any) -> None:
        """Set parameter `name` of `component` to `value` (a bool, number, string or list of them); it
        takes effect at once where safe and is remembered for the next start.

        Raises:
            ParameterError: an unknown or read-only parameter, a value of the wrong type, out of its
                range, or refused by the component (with its reason).
        """
        from sarathi_core.cli import params

        if isinstance(value, np.generic):
            value = value.item()
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        text = (
            value
            if isinstance(value, str)
            else yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()
        )
        node = self._resolve(component)
        try:
            params.set_(self._graph, node, name, text)
        except SarathiError as exc:
            raise _mapped(exc) from None


# ------------------------------------------------------------ conversions
def _final(state: JointState) -> tuple[tuple[str, ...], np.ndarray]:
    return tuple(state.name), t.frozen(list(state.position))


def _move_result(result: Any, plan_only: bool) -> t.MoveResult:
    trajectory = m.trajectory_of(result.trajectory)
    names, positions = _final(result.final_state)
    return t.MoveResult(
        tuple(result.planned_path.joint_names),
        m.path_of(result.planned_path),
        trajectory,
        result.planner,
        result.trajectory_generator,
        result.controller,
        result.planning_time,
        result.timing_time,
        result.trajectory_duration or trajectory.duration,
        result.execution_time,
        names,
        positions,
        result.final_position_error,
        plan_only,
    )


def _plan_result(result: Any) -> t.PlanResult:
    return t.PlanResult(
        tuple(result.path.joint_names),
        m.path_of(result.path),
        tuple(int(k) for k in result.key_point_indices),
        result.planner,
        result.planning_time,
        result.path_length,
    )


def _execute_result(result: Any) -> t.ExecuteResult:
    names, positions = _final(result.final_state)
    return t.ExecuteResult(
        result.controller,
        names,
        positions,
        result.final_position_error,
        result.max_tracking_error,
        result.execution_time,
    )


def _free_motion_result(result: Any) -> t.FreeMotionResult:
    names, positions = _final(result.final_state)
    return t.FreeMotionResult(names, positions, result.final_position_error)


def _execute_input(item: Any, joint_names: Sequence[str]) -> tuple[Any, Any]:
    """(path, trajectory) messages of what `execute` was given."""
    from trajectory_msgs.msg import JointTrajectory

    if isinstance(item, t.MoveResult):
        return m.path_msg(item.joint_names, item.path), m.trajectory_msg(item.trajectory)
    if isinstance(item, t.PlanResult):
        return m.path_msg(item.joint_names, item.path), JointTrajectory()
    if isinstance(item, t.Trajectory):
        if item.times.size == 0:
            raise InvalidRequestError("the trajectory is empty", hint="time a path first (move_to plan_only)")
        timed = m.trajectory_msg(item)
        return timed, timed
    path = t.waypoints(item, joint_names)
    return m.path_msg(joint_names, path), JointTrajectory()
