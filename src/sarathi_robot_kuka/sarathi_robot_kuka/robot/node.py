"""Robot node: the uniform robot interface (thesis 5.5, table 5.3).

Interface: ``/sarathi/goto_position`` (GotoPosition), ``/sarathi/get_position``,
``/sarathi/stop``, ``/sarathi/solve_ik``, ``/sarathi/solve_fk``, ``~/reset``;
``/joint_states`` and ``/robot_description`` out; parameters ``robot_dof``,
``gripper_dof``, ``host_name``, ``host_port``.
"""

from __future__ import annotations

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.srv import GetPosition, SolveFK, SolveIK
from std_srvs.srv import Trigger

from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_robot_kuka.robot.interface import RobotPlugin

_HINT = "robot plugins (kuka_kr5_sdh, urdf_generic) and kinematics arrive with the robot issue"


class Robot(Component):
    COMPONENT = "robot"
    PLUGIN_INTERFACE = RobotPlugin
    DEFAULT_PLUGIN = "pending"
    PARAMETERS = (
        ParameterSpec("robot_dof", 6, "Active joints, used for planning.", min_value=1, max_value=64),
        ParameterSpec("gripper_dof", 7, "Passive joints (gripper), held during planning.",
                      min_value=0, max_value=64),
        ParameterSpec("host_name", "127.0.0.1", "Host of the robot (arm) server."),
        ParameterSpec("host_port", 49152, "UDP port of the arm server.", min_value=1, max_value=65535),
        ParameterSpec("position_tolerance", 0.002, "Tolerance of goto_position, rad.",
                      min_value=1e-5, max_value=0.5),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.action_server(GotoPosition, "/sarathi/goto_position", self._goto_position)
        self.create_service(GetPosition, "/sarathi/get_position", self._get_position)
        self.create_service(SolveIK, "/sarathi/solve_ik", self._solve_ik)
        self.create_service(SolveFK, "/sarathi/solve_fk", self._solve_fk)
        self.create_service(Trigger, "/sarathi/stop", self._stop)
        self.create_service(Trigger, "~/reset", self._reset)

    def _goto_position(self, goal_handle) -> GotoPosition.Result:
        self.require_plugin()
        raise NotAvailableError("goto_position is not available yet: no robot plugin is installed", _HINT)

    @service_handler
    def _get_position(self, request: GetPosition.Request, response: GetPosition.Response) -> GetPosition.Response:
        self.require_plugin()
        raise NotAvailableError("get_position is not available yet: no robot plugin is installed", _HINT)

    @service_handler
    def _solve_ik(self, request: SolveIK.Request, response: SolveIK.Response) -> SolveIK.Response:
        self.require_plugin()
        raise NotAvailableError("solve_ik is not available yet: no kinematic model is loaded", _HINT)

    @service_handler
    def _solve_fk(self, request: SolveFK.Request, response: SolveFK.Response) -> SolveFK.Response:
        self.require_plugin()
        raise NotAvailableError("solve_fk is not available yet: no kinematic model is loaded", _HINT)

    def _stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = False
        response.message = "no robot is connected, nothing to stop (" + _HINT + ")"
        return response

    def _reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.state.clear_error()
        response.success, response.message = True, "cleared the last error"
        self.publish_status()
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Robot], args)
