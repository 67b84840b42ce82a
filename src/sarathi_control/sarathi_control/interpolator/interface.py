"""Interpolator plugin interface (group ``sarathi.interpolators``)."""

from __future__ import annotations

import abc

import numpy as np

from sarathi_core.framework.plugins import Plugin, pending_plugin


class InterpolatorPlugin(Plugin):
    """A set-point every control period from the active trajectory (thesis 5.1.1)."""

    GROUP = "sarathi.interpolators"
    INTERFACE_VERSION = 1

    @abc.abstractmethod
    def set_point(self, t_s: float) -> np.ndarray:
        """Set-point at time `t_s` (s from the trajectory's start), shape (dof,), rad."""


PendingInterpolator = pending_plugin(InterpolatorPlugin, "interpolation",
                                     "the trajectory generation and control issue")
