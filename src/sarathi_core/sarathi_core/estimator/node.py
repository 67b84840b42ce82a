"""Estimator node: filtered joint state with confidence on ``/sarathi/joint_estimate``.

Turns every ``/joint_states`` message into a `JointSample` (stamped by its header, or
by the time of receipt when the header stamp is zero), hands it to the plugin and
publishes the plugin's estimate as ``sarathi_msgs/JointEstimate``. A sample the plugin
rejects, or that makes it fail, is logged (throttled) and counted in the next
estimate's ``samples_dropped``; bad input never stops the node. ``~/reset``
(std_srvs/Trigger) makes the plugin start afresh from the next sample.

``/joint_states`` are taken on the component's side node ``/sarathi/estimator/input``
(`Component.fast_subscription`: under the runner's MultiThreadedExecutor, one 250 Hz
subscription costs a large part of a core, ros2/rclpy#1223). A lock keeps the plugin
to one call at a time.
"""

from __future__ import annotations

import threading
import traceback

import numpy as np
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_core.component import SLOW_ESTIMATE_TOPIC, Component, Thinned
from sarathi_core.estimator.interface import (
    SAMPLES_DROPPED_MAX,
    EstimatorPlugin,
    JointSample,
    JointStateEstimate,
    RejectedSample,
)
from sarathi_core.framework.errors import SarathiError
from sarathi_msgs.msg import JointEstimate


class Estimator(Component):
    COMPONENT = "estimator"
    INPUT_PRIORITY = 41  # the controllers follow the estimate: it must not fall behind the samples
    PLUGIN_INTERFACE = EstimatorPlugin
    DEFAULT_PLUGIN = "kalman"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._publisher = self._slow_publisher = None
        self._lock = threading.Lock()  # one plugin call at a time
        self._failed = 0  # samples lost to plugin failures (the plugin counts its own rejections)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.fast_subscription(JointState, "/joint_states", self._on_joint_state, 50)

    def on_configure_component(self) -> None:
        self._publisher = self.create_lifecycle_publisher(JointEstimate, "/sarathi/joint_estimate", 10)
        self._slow_publisher = self.create_lifecycle_publisher(JointEstimate, SLOW_ESTIMATE_TOPIC, 10)
        self._slow = Thinned()

    def on_cleanup_component(self) -> None:
        if self._publisher is not None:
            self.destroy_lifecycle_publisher(self._publisher)
            self.destroy_lifecycle_publisher(self._slow_publisher)
            self._publisher = self._slow_publisher = None

    def _on_joint_state(self, msg: JointState) -> None:
        plugin, publisher, slow = self.plugin, self._publisher, self._slow_publisher
        if not self.is_active or plugin is None or publisher is None or slow is None:
            return
        stamp = msg.header.stamp
        if stamp.sec == 0 and stamp.nanosec == 0:
            stamp = self.get_clock().now().to_msg()
        try:
            sample = JointSample(
                stamp.sec + 1e-9 * stamp.nanosec, tuple(msg.name), np.asarray(msg.position, dtype=float)
            )
            with self._lock:
                out = self._message(plugin.update(sample))
        except RejectedSample as exc:
            self.get_logger().warning(f"{exc}", throttle_duration_sec=5.0)
            return
        except SarathiError as exc:
            self._failed = min(SAMPLES_DROPPED_MAX, self._failed + 1)
            self.get_logger().warning(f"no estimate: {exc}", throttle_duration_sec=10.0)
            return
        except Exception:  # a plugin's bug must not stop the node
            self._failed = min(SAMPLES_DROPPED_MAX, self._failed + 1)
            self.get_logger().error(
                f"estimator plugin {self.state.plugin} raised:\n{traceback.format_exc()}", throttle_duration_sec=10.0
            )
            return
        out.header.stamp = stamp
        out.header.frame_id = msg.header.frame_id
        self._failed = 0
        publisher.publish(out)
        if self._slow.due():
            slow.publish(out)

    def _message(self, estimate: JointStateEstimate) -> JointEstimate:
        """The message of `estimate`; its header is the caller's."""
        return JointEstimate(
            name=list(estimate.names),
            estimator=self.state.plugin,
            position=estimate.position.tolist(),
            velocity=estimate.velocity.tolist(),
            acceleration=estimate.acceleration.tolist(),
            position_variance=estimate.position_variance.tolist(),
            velocity_variance=estimate.velocity_variance.tolist(),
            acceleration_variance=estimate.acceleration_variance.tolist(),
            samples_dropped=min(SAMPLES_DROPPED_MAX, int(estimate.samples_dropped) + self._failed),
        )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            with self._lock:
                self.require_plugin().reset()
        except SarathiError as exc:
            response.success, response.message = False, str(exc)
            return response
        except Exception as exc:  # a plugin's bug must not stop the node
            self.get_logger().error(f"reset of plugin {self.state.plugin} raised:\n{traceback.format_exc()}")
            response.success, response.message = False, f"the plugin's reset raised {type(exc).__name__}: {exc}"
            return response
        response.success = True
        response.message = f"{self.state.plugin}: the estimate starts afresh from the next sample"
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Estimator], args)
