"""Parameters that several components declare, each specified once (pure, no ROS).

`velocity_scaling` is every moving component's default for a request that gives
none; the defaults differ on purpose and are listed here side by side. The
acceleration parameters size the joints' acceleration limits, which URDFs do not
carry, the same way in the robot, the trajectory generator, the interpolator and the
motion controller.
"""

from __future__ import annotations

import math

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec

#: default velocity scaling per component: full speed where a timing law is computed (the
#: request's own scaling is applied by whoever asks), slower where motion is less guarded
DEFAULT_VELOCITY_SCALING = {
    "trajectory_generator": 1.0,  # the command processor passes each goal's scaling
    "motion_controller": 0.5,  # a path executed without a timed trajectory
    "robot": 0.3,  # goto_position: point to point, no planned path
    "free_motion": 0.2,  # raw joint motion, bypassing planning
}


def velocity_scaling(component: str) -> ParameterSpec:
    """The `velocity_scaling` parameter of `component` (a key of DEFAULT_VELOCITY_SCALING)."""
    return ParameterSpec(
        "velocity_scaling",
        DEFAULT_VELOCITY_SCALING[component],
        "Default fraction of the joint velocity limits, for a request that gives none.",
        min_value=0.001,
        max_value=1.0,
    )


#: acceleration limit per unit velocity limit, 1/s: ACCELERATION_RATIO's default, typed for code that uses it
DEFAULT_ACCELERATION_RATIO = 2.0

ACCELERATION_RATIO = ParameterSpec(
    "acceleration_ratio",
    DEFAULT_ACCELERATION_RATIO,
    "Acceleration limit of a joint = this x its velocity limit from the URDF, "
    "1/s, unless acceleration_limits gives it (URDFs carry no acceleration limits).",
    min_value=0.1,
    max_value=50.0,
)

ACCELERATION_LIMITS = ParameterSpec(
    "acceleration_limits",
    [0.0],
    "Acceleration limit of each joint of the robot description, in its joint "
    "order, rad/s^2; a joint without a value > 0 here (by default none has one) gets acceleration_ratio x "
    "its velocity limit.",
    read_only=True,
)


def requested_scaling(name: str, requested: float, default: float) -> float:
    """The scaling a request asks for (`requested`), or `default` (the parameter's) when it gives 0.

    Raises:
        SarathiError: INVALID_REQUEST when `requested` is not 0 and not in (0, 1].
    """
    if requested == 0.0:
        return float(default)
    if not (math.isfinite(requested) and 0.0 < requested <= 1.0):
        raise SarathiError(
            f"{name} {requested} is outside (0, 1]",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"give a fraction of the joint limits, e.g. 0.5, or 0 for the {name} parameter",
        )
    return float(requested)
