"""Motion controller node: moves the robot along a path (thesis 5.3, table 5.1).

Interface: ``/sarathi/execute_path`` (ExecutePath), ``~/set_path``, ``~/erase_path``,
``~/stop``; parameters ``preferred_path_space``, ``position_tolerance``.
"""

from __future__ import annotations

from sarathi_msgs.action import ExecutePath
from sarathi_msgs.srv import SetPath
from std_srvs.srv import Trigger

from sarathi_control.motion_controller.interface import ControllerPlugin
from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec

_HINT = "controllers (time_invariant, trajectory_tracking) arrive with the trajectory and control issue"


class MotionController(Component):
    COMPONENT = "motion_controller"
    PLUGIN_INTERFACE = ControllerPlugin
    DEFAULT_PLUGIN = "pending"
    PARAMETERS = (
        ParameterSpec("preferred_path_space", "joint", "Space the controller prefers paths in.",
                      choices=("joint", "cartesian"), read_only=True),
        ParameterSpec("position_tolerance", 0.005, "Tolerance on the final position, rad.",
                      min_value=1e-5, max_value=0.5),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.action_server(ExecutePath, "/sarathi/execute_path", self._execute)
        self.create_service(SetPath, "~/set_path", self._set_path)
        self.create_service(Trigger, "~/erase_path", self._erase_path)
        self.create_service(Trigger, "~/stop", self._stop)

    def _execute(self, goal_handle) -> ExecutePath.Result:
        self.require_plugin()
        raise NotAvailableError("execute_path is not available yet: no controller is installed", _HINT)

    @service_handler
    def _set_path(self, request: SetPath.Request, response: SetPath.Response) -> SetPath.Response:
        self.require_plugin()
        raise NotAvailableError("set_path is not available yet: no controller is installed", _HINT)

    def _erase_path(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = True, "no path was set"
        return response

    def _stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = True, "not moving"
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([MotionController], args)
