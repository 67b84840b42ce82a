"""Reporter node: the framework's status stream, ``/sarathi/report`` at a fixed rate.

Each report carries every component's latest status and the latest robot state
and estimate. Markers and bag recording arrive with the service issue.
"""

from __future__ import annotations

from sarathi_msgs.msg import ComponentStatus, JointEstimate, Report
from sensor_msgs.msg import JointState

from sarathi_core.component import STATUS_QOS, STATUS_TOPIC, Component
from sarathi_core.framework.parameters import ParameterSpec


class Reporter(Component):
    COMPONENT = "reporter"
    PARAMETERS = (
        ParameterSpec("rate_hz", 10.0, "Rate of /sarathi/report, Hz.", min_value=0.1, max_value=250.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._components: dict[str, ComponentStatus] = {}
        self._joint_state = JointState()
        self._estimate = JointEstimate()
        self._publisher = None
        self._timer = None
        self.create_subscription(ComponentStatus, STATUS_TOPIC, self._on_status, STATUS_QOS)
        self.create_subscription(JointState, "/joint_states", self._on_joint_state, 10)
        self.create_subscription(JointEstimate, "/sarathi/joint_estimate", self._on_estimate, 10)

    def on_configure_component(self) -> None:
        self._publisher = self.create_lifecycle_publisher(Report, "/sarathi/report", 10)

    def on_activate_component(self) -> None:
        self._timer = self.create_timer(1.0 / self.param("rate_hz"), self._publish)

    def on_deactivate_component(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None

    def on_cleanup_component(self) -> None:
        self.on_deactivate_component()
        if self._publisher is not None:
            self.destroy_lifecycle_publisher(self._publisher)
            self._publisher = None

    def on_parameters_changed(self, changed: dict) -> None:
        if "rate_hz" in changed and self._timer is not None:
            self.on_deactivate_component()
            self.on_activate_component()

    def _on_status(self, status: ComponentStatus) -> None:
        self._components[status.node] = status

    def _on_joint_state(self, msg: JointState) -> None:
        self._joint_state = msg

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


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Reporter], args)
