"""Interpolator node: one set-point every control period from the active trajectory."""

from __future__ import annotations

from sarathi_control.interpolator.interface import InterpolatorPlugin
from sarathi_core.component import Component
from sarathi_core.framework.parameters import ParameterSpec


class Interpolator(Component):
    COMPONENT = "interpolator"
    PLUGIN_INTERFACE = InterpolatorPlugin
    DEFAULT_PLUGIN = "pending"
    PARAMETERS = (
        ParameterSpec("control_period_s", 0.004, "Period of the set-points, s.",
                      min_value=0.0005, max_value=0.1),
    )


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Interpolator], args)
