"""The description of a robot plugin, without connecting to the robot (pure, no ROS).

For tools that need a robot's URDF and joint groups but no running system, e.g.
``sarathi plot trajectory --robot NAME``.
"""

from __future__ import annotations

from typing import Any

from sarathi_core.framework.plugins import configured_plugin
from sarathi_core.robot.interface import RobotDescription, RobotPlugin


def describe_robot_plugin(name: str, **parameters: Any) -> RobotDescription:
    """The description of the robot plugin `name`, configured with its defaults updated by `parameters`.

    Raises:
        PluginError: UNKNOWN_PLUGIN (with the installed robots) or PLUGIN_LOAD_FAILED;
        SarathiError: the plugin's own refusal of its configuration.
    """
    plugin = configured_plugin(RobotPlugin, name, "robot", **parameters)
    try:
        return plugin.description()  # type: ignore[attr-defined]
    finally:
        plugin.shutdown()
