"""The reporter node in-process: /sarathi/markers from a scene, a planned path and the robot's motion;
recording switched on and off at run time, closed on deactivation, bad bag directories refused."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Point, Pose
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from sarathi_core.component import SLOW_JOINT_STATES_TOPIC, STATUS_QOS, STATUS_TOPIC
from sarathi_core.reporter.node import Reporter
from sarathi_core.reporter.recording import Bag
from sarathi_msgs.msg import ComponentStatus, SceneObject
from sarathi_msgs.srv import GetScene

kinematics = pytest.importorskip("sarathi_core.robot.kinematics")
from sarathi_robot_kuka.description import urdf_path  # noqa: E402

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ARM = ["a1", "a2", "a3", "a4", "a5", "a6"]
HOME = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]
TARGET = [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]


def box(object_id: str, x: float) -> SceneObject:
    obj = SceneObject(id=object_id)
    obj.pose.orientation.w = 1.0
    obj.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.2, 0.3, 0.4])]
    obj.primitive_poses = [Pose(position=Point(x=x, y=0.0, z=0.2))]
    obj.primitive_poses[0].orientation.w = 1.0
    return obj


def cylinder_and_mesh() -> SceneObject:
    obj = SceneObject(id="cyl", visual_only=True)
    obj.pose.position.z = 1.0  # parts are relative to the object's pose
    obj.pose.orientation.w = 1.0
    obj.primitives = [SolidPrimitive(type=SolidPrimitive.CYLINDER, dimensions=[0.2, 0.12])]
    obj.primitive_poses = [Pose()]
    obj.primitive_poses[0].orientation.w = 1.0
    obj.meshes = [
        Mesh(vertices=[Point(x=0.0), Point(x=1.0), Point(y=1.0)], triangles=[MeshTriangle(vertex_indices=[0, 1, 2])])
    ]
    obj.mesh_poses = [Pose()]
    return obj


class Peer:
    """Stands in for the robot and the path planner: description, scene service, status, path, states."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node("reporter_test", context=context)
        self.objects = [box("table", 0.5), cylinder_and_mesh()]
        self.revision = 1
        self.node.create_service(GetScene, "/sarathi/get_scene", self._get_scene)
        self.status = self.node.create_publisher(ComponentStatus, STATUS_TOPIC, STATUS_QOS)
        self.description = self.node.create_publisher(String, "/robot_description", LATCHED)
        self.path = self.node.create_publisher(JointTrajectory, "/sarathi/planned_path", LATCHED)
        self.states = self.node.create_publisher(JointState, "/joint_states", 100)  # what it records
        self.slow_states = self.node.create_publisher(JointState, SLOW_JOINT_STATES_TOPIC, 100)  # what it shows
        self.markers: list[MarkerArray] = []
        self.node.create_subscription(MarkerArray, "/sarathi/markers", self.markers.append, 100)

    def _get_scene(self, request, response):
        response.error_code.val = 1
        response.base_frame = "base_link"
        response.objects = list(self.objects)
        response.revision = self.revision
        return response

    def publish_revision(self) -> None:
        self.status.publish(
            ComponentStatus(
                name="path_planner",
                node="/sarathi/path_planner",
                values=[KeyValue(key="scene_revision", value=str(self.revision))],
            )
        )

    def joint_state(self, positions) -> None:
        msg = JointState(name=list(ARM), position=[float(v) for v in positions])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.states.publish(msg)
        self.slow_states.publish(msg)  # the robot thins /joint_states to this


@pytest.fixture
def graph(tmp_path, monkeypatch):
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    context = rclpy.Context()
    rclpy.init(context=context)
    reporter = Reporter(
        context=context,
        parameter_overrides=[
            Parameter("markers_rate_hz", value=20.0),
            Parameter("bag_dir", value=str(tmp_path / "bags")),
            Parameter("record_topics", value=["/joint_states", "/robot_description", "/sarathi/planned_path"]),
        ],
    )
    peer = Peer(context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(reporter)
    executor.add_node(peer.node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    reporter.trigger_configure()
    reporter.trigger_activate()
    yield reporter, peer
    executor.shutdown(timeout_sec=1.0)
    reporter.release()
    reporter.destroy_node()
    peer.node.destroy_node()
    rclpy.try_shutdown(context=context)
    thread.join(timeout=2.0)


def wait_until(condition, timeout: float = 10.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert condition(), what


def shown(peer: Peer) -> dict[tuple[str, int], Marker]:
    """The markers RViz would show now: each (ns, id) as last added, minus those deleted."""
    markers: dict[tuple[str, int], Marker] = {}
    for array in list(peer.markers):
        for marker in array.markers:
            if marker.action == Marker.DELETE:
                markers.pop((marker.ns, marker.id), None)
            else:
                markers[(marker.ns, marker.id)] = marker
    return markers


def test_markers_show_the_scene_the_planned_path_and_the_tcp_trail(graph):
    reporter, peer = graph
    peer.description.publish(String(data=urdf_path().read_text()))
    path = JointTrajectory(
        joint_names=ARM, points=[JointTrajectoryPoint(positions=HOME), JointTrajectoryPoint(positions=TARGET)]
    )
    peer.path.publish(path)
    wait_until(lambda: peer.status.get_subscription_count() > 0, what="the reporter does not hear statuses")
    peer.publish_revision()
    wait_until(
        lambda: {("scene/table", 0), ("scene/cyl", 0), ("scene/cyl", 1), ("planned_path", 0)} <= set(shown(peer)),
        what=f"markers: {sorted(shown(peer))}",
    )
    markers = shown(peer)
    table, cylinder, mesh = markers["scene/table", 0], markers["scene/cyl", 0], markers["scene/cyl", 1]
    assert table.type == Marker.CUBE and (table.scale.x, table.scale.y, table.scale.z) == (0.2, 0.3, 0.4)
    assert table.header.frame_id == "base_link" and table.pose.position.x == 0.5 and table.color.a == pytest.approx(0.6)
    assert cylinder.type == Marker.CYLINDER and (cylinder.scale.x, cylinder.scale.z) == (0.24, 0.2)
    assert cylinder.pose.position.z == 1.0 and cylinder.color.a < 0.5  # shown only, not checked
    assert mesh.type == Marker.TRIANGLE_LIST and len(mesh.points) == 3

    line = markers["planned_path", 0]
    model = kinematics.Kinematics(urdf_path())
    q = np.array(model.neutral)
    for end, positions in ((line.points[0], HOME), (line.points[-1], TARGET)):
        q[:6] = positions
        assert np.allclose([end.x, end.y, end.z], model.fk(q)[:3, 3], atol=1e-6)
    assert line.type == Marker.LINE_STRIP and len(line.points) > 20

    for k in range(40):  # the robot moves a1: the trail follows the tcp
        peer.joint_state([HOME[0] + 0.02 * k, *HOME[1:]])
        time.sleep(0.01)
    wait_until(
        lambda: ("tcp_trail", 0) in shown(peer) and len(shown(peer)["tcp_trail", 0].points) > 10, what="no tcp trail"
    )
    trail = shown(peer)["tcp_trail", 0].points
    assert math.hypot(trail[-1].x - trail[0].x, trail[-1].y - trail[0].y) > 0.1

    peer.objects, peer.revision = [box("table", 0.7)], 2  # the cylinder goes, the table moves
    peer.publish_revision()
    wait_until(lambda: ("scene/cyl", 0) not in shown(peer), what="the removed obstacle is still shown")
    assert shown(peer)["scene/table", 0].pose.position.x == pytest.approx(0.7)


def test_recording_starts_and_stops_at_run_time_and_closes_on_deactivation(graph, tmp_path):
    reporter, peer = graph
    assert reporter.state.values["recording"] == "off"
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    result = reporter.set_parameters([Parameter("bag_dir", value=str(blocker / "bags"))])[0]
    assert not result.successful and "a_file is not a directory" in result.reason and "hint" in result.reason

    peer.description.publish(String(data=urdf_path().read_text()))
    assert reporter.set_parameters([Parameter("record", value=True)])[0].successful
    first = reporter.state.values["recording"]
    assert first.startswith(str(tmp_path / "bags"))
    wait_until(lambda: "/joint_states" in reporter._recorder.recorded_topics, what="/joint_states not recorded")
    for k in range(50):
        peer.joint_state([0.01 * k] * 6)
        time.sleep(0.004)
    wait_until(lambda: int(reporter.state.values.get("recorded_messages", "0")) >= 40, timeout=5.0)
    assert reporter.set_parameters([Parameter("record", value=False)])[0].successful
    assert reporter.state.values["recording"] == "off"
    with Bag(first) as bag:
        assert bag.topics["/joint_states"].message_count == 50
        assert bag.topics["/robot_description"].message_count == 1  # latched: got it late

    assert reporter.set_parameters([Parameter("bag_format", value="sqlite3")])[0].successful
    assert reporter.set_parameters([Parameter("record", value=True)])[0].successful
    second = reporter.state.values["recording"]
    assert second != first
    wait_until(lambda: reporter._recorder is not None and reporter._recorder.recorded_topics, timeout=5.0)
    reporter.trigger_deactivate()  # closes the bag
    assert reporter.state.values["recording"] == "off"
    with Bag(second) as bag:
        assert bag.format.value == "sqlite3" and "/robot_description" in bag.topics
