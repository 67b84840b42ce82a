"""Command processor node: runs client commands, plan -> time -> execute (``/sarathi/move_to``).

The MoveTo pipeline arrives with the service issue; until then a goal is
answered with NOT_AVAILABLE and a hint, never a fake result.
"""

from __future__ import annotations

from sarathi_msgs.action import MoveTo

from sarathi_core.component import Component
from sarathi_core.framework.errors import NotAvailableError
from sarathi_core.framework.parameters import ParameterSpec


class CommandProcessor(Component):
    COMPONENT = "command_processor"
    PARAMETERS = (
        ParameterSpec("queue_size", 0, "Goals queued while busy; 0 rejects a goal that arrives "
                      "while another runs.", min_value=0, max_value=100),
        ParameterSpec("default_velocity_scaling", 0.5, "Velocity scaling used when a goal gives 0.",
                      min_value=0.01, max_value=1.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.action_server(MoveTo, "/sarathi/move_to", self._move_to)

    def _move_to(self, goal_handle) -> MoveTo.Result:
        raise NotAvailableError(
            "move_to is not available yet: planning, timing and execution are not wired together",
            hint="the MoveTo pipeline arrives with the 'Sarathi as a service' issue; use the "
                 "components' own interfaces as they become available")


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([CommandProcessor], args)
