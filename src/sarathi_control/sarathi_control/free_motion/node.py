"""Free motion node: raw joint motion to a target, bypassing planning (``/sarathi/free_motion``, thesis 5.1.1).

The robot moves to the target on the straight joint-space line (the servo's
synchronised point-to-point motion from rest). Unless the goal sets
``skip_collision_check``, that line is first certified collision-free by the path
planner: a ``plan_path`` request that allows no search, so it succeeds only when the
straight segment is free (and reports a start or goal in collision with the links
that touch). Limits always apply: the robot component checks the target.
"""

from __future__ import annotations

from rclpy.callback_groups import ReentrantCallbackGroup

from sarathi_core.component import Component
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.motion_parameters import requested_scaling, velocity_scaling
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.ros.actions import ActionClient, result_of
from sarathi_msgs.action import FreeMotion as FreeMotionAction
from sarathi_msgs.action import GotoPosition, PlanPath
from sarathi_msgs.msg import KeyPoint


class FreeMotion(Component):
    COMPONENT = "free_motion"
    PARAMETERS = (
        velocity_scaling("free_motion"),
        ParameterSpec("timeout_s", 120.0, "Longest motion, s.", min_value=0.1, max_value=3600.0),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        group = ReentrantCallbackGroup()
        self._plan = ActionClient(self, PlanPath, "/sarathi/plan_path", callback_group=group, framework=True)
        self._goto = ActionClient(self, GotoPosition, "/sarathi/goto_position", callback_group=group, framework=True)
        self.action_server(FreeMotionAction, "/sarathi/free_motion", self._free_motion)

    def _call(self, client: ActionClient, goal, timeout_s: float, what: str, feedback=None):
        """The result of one goal of `client`, waiting in this (action) thread."""
        if not client.wait_for_server(timeout_sec=2.0):
            raise NotReadyError(f"{what} is not available", hint=f"start the component that serves {what}")
        result = result_of(client, goal, timeout_s, feedback)
        if result is None:
            raise SarathiError(
                f"{what} gave no result within {timeout_s:.0f} s",
                code=ErrorCode.TIMEOUT,
                hint="raise free_motion's timeout_s",
            )
        return result

    def _free_motion(self, goal_handle) -> FreeMotionAction.Result:
        goal = goal_handle.request
        target = KeyPoint(type=KeyPoint.JOINT, joint_names=list(goal.joint_names), positions=list(goal.positions))
        scaling = requested_scaling("velocity_scaling", goal.velocity_scaling, self.param("velocity_scaling"))
        result = FreeMotionAction.Result()
        with self.busy("free motion", goal_handle.goal_id.uuid.tobytes().hex()):
            if not goal.skip_collision_check:
                checked = self._call(
                    self._plan,
                    PlanPath.Goal(key_points=[target], allowed_planning_time=1e-6, skip_simplification=True),
                    30.0,
                    "plan_path",
                )
                if checked.error_code.val in (ErrorCode.TIMEOUT, ErrorCode.PLANNING_FAILED) or (
                    checked.error_code.val == ErrorCode.SUCCESS and len(checked.path.points) != 2
                ):
                    raise SarathiError(
                        "the straight joint-space line to the target is not free of collisions",
                        code=ErrorCode.PATH_IN_COLLISION,
                        hint="plan around the obstacles (plan_path / move_to), or set "
                        "skip_collision_check if you are sure",
                    )
                if checked.error_code.val != ErrorCode.SUCCESS:
                    raise SarathiError(
                        checked.error_code.message, code=ErrorCode(checked.error_code.val), hint=checked.error_code.hint
                    )
            feedback = FreeMotionAction.Feedback()

            def forward(message) -> None:
                feedback.actual = message.feedback.actual
                goal_handle.publish_feedback(feedback)

            moved = self._call(
                self._goto,
                GotoPosition.Goal(target=target, velocity_scaling=scaling, timeout=self.param("timeout_s")),
                self.param("timeout_s") + 5.0,
                "goto_position",
                forward,
            )
        result.error_code = moved.error_code
        result.final_state = moved.final_state
        result.final_position_error = moved.final_position_error
        return result


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([FreeMotion], args)
