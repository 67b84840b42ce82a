"""Trajectory generator node: a timing law on a path (``/sarathi/generate_trajectory``)."""

from __future__ import annotations

from sarathi_msgs.srv import GenerateTrajectory
from trajectory_msgs.msg import JointTrajectory

from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_planner.trajectory_generator.interface import TrajectoryGeneratorPlugin


class TrajectoryGenerator(Component):
    COMPONENT = "trajectory_generator"
    PLUGIN_INTERFACE = TrajectoryGeneratorPlugin
    DEFAULT_PLUGIN = "pending"
    PARAMETERS = (
        ParameterSpec("velocity_scaling", 1.0, "Default fraction of the joint velocity limits.",
                      min_value=0.001, max_value=1.0),
        ParameterSpec("acceleration_scaling", 1.0, "Default fraction of the joint acceleration limits.",
                      min_value=0.001, max_value=1.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._trajectory_pub = self.create_publisher(JointTrajectory, "/sarathi/trajectory", 10)
        self.create_service(GenerateTrajectory, "/sarathi/generate_trajectory", self._generate)

    @service_handler
    def _generate(self, request: GenerateTrajectory.Request,
                  response: GenerateTrajectory.Response) -> GenerateTrajectory.Response:
        self.require_plugin()
        raise NotAvailableError("generate_trajectory is not available yet: no timing law is installed",
                                "toppra, spline_scaling and ruckig arrive with the trajectory and "
                                "control issue")


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([TrajectoryGenerator], args)
