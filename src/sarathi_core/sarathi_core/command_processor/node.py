"""Command processor node: runs client commands, plan -> time -> execute (``/sarathi/move_to``).

A MoveTo goal names key points (joint or Cartesian, passed in order; the last is the
destination) and optionally the planner, trajectory generator and controller to use.
The goal is taken at once (thesis 4.1.2-3: non-blocking) and then

1. waits its turn (``queue_size`` goals may wait while one runs; beyond that, or with
   queue_size 0, it is refused with BUSY at once — never dropped silently);
2. PLANNING: ``/sarathi/plan_path`` from the robot's state (or ``start_state``);
3. TIMING: ``/sarathi/generate_trajectory`` with the goal's scaling;
4. EXECUTING (unless ``plan_only``): ``/sarathi/execute_path`` with the planned path
   and its trajectory (a path controller follows the path's certified edges, a
   trajectory controller the trajectory). A path controller (its plugin class says
   ``INPUT = "path"``, e.g. time_invariant) does not wait for the timing: the motion
   starts right after planning and the path is timed alongside, for the result (the
   trajectory's ~0.2 s on a loaded machine is not spent before the robot moves). If
   the sequencer stops the motion because
   the scene changed (SCENE_CHANGED), the processor plans again from where the robot
   stopped through the key points still ahead, up to ``max_replans`` times.

Feedback gives the stage, its progress and, while executing, the tracking error and
the robot's state. Cancelling stops the robot (the motion controller brings it to
rest). The result carries the planned path, the trajectory, the times and the error
code with its message and hint (the stage that failed is named in the message).
"""

from __future__ import annotations

import threading
import time

import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from sarathi_core.command_processor.pipeline import GoalQueue, Timing, remaining_key_points
from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC, STATUS_TOPIC, Component
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import registered_class
from sarathi_core.framework.recovery import reset_hint
from sarathi_core.ros.actions import ActionClient, answer_of
from sarathi_core.ros.messages import error_msg
from sarathi_msgs.action import ExecutePath, MoveTo, PlanPath
from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import GenerateTrajectory, GetPosition

#: every component's latest status (latched), room for a burst from all of them
STATUSES = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: the motion controller's plugin group (its plugins say what they follow: INPUT "path" or "trajectory")
CONTROLLERS_GROUP = "sarathi.controllers"
GENERATORS_GROUP = "sarathi.trajectory_generators"
STAGES = {
    MoveTo.Feedback.STAGE_QUEUED: "queued",
    MoveTo.Feedback.STAGE_PLANNING: "planning",
    MoveTo.Feedback.STAGE_TIMING: "timing",
    MoveTo.Feedback.STAGE_EXECUTING: "executing",
}


class CommandProcessor(Component):
    COMPONENT = "command_processor"
    PARAMETERS = (
        ParameterSpec(
            "queue_size",
            0,
            "Goals that may wait while another runs; 0 refuses (BUSY) a goal that arrives while another runs.",
            min_value=0,
            max_value=100,
        ),
        ParameterSpec(
            "default_velocity_scaling",
            0.5,
            "Velocity (and acceleration) scaling used when a goal gives 0.",
            min_value=0.01,
            max_value=1.0,
        ),
        ParameterSpec(
            "max_replans",
            2,
            "Plans again from where the robot stopped at most this many times "
            "when a changed scene blocks the motion (0: the goal fails with SCENE_CHANGED).",
            min_value=0,
            max_value=20,
        ),
        ParameterSpec(
            "planning_timeout_s",
            60.0,
            "Longest wait for the path planner's answer, s.",
            min_value=1.0,
            max_value=3600.0,
        ),
        ParameterSpec(
            "execution_timeout_s", 600.0, "Longest wait for a motion to end, s.", min_value=1.0, max_value=86400.0
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._queue = GoalQueue(self.param("queue_size"))
        calls = ReentrantCallbackGroup()
        self._plan_client = ActionClient(self, PlanPath, "/sarathi/plan_path", callback_group=calls, framework=True)
        self._execute_client = ActionClient(
            self, ExecutePath, "/sarathi/execute_path", callback_group=calls, framework=True
        )
        self._generate_client = self.create_client(
            GenerateTrajectory, "/sarathi/generate_trajectory", callback_group=calls
        )
        self._position_client = self.create_client(GetPosition, "/sarathi/get_position", callback_group=calls)
        self.action_server(MoveTo, "/sarathi/move_to", self._move_to)
        self._fault = ""  # the event processor's latched fault, "" if none
        self._fault_hint = ""  # and how to clear it (the fault's own hint)
        self._crashed: dict[str, tuple[str, int]] = {}  # component -> (why, when, ns), until it answers again
        self._controller = ""  # the motion controller's plugin, from its status
        self._controller_inputs: dict[str, str] = {}  # controller plugin -> its INPUT ("path", "trajectory")
        self.create_subscription(ComponentStatus, STATUS_TOPIC, self._on_status, STATUSES)
        self.create_subscription(Event, EVENTS_TOPIC, self._on_event, EVENTS_QOS)
        self.state.values.update(queued="0", last_goal="none")

    def _on_status(self, msg: ComponentStatus) -> None:
        if msg.name == "motion_controller":
            self._controller = msg.plugin
        if msg.name == "event_processor":
            values = {kv.key: kv.value for kv in msg.values}
            self._fault, self._fault_hint = values.get("fault", ""), values.get("fault_hint", "")
        crashed = self._crashed.get(msg.name)
        if crashed is not None and _ns(msg.stamp) > crashed[1]:
            del self._crashed[msg.name]  # it answers again (restarted)

    def _on_event(self, event: Event) -> None:
        component = next((kv.value for kv in event.data if kv.key == "component"), "")
        if event.type == "component_crashed" and component:
            self._crashed[component] = (event.error.message, _ns(event.header.stamp))

    def on_parameters_changed(self, changed: dict) -> None:
        if "queue_size" in changed:
            self._queue.capacity = int(changed["queue_size"])

    # ------------------------------------------------------------------ goal
    def _move_to(self, goal_handle) -> MoveTo.Result:
        goal = goal_handle.request
        _check_goal(goal)
        if self._fault:
            raise SarathiError(
                f"a fault is latched: {self._fault}",
                code=ErrorCode.FAULT_ACTIVE,
                hint=self._fault_hint or reset_hint(self._fault.split(":", 1)[0]),
            )
        goal_id = goal_handle.goal_id.uuid.tobytes().hex()
        feedback = MoveTo.Feedback()

        def waiting(position: int) -> None:
            self.state.values["queued"] = str(self._queue.waiting)
            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_QUEUED, 0.0)

        self._queue.enter(goal_id, lambda: goal_handle.is_cancel_requested, on_wait=waiting)
        try:
            with self.busy(f"move_to through {len(goal.key_points)} key point(s)", goal_id):
                result = self._run(goal_handle, feedback)
        finally:
            self._queue.leave(goal_id)
            self.state.values["queued"] = str(self._queue.waiting)
        outcome = "succeeded" if result.error_code.val in (0, ErrorCode.SUCCESS) else result.error_code.message
        self.state.values["last_goal"] = f"{goal_id[:8]}: {outcome}"
        return result

    def _run(self, goal_handle, feedback: MoveTo.Feedback) -> MoveTo.Result:
        goal = goal_handle.request
        result = MoveTo.Result()
        scaling = goal.velocity_scaling or self.param("default_velocity_scaling")
        acceleration = goal.acceleration_scaling or scaling
        key_points, start_state = list(goal.key_points), goal.start_state
        named = [("timing", GENERATORS_GROUP, goal.trajectory_generator)]
        if not goal.plan_only:
            named.append(("execution", CONTROLLERS_GROUP, goal.controller))
        for stage, group, name in named:  # asked for by name: must exist, known before planning
            unknown = _unknown_plugin(group, name) if name else None
            if unknown is not None:
                return self._failed(result, stage, unknown, goal_handle)
        for attempt in range(self.param("max_replans") + 1):
            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_PLANNING, 0.0)
            plan = self._plan(goal_handle, feedback, key_points, start_state, goal)
            if plan is None or plan.error_code.val != ErrorCode.SUCCESS:
                return self._failed(result, "planning", plan, goal_handle)
            result.planned_path, result.planner = plan.path, plan.planner
            result.planning_time += plan.planning_time

            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_TIMING, 0.0)
            timing = Timing(lambda plan=plan: self._time(plan.path, goal.trajectory_generator, scaling, acceleration))
            follows_path = not goal.plan_only and self._takes_path(goal.controller)
            if not follows_path:
                timed = timing.run()
                result.timing_time += timing.seconds
                if timed.error_code.val != ErrorCode.SUCCESS:
                    return self._failed(result, "timing", timed, goal_handle)
                result.trajectory, result.trajectory_generator = timed.trajectory, timed.generator
                result.trajectory_duration = timed.duration
                if goal.plan_only:
                    self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_TIMING, 1.0)
                    return result
            if goal_handle.is_cancel_requested:
                return self._cancelled(result, goal_handle, "before the motion started")

            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_EXECUTING, 0.0)
            if follows_path:  # the motion starts now; the trajectory is for the result,
                # timed once the robot moves (timing first would take CPU from the motion's start)
                executed = self._execute(goal_handle, feedback, plan.path, None, goal, scaling, timing.start)
                self._timed_alongside(result, timing)
            else:
                executed = self._execute(goal_handle, feedback, plan.path, timed.trajectory, goal, scaling)
            if executed is not None:
                result.execution_time += executed.execution_time
                result.final_state, result.final_position_error = executed.final_state, executed.final_position_error
            replan = (
                executed is not None
                and executed.error_code.val == ErrorCode.SCENE_CHANGED
                and attempt < self.param("max_replans")
                and not goal_handle.is_cancel_requested
            )
            if not replan:
                if executed is not None and executed.error_code.val == ErrorCode.SUCCESS:
                    result.controller = executed.controller
                    return result
                return self._failed(result, "execution", executed, goal_handle)
            path = np.array([p.positions for p in plan.path.points])
            ahead = remaining_key_points(path, list(plan.key_point_indices), self._stopped_at(executed, path.shape[1]))
            key_points, start_state = [key_points[k] for k in ahead], JointState()
            self.emit(
                Event.WARN,
                "replanning",
                ErrorCode.SCENE_CHANGED,
                executed.error_code.message,
                f"planning again from where the robot stopped (re-plan {attempt + 1} of at most "
                f"max_replans {self.param('max_replans')})",
                data={"key_points_left": len(key_points), "attempt": attempt + 1},
            )
        raise AssertionError("unreachable: the loop returns")

    # --------------------------------------------------------------- stages
    def _plan(self, goal_handle, feedback, key_points, start_state, goal):
        request = PlanPath.Goal(
            key_points=key_points,
            start_state=start_state,
            planner=goal.planner,
            allowed_planning_time=goal.allowed_planning_time,
        )

        def relay(message) -> None:
            progress = (message.feedback.key_point + 0.5) / max(1, len(key_points))
            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_PLANNING, min(1.0, progress))

        return self._sub_goal(
            self._plan_client,
            request,
            goal_handle,
            relay,
            self.param("planning_timeout_s"),
            "the path planner",
            "path_planner",
        )

    def _time(self, path, generator: str, scaling: float, acceleration: float):
        if not self._generate_client.wait_for_service(timeout_sec=2.0):
            raise NotReadyError(
                "the trajectory generator does not answer",
                hint="start the trajectory_generator component (./sarathi status)",
            )
        request = GenerateTrajectory.Request(
            path=path, generator=generator, velocity_scaling=scaling, acceleration_scaling=acceleration
        )
        answer = answer_of(self._generate_client, request, 60.0, attempts=2)  # no side effects: may ask again
        if answer is None:
            raise SarathiError(
                "the trajectory generator gave no answer within 60 s",
                code=ErrorCode.TIMEOUT,
                hint="is it stuck? './sarathi status trajectory_generator'",
            )
        return answer

    def _takes_path(self, controller: str) -> bool:
        """Whether the controller that will run (`controller`, or the motion controller's own plugin)
        follows the path itself, needing no trajectory: its plugin class says INPUT = "path"."""
        name = controller or self._controller
        if not name:
            return False  # not known yet: time first, as for a trajectory controller
        if name not in self._controller_inputs:
            cls = registered_class(CONTROLLERS_GROUP, name)
            if cls is None:
                return False  # the motion controller names the problem when it gets the goal
            self._controller_inputs[name] = getattr(cls, "INPUT", "trajectory")
        return self._controller_inputs[name] == "path"

    def _timed_alongside(self, result: MoveTo.Result, timing: Timing) -> None:
        """The trajectory of a path timed while the robot followed the path: into the result, or an event."""
        timed = timing.join(60.0)
        result.timing_time += timing.seconds
        if timed is not None and timed.error_code.val == ErrorCode.SUCCESS:
            result.trajectory, result.trajectory_generator = timed.trajectory, timed.generator
            result.trajectory_duration = timed.duration
            return
        why = (
            (timing.error.message if isinstance(timing.error, SarathiError) else repr(timing.error))
            if timed is None
            else timed.error_code.message
        )
        self.emit(
            Event.WARN,
            "trajectory_not_timed",
            ErrorCode.TRAJECTORY_GENERATION_FAILED if timed is None else timed.error_code.val,
            f"the path was followed, but timing it for the result failed: {why}",
            "the result carries no trajectory; './sarathi status trajectory_generator'",
        )

    def _execute(self, goal_handle, feedback, path, trajectory, goal, scaling, on_moving=None):
        """The motion controller's goal; `on_moving()` once its first feedback says the loop runs."""
        request = ExecutePath.Goal(
            path=path, trajectory=trajectory or JointTrajectory(), controller=goal.controller, velocity_scaling=scaling
        )

        def relay(message) -> None:
            nonlocal on_moving
            if on_moving is not None:  # told once, at the first feedback
                start, on_moving = on_moving, None
                start()
            feedback.tracking_error, feedback.actual = message.feedback.tracking_error, message.feedback.actual
            self._feedback(goal_handle, feedback, MoveTo.Feedback.STAGE_EXECUTING, message.feedback.progress)

        return self._sub_goal(
            self._execute_client,
            request,
            goal_handle,
            relay,
            self.param("execution_timeout_s"),
            "the motion controller",
            "motion_controller",
        )

    def _sub_goal(self, client, request, goal_handle, on_feedback, timeout_s: float, who: str, component: str):
        """Run one goal of another component; a cancel of our goal cancels it. None: no answer in time.
        If `component` stops answering meanwhile (it crashed), raises COMPONENT_CRASHED."""
        if not client.wait_for_server(timeout_sec=2.0):
            raise NotReadyError(f"{who} does not answer", hint="is every component up? './sarathi status'")
        done, holder = threading.Event(), {}

        def accepted(future) -> None:
            holder["handle"] = future.result()
            holder["handle"].get_result_async().add_done_callback(
                lambda f: (holder.update(result=f.result().result), done.set())
            )

        client.send_goal_async(request, feedback_callback=on_feedback).add_done_callback(accepted)
        deadline, cancelled = time.monotonic() + timeout_s, False
        while not done.wait(0.05):
            if goal_handle.is_cancel_requested and not cancelled and "handle" in holder:
                holder["handle"].cancel_goal_async()
                cancelled, deadline = True, time.monotonic() + 10.0
            if time.monotonic() > deadline:
                if "handle" in holder:
                    holder["handle"].cancel_goal_async()
                return None
            crashed = self._crashed.get(component)
            if crashed is not None:  # it died and has not answered since
                raise SarathiError(
                    f"{who} stopped answering while serving this goal: {crashed[0]}",
                    code=ErrorCode.COMPONENT_CRASHED,
                    hint=reset_hint(component, "the lifecycle manager restarts it; once it is active again")
                    + ", and send the goal again",
                )
        return holder["result"]

    # -------------------------------------------------------------- helpers
    def _stopped_at(self, executed, dof: int) -> np.ndarray:
        """Where the robot came to rest after an aborted motion, active joints (rad). It may still be braking
        when the result arrives; the re-plan must start where it stands (asked until it stops moving, <= 3 s)."""
        here = None
        if self._position_client.wait_for_service(timeout_sec=2.0):
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline:
                answer = answer_of(self._position_client, GetPosition.Request(), 5.0, attempts=2)
                if answer is None or answer.error_code.val != ErrorCode.SUCCESS:
                    break
                now = np.array(answer.joint_state.position[:dof])
                if here is not None and float(np.max(np.abs(now - here))) < 1e-3:
                    return now
                here = now
                time.sleep(0.2)
        if here is not None:
            return here
        if len(executed.final_state.position) == dof:
            return np.array(executed.final_state.position)
        raise SarathiError(
            "cannot tell where the robot stopped, so cannot re-plan",
            code=ErrorCode.SCENE_CHANGED,
            hint="is the robot component up? plan again from where it is",
        )

    def _feedback(self, goal_handle, feedback: MoveTo.Feedback, stage: int, progress: float) -> None:
        feedback.stage, feedback.stage_name, feedback.progress = stage, STAGES[stage], float(progress)
        goal_handle.publish_feedback(feedback)

    def _failed(self, result: MoveTo.Result, stage: str, answer, goal_handle) -> MoveTo.Result:
        if goal_handle.is_cancel_requested:
            return self._cancelled(result, goal_handle, f"during {stage}")
        if answer is None:
            result.error_code = error_msg(
                ErrorCode.TIMEOUT,
                f"{stage}: no answer in time",
                "raise the command processor's planning_timeout_s / execution_timeout_s",
            )
        else:
            code = answer.error_code
            result.error_code = error_msg(code.val, f"{stage}: {code.message}", code.hint)
        return result

    def _cancelled(self, result: MoveTo.Result, goal_handle, when: str) -> MoveTo.Result:
        result.error_code = error_msg(
            ErrorCode.CANCELLED, f"move_to cancelled {when}; the robot was stopped", "send a new goal when ready"
        )
        return result


def _unknown_plugin(group: str, name: str):
    """An answer (its `error_code`: UNKNOWN_PLUGIN) if no plugin `name` is installed in `group`, else None."""
    from sarathi_core.framework.plugins import discover

    installed = discover(group)
    if name in installed:
        return None
    listed = ", ".join(installed) or "none"
    return GenerateTrajectory.Response(
        error_code=error_msg(
            ErrorCode.UNKNOWN_PLUGIN,
            f"no plugin '{name}' is installed in group '{group}'; available: {listed}",
            f"installed: {listed}",
        )
    )


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _check_goal(goal) -> None:
    if not goal.key_points:
        raise SarathiError(
            "move_to needs at least one key point",
            code=ErrorCode.INVALID_REQUEST,
            hint="the last key point is the destination",
        )
    for name in ("velocity_scaling", "acceleration_scaling"):
        value = getattr(goal, name)
        if not 0.0 <= value <= 1.0:  # NaN too
            raise SarathiError(
                f"{name} {value} is outside (0, 1]",
                code=ErrorCode.INVALID_REQUEST,
                hint="a fraction of the joint limits; 0 = the default",
            )
    if not goal.allowed_planning_time >= 0.0:
        raise SarathiError(
            f"allowed_planning_time {goal.allowed_planning_time} must be >= 0 s",
            code=ErrorCode.INVALID_REQUEST,
            hint="0 = the planner's default",
        )


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([CommandProcessor], args)
