"""Motion controller node: moves the robot along a path (thesis 5.3, table 5.1).

Interface: ``/sarathi/execute_path`` (ExecutePath: the path, or the one given by
``~/set_path``), ``~/set_path``, ``~/erase_path``, ``~/stop``, and for the sequencer
``~/set_speed`` and ``~/abort``; parameters ``preferred_path_space``,
``position_tolerance``, ``control_period_s``, ``link_timeout_s``, ... It reads
``/joint_states`` (or ``/sarathi/joint_estimate``) and ``/robot_description``, sends
set-points on ``/sarathi/robot/command`` (checked there against the limits), and
publishes what it executes on ``/sarathi/active_trajectory`` and how the robot follows
it on ``/sarathi/tracking``.

The loop itself runs in a process of its own (`loop_process`, started at the first motion):
one loop thread, SCHED_FIFO at ``realtime_priority`` where allowed, that shares the
interpreter with nothing but its input thread — in the component's process it shared
the GIL with the executor's threads, and a normal-priority thread holding the GIL on
a busy machine stalled it for many milliseconds.

A path controller (time_invariant) gets the path's points. A trajectory controller
(trajectory_tracking) gets dense set-points: the goal's trajectory if it is timed,
else the trajectory generator times the path (``/sarathi/generate_trajectory``), and
the interpolator samples it every control period (``/sarathi/interpolate``); before
the motion starts the path (a trajectory: the set-points' polyline) is certified against
the scene as it is now (the path planner's ``/sarathi/check_path``).

If the robot's state stops arriving while it moves, or the robot reports a lost
link, the controller stops the robot (``/sarathi/stop``) and aborts with
COMMUNICATION_LOST (thesis 6.2: a defined error state).
"""

from __future__ import annotations

import threading
import time

import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_control.motion_controller.control_loop import Feedback, Job, active_sample, feedback
from sarathi_control.motion_controller.edge_profile import jerk_limits
from sarathi_control.motion_controller.interface import ControllerPlugin, ControlLimits, RobotSample, Trajectory
from sarathi_control.motion_controller.loop_process import LoopProcess
from sarathi_core.component import SLOW_ESTIMATE_TOPIC, SLOW_JOINT_STATES_TOPIC, Component, service_handler
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.motion_parameters import ACCELERATION_RATIO, requested_scaling, velocity_scaling
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.robot.kinematics import Kinematics
from sarathi_core.robot.semantic import JointGroups
from sarathi_core.ros.actions import answer_of
from sarathi_core.ros.messages import check_path_request
from sarathi_core.ros.qos import LATCHED
from sarathi_core.ros.robot_model import RobotModelFollower
from sarathi_msgs.action import ExecutePath
from sarathi_msgs.msg import ComponentStatus, JointEstimate
from sarathi_msgs.srv import Abort, CheckPath, GenerateTrajectory, Interpolate, SetPath, SetSpeed

#: the path planner's answers to a re-check that mean the path collides (the others: it could not check)
#: what a re-check answers for a path the scene blocks
COLLIDES = (ErrorCode.START_STATE_IN_COLLISION, ErrorCode.GOAL_IN_COLLISION, ErrorCode.PATH_IN_COLLISION)


def recheck_refusal(answer) -> SarathiError | None:
    """Why a path is not executed after the path planner's re-check (/sarathi/check_path) gave `answer`
    (an ErrorCode message), None if the path is free. A path the planner could not check — no scene
    set, values it refuses — keeps the planner's code: it is not a collision."""
    if answer.val == ErrorCode.SUCCESS:
        return None
    if answer.val not in COLLIDES:
        return SarathiError(
            f"cannot re-check the path against the scene: {answer.message}",
            code=answer.val,
            hint=answer.hint or "set the motion controller's recheck_path false to execute unchecked",
        )
    return SarathiError(
        f"the path collides with the scene as it is now ({answer.message})",
        code=ErrorCode.PATH_IN_COLLISION,
        hint="the scene changed since the path was planned: plan again",
    )


class MotionController(Component):
    COMPONENT = "motion_controller"
    PLUGIN_INTERFACE = ControllerPlugin
    DEFAULT_PLUGIN = "time_invariant"
    PARAMETERS = (
        ParameterSpec(
            "preferred_path_space",
            "joint",
            "Space the controller prefers paths in.",
            choices=("joint", "cartesian"),
            read_only=True,
        ),
        ParameterSpec(
            "position_tolerance",
            0.005,
            "Tolerance on the final position, rad (largest joint error).",
            min_value=1e-5,
            max_value=0.5,
        ),
        velocity_scaling("motion_controller"),
        ACCELERATION_RATIO,
        ParameterSpec("control_period_s", 0.004, "Period of the control steps, s.", min_value=0.001, max_value=0.1),
        ParameterSpec(
            "link_timeout_s",
            1.0,
            "No robot state for this long while moving: the robot component is "
            "gone, s (a lost link to the robot is reported by the robot component within cycles).",
            min_value=0.01,
            max_value=5.0,
        ),
        ParameterSpec("timeout_s", 300.0, "Longest execution, s.", min_value=0.1, max_value=86400.0),
        ParameterSpec(
            "recheck_path",
            True,
            "Before moving, certify the path against the scene as it is then "
            "(through the path planner); false executes unchecked.",
        ),
        ParameterSpec(
            "state_source",
            "estimate",
            "Feedback: the estimator's /sarathi/joint_estimate (raw "
            "/joint_states while no fresh estimate arrives) or /joint_states.",
            choices=("estimate", "joint_states"),
        ),
        ParameterSpec(
            "recheck_step_rad",
            0.02,
            "A trajectory's set-points are certified as straight chords of at most this joint motion, rad.",
            min_value=0.001,
            max_value=0.5,
        ),
        ParameterSpec(
            "tracking_every",
            5,
            "/sarathi/tracking is published every this many control cycles.",
            min_value=1,
            max_value=1000,
        ),
        ParameterSpec(
            "jerk_limits",
            [0.0],
            "Jerk limit of each active joint, in their order, rad/s^3 at velocity_scaling 1 (scaled like "
            "the velocity and acceleration limits); [0.0]: none. Followed by time_optimal, which then "
            "moves with double-S instead of trapezoidal profiles; zero or NaN values are refused.",
        ),
        ParameterSpec(
            "realtime_priority",
            45,
            "SCHED_FIFO priority of the control loop while it runs (0: "
            "normal scheduling); refused without the rtprio limit, with a warning.",
            min_value=0,
            max_value=98,
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._lock = threading.Lock()
        self._state: tuple[list[str], np.ndarray, float] | None = None  # names, positions, monotonic receipt
        self._estimate: tuple[list[str], np.ndarray, np.ndarray, float] | None = None  # + velocities
        self._loop: LoopProcess | None = None
        self._urdf = ""
        self._kinematics = None
        self._path: np.ndarray | None = None
        self._stop_requested = threading.Event()
        self._executing = threading.Lock()
        self._robot_error = ""
        self._active_pub = self.create_publisher(JointTrajectory, "/sarathi/active_trajectory", LATCHED)
        self._stop_client = self.create_client(Trigger, "/sarathi/stop")
        calls = ReentrantCallbackGroup()
        self._check_client = self.create_client(CheckPath, "/sarathi/check_path", callback_group=calls)
        self._generate_client = self.create_client(
            GenerateTrajectory, "/sarathi/generate_trajectory", callback_group=calls
        )
        self._interpolate_client = self.create_client(Interpolate, "/sarathi/interpolate", callback_group=calls)
        # the state at a motion's start (the loop's process follows the full-rate topics)
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, self._on_joint_state)
        self.fast_subscription(JointEstimate, SLOW_ESTIMATE_TOPIC, self._on_estimate)
        self._robot_model = RobotModelFollower(self, self._on_robot_model, self._robot_model_rejected)
        self.create_subscription(ComponentStatus, "/sarathi/component_status", self._on_status, 50)
        self.action_server(ExecutePath, "/sarathi/execute_path", self._execute)
        self.create_service(SetPath, "~/set_path", self._set_path)
        self.create_service(Trigger, "~/erase_path", self._erase_path)
        self.create_service(Trigger, "~/stop", self._stop)
        self.create_service(SetSpeed, "~/set_speed", self._set_speed)
        self.create_service(Abort, "~/abort", self._abort_motion)
        self.state.values.update(control_status="idle")

    # ----------------------------------------------------------------- inputs
    def _on_joint_state(self, msg: JointState) -> None:
        state = Feedback.of_joint_state(msg)
        with self._lock:
            self._state = state

    def _on_estimate(self, msg: JointEstimate) -> None:
        estimate = Feedback.of_estimate(msg)
        if estimate is not None:
            with self._lock:
                self._estimate = estimate

    def _on_robot_model(self, urdf: str, groups: JointGroups) -> None:
        self._kinematics = Kinematics(urdf, active_joints=groups.active)

    def _robot_model_rejected(self, exc: Exception) -> None:
        """A description we cannot use: say so, keep running."""
        self.emit(3, "robot_description_rejected", ErrorCode.INVALID_REQUEST, str(exc))

    def _on_status(self, msg: ComponentStatus) -> None:
        if msg.name == "robot":
            self._robot_error = msg.last_error.message if msg.last_error.val == ErrorCode.COMMUNICATION_LOST else ""

    # -------------------------------------------------------------- interface
    def _require_robot(self):
        if self._kinematics is None:
            raise NotReadyError(
                "the motion controller has no robot yet (nothing on /robot_description)",
                hint="start the robot component",
            )
        return self._kinematics

    def _active_order(self, msg, what: str) -> tuple[list[str], list[str], list[int]]:
        """(the active joints, the message's joint names, where each active joint is in them) of a
        JointTrajectory `msg` (empty joint_names: the active joints in order)."""
        kinematics = self._require_robot()
        active = [kinematics.joint_names[i] for i in kinematics.active_indices]
        names = list(msg.joint_names) or active
        if sorted(names) != sorted(active):
            raise SarathiError(
                f"the {what} must name the active joints ({', '.join(active)}), not {', '.join(names)}",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint="leave joint_names empty for that order",
            )
        return active, names, [names.index(j) for j in active]

    def _path_from(self, msg) -> np.ndarray:
        active, names, order = self._active_order(msg, "path")
        if not msg.points or any(len(p.positions) != len(names) for p in msg.points):
            raise SarathiError(
                "the path is empty or a point has the wrong number of positions",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint="one position per joint name",
            )
        points = np.array([[p.positions[k] for k in order] for p in msg.points], float)
        lower, upper = self._limits(1.0).lower, self._limits(1.0).upper
        if not np.all(np.isfinite(points)):
            raise SarathiError(
                "the path holds a value that is not finite", code=ErrorCode.INVALID_JOINT_VALUES, hint="check the path"
            )
        bad = np.argwhere((points < lower - 1e-9) | (points > upper + 1e-9))
        if len(bad):
            k, j = bad[0]
            raise SarathiError(
                f"path point {k + 1}: {active[j]} = {points[k, j]:.4f} rad is outside the limits",
                code=ErrorCode.JOINT_LIMITS_VIOLATED,
                hint="plan within the robot's limits",
            )
        return points

    def _limits(self, scaling: float) -> ControlLimits:
        k = self._require_robot()
        idx = k.active_indices
        velocity = k.velocity_limits_rad_s[idx] * scaling
        jerk = jerk_limits(self.param("jerk_limits"), len(idx))
        return ControlLimits(
            k.lower_limits_rad[idx],
            k.upper_limits_rad[idx],
            velocity,
            k.velocity_limits_rad_s[idx] * self.param("acceleration_ratio") * scaling,
            None if jerk is None else jerk * scaling,
        )

    @service_handler
    def _set_path(self, request: SetPath.Request, response: SetPath.Response) -> SetPath.Response:
        self.require_plugin()
        self._path = self._path_from(request.path)
        response.set_points = len(self._path)
        self.state.values["control_status"] = f"path of {len(self._path)} points set"
        return response

    def _erase_path(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._path = None
        if self.plugin is not None:
            self.plugin.erase_path()
        response.success, response.message = True, "path erased"
        return response

    def _stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._stop_requested.set()
        self._stop_robot()
        response.success, response.message = True, "stopping"
        return response

    def _set_speed(self, request: SetSpeed.Request, response: SetSpeed.Response) -> SetSpeed.Response:
        factor = request.speed_factor
        if not 0.0 <= factor <= 1.0:  # NaN too
            response.success, response.message = False, f"speed_factor {factor} is outside [0, 1]"
        elif self.state.values.get("control_status") != "executing":
            response.success, response.message = False, "nothing is being executed"
        else:
            self._loop_process().send(("speed", factor))
            response.success, response.message = True, f"speed factor {factor:g} ({request.reason or 'no reason'})"
        return response

    def _abort_motion(self, request: Abort.Request, response: Abort.Response) -> Abort.Response:
        if self.state.values.get("control_status") != "executing":
            response.success, response.message = False, "nothing is being executed"
            return response
        error = request.error
        self._loop_process().send(
            (
                "abort",
                int(error.val or ErrorCode.CONTROL_FAILED),
                error.message or "aborted",
                error.hint or "see the sequencer's events",
            )
        )
        response.success, response.message = True, "aborting"
        return response

    def _stop_robot(self) -> None:
        if self._stop_client.service_is_ready():
            self._stop_client.call_async(Trigger.Request())

    def _sample(self) -> tuple[RobotSample, float]:
        """The newest robot state as a sample, and its age, s."""
        kinematics = self._require_robot()
        with self._lock:
            chosen = feedback(self._state, self._estimate, self.param("state_source"))
        if chosen is None:
            raise NotReadyError("no robot state yet (nothing on /joint_states)", hint="is the robot component active?")
        joints = tuple(kinematics.joint_names)
        try:
            sample = active_sample(
                chosen.names,
                chosen.positions,
                chosen.velocities,
                chosen.received_s,
                joints,
                tuple(joints[i] for i in kinematics.active_indices),
            )
        except KeyError as exc:
            raise NotReadyError(f"/joint_states lacks {exc}", hint="the robot and its description differ") from exc
        return sample, time.monotonic() - chosen.received_s

    def _recheck(self, path: np.ndarray) -> None:
        """Certify every edge of `path` against the scene as it is now (it may have changed since the
        path was planned): the path planner's /sarathi/check_path."""
        kinematics = self._require_robot()
        active = [kinematics.joint_names[i] for i in kinematics.active_indices]
        if not self._check_client.wait_for_service(timeout_sec=2.0):
            raise NotReadyError(
                "cannot re-check the path: the path planner does not answer",
                hint="start the path planner, or set recheck_path false to execute unchecked",
            )
        checked = answer_of(
            self._check_client, check_path_request(active, path), 10.0, attempts=3
        )  # no side effects: asked again
        if checked is None:
            raise SarathiError(
                "the path re-check gave no answer (3 x 10 s)",
                code=ErrorCode.TIMEOUT,
                hint="is the path planner stuck? './sarathi status path_planner'",
            )
        refused = recheck_refusal(checked.error_code)
        if refused is not None:
            raise refused

    def _set_points(self, path: np.ndarray, timed: JointTrajectory | None, scaling: float) -> Trajectory:
        """Dense set-points every control period: `timed` if given, else `path` timed by the trajectory
        generator; sampled by the interpolator."""
        if timed is None:
            request = GenerateTrajectory.Request(
                path=self._trajectory_msg(path), velocity_scaling=scaling, acceleration_scaling=scaling
            )
            answer = self._ask(self._generate_client, request, "the trajectory generator", 30.0)
            if answer.error_code.val != ErrorCode.SUCCESS:
                raise SarathiError(
                    f"timing the path failed: {answer.error_code.message}",
                    code=answer.error_code.val,
                    hint=answer.error_code.hint,
                )
            timed = answer.trajectory
        else:
            self._check_limits(self._arrays(timed))  # as given: the interpolator would slow it down unasked
        request = Interpolate.Request(trajectory=timed, period=self.param("control_period_s"))
        answer = self._ask(self._interpolate_client, request, "the interpolator", 30.0)
        if answer.error_code.val != ErrorCode.SUCCESS:
            raise SarathiError(
                f"interpolating the trajectory failed: {answer.error_code.message}",
                code=answer.error_code.val,
                hint=answer.error_code.hint,
            )
        if len(answer.set_points.points) < 2:
            raise SarathiError(
                "the interpolator returned fewer than 2 set-points",
                code=ErrorCode.CONTROL_FAILED,
                hint="check the trajectory's duration",
            )
        set_points = self._arrays(answer.set_points)
        self._check_limits(set_points)
        return set_points

    def _arrays(self, trajectory: JointTrajectory) -> Trajectory:
        """A JointTrajectory as arrays in the active joints' order (velocities/accelerations 0 where not given)."""
        _active, names, order = self._active_order(trajectory, "trajectory")
        points = trajectory.points

        def column(field: str) -> np.ndarray:
            return np.array(
                [[getattr(p, field)[k] if len(getattr(p, field)) == len(names) else 0.0 for k in order] for p in points]
            )

        times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in points])
        return Trajectory(times, column("positions"), column("velocities"), column("accelerations"))

    def _check_limits(self, set_points: Trajectory) -> None:
        """A timed trajectory that asks more than the joints' limits is refused before the robot moves
        (slack: 1 % on speed, 10 % on acceleration, for the interpolation between a trajectory's points)."""
        kinematics = self._require_robot()
        active = [kinematics.joint_names[i] for i in kinematics.active_indices]
        limits = self._limits(1.0)
        for values, limit, slack, what, unit in (
            (set_points.velocities, limits.velocity, 1.01, "speed", "rad/s"),
            (set_points.accelerations, limits.acceleration, 1.10, "acceleration", "rad/s^2"),
        ):
            over = np.abs(values) / limit
            k, j = np.unravel_index(int(np.argmax(over)), over.shape)
            if over[k, j] > slack:
                raise SarathiError(
                    f"the trajectory asks {active[j]} for a {what} of {abs(values[k, j]):.3f} {unit} "
                    f"at t = {set_points.times[k]:.3f} s, above its limit {limit[j]:.3f} {unit}",
                    code=ErrorCode.JOINT_LIMITS_VIOLATED,
                    hint="time the path with /sarathi/generate_trajectory, or give it untimed "
                    "(positions only) and the motion controller times it",
                )

    def _ask(self, client, request, who: str, timeout_s: float):
        if not client.wait_for_service(timeout_sec=2.0):
            raise NotReadyError(
                f"{who} does not answer ({client.srv_name})",
                hint=f"start {who} component, or use a path controller (time_invariant)",
            )
        answer = answer_of(client, request, timeout_s, attempts=2)  # both calls have no side effects
        if answer is None:
            raise SarathiError(
                f"{who} gave no answer within {timeout_s:.0f} s",
                code=ErrorCode.TIMEOUT,
                hint="is it stuck? './sarathi status'",
            )
        return answer

    def _trajectory_msg(self, positions: np.ndarray, times: np.ndarray | None = None) -> JointTrajectory:
        kinematics = self._require_robot()
        msg = JointTrajectory(joint_names=[kinematics.joint_names[i] for i in kinematics.active_indices])
        for k, q in enumerate(positions):
            point = JointTrajectoryPoint(positions=q.tolist())
            if times is not None:
                point.time_from_start.sec = int(times[k])
                point.time_from_start.nanosec = int(round((times[k] - int(times[k])) * 1e9)) % 1_000_000_000
            msg.points.append(point)
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    def _publish_active(self, set_points: Trajectory) -> None:
        """What is being executed, thinned to every 10th set-point (and the last), latched."""
        keep = sorted(set(range(0, len(set_points.times), 10)) | {len(set_points.times) - 1})
        self._active_pub.publish(self._trajectory_msg(set_points.positions[keep], set_points.times[keep]))

    def _execute(self, goal_handle) -> ExecutePath.Result:
        """One motion at a time: a goal that arrives while another runs is refused with BUSY (the command
        processor queues move_to goals; here the caller decides)."""
        if not self._executing.acquire(blocking=False):
            raise SarathiError(
                f"the motion controller is busy ({self.state.detail or 'executing'})",
                code=ErrorCode.BUSY,
                hint="wait for the running motion to end, or cancel it (or call /sarathi/motion_controller/stop)",
            )
        try:
            return self._execute_one(goal_handle)
        finally:
            self._executing.release()

    def _execute_one(self, goal_handle) -> ExecutePath.Result:
        received = time.monotonic()
        goal = goal_handle.request
        name, controller = self.plugin_for_request(goal.controller)
        path = self._path_from(goal.path) if goal.path.points else self._path
        if path is None:
            raise SarathiError(
                "no path to follow",
                code=ErrorCode.INVALID_REQUEST,
                hint="give the path in the goal, or call ~/set_path first",
            )
        scaling = requested_scaling("velocity_scaling", goal.velocity_scaling, self.param("velocity_scaling"))
        tolerance = goal.position_tolerance or self.param("position_tolerance")
        sample, age = self._sample()
        deadline = time.monotonic() + 1.0  # a state that is briefly late at the start may come back
        while age > self.param("link_timeout_s") and time.monotonic() < deadline:
            time.sleep(0.01)
            sample, age = self._sample()
        if age > self.param("link_timeout_s"):
            raise SarathiError(
                f"the robot's state is {age:.2f} s old",
                code=ErrorCode.COMMUNICATION_LOST,
                hint="is the robot component active and its link up?",
            )
        start_error = float(np.max(np.abs(sample.position - path[0])))
        if start_error > max(10 * tolerance, 0.05):
            raise SarathiError(
                f"the robot is {start_error:.3f} rad from the path's start",
                code=ErrorCode.INVALID_REQUEST,
                hint="plan from the robot's current position",
            )
        followed = np.vstack((sample.position, path)) if start_error > 1e-9 else path
        limits = self._limits(scaling)
        if controller.INPUT == "trajectory":
            given = goal.trajectory if goal.trajectory.points else goal.path
            timed = (
                given if given.points and _is_timed(given) and _start_error(given, sample.position) <= 1e-3 else None
            )
            set_points = self._set_points(followed, timed, scaling)
            if self.param("recheck_path"):
                self._recheck(chords(set_points.positions, self.param("recheck_step_rad")))
            controller.set_trajectory(set_points, limits, tolerance)
            self._publish_active(set_points)
        else:
            if self.param("recheck_path"):
                self._recheck(followed)
            controller.set_path(followed, limits, tolerance)
            self._active_pub.publish(self._trajectory_msg(followed))
        kinematics = self._require_robot()
        active = tuple(kinematics.joint_names[i] for i in kinematics.active_indices)
        job = Job(
            goal_id=goal_handle.goal_id.uuid.tobytes().hex(),
            plugin=name,
            parameters=self._plugin_parameters(name, controller),
            limits=limits,
            position_tolerance=tolerance,
            control_period_s=self.param("control_period_s"),
            link_timeout_s=self.param("link_timeout_s"),
            timeout_s=self.param("timeout_s"),
            realtime_priority=self.param("realtime_priority"),
            tracking_every=self.param("tracking_every"),
            joint_names=active,
            robot_joints=tuple(kinematics.joint_names),
            waypoints=None if controller.INPUT == "trajectory" else followed,
            set_points=set_points if controller.INPUT == "trajectory" else None,
        )
        feedback = ExecutePath.Feedback()

        def relay(progress: float, index: int, tracking_error: float, actual: list[float]) -> None:
            feedback.progress, feedback.set_point_index, feedback.tracking_error = progress, index, tracking_error
            feedback.actual = JointState(name=list(active), position=actual)
            goal_handle.publish_feedback(feedback)

        self._stop_requested.clear()
        handed_over = time.monotonic()
        with self.busy(f"executing a path with {name}", job.goal_id):
            self.state.values["control_status"] = "executing"
            try:
                outcome = self._loop_process().run(
                    job,
                    relay,
                    lambda: goal_handle.is_cancel_requested or self._stop_requested.is_set(),
                    self.param("timeout_s") + 30.0,
                )
            except SarathiError:
                self._stop_robot()
                raise
            finally:
                self.state.values["control_status"] = "idle"
            errors = np.array(outcome.period_errors_ms)
            if len(errors):
                self.state.values.update(
                    period_error_p50_ms=f"{np.percentile(errors, 50):.3f}",
                    period_error_p99_ms=f"{np.percentile(errors, 99):.3f}",
                    period_error_max_ms=f"{errors.max():.3f}",
                    control_cycles=len(errors) + 1,
                    scheduling=outcome.scheduling,
                )
            self.state.values.update(  # where a goal's start goes: checks and re-check here, then the loop
                goal_to_loop_ms=f"{(handed_over - received) * 1e3:.1f}",
                loop_to_first_command_ms=f"{outcome.first_command_s * 1e3:.1f}",
            )
        if outcome.code != ErrorCode.SUCCESS:
            self._stop_robot()
            if outcome.code == ErrorCode.CANCELLED:
                result = ExecutePath.Result(controller=name, execution_time=outcome.execution_time)
                result.error_code.val, result.error_code.message = ErrorCode.CANCELLED, outcome.message
                if goal_handle.is_cancel_requested:
                    goal_handle.canceled()
                return result
            raise SarathiError(outcome.message, code=outcome.code, hint=outcome.hint)
        result = ExecutePath.Result(
            controller=name, execution_time=outcome.execution_time, max_tracking_error=outcome.max_tracking_error
        )
        final = np.array(outcome.final_position)
        result.final_position_error = float(np.max(np.abs(final - followed[-1])))
        result.final_state = JointState(name=list(active), position=outcome.final_position)
        return result

    def _plugin_parameters(self, name: str, controller: ControllerPlugin) -> dict:
        """The plugin's own parameters as they are now (without the "<plugin>." prefix)."""
        values = {}
        for spec in controller.parameters:
            full = f"{name}.{spec.name}"
            values[spec.name] = self.get_parameter(full).value if self.has_parameter(full) else spec.default
        return values

    def on_activate_component(self) -> None:
        self._loop_process()  # started now, so that it has discovered its topics by the first motion

    def _loop_process(self) -> LoopProcess:
        """The control loop's process, started on first use (and again if it died)."""
        if self._loop is None or not self._loop.alive():
            if self._loop is not None:
                self.emit(
                    2,
                    "control_loop_restarted",
                    ErrorCode.CONTROL_FAILED,
                    "the control loop's process had died; a new one was started",
                )
            self._loop = LoopProcess(self.param("state_source"))
            if self.state.plugin:
                self._loop.send(("warm", self.state.plugin))  # its first motion does not import the plugin
        return self._loop

    def on_parameters_changed(self, changed: dict) -> None:
        """Live changes reach the loop's process: the running plugin's parameters and the state source."""
        if self._loop is None or not self._loop.alive():
            return
        if "state_source" in changed:
            self._loop.send(("state_source", changed["state_source"]))
        prefix = f"{self.state.plugin}."
        if self.state.values.get("control_status") == "executing":
            for full, value in changed.items():
                if full.startswith(prefix):
                    self._loop.send(("param", full[len(prefix) :], value))

    def destroy_node(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None
        super().destroy_node()


def _start_error(trajectory: JointTrajectory, position: np.ndarray) -> float:
    """How far (rad, largest joint) the trajectory's first point is from `position` (active joints, in order)."""
    first = np.asarray(trajectory.points[0].positions, float)
    return float(np.max(np.abs(first - position))) if first.shape == position.shape else float("inf")


def _is_timed(trajectory: JointTrajectory) -> bool:
    last = trajectory.points[-1].time_from_start
    return len(trajectory.points) > 1 and last.sec + 1e-9 * last.nanosec > 0.0


def chords(positions: np.ndarray, step_rad: float) -> np.ndarray:
    """A subset of the dense `positions` (m, dof), first and last kept, such that no joint moves more
    than `step_rad` between consecutive ones: straight chords that follow the smooth trajectory
    (set-points 4 ms apart deviate from their chord by far less than the checker's resolution)."""
    keep, anchor = [0], positions[0]
    for k in range(1, len(positions)):
        if float(np.max(np.abs(positions[k] - anchor))) > step_rad:
            keep.append(k - 1 if keep[-1] != k - 1 else k)
            anchor = positions[keep[-1]]
    if keep[-1] != len(positions) - 1:
        keep.append(len(positions) - 1)
    return positions[keep]


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([MotionController], args)
