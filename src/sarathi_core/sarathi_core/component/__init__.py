"""The rclpy side of the framework: `Component`, the base lifecycle node of every Sarathi
component, and the names its users import (topics, QoS profiles, `service_handler`,
`descriptor_for`, `Thinned`).

The parts: `base` (the class and its lifecycle), `parameters` (declaring, checking and
remembering parameters), `plugin_host` (loading and switching plugins), `status` (status,
events and the plugin log bridge), `interface` (action and service wrappers) and `topics`.
The pure halves they build on are in `sarathi_core.framework`.
"""

from sarathi_core.component.base import Component
from sarathi_core.component.interface import service_handler
from sarathi_core.component.parameters import descriptor_for
from sarathi_core.component.topics import (
    EVENTS_TOPIC,
    NAMESPACE,
    SLOW_ESTIMATE_TOPIC,
    SLOW_JOINT_STATES_TOPIC,
    SLOW_RATE_HZ,
    STATUS_TOPIC,
    Thinned,
)
from sarathi_core.ros.qos import EVENTS_QOS, STATUS_QOS

__all__ = [
    "Component",
    "EVENTS_QOS",
    "EVENTS_TOPIC",
    "NAMESPACE",
    "SLOW_ESTIMATE_TOPIC",
    "SLOW_JOINT_STATES_TOPIC",
    "SLOW_RATE_HZ",
    "STATUS_QOS",
    "STATUS_TOPIC",
    "Thinned",
    "descriptor_for",
    "service_handler",
]
