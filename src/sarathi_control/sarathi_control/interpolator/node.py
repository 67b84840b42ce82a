"""Interpolator node: set-points every control period from a timed trajectory (thesis 5.1.1).

Interface: ``/sarathi/interpolate`` (Interpolate): a timed JointTrajectory of the robot's
active joints in, its set-points every `period` out (positions, velocities,
accelerations, time_from_start), with the method used and the computation time. A
request may name another method than the node's `plugin` (loaded once with its
default parameters, then kept). The joints' limits are the trajectory generator's:
position and velocity limits from ``/robot_description``, acceleration limits from
the `acceleration_ratio` and `acceleration_limits` parameters (the same parameters,
with the same defaults, as the trajectory generator's: see its `robot_limits`).
"""

from __future__ import annotations

import math
import time

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from sarathi_control.interpolator.interface import InterpolatorPlugin, JointLimits, TimedTrajectory
from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.motion_parameters import ACCELERATION_LIMITS, ACCELERATION_RATIO
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.robot.limits import RobotLimits
from sarathi_core.robot.semantic import JointGroups
from sarathi_core.ros.messages import trajectory_msg
from sarathi_core.ros.robot_model import RobotModelFollower
from sarathi_msgs.msg import Event
from sarathi_msgs.srv import Interpolate


class Interpolator(Component):
    COMPONENT = "interpolator"
    PLUGIN_INTERFACE = InterpolatorPlugin
    DEFAULT_PLUGIN = "cubic"
    PARAMETERS = (
        ParameterSpec(
            "control_period_s",
            0.004,
            "Period of the set-points when a request gives none, s.",
            min_value=0.0005,
            max_value=0.1,
        ),
        ACCELERATION_RATIO,  # the trajectory generator's too: both derive the same limits
        ACCELERATION_LIMITS,
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._robot: RobotLimits | None = None  # replaced whole, read once per request
        self.create_service(Interpolate, "/sarathi/interpolate", self._interpolate)
        self._active: tuple[str, ...] = ()
        self._robot_model = RobotModelFollower(self, self._on_robot_model, self._robot_model_rejected)
        self.state.values.update(robot="no robot description yet", interpolation_status="idle")

    def check_parameter(self, name: str, value) -> str | None:
        if name == "acceleration_limits":
            bad = [v for v in value if not (isinstance(v, (int, float)) and math.isfinite(v))]
            if bad:
                return f"acceleration_limits must be numbers (rad/s^2; <= 0: derived), not {bad!r}"
        return None

    def _on_robot_model(self, urdf: str, groups: JointGroups) -> None:
        robot = RobotLimits.from_urdf(urdf)
        self._robot, self._active = robot, groups.active
        self.state.values["robot"] = f"{robot.robot_name} ({len(robot.joint_names)} joints)"

    def _robot_model_rejected(self, exc: Exception) -> None:
        if not isinstance(exc, SarathiError):
            raise exc
        self.emit(Event.ERROR, "robot_description_rejected", exc.code, exc.message, exc.hint)

    @service_handler
    def _interpolate(self, request: Interpolate.Request, response: Interpolate.Response) -> Interpolate.Response:
        name, plugin = self.plugin_for_request(request.method)
        robot, active = self._robot, self._active
        if robot is None:
            raise NotReadyError(
                "the interpolator has no robot yet (nothing on /robot_description)",
                hint="start the robot component; it publishes /robot_description",
            )
        names, trajectory = trajectory_from_msg(request.trajectory, list(active))
        limits = robot.for_joints(
            names, robot.acceleration(self.param("acceleration_ratio"), self.param("acceleration_limits")), 1.0, 1.0
        )
        period = request.period or self.param("control_period_s")
        with self.busy(f"interpolating {len(trajectory.times)} points with {name}"):
            began = time.perf_counter()
            set_points = plugin.interpolate(trajectory, JointLimits(limits.velocity, limits.acceleration), period)
            response.computation_time = time.perf_counter() - began
        response.set_points = trajectory_msg(
            set_points, names, request.trajectory.header.frame_id, self.get_clock().now().to_msg()
        )
        response.method = name
        self.state.values["interpolation_status"] = (
            f"{name}: {len(trajectory.times)} points, {trajectory.duration:.3f} s -> {len(set_points.times)} "
            f"set-points, {set_points.duration:.3f} s, in {response.computation_time * 1000:.1f} ms"
        )
        return response


def trajectory_from_msg(msg: JointTrajectory, active: list[str]) -> tuple[list[str], TimedTrajectory]:
    """The joint names (`active`, in their order, where the message names none) and the knots of a
    trajectory message; velocities and accelerations None where no point gives them.

    Raises:
        SarathiError: INVALID_JOINT_NAMES if the names are not the active joints, each once;
            INVALID_JOINT_VALUES for a point whose number of values differs from the number of
            joints; INVALID_REQUEST for velocities or accelerations given for some points only.
    """
    names = list(msg.joint_names) or list(active)
    if sorted(names) != sorted(active):
        raise SarathiError(
            f"the trajectory names the joints {', '.join(names)}, not the robot's active joints",
            code=ErrorCode.INVALID_JOINT_NAMES,
            hint=f"name each of {', '.join(active)} once, in any order, or none for that order",
        )
    columns = {}
    for field, unit in (("positions", "rad"), ("velocities", "rad/s"), ("accelerations", "rad/s^2")):
        sizes = {len(getattr(point, field)) for point in msg.points}
        if field != "positions" and sizes <= {0}:
            columns[field] = None
            continue
        for index, point in enumerate(msg.points):
            if len(getattr(point, field)) != len(names):
                raise SarathiError(
                    f"trajectory point {index + 1} has {len(getattr(point, field))} {field} for {len(names)} joints",
                    code=ErrorCode.INVALID_JOINT_VALUES if field == "positions" else ErrorCode.INVALID_REQUEST,
                    hint=f"give one value ({unit}) per joint name at every point"
                    + ("" if field == "positions" else f", or {field} at no point"),
                )
        columns[field] = np.array([list(getattr(point, field)) for point in msg.points], dtype=float).reshape(
            len(msg.points), len(names)
        )
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points], dtype=float)
    return names, TimedTrajectory(times, columns["positions"], columns["velocities"], columns["accelerations"])


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Interpolator], args)
