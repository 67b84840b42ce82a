"""Sequencer node: watches execution against the trajectory and acts on violations (thesis 5.1.1).

It reads the motion controller's ``/sarathi/tracking`` (desired vs. actual state of the
motion being executed; only a trajectory controller has a desired state — the
time-invariant controller checks itself: stuck robot, moved gripper) and its
``/sarathi/active_trajectory``. On a tracking error
beyond ``path_tolerance`` it slows, pauses or aborts the motion (``violation_action``,
through the controller's ``~/set_speed`` and ``~/abort``). When the path planner's scene
changes (a new ``scene_revision`` in its status) during a motion, it re-certifies the
rest of the motion against the new scene (``/sarathi/check_path``) and,
if that is no longer free, stops the motion before it gets there: with SCENE_CHANGED
(``scene_change_action: replan``, the command processor plans again from where the
robot stopped) or PATH_IN_COLLISION (``stop``).
"""

from __future__ import annotations

import threading
import time

import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from trajectory_msgs.msg import JointTrajectory

from sarathi_control.sequencer.monitor import (
    Action,
    Decision,
    MonitorSettings,
    TrackingMonitor,
    remaining_path,
    still_running,
)
from sarathi_core.component import Component
from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.ros.actions import answer_of
from sarathi_core.ros.messages import check_path_request
from sarathi_core.ros.qos import LATCHED
from sarathi_msgs.msg import ComponentStatus, Event, Tracking
from sarathi_msgs.msg import ErrorCode as ErrorCodeMsg
from sarathi_msgs.srv import Abort, CheckPath, SetSpeed

CONTROLLER = "/sarathi/motion_controller"
#: a motion counts as running while its tracking samples are at most this old, s
_RUNNING_WITHIN_S = 0.5
#: a scene change seen while nothing ran is checked against a motion sample that comes this soon, s
_PENDING_FOR_S = 5.0


class Sequencer(Component):
    COMPONENT = "sequencer"
    PARAMETERS = (
        ParameterSpec(
            "path_tolerance",
            0.15,
            "Largest allowed deviation from the trajectory, rad (it is there to "
            "catch a blocked or stuck joint, not fine tracking: on a busy machine the robot's state "
            "can arrive tens of milliseconds late).",
            min_value=1e-4,
            max_value=1.0,
        ),
        ParameterSpec(
            "violation_action",
            "abort",
            "What to do on a violation: slow, pause, abort, or replan (abort and ask for a new plan).",
            choices=("slow", "pause", "abort", "replan"),
        ),
        ParameterSpec("slow_factor", 0.5, "Speed while slowed, x the timed speed.", min_value=0.05, max_value=1.0),
        ParameterSpec(
            "recover_fraction",
            0.5,
            "Back to full speed once the error is below this x path_tolerance.",
            min_value=0.05,
            max_value=1.0,
        ),
        ParameterSpec("recover_time_s", 0.3, "... and has stayed there this long, s.", min_value=0.0, max_value=10.0),
        ParameterSpec(
            "pause_timeout_s",
            5.0,
            "A pause that has not brought the robot back within this: abort, s.",
            min_value=0.1,
            max_value=600.0,
        ),
        ParameterSpec(
            "abort_factor",
            3.0,
            "An error beyond this x path_tolerance aborts whatever the action.",
            min_value=1.0,
            max_value=100.0,
        ),
        ParameterSpec(
            "scene_change_action",
            "replan",
            "A changed scene blocks the rest of a motion: stop it and "
            "ask for a new plan (replan, SCENE_CHANGED) or just stop (stop, PATH_IN_COLLISION); "
            "ignore does not re-check.",
            choices=("replan", "stop", "ignore"),
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.monitor = TrackingMonitor(self._monitor_settings())
        self._tracking: tuple[Tracking, float] | None = None  # newest sample, monotonic receipt
        self._active: JointTrajectory | None = None
        self._scene_revision: str | None = None
        self._executing = ""  # the ExecutePath goal the motion controller is busy with, hex
        # a scene change that came while no motion was seen running: checked at the next motion sample
        # within _PENDING_FOR_S (the controller's status or its samples can reach a loaded sequencer late)
        self._pending: tuple[str, float] | None = None  # (revision, monotonic time of the change)
        self._checking = threading.Lock()
        calls = ReentrantCallbackGroup()
        self._speed_client = self.create_client(SetSpeed, f"{CONTROLLER}/set_speed", callback_group=calls)
        self._abort_client = self.create_client(Abort, f"{CONTROLLER}/abort", callback_group=calls)
        self._check_client = self.create_client(CheckPath, "/sarathi/check_path", callback_group=calls)
        self.create_subscription(Tracking, "/sarathi/tracking", self._on_tracking, 50)
        self.create_subscription(JointTrajectory, "/sarathi/active_trajectory", self._on_active, LATCHED)
        self.create_subscription(ComponentStatus, "/sarathi/component_status", self._on_status, 50)
        self.state.values.update(watching="nothing", last_action="none")

    def _monitor_settings(self) -> MonitorSettings:
        names = [f.name for f in MonitorSettings.__dataclass_fields__.values()]
        return MonitorSettings(**{n: self.param(n) for n in names})

    def on_parameters_changed(self, changed: dict) -> None:
        self.monitor.settings = self._monitor_settings()  # live, from the next sample

    # ----------------------------------------------------------------- inputs
    def _on_active(self, msg: JointTrajectory) -> None:
        self._active = msg

    def _on_tracking(self, msg: Tracking) -> None:
        self._tracking = (msg, time.monotonic())
        if not self.is_active:
            return
        pending = self._pending
        if pending is not None and msg.progress < 1.0:
            self._pending = None
            if time.monotonic() - pending[1] <= _PENDING_FOR_S:
                self._start_recheck(pending[0])  # the scene changed just before this motion's sample
        if msg.goal_id != self.monitor.goal_id:
            self.state.values.update(watching=f"goal {msg.goal_id[:8]} ({msg.controller})")
        if not msg.desired:
            return  # a path controller (time_invariant) has no trajectory to be off; it checks itself
        errors = np.abs(np.subtract(msg.desired, msg.actual)) if len(msg.desired) == len(msg.actual) else None
        joint = (
            msg.joint_names[int(np.argmax(errors))]
            if errors is not None and len(errors) and len(msg.joint_names) == len(errors)
            else ""
        )
        decision = self.monitor.update(msg.goal_id, time.monotonic(), msg.tracking_error, joint)
        if decision.action is not Action.NONE:
            self._act(decision)

    def _on_status(self, msg: ComponentStatus) -> None:
        if msg.name == "motion_controller":
            self._executing = msg.active_goal_id if msg.activity == ComponentStatus.BUSY else ""
            return
        if msg.name != "path_planner":
            return
        revision = next((kv.value for kv in msg.values if kv.key == "scene_revision"), None)
        if revision is None or revision == self._scene_revision:
            return
        first, self._scene_revision = self._scene_revision is None, revision
        if first or not self.is_active or self.param("scene_change_action") == "ignore":
            return
        if self._running():
            self._start_recheck(revision)
        else:
            # no motion seen running: one may be about to move, or its samples and the controller's
            # status reach this component late; check it as soon as a sample comes (a motion planned
            # after the change is checked once more, which finds it free)
            self._pending = (revision, time.monotonic())

    def _start_recheck(self, revision: str) -> None:
        threading.Thread(target=self._recheck_rest, args=(revision,), name="sequencer-recheck", daemon=True).start()

    def _running(self) -> Tracking | None:
        """The newest tracking sample of the motion that runs, None if none does (`still_running`)."""
        tracking = self._tracking
        if tracking is None or not still_running(
            tracking[0].progress,
            time.monotonic() - tracking[1],
            tracking[0].goal_id,
            self._executing,
            _RUNNING_WITHIN_S,
        ):
            return None
        return tracking[0]

    # ---------------------------------------------------------------- actions
    def _act(self, decision: Decision) -> None:
        self.state.values["last_action"] = f"{decision.action.value}: {decision.reason}"
        if decision.action in (Action.SLOW, Action.PAUSE, Action.RESUME):
            severity = Event.INFO if decision.action is Action.RESUME else Event.WARN
            kind = {Action.SLOW: "motion_slowed", Action.PAUSE: "motion_paused", Action.RESUME: "motion_resumed"}[
                decision.action
            ]
            self.emit(severity, kind, message=decision.reason, data={"speed_factor": decision.speed_factor})
            self._call(self._speed_client, SetSpeed.Request(speed_factor=decision.speed_factor, reason=decision.reason))
        elif decision.action is Action.REPLAN:
            self._abort(
                ErrorCode.TRACKING_ERROR,
                decision.reason,
                "the robot was stopped where it is; plan again from there (the command processor re-plans a move_to)",
                replan=True,
            )
        else:
            self._abort(
                ErrorCode.TRACKING_ERROR,
                decision.reason,
                "raise the sequencer's path_tolerance, lower the velocity scaling, or check for "
                "something blocking the robot",
            )
        self.publish_status()

    def _abort(self, code: int, message: str, hint: str, replan: bool = False) -> None:
        """Stop the motion with a reason. A tracking violation is CRITICAL (the event processor latches a
        fault); a stop the scene called for, or one that asks for a new plan, is not."""
        severity = Event.CRITICAL if code == ErrorCode.TRACKING_ERROR and not replan else Event.ERROR
        self.emit(severity, "replan_requested" if replan else "motion_aborted", code, message, hint)
        self._call(self._abort_client, Abort.Request(error=ErrorCodeMsg(val=int(code), message=message, hint=hint)))

    def _call(self, client, request) -> None:
        if not client.service_is_ready():
            self.emit(
                Event.ERROR,
                "controller_unreachable",
                ErrorCode.NOT_READY,
                f"cannot reach {client.srv_name}",
                "is the motion controller running?",
            )
            return
        client.call_async(request)

    def _recheck_rest(self, revision: str) -> None:
        """Certify what is left of the running motion against the scene of `revision`."""
        with self._checking:
            tracking, active = self._running(), self._active
            if tracking is None:
                self.emit(
                    Event.INFO,
                    "motion_rechecked",
                    message=f"scene revision {revision}: the motion ended before its rest was checked",
                )
                return
            names = list(active.joint_names) if active is not None else []
            if not names or not active.points or len(tracking.actual) == 0 or names != list(tracking.joint_names):
                self.emit(
                    Event.WARN,
                    "motion_not_rechecked",
                    ErrorCode.NOT_READY,
                    f"the scene changed (revision {revision}), but the path of the running motion is not known here",
                    "it goes on unchecked: does the motion controller publish /sarathi/active_trajectory?",
                )
                return
            points = np.array([p.positions for p in active.points])
            times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in active.points])
            timed = len(times) > 1 and times[-1] > 0.0
            rest = remaining_path(
                points, times if timed else None, np.asarray(tracking.actual), tracking.trajectory_time
            )
            checked = (
                answer_of(self._check_client, check_path_request(names, rest), 10.0, attempts=2)
                if self._check_client.wait_for_service(timeout_sec=1.0)
                else None
            )
            if checked is None:
                self._abort(
                    ErrorCode.SCENE_CHANGED,
                    f"the scene changed (revision {revision}) and the rest of the motion could not be re-checked",
                    "is the path planner running?",
                )
                return
            if checked.error_code.val == ErrorCode.SUCCESS:
                self.emit(
                    Event.INFO,
                    "motion_rechecked",
                    message=f"scene revision {revision}: the rest of the motion ({len(rest)} points) is still free",
                )
                return
            if self._running() is None:
                self.emit(
                    Event.INFO,
                    "motion_rechecked",
                    message=f"scene revision {revision}: the rest of the "
                    f"motion collides ({checked.error_code.message}), but it ended meanwhile",
                )
                return
            why = checked.error_code.message or "a segment is no longer free"
            if self.param("scene_change_action") == "replan":
                self._abort(
                    ErrorCode.SCENE_CHANGED,
                    f"the scene changed (revision {revision}): the rest of the motion collides ({why})",
                    "the robot was stopped; plan again from where it is (the command processor re-plans a move_to)",
                    replan=True,
                )
            else:
                self._abort(
                    ErrorCode.PATH_IN_COLLISION,
                    f"the scene changed (revision {revision}): the rest of the motion collides ({why})",
                    "the robot was stopped; plan again from where it is",
                )


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Sequencer], args)
