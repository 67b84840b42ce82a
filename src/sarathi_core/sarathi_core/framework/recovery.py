"""The commands that clear a fault, named the same way by every hint of the fault path. Pure Python.

A latched fault (the event processor's) is cleared by ``./sarathi reset`` (``/sarathi/reset``). A fault
of the robot's link also needs the link reset: the arm server stops the arm until it is told to go on,
and ``./sarathi reset --robot`` (``/sarathi/robot/reset``, then ``/sarathi/reset``) does both. Whatever
the robot's process or link had to do with the fault, the hint names the second.
"""

from __future__ import annotations

#: Clears the event processor's latched fault.
RESET = "./sarathi reset"
#: Resets the robot's link, then clears the latched fault.
RESET_ROBOT = "./sarathi reset --robot"


def reset_command(component: str = "") -> str:
    """The command that clears a fault raised by or about `component` (a name or a node, e.g.
    ``robot`` or ``/sarathi/robot``): `RESET_ROBOT` for the robot, `RESET` for any other."""
    return RESET_ROBOT if component.rstrip("/").rsplit("/", 1)[-1] == "robot" else RESET


def reset_hint(component: str = "", cause: str = "remove the cause") -> str:
    """``"<cause>, then '<command>'"`` with the command of `reset_command`."""
    command = reset_command(component)
    services = "/sarathi/robot/reset, then /sarathi/reset" if command == RESET_ROBOT else "/sarathi/reset"
    return f"{cause}, then '{command}' (services {services})"
