"""Trajectory generator node: a timing law on a path (thesis 3.2, 5.1.1).

Interface: ``/sarathi/generate_trajectory`` (GenerateTrajectory) in, the timed
trajectory out on ``/sarathi/trajectory`` too. The robot's position and velocity
limits come from ``/robot_description``; its acceleration limits from the
``acceleration_ratio`` and ``acceleration_limits`` parameters (URDFs carry none,
see `robot_limits`). A request may name another generator than the node's
`plugin` (loaded once with its default parameters, then kept), scale the limits
and choose the sample period.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from sarathi_core.component import Component, service_handler
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.motion_parameters import (
    ACCELERATION_LIMITS,
    ACCELERATION_RATIO,
    requested_scaling,
    velocity_scaling,
)
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.robot.limits import RobotLimits
from sarathi_core.ros.messages import trajectory_msg
from sarathi_core.ros.qos import LATCHED
from sarathi_msgs.msg import Event
from sarathi_msgs.srv import GenerateTrajectory
from sarathi_planner.trajectory_generator.interface import TrajectoryGeneratorPlugin
from sarathi_planner.trajectory_generator.path import refine


class TrajectoryGenerator(Component):
    COMPONENT = "trajectory_generator"
    PLUGIN_INTERFACE = TrajectoryGeneratorPlugin
    DEFAULT_PLUGIN = "toppra"
    PARAMETERS = (
        velocity_scaling("trajectory_generator"),
        ParameterSpec(
            "acceleration_scaling",
            1.0,
            "Default fraction of the joint acceleration limits.",
            min_value=0.001,
            max_value=1.0,
        ),
        ACCELERATION_RATIO,
        ParameterSpec(
            "refine_step_rad",
            0.05,
            "Before timing, points are added on the path's straight edges "
            "every this much joint motion, so the spline keeps to the edges the planner certified "
            "(0: the spline runs through the given points only, and may bow off the edges), rad.",
            min_value=0.0,
            max_value=1.0,
        ),
        ACCELERATION_LIMITS,
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._robot: RobotLimits | None = None
        self._robot_lock = threading.Lock()
        self._trajectory_pub = self.create_publisher(JointTrajectory, "/sarathi/trajectory", 10)
        self.create_service(GenerateTrajectory, "/sarathi/generate_trajectory", self._generate)
        self.create_subscription(String, "/robot_description", self._on_description, LATCHED)
        self.state.values.update(robot="no robot description yet", timing_status="idle")

    # ----------------------------------------------------------------- inputs
    def check_parameter(self, name: str, value) -> str | None:
        if name == "acceleration_limits" and not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value):
            return f"acceleration_limits must be numbers (rad/s^2; <= 0: derived), got {list(value)!r}"
        return None

    def _on_description(self, msg: String) -> None:
        try:
            robot = RobotLimits.from_urdf(msg.data)
        except SarathiError as exc:
            self.emit(Event.ERROR, "robot_description_rejected", exc.code, exc.message, exc.hint)
            return
        with self._robot_lock:
            self._robot = robot
        self.state.values["robot"] = f"{robot.robot_name} ({len(robot.joint_names)} joints)"

    # -------------------------------------------------------------- interface
    @service_handler
    def _generate(
        self, request: GenerateTrajectory.Request, response: GenerateTrajectory.Response
    ) -> GenerateTrajectory.Response:
        name, generator = self.plugin_for_request(request.generator)
        with self._robot_lock:
            robot = self._robot
        if robot is None:
            raise NotReadyError(
                "the trajectory generator has no robot yet (nothing on /robot_description)",
                hint="start the robot component; it publishes /robot_description",
            )
        names, waypoints = path_from_msg(request.path)
        limits = robot.for_joints(
            names,
            robot.acceleration(self.param("acceleration_ratio"), self.param("acceleration_limits")),
            requested_scaling("velocity_scaling", request.velocity_scaling, self.param("velocity_scaling")),
            requested_scaling("acceleration_scaling", request.acceleration_scaling, self.param("acceleration_scaling")),
        )
        period = request.sample_period
        if not (math.isfinite(period) and period >= 0.0):
            raise SarathiError(
                f"sample_period {period} is not a period",
                code=ErrorCode.INVALID_REQUEST,
                hint="seconds > 0, or 0 for the generator's sample_period_s parameter",
            )
        with self.busy(f"timing a path of {len(waypoints)} points with {name}"):
            began = time.perf_counter()
            trajectory = generator.generate(refine(waypoints, self.param("refine_step_rad")), limits, period or None)
            response.computation_time = time.perf_counter() - began
        response.trajectory = trajectory_msg(
            trajectory, names, request.path.header.frame_id, self.get_clock().now().to_msg()
        )
        response.generator = name
        response.duration = trajectory.duration
        self._trajectory_pub.publish(response.trajectory)
        self.state.values["timing_status"] = (
            f"{name}: {len(waypoints)} points -> {trajectory.duration:.3f} s "
            f"in {response.computation_time * 1000:.1f} ms"
        )
        return response


def path_from_msg(path: JointTrajectory) -> tuple[list[str], np.ndarray]:
    """The joint names and positions, shape (n, dof), rad, of a path message.

    Raises:
        SarathiError: INVALID_REQUEST for fewer than two points, INVALID_JOINT_VALUES for a point
            whose number of positions differs from the number of joint names, or a value
            that is not finite.
    """
    names = list(path.joint_names)
    if not path.points:
        raise SarathiError(
            "the path has no points",
            code=ErrorCode.INVALID_REQUEST,
            hint="give the path planner's path: the start and every waypoint to the goal",
        )
    if len(path.points) < 2:
        raise SarathiError(
            "the path has one point: a trajectory needs at least a start and an end",
            code=ErrorCode.INVALID_REQUEST,
            hint="include the start configuration as the first point",
        )
    for index, point in enumerate(path.points):
        if len(point.positions) != len(names):
            raise SarathiError(
                f"path point {index + 1} has {len(point.positions)} positions for {len(names)} joint names",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="give one position per name in path.joint_names, in that order",
            )
    # finite values, limits: checked by the generator (trajectory_generator.path)
    return names, np.array([point.positions for point in path.points], dtype=float).reshape(len(path.points), -1)


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([TrajectoryGenerator], args)
