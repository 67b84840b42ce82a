"""Path planner node: collision-free paths through key points (thesis 5.4, table 5.2).

Interface: ``/sarathi/plan_path`` (PlanPath), ``/sarathi/set_scene``,
``/sarathi/get_scene``, ``/sarathi/scene_updates`` (in), ``/sarathi/planned_path`` (out).
"""

from __future__ import annotations

from sarathi_msgs.action import PlanPath
from sarathi_msgs.msg import SceneUpdate
from sarathi_msgs.srv import GetScene, SetScene
from trajectory_msgs.msg import JointTrajectory

from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.path_planner.interface import PlannerPlugin

_SCENE_HINT = "scenes (YAML, Open Inventor) arrive with the path planning issue"


class PathPlanner(Component):
    COMPONENT = "path_planner"
    PLUGIN_INTERFACE = PlannerPlugin
    DEFAULT_PLUGIN = "pending"
    PARAMETERS = (
        ParameterSpec("planning_time", 5.0, "Time limit per planning request, s.",
                      min_value=0.01, max_value=600.0),
        ParameterSpec("space_type", "joint", "Default space of key points (thesis spaceType).",
                      choices=("joint", "cartesian")),
        ParameterSpec("simplify", True, "Shortcut and simplify planned paths."),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._path_pub = self.create_publisher(JointTrajectory, "/sarathi/planned_path", 10)
        self.action_server(PlanPath, "/sarathi/plan_path", self._plan_path)
        self.create_service(SetScene, "/sarathi/set_scene", self._set_scene)
        self.create_service(GetScene, "/sarathi/get_scene", self._get_scene)
        self.create_subscription(SceneUpdate, "/sarathi/scene_updates", self._on_scene_update, 10)

    def _plan_path(self, goal_handle) -> PlanPath.Result:
        self.require_plugin()
        raise NotAvailableError("plan_path is not available yet: there is no scene or planner to plan with",
                                _SCENE_HINT.replace("scenes", "scenes and planners"))

    @service_handler
    def _set_scene(self, request: SetScene.Request, response: SetScene.Response) -> SetScene.Response:
        self.require_active()
        raise NotAvailableError("set_scene is not available yet: no scene model is built", _SCENE_HINT)

    @service_handler
    def _get_scene(self, request: GetScene.Request, response: GetScene.Response) -> GetScene.Response:
        self.require_active()
        raise NotAvailableError("get_scene is not available yet: no scene model is built", _SCENE_HINT)

    def _on_scene_update(self, update: SceneUpdate) -> None:
        self.get_logger().warning(f"scene update ignored: {_SCENE_HINT}", throttle_duration_sec=10.0)


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([PathPlanner], args)
