"""Free motion node: raw joint motion, bypassing planning (``/sarathi/free_motion``)."""

from __future__ import annotations

from sarathi_msgs.action import FreeMotion as FreeMotionAction

from sarathi_core.component import Component
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec


class FreeMotion(Component):
    COMPONENT = "free_motion"
    PARAMETERS = (
        ParameterSpec("velocity_scaling", 0.2, "Default fraction of the joint velocity limits.",
                      min_value=0.001, max_value=1.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.action_server(FreeMotionAction, "/sarathi/free_motion", self._free_motion)

    def _free_motion(self, goal_handle) -> FreeMotionAction.Result:
        raise NotAvailableError("free_motion is not available yet: no robot can be moved",
                                "free motion arrives with the trajectory and control issue")


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([FreeMotion], args)
