"""Robot node: the uniform robot interface (thesis 5.5, table 5.3).

Interface: ``/sarathi/goto_position`` (GotoPosition), ``/sarathi/get_position``,
``/sarathi/stop``, ``/sarathi/solve_ik``, ``/sarathi/solve_fk``, ``~/reset``;
``/sarathi/robot/command`` (JointCommand, set-points checked by `safety`: PTP targets
for the servo's trapezoid, or STREAM set-points for the next interpolation cycle);
``/joint_states`` (at the robot's rate), ``/robot_description`` (URDF) and
``/robot_description_semantic`` (the plugin's joint groups as SRDF, `semantic`) out.
Kinematics come from the plugin's URDF (`sarathi_core.robot.kinematics`), the
same for every robot; the plugin talks to the robot's servers.
"""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from sarathi_core.component import SLOW_JOINT_STATES_TOPIC, Component, Thinned, service_handler
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.motion_parameters import ACCELERATION_RATIO, requested_scaling, velocity_scaling
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.recovery import reset_hint
from sarathi_core.framework.status import Activity
from sarathi_core.robot import targets
from sarathi_core.robot.interface import RobotPlugin, RobotReading
from sarathi_core.robot.kinematics import Kinematics
from sarathi_core.robot.poses import matrix_to_pose
from sarathi_core.robot.safety import JointLimits, StreamEnded, StreamGuard, StreamOptions, check_command
from sarathi_core.robot.semantic import to_srdf
from sarathi_core.ros.qos import LATCHED
from sarathi_core.ros.robot_model import DESCRIPTION_TOPIC, SEMANTIC_TOPIC
from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import Event, JointCommand
from sarathi_msgs.srv import GetPosition, SolveFK, SolveIK


class Robot(Component):
    COMPONENT = "robot"
    INPUT_PRIORITY = 42  # the streamed commands (250 Hz) must reach the link within a cycle or two
    PLUGIN_INTERFACE = RobotPlugin
    DEFAULT_PLUGIN = "mock"
    PARAMETERS = (
        ParameterSpec(
            "robot_dof", 6, "Active joints, used for planning (given by the plugin).", min_value=1, max_value=64
        ),
        ParameterSpec(
            "gripper_dof",
            0,
            "Passive joints (gripper), held during planning (given by the plugin).",
            min_value=0,
            max_value=64,
        ),
        ParameterSpec("host_name", "127.0.0.1", "Host of the robot (arm) server."),
        ParameterSpec("host_port", 49152, "UDP port of the arm server.", min_value=1, max_value=65535),
        ParameterSpec(
            "position_tolerance", 0.002, "goto_position is done within this, rad.", min_value=1e-5, max_value=0.5
        ),
        velocity_scaling("robot"),
        ACCELERATION_RATIO,
        ParameterSpec(
            "goto_timeout_s",
            60.0,
            "Longest goto_position when the goal gives none, s.",
            min_value=0.1,
            max_value=3600.0,
        ),
        ParameterSpec(
            "stream_cycle_s",
            0.004,
            "Control period of STREAM commands, s: the shortest time a stream step is judged over.",
            min_value=0.001,
            max_value=0.1,
        ),
        ParameterSpec(
            "stream_step_margin",
            1.5,
            "A STREAM step may move a joint this x its velocity "
            "limit x max(time since the previous command, stream_cycle_s) (jitter margin).",
            min_value=1.0,
            max_value=5.0,
        ),
        ParameterSpec(
            "stream_gap_s",
            0.1,
            "A STREAM command later than this after the previous one "
            "begins a new stream, judged from the robot's set-point, s.",
            min_value=0.002,
            max_value=1.0,
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.kinematics: Kinematics | None = None
        self._joint_pub = self._slow_pub = None
        self._description_pub = self.create_publisher(String, DESCRIPTION_TOPIC, LATCHED)
        self._semantic_pub = self.create_publisher(String, SEMANTIC_TOPIC, LATCHED)
        self._watchdog = None
        self._link_error = ""
        self.action_server(GotoPosition, "/sarathi/goto_position", self._goto_position)
        self.create_service(GetPosition, "/sarathi/get_position", self._get_position)
        self.create_service(SolveIK, "/sarathi/solve_ik", self._solve_ik)
        self.create_service(SolveFK, "/sarathi/solve_fk", self._solve_fk)
        self.create_service(Trigger, "/sarathi/stop", self._stop)
        self.create_service(Trigger, "~/reset", self._reset)
        # 50 deep (0.2 s of a 250 Hz stream): after a stall of this process a stream's commands are
        # still there, each one step from the last, instead of a jump past the ones DDS dropped
        self.fast_subscription(JointCommand, "/sarathi/robot/command", self._on_command)  # 250 Hz streams
        self._stream = StreamGuard()
        self.state.values.update(commands=0, commands_rejected=0, stream_commands_dropped=0)

    # --------------------------------------------------------------- lifecycle
    def on_configure_component(self) -> None:
        self._joint_pub = self.create_publisher(JointState, "/joint_states", 50)
        self._slow_pub = self.create_publisher(JointState, SLOW_JOINT_STATES_TOPIC, 10)
        self._slow = Thinned()
        self._adopt_description()

    def _adopt_description(self) -> None:
        description = self.plugin.description()
        self.kinematics = Kinematics(
            description.urdf, active_joints=description.active_joints, tip_link=description.tip_link
        )
        if self.kinematics.joint_names != description.joint_names:
            raise SarathiError(
                f"the kinematic model's joints {self.kinematics.joint_names} differ from the plugin's "
                f"{description.joint_names}",
                code=ErrorCode.PLUGIN_LOAD_FAILED,
                hint="the plugin must list the URDF's movable joints in the URDF's tree order",
            )
        self._quiet_parameters = True
        try:
            self.set_parameters(
                [
                    self._int("robot_dof", len(description.active_joints)),
                    self._int("gripper_dof", len(description.passive_joints)),
                ]
            )
        finally:
            self._quiet_parameters = False
        # the groups first: a component that hears of a new URDF before its SRDF plans all joints until then
        self._semantic_pub.publish(String(data=to_srdf(description)))
        self._description_pub.publish(String(data=description.urdf))
        self.state.values.update(robot=description.name, tip_link=description.tip_link)
        self.plugin.on_reading = self._publish_reading

    @staticmethod
    def _int(name: str, value: int):
        from rclpy.parameter import Parameter

        return Parameter(name, Parameter.Type.INTEGER, value)

    def on_activate_component(self) -> None:
        self._link_error = ""
        self._watchdog = self.create_timer(0.05, self._watch_link)

    def on_deactivate_component(self) -> None:
        self._stream.reset()
        if self._watchdog is not None:
            self.destroy_timer(self._watchdog)
            self._watchdog = None

    def on_cleanup_component(self) -> None:
        self.on_deactivate_component()
        if self._joint_pub is not None:
            self.destroy_publisher(self._joint_pub)
            self.destroy_publisher(self._slow_pub)
            self._joint_pub = self._slow_pub = None
        self.kinematics = None

    def on_plugin_switched(self) -> None:
        if self.plugin is not None:
            self._adopt_description()

    def check_parameter(self, name: str, value) -> str | None:
        if name in ("robot_dof", "gripper_dof") and self.plugin is not None and not self._quiet_parameters:
            description = self.plugin.description()
            actual = len(description.active_joints if name == "robot_dof" else description.passive_joints)
            if value != actual:
                return f"{name} is given by the robot plugin ({self.state.plugin}: {actual})"
        if name in ("stream_cycle_s", "stream_gap_s"):
            other = "stream_gap_s" if name == "stream_cycle_s" else "stream_cycle_s"
            if self.has_parameter(other):
                cycle, gap = (value, self.param(other)) if name == "stream_cycle_s" else (self.param(other), value)
                if gap <= cycle:
                    return f"stream_gap_s ({gap:g} s) must be longer than stream_cycle_s ({cycle:g} s)"
        return None

    # ------------------------------------------------------------------ state
    def _publish_reading(self, reading: RobotReading) -> None:
        """Called from the plugin's receive thread: publish the reading on /joint_states."""
        plugin, publisher, slow = self.plugin, self._joint_pub, self._slow_pub
        # a plugin's thread may outlive the context at shutdown (a composed process stops them in turn)
        if plugin is None or publisher is None or slow is None or not self.is_active or not self.context.ok():
            return
        msg = JointState(name=list(plugin.description().joint_names), position=reading.positions.tolist())
        if reading.torques is not None and len(reading.torques) == len(reading.setpoint):
            msg.effort = reading.torques.tolist() + [0.0] * (len(msg.name) - len(reading.torques))
        msg.header.stamp = self._stamp(reading.received_s)
        msg.header.frame_id = plugin.description().base_frame
        publisher.publish(msg)
        if self._slow.due():
            slow.publish(msg)

    def _stamp(self, received_monotonic_s: float):
        """ROS time of the moment a reading was received (its monotonic receipt time)."""
        from rclpy.time import Time

        age_s = max(0.0, time.monotonic() - received_monotonic_s)
        return Time(nanoseconds=self.get_clock().now().nanoseconds - int(age_s * 1e9)).to_msg()

    def _watch_link(self) -> None:
        if self.plugin is None:
            return
        error = self.plugin.link_error()
        if error and not self._link_error:
            exc = SarathiError(
                f"robot link lost: {error}",
                code=ErrorCode.COMMUNICATION_LOST,
                hint=reset_hint("robot", "check the robot servers; once they answer"),
            )
            self.state.fail(exc)
            self.emit(Event.CRITICAL, "link_lost", exc.code, exc.message, exc.hint)
            self.publish_status()
        elif not error and self._link_error:
            self.state.clear_error()
            if self.state.activity == Activity.ERROR:
                self.state.activity, self.state.detail = Activity.IDLE, ""
            self.emit(Event.INFO, "link_restored", message="robot link restored")
            self.publish_status()
        self._link_error = error

    def current(self, wait_s: float = 0.0) -> RobotReading:
        """The newest reading; with `wait_s`, a link that is down (or has brought nothing yet) gets
        that long to come back (a goal that starts right after a server's hiccup need not fail)."""
        plugin = self.require_plugin()
        deadline = time.monotonic() + wait_s
        error = plugin.link_error()
        while (error or plugin.reading() is None) and time.monotonic() < deadline:
            time.sleep(0.01)
            error = plugin.link_error()
        reading = plugin.reading()  # judged by the answer the loop ended on: asking again
        if reading is None or error:  # could catch a link right at its timeout
            raise SarathiError(
                f"no current robot state: {error or 'nothing received yet'}",
                code=ErrorCode.COMMUNICATION_LOST,
                hint=reset_hint("robot", "check the robot servers"),
            )
        return reading

    # -------------------------------------------------------------- interface
    def _goto_position(self, goal_handle) -> GotoPosition.Result:
        goal = goal_handle.request
        reading = self.current(wait_s=1.0)
        description = self.plugin.description()
        target = targets.resolve_key_point(goal.target, description, self.kinematics, reading.positions)
        n_active = len(description.active_joints)
        tolerance = goal.position_tolerance or self.param("position_tolerance")
        scaling = requested_scaling("velocity_scaling", goal.velocity_scaling, self.param("velocity_scaling"))
        velocity = self.kinematics.velocity_limits_rad_s[:n_active] * scaling
        acceleration = self.kinematics.velocity_limits_rad_s[:n_active] * self.param("acceleration_ratio") * scaling
        timeout = goal.timeout or self.param("goto_timeout_s")
        result = GotoPosition.Result()
        with self.busy("moving to a position", goal_handle.goal_id.uuid.tobytes().hex()):
            self._stream.end("a goto_position goal preempted the stream")
            self.plugin.goto_position(target[:n_active], velocity, acceleration)
            if not np.allclose(target[n_active:], reading.positions[n_active:], atol=1e-6):
                self.plugin.move_passive(target[n_active:])
            began = time.monotonic()
            feedback = GotoPosition.Feedback()
            while True:
                time.sleep(0.02)
                reading = self.current()
                remaining = float(np.max(np.abs(reading.positions[:n_active] - target[:n_active])))
                if goal_handle.is_cancel_requested:
                    self.plugin.stop()
                    result.error_code.val = ErrorCode.CANCELLED
                    result.error_code.message = "goto_position cancelled; the robot was stopped"
                    goal_handle.canceled()
                    break
                if remaining <= tolerance and not reading.moving:
                    break
                if time.monotonic() - began > timeout:
                    self.plugin.stop()
                    raise SarathiError(
                        f"goto_position did not arrive within {timeout:.1f} s ({remaining:.4f} rad to go)",
                        code=ErrorCode.TIMEOUT,
                        hint="give a longer timeout or a higher velocity_scaling",
                    )
                feedback.actual = self._joint_state(reading)
                feedback.remaining_distance = remaining
                goal_handle.publish_feedback(feedback)
        result.final_state = self._joint_state(reading)
        result.final_position_error = float(np.max(np.abs(reading.positions[:n_active] - target[:n_active])))
        return result

    def _on_command(self, msg: JointCommand) -> None:
        """A set-point from a controller: checked (`safety`), then sent (PTP: the servo's trapezoid;
        STREAM: the set-point of the robot's next interpolation cycle)."""
        plugin = self.plugin
        if plugin is None or not self.is_active or self.kinematics is None:
            return
        received_s = time.monotonic()
        stream = msg.mode == JointCommand.STREAM
        options = self._stream_options() if stream else None
        try:
            if stream:
                self._stream.admit(msg.sequence, received_s, options)  # first: a dropped stream stays quiet
            if self.state.activity == Activity.BUSY:
                raise SarathiError(
                    f"the robot is busy ({self.state.detail})",
                    code=ErrorCode.BUSY,
                    hint="one source of motion at a time: wait for goto_position to end",
                )
            if error := plugin.link_error():
                raise SarathiError(
                    f"robot link lost: {error}",
                    code=ErrorCode.COMMUNICATION_LOST,
                    hint=reset_hint("robot", "check the robot servers"),
                )
            if msg.mode not in (JointCommand.PTP, JointCommand.STREAM):
                raise SarathiError(
                    f"unknown command mode {msg.mode}",
                    code=ErrorCode.INVALID_REQUEST,
                    hint="use JointCommand.PTP or JointCommand.STREAM",
                )
            limits = self._limits(plugin)
            if stream:
                target, _, _ = self._stream.check(  # velocities/accelerations: checked, not sent
                    list(msg.joint_names),
                    list(msg.positions),
                    list(msg.velocities),
                    list(msg.accelerations),
                    received_s,
                    limits,
                    lambda: self.current().setpoint,
                    options,
                )
                plugin.stream(target)
            else:
                target, velocity, acceleration = check_command(
                    list(msg.joint_names),
                    list(msg.positions),
                    list(msg.velocities),
                    list(msg.accelerations),
                    limits.active_joints,
                    limits.lower_rad,
                    limits.upper_rad,
                    limits.velocity_rad_s,
                    limits.acceleration_rad_s2,
                )
                plugin.goto_position(target, velocity, acceleration)
                self._stream.forget()
            self.state.values["commands"] += 1
        except StreamEnded as exc:
            self.state.values["stream_commands_dropped"] += 1
            if exc.announce:
                self.emit(Event.WARN, "command_rejected", exc.code, exc.message, exc.hint)
                self.publish_status()
        except SarathiError as exc:
            if stream:
                self._stream.end(f"a command of this stream was refused ({exc.message})", announced=True)
            self.state.values["commands_rejected"] += 1
            if exc.code == ErrorCode.JOINT_LIMITS_VIOLATED or exc.code == ErrorCode.INVALID_JOINT_VALUES:
                plugin.stop()  # a controller that sends this must not move the robot on
            self.emit(Event.ERROR, "command_rejected", exc.code, exc.message, exc.hint)
            self.publish_status()

    def _limits(self, plugin: RobotPlugin) -> JointLimits:
        """The active joints' limits every command is checked against."""
        joints = plugin.description().active_joints
        n = len(joints)
        vmax = self.kinematics.velocity_limits_rad_s[:n]
        return JointLimits(
            tuple(joints),
            self.kinematics.lower_limits_rad[:n],
            self.kinematics.upper_limits_rad[:n],
            vmax,
            vmax * self.param("acceleration_ratio"),
        )

    def _stream_options(self) -> StreamOptions:
        return StreamOptions(self.param("stream_cycle_s"), self.param("stream_step_margin"), self.param("stream_gap_s"))

    def _joint_state(self, reading: RobotReading) -> JointState:
        msg = JointState(name=list(self.plugin.description().joint_names), position=reading.positions.tolist())
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    @service_handler
    def _get_position(self, request: GetPosition.Request, response: GetPosition.Response) -> GetPosition.Response:
        reading = self.current()
        description = self.plugin.description()
        link = request.link_name or description.tip_link
        response.joint_state = self._joint_state(reading)
        response.pose = self._pose(self.kinematics.fk(reading.positions, link), description.base_frame)
        return response

    def _pose(self, matrix: np.ndarray, frame: str) -> PoseStamped:
        pose = PoseStamped(pose=matrix_to_pose(matrix))
        pose.header.frame_id = frame
        pose.header.stamp = self.get_clock().now().to_msg()
        return pose

    @service_handler
    def _solve_ik(self, request: SolveIK.Request, response: SolveIK.Response) -> SolveIK.Response:
        self.require_plugin()
        description = self.plugin.description()
        seed = self._seed(request.seed)
        target = targets.target_matrix(request.pose, description)
        kwargs = {}
        if request.position_tolerance:
            kwargs["position_tolerance"] = request.position_tolerance
        if request.orientation_tolerance:
            kwargs["orientation_tolerance"] = request.orientation_tolerance
        if request.timeout:
            kwargs["timeout_s"] = request.timeout
        link = request.link_name or description.tip_link
        solutions = targets.ik_solutions(self.kinematics, target, link, seed, max(1, request.max_solutions), **kwargs)
        response.solutions = [JointState(name=list(description.joint_names), position=s.q.tolist()) for s in solutions]
        response.position_error = solutions[0].position_error_m
        response.orientation_error = solutions[0].orientation_error_rad
        return response

    def _seed(self, seed: JointState) -> np.ndarray:
        """Full joint vector: the given seed's joints over the current state (or zeros)."""
        description = self.plugin.description()
        reading = self.plugin.reading()
        base = reading.positions.copy() if reading is not None else np.zeros(len(description.joint_names))
        return targets.merge_joint_state(seed, description, base)

    @service_handler
    def _solve_fk(self, request: SolveFK.Request, response: SolveFK.Response) -> SolveFK.Response:
        self.require_plugin()
        description = self.plugin.description()
        q = self._seed(request.joint_state)
        links = list(request.link_names) or [description.tip_link]
        response.poses = [self._pose(self.kinematics.fk(q, link), description.base_frame) for link in links]
        return response

    def _stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._stream.end("the robot was stopped (/sarathi/stop)")
        try:
            self.require_plugin().stop()
            response.success, response.message = True, "stopping"
        except SarathiError as exc:
            response.success, response.message = False, str(exc)
        return response

    def _reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            plugin = self.require_plugin()
            plugin.reset()
            error = plugin.link_error()
            if error:
                raise NotReadyError(
                    f"reset sent, but the link is still down: {error}",
                    hint="check that the robot servers run and answer",
                )
            self.state.clear_error()
            response.success, response.message = True, "robot reset; the link is up"
        except SarathiError as exc:
            response.success, response.message = False, str(exc)
        self.publish_status()
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Robot], args)
