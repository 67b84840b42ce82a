"""Viewer node: the robot, the scene and the planned path in a browser (``viewer``, no plugin group; thesis 6.1.1).

It follows the robot model (``/robot_description`` with its SRDF), ``/sarathi/joint_states_slow``
(drawn at `rate_hz`), ``/sarathi/planned_path`` (drawn as the tcp's polyline, by forward
kinematics), the planning scene (``get_scene`` whenever the path planner's ``scene_revision``
changes or a ``/sarathi/scene_updates`` message passes), ``/sarathi/component_status`` and
``/sarathi/events``, and serves them as a viser page (`sarathi_core.viewer.page`) on ``host:port``
(127.0.0.1 by default) while active. The page's buttons go through the public interface, as any
client: Plan (``plan_path`` from the robot to the ghost robot that the joint sliders pose),
Execute (``execute_path`` of that plan) and Stop (``/sarathi/stop``), via `sarathi_core.client.Sarathi`.
"""

from __future__ import annotations

import concurrent.futures
import threading
import time
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from sarathi_core.component import (
    EVENTS_QOS,
    EVENTS_TOPIC,
    SLOW_JOINT_STATES_TOPIC,
    SLOW_RATE_HZ,
    STATUS_QOS,
    STATUS_TOPIC,
    Component,
)
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.ros.qos import LATCHED
from sarathi_core.ros.robot_model import RobotModelFollower
from sarathi_core.viewer.page import JointSlider, PageCallbacks, PageOptions, ViewerPage, is_loopback
from sarathi_core.viewer.panel import ComponentLine, EventLine, EventLog, components_markdown
from sarathi_core.viewer.robot import LinkPoser, robot_visuals
from sarathi_core.viewer.scene import scene_meshes
from sarathi_msgs.msg import ComponentStatus, Event, SceneUpdate

PLANNED_PATH_TOPIC = "/sarathi/planned_path"
SCENE_UPDATES_TOPIC = "/sarathi/scene_updates"
#: how often the side panel is redrawn at most, s
PANEL_PERIOD_S = 0.5
#: the ghost is shown once a joint of it is this far from the robot's, rad
GHOST_APART_RAD = 0.01
_SEVERITY = {getattr(Event, name.upper()): name for name in ("debug", "info", "warn", "error", "critical")}


def _code_name(value: int) -> str:
    try:
        return ErrorCode(value).name
    except ValueError:
        return str(value)


def _said(exc: SarathiError) -> str:
    return f"**{exc.code.name}** {exc.message}" + (f" (hint: {exc.hint})" if exc.hint else "")


class _Model:
    """One robot model as the viewer draws it: visuals, and a kinematic model per user (one thread each)."""

    def __init__(self, urdf: str, active: tuple[str, ...]) -> None:
        from sarathi_core.reporter.tcp import TcpModel
        from sarathi_core.robot.kinematics import Kinematics

        self.visuals = robot_visuals(urdf)
        live, ghost, path = Kinematics(urdf), Kinematics(urdf), Kinematics(urdf)
        self.live = LinkPoser(live, self.visuals.links)
        self.ghost = LinkPoser(ghost, self.visuals.links)
        self.ghost_lock = threading.Lock()
        self.tcp = TcpModel(path)
        self.tcp_lock = threading.Lock()
        self.active = tuple(j for j in active if j in live.joint_names) or live.joint_names
        index = {name: i for i, name in enumerate(live.joint_names)}
        self.limits = {
            j: (float(live.lower_limits_rad[index[j]]), float(live.upper_limits_rad[index[j]])) for j in self.active
        }


class Viewer(Component):
    COMPONENT = "viewer"
    PARAMETERS = (
        ParameterSpec(
            "host",
            "127.0.0.1",
            "Address the web page is served on; off loopback (e.g. 0.0.0.0) anyone who reaches it can move the robot.",
            read_only=True,
        ),
        ParameterSpec(
            "port",
            8480,
            "TCP port of the web page; 0 = any free port (its URL is in the status and the log).",
            min_value=0,
            max_value=65535,
            read_only=True,
        ),
        ParameterSpec(
            "rate_hz",
            30.0,
            "Most redraws of the robot per second, Hz (it follows /sarathi/joint_states_slow, 50 Hz).",
            min_value=1.0,
            max_value=SLOW_RATE_HZ,
        ),
        ParameterSpec(
            "events_shown",
            8,
            "How many of the latest events the side panel lists.",
            min_value=1,
            max_value=100,
        ),
        ParameterSpec(
            "request_timeout_s",
            10.0,
            "Longest wait for a component's answer to a button (a plan's acceptance, the scene), s.",
            min_value=0.5,
            max_value=300.0,
            read_only=True,
        ),
    )

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._model: _Model | None = None
        self._page: Any = None
        self._sarathi: Any = None
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None
        self._timer: Any = None
        self._joint_state: JointState | None = None
        self._drawn_state: JointState | None = None
        self._path_msg: JointTrajectory | None = None
        self._path_drawn = True
        self._plan: Any = None
        self._components: dict[str, Any] = {}
        self._events = EventLog(self.param("events_shown"))
        self._panel_dirty, self._panel_drawn_s = True, 0.0
        self._scene_revision = ""
        self._scene_pending = threading.Lock()
        self._scene_again = False
        self._ghost_set = False
        RobotModelFollower(self, self._on_model, self._on_model_error)
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, self._on_joint_state, 10)
        self.create_subscription(JointTrajectory, PLANNED_PATH_TOPIC, self._on_planned_path, LATCHED)
        self.create_subscription(SceneUpdate, SCENE_UPDATES_TOPIC, lambda _msg: self._fetch_scene(), 50)
        self.create_subscription(ComponentStatus, STATUS_TOPIC, self._on_status, STATUS_QOS)
        self.create_subscription(Event, EVENTS_TOPIC, self._on_event, EVENTS_QOS)

    # -------------------------------------------------------------- lifecycle
    def on_configure_component(self) -> None:
        from sarathi_core.client import Sarathi

        host = self.param("host")
        if not is_loopback(host):
            self.get_logger().warning(
                f"serving the viewer off loopback on {host}: anyone who reaches it can move the robot"
            )
        # node names beginning sarathi_client_ are tools, not components (sarathi_core.ros.graph)
        self._sarathi = Sarathi(timeout_s=self.param("request_timeout_s"), name="sarathi_client_viewer")
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=3, thread_name_prefix="viewer")
        callbacks = PageCallbacks(
            on_plan=lambda: self._submit(self._do_plan),
            on_execute=lambda: self._submit(self._do_execute),
            on_stop=lambda: self._submit(self._do_stop),
            on_ghost_from_robot=self._ghost_from_robot,
            on_ghost=self._on_ghost,
        )
        self._page = ViewerPage(PageOptions(host=host, port=self.param("port")), callbacks)

    def on_activate_component(self) -> None:
        url = self._page.start()
        self.state.values.update(url=url)
        self.get_logger().info(f"the viewer is at {url}")
        if self._model is not None:
            self._draw_model()
        self._path_drawn = self._path_msg is None
        self._drawn_state = None
        self._panel_dirty = True
        self._fetch_scene()
        self._timer = self.create_timer(1.0 / self.param("rate_hz"), self._render)

    def on_deactivate_component(self) -> None:
        self._stop_page()

    def on_cleanup_component(self) -> None:
        self._stop_page()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        if self._sarathi is not None:
            self._sarathi.close()
        self._pool = self._sarathi = self._page = None

    def _stop_page(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        if self._page is not None:
            self._page.stop()
        self.state.values.pop("url", None)

    def on_parameters_changed(self, changed: dict[str, Any]) -> None:
        if "events_shown" in changed:
            self._events.resize(changed["events_shown"])
            self._panel_dirty = True
        if "rate_hz" in changed and self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / changed["rate_hz"], self._render)

    # ------------------------------------------------------------------ input
    def _on_model(self, urdf: str, groups: Any) -> None:
        # building it takes a while (meshes, three kinematic models): not on the executor, whose
        # mutually exclusive callbacks include ~/get_status
        threading.Thread(target=self._build_model, args=(urdf, groups.active), name="viewer-model", daemon=True).start()

    def _build_model(self, urdf: str, active: tuple[str, ...]) -> None:
        try:
            model = _Model(urdf, active)
        except Exception as exc:  # noqa: BLE001 - reported as an event; the viewer goes on without a robot
            self._on_model_error(exc)
            return
        for warning in model.visuals.warnings:
            self.emit(Event.WARN, "viewer_visual", ErrorCode.INVALID_REQUEST, warning, "the rest of the robot is drawn")
        self._model, self._ghost_set = model, False
        if self._page is not None and self._page.serving:
            self._draw_model()

    def _on_model_error(self, exc: Exception) -> None:
        message = exc.message if isinstance(exc, SarathiError) else str(exc)
        self.emit(
            Event.ERROR,
            "viewer_model",
            ErrorCode.INVALID_REQUEST,
            f"cannot draw the robot: {message}",
            "check /robot_description",
        )

    def _on_joint_state(self, msg: JointState) -> None:
        self._joint_state = msg  # drawn by the render timer, at most rate_hz

    def _on_planned_path(self, msg: JointTrajectory) -> None:
        self._path_msg, self._path_drawn = msg, False

    def _on_status(self, msg: ComponentStatus) -> None:
        from sarathi_core.ros.messages import ACTIVITY_NAMES

        error = msg.last_error
        failed = error.val not in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS)
        self._components[msg.name] = ComponentLine(
            msg.name,
            msg.lifecycle_state.label,
            ACTIVITY_NAMES.get(msg.activity, str(msg.activity)),
            msg.activity_detail,
            f"{_code_name(error.val)}: {error.message}" if failed else "",
            error.hint if failed else "",
        )
        self._panel_dirty = True
        if msg.name == "path_planner":
            revision = next((kv.value for kv in msg.values if kv.key == "scene_revision"), "")
            if revision and revision != self._scene_revision:
                self._scene_revision = revision
                self._fetch_scene()

    def _on_event(self, msg: Event) -> None:
        error = msg.error
        failed = error.val not in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS)
        self._events.add(
            EventLine(
                msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                msg.source,
                _SEVERITY.get(msg.severity, str(msg.severity)),
                msg.type,
                _code_name(error.val) if failed else "",
                error.message,
                error.hint,
            )
        )
        self._panel_dirty = True

    # ---------------------------------------------------------------- drawing
    def _draw_model(self) -> None:
        model = self._model
        if model is None:
            return
        values = model.ghost.values(model.active)
        joints = [JointSlider(j, *model.limits[j], values[j]) for j in model.active]
        self._page.show_robot(model.visuals, joints)
        self._page.pose_robot(model.live.poses())
        with model.ghost_lock:
            self._page.pose_ghost(model.ghost.poses())
        self._drawn_state = None
        self._path_drawn = self._path_msg is None

    def _render(self) -> None:
        """The render timer: a drawing that fails is logged, and the viewer goes on (it only shows)."""
        try:
            self._render_once()
        except Exception as exc:  # noqa: BLE001 - a display error must not end the component's process
            self.get_logger().error(f"drawing failed: {type(exc).__name__}: {exc}", throttle_duration_sec=5.0)

    def _render_once(self) -> None:
        """The robot if a new state came, the path if a new one came, the panel when due."""
        page, model = self._page, self._model
        if page is None or not page.serving:
            return
        state = self._joint_state
        if model is not None and state is not None and state is not self._drawn_state:
            self._drawn_state = state
            model.live.update(state.name, state.position)
            page.pose_robot(model.live.poses())
            if not self._ghost_set:  # the ghost starts where the robot is first seen
                self._ghost_set = True
                self._ghost_from_robot()
            self._show_ghost_if_apart(model)
        if model is not None and not self._path_drawn and self._path_msg is not None:
            self._path_drawn = True
            self._draw_path(model, self._path_msg)
        now_s = time.monotonic()
        if self._panel_dirty and now_s - self._panel_drawn_s >= PANEL_PERIOD_S:
            self._panel_dirty, self._panel_drawn_s = False, now_s
            page.set_status(components_markdown(self._components.values()))
            page.set_events(self._events.markdown())

    def _draw_path(self, model: _Model, msg: JointTrajectory) -> None:
        names = list(msg.joint_names)
        waypoints = [list(p.positions) for p in msg.points if len(p.positions) == len(names)]
        with model.tcp_lock:
            state = self._joint_state
            if state is not None:
                model.tcp.update(state.name, state.position)  # the joints a path does not name: as they are
            polyline = model.tcp.path_polyline(names, waypoints) if waypoints else np.zeros((0, 3))
            marks = model.tcp.path_polyline(names, waypoints, step_rad=float("inf")) if waypoints else np.zeros((0, 3))
        self._page.show_path(polyline, marks)

    def _on_ghost(self, values: dict[str, float]) -> None:
        model = self._model
        if model is None or self._page is None:
            return
        with model.ghost_lock:
            model.ghost.update(list(values), list(values.values()))
            poses = model.ghost.poses()
        self._page.pose_ghost(poses)
        self._show_ghost_if_apart(model)

    def _show_ghost_if_apart(self, model: _Model) -> None:
        ghost, live = model.ghost.values(model.active), model.live.values(model.active)
        self._page.show_ghost(max((abs(ghost[j] - live[j]) for j in model.active), default=0.0) > GHOST_APART_RAD)

    def _ghost_from_robot(self) -> None:
        model = self._model
        if model is None or self._page is None:
            return
        values = model.live.values(model.active)
        self._page.set_ghost_values(values)
        self._on_ghost(values)

    # ------------------------------------------------------------- the scene
    def _fetch_scene(self) -> None:
        """Ask for the scene in a worker (one request at a time; a change meanwhile asks once more)."""
        if self._pool is None or self._page is None or not self._page.serving:
            return
        if not self._scene_pending.acquire(blocking=False):
            self._scene_again = True
            return
        self._submit(self._scene_worker)

    def _scene_worker(self) -> None:
        try:
            while True:
                self._scene_again = False
                try:
                    scene = self._sarathi.get_scene()
                except SarathiError as exc:
                    self.get_logger().warning(f"no scene to draw: {exc.message}", throttle_duration_sec=30.0)
                    return
                if self._page is not None:
                    self._page.show_scene(scene_meshes(scene.obstacles))
                if not self._scene_again:
                    return
        finally:
            self._scene_pending.release()

    # --------------------------------------------------------------- buttons
    def _submit(self, work: Any) -> None:
        if self._pool is None:
            return
        try:
            self._pool.submit(self._guarded, work)
        except RuntimeError:  # shutting down
            pass

    def _guarded(self, work: Any) -> None:
        try:
            work()
        except SarathiError as exc:
            self._say(_said(exc))
        except Exception as exc:  # noqa: BLE001 - a button's failure is shown, never kills the viewer
            if self._page is None or not self._page.serving:
                return  # stopping: the client went away under the call
            self.get_logger().error(f"{work.__name__} failed: {exc!r}")
            self._say(f"**failed**: {exc}")

    def _say(self, text: str) -> None:
        if self._page is not None:
            self._page.set_message(text)

    def _do_plan(self) -> None:
        model = self._model
        if model is None:
            self._say("no robot yet: waiting for /robot_description")
            return
        ghost = self._page.ghost_values()
        target = [ghost[j] for j in model.active]
        self._say("planning ...")
        self._plan = None
        plan = self._sarathi.plan(target)
        self._plan = plan
        self._say(f"planned: {len(plan.path)} waypoints in {plan.planning_time:.2f} s ({plan.planner})")

    def _do_execute(self) -> None:
        plan = self._plan
        if plan is None:
            self._say("nothing to execute: press Plan first")
            return
        self._say("executing ...")
        result = self._sarathi.execute(plan)
        self._say(f"executed in {result.execution_time:.2f} s")

    def _do_stop(self) -> None:
        self._say(f"stop: {self._sarathi.stop() or 'sent'}")


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Viewer], args)
