"""Parameter estimator node: model parameters such as the payload (thesis 5.1.1).

Payload estimation from joint torques arrives with the service issue; until then
``~/estimate_payload`` answers NOT_AVAILABLE.
"""

from __future__ import annotations

from std_srvs.srv import Trigger

from sarathi_core.component import Component
from sarathi_core.framework.parameters import ParameterSpec


class ParameterEstimator(Component):
    COMPONENT = "parameter_estimator"
    PARAMETERS = (
        ParameterSpec("window_s", 2.0, "Length of the torque window used per estimate, s.",
                      min_value=0.1, max_value=60.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.create_service(Trigger, "~/estimate_payload", self._estimate_payload)

    def _estimate_payload(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = False
        response.message = ("payload estimation is not available yet (arrives with the 'Sarathi as a "
                            "service' issue)")
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([ParameterEstimator], args)
