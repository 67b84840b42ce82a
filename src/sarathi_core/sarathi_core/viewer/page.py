"""The viewer's web page: a viser server with the robot, its ghost, the scene, the planned path and a side panel.

No ROS here: the node (`sarathi_core.viewer.node`) feeds `ViewerPage` with what it follows and gives
it the callbacks of the buttons and sliders. viser ships its own web client, so nothing is fetched
at run time; each browser that opens the URL gets the same scene. Drawing calls may come from any
thread (viser sends them from its own event loop).

Scene tree: ``/robot/<link>`` (a frame per link, its visuals as meshes under it), ``/ghost/<link>``
(the same, translucent, posed by the joint sliders), ``/scene/<obstacle>``, ``/path/line`` and
``/path/waypoints``.
"""

from __future__ import annotations

import dataclasses
import ipaddress
import logging
import socket
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.viewer.robot import RobotVisuals
from sarathi_core.viewer.scene import SceneMesh

logger = logging.getLogger(__name__)

#: the planned path's colour (RGB) and its line width, m
PATH_RGB = (225, 30, 200)
PATH_WIDTH_M = 0.006
WAYPOINT_SIZE_M = 0.02
#: the ghost robot's colour and opacity
GHOST_RGB = (60, 200, 255)
GHOST_OPACITY = 0.35

Poses = dict[str, tuple[tuple[float, ...], tuple[float, ...]]]


def is_loopback(host: str) -> bool:
    """Whether every address `host` names (an address or a host name) is a loopback one."""
    try:
        infos = socket.getaddrinfo(host, None)
    except OSError:
        return False
    return bool(infos) and all(ipaddress.ip_address(info[4][0]).is_loopback for info in infos)


@dataclasses.dataclass(frozen=True)
class PageOptions:
    """How the page is served.

    Attributes:
        host: address to bind (127.0.0.1: this machine only).
        port: TCP port; 0 = any free one (`ViewerPage.url` says which).
        title: shown in the page's title bar.
    """

    host: str = "127.0.0.1"
    port: int = 8480
    title: str = "Sarathi"


@dataclasses.dataclass(frozen=True)
class JointSlider:
    """A ghost joint: its name, range (rad, m for prismatic) and first value."""

    name: str
    lower: float
    upper: float
    value: float


@dataclasses.dataclass
class PageCallbacks:
    """What the page's controls do (each called from a viser thread; keep them short or hand off)."""

    on_plan: Callable[[], None] = lambda: None
    on_execute: Callable[[], None] = lambda: None
    on_stop: Callable[[], None] = lambda: None
    on_ghost_from_robot: Callable[[], None] = lambda: None
    on_ghost: Callable[[dict[str, float]], None] = lambda values: None


class ViewerPage:
    """One viser server and what it shows. `start` serves it; `stop` ends it (idempotent)."""

    def __init__(self, options: PageOptions | None = None, callbacks: PageCallbacks | None = None) -> None:
        self.options = options or PageOptions()
        self.callbacks = callbacks or PageCallbacks()
        self.url = ""
        self._server: Any = None
        self._lock = threading.RLock()
        self._robot_frames: dict[str, Any] = {}
        self._ghost_frames: dict[str, Any] = {}
        self._robot_nodes: list[Any] = []
        self._scene_nodes: dict[str, Any] = {}
        self._path_nodes: list[Any] = []
        self._sliders: dict[str, Any] = {}
        self._slider_folder: Any = None
        self._quiet_sliders = False

    # ------------------------------------------------------------ lifecycle
    def start(self) -> str:
        """Serve the page; its URL.

        Raises:
            SarathiError: NOT_READY when the port is taken (viser would silently take the next one).
        """
        host, port = self.options.host, self.options.port
        try:
            server = viser.ViserServer(host=host, port=port, label=self.options.title, verbose=False)
        except OSError as exc:
            raise SarathiError(
                f"the viewer cannot serve on {host}:{port}: {exc.strerror or exc}",
                code=ErrorCode.NOT_READY,
                hint="check the viewer's `host` parameter (an address of this machine)",
            ) from exc
        bound = server.get_port()
        if port and bound != port:
            server.stop()
            raise SarathiError(
                f"the viewer cannot serve on {host}:{port}: the port is in use",
                code=ErrorCode.NOT_READY,
                hint="give the viewer another `port` (./sarathi view --port P; 0 = any free one)",
            )
        self._server = server
        server.scene.set_up_direction("+z")
        server.initial_camera.position = (1.25, -1.05, 0.95)
        server.initial_camera.look_at = (0.2, 0.0, 0.35)
        server.scene.add_grid("/grid", width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
        self._build_panel()
        self.url = f"http://{host}:{bound}"
        return self.url

    def stop(self) -> None:
        with self._lock:
            server, self._server = self._server, None
            self._robot_frames, self._ghost_frames, self._robot_nodes = {}, {}, []
            self._scene_nodes, self._path_nodes, self._sliders = {}, [], {}
            self._slider_folder = None
        if server is not None:
            server.stop()
        self.url = ""

    @property
    def serving(self) -> bool:
        return self._server is not None

    def clients(self) -> int:
        """How many browsers are connected."""
        return len(self._server.get_clients()) if self._server is not None else 0

    # ---------------------------------------------------------------- panel
    def _build_panel(self) -> None:
        gui = self._server.gui
        with gui.add_folder("Motion"):
            plan = gui.add_button("Plan", hint="plan a path from the robot to the ghost (plan_path)")
            execute = gui.add_button("Execute", hint="move the robot along the last plan (execute_path)")
            stop = gui.add_button("Stop", color="red", hint="stop the robot (/sarathi/stop)")
            self._message = gui.add_markdown("")
        plan.on_click(lambda _: self.callbacks.on_plan())
        execute.on_click(lambda _: self.callbacks.on_execute())
        stop.on_click(lambda _: self.callbacks.on_stop())
        self._slider_folder = gui.add_folder("Ghost")
        with self._slider_folder:
            sync = gui.add_button("Ghost to robot", hint="put the ghost where the robot is")
        sync.on_click(lambda _: self.callbacks.on_ghost_from_robot())
        with gui.add_folder("Components"):
            self._status = gui.add_markdown("_waiting for the first status_")
        with gui.add_folder("Events"):
            self._events = gui.add_markdown("_none yet_")

    def set_message(self, text: str) -> None:
        """The line under the motion buttons (what the last button did)."""
        if self._server is not None:
            self._message.content = text

    def set_status(self, markdown: str) -> None:
        if self._server is not None:
            self._status.content = markdown

    def set_events(self, markdown: str) -> None:
        if self._server is not None:
            self._events.content = markdown

    # ---------------------------------------------------------------- robot
    def show_robot(self, visuals: RobotVisuals, joints: Sequence[JointSlider]) -> None:
        """Draw a (new) robot and its ghost, with a slider per ghost joint."""
        if self._server is None:
            return
        scene = self._server.scene
        with self._lock:
            for node in self._robot_nodes:
                node.remove()
            self._robot_nodes, self._robot_frames, self._ghost_frames = [], {}, {}
            for root, frames, ghost in (("/robot", self._robot_frames, False), ("/ghost", self._ghost_frames, True)):
                for link in visuals.links:
                    frame = scene.add_frame(f"{root}/{link}", show_axes=False)
                    frames[link] = frame
                    self._robot_nodes.append(frame)
                for i, visual in enumerate(visuals.visuals):
                    node = scene.add_mesh_simple(
                        f"{root}/{visual.link}/visual_{i}",
                        visual.vertices.astype(np.float32),
                        visual.faces.astype(np.uint32),
                        color=GHOST_RGB if ghost else visual.rgb,
                        opacity=GHOST_OPACITY if ghost else (visual.opacity if visual.opacity < 1.0 else None),
                        cast_shadow=not ghost,
                    )
                    self._robot_nodes.append(node)
            self._make_sliders(joints)

    def _make_sliders(self, joints: Sequence[JointSlider]) -> None:
        for slider in self._sliders.values():
            slider.remove()
        self._sliders = {}
        gui = self._server.gui
        with self._slider_folder:
            for joint in joints:
                slider = gui.add_slider(
                    joint.name,
                    min=float(joint.lower),
                    max=float(joint.upper),
                    step=0.001,
                    initial_value=float(np.clip(joint.value, joint.lower, joint.upper)),
                )
                slider.on_update(lambda _: self._ghost_moved())
                self._sliders[joint.name] = slider

    def _ghost_moved(self) -> None:
        if not self._quiet_sliders:
            self.callbacks.on_ghost(self.ghost_values())

    def ghost_values(self) -> dict[str, float]:
        """The ghost's joint values, rad, by name."""
        return {name: float(slider.value) for name, slider in self._sliders.items()}

    def set_ghost_values(self, values: dict[str, float]) -> None:
        """Move the sliders (not calling on_ghost)."""
        self._quiet_sliders = True
        try:
            for name, value in values.items():
                slider = self._sliders.get(name)
                if slider is not None:
                    slider.value = float(np.clip(value, slider.min, slider.max))
        finally:
            self._quiet_sliders = False

    def show_ghost(self, visible: bool) -> None:
        """Show or hide the ghost (hidden while it stands where the robot is)."""
        with self._lock:
            for frame in self._ghost_frames.values():
                if frame.visible != visible:
                    frame.visible = visible

    def pose_robot(self, poses: Poses) -> None:
        self._pose(False, poses)

    def pose_ghost(self, poses: Poses) -> None:
        self._pose(True, poses)

    def _pose(self, ghost: bool, poses: Poses) -> None:
        if self._server is None:
            return
        with self._lock, self._server.atomic():
            # the frames are looked up under the lock: show_robot may just have replaced (and removed) them
            frames = self._ghost_frames if ghost else self._robot_frames
            for link, (xyz, wxyz) in poses.items():
                frame = frames.get(link)
                if frame is not None:
                    frame.position = xyz
                    frame.wxyz = wxyz

    # ---------------------------------------------------------------- scene
    def show_scene(self, meshes: Sequence[SceneMesh]) -> None:
        """Replace the drawn obstacles."""
        if self._server is None:
            return
        with self._lock:
            for node in self._scene_nodes.values():
                node.remove()
            self._scene_nodes = {}
            for mesh in meshes:
                self._scene_nodes[mesh.name] = self._server.scene.add_mesh_simple(
                    f"/scene/{mesh.name}",
                    mesh.vertices.astype(np.float32),
                    mesh.faces.astype(np.uint32),
                    color=mesh.rgb,
                    opacity=mesh.opacity if mesh.opacity < 1.0 else None,
                    side="double",
                )

    def scene_names(self) -> list[str]:
        return sorted(self._scene_nodes)

    def show_path(self, polyline: np.ndarray, waypoints: np.ndarray) -> None:
        """The planned path: the tcp `polyline`, shape (M, 3), m, and the tcp at each waypoint, shape (N, 3)."""
        if self._server is None:
            return
        with self._lock:
            for node in self._path_nodes:
                node.remove()
            self._path_nodes = []
            points = np.asarray(polyline, dtype=np.float32).reshape(-1, 3)
            if len(points) >= 2:
                segments = np.stack([points[:-1], points[1:]], axis=1)
                self._path_nodes.append(
                    self._server.scene.add_line_segments("/path/line", segments, PATH_RGB, thickness=PATH_WIDTH_M)
                )
            marks = np.asarray(waypoints, dtype=np.float32).reshape(-1, 3)
            if len(marks):
                self._path_nodes.append(
                    self._server.scene.add_point_cloud(
                        "/path/waypoints", marks, PATH_RGB, point_size=WAYPOINT_SIZE_M, point_shape="circle"
                    )
                )
