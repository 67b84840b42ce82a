"""Sequencer node: watches execution against the trajectory and acts on violations (thesis 5.1.1).

Monitoring arrives with the trajectory and control issue; its tolerances are declared now.
"""

from __future__ import annotations

from sarathi_core.component import Component
from sarathi_core.framework.parameters import ParameterSpec


class Sequencer(Component):
    COMPONENT = "sequencer"
    PARAMETERS = (
        ParameterSpec("path_tolerance", 0.05, "Largest allowed deviation from the trajectory, rad.",
                      min_value=1e-4, max_value=1.0),
        ParameterSpec("violation_action", "abort", "What to do on a violation.",
                      choices=("slow", "pause", "abort", "replan")),
    )


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Sequencer], args)
