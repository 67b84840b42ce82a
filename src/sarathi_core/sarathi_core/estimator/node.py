"""Estimator node: filtered joint state with confidence on ``/sarathi/joint_estimate``."""

from __future__ import annotations

import numpy as np
from sarathi_msgs.msg import JointEstimate
from sensor_msgs.msg import JointState

from sarathi_core.component import Component
from sarathi_core.estimator.interface import EstimatorPlugin, JointSample
from sarathi_core.framework.errors import SarathiError


class Estimator(Component):
    COMPONENT = "estimator"
    PLUGIN_INTERFACE = EstimatorPlugin
    DEFAULT_PLUGIN = "pending"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._publisher = None
        self.create_subscription(JointState, "/joint_states", self._on_joint_state, 10)

    def on_configure_component(self) -> None:
        self._publisher = self.create_lifecycle_publisher(JointEstimate, "/sarathi/joint_estimate", 10)

    def on_cleanup_component(self) -> None:
        if self._publisher is not None:
            self.destroy_lifecycle_publisher(self._publisher)
            self._publisher = None

    def _on_joint_state(self, msg: JointState) -> None:
        if not self.is_active or self.plugin is None:
            return
        sample = JointSample(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                             tuple(msg.name), np.asarray(msg.position, dtype=float))
        try:
            estimate = self.plugin.update(sample)
        except SarathiError as exc:
            self.get_logger().warning(f"no estimate: {exc}", throttle_duration_sec=10.0)
            return
        out = JointEstimate(name=list(estimate.names), estimator=self.state.plugin,
                            position=estimate.position.tolist(), velocity=estimate.velocity.tolist(),
                            acceleration=estimate.acceleration.tolist(),
                            position_variance=estimate.position_variance.tolist(),
                            velocity_variance=estimate.velocity_variance.tolist(),
                            acceleration_variance=estimate.acceleration_variance.tolist())
        out.header = msg.header
        self._publisher.publish(out)


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Estimator], args)
