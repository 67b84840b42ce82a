"""Path planner node: collision-free paths through key points (thesis 5.4, table 5.2).

Interface: ``/sarathi/plan_path`` (PlanPath), ``/sarathi/check_path`` (CheckPath: a path
certified against the scene as it is now, no search), ``/sarathi/set_scene``,
``/sarathi/get_scene``, ``/sarathi/scene_updates`` (in), ``/sarathi/planned_path``
(out). The robot comes from ``/robot_description`` and its current state from
``/joint_states``; the passive (hand) joints are held at their current values and
checked, never moved to avoid an obstacle (thesis 5.5.1).
"""

from __future__ import annotations

import os
import pathlib
import threading
import time

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_core.component import SLOW_JOINT_STATES_TOPIC, Component, service_handler
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.robot.semantic import JointGroups
from sarathi_core.ros.qos import LATCHED
from sarathi_core.ros.robot_model import RobotModelFollower
from sarathi_msgs.action import PlanPath
from sarathi_msgs.msg import Event, KeyPoint, SceneUpdate
from sarathi_msgs.srv import CheckPath, GetScene, SetScene
from sarathi_planner.path_planner import scene_messages
from sarathi_planner.path_planner.interface import (
    PathBlocked,
    PlannerPlugin,
    PlanningProblem,
    check_endpoints,
    check_path,
)
from sarathi_planner.path_planner.world import PlanningWorld
from sarathi_planner.scene.loaders import load_scene


class PathPlanner(Component):
    COMPONENT = "path_planner"
    PLUGIN_INTERFACE = PlannerPlugin
    DEFAULT_PLUGIN = "rrt_connect"
    PARAMETERS = (
        ParameterSpec("planning_time", 5.0, "Time limit per planning request, s.", min_value=0.01, max_value=600.0),
        ParameterSpec(
            "space_type",
            "joint",
            "Default space of key points without a type (thesis spaceType).",
            choices=("joint", "cartesian"),
        ),
        ParameterSpec("simplify", True, "Shortcut and simplify planned paths."),
        ParameterSpec("ik_solutions", 4, "IK solutions tried per Cartesian key point.", min_value=1, max_value=32),
        ParameterSpec(
            "scene_file",
            "",
            "Scene file (YAML or Open Inventor), loaded at configure and whenever "
            "this is set; a relative path is relative to the working directory or the checkout. Empty: none.",
        ),
        ParameterSpec(
            "held_joints",
            [""],
            "Joints held at their current values while planning but checked "
            "for collision (a gripper: thesis 5.5.1); the others are planned. [''] = the robot's own "
            "(its gripper group on /robot_description_semantic).",
            read_only=True,
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.world = PlanningWorld()
        self._lock = threading.Lock()
        # one request plans at a time: a collision checker is not thread-safe (it keeps one state
        # buffer and one Pinocchio data), and requests come in parallel (a user's plan, the motion
        # controller's and the sequencer's re-checks)
        self._planning = threading.Lock()
        self._path_pub = self.create_publisher(JointTrajectory, "/sarathi/planned_path", LATCHED)
        self.action_server(PlanPath, "/sarathi/plan_path", self._plan_path)
        self.create_service(SetScene, "/sarathi/set_scene", self._set_scene)
        self.create_service(GetScene, "/sarathi/get_scene", self._get_scene)
        self.create_service(CheckPath, "/sarathi/check_path", self._check_path)
        self.create_subscription(SceneUpdate, "/sarathi/scene_updates", self._on_scene_update, 50)
        self._robot_model = RobotModelFollower(self, self._on_robot_model, self._robot_model_rejected)
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, self._on_joint_state)
        self.state.values.update(planning_status="no scene", planner_status="idle")

    # ----------------------------------------------------------------- inputs
    def on_configure_component(self) -> None:
        if self.param("scene_file"):
            self._adopt_scene_file(self.param("scene_file"))

    def check_parameter(self, name: str, value) -> str | None:
        if name != "scene_file" or not value:
            return None
        try:  # a file that does not load is refused, with where and why
            self._checked_scene = (value, load_scene(_scene_path(value)))
        except SarathiError as exc:
            return str(exc)
        return None

    def on_parameters_changed(self, changed: dict) -> None:
        if changed.get("scene_file") and self.lifecycle_state[1] in ("inactive", "active"):
            self._adopt_scene_file(changed["scene_file"])

    def _adopt_scene_file(self, path: str) -> None:
        checked = getattr(self, "_checked_scene", None)
        scene = checked[1] if checked and checked[0] == path else load_scene(_scene_path(path))
        with self._lock:
            self.world.set_scene(scene)
        self.state.values["planning_status"] = f"scene from {path} ({len(scene.obstacles)} obstacles)"
        self._scene_changed()

    def _scene_changed(self) -> None:
        """Prepare the checker, and say so at once: the sequencer re-checks a running motion on a new revision."""
        self.state.values["scene_revision"] = str(self.world.scene.revision)
        self._prepare()
        self.publish_status()

    def _prepare(self) -> None:
        """Build the collision checker for the new scene now, in the background, so the next
        plan does not pay for it (pair selection takes ~0.5 s); skipped while robot or state is missing."""

        def build() -> None:
            try:
                with self._lock:
                    self.world.checker()
            except SarathiError:
                pass  # not ready yet: the first plan builds it

        threading.Thread(target=build, name="path_planner-prepare", daemon=True).start()

    def _on_robot_model(self, urdf: str, groups: JointGroups) -> None:
        held = tuple(j for j in self.param("held_joints") if j) or groups.held
        self.world.set_robot(urdf, held)
        self._prepared_state = False

    def _robot_model_rejected(self, exc: Exception) -> None:
        if not isinstance(exc, SarathiError):
            raise exc
        self.emit(3, "robot_description_rejected", exc.code, exc.message, exc.hint)

    def _on_joint_state(self, msg: JointState) -> None:
        self.world.set_joint_state(list(msg.name), np.asarray(msg.position, float))
        if not getattr(self, "_prepared_state", True):  # the first state of a new robot
            self._prepared_state = True
            self._prepare()

    def _on_scene_update(self, update: SceneUpdate) -> None:
        try:
            with self._lock:
                self.world.apply_update(scene_messages.update_from_msg(update, self.world.scene.robot_pose))
        except SarathiError as exc:
            self.emit(2, "scene_update_rejected", exc.code, exc.message, exc.hint)
            return
        self._scene_changed()

    # -------------------------------------------------------------- interface
    @service_handler
    def _set_scene(self, request: SetScene.Request, response: SetScene.Response) -> SetScene.Response:
        self.require_active()
        try:
            with self._lock:
                scene = scene_messages.scene_from_request(request, self.world.scene)
                self.world.set_scene(scene)
        except SarathiError as exc:
            self.emit(Event.WARN, "scene_rejected", exc.code, exc.message, exc.hint)
            raise
        response.object_ids = [o.id for o in self.world.scene.obstacles]
        response.revision = self.world.scene.revision
        self.state.values["planning_status"] = f"scene with {len(response.object_ids)} obstacles"
        self._scene_changed()
        mode = "added to" if request.mode == SetScene.Request.ADD else "replaced"
        self.emit(
            Event.INFO,
            "scene_set",
            message=f"scene {mode}: revision {response.revision}, obstacles {', '.join(response.object_ids) or 'none'}",
            data={"revision": response.revision},
        )
        return response

    @service_handler
    def _get_scene(self, request: GetScene.Request, response: GetScene.Response) -> GetScene.Response:
        self.require_active()
        scene = self.world.scene
        response.objects = [
            scene_messages.obstacle_msg(o, scene.robot_pose, self.world.base_frame) for o in scene.obstacles
        ]
        response.revision = scene.revision
        response.robot_name = self.world.robot_name
        response.base_frame = self.world.base_frame
        names, positions = self.world.joint_state()
        response.robot_state = JointState(name=list(names), position=positions.tolist())
        return response

    @service_handler
    def _check_path(self, request: CheckPath.Request, response: CheckPath.Response) -> CheckPath.Response:
        """Certify `request.path` (active joints, start first) against the scene as it is now."""
        self.require_active()
        points = self._active_points(request.path)
        deadline = time.monotonic() + 10.0
        while not self._planning.acquire(timeout=0.05):  # the checker is not thread-safe
            if time.monotonic() > deadline:
                raise SarathiError(
                    "the path planner was busy for 10 s",
                    code=ErrorCode.BUSY,
                    hint="ask again; './sarathi status path_planner' shows what it does",
                )
        try:
            with self._lock:
                active = list(self.world.active_joints)
                checker, _ = self.world.checker(JointState(name=active, position=points[0].tolist()))
                response.revision = self.world.scene.revision
            try:
                check_path(points, checker, *self.world.active_limits(), self.world.active_joints)
            except PathBlocked as exc:
                response.blocked_at = exc.index
                raise
        finally:
            self._planning.release()
        return response

    def _active_points(self, path: JointTrajectory) -> np.ndarray:
        """A path message's positions in the planned (active) joints' order, (n, dof), rad."""
        self.world.require_robot()
        active, names = list(self.world.active_joints), list(path.joint_names)
        if sorted(names) != sorted(active):
            raise SarathiError(
                f"the path names {', '.join(names) or 'no joints'}",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint=f"give the planned joints, each once: {', '.join(active)}",
            )
        if not path.points or any(len(p.positions) != len(names) for p in path.points):
            raise SarathiError(
                "the path is empty or a point has the wrong number of positions",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="one position per joint name, start first",
            )
        order = [names.index(j) for j in active]
        points = np.array([[p.positions[k] for k in order] for p in path.points], float)
        if not np.isfinite(points).all():
            raise SarathiError(
                "the path holds a value that is not finite", code=ErrorCode.INVALID_JOINT_VALUES, hint="check the path"
            )
        return points

    def _plan_path(self, goal_handle) -> PlanPath.Result:
        goal = goal_handle.request
        planner_name, planner = self.plugin_for_request(goal.planner)
        if not goal.key_points:
            raise SarathiError(
                "plan_path needs at least one key point",
                code=ErrorCode.INVALID_REQUEST,
                hint="give the destination as the last key point",
            )
        if not (np.isfinite(goal.allowed_planning_time) and goal.allowed_planning_time >= 0.0):
            raise SarathiError(
                f"allowed_planning_time {goal.allowed_planning_time} is not a time",
                code=ErrorCode.INVALID_REQUEST,
                hint="seconds > 0, or 0 for the planning_time parameter",
            )
        time_limit = goal.allowed_planning_time or self.param("planning_time")
        result = PlanPath.Result(planner=planner_name)
        feedback = PlanPath.Feedback()
        cancelled = cancel_requested(goal_handle)
        while not self._planning.acquire(timeout=0.02):  # another request plans: wait our turn
            if cancelled():
                raise SarathiError(
                    "planning was cancelled while another request was planned",
                    code=ErrorCode.CANCELLED,
                    hint="nothing was moved; send a new request when ready",
                )
        try:  # the time limit and the planning time count from here
            return self._plan_locked(
                goal_handle, goal, planner_name, planner, time_limit, result, feedback, time.perf_counter()
            )
        finally:
            self._planning.release()

    def _plan_locked(self, goal_handle, goal, planner_name, planner, time_limit, result, feedback, began):
        """The plan of one request, holding `_planning`."""
        with self.busy(f"planning with {planner_name}", goal_handle.goal_id.uuid.tobytes().hex()):
            with self._lock:
                checker, start = self.world.checker(goal.start_state)
            feedback.status = "resolving key points"
            goal_handle.publish_feedback(feedback)
            key_points = np.array([self._resolve(i, k, start, checker) for i, k in enumerate(goal.key_points)])
            feedback.status = "planning"
            feedback.key_point = 0
            feedback.elapsed = time.perf_counter() - began
            goal_handle.publish_feedback(feedback)
            self.state.values["planner_status"] = "planning"
            problem = PlanningProblem(
                start,
                key_points,
                *self.world.active_limits(),
                checker,
                max(0.001, time_limit - (time.perf_counter() - began)),
                self.param("simplify") and not goal.skip_simplification,
                self.world.scene.revision,
                self.world.active_joints,
                cancel_requested(goal_handle),
            )
            check_endpoints([start, *key_points], problem)  # whatever the plugin does
            planning = threading.Event()
            reporter = threading.Thread(target=self._report_progress, args=(goal_handle, began, planning), daemon=True)
            reporter.start()
            try:
                planned = planner.plan(problem)
            finally:
                planning.set()
                reporter.join()
                self.state.values["planner_status"] = "idle"
        result.path = self._trajectory(planned.waypoints)
        result.key_point_indices = list(planned.key_point_indices)
        result.planning_time = time.perf_counter() - began
        result.path_length = float(np.sum(np.linalg.norm(np.diff(planned.waypoints, axis=0), axis=1)))
        self._path_pub.publish(result.path)
        self.state.values["planning_status"] = (
            f"planned {len(planned.waypoints)} waypoints in {result.planning_time * 1000:.1f} ms"
        )
        return result

    @staticmethod
    def _report_progress(goal_handle, began: float, done: threading.Event, period_s: float = 0.1) -> None:
        """Feedback every `period_s` while the planner works (its own thread: plan() blocks)."""
        feedback = PlanPath.Feedback(status="planning")
        while not done.wait(period_s):
            feedback.elapsed = time.perf_counter() - began
            try:
                goal_handle.publish_feedback(feedback)
            except Exception:  # the goal ended meanwhile: nothing to report to
                return

    def _resolve(self, index: int, key_point: KeyPoint, start: np.ndarray, checker) -> np.ndarray:
        try:
            return self.world.resolve_key_point(key_point, start, checker, self.param("ik_solutions"))
        except SarathiError as exc:
            exc.message = f"key point {index + 1}: {exc.message}"
            raise

    def _trajectory(self, waypoints: np.ndarray) -> JointTrajectory:
        msg = JointTrajectory(joint_names=list(self.world.active_joints))
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.world.base_frame
        msg.points = [JointTrajectoryPoint(positions=[float(v) for v in q]) for q in waypoints]
        return msg


def cancel_requested(goal_handle, every_s: float = 0.02):
    """A cheap `PlanningProblem.cancelled` for a goal: the planner asks every iteration, the goal is
    asked at most every `every_s`."""
    asked = [0.0, False]

    def cancelled() -> bool:
        now = time.monotonic()
        if now - asked[0] >= every_s:
            asked[0], asked[1] = now, bool(goal_handle.is_cancel_requested)
        return asked[1]

    return cancelled


def _scene_path(value: str) -> pathlib.Path:
    """A scene file: absolute, relative to the working directory, or else to the checkout."""
    path = pathlib.Path(value).expanduser()
    if not path.is_absolute() and not path.exists() and os.environ.get("SARATHI_ROOT"):
        candidate = pathlib.Path(os.environ["SARATHI_ROOT"]) / path
        if candidate.exists():
            return candidate
    return path


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([PathPlanner], args)
