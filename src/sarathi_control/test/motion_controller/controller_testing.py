"""Shared by the controller tests: a plugin configured as the motion controller would."""

import logging
import pathlib

import numpy as np

from sarathi_control.motion_controller.interface import ControlLimits

PERIOD = 0.004


def limits(dof: int) -> ControlLimits:
    """+-3 rad, 1 rad/s, 2 rad/s^2 on every joint."""
    return ControlLimits(np.full(dof, -3.0), np.full(dof, 3.0), np.full(dof, 1.0), np.full(dof, 2.0))


def configured(cls, **parameters):
    """An instance of controller plugin `cls` with its defaults, overridden by `parameters`."""
    from sarathi_core.framework.plugins import PluginContext

    plugin = cls()
    values = {s.name: s.default for s in cls.parameters} | parameters
    plugin.configure(PluginContext("motion_controller", values, pathlib.Path("."), logging.getLogger("test")))
    return plugin
