"""Reporter node: the framework's status stream, its recording and its RViz markers.

- ``/sarathi/report`` at `rate_hz`: every component's latest status, the latest robot
  state and estimate.
- Recording (`record`): while active, a rosbag2 bag (MCAP or sqlite3, `bag_format`) of
  `record_topics` and, with `record_requests`, of every request under /sarathi (action
  goals, cancels, results, feedback and status; calls of the services that change
  things), in a new directory under `bag_dir` per recording (`recording`, `ros.recorder`).
  Deactivating the reporter or stopping its process (SIGINT/SIGTERM) closes the bag.
- ``/sarathi/markers`` at `markers_rate_hz`: the scene's obstacles (from
  ``/sarathi/get_scene`` whenever the path planner's ``scene_revision`` changes, and every
  `scene_refresh_s`), the planned path's tcp polyline and the tcp trail of the last
  `trail_s` seconds (forward kinematics of ``/robot_description``, `tcp`).

Each component publishes its own ``/diagnostics``; the reporter adds none.
"""

from __future__ import annotations

import os
import pathlib
import threading

import rclpy
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from sarathi_core.component import (
    NAMESPACE,
    SLOW_ESTIMATE_TOPIC,
    SLOW_JOINT_STATES_TOPIC,
    STATUS_QOS,
    STATUS_TOPIC,
    Component,
)
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.settings import state_dir
from sarathi_core.framework.status import LastError
from sarathi_core.reporter.recording import BagFormat, Recording, check_writable, new_bag_path
from sarathi_core.reporter.tcp import TcpModel, TcpTrail
from sarathi_core.ros import markers
from sarathi_core.ros.fast_input import FastInput
from sarathi_core.ros.qos import LATCHED
from sarathi_core.ros.recorder import DEFAULT_TOPICS, TopicRecorder
from sarathi_msgs.msg import ComponentStatus, Event, JointEstimate, Report
from sarathi_msgs.srv import GetScene

#: How often a recording looks for topics that appeared, s.
DISCOVERY_PERIOD_S = 0.5
#: A scene request unanswered for this long is given up, s.
SCENE_TIMEOUT_S = 10.0


class Reporter(Component):
    COMPONENT = "reporter"
    PARAMETERS = (
        ParameterSpec("rate_hz", 10.0, "Rate of /sarathi/report, Hz.", min_value=0.1, max_value=250.0),
        ParameterSpec(
            "record",
            False,
            "Record a bag while the reporter is active: true starts a recording (a new directory "
            "under bag_dir), false closes it. Not remembered: set it in the system config to record "
            "every run.",
            persist=False,
        ),
        ParameterSpec(
            "bag_dir",
            "",
            "Directory of the bags, one per recording named by its start time; empty: $SARATHI_STATE_DIR/bags.",
        ),
        ParameterSpec(
            "bag_format",
            BagFormat.MCAP.value,
            "Storage of new bags (rosbag2's storage plugins).",
            choices=tuple(f.value for f in BagFormat),
        ),
        ParameterSpec(
            "record_topics",
            list(DEFAULT_TOPICS),
            "Topics a recording holds; one that is not published is added when it appears. "
            "Changes apply to the next recording.",
        ),
        ParameterSpec(
            "record_requests",
            True,
            "Also record every request under /sarathi: action goals, cancels, results, feedback and "
            "status, and calls of the services that change things (their _service_event topics).",
        ),
        ParameterSpec(
            "markers_rate_hz", 5.0, "Rate of /sarathi/markers, Hz; 0: no markers.", min_value=0.0, max_value=50.0
        ),
        ParameterSpec(
            "trail_s",
            10.0,
            "Length of the tcp trail in /sarathi/markers, s; 0: no trail.",
            min_value=0.0,
            max_value=600.0,
        ),
        ParameterSpec(
            "scene_refresh_s",
            10.0,
            "Ask the path planner for the scene at least this often, s (at once when its scene_revision changes).",
            min_value=1.0,
            max_value=3600.0,
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._components: dict[str, ComponentStatus] = {}
        self._joint_state = JointState()
        self._estimate = JointEstimate()
        self._publisher = None
        self._markers_pub = None
        self._timer = None
        self._markers_timer = None
        self._recorder: TopicRecorder | None = None
        self._recorder_input: FastInput | None = None
        self._record_timer = None
        self._tcp: TcpModel | None = None  # for the executor's callbacks (planned path)
        self._trail_tcp: TcpModel | None = None  # for the side node's /joint_states callback
        self._frame = "base_link"
        self._trail = TcpTrail(self.param("trail_s"))
        self._trail_lock = threading.Lock()
        self._path: JointTrajectory | None = None
        self._path_points = None
        self._scene_markers: list = []
        self._scene_shown: set[tuple[str, int]] = set()
        self._scene_revision = ""
        self._scene_pending = False
        self._scene_asked_s = float("-inf")
        self._scene_client = self.create_client(GetScene, "/sarathi/get_scene")
        self.create_subscription(ComponentStatus, STATUS_TOPIC, self._on_status, STATUS_QOS)
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, self._on_joint_state)
        self.fast_subscription(JointEstimate, SLOW_ESTIMATE_TOPIC, self._on_estimate)
        self.create_subscription(String, "/robot_description", self._on_description, LATCHED)
        self.create_subscription(JointTrajectory, "/sarathi/planned_path", self._on_planned_path, LATCHED)
        self.state.values["recording"] = "off"

    # ------------------------------------------------------------------ lifecycle
    def on_configure_component(self) -> None:
        if self.param("record"):
            check_writable(self._bag_dir())
        self._publisher = self.create_lifecycle_publisher(Report, "/sarathi/report", 10)
        self._markers_pub = self.create_lifecycle_publisher(MarkerArray, "/sarathi/markers", 10)

    def on_activate_component(self) -> None:
        self._timer = self.create_timer(1.0 / self.param("rate_hz"), self._publish)
        self._start_markers()
        if self.param("record"):
            self._start_recording()

    def on_deactivate_component(self) -> None:
        self._stop_recording()
        for name in ("_timer", "_markers_timer"):
            timer = getattr(self, name)
            if timer is not None:
                self.destroy_timer(timer)
                setattr(self, name, None)

    def on_cleanup_component(self) -> None:
        self.on_deactivate_component()
        for name in ("_publisher", "_markers_pub"):
            publisher = getattr(self, name)
            if publisher is not None:
                self.destroy_lifecycle_publisher(publisher)
                setattr(self, name, None)

    def check_parameter(self, name: str, value) -> str | None:
        try:
            if name == "bag_dir":
                check_writable(value or self._default_bag_dir(), create=False)
            elif name == "record" and value and getattr(self, "_recorder", None) is None and self.is_active:
                check_writable(self._bag_dir(), create=False)
        except SarathiError as exc:
            return f"{exc.message} (hint: {exc.hint})"
        return None

    def on_parameters_changed(self, changed: dict) -> None:
        if "rate_hz" in changed and self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / self.param("rate_hz"), self._publish)
        if "markers_rate_hz" in changed and self.is_active:
            self._start_markers()
        if "trail_s" in changed:
            with self._trail_lock:
                self._trail.window_s = float(changed["trail_s"])
        if "record" in changed and self.is_active:
            if changed["record"] and self._recorder is None:
                self._start_recording()
            elif not changed["record"]:
                self._stop_recording()

    # ------------------------------------------------------------------ report
    def _on_status(self, status: ComponentStatus) -> None:
        self._components[status.node] = status
        if status.name == "path_planner":
            revision = next((kv.value for kv in status.values if kv.key == "scene_revision"), "")
            if revision and revision != self._scene_revision:
                self._scene_revision = revision
                self._ask_scene()

    def _on_joint_state(self, msg: JointState) -> None:
        """On the side node's thread (50 Hz): keep the state, add a trail point when one is due."""
        self._joint_state = msg
        tcp = self._trail_tcp
        if tcp is not None:
            q = tcp.update(msg.name, msg.position)
            now_s = self.get_clock().now().nanoseconds * 1e-9
            with self._trail_lock:
                due = self._trail.due(now_s)
            if due:
                position = tcp.position(q)
                with self._trail_lock:
                    self._trail.add(now_s, position)

    def _on_estimate(self, msg: JointEstimate) -> None:
        self._estimate = msg

    def _publish(self) -> None:
        report = Report()
        report.header.stamp = self.get_clock().now().to_msg()
        report.components = [self._components[k] for k in sorted(self._components)]
        report.robot_state = self._joint_state
        report.estimate = self._estimate
        command = next((c for c in report.components if c.name == "command_processor"), None)
        if command is not None:
            report.active_goal_id = command.active_goal_id
        self._publisher.publish(report)

    # --------------------------------------------------------------- recording
    def _default_bag_dir(self) -> pathlib.Path:
        return state_dir() / "bags"

    def _bag_dir(self) -> pathlib.Path:
        return (
            pathlib.Path(os.path.expanduser(self.param("bag_dir")))
            if self.param("bag_dir")
            else self._default_bag_dir()
        )

    def _start_recording(self) -> None:
        try:
            path = new_bag_path(check_writable(self._bag_dir()))
            recording = Recording(
                path, self.param("bag_format"), custom_data={"recorder": self.get_fully_qualified_name()}
            )
        except SarathiError as exc:
            self.state.last_error = LastError.from_exception(exc)
            self.emit(Event.ERROR, "recording_failed", exc.code, exc.message, exc.hint)
            return
        # the recording's subscriptions (250 Hz and more) on a side node, as fast_subscription's
        self._recorder_input = FastInput(self.context, f"{NAMESPACE}/{self.COMPONENT}", "recorder", self.get_logger())
        self._recorder = TopicRecorder(
            self._recorder_input.node,
            recording,
            self.param("record_topics"),
            self.param("record_requests"),
            on_problem=lambda text: self.emit(Event.WARN, "topic_not_recorded", ErrorCode.INVALID_REQUEST, text),
        )
        self._log_recorded(self._recorder.poll())
        self._record_timer = self.create_timer(DISCOVERY_PERIOD_S, self._poll_recording)
        self.state.values["recording"] = str(path)
        self.state.values["recorded_messages"] = "0"
        self.emit(
            Event.INFO,
            "recording_started",
            message=f"recording into {path} ({recording.format.value})",
            data={"path": str(path), "format": recording.format.value},
        )

    def _poll_recording(self) -> None:
        if self._recorder is not None:
            self._log_recorded(self._recorder.poll())
            self.state.values["recorded_messages"] = str(self._recorder.recording.message_count)

    def _log_recorded(self, topics: list[str]) -> None:
        for topic in topics:
            self.get_logger().info(f"recording {topic}")

    def _stop_recording(self) -> None:
        recorder, self._recorder = self._recorder, None
        side_node, self._recorder_input = self._recorder_input, None
        if self._record_timer is not None:
            self.destroy_timer(self._record_timer)
            self._record_timer = None
        if recorder is None:
            return
        self.state.values["recording"] = "off"
        running = rclpy.ok(context=self.context)  # else the process is stopping: no events topic
        try:
            summary = recorder.close()
        except SarathiError as exc:
            side_node.close()
            self.state.last_error = LastError.from_exception(exc)
            if running:
                self.emit(Event.ERROR, "recording_failed", exc.code, exc.message, exc.hint)
            else:
                self.get_logger().error(str(exc))
            return
        side_node.close()
        self.state.values["recorded_messages"] = str(summary.message_count)
        text = f"recording closed: {summary.describe()}"
        if running:
            self.emit(Event.INFO, "recording_stopped", message=text, data={"path": str(summary.path)})
        else:
            self.get_logger().info(text)

    # ----------------------------------------------------------------- markers
    def _start_markers(self) -> None:
        if self._markers_timer is not None:
            self.destroy_timer(self._markers_timer)
            self._markers_timer = None
        if self.param("markers_rate_hz") > 0:
            self._markers_timer = self.create_timer(1.0 / self.param("markers_rate_hz"), self._publish_markers)

    def _on_description(self, msg: String) -> None:
        from sarathi_core.robot.kinematics import Kinematics

        try:  # one model per thread (a Kinematics holds one Pinocchio data buffer)
            kinematics, for_trail = Kinematics(msg.data), Kinematics(msg.data)
        except SarathiError as exc:
            self.emit(Event.WARN, "robot_description_rejected", exc.code, f"no tcp markers: {exc.message}", exc.hint)
            return
        self._tcp = TcpModel(kinematics)
        self._frame = kinematics.links[0]
        self._path_points = None
        with self._trail_lock:
            self._trail.clear()
        self._trail_tcp = TcpModel(for_trail)

    def _on_planned_path(self, msg: JointTrajectory) -> None:
        self._path, self._path_points = msg, None

    def _ask_scene(self) -> None:
        now_s = self.get_clock().now().nanoseconds * 1e-9
        if (
            self._scene_pending and now_s - self._scene_asked_s < SCENE_TIMEOUT_S
        ) or not self._scene_client.service_is_ready():
            return
        self._scene_pending = True
        self._scene_asked_s = now_s
        self._scene_client.call_async(GetScene.Request()).add_done_callback(self._on_scene)

    def _on_scene(self, future) -> None:
        self._scene_pending = False
        response = future.result()
        if response is None or response.error_code.val != ErrorCode.SUCCESS:
            return
        scene = markers.scene_markers(response.objects, response.base_frame or self._frame, Time())
        keys = {(m.ns, m.id) for m in scene}
        gone = markers.deletions(self._scene_shown - keys, response.base_frame or self._frame, Time())
        self._scene_markers, self._scene_shown = scene, keys
        if self._markers_pub is not None and self.is_active:
            self._markers_pub.publish(MarkerArray(markers=gone + scene))

    def _publish_markers(self) -> None:
        if self._scene_asked_s + self.param("scene_refresh_s") <= self.get_clock().now().nanoseconds * 1e-9:
            self._ask_scene()  # late RViz displays get the scene with the next answer
        if self._tcp is None:
            return
        shown = []
        if self._path is not None and self._path_points is None:
            names = list(self._path.joint_names)
            waypoints = [list(p.positions) for p in self._path.points if len(p.positions) == len(names)]
            self._path_points = self._tcp.path_polyline(names, waypoints) if waypoints else []
        if self._path_points is not None and len(self._path_points) >= 2:
            shown.append(markers.line_marker("planned_path", self._path_points, self._frame, Time(), markers.PATH))
        with self._trail_lock:
            trail = self._trail.points(self.get_clock().now().nanoseconds * 1e-9)
        if len(trail) >= 2:
            shown.append(markers.line_marker("tcp_trail", trail, self._frame, Time(), markers.TRAIL, 0.003))
        if shown:
            self._markers_pub.publish(MarkerArray(markers=shown))


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Reporter], args)
