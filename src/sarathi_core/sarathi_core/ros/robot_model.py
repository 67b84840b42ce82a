"""Follow the robot model on ``/robot_description`` (URDF) and ``/robot_description_semantic`` (SRDF).

Both are latched and may arrive in either order. `RobotModelFollower` calls back with the
URDF and its joint groups (`semantic.groups_for`) whenever the pair changes: a URDF that
arrives before its SRDF counts as every joint active until the SRDF comes.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.node import Node
from std_msgs.msg import String

from sarathi_core.robot.semantic import JointGroups, groups_for
from sarathi_core.ros.qos import LATCHED

DESCRIPTION_TOPIC = "/robot_description"
SEMANTIC_TOPIC = "/robot_description_semantic"


class RobotModelFollower:
    """Calls `on_model(urdf, groups)` with each new, consistent robot model.

    `on_model` may raise `SarathiError`; `on_error(exc)` then gets it.
    """

    def __init__(
        self, node: Node, on_model: Callable[[str, JointGroups], None], on_error: Callable[[Exception], None]
    ) -> None:
        self._on_model, self._on_error = on_model, on_error
        self._urdf: str | None = None
        self._srdf: str | None = None
        self._last: tuple[str, JointGroups] | None = None
        node.create_subscription(String, DESCRIPTION_TOPIC, self._on_urdf, LATCHED)
        node.create_subscription(String, SEMANTIC_TOPIC, self._on_srdf, LATCHED)

    def _on_urdf(self, msg: String) -> None:
        self._urdf = msg.data
        self._update()

    def _on_srdf(self, msg: String) -> None:
        self._srdf = msg.data
        self._update()

    def _update(self) -> None:
        if self._urdf is None:
            return
        try:
            model = (self._urdf, groups_for(self._urdf, self._srdf))
            if model == self._last:
                return
            self._last = model
            self._on_model(*model)
        except Exception as exc:  # noqa: BLE001 - the component reports it as an event
            self._on_error(exc)
